//! Noise-free data: `--ideal` runs and a zero-noise 24-bit scenario pass every check
//! (size, with tolerances floored by the arithmetic that produced the numbers), and the
//! same data fail when the manifest's truth is off by a few LSB (power: the floor is far
//! below the converter's resolution).

use crate::common::*;
use imubench::dataset::read::read_dataset;
use std::path::Path;

/// The checks of `DIR/report.json` as (name, pass, estimate, truth, tolerance).
fn checks(dir: &Path) -> Vec<(String, bool, f64, f64, f64)> {
    let report: serde_json::Value = read_json(dir, "report.json");
    report["validation"]["checks"]
        .as_array()
        .expect("validation.checks")
        .iter()
        .map(|c| {
            (
                c["check"].as_str().unwrap().to_string(),
                c["pass"].as_bool().unwrap(),
                c["estimate"].as_f64().unwrap_or(f64::NAN),
                c["truth"].as_f64().unwrap_or(f64::NAN),
                c["tolerance"].as_f64().unwrap_or(f64::NAN),
            )
        })
        .collect()
}

/// `imubench run SCENARIO --quiet --out OUT EXTRA...`: its exit code and stderr.
fn run(scenario: &str, out: &Path, extra: &[&str]) -> (i32, String) {
    let mut args = vec!["run", scenario, "--quiet", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let (code, _, stderr) = imubench(&args, out.parent().unwrap());
    (code, stderr)
}

/// Asserts that a run exited 0 with every check made passing, the full calibration's
/// checks among them (`min_checks` made at least: not vacuous).
fn assert_all_pass(dir: &Path, code: i32, stderr: &str, min_checks: usize, what: &str) {
    let all = checks(dir);
    let failed: Vec<_> = all.iter().filter(|c| !c.1).collect();
    assert!(failed.is_empty(), "{what}: failed checks {failed:?}");
    assert_eq!(code, 0, "{what}: {stderr}");
    assert!(
        all.len() >= min_checks,
        "{what}: only {} checks made",
        all.len()
    );
    assert!(
        all.iter().any(|c| c.0.contains(".calibration.bias.")),
        "{what}: no calibration bias check among {:?}",
        all.iter().map(|c| &c.0).collect::<Vec<_>>()
    );
}

/// Moves `truth.<sensor>.bias[0]` of the manifest by `lsb_count` LSB, then `analyze`
/// must fail (exit 1) naming a bias check.
fn assert_perturbed_bias_fails(dir: &Path, sensor: &str, lsb_count: f64) {
    let path = dir.join("manifest.json");
    let mut m = read_manifest(dir);
    let lsb = m["truth"][sensor]["lsb"].as_f64().unwrap();
    let b = m["truth"][sensor]["bias"][0].as_f64().unwrap();
    m["truth"][sensor]["bias"][0] = serde_json::json!(b + lsb_count * lsb);
    std::fs::write(&path, serde_json::to_string_pretty(&m).unwrap()).unwrap();
    let (code, _, stderr) = imubench(
        &["analyze", dir.to_str().unwrap(), "--quiet"],
        dir.parent().unwrap(),
    );
    assert_eq!(
        code, 1,
        "{sensor} bias off by {lsb_count} LSB passed: {stderr}"
    );
    assert!(
        stderr.contains(&format!("{sensor}.calibration.bias.x")),
        "{sensor}: the bias check should be among the failures: {stderr}"
    );
}

#[test]
fn ideal_datasets_validate_with_the_arm_errors_they_were_made_without() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("n97");
    let (code, stderr) = run("thesis-n97-accel", &out, &["--ideal"]);
    assert_eq!(code, 0, "{stderr}");
    // The manifest keeps the scenario as written and says it was made ideal; the reader
    // hands validation the arm without the imperfections the simulation switched off.
    let m = read_manifest(&out);
    assert_eq!(m["ideal"], serde_json::json!(true));
    assert!(m["scenario"]["arm"]["repeatability_deg"].as_f64().unwrap() > 0.0);
    let ds = read_dataset(&out).unwrap();
    assert_eq!(ds.scenario.arm.repeatability_rad, 0.0);
    assert!(ds.scenario.arm.settling.is_none());
}

#[test]
fn ideal_thesis_presets_pass_and_a_bias_off_by_ten_lsb_fails() {
    let tmp = tempfile::tempdir().unwrap();
    for (preset, sensor, min_checks) in [
        ("thesis-n97-accel", "accelerometer", 20),
        ("thesis-iphone4-accel", "accelerometer", 20),
        ("thesis-iphone4-gyro", "gyroscope", 15),
    ] {
        let out = tmp.path().join(preset);
        let (code, stderr) = run(preset, &out, &["--ideal"]);
        assert_all_pass(&out, code, &stderr, min_checks, preset);
        assert_perturbed_bias_fails(&out, sensor, 10.0);
    }
}

#[test]
fn ideal_every_term_passes_and_a_bias_off_by_ten_lsb_fails() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("every-term");
    let (code, stderr) = run("every-term", &out, &["--ideal"]);
    assert_all_pass(&out, code, &stderr, 40, "every-term --ideal");
    // The bias field is fitted on noise-free means: its statistic measures round-off
    // against the floor's bound and must sit inside its band, not at 3-14x the truth.
    let field: Vec<_> = checks(&out)
        .into_iter()
        .filter(|c| c.0.contains(".calibration.bias_field."))
        .collect();
    assert_eq!(field.len(), 3, "{field:?}");
    for c in &field {
        assert!((c.2 - c.3).abs() <= c.4, "{c:?}");
    }
    assert_perturbed_bias_fails(&out, "accelerometer", 10.0);
}

#[test]
fn a_zero_noise_24_bit_scenario_passes_and_a_bias_off_by_ten_lsb_fails() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("z24");
    // Every deterministic error term of the preset stays on; noise and arm errors are
    // off, so nothing but the converter and the arithmetic separates estimate and truth.
    let sets = [
        "--set",
        "accelerometer.bits=24",
        "--set",
        "accelerometer.noise_std_mg=[0.0, 0.0, 0.0]",
        "--set",
        "arm.repeatability_deg=0.0",
        "--set",
        "arm.settling.amplitude_deg=0.0",
    ];
    let (code, stderr) = run("thesis-iphone4-accel", &out, &sets);
    assert_all_pass(&out, code, &stderr, 20, "zero-noise 24 bit");
    let m = read_manifest(&out);
    assert_eq!(m["ideal"], serde_json::json!(false));
    assert_eq!(m["truth"]["accelerometer"]["bits"], serde_json::json!(24));
    assert!(
        m["truth"]["accelerometer"]["bias"][0]
            .as_f64()
            .unwrap()
            .abs()
            > 0.0,
        "the preset's bias should stay on"
    );
    assert_perturbed_bias_fails(&out, "accelerometer", 10.0);
}

#[test]
fn ideal_rotating_arm_gives_every_check_a_finite_tolerance_and_a_zero_bias_rms_one_below_an_lsb() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("rotating-arm");
    let (code, stderr) = run("rotating-arm", &out, &["--ideal"]);
    assert_eq!(code, 0, "{stderr}");
    let all = checks(&out);
    let lsb = read_manifest(&out)["truth"]["gyroscope"]["lsb"]
        .as_f64()
        .unwrap();
    // The y axis's bias RMS is exactly 0 here: its delta-method sd divided by 0 and gave
    // a tolerance of 1e287 that passed anything.
    let rms: Vec<_> = all
        .iter()
        .filter(|c| c.0.starts_with("gyroscope.bias_rms.after_mean_removal."))
        .collect();
    assert_eq!(rms.len(), 3, "{rms:?}");
    for c in &all {
        assert!(c.1 && c.4.is_finite(), "{c:?}");
    }
    // Noise-free means carry only the arithmetic floor: each bias RMS's tolerance lies far
    // below one LSB, so a truth off by one LSB fails (power).
    for c in &rms {
        assert!(c.4 < 1e-3 * lsb, "{c:?}");
        assert!((c.2 - (c.3 + lsb)).abs() > c.4, "{c:?}");
    }
}

#[test]
fn a_ferraris_run_whose_calibration_cannot_be_made_lists_it_not_applicable_and_is_not_bad_input() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("ferraris-8bit");
    // An 8-bit accelerometer: the static detector finds no +z face, so the Ferraris
    // calibration cannot be made. Valid input: not exit 2, and no staging path named.
    let (code, stderr) = run("ferraris", &out, &["--set", "accelerometer.bits=8"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(!stderr.contains(".tmp"), "{stderr}");
    let report = read_json(&out, "report.json");
    let na = report["validation"]["not_applicable"].to_string();
    assert!(
        na.contains("could not be made") && na.contains("ferraris"),
        "{na}"
    );
}
