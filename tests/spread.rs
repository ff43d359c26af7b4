//! Calibration of the check families over seeds: the spread of `(estimate - truth) /
//! tolerance` (a check whose tolerance is `z(p) sd` of a normal estimate shows `1 / z(p)`,
//! about 0.25-0.3 at the Sidak-split 99%), the fraction of seeds on which a family fails
//! (false alarms), and the power of the Eq. 3.1 noise check against a 5% wrong noise.
//!
//! The full measurement is `#[ignore]`d:
//! `cargo test --release --test main spread::family_spread_over_seeds -- --ignored --nocapture`
//! (`SPREAD_SEEDS`, default 40; `SPREAD_PRESETS`, comma-separated). The always-on test
//! runs a few seeds of one preset.

use crate::common::*;
use imubench::analysis;
use imubench::pipeline::simulate_in_memory;
use imubench::validate::{Check, Part};
use std::collections::BTreeMap;

/// A check's family: its name without the axis, element or averaging time it is on.
fn family(check: &Check) -> String {
    check.check.with(Part::Whole).to_string()
}

/// Per family over all seeds: normalised errors, and the seeds on which it failed.
#[derive(Default)]
struct FamilyStats {
    normalised: Vec<f64>,
    failed_seeds: usize,
    noise_5pct_failed_seeds: usize,
}

/// Runs `preset` at `seeds` seeds (trial k at seed `base + k`); also re-validates each
/// with the truth's white noise 5% too high, counting the seeds where Eq. 3.1 fails.
fn measure(preset: &str, seeds: u64) -> (BTreeMap<String, FamilyStats>, u64) {
    let text = self::preset(preset);
    let mut stats: BTreeMap<String, FamilyStats> = BTreeMap::new();
    let mut whole_run_fails = 0;
    for k in 0..seeds {
        let mut loaded = load(&text, &[]);
        loaded.scenario.seed = loaded.scenario.seed.wrapping_add(1000 + k);
        let mut ds = simulate_in_memory(&loaded);
        let a = analysis::analyze(&ds, 0.99).unwrap();
        let v = a.validation.expect("a synthetic dataset validates");
        whole_run_fails += u64::from(!v.passed());
        let mut failed_here: BTreeMap<String, bool> = BTreeMap::new();
        for c in &v.checks {
            let Some(m) = c.measured else { continue };
            let f = stats.entry(family(c)).or_default();
            if m.tolerance > 0.0 {
                f.normalised.push((m.estimate - m.truth) / m.tolerance);
            }
            *failed_here.entry(family(c)).or_default() |= c.failed();
        }
        for (fam, failed) in failed_here {
            stats.get_mut(&fam).unwrap().failed_seeds += usize::from(failed);
        }
        // Power: the manifest's noise 5% above the simulated one.
        for t in ds.manifest.truth.as_mut().unwrap().values_mut() {
            t.noise_std = t.noise_std.map(|s| 1.05 * s);
        }
        let a = analysis::analyze(&ds, 0.99).unwrap();
        let mut noise_failed: BTreeMap<String, bool> = BTreeMap::new();
        for c in &a.validation.unwrap().checks {
            if c.check.to_string().contains(".noise_std.") {
                *noise_failed.entry(family(c)).or_default() |= c.failed();
            }
        }
        for (fam, failed) in noise_failed {
            stats.get_mut(&fam).unwrap().noise_5pct_failed_seeds += usize::from(failed);
        }
    }
    (stats, whole_run_fails)
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (mean, var.sqrt())
}

fn print_table(preset: &str, seeds: u64, stats: &BTreeMap<String, FamilyStats>, fails: u64) {
    println!("## {preset}: {seeds} seeds, {fails} whole-run failures");
    println!("family | mean | sd | seeds failed | seeds failed at noise x1.05");
    for (fam, f) in stats {
        let (mean, sd) = mean_sd(&f.normalised);
        let power = if fam.ends_with("noise_std") {
            format!("{}", f.noise_5pct_failed_seeds)
        } else {
            "-".into()
        };
        println!(
            "{fam} | {mean:+.3} | {sd:.3} | {} | {power}",
            f.failed_seeds
        );
    }
}

#[test]
#[ignore]
fn family_spread_over_seeds() {
    let seeds: u64 = std::env::var("SPREAD_SEEDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(40);
    let presets = std::env::var("SPREAD_PRESETS").unwrap_or_else(|_| {
        "thesis-iphone4-accel,thesis-n97-accel,thesis-iphone4-gyro,every-term".into()
    });
    for preset in presets.split(',') {
        let t = std::time::Instant::now();
        let (stats, fails) = measure(preset, seeds);
        print_table(preset, seeds, &stats, fails);
        println!("({:.1} s)\n", t.elapsed().as_secs_f64());
    }
}

/// A few seeds of the iPhone 4 accelerometer: every family's errors stay inside their
/// tolerance on average spread (size), the bias RMS family is not wider than it needs
/// (its errors reach a fair share of the tolerance) and a 5% wrong noise is caught.
#[test]
fn a_few_seeds_show_calibrated_families() {
    let (stats, _) = measure("thesis-iphone4-accel", 4);
    for (fam, f) in &stats {
        let max = f.normalised.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        assert!(max <= 1.0, "{fam}: |error| reached {max} of its tolerance");
    }
    let bias_rms = &stats["accelerometer.bias_rms.after_mean_removal"];
    let (_, sd) = mean_sd(&bias_rms.normalised);
    assert!(sd > 0.12, "bias RMS spread {sd}: wider than its statistics");
    let noise = &stats["accelerometer.noise_std"];
    assert_eq!(noise.noise_5pct_failed_seeds, 4, "a 5% wrong noise passed");
}
