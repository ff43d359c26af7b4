//! The hold-based accelerometer checks on valid edits of the settling oscillation, the
//! window and the lever arm (red-team items 1-3): the window's MEAN sees the decaying
//! oscillation's exact mean over its samples, not the amplitude at the window's start
//! taken as a variance (which put the predicted residual and the spread of the
//! segment means far above what a correct calibration sees: 40 of 40 seeds failed
//! `calibration.residual_bias_rms` before). Size: every family calibrated at the default
//! confidence and at 0.5 over a selftest; power: each family's truth moved by 3
//! tolerances fails in at least 99 % of the trials (`selftest`'s power, on these data).

use crate::common::*;

/// Runs `selftest thesis-iphone4-accel` with `sets`: its exit code, `selftest.json`
/// (`null` when none was written) and its stdout and stderr.
pub fn selftest_with(
    sets: &[&str],
    confidence: &str,
    trials: &str,
) -> (i32, serde_json::Value, String) {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("st");
    let mut args = vec![
        "selftest",
        "thesis-iphone4-accel",
        "--trials",
        trials,
        "--confidence",
        confidence,
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ];
    for s in sets {
        args.extend(["--set", s]);
    }
    let (code, stdout, stderr) = imubench(&args, tmp.path());
    let json = std::fs::read_to_string(out.join("selftest.json")).unwrap_or_default();
    (
        code,
        serde_json::from_str(&json).unwrap_or(serde_json::Value::Null),
        format!("{stdout}{stderr}"),
    )
}

fn assert_calibrated_with_power(sets: &[&str], confidence: &str, trials: &str) {
    let (code, j, log) = selftest_with(sets, confidence, trials);
    assert_eq!(code, 0, "{sets:?} at {confidence}: {log}");
    let families = j["families"].as_array().expect("families");
    assert!(
        families
            .iter()
            .any(|f| f["family"] == "accelerometer.calibration.residual_bias_rms"),
        "{j}"
    );
    for f in families {
        let verdict = f["verdict"].as_str().unwrap();
        assert!(
            verdict == "calibrated" || verdict == "conservative",
            "{sets:?}: {f}"
        );
        assert!(f["power_3x"].as_f64().unwrap() >= 0.99, "{sets:?}: {f}");
    }
}

#[test]
fn slower_settling_keeps_every_hold_check_calibrated() {
    let sets = ["arm.settling={amplitude_deg=1.0,frequency_hz=2.5,decay_s=0.2}"];
    assert_calibrated_with_power(&sets, "0.99", "20");
    assert_calibrated_with_power(&sets, "0.5", "20");
    let sets = ["arm.settling={amplitude_deg=5.0,frequency_hz=2.5,decay_s=0.5}"];
    assert_calibrated_with_power(&sets, "0.99", "20");
}

#[test]
fn a_long_lever_arm_keeps_every_hold_check_calibrated() {
    let sets = ["accelerometer.lever_arm_mm=[100.0,0.0,50.0]"];
    assert_calibrated_with_power(&sets, "0.99", "20");
}

#[test]
fn short_holds_keep_every_hold_check_calibrated_at_the_default_confidence() {
    assert_calibrated_with_power(&["arm.hold_s=0.6", "arm.acquire_s=[0.1,0.5]"], "0.99", "20");
    assert_calibrated_with_power(&["arm.hold_s=0.2", "arm.acquire_s=[0.0,0.2]"], "0.99", "20");
}

/// Power on a wrong manifest: the data of a 5 deg, 0.5 s settling analysed with a
/// manifest that says 1 deg (a truth whose means would sit much closer to the commanded
/// inputs) fail the residual check, and the correct manifest passes.
#[test]
fn a_manifest_with_a_smaller_settling_is_caught() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    let (code, _, stderr) = imubench(
        &[
            "run",
            "thesis-iphone4-accel",
            "--quiet",
            "--set",
            "arm.settling={amplitude_deg=5.0,frequency_hz=2.5,decay_s=0.5}",
            "--out",
            out.to_str().unwrap(),
        ],
        tmp.path(),
    );
    assert_eq!(code, 0, "the correct manifest: {stderr}");
    let path = out.join("manifest.json");
    let mut m = read_manifest(&out);
    let settling = &mut m["scenario"]["arm"]["settling"]["amplitude_deg"];
    assert_eq!(settling.as_f64(), Some(5.0), "{m}");
    *settling = serde_json::json!(1.0);
    std::fs::write(&path, serde_json::to_string_pretty(&m).unwrap()).unwrap();
    let (code, stdout, stderr) = imubench(&["analyze", out.to_str().unwrap()], tmp.path());
    assert_eq!(code, 1, "{stdout}{stderr}");
    assert!(
        format!("{stdout}{stderr}")
            .contains("check failed: accelerometer.calibration.residual_bias_rms"),
        "{stdout}{stderr}"
    );
}
