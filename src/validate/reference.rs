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
//! - **noise of the difference**: `E[s^2] <= s_twin^2 + (s_D^2 + s_R^2) (N - K) / N`
//!   (the interpolated reference's noise is at most its own), plus `lsb^2 / 12` of
//!   rounding per dithered converter and up to that per other (a bound); `sd(s) = s /
//!   sqrt(2 N)`.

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
    /// Dithered: the rounding adds `lsb^2 / 12` to a reading's variance; otherwise
    /// anywhere in `[0, lsb^2 / 12]` (the twin's own rounding is in its readings).
    dithered: bool,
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
            dithered,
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
    let predicted = est::benchmark(
        (td_a.as_ref(), td_g.as_ref()),
        (tr_a.as_ref(), tr_g.as_ref()),
        windows,
        gyro_rate,
    );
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
    for kind in SensorKind::ALL {
        let (Some(e), Some(p), Some((d, r))) =
            (bench.side(kind), predicted.side(kind), spread(kind))
        else {
            continue;
        };
        sensor_checks(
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
            &mut made,
        );
    }
    (made, not)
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
    made: &mut Vec<Measurement>,
) {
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
                return;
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
    let Some((sd_theta, mut bound_theta, sd_delta, bound_delta)) =
        rotation_spread(&u, sigma, bound_e, theta)
    else {
        return;
    };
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
            if let Ok(v) = est::against_reference(dev, re, windows, shifted, e.rotation_from) {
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
    let nf = n as f64;
    for i in 0..3 {
        let s_twin = p.difference_noise_std[i];
        // The reference's noise after interpolation is at most its own: f <= 1.
        let mut var = s_twin.powi(2) + (d.noise.powi(2) + r.noise.powi(2)) * (nf - k) / nf;
        let mut span = 0.0;
        for sp in [d, r] {
            if sp.dithered {
                var += sp.lsb.powi(2) / 12.0;
            } else {
                span += sp.lsb.powi(2) / 12.0;
            }
        }
        let lo = var.sqrt();
        let hi = (var + span).sqrt();
        let truth = 0.5 * (lo + hi);
        made.push(Measurement {
            id: id(kind, Quantity::NoiseStd, Part::Axis(Axis::of(i))),
            estimate: e.difference_noise_std[i],
            truth,
            injected: None,
            tolerance: Tolerance::Gaussian {
                normal_sd: hi / (2.0 * nf).sqrt(),
                chi3_sd: 0.0,
                bound: 0.5 * (hi - lo) + floor(truth),
                chi1_scale: 0.0,
            },
            note: format!(
                "reference: std of device - R^T reference within the holds ({unit}), {n} samples; truth sqrt(s_twin^2 + (s_D^2 + s_R^2)(N-K)/N + lsb^2/12 per dithered converter + [0, lsb^2/12] per other) (midpoint, half the span as bound); sd s / sqrt(2N)"
            ),
        });
    }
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
