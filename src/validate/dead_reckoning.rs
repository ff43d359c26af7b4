//! The gyroscope's dead-reckoning drift on a static stretch against the injected model.
//!
//! The check is on the per-axis integral of the rate over the stretch (trapezoid, the same
//! increments the quaternion integration composes): a linear function of the samples, so
//! its distribution is exact. Per axis, with n samples at step dt, trapezoid weights
//! `c = (1/2, 1, ..., 1, 1/2)` and `T = (n - 1) dt`:
//!
//! - mean `e T`, e the converter's expected output minus the true rate at the stretch's
//!   level (exact quantized moments: constant bias, bias field, g-sensitivity, and the
//!   converter's own offset);
//! - white output (variance V per sample): `V dt^2 sum c^2 = V dt^2 (n - 3/2)` (`N^2 T`);
//! - random walk (increments `s = K / sqrt(f)`; k0 = the samples run before the stretch):
//!   `s^2 dt^2 [k0 (n - 1)^2 + sum_{i=1}^{n-1} (n - i - 1/2)^2]` (`K^2 T^3 / 3` from the
//!   stretch's start, plus the walk's offset then times T);
//! - Gauss-Markov (std q, time T_c, stationary start): the continuous
//!   `2 q^2 T_c^2 (T/T_c - 1 + e^(-T/T_c))` (relative error O(dt / T_c));
//!
//! drift through the converter's gain squared, as for the Allan curve. The attitude error
//! angle itself (the composition of the increments) equals the norm of this vector to
//! first order; over hours it is not small (static-6h: hundreds of degrees from the random
//! walk), is not Gaussian and wraps, so it is reported with its predicted rms growth (the
//! figure) but not checked.

use super::allan::AxisNoise;
use super::{CheckId, Estimator, Measurement, Part, Quantity, Tolerance};
use crate::estimate::dead_reckoning::DeadReckoning;
use crate::scenario::SensorKind;

/// The predicted mean and variance (deg, deg^2) of the per-axis integral after `n`
/// samples, the stretch starting after `k0` samples of random walk.
pub fn integrated_moments(noise: &AxisNoise, n: usize, k0: u64) -> (f64, f64, [f64; 3]) {
    if n < 2 {
        return (0.0, 0.0, [0.0; 3]);
    }
    let dt = 1.0 / noise.rate_hz;
    let nf = n as f64;
    let t = (nf - 1.0) * dt;
    let mean = noise.mean_error * t;
    let white = noise.white_var * dt * dt * (nf - 1.5);
    // sum_{j=1}^{n-1} (j - 1/2)^2 = S2 - S1 + (n - 1)/4.
    let p = nf - 1.0;
    let sq = p * (p + 1.0) * (2.0 * p + 1.0) / 6.0 - p * (p + 1.0) / 2.0 + p / 4.0;
    let s2 = noise.random_walk.powi(2) / noise.rate_hz;
    let g2 = noise.gain * noise.gain;
    let rw = g2 * s2 * dt * dt * (k0 as f64 * p * p + sq);
    let (q, tc) = (noise.gm_std, noise.gm_tau_s);
    let gm = g2
        * if q > 0.0 && tc > 0.0 {
            2.0 * q * q * tc * tc * (t / tc - 1.0 + (-t / tc).exp())
        } else {
            q * q * dt * dt * (nf - 1.5)
        };
    (mean, white + rw + gm, [white, rw, gm])
}

/// The predicted rms attitude error growth (deg) at time `t_s` by term, summed over the
/// axes: `[bias |e| t, ARW N sqrt(t), rate random walk K t^(3/2) / sqrt(3) (with the
/// walk's offset at the start), Gauss-Markov, total rms]`.
pub fn predicted_growth(noise: &[AxisNoise; 3], t_s: f64, k0: u64) -> [f64; 5] {
    let n = (t_s * noise[0].rate_hz).round() as usize + 1;
    let mut out = [0.0; 5];
    for nz in noise {
        let (mean, var, parts) = integrated_moments(nz, n, k0);
        out[0] += mean * mean;
        out[1] += parts[0];
        out[2] += parts[1];
        out[3] += parts[2];
        out[4] += mean * mean + var;
    }
    out.map(f64::sqrt)
}

/// The drift checks: the end-of-stretch integral per axis against its predicted normal
/// distribution. None where the converter is not linear in the drift.
pub(crate) fn drift_checks(noise: &[AxisNoise; 3], dr: &DeadReckoning) -> Vec<Measurement> {
    let Some(end) = dr.horizons.last() else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for (j, nz) in noise.iter().enumerate() {
        if !nz.linear {
            continue;
        }
        let (mean, var, parts) = integrated_moments(nz, dr.samples, dr.first_row);
        out.push(Measurement {
            injected: None,
            id: CheckId::new(
                SensorKind::Gyroscope,
                Estimator::DeadReckoning,
                Quantity::IntegratedAngle,
                Part::Whole,
            )
            .axis(j),
            estimate: end.integrated_deg[j],
            truth: mean,
            tolerance: Tolerance::normal(var.sqrt()),
            note: format!(
                "integral of the rate over the {:.1} s static stretch (deg; to first order the attitude error's rotation vector): mean = expected output bias x T, sd from white (quantized) {:.4e}, random walk {:.4e}, Gauss-Markov {:.4e} deg; tolerance z(p) sd",
                dr.duration_s,
                parts[0].sqrt(),
                parts[1].sqrt(),
                parts[2].sqrt()
            ),
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn noise(sigma: f64, k: f64, q: f64, tc: f64) -> AxisNoise {
        AxisNoise {
            rate_hz: 10.0,
            sigma,
            white_var: sigma * sigma,
            mean_error: 0.0,
            random_walk: k,
            gm_std: q,
            gm_tau_s: tc,
            gain: 1.0,
            linear: true,
            lsb: 1e-9,
            filter: None,
        }
    }

    #[test]
    fn moments_tend_to_the_textbook_growth_laws() {
        // ARW N sqrt(t) with N = sigma / sqrt(f); rate random walk K t^(3/2) / sqrt(3);
        // Gauss-Markov 2 q^2 Tc^2 (t/Tc - 1 + e^(-t/Tc)) -> q^2 t^2 for t << Tc.
        let n = 100_001;
        let t = 10_000.0;
        let (_, v, _) = integrated_moments(&noise(0.1, 0.0, 0.0, 0.0), n, 0);
        assert!((v / (0.01 / 10.0 * t) - 1.0).abs() < 1e-4);
        let (_, v, _) = integrated_moments(&noise(0.0, 1e-3, 0.0, 0.0), n, 0);
        assert!((v / (1e-6 * t.powi(3) / 3.0) - 1.0).abs() < 1e-4);
        let (_, v, _) = integrated_moments(&noise(0.0, 0.0, 1e-3, 1e7), n, 0);
        assert!((v / (1e-6 * t * t) - 1.0).abs() < 1e-3);
    }

    #[test]
    fn simulated_integrals_match_the_predicted_variance() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, StandardNormal};
        // 400 runs of 2001 samples of white + random walk started after 500 samples:
        // the sample variance of the integral has a relative sd of sqrt(2/400) = 7%;
        // 25% is 3.5 sd.
        let nz = noise(0.2, 0.05, 0.0, 0.0);
        let (n, k0, runs) = (2001usize, 500u64, 400);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let dt = 0.1;
        let s = 0.05 / 10f64.sqrt();
        let mut sum2 = 0.0;
        for _ in 0..runs {
            let mut b = 0.0;
            for _ in 0..k0 {
                let w: f64 = StandardNormal.sample(&mut rng);
                b += s * w;
            }
            let mut y = Vec::with_capacity(n);
            for _ in 0..n {
                let w: f64 = StandardNormal.sample(&mut rng);
                let v: f64 = StandardNormal.sample(&mut rng);
                y.push(b + 0.2 * w);
                b += s * v;
            }
            let integral: f64 = (0..n - 1).map(|k| 0.5 * (y[k] + y[k + 1]) * dt).sum();
            sum2 += integral * integral;
        }
        let (_, v, _) = integrated_moments(&nz, n, k0);
        let got = sum2 / runs as f64;
        assert!((got / v - 1.0).abs() < 0.25, "{got} vs {v}");
        // Power: without the walk's offset before the stretch the variance is far lower.
        let (_, v0, _) = integrated_moments(&nz, n, 0);
        assert!(got / v0 > 1.5, "{got} vs {v0}");
    }
}
