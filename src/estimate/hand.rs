//! Calibration without known poses: the hand-held protocols of `imubench calibrate`.
//!
//! Both start from a record cut into static and moving intervals ([`super::statics`]),
//! with the static means of each sensor over each static interval.
//!
//! **Ferraris** (Ferraris et al., 1995). Each static is a face when its mean gravity
//! reading lies within [`FACE_MAX_TILT_DEG`] of a sensor axis (`+x` when x reads +1 g);
//! a moving interval is a turn when its bias-free integrated rate exceeds
//! [`TURN_MIN_DEG`], about the axis of its largest component. With `f_+i`, `f_-i` the
//! mean readings of the faces of axis i (count-weighted over their statics):
//! - accelerometer: column i of `M = D T R_SA` is `(f_+i - f_-i) / 2`, the bias of
//!   axis i `(f_+i,i + f_-i,i) / 2` (Ferraris' Eq. 20: the faces of that axis alone, so a
//!   face's tilt enters by its cosine);
//! - gyroscope: the bias is the count-weighted mean over the statics (each moved out to
//!   its hold's ends, [`static_means`]); column i of `M` is
//!   the turn's integral `sum (omega - b) dt` over 360 deg (its sign from the turn's
//!   direction).
//!
//! Then `M` splits into `R_SA`, scale and non-orthogonality as the full calibration's
//! ([`super::calibration::decompose`]). The faces and turn axes stand for A's axes: a
//! face laid `e` off its axis moves the cross-axis terms by `e`, a turn axis off by `d`
//! the gyroscope's by `d` (first order), and the scale by terms in their squares.
//!
//! **Multi-position** (Tedaldi et al., ICRA 2014; imu_tk; Skog and Handel). With the
//! SPEC's model `meas = D T u + b` on the accelerometer's orthogonal frame Q (the
//! rotation to A is not observable without known poses):
//! - accelerometer: scale, non-orthogonality `[a, b, c]` and bias minimise
//!   `sum N_h (|(D T)^-1 (m_h - b)| - 1)^2` over the statics (gravity's magnitude is
//!   1 g everywhere), by Gauss-Newton from the ideal sensor;
//! - gyroscope: the bias is the count-weighted static mean; `M' = D_g T_g R_QG` (9
//!   entries) minimises `sum_k |u_(k+1) - dR_k^T u_k|^2` over consecutive statics, `u`
//!   the calibrated gravity directions and `dR_k` the rotation integrated from
//!   `omega_Q = M'^-1 (y - b)` over the move between them (trapezoidal rate, one
//!   `Exp` per sample); `M'` splits into the gyroscope's scale and non-orthogonality
//!   (observable) and its rotation to Q (the gyroscope-to-accelerometer misalignment;
//!   the misalignment to A is not).
//!
//! **Uncertainty** ([`Uncertainty`]): the linearised covariance of each result. Ferraris:
//! the numerical Jacobian of the whole solve with respect to its inputs (face means,
//! gyroscope bias, turn integrals) times their covariance (noise over each static, a
//! face's placement `sigma_face^2 (I - g g^T)`, the turn axis `(360 sigma_axis)^2 (I -
//! e e^T)`, the noise integrated over a turn). Multi-position: the Gauss-Newton sandwich
//! `(J^T W J)^-1 J^T W S W J (J^T W J)^-1` with the residuals' covariance S from the
//! statics' noise (accelerometer), and from the directions' noise, the noise integrated
//! over each move and the bias' error (gyroscope). Derived values go through the
//! numerical Jacobian of the decomposition.

use super::calibration::decompose;
use super::statics::{Interval, Segmentation};
use crate::dataset::series::Series;
use crate::frames::quat_to_wxyz;
use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, SMatrix, UnitQuaternion, Vector3};
use serde::Serialize;

/// Largest angle between a face's mean gravity reading and its axis, degrees.
pub const FACE_MAX_TILT_DEG: f64 = 20.0;
/// Smallest integrated angle of a moving interval taken as a full turn, degrees.
pub const TURN_MIN_DEG: f64 = 270.0;
/// Gauss-Newton iterations at most.
pub const MAX_ITERATIONS: usize = 30;

/// The hand-held protocols.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum HandProtocol {
    /// Six faces and three turns.
    Ferraris,
    /// Unknown static orientations.
    MultiPosition,
}

impl HandProtocol {
    /// The command-line spelling.
    pub fn name(self) -> &'static str {
        match self {
            HandProtocol::Ferraris => "ferraris",
            HandProtocol::MultiPosition => "multi-position",
        }
    }
}

/// One static interval's means.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StaticMean {
    /// The interval (accelerometer samples).
    pub interval: Interval,
    /// Mean accelerometer reading, g.
    pub accel: [f64; 3],
    /// Accelerometer samples.
    pub accel_count: usize,
    /// Mean gyroscope reading over the same time span, deg/s.
    pub gyro: Option<[f64; 3]>,
    /// Gyroscope samples.
    pub gyro_count: usize,
    /// Stamps of the first and last gyroscope sample averaged, ns: the interval with its
    /// ends moved to where the neighbouring moves start (`hold_span`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gyro_span_ns: Option<[i64; 2]>,
    /// The face (axis, sign) it shows, for Ferraris.
    pub face: Option<(usize, i8)>,
}

/// One sensor's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensorResult {
    /// `M = D T R` as fitted.
    pub m: [[f64; 3]; 3],
    /// Bias, in the sensor's unit.
    pub bias: [f64; 3],
    /// `R_SA` (Ferraris) or the rotation to the accelerometer's frame (multi-position,
    /// gyroscope), `[w, x, y, z]`; None where not fitted.
    pub rotation_wxyz: Option<[f64; 4]>,
    /// Whether `rotation_wxyz` is the misalignment to A (Ferraris) or not.
    pub rotation_is_misalignment: bool,
    /// Scale-factor errors.
    pub scale: [f64; 3],
    /// Non-orthogonality `[a, b, c]`, radians.
    pub nonorthogonality_rad: [f64; 3],
    /// Pooled white-noise std over the statics (Eq. 3.1's divisor N), per axis: holds the
    /// hand's tremor too.
    pub noise_std: [f64; 3],
    /// The linearised uncertainty.
    pub uncertainty: Uncertainty,
}

/// One sensor's linearised uncertainty (sds).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Uncertainty {
    /// Sd of each component of the rotation error, radians: `sqrt(lambda_max)` of its
    /// covariance (the angle's tolerance is `sqrt(chi2_3(p))` times it).
    pub rotation_rad: Option<f64>,
    /// Sd of each scale factor.
    pub scale: [f64; 3],
    /// Sd of each non-orthogonality angle, radians.
    pub nonorthogonality_rad: [f64; 3],
    /// Sd of each bias, in the sensor's unit.
    pub bias: [f64; 3],
    /// Expected shift of each scale by the placements' second-order terms, added to the
    /// truth by validation: zero for the row norms (see `scale_chi1`).
    pub scale_shift: [f64; 3],
    /// `beta = sigma^2` of the placements' second-order term in each scale (Ferraris): a
    /// scale is a row norm of `M`, `1 + s - |d_i|^2 / 2 + (d_j,i^2 + d_k,i^2) / 2` with
    /// the placement errors `d` (sd sigma per component), a difference of two
    /// exponentials of scale `sigma^2` (Laplace-like: mean 0, variance `2 sigma^4`).
    pub scale_chi1: [f64; 3],
}

/// A detected turn.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Turn {
    /// Its moving interval.
    pub interval: Interval,
    /// The axis turned about.
    pub axis: usize,
    /// Its bias-free integrated rate, degrees.
    pub integral_deg: [f64; 3],
    /// +1 or -1: the direction.
    pub sign: f64,
    /// Its length, seconds.
    pub duration_s: f64,
    /// Gyroscope samples in it.
    pub samples: usize,
    /// Sum of dt^2 over it, s^2 (the integral's noise is sigma^2 times it).
    pub sum_dt2: f64,
}

/// What a hand-held calibration found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HandCalibration {
    /// The protocol.
    pub protocol: HandProtocol,
    /// The statics used.
    pub statics: Vec<StaticMean>,
    /// The turns (Ferraris).
    pub turns: Vec<Turn>,
    /// The accelerometer's calibration.
    pub accelerometer: SensorResult,
    /// The gyroscope's, where there is one.
    pub gyroscope: Option<SensorResult>,
    /// What these data cannot determine, one line each.
    pub not_applicable: Vec<String>,
}

/// The noise the uncertainty is computed for: per-sample sds and placement errors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseModel {
    /// Accelerometer white noise (with quantization), per sample, g.
    pub accel_sd: [f64; 3],
    /// Gyroscope white noise (with quantization), per sample, deg/s.
    pub gyro_sd: [f64; 3],
    /// Variance of the gyroscope bias estimate beyond white noise (tremor, drift),
    /// (deg/s)^2, per axis.
    pub gyro_bias_extra_var: [f64; 3],
    /// Std per axis of a face's placement, radians (Ferraris).
    pub face_error_rad: f64,
    /// Std per perpendicular axis of a turn's axis, radians (Ferraris).
    pub turn_axis_error_rad: f64,
    /// Variance floor of an accelerometer static mean per axis, g^2: the converter's
    /// rounding that noise does not dither away (`LSB^2 / 12 exp(-2 pi^2 sigma^2 /
    /// LSB^2)`, the size of the mean's quantization bias), which averaging does not shrink.
    pub accel_mean_floor_var: [f64; 3],
    /// The same for a gyroscope static mean, (deg/s)^2.
    pub gyro_mean_floor_var: [f64; 3],
    /// Tremor amplitude per axis, radians: a move or turn starts and ends at a tremor
    /// angle of variance `A^2 / 2` each (random phase), `A^2` per axis in all.
    pub tremor_rad: f64,
}

/// Why a record does not give a calibration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HandError {
    /// A face is missing (Ferraris).
    #[error(
        "ferraris: no static interval shows face {0} (that axis along or against gravity within {FACE_MAX_TILT_DEG} deg); found {1}"
    )]
    MissingFace(String, String),
    /// A turn is missing or doubled (Ferraris).
    #[error("ferraris: {0}")]
    Turns(String),
    /// The gyroscope is needed.
    #[error("{0}: needs the gyroscope's record")]
    NoGyroscope(&'static str),
    /// Too few statics.
    #[error(
        "multi-position: {0} static intervals; the fit needs at least 9 (nine parameters per sensor)"
    )]
    TooFewStatics(usize),
    /// The fit does not converge or is singular.
    #[error("{0}: the fit is not determined by these orientations ({1})")]
    NotDetermined(&'static str, String),
}

fn face_name(axis: usize, sign: i8) -> String {
    format!(
        "{}{}",
        if sign > 0 { "+" } else { "-" },
        ["x", "y", "z"][axis]
    )
}

/// Index range `[a, b)` of the samples of `s` stamped within `[t0, t1]`.
fn span(s: &Series, t0: i64, t1: i64) -> (usize, usize) {
    let a = s.t_ns.partition_point(|t| *t < t0);
    let b = s.t_ns.partition_point(|t| *t <= t1);
    (a, b.max(a))
}

fn mean(v: &[[f64; 3]]) -> [f64; 3] {
    let n = v.len().max(1) as f64;
    let mut m = [0.0; 3];
    for x in v {
        for j in 0..3 {
            m[j] += x[j] / n;
        }
    }
    m
}

/// Each static interval's means. The gyroscope's are over [`hold_span`]: the interval
/// with its ends moved out to where the neighbouring moves start.
pub fn static_means(accel: &Series, gyro: Option<&Series>, seg: &Segmentation) -> Vec<StaticMean> {
    // Each static's gyroscope samples as detected, `[i, j)`; empty without a gyroscope.
    let spans: Vec<(usize, usize)> = match gyro {
        Some(g) => seg
            .statics
            .iter()
            .map(|iv| span(g, iv.t_start_ns, iv.t_end_ns))
            .collect(),
        None => Vec::new(),
    };
    let mut statics: Vec<StaticMean> = seg
        .statics
        .iter()
        .enumerate()
        .map(|(k, iv)| {
            let a = &accel.meas[iv.start..iv.end];
            let (gyro_mean, gyro_count) = match (gyro, spans.get(k)) {
                (Some(g), Some(&(i, j))) if j > i => (Some(mean(&g.meas[i..j])), j - i),
                _ => (None, 0),
            };
            let m = mean(a);
            let norm = Vector3::from(m).norm();
            let axis = (0..3)
                .max_by(|&p, &q| m[p].abs().total_cmp(&m[q].abs()))
                .unwrap_or(0);
            let tilt = (m[axis].abs() / norm).clamp(-1.0, 1.0).acos().to_degrees();
            StaticMean {
                interval: *iv,
                accel: m,
                accel_count: a.len(),
                gyro: gyro_mean,
                gyro_count,
                gyro_span_ns: None,
                face: (norm > 0.0 && tilt <= FACE_MAX_TILT_DEG)
                    .then_some((axis, if m[axis] > 0.0 { 1 } else { -1 })),
            }
        })
        .collect();
    if let Some(g) = gyro {
        // The detector's bias and noise place the moves' starts; then each static's mean
        // is taken again over its hold.
        let (b0, n0) = gyro_bias(&statics);
        let sd = pooled_std(g, &statics, false);
        if n0 > 0 && sd.iter().all(|s| *s > 0.0 && s.is_finite()) {
            for k in 0..statics.len() {
                if statics[k].gyro.is_none() {
                    continue;
                }
                // Bounded by the neighbouring statics' detected spans.
                let prev_end = if k > 0 { spans[k - 1].1 } else { 0 };
                let next_start = spans.get(k + 1).map_or(g.t_ns.len(), |s| s.0);
                let (i, j) = hold_span(g, spans[k], (prev_end, next_start), &b0, sd);
                if j > i {
                    statics[k].gyro = Some(mean(&g.meas[i..j]));
                    statics[k].gyro_count = j - i;
                    statics[k].gyro_span_ns = Some([g.t_ns[i], g.t_ns[j - 1]]);
                }
            }
        }
    }
    statics
}

/// Seconds before a detected static end (after a detected start) where the search for
/// the neighbouring move's start begins: the detector can also end an interval a few
/// samples late, in the move's first, slowest samples.
pub const HOLD_EDGE_BEFORE_S: f64 = 0.1;
/// Seconds after a detected static end (before a detected start) the search and its fit
/// reach: the detector's window (0.5 s) ends an interval up to half a window (0.25 s)
/// before a move starts, and 0.15 s more of the move is where its start stands out of
/// the noise (a 90 deg minimum-jerk slew of 3 s turns at 2.0 deg/s 0.15 s in, 25 sds of
/// one sample of the `ferraris` preset) while its rate still follows the two-term expansion below.
pub const HOLD_EDGE_AFTER_S: f64 = 0.4;

/// A static's gyroscope span `[i, j)` with each end moved to where the neighbouring
/// move starts (or, at a start, where the previous one stops).
///
/// The detector's centred window ends a static interval up to half a window inside
/// its hold: those samples are lost to the bias' mean, and with them the tremor's fade
/// at the hold's ends, so the mean keeps the tremor's net angle over the interval
/// (`(e(t1) - e(t0)) / T`). A move from rest, smooth as a hand's is, starts with zero
/// rate and zero angular acceleration: its rate (bias removed) is `a tau^2 + c tau^3`
/// (`a`, `c` vectors, `tau` the time since it started) before its higher terms count.
/// The start `t_s` is the least-squares fit of that model (zero before `t_s`, each axis
/// weighted by its noise sd) over the samples from [`HOLD_EDGE_BEFORE_S`] inside the
/// detected end to [`HOLD_EDGE_AFTER_S`] past it, searched on a grid of a tenth of a
/// sample; the hold keeps the samples at or before `t_s`. A start is the same in
/// reversed time (a move ending smoothly at rest). Where the record (or the
/// neighbouring static) leaves no room for the fit, the end stays where it is.
fn hold_span(
    g: &Series,
    (i, j): (usize, usize),
    (prev_end, next_start): (usize, usize),
    bias: &Vector3<f64>,
    sd: [f64; 3],
) -> (usize, usize) {
    let n = g.t_ns.len();
    if j <= i || j > n {
        return (i, j);
    }
    let before_ns = (HOLD_EDGE_BEFORE_S * 1e9) as i64;
    let after_ns = (HOLD_EDGE_AFTER_S * 1e9) as i64;
    // Seconds from sample `lo` to sample `k`.
    let rel = |lo: usize, k: usize| (g.t_ns[k] - g.t_ns[lo]) as f64 * 1e-9;
    let mut end = j;
    let lo = i + g.t_ns[i..j].partition_point(|x| *x < g.t_ns[j - 1] - before_ns);
    let reach = g.t_ns[j - 1].saturating_add(after_ns);
    let hi = g
        .t_ns
        .partition_point(|x| *x <= reach)
        .min(next_start.max(j));
    // Room for the fit: at least half its reach past the detected end.
    if hi > j
        && g.t_ns[hi - 1] - g.t_ns[j - 1] >= after_ns / 2
        && let Some(ts) = move_start(g, lo, hi, bias, sd, false)
    {
        end = lo + (lo..hi).take_while(|&k| rel(lo, k) <= ts).count();
    }
    let mut start = i;
    let hi = i + g.t_ns[i..j].partition_point(|x| *x <= g.t_ns[i] + before_ns);
    let reach = g.t_ns[i].saturating_sub(after_ns);
    let lo = g.t_ns.partition_point(|x| *x < reach).max(prev_end.min(i));
    if lo < i
        && g.t_ns[i] - g.t_ns[lo] >= after_ns / 2
        && let Some(ts) = move_start(g, lo, hi, bias, sd, true)
    {
        start = lo + (lo..hi).take_while(|&k| rel(lo, k) < ts).count();
    }
    if end > start { (start, end) } else { (i, j) }
}

/// Least-squares start of a move over samples `[lo, hi)`, seconds after sample `lo`:
/// rate zero (bias removed) on one side of `t_s`, `a tau^2 + c tau^3` on the other
/// (`tau = t - t_s`, or `t_s - t` when `reversed`, a move ending at rest). None when
/// there are too few samples to fit.
fn move_start(
    g: &Series,
    lo: usize,
    hi: usize,
    bias: &Vector3<f64>,
    sd: [f64; 3],
    reversed: bool,
) -> Option<f64> {
    if hi < lo + 4 {
        return None;
    }
    let t0 = g.t_ns[lo];
    let t: Vec<f64> = g.t_ns[lo..hi]
        .iter()
        .map(|x| (x - t0) as f64 * 1e-9)
        .collect();
    let y: Vec<[f64; 3]> = g.meas[lo..hi]
        .iter()
        .map(|m| std::array::from_fn(|a| (m[a] - bias[a]) / sd[a]))
        .collect();
    let total: f64 = y.iter().map(|v| v.iter().map(|x| x * x).sum::<f64>()).sum();
    let span_s = t[t.len() - 1];
    let steps = 10 * (hi - lo);
    let mut best: Option<(f64, f64)> = None;
    for s in 0..=steps {
        let ts = span_s * s as f64 / steps as f64;
        // Normal equations of the two terms, all three axes at once.
        let mut xx = nalgebra::Matrix2::<f64>::zeros();
        let mut xy = [nalgebra::Vector2::<f64>::zeros(); 3];
        for (k, tk) in t.iter().enumerate() {
            let tau = if reversed { ts - tk } else { tk - ts };
            if tau <= 0.0 {
                continue;
            }
            let x = nalgebra::Vector2::new(tau * tau, tau * tau * tau);
            xx += x * x.transpose();
            for a in 0..3 {
                xy[a] += x * y[k][a];
            }
        }
        // Explained sum of squares; with fewer than two moving samples the two terms are
        // not separable, and the one-term fit (tau^2) stands.
        let explained: f64 = match xx
            .try_inverse()
            .filter(|_| xx.determinant() > 1e-12 * xx[(0, 0)].powi(2))
        {
            Some(inv) => xy.iter().map(|v| (v.transpose() * inv * v)[0]).sum(),
            None if xx[(0, 0)] > 0.0 => xy.iter().map(|v| v[0] * v[0] / xx[(0, 0)]).sum(),
            None => 0.0,
        };
        let rss = total - explained;
        if best.is_none_or(|(r, _)| rss < r) {
            best = Some((rss, ts));
        }
    }
    best.map(|(_, ts)| ts)
}

/// Pooled std around each static's own mean, dividing by the samples (Eq. 3.1).
fn pooled_std(series: &Series, statics: &[StaticMean], accel_time: bool) -> [f64; 3] {
    let mut ss = [0.0; 3];
    let mut n = 0usize;
    for st in statics {
        let (i, j) = if accel_time {
            (st.interval.start, st.interval.end)
        } else {
            span(series, st.interval.t_start_ns, st.interval.t_end_ns)
        };
        let v = &series.meas[i..j];
        let m = mean(v);
        for x in v {
            for k in 0..3 {
                ss[k] += (x[k] - m[k]).powi(2);
            }
        }
        n += v.len();
    }
    ss.map(|s| (s / n.max(1) as f64).sqrt())
}

/// Count-weighted gyroscope bias over the statics, and its count.
fn gyro_bias(statics: &[StaticMean]) -> (Vector3<f64>, usize) {
    let mut b = Vector3::zeros();
    let mut n = 0;
    for st in statics {
        if let Some(g) = st.gyro {
            b += Vector3::from(g) * st.gyro_count as f64;
            n += st.gyro_count;
        }
    }
    (b / n.max(1) as f64, n)
}

/// The variance of the count-weighted mean of the statics' gyroscope means beyond their
/// white noise, estimated from their scatter (tremor, drift): what `calibrate` uses
/// where no truth gives it.
pub fn gyro_bias_extra_var(statics: &[StaticMean], gyro_sd: [f64; 3]) -> [f64; 3] {
    let (b, n) = gyro_bias(statics);
    let with: Vec<&StaticMean> = statics.iter().filter(|s| s.gyro.is_some()).collect();
    if with.len() < 2 || n == 0 {
        return [0.0; 3];
    }
    let mut out = [0.0; 3];
    for j in 0..3 {
        // Scatter of the static means around b, less what white noise explains.
        let k = with.len() as f64;
        let scatter: f64 = with
            .iter()
            .map(|s| (s.gyro.unwrap()[j] - b[j]).powi(2) - gyro_sd[j].powi(2) / s.gyro_count as f64)
            .sum::<f64>()
            / (k - 1.0);
        out[j] = scatter.max(0.0) / k;
    }
    out
}

/// Sum of `omega dt` (trapezoidal) over the gyroscope samples stamped in `[t0, t1]`, with
/// `bias` removed; also the samples and `sum dt^2`.
fn integrate(g: &Series, t0: i64, t1: i64, bias: &Vector3<f64>) -> (Vector3<f64>, usize, f64) {
    let (a, b) = span(g, t0, t1);
    let mut sum = Vector3::zeros();
    let mut dt2 = 0.0;
    for i in a..b.saturating_sub(1) {
        let dt = (g.t_ns[i + 1] - g.t_ns[i]) as f64 * 1e-9;
        let w = (Vector3::from(g.meas[i]) + Vector3::from(g.meas[i + 1])) / 2.0 - bias;
        sum += w * dt;
        dt2 += dt * dt;
    }
    (sum, b - a, dt2)
}

/// The Ferraris solve on its inputs `x = [f_+x, f_-x, f_+y, f_-y, f_+z, f_-z (g),
/// b_gyro (deg/s), I_x, I_y, I_z (raw integrals, deg)]` (30 values): `(M_a, b_a, M_g,
/// b_g)`; `turn` holds each axis' duration and sign.
fn ferraris_solve(
    x: &[f64],
    turn: &[(f64, f64); 3],
    with_gyro: bool,
) -> (Matrix3<f64>, Vector3<f64>, Matrix3<f64>, Vector3<f64>) {
    let f = |k: usize| Vector3::new(x[3 * k], x[3 * k + 1], x[3 * k + 2]);
    let mut ma = Matrix3::zeros();
    let mut ba = Vector3::zeros();
    for i in 0..3 {
        ma.set_column(i, &((f(2 * i) - f(2 * i + 1)) / 2.0));
        // Ferraris' Eq. 20 (its diagonal): axis i's bias from the faces of axis i alone,
        // where a face's tilt moves the reading by its cosine (second order), not by its
        // sine as on the other axes.
        ba[i] = (f(2 * i)[i] + f(2 * i + 1)[i]) / 2.0;
    }
    let bg = f(6);
    let mut mg = Matrix3::identity();
    if with_gyro {
        for i in 0..3 {
            let (duration, sign) = turn[i];
            mg.set_column(i, &((f(7 + i) - bg * duration) / (sign * 360.0)));
        }
    }
    (ma, ba, mg, bg)
}

/// `[rotation vector of R R0^T, s, abc, b]` of `(M, b)`, `R0` a fixed reference rotation.
fn derived(m: &Matrix3<f64>, b: &Vector3<f64>, r0: &Matrix3<f64>) -> Option<[f64; 12]> {
    let (r, s, abc) = decompose(m)?;
    // Through the quaternion: the rotation matrix' own angle (acos of its trace) loses
    // all digits, or is NaN, at the small angles a numerical derivative takes.
    let rv =
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r * r0.transpose()))
            .scaled_axis();
    Some([
        rv[0], rv[1], rv[2], s[0], s[1], s[2], abc[0], abc[1], abc[2], b[0], b[1], b[2],
    ])
}

fn uncertainty_of(cov: &SMatrix<f64, 12, 12>, with_rotation: bool) -> Uncertainty {
    let sd = |i: usize| cov[(i, i)].max(0.0).sqrt();
    let rot = cov.fixed_view::<3, 3>(0, 0).into_owned();
    Uncertainty {
        rotation_rad: with_rotation.then(|| {
            // A NaN (a failed derivative) stays NaN, so a check on it fails loudly.
            rot.symmetric_eigenvalues()
                .iter()
                .fold(0.0f64, |a, v| {
                    if v.is_nan() || a.is_nan() {
                        f64::NAN
                    } else {
                        a.max(*v)
                    }
                })
                .max(0.0)
                .sqrt()
        }),
        scale: [sd(3), sd(4), sd(5)],
        nonorthogonality_rad: [sd(6), sd(7), sd(8)],
        bias: [sd(9), sd(10), sd(11)],
        scale_shift: [0.0; 3],
        scale_chi1: [0.0; 3],
    }
}

fn result(
    m: &Matrix3<f64>,
    b: &Vector3<f64>,
    noise_std: [f64; 3],
    uncertainty: Uncertainty,
    rotation_is_misalignment: bool,
    what: &'static str,
) -> Result<SensorResult, HandError> {
    let (r, scale, abc) = decompose(m).ok_or_else(|| {
        HandError::NotDetermined(what, "the fitted matrix is singular or a reflection".into())
    })?;
    let q = UnitQuaternion::from_matrix(&r);
    Ok(SensorResult {
        m: std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)])),
        bias: (*b).into(),
        rotation_wxyz: Some(quat_to_wxyz(&q)),
        rotation_is_misalignment,
        scale,
        nonorthogonality_rad: abc,
        noise_std,
        uncertainty,
    })
}

/// The Ferraris calibration of a segmented record.
///
/// # Errors
/// A face or turn not found ([`HandError`]).
pub fn ferraris(
    accel: &Series,
    gyro: Option<&Series>,
    seg: &Segmentation,
    noise: Option<&NoiseModel>,
) -> Result<HandCalibration, HandError> {
    let statics = static_means(accel, gyro, seg);
    let found: Vec<String> = statics
        .iter()
        .filter_map(|s| s.face.map(|(a, g)| face_name(a, g)))
        .collect();
    let mut faces = [[0.0; 3]; 6];
    let mut face_counts = [0usize; 6];
    for (k, (axis, sign)) in [(0, 1), (0, -1), (1, 1), (1, -1), (2, 1), (2, -1)]
        .into_iter()
        .enumerate()
    {
        let of: Vec<&StaticMean> = statics
            .iter()
            .filter(|s| s.face == Some((axis, sign)))
            .collect();
        let n: usize = of.iter().map(|s| s.accel_count).sum();
        if n == 0 {
            return Err(HandError::MissingFace(
                face_name(axis, sign),
                if found.is_empty() {
                    "no face".into()
                } else {
                    found.join(", ")
                },
            ));
        }
        for s in &of {
            for j in 0..3 {
                faces[k][j] += s.accel[j] * s.accel_count as f64 / n as f64;
            }
        }
        face_counts[k] = n;
    }
    let (bg, bg_count) = gyro_bias(&statics);
    let mut turns: Vec<Turn> = Vec::new();
    if let Some(g) = gyro {
        for iv in &seg.moving {
            let (sum, samples, sum_dt2) = integrate(g, iv.t_start_ns, iv.t_end_ns, &bg);
            let axis = sum.iamax();
            if sum[axis].abs() >= TURN_MIN_DEG {
                turns.push(Turn {
                    interval: *iv,
                    axis,
                    integral_deg: sum.into(),
                    sign: sum[axis].signum(),
                    duration_s: (g.t_ns[span(g, iv.t_start_ns, iv.t_end_ns).1 - 1]
                        - g.t_ns[span(g, iv.t_start_ns, iv.t_end_ns).0])
                        as f64
                        * 1e-9,
                    samples,
                    sum_dt2,
                });
            }
        }
        for axis in 0..3 {
            let n = turns.iter().filter(|t| t.axis == axis).count();
            if n != 1 {
                let list: Vec<String> = turns
                    .iter()
                    .map(|t| {
                        format!(
                            "{} ({:.0} deg at {:.1} s)",
                            ["x", "y", "z"][t.axis],
                            t.integral_deg[t.axis],
                            t.interval.t_start_ns as f64 * 1e-9
                        )
                    })
                    .collect();
                return Err(HandError::Turns(format!(
                    "{n} full turns about {} found (need exactly one per axis; turns found: {})",
                    ["x", "y", "z"][axis],
                    if list.is_empty() {
                        "none".into()
                    } else {
                        list.join(", ")
                    }
                )));
            }
        }
        turns.sort_by_key(|t| t.axis);
    }
    let with_gyro = gyro.is_some();
    // The solve's inputs, raw integrals (bias put back) so the bias' error propagates.
    let mut x = Vec::with_capacity(30);
    for f in &faces {
        x.extend_from_slice(f);
    }
    x.extend_from_slice(bg.as_slice());
    let mut turn = [(1.0, 1.0); 3];
    for t in &turns {
        let raw = Vector3::from(t.integral_deg) + bg * t.duration_s;
        x.extend_from_slice(raw.as_slice());
        turn[t.axis] = (t.duration_s, t.sign);
    }
    x.resize(30, 0.0);
    let (ma, ba, mg, bg) = ferraris_solve(&x, &turn, with_gyro);
    let accel_noise = pooled_std(accel, &statics, true);
    let gyro_noise = gyro.map(|g| pooled_std(g, &statics, false));
    let model = match noise {
        Some(m) => *m,
        None => NoiseModel {
            accel_sd: accel_noise,
            gyro_sd: gyro_noise.unwrap_or([0.0; 3]),
            gyro_bias_extra_var: gyro_bias_extra_var(&statics, gyro_noise.unwrap_or([0.0; 3])),
            face_error_rad: DEFAULT_FACE_ERROR_DEG.to_radians(),
            turn_axis_error_rad: DEFAULT_TURN_AXIS_ERROR_DEG.to_radians(),
            tremor_rad: 0.0,
            accel_mean_floor_var: [0.0; 3],
            gyro_mean_floor_var: [0.0; 3],
        },
    };
    // Input covariance (block diagonal).
    let mut cov_x = DMatrix::<f64>::zeros(30, 30);
    for k in 0..6 {
        let g = (Vector3::from(faces[k]) - ba).normalize();
        let place = (Matrix3::identity() - g * g.transpose()) * model.face_error_rad.powi(2);
        let block = ma * place * ma.transpose()
            + Matrix3::from_diagonal(&Vector3::from(model.accel_sd.map(|s| s * s)))
                / face_counts[k] as f64
            + Matrix3::from_diagonal(&Vector3::from(model.accel_mean_floor_var));
        cov_x.view_mut((3 * k, 3 * k), (3, 3)).copy_from(&block);
    }
    for j in 0..3 {
        cov_x[(18 + j, 18 + j)] = model.gyro_sd[j].powi(2) / bg_count.max(1) as f64
            + model.gyro_bias_extra_var[j]
            + model.gyro_mean_floor_var[j];
    }
    for t in &turns {
        let mut e = Vector3::zeros();
        e[t.axis] = 1.0;
        let axis =
            (Matrix3::identity() - e * e.transpose()) * (360.0 * model.turn_axis_error_rad).powi(2);
        let block = mg * axis * mg.transpose()
            + Matrix3::from_diagonal(&Vector3::from(model.gyro_sd.map(|s| s * s))) * t.sum_dt2
            + Matrix3::identity() * model.tremor_rad.to_degrees().powi(2);
        let o = 21 + 3 * t.axis;
        cov_x.view_mut((o, o), (3, 3)).copy_from(&block);
    }
    let (ra, _, _) = decompose(&ma).ok_or_else(|| {
        HandError::NotDetermined(
            "ferraris",
            "the accelerometer's faces give a singular matrix".into(),
        )
    })?;
    let rg = decompose(&mg)
        .map(|d| d.0)
        .unwrap_or_else(Matrix3::identity);
    // Numerical Jacobian of the derived values of each sensor with respect to x.
    let jac = |sensor: usize| -> Option<DMatrix<f64>> {
        let mut j = DMatrix::<f64>::zeros(12, 30);
        for i in 0..30 {
            let h = 1e-6 * x[i].abs().max(1e-3);
            let mut xp = x.clone();
            let mut xm = x.clone();
            xp[i] += h;
            xm[i] -= h;
            let (ap, bap, gp, bgp) = ferraris_solve(&xp, &turn, with_gyro);
            let (am, bam, gm, bgm) = ferraris_solve(&xm, &turn, with_gyro);
            let (dp, dm) = if sensor == 0 {
                (derived(&ap, &bap, &ra)?, derived(&am, &bam, &ra)?)
            } else {
                (derived(&gp, &bgp, &rg)?, derived(&gm, &bgm, &rg)?)
            };
            for r in 0..12 {
                j[(r, i)] = (dp[r] - dm[r]) / (2.0 * h);
            }
        }
        Some(j)
    };
    let cov12 = |j: DMatrix<f64>| -> SMatrix<f64, 12, 12> {
        let c = &j * &cov_x * j.transpose();
        SMatrix::<f64, 12, 12>::from_fn(|r, k| c[(r, k)])
    };
    let mut ua = uncertainty_of(
        &cov12(jac(0).ok_or_else(|| {
            HandError::NotDetermined("ferraris", "decomposition fails near the fit".into())
        })?),
        true,
    );
    let sf = model.face_error_rad.powi(2);
    ua.scale_chi1 = [sf; 3];
    let accelerometer = result(&ma, &ba, accel_noise, ua, true, "ferraris")?;
    let gyroscope = match (gyro, gyro_noise) {
        (Some(_), Some(noise_std)) => {
            let j = jac(1).ok_or_else(|| {
                HandError::NotDetermined(
                    "ferraris",
                    "the turns give a singular gyroscope matrix".into(),
                )
            })?;
            let mut ug = uncertainty_of(&cov12(j), true);
            ug.scale_chi1 = [model.turn_axis_error_rad.powi(2); 3];
            Some(result(&mg, &bg, noise_std, ug, true, "ferraris")?)
        }
        _ => None,
    };
    let mut not_applicable = Vec::new();
    if gyroscope.is_none() {
        not_applicable.push("gyroscope: no gyroscope record".to_string());
    }
    Ok(HandCalibration {
        protocol: HandProtocol::Ferraris,
        statics,
        turns,
        accelerometer,
        gyroscope,
        not_applicable,
    })
}

/// The face placement error `calibrate` assumes without truth, degrees (a phone laid by
/// hand on a table against a straight edge; docs/calibration.md).
pub const DEFAULT_FACE_ERROR_DEG: f64 = 0.5;
/// The turn-axis error `calibrate` assumes without truth, degrees.
pub const DEFAULT_TURN_AXIS_ERROR_DEG: f64 = 1.0;

/// `D T` of scale `s` and non-orthogonality `[a, b, c]` (the SPEC's lower-triangular T).
pub fn dt_matrix(s: &[f64], abc: &[f64]) -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(1.0 + s[0], 1.0 + s[1], 1.0 + s[2]))
        * crate::sensor::nonorthogonality_matrix([abc[0], abc[1], abc[2]])
}

/// A Gauss-Newton fit: the parameters, the residuals' Jacobian there, `(J^T W J)^-1`.
type GaussNewtonFit = (DVector<f64>, DMatrix<f64>, DMatrix<f64>);

/// Gauss-Newton with a numerical Jacobian: minimises `sum w_i r_i(theta)^2`. Returns
/// theta, the Jacobian at it and `(J^T W J)^-1`.
fn gauss_newton(
    theta0: DVector<f64>,
    w: &DVector<f64>,
    residuals: &dyn Fn(&DVector<f64>) -> DVector<f64>,
    what: &'static str,
) -> Result<GaussNewtonFit, HandError> {
    let p = theta0.len();
    let jac = |th: &DVector<f64>| {
        let r0 = residuals(th);
        let mut j = DMatrix::<f64>::zeros(r0.len(), p);
        for i in 0..p {
            let h = 1e-7 * th[i].abs().max(1e-2);
            let mut a = th.clone();
            let mut b = th.clone();
            a[i] += h;
            b[i] -= h;
            let d = (residuals(&a) - residuals(&b)) / (2.0 * h);
            j.set_column(i, &d);
        }
        j
    };
    let mut th = theta0;
    let wm = DMatrix::from_diagonal(w);
    for _ in 0..MAX_ITERATIONS {
        let r = residuals(&th);
        let j = jac(&th);
        let n = j.transpose() * &wm * &j;
        let g = j.transpose() * &wm * &r;
        let step = n
            .clone()
            .cholesky()
            .ok_or_else(|| HandError::NotDetermined(what, "singular normal matrix".into()))?
            .solve(&g);
        th -= &step;
        // Converged once a step moves no parameter by more than 1e-12 (far below any
        // sd: the parameters are dimensionless, ~1e-3, or a bias in g).
        if step.amax() < 1e-12 {
            break;
        }
    }
    let j = jac(&th);
    let n = j.transpose() * &wm * &j;
    let inv = n
        .try_inverse()
        .ok_or_else(|| HandError::NotDetermined(what, "singular normal matrix".into()))?;
    if !th.iter().all(|v| v.is_finite()) {
        return Err(HandError::NotDetermined(what, "the fit diverged".into()));
    }
    Ok((th, j, inv))
}

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    v.cross_matrix()
}

/// The multi-position calibration of a segmented record.
///
/// # Errors
/// Fewer than nine statics, or a fit that is not determined ([`HandError`]).
pub fn multi_position(
    accel: &Series,
    gyro: Option<&Series>,
    seg: &Segmentation,
    noise: Option<&NoiseModel>,
) -> Result<HandCalibration, HandError> {
    let statics = static_means(accel, gyro, seg);
    if statics.len() < 9 {
        return Err(HandError::TooFewStatics(statics.len()));
    }
    let accel_noise = pooled_std(accel, &statics, true);
    let gyro_noise = gyro.map(|g| pooled_std(g, &statics, false));
    let model = match noise {
        Some(m) => *m,
        None => NoiseModel {
            accel_sd: accel_noise,
            gyro_sd: gyro_noise.unwrap_or([0.0; 3]),
            gyro_bias_extra_var: gyro_bias_extra_var(&statics, gyro_noise.unwrap_or([0.0; 3])),
            face_error_rad: 0.0,
            turn_axis_error_rad: 0.0,
            tremor_rad: 0.0,
            accel_mean_floor_var: [0.0; 3],
            gyro_mean_floor_var: [0.0; 3],
        },
    };
    // Accelerometer: theta = [s, abc, b].
    let means: Vec<Vector3<f64>> = statics.iter().map(|s| Vector3::from(s.accel)).collect();
    let counts: Vec<f64> = statics.iter().map(|s| s.accel_count as f64).collect();
    let direction = |th: &DVector<f64>, m: &Vector3<f64>| -> Vector3<f64> {
        let dt = dt_matrix(&th.as_slice()[0..3], &th.as_slice()[3..6]);
        let b = Vector3::new(th[6], th[7], th[8]);
        dt.try_inverse().unwrap_or_else(Matrix3::identity) * (m - b)
    };
    let res_a = |th: &DVector<f64>| -> DVector<f64> {
        DVector::from_iterator(
            means.len(),
            means.iter().map(|m| direction(th, m).norm() - 1.0),
        )
    };
    let w = DVector::from_vec(counts.clone());
    let (tha, ja, inv_a) = gauss_newton(DVector::zeros(9), &w, &res_a, "multi-position")?;
    // Sandwich: residual variance from each static's noise, projected on its direction.
    let sig_a = Matrix3::from_diagonal(&Vector3::from(model.accel_sd.map(|s| s * s)));
    let dt_a = dt_matrix(&tha.as_slice()[0..3], &tha.as_slice()[3..6]);
    let dti = dt_a.try_inverse().unwrap_or_else(Matrix3::identity);
    let mut meat = DMatrix::<f64>::zeros(9, 9);
    for (h, m) in means.iter().enumerate() {
        let u = direction(&tha, m);
        let grad = dti.transpose() * u / u.norm();
        let floor = Matrix3::from_diagonal(&Vector3::from(model.accel_mean_floor_var));
        let var = (grad.transpose() * (sig_a / counts[h] + floor) * grad)[0];
        let row = ja.row(h);
        meat += row.transpose() * row * (counts[h] * counts[h] * var);
    }
    let cov_a = &inv_a * meat * &inv_a;
    let mut cov12 = SMatrix::<f64, 12, 12>::zeros();
    for r in 0..9 {
        for k in 0..9 {
            cov12[(r + 3, k + 3)] = cov_a[(r, k)];
        }
    }
    let ua = uncertainty_of(&cov12, false);
    let ba = Vector3::new(tha[6], tha[7], tha[8]);
    let ma = dt_a;
    let mut accelerometer = result(&ma, &ba, accel_noise, ua, false, "multi-position")?;
    accelerometer.rotation_wxyz = None;
    let mut not_applicable = vec![
        "accelerometer.misalignment: not observable without known poses (only gravity's magnitude is used); the frame is the accelerometer's own orthogonal frame".to_string(),
    ];
    let gyroscope = match (gyro, gyro_noise) {
        (Some(g), Some(noise_std)) => {
            let (bg, bg_count) = gyro_bias(&statics);
            let u: Vec<Vector3<f64>> = means
                .iter()
                .map(|m| direction(&tha, m).normalize())
                .collect();
            let moves: Vec<(usize, usize)> = (0..statics.len() - 1)
                .map(|k| {
                    span(
                        g,
                        statics[k].interval.t_end_ns,
                        statics[k + 1].interval.t_start_ns,
                    )
                })
                .collect();
            let rotate = |n: &Matrix3<f64>, b: &Vector3<f64>, k: usize| -> Rotation3<f64> {
                let (a, e) = moves[k];
                let mut r = Rotation3::identity();
                for i in a..e.saturating_sub(1) {
                    let dt = (g.t_ns[i + 1] - g.t_ns[i]) as f64 * 1e-9;
                    let y = (Vector3::from(g.meas[i]) + Vector3::from(g.meas[i + 1])) / 2.0 - b;
                    let w = (n * y).map(f64::to_radians);
                    r *= Rotation3::new(w * dt);
                }
                r
            };
            let unpack = |th: &DVector<f64>| Matrix3::from_iterator(th.iter().copied()).transpose();
            let res_g = |th: &DVector<f64>, b: &Vector3<f64>, u: &[Vector3<f64>]| -> DVector<f64> {
                let m = unpack(th);
                let n = m.try_inverse().unwrap_or_else(Matrix3::identity);
                let mut r = DVector::zeros(3 * moves.len());
                for k in 0..moves.len() {
                    let pred = rotate(&n, b, k).transpose() * u[k];
                    let d = pred - u[k + 1];
                    r.fixed_rows_mut::<3>(3 * k).copy_from(&d);
                }
                r
            };
            let theta0 = DVector::from_row_slice(Matrix3::<f64>::identity().as_slice());
            let wg = DVector::from_element(3 * moves.len(), 1.0);
            let (thg, jg, inv_g) = gauss_newton(
                theta0,
                &wg,
                &|th| res_g(th, &bg, &u),
                "multi-position gyroscope",
            )?;
            let mg = unpack(&thg);
            // Residual covariance: directions' noise, the noise integrated over each move,
            // and the bias' error (shared by every move).
            let nres = 3 * moves.len();
            let mut s = DMatrix::<f64>::zeros(nres, nres);
            let ng = mg.try_inverse().unwrap_or_else(Matrix3::identity);
            let sig_g = Matrix3::from_diagonal(&Vector3::from(model.gyro_sd.map(|v| v * v)));
            let mut dirs = DMatrix::<f64>::zeros(nres, 3 * u.len());
            let mut cov_u = DMatrix::<f64>::zeros(3 * u.len(), 3 * u.len());
            for (h, m) in means.iter().enumerate() {
                let v = direction(&tha, m);
                let p = (Matrix3::identity() - u[h] * u[h].transpose()) / v.norm() * dti;
                let floor = Matrix3::from_diagonal(&Vector3::from(model.accel_mean_floor_var));
                let c = p * (sig_a / counts[h] + floor) * p.transpose();
                cov_u.view_mut((3 * h, 3 * h), (3, 3)).copy_from(&c);
            }
            for k in 0..moves.len() {
                let dr = rotate(&ng, &bg, k);
                dirs.view_mut((3 * k, 3 * (k + 1)), (3, 3))
                    .copy_from(&(-Matrix3::identity()));
                dirs.view_mut((3 * k, 3 * k), (3, 3))
                    .copy_from(dr.transpose().matrix());
                let (a, e) = moves[k];
                let dt2: f64 = (a..e.saturating_sub(1))
                    .map(|i| ((g.t_ns[i + 1] - g.t_ns[i]) as f64 * 1e-9).powi(2))
                    .sum();
                // Rate noise in rad/s through N; the angle noise is isotropic to first order.
                let sig_w = ng * sig_g * ng.transpose() * (dt2 * (1f64.to_radians()).powi(2))
                    + Matrix3::identity() * model.tremor_rad.powi(2);
                let v = skew(&(dr.transpose() * u[k]));
                let block = v * sig_w * v.transpose();
                let mut view = s.view_mut((3 * k, 3 * k), (3, 3));
                view += block;
            }
            s += &dirs * cov_u * dirs.transpose();
            // The bias: numerical Jacobian of the residuals with respect to it.
            let mut jb = DMatrix::<f64>::zeros(nres, 3);
            for i in 0..3 {
                let h = 1e-6;
                let mut bp = bg;
                let mut bm = bg;
                bp[i] += h;
                bm[i] -= h;
                jb.set_column(
                    i,
                    &((res_g(&thg, &bp, &u) - res_g(&thg, &bm, &u)) / (2.0 * h)),
                );
            }
            let cov_b =
                Matrix3::from_diagonal(&Vector3::from(std::array::from_fn::<f64, 3, _>(|j| {
                    model.gyro_sd[j].powi(2) / bg_count.max(1) as f64
                        + model.gyro_bias_extra_var[j]
                        + model.gyro_mean_floor_var[j]
                })));
            let cb = DMatrix::from_fn(3, 3, |r, c| cov_b[(r, c)]);
            s += &jb * &cb * jb.transpose();
            let gmat = &inv_g * jg.transpose();
            let cov_m = &gmat * s * gmat.transpose();
            // Derived: decompose M' numerically.
            let (r0, _, _) = decompose(&mg).ok_or_else(|| {
                HandError::NotDetermined(
                    "multi-position gyroscope",
                    "singular or a reflection".into(),
                )
            })?;
            let mut jd = DMatrix::<f64>::zeros(12, 12);
            for i in 0..9 {
                let h = 1e-7;
                let mut p = thg.clone();
                let mut q = thg.clone();
                p[i] += h;
                q[i] -= h;
                let dp = derived(&unpack(&p), &bg, &r0);
                let dq = derived(&unpack(&q), &bg, &r0);
                if let (Some(dp), Some(dq)) = (dp, dq) {
                    for r in 0..12 {
                        jd[(r, i)] = (dp[r] - dq[r]) / (2.0 * h);
                    }
                }
            }
            for i in 0..3 {
                jd[(9 + i, 9 + i)] = 1.0;
            }
            let mut cin = DMatrix::<f64>::zeros(12, 12);
            cin.view_mut((0, 0), (9, 9)).copy_from(&cov_m);
            cin.view_mut((9, 9), (3, 3)).copy_from(&cb);
            let c = &jd * cin * jd.transpose();
            let ug = uncertainty_of(&SMatrix::<f64, 12, 12>::from_fn(|r, k| c[(r, k)]), true);
            not_applicable.push(
                "gyroscope.misalignment: not observable without known poses; the rotation given is the gyroscope's to the accelerometer's orthogonal frame".to_string(),
            );
            Some(result(
                &mg,
                &bg,
                noise_std,
                ug,
                false,
                "multi-position gyroscope",
            )?)
        }
        _ => {
            not_applicable.push("gyroscope: no gyroscope record".to_string());
            None
        }
    };
    Ok(HandCalibration {
        protocol: HandProtocol::MultiPosition,
        statics,
        turns: Vec::new(),
        accelerometer,
        gyroscope,
        not_applicable,
    })
}
