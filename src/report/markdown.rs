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
/// (without the validation notes, which are in `report.md` and `report.html`).
pub fn to_text(report: &Report) -> String {
    let title = format!("imubench report: {}", report.scenario);
    let title = format!("{title}\n{}", "#".repeat(title.chars().count()));
    preamble(report, title) + &table::to_text(&sections::sections(report))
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
