//! The Allan deviation against the closed-form curve of the injected model, and the
//! identified noise terms against the injected ones.
//!
//! **Predicted curve.** For one axis at averaging factor m (tau = m / f) the overlapping
//! AVAR of the sum of independent terms is the sum of their AVARs, each exact for the
//! discrete-time process the generator draws:
//!
//! - white output of per-sample variance `V` (the converter's output variance from the
//!   exact quantized-Gaussian moments at the stretch's level, averaged over the drift's
//!   spread by Gauss-Hermite quadrature; about `sigma^2 + LSB^2/12` once sigma >~ LSB/2,
//!   and less when sigma << LSB): `V / m` (= `sigma^2 / (tau f)`, i.e. `N^2 / tau`);
//! - random walk with increments of std `s = K / sqrt(f)` per sample:
//!   `s^2 (2 m^2 + 1) / (6 m)` (the weights of the increments in a difference of two
//!   m-averages are 1..m..1 / m, whose squares sum to `m (2 m^2 + 1) / 3`), which tends to
//!   `K^2 tau / 3`;
//! - Gauss-Markov AR(1) `b_k = a b_{k-1} + sqrt(1 - a^2) q w_k`, `a = e^(-1/(f T_c))`,
//!   autocovariance `q^2 a^|k|`: `AVAR = q^2 (B - C) / m^2` with
//!   `B = sum_{i,j<m} a^|i-j| = m (1 + a)/(1 - a) - 2 a (1 - a^m)/(1 - a)^2` and
//!   `C = sum a^(j-i)` across the two blocks `= a (1 - a^m)^2 / (1 - a)^2`; so
//!   `AVAR = q^2/m^2 [m (1 + a)/(1 - a) - a (1 - a^m)(3 - a^m)/(1 - a)^2]`, whose
//!   continuous limit is `(q^2 T_c^2 / tau^2)(4 e^(-tau/T_c) - e^(-2 tau/T_c) + 2 tau/T_c - 3)`.
//!   Where `m (1 - a) < 1e-3` the two terms cancel to a few digits, and the same quantity
//!   is summed term by term, `sum_k g_k (a^k - 1)` with the lag weights `g_k` of the
//!   difference filter (`2m - 3k` for k <= m, `-(2m - k)` up to 2m), with `expm1`.
//!
//! Slow drift reaches the output through the converter's gain `dE[Q(y + n)]/dy`, 1 to
//! within `2 exp(-2 pi^2 sigma^2 / LSB^2)` (1.4% at sigma = LSB/2); it is applied squared
//! to the drift terms. Below sigma = LSB/2 the converter is no longer linear in the drift
//! and the axis gets no check.
//!
//! **Bands.** The AVAR estimate at m is taken as `AVAR chi2_edf / edf`. Its equivalent
//! degrees of freedom depend on the noise type (N = samples + 1 phase points): white FM
//! by NIST SP 1065 (Howe, Allan and Barnes), [`edf_white`], random-walk FM by Greenhall
//! and Riley 2004 (`estimate::allan::edf_greenhall`), each the one that equals the exact
//! edf of the discrete process (a unit test against the quadratic form); a Gauss-Markov
//! term behaves
//! like random walk for tau << T_c and like white noise for tau >> T_c, and is given the
//! smaller of the two. For the mixed curve the sd of a sum is at most the sum of the sds
//! (Minkowski), `sd <= sum_c AVAR_c sqrt(2 / edf_c)`, so `edf = 2 AVAR^2 / sd^2` is
//! conservative. The check is on the Wilson-Hilferty variable
//! `(AVAR_hat / AVAR)^(1/3) ~ N(1 - 2/(9 edf), 2/(9 edf))`, a symmetric normal check at the
//! run's Sidak-corrected confidence, equivalent to the two-sided chi-square band.
//! Sidak treats the taus and axes as independent; adjacent octave taus share data and are
//! positively correlated, so the correction is conservative (the whole-run false-alarm
//! rate is below the stated one).
//!
//! **Identified terms.** Each reading (estimate::allan) is applied to the predicted curve
//! at the same points the measured curve selected, which gives R, what the estimator
//! converges to (the injected term plus the bias of reading a mixed curve: the `LSB^2/12`
//! of quantization, the output filter's correlation, the leakage of random walk and
//! Gauss-Markov near tau = 1 s, of white noise and Gauss-Markov on the +1/2 line, the
//! 0.664 flicker convention against a Gauss-Markov bump). The check is centred on R (the
//! injected value is reported beside it); a tolerance that included `|R - injected|`
//! let any estimate between 0 and twice the injected value pass where R was far off.
//! The reading's own uncertainty: `sd(ln ADEV_i) = 1 / sqrt(2 edf_i)`; a geometric mean
//! over correlated points has at most the mean of their sds (Minkowski, full
//! correlation), and the minimum of the flat points moves by at most the largest
//! deviation of any of them, bounded at the same confidence by the root-sum-square of
//! their sds (union bound; the Gaussian tail is convex in the variance for z >= 2).
//! Tolerance: `R (exp(z s) - 1)` for an estimate above R or `R (1 - exp(-z s))` below
//! it: the log-normal interval `[R e^(-z s), R e^(z s)]`.
//!
//! **Power.** On static-6h a Gauss-Markov std 0.5x on the accelerometer moves the AVAR
//! by at most 11% at any tau (the term is under random walk and white noise everywhere)
//! against a per-tau sd of 5-18%: no single tau resolves it. The spectral checks of
//! [`super::spectrum`] (made here, one per drift term and sensor) collect the whole
//! record's information in the term's direction; even they reach only the record's
//! Fisher information, which for the accelerometer's Gauss-Markov std at 0.5x or 1.5x is
//! short of a reliable verdict (docs/validation.md; tests/allan_validation.rs).

use super::quantized::{HERMITE7, moments};
use super::{Axis, CheckId, Estimator, Measurement, Part, Quantity, Tolerance};
use crate::estimate::allan::{self as est, AllanReport, AxisCurve};
use crate::estimate::benchmark::Benchmark;
use crate::frames::Vec3;
use crate::scenario::SensorKind;
use crate::sensor::{Inputs, SensorModel, SensorTruth};
use nalgebra::Vector3;

/// The injected noise of one axis as a long static record sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisNoise {
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Injected white std per sample, before the converter.
    pub sigma: f64,
    /// Per-sample variance of the converter's white output (exact quantized moments).
    pub white_var: f64,
    /// Expected converter output minus the true input (the static bias of the output).
    pub mean_error: f64,
    /// Random walk K, unit per sqrt(s).
    pub random_walk: f64,
    /// Gauss-Markov std.
    pub gm_std: f64,
    /// Gauss-Markov correlation time, s (0: white).
    pub gm_tau_s: f64,
    /// `dE[Q(y + n)]/dy` averaged over the drift's spread.
    pub gain: f64,
    /// Whether the converter is linear enough in the drift for the prediction
    /// (sigma >= LSB / 2).
    pub linear: bool,
    /// Converter step.
    pub lsb: f64,
    /// The output low-pass filter, if any: the white noise reaches the converter
    /// correlated, with variance `sigma^2 rho`.
    pub filter: Option<crate::sensor::physics::LowpassTruth>,
}

/// The true input and pose of a static stretch.
#[derive(Debug, Clone, Copy)]
pub struct Stretch {
    /// Mean `true_*` (constant on a steady segment).
    pub mean_true: Vector3<f64>,
    /// Commanded pose, degrees.
    pub phi_deg: f64,
    /// Commanded azimuth.
    pub psi_deg: f64,
    /// Commanded angle.
    pub theta_deg: f64,
    /// Length, seconds (for the drift's spread).
    pub duration_s: f64,
    /// The deterministic chain's level over the stretch where physics terms (Earth rate,
    /// temperature, ...) move it from the chain at the pose; `None`: the chain at the pose.
    pub level: Option<Vector3<f64>>,
    /// The output low-pass filter's time constant, seconds (0 without one): below a few
    /// of it the white part of the curve is not the white model's.
    pub filter_time_s: f64,
}

impl Stretch {
    /// The stretch of segment `segment` from a benchmark's per-segment table.
    pub fn of(bench: &Benchmark, segment: u64, duration_s: f64) -> Option<Stretch> {
        let s = bench.per_segment.iter().find(|s| s.segment == segment)?;
        Some(Stretch {
            mean_true: Vector3::from(s.mean_true),
            phi_deg: s.phi_deg,
            psi_deg: s.psi_deg,
            theta_deg: s.theta_deg,
            duration_s,
            level: None,
            filter_time_s: 0.0,
        })
    }
}

/// The noise of each axis on a stretch: the deterministic chain at its true input gives
/// the level, the quantized moments there (averaged over the drift's spread
/// `q^2 + K^2 T / 2`) the white output variance, mean and gain.
pub fn axis_noise(kind: SensorKind, truth: &SensorTruth, st: &Stretch) -> [AxisNoise; 3] {
    let model = SensorModel::new(kind, truth);
    let gravity = match kind {
        SensorKind::Accelerometer => st.mean_true.normalize(),
        SensorKind::Gyroscope => {
            crate::estimate::tilt::gravity_in_arm(st.phi_deg, st.psi_deg, st.theta_deg)
        }
    };
    let inp = Inputs {
        x_a: Vec3::from_raw(st.mean_true),
        gravity_dir_a: Vec3::from_raw(gravity),
        accel_a: Vec3::from_raw(gravity),
    };
    let y = st
        .level
        .unwrap_or_else(|| model.deterministic(&inp, &mut Vec::new()));
    std::array::from_fn(|j| {
        let sigma = truth.noise_std[j];
        let (q, tau, k) = (
            truth.bias_instability.std[j],
            truth.bias_instability.correlation_time_s[j],
            truth.random_walk[j],
        );
        let spread = (q * q + k * k * st.duration_s / 2.0).sqrt();
        let h = 0.05 * sigma.max(truth.lsb);
        let (mut var, mut mean, mut gain) = (0.0, 0.0, 0.0);
        for (z, w) in HERMITE7 {
            let level = y[j] + spread * z;
            let m = moments(&model.adc, level, sigma);
            var += w * m.var;
            mean += w * m.mean;
            gain += w
                * (moments(&model.adc, level + h, sigma).mean
                    - moments(&model.adc, level - h, sigma).mean)
                / (2.0 * h);
        }
        AxisNoise {
            rate_hz: truth.rate_hz,
            sigma,
            white_var: var,
            mean_error: mean - st.mean_true[j],
            random_walk: k,
            gm_std: q,
            gm_tau_s: tau,
            gain,
            linear: sigma > 0.0 && sigma >= 0.5 * truth.lsb,
            lsb: truth.lsb,
            filter: truth.lowpass,
        }
    })
}

/// Overlapping AVAR at m of white samples of variance `var`.
pub fn avar_white(var: f64, m: usize) -> f64 {
    var / m as f64
}

/// Overlapping AVAR at m of white noise through the output filter, `var` its variance
/// after the filter and `r_k` its autocorrelation: with `V(m) = var (m + 2 sum_(k=1)^(m-1)
/// (m - k) r_k)` the variance of a sum of m samples, the difference of two adjacent sums
/// has variance `4 V(m) - V(2m)`, so `AVAR = (4 V(m) - V(2m)) / (2 m^2)`. At large m it
/// tends to `var (1 + 2 sum r_k) / m`, the white noise before the filter (unit DC gain).
pub fn avar_filtered_white(
    var: f64,
    filter: &crate::sensor::physics::LowpassTruth,
    m: usize,
) -> f64 {
    let v = |m: usize| {
        let mut s = m as f64;
        for k in 1..m {
            let r = filter.autocorrelation(k as u64);
            if r.abs() < 1e-18 {
                break;
            }
            s += 2.0 * (m - k) as f64 * r;
        }
        s
    };
    var * (4.0 * v(m) - v(2 * m)) / (2.0 * (m * m) as f64)
}

/// Overlapping AVAR at m of a discrete random walk with increments of variance `step_var`.
pub fn avar_random_walk(step_var: f64, m: usize) -> f64 {
    let m = m as f64;
    step_var * (2.0 * m * m + 1.0) / (6.0 * m)
}

/// Overlapping AVAR at m of the discrete AR(1) Gauss-Markov process of std `q` and
/// correlation time `tau_samples` (in samples; 0: white of variance q^2). See the module
/// documentation for the formula and its evaluation.
pub fn avar_gauss_markov(q: f64, tau_samples: f64, m: usize) -> f64 {
    if q == 0.0 {
        return 0.0;
    }
    if tau_samples.is_nan() || tau_samples <= 0.0 {
        return avar_white(q * q, m);
    }
    if tau_samples.is_infinite() {
        return 0.0;
    }
    let lambda = 1.0 / tau_samples;
    let mf = m as f64;
    let x = -(-lambda).exp_m1(); // 1 - a
    let a = 1.0 - x;
    let bracket = if mf * x < 1e-3 && m <= 1 << 16 {
        // sum_k g_k (a^k - 1), g_k = 2m - 3k (k <= m), -(2m - k) (m < k < 2m).
        (1..2 * m)
            .map(|k| {
                let g = if k <= m {
                    2.0 * mf - 3.0 * k as f64
                } else {
                    -(2.0 * mf - k as f64)
                };
                g * (-(k as f64) * lambda).exp_m1()
            })
            .sum::<f64>()
    } else {
        let y = -(-mf * lambda).exp_m1(); // 1 - a^m
        mf * (1.0 + a) / x - a * y * (2.0 + y) / (x * x)
    };
    (q * q * bracket / (mf * mf)).max(0.0)
}

/// The predicted AVAR of one axis at m, by term: `[white, random walk, Gauss-Markov]`.
pub fn predicted_avar_terms(noise: &AxisNoise, m: usize) -> [f64; 3] {
    let g2 = noise.gain * noise.gain;
    let white = match &noise.filter {
        None => avar_white(noise.white_var, m),
        // The filtered Gaussian part with its correlation, and the converter's rounding
        // (white, after the filter: what the quantized variance adds to sigma^2).
        Some(f) => {
            let filtered = noise.sigma.powi(2) * f.noise_variance_ratio();
            let rounding = (noise.white_var - noise.sigma.powi(2)).max(0.0);
            avar_filtered_white(filtered, f, m) + avar_white(rounding, m)
        }
    };
    [
        white,
        g2 * avar_random_walk(noise.random_walk.powi(2) / noise.rate_hz, m),
        g2 * avar_gauss_markov(noise.gm_std, noise.gm_tau_s * noise.rate_hz, m),
    ]
}

/// EDF of the overlapping AVAR for white FM, N phase points (NIST SP 1065).
pub fn edf_white(n_phase: f64, m: f64) -> f64 {
    ((3.0 * (n_phase - 1.0) / (2.0 * m) - 2.0 * (n_phase - 2.0) / n_phase) * 4.0 * m * m
        / (4.0 * m * m + 5.0))
        .max(1.0)
}

/// EDF of the overlapping AVAR for random walk FM, N phase points (NIST SP 1065).
pub fn edf_random_walk(n_phase: f64, m: f64) -> f64 {
    let n1 = n_phase - 1.0;
    ((n_phase - 2.0) / m * (n1 * n1 - 3.0 * m * n1 + 4.0 * m * m) / (n_phase - 3.0).powi(2))
        .max(1.0)
}

/// The conservative EDF of the mixed curve at m for `samples` samples (module docs):
/// white FM by the NIST SP 1065 formula ([`edf_white`]) and random-walk FM by Greenhall's
/// edf, each the one that equals the exact edf of the discrete process (the quadratic
/// form `2 tr(C)^2 / (2 tr(C^2))` of the overlapping estimator; unit test
/// `edf_formulas_match_the_exact_quadratic_form`); the smaller of the two for the
/// Gauss-Markov term.
pub fn edf_mixed(terms: &[f64; 3], samples: usize, m: usize) -> f64 {
    let n = samples + 1;
    let ew = edf_white(n as f64, m as f64);
    let er = est::edf_greenhall(est::PowerLawNoise::RandomWalkFm, m, n, true);
    let edfs = [ew, er, ew.min(er)];
    let total: f64 = terms.iter().sum();
    let sd: f64 = terms
        .iter()
        .zip(edfs)
        .map(|(a, e)| a * (2.0 / e).sqrt())
        .sum();
    if sd > 0.0 {
        (2.0 * total * total / (sd * sd)).max(1.0)
    } else {
        f64::INFINITY
    }
}

/// The predicted curve of one axis at the taus of `curve`: `(adev, edf)` per tau.
pub fn predicted_curve(noise: &AxisNoise, curve: &AxisCurve, samples: usize) -> Vec<(f64, f64)> {
    curve
        .tau_s
        .iter()
        .map(|tau| {
            let m = ((tau * noise.rate_hz).round() as usize).max(1);
            let terms = predicted_avar_terms(noise, m);
            (
                terms.iter().sum::<f64>().sqrt(),
                edf_mixed(&terms, samples, m),
            )
        })
        .collect()
}

/// An identified noise term against what the reading converges to: `reading` (R, the same
/// reading applied to the predicted curve) with the log-normal spread of its log-sd; the
/// injected value is reported beside it (R differs from it by the bias of reading a mixed
/// curve, which is not a tolerance).
fn identified(
    id: CheckId,
    estimate: f64,
    injected: f64,
    (reading, log_sd): (f64, f64),
    note: String,
) -> Measurement {
    Measurement {
        injected: Some(injected),
        id,
        estimate,
        truth: reading,
        tolerance: Tolerance::LogNormal {
            reading,
            log_sd,
            bound: 0.0,
        },
        note,
    }
}

/// Smallest tau, in output-filter time constants (all sections), with a per-tau check:
/// the predicted AVAR has the filter's correlation ([`avar_filtered_white`]), but the
/// band's degrees of freedom are those of uncorrelated noise, which shorter taus would
/// overstate.
pub const MIN_TAU_OVER_FILTER: f64 = 5.0;

/// The Allan checks of one sensor: per tau and axis the measured AVAR against its band,
/// and each identified term against the injected one. Axes where the converter is not
/// linear in the drift (sigma < LSB / 2) get none.
pub(crate) fn allan_checks(
    kind: SensorKind,
    truth: &SensorTruth,
    allan: &AllanReport,
    stretch: &Stretch,
) -> Vec<Measurement> {
    let id = |quantity: Quantity, part: Part| CheckId::new(kind, Estimator::Allan, quantity, part);
    let noise = axis_noise(kind, truth, stretch);
    let mut out = super::spectrum::spectral_checks(
        kind,
        &noise,
        &allan.blocks,
        stretch.level.is_some() || stretch.filter_time_s > 0.0,
    );
    for (j, curve) in [&allan.x, &allan.y, &allan.z].into_iter().enumerate() {
        let nz = &noise[j];
        if !nz.linear {
            continue;
        }
        let axis = Axis::of(j);
        let pred = predicted_curve(nz, curve, allan.samples);
        for (i, (tau, adev)) in curve.tau_s.iter().zip(&curve.adev).enumerate() {
            let (p, edf) = pred[i];
            // An output filter correlates the white noise over a few time constants:
            // the white model holds from MIN_TAU_OVER_FILTER of them on.
            if p.is_nan() || p <= 0.0 || *tau < MIN_TAU_OVER_FILTER * stretch.filter_time_s {
                continue;
            }
            let v = 2.0 / (9.0 * edf);
            let terms = predicted_avar_terms(nz, ((tau * nz.rate_hz).round() as usize).max(1));
            out.push(Measurement {
                injected: None,
                id: id(Quantity::Adev, Part::Tau(axis, *tau)),
                estimate: (adev / p).powf(2.0 / 3.0),
                truth: 1.0 - v,
                tolerance: Tolerance::normal(v.sqrt()),
                note: format!(
                    "(AVAR / predicted AVAR)^(1/3) at tau = {tau} s: measured ADEV {adev:.6e}, predicted {p:.6e} (white {:.4e}, random walk {:.4e}, Gauss-Markov {:.4e} per sample^2 as AVAR), edf {edf:.1} (mixed, conservative); Wilson-Hilferty: ~ N(1 - 2/(9 edf), 2/(9 edf))",
                    terms[0], terms[1], terms[2],
                ),
            });
        }
        let padev: Vec<f64> = pred.iter().map(|p| p.0).collect();
        let log_sd = |i: usize| (1.0 / (2.0 * pred[i].1)).sqrt();
        let sel = est::selections(&curve.tau_s, &curve.adev);
        let injected_nd = nz.sigma / nz.rate_hz.sqrt();
        let mean_sd = |s: &[usize]| s.iter().map(|&i| log_sd(i)).sum::<f64>() / s.len() as f64;
        // The two terms read off a straight part of the curve: the mean log-sd of the
        // points read.
        for (quantity, estimate, reading, injected, points, what, leakage) in [
            (
                Quantity::WhiteNoiseDensity,
                curve.white_noise_density,
                est::read_white(&curve.tau_s, &padev, &sel.white),
                injected_nd,
                &sel.white,
                "injected sigma / sqrt(rate)",
                "quantization and drift leakage",
            ),
            (
                Quantity::RandomWalk,
                curve.random_walk,
                est::read_random_walk(&curve.tau_s, &padev, &sel.random_walk),
                nz.random_walk,
                &sel.random_walk,
                "injected K",
                "white and Gauss-Markov leakage",
            ),
        ] {
            if let (Some(e), Some(r)) = (estimate, reading) {
                out.push(identified(
                    id(quantity, Part::Axis(axis)),
                    e,
                    injected,
                    (r, mean_sd(points)),
                    format!(
                        "truth: the same reading on the predicted curve ({leakage} included); {what} {injected:.6e}; log-sd the mean of 1/sqrt(2 edf) over the {} points read",
                        points.len()
                    ),
                ));
            }
        }
        if let (Some(e), Some(r)) = (
            curve.bias_instability,
            est::read_bias_instability(&padev, &sel.flat),
        ) {
            let rss = sel
                .flat
                .iter()
                .map(|&i| log_sd(i).powi(2))
                .sum::<f64>()
                .sqrt();
            out.push(identified(
                id(Quantity::BiasInstability, Part::Axis(axis)),
                e,
                nz.gm_std,
                (r, rss),
                format!(
                    "truth: the flat part's minimum / 0.664 on the predicted curve (the flicker convention against a Gauss-Markov bump plus the other terms); injected Gauss-Markov std {:.6e}; log-sd the root-sum-square of 1/sqrt(2 edf) over the {} flat points",
                    nz.gm_std,
                    sel.flat.len()
                ),
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    #[test]
    fn gauss_markov_avar_is_the_discrete_sum_and_tends_to_the_continuous_form() {
        // Direct O(m) definition against the closed form, both branches.
        let (q, tau) = (2.0, 500.0);
        for m in [1usize, 2, 3, 10, 100, 1000, 5000] {
            let lambda = 1.0f64 / tau;
            let a = (-lambda).exp();
            let mf = m as f64;
            let b: f64 = (0..m)
                .flat_map(|i| (0..m).map(move |j| a.powi((i as i32 - j as i32).abs())))
                .sum();
            let c: f64 = (0..m)
                .flat_map(|i| (m..2 * m).map(move |j| a.powi((j - i) as i32)))
                .sum();
            let direct = q * q * (b - c) / (mf * mf);
            let got = avar_gauss_markov(q, tau, m);
            assert!(
                (got / direct - 1.0).abs() < 1e-7,
                "m {m}: {got} vs {direct}"
            );
        }
        // Continuous limit (tau in samples large, m large): within O(1/m).
        let tc = 1e4;
        for m in [2000usize, 20000, 200000] {
            let u = m as f64 / tc;
            let cont = q * q / (u * u) * (4.0 * (-u).exp() - (-2.0 * u).exp() + 2.0 * u - 3.0);
            let got = avar_gauss_markov(q, tc, m);
            assert!((got / cont - 1.0).abs() < 2e-3, "m {m}: {got} vs {cont}");
        }
        // Short taus: the random-walk-like regime 2 q^2 m / (3 tau), both branches agree.
        let small = avar_gauss_markov(q, 1e7, 10);
        assert!((small / (2.0 * q * q * 10.0 / 3e7) - 1.0).abs() < 0.2);
        assert_eq!(avar_gauss_markov(0.0, 10.0, 3), 0.0);
        assert!((avar_gauss_markov(1.0, 0.0, 4) - 0.25).abs() < 1e-15);
    }

    #[test]
    fn simulated_gauss_markov_and_random_walk_follow_the_discrete_forms() {
        // A simulation of each process against its exact discrete AVAR: the mean of the
        // measured AVAR over 40 runs at m = 1 and m = 50 (the m = 1 case is where the
        // continuous Gauss-Markov formula is 2/3 of the discrete one). 40 runs of 20000
        // samples: the mean has a relative sd under 2% at these m; 6% is 3 sd.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
        let (q, tau, k) = (1.0f64, 20.0f64, 0.3f64);
        let a = (-1.0 / tau).exp();
        let runs = 40;
        let (mut gm, mut rw) = ([0.0f64; 2], [0.0f64; 2]);
        for _ in 0..runs {
            let z0: f64 = StandardNormal.sample(&mut rng);
            let mut x = q * z0;
            let mut b = 0.0;
            let (mut ys, mut zs) = (Vec::new(), Vec::new());
            for _ in 0..20000 {
                let (w, v): (f64, f64) = (
                    StandardNormal.sample(&mut rng),
                    StandardNormal.sample(&mut rng),
                );
                ys.push(x);
                x = a * x + (1.0 - a * a).sqrt() * q * w;
                zs.push(b);
                b += k * v;
            }
            let pg = crate::estimate::allan::overlapping_adev(&ys, 1.0, &[1, 50], 0.95);
            let pr = crate::estimate::allan::overlapping_adev(&zs, 1.0, &[1, 50], 0.95);
            for i in 0..2 {
                gm[i] += pg[i].adev.powi(2) / runs as f64;
                rw[i] += pr[i].adev.powi(2) / runs as f64;
            }
        }
        for (i, m) in [1usize, 50].into_iter().enumerate() {
            let want = avar_gauss_markov(q, tau, m);
            assert!(
                (gm[i] / want - 1.0).abs() < 0.06,
                "GM m {m}: {} vs {want}",
                gm[i]
            );
            let want = avar_random_walk(k * k, m);
            assert!(
                (rw[i] / want - 1.0).abs() < 0.06,
                "RW m {m}: {} vs {want}",
                rw[i]
            );
        }
        // Power: the continuous Gauss-Markov form at m = 1 (2/3 of the discrete) is off.
        let u = 1.0 / tau;
        let cont = q * q / (u * u) * (4.0 * (-u).exp() - (-2.0 * u).exp() + 2.0 * u - 3.0);
        assert!((gm[0] / cont - 1.0).abs() > 0.2);
    }

    /// The exact edf of the overlapping AVAR of 1000 samples, `2 tr(C)^2 / (2 tr(C^2))`
    /// with C the covariance of the differences of m-averages, from
    /// `D[j, j+m:j+2m] += 1/m; D[j, j:j+m] -= 1/m; C = D D^T` (white) and `C = (D L)(D L)^T`
    /// with L the lower-triangular ones (random walk), in numpy. NIST's white-FM formula
    /// equals it to 0.5%, Greenhall's random-walk edf to 1.5% from m = 8 (at m = 1 it is
    /// 24% low, on the safe side); Greenhall's white-FM edf (allantools) is 17% high at
    /// m = 1 and 9% low at m = 8, hence the choice in [`edf_mixed`].
    #[test]
    fn edf_formulas_match_the_exact_quadratic_form() {
        use est::PowerLawNoise::{RandomWalkFm, WhiteFm};
        let n = 1001.0;
        for (m, exact) in [
            (1usize, 666.2222963951936),
            (2, 570.2045030833214),
            (8, 181.87953275298474),
            (32, 44.62985664280954),
        ] {
            let w = edf_white(n, m as f64);
            assert!(
                (w / exact - 1.0).abs() < 0.005,
                "white m {m}: {w} vs {exact}"
            );
        }
        for (m, exact) in [
            (8usize, 115.41861057080507),
            (32, 27.4822245680713),
            (128, 5.732382074349896),
        ] {
            let g = est::edf_greenhall(RandomWalkFm, m, 1001, true);
            assert!(
                (g / exact - 1.0).abs() < 0.015,
                "walk m {m}: {g} vs {exact}"
            );
        }
        // Power: the formulas that do not match are off by more than these tolerances.
        let g1 = est::edf_greenhall(WhiteFm, 1, 1001, true);
        assert!((g1 / 666.2222963951936 - 1.0).abs() > 0.1);
        assert!((edf_random_walk(n, 8.0) / 115.41861057080507 - 1.0).abs() > 0.05);
    }

    #[test]
    fn edf_formulas_at_their_known_points() {
        // White FM at m = 1: about 2 (N - 1) / 3 differences' worth; random walk at the
        // last octave (N - 1 = 2 m): 1.
        let n = 10001.0;
        assert!((edf_white(n, 1.0) / (2.0 * n / 3.0) - 1.0).abs() < 1e-3);
        assert!((edf_random_walk(n, 5000.0) - 1.0).abs() < 0.01);
        // A pure term keeps its own edf; a mix lies below the larger.
        use est::PowerLawNoise::{RandomWalkFm, WhiteFm};
        let (gw, gr) = (
            est::edf_greenhall(WhiteFm, 8, 10001, true),
            est::edf_greenhall(RandomWalkFm, 8, 10001, true),
        );
        // Greenhall's white-FM edf (allantools: 1676.49) is 9% below NIST's 1837.1 here;
        // NIST's is the exact one (see the quadratic-form test).
        assert!((gw / edf_white(n, 8.0) - 0.9126).abs() < 1e-3, "{gw}");
        let w = edf_mixed(&[1.0, 0.0, 0.0], 10000, 8);
        assert!((w - edf_white(n, 8.0)).abs() < 1e-9);
        let mix = edf_mixed(&[1.0, 1.0, 0.0], 10000, 8);
        assert!(mix < edf_white(n, 8.0) && mix > gr);
    }
}
