//! Scoring an estimate of the reference comparison (issue 21): the time offset between
//! the two IMUs' streams, the rotation between their sensor frames and the device's bias
//! against the reference, each with the tolerance `imubench run` gives its own estimate
//! ([`crate::validate::reference`]: the noise-free twin's value, the random terms of both
//! sensors propagated). The tolerances depend on the dataset (its holds, noise, rounding,
//! drift), never on the estimate, so they are those of the run.
//!
//! Families (each `c^(1/F)` of the run's confidence, as in [`super::score`]): the time
//! offset, and per sensor both IMUs have, the rotation and the bias; the dataset fixes
//! their number ([`family_count`]), whether the estimate gives them or not.

use super::Detail;
use super::estimate::ReferenceEstimate;
use crate::analysis::{reference_benchmark, reference_windows};
use crate::dataset::read::Dataset;
use crate::scenario::SensorKind;
use crate::sensor::SensorTruth;
use crate::validate::check::Measurement;
use crate::validate::{Check, CheckId, Quantity};
use std::collections::BTreeMap;

/// The quantities scored, per check family.
const SCORED: [Quantity; 3] = [Quantity::TimeOffsetNs, Quantity::Rotation, Quantity::Bias];

/// The sensor kinds both IMUs of `dataset` have (with truth), none without a reference.
fn shared_kinds(dataset: &Dataset, truth: &BTreeMap<SensorKind, SensorTruth>) -> Vec<SensorKind> {
    let Some(own) = dataset
        .manifest
        .reference
        .as_ref()
        .and_then(|r| r.truth.as_ref())
    else {
        return Vec::new();
    };
    SensorKind::ALL
        .into_iter()
        .filter(|k| truth.contains_key(k) && own.contains_key(k))
        .collect()
}

/// The reference families `dataset` can be scored on: the offset (with both gyroscopes),
/// then a rotation and a bias per shared sensor.
pub fn family_count(dataset: &Dataset, truth: &BTreeMap<SensorKind, SensorTruth>) -> usize {
    let kinds = shared_kinds(dataset, truth);
    let offset = usize::from(kinds.contains(&SensorKind::Gyroscope));
    offset + 2 * kinds.len()
}

/// The first field of `est` naming a sensor the dataset's two IMUs do not both have
/// (with truth): it would be dropped unscored, so the caller refuses the file.
pub fn unscorable_side(
    dataset: &Dataset,
    truth: &BTreeMap<SensorKind, SensorTruth>,
    est: &ReferenceEstimate,
) -> Option<(String, SensorKind)> {
    let kinds = shared_kinds(dataset, truth);
    [
        (SensorKind::Accelerometer, est.accelerometer.is_some()),
        (SensorKind::Gyroscope, est.gyroscope.is_some()),
    ]
    .into_iter()
    .find(|(k, given)| *given && !kinds.contains(k))
    .map(|(k, _)| (format!("reference.{}", k.key()), k))
}

/// The estimate's value for the check `id`, if the file gives it.
fn given(est: &ReferenceEstimate, id: &CheckId) -> Option<f64> {
    let axis = match id.part {
        crate::validate::Part::Axis(a) => Some(a as usize),
        _ => None,
    };
    let side = match id.sensor {
        SensorKind::Accelerometer => est.accelerometer.as_ref(),
        SensorKind::Gyroscope => est.gyroscope.as_ref(),
    };
    match id.quantity {
        Quantity::TimeOffsetNs => est.time_offset_ns,
        Quantity::Rotation => Some(side?.rotation_deg?[axis?]),
        Quantity::Bias => Some(side?.bias?[axis?]),
        _ => None,
    }
}

/// The unit of a reference check's numbers.
pub fn unit(kind: SensorKind, q: Quantity) -> &'static str {
    match q {
        Quantity::TimeOffsetNs => "ns",
        Quantity::Rotation => "deg",
        // The rotating arm's checks share these details (score::rotating).
        Quantity::Scale | Quantity::Nonlinearity | Quantity::RadiusM | Quantity::LeverArmM => {
            super::rotating::unit(q)
        }
        _ => kind.unit(),
    }
}

/// The reference checks of `estimate` on `dataset`: `(made, not made)`, the made ones
/// unfinished (their Sidak split is the caller's). Empty without a reference.
pub fn measurements(
    dataset: &Dataset,
    truth: &BTreeMap<SensorKind, SensorTruth>,
    estimate: Option<&ReferenceEstimate>,
) -> (Vec<Measurement>, Vec<Check>) {
    let (Some(manifest), false) = (
        dataset.manifest.reference.as_ref(),
        shared_kinds(dataset, truth).is_empty(),
    ) else {
        return (Vec::new(), Vec::new());
    };
    let windows = reference_windows(dataset);
    let Some(bench) = reference_benchmark(dataset, &windows) else {
        return (Vec::new(), Vec::new());
    };
    let (run_made, run_not) = crate::validate::reference::reference_checks(
        &dataset.scenario,
        truth,
        manifest,
        &bench,
        &windows,
    );
    let empty = ReferenceEstimate::default();
    let est = estimate.unwrap_or(&empty);
    let mut not = super::noting_unscored_values(
        run_not
            .into_iter()
            .filter(|c| SCORED.contains(&c.check.quantity))
            .collect(),
        |id| given(est, id),
    );
    let (made, skipped) = super::with_estimated_values(
        run_made
            .into_iter()
            .filter(|m| SCORED.contains(&m.id.quantity)),
        |id| given(est, id),
    );
    not.extend(skipped);
    (made, not)
}

/// The details (units) of reference checks.
pub fn details(checks: &[Check]) -> Vec<Detail> {
    checks
        .iter()
        .map(|c| Detail {
            unit: unit(c.check.sensor, c.check.quantity),
            ..Detail::default()
        })
        .collect()
}
