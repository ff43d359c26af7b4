//! `report.md`: the thesis' tables with the simulated values (and, for the thesis presets,
//! the published ones beside them).

use super::Report;
use super::thesis::{self, ThesisFigures};
use crate::estimate::benchmark::Benchmark;
use std::fmt::Write;

fn row(out: &mut String, label: &str, v: [f64; 3], k: f64, digits: usize) {
    let _ = writeln!(
        out,
        "| {label} | {:.d$} | {:.d$} | {:.d$} |",
        v[0] * k,
        v[1] * k,
        v[2] * k,
        d = digits
    );
}

/// A simulated row (scaled by `k` into the table unit) and, for a thesis preset, the
/// published row beside it.
fn pair(
    out: &mut String,
    prefix: &str,
    simulated: [f64; 3],
    published: Option<[f64; 3]>,
    device: Option<&str>,
    k: f64,
    digits: usize,
) {
    row(out, &format!("{prefix}simulated"), simulated, k, digits);
    if let (Some(v), Some(d)) = (published, device) {
        row(out, &format!("{prefix}thesis ({d})"), v, 1.0, digits);
    }
}

fn sensor(out: &mut String, title: &str, b: &Benchmark, fig: Option<&ThesisFigures>) {
    let (unit, k, digits) = if b.kind == crate::scenario::SensorKind::Accelerometer {
        ("milli-g", 1e3, 2)
    } else {
        ("deg/s", 1.0, 3)
    };
    let _ = writeln!(out, "## {title}\n");
    match (&b.misalignment_quat, &b.misalignment_not_applicable) {
        (Some(q), _) => {
            let _ = writeln!(
                out,
                "Misalignment (Horn, estimate of R_SA): {:.4} deg, quaternion [w, x, y, z] = [{:.6}, {:.6}, {:.6}, {:.6}]\n",
                b.misalignment_angle_deg.unwrap_or(0.0),
                q[0],
                q[1],
                q[2],
                q[3]
            );
        }
        (None, Some(why)) => {
            let _ = writeln!(out, "Misalignment: {why}\n");
        }
        _ => {}
    }
    if b.segments_not_steady > 0 {
        let _ = writeln!(
            out,
            "{} steady segments benchmarked; {} left out because their true input varies inside the window.\n",
            b.segments, b.segments_not_steady
        );
    }
    let table = if b.kind == crate::scenario::SensorKind::Accelerometer {
        ("3.1", "3.2")
    } else {
        ("3.3", "3.4")
    };
    let _ = writeln!(
        out,
        "### Noise standard deviation (Table {}), {unit}\n",
        table.0
    );
    let _ = writeln!(
        out,
        "| | sigma_x | sigma_y | sigma_z |\n| --- | --- | --- | --- |"
    );
    let device = fig.map(|f| f.device);
    let thesis = |v: fn(&ThesisFigures) -> [f64; 3]| fig.map(v);
    pair(
        out,
        "",
        b.noise_std,
        thesis(|f| f.noise_std),
        device,
        k,
        digits,
    );
    if let Some(q) = b.expected_quantization_std {
        let _ = writeln!(
            out,
            "\nExpected quantization noise LSB/sqrt(12): {:.4} {unit}",
            q * k
        );
    }
    let _ = writeln!(
        out,
        "\n### RMS of the bias after re-alignment (Table {}), {unit}\n",
        table.1
    );
    let _ = writeln!(
        out,
        "| | e_x,RMS | e_y,RMS | e_z,RMS |\n| --- | --- | --- | --- |"
    );
    pair(
        out,
        "before bias average subtraction: ",
        b.bias_rms.before_mean_removal,
        thesis(|f| f.bias_rms_before_mean_removal),
        device,
        k,
        digits,
    );
    pair(
        out,
        "after bias average subtraction: ",
        b.bias_rms.after_mean_removal,
        thesis(|f| f.bias_rms_after_mean_removal),
        device,
        k,
        digits,
    );
    row(
        out,
        "before re-alignment: simulated",
        b.bias_rms.before_realignment,
        k,
        digits,
    );
    if let Some(r) = b.realignment_ratio {
        let _ = writeln!(out, "\nBias RMS before re-alignment / after: {r:.1} times");
    }
    let _ = writeln!(
        out,
        "Largest |bias| of a segment: {:.2} {unit}",
        b.max_abs_bias * k
    );
    let c = b.bias_axis_correlation;
    let fmt = |v: Option<f64>| v.map(|x| format!("{x:.3}")).unwrap_or_else(|| "n/a".into());
    let _ = writeln!(
        out,
        "Bias correlation between axes: xy {}, xz {}, yz {}\n",
        fmt(c[0]),
        fmt(c[1]),
        fmt(c[2])
    );
    if let Some(t) = super::calibration_table(b) {
        let _ = writeln!(out, "### {}\n\n{}\n", t.heading, t.intro);
        let _ = writeln!(
            out,
            "| | {} | {} | {} |\n| --- | --- | --- | --- |",
            t.columns[0], t.columns[1], t.columns[2]
        );
        for (label, v, d) in &t.rows {
            row(out, label, *v, 1.0, *d);
        }
        let _ = writeln!(out);
    } else if let Some(why) = &b.calibration_not_applicable {
        let _ = writeln!(out, "Full calibration: {why}\n");
    }
    if let Some(o) = &b.orientation {
        let _ = writeln!(
            out,
            "### Orientation estimation error (Fig. 3.5), degrees, over {} poses with |theta| >= 30 deg (psi = {} deg)\n",
            o.poses_in_ranges, o.psi_deg
        );
        let _ = writeln!(
            out,
            "| | elevation phi | rotation theta |\n| --- | --- | --- |"
        );
        if let (Some(e), Some(r)) = (o.elevation_error_deg, o.rotation_error_deg) {
            let _ = writeln!(
                out,
                "| simulated | {:.2} .. {:.2} | {:.2} .. {:.2} |",
                e.min, e.max, r.min, r.max
            );
        }
        if let Some((e, r)) = fig.and_then(|f| f.orientation_error_deg) {
            let _ = writeln!(
                out,
                "| thesis | {:.1} .. {:.1} | {:.1} .. {:.1} |",
                e[0], e[1], r[0], r[1]
            );
        }
        let _ = writeln!(out);
    }
}

/// The gyroscope-only attitude drift on the static stretch (`gyroscope.dead_reckoning`).
fn dead_reckoning(out: &mut String, dr: &crate::estimate::dead_reckoning::DeadReckoning) {
    let _ = writeln!(
        out,
        "## Dead reckoning (gyroscope only, segment {}, {:.1} s at {} Hz)\n\nAttitude error of the integrated gyroscope ({}), and the accelerometer's tilt error over the second before each time.\n\n| t (s) | error angle (deg) | heading (deg) | tilt (deg) | accelerometer tilt (deg) |\n| --- | --- | --- | --- | --- |",
        dr.segment, dr.duration_s, dr.rate_hz, dr.scheme
    );
    for h in &dr.horizons {
        let _ = writeln!(
            out,
            "| {:.1} | {:.4} | {:.4} | {:.4} | {} |",
            h.t_s,
            h.angle_deg,
            h.heading_deg,
            h.tilt_deg,
            h.accel_tilt_deg
                .map_or("-".to_string(), |t| format!("{t:.4}"))
        );
    }
    let _ = writeln!(out);
}

/// `report.md` text.
pub fn to_markdown(report: &Report) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "# imubench report: {}\n", report.scenario);
    if !report.description.is_empty() {
        let _ = writeln!(out, "{}\n", report.description);
    }
    let _ = writeln!(
        out,
        "Seed {}; imubench {}.\n",
        report.seed, report.imubench_version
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
    if let Some(dr) = report
        .gyroscope
        .as_ref()
        .and_then(|b| b.dead_reckoning.as_ref())
    {
        dead_reckoning(&mut out, dr);
    }
    for why in &report.not_applicable {
        let _ = writeln!(out, "Not applicable: {why}\n");
    }
    match &report.validation {
        Some(v) => {
            let _ = writeln!(
                out,
                "## Validation ({} of {} checks pass; run confidence {}, per check {:.6})\n",
                v.checks.iter().filter(|c| c.passed()).count(),
                v.checks.len(),
                v.confidence,
                v.per_check_confidence
            );
            let _ = writeln!(
                out,
                "| check | estimate | truth | tolerance | pass |\n| --- | --- | --- | --- | --- |"
            );
            for c in &v.checks {
                let _ = writeln!(
                    out,
                    "| {} | {:.6e} | {:.6e} | {:.3e} | {} |",
                    c.check,
                    c.numbers().estimate,
                    c.numbers().truth,
                    c.numbers().tolerance,
                    if c.passed() { "pass" } else { "FAIL" }
                );
            }
        }
        None => {
            let _ = writeln!(
                out,
                "## Validation\n\nA recording (no truth in the manifest): benchmark tables only."
            );
        }
    }
    out
}
