//! The error terms recover what was asked, within their sampling error.

use crate::common::*;
use imubench::frames::{Arm, Vec3};
use imubench::scenario::SensorKind;
use imubench::sensor::{Inputs, SensorModel, SensorTruth};

/// Pooled within-segment std per axis (deviations from each segment's mean), with the
/// n/(n-1) correction so that it is unbiased for the variance.
fn pooled_std(segments: &[Vec<imubench::sensor::Row>]) -> [f64; 3] {
    let mut ss = [0.0; 3];
    let mut dof = 0.0;
    for seg in segments.iter().filter(|s| s.len() > 1) {
        let m = mean_meas(seg);
        for r in seg {
            for i in 0..3 {
                ss[i] += (r.meas[i] - m[i]).powi(2);
            }
        }
        dof += (seg.len() - 1) as f64;
    }
    ss.map(|v| (v / dof).sqrt())
}

#[test]
fn white_noise_std_is_recovered_within_its_sampling_error() {
    // One 200 s hold at 100 Hz, 32-bit converter (quantization negligible): N = 20000.
    // The sample std of N normal draws has relative std 1/sqrt(2N) = 0.5%; 4 of those
    // (two-sided false-alarm rate 6e-5 per axis) is the tolerance.
    let sigma_mg = [0.5, 1.0, 2.0];
    let text = holds_scenario(
        &[(20.0, 0.0, 40.0)],
        32,
        &format!("noise_std_mg = {sigma_mg:?}"),
    )
    .replace("duration_s = 1.0", "duration_s = 200.0")
    .replace("rate_hz = 50.0", "rate_hz = 100.0");
    let (rows, _) = simulate(&load(&text, &[]), SensorKind::Accelerometer);
    assert_eq!(rows.len(), 20_000);
    let got = pooled_std(&used_by_segment(&rows));
    let rel_tol = 4.0 / (2.0 * 20_000f64).sqrt();
    for i in 0..3 {
        let want = sigma_mg[i] * 1e-3;
        assert!(
            (got[i] / want - 1.0).abs() < rel_tol,
            "axis {i}: {} vs {want}",
            got[i]
        );
        // Power: a truth 10% off is rejected.
        assert!((got[i] / (1.1 * want) - 1.0).abs() > rel_tol);
    }
}

#[test]
fn noise_density_converts_with_the_rate() {
    // 100 ug/rtHz at 100 Hz is 1 mg per sample (ND * sqrt(rate)).
    let text = holds_scenario(&[(0.0, 0.0, 0.0)], 16, "noise_density_ug_rthz = 100.0")
        .replace("rate_hz = 50.0", "rate_hz = 100.0");
    let (_, truth) = simulate(&load(&text, &[]), SensorKind::Accelerometer);
    for s in truth.noise_std {
        assert!((s - 1e-3).abs() < 1e-15);
    }
}

/// Pooled std of quantized noise over the thesis grid (595 poses, the mean of each pose
/// falls at a different place between two levels).
fn quantized_std(sigma_lsb: f64) -> (f64, f64) {
    let lsb_mg = 4000.0 / 4096.0;
    let sigma_mg = sigma_lsb * lsb_mg;
    let loaded = load(
        &preset("thesis-iphone4-accel"),
        &[
            "accelerometer.bias_field={ degree = 2, rms_mg = 0.0 }",
            "accelerometer.bias_mg=0.0",
            &format!("accelerometer.noise_std_mg={sigma_mg}"),
        ],
    );
    let (rows, truth) = simulate(&loaded, SensorKind::Accelerometer);
    let got = pooled_std(&used_by_segment(&rows));
    let rms = (got.iter().map(|v| v * v).sum::<f64>() / 3.0).sqrt();
    let predicted = (truth.noise_std[0].powi(2) + truth.lsb.powi(2) / 12.0).sqrt();
    (rms, predicted)
}

#[test]
fn quantized_noise_follows_sheppard_where_sigma_is_at_least_half_an_lsb() {
    // For sigma >= LSB/2 the quantization error is nearly uniform and independent of the
    // signal: var = sigma^2 + LSB^2/12 to within exp(-2 pi^2 sigma^2 / LSB^2) <= 0.7% of
    // the LSB^2/12 term. Sampling error of the pooled std over 3 axes x 595 poses x 55
    // degrees of freedom is 1/sqrt(2 * 98175) = 0.23%; tolerance 1.5% (> 5 sampling sd
    // plus the model error).
    for sigma_lsb in [0.5, 1.0, 2.0] {
        let (got, predicted) = quantized_std(sigma_lsb);
        assert!(
            (got / predicted - 1.0).abs() < 0.015,
            "sigma = {sigma_lsb} LSB: {got} vs {predicted}"
        );
    }
}

#[test]
fn quantized_noise_departs_from_sheppard_when_sigma_is_far_below_the_lsb() {
    // At sigma = LSB/10 most poses read one constant level: the pooled std falls well
    // below sqrt(sigma^2 + LSB^2/12), so the formula must not be used there.
    let (got, predicted) = quantized_std(0.1);
    assert!(got < 0.8 * predicted, "{got} vs {predicted}");
}

#[test]
fn bias_field_has_the_rms_asked_for_over_the_sphere() {
    let rms_mg = [18.0, 20.0, 9.0];
    let text = holds_scenario(
        &[(0.0, 0.0, 0.0)],
        16,
        &format!("bias_field = {{ degree = 4, rms_mg = {rms_mg:?} }}"),
    );
    let loaded = load(&text, &[]);
    let spec = loaded.scenario.accelerometer.as_ref().unwrap();
    let truth = SensorTruth::resolve(spec, loaded.scenario.seed);
    assert_eq!(truth.bias_field.degree, 4);
    assert_eq!(truth.bias_field.coefficients[0].len(), 21);
    let model = SensorModel::new(SensorKind::Accelerometer, &truth);
    let pts = imubench::sensor::bias_field::fibonacci_sphere(40_000);
    let mut ss = [0.0; 3];
    let mut scratch = Vec::new();
    for p in &pts {
        let g: Vec3<Arm> = Vec3::new(p[0], p[1], p[2]);
        let inp = Inputs {
            x_a: g,
            gravity_dir_a: g,
            accel_a: g,
        };
        let y = model.deterministic(&inp, &mut scratch);
        for i in 0..3 {
            ss[i] += (y[i] - p[i]).powi(2);
        }
    }
    for i in 0..3 {
        let got_mg = (ss[i] / pts.len() as f64).sqrt() * 1e3;
        // The lattice integrates degree <= 8 products to better than 0.1%.
        assert!(
            (got_mg / rms_mg[i] - 1.0).abs() < 0.005,
            "axis {i}: {got_mg} mg"
        );
    }
}

#[test]
fn a_window_moved_into_the_settling_time_biases_the_pose_means() {
    // Noise-free, 32-bit, only the arm's settling oscillation (1 deg at 2.5 Hz, 0.15 s):
    // at [1, 2) s it has decayed to e^-6.7 of its amplitude (0.02 mg); at [0, 1) s its
    // mean tilt is of order A w / (w^2 + 1/tau^2) = 0.05 deg, about 1 mg.
    let base = [
        "accelerometer.bits=32",
        "accelerometer.noise_std_mg=0.0",
        "accelerometer.bias_mg=0.0",
        "accelerometer.bias_field={ degree = 2, rms_mg = 0.0 }",
        "accelerometer.misalignment_deg=0.0",
        "arm.repeatability_deg=0.0",
    ];
    let rms_bias = |window: &str| {
        let mut sets: Vec<&str> = base.to_vec();
        sets.push(window);
        let (rows, _) = simulate(
            &load(&preset("thesis-iphone4-accel"), &sets),
            SensorKind::Accelerometer,
        );
        let segs = used_by_segment(&rows);
        let ss: f64 = segs
            .iter()
            .map(|s| {
                let m = mean_meas(s);
                (0..3).map(|i| (m[i] - s[0].true_a[i]).powi(2)).sum::<f64>()
            })
            .sum();
        (ss / segs.len() as f64).sqrt()
    };
    let settled = rms_bias("arm.acquire_s=[1.0, 2.0]");
    let early = rms_bias("arm.acquire_s=[0.0, 1.0]");
    assert!(settled < 1e-4, "settled window bias {settled} g");
    assert!(
        early > 3e-4 && early > 20.0 * settled,
        "early {early} g vs settled {settled} g"
    );
}
