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
//! Bounds use the equivalent degrees of freedom of the overlapping estimator for the
//! noise type that dominates at each tau: the type from the lag-1 autocorrelation of the
//! m-averages (Riley and Greenhall 2004, [`noise_id`]), the edf from Greenhall and Riley
//! 2004 ([`edf_greenhall`], equal to allantools' `edf_greenhall`), and the exact
//! chi-square quantiles (the regularized incomplete gamma inverted by bisection; the
//! Wilson-Hilferty approximation went negative near edf 1 and sent the upper bound to
//! ~1e150). The white-FM edf at every tau overstated the edf where random walk or a
//! Gauss-Markov bump dominates: on static-6h's model (60 min at 50 Hz, 100 seeds) the
//! injected curve fell outside the 95% band at 6.35% of the points, 4.53% with the
//! identified type. Points with edf below [`MIN_EDF`] are left out of the curves.

use rayon::prelude::*;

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
    /// The noise type the edf is for.
    pub noise: PowerLawNoise,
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
pub fn chi2_quantile(p: f64, k: f64) -> f64 {
    let cdf = |x: f64| gamma_p(0.5 * k, 0.5 * x);
    let (mut lo, mut hi) = (-700.0f64, 700.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        let before = (lo, hi);
        if cdf(mid.exp()) < p {
            lo = mid
        } else {
            hi = mid
        }
        // A halving is a function of the bracket alone: once it leaves the bracket as it
        // was (its ends adjacent or equal), every later one does too, so stopping gives the
        // bits of all 200.
        if (lo.to_bits(), hi.to_bits()) == (before.0.to_bits(), before.1.to_bits()) {
            break;
        }
    }
    (0.5 * (lo + hi)).exp()
}

/// A power-law noise type of the frequency (here: rate) samples, `S_y(f) ~ f^alpha`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PowerLawNoise {
    /// alpha = 2 (blue rate noise; does not arise from the simulated terms).
    WhitePm,
    /// alpha = 1.
    FlickerPm,
    /// alpha = 0: white rate noise (angle/velocity random walk), ADEV slope -1/2.
    WhiteFm,
    /// alpha = -1: flicker rate noise (bias instability), flat ADEV.
    FlickerFm,
    /// alpha = -2: rate random walk, ADEV slope +1/2.
    RandomWalkFm,
}

impl PowerLawNoise {
    /// The exponent alpha.
    pub fn alpha(self) -> i32 {
        match self {
            PowerLawNoise::WhitePm => 2,
            PowerLawNoise::FlickerPm => 1,
            PowerLawNoise::WhiteFm => 0,
            PowerLawNoise::FlickerFm => -1,
            PowerLawNoise::RandomWalkFm => -2,
        }
    }

    /// The type of an integer exponent, clamped to 2..=-2: the Allan variance (d = 2)
    /// converges only for alpha > -3 (Greenhall needs `alpha + 2 d > 1`), so a steeper
    /// identification is treated as random walk, the steepest term the sensors carry.
    pub fn of_alpha(alpha: i32) -> PowerLawNoise {
        match alpha {
            a if a >= 2 => PowerLawNoise::WhitePm,
            1 => PowerLawNoise::FlickerPm,
            0 => PowerLawNoise::WhiteFm,
            -1 => PowerLawNoise::FlickerFm,
            _ => PowerLawNoise::RandomWalkFm,
        }
    }
}

/// Lag-1 autocorrelation `sum (x_n - mean)(x_(n+1) - mean) / sum (x_n - mean)^2`
/// (Riley and Greenhall 2004, eq. 2) of the `len` values `x(0), x(1), ...`; 0 for a
/// constant series. The sums run in index order from -0.0, as `iter().sum()` does.
/// `N` series at once, `x(i)[k]` the value `i` of series `k`: each series by the same
/// operations in the same order as alone (so the same bits), their sums side by side
/// (independent chains, so the adds overlap).
#[inline]
fn lag1_acf_lanes<const N: usize>(len: usize, x: impl Fn(usize) -> [f64; N]) -> [f64; N] {
    let mut total = [-0.0; N];
    for i in 0..len {
        let v = x(i);
        for k in 0..N {
            total[k] += v[k];
        }
    }
    let mean: [f64; N] = std::array::from_fn(|k| total[k] / len as f64);
    let (mut num, mut den) = ([-0.0; N], [-0.0; N]);
    let first = x(0);
    let mut prev: [f64; N] = std::array::from_fn(|k| first[k] - mean[k]);
    for i in 0..len {
        let v = x(i);
        let cur: [f64; N] = std::array::from_fn(|k| v[k] - mean[k]);
        for k in 0..N {
            if i > 0 {
                num[k] += prev[k] * cur[k];
            }
            den[k] += cur[k].powi(2);
        }
        prev = cur;
    }
    std::array::from_fn(|k| if den[k] > 0.0 { num[k] / den[k] } else { 0.0 })
}

/// `x` minus its least-squares straight line in the index, for `N` series at once (each
/// by the operations it has alone): per series `(xm, b)`, and `tm`, such that the
/// detrended value at `i` is `x_i - xm - b (i - tm)`.
#[inline]
fn linear_trend_lanes<const N: usize>(
    len: usize,
    x: &impl Fn(usize) -> [f64; N],
) -> ([f64; N], [f64; N], f64) {
    let n = len as f64;
    let tm = (n - 1.0) / 2.0;
    let mut total = [-0.0; N];
    for i in 0..len {
        let v = x(i);
        for k in 0..N {
            total[k] += v[k];
        }
    }
    let xm: [f64; N] = std::array::from_fn(|k| total[k] / n);
    let (mut sxy, mut sxx) = ([0.0; N], 0.0);
    for i in 0..len {
        let t = i as f64 - tm;
        let v = x(i);
        for k in 0..N {
            sxy[k] += t * (v[k] - xm[k]);
        }
        sxx += t * t;
    }
    let b = std::array::from_fn(|k| if sxx > 0.0 { sxy[k] / sxx } else { 0.0 });
    (xm, b, tm)
}

/// The means of consecutive blocks of `m` samples (`y.len()` a multiple of `m`), each
/// block summed in order from its first sample, as `iter().sum()` does (which starts at
/// -0.0, and `-0.0 + y0 = y0` for every `y0`). Four blocks are summed side by side: their
/// sums are independent chains, so the adds overlap, and each block's bits are those of
/// its own sequential sum.
fn block_means(y: &[f64], m: usize) -> Vec<f64> {
    let mf = m as f64;
    let mut out = Vec::with_capacity(y.len() / m);
    let mut quads = y.chunks_exact(4 * m);
    for q in &mut quads {
        let (b0, b1, b2, b3) = (&q[..m], &q[m..2 * m], &q[2 * m..3 * m], &q[3 * m..]);
        let mut s = [b0[0], b1[0], b2[0], b3[0]];
        for i in 1..m {
            s[0] += b0[i];
            s[1] += b1[i];
            s[2] += b2[i];
            s[3] += b3[i];
        }
        out.extend(s.iter().map(|v| v / mf));
    }
    for b in quads.remainder().chunks_exact(m) {
        out.push(b.iter().sum::<f64>() / mf);
    }
    out
}

/// Samples per tile of [`noise_ids`]' sweep: 2^14 (128 kB, well inside a core's L2), so
/// every factor dividing it reads the tile from cache instead of the whole record again.
const SWEEP_TILE: usize = 1 << 14;

/// Tiles per parallel task of the sweep (2 MB of samples).
const SWEEP_TILES_PER_TASK: usize = 16;

/// [`noise_id`] of `y` at each factor of `ms`, in order: the same values. The block means
/// of every factor that divides [`SWEEP_TILE`] (the octave factors up to 2^14) are made in
/// one sweep over the record ([`sweep_block_means`]) rather than one pass per factor; the
/// identifications then run in parallel, one task per factor.
pub fn noise_ids(y: &[f64], ms: &[usize]) -> Vec<Option<PowerLawNoise>> {
    noise_ids_tiled(y, ms, SWEEP_TILE, SWEEP_TILES_PER_TASK, None)
}

/// [`noise_ids`] with the tile sizes given, and `at_one` the type at factor 1 where the
/// caller has it already ([`noise_ids_at_one`]).
fn noise_ids_tiled(
    y: &[f64],
    ms: &[usize],
    tile: usize,
    tiles_per_task: usize,
    at_one: Option<Option<PowerLawNoise>>,
) -> Vec<Option<PowerLawNoise>> {
    // The factors whose block means the sweep makes: >= 2, identified (enough blocks),
    // and whole blocks in every tile.
    let swept: Vec<usize> = ms
        .iter()
        .copied()
        .filter(|&m| m >= 2 && y.len() / m >= MIN_NOISE_ID_POINTS && tile.is_multiple_of(m))
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    let means = sweep_block_means(y, &swept, tile, tiles_per_task);
    ms.par_iter()
        .map(|&m| match (swept.binary_search(&m), at_one) {
            (Ok(j), _) => Some(identify(means[j].len(), &|i| means[j][i])),
            (Err(_), Some(known)) if m == 1 => known,
            (Err(_), _) => noise_id(y, m),
        })
        .collect()
}

/// The block means of `y` for each factor of `ms` (increasing, each dividing `tile`), as
/// [`block_means`]`(&y[..y.len() / m * m], m)` gives them, bit for bit: every block is
/// still summed in order from its first sample. The record is swept once, tile by tile
/// (tasks of `tiles_per_task` tiles in parallel, each writing its own blocks), and a
/// factor twice the one before it continues that factor's block sums: the first half of a
/// block of `2m` is a block of `m`, summed the same way, so only the second half is added.
fn sweep_block_means(y: &[f64], ms: &[usize], tile: usize, tiles_per_task: usize) -> Vec<Vec<f64>> {
    let mut out: Vec<Vec<f64>> = ms.iter().map(|&m| vec![0.0; y.len() / m]).collect();
    let task = tile * tiles_per_task;
    // Each task's blocks of each factor: its samples are whole blocks (task is a multiple
    // of every factor) but for the last task, whose partial block the record leaves out.
    let mut per_task: Vec<Vec<&mut [f64]>> = y.chunks(task).map(|_| Vec::new()).collect();
    for (o, &m) in out.iter_mut().zip(ms) {
        let mut rest: &mut [f64] = o;
        for (slices, part) in per_task.iter_mut().zip(y.chunks(task)) {
            let (mine, after) = std::mem::take(&mut rest).split_at_mut(part.len() / m);
            slices.push(mine);
            rest = after;
        }
    }
    per_task
        .into_par_iter()
        .zip(y.par_chunks(task))
        .for_each(|(mut slices, part)| {
            let mut written = vec![0usize; ms.len()];
            let (mut sums, mut previous) = (Vec::new(), Vec::new());
            for t in part.chunks(tile) {
                let mut previous_m = 0;
                for (j, &m) in ms.iter().enumerate() {
                    let blocks = t.len() / m;
                    sums.clear();
                    if m == 2 * previous_m {
                        // Continue the blocks of m: block k of 2m is block 2k of m, then
                        // the samples of block 2k + 1 of m, one at a time.
                        let h = previous_m;
                        let first: &[f64] = &previous;
                        sums_in_order(t, blocks, h, 2 * h, h, |k| first[2 * k], &mut sums);
                    } else {
                        sums_in_order(t, blocks, 1, m, m - 1, |k| t[k * m], &mut sums);
                    }
                    let mf = m as f64;
                    let dst = &mut slices[j][written[j]..written[j] + blocks];
                    for (d, s) in dst.iter_mut().zip(&sums) {
                        *d = s / mf;
                    }
                    written[j] += blocks;
                    std::mem::swap(&mut sums, &mut previous);
                    previous_m = m;
                }
            }
        });
    out
}

/// Appends to `out`, for each block `k < blocks`, `init(k)` plus the `len` samples
/// `t[offset + k * stride..][..len]` added one at a time in order. Four blocks side by side:
/// their sums are independent chains, so the adds overlap, and each block's bits are those
/// of its own sequential sum.
fn sums_in_order(
    t: &[f64],
    blocks: usize,
    offset: usize,
    stride: usize,
    len: usize,
    init: impl Fn(usize) -> f64,
    out: &mut Vec<f64>,
) {
    let samples = |k: usize| &t[offset + k * stride..][..len];
    let mut k = 0;
    while k + 4 <= blocks {
        let (b0, b1, b2, b3) = (samples(k), samples(k + 1), samples(k + 2), samples(k + 3));
        let mut s = [init(k), init(k + 1), init(k + 2), init(k + 3)];
        for i in 0..len {
            s[0] += b0[i];
            s[1] += b1[i];
            s[2] += b2[i];
            s[3] += b3[i];
        }
        out.extend(s);
        k += 4;
    }
    for k in k..blocks {
        out.push(samples(k).iter().fold(init(k), |s, v| s + v));
    }
}

/// Fewest averages the lag-1 autocorrelation identification works on (Riley and
/// Greenhall 2004 recommend about 30).
pub const MIN_NOISE_ID_POINTS: usize = 30;

/// The dominant power-law noise of rate samples `y` at averaging factor `m`, by the lag-1
/// autocorrelation method (Riley and Greenhall 2004; allantools `autocorr_noise_id` for
/// frequency data, dmax = 2): average in blocks of m, remove a straight line, then
/// difference until `delta = r1 / (1 + r1) < 1/4` (at most twice); alpha is
/// `-round(2 delta) - 2 d`. `None` below [`MIN_NOISE_ID_POINTS`] averages.
pub fn noise_id(y: &[f64], m: usize) -> Option<PowerLawNoise> {
    // The detrended and differenced series are evaluated where they are used (each value
    // by the same operations as when stored), so the only memory is the block means
    // (none for m = 1, where a block's mean is its sample: `(-0.0 + y) / 1 = y`).
    let blocks = y.len() / m.max(1);
    if m == 0 || blocks < MIN_NOISE_ID_POINTS {
        return None;
    }
    if m == 1 {
        return Some(identify(blocks, &|i| y[i]));
    }
    let stored = block_means(&y[..blocks * m], m);
    Some(identify(blocks, &|i| stored[i]))
}

/// The lag-1 identification on the `blocks` block means `avg(0), avg(1), ...`.
fn identify(blocks: usize, avg: &impl Fn(usize) -> f64) -> PowerLawNoise {
    identify_lanes(blocks, &|i| [avg(i)])[0]
}

/// [`identify`] of `N` series at once (`avg(i)[k]` the mean `i` of series `k`), each by
/// the operations it has alone: the same types. A series whose type is found at a
/// difference order keeps it; the next order is computed while any series needs it.
fn identify_lanes<const N: usize>(
    blocks: usize,
    avg: &impl Fn(usize) -> [f64; N],
) -> [PowerLawNoise; N] {
    let (xm, b, tm) = linear_trend_lanes(blocks, avg);
    let x0 = |i: usize| -> [f64; N] {
        let v = avg(i);
        std::array::from_fn(|k| v[k] - xm[k] - b[k] * (i as f64 - tm))
    };
    let x1 = |i: usize| -> [f64; N] {
        let (next, here) = (x0(i + 1), x0(i));
        std::array::from_fn(|k| next[k] - here[k])
    };
    let x2 = |i: usize| -> [f64; N] {
        let (next, here) = (x1(i + 1), x1(i));
        std::array::from_fn(|k| next[k] - here[k])
    };
    let dmax = 2;
    let mut found = [None; N];
    for d in 0..=dmax {
        let r1 = match d {
            0 => lag1_acf_lanes(blocks, x0),
            1 => lag1_acf_lanes(blocks - 1, x1),
            _ => lag1_acf_lanes(blocks - 2, x2),
        };
        for k in 0..N {
            let delta = r1[k] / (1.0 + r1[k]);
            if found[k].is_none() && (delta < 0.25 || d >= dmax) {
                let alpha = -(2.0 * delta).round() as i32 - 2 * d;
                found[k] = Some(PowerLawNoise::of_alpha(alpha));
            }
        }
        if found.iter().all(Option::is_some) {
            break;
        }
    }
    found.map(|t| t.expect("every series is typed at d = dmax"))
}

/// [`noise_id`] at factor 1 of each axis of a record, the three axes at once (three
/// independent chains in each pass, read from the record in place): the same types.
fn noise_ids_at_one(samples: &[[f64; 3]]) -> [Option<PowerLawNoise>; 3] {
    if samples.len() < MIN_NOISE_ID_POINTS {
        return [None; 3];
    }
    identify_lanes(samples.len(), &|i| samples[i]).map(Some)
}

/// Greenhall's `sw(t)` for integer alpha (Greenhall and Riley 2004, eq. 7).
fn greenhall_sw(t: f64, alpha: i32) -> f64 {
    let log_term = |p: i32| {
        if t == 0.0 {
            0.0
        } else {
            t.powi(p) * t.abs().ln()
        }
    };
    match alpha {
        2 => -t.abs(),
        1 => log_term(2),
        0 => t.abs().powi(3),
        -1 => log_term(4),
        -2 => t.abs().powi(5),
        -3 => log_term(6),
        _ => t.abs().powi(7),
    }
}

/// Eq. 8; `f = None` is F = infinity.
fn greenhall_sx(t: f64, f: Option<f64>, alpha: i32) -> f64 {
    match f {
        None => greenhall_sw(t, alpha + 2),
        Some(f) => {
            f * f
                * (2.0 * greenhall_sw(t, alpha)
                    - greenhall_sw(t - 1.0 / f, alpha)
                    - greenhall_sw(t + 1.0 / f, alpha))
        }
    }
}

/// Eq. 9 for d = 2 (the Allan variance): the binomial second difference of sx.
fn greenhall_sz(t: f64, f: Option<f64>, alpha: i32) -> f64 {
    let sx = |u: f64| greenhall_sx(u, f, alpha);
    6.0 * sx(t) - 4.0 * sx(t - 1.0) - 4.0 * sx(t + 1.0) + sx(t - 2.0) + sx(t + 2.0)
}

/// Eq. 10.
fn greenhall_basic_sum(j: f64, mm: f64, s: f64, f: Option<f64>, alpha: i32) -> f64 {
    let sz2 = |t: f64| greenhall_sz(t, f, alpha).powi(2);
    let mut sum = sz2(0.0) + (1.0 - j / mm) * sz2(j / s);
    for k in 1..j as usize {
        sum += 2.0 * (1.0 - k as f64 / mm) * sz2(k as f64 / s);
    }
    sum
}

/// Equivalent degrees of freedom of the (overlapping or not) Allan variance at averaging
/// factor `m` from `n_phase` phase points (frequency samples + 1), for power-law noise
/// `noise`: Greenhall and Riley 2004 ("Uncertainty of stability variances based on finite
/// differences"), the unmodified-variance cases for d = 2 as allantools `edf_greenhall`
/// evaluates them (the exact sum up to J = 100 lags, its Table 2 asymptote
/// `1/edf = (a0 - a1/r)/r` beyond; flicker PM with the Table 3 log factor). For white PM
/// with `ceil(r) <= 2`, which the paper treats separately and allantools leaves out, the
/// asymptote is used (it does not arise from rate data).
pub fn edf_greenhall(noise: PowerLawNoise, m: usize, n_phase: usize, overlapping: bool) -> f64 {
    const D: f64 = 2.0;
    const J_MAX: f64 = 100.0;
    let alpha = noise.alpha();
    let mf = m as f64;
    let s = if overlapping { mf } else { 1.0 };
    let l = 1.0 + mf * D; // m / F + m d with F = m
    let mm = 1.0 + (s * (n_phase as f64 - l) / mf).floor();
    let j = mm.min((D + 1.0) * s);
    let r = mm / s;
    let inv = match alpha {
        a if a <= 0 => {
            let (a0, a1) = match a {
                0 => (2.0 / 3.0, 1.0 / 3.0),
                -1 => (0.852, 0.375),
                _ => (1.079, 0.368),
            };
            if j <= J_MAX {
                let f = (mf * (D + 1.0) <= J_MAX).then_some(mf);
                greenhall_basic_sum(j, mm, s, f, a) / (greenhall_sz(0.0, f, a).powi(2) * mm)
            } else if r > D + 1.0 {
                (a0 - a1 / r) / r
            } else {
                greenhall_basic_sum(J_MAX, J_MAX, J_MAX / r, None, a)
                    / (greenhall_sz(0.0, None, a).powi(2) * J_MAX)
            }
        }
        1 => {
            let (a0, a1) = (790.0, 410.0);
            let (b0, b1) = (15.23, 12.0);
            if j <= J_MAX {
                greenhall_basic_sum(j, mm, s, Some(mf), 1)
                    / (greenhall_sz(0.0, Some(mf), 1).powi(2) * mm)
            } else if r > D + 1.0 {
                (a0 - a1 / r) / ((b0 + b1 * mf.ln()).powi(2) * r)
            } else {
                let mp = J_MAX / r;
                greenhall_basic_sum(J_MAX, J_MAX, mp, Some(mp), 1)
                    / ((b0 + b1 * mf.ln()).powi(2) * J_MAX)
            }
        }
        _ => {
            // binom(8, 4) / binom(4, 2)^2 = 70 / 36, and d / 2.
            (70.0 / 36.0 - 1.0 / r) / mm
        }
    };
    1.0 / inv
}

/// The overlapping Allan deviation of `y` at the averaging factors `factors`, with
/// two-sided `confidence` bounds (e.g. 0.95). Factors with fewer than one difference
/// (`2m >= N`) are left out. Returns nothing for fewer than 3 samples.
///
/// The bounds' degrees of freedom are Greenhall's for the noise type identified at each
/// factor ([`noise_id`]); where fewer than [`MIN_NOISE_ID_POINTS`] averages remain, the
/// type identified at the longest factor that had enough (the curve's last slope goes on),
/// white FM if none had.
pub fn overlapping_adev(
    y: &[f64],
    rate_hz: f64,
    factors: &[usize],
    confidence: f64,
) -> Vec<AllanPoint> {
    let prepare = |valid: &[usize]| {
        // One spare value: the cumulative sums are one longer than the samples.
        let mut copy = Vec::with_capacity(y.len() + 1);
        copy.extend_from_slice(y);
        (noise_ids(y, valid), cumulative_sums(copy))
    };
    overlapping_adev_of(y.len(), prepare, rate_hz, factors, confidence)
}

/// The cumulative sums of `y` about its mean, `x_0 = 0, x_(i+1) = x_i + (y_i - mean)`,
/// made in `y`'s own memory (grown by one value): the mean summed in index order from
/// -0.0, as `iter().sum()` does, and the same operations in the same order as summing
/// into a new vector, so the same bits.
fn cumulative_sums(mut y: Vec<f64>) -> Vec<f64> {
    let n = y.len();
    let mut total = -0.0;
    for &v in &y {
        total += v;
    }
    let mean = total / n as f64;
    y.push(0.0);
    if n == 0 {
        return y;
    }
    // x_(i+1) overwrites y_(i+1), so y_(i+1) is read before it is.
    let mut next = y[0];
    y[0] = 0.0;
    let mut acc = 0.0;
    for i in 0..n {
        let yi = next;
        next = y[i + 1];
        acc += yi - mean;
        y[i + 1] = acc;
    }
    y
}

/// [`overlapping_adev`] of `n` samples, with `prepare` giving the noise type of each valid
/// factor ([`noise_id`], or `None`) and then the samples' [`cumulative_sums`] (which may
/// reuse the memory of the samples it identified the noise on).
fn overlapping_adev_of(
    n: usize,
    prepare: impl FnOnce(&[usize]) -> (Vec<Option<PowerLawNoise>>, Vec<f64>),
    rate_hz: f64,
    factors: &[usize],
    confidence: f64,
) -> Vec<AllanPoint> {
    if n < 3 {
        return Vec::new();
    }
    let (p_lo, p_hi) = ((1.0 + confidence) / 2.0, (1.0 - confidence) / 2.0);
    let mut valid: Vec<usize> = factors
        .iter()
        .copied()
        .filter(|&m| m >= 1 && 2 * m < n)
        .collect();
    // Identification in increasing m, so the last identified type carries forward.
    let mut order: Vec<usize> = (0..valid.len()).collect();
    order.sort_by_key(|&i| valid[i]);
    // Each factor's identification and sum is independent of the others: computed in
    // parallel, collected in order, so the result is the same for any thread count.
    let (identified, x) = prepare(&valid);
    debug_assert_eq!(x.len(), n + 1);
    let mut noise = vec![PowerLawNoise::WhiteFm; valid.len()];
    let mut last = PowerLawNoise::WhiteFm;
    for &i in &order {
        if let Some(t) = identified[i] {
            last = t;
        }
        noise[i] = last;
    }
    let sums: Vec<f64> = valid
        .par_chunks(SUMS_SIDE_BY_SIDE)
        .flat_map_iter(|ms| second_difference_sums(&x, n, ms))
        .collect();
    valid
        .drain(..)
        .zip(noise)
        .zip(sums)
        .collect::<Vec<_>>()
        .into_par_iter()
        .map(|((m, noise), sum)| {
            let terms = n - 2 * m + 1;
            let mf = m as f64;
            let adev = (sum / (2.0 * mf * mf * terms as f64)).sqrt();
            let edf = edf_greenhall(noise, m, n + 1, true);
            AllanPoint {
                tau_s: mf / rate_hz,
                m,
                adev,
                adev_lo: adev * (edf / chi2_quantile(p_lo, edf)).sqrt(),
                adev_hi: adev * (edf / chi2_quantile(p_hi, edf)).sqrt(),
                edf,
                noise,
            }
        })
        .collect()
}

/// Factors whose sums run side by side in one pass (independent chains overlap).
const SUMS_SIDE_BY_SIDE: usize = 4;

/// For each factor m of `ms` (at most [`SUMS_SIDE_BY_SIDE`]), the sum over
/// `j = 0..=n-2m` of `(x[j+2m] - 2 x[j+m] + x[j])^2`, in increasing `j` from 0.0: the
/// same operations in the same order as one factor at a time, so the same bits.
fn second_difference_sums(x: &[f64], n: usize, ms: &[usize]) -> Vec<f64> {
    let terms: Vec<usize> = ms.iter().map(|&m| n - 2 * m + 1).collect();
    let common = terms.iter().copied().min().unwrap_or(0);
    let mut sums = [0.0f64; SUMS_SIDE_BY_SIDE];
    let mut lanes = [1usize; SUMS_SIDE_BY_SIDE];
    lanes[..ms.len()].copy_from_slice(ms);
    let k = ms.len();
    if k == SUMS_SIDE_BY_SIDE {
        let [m0, m1, m2, m3] = lanes;
        for j in 0..common {
            let d0 = x[j + 2 * m0] - 2.0 * x[j + m0] + x[j];
            let d1 = x[j + 2 * m1] - 2.0 * x[j + m1] + x[j];
            let d2 = x[j + 2 * m2] - 2.0 * x[j + m2] + x[j];
            let d3 = x[j + 2 * m3] - 2.0 * x[j + m3] + x[j];
            sums[0] += d0 * d0;
            sums[1] += d1 * d1;
            sums[2] += d2 * d2;
            sums[3] += d3 * d3;
        }
    }
    let done = if k == SUMS_SIDE_BY_SIDE { common } else { 0 };
    (0..k)
        .map(|i| {
            let m = ms[i];
            let mut sum = sums[i];
            for j in done..terms[i] {
                let d = x[j + 2 * m] - 2.0 * x[j + m] + x[j];
                sum += d * d;
            }
            sum
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    /// Stopping the bisection once a halving leaves the bracket's bits unchanged gives
    /// the quantile all 200 halvings give.
    #[test]
    fn chi2_quantile_stopping_at_the_fixed_point_gives_the_bits_of_200_halvings() {
        let all_200 = |p: f64, k: f64| {
            let (mut lo, mut hi) = (-700.0f64, 700.0f64);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if gamma_p(0.5 * k, 0.5 * mid.exp()) < p {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            (0.5 * (lo + hi)).exp()
        };
        for p in [
            1e-300,
            1e-12,
            0.005,
            0.025,
            0.3,
            0.5,
            0.975,
            0.995,
            1.0 - 1e-12,
            1.0,
        ] {
            for k in [1e-3, 0.5, 1.0, 1.7, 10.0, 99.5, 6477.75, 1e6] {
                assert_eq!(
                    chi2_quantile(p, k).to_bits(),
                    all_200(p, k).to_bits(),
                    "{p} {k}"
                );
            }
        }
    }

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

    /// Greenhall's edf against allantools 2024.06, every branch for d = 2 (exact sum with
    /// F = m and F = inf, the Table 2 asymptote, the short-record sum, flicker PM with the
    /// Table 3 factor, white PM). Produced with
    /// `python -c "import allantools.ci as ci; print(ci.edf_greenhall(alpha, 2, m, N,
    /// overlapping=True, modified=False))"` for each (alpha, m, N) below.
    #[test]
    fn greenhall_edf_equals_allantools() {
        use PowerLawNoise::*;
        let cases = [
            (WhiteFm, 1, 1001, 782.0302990727438),
            (WhiteFm, 8, 1001, 165.98780647450286),
            (WhiteFm, 64, 100001, 2341.523677882208),
            (WhiteFm, 1000, 4320001, 6477.7515868558),
            (WhiteFm, 40000, 100001, 1.684139610077641),
            (FlickerFm, 4, 10001, 2837.040750053347),
            (FlickerFm, 256, 100001, 456.6543968789273),
            (RandomWalkFm, 2, 1001, 438.24586013692635),
            (RandomWalkFm, 512, 100001, 179.4773979925227),
            (RandomWalkFm, 16384, 4320001, 242.8298773619255),
            (RandomWalkFm, 2097152, 4320001, 1.0017650060251997),
            (FlickerPm, 4, 10001, 3906.337853042425),
            (FlickerPm, 300, 100001, 2941.1602165091363),
            (WhitePm, 16, 100001, 51416.86075651963),
        ];
        for (noise, m, n, want) in cases {
            let got = edf_greenhall(noise, m, n, true);
            assert!(
                (got / want - 1.0).abs() < 1e-9,
                "{noise:?} m {m} N {n}: {got} vs {want}"
            );
        }
        // Power: the edf depends on the type (white FM keeps more than random walk).
        assert!(edf_greenhall(WhiteFm, 512, 100001, true) > 1.2 * 179.4773979925227);
    }

    #[test]
    fn lag1_noise_identification_finds_each_simulated_type() {
        // White rate noise, a random walk, and a Gauss-Markov process of 2000 samples'
        // correlation time (random-walk-like at m << 2000, white at m >> 2000), 2^17
        // samples: at >= 64 averages the lag-1 estimate of delta has sd ~ 1/sqrt(64), and
        // the decision thresholds (delta = 1/4 between types) are 2 sd away.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let n = 1 << 17;
        let z: Vec<f64> = (0..n).map(|_| StandardNormal.sample(&mut rng)).collect();
        let rw: Vec<f64> = z
            .iter()
            .scan(0.0, |b, v| {
                *b += v;
                Some(*b)
            })
            .collect();
        let a = (-1.0f64 / 200.0).exp();
        let gm: Vec<f64> = z
            .iter()
            .scan(0.0, |b, v| {
                *b = a * *b + (1.0 - a * a).sqrt() * v;
                Some(*b)
            })
            .collect();
        for m in [1, 16, 256, 2048] {
            assert_eq!(noise_id(&z, m), Some(PowerLawNoise::WhiteFm), "white m {m}");
            assert_eq!(
                noise_id(&rw, m),
                Some(PowerLawNoise::RandomWalkFm),
                "walk m {m}"
            );
        }
        assert_eq!(noise_id(&gm, 1), Some(PowerLawNoise::RandomWalkFm));
        assert_eq!(noise_id(&gm, n / 64), Some(PowerLawNoise::WhiteFm));
        assert_eq!(noise_id(&z, n / 29), None);
    }

    /// The definition, term by term (O(N m)), to check the cumulative-sum form against.
    fn direct(y: &[f64], m: usize) -> f64 {
        let n = y.len();
        let avg = |j: usize| y[j..j + m].iter().sum::<f64>() / m as f64;
        let terms = n - 2 * m + 1;
        let s: f64 = (0..terms).map(|j| (avg(j + m) - avg(j)).powi(2)).sum();
        (s / (2.0 * terms as f64)).sqrt()
    }

    /// The in-place cumulative sums have the bits of summing into a new vector.
    #[test]
    fn in_place_cumulative_sums_have_the_bits_of_a_new_vector() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for n in [0usize, 1, 2, 3, 17, 1000, 4099] {
            let y: Vec<f64> = (0..n)
                .map(|i| {
                    let z: f64 = StandardNormal.sample(&mut rng);
                    1e3 + z * 1e-3 + 1e-7 * i as f64
                })
                .collect();
            let mean = y.iter().sum::<f64>() / n as f64;
            let mut expected = vec![0.0];
            let mut acc = 0.0;
            for v in &y {
                acc += v - mean;
                expected.push(acc);
            }
            let got = cumulative_sums(y.clone());
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&got), bits(&expected), "n {n}");
        }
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
    /// Equivalent degrees of freedom of each point (Greenhall, for `noise`).
    pub edf: Vec<f64>,
    /// The noise type identified at each point (lag-1 autocorrelation).
    pub noise: Vec<PowerLawNoise>,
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
    /// The record's block means, for the validation's spectral checks (in memory only:
    /// not part of report.json).
    #[serde(skip)]
    pub blocks: BlockMeans,
}

/// Means of consecutive blocks of `block_samples` samples of each axis of a record (the
/// tail that does not fill a block is left out). The drift terms live at periods of
/// seconds and longer, so 1-s blocks keep all of their spectrum and cut the record to a
/// few ten thousand numbers per axis.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BlockMeans {
    /// Samples per block.
    pub block_samples: usize,
    /// Per axis, the block means.
    pub axes: [Vec<f64>; 3],
}

/// Most blocks a record is cut into (longer blocks beyond it).
pub const MAX_BLOCKS: usize = 1 << 16;

/// The block means of `samples`: blocks of 1 s (at least one sample), longer where the
/// record would have more than [`MAX_BLOCKS`] of them. Each mean is taken about the
/// axis's first sample (so the sums stay small against the level).
pub fn record_block_means(samples: &[[f64; 3]], rate_hz: f64) -> BlockMeans {
    let n = samples.len();
    let one_second = if rate_hz.is_finite() && rate_hz >= 1.0 {
        rate_hz.round() as usize
    } else {
        1
    };
    let b = one_second.max(n.div_ceil(MAX_BLOCKS)).max(1);
    let axes = std::array::from_fn(|a| {
        let origin = samples.first().map_or(0.0, |s| s[a]);
        samples
            .chunks_exact(b)
            .map(|c| origin + c.iter().map(|s| s[a] - origin).sum::<f64>() / b as f64)
            .collect()
    });
    BlockMeans {
        block_samples: b,
        axes,
    }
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
            noise: PowerLawNoise::WhiteFm,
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

/// Fewest equivalent degrees of freedom a curve point needs to be kept: at 95% and edf 3
/// the band is `[0.58, 3.73] x ADEV` (at edf 1 it was `[0.45, 31.9] x`, a point that
/// says next to nothing). The octave taus beyond it (the last one or two of a record) are
/// left out of the curve, its readings and its checks.
pub const MIN_EDF: f64 = 3.0;

/// The curve of one axis and its identified terms (IEEE Std 952 practice: white noise on
/// the slope -1/2 part read at tau = 1 s, random walk on the slope +1/2 part read at
/// tau = 3 s, bias instability from the flat part). A term whose slope does not appear
/// (within 0.1; the flat part within 0.25) is not identified (`None`); see [`selections`].
pub fn axis_curve(y: &[f64], rate_hz: f64, confidence: f64) -> AxisCurve {
    let p = overlapping_adev(y, rate_hz, &octave_factors(y.len()), confidence);
    curve_of_points(p)
}

/// [`axis_curve`] of axis `a` of a record: one contiguous copy of the axis, its noise
/// identified on it, then turned into its cumulative sums in place (one axis's memory, and
/// the strided record read once).
/// `at_one` is the axis's type at factor 1 ([`noise_ids_at_one`]).
fn record_axis_curve(
    samples: &[[f64; 3]],
    a: usize,
    at_one: Option<PowerLawNoise>,
    rate_hz: f64,
    confidence: f64,
) -> AxisCurve {
    let n = samples.len();
    let prepare = |valid: &[usize]| {
        // One spare value: the cumulative sums are one longer than the samples.
        let mut y = Vec::with_capacity(n + 1);
        y.extend(samples.iter().map(|s| s[a]));
        let identified = noise_ids_tiled(&y, valid, SWEEP_TILE, SWEEP_TILES_PER_TASK, Some(at_one));
        (identified, cumulative_sums(y))
    };
    let p = overlapping_adev_of(n, prepare, rate_hz, &octave_factors(n), confidence);
    curve_of_points(p)
}

/// The curve and its readings from the points of [`overlapping_adev`].
fn curve_of_points(p: Vec<AllanPoint>) -> AxisCurve {
    let p: Vec<AllanPoint> = p.into_iter().filter(|q| q.edf >= MIN_EDF).collect();
    let tau_s: Vec<f64> = p.iter().map(|q| q.tau_s).collect();
    let adev: Vec<f64> = p.iter().map(|q| q.adev).collect();
    let sel = selections(&tau_s, &adev);
    AxisCurve {
        white_noise_density: read_white(&tau_s, &adev, &sel.white),
        random_walk: read_random_walk(&tau_s, &adev, &sel.random_walk),
        bias_instability: read_bias_instability(&adev, &sel.flat),
        adev_lo: p.iter().map(|q| q.adev_lo).collect(),
        adev_hi: p.iter().map(|q| q.adev_hi).collect(),
        edf: p.iter().map(|q| q.edf).collect(),
        noise: p.iter().map(|q| q.noise).collect(),
        tau_s,
        adev,
    }
}

/// Allan curves of a long record, 95% bounds.
pub fn allan_report(segment: u64, samples: &[[f64; 3]], rate_hz: f64) -> AllanReport {
    // One axis at a time, each read in place and its averaging factors in parallel: the
    // memory beyond the record is one axis's cumulative sums and two factors' block means.
    // Factor 1's identification, the largest (every sample), for the three axes at once.
    let at_one = noise_ids_at_one(samples);
    let axis = |a: usize| record_axis_curve(samples, a, at_one[a], rate_hz, 0.95);
    let (x, y, z) = (axis(0), axis(1), axis(2));
    AllanReport {
        segment,
        samples: samples.len(),
        rate_hz,
        confidence: 0.95,
        x,
        y,
        z,
        blocks: record_block_means(samples, rate_hz),
    }
}

#[cfg(test)]
mod identification_tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    /// The one-sweep block means are those of one pass per factor, bit for bit, for any
    /// tile and task size, record length and factor set (doubling chains, gaps, factors
    /// that do not divide the tile), and the identifications are [`noise_id`]'s.
    #[test]
    fn the_sweep_gives_the_bits_of_one_pass_per_factor() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut walk = 0.0;
        let y: Vec<f64> = (0..5000)
            .map(|_| {
                let (w, v): (f64, f64) = (
                    StandardNormal.sample(&mut rng),
                    StandardNormal.sample(&mut rng),
                );
                walk += 0.05 * v;
                // Values of every magnitude, so that the rounding of each add matters.
                1e3 * w * w * w + walk + 1.0 / 3.0
            })
            .collect();
        let factor_sets: [&[usize]; 4] = [
            &[2, 4, 8, 16, 32, 64],
            &[2, 8, 16, 64],
            &[4, 8, 3, 6, 12, 16],
            &[16, 32, 64, 128],
        ];
        for len in [0, 1, 31, 64, 100, 1023, 1024, 1025, 4097, 5000] {
            let y = &y[..len];
            for ms in factor_sets {
                for (tile, per_task) in [(64usize, 1usize), (64, 3), (128, 2), (1 << 14, 16)] {
                    let mut swept: Vec<usize> = ms
                        .iter()
                        .copied()
                        .filter(|&m| tile.is_multiple_of(m))
                        .collect();
                    swept.sort_unstable();
                    swept.dedup();
                    let means = sweep_block_means(y, &swept, tile, per_task);
                    for (got, &m) in means.iter().zip(&swept) {
                        let want = block_means(&y[..y.len() / m * m], m);
                        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                        assert_eq!(bits(got), bits(&want), "len {len} m {m} tile {tile}");
                    }
                    let all: Vec<usize> = ms.iter().copied().chain([1, 5, 10_000]).collect();
                    let want: Vec<_> = all.iter().map(|&m| noise_id(y, m)).collect();
                    assert_eq!(
                        noise_ids_tiled(y, &all, tile, per_task, None),
                        want,
                        "len {len}"
                    );
                }
            }
        }
        // Power: the sweep is not vacuous (a record long enough identifies every factor).
        assert!(
            noise_ids(&y, &[1, 2, 4, 8, 16, 32, 64])
                .iter()
                .all(Option::is_some)
        );
    }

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

    /// The three axes identified at factor 1 together get each axis's own type, and a
    /// record's curves (which use them) are those of each axis alone, for records with a
    /// different noise per axis (so lanes mixed up would show) and lengths around the
    /// identification's minimum.
    #[test]
    fn three_axes_at_once_give_each_axis_type() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for len in [0usize, 1, 2, 29, 30, 31, 100, 5000, 40_000] {
            let (mut walk, mut drift) = (0.0, 0.0);
            let samples: Vec<[f64; 3]> = (0..len)
                .map(|i| {
                    let (w, v, u): (f64, f64, f64) = (
                        StandardNormal.sample(&mut rng),
                        StandardNormal.sample(&mut rng),
                        StandardNormal.sample(&mut rng),
                    );
                    walk += v;
                    drift += 1e-3 * u;
                    // White; a random walk; white on a slow walk and a ramp.
                    [w, walk, 0.1 * w + drift + 1e-4 * i as f64]
                })
                .collect();
            let axis = |a: usize| samples.iter().map(|s| s[a]).collect::<Vec<f64>>();
            let together = noise_ids_at_one(&samples);
            let alone: Vec<_> = (0..3).map(|a| noise_id(&axis(a), 1)).collect();
            assert_eq!(together.to_vec(), alone, "len {len}");
            if len >= 5000 {
                // The axes differ, so a lane read for another would be seen.
                assert_ne!(alone[0], alone[1], "len {len}");
            }
            let report = allan_report(0, &samples, 100.0);
            for (a, curve) in [&report.x, &report.y, &report.z].into_iter().enumerate() {
                assert_eq!(
                    *curve,
                    axis_curve(&axis(a), 100.0, 0.95),
                    "len {len} axis {a}"
                );
            }
        }
    }
}
