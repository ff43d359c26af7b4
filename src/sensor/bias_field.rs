//! The orientation-dependent bias `f(g_S)`: per axis a sum of real spherical harmonics of
//! degree 2..=L in the gravity direction `g_S`.
//!
//! Convention (the dataset contract depends on it): polar axis = S's z axis, azimuth
//! measured from S's x axis towards y; for direction `(x, y, z)`, `cos(theta) = z` and
//! `sin^m(theta) e^{i m phi} = (x + i y)^m`. Harmonics are ordered by degree l, then m
//! from -l to l; m < 0 are the sine terms `sin(|m| phi)`, m > 0 the cosine terms. There is
//! no Condon-Shortley phase. Each harmonic is normalised to unit RMS over the sphere:
//! `Y_lm = sqrt((2l+1) (l-|m|)!/(l+|m|)!) * (sqrt 2 if m != 0) * P_l^|m|(cos theta) * trig`,
//! so the RMS over the sphere of `sum c_i Y_i` is `sqrt(sum c_i^2)`.

/// The highest degree the scenario accepts; sizes the stack buffers of [`harmonics`].
pub use crate::scenario::MAX_BIAS_FIELD_DEGREE as MAX_DEGREE;

/// Number of harmonics of degrees 2..=L.
pub fn harmonic_count(degree: usize) -> usize {
    if degree < 2 {
        0
    } else {
        (degree + 1) * (degree + 1) - 4
    }
}

/// The unit-RMS real harmonics of degree 2..=L at the unit direction `dir`, in order.
/// `out` is cleared and filled with [`harmonic_count`] values. Runs once per sample, so it
/// works in fixed stack buffers (`degree <= MAX_DEGREE`, which validation enforces).
pub fn harmonics(degree: usize, dir: [f64; 3], out: &mut Vec<f64>) {
    out.clear();
    if degree < 2 {
        return;
    }
    assert!(
        degree <= MAX_DEGREE,
        "bias-field degree {degree} above {MAX_DEGREE}"
    );
    let [x, y, z] = dir;
    // (x + i y)^m for m = 0..=L.
    let mut re = [1.0; MAX_DEGREE + 1];
    let mut im = [0.0; MAX_DEGREE + 1];
    for m in 1..=degree {
        re[m] = re[m - 1] * x - im[m - 1] * y;
        im[m] = re[m - 1] * y + im[m - 1] * x;
    }
    // q[l][m] = P_l^m(z) / sin^m(theta), by the standard three-term recurrence in l.
    let mut q = [[0.0; MAX_DEGREE + 1]; MAX_DEGREE + 1];
    let mut double_fact = 1.0; // (2m - 1)!!
    for m in 0..=degree {
        if m > 0 {
            double_fact *= (2 * m - 1) as f64;
        }
        q[m][m] = double_fact;
        if m < degree {
            q[m + 1][m] = z * (2 * m + 1) as f64 * q[m][m];
        }
        for l in m + 2..=degree {
            q[l][m] = ((2 * l - 1) as f64 * z * q[l - 1][m] - (l + m - 1) as f64 * q[l - 2][m])
                / (l - m) as f64;
        }
    }
    for l in 2..=degree {
        for mi in -(l as i64)..=(l as i64) {
            let m = mi.unsigned_abs() as usize;
            // (l - m)! / (l + m)!
            let ratio: f64 = ((l - m + 1)..=(l + m)).map(|k| 1.0 / k as f64).product();
            let mut norm = ((2 * l + 1) as f64 * ratio).sqrt();
            if m != 0 {
                norm *= std::f64::consts::SQRT_2;
            }
            let trig = match mi.signum() {
                -1 => im[m],
                0 => 1.0,
                _ => re[m],
            };
            out.push(norm * q[l][m] * trig);
        }
    }
}

/// Evaluates the three-axis field with coefficients `coef[axis][i]` at `dir`.
pub fn evaluate(
    degree: usize,
    coef: &[Vec<f64>; 3],
    dir: [f64; 3],
    scratch: &mut Vec<f64>,
) -> [f64; 3] {
    harmonics(degree, dir, scratch);
    let mut out = [0.0; 3];
    for (axis, c) in coef.iter().enumerate() {
        out[axis] = c.iter().zip(scratch.iter()).map(|(a, b)| a * b).sum();
    }
    out
}

/// `n` points spread nearly evenly over the unit sphere (Fibonacci lattice): a simple
/// quadrature for averages over the sphere (RMS of a field, orthogonality checks).
pub fn fibonacci_sphere(n: usize) -> Vec<[f64; 3]> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - (2 * i + 1) as f64 / n as f64;
            let r = (1.0 - z * z).sqrt();
            let a = golden * i as f64;
            [r * a.cos(), r * a.sin(), z]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn harmonics_are_orthonormal_in_the_rms_sense() {
        // Over N Fibonacci points the mean of Y_i Y_j approaches delta_ij with an error
        // far below 1e-3 for degree <= 4 at N = 20000.
        let degree = 4;
        let n = harmonic_count(degree);
        assert_eq!(n, 21);
        let pts = fibonacci_sphere(20_000);
        let mut gram = vec![vec![0.0; n]; n];
        let mut h = Vec::new();
        for p in &pts {
            harmonics(degree, *p, &mut h);
            for i in 0..n {
                for j in 0..n {
                    gram[i][j] += h[i] * h[j] / pts.len() as f64;
                }
            }
        }
        for i in 0..n {
            for j in 0..n {
                let expect = if i == j { 1.0 } else { 0.0 };
                assert!(
                    (gram[i][j] - expect).abs() < 1e-3,
                    "gram[{i}][{j}] = {}",
                    gram[i][j]
                );
            }
        }
    }

    #[test]
    fn degree_two_zonal_term_matches_closed_form() {
        // Y_20 = sqrt(5) (3 z^2 - 1) / 2; Y_22 = sqrt(5) * sqrt(2) * sqrt(2/24) * 3 (x^2 - y^2).
        let d = [0.3f64, -0.4, (1.0f64 - 0.25).sqrt()];
        let mut h = Vec::new();
        harmonics(2, d, &mut h);
        let y20 = 5f64.sqrt() * (3.0 * d[2] * d[2] - 1.0) / 2.0;
        assert!((h[2] - y20).abs() < 1e-14);
        let y22 =
            5f64.sqrt() * 2f64.sqrt() * (1.0f64 / 24.0).sqrt() * 3.0 * (d[0] * d[0] - d[1] * d[1]);
        assert!((h[4] - y22).abs() < 1e-14);
        // m = -2 is the sine term: proportional to 2 x y.
        let y2m2 = 5f64.sqrt() * 2f64.sqrt() * (1.0f64 / 24.0).sqrt() * 3.0 * (2.0 * d[0] * d[1]);
        assert!((h[0] - y2m2).abs() < 1e-14);
    }
}
