//! `imubench score DATASET ESTIMATE.json`: an external estimate against the dataset's truth.

use super::{CmdResult, Failure};
use crate::dataset::read;
use crate::score::{self, Tally};
use crate::validate::DEFAULT_CONFIDENCE;
use clap::{Args, ValueEnum};
use std::path::PathBuf;

/// Output format of `imubench score`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// One line per check.
    Text,
    /// The checks as JSON.
    Json,
    /// JUnit XML (alone on stdout), one test case per check.
    Junit,
}

/// `imubench score` arguments.
#[derive(Debug, Clone, Args)]
pub struct ScoreArgs {
    /// A dataset directory with truth (manifest.json and accel.csv / gyro.csv).
    pub dataset: PathBuf,
    /// The estimate file (JSON; see docs/score.md).
    pub estimate: PathBuf,
    /// Confidence of the whole run (Sidak-corrected per check made).
    #[arg(long, default_value_t = DEFAULT_CONFIDENCE)]
    pub confidence: f64,
    /// Output format on stdout.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Checks (names or prefixes at a dot, comma-separated, e.g.
    /// `accelerometer.misalignment,accelerometer.noise_std`) of which at least one check
    /// must be made; exit 1 otherwise.
    #[arg(long, value_delimiter = ',', value_parser = clap::builder::NonEmptyStringValueParser::new())]
    pub require: Vec<String>,
    /// Exit 1 when fewer checks are made.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub min_checks: usize,
    /// Accept an estimate that makes no check (exit 0 when nothing fails).
    #[arg(long)]
    pub allow_empty: bool,
}

/// `imubench score`: exit 0 when no check fails and the estimate meets the gate (a check
/// made, `--require`, `--min-checks`, no unknown top-level key), 1 otherwise, 2 on bad
/// input.
pub fn run(args: &ScoreArgs) -> CmdResult {
    if !(args.confidence > 0.0 && args.confidence < 1.0) {
        return Err(Failure::Input(anyhow::anyhow!(
            "--confidence {}: must lie strictly between 0 and 1",
            crate::sweep::selftest::number(args.confidence)
        )));
    }
    let text = read::read_small_text(&args.estimate, read::MAX_JSON_BYTES)?;
    let estimate = score::parse_estimate(&text)
        .map_err(|e| anyhow::anyhow!("{}: not a valid estimate: {e}", args.estimate.display()))?;
    let ds = read::read_dataset(&args.dataset)?;
    let card = score::score(&ds, &estimate, args.confidence)
        .map_err(|e| anyhow::anyhow!("{}: {e}", args.dataset.display()))?;
    let out = match args.format {
        Format::Text => card.to_text(),
        Format::Json => card.to_json(),
        Format::Junit => card.to_junit(&format!(
            "imubench score {}",
            args.dataset
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| args.dataset.display().to_string())
        )),
    };
    print!("{out}");
    let (pass, fail, skip) = (
        card.count(Tally::Pass),
        card.count(Tally::Fail),
        card.count(Tally::Skipped),
    );
    eprintln!(
        "score: {} checks made: {pass} passed, {fail} failed; {skip} skipped ({})",
        pass + fail,
        card.confidence_statement()
    );
    let gate = score::Gate {
        require: args.require.clone(),
        min_checks: args.min_checks,
        allow_empty: args.allow_empty,
    };
    let problems = gate.problems(&card, &estimate);
    for p in &problems {
        eprintln!("score: FAIL {}: {p}", args.estimate.display());
    }
    if card.passed() && problems.is_empty() {
        Ok(())
    } else {
        Err(Failure::Checks)
    }
}
