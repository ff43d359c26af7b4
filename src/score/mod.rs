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
//! | `bias` (gyroscope, no affine fit determined: holds and slews only) | the count-weighted mean of the holds' predicted means | `z(p)` times the sd of that mean |
//! | `noise_std` | Eq. 3.1 predicted (divide by N) | as `validate` |
//! | `orientation` | `(phi, theta)` of the pose's predicted mean re-aligned by Horn's converged rotation | `z(p)` times the sd through the tilt Jacobian |
//! | `random_walk`, `bias_instability`, `bias_field`, `g_sensitivity` | skipped (reason given) | |
//!
//! Sidak in two stages, so that what else an estimate holds never moves a tolerance: the
//! run confidence `c` is split over the `F` check families the dataset can be scored on
//! (one per quantity with a tolerance and sensor with truth, made or not: 6 for an
//! accelerometer, 5 for a gyroscope), each family getting `c_f = c^(1/F)`; a family with
//! `m` checks made gives each `p = c_f^(1/m)`. A correct estimator then passes the whole
//! run with probability at least `prod c_f = c` (exactly, for independent checks).
//! Skipped checks neither pass nor fail and are not counted.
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
pub mod hand;
pub mod reference;
pub mod rotating;

pub use estimate::{
    Estimate, EstimateError, MisalignmentKind, OrientationEstimate, ReferenceEstimate,
    ReferenceSensorEstimate, SensorEstimate, TurntableEstimate, TurntableSensorEstimate,
    parse_estimate,
};

use crate::dataset::read::{Dataset, SensorData};
use crate::frames::quat_from_wxyz;
use crate::scenario::SensorKind;
use crate::sensor::SensorTruth;
use crate::validate::check::{Measurement, Sidak};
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

/// A check family: one quantity of one sensor (`accelerometer.orientation` holds every
/// pose's two angles), with the confidence its checks share.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Family {
    /// The family's name, e.g. `accelerometer.misalignment`.
    pub family: CheckId,
    /// Checks made in it.
    pub checks: usize,
    /// Confidence of each of them: Sidak within the family, `family_confidence^(1/checks)`.
    pub per_check_confidence: f64,
}

/// What `score` adds to a check for the people reading it.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Detail {
    /// The estimate as the file wrote it, where the check compares an equivalent value
    /// (an orientation angle moved by 360 degrees to the truth's side).
    pub as_written: Option<f64>,
    /// The unit of the estimate, truth and tolerance (empty: dimensionless).
    pub unit: &'static str,
    /// For a failed check: each classic mistake whose correction makes the estimate pass
    /// the same tolerance.
    pub hints: Vec<String>,
    /// Why a check made cannot tell a wrong estimate from a right one.
    pub warning: Option<String>,
}

/// Every check of one estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct Scorecard {
    /// Confidence of the whole run.
    pub confidence: f64,
    /// Confidence of each check family: `confidence^(1/F)` over the `F` families this
    /// dataset's sensors can be scored on, made or not, so that what else an estimate
    /// holds never moves a family's tolerance.
    pub family_confidence: f64,
    /// The families with a check made, in check order.
    pub families: Vec<Family>,
    /// The checks, skipped ones included.
    pub checks: Vec<Check>,
    /// One per check, in the same order.
    pub details: Vec<Detail>,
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

    /// The family a check is in, if any check of it was made.
    pub fn family_of(&self, id: &CheckId) -> Option<&Family> {
        self.families.iter().find(|f| same_family(&f.family, id))
    }
}

/// The families of the checks made (`ids`, in order of first appearance), each with its
/// check count and Sidak per-check confidence within `family_confidence`.
fn families_of<'a>(ids: impl Iterator<Item = &'a CheckId>, family_confidence: f64) -> Vec<Family> {
    let mut families: Vec<Family> = Vec::new();
    for id in ids {
        match families.iter_mut().find(|f| same_family(&f.family, id)) {
            Some(f) => f.checks += 1,
            None => families.push(Family {
                family: family_id(id),
                checks: 1,
                per_check_confidence: 0.0,
            }),
        }
    }
    for f in &mut families {
        f.per_check_confidence = Sidak::over(family_confidence, f.checks).per_check_confidence;
    }
    families
}

fn same_family(a: &CheckId, b: &CheckId) -> bool {
    a.sensor == b.sensor && a.estimator == b.estimator && a.quantity == b.quantity
}

fn family_id(id: &CheckId) -> CheckId {
    id.with(Part::Whole)
}

/// The quantities with a derived tolerance, each a family per sensor (orientation for the
/// accelerometer only).
const FAMILIES: [Quantity; 6] = [
    Quantity::Misalignment,
    Quantity::Scale,
    Quantity::NonorthogonalityRad,
    Quantity::Bias,
    Quantity::NoiseStd,
    Quantity::Orientation,
];

fn family_count(kind: SensorKind) -> usize {
    match kind {
        SensorKind::Accelerometer => FAMILIES.len(),
        SensorKind::Gyroscope => FAMILIES.len() - 1,
    }
}

/// CI requirements on a scorecard beyond "no check failed".
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Gate {
    /// Check names (or name prefixes at a dot, e.g. `accelerometer.noise_std`) of which at
    /// least one check must be made.
    pub require: Vec<String>,
    /// Fewest checks made.
    pub min_checks: usize,
    /// Accept an estimate that makes no check at all.
    pub allow_empty: bool,
}

impl Gate {
    /// What fails CI besides failed checks: unknown top-level keys (a misspelt sensor
    /// makes no check), required checks not made, too few checks. Empty when none.
    pub fn problems(&self, card: &Scorecard, estimate: &Estimate) -> Vec<String> {
        let mut out = Vec::new();
        for key in &estimate.other_keys {
            out.push(format!(
                "unknown top-level key `{key}` (nearest known: `{}`): its contents were not scored; known keys are {}",
                estimate::nearest_top_level_key(key),
                estimate::TOP_LEVEL_KEYS.map(|k| format!("`{k}`")).join(", ")
            ));
        }
        let made: Vec<String> = card
            .checks
            .iter()
            .filter(|c| c.measured.is_some() && Tally::of(&c.status) != Tally::Skipped)
            .map(|c| c.check.to_string())
            .collect();
        for want in &self.require {
            let hit = |name: &String| {
                name == want
                    || name
                        .strip_prefix(want.as_str())
                        .is_some_and(|r| r.starts_with('.'))
            };
            if !made.iter().any(hit) {
                let named = card.checks.iter().find(|c| {
                    let n = c.check.to_string();
                    hit(&n) || family_id(&c.check).to_string() == *want
                });
                out.push(match named {
                    Some(c) => format!(
                        "--require {want}: no such check was made ({}: {})",
                        c.check, c.note
                    ),
                    None => format!(
                        "--require {want}: no check of that name exists for this dataset (names look like `accelerometer.misalignment`, `gyroscope.noise_std.x`)"
                    ),
                });
            }
        }
        if made.len() < self.min_checks {
            out.push(format!(
                "--min-checks {}: only {} checks made",
                self.min_checks,
                made.len()
            ));
        }
        if made.is_empty() && !self.allow_empty {
            out.push(
                "no check was made: the estimate holds none of the quantities this dataset can score (--allow-empty accepts that)"
                    .into(),
            );
        }
        out
    }
}

fn skipped(id: CheckId, note: impl Into<String>) -> Item {
    Item::not_made(id, Status::Skipped(note.into()))
}

fn not_applicable(id: CheckId, why: impl Into<String>) -> Item {
    Item::not_made(id, Status::NotApplicable(why.into()))
}

/// What one sensor's checks are derived from, computed once for the estimate and its
/// reinterpretations.
struct Context<'a> {
    data: SensorData,
    truth: &'a SensorTruth,
    pred: Option<Prediction>,
    affine: Option<Result<crate::validate::calibration::Converged, String>>,
}

/// Scores `estimate` against the truth of `dataset` at run confidence `confidence`.
///
/// Each sensor is judged on its steady segments (as `analyze` does). Every quantity of
/// the estimate file's table is listed: a check, or skipped with the reason. The run's
/// confidence is split by Sidak over the check families the dataset can be scored on,
/// then within each family over its checks made.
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
    // A hand-held dataset is scored with the hand-held calibration's families and
    // tolerances (score::hand), whatever the estimate's protocol says.
    let turntable = rotating::Turntable::of(dataset, truth);
    if estimate.rotating_arm.is_some() && turntable.is_none() {
        return Err(EstimateError {
            field: "rotating_arm".into(),
            message: format!(
                "the dataset's arm protocol is {}, not rotating_arm: there is no rotating-arm fit (with truth) to score against",
                dataset.scenario.arm.protocol.name()
            ),
        }
        .into());
    }
    if let Some(field) = estimate
        .rotating_arm
        .as_ref()
        .and_then(rotating::unscorable_field)
    {
        return Err(EstimateError {
            field: field.into(),
            message: "a gyroscope has no radius or lever arm (a rigid body turns at the same rate at every point): only the accelerometer's are scored".into(),
        }
        .into());
    }
    let comparison_families = reference::family_count(dataset, truth);
    let reference_families = comparison_families
        + turntable
            .as_ref()
            .map_or(0, rotating::Turntable::family_count);
    if estimate.reference.is_some() && comparison_families == 0 {
        return Err(EstimateError {
            field: "reference".into(),
            message: "the dataset has no reference IMU (with truth) to score against".into(),
        }
        .into());
    }
    if let Some((field, kind)) = estimate
        .reference
        .as_ref()
        .and_then(|r| reference::unscorable_side(dataset, truth, r))
    {
        return Err(EstimateError {
            field,
            message: format!(
                "the dataset's device and reference IMU do not both have a {} (with truth) to score against",
                kind.key()
            ),
        }
        .into());
    }
    if let Some(p) = hand::protocol_of(dataset) {
        let card = hand::score_hand(dataset, truth, estimate, p, confidence, reference_families)?;
        return Ok(with_reference(card, dataset, truth, estimate, turntable));
    }
    if let Some(p) = hand::protocol_named(estimate) {
        return Err(EstimateError {
            field: "protocol".into(),
            message: format!(
                "{:?} (a hand-held calibration), but the dataset's arm protocol is {}: score it on the {} dataset it was made from",
                estimate.protocol.as_deref().unwrap_or(""),
                dataset.scenario.arm.protocol.name(),
                p.name()
            ),
        }
        .into());
    }
    let empty = SensorEstimate::default();
    let mut contexts = Vec::new();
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
        let ctx = Context::new(steady, t, &dataset.scenario);
        let absent = est.is_none();
        let est = est.unwrap_or(&empty);
        let sensor_items = ctx.items(est, absent)?;
        items.push(sensor_items);
        contexts.push((ctx, est));
    }
    let family_total: usize = contexts
        .iter()
        .map(|(c, _)| family_count(c.data.kind))
        .sum::<usize>()
        + reference_families;
    let family_confidence = confidence.powf(1.0 / family_total.max(1) as f64);
    let families = families_of(
        items.iter().flatten().filter_map(|i| match i {
            Item::Made(m) => Some(&m.id),
            Item::NotMade(_) => None,
        }),
        family_confidence,
    );
    let finish = |items: Vec<Item>| -> Vec<Check> {
        items
            .into_iter()
            .filter_map(|i| match i {
                Item::Made(m) => {
                    let f = families.iter().find(|f| same_family(&f.family, &m.id))?;
                    Some(m.finish(&Sidak::over(family_confidence, f.checks)))
                }
                Item::NotMade(c) => Some(c),
            })
            .collect()
    };
    let mut checks = Vec::new();
    let mut details = Vec::new();
    for ((ctx, est), sensor_items) in contexts.iter().zip(items) {
        let sensor_checks = finish(sensor_items);
        let mut sensor_details: Vec<Detail> =
            sensor_checks.iter().map(|c| ctx.detail(c, est)).collect();
        if sensor_checks.iter().any(Check::failed) {
            for (hint, variant) in hints::variants(ctx, est) {
                let Ok(variant_items) = ctx.items(&variant, false) else {
                    continue;
                };
                let variant_checks = finish(variant_items);
                for (c, d) in sensor_checks.iter().zip(sensor_details.iter_mut()) {
                    if c.failed()
                        && variant_checks
                            .iter()
                            .any(|v| v.check == c.check && v.passed())
                    {
                        d.hints.push(hint.clone());
                    }
                }
            }
        }
        checks.extend(sensor_checks);
        details.append(&mut sensor_details);
    }
    Ok(with_reference(
        Scorecard {
            confidence,
            family_confidence,
            families,
            checks,
            details,
        },
        dataset,
        truth,
        estimate,
        turntable,
    ))
}

/// `card` with the reference comparison's checks appended ([`reference`]), then the
/// rotating arm's (`turntable`, the run's checks [`score`] already made), each family at
/// the card's family confidence (its family count included them).
fn with_reference(
    mut card: Scorecard,
    dataset: &Dataset,
    truth: &std::collections::BTreeMap<SensorKind, SensorTruth>,
    estimate: &Estimate,
    turntable: Option<rotating::Turntable>,
) -> Scorecard {
    let (mut made, mut not) = reference::measurements(dataset, truth, estimate.reference.as_ref());
    if let Some(t) = turntable {
        let (m, n) = t.measurements(estimate.rotating_arm.as_ref());
        made.extend(m);
        not.extend(n);
    }
    let families = families_of(made.iter().map(|m| &m.id), card.family_confidence);
    let mut checks: Vec<Check> = made
        .into_iter()
        .filter_map(|m| {
            let f = families.iter().find(|f| same_family(&f.family, &m.id))?;
            Some(m.finish(&Sidak::over(card.family_confidence, f.checks)))
        })
        .collect();
    checks.extend(not);
    card.details.extend(reference::details(&checks));
    card.checks.extend(checks);
    card.families.extend(families);
    card
}

/// The run's made checks `run_made` with the estimate's values (`given`; the run's
/// tolerance kept), and those the estimate gives no value for, skipped: `(made, not made)`.
fn with_estimated_values(
    run_made: impl IntoIterator<Item = Measurement>,
    given: impl Fn(&CheckId) -> Option<f64>,
) -> (Vec<Measurement>, Vec<Check>) {
    let mut made = Vec::new();
    let mut not = Vec::new();
    for mut m in run_made {
        match given(&m.id) {
            Some(v) => {
                m.estimate = v;
                m.note = format!("{} (the run's tolerance)", m.note);
                made.push(m);
            }
            None => not.push(Check::not_made(
                m.id,
                Status::Skipped("not in the estimate".into()),
            )),
        }
    }
    (made, not)
}

/// The run's checks not made `not`, each saying so where the estimate gives it a value
/// (`given`): the value is not scored, for the run's reason.
fn noting_unscored_values(
    mut not: Vec<Check>,
    given: impl Fn(&CheckId) -> Option<f64>,
) -> Vec<Check> {
    for c in &mut not {
        if let Some(v) = given(&c.check) {
            c.note = format!(
                "{} (the estimate's {} is not scored)",
                c.note,
                crate::scenario::validate::number(v)
            );
        }
    }
    not
}

/// Fraction of its truth above which a tolerance is too wide for a check to tell.
pub const WIDE_TOLERANCE_FRACTION: f64 = 0.5;

impl Context<'_> {
    /// The unit, the value as written and a too-wide tolerance's warning of `c`.
    fn detail(&self, c: &Check, est: &SensorEstimate) -> Detail {
        let unit = match c.check.quantity {
            Quantity::Misalignment | Quantity::Orientation => "deg",
            Quantity::NonorthogonalityRad => "rad",
            Quantity::Bias | Quantity::NoiseStd => self.data.kind.unit(),
            _ => "",
        };
        let as_written = match (c.check.part, &est.orientation, c.measured) {
            (Part::Pose { segment, angle }, Some(poses), Some(m)) => poses
                .iter()
                .find(|p| p.segment == segment)
                .map(|p| match angle {
                    crate::validate::PoseAngle::Phi => p.phi_deg,
                    crate::validate::PoseAngle::Theta => p.theta_deg,
                })
                .filter(|w| *w != m.estimate),
            _ => None,
        };
        let ratio_scale = matches!(
            c.check.quantity,
            Quantity::NoiseStd | Quantity::Scale | Quantity::Bias | Quantity::NonorthogonalityRad
        );
        let warning = c.measured.filter(|_| ratio_scale).and_then(|m| {
            let fraction = m.tolerance / m.truth.abs();
            (m.truth != 0.0 && fraction > WIDE_TOLERANCE_FRACTION).then(|| {
                let why = if c.check.quantity == Quantity::NoiseStd {
                    "the windows' settling transient and quantization leave the noise this uncertain; start acquire_s after the settling"
                } else {
                    "these segments do not determine it better: too few poses, or noise large against it"
                };
                format!(
                    "cannot tell: the tolerance is {:.0}% of the truth, so an estimate off by half the truth passes too ({why})",
                    100.0 * fraction
                )
            })
        });
        Detail {
            as_written,
            unit,
            hints: Vec::new(),
            warning,
        }
    }
}

/// The classic mistakes, each as the estimate corrected for it: a failed check whose
/// corrected estimate passes the same tolerance names the mistake.
mod hints {
    use super::{Context, SensorEstimate};
    use crate::estimate::tilt;
    use crate::scenario::SensorKind;

    /// Standard gravity, m/s^2 (the manifest's g).
    const STANDARD_G: f64 = 9.80665;
    /// The rounded constant estimators often use instead.
    const ROUNDED_G: f64 = 9.81;

    fn scaled(v: Option<[f64; 3]>, k: f64) -> Option<[f64; 3]> {
        v.map(|a| a.map(|x| x * k))
    }

    pub(super) fn variants(ctx: &Context, est: &SensorEstimate) -> Vec<(String, SensorEstimate)> {
        let unit = ctx.data.kind.unit();
        let mut out = Vec::new();
        if let Some([a, b, c, d]) = est.misalignment_quat {
            out.push((
                "matches if the quaternion is read as [x, y, z, w]: the file wants [w, x, y, z]"
                    .to_string(),
                SensorEstimate {
                    misalignment_quat: Some([d, a, b, c]),
                    ..est.clone()
                },
            ));
            out.push((
                "matches as the inverse rotation: the file wants R_SA (A -> S), not R_AS"
                    .to_string(),
                SensorEstimate {
                    misalignment_quat: Some([a, -b, -c, -d]),
                    ..est.clone()
                },
            ));
        }
        // The opposite sign: of the bias, and of the gravity direction a pose was read
        // from (specific force instead of imubench's reading).
        let flipped_poses = est.orientation.as_ref().map(|poses| {
            poses
                .iter()
                .map(|p| {
                    let psi = ctx
                        .data
                        .segments
                        .iter()
                        .find(|s| s.segment == p.segment)
                        .map_or(0.0, |s| s.psi_deg);
                    let g = -tilt::gravity_in_arm(p.phi_deg, psi, p.theta_deg);
                    let t = tilt::tilt_from_gravity(&g, psi);
                    super::OrientationEstimate {
                        segment: p.segment,
                        phi_deg: t.map_or(f64::NAN, |t| t.phi_deg),
                        theta_deg: t.map_or(f64::NAN, |t| t.theta_deg),
                    }
                })
                .collect()
        });
        if est.bias.is_some() || est.orientation.is_some() {
            out.push((
                match ctx.data.kind {
                    SensorKind::Accelerometer => "matches with the opposite sign: imubench's reading is gravity's direction (+1 g up the axis at rest), minus the specific force of EuRoC/Kalibr/ROS (docs/score.md, conventions)",
                    SensorKind::Gyroscope => "matches with the opposite sign",
                }
                .to_string(),
                SensorEstimate {
                    bias: scaled(est.bias, -1.0),
                    orientation: flipped_poses,
                    ..est.clone()
                },
            ));
        }
        if let (Some(noise), Some(pred)) = (est.noise_std, &ctx.pred) {
            let n: f64 = pred.segment_counts().iter().sum();
            let k = pred.segment_counts().len() as f64;
            if n > k {
                let r = (n / (n - k)).sqrt();
                out.push((
                    format!("matches if divided by N rather than N - k: a ratio of sqrt(N/(N-k)) = {r:.5} (N = {n}, k = {k}); Eq. 3.1 divides by N"),
                    SensorEstimate { noise_std: Some(noise.map(|x| x / r)), ..est.clone() },
                ));
            }
        }
        if est.bias.is_some() || est.noise_std.is_some() {
            for (k, what) in [
                (
                    1e-3,
                    format!(
                        "a factor 1000: the estimate is in milli-{unit} (mg vs g), the file wants {unit}"
                    ),
                ),
                (
                    1e3,
                    format!(
                        "a factor 1/1000: the estimate is in kilo-units of {unit}, or divided by 1000 twice"
                    ),
                ),
            ] {
                out.push((
                    format!("matches with {what}"),
                    SensorEstimate {
                        bias: scaled(est.bias, k),
                        noise_std: scaled(est.noise_std, k),
                        ..est.clone()
                    },
                ));
            }
        }
        if ctx.data.kind == SensorKind::Accelerometer
            && (est.bias.is_some() || est.noise_std.is_some() || est.scale.is_some())
        {
            for (k, what) in [
                (
                    ROUNDED_G / STANDARD_G,
                    "divided by 9.80665 where 9.81 was used to convert",
                ),
                (
                    STANDARD_G / ROUNDED_G,
                    "divided by 9.81: the manifest's g is 9.80665 m/s^2",
                ),
            ] {
                out.push((
                    format!(
                        "matches with a factor 9.81/9.80665 (another gravity constant: {what})"
                    ),
                    SensorEstimate {
                        bias: scaled(est.bias, k),
                        noise_std: scaled(est.noise_std, k),
                        scale: est.scale.map(|a| a.map(|s| (1.0 + s) * k - 1.0)),
                        ..est.clone()
                    },
                ));
            }
        }
        if est.nonorthogonality_rad.is_some() {
            out.push((
                "matches if read as degrees: the field nonorthogonality_rad is in radians"
                    .to_string(),
                SensorEstimate {
                    nonorthogonality_rad: scaled(est.nonorthogonality_rad, 1f64.to_radians()),
                    ..est.clone()
                },
            ));
        }
        if let Some(poses) = &est.orientation {
            out.push((
                "matches if read as radians: phi_deg and theta_deg are in degrees".to_string(),
                SensorEstimate {
                    orientation: Some(
                        poses
                            .iter()
                            .map(|p| super::OrientationEstimate {
                                segment: p.segment,
                                phi_deg: p.phi_deg.to_degrees(),
                                theta_deg: p.theta_deg.to_degrees(),
                            })
                            .collect(),
                    ),
                    ..est.clone()
                },
            ));
        }
        out
    }
}

const NOT_IN_ESTIMATE: &str = "not in the estimate";

impl<'a> Context<'a> {
    fn new(data: SensorData, truth: &'a SensorTruth, scenario: &crate::scenario::Scenario) -> Self {
        let (pred, affine) = if data.segments.is_empty() {
            (None, None)
        } else {
            let pred = Prediction::new(data.kind, &data, truth, scenario);
            let affine = pred.affine_calibration().map_err(|e| e.to_string());
            (Some(pred), Some(affine))
        };
        Context {
            data,
            truth,
            pred,
            affine,
        }
    }

    /// The checks of one sensor, in the order of the file format's table.
    fn items(&self, est: &SensorEstimate, sensor_absent: bool) -> Result<Vec<Item>, ScoreError> {
        let (data, truth) = (&self.data, self.truth);
        let key = data.kind.key();
        let name = |q: Quantity| CheckId::new(data.kind, Estimator::Thesis, q, Part::Whole);
        let left_out = if sensor_absent {
            format!("{NOT_IN_ESTIMATE} (no `{key}` entry)")
        } else {
            NOT_IN_ESTIMATE.to_string()
        };
        let mut items = Vec::new();
        let (Some(pred), Some(affine)) = (&self.pred, &self.affine) else {
            let why = "not applicable: no steady segment with used rows in this dataset";
            for q in QUANTITIES {
                items.push(if est.has(q) {
                    not_applicable(name(q), why)
                } else {
                    skipped(name(q), left_out.as_str())
                });
            }
            return Ok(items);
        };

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
                    pred,
                    "full_calibration",
                ))),
                Err(why) => items.push(not_applicable(misalignment, why.clone())),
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
                // A Ferraris-style session: the holds alone determine a rate sensor's
                // bias.
                (Some(v), Err(why)) if q == Quantity::Bias => {
                    match pred.static_bias(v, truth.bias) {
                        Some(checks) if data.kind == SensorKind::Gyroscope => {
                            items.extend(checks.into_iter().map(Item::Made))
                        }
                        _ => items.push(not_applicable(name(q), why.clone())),
                    }
                }
                (Some(_), Err(why)) => items.push(not_applicable(name(q), why.clone())),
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
                items.extend(
                    pred.noise_std(v, truth.noise_std, &note)
                        .into_iter()
                        .map(Item::Made),
                );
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
            Some(poses) => items.extend(orientation_items(data, pred, poses)?),
        }
        Ok(items)
    }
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
