//! `bias_rms.after_mean_removal` under a large arm repeatability (red-team verdc item 1):
//! the re-aligned bias lives in the arm frame A, and the arm's rotation error moves the
//! input by `theta x t`, covariance `rot_var (|t|^2 I - t t^T)` in A, so A's axis j carries
//! `rot_var (|t|^2 - t_j^2)`. Rotating per-sensor-axis variances by `R_kj^2` instead kept
//! the total but split it by the mount (1 deg: z predicted 16.7 mg, observed 15.0 mg;
//! 15 of 40 trials failed). Size: the family is calibrated over 40 trials; power: its truth
//! moved by 3 tolerances fails in at least 99 % of them (`selftest`'s power).

use crate::settling_window::selftest_with;

fn after_mean_removal_family(repeatability_deg: &str) -> serde_json::Value {
    let set = format!("arm.repeatability_deg={repeatability_deg}");
    let (code, j, log) = selftest_with(&[&set], "0.99", "40");
    assert!(code == 0 || code == 1, "{log}");
    j["families"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["family"] == "accelerometer.bias_rms.after_mean_removal")
        .cloned()
        .expect("the family")
}

#[test]
fn a_large_repeatability_keeps_bias_rms_after_mean_removal_calibrated() {
    for rep in ["1.0", "2.0"] {
        let f = after_mean_removal_family(rep);
        let verdict = f["verdict"].as_str().unwrap();
        assert!(
            verdict == "calibrated" || verdict == "conservative",
            "{rep}: {f}"
        );
        assert!(f["power_3x"].as_f64().unwrap() >= 0.99, "{rep}: {f}");
    }
}
