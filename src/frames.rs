//! Frames in types: vectors and rotations that carry the frame they live in.
//!
//! Three frames run through imubench (see the crate docs): the world (robot) frame
//! [`World`] with Z down along gravity, the arm-tip / phone frame [`Arm`], and the frame
//! of a sensor's sensitive axes [`Sensor`]. A [`Vec3<F>`] is a vector expressed in frame
//! `F`; a [`Rot<To, From>`] maps vectors of `From` into `To`, so `R_SA * g_A` is a
//! `Vec3<Sensor>` and applying `R_SA` to a sensor-frame vector does not compile:
//!
//! ```compile_fail
//! use imubench::frames::{Arm, Rot, Sensor, Vec3};
//! let r_sa: Rot<Sensor, Arm> = Rot::identity();
//! let g_s: Vec3<Sensor> = Vec3::new(0.0, 0.0, 1.0);
//! let _ = r_sa * g_s; // a sensor-frame vector cannot be mapped from the arm frame
//! ```
//!
//! Inside the numeric kernels the raw nalgebra values are used; the types guard the
//! boundaries between pipeline stages. Quaternions are written `[w, x, y, z]` (Hamilton,
//! unit, `w >= 0`) everywhere outside this module; [`quat_to_wxyz`] and [`quat_from_wxyz`]
//! are the one place that converts, because nalgebra stores `[x, y, z, w]`.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use std::marker::PhantomData;
use std::ops::{Add, Mul, Sub};

/// The world (robot base) frame: Z points down along gravity, X and Y horizontal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct World;
/// The arm-tip / phone frame A: X out of the back of the phone, Y right, Z down the long side.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Arm;
/// A sensor's frame S: its (orthonormalised) sensitive axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sensor;

/// A 3-vector expressed in frame `F`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vec3<F> {
    /// The components in frame `F`.
    pub v: Vector3<f64>,
    _frame: PhantomData<F>,
}

impl<F> Vec3<F> {
    /// A vector from its components in frame `F`.
    pub fn new(x: f64, y: f64, z: f64) -> Self {
        Self::from_raw(Vector3::new(x, y, z))
    }
    /// Wraps raw components that are known to be in frame `F`.
    pub fn from_raw(v: Vector3<f64>) -> Self {
        Self {
            v,
            _frame: PhantomData,
        }
    }
    /// The zero vector.
    pub fn zeros() -> Self {
        Self::from_raw(Vector3::zeros())
    }
    /// Components as an array `[x, y, z]`.
    pub fn to_array(&self) -> [f64; 3] {
        [self.v.x, self.v.y, self.v.z]
    }
    /// Scales the vector.
    pub fn scale(&self, k: f64) -> Self {
        Self::from_raw(self.v * k)
    }
}

impl<F> Add for Vec3<F> {
    type Output = Vec3<F>;
    fn add(self, rhs: Self) -> Self {
        Self::from_raw(self.v + rhs.v)
    }
}

impl<F> Sub for Vec3<F> {
    type Output = Vec3<F>;
    fn sub(self, rhs: Self) -> Self {
        Self::from_raw(self.v - rhs.v)
    }
}

/// A rotation that maps vectors of frame `From` into frame `To` (`R_ToFrom`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rot<To, From> {
    /// The rotation as a unit quaternion.
    pub q: UnitQuaternion<f64>,
    _frames: PhantomData<(To, From)>,
}

impl<To, From> Rot<To, From> {
    /// The identity rotation.
    pub fn identity() -> Self {
        Self::from_quat(UnitQuaternion::identity())
    }
    /// Wraps a unit quaternion known to map `From` into `To`.
    pub fn from_quat(q: UnitQuaternion<f64>) -> Self {
        Self {
            q,
            _frames: PhantomData,
        }
    }
    /// From a rotation vector (axis times angle, radians).
    pub fn from_rotation_vector(rv: Vector3<f64>) -> Self {
        Self::from_quat(UnitQuaternion::from_scaled_axis(rv))
    }
    /// The inverse rotation, mapping `To` back into `From`.
    pub fn inverse(&self) -> Rot<From, To> {
        Rot::from_quat(self.q.inverse())
    }
    /// Rotation angle in radians, in `[0, pi]`.
    pub fn angle_rad(&self) -> f64 {
        self.q.angle()
    }
}

impl<To, From> Mul<Vec3<From>> for Rot<To, From> {
    type Output = Vec3<To>;
    fn mul(self, rhs: Vec3<From>) -> Vec3<To> {
        Vec3::from_raw(self.q * rhs.v)
    }
}

impl<C, B, A> Mul<Rot<B, A>> for Rot<C, B> {
    type Output = Rot<C, A>;
    fn mul(self, rhs: Rot<B, A>) -> Rot<C, A> {
        Rot::from_quat(self.q * rhs.q)
    }
}

/// `[w, x, y, z]` of a unit quaternion, sign chosen so that `w >= 0`.
pub fn quat_to_wxyz(q: &UnitQuaternion<f64>) -> [f64; 4] {
    let s = if q.w < 0.0 { -1.0 } else { 1.0 };
    [s * q.w, s * q.i, s * q.j, s * q.k]
}

/// A unit quaternion from `[w, x, y, z]` (normalised; `None` if the norm is zero or not finite).
pub fn quat_from_wxyz(wxyz: [f64; 4]) -> Option<UnitQuaternion<f64>> {
    let q = Quaternion::new(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
    let n = q.norm();
    if !(n.is_finite() && n > 0.0) {
        return None;
    }
    Some(UnitQuaternion::from_quaternion(q))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wxyz_round_trip_keeps_component_order() {
        // 90 degrees about +z: w = cos 45, z = sin 45, x = y = 0.
        let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2);
        let w = quat_to_wxyz(&q);
        assert!((w[0] - w[3]).abs() < 1e-15 && w[1] == 0.0 && w[2] == 0.0);
        assert!(w[0] > 0.7);
        let back = quat_from_wxyz(w).unwrap();
        assert!(back.angle_to(&q) < 1e-15);
        // It rotates x into y, as a right-handed rotation about z must.
        let y = back * Vector3::x();
        assert!((y - Vector3::y()).norm() < 1e-15);
    }

    #[test]
    fn frames_chain() {
        let r_sa: Rot<Sensor, Arm> = Rot::from_rotation_vector(Vector3::new(0.1, -0.2, 0.3));
        let r_aw: Rot<Arm, World> = Rot::from_rotation_vector(Vector3::new(-0.4, 0.2, 0.1));
        let g_w: Vec3<World> = Vec3::new(0.0, 0.0, 1.0);
        let direct = r_sa * (r_aw * g_w);
        let chained = (r_sa * r_aw) * g_w;
        assert!((direct.v - chained.v).norm() < 1e-15);
    }
}
