//! Ideal inputs in frame A: what a perfect sensor on the tip would read.
//!
//! The accelerometer reads the gravity direction in its own frame in g (thesis Eq. 2.1:
//! `g_A = R_WA^T e_z`, so at theta = 0 it reads (0, 0, +1) g); with linear acceleration
//! `a` it would read `g_A - a_A / g` (imubench's sign; exporters convert). The gyroscope
//! reads the angular velocity of A relative to W, in A, deg/s.

use crate::arm::ArmState;
use crate::frames::{Arm, Vec3, World};
use crate::scenario::SensorKind;

/// One sample's physical inputs in the (actual) arm frame A.
#[derive(Debug, Clone, Copy)]
pub struct Inputs {
    /// What the sensor measures: gravity direction (accelerometer, g) or angular rate (gyroscope, deg/s).
    pub x_a: Vec3<Arm>,
    /// Gravity direction in A, unit vector (for the bias field).
    pub gravity_dir_a: Vec3<Arm>,
    /// Accelerometer input in g (for g-sensitivity).
    pub accel_a: Vec3<Arm>,
}

/// Gravity direction seen in A (unit vector): `R_WA^T e_z`.
pub fn gravity_dir_a(state: &ArmState) -> Vec3<Arm> {
    let down: Vec3<World> = Vec3::new(0.0, 0.0, 1.0);
    state.r_wa.inverse() * down
}

/// The ideal reading of a sensor kind in A (g or deg/s).
pub fn ideal_reading(kind: SensorKind, state: &ArmState) -> Vec3<Arm> {
    match kind {
        SensorKind::Accelerometer => gravity_dir_a(state),
        SensorKind::Gyroscope => state.omega_a_dps,
    }
}

/// The physical inputs of the error chain for a sensor kind at an (actual) arm state.
/// The sensor sits at the centre of rotation, so there is no linear acceleration.
pub fn inputs(kind: SensorKind, state: &ArmState) -> Inputs {
    let g = gravity_dir_a(state);
    Inputs {
        x_a: ideal_reading(kind, state),
        gravity_dir_a: g,
        accel_a: g,
    }
}
