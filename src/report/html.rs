//! `report.html`: one self-contained page (no scripts, nothing loaded by URL; the style
//! sheet is inline and every figure an inline `<svg>` element) with the scenario summary,
//! the thesis-style tables (the published values beside the simulated ones for the thesis
//! presets), the validation checks and the figures. The page is also well-formed XML.

use super::Report;
use super::figures::Figure;
use super::{sections, table};
use crate::xml::escape;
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
th.note { text-align: left; }
td.note { text-align: left; font-size: 0.8em; color: #555; max-width: 520px; }
p.meta { color: #555; }
figure { margin: 1.4em 0; }
figure svg { max-width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #444; max-width: 1320px; }
p.summary { font-size: 1.15em; padding: 6px 10px; border-left: 5px solid #0a6b2b; background: #f3faf5; }
p.summary.fail { border-left-color: #b00020; background: #fdf3f4; }
nav.toc { font-size: 0.95em; }
ul.left-out { color: #555; }
td.note details summary { cursor: pointer; color: #336; }
code { background: #f4f4f4; padding: 0 3px; }
";

/// The SVG of a figure without anything before its root element, so it can be inlined.
fn inline_svg(svg: &str) -> &str {
    svg.find("<svg").map(|i| &svg[i..]).unwrap_or("")
}

/// The validation summary at the top of the page: how many checks pass, and each failed
/// one with its numbers.
fn summary(out: &mut String, report: &Report) {
    let Some(v) = &report.validation else {
        return;
    };
    let failed: Vec<_> = v.checks.iter().filter(|c| !c.passed()).collect();
    let _ = writeln!(
        out,
        "<p class=\"summary {}\"><b>{}</b> (run confidence {}; every check with its notes is at the <a href=\"#checks\">end of the page</a>).</p>",
        if failed.is_empty() { "pass" } else { "fail" },
        escape(&super::markdown::closing_line(report).unwrap_or_default()),
        v.confidence
    );
    if !failed.is_empty() {
        let _ = writeln!(out, "<ul class=\"failures\">");
        for c in failed {
            let n = c.numbers();
            let _ = writeln!(
                out,
                "<li>FAIL <code>{}</code>: estimate {:.6e}, converged value {:.6e}, tolerance {:.3e}</li>",
                escape(&c.check.to_string()),
                n.estimate,
                n.truth,
                n.tolerance
            );
        }
        let _ = writeln!(out, "</ul>");
    }
}

/// `report.html` text: a summary of the checks, a table of contents, the report's
/// tables, `figures` inline (with a line for each figure the data cannot show), then
/// every check, its notes folded. `rig` says why figures were left out
/// ([`super::figures::left_out`]).
pub fn to_html(report: &Report, figures: &[Figure], rig: super::figures::Rig) -> String {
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
    let all = sections::sections(report);
    let (checks, tables): (Vec<_>, Vec<_>) = all
        .into_iter()
        .partition(|s| s.tables.iter().any(|t| t.name == "validation"));
    summary(&mut out, report);
    // Table of contents: the tables' sections, the figures, the full check table.
    let _ = writeln!(out, "<nav class=\"toc\"><b>Contents</b><ol>");
    for (i, sec) in tables.iter().enumerate() {
        let _ = writeln!(out, "<li><a href=\"#s{i}\">{}</a></li>", escape(&sec.title));
    }
    if !figures.is_empty() {
        let _ = writeln!(out, "<li><a href=\"#figures\">Figures</a><ol>");
        for f in figures {
            let _ = writeln!(
                out,
                "<li><a href=\"#{}\">{}</a></li>",
                escape(&f.name),
                escape(&f.name)
            );
        }
        let _ = writeln!(out, "</ol></li>");
    }
    if !checks.is_empty() {
        let _ = writeln!(
            out,
            "<li><a href=\"#checks\">Every validation check</a></li>"
        );
    }
    let _ = writeln!(out, "</ol></nav>");
    for (i, sec) in tables.iter().enumerate() {
        let _ = writeln!(out, "<div id=\"s{i}\">");
        out.push_str(&table::to_html(std::slice::from_ref(sec)));
        let _ = writeln!(out, "</div>");
    }
    let left_out = super::figures::left_out(report, rig);
    if !figures.is_empty() || !left_out.is_empty() {
        let _ = writeln!(out, "<h2 id=\"figures\">Figures</h2>");
    }
    if !left_out.is_empty() {
        let _ = writeln!(out, "<ul class=\"left-out\">");
        for l in &left_out {
            let _ = writeln!(out, "<li>{}</li>", escape(l));
        }
        let _ = writeln!(out, "</ul>");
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
    if !checks.is_empty() {
        let _ = writeln!(out, "<div id=\"checks\">");
        out.push_str(&table::to_html(&checks));
        let _ = writeln!(out, "</div>");
    }
    let _ = writeln!(out, "</body>\n</html>");
    out
}
