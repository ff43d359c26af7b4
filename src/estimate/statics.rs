//! Static-interval detection in the style of Tedaldi et al. (ICRA 2014): a record becomes
//! static and moving intervals, with thresholds taken from the record's own noise floor.
//!
//! Per accelerometer sample `k`, over the centred window of `w` samples
//! ([`Settings::window_s`], default 0.5 s):
//! - `s_a(k)`: the sum over the three axes of the window's sample variance;
//! - `s_g(k)`: the window's mean squared gyroscope norm `|omega|^2` (at the gyroscope
//!   sample nearest in time), where there is a gyroscope.
//!
//! A sample is static when both are below their thresholds, `factor` times the record's
//! noise floor, the [`FLOOR_QUANTILE`] (10 %) quantile of the statistic over the record
//! (so at least a tenth of it must be at rest: every protocol holds most of the time).
//! Why `factor` = [`THRESHOLD_FACTOR`] = 3: at rest `s_a` of white noise is
//! `sigma^2 chi2_(3(w-1)) / (w-1)`, of relative sd `sqrt(2 / (3 (w-1)))` = 0.115 at 51
//! samples: its 10 % quantile sits 15 % below its mean, so the threshold is 2.6 means,
//! 14 sds above the static mean; a static window crosses it with probability below
//! 1e-40, a window holding 3 sigma of motion does. `s_g` at rest is `|b|^2 + sum sigma^2`
//! plus the tremor's mean square, as steady: the same factor.
//!
//! With a gyroscope, a second test refines the statics: the window's mean rate must stay
//! near the bias ([`MEAN_FACTOR`]; see `refine_with_gyro_mean`), which catches the
//! gentle start and end of a move that the variance misses.
//!
//! A run of static samples of at least [`Settings::min_static_s`] (default 1 s) is a
//! static interval; everything between two is a moving interval (shorter static runs
//! included). The window makes a static interval end up to half a window before a move
//! starts and begin up to half a window after it ends (measured in `tests/calibrate.rs`).

use crate::dataset::series::Series;
use serde::Serialize;

/// Quantile of the statistic taken as the record's noise floor.
pub const FLOOR_QUANTILE: f64 = 0.1;
/// Threshold over the noise floor (derivation in the module docs).
pub const THRESHOLD_FACTOR: f64 = 3.0;
/// Threshold of the gyroscope's window-mean test over its median at rest: at rest
/// `w s_m / sigma^2` is chi-square with 3 degrees of freedom, median 2.37; ten medians,
/// 23.7, is crossed with probability 3e-5 per window.
pub const MEAN_FACTOR: f64 = 10.0;

/// The detector's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Length of the variance window, seconds.
    pub window_s: f64,
    /// Shortest static interval, seconds.
    pub min_static_s: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            window_s: 0.5,
            min_static_s: 1.0,
        }
    }
}

/// A run of accelerometer samples `[start, end)` and its time span.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Interval {
    /// First sample.
    pub start: usize,
    /// One past the last sample.
    pub end: usize,
    /// Stamp of the first sample, ns.
    pub t_start_ns: i64,
    /// Stamp of the last sample, ns.
    pub t_end_ns: i64,
}

impl Interval {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.end - self.start
    }

    /// True if it holds no sample.
    pub fn is_empty(&self) -> bool {
        self.end == self.start
    }
}

/// A record cut into static and moving intervals.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Segmentation {
    /// Static intervals in time order.
    pub statics: Vec<Interval>,
    /// Moving intervals in time order (between statics, and before the first / after the
    /// last where the record does not start / end at rest).
    pub moving: Vec<Interval>,
    /// Window length, samples.
    pub window: usize,
    /// Accelerometer threshold on `s_a`, g^2.
    pub accel_threshold: f64,
    /// Gyroscope threshold on `s_g`, (deg/s)^2, where there is a gyroscope.
    pub gyro_threshold: Option<f64>,
}

/// Why a record cannot be segmented.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DetectError {
    /// Fewer samples than two windows.
    #[error("{samples} accelerometer samples: the detector needs at least {needed} (two windows)")]
    TooShort {
        /// Samples given.
        samples: usize,
        /// Needed.
        needed: usize,
    },
    /// The sample rate cannot be read off the stamps.
    #[error("the accelerometer's time stamps give no sample rate")]
    NoRate,
    /// No static run as long as the minimum.
    #[error("no static interval of at least {0} s: is the device ever held still?")]
    NoStatic(f64),
}

/// Centred-window statistic: `f(sum, sum of squares, n)` over `[k - h, k + h]` clipped
/// to the record, from prefix sums.
fn windowed<const D: usize>(
    x: &[[f64; D]],
    half: usize,
    f: impl Fn(&[f64; D], &[f64; D], f64) -> f64,
) -> Vec<f64> {
    let n = x.len();
    let mut s = vec![[0.0; D]; n + 1];
    let mut q = vec![[0.0; D]; n + 1];
    for i in 0..n {
        for j in 0..D {
            s[i + 1][j] = s[i][j] + x[i][j];
            q[i + 1][j] = q[i][j] + x[i][j] * x[i][j];
        }
    }
    (0..n)
        .map(|k| {
            let a = k.saturating_sub(half);
            let b = (k + half + 1).min(n);
            let sum: [f64; D] = std::array::from_fn(|j| s[b][j] - s[a][j]);
            let sq: [f64; D] = std::array::from_fn(|j| q[b][j] - q[a][j]);
            f(&sum, &sq, (b - a) as f64)
        })
        .collect()
}

fn quantile(v: &[f64], p: f64) -> f64 {
    let mut s: Vec<f64> = v.to_vec();
    s.sort_by(f64::total_cmp);
    s[((s.len() - 1) as f64 * p).round() as usize]
}

/// Cuts `accel` (and `gyro`, where given) into static and moving intervals.
///
/// # Errors
/// [`DetectError`] when the record is too short, has no rate, or is never still.
pub fn detect(
    accel: &Series,
    gyro: Option<&Series>,
    settings: &Settings,
) -> Result<Segmentation, DetectError> {
    let rate = accel.rate_hz().ok_or(DetectError::NoRate)?;
    let half = ((settings.window_s * rate / 2.0).round() as usize).max(1);
    let window = 2 * half + 1;
    let n = accel.len();
    if n < 2 * window {
        return Err(DetectError::TooShort {
            samples: n,
            needed: 2 * window,
        });
    }
    // Sample variance per axis, summed; centred on the window's own mean (prefix sums
    // of raw squares lose digits only far below the noise of a sensor reading in g).
    let s_a = windowed(&accel.meas, half, |s, q, m| {
        (0..3)
            .map(|j| ((q[j] - s[j] * s[j] / m) / (m - 1.0).max(1.0)).max(0.0))
            .sum()
    });
    let accel_threshold = THRESHOLD_FACTOR * quantile(&s_a, FLOOR_QUANTILE);
    let mut still: Vec<bool> = s_a.iter().map(|v| *v <= accel_threshold).collect();
    let mut gyro_threshold = None;
    if let Some(g) = gyro.filter(|g| g.len() >= window) {
        let norm2: Vec<[f64; 1]> = g
            .meas
            .iter()
            .map(|w| [w[0] * w[0] + w[1] * w[1] + w[2] * w[2]])
            .collect();
        let g_rate = g.rate_hz().unwrap_or(rate);
        let g_half = ((settings.window_s * g_rate / 2.0).round() as usize).max(1);
        let s_g = windowed(&norm2, g_half, |s, _, m| s[0] / m);
        let thr = THRESHOLD_FACTOR * quantile(&s_g, FLOOR_QUANTILE);
        gyro_threshold = Some(thr);
        for (k, i) in nearest(accel, g).into_iter().enumerate() {
            still[k] &= s_g[i] <= thr;
        }
    }
    if let Some(g) = gyro.filter(|g| g.len() >= window) {
        refine_with_gyro_mean(accel, g, &mut still, settings.window_s);
    }
    let min_len = ((settings.min_static_s * rate).ceil() as usize).max(1);
    let mut statics = Vec::new();
    let mut k = 0;
    while k < n {
        if !still[k] {
            k += 1;
            continue;
        }
        let start = k;
        while k < n && still[k] {
            k += 1;
        }
        if k - start >= min_len {
            statics.push(interval(accel, start, k));
        }
    }
    if statics.is_empty() {
        return Err(DetectError::NoStatic(settings.min_static_s));
    }
    let mut moving = Vec::new();
    if statics[0].start > 0 {
        moving.push(interval(accel, 0, statics[0].start));
    }
    for w in statics.windows(2) {
        moving.push(interval(accel, w[0].end, w[1].start));
    }
    let last = statics[statics.len() - 1].end;
    if last < n {
        moving.push(interval(accel, last, n));
    }
    Ok(Segmentation {
        statics,
        moving,
        window,
        accel_threshold,
        gyro_threshold,
    })
}

/// The gyroscope sample nearest in time to each accelerometer sample.
fn nearest(accel: &Series, g: &Series) -> Vec<usize> {
    let mut i = 0;
    accel
        .t_ns
        .iter()
        .map(|t| {
            while i + 1 < g.len() && (g.t_ns[i + 1] - t).abs() <= (g.t_ns[i] - t).abs() {
                i += 1;
            }
            i
        })
        .collect()
}

/// The second test ([`MEAN_FACTOR`]): a motion that starts gently (a minimum-jerk move's
/// rate grows as t^2) raises `|omega|^2` above its floor only once it has turned by a
/// degree or more, but the window's mean rate departs from the bias at once. With the
/// bias `b` the mean over the first pass' static samples, `s_m(k) = |mean_window(omega)
/// - b|^2`; its floor is its median over those samples, and a sample stays static while
/// `s_m <= MEAN_FACTOR floor`. Twice, the bias taken again from the refined statics.
fn refine_with_gyro_mean(accel: &Series, g: &Series, still: &mut [bool], window_s: f64) {
    let g_rate = g.rate_hz().unwrap_or(1.0);
    let g_half = ((window_s * g_rate / 2.0).round() as usize).max(1);
    let cols: [Vec<f64>; 3] =
        std::array::from_fn(|j| windowed(&g.meas, g_half, |s, _, m| s[j] / m));
    let map = nearest(accel, g);
    for _ in 0..2 {
        let idx: Vec<usize> = (0..still.len()).filter(|&k| still[k]).collect();
        if idx.is_empty() {
            return;
        }
        let mut b = [0.0; 3];
        for &k in &idx {
            for j in 0..3 {
                b[j] += g.meas[map[k]][j] / idx.len() as f64;
            }
        }
        let s_m: Vec<f64> = (0..g.len())
            .map(|i| (0..3).map(|j| (cols[j][i] - b[j]).powi(2)).sum())
            .collect();
        let at_rest: Vec<f64> = idx.iter().map(|&k| s_m[map[k]]).collect();
        let thr = MEAN_FACTOR * quantile(&at_rest, 0.5);
        for k in 0..still.len() {
            still[k] &= s_m[map[k]] <= thr;
        }
    }
}

fn interval(s: &Series, start: usize, end: usize) -> Interval {
    Interval {
        start,
        end,
        t_start_ns: s.t_ns[start],
        t_end_ns: s.t_ns[end - 1],
    }
}
