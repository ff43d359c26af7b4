//! Overlapping Allan deviation of rate samples (IEEE Std 952 / 1293 practice), computed
//! in O(N) per averaging time from cumulative sums, with chi-square confidence bounds.
//!
//! For samples `y_i` at `rate_hz` and averaging factor `m` (tau = m / rate_hz), with
//! `X_k = sum_{i<k} (y_i - mean)`:
//!
//! ```text
//! AVAR(tau) = sum_{j=0}^{N-2m} (X_{j+2m} - 2 X_{j+m} + X_j)^2 / (2 m^2 (N - 2m + 1))
//! ```
//!
//! (the mean is removed first: it does not change the result and keeps the sums small).
//! Bounds use the equivalent degrees of freedom for white noise of the overlapping
//! estimator (Howe, Allan and Barnes 1981 / Greenhall):
//! `edf = (3 (N - 1) / (2 m) - 2 (N - 2) / N) * 4 m^2 / (4 m^2 + 5)`, and the
//! exact chi-square quantiles (the regularized incomplete gamma inverted by bisection;
//! the Wilson-Hilferty approximation went negative near edf 1 and sent the upper bound
//! to ~1e150). With edf floored at 1 the bounds stay finite: at 95 % and edf 1 the
//! upper bound is 31.9 x the estimate, the lower 0.446 x.

/// One point of an Allan deviation curve.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct AllanPoint {
    /// Averaging time, seconds.
    pub tau_s: f64,
    /// Averaging factor m (samples per average).
    pub m: usize,
    /// Overlapping Allan deviation, in the samples' unit.
    pub adev: f64,
    /// Lower bound of the confidence interval.
    pub adev_lo: f64,
    /// Upper bound of the confidence interval.
    pub adev_hi: f64,
    /// Equivalent degrees of freedom used for the bounds.
    pub edf: f64,
}

/// Averaging factors 1, 2, 4, ... up to the largest with at least `min_terms` terms.
pub fn octave_factors(n: usize) -> Vec<usize> {
    let mut out = Vec::new();
    let mut m = 1usize;
    while n > 2 * m && (n - 2 * m + 1) >= 2 {
        out.push(m);
        m *= 2;
    }
    out
}

/// Regularized lower incomplete gamma `P(a, x)`: the series for `x < a + 1`, the
/// continued fraction (modified Lentz) otherwise, each to 1e-15 relative.
fn gamma_p(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    let log_front = a * x.ln() - x - libm::lgamma(a);
    if x < a + 1.0 {
        let (mut term, mut sum, mut ap) = (1.0 / a, 1.0 / a, a);
        for _ in 0..10_000 {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        (sum.ln() + log_front).exp().min(1.0)
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-16 {
                break;
            }
        }
        (1.0 - (log_front.exp() * h)).max(0.0)
    }
}

/// Chi-square quantile with `k` (real, > 0) degrees of freedom: the exact inverse of
/// `P(k/2, x/2)` by bisection on `ln x` (monotone, so it cannot fail to converge; 200
/// halvings of a bracket of width ~1400 in `ln x` reach the f64 resolution).
fn chi2_quantile(p: f64, k: f64) -> f64 {
    let cdf = |x: f64| gamma_p(0.5 * k, 0.5 * x);
    let (mut lo, mut hi) = (-700.0f64, 700.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if cdf(mid.exp()) < p {
            lo = mid
        } else {
            hi = mid
        }
    }
    (0.5 * (lo + hi)).exp()
}

/// The overlapping Allan deviation of `y` at the averaging factors `factors`, with
/// two-sided `confidence` bounds (e.g. 0.95). Factors with fewer than one difference
/// (`2m >= N`) are left out. Returns nothing for fewer than 3 samples.
pub fn overlapping_adev(
    y: &[f64],
    rate_hz: f64,
    factors: &[usize],
    confidence: f64,
) -> Vec<AllanPoint> {
    let n = y.len();
    if n < 3 {
        return Vec::new();
    }
    let mean = y.iter().sum::<f64>() / n as f64;
    let mut x = Vec::with_capacity(n + 1);
    x.push(0.0);
    let mut acc = 0.0;
    for v in y {
        acc += v - mean;
        x.push(acc);
    }
    let (p_lo, p_hi) = ((1.0 + confidence) / 2.0, (1.0 - confidence) / 2.0);
    factors
        .iter()
        .filter(|&&m| m >= 1 && 2 * m < n)
        .map(|&m| {
            let terms = n - 2 * m + 1;
            let mut sum = 0.0;
            for j in 0..terms {
                let d = x[j + 2 * m] - 2.0 * x[j + m] + x[j];
                sum += d * d;
            }
            let mf = m as f64;
            let adev = (sum / (2.0 * mf * mf * terms as f64)).sqrt();
            let nf = n as f64;
            let edf = ((3.0 * (nf - 1.0) / (2.0 * mf) - 2.0 * (nf - 2.0) / nf) * 4.0 * mf * mf
                / (4.0 * mf * mf + 5.0))
                .max(1.0);
            AllanPoint {
                tau_s: mf / rate_hz,
                m,
                adev,
                adev_lo: adev * (edf / chi2_quantile(p_lo, edf)).sqrt(),
                adev_hi: adev * (edf / chi2_quantile(p_hi, edf)).sqrt(),
                edf,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    /// Chi-square quantiles against published tables (NIST/SEMATECH e-Handbook 1.3.6.7.4,
    /// 2 ln 2 for the median at k = 2), and finite, ordered bounds at edf 1.
    #[test]
    fn chi2_quantile_matches_tables() {
        let cases = [
            (0.975, 1.0, 5.023886),
            (0.025, 1.0, 0.000982069),
            (0.975, 10.0, 20.48318),
            (0.025, 10.0, 3.246973),
            (0.5, 2.0, 2.0 * std::f64::consts::LN_2),
            (0.995, 100.0, 140.1695),
            (0.005, 100.0, 67.32756),
        ];
        for (p, k, want) in cases {
            let got = chi2_quantile(p, k);
            assert!(
                ((got - want) / want).abs() < 2e-6,
                "chi2({p}, {k}) = {got}, table {want}"
            );
        }
        let hi = (1.0 / chi2_quantile(0.025, 1.0)).sqrt();
        let lo = (1.0 / chi2_quantile(0.975, 1.0)).sqrt();
        assert!(hi.is_finite() && (hi - 31.91).abs() < 0.01 && (lo - 0.4462).abs() < 1e-3);
    }

    /// The definition, term by term (O(N m)), to check the cumulative-sum form against.
    fn direct(y: &[f64], m: usize) -> f64 {
        let n = y.len();
        let avg = |j: usize| y[j..j + m].iter().sum::<f64>() / m as f64;
        let terms = n - 2 * m + 1;
        let s: f64 = (0..terms).map(|j| (avg(j + m) - avg(j)).powi(2)).sum();
        (s / (2.0 * terms as f64)).sqrt()
    }

    #[test]
    fn cumulative_sums_equal_the_definition() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let y: Vec<f64> = (0..1000)
            .map(|i| {
                let z: f64 = StandardNormal.sample(&mut rng);
                5.0 + z + 1e-3 * i as f64
            })
            .collect();
        let pts = overlapping_adev(&y, 100.0, &[1, 2, 3, 7, 50, 333], 0.95);
        assert_eq!(pts.len(), 6);
        for p in pts {
            let d = direct(&y, p.m);
            assert!(
                (p.adev / d - 1.0).abs() < 1e-9,
                "m {}: {} vs {d}",
                p.m,
                p.adev
            );
            assert!((p.tau_s - p.m as f64 / 100.0).abs() < 1e-15);
            assert!(p.adev_lo < p.adev && p.adev < p.adev_hi);
        }
    }

    #[test]
    fn white_noise_follows_sigma_over_sqrt_tau_within_its_bands() {
        // White rate noise of std sigma per sample at rate f: ADEV(tau) = sigma / sqrt(tau f).
        // Bands at 1 - 1e-3 per tau (Sidak over about 16 taus leaves a 1.6% false-alarm rate).
        let (sigma, rate) = (0.02, 200.0);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let y: Vec<f64> = (0..200_000)
            .map(|_| {
                let z: f64 = StandardNormal.sample(&mut rng);
                sigma * z
            })
            .collect();
        let pts = overlapping_adev(&y, rate, &octave_factors(y.len()), 1.0 - 1e-3);
        assert!(pts.len() >= 15);
        for p in &pts {
            let want = sigma / (p.tau_s * rate).sqrt();
            assert!(
                p.adev_lo <= want && want <= p.adev_hi,
                "tau {}: {} [{}, {}] vs {want}",
                p.tau_s,
                p.adev,
                p.adev_lo,
                p.adev_hi
            );
        }
        // Power: a truth twice the noise is outside the band at the short taus.
        assert!(
            pts[..5]
                .iter()
                .all(|p| 2.0 * sigma / (p.tau_s * rate).sqrt() > p.adev_hi)
        );
    }

    #[test]
    fn random_walk_rises_with_slope_one_half() {
        // Rate random walk K: ADEV(tau) = K sqrt(tau / 3); increments K / sqrt(rate) per sample.
        // At m <= 1000 of N = 400000 the curve rests on >= 400 non-overlapping averages;
        // for random walk the overlapping estimator keeps roughly a third of those as
        // degrees of freedom, a relative sd near 1/sqrt(2 * 130) = 6%: 10% is about 1.6 sd
        // per point, for this one seeded draw (a statistical check, not a pinned value).
        let (k, rate) = (0.01f64, 100.0f64);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut b = 0.0;
        let y: Vec<f64> = (0..400_000)
            .map(|_| {
                let z: f64 = StandardNormal.sample(&mut rng);
                b += k / rate.sqrt() * z;
                b
            })
            .collect();
        let pts = overlapping_adev(&y, rate, &[100, 300, 1000], 0.95);
        for p in &pts {
            let want = k * (p.tau_s / 3.0).sqrt();
            assert!(
                (p.adev / want - 1.0).abs() < 0.1,
                "tau {}: {} vs {want}",
                p.tau_s,
                p.adev
            );
            // Power: 1.5 K is rejected.
            assert!((p.adev / (1.5 * want) - 1.0).abs() > 0.1);
        }
    }

    #[test]
    fn equals_allantools_oadev() {
        // allantools 2024.06 `oadev(y, rate=50.0, data_type="freq", taus=m/50)` on this
        // deterministic sequence (computed once with allantools, values pasted here).
        let y: Vec<f64> = (0..5000)
            .map(|i| (i as f64 * 0.1).sin() + (i % 7) as f64 * 0.01 + 1e-4 * i as f64)
            .collect();
        let want = [
            0.05292062101121494,
            0.10135483055942432,
            0.19779663707754414,
            0.3789821393559069,
            0.6432199495876024,
            0.6250023274312013,
            0.0046560486504411925,
            0.009298738138990618,
            0.018576213665606786,
            0.0370515899901656,
            0.073502946026904,
            0.1451398343876499,
        ];
        let factors: Vec<usize> = (0..12).map(|k| 1 << k).collect();
        let got = overlapping_adev(&y, 50.0, &factors, 0.95);
        assert_eq!(got.len(), 12);
        for (p, w) in got.iter().zip(want) {
            assert!(
                (p.adev / w - 1.0).abs() < 1e-9,
                "m {}: {} vs {w}",
                p.m,
                p.adev
            );
        }
    }

    #[test]
    fn short_and_constant_inputs() {
        assert!(overlapping_adev(&[1.0, 2.0], 1.0, &[1], 0.95).is_empty());
        let p = overlapping_adev(&[3.0; 10], 1.0, &[1, 2], 0.95);
        assert!(p.iter().all(|p| p.adev == 0.0));
        assert_eq!(octave_factors(9), vec![1, 2, 4]);
    }
}

/// One axis' Allan curve and the noise terms read off it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AxisCurve {
    /// Averaging times, seconds.
    pub tau_s: Vec<f64>,
    /// Overlapping Allan deviation at each tau.
    pub adev: Vec<f64>,
    /// Lower confidence bound.
    pub adev_lo: Vec<f64>,
    /// Upper confidence bound.
    pub adev_hi: Vec<f64>,
    /// White-noise density N (unit per sqrt(Hz)): the slope -1/2 line read at tau = 1 s.
    pub white_noise_density: Option<f64>,
    /// Random walk K (unit per sqrt(s)): the slope +1/2 line read at tau = 3 s.
    pub random_walk: Option<f64>,
    /// Bias instability (unit): the flat part's minimum divided by 0.664.
    pub bias_instability: Option<f64>,
}

/// The Allan deviation of a long steady segment, per axis.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AllanReport {
    /// The segment the curves come from.
    pub segment: u64,
    /// Its samples.
    pub samples: usize,
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Confidence of the bounds.
    pub confidence: f64,
    /// Axis x.
    pub x: AxisCurve,
    /// Axis y.
    pub y: AxisCurve,
    /// Axis z.
    pub z: AxisCurve,
}

/// Local log-log slope at each point (mean of the slopes to its neighbours).
fn slopes(p: &[AllanPoint]) -> Vec<f64> {
    let seg: Vec<f64> = p
        .windows(2)
        .map(|w| (w[1].adev / w[0].adev).ln() / (w[1].tau_s / w[0].tau_s).ln())
        .collect();
    (0..p.len())
        .map(
            |i| match (i.checked_sub(1).and_then(|j| seg.get(j)), seg.get(i)) {
                (Some(a), Some(b)) => 0.5 * (a + b),
                (Some(a), None) | (None, Some(a)) => *a,
                (None, None) => f64::NAN,
            },
        )
        .collect()
}

fn geometric_mean(v: impl Iterator<Item = f64>) -> Option<f64> {
    let (s, n) = v
        .filter(|x| *x > 0.0)
        .fold((0.0, 0usize), |(s, n), x| (s + x.ln(), n + 1));
    (n > 0).then(|| (s / n as f64).exp())
}

/// Which points of a curve each identified term is read from (indices into the curve),
/// so that a validation can apply the same reading to a predicted curve.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Selections {
    /// The slope -1/2 points the white-noise density is the geometric mean of.
    pub white: Vec<usize>,
    /// The slope +1/2 points the random walk is the geometric mean of.
    pub random_walk: Vec<usize>,
    /// The flat points whose minimum gives the bias instability.
    pub flat: Vec<usize>,
}

/// The points each term is read from, from the curve alone (`tau_s`, `adev`): a point
/// belongs to a slope's line when its local slope is within 0.1 of it (the bends between
/// terms are left out); the flat part is wider (+-0.25). The white-noise density is read
/// near tau = 1 s: the points of the -1/2 line up to 1 s (all of them where the line starts
/// later), so a bend into drift at long tau does not lift it.
pub fn selections(tau_s: &[f64], adev: &[f64]) -> Selections {
    let p: Vec<AllanPoint> = tau_s
        .iter()
        .zip(adev)
        .map(|(&tau_s, &adev)| AllanPoint {
            tau_s,
            m: 0,
            adev,
            adev_lo: adev,
            adev_hi: adev,
            edf: 0.0,
        })
        .collect();
    let s = slopes(&p);
    let near = |target: f64, width: f64| -> Vec<usize> {
        (0..p.len())
            .filter(|&i| (s[i] - target).abs() <= width)
            .collect()
    };
    let minus = near(-0.5, 0.1);
    let early: Vec<usize> = minus.iter().copied().filter(|&i| tau_s[i] <= 1.0).collect();
    Selections {
        white: if early.is_empty() { minus } else { early },
        random_walk: near(0.5, 0.1),
        flat: near(0.0, 0.25),
    }
}

/// The white-noise density read from `adev` at the selected points (geometric mean of
/// `adev sqrt(tau)`).
pub fn read_white(tau_s: &[f64], adev: &[f64], sel: &[usize]) -> Option<f64> {
    geometric_mean(sel.iter().map(|&i| adev[i] * tau_s[i].sqrt()))
}

/// The random walk read from `adev` at the selected points (geometric mean of
/// `adev sqrt(3 / tau)`).
pub fn read_random_walk(tau_s: &[f64], adev: &[f64], sel: &[usize]) -> Option<f64> {
    geometric_mean(sel.iter().map(|&i| adev[i] * (3.0 / tau_s[i]).sqrt()))
}

/// The bias instability read from `adev` at the selected points (minimum / 0.664, the
/// flicker-floor convention of IEEE Std 952).
pub fn read_bias_instability(adev: &[f64], sel: &[usize]) -> Option<f64> {
    sel.iter()
        .map(|&i| adev[i])
        .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.min(v))))
        .map(|m| m / 0.664)
}

/// The curve of one axis and its identified terms (IEEE Std 952 practice: white noise on
/// the slope -1/2 part read at tau = 1 s, random walk on the slope +1/2 part read at
/// tau = 3 s, bias instability from the flat part). A term whose slope does not appear
/// (within 0.1; the flat part within 0.25) is not identified (`None`); see [`selections`].
pub fn axis_curve(y: &[f64], rate_hz: f64, confidence: f64) -> AxisCurve {
    let p = overlapping_adev(y, rate_hz, &octave_factors(y.len()), confidence);
    let tau_s: Vec<f64> = p.iter().map(|q| q.tau_s).collect();
    let adev: Vec<f64> = p.iter().map(|q| q.adev).collect();
    let sel = selections(&tau_s, &adev);
    AxisCurve {
        white_noise_density: read_white(&tau_s, &adev, &sel.white),
        random_walk: read_random_walk(&tau_s, &adev, &sel.random_walk),
        bias_instability: read_bias_instability(&adev, &sel.flat),
        adev_lo: p.iter().map(|q| q.adev_lo).collect(),
        adev_hi: p.iter().map(|q| q.adev_hi).collect(),
        tau_s,
        adev,
    }
}

/// Allan curves of a long record, 95% bounds.
pub fn allan_report(segment: u64, samples: &[[f64; 3]], rate_hz: f64) -> AllanReport {
    let axis = |i: usize| {
        let y: Vec<f64> = samples.iter().map(|s| s[i]).collect();
        axis_curve(&y, rate_hz, 0.95)
    };
    AllanReport {
        segment,
        samples: samples.len(),
        rate_hz,
        confidence: 0.95,
        x: axis(0),
        y: axis(1),
        z: axis(2),
    }
}

#[cfg(test)]
mod identification_tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    #[test]
    fn white_noise_and_random_walk_are_identified() {
        // N = 0.01 unit/sqrt(Hz) at 100 Hz (sigma = 0.1 per sample) plus K = 1e-3 unit/sqrt(s):
        // the curves cross near tau = 3 N^2 / K^2 = 300 s, so both slopes show in 2e6 samples.
        let (n, k, rate) = (0.01f64, 1e-3f64, 100.0f64);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
        let mut b = 0.0;
        let y: Vec<f64> = (0..2_000_000)
            .map(|_| {
                let (w, v): (f64, f64) = (
                    StandardNormal.sample(&mut rng),
                    StandardNormal.sample(&mut rng),
                );
                b += k / rate.sqrt() * v;
                n * rate.sqrt() * w + b
            })
            .collect();
        let c = axis_curve(&y, rate, 0.95);
        // The white-noise reading averages many short-tau points: within 5%; the random walk
        // rests on the last few octaves (few degrees of freedom): within 35%.
        let nd = c.white_noise_density.unwrap();
        assert!((nd / n - 1.0).abs() < 0.05, "N = {nd}");
        let rw = c.random_walk.unwrap();
        assert!((rw / k - 1.0).abs() < 0.35, "K = {rw}");
        // Power: a truth 20% off in N is rejected.
        assert!((nd / (1.2 * n) - 1.0).abs() > 0.05);
    }
}
