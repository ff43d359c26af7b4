//! Estimators of the injected terms the thesis benchmark does not recover: time-stamp
//! jitter, the output low-pass filter, the accelerometer's lever arm, the temperature
//! coefficients and the gyroscope's time offset. Each is a closed form on the data alone
//! (no truth; the scenario's temperature profile and commanded motion are inputs, as the
//! lab knows them); [`crate::validate::terms`] checks them.
//!
//! | term | estimator | data |
//! | --- | --- | --- |
//! | time-stamp jitter | `sqrt((Var(d) - Var(P)) / 2)`, `d` the stamps' consecutive differences, `P` the nominal grid's (`round(k 1e9 / rate)`), the first row (clamped at 0) left out | every row's `t_ns`, reduced by the reader |
//! | output low-pass | lag-1 autocorrelation of the noise, each block of [`LOWPASS_BLOCK`] samples about its own mean | the longest static stretch |
//! | temperature coefficients | the full calibration's least squares ([`super::calibration::fit`], same segments, regressors and field degree) with two more regressors per axis, `dT_i` and `dT_i (T R_SA t_i)_j` (`dT_i` the window's mean temperature offset from the scenario's profile, `T R_SA` from the calibration's own `M`): the joint fit, so the bias, scale, field and g-sensitivity it is confounded with are fitted with it | the calibration's segment means |
//! | time offset (gyroscope) | least squares of the calibration residuals `mean - (M t + b + G a)` of the rotations whose window holds part of a spin-up or spin-down, against `M g`, `g` the window mean commanded rate's slope in a time shift (`(omega(end) - omega(start)) / T`): a sample stamped t reading the motion at t + delta moves the window's mean by `delta M g` | the calibration and the ramp segments' means (rows outside the steady segments) |
//! | lever arm (accelerometer) | least-squares slope of the segment means on `omega^2` over the steady segments that share the rotations' gravity direction (rotations about the vertical and holds at their pose): `omega^2 P r / g` in S | steady segment means |

use crate::dataset::read::{Dataset, LongRecord, SegmentStats, SensorData};
use crate::dataset::stamps::StampStats;
use crate::scenario::{Scenario, SensorKind, TemperatureSpec};
use nalgebra::{DMatrix, DVector, Vector3};
use serde::Serialize;

/// Samples per block of the low-pass estimator: one second at 100 Hz, short enough that
/// drift and a temperature ramp barely move inside a block, long enough that removing
/// each block's mean costs little (its effect is in the prediction, exactly).
pub const LOWPASS_BLOCK: usize = 100;

/// The time-stamp jitter as the stamps show it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct JitterEstimate {
    /// Stamp differences used (every row but the first two: the first stamp is clamped at 0).
    pub samples: u64,
    /// The jitter's std, ns: `sqrt((Var(d) - Var(P)) / 2)` of the differences.
    pub rms_ns: f64,
    /// Mean difference minus the nominal grid's, ns (0 but for the ends' jitter).
    pub mean_ns: f64,
}

/// The lag-1 autocorrelation of a static stretch's noise.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LowpassEstimate {
    /// The stretch's segment.
    pub segment: u64,
    /// Samples used (whole blocks).
    pub samples: u64,
    /// Samples per block.
    pub block: usize,
    /// Per axis, `sum d_i d_(i+1) / sum d_i^2` with `d` the sample minus its block's mean;
    /// null where the output is constant.
    pub lag1_autocorrelation: [Option<f64>; 3],
}

/// The accelerometer's centripetal term.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LeverArmEstimate {
    /// The segments fitted (all with the same gravity direction in A).
    pub segments: Vec<u64>,
    /// Their `omega^2`, (rad/s)^2 (0 for a hold).
    pub omega2_rad2_per_s2: Vec<f64>,
    /// The common axis of the rotations in A (a unit vector).
    pub axis_a: [f64; 3],
    /// Slope of the means on `omega^2` times standard gravity: `M P r` in S, metres
    /// (`P` the projection off the rotation axis, `M` the sensor's scale and alignment).
    pub centripetal_s_m: [f64; 3],
}

/// Every estimate of this module on one sensor, or why it could not be made.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct TermEstimates {
    /// Time-stamp jitter.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub jitter: Option<JitterEstimate>,
    /// Why there is no jitter estimate.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub jitter_not_applicable: Option<String>,
    /// Output low-pass filter.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lowpass: Option<LowpassEstimate>,
    /// Why there is no low-pass estimate.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lowpass_not_applicable: Option<String>,
    /// Lever arm (accelerometer).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lever_arm: Option<LeverArmEstimate>,
    /// Why there is no lever-arm estimate (accelerometer).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lever_arm_not_applicable: Option<String>,
    /// Temperature coefficients (with the full calibration), where the scenario has a
    /// temperature profile.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub temperature: Option<TemperatureEstimate>,
    /// Why there is no temperature estimate, where the scenario has a profile.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub temperature_not_applicable: Option<String>,
    /// The time offset (gyroscope), where a rotation's window holds a rate change.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_offset: Option<TimeOffsetEstimate>,
}

/// Every estimator of this module on one sensor of a dataset: `steady` its steady
/// segments, `data` the full record (for the stamps and the long static stretch).
pub fn estimate_terms(dataset: &Dataset, data: &SensorData, steady: &SensorData) -> TermEstimates {
    let mut out = TermEstimates::default();
    match dataset.rate_hz(data.kind) {
        None => out.jitter_not_applicable = Some("no output data rate".into()),
        Some(rate) => match jitter(&data.stamps, rate) {
            Some(j) => out.jitter = Some(j),
            None => out.jitter_not_applicable = Some("fewer than three rows".into()),
        },
    }
    match &data.longest_static {
        Some(rec) => match lowpass(rec) {
            Some(l) => out.lowpass = Some(l),
            None => {
                out.lowpass_not_applicable = Some(format!(
                    "the static stretch has fewer than {LOWPASS_BLOCK} samples"
                ))
            }
        },
        None => {
            out.lowpass_not_applicable = Some(
                "no static stretch of ten minutes or more to read the noise's correlation on"
                    .into(),
            )
        }
    }
    if data.kind == SensorKind::Accelerometer {
        match lever_arm(&steady.segments, dataset.scenario.gravity_mps2) {
            Ok(l) => out.lever_arm = Some(l),
            Err(why) => out.lever_arm_not_applicable = Some(why),
        }
    }
    out
}

/// The jitter from the stamps' consecutive differences `d_k = P_k + e_k - e_(k-1)`, `P_k`
/// the nominal grid's own differences (`round(k 1e9 / rate)` steps by the period's floor
/// or ceiling): with independent jitter `e`, `Var(d) = Var(P) + 2 Var(e)`, and `Var(P)`
/// is that of the nominal grid over the same rows, computed the same way (so a grid
/// without jitter gives exactly 0). `None` for fewer than three rows.
pub fn jitter(stamps: &StampStats, rate_hz: f64) -> Option<JitterEstimate> {
    if stamps.count == 0 {
        return None;
    }
    let (grid_mean_ns, grid_m2_ns2) = nominal_grid_stats(stamps.count, rate_hz);
    let n = stamps.count as f64;
    let excess = (stamps.m2_ns2 - grid_m2_ns2) / n;
    Some(JitterEstimate {
        samples: stamps.count,
        rms_ns: (excess / 2.0).max(0.0).sqrt(),
        mean_ns: stamps.mean_ns - grid_mean_ns,
    })
}

/// `(mean_ns, m2_ns2)` of [`StampStats`] over the nominal grid's first `count + 2` stamps.
/// When the period `1e9 / rate_hz` is a whole number of ns P (an integer rate dividing
/// 1e9) and every `k 1e9` is exact in f64, each stamp is `k P` exactly (an exact quotient
/// is what the division returns), so every difference is P and Welford's sums are
/// `(P, 0.0)` to the bit: no pass over the grid. Any other rate runs the pass.
fn nominal_grid_stats(count: u64, rate_hz: f64) -> (f64, f64) {
    let whole_period = (1.0..=1e9).contains(&rate_hz)
        && rate_hz.fract() == 0.0
        && 1_000_000_000 % (rate_hz as u64) == 0;
    let exact = (count + 2)
        .checked_mul(1_000_000_000)
        .is_some_and(|t| t <= 1 << 53);
    if count > 0 && whole_period && exact {
        return ((1_000_000_000 / rate_hz as u64) as f64, 0.0);
    }
    let mut grid = StampStats::default();
    for k in 0..count + 2 {
        grid.push(crate::time::sample_time_ns(k, rate_hz));
    }
    (grid.mean_ns, grid.m2_ns2)
}

/// The lag-1 autocorrelation of a static stretch, blockwise about each block's mean;
/// `None` for a stretch shorter than one block.
pub fn lowpass(rec: &LongRecord) -> Option<LowpassEstimate> {
    let blocks = rec.samples.len() / LOWPASS_BLOCK;
    if blocks == 0 {
        return None;
    }
    let (mut s0, mut s1) = ([0.0f64; 3], [0.0f64; 3]);
    for b in rec.samples.chunks_exact(LOWPASS_BLOCK) {
        for j in 0..3 {
            let mean = b.iter().map(|x| x[j]).sum::<f64>() / LOWPASS_BLOCK as f64;
            let mut prev: Option<f64> = None;
            for x in b {
                let d = x[j] - mean;
                s0[j] += d * d;
                if let Some(p) = prev {
                    s1[j] += p * d;
                }
                prev = Some(d);
            }
        }
    }
    Some(LowpassEstimate {
        segment: rec.segment,
        samples: (blocks * LOWPASS_BLOCK) as u64,
        block: LOWPASS_BLOCK,
        lag1_autocorrelation: std::array::from_fn(|j| (s0[j] > 0.0).then(|| s1[j] / s0[j])),
    })
}

/// The rotation axis in A of a rotation segment: `u(phi, psi)` (the arm turns about it,
/// and a rotation leaves its own axis fixed, so it is the same in W and A).
pub fn rotation_axis_a(s: &SegmentStats) -> Vector3<f64> {
    let (p, q) = (s.phi_deg.to_radians(), s.psi_deg.to_radians());
    Vector3::new(p.cos() * q.cos(), p.cos() * q.sin(), p.sin())
}

/// The segments the lever-arm fit uses, in order: the steady rotations (their gravity in
/// A is constant only about the vertical) and every steady segment with the same mean
/// ideal reading, the first rotation's.
pub fn lever_arm_segments(segs: &[SegmentStats]) -> Vec<&SegmentStats> {
    let Some(first) = segs.iter().find(|s| s.rate_dps != 0.0) else {
        return Vec::new();
    };
    let g = first.mean_true;
    segs.iter()
        .filter(|s| (s.mean_true - g).amax() <= 1e-9)
        .filter(|s| {
            s.rate_dps == 0.0 || rotation_axis_a(s).cross(&rotation_axis_a(first)).norm() < 1e-9
        })
        .collect()
}

/// The lever arm's centripetal term on an accelerometer's steady segments: the slope of
/// the segment means on `omega^2` (ordinary least squares, per axis) among the segments
/// with the first steady rotation's gravity direction, times `gravity_mps2`.
///
/// # Errors
/// Why not: no steady rotation, or fewer than two distinct rates.
pub fn lever_arm(segs: &[SegmentStats], gravity_mps2: f64) -> Result<LeverArmEstimate, String> {
    let used = lever_arm_segments(segs);
    let Some(first) = used.iter().find(|s| s.rate_dps != 0.0) else {
        return Err("no steady rotation: the centripetal term needs a rotation about the vertical (the only one that keeps gravity still in A)".into());
    };
    let x: Vec<f64> = used
        .iter()
        .map(|s| s.rate_dps.to_radians().powi(2))
        .collect();
    let means: Vec<Vector3<f64>> = used.iter().map(|s| s.mean_meas).collect();
    let slope = ls_slope(&x, &means)
        .ok_or_else(|| "the steady rotations about the vertical and holds at their pose have one rate: the slope on omega^2 needs two".to_string())?;
    Ok(LeverArmEstimate {
        segments: used.iter().map(|s| s.segment).collect(),
        omega2_rad2_per_s2: x,
        axis_a: rotation_axis_a(first).into(),
        centripetal_s_m: (slope * gravity_mps2).into(),
    })
}

/// The weights `a_i` of the least-squares slope `sum a_i y_i` of `y` on `x` (with an
/// intercept); `None` when `x` has no spread.
pub fn ls_slope_weights(x: &[f64]) -> Option<Vec<f64>> {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let sxx: f64 = x.iter().map(|v| (v - mean).powi(2)).sum();
    let spread = x.iter().fold(0.0f64, |m, v| m.max((v - mean).abs()));
    (spread > 1e-12 * (1.0 + mean.abs()) && sxx > 0.0)
        .then(|| x.iter().map(|v| (v - mean) / sxx).collect())
}

/// The least-squares slope of `y` (per axis) on `x`. The values are taken relative to the
/// first (the weights sum to 0 only to round-off), so equal values give exactly 0.
pub fn ls_slope(x: &[f64], y: &[Vector3<f64>]) -> Option<Vector3<f64>> {
    let a = ls_slope_weights(x)?;
    let y0 = *y.first()?;
    Some(a.iter().zip(y).map(|(a, y)| (y - y0) * *a).sum())
}

/// Largest variance inflation accepted for a temperature coefficient: its variance over
/// what an orthogonal design of the same spread would give, `[(X^T X)^-1]_cc
/// sum (z_ic - mean z_c)^2`. Above it the temperature regressor is nearly a combination
/// of the calibration's own (a ramp that follows the grid's order is the bias field's
/// and the drift's shape), and the coefficient is what the noise makes of that remainder.
pub const MAX_TEMPERATURE_INFLATION: f64 = 100.0;

/// Smallest spread (max - min) of the segments' temperature offsets, K, for a fit.
pub const MIN_TEMPERATURE_SPREAD_K: f64 = 1e-6;

/// The temperature coefficients, fitted jointly with the full calibration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TemperatureEstimate {
    /// Segments fitted (the full calibration's).
    pub segments: usize,
    /// Smallest and largest window-mean temperature offset of those segments, K.
    pub delta_k_range: [f64; 2],
    /// Bias change per kelvin, per axis, in the sensor's unit.
    pub bias_per_k: [f64; 3],
    /// Scale-factor change per kelvin, per axis, 1/K.
    pub scale_per_k: [f64; 3],
    /// Variance inflation of the bias and the scale coefficient, per axis.
    pub inflation: [[f64; 2]; 3],
}

/// The joint least squares of the calibration model and the temperature terms, per axis.
#[derive(Debug, Clone)]
pub struct TemperatureFit {
    /// Regressors per axis and segment: the calibration's, then `dT`, `dT (T R_SA t)_j`.
    pub design: [Vec<DVector<f64>>; 3],
    /// `(X^T X)^-1` per axis.
    pub normal_inverse: [DMatrix<f64>; 3],
    /// Parameters per axis; the last two are the bias and scale coefficients.
    pub theta: [DVector<f64>; 3],
    /// Variance inflation of the two coefficients per axis.
    pub inflation: [[f64; 2]; 3],
}

impl TemperatureFit {
    /// `(bias_per_k, scale_per_k)` of axis `j`.
    pub fn coefficients(&self, j: usize) -> (f64, f64) {
        let t = &self.theta[j];
        (t[t.len() - 2], t[t.len() - 1])
    }
}

/// Mean over segment `index`'s window samples (the sample grid at `rate_hz`) of
/// `T(t) - T_ref` on the profile; `None` for a segment the scenario does not have or an
/// empty window.
pub fn window_delta_k(
    scenario: &Scenario,
    temperature: &TemperatureSpec,
    index: u64,
    rate_hz: f64,
) -> Option<f64> {
    let i = usize::try_from(index).ok()?;
    let seg = scenario.arm.segments.get(i)?;
    let t0 = *scenario.arm.boundaries_ns().get(i)?;
    let (a0, a1) = (t0 + seg.acquire_ns[0], t0 + seg.acquire_ns[1]);
    let mut k = ((a0 as f64 * rate_hz / 1e9).floor() as u64).saturating_sub(1);
    while crate::time::sample_time_ns(k, rate_hz) < a0 {
        k += 1;
    }
    let (mut n, mut sum) = (0.0, 0.0);
    loop {
        let t = crate::time::sample_time_ns(k, rate_hz);
        if t >= a1 {
            break;
        }
        n += 1.0;
        sum += crate::sensor::physics::temperature_at(&temperature.points, t as f64 * 1e-9)
            - temperature.reference_c;
        k += 1;
    }
    (n > 0.0).then(|| sum / n)
}

/// The calibration model of `degree` (with g-sensitivity columns where `accel` is given)
/// fitted jointly with the temperature terms `k_b dT_i + k_s dT_i (T R_SA t_i)_j`, where
/// `T R_SA` rows are the calibration's own `M` rows over `1 + s_j` (a first fit without
/// the temperature terms; their second-order error is in what the prediction converges
/// to, the same function on the predicted means).
///
/// # Errors
/// Why not: the calibration is not determined, the temperature is constant, or a
/// coefficient's variance inflation exceeds [`MAX_TEMPERATURE_INFLATION`].
pub fn temperature_fit(
    truths: &[Vector3<f64>],
    accel: Option<&[Vector3<f64>]>,
    means: &[Vector3<f64>],
    degree: usize,
    delta_k: &[f64],
) -> Result<TemperatureFit, String> {
    let lo = delta_k.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = delta_k.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let spread_ok = (hi - lo)
        .partial_cmp(&MIN_TEMPERATURE_SPREAD_K)
        .is_some_and(|o| o.is_ge());
    if delta_k.len() != truths.len() || !spread_ok {
        return Err(format!(
            "the temperature is constant over the {} calibrated segments (window means from {lo:.6} to {hi:.6} K off the reference): the coefficients are the bias and the scale",
            truths.len()
        ));
    }
    let base = super::calibration::fit(truths, accel, means, degree).map_err(|e| {
        format!(
            "the calibration the coefficients are fitted with is {}",
            e.to_string().trim_start_matches("not applicable: ")
        )
    })?;
    let mut design: [Vec<DVector<f64>>; 3] = Default::default();
    let mut normal_inverse: [DMatrix<f64>; 3] = Default::default();
    let mut theta: [DVector<f64>; 3] = Default::default();
    let mut inflation = [[0.0; 2]; 3];
    let n = truths.len() as f64;
    for j in 0..3 {
        let row = base.m.row(j).transpose() / (1.0 + base.scale[j]);
        let x: Vec<DVector<f64>> = base
            .design
            .iter()
            .zip(truths)
            .zip(delta_k)
            .map(|((d, t), dt)| {
                let p = d.len();
                let mut v = DVector::zeros(p + 2);
                v.rows_mut(0, p).copy_from(d);
                v[p] = *dt;
                v[p + 1] = dt * row.dot(t);
                v
            })
            .collect();
        let p = x[0].len();
        let mut xtx = DMatrix::<f64>::zeros(p, p);
        for v in &x {
            xtx.ger(1.0, v, v, 1.0);
        }
        let inv = xtx.try_inverse().ok_or_else(|| {
            "the temperature terms are a combination of the calibration's regressors on these segments (singular normal matrix)".to_string()
        })?;
        for (c, out) in [p - 2, p - 1].into_iter().zip(&mut inflation[j]) {
            let mean = x.iter().map(|v| v[c]).sum::<f64>() / n;
            let ss: f64 = x.iter().map(|v| (v[c] - mean).powi(2)).sum();
            *out = inv[(c, c)] * ss;
        }
        if let Some(k) = inflation[j]
            .iter()
            .position(|v| v.is_nan() || *v > MAX_TEMPERATURE_INFLATION)
        {
            return Err(format!(
                "the temperature {} regressor of axis {} is nearly a combination of the calibration's (bias, scale, field, g-sensitivity) on these segments: its variance inflation is {:.3e}, above {MAX_TEMPERATURE_INFLATION} (the profile follows the grid's order; a profile that rises and falls across the grid separates them)",
                ["bias", "scale"][k],
                ["x", "y", "z"][j],
                inflation[j][k]
            ));
        }
        let xty = x
            .iter()
            .zip(means)
            .fold(DVector::zeros(p), |acc, (v, m)| acc + v * m[j]);
        theta[j] = &inv * xty;
        design[j] = x;
        normal_inverse[j] = inv;
    }
    Ok(TemperatureFit {
        design,
        normal_inverse,
        theta,
        inflation,
    })
}

/// The temperature coefficients on the full calibration's segments of `steady`, with its
/// field degree and g-sensitivity regressors; `None` where the scenario has no profile.
pub fn estimate_temperature(
    scenario: &Scenario,
    rate_hz: f64,
    cal: &super::calibration::Calibration,
    steady: &SensorData,
) -> Option<Result<TemperatureEstimate, String>> {
    let profile = scenario.temperature.as_ref()?;
    let segs: Vec<&SegmentStats> = cal
        .used
        .iter()
        .filter_map(|&i| steady.segments.get(i))
        .collect();
    let delta_k: Option<Vec<f64>> = segs
        .iter()
        .map(|s| window_delta_k(scenario, profile, s.segment, rate_hz))
        .collect();
    let Some(delta_k) = delta_k else {
        return Some(Err("a calibrated segment is not in the scenario".into()));
    };
    let truths: Vec<Vector3<f64>> = segs.iter().map(|s| s.mean_true).collect();
    let means: Vec<Vector3<f64>> = segs.iter().map(|s| s.mean_meas).collect();
    let degree = cal.bias_field.as_ref().map_or(0, |f| f.degree);
    Some(
        temperature_fit(
            &truths,
            cal.accel_regressors.as_deref(),
            &means,
            degree,
            &delta_k,
        )
        .map(|f| temperature_estimate(&f, &delta_k)),
    )
}

/// Half-step of the central difference of a window's mean commanded rate in time, ns.
pub const RATE_SLOPE_STEP_NS: i64 = 1_000_000;

/// The gyroscope's time offset from the segments whose window holds a rate change.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimeOffsetEstimate {
    /// The segments used (rotations whose window holds part of a spin-up or spin-down).
    pub segments: Vec<u64>,
    /// Per segment, `d/dtau` of the window's mean commanded rate at a time shift `tau`,
    /// in A, deg/s per second: `(omega(end) - omega(start)) / T` of the window.
    pub rate_slope_a_dps_per_s: Vec<[f64; 3]>,
    /// The offset, ns: the sample stamped t reads the motion at t plus it (an output
    /// low-pass filter's lag reads as a negative offset).
    pub offset_ns: f64,
    /// The used segments' statistics (not written: the report's per-segment table has
    /// the steady ones; validation predicts these).
    #[serde(skip)]
    pub stats: Vec<SegmentStats>,
    /// The accelerometer's mean true input per used segment (the g-sensitivity's
    /// regressor), where the calibration has one.
    #[serde(skip)]
    pub accel_a: Option<Vec<Vector3<f64>>>,
}

/// The mean over segment `index`'s window samples of the commanded angular rate in A at
/// `t + tau_ns` (the next segment's past the end, as the generator takes it), deg/s;
/// `None` for a segment the scenario does not have or an empty window.
pub fn window_mean_rate(
    scenario: &Scenario,
    index: u64,
    rate_hz: f64,
    tau_ns: i64,
) -> Option<Vector3<f64>> {
    let bounds = scenario.arm.boundaries_ns();
    window_mean_rate_in(scenario, &bounds, index, rate_hz, tau_ns)
}

/// [`window_mean_rate`] with the scenario's segment boundaries given (callers that
/// evaluate several shifts compute them once).
fn window_mean_rate_in(
    scenario: &Scenario,
    bounds: &[i64],
    index: u64,
    rate_hz: f64,
    tau_ns: i64,
) -> Option<Vector3<f64>> {
    let i = usize::try_from(index).ok()?;
    let seg = scenario.arm.segments.get(i)?;
    let (a0, a1) = (bounds[i] + seg.acquire_ns[0], bounds[i] + seg.acquire_ns[1]);
    let mut k = ((a0 as f64 * rate_hz / 1e9).floor() as u64).saturating_sub(1);
    while crate::time::sample_time_ns(k, rate_hz) < a0 {
        k += 1;
    }
    // The rate of the segment last asked for (the window's own, or a neighbour's at
    // its ends): the same bits as `arm::commanded(..).omega_a_dps`, without the pose.
    let mut rate_of = (i, crate::arm::RateCommand::new(seg));
    let (mut n, mut sum) = (0.0, Vector3::zeros());
    loop {
        let t = crate::time::sample_time_ns(k, rate_hz);
        if t >= a1 {
            break;
        }
        let tp = t + tau_ns;
        let j = crate::sensor::physics::segment_at(bounds, tp, i);
        if rate_of.0 != j {
            rate_of = (j, crate::arm::RateCommand::new(&scenario.arm.segments[j]));
        }
        let tau_s = (tp - bounds[j]) as f64 * 1e-9;
        sum += rate_of.1.at(tau_s).v;
        n += 1.0;
        k += 1;
    }
    (n > 0.0).then(|| sum / n)
}

/// `d/dtau` at 0 of [`window_mean_rate`] (central difference), deg/s per second.
pub fn window_rate_slope(scenario: &Scenario, index: u64, rate_hz: f64) -> Option<Vector3<f64>> {
    let h = RATE_SLOPE_STEP_NS;
    let bounds = scenario.arm.boundaries_ns();
    let up = window_mean_rate_in(scenario, &bounds, index, rate_hz, h)?;
    let down = window_mean_rate_in(scenario, &bounds, index, rate_hz, -h)?;
    Some((up - down) / (2.0 * h as f64 * 1e-9))
}

/// `d^2/dtau^2` at 0 of [`window_mean_rate`], deg/s per second^2.
pub fn window_rate_curvature(
    scenario: &Scenario,
    index: u64,
    rate_hz: f64,
) -> Option<Vector3<f64>> {
    let h = RATE_SLOPE_STEP_NS;
    let bounds = scenario.arm.boundaries_ns();
    let up = window_mean_rate_in(scenario, &bounds, index, rate_hz, h)?;
    let mid = window_mean_rate_in(scenario, &bounds, index, rate_hz, 0)?;
    let down = window_mean_rate_in(scenario, &bounds, index, rate_hz, -h)?;
    Some((up - 2.0 * mid + down) / (h as f64 * 1e-9).powi(2))
}

/// The offset's least squares over segments: `r_i = mean_i - model(t_i, a_i)` against
/// `M g_i` (`g_i` the window's rate slope), `delta = sum (M g_i) . r_i / sum |M g_i|^2`,
/// seconds, and the weights `w_i = M g_i / sum |M g_i|^2` (delta = sum w_i . r_i);
/// `None` when every slope is zero.
pub fn time_offset_fit(
    model: &super::calibration::AffineModel,
    truths: &[Vector3<f64>],
    accel_a: Option<&[Vector3<f64>]>,
    means: &[Vector3<f64>],
    slopes: &[Vector3<f64>],
) -> Option<(f64, Vec<Vector3<f64>>)> {
    let dirs: Vec<Vector3<f64>> = slopes.iter().map(|g| model.m * g).collect();
    let ss: f64 = dirs.iter().map(|d| d.norm_squared()).sum();
    if ss.is_nan() || ss <= 0.0 {
        return None;
    }
    let w: Vec<Vector3<f64>> = dirs.iter().map(|d| d / ss).collect();
    let delta = (0..truths.len())
        .map(|i| {
            let r = means[i] - model.at(&truths[i], accel_a.map(|a| &a[i]));
            w[i].dot(&r)
        })
        .sum();
    Some((delta, w))
}

/// The gyroscope's time offset on `data` (every segment, steady or not) with its full
/// calibration; `accel` the accelerometer on the same arm (the g-sensitivity's regressor).
///
/// # Errors
/// Why not: no rotation's window holds a rate change.
pub fn estimate_time_offset(
    scenario: &Scenario,
    rate_hz: f64,
    cal: &super::calibration::Calibration,
    data: &SensorData,
    accel: Option<&SensorData>,
) -> Result<TimeOffsetEstimate, String> {
    let mut used = Vec::new();
    let mut slopes = Vec::new();
    for s in &data.segments {
        let rotation = scenario
            .arm
            .segments
            .get(s.segment as usize)
            .is_some_and(|g| matches!(g.motion, crate::scenario::Motion::Rotation { .. }));
        if !rotation {
            continue;
        }
        if let Some(g) = window_rate_slope(scenario, s.segment, rate_hz).filter(|g| g.norm() > 0.0)
        {
            used.push(s.clone());
            slopes.push(g);
        }
    }
    let none = || {
        "no rotation's acquisition window holds part of a spin-up or spin-down: at a constant rate (and at rest) an offset in time reads the same motion".to_string()
    };
    if used.is_empty() {
        return Err(none());
    }
    let accel_a = match (&cal.affine.g_a, accel) {
        (Some(_), Some(a)) => Some(super::benchmark::accel_means(&used, a).ok_or(
            "the accelerometer has no mean for a ramp segment (the g-sensitivity's regressor)",
        )?),
        _ => None,
    };
    let truths: Vec<Vector3<f64>> = used.iter().map(|s| s.mean_true).collect();
    let means: Vec<Vector3<f64>> = used.iter().map(|s| s.mean_meas).collect();
    let (delta_s, _) = time_offset_fit(&cal.affine, &truths, accel_a.as_deref(), &means, &slopes)
        .ok_or_else(none)?;
    Ok(TimeOffsetEstimate {
        segments: used.iter().map(|s| s.segment).collect(),
        rate_slope_a_dps_per_s: slopes.iter().map(|g| (*g).into()).collect(),
        offset_ns: delta_s * 1e9,
        stats: used,
        accel_a,
    })
}

/// The temperature estimate of a fit.
pub fn temperature_estimate(fit: &TemperatureFit, delta_k: &[f64]) -> TemperatureEstimate {
    let lo = delta_k.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = delta_k.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    TemperatureEstimate {
        segments: delta_k.len(),
        delta_k_range: [lo, hi],
        bias_per_k: std::array::from_fn(|j| fit.coefficients(j).0),
        scale_per_k: std::array::from_fn(|j| fit.coefficients(j).1),
        inflation: fit.inflation,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_whole_period_grid_gives_the_bits_of_the_pass_over_the_grid() {
        for rate in [
            1.0,
            100.0,
            200.0,
            1000.0,
            1e9,
            56.0,
            333.0,
            1000.0 / 7.0,
            0.5,
        ] {
            for count in [1u64, 2, 3, 1000, 123_457] {
                let mut grid = StampStats::default();
                for k in 0..count + 2 {
                    grid.push(crate::time::sample_time_ns(k, rate));
                }
                let (mean, m2) = nominal_grid_stats(count, rate);
                assert_eq!(
                    (mean.to_bits(), m2.to_bits()),
                    (grid.mean_ns.to_bits(), grid.m2_ns2.to_bits()),
                    "{rate} Hz, {count}"
                );
            }
        }
    }

    #[test]
    fn jitter_of_the_nominal_grid_is_exactly_zero_and_of_alternating_offsets_is_their_size() {
        for rate in [100.0, 333.0, 1000.0 / 7.0] {
            let mut s = StampStats::default();
            for k in 0..1000 {
                s.push(crate::time::sample_time_ns(k, rate));
            }
            let j = jitter(&s, rate).unwrap();
            assert_eq!((j.samples, j.rms_ns, j.mean_ns), (998, 0.0, 0.0), "{rate}");
        }
        // +-7 ns alternating: differences +-14 about the period, Var(d) = 196 = 2 * 7^2 * 2;
        // independent jitter of std 7 would give 2 * 49: this estimator reads it as 7 sqrt(2).
        let mut s = StampStats::default();
        for k in 0..1001u64 {
            s.push(crate::time::sample_time_ns(k, 100.0) + if k % 2 == 0 { 7 } else { -7 });
        }
        let j = jitter(&s, 100.0).unwrap();
        assert!((j.rms_ns - 7.0 * 2f64.sqrt()).abs() < 0.02, "{}", j.rms_ns);
        assert!(jitter(&StampStats::default(), 100.0).is_none());
    }

    #[test]
    fn lag1_autocorrelation_of_a_one_pole_filter_is_near_its_pole() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, StandardNormal};
        let mut r = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let p = 0.6;
        let mut y = 0.0;
        let samples: Vec<[f64; 3]> = (0..200_000)
            .map(|_| {
                let x: f64 = StandardNormal.sample(&mut r);
                y = p * y + (1.0 - p) * x;
                [y, 1.0, x]
            })
            .collect();
        let est = lowpass(&LongRecord {
            segment: 0,
            first_row: 0,
            samples,
        })
        .unwrap();
        let [a, b, c] = est.lag1_autocorrelation;
        // Block-mean removal lowers it by about (1 + p) / (1 - p) / block = 0.04.
        assert!((a.unwrap() - p).abs() < 0.05, "{a:?}");
        assert_eq!(b, None);
        assert!(c.unwrap().abs() < 0.02);
    }

    #[test]
    fn the_slope_on_omega_squared_is_exact_on_exact_means() {
        let x = [0.0, 1.0, 4.0];
        let y: Vec<Vector3<f64>> = x
            .iter()
            .map(|v| Vector3::new(1.0 + 2.0 * v, -v, 3.0))
            .collect();
        let s = ls_slope(&x, &y).unwrap();
        assert!((s - Vector3::new(2.0, -1.0, 0.0)).amax() < 1e-15);
        assert!(ls_slope(&[2.0, 2.0], &y[..2]).is_none());
    }
    /// A noise-free static grid over the sphere with an affine model, a temperature term
    /// and per-segment temperature offsets `dt`.
    fn temperature_grid(
        dt: impl Fn(usize) -> f64,
    ) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>, Vec<f64>) {
        let m = nalgebra::Matrix3::new(1.002, 0.01, -0.02, 0.0, 0.998, 0.015, 0.0, 0.0, 1.001);
        let b = Vector3::new(0.02, -0.01, 0.005);
        let (kb, ks) = ([3e-4, -2e-4, 4e-4], [5e-5, -3e-5, 4e-5]);
        let (mut truths, mut means, mut dts) = (Vec::new(), Vec::new(), Vec::new());
        for i in 0..60 {
            let (phi, theta) = (-1.3 + 2.6 * (i / 10) as f64 / 5.0, (i % 10) as f64 * 0.6);
            let t = Vector3::new(phi.cos() * theta.cos(), phi.cos() * theta.sin(), phi.sin());
            let d = dt(i);
            let x = m * t;
            let y = x + b + Vector3::from_fn(|j, _| d * (kb[j] + ks[j] * x[j]));
            truths.push(t);
            means.push(y);
            dts.push(d);
        }
        (truths, means, dts)
    }

    #[test]
    fn the_joint_temperature_fit_recovers_the_coefficients_on_a_cycling_profile() {
        // A cycle of 7 segments, out of step with the grid's rows of 10.
        let (truths, means, dt) =
            temperature_grid(|i| 10.0 * (2.0 * std::f64::consts::PI * i as f64 / 7.0).sin());
        let fit = temperature_fit(&truths, None, &means, 0, &dt).unwrap();
        let ks = [5e-5, -3e-5, 4e-5];
        for (j, kb) in [3e-4, -2e-4, 4e-4].into_iter().enumerate() {
            let (b, s) = fit.coefficients(j);
            // The bias coefficient exactly; the scale one up to the factor 1 + s_j between
            // the grid's (M t)_j and the fit's (T R_SA t)_j (s_j a few 1e-3 here).
            assert!((b - kb).abs() < 1e-9, "axis {j}: {b}");
            assert!((s / ks[j] - 1.0).abs() < 0.01, "axis {j}: {s}");
            assert!(
                fit.inflation[j].iter().all(|v| *v >= 1.0 && *v < 10.0),
                "{:?}",
                fit.inflation
            );
        }
    }

    #[test]
    fn a_constant_or_confounded_temperature_is_refused_with_the_reason() {
        let (truths, means, dt) = temperature_grid(|_| 5.0);
        let why = temperature_fit(&truths, None, &means, 0, &dt).unwrap_err();
        assert!(why.contains("constant"), "{why}");
        // dT equal to the z input: the bias regressor is M's third column.
        let (truths, means, _) = temperature_grid(|_| 0.0);
        let dt: Vec<f64> = truths.iter().map(|t| t.z).collect();
        let why = temperature_fit(&truths, None, &means, 0, &dt).unwrap_err();
        assert!(
            why.contains("combination") || why.contains("inflation"),
            "{why}"
        );
    }

    #[test]
    fn the_time_offset_fit_is_exact_on_exact_residuals_and_none_without_a_slope() {
        let model = crate::estimate::calibration::AffineModel {
            m: nalgebra::Matrix3::new(1.01, 0.0, 0.0, 0.02, 0.99, 0.0, -0.01, 0.03, 1.0),
            b: Vector3::new(0.3, -0.2, 0.1),
            g_a: None,
        };
        let slopes = [
            Vector3::new(-57.7, -57.7, -57.7),
            Vector3::new(57.7, 57.7, -57.7),
        ];
        let truths = [
            Vector3::new(40.0, 40.0, 40.0),
            Vector3::new(-40.0, -40.0, 40.0),
        ];
        let delta = 2.5e-3;
        let means: Vec<Vector3<f64>> = truths
            .iter()
            .zip(&slopes)
            .map(|(t, g)| model.at(t, None) + model.m * g * delta)
            .collect();
        let (d, w) = time_offset_fit(&model, &truths, None, &means, &slopes).unwrap();
        assert!((d - delta).abs() < 1e-15, "{d}");
        assert_eq!(w.len(), 2);
        assert!(time_offset_fit(&model, &truths, None, &means, &[Vector3::zeros(); 2]).is_none());
    }
}
