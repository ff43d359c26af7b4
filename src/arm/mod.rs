//! The virtual arm: where the tip is and how fast it turns at any instant of a segment,
//! as commanded and as actually moved (with repeatability error and settling).
//!
//! A pose is an axis `u = (cos phi cos psi, cos phi sin psi, sin phi)` in W and an angle
//! theta about it: `R_WA = Rot(u, theta)`. Angular rates are those of A relative to W,
//! expressed in A ("body" rates), in deg/s.

use crate::frames::{Arm, Rot, Vec3, World};
use crate::rng::{self, Source, Term};
use crate::scenario::{ArmSpec, Motion, Pose, Protocol, Segment, Settling};
use nalgebra::{Unit, UnitQuaternion, Vector3};
use rand_distr::{Distribution, StandardNormal};

pub mod shake;

/// The rotation axis `u(phi, psi)` in W.
pub fn axis(phi_deg: f64, psi_deg: f64) -> Vector3<f64> {
    let (phi, psi) = (phi_deg.to_radians(), psi_deg.to_radians());
    Vector3::new(phi.cos() * psi.cos(), phi.cos() * psi.sin(), phi.sin())
}

/// `R_WA` of a pose.
pub fn pose_rotation(p: &Pose) -> Rot<World, Arm> {
    let u = Unit::new_normalize(axis(p.phi_deg, p.psi_deg));
    Rot::from_quat(UnitQuaternion::from_axis_angle(
        &u,
        p.theta_deg.to_radians(),
    ))
}

/// The tip's orientation and body rate at one instant.
#[derive(Debug, Clone, Copy)]
pub struct ArmState {
    /// Orientation `R_WA`.
    pub r_wa: Rot<World, Arm>,
    /// Angular velocity of A relative to W, in A, deg/s.
    pub omega_a_dps: Vec3<Arm>,
}

/// Angle (deg) and rate (deg/s) of a constant-rate rotation with raised-cosine spin-up
/// and spin-down of `ramp_s` each, `tau_s` into a segment of `length_s`.
fn rotation_profile(rate_dps: f64, ramp_s: f64, length_s: f64, tau_s: f64) -> (f64, f64) {
    let r = ramp_s;
    if r <= 0.0 {
        return (rate_dps * tau_s, rate_dps);
    }
    let pi = std::f64::consts::PI;
    // Angle covered during a ramp-up lasting t <= r.
    let up = |t: f64| rate_dps / 2.0 * (t - r / pi * (pi * t / r).sin());
    let up_rate = |t: f64| rate_dps / 2.0 * (1.0 - (pi * t / r).cos());
    let total = rate_dps * (length_s - r);
    if tau_s < r {
        (up(tau_s), up_rate(tau_s))
    } else if tau_s <= length_s - r {
        (up(r) + rate_dps * (tau_s - r), rate_dps)
    } else {
        let rem = (length_s - tau_s).max(0.0);
        (total - up(rem), up_rate(rem))
    }
}

/// The commanded state `tau_s` seconds into a segment.
pub fn commanded(seg: &Segment, tau_s: f64) -> ArmState {
    match seg.motion {
        Motion::Hold(p) => ArmState {
            r_wa: pose_rotation(&p),
            omega_a_dps: Vec3::zeros(),
        },
        Motion::Rotation {
            start,
            rate_dps,
            ramp_s,
        } => {
            let length_s = seg.duration_ns as f64 * 1e-9;
            let (angle, rate) = rotation_profile(rate_dps, ramp_s, length_s, tau_s);
            let u = axis(start.phi_deg, start.psi_deg);
            let p = Pose {
                theta_deg: start.theta_deg + angle,
                ..start
            };
            // A turns about u, fixed in W; u is invariant under Rot(u, .), so in A it is u too.
            ArmState {
                r_wa: pose_rotation(&p),
                omega_a_dps: Vec3::from_raw(u * rate),
            }
        }
        Motion::Slew { from, to } => {
            let length_s = seg.duration_ns as f64 * 1e-9;
            let x = (tau_s / length_s).clamp(0.0, 1.0);
            // Minimum-jerk profile: s(x) = 10x^3 - 15x^4 + 6x^5.
            let s = x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
            let ds = 30.0 * x * x * (1.0 - x) * (1.0 - x) / length_s;
            let r0 = pose_rotation(&from);
            let r1 = pose_rotation(&to);
            // Body-frame rotation vector from start to end: R1 = R0 Exp(w).
            let w = (r0.q.inverse() * r1.q).scaled_axis();
            let q = r0.q * UnitQuaternion::from_scaled_axis(w * s);
            ArmState {
                r_wa: Rot::from_quat(q),
                omega_a_dps: Vec3::from_raw(w * ds).scale(180.0 / std::f64::consts::PI),
            }
        }
        Motion::Spin {
            mount,
            axis_a,
            rate_dps,
            ramp_s,
            ..
        } => {
            let length_s = seg.duration_ns as f64 * 1e-9;
            let (angle, rate) = rotation_profile(rate_dps, ramp_s, length_s, tau_s);
            let a = Vector3::from(axis_a);
            let q =
                pose_rotation(&mount).q * UnitQuaternion::from_scaled_axis(a * angle.to_radians());
            ArmState {
                r_wa: Rot::from_quat(q),
                omega_a_dps: Vec3::from_raw(a * rate),
            }
        }
        Motion::Shake { mount, .. } => ArmState {
            r_wa: pose_rotation(&mount),
            omega_a_dps: Vec3::zeros(),
        },
        Motion::Turn {
            from,
            axis_a,
            angle_deg,
            rate_variation,
        } => {
            let length_s = seg.duration_ns as f64 * 1e-9;
            let (s, ds) = turn_profile(rate_variation, length_s, tau_s);
            let a = Vector3::from(axis_a);
            let r0 = pose_rotation(&from);
            let q = r0.q * UnitQuaternion::from_scaled_axis(a * (angle_deg.to_radians() * s));
            ArmState {
                r_wa: Rot::from_quat(q),
                omega_a_dps: Vec3::from_raw(a * (angle_deg * ds)),
            }
        }
    }
}

/// The commanded translational acceleration of A's origin, in A, m/s^2, `tau_s` into
/// `seg`: on a [`Motion::Shake`] stroke `axis_a` times the stroke's acceleration
/// ([`shake::acceleration_mps2`]: `X w^2 cos(w tau)` for a sine, the second derivative
/// of the displacement `X (1 - cos(w tau))`; the tapered multisine's for a random stroke)
/// inside the segment, zero outside it and on every other motion (the arm's other motions
/// turn A about its origin).
pub fn translation_accel_a_mps2(seg: &Segment, tau_s: f64) -> Vector3<f64> {
    match seg.motion {
        Motion::Shake { axis_a, stroke, .. } => {
            let length_s = seg.duration_ns as f64 * 1e-9;
            Vector3::from(axis_a) * shake::acceleration_mps2(&stroke, length_s, tau_s)
        }
        _ => Vector3::zeros(),
    }
}

/// A segment's commanded body rate alone, with what is constant over the segment (the
/// rotation axis, a slew's rotation vector) computed once: [`RateCommand::at`] gives the
/// bits of [`commanded`]'s `omega_a_dps` (the same operations on the same values) without
/// the orientation's trigonometry, for loops over many instants of one segment.
#[derive(Debug, Clone, Copy)]
pub struct RateCommand {
    length_s: f64,
    kind: RateKind,
}

#[derive(Debug, Clone, Copy)]
enum RateKind {
    Hold,
    /// An arm rotation (axis fixed in W, and so in A) or a turntable spin (axis in A):
    /// the same ramped profile about a fixed axis.
    Profile {
        axis: Vector3<f64>,
        rate_dps: f64,
        ramp_s: f64,
    },
    Slew {
        rotation_vector_rad: Vector3<f64>,
    },
    Turn {
        axis_a: Vector3<f64>,
        angle_deg: f64,
        rate_variation: f64,
    },
}

impl RateCommand {
    /// The constant parts of `seg`'s rate.
    pub fn new(seg: &Segment) -> Self {
        let kind = match seg.motion {
            Motion::Hold(_) | Motion::Shake { .. } => RateKind::Hold,
            Motion::Rotation {
                start,
                rate_dps,
                ramp_s,
            } => RateKind::Profile {
                axis: axis(start.phi_deg, start.psi_deg),
                rate_dps,
                ramp_s,
            },
            Motion::Slew { from, to } => RateKind::Slew {
                rotation_vector_rad: (pose_rotation(&from).q.inverse() * pose_rotation(&to).q)
                    .scaled_axis(),
            },
            Motion::Turn {
                axis_a,
                angle_deg,
                rate_variation,
                ..
            } => RateKind::Turn {
                axis_a: Vector3::from(axis_a),
                angle_deg,
                rate_variation,
            },
            Motion::Spin {
                axis_a,
                rate_dps,
                ramp_s,
                ..
            } => RateKind::Profile {
                axis: Vector3::from(axis_a),
                rate_dps,
                ramp_s,
            },
        };
        Self {
            length_s: seg.duration_ns as f64 * 1e-9,
            kind,
        }
    }

    /// `commanded(seg, tau_s).omega_a_dps`, bit for bit.
    #[inline]
    pub fn at(&self, tau_s: f64) -> Vec3<Arm> {
        let length_s = self.length_s;
        match self.kind {
            RateKind::Hold => Vec3::zeros(),
            RateKind::Profile {
                axis,
                rate_dps,
                ramp_s,
            } => {
                let (_, rate) = rotation_profile(rate_dps, ramp_s, length_s, tau_s);
                Vec3::from_raw(axis * rate)
            }
            RateKind::Slew {
                rotation_vector_rad: w,
            } => {
                let x = (tau_s / length_s).clamp(0.0, 1.0);
                let ds = 30.0 * x * x * (1.0 - x) * (1.0 - x) / length_s;
                Vec3::from_raw(w * ds).scale(180.0 / std::f64::consts::PI)
            }
            RateKind::Turn {
                axis_a,
                angle_deg,
                rate_variation,
            } => {
                let (_, ds) = turn_profile(rate_variation, length_s, tau_s);
                Vec3::from_raw(axis_a * (angle_deg * ds))
            }
        }
    }
}

/// Fraction `s` of a hand-held turn done `tau_s` into it, and its rate `ds/dt` (1/s): the
/// minimum-jerk profile on a modulated clock `u = x + v sin(4 pi x) / (4 pi)`, whose pace
/// `1 + v cos(4 pi x)` speeds up and slows down twice per turn (monotonic for v < 1).
fn turn_profile(variation: f64, length_s: f64, tau_s: f64) -> (f64, f64) {
    let x = (tau_s / length_s).clamp(0.0, 1.0);
    let w = 4.0 * std::f64::consts::PI;
    let u = x + variation * (w * x).sin() / w;
    let du = (1.0 + variation * (w * x).cos()) / length_s;
    let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
    let ds = 30.0 * u * u * (1.0 - u) * (1.0 - u) * du;
    (s, ds)
}

/// The trajectory a scenario's seed makes of its protocol. The arm protocols are their
/// segments as validated; a hand-held one (ferraris, multi_position) is rebuilt with
/// placements drawn from the seed (stream [`Term::HandPlacement`], one per node):
/// - ferraris: each face off its axis by a rotation of `face_error` std per axis, a
///   heading uniform in [0, 360) deg; each turn's axis off the phone's by
///   `turn_axis_error` std on each perpendicular axis;
/// - multi_position: each nominal direction (spread over the sphere) turned by 15 deg std
///   per axis, a heading uniform in [0, 360) deg.
/// - shake: each band-limited random stroke's phase key drawn from the seed (stream
///   [`Term::ShakeRandom`], one per segment; [`shake::phase_key`]).
pub fn realise(arm: &ArmSpec, seed: u64) -> std::borrow::Cow<'_, ArmSpec> {
    if arm.protocol == Protocol::Shake {
        return shake::with_phase_keys(arm, seed);
    }
    let Some(hh) = arm.hand_held else {
        return std::borrow::Cow::Borrowed(arm);
    };
    let protocol = arm.protocol;
    let n = crate::scenario::hand_nodes(protocol, hh.poses);
    let draw = |k: usize| {
        let mut r = rng::stream(seed, Source::Arm, Term::HandPlacement, k as u64);
        let v: [f64; 6] = std::array::from_fn(|_| StandardNormal.sample(&mut r));
        let yaw: f64 = rand::RngExt::random::<f64>(&mut r) * std::f64::consts::TAU;
        (v, yaw)
    };
    let tilt_sd = match protocol {
        Protocol::Ferraris => hh.face_error_rad,
        _ => 15f64.to_radians(),
    };
    let mut axes = Vec::new();
    let nodes: Vec<UnitQuaternion<f64>> = (0..n)
        .map(|k| {
            let (v, yaw) = draw(k);
            let g = crate::scenario::nominal_gravity_a(protocol, hh.poses, k);
            let nominal = crate::scenario::placement_rotation(g, yaw);
            let tilt = Vector3::new(v[0], v[1], v[2]) * tilt_sd;
            if protocol == Protocol::Ferraris {
                // The turns come at nodes 5 (about z), 6 (x), 7 (y).
                if let Some(axis) = [None, None, None, None, None, Some(2), Some(0), Some(1)][k] {
                    let mut a = Vector3::zeros();
                    a[axis] = 1.0;
                    let (p, q) = ((axis + 1) % 3, (axis + 2) % 3);
                    a[p] = v[3] * hh.turn_axis_error_rad;
                    a[q] = v[4] * hh.turn_axis_error_rad;
                    axes.push(a.normalize().into());
                }
            }
            nominal * UnitQuaternion::from_scaled_axis(tilt)
        })
        .collect();
    let mut out = arm.clone();
    out.segments = crate::scenario::hand_segments(protocol, &hh, &nodes, &axes);
    std::borrow::Cow::Owned(out)
}

/// The per-segment draws of the arm's imperfections.
#[derive(Debug, Clone, Copy)]
pub struct Imperfection {
    /// Pose repeatability error, body frame.
    pub repeatability: UnitQuaternion<f64>,
    /// Axis of the settling oscillation, body frame, unit.
    pub settling_axis: Vector3<f64>,
    /// This hold's tremor, if the protocol has one.
    pub tremor: Option<TremorDraw>,
}

/// One hold's tremor: per axis of A, `amplitude w(t) sin(2 pi f_j t + phase_j)`, with
/// `w` rising as `sin^2` over the first [`TREMOR_TAPER_S`] (or a quarter of the hold)
/// and falling likewise at its end, so the hold joins its neighbours without a jump.
#[derive(Debug, Clone, Copy)]
pub struct TremorDraw {
    /// Amplitude per axis, radians.
    pub amplitude_rad: f64,
    /// Frequency per axis, Hz.
    pub frequency_hz: [f64; 3],
    /// Phase per axis, radians.
    pub phase_rad: [f64; 3],
    /// The hold's length, seconds.
    pub length_s: f64,
}

/// How long a tremor takes to fade in and out at a hold's ends, seconds.
pub const TREMOR_TAPER_S: f64 = 0.25;

impl TremorDraw {
    /// The rotation vector (rad) and its time derivative (rad/s) at `tau_s`.
    fn at(&self, tau_s: f64) -> (Vector3<f64>, Vector3<f64>) {
        let taper = TREMOR_TAPER_S.min(self.length_s / 4.0);
        let pi = std::f64::consts::PI;
        let edge = tau_s.min(self.length_s - tau_s).max(0.0);
        let (w, dw) = if edge < taper {
            let sign = if tau_s < self.length_s - tau_s {
                1.0
            } else {
                -1.0
            };
            let a = pi * edge / (2.0 * taper);
            (a.sin().powi(2), sign * pi / taper * a.sin() * a.cos())
        } else {
            (1.0, 0.0)
        };
        let mut e = Vector3::zeros();
        let mut de = Vector3::zeros();
        for j in 0..3 {
            let om = 2.0 * pi * self.frequency_hz[j];
            let ph = om * tau_s + self.phase_rad[j];
            e[j] = self.amplitude_rad * w * ph.sin();
            de[j] = self.amplitude_rad * (dw * ph.sin() + w * om * ph.cos());
        }
        (e, de)
    }
}

/// The right Jacobian of SO(3) at `e`: the body rate of `Exp(e(t))` is `J_r(e) de/dt`.
fn right_jacobian(e: &Vector3<f64>) -> nalgebra::Matrix3<f64> {
    let t = e.norm();
    let k = e.cross_matrix();
    if t < 1e-8 {
        return nalgebra::Matrix3::identity() - 0.5 * k;
    }
    nalgebra::Matrix3::identity() - (1.0 - t.cos()) / (t * t) * k
        + (t - t.sin()) / (t * t * t) * k * k
}

/// Draws segment `index`'s imperfections from its own streams.
pub fn imperfection(arm: &ArmSpec, seed: u64, index: usize) -> Imperfection {
    let normal3 = |term: Term| {
        let mut r = rng::stream(seed, Source::Arm, term, index as u64);
        let v: [f64; 3] = std::array::from_fn(|_| StandardNormal.sample(&mut r));
        Vector3::from(v)
    };
    let repeatability = if arm.repeatability_rad > 0.0 {
        UnitQuaternion::from_scaled_axis(normal3(Term::Repeatability) * arm.repeatability_rad)
    } else {
        UnitQuaternion::identity()
    };
    let settling_axis = if arm.settling.is_some() {
        normal3(Term::Settling).normalize()
    } else {
        Vector3::x()
    };
    let tremor = match (&arm.tremor, arm.segments.get(index)) {
        (Some(t), Some(seg)) if matches!(seg.motion, Motion::Hold(_)) => {
            let mut r = rng::stream(seed, Source::Arm, Term::Tremor, index as u64);
            let mut u = || rand::RngExt::random::<f64>(&mut r);
            let frequency_hz: [f64; 3] =
                std::array::from_fn(|_| t.frequency_hz * (0.8 + 0.4 * u()));
            let phase_rad: [f64; 3] = std::array::from_fn(|_| u() * std::f64::consts::TAU);
            Some(TremorDraw {
                amplitude_rad: t.amplitude_rad,
                frequency_hz,
                phase_rad,
                length_s: seg.duration_ns as f64 * 1e-9,
            })
        }
        _ => None,
    };
    Imperfection {
        repeatability,
        settling_axis,
        tremor,
    }
}

/// The actual state: `R_act = R_cmd D`, `D = repeatability * Exp(a(t) e)` with the
/// settling angle `a(t) = A exp(-t/tau) sin(2 pi f t)` after the segment starts.
pub fn actual(
    cmd: &ArmState,
    imp: &Imperfection,
    settling: Option<&Settling>,
    tau_s: f64,
) -> ArmState {
    let (angle, rate) = match settling {
        Some(s) => {
            let w = 2.0 * std::f64::consts::PI * s.frequency_hz;
            let env = s.amplitude_rad * (-tau_s / s.decay_s).exp();
            (
                env * (w * tau_s).sin(),
                env * (w * (w * tau_s).cos() - (w * tau_s).sin() / s.decay_s),
            )
        }
        None => (0.0, 0.0),
    };
    let d = imp.repeatability * UnitQuaternion::from_scaled_axis(imp.settling_axis * angle);
    // Body rate of R_cmd D: D^T w_cmd + a'(t) e (e is invariant under Exp(a e)).
    let mut omega = d.inverse() * cmd.omega_a_dps.v + imp.settling_axis * rate.to_degrees();
    let mut q = cmd.r_wa.q * d;
    if let Some(t) = &imp.tremor {
        // R_cmd D Exp(e): body rate Exp(e)^T w + J_r(e) de/dt.
        let (e, de) = t.at(tau_s);
        let x = UnitQuaternion::from_scaled_axis(e);
        omega = x.inverse() * omega + (right_jacobian(&e) * de).map(f64::to_degrees);
        q *= x;
    }
    ArmState {
        r_wa: Rot::from_quat(q),
        omega_a_dps: Vec3::from_raw(omega),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_profile_is_continuous_and_integrates_its_rate() {
        let (rate, ramp, len) = (46.0, 1.0, 12.0);
        let n = 120_000;
        let dt = len / n as f64;
        let mut integral = 0.0;
        let mut prev = rotation_profile(rate, ramp, len, 0.0);
        for i in 1..=n {
            let cur = rotation_profile(rate, ramp, len, i as f64 * dt);
            integral += 0.5 * (prev.1 + cur.1) * dt;
            assert!(
                (cur.0 - prev.0).abs() < rate * dt * 1.0001 + 1e-12,
                "jump at step {i}"
            );
            prev = cur;
        }
        assert!((integral - prev.0).abs() < 1e-6, "{integral} vs {}", prev.0);
        assert!((prev.0 - rate * (len - ramp)).abs() < 1e-9);
        assert_eq!(rotation_profile(rate, ramp, len, 6.0).1, rate);
    }

    #[test]
    fn slew_ends_at_its_target_and_rate_integrates_to_it() {
        let from = Pose {
            phi_deg: 10.0,
            psi_deg: 0.0,
            theta_deg: -40.0,
        };
        let to = Pose {
            phi_deg: -30.0,
            psi_deg: 20.0,
            theta_deg: 70.0,
        };
        let seg = Segment {
            motion: Motion::Slew { from, to },
            duration_ns: 2_000_000_000,
            acquire_ns: [0, 2_000_000_000],
        };
        let end = commanded(&seg, 2.0);
        assert!(end.r_wa.q.angle_to(&pose_rotation(&to).q) < 1e-12);
        // Integrate the body rate with small steps and compare with the end pose.
        let n = 20_000;
        let mut q = pose_rotation(&from).q;
        for i in 0..n {
            let t = (i as f64 + 0.5) * 2.0 / n as f64;
            let w = commanded(&seg, t).omega_a_dps.v.map(f64::to_radians);
            q *= UnitQuaternion::from_scaled_axis(w * (2.0 / n as f64));
        }
        assert!(q.angle_to(&pose_rotation(&to).q) < 1e-6);
    }

    #[test]
    fn the_rate_command_gives_the_bits_of_the_commanded_rate_for_every_motion() {
        let pose = |phi_deg: f64, psi_deg: f64, theta_deg: f64| Pose {
            phi_deg,
            psi_deg,
            theta_deg,
        };
        let motions = [
            Motion::Hold(pose(12.0, -40.0, 7.0)),
            Motion::Rotation {
                start: pose(33.0, 120.0, -15.0),
                rate_dps: 46.0,
                ramp_s: 1.5,
            },
            Motion::Rotation {
                start: pose(-70.0, 5.0, 0.0),
                rate_dps: -180.0,
                ramp_s: 0.0,
            },
            Motion::Slew {
                from: pose(10.0, 0.0, -40.0),
                to: pose(-30.0, 20.0, 70.0),
            },
            Motion::Turn {
                from: pose(0.0, 90.0, 10.0),
                axis_a: [0.0, 0.6, 0.8],
                angle_deg: 90.0,
                rate_variation: 0.3,
            },
            Motion::Spin {
                mount: pose(0.0, 0.0, 0.0),
                axis_a: [0.0, 0.0, 1.0],
                radius_a_m: [0.25, 0.0, 0.0],
                rate_dps: 720.0,
                ramp_s: 2.0,
            },
        ];
        for motion in motions {
            let seg = Segment {
                motion,
                duration_ns: 6_000_000_000,
                acquire_ns: [0, 6_000_000_000],
            };
            let rate = RateCommand::new(&seg);
            // Inside, at the ramps' ends and past both ends of the segment.
            let mut taus = vec![-0.5, 0.0, 1.5, 4.5, 6.0, 6.7];
            taus.extend((0..4000).map(|k| -1.0 + k as f64 * std::f64::consts::E / 1359.0));
            for tau_s in taus {
                let want = commanded(&seg, tau_s).omega_a_dps.v.map(f64::to_bits);
                assert_eq!(
                    rate.at(tau_s).v.map(f64::to_bits),
                    want,
                    "{motion:?} {tau_s}"
                );
            }
        }
    }

    #[test]
    fn settling_rate_is_the_derivative_of_its_angle() {
        let s = Settling {
            amplitude_rad: 0.01,
            frequency_hz: 5.0,
            decay_s: 0.2,
        };
        let imp = Imperfection {
            repeatability: UnitQuaternion::identity(),
            settling_axis: Vector3::new(0.0, 0.6, 0.8),
            tremor: None,
        };
        let cmd = ArmState {
            r_wa: Rot::identity(),
            omega_a_dps: Vec3::zeros(),
        };
        let h = 1e-6;
        for t in [0.0, 0.05, 0.31] {
            let a = actual(&cmd, &imp, Some(&s), t).r_wa.q;
            let b = actual(&cmd, &imp, Some(&s), t + h).r_wa.q;
            let numeric = (a.inverse() * b).scaled_axis() / h;
            let analytic = actual(&cmd, &imp, Some(&s), t + h / 2.0)
                .omega_a_dps
                .v
                .map(f64::to_radians);
            assert!((numeric - analytic).norm() < 1e-6, "t = {t}");
        }
    }
}
