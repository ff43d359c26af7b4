//! The device benchmarked against a reference IMU rigidly attached to it, instead of
//! against the commanded poses of an arm (the thesis' Chapter 4 future work, issue 21):
//!
//! 1. the time offset between the two streams: the lag of the reference's angular-rate
//!    magnitude behind the device's, by cross-correlation to a fraction of a sample
//!    ([`super::xcorr::subsample_lag`]; the magnitude does not depend on the unknown
//!    rotation between the two);
//! 2. the rotation between the two sensors' frames: Horn on the static holds' mean
//!    specific forces (accelerometers) and on the paired rates during the motion
//!    (gyroscopes, the reference shifted by the offset of step 1);
//! 3. the thesis' benchmark per hold with the reference's reading, rotated into the
//!    device's frame, as the truth: the bias per pose, its mean and RMS after mean removal
//!    (Eq. 3.2, Tables 3.2 and 3.4), the angle between the two gravity directions per pose,
//!    and the noise of the device-minus-reference difference within the holds (Eq. 3.1;
//!    the difference cancels the hand's tremor, which both sensors see).
//!
//! Conventions: the estimated rotation `R_{R<-D}` takes the device sensor's vectors into
//! the reference sensor's frame (reported as a rotation vector, degrees: with both
//! sensors' own misalignments zero it is the scenario's `reference.rotation_deg`). The
//! estimated offset is such that the reference's sample stamped `t` pairs with the
//! device's instant `t + offset` (the scenario's `reference.time_offset_ns` convention).
//! Holds are given as windows of device time, ns.

use super::horn::horn;
use super::stats::{bias_summary, pooled_noise_std};
use super::xcorr::subsample_lag;
use crate::dataset::series::Series;
use crate::frames::quat_to_wxyz;
use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;

/// The time offset between the two streams.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TimeOffset {
    /// The reference's sample stamped `t` measures the device's instant `t + offset_ns`.
    pub offset_ns: f64,
    /// The same in device samples.
    pub offset_samples: f64,
    /// The correlation at the integer peak.
    pub peak_correlation: f64,
}

/// Which readings gave a rotation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RotationFrom {
    /// The holds' mean specific forces (accelerometers).
    StaticMeans,
    /// The paired rates over the whole record (gyroscopes).
    Rates,
}

/// One hold, device against reference.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PoseVsReference {
    /// The hold's window, device time, ns.
    pub window_ns: [i64; 2],
    /// Device samples averaged.
    pub device_count: usize,
    /// Reference samples averaged.
    pub reference_count: usize,
    /// The device's mean reading, in its frame.
    pub device_mean: [f64; 3],
    /// The reference's mean reading, in its frame.
    pub reference_mean: [f64; 3],
    /// `device_mean - R^T reference_mean`: the device's bias at this pose against the
    /// reference (Eq. 3.2 with the reference as the truth).
    pub bias: [f64; 3],
    /// The angle between `device_mean` and `R^T reference_mean`, degrees.
    pub orientation_error_deg: f64,
}

/// One sensor of the device against the same sensor of the reference.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensorVsReference {
    /// What the rotation was estimated from.
    pub rotation_from: RotationFrom,
    /// `R_{R<-D}` as `[w, x, y, z]`.
    pub rotation_wxyz: [f64; 4],
    /// `R_{R<-D}` as a rotation vector, degrees.
    pub rotation_deg: [f64; 3],
    /// Readings paired in the rotation's Horn solve.
    pub pairs: usize,
    /// Per hold.
    pub poses: Vec<PoseVsReference>,
    /// Mean over the holds of the bias per pose.
    pub bias_mean: [f64; 3],
    /// RMS over the holds of the bias per pose after its mean is removed.
    pub bias_rms_after_mean_removal: [f64; 3],
    /// RMS over the holds of the orientation error, degrees.
    pub orientation_error_rms_deg: f64,
    /// Std of `device - R^T reference` about each hold's mean, pooled over the holds
    /// (the reference interpolated at the device's instants).
    pub difference_noise_std: [f64; 3],
    /// Holds left out because a reading of either sensor in them sits at its converter's
    /// rail (a saturated reading is the range, not the motion). Omitted when none.
    #[serde(skip_serializing_if = "is_zero")]
    pub saturated_holds: usize,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// The converters' rails `[lowest, highest]` output of each series, where known (from the
/// truth of a synthetic dataset; an imported recording states no range): a reading at or
/// beyond one on any axis is saturated.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Rails {
    /// The device's `(accelerometer, gyroscope)`.
    pub device: [Option<[f64; 2]>; 2],
    /// The reference's `(accelerometer, gyroscope)`.
    pub reference: [Option<[f64; 2]>; 2],
}

impl Rails {
    /// The rails `[-range, range - lsb]` of a converter of full scale `range` and step `lsb`.
    pub fn of(range: f64, lsb: f64) -> [f64; 2] {
        [-range, range - lsb]
    }
}

/// True if a reading sits at (or beyond) a rail on some axis.
fn at_rail(m: &[f64; 3], rails: Option<[f64; 2]>) -> bool {
    rails.is_some_and(|[lo, hi]| m.iter().any(|v| *v <= lo || *v >= hi))
}

/// True if some reading of `s` stamped in `[a, b)` (after `offset_ns`) is at a rail.
fn window_at_rail(s: &Series, w: [i64; 2], offset_ns: f64, rails: Option<[f64; 2]>) -> bool {
    rails.is_some()
        && s.t_ns.iter().zip(&s.meas).any(|(t, m)| {
            let dev_t = *t as f64 + offset_ns;
            dev_t >= w[0] as f64 && dev_t < w[1] as f64 && at_rail(m, rails)
        })
}

/// The whole comparison.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct ReferenceBenchmark {
    /// The offset between the streams (from the gyroscopes).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_offset: Option<TimeOffset>,
    /// The accelerometers.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accelerometer: Option<SensorVsReference>,
    /// The gyroscopes.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gyroscope: Option<SensorVsReference>,
    /// The lever arm between the two accelerometers, from the hand's moves.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lever_arm: Option<LeverArm>,
    /// Why a part could not be estimated.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub not_estimated: Vec<String>,
}

impl ReferenceBenchmark {
    /// The comparison of sensor `kind`, if made.
    pub fn side(&self, kind: crate::scenario::SensorKind) -> Option<&SensorVsReference> {
        match kind {
            crate::scenario::SensorKind::Accelerometer => self.accelerometer.as_ref(),
            crate::scenario::SensorKind::Gyroscope => self.gyroscope.as_ref(),
        }
    }
}

/// The reference's reading at device instant `t_dev_ns` (its stamp `t_dev_ns -
/// offset_ns`), linearly interpolated; `None` outside its record.
pub fn reference_at(reference: &Series, t_dev_ns: f64, offset_ns: f64) -> Option<Vector3<f64>> {
    let s = t_dev_ns - offset_ns;
    let t = &reference.t_ns;
    if t.is_empty() || s < t[0] as f64 || s > t[t.len() - 1] as f64 {
        return None;
    }
    let j = t.partition_point(|&x| (x as f64) <= s);
    if j == 0 {
        return Some(Vector3::from(reference.meas[0]));
    }
    if j >= t.len() {
        return Some(Vector3::from(reference.meas[t.len() - 1]));
    }
    let (t0, t1) = (t[j - 1] as f64, t[j] as f64);
    let f = (s - t0) / (t1 - t0);
    let (a, b) = (
        Vector3::from(reference.meas[j - 1]),
        Vector3::from(reference.meas[j]),
    );
    Some(a + (b - a) * f)
}

/// The lag of the reference behind the device from their rates' magnitudes, searched
/// over `+-max_offset_ns`. `device_rate_hz` is the device gyroscope's rate (its stamps
/// are taken as that uniform grid; the reference is interpolated onto them).
pub fn time_offset(
    device: &Series,
    reference: &Series,
    device_rate_hz: f64,
    max_offset_ns: f64,
) -> Option<TimeOffset> {
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for (t, m) in device.t_ns.iter().zip(&device.meas) {
        if let Some(r) = reference_at(reference, *t as f64, 0.0) {
            a.push(Vector3::from(*m).norm());
            b.push(r.norm());
        }
    }
    let period_ns = 1e9 / device_rate_hz;
    let max_lag = (max_offset_ns / period_ns).ceil() as usize + 2;
    let lag = subsample_lag(&a, &b, max_lag)?;
    // b_k = a_(k - L): the reference stamped t reads the device's instant t - L T.
    Some(TimeOffset {
        offset_ns: -lag.lag_samples * period_ns,
        offset_samples: -lag.lag_samples,
        peak_correlation: lag.peak_correlation,
    })
}

/// The rotation vector of `q`, degrees.
pub fn rotation_vector_deg(q: &UnitQuaternion<f64>) -> [f64; 3] {
    q.scaled_axis().map(f64::to_degrees).into()
}

fn window_mean(s: &Series, w: [i64; 2], offset_ns: f64) -> Option<(Vector3<f64>, usize)> {
    let mut sum = Vector3::zeros();
    let mut n = 0usize;
    for (t, m) in s.t_ns.iter().zip(&s.meas) {
        let dev_t = *t as f64 + offset_ns;
        if dev_t >= w[0] as f64 && dev_t < w[1] as f64 {
            sum += Vector3::from(*m);
            n += 1;
        }
    }
    (n > 0).then(|| (sum / n as f64, n))
}

/// One sensor against the reference: `windows` the holds (device time), `offset_ns` the
/// streams' offset, `from` how to estimate the rotation.
///
/// `rails` are the `(device, reference)` converters' rails: a hold with a saturated
/// reading of either is left out (and counted); a saturated rate pair makes the rates'
/// rotation undetermined.
///
/// # Errors
/// Why it cannot be estimated: fewer than two unsaturated holds with samples of both,
/// a saturated rate, or Horn's rotation undetermined.
pub fn against_reference(
    device: &Series,
    reference: &Series,
    windows: &[[i64; 2]],
    offset_ns: f64,
    from: RotationFrom,
    rails: [Option<[f64; 2]>; 2],
) -> Result<SensorVsReference, String> {
    let mut holds = Vec::new();
    let mut saturated_holds = 0;
    for w in windows {
        if window_at_rail(device, *w, 0.0, rails[0])
            || window_at_rail(reference, *w, offset_ns, rails[1])
        {
            saturated_holds += 1;
            continue;
        }
        if let (Some(d), Some(r)) = (
            window_mean(device, *w, 0.0),
            window_mean(reference, *w, offset_ns),
        ) {
            holds.push((*w, d, r));
        }
    }
    if holds.len() < 2 {
        return Err(format!(
            "{} hold(s) with samples of both sensors below their rails ({saturated_holds} of {} saturated: a reading at a converter's rail is its range, not the motion): need 2",
            holds.len(),
            windows.len()
        ));
    }
    if from == RotationFrom::Rates {
        let saturated = device.meas.iter().filter(|m| at_rail(m, rails[0])).count()
            + reference
                .meas
                .iter()
                .filter(|m| at_rail(m, rails[1]))
                .count();
        if saturated > 0 {
            return Err(format!(
                "{saturated} rate reading(s) at a converter's rail: the rates' rotation pairs every sample of the motion, and a saturated rate is the range, not the motion"
            ));
        }
    }
    let (dev, refs): (Vec<Vector3<f64>>, Vec<Vector3<f64>>) = match from {
        RotationFrom::StaticMeans => holds.iter().map(|(_, d, r)| (d.0, r.0)).unzip(),
        RotationFrom::Rates => device
            .t_ns
            .iter()
            .zip(&device.meas)
            .filter_map(|(t, m)| {
                reference_at(reference, *t as f64, offset_ns).map(|r| (Vector3::from(*m), r))
            })
            .unzip(),
    };
    // Horn's R minimises |meas - R truth|: the reference as `meas` gives R_{R<-D}.
    let q = horn(&dev, &refs).map_err(|e| format!("rotation: {e}"))?;
    let rt = q.inverse();
    let poses: Vec<PoseVsReference> = holds
        .iter()
        .map(|(w, d, r)| {
            let r_in_d = rt * r.0;
            let bias = d.0 - r_in_d;
            PoseVsReference {
                window_ns: *w,
                device_count: d.1,
                reference_count: r.1,
                device_mean: d.0.into(),
                reference_mean: r.0.into(),
                bias: bias.into(),
                orientation_error_deg: d.0.angle(&r_in_d).to_degrees(),
            }
        })
        .collect();
    let k = poses.len() as f64;
    let biases: Vec<Vector3<f64>> = poses.iter().map(|p| Vector3::from(p.bias)).collect();
    let summary = bias_summary(&biases);
    let orientation_rms = (poses
        .iter()
        .map(|p| p.orientation_error_deg.powi(2))
        .sum::<f64>()
        / k)
        .sqrt();
    Ok(SensorVsReference {
        rotation_from: from,
        rotation_wxyz: quat_to_wxyz(&q),
        rotation_deg: rotation_vector_deg(&q),
        pairs: dev.len(),
        difference_noise_std: difference_noise(device, reference, windows, offset_ns, &rt),
        poses,
        saturated_holds,
        bias_mean: summary.map_or([f64::NAN; 3], |b| b.mean.into()),
        bias_rms_after_mean_removal: summary.map_or([f64::NAN; 3], |b| b.rms_mean_removed.into()),
        orientation_error_rms_deg: orientation_rms,
    })
}

/// Pooled std of `device - R^T reference(t)` about each hold's mean (divides by N).
fn difference_noise(
    device: &Series,
    reference: &Series,
    windows: &[[i64; 2]],
    offset_ns: f64,
    rt: &UnitQuaternion<f64>,
) -> [f64; 3] {
    let holds: Vec<Vec<Vector3<f64>>> = windows
        .iter()
        .map(|w| {
            device
                .t_ns
                .iter()
                .zip(&device.meas)
                .filter(|(t, _)| **t >= w[0] && **t < w[1])
                .filter_map(|(t, m)| {
                    reference_at(reference, *t as f64, offset_ns)
                        .map(|r| Vector3::from(*m) - rt * r)
                })
                .collect()
        })
        .collect();
    pooled_noise_std(&holds).map_or([f64::NAN; 3], Into::into)
}

/// What is left off each end of a hold, ns: the end of the move before and the start of
/// the move after (both at rest at their ends, so half a second is far past them).
pub const HOLD_MARGIN_NS: i64 = 500_000_000;

/// The holds of a scenario's trajectory as windows of device time, `margin_ns` off each
/// end (holds shorter than two margins are skipped).
pub fn hold_windows(arm: &crate::scenario::ArmSpec, margin_ns: i64) -> Vec<[i64; 2]> {
    let bounds = arm.boundaries_ns();
    arm.segments
        .iter()
        .enumerate()
        .filter(|(_, s)| matches!(s.motion, crate::scenario::Motion::Hold(_)))
        .map(|(i, _)| [bounds[i] + margin_ns, bounds[i + 1] - margin_ns])
        .filter(|w| w[1] > w[0])
        .collect()
}

/// The largest offset searched: the scenario's bound on the pose's offset plus a
/// sensor's own `time_offset_ms` bound (1 s each).
pub const MAX_SEARCHED_OFFSET_NS: f64 = crate::scenario::validate::MAX_REFERENCE_LAG_NS;

/// The whole comparison: the offset from the gyroscopes (zero without them), then each
/// sensor present in both IMUs, then the lever arm between the accelerometers (with the
/// reference's gyroscope; `gravity_mps2` converts its acceleration into g). `device` and
/// `reference` hold `(accelerometer, gyroscope)`.
pub fn benchmark(
    device: (Option<&Series>, Option<&Series>),
    reference: (Option<&Series>, Option<&Series>),
    windows: &[[i64; 2]],
    device_gyro_rate_hz: Option<f64>,
    rails: &Rails,
    gravity_mps2: f64,
) -> ReferenceBenchmark {
    let mut out = ReferenceBenchmark::default();
    if let (Some(d), Some(r), Some(rate)) = (device.1, reference.1, device_gyro_rate_hz) {
        let saturated = d.meas.iter().any(|m| at_rail(m, rails.device[1]))
            || r.meas.iter().any(|m| at_rail(m, rails.reference[1]));
        out.time_offset = if saturated {
            None
        } else {
            time_offset(d, r, rate, MAX_SEARCHED_OFFSET_NS)
        };
        if saturated {
            out.not_estimated.push(
                "time offset: a gyroscope reads at its converter's rail (saturated rates are the range, not the motion); the offset is taken as zero".into(),
            );
        } else if out.time_offset.is_none() {
            out.not_estimated.push(
                "time offset: the rates' magnitudes do not correlate (no motion, or the peak lies beyond the search range)".into(),
            );
        }
    } else if let Some(side) = match (device.1, reference.1) {
        (None, _) => Some("the device"),
        (_, None) => Some("the reference"),
        _ => None,
    } {
        // Said, not silent: the holds below are then compared at an offset of 0.
        out.not_estimated.push(format!(
            "time offset: taken as 0: it is estimated from both IMUs' gyroscope rates, and {side} has no gyroscope"
        ));
    }
    let offset = out.time_offset.map_or(0.0, |o| o.offset_ns);
    for (dev, re, from, slot, name, i) in [
        (
            device.0,
            reference.0,
            RotationFrom::StaticMeans,
            &mut out.accelerometer,
            "accelerometer",
            0,
        ),
        (
            device.1,
            reference.1,
            RotationFrom::Rates,
            &mut out.gyroscope,
            "gyroscope",
            1,
        ),
    ] {
        if let (Some(d), Some(r)) = (dev, re) {
            match against_reference(
                d,
                r,
                windows,
                offset,
                from,
                [rails.device[i], rails.reference[i]],
            ) {
                Ok(v) => *slot = Some(v),
                Err(why) => out.not_estimated.push(format!("{name}: {why}")),
            }
        }
    }
    if let (Some(d), Some(r)) = (device.0, reference.0) {
        let fit = match (reference.1, out.accelerometer.as_ref()) {
            (None, _) => Err(
                "the reference has no gyroscope: the moves' angular rate and acceleration come from it".to_string(),
            ),
            (_, None) => Err(
                "it needs the accelerometers' rotation from the holds, which was not estimated".to_string(),
            ),
            (Some(g), Some(acc)) => Ok((g, acc)),
        }
        .and_then(|(g, acc)| {
            let inputs = LeverArmInputs {
                device: d,
                reference: r,
                reference_gyro: g,
                offset_ns: offset,
                rotation_wxyz: acc.rotation_wxyz,
                gravity_mps2,
            };
            inputs.check_rails(rails)?;
            lever_arm(&inputs)
        });
        match fit {
            Ok(l) => out.lever_arm = Some(l),
            Err(why) => out.not_estimated.push(format!("{LEVER_ARM}: {why}")),
        }
    }
    out
}

/// How a reason of [`ReferenceBenchmark::not_estimated`] about the lever arm starts.
pub const LEVER_ARM: &str = "lever arm";

/// The lever arm between the two accelerometers from the hand's moves.
///
/// A rigid body: the reference's accelerometer sits at `r` from the device's, so in the
/// device's frame its specific force is the device's minus `(w' x r + w x (w x r)) / g`
/// (SPEC sign). With both sensors' affine errors, `y_D = P y_R + c + P K R r / g` where
/// `P` (3x3) and `c` take the reference's reading into the device's (its scale, cross-axis,
/// misalignment and bias against the reference), `K = [w']x + [w]x[w]x` from the
/// reference's gyroscope (`w'` its central difference), `R = R_(R<-D)` the accelerometers'
/// rotation from the holds (so `r` comes out in the device accelerometer's frame). One
/// more column `P y_R'` (`y_R'` the reference's central difference) takes up what is left
/// of the streams' offset (the gyroscopes' offset need not be the accelerometers').
/// Least squares over every sample of the record, holds and moves, for the 16 unknowns
/// jointly; `P` in the lever arm's and the offset's columns is the previous pass's
/// (the rotation first), two passes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LeverArm {
    /// The reference accelerometer's position relative to the device's, in the device
    /// accelerometer's frame, metres.
    pub lever_arm_m: [f64; 3],
    /// `P` by rows: the device's reading of the reference's (scale, cross-axis,
    /// misalignment against it).
    pub reading_matrix: [[f64; 3]; 3],
    /// `c`: the device's offset against the reference, in the accelerometer's unit.
    pub offset: [f64; 3],
    /// Its sd from the fit's residuals (per axis of the device, the sandwich of the
    /// residuals' variance), metres.
    pub residual_sd_m: [f64; 3],
    /// The residuals' RMS per device axis, in the accelerometer's unit.
    pub residual_rms: [f64; 3],
    /// The offset between the accelerometers the fit took up beyond the gyroscopes', ns.
    pub residual_offset_ns: f64,
    /// Device samples in the fit.
    pub samples: usize,
}

impl LeverArm {
    /// `P` as a matrix.
    pub fn reading_matrix(&self) -> nalgebra::Matrix3<f64> {
        nalgebra::Matrix3::from_fn(|i, j| self.reading_matrix[i][j])
    }
}

/// What the lever arm's fit reads.
#[derive(Debug, Clone, Copy)]
pub struct LeverArmInputs<'a> {
    /// The device's accelerometer.
    pub device: &'a Series,
    /// The reference's accelerometer.
    pub reference: &'a Series,
    /// The reference's gyroscope, deg/s.
    pub reference_gyro: &'a Series,
    /// The streams' offset (the reference stamped `t` reads the device's `t + offset`).
    pub offset_ns: f64,
    /// `R_(R<-D)` of the accelerometers, `[w, x, y, z]`.
    pub rotation_wxyz: [f64; 4],
    /// Converts the acceleration into g.
    pub gravity_mps2: f64,
}

/// The fit's unknowns: `P` by rows (9), `c` (3), `r` (3), the residual offset (1).
pub const LEVER_ARM_UNKNOWNS: usize = 16;
/// Where `r` starts among the unknowns.
pub const LEVER_ARM_R: usize = 12;
/// The residual offset's place among the unknowns.
pub const LEVER_ARM_OFFSET: usize = 15;

/// One row of the lever arm's least squares: device axis, regressors, observation.
#[derive(Debug, Clone, Copy)]
pub struct LeverArmRow {
    /// The device's axis (0..3) the row observes.
    pub axis: usize,
    /// The device sample's index in its series.
    pub sample: usize,
    /// The regressors.
    pub x: [f64; LEVER_ARM_UNKNOWNS],
    /// The device's reading on `axis`.
    pub y: f64,
}

impl LeverArmRow {
    /// The reference's central difference on the row's axis after `P` (unit per s, the
    /// residual offset's regressor), for the stamps' jitter.
    pub fn slope(&self) -> f64 {
        self.x[LEVER_ARM_OFFSET]
    }
}

impl LeverArmInputs<'_> {
    /// Refuses a record with a reading at a converter's rail (a saturated reading is the
    /// range, not the motion, and every sample of the record is in the fit).
    fn check_rails(&self, rails: &Rails) -> Result<(), String> {
        let count =
            |s: &Series, r: Option<[f64; 2]>| s.meas.iter().filter(|m| at_rail(m, r)).count();
        let n = count(self.device, rails.device[0])
            + count(self.reference, rails.reference[0])
            + count(self.reference_gyro, rails.reference[1]);
        if n > 0 {
            return Err(format!(
                "{n} reading(s) at a converter's rail: the fit takes every sample of the record, and a saturated reading is the range, not the motion"
            ));
        }
        Ok(())
    }

    /// `R_(R<-D)` as a matrix.
    fn rotation(&self) -> nalgebra::Matrix3<f64> {
        let [w, x, y, z] = self.rotation_wxyz;
        UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z))
            .to_rotation_matrix()
            .into_inner()
    }

    /// The rows of the fit with `P` = `p` in the lever arm's and the offset's columns.
    pub fn rows(&self, p: &nalgebra::Matrix3<f64>) -> Vec<LeverArmRow> {
        let d = self.device;
        if d.t_ns.len() < 3 {
            return Vec::new();
        }
        // The central differences' step: the device's mean sample period.
        let h_ns = (d.t_ns[d.t_ns.len() - 1] - d.t_ns[0]) as f64 / (d.t_ns.len() - 1) as f64;
        let h_s = h_ns * 1e-9;
        let rot = self.rotation();
        let mut rows = Vec::with_capacity(3 * d.t_ns.len());
        for (k, (t, m)) in d.t_ns.iter().zip(&d.meas).enumerate() {
            let t = *t as f64;
            let at = |s: &Series, dt: f64| reference_at(s, t + dt, self.offset_ns);
            let (Some(y), Some(y0), Some(y1), Some(w), Some(w0), Some(w1)) = (
                at(self.reference, 0.0),
                at(self.reference, -h_ns),
                at(self.reference, h_ns),
                at(self.reference_gyro, 0.0),
                at(self.reference_gyro, -h_ns),
                at(self.reference_gyro, h_ns),
            ) else {
                continue;
            };
            let slope = (y1 - y0) / (2.0 * h_s);
            let w_rad = w.map(f64::to_radians);
            let alpha = (w1 - w0).map(f64::to_radians) / (2.0 * h_s);
            let kmat = alpha.cross_matrix() + w_rad.cross_matrix() * w_rad.cross_matrix();
            let lever = p * kmat * rot / self.gravity_mps2;
            let offset = p * slope;
            for i in 0..3 {
                let mut x = [0.0; LEVER_ARM_UNKNOWNS];
                x[3 * i..3 * i + 3].copy_from_slice(y.as_slice());
                x[9 + i] = 1.0;
                for j in 0..3 {
                    x[LEVER_ARM_R + j] = lever[(i, j)];
                }
                x[LEVER_ARM_OFFSET] = offset[i];
                rows.push(LeverArmRow {
                    axis: i,
                    sample: k,
                    x,
                    y: m[i],
                });
            }
        }
        rows
    }
}

type Normal = nalgebra::SMatrix<f64, LEVER_ARM_UNKNOWNS, LEVER_ARM_UNKNOWNS>;
type Unknowns = nalgebra::SVector<f64, LEVER_ARM_UNKNOWNS>;

/// The normal matrix per device axis, `sum x x^T` over that axis' rows.
pub fn lever_arm_normals(rows: &[LeverArmRow]) -> [Normal; 3] {
    let mut a = [Normal::zeros(); 3];
    for row in rows {
        let x = Unknowns::from(row.x);
        a[row.axis] += x * x.transpose();
    }
    a
}

/// The inverse of the whole normal matrix, or why the motion does not identify the
/// unknowns: the lever arm's information (its Schur complement) must be well conditioned.
pub fn lever_arm_inverse(a: &[Normal; 3]) -> Result<Normal, String> {
    let whole = a[0] + a[1] + a[2];
    let inv = whole.try_inverse().ok_or_else(|| {
        "the motion does not identify the fit (singular normal equations: no rotation, or no change of orientation between the holds)".to_string()
    })?;
    let rr = inv
        .fixed_view::<3, 3>(LEVER_ARM_R, LEVER_ARM_R)
        .into_owned();
    let info = rr.try_inverse().map(|m| m.symmetric_eigenvalues());
    match info {
        Some(ev) if ev.min() > 1e-9 * ev.max().max(0.0) && ev.min() > 0.0 => Ok(inv),
        _ => Err(
            "the motion does not identify it: some direction of the lever arm has no information (no angular rate or acceleration off that direction)".into(),
        ),
    }
}

/// The lever arm between the two accelerometers ([`LeverArm`]).
///
/// # Errors
/// Fewer samples than unknowns, or the motion does not identify it.
pub fn lever_arm(inputs: &LeverArmInputs<'_>) -> Result<LeverArm, String> {
    let mut p = inputs.rotation().transpose();
    let mut solution = None;
    for _ in 0..2 {
        let rows = inputs.rows(&p);
        if rows.len() < 3 * LEVER_ARM_UNKNOWNS {
            return Err(format!(
                "{} device sample(s) paired with the reference: need {LEVER_ARM_UNKNOWNS}",
                rows.len() / 3
            ));
        }
        let a = lever_arm_normals(&rows);
        let inv = lever_arm_inverse(&a)?;
        let mut b = Unknowns::zeros();
        for row in &rows {
            b += Unknowns::from(row.x) * row.y;
        }
        let theta = inv * b;
        p = nalgebra::Matrix3::from_fn(|i, j| theta[3 * i + j]);
        solution = Some((rows, a, inv, theta));
    }
    let (rows, a, inv, theta) = solution.expect("two passes");
    // The residuals' variance per device axis, then the sandwich.
    let mut ss = [0.0; 3];
    let mut n = [0usize; 3];
    for row in &rows {
        let e = row.y - Unknowns::from(row.x).dot(&theta);
        ss[row.axis] += e * e;
        n[row.axis] += 1;
    }
    let dof = (rows.len() - LEVER_ARM_UNKNOWNS) as f64 / rows.len() as f64;
    let var: [f64; 3] = std::array::from_fn(|i| ss[i] / (n[i] as f64 * dof).max(1.0));
    let b = a[0] * var[0] + a[1] * var[1] + a[2] * var[2];
    let cov = inv * b * inv;
    Ok(LeverArm {
        lever_arm_m: std::array::from_fn(|j| theta[LEVER_ARM_R + j]),
        reading_matrix: std::array::from_fn(|i| std::array::from_fn(|j| theta[3 * i + j])),
        offset: std::array::from_fn(|i| theta[9 + i]),
        residual_sd_m: std::array::from_fn(|j| {
            cov[(LEVER_ARM_R + j, LEVER_ARM_R + j)].max(0.0).sqrt()
        }),
        residual_rms: std::array::from_fn(|i| (ss[i] / n[i].max(1) as f64).sqrt()),
        residual_offset_ns: theta[LEVER_ARM_OFFSET] * 1e9,
        samples: rows.len() / 3,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(rate: f64, n: usize, f: impl Fn(f64) -> [f64; 3]) -> Series {
        let mut s = Series::default();
        for k in 0..n {
            let t = (k as f64 * 1e9 / rate).round() as i64;
            s.push(t, f(t as f64 * 1e-9));
        }
        s
    }

    #[test]
    fn a_shifted_rotated_copy_gives_back_its_offset_and_rotation() {
        let rate = 100.0;
        let motion = |t: f64| {
            [
                60.0 * (1.3 * t).sin(),
                40.0 * (0.7 * t).cos(),
                30.0 * (2.1 * t).sin(),
            ]
        };
        let q = UnitQuaternion::from_scaled_axis(Vector3::new(0.1, -0.2, 0.3));
        let offset_ns = 3.4e6; // 0.34 samples
        let dev = series(rate, 3000, motion);
        let re = series(rate, 3000, |t| {
            (q * Vector3::from(motion(t + offset_ns * 1e-9))).into()
        });
        let o = time_offset(&dev, &re, rate, 1e8).expect("correlates");
        assert!((o.offset_ns - offset_ns).abs() < 0.05e7, "{o:?}");
        let v = against_reference(
            &dev,
            &re,
            &[[0, 10_000_000_000], [10_000_000_000, 20_000_000_000]],
            o.offset_ns,
            RotationFrom::Rates,
            [None, None],
        )
        .unwrap();
        let est =
            UnitQuaternion::from_scaled_axis(Vector3::from(v.rotation_deg).map(f64::to_radians));
        assert!(est.angle_to(&q) < 1e-3, "{:?}", v.rotation_deg);
        // Power: the wrong sign of the rotation is far off.
        assert!(est.angle_to(&q.inverse()) > 0.5);
    }

    /// The lever arm's fit on readings made by its own model (device = `P` reference +
    /// `c` + `P K R r / g`, `K` from the analytic rate and acceleration): it gives back
    /// `r` to the central differences' error (`(w h)^2 / 6` relative, 3e-5 here), and `P`,
    /// `c`; with no rotation, or a rotation about one axis only, it says the motion does
    /// not identify it.
    #[test]
    fn the_lever_arm_fit_gives_back_its_model_and_says_when_the_motion_cannot_identify_it() {
        let rate = 100.0;
        let n = 6000;
        let g = 9.80665;
        let r_true = Vector3::new(0.05, -0.02, 0.03);
        let p_true = nalgebra::Matrix3::new(
            1.003, 0.002, -0.001, -0.0015, 0.996, 0.0025, 0.001, -0.002, 1.002,
        );
        let c_true = Vector3::new(0.012, -0.02, 0.008);
        let rate_of = |t: f64, axes: [f64; 3]| {
            Vector3::new(
                axes[0] * 60.0 * (1.3 * t).sin(),
                axes[1] * 40.0 * (0.7 * t).cos(),
                axes[2] * 50.0 * (0.9 * t + 0.3).sin(),
            )
        };
        let accel_of = |t: f64, axes: [f64; 3]| {
            Vector3::new(
                axes[0] * 60.0 * 1.3 * (1.3 * t).cos(),
                -axes[1] * 40.0 * 0.7 * (0.7 * t).sin(),
                axes[2] * 50.0 * 0.9 * (0.9 * t + 0.3).cos(),
            )
        };
        let specific = |t: f64| Vector3::new((0.4 * t).sin(), (0.3 * t).cos(), 0.5 + 0.2 * t.sin());
        let fit = |axes: [f64; 3]| {
            let gyro = series(rate, n, |t| rate_of(t, axes).into());
            let re = series(rate, n, |t| specific(t).into());
            let dev = series(rate, n, |t| {
                let w = rate_of(t, axes).map(f64::to_radians);
                let a = accel_of(t, axes).map(f64::to_radians);
                let k = a.cross(&r_true) + w.cross(&w.cross(&r_true));
                (p_true * (specific(t) + k / g) + c_true).into()
            });
            lever_arm(&LeverArmInputs {
                device: &dev,
                reference: &re,
                reference_gyro: &gyro,
                offset_ns: 0.0,
                rotation_wxyz: [1.0, 0.0, 0.0, 0.0],
                gravity_mps2: g,
            })
        };
        let l = fit([1.0, 1.0, 1.0]).expect("identified");
        for j in 0..3 {
            assert!((l.lever_arm_m[j] - r_true[j]).abs() < 1e-5, "{l:?}");
            assert!((l.offset[j] - c_true[j]).abs() < 1e-6, "{l:?}");
        }
        assert!((l.reading_matrix() - p_true).abs().max() < 1e-6, "{l:?}");
        // Power: a fit that ignored the lever arm would be 5 cm off; a wrong sign of K
        // 10 cm.
        assert!((Vector3::from(l.lever_arm_m) - r_true).norm() < 1e-4 * r_true.norm());
        let none = fit([0.0, 0.0, 0.0]).unwrap_err();
        assert!(none.contains("does not identify"), "{none}");
        let about_z = fit([0.0, 0.0, 1.0]).unwrap_err();
        assert!(about_z.contains("does not identify"), "{about_z}");
    }

    /// Without a gyroscope on one side the offset is not estimated, and the comparison
    /// says so (it was silent) naming the side; with both it says nothing of the kind.
    #[test]
    fn a_side_without_a_gyroscope_is_named_as_why_the_offset_is_zero() {
        let rate = 100.0;
        let gyro = series(rate, 2000, |t| [50.0 * (1.1 * t).sin(), 0.0, 0.0]);
        let accel = series(rate, 2000, |_| [0.0, 0.0, 1.0]);
        let holds = [[0, 5_000_000_000]];
        let said = |r: &ReferenceBenchmark, side: &str| {
            r.not_estimated
                .iter()
                .any(|w| w.starts_with("time offset: taken as 0") && w.contains(side))
        };
        let r = benchmark(
            (Some(&accel), Some(&gyro)),
            (Some(&accel), None),
            &holds,
            Some(rate),
            &Rails::default(),
            9.80665,
        );
        assert!(r.time_offset.is_none() && said(&r, "the reference has no gyroscope"));
        let r = benchmark(
            (Some(&accel), None),
            (Some(&accel), Some(&gyro)),
            &holds,
            None,
            &Rails::default(),
            9.80665,
        );
        assert!(r.time_offset.is_none() && said(&r, "the device has no gyroscope"));
        let r = benchmark(
            (Some(&accel), Some(&gyro)),
            (Some(&accel), Some(&gyro)),
            &holds,
            Some(rate),
            &Rails::default(),
            9.80665,
        );
        assert!(r.time_offset.is_some() && !said(&r, "gyroscope"));
    }
}
