//! `imubench analyze DIR`, `imubench run SCENARIO` and `imubench validate SCENARIO...`.

use super::generate::{SimArgs, load, prepare};
use super::{CmdResult, Failure};
use crate::dataset::{atomic, read};
use crate::pipeline;
use crate::report::{self, Report, figures, html, markdown};
use crate::validate::DEFAULT_CONFIDENCE;
use clap::Args;
use std::path::{Path, PathBuf};

/// `imubench analyze` arguments.
#[derive(Debug, Clone, Args)]
pub struct AnalyzeArgs {
    /// A dataset directory (manifest.json and accel.csv / gyro.csv).
    pub dir: PathBuf,
    /// Confidence of the whole run's validation (Sidak-corrected per check).
    #[arg(long, default_value_t = DEFAULT_CONFIDENCE)]
    pub confidence: f64,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
    /// Print every validation check, not only the failed ones.
    #[arg(long)]
    pub verbose: bool,
}

/// `imubench run` arguments.
#[derive(Debug, Clone, Args)]
pub struct RunArgs {
    #[command(flatten)]
    /// The simulation flags.
    pub sim: SimArgs,
    /// Confidence of the whole run's validation (Sidak-corrected per check).
    #[arg(long, default_value_t = DEFAULT_CONFIDENCE)]
    pub confidence: f64,
    /// Print every validation check, not only the failed ones.
    #[arg(long)]
    pub verbose: bool,
}

/// `imubench validate` arguments.
#[derive(Debug, Clone, Args)]
pub struct ValidateArgs {
    /// Scenario files or preset names.
    #[arg(required = true)]
    pub scenarios: Vec<String>,
    /// Confidence of each scenario's validation (Sidak-corrected per check).
    #[arg(long, default_value_t = DEFAULT_CONFIDENCE)]
    pub confidence: f64,
    /// Override a field of every scenario (as in `generate`).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub sets: Vec<String>,
    /// Override the seed of every scenario.
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
}

fn check_confidence(c: f64) -> anyhow::Result<()> {
    if !(c > 0.0 && c < 1.0) {
        anyhow::bail!("--confidence {c}: must lie strictly between 0 and 1");
    }
    Ok(())
}

/// Writes `dir/figures/` as a whole: staged beside it, then renamed over the old one.
fn write_figures(dir: &Path, figs: &[figures::Figure]) -> anyhow::Result<()> {
    let staged = atomic::StagedDir::new(&dir.join("figures"))?;
    for f in figs {
        let path = staged.path().join(format!("{}.svg", f.name));
        std::fs::write(&path, &f.svg).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    }
    staged.commit()?;
    Ok(())
}

/// Benchmarks a dataset directory and (re)writes its report files: `report.json`,
/// `report.md`, `figures/*.svg` and `report.html` (never the dataset's own files).
pub fn analyze_dir(dir: &Path, confidence: f64) -> anyhow::Result<Report> {
    let ds = read::read_dataset(dir)?;
    let report = crate::analysis::analyze(&ds, confidence)?;
    atomic::write_file(&dir.join("report.json"), &report::to_json(&report))?;
    atomic::write_file(
        &dir.join("report.md"),
        markdown::to_markdown(&report).as_bytes(),
    )?;
    let figs = figures::figures(&report, ds.manifest.truth.as_ref());
    write_figures(dir, &figs)?;
    atomic::write_file(
        &dir.join("report.html"),
        html::to_html(&report, &figs).as_bytes(),
    )?;
    // Kalibr's IMU file, where a sensor holds ten minutes of one static stretch.
    if let Some(yaml) = report::imu_yaml(&report, ds.scenario.gravity_mps2) {
        atomic::write_file(&dir.join("imu.yaml"), yaml.as_bytes())?;
    }
    Ok(report)
}

fn outcome(report: &Report) -> CmdResult {
    match &report.validation {
        Some(v) if !v.passed() => {
            for c in v.checks.iter().filter(|c| !c.passed()) {
                eprintln!(
                    "check failed: {}: estimate {:.6e}, truth {:.6e}, tolerance {:.3e}",
                    c.check,
                    c.numbers().estimate,
                    c.numbers().truth,
                    c.numbers().tolerance
                );
            }
            Err(Failure::Checks)
        }
        _ => Ok(()),
    }
}

/// `imubench analyze`.
pub fn analyze(args: &AnalyzeArgs) -> CmdResult {
    check_confidence(args.confidence)?;
    let report = analyze_dir(&args.dir, args.confidence)?;
    if !args.quiet {
        print!("{}", markdown::to_text(&report, args.verbose));
    }
    outcome(&report)
}

/// `imubench run`.
pub fn run(args: &RunArgs) -> CmdResult {
    check_confidence(args.confidence)?;
    let (loaded, dest) = prepare(&args.sim)?;
    // Dataset and reports are staged together, so the directory appears complete or not at all.
    let staged = atomic::StagedDir::new(&dest)?;
    let bar = super::progress::rows(loaded.scenario.total_samples(), args.sim.quiet);
    pipeline::write_into_with_progress(
        &loaded,
        staged.path(),
        &super::progress::rows_callback(&bar),
    )?;
    bar.finish_and_clear();
    let report = analyze_dir(staged.path(), args.confidence)?;
    staged.commit()?;
    if !args.sim.quiet {
        print!("{}", markdown::to_text(&report, args.verbose));
        println!("wrote {}", dest.display());
    }
    outcome(&report)
}

/// `imubench validate`: one line per check, exit 0 if all pass.
pub fn validate(args: &ValidateArgs) -> CmdResult {
    check_confidence(args.confidence)?;
    let (mut passed, mut total) = (0usize, 0usize);
    for name in &args.scenarios {
        let sim = SimArgs {
            scenario: name.clone(),
            out: None,
            seed: args.seed,
            sets: args.sets.clone(),
            ideal: false,
            force: true,
            allow_large: false,
            max_samples: super::generate::DEFAULT_MAX_SAMPLES,
            quiet: true,
            euroc: false,
        };
        let loaded = load(&sim)?;
        let tmp = std::env::temp_dir().join(format!(
            "imubench-validate-{}-{}",
            std::process::id(),
            loaded.scenario.name
        ));
        let _ = std::fs::remove_dir_all(&tmp);
        pipeline::write_dataset(&loaded, &tmp)?;
        let result = read::read_dataset(&tmp)
            .map_err(anyhow::Error::from)
            .and_then(|ds| {
                crate::analysis::analyze(&ds, args.confidence).map_err(anyhow::Error::from)
            });
        let _ = std::fs::remove_dir_all(&tmp);
        let report = result?;
        for c in report.validation.iter().flat_map(|v| v.checks.iter()) {
            println!(
                "{} {}: {} estimate {:.6e} truth {:.6e} tolerance {:.3e}",
                if c.passed() { "pass" } else { "FAIL" },
                loaded.scenario.name,
                c.check,
                c.numbers().estimate,
                c.numbers().truth,
                c.numbers().tolerance
            );
            passed += c.passed() as usize;
            total += 1;
        }
    }
    println!("{passed} of {total} checks pass");
    if passed < total {
        Err(Failure::Checks)
    } else {
        Ok(())
    }
}
