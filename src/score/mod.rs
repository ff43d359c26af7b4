//! Scoring estimates imubench did not make (`imubench score`): each quantity of an
//! estimate file ([`Estimate`], `docs/score.md`) against the manifest's truth, with the
//! tolerance derivation of [`crate::validate`] (shared code, not a copy): a tolerance
//! depends on the dataset's noise, quantization, pose count and what the estimator's
//! model can see, not on who estimated.
//!
//! | check | compared with | tolerance |
//! | --- | --- | --- |
//! | `misalignment` (`horn`) | the rotation Horn converges to on the predicted means | `sqrt(chi2_3(p) lambda_max(C_horn))` |
//! | `misalignment` (`full_calibration`) | the `R_SA` of the affine least-squares calibration on the predicted means | `sqrt(chi2_3(p) lambda_max(C_rot))`, `C_rot` from the LS covariance |
//! | `scale`, `nonorthogonality_rad`, `bias` | the same affine fit | `z(p)` times the delta-method sd |
//! | `noise_std` | Eq. 3.1 predicted (divide by N) | as `validate` |
//! | `orientation` | `(phi, theta)` of the pose's predicted mean re-aligned by Horn's converged rotation | `z(p)` times the sd through the tilt Jacobian |
//! | `random_walk`, `bias_instability`, `bias_field`, `g_sensitivity` | skipped (reason given) | |
//!
//! Sidak over the checks made: with `m` checks and run confidence `c`, each uses
//! `p = c^(1/m)`. Skipped checks neither pass nor fail and are not counted.
//!
//! # Example
//! ```
//! use imubench::{dataset, report, scenario, score};
//! let text = r#"
//! [scenario]
//! name = "tiny"
//! seed = 1
//! [arm]
//! protocol = "static_grid"
//! phi_deg = { from = -60, to = 60, count = 3 }
//! theta_deg = { from = -150, to = 150, count = 6 }
//! psi_deg = 0.0
//! hold_s = 1.0
//! acquire_s = [0.2, 1.0]
//! [accelerometer]
//! range_g = 2.0
//! bits = 12
//! rate_hz = 50.0
//! noise_std_mg = 1.0
//! misalignment_deg = [1.0, -2.0, 0.5]
//! "#;
//! let loaded = scenario::load_str(text, "tiny.toml".as_ref(), &[]).unwrap();
//! let dir = std::env::temp_dir().join(format!("imubench-doctest-score-{}", std::process::id()));
//! let _ = std::fs::remove_dir_all(&dir);
//! dataset::write_dataset(&loaded, &dir).unwrap();
//! let ds = dataset::read::read_dataset(&dir).unwrap();
//!
//! // An external estimate, here imubench's own Horn result and Eq. 3.1 noise.
//! let own = report::build(&ds, 0.99).unwrap();
//! let est = score::Estimate::from_report(&own);
//! let card = score::score(&ds, &est, 0.99).unwrap();
//! assert!(card.passed(), "{}", card.to_text());
//! assert!(card.checks.iter().any(|c| c.check == "accelerometer.misalignment"));
//!
//! // Or from the file format.
//! let bad = score::parse_estimate(r#"{"accelerometer": {"misalignment_quat": [1, 0, 0, 0]}}"#).unwrap();
//! assert!(!score::score(&ds, &bad, 0.99).unwrap().passed());
//! std::fs::remove_dir_all(&dir).unwrap();
//! ```

pub mod estimate;
mod format;

pub use estimate::{
    Estimate, EstimateError, MisalignmentKind, OrientationEstimate, SensorEstimate, parse_estimate,
};

use crate::dataset::read::{Dataset, SensorData};
use crate::estimate::tilt;
use crate::frames::quat_from_wxyz;
use crate::scenario::SensorKind;
use crate::sensor::SensorTruth;
use crate::validate::calibration::Converged;
use crate::validate::{AXES, Pending, Prediction, sidak, skew};
use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

/// Why scoring could not start: exit 2 on the command line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScoreError {
    /// The estimate does not fit this dataset (or is malformed).
    #[error("estimate: {0}")]
    Estimate(#[from] EstimateError),
    /// The dataset is a recording: its manifest has no `truth`.
    #[error(
        "the dataset's manifest has no `truth` (a recording): there is nothing to score against"
    )]
    NoTruth,
    /// A confidence outside (0, 1).
    #[error("confidence {0}: must lie strictly between 0 and 1")]
    Confidence(f64),
}

/// The outcome of one check.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// `|estimate - truth| <= tolerance`.
    Pass,
    /// `|estimate - truth| > tolerance`.
    Fail,
    /// Not checked: left out of the estimate, or no honest tolerance (the note says why).
    Skipped,
}

/// One check of an external estimate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScoreCheck {
    /// Dotted name, e.g. `accelerometer.noise_std.x`.
    pub check: String,
    /// Pass, fail or skipped.
    pub status: Status,
    /// The estimate (for rotations: its angle from the reference rotation, degrees).
    pub estimate: Option<f64>,
    /// What a correct estimator converges to (for rotations: 0).
    pub truth: Option<f64>,
    /// Allowed `|estimate - truth|`.
    pub tolerance: Option<f64>,
    /// How the truth and tolerance were obtained, or why the check is skipped.
    pub note: String,
}

/// Every check of one estimate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scorecard {
    /// Confidence of the whole run.
    pub confidence: f64,
    /// Confidence of each check made (Sidak over the checks made).
    pub per_check_confidence: f64,
    /// The checks, skipped ones included.
    pub checks: Vec<ScoreCheck>,
}

impl Scorecard {
    /// True if no check failed (skipped ones do not count).
    pub fn passed(&self) -> bool {
        !self.checks.iter().any(|c| c.status == Status::Fail)
    }

    /// How many checks have `status`.
    pub fn count(&self, status: Status) -> usize {
        self.checks.iter().filter(|c| c.status == status).count()
    }
}

/// A check in the making: measured (its tolerance waits for the Sidak count) or skipped.
enum Item {
    Made(Pending),
    Skipped { check: String, note: String },
}

fn skipped(check: String, note: impl Into<String>) -> Item {
    Item::Skipped {
        check,
        note: note.into(),
    }
}

/// Scores `estimate` against the truth of `dataset` at run confidence `confidence`.
///
/// Each sensor is judged on its steady segments (as `analyze` does). Every quantity of
/// the estimate file's table is listed: a check, or skipped with the reason.
///
/// # Errors
/// [`ScoreError::NoTruth`] for a recording; [`ScoreError::Estimate`] when the estimate
/// names a sensor the dataset does not have, a unit other than the manifest's, or a pose
/// that is not a static segment of the dataset; [`ScoreError::Confidence`].
pub fn score(
    dataset: &Dataset,
    estimate: &Estimate,
    confidence: f64,
) -> Result<Scorecard, ScoreError> {
    if !(confidence > 0.0 && confidence < 1.0) {
        return Err(ScoreError::Confidence(confidence));
    }
    let truth = dataset.manifest.truth.as_ref().ok_or(ScoreError::NoTruth)?;
    estimate.check()?;
    for (key, _) in estimate.sensors() {
        if !truth.keys().any(|k| k.key() == key)
            || !dataset.sensors.iter().any(|s| s.kind.key() == key)
        {
            return Err(EstimateError {
                field: key.into(),
                message: format!("the dataset has no {key} (with truth) to score against"),
            }
            .into());
        }
    }
    let empty = SensorEstimate::default();
    let mut items = Vec::new();
    for data in &dataset.sensors {
        let key = data.kind.key();
        let Some(t) = truth.get(&data.kind) else {
            continue;
        };
        let est = match data.kind {
            SensorKind::Accelerometer => estimate.accelerometer.as_ref(),
            SensorKind::Gyroscope => estimate.gyroscope.as_ref(),
        };
        if let Some(unit) = est.and_then(|e| e.unit.as_ref())
            && *unit != t.kind.unit()
        {
            return Err(EstimateError {
                field: format!("{key}.unit"),
                message: format!("{unit:?}, but the manifest's unit is {:?}", t.kind.unit()),
            }
            .into());
        }
        let (steady, _) = data.steady();
        items.extend(sensor_items(
            &steady,
            t,
            &dataset.scenario,
            est.unwrap_or(&empty),
            est.is_none(),
        )?);
    }
    let made = items.iter().filter(|i| matches!(i, Item::Made(_))).count();
    let (p, z, sqrt_chi2) = sidak(confidence, made);
    let checks = items
        .into_iter()
        .map(|i| match i {
            Item::Made(pending) => {
                let c = pending.finish(z, sqrt_chi2);
                ScoreCheck {
                    check: c.check,
                    status: if c.pass { Status::Pass } else { Status::Fail },
                    estimate: Some(c.estimate),
                    truth: Some(c.truth),
                    tolerance: Some(c.tolerance),
                    note: c.note,
                }
            }
            Item::Skipped { check, note } => ScoreCheck {
                check,
                status: Status::Skipped,
                estimate: None,
                truth: None,
                tolerance: None,
                note,
            },
        })
        .collect();
    Ok(Scorecard {
        confidence,
        per_check_confidence: p,
        checks,
    })
}

const NOT_IN_ESTIMATE: &str = "not in the estimate";

/// The checks of one sensor, in the order of the file format's table.
fn sensor_items(
    data: &SensorData,
    truth: &SensorTruth,
    scenario: &crate::scenario::Scenario,
    est: &SensorEstimate,
    sensor_absent: bool,
) -> Result<Vec<Item>, ScoreError> {
    let key = data.kind.key();
    let name = |q: &str| format!("{key}.{q}");
    let left_out = if sensor_absent {
        format!("{NOT_IN_ESTIMATE} (no `{key}` entry)")
    } else {
        NOT_IN_ESTIMATE.to_string()
    };
    let mut items = Vec::new();
    if data.segments.is_empty() {
        let why = "not applicable: no steady segment with used rows in this dataset";
        for q in QUANTITIES {
            items.push(skipped(
                name(q),
                if est.has(q) { why } else { left_out.as_str() },
            ));
        }
        return Ok(items);
    }
    let pred = Prediction::new(data.kind, data, truth, scenario);
    let affine = Converged::new(&pred, 0, None);

    // Misalignment.
    match est.misalignment_quat.and_then(quat_from_wxyz) {
        None => items.push(skipped(name("misalignment"), left_out.as_str())),
        Some(q) => match est.misalignment_kind.unwrap_or_default() {
            MisalignmentKind::Horn => match pred.horn_misalignment(&q) {
                Some(p) => items.push(Item::Made(p)),
                None => items.push(skipped(
                    name("misalignment"),
                    "not applicable: Horn's rotation is not determined by these segments (all of them point one way)",
                )),
            },
            MisalignmentKind::FullCalibration => match &affine {
                Ok(a) => items.push(Item::Made(a.misalignment(
                    format!("{key}.misalignment"),
                    &q,
                    &pred,
                    "full_calibration",
                ))),
                Err(why) => items.push(skipped(name("misalignment"), why.clone())),
            },
        },
    }
    // Scale, non-orthogonality, bias: the affine calibration.
    for (q, value, offset, labels) in [
        ("scale", est.scale, 3, AXES),
        (
            "nonorthogonality_rad",
            est.nonorthogonality_rad,
            6,
            ["a", "b", "c"],
        ),
        ("bias", est.bias, 9, AXES),
    ] {
        match (value, &affine) {
            (None, _) => items.push(skipped(name(q), left_out.as_str())),
            (Some(_), Err(why)) => items.push(skipped(name(q), why.clone())),
            (Some(v), Ok(a)) => {
                let injected = match q {
                    "scale" => truth.scale,
                    "bias" => truth.bias,
                    _ => truth.nonorthogonality_rad,
                };
                for j in 0..3 {
                    items.push(Item::Made(a.parameter(
                        format!("{key}.{q}.{}", labels[j]),
                        v[j],
                        offset + j,
                        injected[j],
                    )));
                }
            }
        }
    }
    // Noise (Eq. 3.1).
    match est.noise_std {
        None => items.push(skipped(name("noise_std"), left_out.as_str())),
        Some(v) => {
            let n: f64 = pred.counts.iter().sum();
            let k = pred.counts.len() as f64;
            let note = format!(
                "Eq. 3.1 predicted from exact quantized-Gaussian moments per segment (plus half the settling residual's bound): deviations from each segment's mean over all N = {n} used samples of k = {k} segments, divided by N (an estimator dividing by N - k reads sqrt(N/(N-k)) = {:.5} times higher); after quantization, so not the manifest's pre-quantization noise_std {:?}; tolerance z(p) * sampling sd + half that bound",
                (n / (n - k).max(1.0)).sqrt(),
                truth.noise_std
            );
            items.extend(pred.noise_std(v, &note).into_iter().map(Item::Made));
        }
    }
    // Quantities without an estimator-independent tolerance.
    for (q, given, why) in [
        (
            "random_walk",
            est.random_walk.is_some(),
            format!(
                "no tolerance derived: a random-walk estimate's error depends on the method (Allan-deviation cluster times, fit range), which the file does not state; injected {:?}",
                truth.random_walk
            ),
        ),
        (
            "bias_instability",
            est.bias_instability.is_some(),
            format!(
                "no tolerance derived: a Gauss-Markov estimate's error depends on the method and needs recordings many correlation times long; injected {:?}",
                truth.bias_instability
            ),
        ),
        (
            "bias_field",
            est.bias_field.is_some(),
            format!(
                "no tolerance derived yet: the field's coefficients depend on the joint model fitted with them (degree, whether b0, scale and rotation are fitted together), which this version does not define; injected degree {}",
                truth.bias_field.degree
            ),
        ),
        (
            "g_sensitivity",
            est.g_sensitivity.is_some(),
            format!(
                "no tolerance derived: g-sensitivity needs a joint model of rate and acceleration that this version does not define; injected {:?}",
                truth.g_sensitivity
            ),
        ),
    ] {
        items.push(skipped(name(q), if given { why } else { left_out.clone() }));
    }
    // Orientation.
    match &est.orientation {
        None => items.push(skipped(name("orientation"), left_out.as_str())),
        Some(_) if data.kind != SensorKind::Accelerometer => items.push(skipped(
            name("orientation"),
            "not applicable: orientation from gravity is an accelerometer estimate",
        )),
        Some(poses) => items.extend(orientation_items(data, &pred, poses)?),
    }
    Ok(items)
}

/// The quantity keys of a sensor entry, in the order checks are listed.
const QUANTITIES: [&str; 10] = [
    "misalignment",
    "scale",
    "nonorthogonality_rad",
    "bias",
    "noise_std",
    "random_walk",
    "bias_instability",
    "bias_field",
    "g_sensitivity",
    "orientation",
];

impl SensorEstimate {
    fn has(&self, q: &str) -> bool {
        match q {
            "misalignment" => self.misalignment_quat.is_some(),
            "scale" => self.scale.is_some(),
            "nonorthogonality_rad" => self.nonorthogonality_rad.is_some(),
            "bias" => self.bias.is_some(),
            "noise_std" => self.noise_std.is_some(),
            "random_walk" => self.random_walk.is_some(),
            "bias_instability" => self.bias_instability.is_some(),
            "bias_field" => self.bias_field.is_some(),
            "g_sensitivity" => self.g_sensitivity.is_some(),
            _ => self.orientation.is_some(),
        }
    }
}

/// `(phi, theta)` of a gravity reading with psi fixed, the equivalent pair nearest `near`.
fn tilt_near(g: &Vector3<f64>, psi_deg: f64, near: (f64, f64)) -> Option<(f64, f64)> {
    let t = tilt::tilt_from_gravity(g, psi_deg)?;
    t.observable
        .then(|| tilt::nearest_equivalent(t.phi_deg, t.theta_deg, near.0, near.1))
}

/// Largest linearised sd of phi or theta (degrees) for which an orientation check is made:
/// beyond it the tilt map is too curved over the spread of the mean.
pub const MAX_LINEAR_SD_DEG: f64 = 1.0;

fn orientation_items(
    data: &SensorData,
    pred: &Prediction,
    poses: &[OrientationEstimate],
) -> Result<Vec<Item>, ScoreError> {
    let key = data.kind.key();
    let mut items = Vec::new();
    for (i, pose) in poses.iter().enumerate() {
        let Some(index) = data
            .segments
            .iter()
            .position(|s| s.segment == pose.segment && s.rate_dps == 0.0)
        else {
            return Err(EstimateError {
                field: format!("{key}.orientation[{i}].segment"),
                message: format!(
                    "{} is not a static segment with used rows in this dataset",
                    pose.segment
                ),
            }
            .into());
        };
        let seg = &data.segments[index];
        let name = |q: &str| format!("{key}.orientation.{}.{q}", pose.segment);
        let skip_both = |items: &mut Vec<Item>, why: &str| {
            for q in ["phi_deg", "theta_deg"] {
                items.push(skipped(name(q), why));
            }
        };
        let Some(r_conv) = pred.converged else {
            skip_both(
                &mut items,
                "not applicable: Horn's rotation is not determined by these segments",
            );
            continue;
        };
        let cmd = (seg.phi_deg, seg.theta_deg);
        let cmd_g = tilt::gravity_in_arm(seg.phi_deg, seg.psi_deg, seg.theta_deg);
        if cmd_g.x.hypot(cmd_g.y) < 1e-6 {
            skip_both(
                &mut items,
                "not applicable: the commanded gravity is along +z_A (theta = 0 or phi = +-90), where (phi, theta) is not determined",
            );
            continue;
        }
        let inv = r_conv.inverse();
        let m = pred.pred_means[index];
        let g = inv * m;
        let Some(conv) = tilt_near(&g, seg.psi_deg, cmd) else {
            skip_both(
                &mut items,
                "not applicable: the re-aligned mean is along +z_A",
            );
            continue;
        };
        // Covariance of the re-aligned mean, in A. Per sensor axis j the converter passes
        // an input offset with an effective gain k_j (k_j^2 = the offset part of the
        // mean's variance in the quadrature over the offset's variance; about 1 unless
        // the noise is far below one LSB). The offsets: the arm's per-pose rotation of the
        // input (repeatability, settling) with its full covariance
        // rot_var (|t|^2 I - t t^T) in A, turned into S by R_SA, and the drift. Plus the
        // white (quantized) noise of the mean, var / n, and Horn's error (left
        // perturbation delta: g_hat = R^-1 m + R^-1 [m]x delta).
        let p = &pred.pred[index];
        let r_inv = inv.to_rotation_matrix().into_inner();
        let n = pred.counts[index];
        let gain = Matrix3::from_diagonal(&Vector3::from_fn(|j, _| {
            let offset_var = (p.var_of_mean[j] - p.var[j] / n).max(0.0);
            if p.r_var[j] > 0.0 {
                (offset_var / p.r_var[j]).sqrt().max(1.0)
            } else {
                1.0
            }
        }));
        let r_sa = pred.injected.to_rotation_matrix().into_inner();
        let t = pred.truths[index];
        let rot_a = p.rot_var * (Matrix3::identity() * t.norm_squared() - t * t.transpose());
        let offset_s =
            gain * (r_sa * rot_a * r_sa.transpose() + Matrix3::from_diagonal(&p.drift_var)) * gain;
        let s = Matrix3::from_diagonal(&(p.var / n)) + offset_s;
        let a = r_inv * skew(&m);
        let cov_g = r_inv * s * r_inv.transpose() + a * pred.horn_cov * a.transpose();
        // Linearisation only holds well away from the unobservable point.
        let tilt_rad = g.x.hypot(g.y).atan2(g.z);
        if cov_g.trace().sqrt() > 0.1 * tilt_rad {
            skip_both(
                &mut items,
                "not applicable: the noise of the mean is not small against its tilt from +z_A, so no linear tolerance holds",
            );
            continue;
        }
        let mut jac = [[0.0; 3]; 2];
        let h = 1e-7;
        let mut ok = true;
        for k in 0..3 {
            let mut e = Vector3::zeros();
            e[k] = h;
            match (
                tilt_near(&(g + e), seg.psi_deg, conv),
                tilt_near(&(g - e), seg.psi_deg, conv),
            ) {
                (Some(u), Some(d)) => {
                    jac[0][k] = (u.0 - d.0) / (2.0 * h);
                    jac[1][k] = (u.1 - d.1) / (2.0 * h);
                }
                _ => ok = false,
            }
        }
        if !ok {
            skip_both(&mut items, "not applicable: tilt not differentiable here");
            continue;
        }
        let sds: [f64; 2] = std::array::from_fn(|row| {
            let jv = Vector3::from(jac[row]);
            (jv.transpose() * cov_g * jv)[(0, 0)].max(0.0).sqrt()
        });
        if sds[0].max(sds[1]) > MAX_LINEAR_SD_DEG {
            skip_both(
                &mut items,
                &format!(
                    "not applicable: near the unobservable point (sd through the tilt Jacobian {:.3} / {:.3} deg, above {MAX_LINEAR_SD_DEG} deg), where (phi, theta) is too nonlinear in the mean for a linear tolerance",
                    sds[0], sds[1]
                ),
            );
            continue;
        }
        let (est_phi, est_theta) =
            tilt::nearest_equivalent(pose.phi_deg, pose.theta_deg, conv.0, conv.1);
        for (q, e, c, row) in [
            ("phi_deg", est_phi, conv.0, 0),
            ("theta_deg", est_theta, conv.1, 1),
        ] {
            let sd = sds[row];
            let commanded = if row == 0 { cmd.0 } else { cmd.1 };
            items.push(Item::Made(Pending {
                check: name(q),
                estimate: e,
                truth: c,
                normal_sd: sd,
                chi3_sd: 0.0,
                bound: 0.0,
                chi1_var: 0.0,
                note: format!(
                    "from the pose's predicted mean re-aligned by the rotation Horn converges to, psi as commanded (of the equivalent pairs the nearest); commanded {commanded}, so the bias moves it by {:.4} deg; tolerance z(p) * sd of the mean's noise and Horn's error through the tilt Jacobian",
                    c - commanded
                ),
            }));
        }
    }
    Ok(items)
}
