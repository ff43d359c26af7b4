//! Progress bars on stderr for long commands: drawn only when stderr is a terminal and
//! `--quiet` is not given, so scripts, pipes and the test suite never see them.

use crate::scenario::SensorKind;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressFinish, ProgressStyle};
use std::io::IsTerminal;

/// A bar over `total` steps drawn with `template`, showing `message` until the caller
/// changes it; hidden when `quiet` or stderr is not a terminal.
fn bar(total: u64, quiet: bool, template: &str, message: &'static str) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    // Cleared also when dropped on an error path, so the error message stands alone.
    let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr())
        .with_finish(ProgressFinish::AndClear);
    let style = ProgressStyle::with_template(template)
        .map(|s| s.progress_chars("=> "))
        .unwrap_or_else(|_| ProgressStyle::default_bar());
    bar.set_style(style);
    bar.set_message(message);
    bar
}

/// A bar over `total` sample rows; hidden when `quiet` or stderr is not a terminal.
pub fn rows(total: u64, quiet: bool) -> ProgressBar {
    bar(
        total,
        quiet,
        "{msg:>13} [{wide_bar}] {human_pos}/{human_len} rows, eta {eta}",
        "simulating",
    )
}

/// The callback the dataset writer takes, updating `bar`.
pub fn rows_callback(bar: &ProgressBar) -> impl Fn(SensorKind, u64) + Sync + '_ {
    move |kind, done| {
        bar.set_message(kind.key());
        // The scenario's count is an upper estimate; never show more than it.
        bar.set_position(done.min(bar.length().unwrap_or(done)));
    }
}

/// A bar over `total` sweep units (setting x trial); hidden when `quiet` or stderr is not
/// a terminal.
pub fn trials(total: u64, quiet: bool) -> ProgressBar {
    bar(
        total,
        quiet,
        "{msg:>8} [{wide_bar}] {human_pos}/{human_len} trials, eta {eta}",
        "sweeping",
    )
}
