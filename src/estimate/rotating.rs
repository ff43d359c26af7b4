//! Scale and non-linearity beyond 1 g from a rotating arm (protocol `rotating_arm`), and
//! the radius each axis measures: pure functions of the segment means and the commanded
//! spins (rate, radius, mounting), as the lab knows them.
//!
//! On a spin at plateau rate `omega` with axis j radial (outward sign `sigma = +-1`), the
//! radial axis reads `y = b + (1 + s) a + k a^2` with `a = sigma omega^2 R / g` (g), the
//! centripetal specific force the commanded radius `R` gives; `b` holds the bias and the
//! constant cross-axis share of gravity (the spin axis, common to the `+j` and `-j`
//! mountings). Per axis, weighted least squares of the means on `[1, a, a^2]` (weights the
//! sample counts) over its rest and spin segments gives `c = (b, 1 + s, k)`:
//!
//! - scale (radius given): `s = c_1 - 1`;
//! - non-linearity (radius given): `pct_fs = 100 k range` (the second-order term at a
//!   full-scale input, in % of full scale, the scenario's definition);
//! - radius as the axis measures it (radius estimated): `c_1 R`, which is `(1 + s) R`: on a
//!   turntable the scale and the radius are one product, so the radius is estimated only
//!   with the scale taken as 1 (or the scale with the radius given), never both.
//!
//! Each comes with its linearised sd, `sigma_j^2 (X^T W X)^-1` with `sigma_j` the pooled
//! within-segment sd of the axis. Segments whose mean lies within 2 % of full scale of the
//! converter's limit are left out (saturation would bend the line).

use crate::dataset::read::SegmentStats;
use crate::scenario::{ArmSpec, Motion};
use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

/// The fraction of full scale a segment mean may reach and still be fitted.
pub const SATURATION_MARGIN: f64 = 0.98;

/// One axis' fit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AxisFit {
    /// Segments fitted.
    pub segments: Vec<u64>,
    /// Their commanded centripetal specific force on this axis, g.
    pub applied_g: Vec<f64>,
    /// Their mean reading on this axis, g.
    pub mean_g: Vec<f64>,
    /// `(b, 1 + s, k)`: offset (g), slope, second-order coefficient (1/g).
    pub coefficients: [f64; 3],
    /// Linearised sd of each coefficient.
    pub coefficient_sd: [f64; 3],
    /// Scale-factor error `s = c_1 - 1` (radius given).
    pub scale: f64,
    /// Its sd.
    pub scale_sd: f64,
    /// Non-linearity, % of full scale (radius given).
    pub nonlinearity_pct_fs: f64,
    /// Its sd.
    pub nonlinearity_pct_fs_sd: f64,
    /// The radius this axis measures with its scale taken as 1, metres: `(1 + s) R`.
    pub radius_m: f64,
    /// Its sd.
    pub radius_m_sd: f64,
    /// The pooled within-segment sd of the axis, g.
    pub noise_sd_g: f64,
}

/// The rotating-arm estimate of one accelerometer: per axis a fit, or why not.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RotatingArmEstimate {
    /// The commanded radius, metres.
    pub radius_m: f64,
    /// The full scale the non-linearity is stated against, g.
    pub range_g: f64,
    /// Per axis x, y, z.
    pub axes: [Result<AxisFit, String>; 3],
}

/// A spin segment's radial axis, outward sign, plateau rate (rad/s) and radius (m).
pub fn spin_geometry(motion: &Motion) -> Option<(usize, f64, f64, f64)> {
    let Motion::Spin {
        radius_a_m,
        rate_dps,
        ..
    } = *motion
    else {
        return None;
    };
    let r = Vector3::from(radius_a_m);
    let j = r.iamax();
    (r[j] != 0.0).then(|| (j, r[j].signum(), rate_dps.to_radians(), r.norm()))
}

/// The commanded centripetal specific force on the radial axis, g: `sigma omega^2 R / g`.
pub fn applied_g(sign: f64, omega_rad_s: f64, radius_m: f64, gravity_mps2: f64) -> f64 {
    sign * omega_rad_s * omega_rad_s * radius_m / gravity_mps2
}

/// The weighted least-squares operator of the fit: `L = (X^T W X)^-1 X^T W` (3 x n) and
/// `(X^T W X)^-1`, for regressors `[1, a, a^2]` and weights `w`; None when singular.
pub fn fit_operator(a: &[f64], w: &[f64]) -> Option<(Vec<[f64; 3]>, Matrix3<f64>)> {
    let row = |x: f64| Vector3::new(1.0, x, x * x);
    let mut n = Matrix3::zeros();
    for (x, wi) in a.iter().zip(w) {
        let r = row(*x);
        n += *wi * r * r.transpose();
    }
    // Scale-free conditioning test: a regressor set that does not span three
    // dimensions (fewer than three distinct accelerations) is refused.
    let d = Matrix3::from_diagonal(&n.diagonal().map(|v| 1.0 / v.sqrt()));
    let scaled = d * n * d;
    let eig = scaled.symmetric_eigenvalues();
    // NaN (a non-finite weight or acceleration) is refused too.
    if eig.min().is_nan() || eig.min() <= 1e-10 {
        return None;
    }
    let inv = d * scaled.try_inverse()? * d;
    let ops = a
        .iter()
        .zip(w)
        .map(|(x, wi)| {
            let l = inv * row(*x) * *wi;
            [l[0], l[1], l[2]]
        })
        .collect();
    Some((ops, inv))
}

/// The fitted coefficients of `y` under operator `ops`.
pub fn apply(ops: &[[f64; 3]], y: &[f64]) -> [f64; 3] {
    let mut c = [0.0; 3];
    for (l, yi) in ops.iter().zip(y) {
        for k in 0..3 {
            c[k] += l[k] * yi;
        }
    }
    c
}

/// The segments of axis `j` the fit uses: `(index into segs, applied g)`, rest segments
/// of the mountings where j is radial included (applied 0).
pub fn axis_points(
    arm: &ArmSpec,
    segs: &[SegmentStats],
    j: usize,
    gravity_mps2: f64,
    range_g: f64,
) -> Vec<(usize, f64)> {
    segs.iter()
        .enumerate()
        .filter_map(|(i, s)| {
            let seg = arm.segments.get(s.segment as usize)?;
            let (axis, sign, omega, r) = spin_geometry(&seg.motion)?;
            let saturated = s.mean_meas.amax() > SATURATION_MARGIN * range_g;
            (axis == j && s.count >= 2 && !saturated)
                .then(|| (i, applied_g(sign, omega, r, gravity_mps2)))
        })
        .collect()
}

/// The rotating-arm estimate on an accelerometer's segment means (every segment with
/// used rows, steady or not: a spin's plateau is steady, its ramps are not acquired).
pub fn estimate(
    arm: &ArmSpec,
    segs: &[SegmentStats],
    gravity_mps2: f64,
    range_g: f64,
) -> Result<RotatingArmEstimate, String> {
    let radius_m = arm
        .segments
        .iter()
        .find_map(|s| spin_geometry(&s.motion).map(|g| g.3))
        .ok_or("no segment is a spin at a radius: not a rotating-arm record")?;
    let axes = std::array::from_fn(|j| fit_axis(arm, segs, j, gravity_mps2, range_g, radius_m));
    Ok(RotatingArmEstimate {
        radius_m,
        range_g,
        axes,
    })
}

fn fit_axis(
    arm: &ArmSpec,
    segs: &[SegmentStats],
    j: usize,
    gravity_mps2: f64,
    range_g: f64,
    radius_m: f64,
) -> Result<AxisFit, String> {
    let pts = axis_points(arm, segs, j, gravity_mps2, range_g);
    let a: Vec<f64> = pts.iter().map(|p| p.1).collect();
    let w: Vec<f64> = pts.iter().map(|p| segs[p.0].count as f64).collect();
    let y: Vec<f64> = pts.iter().map(|p| segs[p.0].mean_meas[j]).collect();
    let name = ["x", "y", "z"][j];
    let (ops, inv) = fit_operator(&a, &w).ok_or_else(|| {
        format!(
            "axis {name} is radial at fewer than three distinct accelerations (rest included) below saturation: offset, scale and non-linearity are not determined"
        )
    })?;
    let c = apply(&ops, &y);
    // Pooled within-segment variance of the axis (Welford sums over n - 1 dof each).
    let (m2, dof) = pts.iter().fold((0.0, 0.0), |(m, d), p| {
        let s = &segs[p.0];
        (m + s.m2_meas[j], d + (s.count as f64 - 1.0))
    });
    let noise_sd_g = if dof > 0.0 { (m2 / dof).sqrt() } else { 0.0 };
    let sd: [f64; 3] = std::array::from_fn(|k| noise_sd_g * inv[(k, k)].sqrt());
    Ok(AxisFit {
        segments: pts.iter().map(|p| segs[p.0].segment).collect(),
        applied_g: a,
        mean_g: y,
        coefficients: c,
        coefficient_sd: sd,
        scale: c[1] - 1.0,
        scale_sd: sd[1],
        nonlinearity_pct_fs: 100.0 * c[2] * range_g,
        nonlinearity_pct_fs_sd: 100.0 * sd[2] * range_g,
        radius_m: c[1] * radius_m,
        radius_m_sd: sd[1] * radius_m,
        noise_sd_g,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fit_is_exact_on_an_exact_quadratic_and_refuses_two_points() {
        let a = [0.0, 1.0, -1.0, 4.0, -4.0, 9.0];
        let w = [500.0; 6];
        let (ops, _) = fit_operator(&a, &w).unwrap();
        let y: Vec<f64> = a.iter().map(|x| 0.01 + 1.004 * x + 3e-4 * x * x).collect();
        let c = apply(&ops, &y);
        assert!((c[0] - 0.01).abs() < 1e-12);
        assert!((c[1] - 1.004).abs() < 1e-12);
        assert!((c[2] - 3e-4).abs() < 1e-13);
        assert!(fit_operator(&[0.0, 2.0, 2.0], &[1.0; 3]).is_none());
    }
}
