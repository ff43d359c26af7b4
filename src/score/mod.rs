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
//! use imubench::{analysis, dataset, pipeline, scenario, score};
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
//! pipeline::write_dataset(&loaded, &dir).unwrap();
//! let ds = dataset::read::read_dataset(&dir).unwrap();
//!
//! // An external estimate, here imubench's own Horn result and Eq. 3.1 noise.
//! let own = analysis::analyze(&ds, 0.99).unwrap();
//! let est = score::Estimate::from_report(&own);
//! let card = score::score(&ds, &est, 0.99).unwrap();
//! assert!(card.passed(), "{}", card.to_text());
//! assert!(card.checks.iter().any(|c| c.check.to_string() == "accelerometer.misalignment"));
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
use crate::frames::quat_from_wxyz;
use crate::scenario::SensorKind;
use crate::sensor::SensorTruth;
use crate::validate::{Check, CheckId, Estimator, Item, Part, Prediction, Quantity, Status};
use serde::Serialize;

pub use crate::validate::orientation::MAX_LINEAR_SD_DEG;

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

/// How `score` counts a check: made and passed, made and failed, or not made (not
/// applicable, or skipped: both are `skipped` in its outputs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Tally {
    /// `|estimate - truth| <= tolerance`.
    Pass,
    /// `|estimate - truth| > tolerance`.
    Fail,
    /// Not checked: left out of the estimate, or no honest tolerance (the note says why).
    Skipped,
}

impl Tally {
    /// How `status` is counted.
    pub fn of(status: &Status) -> Tally {
        match status {
            Status::Pass => Tally::Pass,
            Status::Fail => Tally::Fail,
            Status::NotApplicable(_) | Status::Skipped(_) => Tally::Skipped,
        }
    }
}

/// Every check of one estimate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scorecard {
    /// Confidence of the whole run.
    pub confidence: f64,
    /// Confidence of each check made (Sidak over the checks made).
    pub per_check_confidence: f64,
    /// The checks, skipped ones included (`{check, status, estimate, truth, tolerance,
    /// note}` each).
    #[serde(serialize_with = "serialize_score_checks")]
    pub checks: Vec<Check>,
}

fn serialize_score_checks<S: serde::Serializer>(checks: &[Check], s: S) -> Result<S::Ok, S::Error> {
    #[derive(Serialize)]
    struct Line<'a> {
        check: &'a CheckId,
        status: Tally,
        estimate: Option<f64>,
        truth: Option<f64>,
        tolerance: Option<f64>,
        note: &'a str,
    }
    s.collect_seq(checks.iter().map(|c| Line {
        check: &c.check,
        status: Tally::of(&c.status),
        estimate: c.measured.map(|m| m.estimate),
        truth: c.measured.map(|m| m.truth),
        tolerance: c.measured.map(|m| m.tolerance),
        note: &c.note,
    }))
}

impl Scorecard {
    /// True if no check failed (skipped ones do not count).
    pub fn passed(&self) -> bool {
        !self.checks.iter().any(Check::failed)
    }

    /// How many checks count as `tally`.
    pub fn count(&self, tally: Tally) -> usize {
        self.checks
            .iter()
            .filter(|c| Tally::of(&c.status) == tally)
            .count()
    }
}

fn skipped(id: CheckId, note: impl Into<String>) -> Item {
    Item::not_made(id, Status::Skipped(note.into()))
}

fn not_applicable(id: CheckId, why: impl Into<String>) -> Item {
    Item::not_made(id, Status::NotApplicable(why.into()))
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
    let (sidak, checks) = crate::validate::check::finish(confidence, items);
    Ok(Scorecard {
        confidence,
        per_check_confidence: sidak.per_check_confidence,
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
    let name = |q: Quantity| CheckId::new(data.kind, Estimator::Thesis, q, Part::Whole);
    let left_out = if sensor_absent {
        format!("{NOT_IN_ESTIMATE} (no `{key}` entry)")
    } else {
        NOT_IN_ESTIMATE.to_string()
    };
    let mut items = Vec::new();
    if data.segments.is_empty() {
        let why = "not applicable: no steady segment with used rows in this dataset";
        for q in QUANTITIES {
            items.push(if est.has(q) {
                not_applicable(name(q), why)
            } else {
                skipped(name(q), left_out.as_str())
            });
        }
        return Ok(items);
    }
    let pred = Prediction::new(data.kind, data, truth, scenario);
    let affine = pred.affine_calibration();

    // Misalignment.
    let misalignment = name(Quantity::Misalignment);
    match est.misalignment_quat.and_then(quat_from_wxyz) {
        None => items.push(skipped(misalignment, left_out.as_str())),
        Some(q) => match est.misalignment_kind.unwrap_or_default() {
            MisalignmentKind::Horn => match pred.horn_misalignment(&q) {
                Some(p) => items.push(Item::Made(p)),
                None => items.push(not_applicable(
                    misalignment,
                    "not applicable: Horn's rotation is not determined by these segments (all of them point one way)",
                )),
            },
            MisalignmentKind::FullCalibration => match &affine {
                Ok(a) => items.push(Item::Made(a.misalignment(
                    Estimator::Thesis,
                    &q,
                    &pred,
                    "full_calibration",
                ))),
                Err(why) => items.push(not_applicable(misalignment, why.to_string())),
            },
        },
    }
    // Scale, non-orthogonality, bias: the affine calibration.
    for (q, value) in [
        (Quantity::Scale, est.scale),
        (Quantity::NonorthogonalityRad, est.nonorthogonality_rad),
        (Quantity::Bias, est.bias),
    ] {
        match (value, &affine) {
            (None, _) => items.push(skipped(name(q), left_out.as_str())),
            (Some(_), Err(why)) => items.push(not_applicable(name(q), why.to_string())),
            (Some(v), Ok(a)) => {
                for j in 0..3 {
                    items.push(Item::Made(a.parameter(
                        Estimator::Thesis,
                        q,
                        j,
                        v[j],
                        truth,
                    )));
                }
            }
        }
    }
    // Noise (Eq. 3.1).
    match est.noise_std {
        None => items.push(skipped(name(Quantity::NoiseStd), left_out.as_str())),
        Some(v) => {
            let n: f64 = pred.segment_counts().iter().sum();
            let k = pred.segment_counts().len() as f64;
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
            Quantity::RandomWalk,
            est.random_walk.is_some(),
            format!(
                "no tolerance derived: a random-walk estimate's error depends on the method (Allan-deviation cluster times, fit range), which the file does not state; injected {:?}",
                truth.random_walk
            ),
        ),
        (
            Quantity::BiasInstability,
            est.bias_instability.is_some(),
            format!(
                "no tolerance derived: a Gauss-Markov estimate's error depends on the method and needs recordings many correlation times long; injected {:?}",
                truth.bias_instability
            ),
        ),
        (
            Quantity::BiasField,
            est.bias_field.is_some(),
            format!(
                "no tolerance derived yet: the field's coefficients depend on the joint model fitted with them (degree, whether b0, scale and rotation are fitted together), which this version does not define; injected degree {}",
                truth.bias_field.degree
            ),
        ),
        (
            Quantity::GSensitivity,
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
    let orientation = name(Quantity::Orientation);
    match &est.orientation {
        None => items.push(skipped(orientation, left_out.as_str())),
        Some(_) if data.kind != SensorKind::Accelerometer => items.push(not_applicable(
            orientation,
            "not applicable: orientation from gravity is an accelerometer estimate",
        )),
        Some(poses) => items.extend(orientation_items(data, &pred, poses)?),
    }
    Ok(items)
}

/// The quantities of a sensor entry, in the order checks are listed.
const QUANTITIES: [Quantity; 10] = [
    Quantity::Misalignment,
    Quantity::Scale,
    Quantity::NonorthogonalityRad,
    Quantity::Bias,
    Quantity::NoiseStd,
    Quantity::RandomWalk,
    Quantity::BiasInstability,
    Quantity::BiasField,
    Quantity::GSensitivity,
    Quantity::Orientation,
];

impl SensorEstimate {
    fn has(&self, q: Quantity) -> bool {
        match q {
            Quantity::Misalignment => self.misalignment_quat.is_some(),
            Quantity::Scale => self.scale.is_some(),
            Quantity::NonorthogonalityRad => self.nonorthogonality_rad.is_some(),
            Quantity::Bias => self.bias.is_some(),
            Quantity::NoiseStd => self.noise_std.is_some(),
            Quantity::RandomWalk => self.random_walk.is_some(),
            Quantity::BiasInstability => self.bias_instability.is_some(),
            Quantity::BiasField => self.bias_field.is_some(),
            Quantity::GSensitivity => self.g_sensitivity.is_some(),
            _ => self.orientation.is_some(),
        }
    }
}

/// Each pose of the estimate against the static segment it names.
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
        match pred.orientation(index, &data.segments[index], (pose.phi_deg, pose.theta_deg)) {
            Ok(checks) => items.extend(checks.map(Item::Made)),
            Err(why) => {
                for angle in [
                    crate::validate::PoseAngle::Phi,
                    crate::validate::PoseAngle::Theta,
                ] {
                    let id = CheckId::new(
                        data.kind,
                        Estimator::Thesis,
                        Quantity::Orientation,
                        Part::Pose {
                            segment: pose.segment,
                            angle,
                        },
                    );
                    items.push(not_applicable(id, why.0.clone()));
                }
            }
        }
    }
    Ok(items)
}
