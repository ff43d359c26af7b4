//! Horn's closed-form absolute orientation with unit quaternions (Horn 1987), as the
//! thesis uses it (Sec. 2.1.2, Eqs. 2.2 and 2.4) with the SPEC's correction: the
//! result is `R_SA` itself (measurement = `R_SA` truth), not its inverse.
//!
//! The fit is unweighted and *uncentred*: the inputs are directions (gravity, angular
//! velocity), not point clouds, so no centroid is removed.

use std::fmt;

use nalgebra::{Matrix3, Matrix4, Quaternion, UnitQuaternion, Vector3};

/// Relative threshold below which the geometry counts as degenerate.
///
/// Applied to `sigma_2 / sigma_1` of `M` and to the relative gap between the two
/// largest eigenvalues of `N`. Exactly degenerate inputs (every truth along one
/// direction) land at the round-off level, about `1e-16`; `1e-12` leaves four orders
/// of magnitude of margin above it while still accepting any geometry whose rotation
/// is determined to better than about `1e-4` rad by double-precision arithmetic
/// (the eigenvector error grows like `eps / gap`).
pub const DEGENERACY_THRESHOLD: f64 = 1e-12;

/// Iteration cap for nalgebra's decompositions; the default (0) would loop forever on
/// a matrix that never converges.
const MAX_ITERATIONS: usize = 10_000;

/// Why the rotation is not determined by the data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Degeneracy {
    /// All truth or all measured directions are parallel (or zero): a rotation about
    /// that common direction is free. Carries `sigma_2 / sigma_1` of `M`.
    Parallel {
        /// Second over first singular value of `M` (0 when `M` is zero).
        singular_value_ratio: f64,
    },
    /// The largest eigenvalue of `N` is repeated, so the optimum is a continuum
    /// (e.g. the measurements are a point reflection of an isotropic truth set).
    RepeatedEigenvalue {
        /// `(lambda_1 - lambda_2) / sigma_1(M)`.
        relative_gap: f64,
    },
}

/// Errors of [`horn`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HornError {
    /// No vector pairs were given.
    Empty,
    /// The two slices differ in length.
    LengthMismatch {
        /// Number of truth vectors.
        truth: usize,
        /// Number of measured vectors.
        meas: usize,
    },
    /// A component of pair `index` is NaN or infinite.
    NonFinite {
        /// Index of the first offending pair.
        index: usize,
    },
    /// The geometry does not determine the rotation.
    Degenerate(Degeneracy),
    /// nalgebra's SVD or eigen-decomposition did not converge (not expected for
    /// finite input; reported rather than looping or panicking).
    NoConvergence,
}

impl fmt::Display for HornError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Empty => write!(f, "Horn's method needs at least one vector pair, got none"),
            Self::LengthMismatch { truth, meas } => write!(
                f,
                "Horn's method needs as many measured as truth vectors, got {meas} and {truth}"
            ),
            Self::NonFinite { index } => {
                write!(f, "vector pair {index} contains a NaN or infinite value")
            }
            Self::Degenerate(Degeneracy::Parallel {
                singular_value_ratio,
            }) => write!(
                f,
                "rotation not determined: all directions are parallel \
                 (sigma2/sigma1 = {singular_value_ratio:.1e}, threshold {DEGENERACY_THRESHOLD:.0e})"
            ),
            Self::Degenerate(Degeneracy::RepeatedEigenvalue { relative_gap }) => write!(
                f,
                "rotation not determined: the largest eigenvalue of Horn's N matrix is repeated \
                 (relative gap {relative_gap:.1e}, threshold {DEGENERACY_THRESHOLD:.0e})"
            ),
            Self::NoConvergence => {
                write!(f, "eigen-decomposition in Horn's method did not converge")
            }
        }
    }
}

impl std::error::Error for HornError {}

/// The rotation `R` minimising `sum_i |meas_i - R truth_i|^2` (Horn 1987, unweighted,
/// uncentred), as a unit quaternion with `w >= 0`.
///
/// With `truth_a` the true directions in frame A and `meas_s` the measured ones in S,
/// the result estimates `R_SA`; re-align with its inverse, `R_SA^T meas_S`.
///
/// Only the directions' relative weights matter: each slice is rescaled by its
/// largest component before the sums, which cannot change the argmax but rules out
/// overflow.
///
/// # Errors
/// [`HornError::Empty`], [`HornError::LengthMismatch`], [`HornError::NonFinite`];
/// [`HornError::Degenerate`] when the rotation is not determined (one direction only,
/// all truths or all measurements parallel, or a repeated top eigenvalue of `N`, see
/// [`DEGENERACY_THRESHOLD`]); [`HornError::NoConvergence`] should not occur.
pub fn horn(
    truth_a: &[Vector3<f64>],
    meas_s: &[Vector3<f64>],
) -> Result<UnitQuaternion<f64>, HornError> {
    if truth_a.len() != meas_s.len() {
        return Err(HornError::LengthMismatch {
            truth: truth_a.len(),
            meas: meas_s.len(),
        });
    }
    if truth_a.is_empty() {
        return Err(HornError::Empty);
    }
    // Horn's M = sum truth_i meas_i^T (his r_l r_r^T), in one pass of plain sums (the hot
    // loop: 9 multiply-adds per pair). A non-finite sum means a non-finite input or an
    // overflow; a sum with no normal element means all zero or an underflow. Those rare
    // cases take the careful path: find the bad input, or rescale each set first.
    let mut acc = [0.0f64; 9];
    for (t, s) in truth_a.iter().zip(meas_s) {
        for i in 0..3 {
            for j in 0..3 {
                acc[3 * i + j] += t[i] * s[j];
            }
        }
    }
    let mut m = Matrix3::new(
        acc[0], acc[1], acc[2], acc[3], acc[4], acc[5], acc[6], acc[7], acc[8],
    );
    let m_max = m.amax();
    // (amax skips NaN, so finiteness is checked on every element.)
    if !(m.iter().all(|v| v.is_finite()) && m_max >= 1e-280) {
        if let Some(index) = truth_a
            .iter()
            .zip(meas_s)
            .position(|(t, m)| !t.iter().chain(m.iter()).all(|v| v.is_finite()))
        {
            return Err(HornError::NonFinite { index });
        }
        let scale_t = max_abs(truth_a);
        let scale_m = max_abs(meas_s);
        if scale_t == 0.0 || scale_m == 0.0 {
            return Err(HornError::Degenerate(Degeneracy::Parallel {
                singular_value_ratio: 0.0,
            }));
        }
        m = truth_a
            .iter()
            .zip(meas_s)
            .map(|(t, s)| (t / scale_t) * (s / scale_m).transpose())
            .sum();
    } else {
        // The rotation does not depend on M's scale; a unit scale keeps the
        // decompositions' thresholds meaningful.
        m /= m_max;
    }

    let sigma = m
        .try_svd(false, false, f64::EPSILON, MAX_ITERATIONS)
        .ok_or(HornError::NoConvergence)?
        .singular_values; // descending
    let ratio = if sigma[0] > 0.0 {
        sigma[1] / sigma[0]
    } else {
        0.0
    };
    if ratio <= DEGENERACY_THRESHOLD {
        return Err(HornError::Degenerate(Degeneracy::Parallel {
            singular_value_ratio: ratio,
        }));
    }

    let eigen = nalgebra::SymmetricEigen::try_new(horn_n(&m), f64::EPSILON, MAX_ITERATIONS)
        .ok_or(HornError::NoConvergence)?;
    // Eigenvalues are unordered: find the largest and the runner-up.
    let mut order = [0usize, 1, 2, 3];
    order.sort_by(|&i, &j| eigen.eigenvalues[j].total_cmp(&eigen.eigenvalues[i]));
    let relative_gap = (eigen.eigenvalues[order[0]] - eigen.eigenvalues[order[1]]) / sigma[0];
    if relative_gap <= DEGENERACY_THRESHOLD {
        return Err(HornError::Degenerate(Degeneracy::RepeatedEigenvalue {
            relative_gap,
        }));
    }

    // Eigenvectors are columns; Horn's layout is [w, x, y, z]. nalgebra's
    // Quaternion::new takes w first (unlike Quaternion::from(Vector4), which is x,y,z,w).
    let v = eigen.eigenvectors.column(order[0]);
    let sign = if v[0] < 0.0 { -1.0 } else { 1.0 };
    let q = Quaternion::new(sign * v[0], sign * v[1], sign * v[2], sign * v[3]);
    Ok(UnitQuaternion::from_quaternion(q))
}

/// Horn's symmetric 4x4 matrix `N` from `M = sum r_l r_r^T` (his Eq. for `N` in Sec. 4),
/// rows and columns in quaternion order `[w, x, y, z]`.
fn horn_n(m: &Matrix3<f64>) -> Matrix4<f64> {
    let (sxx, sxy, sxz) = (m[(0, 0)], m[(0, 1)], m[(0, 2)]);
    let (syx, syy, syz) = (m[(1, 0)], m[(1, 1)], m[(1, 2)]);
    let (szx, szy, szz) = (m[(2, 0)], m[(2, 1)], m[(2, 2)]);
    #[rustfmt::skip]
    let n = Matrix4::new(
        sxx + syy + szz, syz - szy,        szx - sxz,        sxy - syx,
        syz - szy,       sxx - syy - szz,  sxy + syx,        szx + sxz,
        szx - sxz,       sxy + syx,        -sxx + syy - szz, syz + szy,
        sxy - syx,       szx + sxz,        syz + szy,        -sxx - syy + szz,
    );
    n
}

fn max_abs(vs: &[Vector3<f64>]) -> f64 {
    vs.iter().map(|v| v.amax()).fold(0.0, f64::max)
}

/// The angle of the rotation taking `a` to `b` (`a^-1 b`), in radians, in `[0, pi]`.
///
/// Computed as `2 atan2(|v|, |w|)` of the relative quaternion, which keeps full
/// precision for small angles (an `acos(w)` form loses it below about `1e-8` rad).
pub fn angle_between(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    let rel = a.inverse() * b;
    2.0 * rel.imag().norm().atan2(rel.w.abs())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Unit};

    /// xorshift64*: a tiny deterministic generator so the tests need no rand crate.
    struct Lcg(u64);
    impl Lcg {
        fn uniform(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
        }
        fn symmetric(&mut self) -> f64 {
            2.0 * self.uniform() - 1.0
        }
        fn vector(&mut self) -> Vector3<f64> {
            Vector3::new(self.symmetric(), self.symmetric(), self.symmetric())
        }
        /// A rotation with a random axis and an angle in [0.3, 3.0] rad (never trivial).
        fn rotation(&mut self) -> UnitQuaternion<f64> {
            let axis = Unit::new_normalize(self.vector() + Vector3::new(0.0, 0.0, 0.1));
            UnitQuaternion::from_axis_angle(&axis, 0.3 + 2.7 * self.uniform())
        }
    }

    fn rotate_all(r: &UnitQuaternion<f64>, vs: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
        vs.iter().map(|v| r * v).collect()
    }

    /// Kabsch via SVD, written independently of Horn's quaternion route.
    fn kabsch(truth: &[Vector3<f64>], meas: &[Vector3<f64>]) -> UnitQuaternion<f64> {
        let h: Matrix3<f64> = truth.iter().zip(meas).map(|(t, m)| t * m.transpose()).sum();
        let svd = h.svd(true, true);
        let (u, v_t) = (svd.u.expect("u requested"), svd.v_t.expect("v requested"));
        let d = (v_t.transpose() * u.transpose()).determinant().signum();
        let r =
            v_t.transpose() * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * u.transpose();
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r))
    }

    #[test]
    fn recovers_random_rotations_noise_free() {
        let mut rng = Lcg(0x9E37_79B9_7F4A_7C15);
        for _ in 0..200 {
            let truth_rot = rng.rotation();
            let n = 3 + (rng.uniform() * 20.0) as usize;
            let truth: Vec<_> = (0..n).map(|_| rng.vector()).collect();
            let est = horn(&truth, &rotate_all(&truth_rot, &truth)).expect("well posed");
            assert!(angle_between(&est, &truth_rot) < 1e-9);
            assert!(est.w >= 0.0);
        }
    }

    #[test]
    fn small_noise_gives_small_error() {
        let mut rng = Lcg(42);
        let noise = 1e-3;
        for _ in 0..50 {
            let truth_rot = rng.rotation();
            let truth: Vec<_> = (0..30).map(|_| rng.vector().normalize()).collect();
            let meas: Vec<_> = rotate_all(&truth_rot, &truth)
                .into_iter()
                .map(|m| m + noise * rng.vector())
                .collect();
            let err = angle_between(&horn(&truth, &meas).expect("well posed"), &truth_rot);
            // 30 unit directions, noise 1e-3 per axis: error ~ 1e-3/sqrt(30), bound at 5x.
            assert!(err < 1e-3, "error {err}");
        }
    }

    #[test]
    fn ninety_degrees_about_123() {
        let axis = Unit::new_normalize(Vector3::new(1.0, 2.0, 3.0));
        let truth_rot = UnitQuaternion::from_axis_angle(&axis, std::f64::consts::FRAC_PI_2);
        let truth = [
            Vector3::x(),
            Vector3::y(),
            Vector3::z(),
            Vector3::new(1.0, -1.0, 0.5),
        ];
        let est = horn(&truth, &rotate_all(&truth_rot, &truth)).expect("well posed");
        assert!(angle_between(&est, &truth_rot) < 1e-12);
        // Check components directly too: [w, x, y, z] = [cos 45, sin 45 * axis].
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let expected = [s, s * axis.x, s * axis.y, s * axis.z];
        let got = [est.w, est.i, est.j, est.k];
        for (g, e) in got.iter().zip(expected) {
            assert!((g - e).abs() < 1e-12, "{got:?} vs {expected:?}");
        }
        let angle_deg = 2.0 * est.imag().norm().atan2(est.w).to_degrees();
        assert!((angle_deg - 90.0).abs() < 1e-10);
        // And it acts on a vector as the truth does.
        assert!((est * Vector3::x() - truth_rot * Vector3::x()).norm() < 1e-12);
    }

    #[test]
    fn agrees_with_kabsch_svd() {
        let mut rng = Lcg(7);
        for _ in 0..100 {
            let truth_rot = rng.rotation();
            let truth: Vec<_> = (0..10).map(|_| rng.vector()).collect();
            // Large noise, so both solve a genuinely non-exact problem.
            let meas: Vec<_> = rotate_all(&truth_rot, &truth)
                .into_iter()
                .map(|m| m + 0.2 * rng.vector())
                .collect();
            let est = horn(&truth, &meas).expect("well posed");
            assert!(angle_between(&est, &kabsch(&truth, &meas)) < 1e-9);
        }
    }

    #[test]
    fn two_non_parallel_directions_suffice() {
        let truth_rot = UnitQuaternion::from_euler_angles(0.4, -1.1, 2.0);
        let truth = [Vector3::new(0.0, 0.0, 1.0), Vector3::new(0.6, 0.0, 0.8)];
        let est = horn(&truth, &rotate_all(&truth_rot, &truth)).expect("well posed");
        assert!(angle_between(&est, &truth_rot) < 1e-9);
    }

    #[test]
    fn a_single_pair_and_a_repeated_top_eigenvalue_are_named_degeneracies() {
        // One pair leaves the rotation about it free; meas = -truth for an isotropic set
        // fits every 180-degree rotation equally.
        let single = horn(
            &[Vector3::new(0.1, 0.2, 0.97)],
            &[Vector3::new(0.0, 0.3, 0.95)],
        );
        let axes = [Vector3::x(), Vector3::y(), Vector3::z()];
        let flipped = horn(&axes, &axes.map(|v| -v));
        assert!(
            matches!(
                single,
                Err(HornError::Degenerate(Degeneracy::Parallel { .. }))
            ),
            "{single:?}"
        );
        assert!(
            matches!(
                flipped,
                Err(HornError::Degenerate(Degeneracy::RepeatedEigenvalue { .. }))
            ),
            "{flipped:?}"
        );
    }

    #[test]
    fn parallel_truths_are_degenerate_even_with_noisy_measurements() {
        // One static hold repeated: the truth never changes, the measurements jitter.
        let g = Vector3::new(0.0, 0.0, 1.0);
        let truth = [g, g, g, 2.0 * g, -g];
        let meas = [
            Vector3::new(0.01, 0.0, 1.0),
            Vector3::new(0.0, -0.02, 1.0),
            Vector3::new(0.003, 0.004, 0.99),
            Vector3::new(0.0, 0.0, 2.0),
            Vector3::new(0.0, 0.01, -1.0),
        ];
        let err = horn(&truth, &meas).expect_err("rotation about g is free");
        assert!(matches!(err, HornError::Degenerate(_)), "{err}");
    }

    #[test]
    fn malformed_inputs_are_errors() {
        let v = Vector3::new(1.0, 0.0, 0.0);
        assert_eq!(horn(&[], &[]), Err(HornError::Empty));
        assert_eq!(
            horn(&[v, v], &[v]),
            Err(HornError::LengthMismatch { truth: 2, meas: 1 })
        );
        let bad = Vector3::new(0.0, f64::NAN, 1.0);
        assert_eq!(
            horn(&[v, v, v], &[v, v, bad]),
            Err(HornError::NonFinite { index: 2 })
        );
        let inf = Vector3::new(f64::INFINITY, 0.0, 1.0);
        assert_eq!(horn(&[inf], &[v]), Err(HornError::NonFinite { index: 0 }));
        let zero = Vector3::zeros();
        assert!(matches!(
            horn(&[zero, zero], &[v, Vector3::y()]),
            Err(HornError::Degenerate(_))
        ));
        // Every error has a readable message.
        assert!(HornError::Empty.to_string().contains("none"));
    }

    #[test]
    fn huge_and_tiny_scales_do_not_overflow() {
        let truth_rot = UnitQuaternion::from_euler_angles(-0.7, 0.2, 1.3);
        let truth = [Vector3::x(), Vector3::y(), Vector3::new(0.3, 0.5, 0.8)];
        let big: Vec<_> = truth.iter().map(|v| v * 1e300).collect();
        let tiny: Vec<_> = rotate_all(&truth_rot, &truth)
            .iter()
            .map(|v| v * 1e-300)
            .collect();
        let est = horn(&big, &tiny).expect("scale does not matter");
        assert!(angle_between(&est, &truth_rot) < 1e-9);
    }

    #[test]
    fn angle_between_is_precise_for_small_angles() {
        let axis = Unit::new_normalize(Vector3::new(-2.0, 1.0, 0.5));
        let a = UnitQuaternion::from_axis_angle(&axis, 1.0);
        for angle in [1e-12, 1e-9, 0.5, 3.0] {
            let b = a * UnitQuaternion::from_axis_angle(&axis, angle);
            assert!((angle_between(&a, &b) - angle).abs() <= 1e-15 + 1e-12 * angle);
        }
        // q and -q are the same rotation.
        let neg = UnitQuaternion::new_unchecked(-a.into_inner());
        assert!(angle_between(&a, &neg) < 1e-15);
    }
}
