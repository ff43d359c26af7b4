//! A reference IMU rigidly attached to the device under test (issue 21): its pose to the
//! device and the truth its chain is simulated with.
//!
//! The reference's own truth (in the manifest's `reference.truth`) is in its own frame R,
//! as a sensor's truth is in A: its `misalignment_quat` is `R_S'R`. Simulated on the
//! device's motion, the reference sensor therefore sees A's inputs through `R_S'A =
//! R_S'R R_RA`, from a point `lever_arm_m` (the pose's plus its own) away from A's origin,
//! and its sample stamped `t` measures the motion at `t + time_offset_ns` (the pose's plus
//! its own). [`ReferencePose::effective_truth`] folds the pose into the truth that way, so
//! the same chain (and the same physics stage) simulates both IMUs.

use super::SensorTruth;
use crate::frames::quat_to_wxyz;
use crate::rng::Source;
use crate::scenario::{ReferenceSpec, SensorKind};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// The reference's rigid pose relative to the device, as the manifest records it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferencePose {
    /// `R_RA` (A -> R), unit quaternion `[w, x, y, z]`.
    pub rotation_quat: [f64; 4],
    /// The reference's position relative to A's origin, in A, metres.
    pub lever_arm_m: [f64; 3],
    /// The reference's sample stamped `t` measures the motion at device time `t +
    /// time_offset_ns`.
    pub time_offset_ns: i64,
}

impl ReferencePose {
    /// The pose of a validated `[reference]`.
    pub fn of(spec: &ReferenceSpec) -> ReferencePose {
        let q = UnitQuaternion::from_scaled_axis(Vector3::from(spec.rotation_rotvec_rad));
        ReferencePose {
            rotation_quat: quat_to_wxyz(&q),
            lever_arm_m: spec.lever_arm_m,
            time_offset_ns: spec.time_offset_ns,
        }
    }

    /// `R_RA` as a rotation.
    pub fn r_ra(&self) -> UnitQuaternion<f64> {
        let [w, x, y, z] = self.rotation_quat;
        UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z))
    }

    /// The truth the reference sensor `own` (in R) is simulated with: `R_S'A = R_S'R
    /// R_RA`, the lever arms and time offsets added.
    pub fn effective_truth(&self, own: &SensorTruth) -> SensorTruth {
        let q = own.r_sa() * self.r_ra();
        let mut t = own.clone();
        t.misalignment_quat = quat_to_wxyz(&q);
        for i in 0..3 {
            t.lever_arm_m[i] += self.lever_arm_m[i];
        }
        t.time_offset_ns = own.time_offset_ns.saturating_add(self.time_offset_ns);
        t
    }

    /// Range-checks a manifest's pose; field paths relative to `reference.pose`.
    pub fn check(&self) -> Result<(), crate::scenario::validate::FieldError> {
        let fail = |field: &str, message: String| {
            Err(crate::scenario::validate::FieldError {
                field: field.to_string(),
                message,
            })
        };
        let q = self.rotation_quat;
        let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
        if !q.iter().all(|v| v.is_finite()) || (norm - 1.0).abs() > super::UNIT_QUATERNION_TOLERANCE
        {
            return fail(
                "rotation_quat",
                format!("{q:?} is not a unit quaternion [w, x, y, z]"),
            );
        }
        for (i, v) in self.lever_arm_m.iter().enumerate() {
            if !(v.is_finite() && v.abs() <= crate::scenario::validate::MAX_REFERENCE_LEVER_ARM_M) {
                return fail(
                    &format!("lever_arm_m.{i}"),
                    format!(
                        "{v} is out of range: allowed -{m}..={m}",
                        m = crate::scenario::validate::MAX_REFERENCE_LEVER_ARM_M
                    ),
                );
            }
        }
        if self.time_offset_ns.unsigned_abs() as f64
            > crate::scenario::validate::MAX_REFERENCE_OFFSET_NS
        {
            return fail(
                "time_offset_ns",
                format!(
                    "{} is out of range: allowed +-{}",
                    self.time_offset_ns,
                    crate::scenario::validate::MAX_REFERENCE_OFFSET_NS
                ),
            );
        }
        Ok(())
    }
}

/// The random-stream source of reference sensor `kind` (3 and 4).
pub fn source(kind: SensorKind) -> Source {
    match kind {
        SensorKind::Accelerometer => Source::ReferenceAccelerometer,
        SensorKind::Gyroscope => Source::ReferenceGyroscope,
    }
}

/// The reference's file for sensor `kind`: `ref_accel.csv`, `ref_gyro.csv`.
pub fn file_name(kind: SensorKind) -> String {
    format!("ref_{}", kind.file_name())
}
