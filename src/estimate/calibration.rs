//! Full calibration (beyond the thesis): the affine model of the SPEC's error chain,
//! fitted by linear least squares on the per-segment means, then split into rotation,
//! non-orthogonality and scale; for an accelerometer on a static grid, the
//! orientation-dependent bias field is fitted with it.
//!
//! Model per sensor axis `j` and segment `i` (`t_i` the mean true input in A, `d_i` the
//! gravity direction in S):
//!
//! ```text
//! mean_meas_ij = (M t_i)_j + b_j + sum_k c_jk Y_k(d_i),   M = D T R_SA
//! ```
//!
//! - `M` and `b` by ordinary least squares per axis; `M = D T R_SA` is split by
//!   Gram-Schmidt on M's rows ([`decompose`]): `T`'s rows are the sensitive axes in S with
//!   S's x axis as the reference and its y axis in S's x-y plane (SPEC), so `D T` is lower
//!   triangular with a positive diagonal and the split is unique.
//! - `Y_k` are the generator's harmonics ([`crate::sensor::bias_field::harmonics`]: degree
//!   2..L, unit RMS over the sphere, same order), so the coefficients compare one to one
//!   with the manifest's. Degrees 0 and 1 would duplicate `b` and `M`; on unit inputs
//!   (gravity) the harmonics of degree >= 2 are orthogonal to both over the sphere, so the
//!   split is identifiable on a grid that covers the sphere.
//! - `d_i = R_SA t_i / |t_i|` needs `R_SA`, itself fitted. The span of the harmonics of
//!   degrees 2..L is closed under rotation, so `M` and `b` do not depend on the rotation
//!   used for the directions; the coefficients do (they are in S). The fit starts from the
//!   affine fit's rotation and is repeated with each new one until it stops moving (in
//!   practice the second pass), at most [`FIELD_ITERATIONS`] times: a deterministic
//!   function of the means.
//! - The field's degree is not read from any truth: [`field_degree`] takes the highest
//!   degree up to [`MAX_FIT_DEGREE`] that leaves at least [`SEGMENTS_PER_PARAMETER`]
//!   segments per fitted parameter and keeps the normal matrix well conditioned.
//!
//! The gyroscope gets the affine part only: its bias field is evaluated at a gravity
//! direction that turns during each rotation, which the segment means average out.

use crate::frames::quat_to_wxyz;
use crate::sensor::bias_field;
use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, UnitQuaternion, Vector3};
use serde::Serialize;

/// Highest bias-field degree fitted.
pub const MAX_FIT_DEGREE: usize = 4;
/// Segments required per fitted parameter (per axis) before a degree is used.
pub const SEGMENTS_PER_PARAMETER: usize = 4;
/// Most re-fits with the rotation of the previous fit (the field's directions depend on it).
pub const FIELD_ITERATIONS: usize = 50;
/// The re-fits stop once the rotation moves less than this, radians.
pub const FIELD_CONVERGED_RAD: f64 = 1e-13;
/// Smallest ratio of the normal matrix' eigenvalues accepted (relative conditioning).
pub const MIN_EIGEN_RATIO: f64 = 1e-9;

/// Why no g-sensitivity is fitted without an accelerometer.
pub const G_NOT_FITTED_NO_ACCEL: &str =
    "not fitted: needs the accelerometer's readings on the same trajectory";

/// Why the segments do not determine a calibration; the text (the report's
/// `calibration_not_applicable`) starts with "not applicable".
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CalibrationError {
    /// No more segments than parameters per axis.
    #[error(
        "not applicable: {segments} segment{} for {parameters} parameters per axis; the calibration needs more segments than parameters",
        if *.segments == 1 { "" } else { "s" }
    )]
    TooFewSegments {
        /// Segments given.
        segments: usize,
        /// Parameters per axis.
        parameters: usize,
    },
    /// The normal matrix is singular or too badly conditioned.
    #[error(
        "not applicable: the affine calibration meas = M true + b is not determined by these segments (their true inputs do not span 3-D space with an offset)"
    )]
    NotDetermined,
    /// The fitted `M` holds a reflection, so it is no `D T R_SA`.
    #[error("not applicable: the fitted M is not D T R_SA with positive scale (a reflection)")]
    Reflection,
}

/// Decomposes an affine calibration `M = D T R_SA` (`D T` lower triangular with a positive
/// diagonal: Gram-Schmidt on the rows of M) into `R_SA`, `s`, `[a, b, c]`. `None` when M
/// is singular or contains a reflection.
pub fn decompose(m: &Matrix3<f64>) -> Option<(Matrix3<f64>, [f64; 3], [f64; 3])> {
    let rows: [Vector3<f64>; 3] = std::array::from_fn(|j| m.row(j).transpose());
    let n: [f64; 3] = std::array::from_fn(|j| rows[j].norm());
    let q0 = rows[0] / n[0];
    let u1 = rows[1] - rows[1].dot(&q0) * q0;
    let q1 = u1 / u1.norm();
    let u2 = rows[2] - rows[2].dot(&q0) * q0 - rows[2].dot(&q1) * q1;
    let q2 = u2 / u2.norm();
    let r = Matrix3::from_rows(&[q0.transpose(), q1.transpose(), q2.transpose()]);
    if !r.iter().all(|v| v.is_finite()) || r.determinant() <= 0.0 {
        return None;
    }
    let scale = n.map(|v| v - 1.0);
    let abc = [
        (rows[1].dot(&q0) / n[1]).asin(),
        (rows[2].dot(&q0) / n[2]).asin(),
        (rows[2].dot(&q1) / n[2]).asin(),
    ];
    Some((r, scale, abc))
}

/// A least-squares fit of the model, per axis, with fixed regressors.
#[derive(Debug, Clone)]
pub struct LinearFit {
    /// Bias-field degree (0: affine only).
    pub degree: usize,
    /// Whether the acceleration in A is a regressor (g-sensitivity).
    pub g_sensitivity: bool,
    /// Regressors per segment: `[t_x, t_y, t_z, 1, (a_x, a_y, a_z,) Y_k(d)...]`.
    pub design: Vec<DVector<f64>>,
    /// `(X^T X)^-1`.
    pub normal_inverse: DMatrix<f64>,
    /// Parameters per sensor axis, in the regressors' order.
    pub theta: [DVector<f64>; 3],
    /// `M`, from the first three parameters of each axis.
    pub m: Matrix3<f64>,
    /// `R_SA` from M.
    pub r_sa: Matrix3<f64>,
    /// Scale-factor errors `s` from M.
    pub scale: [f64; 3],
    /// Non-orthogonality `[a, b, c]` from M, radians.
    pub nonorthogonality_rad: [f64; 3],
}

impl LinearFit {
    /// Number of parameters per axis.
    pub fn parameters(&self) -> usize {
        self.field_offset() + bias_field::harmonic_count(self.degree)
    }

    /// Index of the first field coefficient in each axis' parameters.
    pub fn field_offset(&self) -> usize {
        if self.g_sensitivity { 7 } else { 4 }
    }

    /// g-sensitivity in S (rows: sensor axes; columns: acceleration in S), `G = G_A R_SA^T`
    /// from the fitted columns `G_A` on the acceleration in A.
    pub fn g_sensitivity_s(&self) -> Option<Matrix3<f64>> {
        self.g_sensitivity.then(|| {
            let g_a = Matrix3::from_fn(|j, k| self.theta[j][4 + k]);
            g_a * self.r_sa.transpose()
        })
    }

    /// The model's value at segment `i`.
    pub fn model(&self, i: usize) -> Vector3<f64> {
        Vector3::from_fn(|j, _| self.design[i].dot(&self.theta[j]))
    }
}

/// The affine part of a fit, `M t + b (+ G_A a)`, to evaluate at segments it was not
/// fitted on (the time offset's ramps).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AffineModel {
    /// `M = D T R_SA`.
    pub m: Matrix3<f64>,
    /// `b0`.
    pub b: Vector3<f64>,
    /// g-sensitivity on the acceleration in A (rows: sensor axes), when fitted.
    pub g_a: Option<Matrix3<f64>>,
}

impl AffineModel {
    /// The affine part of `fit`.
    pub fn of(fit: &LinearFit) -> AffineModel {
        AffineModel {
            m: fit.m,
            b: Vector3::from_fn(|j, _| fit.theta[j][3]),
            g_a: fit
                .g_sensitivity
                .then(|| Matrix3::from_fn(|j, k| fit.theta[j][4 + k])),
        }
    }

    /// The model at true input `t` (in A) with mean acceleration `accel_a` (in A, g).
    pub fn at(&self, t: &Vector3<f64>, accel_a: Option<&Vector3<f64>>) -> Vector3<f64> {
        let g = match (&self.g_a, accel_a) {
            (Some(g), Some(a)) => g * a,
            _ => Vector3::zeros(),
        };
        self.m * t + self.b + g
    }
}

/// The regressors of one segment; `r_sa` turns the input into S for the field's direction.
fn regressors(
    t: &Vector3<f64>,
    accel: Option<&Vector3<f64>>,
    degree: usize,
    r_sa: &Matrix3<f64>,
    h: &mut Vec<f64>,
) -> DVector<f64> {
    let d = r_sa * t.normalize();
    bias_field::harmonics(degree, [d.x, d.y, d.z], h);
    let offset = if accel.is_some() { 7 } else { 4 };
    let mut x = DVector::zeros(offset + h.len());
    x[0] = t.x;
    x[1] = t.y;
    x[2] = t.z;
    x[3] = 1.0;
    if let Some(a) = accel {
        x[4] = a.x;
        x[5] = a.y;
        x[6] = a.z;
    }
    for (k, v) in h.iter().enumerate() {
        x[offset + k] = *v;
    }
    x
}

/// The regressors of every segment and `(X^T X)^-1`, if the normal matrix is well
/// conditioned.
fn design_and_inverse(
    truths: &[Vector3<f64>],
    accel: Option<&[Vector3<f64>]>,
    degree: usize,
    r_sa: &Matrix3<f64>,
) -> Result<(Vec<DVector<f64>>, DMatrix<f64>), CalibrationError> {
    let mut h = Vec::new();
    let design: Vec<DVector<f64>> = truths
        .iter()
        .enumerate()
        .map(|(i, t)| regressors(t, accel.map(|a| &a[i]), degree, r_sa, &mut h))
        .collect();
    let p = design.first().map_or(4, |x| x.len());
    if design.len() <= p {
        return Err(CalibrationError::TooFewSegments {
            segments: design.len(),
            parameters: p,
        });
    }
    let mut xtx = DMatrix::<f64>::zeros(p, p);
    for x in &design {
        xtx.ger(1.0, x, x, 1.0);
    }
    let eig = xtx.clone().symmetric_eigenvalues();
    let (lo, hi) = (eig.min(), eig.max());
    if !lo.is_finite() || lo <= MIN_EIGEN_RATIO * hi {
        return Err(CalibrationError::NotDetermined);
    }
    let inv = xtx.try_inverse().ok_or(CalibrationError::NotDetermined)?;
    Ok((design, inv))
}

/// One least-squares pass with the field's directions from `r_sa`.
fn fit_once(
    truths: &[Vector3<f64>],
    accel: Option<&[Vector3<f64>]>,
    means: &[Vector3<f64>],
    degree: usize,
    r_sa: &Matrix3<f64>,
) -> Result<LinearFit, CalibrationError> {
    let (design, normal_inverse) = design_and_inverse(truths, accel, degree, r_sa)?;
    let p = normal_inverse.nrows();
    let theta: [DVector<f64>; 3] = std::array::from_fn(|j| {
        let xty: DVector<f64> = design
            .iter()
            .zip(means)
            .fold(DVector::zeros(p), |acc, (x, m)| acc + x * m[j]);
        &normal_inverse * xty
    });
    let m = Matrix3::from_fn(|j, k| theta[j][k]);
    let (r, scale, nonorthogonality_rad) = decompose(&m).ok_or(CalibrationError::Reflection)?;
    Ok(LinearFit {
        degree,
        g_sensitivity: accel.is_some(),
        design,
        normal_inverse,
        theta,
        m,
        r_sa: r,
        scale,
        nonorthogonality_rad,
    })
}

/// Fits the model of `degree` (0: affine only) to the segment means; with `accel` (the
/// mean acceleration reading in A per segment, from the accelerometer riding with a
/// gyroscope) g-sensitivity columns too.
///
/// # Errors
/// [`CalibrationError`] when the segments do not determine it.
pub fn fit(
    truths: &[Vector3<f64>],
    accel: Option<&[Vector3<f64>]>,
    means: &[Vector3<f64>],
    degree: usize,
) -> Result<LinearFit, CalibrationError> {
    let first = fit_once(truths, accel, means, 0, &Matrix3::identity())?;
    if degree < 2 {
        return Ok(first);
    }
    let mut f = fit_once(truths, accel, means, degree, &first.r_sa)?;
    for _ in 1..FIELD_ITERATIONS {
        let next = fit_once(truths, accel, means, degree, &f.r_sa)?;
        let moved = Rotation3::from_matrix_unchecked(next.r_sa * f.r_sa.transpose()).angle();
        f = next;
        if moved < FIELD_CONVERGED_RAD {
            break;
        }
    }
    Ok(f)
}

/// The bias-field degree fitted to these segments: the highest up to [`MAX_FIT_DEGREE`]
/// with [`SEGMENTS_PER_PARAMETER`] segments per parameter and a well-conditioned normal
/// matrix; 0 when no degree >= 2 qualifies or the inputs are not unit directions (a
/// gyroscope's rates).
pub fn field_degree(truths: &[Vector3<f64>], static_directions: bool) -> usize {
    if !static_directions {
        return 0;
    }
    (2..=MAX_FIT_DEGREE)
        .rev()
        .find(|&l| {
            truths.len() >= SEGMENTS_PER_PARAMETER * (4 + bias_field::harmonic_count(l))
                && design_and_inverse(truths, None, l, &Matrix3::identity()).is_ok()
        })
        .unwrap_or(0)
}

/// The fitted bias field.
#[derive(Debug, Clone, Serialize)]
pub struct FittedField {
    /// Degree L fitted (harmonics of degree 2..=L, the generator's order).
    pub degree: usize,
    /// Coefficients per axis x, y, z, in the sensor's unit.
    pub coefficients: [Vec<f64>; 3],
    /// RMS over the sphere per axis: the root-sum-square of the coefficients.
    pub rms: [f64; 3],
}

/// `<sensor>.calibration` in `report.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Calibration {
    /// The model fitted.
    pub model: String,
    /// `R_SA`, `[w, x, y, z]`.
    pub misalignment_quat: [f64; 4],
    /// Rotation angle of `R_SA`, degrees.
    pub misalignment_angle_deg: f64,
    /// Angle between Horn's rotation and this one, degrees: what the thesis' Horn-only
    /// step absorbs of scale, non-orthogonality, bias and bias field on this grid.
    pub horn_difference_deg: Option<f64>,
    /// Scale-factor errors `s` (`D = diag(1 + s)`).
    pub scale: [f64; 3],
    /// Non-orthogonality `[a, b, c]`, radians.
    pub nonorthogonality_rad: [f64; 3],
    /// Constant bias `b0`.
    pub bias: [f64; 3],
    /// The orientation-dependent bias, when fitted.
    pub bias_field: Option<FittedField>,
    /// g-sensitivity in the sensor's unit per g (rows: sensor axes; columns: acceleration
    /// in S), when fitted (a gyroscope with an accelerometer on the same trajectory).
    pub g_sensitivity: Option<[[f64; 3]; 3]>,
    /// Why no g-sensitivity was fitted, when it was not.
    pub g_sensitivity_not_fitted: Option<String>,
    /// Positions (in the benchmarked segments) of the segments fitted (not written).
    #[serde(skip)]
    pub used: Vec<usize>,
    /// The mean accelerations in A the g-sensitivity was fitted against (not written:
    /// they are the accelerometer's own `mean_true`); validation reuses them.
    #[serde(skip)]
    pub accel_regressors: Option<Vec<Vector3<f64>>>,
    /// Why no field was fitted, when it was not.
    pub bias_field_not_fitted: Option<String>,
    /// RMS per axis of the segment means' residuals after the full calibration (beside
    /// the thesis' after-Horn `bias_rms`).
    pub residual_bias_rms: [f64; 3],
    /// Segments fitted.
    pub segments: usize,
    /// The fit's affine part (not written: it is `misalignment`, `scale`,
    /// `nonorthogonality_rad`, `bias` and `g_sensitivity` above, composed).
    #[serde(skip)]
    pub affine: AffineModel,
}

/// Runs the full calibration on segment means; `horn` is the thesis' rotation, if any.
///
/// # Errors
/// [`CalibrationError`] when the segments do not determine the model.
pub fn calibrate(
    truths: &[Vector3<f64>],
    means: &[Vector3<f64>],
    static_directions: bool,
    accel: Option<&[Vector3<f64>]>,
    horn: Option<&UnitQuaternion<f64>>,
) -> Result<Calibration, CalibrationError> {
    let degree = field_degree(truths, static_directions);
    // g-sensitivity where the accelerometer's readings are known and determine it.
    let (f, g_sensitivity_not_fitted) = match accel {
        None => (
            fit(truths, None, means, degree)?,
            Some(G_NOT_FITTED_NO_ACCEL.to_string()),
        ),
        Some(a) => match fit(truths, Some(a), means, degree) {
            Ok(f) => (f, None),
            Err(_) => (
                fit(truths, None, means, degree)?,
                Some("not determined by these segments: their mean accelerations do not vary independently of the inputs".into()),
            ),
        },
    };
    let (r, scale, abc) = (f.r_sa, f.scale, f.nonorthogonality_rad);
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    let nres = truths.len() as f64;
    let residual_bias_rms: [f64; 3] = std::array::from_fn(|j| {
        (means
            .iter()
            .enumerate()
            .map(|(i, m)| (m[j] - f.model(i)[j]).powi(2))
            .sum::<f64>()
            / nres)
            .sqrt()
    });
    let bias_field = (degree >= 2).then(|| {
        let coefficients: [Vec<f64>; 3] =
            std::array::from_fn(|j| f.theta[j].iter().skip(f.field_offset()).copied().collect());
        let rms =
            std::array::from_fn(|j| coefficients[j].iter().map(|c| c * c).sum::<f64>().sqrt());
        FittedField {
            degree,
            coefficients,
            rms,
        }
    });
    let bias_field_not_fitted = bias_field.is_none().then(|| {
        if static_directions {
            format!(
                "fewer than {SEGMENTS_PER_PARAMETER} segments per parameter for degree 2 ({} segments), or the directions do not determine it",
                truths.len()
            )
        } else {
            "not fitted for rotations: the gravity direction the field depends on turns inside each segment".into()
        }
    });
    let model = format!(
        "mean_meas = D T R_SA mean_true + b0{}{}; linear least squares per axis",
        if f.g_sensitivity {
            " + G R_SA mean_accel_A"
        } else {
            ""
        },
        if bias_field.is_some() {
            " + f(g_S), f of degree 2..L (the generator's harmonics)"
        } else {
            ""
        }
    );
    Ok(Calibration {
        model,
        used: (0..truths.len()).collect(),
        accel_regressors: f.g_sensitivity.then(|| accel.map(<[_]>::to_vec)).flatten(),
        g_sensitivity: f
            .g_sensitivity_s()
            .map(|g| std::array::from_fn(|j| std::array::from_fn(|k| g[(j, k)]))),
        g_sensitivity_not_fitted,
        misalignment_quat: quat_to_wxyz(&q),
        misalignment_angle_deg: q.angle().to_degrees(),
        horn_difference_deg: horn.map(|h| super::angle_between(h, &q).to_degrees()),
        scale,
        nonorthogonality_rad: abc,
        bias: [f.theta[0][3], f.theta[1][3], f.theta[2][3]],
        bias_field,
        bias_field_not_fitted,
        residual_bias_rms,
        segments: truths.len(),
        affine: AffineModel::of(&f),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensor::bias_field::{evaluate, fibonacci_sphere, harmonic_count};

    /// A non-trivial truth: 25 deg about a skew axis, scale, non-orthogonality, bias and
    /// a degree-3 field; noise-free means on 300 directions over the sphere.
    /// Truth directions, their noise-free means, `R_SA` and the field's coefficients.
    type Grid = (
        Vec<Vector3<f64>>,
        Vec<Vector3<f64>>,
        Matrix3<f64>,
        [Vec<f64>; 3],
    );

    fn truth_grid(degree: usize) -> Grid {
        let axis = nalgebra::Unit::new_normalize(Vector3::new(0.3, -1.0, 0.6));
        let r = Rotation3::from_axis_angle(&axis, 25f64.to_radians()).into_inner();
        let (s, [a, b, c]) = ([0.01, -0.02, 0.005], [0.002, -0.003, 0.001f64]);
        let t = Matrix3::new(
            1.0,
            0.0,
            0.0,
            a.sin(),
            a.cos(),
            0.0,
            b.sin(),
            c.sin(),
            (1.0 - b.sin().powi(2) - c.sin().powi(2)).sqrt(),
        );
        let d = Matrix3::from_diagonal(&Vector3::new(1.0 + s[0], 1.0 + s[1], 1.0 + s[2]));
        let m = d * t * r;
        let n = harmonic_count(degree);
        let coef: [Vec<f64>; 3] = std::array::from_fn(|j| {
            (0..n)
                .map(|k| 0.004 * (((k * 7 + j * 3) % 11) as f64 - 5.0) / 5.0)
                .collect()
        });
        let bias = Vector3::new(0.03, -0.05, 0.02);
        let mut scratch = Vec::new();
        let truths: Vec<Vector3<f64>> = fibonacci_sphere(300)
            .into_iter()
            .map(Vector3::from)
            .collect();
        let means = truths
            .iter()
            .map(|t| {
                let g_s = r * t;
                let f = evaluate(degree, &coef, [g_s.x, g_s.y, g_s.z], &mut scratch);
                m * t + bias + Vector3::from(f)
            })
            .collect();
        (truths, means, r, coef)
    }

    #[test]
    fn recovers_every_parameter_of_a_noise_free_model() {
        let (truths, means, r, coef) = truth_grid(3);
        let cal = calibrate(&truths, &means, true, None, None).unwrap();
        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
        let est = crate::frames::quat_from_wxyz(cal.misalignment_quat).unwrap();
        // By angle against a 25-degree truth: a component-order slip would show here.
        let err = super::super::angle_between(&est, &q);
        assert!(err < 1e-9, "{err}");
        assert!((cal.misalignment_angle_deg - 25.0).abs() < 1e-7);
        for (e, t) in cal.scale.iter().zip([0.01, -0.02, 0.005]) {
            assert!((e - t).abs() < 1e-9, "{e} {t}");
        }
        for (e, t) in cal.nonorthogonality_rad.iter().zip([0.002, -0.003, 0.001]) {
            assert!((e - t).abs() < 1e-9, "{e} {t}");
        }
        for (e, t) in cal.bias.iter().zip([0.03, -0.05, 0.02]) {
            assert!((e - t).abs() < 1e-9);
        }
        let field = cal.bias_field.unwrap();
        assert_eq!(field.degree, MAX_FIT_DEGREE);
        for j in 0..3 {
            // Degree 3 fitted as degree 4: the degree-4 coefficients are zero.
            for (k, c) in field.coefficients[j].iter().enumerate() {
                let want = coef[j].get(k).copied().unwrap_or(0.0);
                assert!((c - want).abs() < 1e-9, "axis {j} k {k}: {c} vs {want}");
            }
            assert!(cal.residual_bias_rms[j] < 1e-10);
        }
    }

    #[test]
    fn an_affine_only_fit_cannot_explain_a_field() {
        // Power: without the field the residual is the field's RMS on these directions.
        let (truths, means, _, coef) = truth_grid(3);
        let affine = fit(&truths, None, &means, 0).unwrap();
        let rms: f64 = coef[0].iter().map(|c| c * c).sum::<f64>().sqrt();
        let res = (truths.len() as f64).recip()
            * (0..truths.len())
                .map(|i| (means[i][0] - affine.model(i)[0]).powi(2))
                .sum::<f64>();
        assert!(res.sqrt() > 0.5 * rms, "{} vs {rms}", res.sqrt());
    }

    #[test]
    fn rates_and_few_segments_fit_no_field() {
        let (truths, _, _, _) = truth_grid(2);
        assert_eq!(field_degree(&truths, false), 0);
        assert_eq!(field_degree(&truths[..20], true), 0);
        assert_eq!(field_degree(&truths[..40], true), 2);
        // Every direction one way: nothing is determined.
        let one = vec![Vector3::new(0.0, 0.0, 1.0); 50];
        let why = fit(&one, None, &one, 0).unwrap_err();
        assert_eq!(why, CalibrationError::NotDetermined);
        assert!(why.to_string().starts_with("not applicable"));
    }
}
