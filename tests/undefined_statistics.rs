//! A statistic the data do not determine is not checked: one used sample gives Eq. 3.1's
//! pooled standard deviation no degree of freedom (the estimator reports 0, the truth is
//! 0, a tolerance of 0 would "pass"), so its checks are not applicable with the reason, and
//! a run left with no check refuses a verdict (exit 2, nothing written). Two samples
//! already determine it: the checks are made, pass with the right truth and fail a wrong
//! one.

use crate::common::*;
use imubench::analysis;
use imubench::pipeline::simulate_in_memory;
use imubench::validate::{Status, Validation};

fn static_run(duration_s: &str) -> (imubench::dataset::read::Dataset, Validation) {
    let text = preset("static-6h");
    let set = format!("arm.segments.0.duration_s={duration_s}");
    let ds = simulate_in_memory(&load(&text, &[&set]));
    let v = analysis::analyze(&ds, 0.99).unwrap().validation.unwrap();
    (ds, v)
}

#[test]
fn one_sample_makes_no_noise_check() {
    // 0.001 s at 200 Hz: one sample per sensor.
    let (_, v) = static_run("0.001");
    assert!(
        v.checks
            .iter()
            .all(|c| !c.check.to_string().contains("noise_std")),
        "a noise check was made on one sample: {:?}",
        v.checks
    );
    for sensor in ["accelerometer", "gyroscope"] {
        let name = format!("{sensor}.noise_std");
        let na = v
            .not_applicable
            .iter()
            .find(|c| c.check.to_string() == name)
            .unwrap_or_else(|| panic!("{name} not listed as not applicable"));
        let Status::NotApplicable(reason) = &na.status else {
            panic!("{name}: {:?}", na.status)
        };
        assert!(reason.contains("0 degrees of freedom"), "{reason}");
        assert_eq!(
            v.not_applicable
                .iter()
                .filter(|c| c.check.to_string() == name)
                .count(),
            1,
            "{name} listed twice"
        );
    }
}

#[test]
fn two_samples_make_the_noise_check_with_size_and_power() {
    // 0.01 s at 200 Hz: two samples, one degree of freedom per sensor.
    let (mut ds, v) = static_run("0.01");
    let noise: Vec<_> = v
        .checks
        .iter()
        .filter(|c| c.check.to_string().contains(".noise_std."))
        .collect();
    assert_eq!(noise.len(), 6, "{:?}", v.checks);
    assert!(noise.iter().all(|c| c.passed()), "{noise:?}");
    assert!(noise.iter().all(|c| c.measured.unwrap().tolerance > 0.0));
    // Power: one degree of freedom catches a noise far too low (a std from one
    // difference can sit near 0, so a truth far too high stays within reach).
    for t in ds.manifest.truth.as_mut().unwrap().values_mut() {
        t.noise_std = t.noise_std.map(|s| s / 1000.0);
    }
    let wrong = analysis::analyze(&ds, 0.99).unwrap().validation.unwrap();
    // Where the two samples read one code the estimate is 0, which a noise far below the
    // LSB predicts too: only the axes whose two readings differ can tell.
    let differing: Vec<_> = wrong
        .checks
        .iter()
        .filter(|c| c.check.to_string().contains(".noise_std."))
        .filter(|c| c.measured.unwrap().estimate > 0.0)
        .collect();
    assert!(differing.len() >= 4, "{:?}", wrong.checks);
    assert!(
        differing.iter().all(|c| !c.passed()),
        "a noise 1000x too low passed: {differing:?}"
    );
}

#[test]
fn a_run_of_one_sample_checks_nothing_and_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, err) = imubench(
        &[
            "run",
            "static-6h",
            "--set",
            "arm.segments.0.duration_s=0.001",
            "--out",
            "r7",
            "--quiet",
        ],
        dir.path(),
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("made no check"), "{err}");
    assert!(!dir.path().join("r7").exists(), "partial output left");
}
