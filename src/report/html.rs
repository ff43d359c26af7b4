//! `report.html`: one self-contained page (no scripts, nothing loaded by URL; the style
//! sheet is inline and every figure an inline `<svg>` element) with the scenario summary,
//! the thesis-style tables (the published values beside the simulated ones for the thesis
//! presets), the validation checks and the figures. The page is also well-formed XML.

use super::Report;
use super::escape::escape;
use super::figures::Figure;
use super::thesis::{self, ThesisFigures};
use crate::estimate::benchmark::Benchmark;
use std::fmt::Write;

const STYLE: &str = "
body { font-family: sans-serif; margin: 24px auto; max-width: 1360px; padding: 0 16px; color: #222; line-height: 1.4; }
h1 { font-size: 1.7em; margin-bottom: 0.2em; }
h2 { border-bottom: 1px solid #ccc; padding-bottom: 0.2em; margin-top: 1.6em; }
table { border-collapse: collapse; margin: 0.6em 0 1em 0; }
th, td { border: 1px solid #ccc; padding: 4px 10px; text-align: right; }
th { background: #f2f2f2; }
td.label, th.label { text-align: left; }
tr.thesis td { color: #555; font-style: italic; }
td.pass { color: #0a6b2b; font-weight: bold; }
td.fail { color: #b00020; font-weight: bold; }
td.note { text-align: left; font-size: 0.8em; color: #555; max-width: 520px; }
p.meta { color: #555; }
figure { margin: 1.4em 0; }
figure svg { max-width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #444; max-width: 1320px; }
code { background: #f4f4f4; padding: 0 3px; }
";

fn row(out: &mut String, class: &str, label: &str, v: [f64; 3], k: f64, digits: usize) {
    let _ = write!(
        out,
        "<tr class=\"{class}\"><td class=\"label\">{}</td>",
        escape(label)
    );
    for x in v {
        let _ = write!(out, "<td>{:.d$}</td>", x * k, d = digits);
    }
    let _ = writeln!(out, "</tr>");
}

fn table_head(out: &mut String, cols: &[&str]) {
    let _ = write!(out, "<table>\n<tr><th class=\"label\"></th>");
    for c in cols {
        let _ = write!(out, "<th>{}</th>", escape(c));
    }
    let _ = writeln!(out, "</tr>");
}

/// The simulated row and, for a thesis preset, the published one under it.
#[allow(clippy::too_many_arguments)]
fn pair(
    out: &mut String,
    prefix: &str,
    simulated: [f64; 3],
    published: Option<[f64; 3]>,
    device: Option<&str>,
    k: f64,
    digits: usize,
) {
    row(
        out,
        "sim",
        &format!("{prefix}simulated"),
        simulated,
        k,
        digits,
    );
    if let (Some(v), Some(d)) = (published, device) {
        row(
            out,
            "thesis",
            &format!("{prefix}thesis ({d})"),
            v,
            1.0,
            digits,
        );
    }
}

fn sensor(out: &mut String, title: &str, b: &Benchmark, fig: Option<&ThesisFigures>) {
    let (unit, k, digits) = if b.kind == crate::scenario::SensorKind::Accelerometer {
        ("milli-g", 1e3, 2)
    } else {
        ("deg/s", 1.0, 3)
    };
    let tables = if b.kind == crate::scenario::SensorKind::Accelerometer {
        ("3.1", "3.2")
    } else {
        ("3.3", "3.4")
    };
    let _ = writeln!(out, "<h2>{}</h2>", escape(title));
    let _ = writeln!(out, "<ul>");
    let _ = writeln!(
        out,
        "<li>{} segments with used samples; values in {}.</li>",
        b.segments,
        escape(unit)
    );
    match (&b.misalignment_quat, &b.misalignment_not_applicable) {
        (Some(q), _) => {
            let _ = writeln!(
                out,
                "<li>Misalignment (Horn, estimate of R<sub>SA</sub>): {:.4} deg, quaternion [w, x, y, z] = [{:.6}, {:.6}, {:.6}, {:.6}]</li>",
                b.misalignment_angle_deg.unwrap_or(0.0),
                q[0],
                q[1],
                q[2],
                q[3]
            );
        }
        (None, Some(why)) => {
            let _ = writeln!(out, "<li>Misalignment: {}</li>", escape(why));
        }
        _ => {}
    }
    if let Some(r) = b.realignment_ratio {
        let _ = writeln!(
            out,
            "<li>Bias RMS before re-alignment / after: {r:.1} times</li>"
        );
    }
    let _ = writeln!(
        out,
        "<li>Largest |bias| of a segment: {:.2} {}</li>",
        b.max_abs_bias * k,
        escape(unit)
    );
    let c = b.bias_axis_correlation;
    let f = |v: Option<f64>| v.map(|x| format!("{x:.3}")).unwrap_or_else(|| "n/a".into());
    let _ = writeln!(
        out,
        "<li>Bias correlation between axes: xy {}, xz {}, yz {}</li>",
        f(c[0]),
        f(c[1]),
        f(c[2])
    );
    if let Some(q) = b.expected_quantization_std {
        let _ = writeln!(
            out,
            "<li>Expected quantization noise LSB/&#8730;12: {:.4} {}</li>",
            q * k,
            escape(unit)
        );
    }
    let _ = writeln!(out, "</ul>");
    let device = fig.map(|f| f.device);
    let _ = writeln!(
        out,
        "<h3>Noise standard deviation (Table {}), {}</h3>",
        tables.0,
        escape(unit)
    );
    table_head(out, &["σ_x", "σ_y", "σ_z"]);
    pair(
        out,
        "",
        b.noise_std,
        fig.map(|f| f.noise_std),
        device,
        k,
        digits,
    );
    let _ = writeln!(out, "</table>");
    let _ = writeln!(
        out,
        "<h3>RMS of the bias after re-alignment (Table {}), {}</h3>",
        tables.1,
        escape(unit)
    );
    table_head(out, &["e_x,RMS", "e_y,RMS", "e_z,RMS"]);
    pair(
        out,
        "before bias average subtraction: ",
        b.bias_rms.before_mean_removal,
        fig.map(|f| f.bias_rms_before_mean_removal),
        device,
        k,
        digits,
    );
    pair(
        out,
        "after bias average subtraction: ",
        b.bias_rms.after_mean_removal,
        fig.map(|f| f.bias_rms_after_mean_removal),
        device,
        k,
        digits,
    );
    row(
        out,
        "sim",
        "before re-alignment: simulated",
        b.bias_rms.before_realignment,
        k,
        digits,
    );
    let _ = writeln!(out, "</table>");
    if let Some(t) = super::calibration_table(b) {
        let _ = writeln!(
            out,
            "<h3>{}</h3>\n<p>{}</p>",
            escape(&t.heading),
            escape(&t.intro)
        );
        table_head(out, &t.columns);
        for (label, v, d) in &t.rows {
            row(out, "sim", label, *v, 1.0, *d);
        }
        let _ = writeln!(out, "</table>");
    } else if let Some(why) = &b.calibration_not_applicable {
        let _ = writeln!(out, "<p>Full calibration: {}</p>", escape(why));
    }
    if let Some(o) = &b.orientation {
        let _ = writeln!(
            out,
            "<h3>Orientation estimation error (Fig. 3.5), degrees, over {} poses with |θ| ≥ 30° (ψ = {} deg)</h3>",
            o.poses_in_ranges, o.psi_deg
        );
        let _ = writeln!(
            out,
            "<table>\n<tr><th class=\"label\"></th><th>elevation φ</th><th>rotation θ</th></tr>"
        );
        if let (Some(e), Some(r)) = (o.elevation_error_deg, o.rotation_error_deg) {
            let _ = writeln!(
                out,
                "<tr class=\"sim\"><td class=\"label\">simulated</td><td>{:.2} .. {:.2}</td><td>{:.2} .. {:.2}</td></tr>",
                e.min, e.max, r.min, r.max
            );
        }
        if let Some((e, r)) = fig.and_then(|f| f.orientation_error_deg) {
            let _ = writeln!(
                out,
                "<tr class=\"thesis\"><td class=\"label\">thesis ({})</td><td>{:.1} .. {:.1}</td><td>{:.1} .. {:.1}</td></tr>",
                escape(device.unwrap_or("")),
                e[0],
                e[1],
                r[0],
                r[1]
            );
        }
        let _ = writeln!(out, "</table>");
    }
}

fn validation(out: &mut String, report: &Report) {
    match &report.validation {
        Some(v) => {
            let _ = writeln!(
                out,
                "<h2>Validation ({} of {} checks pass; run confidence {}, per check {:.6})</h2>",
                v.checks.iter().filter(|c| c.passed()).count(),
                v.checks.len(),
                v.confidence,
                v.per_check_confidence
            );
            let _ = writeln!(
                out,
                "<table class=\"validation\">\n<tr><th class=\"label\">check</th><th>estimate</th><th>truth</th><th>tolerance</th><th>result</th><th class=\"label\">how the truth and tolerance were obtained</th></tr>"
            );
            for c in &v.checks {
                let _ = writeln!(
                    out,
                    "<tr><td class=\"label\">{}</td><td>{:.6e}</td><td>{:.6e}</td><td>{:.3e}</td><td class=\"{}\">{}</td><td class=\"note\">{}</td></tr>",
                    escape(&c.check.to_string()),
                    c.numbers().estimate,
                    c.numbers().truth,
                    c.numbers().tolerance,
                    if c.passed() { "pass" } else { "fail" },
                    if c.passed() { "pass" } else { "FAIL" },
                    escape(&c.note)
                );
            }
            let _ = writeln!(out, "</table>");
        }
        None => {
            let _ = writeln!(
                out,
                "<h2>Validation</h2>\n<p>A recording (no truth in the manifest): benchmark tables only.</p>"
            );
        }
    }
}

/// The SVG of a figure without anything before its root element, so it can be inlined.
fn inline_svg(svg: &str) -> &str {
    svg.find("<svg").map(|i| &svg[i..]).unwrap_or("")
}

/// `report.html` text: the report's tables and checks, and `figures` inline.
pub fn to_html(report: &Report, figures: &[Figure]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n<title>imubench report: {}</title>\n<style>{STYLE}</style>\n</head>\n<body>",
        escape(&report.scenario)
    );
    let _ = writeln!(
        out,
        "<h1>imubench report: {}</h1>",
        escape(&report.scenario)
    );
    if !report.description.is_empty() {
        let _ = writeln!(out, "<p>{}</p>", escape(&report.description));
    }
    let sensors: Vec<&str> = [
        report.accelerometer.as_ref().map(|_| "accelerometer"),
        report.gyroscope.as_ref().map(|_| "gyroscope"),
    ]
    .into_iter()
    .flatten()
    .collect();
    let _ = writeln!(
        out,
        "<p class=\"meta\">Seed {}; imubench {}; report version {}; sensors: {}; {} figures. The same numbers are in <code>report.json</code> and <code>report.md</code>, each figure also in <code>figures/</code>.</p>",
        report.seed,
        escape(&report.imubench_version),
        report.report_version,
        escape(&sensors.join(", ")),
        figures.len()
    );
    let fig = thesis::figures(&report.scenario);
    if let Some(b) = &report.accelerometer {
        sensor(
            &mut out,
            "Accelerometer",
            b,
            fig.as_ref().filter(|f| f.table_unit == "milli-g"),
        );
    }
    if let Some(b) = &report.gyroscope {
        sensor(
            &mut out,
            "Gyroscope",
            b,
            fig.as_ref().filter(|f| f.table_unit == "deg/s"),
        );
    }
    validation(&mut out, report);
    if !figures.is_empty() {
        let _ = writeln!(out, "<h2>Figures</h2>");
    }
    for f in figures {
        let _ = writeln!(
            out,
            "<figure id=\"{}\">\n{}\n<figcaption>{} (<code>figures/{}.svg</code>)</figcaption>\n</figure>",
            escape(&f.name),
            inline_svg(&f.svg).trim_end(),
            escape(&f.caption),
            escape(&f.name)
        );
    }
    let _ = writeln!(out, "</body>\n</html>");
    out
}
