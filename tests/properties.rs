//! Property tests (proptest): Horn, conversions, pose conventions, `--ideal`.

use crate::common::*;
use imubench::estimate::{angle_between, horn, tilt};
use imubench::frames::{quat_from_wxyz, quat_to_wxyz};
use imubench::scenario::SensorKind;
use imubench::validate::chi2_3_quantile;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use proptest::prelude::*;

fn unit_vector() -> impl Strategy<Value = Vector3<f64>> {
    (-1.0..1.0f64, -std::f64::consts::PI..std::f64::consts::PI).prop_map(|(z, a): (f64, f64)| {
        let r = (1.0 - z * z).sqrt();
        Vector3::new(r * a.cos(), r * a.sin(), z)
    })
}

/// A rotation of angle in [0.05, 3.1] rad (never near the identity) about a random axis.
fn rotation() -> impl Strategy<Value = UnitQuaternion<f64>> {
    (unit_vector(), 0.05..3.1f64)
        .prop_map(|(axis, angle)| UnitQuaternion::from_scaled_axis(axis * angle))
}

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn horn_recovers_rotations_from_noise_free_vectors(r in rotation(), vs in prop::collection::vec(unit_vector(), 3..40)) {
        let meas: Vec<_> = vs.iter().map(|v| r * v).collect();
        // Three random directions are non-degenerate with probability 1; skip the rare near-parallel sets.
        prop_assume!(vs.windows(2).any(|w| w[0].cross(&w[1]).norm() > 0.1));
        let est = horn(&vs, &meas).unwrap();
        prop_assert!(angle_between(&est, &r) < 1e-9, "error {} rad", angle_between(&est, &r));
    }

    #[test]
    fn horn_with_noise_stays_within_its_predicted_error(
        r in rotation(),
        vs in prop::collection::vec(unit_vector(), 20..60),
        sigma in 1e-4..1e-2f64,
        seed in any::<u64>(),
    ) {
        use rand::SeedableRng;
        use rand_distr::{Distribution, StandardNormal};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let meas: Vec<_> = vs
            .iter()
            .map(|v| r * v + Vector3::from_fn(|_, _| { let n: f64 = StandardNormal.sample(&mut rng); sigma * n }))
            .collect();
        // Small-angle error covariance sigma^2 H^-1, H = sum (I - v v^T); bound at the
        // 1 - 1e-7 quantile of chi2_3 (false alarm 1e-7 per case).
        let h: Matrix3<f64> = vs.iter().map(|v| { let a = skew(&(r * v)); a.transpose() * a }).sum();
        let lambda = h.try_inverse().unwrap().symmetric_eigenvalues().max();
        let bound = (chi2_3_quantile(1.0 - 1e-7) * lambda).sqrt() * sigma;
        let err = angle_between(&horn(&vs, &meas).unwrap(), &r);
        prop_assert!(err <= bound, "error {err} rad, bound {bound} rad");
    }

    #[test]
    fn quaternion_matrix_and_axis_angle_conversions_round_trip(r in rotation()) {
        let wxyz = quat_to_wxyz(&r);
        prop_assert!(wxyz[0] >= 0.0);
        let back = quat_from_wxyz(wxyz).unwrap();
        prop_assert!(back.angle_to(&r) < 1e-12);
        // The components keep their places: w is the cosine of half the angle.
        prop_assert!((wxyz[0] - (r.angle() / 2.0).cos()).abs() < 1e-12);
        let m: Rotation3<f64> = r.to_rotation_matrix();
        prop_assert!(UnitQuaternion::from_rotation_matrix(&m).angle_to(&r) < 1e-12);
        prop_assert!(UnitQuaternion::from_scaled_axis(r.scaled_axis()).angle_to(&r) < 1e-12);
    }

    #[test]
    fn poses_round_trip_through_orientation_from_gravity(
        phi in -85.0..85.0f64,
        psi in -180.0..180.0f64,
        theta in prop_oneof![-175.0..-5.0f64, 5.0..175.0f64],
    ) {
        let g = tilt::gravity_in_arm(phi, psi, theta);
        let t = tilt::tilt_from_gravity(&g, psi).unwrap();
        prop_assert!(t.observable);
        let (p, th) = tilt::nearest_equivalent(t.phi_deg, t.theta_deg, phi, theta);
        prop_assert!((p - phi).abs() < 1e-6 && (th - theta).abs() < 1e-6, "({p}, {th}) vs ({phi}, {theta})");
    }
}

proptest! {
    // Each case simulates a small dataset: fewer cases.
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn ideal_is_the_identity_up_to_quantization(
        poses in prop::collection::vec((-90.0..90.0f64, -180.0..180.0f64, -180.0..180.0f64), 1..4),
        bits in 6u32..24,
        range in 1.2..8.0f64,
    ) {
        let text = holds_scenario(&poses, bits, "noise_std_mg = 3.0\nbias_mg = 20.0\nmisalignment_deg = [5.0, 1.0, -2.0]")
            .replace("range_g = 2.0", &format!("range_g = {range}"));
        let mut loaded = load(&text, &[]);
        loaded.scenario = loaded.scenario.ideal();
        let (rows, truth) = simulate(&loaded, SensorKind::Accelerometer);
        for r in &rows {
            for i in 0..3 {
                prop_assert!((r.meas[i] - r.true_a[i]).abs() <= truth.lsb / 2.0 + 1e-12);
            }
        }
    }
}
