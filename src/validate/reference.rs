//! The device against a reference IMU ([`crate::estimate::reference`]) checked against the
//! injected truth.
//!
//! **Prediction: the noise-free twin.** The same scenario is simulated again, device and
//! reference, through the same chains (every deterministic term, both poses, lever arms,
//! time offsets, the hand's placements and tremor, the converters) with the random terms
//! off (white noise, random walk, bias instability, time-stamp jitter), and the same
//! estimators run on it. What they find there is what they converge to on the data, so a
//! deterministic term is predicted by the code that injects it (the rotation between the
//! two IMUs' *sensor* frames includes both sensors' misalignments and non-orthogonality;
//! the bias per pose includes scale and cross-axis terms; the parabola's sub-sample bias
//! of the offset is the twin's too). `--ideal` data are the twin bit for bit.
//!
//! **Tolerances: the random terms, propagated.** With `s_D`, `s_R` the two sensors'
//! largest per-axis noise std and `n_D`, `n_R` a hold's sample counts, a hold's mean is off
//! by `sigma_v^2 = s_D^2 / n_D + s_R^2 / n_R + d_D + d_R`, where `d` is a drift's variance
//! over the record (`std_GM^2 + K^2 T`, conservative: the whole Gauss-Markov std and the
//! walk's spread at the record's end `T`). Then, for each estimate:
//! - **rotation** (both): Horn's small rotation error `delta` (in R) from residuals
//!   `r_k = -[u_k]x delta + n_k` (`u_k` the twin's reference readings) has covariance
//!   `sigma^2 H^-1`, `H = sum (|u_k|^2 I - u_k u_k^T)`, and the rotation vector moves by
//!   `J_l^-1(theta) delta` (SO(3)'s inverse left Jacobian). `sigma = sigma_v` for the
//!   holds' means; for the rates `sigma^2 = s_D^2 + s_R^2 + (lsb_D^2 + lsb_R^2) / 6` per
//!   pair (the twin's and the data's rounding as two uniform errors). Bound: a mean of
//!   the data differs from the twin's by at most `e = sqrt(3) (q_D + q_R)` in norm from
//!   rounding: `q` one step for a converter its noise does not dither; for one it dithers
//!   (noise >= lsb / 2 on every axis, rounding to nearest; the twin then converts with
//!   32 bits) the damped harmonics `lsb e1 / (pi (1 - e1))`, `e1 = exp(-2 pi^2 s^2 /
//!   lsb^2)`, plus the twin's half step. That moves `delta_i` by at most
//!   `sum_k |(H^-1 [u_k]x)_i| e`; the rates'
//!   rotation also moves with the offset's error: its bound is the twin's change when
//!   its offset is moved by 5 sd of the offset check.
//! - **time offset**: the delay between two noisy copies of a signal `m(t) = |w(t)|`
//!   (noise std per sample `sigma` as for the rates, in each copy) has sd
//!   `sigma / sqrt(sum_k m'(t_k)^2)` (least-squares delay), `m'` from the twin's rates.
//! - **bias per pose, mean over holds**: `sigma_v / sqrt(K)` and the rotation's error
//!   times the mean reading, in quadrature; bound `q_D + q_R` plus the rotation's
//!   bound times the mean reading.
//! - **bias RMS after mean removal** (and the orientation error's RMS): the noise adds
//!   in quadrature, `E[s^2] = s_twin^2 + sigma_b^2 (K - 1) / K` with `sigma_b^2 =
//!   sigma_v^2 + |sd_delta|^2 max_k |u_k - u_mean|^2`, and `Var(s^2) = (4 s_twin^2
//!   sigma_b^2 + 2 sigma_b^4) / K` (four `sigma^4` for the angle's two directions), so
//!   `sd(s) = sd(s^2) / (2 s)`; bound twice the rounding bound.
//! - **noise of the difference**: per hold and axis, from the twin's readings: the
//!   device converter's exact moments at each unrounded noise-free reading under the
//!   filtered noise (below the LSB too, where `sigma^2 + lsb^2 / 12` does not hold), each
//!   axis its own noise, the filter's effective degrees of freedom, the reference's noise
//!   through the interpolation, the drift within the hold (a chi-square term); see
//!   `difference_noise_prediction`. (An earlier prediction took the largest axis' noise
//!   for every axis, Sheppard's correction below the LSB and no filter: it read 0.85 and
//!   0.65 of the truth on a thesis grid and every-term.)

use super::check::{
    Axis, Check, CheckId, Estimator, Measurement, Part, Quantity, Status, Tolerance,
};
use crate::dataset::manifest::ReferenceManifest;
use crate::dataset::series::Series;
use crate::estimate::reference::{self as est, ReferenceBenchmark, SensorVsReference};
use crate::generate::SensorRun;
use crate::scenario::{Scenario, SensorKind};
use crate::sensor::SensorTruth;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use std::collections::BTreeMap;

/// How many offset sd the rates' rotation bound allows for the offset's error.
const OFFSET_SD_FOR_ROTATION_BOUND: f64 = 5.0;

/// True when a sensor's noise dithers its converter: rounding to nearest and a noise std
/// of at least half a step on every axis. The mean of such readings is then the
/// unrounded value to within `lsb e / (pi (1 - e))`, `e = exp(-2 pi^2 s^2 / lsb^2)` (the
/// rounding error's harmonics, damped by the noise's characteristic function: 0.0023 lsb
/// at s = lsb / 2), and their rounding adds `lsb^2 / 12` to the variance.
fn dithered(t: &SensorTruth) -> bool {
    t.rounding == crate::scenario::Rounding::Nearest
        && t.noise_std.iter().all(|s| *s >= 0.5 * t.lsb)
}

/// The twin's converter bits for a dithered sensor: 32, the finest a truth allows.
const TWIN_BITS: u32 = 32;

/// `t` with its random terms off (the twin's truth); a dithered sensor's converter made
/// 32-bit, so that the twin's readings are the unrounded values the data's means reach.
fn noise_free(t: &SensorTruth) -> SensorTruth {
    let mut t = t.clone();
    if dithered(&t) && t.bits < TWIN_BITS {
        t.lsb /= 2f64.powi((TWIN_BITS - t.bits) as i32);
        t.bits = TWIN_BITS;
    }
    t.noise_std = [0.0; 3];
    t.random_walk = [0.0; 3];
    t.bias_instability.std = [0.0; 3];
    t.time_jitter_ns = 0.0;
    t
}

/// `t` noise-free with a 32-bit converter: the unrounded readings the converter's moments
/// are taken at.
fn unrounded_truth(t: &SensorTruth) -> SensorTruth {
    let mut u = noise_free(t);
    if u.bits < TWIN_BITS {
        u.lsb /= 2f64.powi((TWIN_BITS - u.bits) as i32);
        u.bits = TWIN_BITS;
    }
    u
}

fn run_series(mut run: SensorRun<'_>, kind: SensorKind) -> Series {
    let mut s = Series::new(kind);
    run.run::<std::convert::Infallible>(u64::MAX, |row| {
        s.push(row.t_ns, row.meas);
        Ok(())
    })
    .unwrap_or_else(|never| match never {});
    s
}

/// The twin's series: `(device, reference)`, each `(accelerometer, gyroscope)`.
type Pair = (Option<Series>, Option<Series>);

fn twin(
    scenario: &Scenario,
    device: &BTreeMap<SensorKind, SensorTruth>,
    reference: &ReferenceManifest,
) -> (Pair, Pair) {
    let pose = reference.pose;
    let own = reference.truth.as_ref();
    let dev = |k: SensorKind| {
        device
            .get(&k)
            .map(|t| run_series(SensorRun::new(scenario, k, &noise_free(t)), k))
    };
    let re = |k: SensorKind| {
        let (t, pose) = (own?.get(&k)?, pose?);
        let eff = pose.effective_truth(&noise_free(t));
        Some(run_series(SensorRun::new_reference(scenario, k, &eff), k))
    };
    (
        (dev(SensorKind::Accelerometer), dev(SensorKind::Gyroscope)),
        (re(SensorKind::Accelerometer), re(SensorKind::Gyroscope)),
    )
}

/// The largest per-axis noise std, the converter step and the drift variance over a
/// record of `duration_s`, of one truth.
struct Spread {
    noise: f64,
    lsb: f64,
    /// How far a mean of the data's readings can be from the twin's, per axis, from
    /// rounding alone: dithered, the damped harmonics plus the twin's half step;
    /// otherwise one step (the data's and the twin's rounding may fall on either side).
    rounding: f64,
    drift_var: f64,
}

impl Spread {
    fn of(t: &SensorTruth, duration_s: f64) -> Spread {
        let max = |v: [f64; 3]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let min_noise = t
            .noise_std
            .iter()
            .fold(f64::INFINITY, |m, x| m.min(x.abs()));
        let dithered = dithered(t);
        let rounding = if dithered {
            let e = (-2.0 * std::f64::consts::PI.powi(2) * (min_noise / t.lsb).powi(2)).exp();
            t.lsb * e / (1.0 - e) / std::f64::consts::PI
                + 0.5 * t.lsb / 2f64.powi((TWIN_BITS - t.bits.min(TWIN_BITS)) as i32)
        } else {
            t.lsb
        };
        Spread {
            noise: max(t.noise_std),
            lsb: t.lsb,
            rounding,
            drift_var: max(t.bias_instability.std).powi(2)
                + max(t.random_walk).powi(2) * duration_s,
        }
    }
}

/// SO(3)'s inverse left Jacobian at rotation vector `theta` (rad).
fn inverse_left_jacobian(theta: Vector3<f64>) -> Matrix3<f64> {
    let a = theta.norm();
    let k = theta.cross_matrix();
    if a < 1e-8 {
        return Matrix3::identity() - 0.5 * k;
    }
    let c = 1.0 / (a * a) - (1.0 + a.cos()) / (2.0 * a * a.sin());
    Matrix3::identity() - 0.5 * k + c * k * k
}

/// Per-axis `(sd_theta, bound_theta)` in degrees and `(sd_delta, bound_delta)` in rad.
type RotationSpread = ([f64; 3], [f64; 3], [f64; 3], [f64; 3]);

/// Per-axis sd (deg) and bound (deg) of the rotation vector of a Horn fit of the twin's
/// readings `u` (reference frame) with per-reading noise std `sigma` and per-reading
/// error bound `e` (both in the readings' unit); `None` when `H` is singular.
fn rotation_spread(
    u: &[Vector3<f64>],
    sigma: f64,
    e: f64,
    theta_rad: Vector3<f64>,
) -> Option<RotationSpread> {
    let h: Matrix3<f64> = u
        .iter()
        .map(|v| Matrix3::identity() * v.norm_squared() - v * v.transpose())
        .sum();
    let hi = h.try_inverse()?;
    let cov_delta = hi * sigma * sigma;
    let mut bound_delta = Vector3::zeros();
    for v in u {
        let m = hi * v.cross_matrix();
        for i in 0..3 {
            bound_delta[i] += m.row(i).norm() * e;
        }
    }
    let j = inverse_left_jacobian(theta_rad);
    let cov_theta = j * cov_delta * j.transpose();
    let bound_theta = j.abs() * bound_delta;
    let sd_theta: [f64; 3] =
        std::array::from_fn(|i| cov_theta[(i, i)].max(0.0).sqrt().to_degrees());
    let sd_delta: [f64; 3] = std::array::from_fn(|i| cov_delta[(i, i)].max(0.0).sqrt());
    Some((
        sd_theta,
        std::array::from_fn(|i| bound_theta[i].to_degrees()),
        sd_delta,
        bound_delta.into(),
    ))
}

/// The per-sensor quantities of the comparison (the time offset is the streams').
const SENSOR_QUANTITIES: &[Quantity] = &[
    Quantity::Rotation,
    Quantity::Bias,
    Quantity::BiasRmsAfterMeanRemoval,
    Quantity::Orientation,
    Quantity::NoiseStd,
];

/// The checks `quantities` of sensor `kind` would be: per axis, the orientation and the
/// time offset whole (the orientation is the accelerometer's only).
fn not_made_ids(kind: SensorKind, quantities: &[Quantity]) -> Vec<CheckId> {
    let mut ids = Vec::new();
    for q in quantities {
        match q {
            Quantity::Orientation if kind == SensorKind::Accelerometer => {
                ids.push(id(kind, *q, Part::Whole));
            }
            Quantity::Orientation => {}
            Quantity::TimeOffsetNs => ids.push(id(kind, *q, Part::Whole)),
            _ => ids.extend((0..3).map(|i| id(kind, *q, Part::Axis(Axis::of(i))))),
        }
    }
    ids
}

fn id(kind: SensorKind, q: Quantity, part: Part) -> CheckId {
    CheckId::new(kind, Estimator::Reference, q, part)
}

/// A floor for arithmetic: the estimate and the twin reach their numbers by the same
/// operations on equal inputs only with `--ideal` data; otherwise 1e-12 relative covers
/// the different summation orders of nearby inputs.
fn floor(v: f64) -> f64 {
    1e-12 * (1.0 + v.abs())
}

/// The checks of the reference comparison `bench` against the truth, and those it could
/// not make.
pub fn reference_checks(
    scenario: &Scenario,
    device: &BTreeMap<SensorKind, SensorTruth>,
    reference: &ReferenceManifest,
    bench: &ReferenceBenchmark,
    windows: &[[i64; 2]],
) -> (Vec<Measurement>, Vec<Check>) {
    let mut made = Vec::new();
    let mut not = Vec::new();
    let Some(own) = reference.truth.as_ref() else {
        return (made, not);
    };
    let duration_s = scenario.arm.duration_ns() as f64 * 1e-9;
    let ((td_a, td_g), (tr_a, tr_g)) = twin(scenario, device, reference);
    let gyro_rate = device.get(&SensorKind::Gyroscope).map(|t| t.rate_hz);
    // The twin saturates where the data do (the same rails, clamped before rounding);
    // a hold the noise takes to a rail in one but not the other is caught below.
    let kinds = [SensorKind::Accelerometer, SensorKind::Gyroscope];
    let rails = est::Rails {
        device: kinds.map(|k| device.get(&k).map(|t| est::Rails::of(t.range, t.lsb))),
        reference: kinds.map(|k| own.get(&k).map(|t| est::Rails::of(t.range, t.lsb))),
    };
    let predicted = est::benchmark(
        (td_a.as_ref(), td_g.as_ref()),
        (tr_a.as_ref(), tr_g.as_ref()),
        windows,
        gyro_rate,
        &rails,
        scenario.gravity_mps2,
    );
    // What the data's comparison could not estimate (a saturated sensor, too few holds)
    // is said check by check.
    for why in &bench.not_estimated {
        let (kind, quantities): (SensorKind, &[Quantity]) = if why.starts_with("time offset") {
            (SensorKind::Gyroscope, &[Quantity::TimeOffsetNs])
        } else if why.starts_with(est::LEVER_ARM) {
            (SensorKind::Accelerometer, &[Quantity::LeverArmM])
        } else if why.starts_with("accelerometer") {
            (SensorKind::Accelerometer, SENSOR_QUANTITIES)
        } else if why.starts_with("gyroscope") {
            (SensorKind::Gyroscope, SENSOR_QUANTITIES)
        } else {
            continue;
        };
        not.extend(not_applicable(kind, quantities, why));
    }
    let spread = |k: SensorKind| {
        Some((
            Spread::of(device.get(&k)?, duration_s),
            Spread::of(own.get(&k)?, duration_s),
        ))
    };
    // Time offset.
    let mut offset_sd_ns = None;
    if let (Some(e), Some(p), Some((d, r)), Some(dev), Some(rate)) = (
        bench.time_offset,
        predicted.time_offset,
        spread(SensorKind::Gyroscope),
        td_g.as_ref(),
        gyro_rate,
    ) {
        let sigma2 = d.noise.powi(2) + r.noise.powi(2) + (d.lsb.powi(2) + r.lsb.powi(2)) / 6.0;
        let m: Vec<f64> = dev.meas.iter().map(|v| Vector3::from(*v).norm()).collect();
        let slope2: f64 = m
            .windows(3)
            .map(|w| ((w[2] - w[0]) * rate / 2.0).powi(2))
            .sum();
        let sd_ns = (sigma2 / slope2).sqrt() * 1e9;
        offset_sd_ns = Some(sd_ns);
        let injected = reference.pose.map(|pose| {
            let own_g = own
                .get(&SensorKind::Gyroscope)
                .map_or(0, |t| t.time_offset_ns);
            let dev_g = device
                .get(&SensorKind::Gyroscope)
                .map_or(0, |t| t.time_offset_ns);
            (pose.time_offset_ns + own_g - dev_g) as f64
        });
        made.push(Measurement {
            id: id(SensorKind::Gyroscope, Quantity::TimeOffsetNs, Part::Whole),
            estimate: e.offset_ns,
            truth: p.offset_ns,
            injected,
            tolerance: Tolerance::Gaussian {
                normal_sd: sd_ns,
                chi3_sd: 0.0,
                bound: floor(p.offset_ns),
                chi1_scale: 0.0,
            },
            note: format!(
                "reference: the streams' offset (ns) from the rate magnitudes' cross-correlation; truth the noise-free twin's estimate (injected {}); sd sigma / sqrt(sum m'^2) = {sd_ns:.4} ns = {:.4} samples",
                injected.map_or("-".into(), |v| format!("{v}")),
                sd_ns * rate / 1e9
            ),
        });
    } else if bench.time_offset.is_some() || predicted.time_offset.is_some() {
        not.push(Check::not_made(
            id(SensorKind::Gyroscope, Quantity::TimeOffsetNs, Part::Whole),
            Status::NotApplicable(
                "reference: the offset was found on the data or on the twin, not both".into(),
            ),
        ));
    }
    let mut accel_rotation_sd = None;
    for kind in SensorKind::ALL {
        let (Some(e), Some(p), Some((d, r))) =
            (bench.side(kind), predicted.side(kind), spread(kind))
        else {
            if bench.side(kind).is_some() {
                not.extend(not_made_ids(kind, SENSOR_QUANTITIES).into_iter().map(|id| {
                    Check::not_made(
                        id,
                        Status::NotApplicable(
                            "reference: the noise-free twin's comparison could not be made (a saturated twin, or no truth)".into(),
                        ),
                    )
                }));
            }
            continue;
        };
        let kept = |v: &SensorVsReference| v.poses.iter().map(|h| h.window_ns).collect::<Vec<_>>();
        if kept(e) != kept(p) {
            not.extend(not_made_ids(kind, SENSOR_QUANTITIES).into_iter().map(|id| {
                Check::not_made(
                    id,
                    Status::NotApplicable(format!(
                        "reference: the data leave out {} saturated hold(s), the noise-free twin {}: a hold near a converter's rail, saturated in one and not the other, cannot be predicted",
                        e.saturated_holds, p.saturated_holds
                    )),
                )
            }));
            continue;
        }
        let (twin_dev, twin_ref) = match kind {
            SensorKind::Accelerometer => (&td_a, &tr_a),
            SensorKind::Gyroscope => (&td_g, &tr_g),
        };
        let noise = match (
            device.get(&kind),
            own.get(&kind),
            reference.pose,
            twin_dev.as_ref(),
            twin_ref.as_ref(),
        ) {
            (Some(dt), Some(rt_own), Some(pose), Some(tw_d), Some(tw_r)) => {
                // The device's unrounded noise-free readings: the twin's when its
                // converter is already made 32-bit, a 32-bit twin otherwise.
                let unrounded;
                let tw_d = if dithered(dt) {
                    tw_d
                } else {
                    unrounded =
                        run_series(SensorRun::new(scenario, kind, &unrounded_truth(dt)), kind);
                    &unrounded
                };
                let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                    p.rotation_wxyz[0],
                    p.rotation_wxyz[1],
                    p.rotation_wxyz[2],
                    p.rotation_wxyz[3],
                ));
                difference_noise_prediction(
                    dt,
                    &pose.effective_truth(rt_own),
                    tw_d,
                    tw_r,
                    windows,
                    predicted.time_offset.map_or(0.0, |o| o.offset_ns),
                    &q.inverse(),
                )
                .to_vec()
            }
            _ => Vec::new(),
        };
        let sd_delta = sensor_checks(
            kind,
            e,
            p,
            &d,
            &r,
            offset_sd_ns,
            predicted.time_offset.map(|o| o.offset_ns),
            (&td_a, &td_g, &tr_a, &tr_g),
            windows,
            device.get(&kind).map(|t| t.bias),
            &noise,
            &mut made,
        );
        if kind == SensorKind::Accelerometer {
            accel_rotation_sd = sd_delta;
        }
    }
    // The lever arm between the accelerometers.
    match (&bench.lever_arm, &predicted.lever_arm) {
        (Some(e), Some(p)) => {
            let inputs = match (
                td_a.as_ref(),
                tr_a.as_ref(),
                tr_g.as_ref(),
                predicted.accelerometer.as_ref(),
            ) {
                (Some(d), Some(r), Some(g), Some(acc)) => Some(est::LeverArmInputs {
                    device: d,
                    reference: r,
                    reference_gyro: g,
                    offset_ns: predicted.time_offset.map_or(0.0, |o| o.offset_ns),
                    rotation_wxyz: acc.rotation_wxyz,
                    gravity_mps2: scenario.gravity_mps2,
                }),
                _ => None,
            };
            let truths = (
                device.get(&SensorKind::Accelerometer),
                own.get(&SensorKind::Accelerometer),
                own.get(&SensorKind::Gyroscope),
                reference.pose,
            );
            match (inputs, truths) {
                (Some(inputs), (Some(dt), Some(rt_a), Some(rt_g), Some(pose))) => {
                    let model = LeverArmNoise {
                        device: dt,
                        reference: &pose.effective_truth(rt_a),
                        reference_gyro: rt_g,
                        duration_s,
                        rotation_sd_rad: accel_rotation_sd,
                    };
                    match lever_arm_checks(e, p, &inputs, &model) {
                        Ok(m) => made.extend(m),
                        Err(why) => not.extend(lever_arm_not_made(&why)),
                    }
                }
                _ => not.extend(lever_arm_not_made(
                    "no truth of the accelerometers or of the reference's gyroscope",
                )),
            }
        }
        (Some(_), None) => not.extend(lever_arm_not_made(
            "the noise-free twin's fit could not be made (a saturated twin, or a singular fit)",
        )),
        _ => {}
    }
    (made, not)
}

/// The checks of `quantities` of `kind` as not applicable, for `why`.
fn not_applicable(kind: SensorKind, quantities: &[Quantity], why: &str) -> Vec<Check> {
    not_made_ids(kind, quantities)
        .into_iter()
        .map(|id| Check::not_made(id, Status::NotApplicable(format!("reference: {why}"))))
        .collect()
}

/// The lever arm's checks as not applicable, for `why`.
fn lever_arm_not_made(why: &str) -> Vec<Check> {
    not_applicable(
        SensorKind::Accelerometer,
        &[Quantity::LeverArmM],
        &format!("{}: {why}", est::LEVER_ARM),
    )
}

/// The random terms that reach the lever arm's fit.
struct LeverArmNoise<'a> {
    /// The device's accelerometer.
    device: &'a SensorTruth,
    /// The reference's accelerometer, its pose folded in.
    reference: &'a SensorTruth,
    /// The reference's gyroscope (its own truth: its noise).
    reference_gyro: &'a SensorTruth,
    duration_s: f64,
    /// The accelerometers' rotation's sd per axis, rad (Horn on the holds).
    rotation_sd_rad: Option<[f64; 3]>,
}

/// `sum_kl z_k z_l^T C(k, l)` over one device axis' rows (in time order) for the noise
/// kernels that reach it. `z_k = (A^-1 x_k)_r` is row `k`'s weight in the lever arm's
/// estimate, so this is the estimate's covariance from that axis.
#[derive(Default)]
struct Kernels {
    /// Per-row white variance.
    white: Vec<f64>,
    /// Filtered white noise: `(variance, pole, c)`, autocorrelation `p^m (1 + c m)` at a
    /// lag of `m` samples (`c = 0`: one section or a Gauss-Markov process).
    coloured: Vec<(f64, f64, f64)>,
    /// A random walk's variance per second.
    random_walk_per_s: f64,
}

impl Kernels {
    fn covariance(&self, z: &[Vector3<f64>], sample: &[usize], t_s: &[f64]) -> Matrix3<f64> {
        let mut cov = Matrix3::zeros();
        for (k, zk) in z.iter().enumerate() {
            cov += zk * zk.transpose() * self.white[k];
        }
        for &(var, p, c) in &self.coloured {
            if var == 0.0 {
                continue;
            }
            let (mut h1, mut h2) = (Vector3::zeros(), Vector3::zeros());
            let mut sum = Matrix3::zeros();
            for k in 0..z.len() {
                if k > 0 {
                    let gap = (sample[k] - sample[k - 1]) as f64;
                    let pg = p.powf(gap);
                    h2 = pg * (h2 + gap * (h1 + z[k - 1]));
                    h1 = pg * (h1 + z[k - 1]);
                }
                let h = h1 + c * h2;
                sum += z[k] * z[k].transpose() + z[k] * h.transpose() + h * z[k].transpose();
            }
            cov += sum * var;
        }
        if self.random_walk_per_s > 0.0 {
            // sum_kl z_k z_l^T min(t_k, t_l) = sum_m (t_m - t_(m-1)) U_m U_m^T, U_m the
            // tail sum from m (a constant is the fit's offset: the whole sum is 0).
            let mut tail = Vector3::zeros();
            let mut sum = Matrix3::zeros();
            for m in (0..z.len()).rev() {
                tail += z[m];
                let dt = t_s[m] - if m > 0 { t_s[m - 1] } else { t_s[0] };
                sum += tail * tail.transpose() * dt;
            }
            cov += sum * self.random_walk_per_s;
        }
        cov
    }
}

/// A lowpass filter's `(variance ratio, pole, c)` of white noise (none: white).
fn filter_shape(t: &SensorTruth) -> Option<(f64, f64, f64)> {
    t.lowpass.map(|l| {
        let p = l.pole;
        let c = if l.order == 2 {
            (1.0 - p * p) / (1.0 + p * p)
        } else {
            0.0
        };
        (l.noise_variance_ratio(), p, c)
    })
}

/// The lever arm's checks: the data's fit against the noise-free twin's, its sd from the
/// random terms through the twin's least squares (`cov = A^-1 (sum_kl x_k x_l^T C(k,l))
/// A^-1`, per device axis):
/// - the device's white noise, through its output filter (its autocorrelation) and its
///   converter's rounding (`lsb^2 / 12` when dithered); the drift as a random walk
///   (`min(t_k, t_l)` kernel) and a Gauss-Markov term (`rho^|k-l|`);
/// - the reference's noise, rounding and drift through `P` (its interpolation only
///   lowers its white variance: taken whole);
/// - the reference gyroscope's noise in `K r`: `w'` by central difference has sd
///   `sigma_w / (sqrt(2) h)`, times `|r|`, and `w x (w x r)` moves by up to `2 |w| |r|
///   sigma_w` (white, `|w|` the record's largest);
/// - the stamps' jitter: each row's reference slope times the jitter;
/// - the accelerometers' rotation's error `|sd_delta| |r|` (the fit turns `r` by it);
///
/// and as a bound: each row's rounding bound (the data's converter against the twin's,
/// [`Spread`]) times its weight, summed, plus the arithmetic floor.
fn lever_arm_checks(
    e: &est::LeverArm,
    p: &est::LeverArm,
    inputs: &est::LeverArmInputs<'_>,
    model: &LeverArmNoise<'_>,
) -> Result<Vec<Measurement>, String> {
    let pm = p.reading_matrix();
    let rows = inputs.rows(&pm);
    let normals = est::lever_arm_normals(&rows);
    let inv = est::lever_arm_inverse(&normals)?;
    let g_r = inv.fixed_rows::<3>(est::LEVER_ARM_R).into_owned();
    let (d, r) = (
        Spread::of(model.device, model.duration_s),
        Spread::of(model.reference, model.duration_s),
    );
    let period_s = 1.0 / model.device.rate_hz;
    let gyro = model.reference_gyro;
    let sigma_w = gyro
        .noise_std
        .iter()
        .fold(0.0f64, |m, v| m.max(*v))
        .to_radians();
    let w_max = inputs
        .reference_gyro
        .meas
        .iter()
        .map(|m| Vector3::from(*m).norm().to_radians())
        .fold(0.0, f64::max);
    let r_norm = Vector3::from(p.lever_arm_m).norm();
    let gyro_var = (r_norm / inputs.gravity_mps2).powi(2)
        * ((sigma_w / (2f64.sqrt() * period_s)).powi(2) + (2.0 * w_max * sigma_w).powi(2));
    let jitter2 =
        (model.device.time_jitter_ns.powi(2) + model.reference.time_jitter_ns.powi(2)) * 1e-18;
    let mut cov = Matrix3::zeros();
    let mut bound = Vector3::zeros();
    for i in 0..3 {
        let axis: Vec<&est::LeverArmRow> = rows.iter().filter(|row| row.axis == i).collect();
        let z: Vec<Vector3<f64>> = axis
            .iter()
            .map(|row| g_r * nalgebra::SVector::<f64, { est::LEVER_ARM_UNKNOWNS }>::from(row.x))
            .collect();
        let sample: Vec<usize> = axis.iter().map(|row| row.sample).collect();
        let t_s: Vec<f64> = axis
            .iter()
            .map(|row| inputs.device.t_ns[row.sample] as f64 * 1e-9)
            .collect();
        let w2: [f64; 3] = std::array::from_fn(|j| pm[(i, j)].powi(2));
        let through_p = |f: &dyn Fn(&SensorTruth, usize) -> f64| -> f64 {
            (0..3).map(|j| w2[j] * f(model.reference, j)).sum()
        };
        let rounding = |t: &SensorTruth| {
            if dithered(t) {
                t.lsb.powi(2) / 12.0
            } else {
                0.0
            }
        };
        let (dev_white, dev_coloured) = match filter_shape(model.device) {
            Some((ratio, pole, c)) => (0.0, (model.device.noise_std[i].powi(2) * ratio, pole, c)),
            None => (model.device.noise_std[i].powi(2), (0.0, 0.0, 0.0)),
        };
        let ref_white =
            through_p(&|t, j| t.noise_std[j].powi(2) * filter_shape(t).map_or(1.0, |f| f.0))
                + through_p(&|t, _| rounding(t));
        let white = axis
            .iter()
            .map(|row| {
                dev_white
                    + rounding(model.device)
                    + ref_white
                    + gyro_var
                    + row.slope().powi(2) * jitter2
            })
            .collect();
        let gm = |t: &SensorTruth, j: usize| {
            let (std, tau) = (
                t.bias_instability.std[j],
                t.bias_instability.correlation_time_s[j],
            );
            (std > 0.0 && tau > 0.0)
                .then(|| (std * std, (-1.0 / (model.device.rate_hz * tau)).exp()))
        };
        let mut coloured = vec![dev_coloured];
        if let Some((v, rho)) = gm(model.device, i) {
            coloured.push((v, rho, 0.0));
        }
        for j in 0..3 {
            if let Some((v, rho)) = gm(model.reference, j) {
                coloured.push((w2[j] * v, rho, 0.0));
            }
        }
        let kernels = Kernels {
            white,
            coloured,
            random_walk_per_s: model.device.random_walk[i].powi(2)
                + through_p(&|t, j| t.random_walk[j].powi(2)),
        };
        cov += kernels.covariance(&z, &sample, &t_s);
        let q = d.rounding + (0..3).map(|j| pm[(i, j)].abs()).sum::<f64>() * r.rounding;
        for zk in &z {
            bound += zk.abs() * q;
        }
    }
    let rotation_var = model
        .rotation_sd_rad
        .map_or(0.0, |sd| Vector3::from(sd).norm_squared())
        * r_norm.powi(2);
    let injected = {
        let own: Vector3<f64> = Vector3::from(model.reference.lever_arm_m);
        own - Vector3::from(model.device.lever_arm_m)
    };
    Ok((0..3)
        .map(|j| {
            let sd = (cov[(j, j)].max(0.0) + rotation_var).sqrt();
            Measurement {
                id: id(SensorKind::Accelerometer, Quantity::LeverArmM, Part::Axis(Axis::of(j))),
                estimate: e.lever_arm_m[j],
                truth: p.lever_arm_m[j],
                injected: Some(injected[j]),
                tolerance: Tolerance::Gaussian {
                    normal_sd: sd,
                    chi3_sd: 0.0,
                    bound: bound[j] + floor(p.lever_arm_m[j]),
                    chi1_scale: 0.0,
                },
                note: format!(
                    "reference: the reference accelerometer's position from the device's (m, in the device accelerometer's frame; injected in A), least squares of y_D = P y_R + c + P K R r / g over {} samples with the device's affine terms against the reference and the offset left over; truth the noise-free twin's fit; sd from the random terms through the twin's normal equations {sd:e} (residual sd on the data {:e}), rounding bound {:e}",
                    e.samples, e.residual_sd_m[j], bound[j]
                ),
            }
        })
        .collect())
}

/// The twin's series, for re-running its rates' rotation at a shifted offset.
type TwinSeries<'a> = (
    &'a Option<Series>,
    &'a Option<Series>,
    &'a Option<Series>,
    &'a Option<Series>,
);

#[allow(clippy::too_many_arguments)]
fn sensor_checks(
    kind: SensorKind,
    e: &SensorVsReference,
    p: &SensorVsReference,
    d: &Spread,
    r: &Spread,
    offset_sd_ns: Option<f64>,
    twin_offset_ns: Option<f64>,
    twin: TwinSeries<'_>,
    windows: &[[i64; 2]],
    injected_bias: Option<[f64; 3]>,
    noise: &[DifferenceNoise],
    made: &mut Vec<Measurement>,
) -> Option<[f64; 3]> {
    let k = p.poses.len() as f64;
    // The worst hold's mean error variance.
    let sigma_v2 = p
        .poses
        .iter()
        .map(|h| {
            d.noise.powi(2) / h.device_count as f64
                + r.noise.powi(2) / h.reference_count as f64
                + d.drift_var
                + r.drift_var
        })
        .fold(0.0, f64::max);
    let round_e = 3f64.sqrt() * (d.rounding + r.rounding);
    let q_pred =
        UnitQuaternion::from_scaled_axis(Vector3::from(p.rotation_deg).map(f64::to_radians));
    let u: Vec<Vector3<f64>> = match e.rotation_from {
        est::RotationFrom::StaticMeans => p
            .poses
            .iter()
            .map(|h| Vector3::from(h.reference_mean))
            .collect(),
        est::RotationFrom::Rates => {
            let dev = if kind == SensorKind::Gyroscope {
                twin.1
            } else {
                twin.0
            };
            let Some(dev) = dev else {
                return None;
            };
            dev.meas
                .iter()
                .map(|m| q_pred * Vector3::from(*m))
                .collect()
        }
    };
    let sigma = match e.rotation_from {
        est::RotationFrom::StaticMeans => sigma_v2.sqrt(),
        est::RotationFrom::Rates => {
            (d.noise.powi(2) + r.noise.powi(2) + (d.lsb.powi(2) + r.lsb.powi(2)) / 6.0).sqrt()
        }
    };
    let bound_e = match e.rotation_from {
        est::RotationFrom::StaticMeans => round_e,
        // Rounding is in sigma (as noise) for the rates.
        est::RotationFrom::Rates => 0.0,
    };
    let theta = Vector3::from(p.rotation_deg).map(f64::to_radians);
    let (sd_theta, mut bound_theta, sd_delta, bound_delta) =
        rotation_spread(&u, sigma, bound_e, theta)?;
    // The rates' rotation moves with the offset's error: the twin's change when its
    // offset moves by 5 sd either way.
    if let (est::RotationFrom::Rates, Some(sd), Some(offset), (Some(dev), Some(re))) = (
        e.rotation_from,
        offset_sd_ns,
        twin_offset_ns,
        match kind {
            SensorKind::Gyroscope => (twin.1.as_ref(), twin.3.as_ref()),
            SensorKind::Accelerometer => (twin.0.as_ref(), twin.2.as_ref()),
        },
    ) {
        let mut moved = [0.0f64; 3];
        for s in [-1.0, 1.0] {
            let shifted = offset + s * OFFSET_SD_FOR_ROTATION_BOUND * sd;
            if let Ok(v) =
                est::against_reference(dev, re, windows, shifted, e.rotation_from, [None, None])
            {
                for i in 0..3 {
                    moved[i] = moved[i].max((v.rotation_deg[i] - p.rotation_deg[i]).abs());
                }
            }
        }
        for i in 0..3 {
            bound_theta[i] += moved[i];
        }
    }
    let from = match e.rotation_from {
        est::RotationFrom::StaticMeans => "Horn on the holds' mean readings",
        est::RotationFrom::Rates => "Horn on the paired rates",
    };
    for i in 0..3 {
        made.push(Measurement {
            id: id(kind, Quantity::Rotation, Part::Axis(Axis::of(i))),
            estimate: e.rotation_deg[i],
            truth: p.rotation_deg[i],
            injected: None,
            tolerance: Tolerance::Gaussian {
                normal_sd: sd_theta[i],
                chi3_sd: 0.0,
                bound: bound_theta[i] + floor(p.rotation_deg[i]),
                chi1_scale: 0.0,
            },
            note: format!(
                "reference: R_(R<-D) as a rotation vector (deg), {from}; truth the noise-free twin's; sd from sigma^2 J H^-1 J^T (sigma {sigma:e}), bound {:e} deg (rounding{})",
                bound_theta[i],
                if e.rotation_from == est::RotationFrom::Rates { ", offset error" } else { "" }
            ),
        });
    }
    // The bias per pose against the reference: its mean and its RMS after mean removal.
    let mean_ref = p
        .poses
        .iter()
        .map(|h| Vector3::from(h.reference_mean))
        .sum::<Vector3<f64>>()
        / k;
    let spread_ref = p
        .poses
        .iter()
        .map(|h| (Vector3::from(h.reference_mean) - mean_ref).norm())
        .fold(0.0, f64::max);
    let sd_delta_norm = Vector3::from(sd_delta).norm();
    let bound_delta_norm = Vector3::from(bound_delta).norm();
    let unit = if kind == SensorKind::Accelerometer {
        "g"
    } else {
        "deg/s"
    };
    for i in 0..3 {
        let sd = (sigma_v2 / k + (sd_delta_norm * mean_ref.norm()).powi(2)).sqrt();
        made.push(Measurement {
            id: id(kind, Quantity::Bias, Part::Axis(Axis::of(i))),
            estimate: e.bias_mean[i],
            truth: p.bias_mean[i],
            injected: injected_bias.map(|b| b[i]),
            tolerance: Tolerance::Gaussian {
                normal_sd: sd,
                chi3_sd: 0.0,
                bound: d.rounding
                    + r.rounding
                    + bound_delta_norm * mean_ref.norm()
                    + floor(p.bias_mean[i]),
                chi1_scale: 0.0,
            },
            note: format!(
                "reference: mean over {k} holds of the bias per pose, device - R^T reference ({unit}); truth the twin's; sd sqrt(sigma_v^2 / K + (|sd_delta| |mean|)^2) = {sd:e}"
            ),
        });
        let sigma_b2 = sigma_v2 + (sd_delta_norm * spread_ref).powi(2);
        let s_twin = p.bias_rms_after_mean_removal[i];
        made.push(rms_check(
            id(
                kind,
                Quantity::BiasRmsAfterMeanRemoval,
                Part::Axis(Axis::of(i)),
            ),
            e.bias_rms_after_mean_removal[i],
            s_twin,
            sigma_b2,
            k,
            1.0,
            2.0 * (round_e + bound_delta_norm * spread_ref),
            format!(
                "reference: RMS over {k} holds of the bias per pose after mean removal ({unit})"
            ),
        ));
    }
    if kind == SensorKind::Accelerometer {
        // Angles: the perpendicular noise of a ~1 g reading, rad -> deg.
        let g = mean_ref.norm().max(
            p.poses
                .iter()
                .map(|h| Vector3::from(h.reference_mean).norm())
                .fold(f64::INFINITY, f64::min),
        );
        let to_deg = 1f64.to_degrees() / g;
        let sigma_a2 = (sigma_v2.sqrt() * to_deg).powi(2);
        made.push(rms_check(
            id(kind, Quantity::Orientation, Part::Whole),
            e.orientation_error_rms_deg,
            p.orientation_error_rms_deg,
            sigma_a2 + (sd_delta_norm.to_degrees()).powi(2),
            k,
            2.0,
            2.0 * round_e * to_deg + bound_delta_norm.to_degrees(),
            "reference: RMS over the holds of the angle between the device's and the rotated reference's gravity (deg)".into(),
        ));
    }
    // Noise of the difference within the holds (Eq. 3.1 against the reference).
    let n: usize = p.poses.iter().map(|h| h.device_count).sum();
    for (i, pred) in noise.iter().enumerate() {
        made.push(Measurement {
            id: id(kind, Quantity::NoiseStd, Part::Axis(Axis::of(i))),
            estimate: e.difference_noise_std[i],
            truth: pred.s,
            injected: None,
            tolerance: Tolerance::Gaussian {
                normal_sd: pred.sd,
                chi3_sd: 0.0,
                bound: pred.bound + floor(pred.s),
                chi1_scale: pred.chi1_scale,
            },
            note: format!(
                "reference: std of device - R^T reference within the holds ({unit}), {n} samples; truth sqrt(sum_h E[SS_h] / N): the twin's within-hold variation, the device converter's exact moments at each unrounded twin reading under the filtered noise, the interpolated reference's noise, the drift within each hold, its spread a chi-square(1) term of scale {:e} (midpoint of a non-dithered reference's rounding span, half of it as bound) [sd {:e}]",
                pred.chi1_scale, pred.sd
            ),
        });
    }
    Some(sd_delta)
}

/// An RMS over `k` values, each with noise of variance `sigma2` in each of `dims`
/// directions (1 for a scalar, 2 for an angle): `E[s^2] = s_twin^2 + dims sigma2 (k-1)/k`
/// and `Var(x^2) = 4 a^2 sigma2 + 2 dims sigma2^2` per value.
#[allow(clippy::too_many_arguments)]
fn rms_check(
    id: CheckId,
    estimate: f64,
    s_twin: f64,
    sigma2: f64,
    k: f64,
    dims: f64,
    bound: f64,
    what: String,
) -> Measurement {
    let truth = (s_twin.powi(2) + dims * sigma2 * (k - 1.0) / k).sqrt();
    let var_s2 = (4.0 * s_twin.powi(2) * sigma2 + 2.0 * dims * sigma2 * sigma2) / k;
    let sd = if truth > 0.0 {
        var_s2.sqrt() / (2.0 * truth)
    } else {
        0.0
    };
    Measurement {
        id,
        estimate,
        truth,
        injected: None,
        tolerance: Tolerance::Gaussian {
            normal_sd: sd,
            chi3_sd: 0.0,
            bound: bound + floor(truth),
            chi1_scale: 0.0,
        },
        note: format!(
            "{what}; truth sqrt(s_twin^2 + sigma^2 (K-1)/K) with s_twin {s_twin:e}, sigma^2 {sigma2:e}; sd sqrt(Var(s^2)) / (2 s) = {sd:e}"
        ),
    }
}

/// The predicted noise of the difference `device - R^T reference` about each hold's mean
/// (the estimator's pooled std, divided by `N`), one axis: `(s, sd, bound)`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct DifferenceNoise {
    s: f64,
    sd: f64,
    bound: f64,
    /// The drift's share as a chi-square term with one degree of freedom (in `s`).
    chi1_scale: f64,
}

/// One side's random terms as they reach its output on axis-wise `sigma_out`: the white
/// noise through the output filter, the drift per hold.
struct Random<'a> {
    truth: &'a SensorTruth,
    /// White-noise std per axis after the output filter.
    sigma_out: [f64; 3],
}

impl<'a> Random<'a> {
    fn of(truth: &'a SensorTruth) -> Random<'a> {
        let ratio = truth.lowpass.map_or(1.0, |l| l.noise_variance_ratio());
        Random {
            truth,
            sigma_out: truth.noise_std.map(|s| s * ratio.sqrt()),
        }
    }

    /// `E[sum (x_k - mean)^2]` over `n` consecutive samples of the drift on axis `i`
    /// (random walk: `K^2 dt (n^2 - 1) / 6` for steps of variance `K^2 dt`; Gauss-Markov of
    /// decay `rho` per sample: `std^2 (n - (1 + 2 sum_(k<n) (1 - k/n) rho^k))`).
    fn drift_ss(&self, i: usize, n: usize) -> f64 {
        let t = self.truth;
        let nf = n as f64;
        let step2 = t.random_walk[i].powi(2) / t.rate_hz;
        let mut ss = step2 * (nf * nf - 1.0) / 6.0;
        let (std, tau) = (
            t.bias_instability.std[i],
            t.bias_instability.correlation_time_s[i],
        );
        if std > 0.0 && tau > 0.0 {
            let rho = (-1.0 / (t.rate_hz * tau)).exp();
            let mut s = 1.0;
            let mut r = 1.0;
            for k in 1..n {
                r *= rho;
                s += 2.0 * (1.0 - k as f64 / nf) * r;
                if r < 1e-16 {
                    break;
                }
            }
            ss += std * std * (nf - s);
        }
        ss
    }
}

/// The index and weight of the linear interpolation [`est::reference_at`] makes at device
/// instant `t_dev_ns`: `(j, f)`, the value `(1 - f) x_j + f x_(j+1)`.
fn interpolation_weights(
    reference: &Series,
    t_dev_ns: f64,
    offset_ns: f64,
) -> Option<(usize, f64)> {
    let s = t_dev_ns - offset_ns;
    let t = &reference.t_ns;
    if t.is_empty() || s < t[0] as f64 || s > t[t.len() - 1] as f64 {
        return None;
    }
    let j = t.partition_point(|&x| (x as f64) <= s);
    if j == 0 {
        return Some((0, 0.0));
    }
    if j >= t.len() {
        return Some((t.len() - 1, 0.0));
    }
    let (t0, t1) = (t[j - 1] as f64, t[j] as f64);
    Some((j - 1, (s - t0) / (t1 - t0)))
}

/// The prediction of the difference's noise, per axis, from the twin's readings: the
/// device's unrounded noise-free reading `y_k` (a 32-bit twin), and the reference twin
/// interpolated at the device's instants and rotated by the twin's `R^T`.
///
/// Per hold of `n` device samples and axis `i`, with `mu_k = E[Q_D(y_k + n_k)] - (R^T
/// r_k)_i` and `v_k = Var[Q_D(y_k + n_k)]` the exact moments of the device's converter
/// ([`super::quantized::moments`]; they hold below the LSB, where Sheppard's `sigma^2 +
/// lsb^2/12` does not; `n_k` the white noise after the output filter),
///
/// `E[SS_h] = sum (mu_k - mean mu)^2 + mean(v) dof(n) + SS_R + drift_D + drift_R`,
///
/// `dof(n)` the filter's [`crate::sensor::physics::LowpassTruth::effective_dof`] (`n - 1`
/// white); the reference's interpolated noise `SS_R = sum_k v_R,k - Var(sum_k e_R,k) / n`
/// with `v_R,k = sum_j (R^T)_ij^2 sigma_R,j^2 ((1-f_k)^2 + f_k^2)` and the sum's
/// variance from the interpolation weights per reference sample (Sheppard's `lsb^2/12`
/// added to `sigma_R^2` for a dithered reference, a bound of `[0, lsb^2/12]` otherwise);
/// the drift within the hold as [`Random::drift_ss`]. Then `s^2 = sum_h E[SS_h] / N`.
///
/// `Var(SS)`: per sample `4 (mu_k - mean)^2 v_k + (m4_k - v_k^2) + 2 v_R^2 + 4 v_k v_R`,
/// times the filter's [`crate::sensor::physics::LowpassTruth::square_sum_factor`], and
/// the drift's cross term `4 E[SS_drift] mean(v)`; `sd(s) = sd(s^2) / (2 s)`. The drift's
/// own `SS` is far from normal (a Brownian bridge's `int (W - mean W)^2` is `sum lambda_k
/// chi2_1` with `lambda_1` 61 % of the mean; one long hold of every-term reads 4.9 times
/// its mean on seed 777): it is judged as one chi-square term with one degree of freedom
/// of the same mean, the heaviest tail a sum of such terms with that mean has, linearised
/// into `s` (`chi1_scale = E[SS_drift] / (2 s N)`; `sqrt` is concave, so above the truth
/// that overstates the spread).
#[allow(clippy::too_many_arguments)]
fn difference_noise_prediction(
    device: &SensorTruth,
    reference: &SensorTruth,
    device_unrounded: &Series,
    reference_twin: &Series,
    windows: &[[i64; 2]],
    offset_ns: f64,
    rt: &UnitQuaternion<f64>,
) -> [DifferenceNoise; 3] {
    let adc = crate::sensor::adc::Adc::new(device.range, device.bits, device.rounding);
    let (d, r) = (Random::of(device), Random::of(reference));
    let rt_m = rt.to_rotation_matrix().into_inner();
    let ref_dithered = dithered(reference);
    let ref_q = reference.lsb.powi(2) / 12.0;
    let sq_factor = device.lowpass.map_or(1.0, |l| l.square_sum_factor());
    std::array::from_fn(|i| {
        // The reference's per-axis noise variance rotated onto device axis i.
        let w2: [f64; 3] = std::array::from_fn(|j| rt_m[(i, j)].powi(2));
        let ref_var: f64 = (0..3)
            .map(|j| w2[j] * (r.sigma_out[j].powi(2) + if ref_dithered { ref_q } else { 0.0 }))
            .sum();
        let ref_span: f64 = if ref_dithered { 0.0 } else { ref_q };
        let (mut ss, mut var_ss, mut span, mut n_total) = (0.0, 0.0, 0.0, 0usize);
        let mut drift_total = 0.0;
        for w in windows {
            let mut mus = Vec::new();
            let mut vs = Vec::new();
            let mut m4s = Vec::new();
            let mut vrs = Vec::new();
            let mut weights: BTreeMap<usize, f64> = BTreeMap::new();
            for (t, y) in device_unrounded.t_ns.iter().zip(&device_unrounded.meas) {
                if *t < w[0] || *t >= w[1] {
                    continue;
                }
                let (Some(rk), Some((j, f))) = (
                    est::reference_at(reference_twin, *t as f64, offset_ns),
                    interpolation_weights(reference_twin, *t as f64, offset_ns),
                ) else {
                    continue;
                };
                let m = super::quantized::moments(&adc, y[i], d.sigma_out[i]);
                mus.push(m.mean - (rt * rk)[i]);
                vs.push(m.var);
                m4s.push(m.m4);
                vrs.push(ref_var * ((1.0 - f).powi(2) + f * f));
                *weights.entry(j).or_default() += 1.0 - f;
                *weights.entry(j + 1).or_default() += f;
            }
            let n = mus.len();
            if n == 0 {
                continue;
            }
            let nf = n as f64;
            n_total += n;
            let mean_mu = mus.iter().sum::<f64>() / nf;
            let mean_v = vs.iter().sum::<f64>() / nf;
            let dof = device
                .lowpass
                .map_or(nf - 1.0, |l| l.effective_dof(n as u64));
            let ss_ref = vrs.iter().sum::<f64>()
                - ref_var * weights.values().map(|x| x * x).sum::<f64>() / nf;
            let drift: f64 =
                d.drift_ss(i, n) + (0..3).map(|j| w2[j] * r.drift_ss(j, n)).sum::<f64>();
            let ss_det: f64 = mus.iter().map(|m| (m - mean_mu).powi(2)).sum();
            ss += ss_det + mean_v * dof + ss_ref + drift;
            span += ref_span * (nf - 1.0);
            for k in 0..n {
                let a2 = (mus[k] - mean_mu).powi(2);
                var_ss += sq_factor
                    * (4.0 * a2 * (vs[k] + vrs[k])
                        + (m4s[k] - vs[k].powi(2))
                        + 2.0 * vrs[k].powi(2)
                        + 4.0 * vs[k] * vrs[k]);
            }
            var_ss += 4.0 * drift * (mean_v + ref_var);
            drift_total += drift;
        }
        if n_total == 0 {
            return DifferenceNoise {
                s: f64::NAN,
                sd: f64::NAN,
                bound: f64::NAN,
                chi1_scale: 0.0,
            };
        }
        let nf = n_total as f64;
        let lo = (ss / nf).sqrt();
        let hi = ((ss + span) / nf).sqrt();
        let s = 0.5 * (lo + hi);
        let sd = if s > 0.0 {
            var_ss.sqrt() / nf / (2.0 * s)
        } else {
            0.0
        };
        DifferenceNoise {
            s,
            sd,
            bound: 0.5 * (hi - lo),
            chi1_scale: if s > 0.0 {
                drift_total / nf / (2.0 * s)
            } else {
                0.0
            },
        }
    })
}
