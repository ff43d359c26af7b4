//! The accelerometer's Horn misalignment on every-term, whose drift (random walk, bias
//! instability) is shared by the poses: its angle against the predicted spread over
//! seeds. A correct tolerance `sqrt(chi2_3(p) lambda_max(C))` makes
//! `(angle / sqrt(lambda_max))^2` at most a chi-square of 3 degrees of freedom, so its mean
//! over seeds is at most `tr(C) / lambda_max <= 3`; with the drift counted as independent
//! between poses the mean was far above that and 3 of 200 selftest trials failed.
//!
//! The full measurement is `#[ignore]`d:
//! `cargo test --release --test main misalignment_spread::every_term_over_seeds -- --ignored --nocapture`
//! (`MISALIGNMENT_SEEDS`, default 100).

use crate::common::*;
use imubench::analysis;
use imubench::pipeline::simulate_in_memory;
use imubench::scenario::SensorKind;
use imubench::validate::{Check, chi2_3_quantile};

const CHECK: &str = "accelerometer.misalignment";

fn misalignment(checks: &[Check]) -> &Check {
    checks
        .iter()
        .find(|c| c.check.to_string() == CHECK)
        .expect("every-term makes the accelerometer's Horn misalignment check")
}

/// Per seed: the angle over the predicted `sqrt(lambda_max)`, and whether the check
/// passed with the correct truth and with the truth rotated by twice the tolerance.
fn measure(seeds: u64) -> Vec<(f64, bool, bool)> {
    let text = preset("every-term");
    (0..seeds)
        .map(|k| {
            let mut loaded = load(&text, &[]);
            loaded.scenario.seed = loaded.scenario.seed.wrapping_add(5000 + k);
            let mut ds = simulate_in_memory(&loaded);
            let v = analysis::analyze(&ds, 0.99).unwrap().validation.unwrap();
            let c = misalignment(&v.checks);
            let m = c.measured.unwrap();
            let sqrt_chi2 = chi2_3_quantile(v.per_check_confidence).sqrt();
            let normalised = m.estimate / (m.tolerance / sqrt_chi2);
            // Power: the manifest's misalignment turned by 2 tolerances about x.
            let t = ds
                .manifest
                .truth
                .as_mut()
                .unwrap()
                .get_mut(&SensorKind::Accelerometer)
                .unwrap();
            let [w, x, y, z] = t.misalignment_quat;
            let q =
                nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
            let turn = nalgebra::UnitQuaternion::from_scaled_axis(nalgebra::Vector3::new(
                (2.0 * m.tolerance).to_radians(),
                0.0,
                0.0,
            ));
            let moved = turn * q;
            t.misalignment_quat = [moved.w, moved.i, moved.j, moved.k];
            let wrong = analysis::analyze(&ds, 0.99).unwrap().validation.unwrap();
            (
                normalised,
                c.passed(),
                !misalignment(&wrong.checks).passed(),
            )
        })
        .collect()
}

#[test]
#[ignore = "Monte Carlo over 100 seeds of every-term: about two minutes"]
fn every_term_over_seeds() {
    let seeds: u64 = std::env::var("MISALIGNMENT_SEEDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(100);
    let r = measure(seeds);
    let n = r.len() as f64;
    let mean_sq = r.iter().map(|(x, _, _)| x * x).sum::<f64>() / n;
    let max = r.iter().fold(0.0f64, |a, (x, _, _)| a.max(*x));
    let failed = r.iter().filter(|(_, p, _)| !p).count();
    let caught = r.iter().filter(|(_, _, c)| *c).count();
    println!(
        "{CHECK} over {seeds} seeds: mean (angle / sd)^2 {mean_sq:.2} (at most 3), max angle / sd {max:.2}, {failed} failed, wrong truth (2 tolerances) caught on {caught}"
    );
    // The mean of a chi2_3-bounded quantity over 100 seeds: 3 + 4 sd of it (sqrt(6 / n)).
    assert!(
        mean_sq < 3.0 + 4.0 * (6.0 / n).sqrt(),
        "spread {mean_sq} above the prediction"
    );
    assert_eq!(failed, 0, "a correct run failed");
    assert_eq!(caught, r.len(), "a truth 2 tolerances off passed");
}

/// Two seeds: the correct truth passes with the angle inside its chi-square bound, and a
/// truth two tolerances off fails.
#[test]
fn every_term_misalignment_size_and_power() {
    for (normalised, passed, caught) in measure(2) {
        assert!(
            passed && normalised < chi2_3_quantile(0.9999).sqrt(),
            "{normalised}"
        );
        assert!(caught, "a truth 2 tolerances off passed");
    }
}
