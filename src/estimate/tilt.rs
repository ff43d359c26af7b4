//! Orientation from gravity (thesis Sec. 3.1.3, Figs. 3.5 and 3.6) and roll/pitch
//! (thesis Eq. 1.1 as the SPEC corrects it).
//!
//! A pose is `R_WA = Rot(u, theta)` with `u = (cos phi cos psi, cos phi sin psi, sin phi)`;
//! gravity seen in A is `g_A = R_WA^T e_z`. Gravity fixes two degrees of freedom, so with
//! the azimuth `psi` fixed (as in the thesis' protocol) it determines `(phi, theta)` up to
//! the equivalences `theta + 360 k` and `(phi +- 180, -theta)`.
//!
//! Derivation. Since `e_z` is fixed by `Rz`, `Rot(Rz(psi) u0, theta) = Rz(psi) Rot(u0, theta)
//! Rz(psi)^T` gives `g_A = Rz(psi) g0`, with `g0` the gravity of the same `(phi, theta)` at
//! `psi = 0`: so `g0 = Rz(-psi) g_A`. At `psi = 0` (Rodrigues):
//! `g0 = (cos phi sin phi (1 - cos theta), cos phi sin theta, cos theta + sin^2 phi (1 - cos theta))`,
//! hence `1 - g0_z = cos^2 phi (1 - cos theta)` and, for `cos phi > 0`,
//! `phi = atan2(g0_x, 1 - g0_z)`, `theta = atan2(g0_y / cos phi, 1 - (1 - g0_z) / cos^2 phi)`.

use nalgebra::{Unit, UnitQuaternion, Vector3};

/// Tilt (angle between the normalised gravity and `+z_A`, radians) below which
/// `(phi, theta)` is reported as not observable. Both unobservable families, `theta = 0`
/// (any `phi`) and `phi = +-90` (any `theta`), produce exactly `g_A = e_z`; this
/// threshold (about 0.2 microradian) only absorbs round-off around that point. Near it
/// the estimate is observable but ill-conditioned: noise of `n` g moves `phi` by about
/// `n / tilt`.
pub const MIN_TILT_RAD: f64 = 1e-7;

/// Result of [`tilt_from_gravity`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tilt {
    /// Elevation of the rotation axis, degrees, in `(-90, 90)`.
    pub phi_deg: f64,
    /// Rotation angle about the axis, degrees, in `[-180, 180]`.
    pub theta_deg: f64,
    /// `false` when gravity is (within [`MIN_TILT_RAD`]) along `+z_A`: then `theta = 0`
    /// and `phi` is arbitrary, or `phi = +-90` and `theta` is arbitrary. The values
    /// returned then are `phi = 0`, `theta = 0` (a valid pose for that gravity).
    pub observable: bool,
}

/// The rotation axis `u(phi, psi) = (cos phi cos psi, cos phi sin psi, sin phi)` in W
/// (the arm's one definition, [`crate::arm::axis`]).
pub fn rotation_axis(phi_deg: f64, psi_deg: f64) -> Unit<Vector3<f64>> {
    Unit::new_normalize(crate::arm::axis(phi_deg, psi_deg))
}

/// The arm-tip orientation `R_WA = Rot(u(phi, psi), theta)` (active, right-handed), as a
/// unit quaternion with `w >= 0` (the arm's one definition, [`crate::arm::pose_rotation`]).
pub fn pose_rotation(phi_deg: f64, psi_deg: f64, theta_deg: f64) -> UnitQuaternion<f64> {
    let pose = crate::scenario::Pose {
        phi_deg,
        psi_deg,
        theta_deg,
    };
    let q = crate::arm::pose_rotation(&pose).q;
    if q.w < 0.0 {
        UnitQuaternion::new_unchecked(-q.into_inner())
    } else {
        q
    }
}

/// The ideal gravity direction in A at a pose: `g_A = R_WA^T e_z` (in g).
pub fn gravity_in_arm(phi_deg: f64, psi_deg: f64, theta_deg: f64) -> Vector3<f64> {
    pose_rotation(phi_deg, psi_deg, theta_deg).inverse_transform_vector(&Vector3::z())
}

/// `(phi, theta)` in degrees such that `Rot(u(phi, psi), theta)^T e_z` is parallel to the
/// measured gravity `gravity_a` (in g, any positive length; it is normalised), with the
/// azimuth `psi_deg` fixed. Returns `None` when `gravity_a` is zero or not finite.
///
/// `phi` is returned in `(-90, 90)` and `theta` in `[-180, 180]`; use
/// [`nearest_equivalent`] to compare with a commanded pose.
pub fn tilt_from_gravity(gravity_a: &Vector3<f64>, psi_deg: f64) -> Option<Tilt> {
    let norm = gravity_a.norm();
    if !(norm.is_finite() && norm > 0.0) {
        return None;
    }
    let g = gravity_a / norm;
    let (ss, cs) = psi_deg.to_radians().sin_cos();
    // g0 = Rz(-psi) g.
    let (gx, gy, gz) = (cs * g.x + ss * g.y, -ss * g.x + cs * g.y, g.z);
    let horizontal_sq = gx * gx + gy * gy;

    // h = 1 - gz without cancellation near the unobservable point gz = 1.
    let h = if gz > 0.0 {
        horizontal_sq / (1.0 + gz)
    } else {
        1.0 - gz
    };
    let tilt_rad = horizontal_sq.sqrt().atan2(gz);
    if tilt_rad < MIN_TILT_RAD {
        return Some(Tilt {
            phi_deg: 0.0,
            theta_deg: 0.0,
            observable: false,
        });
    }
    // h > 0 here, so cos phi > 0 and phi lies in (-90, 90).
    let phi_rad = gx.atan2(h);
    // With r = hypot(gx, h) = cos phi (1 - cos theta): cos phi = h / r and
    // (1 - gz) / cos^2 phi = r^2 / h; scaling both atan2 arguments by h / r > 0 gives:
    let r = gx.hypot(h);
    let theta_rad = (gy * r).atan2(h - r * r);
    Some(Tilt {
        phi_deg: phi_rad.to_degrees(),
        theta_deg: theta_rad.to_degrees(),
        observable: true,
    })
}

/// Among the equivalent pairs `(phi + 180 m, (-1)^m theta + 360 k)`, the one nearest
/// `(phi_cmd_deg, theta_cmd_deg)` in Euclidean distance on `(phi, theta)` in degrees.
///
/// This includes the pairs `(phi, theta + 360 k)` and `(phi +- 180, -theta + 360 k)`;
/// allowing any `m` also covers commanded elevations outside `[-90, 90]`. Ties go to the
/// smaller `|m|`, then the smaller `k`. Non-finite inputs are returned unchanged.
pub fn nearest_equivalent(
    phi_deg: f64,
    theta_deg: f64,
    phi_cmd_deg: f64,
    theta_cmd_deg: f64,
) -> (f64, f64) {
    if ![phi_deg, theta_deg, phi_cmd_deg, theta_cmd_deg]
        .iter()
        .all(|v| v.is_finite())
    {
        return (phi_deg, theta_deg);
    }
    let m0 = ((phi_cmd_deg - phi_deg) / 180.0).round();
    let mut best = (f64::INFINITY, phi_deg, theta_deg);
    // m0 is optimal for phi alone; its neighbours can win through theta.
    for m in [m0, m0 - 1.0, m0 + 1.0] {
        let phi = phi_deg + 180.0 * m;
        let theta_base = if m.rem_euclid(2.0) == 0.0 {
            theta_deg
        } else {
            -theta_deg
        };
        let theta = theta_base + 360.0 * ((theta_cmd_deg - theta_base) / 360.0).round();
        let dist = (phi - phi_cmd_deg).hypot(theta - theta_cmd_deg);
        if dist < best.0 {
            best = (dist, phi, theta);
        }
    }
    (best.1, best.2)
}

/// The residual rotation of thesis Fig. 3.6: `R_res = R_est^T R_cmd`, described by the
/// elevation of its axis and its angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Residual {
    /// Elevation of the rotation axis, degrees, in `[-90, 90]`: `asin` of its z
    /// component, with the axis oriented so that the angle is non-negative. 0 when the
    /// angle is 0 (the axis is undefined). At exactly 180 degrees either axis sign
    /// describes the same rotation, and the sign is arbitrary.
    pub axis_elevation_deg: f64,
    /// Rotation angle, degrees, in `[0, 180]`.
    pub angle_deg: f64,
}

/// The residual rotation `R_est^T R_cmd` with `R_est = Rot(u(phi_est, psi), theta_est)` and
/// `R_cmd = Rot(u(phi_cmd, psi), theta_cmd)` (thesis Fig. 3.6): what is left after
/// rotating back by the inverse of the estimated orientation. Identity for a perfect
/// estimate, whichever equivalent pair it uses.
pub fn residual_rotation(
    phi_est_deg: f64,
    theta_est_deg: f64,
    phi_cmd_deg: f64,
    theta_cmd_deg: f64,
    psi_deg: f64,
) -> Residual {
    let r_est = pose_rotation(phi_est_deg, psi_deg, theta_est_deg);
    let r_cmd = pose_rotation(phi_cmd_deg, psi_deg, theta_cmd_deg);
    let q = r_est.inverse() * r_cmd;
    // q and -q are the same rotation; w >= 0 makes the angle lie in [0, 180].
    let sign = if q.w < 0.0 { -1.0 } else { 1.0 };
    let (w, v) = (sign * q.w, sign * q.imag());
    let v_norm = v.norm();
    let angle_deg = (2.0 * v_norm.atan2(w)).to_degrees();
    let axis_elevation_deg = if v_norm > 0.0 {
        v.z.atan2(v.x.hypot(v.y)).to_degrees()
    } else {
        0.0
    };
    Residual {
        axis_elevation_deg,
        angle_deg,
    }
}

/// Roll and pitch from an accelerometer reading (thesis Eq. 1.1, corrected by the SPEC).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollPitch {
    /// Roll `alpha = asin(a_y / cos beta)`, degrees, in `[-90, 90]`.
    pub roll_deg: f64,
    /// Pitch `beta = asin(-a_x)`, degrees, in `[-90, 90]`.
    pub pitch_deg: f64,
}

/// Roll and pitch of the phone from a reading `accel_g` in g, per the SPEC's Eq. 1.1:
/// `beta = asin(-a_x)`, `alpha = asin(a_y / cos beta)`.
///
/// This is the Z-Y-X (yaw, pitch, roll) convention `R_WA = Rz(gamma) Ry(beta) Rx(alpha)`,
/// for which `g_A = (-sin beta, sin alpha cos beta, cos alpha cos beta)`. The reading is
/// *not* normalised (the thesis divides by g, not by `|a|`), so both `asin` arguments are
/// clamped to `[-1, 1]`: noise, bias or scale error can push `|a_x|` or
/// `|a_y / cos beta|` past 1, where `asin` would return NaN; the clamp saturates at
/// +-90 degrees instead. Because `asin` is used, roll folds into `[-90, 90]`: a phone
/// upside down (`a_z < 0`) reads as its mirror image, as in the thesis. When
/// `cos beta = 0` (pitch +-90) roll is undetermined and returned as 0 if `a_y = 0`, else
/// +-90. Non-finite input gives NaN.
pub fn roll_pitch(accel_g: &Vector3<f64>) -> RollPitch {
    let beta = (-accel_g.x).clamp(-1.0, 1.0).asin();
    let cos_beta = beta.cos();
    let sin_alpha = if accel_g.y == 0.0 {
        0.0
    } else {
        accel_g.y / cos_beta
    };
    RollPitch {
        roll_deg: sin_alpha.clamp(-1.0, 1.0).asin().to_degrees(),
        pitch_deg: beta.to_degrees(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::horn::angle_between;

    fn grid(from: f64, to: f64, step: f64) -> impl Iterator<Item = f64> {
        let n = ((to - from) / step).round() as i64;
        (0..=n).map(move |i| from + step * i as f64)
    }

    #[test]
    fn pose_rotation_matches_nalgebra_axis_angle() {
        let q = pose_rotation(30.0, -50.0, 120.0);
        let axis = rotation_axis(30.0, -50.0);
        let reference = UnitQuaternion::from_axis_angle(&axis, 120f64.to_radians());
        assert!(angle_between(&q, &reference) < 1e-14);
        assert!(q.w >= 0.0);
        // Right-hand rule: 90 deg about +z (phi = 90) takes x to y.
        let quarter = pose_rotation(90.0, 0.0, 90.0);
        assert!((quarter * Vector3::x() - Vector3::y()).norm() < 1e-15);
    }

    #[test]
    fn derivation_formula_for_gravity_at_psi_zero() {
        for (phi, theta) in [(35.0f64, 70.0f64), (-60.0, -140.0), (10.0, 175.0)] {
            let (sp, cp) = phi.to_radians().sin_cos();
            let (st, ct) = theta.to_radians().sin_cos();
            let expected = Vector3::new(cp * sp * (1.0 - ct), cp * st, ct + sp * sp * (1.0 - ct));
            assert!((gravity_in_arm(phi, 0.0, theta) - expected).norm() < 1e-15);
        }
    }

    #[test]
    fn gravity_at_theta_zero_is_plus_z() {
        for (phi, psi) in [(0.0, 0.0), (45.0, 30.0), (-80.0, -120.0)] {
            let g = gravity_in_arm(phi, psi, 0.0);
            assert!((g - Vector3::z()).norm() < 1e-15);
        }
        let t = tilt_from_gravity(&Vector3::new(0.0, 0.0, 1.0), 25.0).expect("non-zero");
        assert_eq!((t.phi_deg, t.theta_deg, t.observable), (0.0, 0.0, false));
        // A known non-trivial case: 90 deg about x (phi = 0, psi = 0) puts gravity on +y.
        let t = tilt_from_gravity(&Vector3::new(0.0, 1.0, 0.0), 0.0).expect("non-zero");
        assert!(t.observable && t.phi_deg.abs() < 1e-12 && (t.theta_deg - 90.0).abs() < 1e-12);
    }

    #[test]
    fn round_trip_over_observable_grid() {
        for psi in [-150.0, -90.0, -37.0, 0.0, 20.0, 90.0, 135.0, 180.0] {
            for phi in grid(-89.0, 89.0, 2.0).chain([-80.0, 0.0, 45.5, 80.0, 89.0]) {
                for theta in grid(-179.0, 179.0, 6.0).chain([-1.0, 1.0, 180.0, 250.0, -300.0]) {
                    if theta.rem_euclid(360.0) < 1.0 || theta.rem_euclid(360.0) > 359.0 {
                        continue;
                    }
                    // Scaling must not matter: the reading is in g, not unit.
                    let g = 0.97 * gravity_in_arm(phi, psi, theta);
                    let t = tilt_from_gravity(&g, psi).expect("non-zero");
                    assert!(t.observable, "phi {phi} psi {psi} theta {theta}");
                    let (p, th) = nearest_equivalent(t.phi_deg, t.theta_deg, phi, theta);
                    let err = (p - phi).abs().max((th - theta).abs());
                    assert!(
                        err < 1e-9,
                        "phi {phi} psi {psi} theta {theta}: got ({p}, {th})"
                    );
                }
            }
        }
    }

    #[test]
    fn estimates_lie_in_documented_ranges() {
        let t = tilt_from_gravity(&gravity_in_arm(60.0 - 180.0, 10.0, 40.0), 10.0).unwrap();
        assert!((t.phi_deg - 60.0).abs() < 1e-9 && (t.theta_deg + 40.0).abs() < 1e-9);
        assert_eq!(tilt_from_gravity(&Vector3::zeros(), 0.0), None);
        assert_eq!(
            tilt_from_gravity(&Vector3::new(f64::NAN, 0.0, 1.0), 0.0),
            None
        );
    }

    #[test]
    fn nearest_equivalent_picks_each_family() {
        // Same pair, wrapped theta.
        assert_eq!(nearest_equivalent(30.0, -170.0, 30.0, 185.0), (30.0, 190.0));
        // Flipped pair: (phi - 180, -theta).
        assert_eq!(
            nearest_equivalent(80.0, 20.0, -100.0, -20.0),
            (-100.0, -20.0)
        );
        // Flipped pair: (phi + 180, -theta + 360).
        assert_eq!(
            nearest_equivalent(-80.0, 100.0, 100.0, 260.0),
            (100.0, 260.0)
        );
        // Nearest, not exact: a small error survives.
        let (p, t) = nearest_equivalent(-88.0, 30.0, 89.0, -31.0);
        assert!((p - 92.0).abs() < 1e-12 && (t + 30.0).abs() < 1e-12);
    }

    #[test]
    fn nearest_equivalent_is_the_same_rotation() {
        for (phi, theta, pc, tc) in [(20.0, 50.0, -160.0, -40.0), (-70.0, -100.0, 110.0, 460.0)] {
            let (p, t) = nearest_equivalent(phi, theta, pc, tc);
            let a = pose_rotation(phi, 33.0, theta);
            let b = pose_rotation(p, 33.0, t);
            assert!(angle_between(&a, &b) < 1e-12);
        }
    }

    #[test]
    fn residual_of_perfect_estimate_is_zero() {
        for (phi, theta, psi) in [(40.0, 120.0, 0.0), (-75.0, -20.0, 60.0)] {
            let t = tilt_from_gravity(&gravity_in_arm(phi, psi, theta), psi).unwrap();
            let r = residual_rotation(t.phi_deg, t.theta_deg, phi, theta, psi);
            assert!(r.angle_deg < 1e-9, "{r:?}");
            // Also through an equivalent pair of the command.
            let r = residual_rotation(phi + 180.0, -theta, phi, theta, psi);
            assert!(r.angle_deg < 1e-9, "{r:?}");
        }
    }

    #[test]
    fn residual_of_known_offsets() {
        // Same axis, theta off by 7 deg: residual is 7 deg about that axis (elevation phi).
        let r = residual_rotation(25.0, 40.0, 25.0, 47.0, -30.0);
        assert!((r.angle_deg - 7.0).abs() < 1e-10 && (r.axis_elevation_deg - 25.0).abs() < 1e-9);
        // Sign of the axis flips so the angle stays positive.
        let r = residual_rotation(25.0, 47.0, 25.0, 40.0, -30.0);
        assert!((r.angle_deg - 7.0).abs() < 1e-10 && (r.axis_elevation_deg + 25.0).abs() < 1e-9);
        // Cross-check a general case against nalgebra directly.
        let r = residual_rotation(10.0, 80.0, -20.0, 95.0, 15.0);
        let q = pose_rotation(10.0, 15.0, 80.0).inverse() * pose_rotation(-20.0, 15.0, 95.0);
        let (axis, angle) = q.axis_angle().expect("non-zero");
        assert!((r.angle_deg - angle.to_degrees()).abs() < 1e-10);
        assert!((r.axis_elevation_deg - axis.z.asin().to_degrees()).abs() < 1e-9);
        assert!(r.angle_deg > 1.0);
    }

    #[test]
    fn roll_pitch_recovers_zyx_angles() {
        for (roll, pitch, yaw) in [
            (20.0f64, -35.0f64, 100.0f64),
            (-70.0, 50.0, -10.0),
            (0.0, 0.0, 0.0),
        ] {
            let r_wa = UnitQuaternion::from_euler_angles(
                roll.to_radians(),
                pitch.to_radians(),
                yaw.to_radians(),
            );
            let a = r_wa.inverse_transform_vector(&Vector3::z());
            let rp = roll_pitch(&a);
            assert!((rp.roll_deg - roll).abs() < 1e-9 && (rp.pitch_deg - pitch).abs() < 1e-9);
        }
    }

    #[test]
    fn roll_pitch_clamps_out_of_range_readings() {
        let rp = roll_pitch(&Vector3::new(-1.02, 0.0, 0.0));
        assert_eq!(rp.pitch_deg, 90.0);
        assert_eq!(rp.roll_deg, 0.0);
        let rp = roll_pitch(&Vector3::new(0.6, 0.85, 0.0));
        assert!((rp.pitch_deg + 36.869_897_645_844_02).abs() < 1e-9);
        assert_eq!(rp.roll_deg, 90.0);
        assert!(
            roll_pitch(&Vector3::new(f64::NAN, 0.0, 1.0))
                .pitch_deg
                .is_nan()
        );
    }
}
