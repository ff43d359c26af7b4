//! Exact moments of a quantized Gaussian: the output of the converter for input
//! `y + n`, `n ~ N(0, sigma^2)`. Unlike Sheppard's `sigma^2 + LSB^2/12`, these hold for
//! any sigma, including sigma far below the LSB where the output sticks to one level.
//! From 1.5 LSB on, away from the rails, they are Sheppard's, in closed form (exact there
//! to the rounding error's Fourier terms, at most 5.2e-20 LSB); elsewhere the output
//! levels are summed.

use crate::scenario::Rounding;
use crate::sensor::adc::Adc;

use super::normal_cdf;

/// Mean, variance and fourth central moment of the converter's output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Moments {
    /// E[out].
    pub mean: f64,
    /// Var[out].
    pub var: f64,
    /// E[(out - mean)^4].
    pub m4: f64,
}

/// The moments of `adc(y + n)`, `n ~ N(0, sigma^2)`, rails included.
///
/// A pure function of its arguments' bits, remembered per thread ([`MEMO_ENTRIES`]): the
/// trials of one sweep setting ask for the same levels and noise segment after segment
/// (the prediction depends on the truth, not on the draws), and a remembered answer is
/// the same bits as a fresh one.
pub fn moments(adc: &Adc, y: f64, sigma: f64) -> Moments {
    // A closed form costs less than a lookup.
    if let Some(m) = closed_form_moments(adc, y, sigma) {
        return m;
    }
    let key = MemoKey {
        range: adc.range.to_bits(),
        lsb: adc.lsb.to_bits(),
        truncate: adc.rounding == Rounding::Truncate,
        y: y.to_bits(),
        sigma: sigma.to_bits(),
    };
    MEMO.with_borrow_mut(|memo| {
        if let Some(m) = memo.get(&key) {
            return *m;
        }
        // The closed form was tried above.
        let m = level_sum_moments(adc, y, sigma);
        if memo.len() >= MEMO_ENTRIES {
            memo.clear();
        }
        memo.insert(key, m);
        m
    })
}

/// The most answers [`moments`] remembers per thread (about 2 MB, so that the memo stays
/// in cache: a lookup that misses the cache costs as much as a short sum); past it the memo
/// starts afresh. A 595-segment setting asks for 12 495 (3 axes, 7 Hermite nodes).
pub const MEMO_ENTRIES: usize = 1 << 15;

/// The bits [`moments`] depends on (`bits` and the rounding fix the rest of the converter).
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
struct MemoKey {
    range: u64,
    lsb: u64,
    truncate: bool,
    y: u64,
    sigma: u64,
}

/// A multiply-rotate hash of the key's words (the FxHash step): the keys are not chosen by
/// an adversary, and SipHash would cost more than a short sum of levels.
#[derive(Default)]
struct WordHasher(u64);

impl std::hash::Hasher for WordHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.write_u64(u64::from(*b));
        }
    }
    fn write_u8(&mut self, v: u8) {
        self.write_u64(u64::from(v));
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0.rotate_left(5) ^ v).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}

type Memo = std::collections::HashMap<MemoKey, Moments, std::hash::BuildHasherDefault<WordHasher>>;

thread_local! {
    static MEMO: std::cell::RefCell<Memo> = std::cell::RefCell::new(Memo::default());
    // The (value, probability) pairs of one level sum, kept between calls: a first
    // analysis sums afresh for nearly every call and need not allocate for each.
    static LEVEL_PROBS: std::cell::RefCell<Vec<(f64, f64)>> =
        const { std::cell::RefCell::new(Vec::new()) };
}

/// Where count c's inputs `[(c - offset) lsb, (c + 1 - offset) lsb)` start within it.
fn level_offset(adc: &Adc) -> f64 {
    match adc.rounding {
        Rounding::Nearest => 0.5,
        Rounding::Truncate => 0.0,
    }
}

/// The counts of the levels within 8 sigma of `y` (the level sum's window), and of the
/// two rails.
fn window_and_rails(adc: &Adc, y: f64, sigma: f64) -> ([i64; 2], [i64; 2]) {
    let c_min = adc.count(-adc.range);
    let c_max = adc.count(adc.range);
    let lo_c = adc.count(y - 8.0 * sigma).max(c_min);
    let hi_c = adc.count(y + 8.0 * sigma).min(c_max);
    ([lo_c, hi_c], [c_min, c_max])
}

/// [`moments`] where they need no sum: no noise, or noise of at least
/// [`UNIFORM_ERROR_SIGMA_LSB`] with neither rail within the level sum's 8 sigma.
fn closed_form_moments(adc: &Adc, y: f64, sigma: f64) -> Option<Moments> {
    if sigma <= 0.0 {
        return Some(Moments {
            mean: adc.value(adc.count(y)),
            var: 0.0,
            m4: 0.0,
        });
    }
    if sigma < UNIFORM_ERROR_SIGMA_LSB * adc.lsb {
        return None;
    }
    let ([lo_c, hi_c], [c_min, c_max]) = window_and_rails(adc, y, sigma);
    (lo_c > c_min && hi_c < c_max)
        .then(|| uniform_error_moments(adc.lsb, y, sigma, level_offset(adc)))
}

/// [`moments`] computed afresh.
#[cfg(test)]
fn compute_moments(adc: &Adc, y: f64, sigma: f64) -> Moments {
    closed_form_moments(adc, y, sigma).unwrap_or_else(|| level_sum_moments(adc, y, sigma))
}

/// [`moments`] where [`closed_form_moments`] has none: the levels summed.
fn level_sum_moments(adc: &Adc, y: f64, sigma: f64) -> Moments {
    let offset = level_offset(adc);
    let ([lo_c, hi_c], _) = window_and_rails(adc, y, sigma);
    if hi_c - lo_c >= MAX_SUMMED_LEVELS {
        return wide_moments(adc, y, sigma, offset);
    }
    summed_moments(adc, y, sigma, offset, lo_c..=hi_c)
}

/// The noise (in LSB) from which [`moments`] away from the rails takes the output as the
/// input plus a rounding error uniform over one LSB and independent of it. What that
/// leaves out is the rounding error's dependence on where the input falls within a level:
/// its Fourier terms, damped by `exp(-2 pi^2 k^2 (sigma / lsb)^2)`, at most 5.2e-20 of the
/// LSB from 1.5 LSB on (k = 1), far below the level sum's own rounding (of order
/// `levels * f64::EPSILON`). Below it the dependence is real (at 0.5 LSB the variance swings
/// by +-2.4 % of `sigma^2 + lsb^2 / 12` across a level, at 1 LSB by +-1e-8) and the
/// levels are summed.
pub const UNIFORM_ERROR_SIGMA_LSB: f64 = 1.5;

/// The moments of `y + n + e`, `n ~ N(0, sigma^2)`, `e` uniform over one LSB starting
/// `(offset - 1) lsb` from the input (rounding to nearest: centred; truncation: below):
/// mean `y + (offset - 1/2) lsb`, variance `sigma^2 + lsb^2 / 12` (Sheppard), fourth
/// central moment `3 sigma^4 + sigma^2 lsb^2 / 2 + lsb^4 / 80`.
fn uniform_error_moments(lsb: f64, y: f64, sigma: f64, offset: f64) -> Moments {
    let (s2, l2) = (sigma * sigma, lsb * lsb);
    Moments {
        mean: y + (offset - 0.5) * lsb,
        var: s2 + l2 / 12.0,
        m4: 3.0 * s2 * s2 + 0.5 * s2 * l2 + l2 * l2 / 80.0,
    }
}

/// The moments summed level by level over `levels` (those within 8 sigma of `y`).
fn summed_moments(
    adc: &Adc,
    y: f64,
    sigma: f64,
    offset: f64,
    levels: std::ops::RangeInclusive<i64>,
) -> Moments {
    let lsb = adc.lsb;
    let c_min = adc.count(-adc.range);
    let c_max = adc.count(adc.range);
    let (lo_c, hi_c) = (*levels.start(), *levels.end());
    LEVEL_PROBS.with_borrow_mut(|probs| {
        probs.clear();
        probs.reserve((hi_c - lo_c + 1) as usize);
        // Level c's upper edge is level c + 1's lower edge, the same bits (`c + 1.0` is exact
        // for any count), so each edge's CDF is evaluated once and handed on.
        let mut cdf_lower = normal_cdf(if lo_c == c_min {
            f64::NEG_INFINITY
        } else {
            ((lo_c as f64 - offset) * lsb - y) / sigma
        });
        for c in lo_c..=hi_c {
            let upper = if c == c_max {
                f64::INFINITY
            } else {
                ((c as f64 + 1.0 - offset) * lsb - y) / sigma
            };
            let cdf_upper = normal_cdf(upper);
            let p = (cdf_upper - cdf_lower).max(0.0);
            probs.push((adc.value(c), p));
            cdf_lower = cdf_upper;
        }
        level_moments(probs)
    })
}

/// Mean, variance and fourth central moment of output values `(value, probability)`, the
/// probabilities normalised by their sum (the levels summed may miss a far tail).
fn level_moments(probs: &[(f64, f64)]) -> Moments {
    let total: f64 = probs.iter().map(|(_, p)| p).sum();
    let mean = probs.iter().map(|(v, p)| v * p).sum::<f64>() / total;
    let var = probs
        .iter()
        .map(|(v, p)| (v - mean).powi(2) * p)
        .sum::<f64>()
        / total;
    let m4 = probs
        .iter()
        .map(|(v, p)| (v - mean).powi(4) * p)
        .sum::<f64>()
        / total;
    Moments { mean, var, m4 }
}

/// The most output levels [`moments`] sums one by one. Beyond it sigma exceeds 256 LSB
/// (4096 levels over 16 sigma), where the rounding error is uniform and independent of the
/// input to within `exp(-2 pi^2 (sigma / lsb)^2)`, far below f64 resolution, so the closed
/// form of [`wide_moments`] is as exact (within a few sigma of a rail, to `(lsb / sigma)^2`
/// relative, below 2e-5) and its cost does not grow with `2^bits`.
pub const MAX_SUMMED_LEVELS: i64 = 4096;

/// Binomial coefficients `C(k, j)`, k < 5.
const BINOMIAL: [[f64; 5]; 5] = [
    [1.0, 0.0, 0.0, 0.0, 0.0],
    [1.0, 1.0, 0.0, 0.0, 0.0],
    [1.0, 2.0, 1.0, 0.0, 0.0],
    [1.0, 3.0, 3.0, 1.0, 0.0],
    [1.0, 4.0, 6.0, 4.0, 1.0],
];

/// `E[Z^k; alpha < Z < beta]`, `Z ~ N(0, 1)`, for k = 0..=4 (the truncated-normal recursion
/// `M_k = (k - 1) M_{k-2} + alpha^(k-1) phi(alpha) - beta^(k-1) phi(beta)`).
fn truncated_normal_moments(alpha: f64, beta: f64) -> [f64; 5] {
    let pdf = |z: f64| (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt();
    // z^k phi(z), zero where phi underflows (also for infinite z, where it would be NaN).
    let edge = |z: f64, k: i32| {
        let p = pdf(z);
        if p == 0.0 { 0.0 } else { z.powi(k) * p }
    };
    let tail = |k: i32| edge(alpha, k) - edge(beta, k);
    let mut m = [0.0; 5];
    m[0] = normal_cdf(beta) - normal_cdf(alpha);
    m[1] = tail(0);
    for k in 2..5 {
        m[k] = (k - 1) as f64 * m[k - 2] + tail(k as i32 - 1);
    }
    m
}

/// The moments of [`moments`] when sigma spans more than [`MAX_SUMMED_LEVELS`] levels:
/// between the rails the output is the input plus an independent uniform rounding error;
/// each rail holds the normal tail beyond its threshold.
fn wide_moments(adc: &Adc, y: f64, sigma: f64, offset: f64) -> Moments {
    let lsb = adc.lsb;
    let (c_min, c_max) = (adc.count(-adc.range), adc.count(adc.range));
    // Interior counts c_min + 1 ..= c_max - 1 take the inputs [alpha, beta) (standardised).
    let alpha = ((c_min as f64 + 1.0 - offset) * lsb - y) / sigma;
    let beta = ((c_max as f64 - offset) * lsb - y) / sigma;
    let z = truncated_normal_moments(alpha, beta);
    // The rounding error out - in is uniform on [u0, u0 + lsb].
    let u0 = (offset - 1.0) * lsb;
    let u = |m: i32| ((u0 + lsb).powi(m + 1) - u0.powi(m + 1)) / ((m + 1) as f64 * lsb);
    // Raw moments of d = out - y, weighted by probability (not yet normalised).
    let (p_lo, p_hi) = (normal_cdf(alpha), normal_cdf(-beta));
    let (d_lo, d_hi) = (adc.value(c_min) - y, adc.value(c_max) - y);
    let mut raw = [0.0; 5];
    for (k, r) in raw.iter_mut().enumerate() {
        let interior: f64 = (0..=k)
            .map(|j| BINOMIAL[k][j] * sigma.powi(j as i32) * z[j] * u((k - j) as i32))
            .sum();
        *r = interior + p_lo * d_lo.powi(k as i32) + p_hi * d_hi.powi(k as i32);
    }
    let e = |k: usize| raw[k] / raw[0];
    let m = e(1);
    let var = e(2) - m * m;
    let m4 = e(4) - 4.0 * m * e(3) + 6.0 * m * m * e(2) - 3.0 * m.powi(4);
    Moments {
        mean: y + m,
        var: var.max(0.0),
        m4: m4.max(0.0),
    }
}

/// Gauss-Hermite nodes and weights (probabilists', normalised to sum 1) for averaging a
/// smooth function over `N(0, 1)`: 7 points integrate polynomials up to degree 13 exactly.
pub const HERMITE7: [(f64, f64); 7] = [
    (-3.750_439_717_725_742, 0.000_548_268_855_972_217_5),
    (-2.366_759_410_734_541, 0.030_757_123_967_586_5),
    (-1.154_405_394_739_968, 0.240_123_178_605_012_7),
    (0.0, 0.457_142_857_142_857_1),
    (1.154_405_394_739_968, 0.240_123_178_605_012_7),
    (2.366_759_410_734_541, 0.030_757_123_967_586_5),
    (3.750_439_717_725_742, 0.000_548_268_855_972_217_5),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn follows_sheppard_for_large_sigma_and_not_for_small() {
        let adc = Adc::new(2.0, 12, Rounding::Nearest);
        let lsb = adc.lsb;
        // Average over the position of y within one LSB.
        let avg_var = |sigma: f64| {
            (0..200)
                .map(|k| moments(&adc, 0.3 + lsb * k as f64 / 200.0, sigma).var)
                .sum::<f64>()
                / 200.0
        };
        let big = avg_var(lsb);
        assert!((big / (lsb * lsb + lsb * lsb / 12.0) - 1.0).abs() < 1e-3);
        let small = avg_var(0.05 * lsb);
        assert!(small < 0.5 * (0.0025 * lsb * lsb + lsb * lsb / 12.0));
        // With sigma -> 0 the output is the plain quantized value.
        let m = moments(&adc, 0.3 + 0.2 * lsb, 1e-9 * lsb);
        assert!((m.mean - adc.value(adc.count(0.3 + 0.2 * lsb))).abs() < 1e-12);
    }

    #[test]
    fn the_closed_form_matches_the_level_sum_where_both_apply() {
        for rounding in [Rounding::Nearest, Rounding::Truncate] {
            let adc = Adc::new(2.0, 18, rounding);
            let offset = level_offset(&adc);
            let sigma = 300.0 * adc.lsb;
            // Mid-range, and close enough to the upper rail that it holds a share.
            for y in [0.123_456, 2.0 - 2.0 * sigma] {
                let levels = adc.count(y - 8.0 * sigma).max(adc.count(-2.0))
                    ..=adc.count(y + 8.0 * sigma).min(adc.count(2.0));
                let summed = summed_moments(&adc, y, sigma, offset, levels);
                let wide = wide_moments(&adc, y, sigma, offset);
                // Away from the rails the two agree to rounding; at a rail the uniform
                // error is cut by the rail's threshold, an effect of order (lsb / sigma)^2.
                let tol = if y < 1.0 { 1e-10 } else { 1e-5 };
                assert!(
                    (summed.mean - wide.mean).abs() < tol * sigma,
                    "{rounding:?} {y}"
                );
                assert!(
                    (summed.var / wide.var - 1.0).abs() < tol,
                    "{rounding:?} {y}"
                );
                assert!(
                    (summed.m4 / wide.m4 - 1.0).abs() < 10.0 * tol,
                    "{rounding:?} {y}"
                );
            }
        }
        // 32 bits with a milli-g noise: 10^7 levels, answered without summing them.
        let adc = Adc::new(2.0, 32, Rounding::Nearest);
        let m = moments(&adc, 0.5, 1e-3);
        assert!((m.var / (1e-6 + adc.lsb * adc.lsb / 12.0) - 1.0).abs() < 1e-9);
    }

    /// The level sum as first written, both edges' CDFs per level: the one-CDF-per-edge
    /// sum and the memo must give its bits.
    fn two_cdf_reference(adc: &Adc, y: f64, sigma: f64) -> Moments {
        let offset = match adc.rounding {
            Rounding::Nearest => 0.5,
            Rounding::Truncate => 0.0,
        };
        let (c_min, c_max) = (adc.count(-adc.range), adc.count(adc.range));
        let lo_c = adc.count(y - 8.0 * sigma).max(c_min);
        let hi_c = adc.count(y + 8.0 * sigma).min(c_max);
        let lsb = adc.lsb;
        let probs: Vec<(f64, f64)> = (lo_c..=hi_c)
            .map(|c| {
                let lower = if c == c_min {
                    f64::NEG_INFINITY
                } else {
                    ((c as f64 - offset) * lsb - y) / sigma
                };
                let upper = if c == c_max {
                    f64::INFINITY
                } else {
                    ((c as f64 + 1.0 - offset) * lsb - y) / sigma
                };
                (
                    adc.value(c),
                    (normal_cdf(upper) - normal_cdf(lower)).max(0.0),
                )
            })
            .collect();
        // The same sums over the levels: what is compared is the edges' CDFs.
        level_moments(&probs)
    }

    /// The level sum over the levels within 8 sigma of `y`, and how many it sums.
    fn summed_over_window(adc: &Adc, y: f64, sigma: f64) -> (Moments, f64) {
        let ([lo_c, hi_c], _) = window_and_rails(adc, y, sigma);
        let summed = summed_moments(adc, y, sigma, level_offset(adc), lo_c..=hi_c);
        (summed, (hi_c - lo_c + 1) as f64)
    }

    #[test]
    fn shared_edges_and_the_memo_give_the_bits_of_the_two_cdf_sum() {
        let bits_of = |m: Moments| [m.mean, m.var, m.m4].map(f64::to_bits);
        for (bits, rounding) in [
            (8, Rounding::Nearest),
            (12, Rounding::Truncate),
            (16, Rounding::Nearest),
        ] {
            let adc = Adc::new(2.0, bits, rounding);
            // Mid-range, at both rails, and a level edge; sigma from 0.1 to 50 LSB.
            for y in [0.3, -2.0, 2.0 - adc.lsb, 0.5 * adc.lsb, 1.9999] {
                for s in [0.1, 1.0, 7.3, 50.0] {
                    let sigma = s * adc.lsb;
                    let reference = bits_of(two_cdf_reference(&adc, y, sigma));
                    assert_eq!(bits_of(summed_over_window(&adc, y, sigma).0), reference);
                    // What `moments` answers, twice: a fresh answer, then a remembered one.
                    let fresh = bits_of(compute_moments(&adc, y, sigma));
                    assert_eq!(bits_of(moments(&adc, y, sigma)), fresh);
                    assert_eq!(bits_of(moments(&adc, y, sigma)), fresh);
                }
            }
        }
        // Power: the memo keys on every input, so a neighbouring y or another converter
        // is answered afresh, not with a remembered value.
        let adc = Adc::new(2.0, 12, Rounding::Nearest);
        let a = moments(&adc, 0.3, adc.lsb);
        let b = moments(&adc, 0.3 + adc.lsb / 3.0, adc.lsb);
        assert_ne!(bits_of(a), bits_of(b));
        let truncating = Adc::new(2.0, 12, Rounding::Truncate);
        assert_ne!(bits_of(moments(&truncating, 0.3, adc.lsb)), bits_of(a));
    }

    /// From [`UNIFORM_ERROR_SIGMA_LSB`] on, away from the rails, the closed form is the
    /// level sum to the level sum's own arithmetic, on 12- and 16-bit converters, both
    /// roundings, sigma from 1.5 to 200 LSB, inputs across a level and across the range.
    /// Tolerances, from the level sum's arithmetic over its `n` levels (each value and
    /// difference rounded to `eps (|y| + 9 sigma)`, each sum `n eps` relative) and its
    /// cut at the levels holding `y +- 8 sigma` (normal mass beyond: `E[Z^2; |Z| > 8]`
    /// 8.3e-14 of the variance, `E[Z^4; |Z| > 8]` 1.8e-12 of the fourth moment):
    /// mean `4 n eps (|y| + 9 sigma)`; variance and fourth moment relative
    /// `8 eps (|y| + 9 sigma) / sigma + 4 n eps` plus the cut's share. The Fourier terms
    /// left out (5.2e-20 LSB at 1.5 LSB) are below all of these.
    /// Power: at 0.5 LSB the closed form misses the level sum's variance far outside the
    /// same tolerance, and a truncating converter's mean half an LSB above (the other
    /// sign of the offset) fails.
    #[test]
    fn the_uniform_error_form_is_the_level_sum_from_its_threshold() {
        let eps = f64::EPSILON;
        let check = |adc: &Adc, y: f64, sigma: f64| -> (bool, bool, bool) {
            let (summed, n) = summed_over_window(adc, y, sigma);
            let closed = uniform_error_moments(adc.lsb, y, sigma, level_offset(adc));
            let reach = y.abs() + 9.0 * sigma;
            let rel = 8.0 * eps * reach / sigma + 4.0 * n * eps;
            (
                (summed.mean - closed.mean).abs() <= 4.0 * n * eps * reach,
                (summed.var / closed.var - 1.0).abs() <= rel + 1e-13,
                (summed.m4 / closed.m4 - 1.0).abs() <= 2.0 * rel + 2e-12,
            )
        };
        let mut cases = 0;
        for bits in [12, 16] {
            for rounding in [Rounding::Nearest, Rounding::Truncate] {
                let adc = Adc::new(2.0, bits, rounding);
                for s in [1.5, 2.0, 3.7, 6.5536, 50.0, 200.0] {
                    let sigma = s * adc.lsb;
                    for centre in [0.0, 0.3, -1.2, 1.5] {
                        for k in 0..7 {
                            let y = centre + adc.lsb * f64::from(k) / 7.0;
                            // The closed form is taken only with both rails out of reach.
                            let ([lo_c, hi_c], [c_min, c_max]) = window_and_rails(&adc, y, sigma);
                            if lo_c <= c_min || hi_c >= c_max {
                                continue;
                            }
                            let got = check(&adc, y, sigma);
                            assert_eq!(got, (true, true, true), "{bits} {rounding:?} {s} {y}");
                            cases += 1;
                        }
                    }
                }
            }
        }
        assert!(cases >= 150, "{cases}");
        // Power: below the threshold the input's place within a level shows.
        let adc = Adc::new(2.0, 12, Rounding::Nearest);
        let centred = check(&adc, adc.value(307), 0.5 * adc.lsb);
        assert!(
            !centred.1,
            "at 0.5 LSB the variance on a level centre is not Sheppard's"
        );
        // Power: the truncating converter's half-LSB offset has its sign.
        let truncating = Adc::new(2.0, 12, Rounding::Truncate);
        let sigma = 6.5536 * truncating.lsb;
        let (summed, _) = summed_over_window(&truncating, 0.3, sigma);
        let wrong_sign = uniform_error_moments(truncating.lsb, 0.3, sigma, 1.0);
        assert!((summed.mean - wrong_sign.mean).abs() > 0.9 * truncating.lsb);
    }

    #[test]
    fn hermite_weights_integrate_the_normal_moments() {
        let m = |k: i32| HERMITE7.iter().map(|(x, w)| w * x.powi(k)).sum::<f64>();
        assert!((m(0) - 1.0).abs() < 1e-12);
        assert!((m(2) - 1.0).abs() < 1e-12);
        assert!((m(4) - 3.0).abs() < 1e-10);
        assert!((m(6) - 15.0).abs() < 1e-9);
    }
}
