//! Scoring an estimate of the rotating arm's fits (issue 21, protocol `rotating_arm`):
//! per sensor axis the accelerometer's scale, non-linearity, radius and lever arm, and the
//! gyroscope's scale and non-linearity, each with the tolerance `imubench run` gives its
//! own estimate ([`crate::validate::rotating`]: the same fit on the truth's chain, white
//! noise and quantization through the fit, the rounding bound, the arithmetic floor).
//! The tolerances depend on the dataset only, so they are the run's.
//!
//! Families (each `c^(1/F)` of the run's confidence, as in [`super::score`]): one per
//! sensor and quantity the run checks or lists not applicable; the dataset fixes their
//! number ([`Turntable::family_count`]), whether the estimate gives them or not.

use super::estimate::{TurntableEstimate, TurntableSensorEstimate};
use crate::dataset::read::Dataset;
use crate::scenario::{Protocol, SensorKind};
use crate::sensor::SensorTruth;
use crate::validate::check::Measurement;
use crate::validate::{Check, CheckId, Estimator, Part, Quantity};
use std::collections::BTreeMap;

/// The run's rotating-arm checks of a dataset: made (unfinished) and not made.
pub struct Turntable {
    made: Vec<Measurement>,
    not: Vec<Check>,
}

impl Turntable {
    /// The run's checks, for a `rotating_arm` dataset with truth; `None` otherwise.
    pub fn of(dataset: &Dataset, truth: &BTreeMap<SensorKind, SensorTruth>) -> Option<Turntable> {
        if dataset.scenario.arm.protocol != Protocol::RotatingArm {
            return None;
        }
        let (mut made, mut not) = (Vec::new(), Vec::new());
        if let Some(e) = crate::analysis::rotating_arm(dataset) {
            let (m, n) = crate::analysis::rotating_arm_checks(truth, dataset, &e);
            made.extend(m);
            not.extend(n);
        }
        if let (Some(g), Some(t)) = (
            crate::analysis::rotating_arm_gyroscope(dataset),
            truth.get(&SensorKind::Gyroscope),
        ) {
            let (m, n) = crate::validate::rotating::gyroscope_checks(t, &dataset.scenario, &g);
            made.extend(m);
            not.extend(n);
        }
        let ours = |e: Estimator| e == Estimator::RotatingArm;
        made.retain(|m| ours(m.id.estimator));
        not.retain(|c| ours(c.check.estimator));
        (!made.is_empty() || !not.is_empty()).then_some(Turntable { made, not })
    }

    /// The families: one per sensor and quantity the run checks or lists.
    pub fn family_count(&self) -> usize {
        let mut seen: Vec<(SensorKind, Quantity)> = Vec::new();
        for k in self
            .made
            .iter()
            .map(|m| (m.id.sensor, m.id.quantity))
            .chain(self.not.iter().map(|c| (c.check.sensor, c.check.quantity)))
        {
            if !seen.contains(&k) {
                seen.push(k);
            }
        }
        seen.len()
    }

    /// The checks of `estimate`: the run's made ones with the estimate's value (skipped
    /// where it gives none), then the run's not made ones with their reasons.
    pub fn measurements(
        self,
        estimate: Option<&TurntableEstimate>,
    ) -> (Vec<Measurement>, Vec<Check>) {
        let (made, mut not) = super::with_estimated_values(self.made, |id| given(estimate, id));
        not.extend(super::noting_unscored_values(self.not, |id| {
            given(estimate, id)
        }));
        (made, not)
    }
}

/// The first field of `estimate` the run has no check of for any dataset: a gyroscope's
/// radius or lever arm (a rigid body turns at the same rate at every point).
pub fn unscorable_field(estimate: &TurntableEstimate) -> Option<&'static str> {
    let g = estimate.gyroscope.as_ref()?;
    if g.radius_m.is_some() {
        Some("rotating_arm.gyroscope.radius_m")
    } else if g.lever_arm_m.is_some() {
        Some("rotating_arm.gyroscope.lever_arm_m")
    } else {
        None
    }
}

/// The estimate's value for the check `id`, if the file gives it.
fn given(estimate: Option<&TurntableEstimate>, id: &CheckId) -> Option<f64> {
    let estimate = estimate?;
    let Part::Axis(axis) = id.part else {
        return None;
    };
    let side: &TurntableSensorEstimate = match id.sensor {
        SensorKind::Accelerometer => estimate.accelerometer.as_ref()?,
        SensorKind::Gyroscope => estimate.gyroscope.as_ref()?,
    };
    let values = match id.quantity {
        Quantity::Scale => side.scale,
        Quantity::Nonlinearity => side.nonlinearity,
        Quantity::RadiusM => side.radius_m,
        Quantity::LeverArmM => side.lever_arm_m,
        _ => None,
    }?;
    Some(values[axis as usize])
}

/// The unit of a rotating-arm check's numbers.
pub fn unit(q: Quantity) -> &'static str {
    match q {
        Quantity::Nonlinearity => "% FS",
        Quantity::RadiusM | Quantity::LeverArmM => "m",
        _ => "",
    }
}
