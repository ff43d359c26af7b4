//! `report.md`: the thesis' tables with the simulated values (and, for the thesis presets,
//! the published ones beside them), from the one table model ([`super::sections`]).

use super::Report;
use super::{sections, table};
use std::fmt::Write;

/// `report.md` text.
pub fn to_markdown(report: &Report) -> String {
    let title = format!("# imubench report: {}", report.scenario);
    preamble(report, title) + &table::to_markdown(&sections::sections(report))
}

/// The report for a terminal: the same tables as `report.md`, as aligned plain text
/// (without the validation notes, which are in `report.md` and `report.html`). Unless
/// `verbose`, the validation table keeps only its failed rows; the text always ends with
/// one closing line `N of M checks pass` where the dataset has truth.
pub fn to_text(report: &Report, verbose: bool) -> String {
    let title = format!("imubench report: {}", report.scenario);
    let title = format!("{title}\n{}", "#".repeat(title.chars().count()));
    let mut secs = sections::sections(report);
    if !verbose {
        for s in &mut secs {
            for t in s.tables.iter_mut().filter(|t| t.name == "validation") {
                t.rows
                    .retain(|r| r.cells.iter().any(|c| c.verdict == table::Verdict::Fail));
                t.title = "Failed checks (--verbose prints every check)".into();
            }
            s.tables
                .retain(|t| !(t.name == "validation" && t.rows.is_empty()));
        }
    }
    let mut out = preamble(report, title) + &table::to_text(&secs);
    if let Some(line) = closing_line(report) {
        let _ = writeln!(out, "{line}");
    }
    out
}

/// `N of M checks pass`, where the dataset has truth.
pub fn closing_line(report: &Report) -> Option<String> {
    report.validation.as_ref().map(|v| {
        let passed = v.checks.iter().filter(|c| c.passed()).count();
        format!("{passed} of {} checks pass", v.checks.len())
    })
}

/// The title, the scenario's description and the seed line, each followed by a blank line.
fn preamble(report: &Report, title: String) -> String {
    let mut out = title + "\n\n";
    if !report.description.is_empty() {
        let _ = writeln!(out, "{}\n", report.description);
    }
    let _ = writeln!(
        out,
        "Seed {}; imubench {}.\n",
        report.seed, report.imubench_version
    );
    out
}
