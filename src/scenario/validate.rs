//! From the raw mirror to a validated [`Scenario`]: every number range-checked, units
//! converted once, defaults chosen and written back into the raw scenario so that the
//! manifest records what was actually simulated.

use super::raw::*;
use super::spec::*;

/// A value that failed its check: the dotted field path and what is allowed.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldError {
    /// Dotted path, e.g. `accelerometer.bits` or `arm.segments.2.duration_s`.
    pub field: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

type Result<T> = std::result::Result<T, FieldError>;

pub(crate) fn fail<T>(field: &str, message: impl Into<String>) -> Result<T> {
    Err(FieldError {
        field: field.to_string(),
        message: message.into(),
    })
}

/// A number the user gave as a message echoes it: exact (Rust's shortest round-trip
/// form), in exponent form when plain decimals would run long (`1e300`, `1e-300`, not
/// 300 digits).
pub fn number(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-4..1e6).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

pub(crate) fn finite(field: &str, v: f64) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        fail(field, format!("{v} is not a finite number"))
    }
}

pub(crate) fn positive(field: &str, v: f64) -> Result<f64> {
    finite(field, v)?;
    if v > 0.0 {
        Ok(v)
    } else {
        fail(field, format!("{} is out of range: must be > 0", number(v)))
    }
}

pub(crate) fn non_negative(field: &str, v: f64) -> Result<f64> {
    finite(field, v)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        fail(
            field,
            format!("{} is out of range: must be >= 0", number(v)),
        )
    }
}

/// `v` if it is finite and in `lo..=hi`, else the field named with the allowed range.
pub fn within(field: &str, v: f64, lo: f64, hi: f64) -> Result<f64> {
    finite(field, v)?;
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        fail(
            field,
            format!(
                "{} is out of range: allowed {}..={}",
                number(v),
                number(lo),
                number(hi)
            ),
        )
    }
}

/// Converter resolution, bits: `2..=32` (the scenario's and a manifest's truth alike).
pub(crate) fn bits(field: &str, v: i64) -> Result<i64> {
    if (2..=32).contains(&v) {
        Ok(v)
    } else {
        fail(field, format!("{v} is out of range: allowed 2..=32"))
    }
}

/// A per-axis value: one number or exactly three, each passing `check`.
fn axes(
    field: &str,
    raw: &Option<RawAxes>,
    check: fn(&str, f64) -> Result<f64>,
) -> Result<[f64; 3]> {
    let v = match raw {
        None => return Ok([0.0; 3]),
        Some(RawAxes::All(v)) => [*v; 3],
        Some(RawAxes::PerAxis(list)) => {
            if list.len() != 3 {
                return fail(
                    field,
                    format!("has {} values: give one number or [x, y, z]", list.len()),
                );
            }
            [list[0], list[1], list[2]]
        }
    };
    for (i, x) in v.iter().enumerate() {
        check(&format!("{field}.{i}"), *x)?;
    }
    Ok(v)
}

fn any_finite(field: &str, v: f64) -> Result<f64> {
    finite(field, v)
}

fn grid(field: &str, raw: &Option<RawGrid>) -> Result<Vec<f64>> {
    let values = match raw {
        None => return fail(field, "is required by this protocol"),
        Some(RawGrid::One(v)) => vec![*v],
        Some(RawGrid::List(v)) => v.clone(),
        Some(RawGrid::Range { from, to, count }) => {
            finite(&format!("{field}.from"), *from)?;
            finite(&format!("{field}.to"), *to)?;
            if !(1..=100_000).contains(count) {
                return fail(
                    &format!("{field}.count"),
                    format!("{count} is out of range: allowed 1..=100000"),
                );
            }
            if *count == 1 {
                if from != to {
                    return fail(field, "count = 1 needs from == to");
                }
                vec![*from]
            } else {
                let n = *count as usize;
                (0..n)
                    .map(|i| from + (to - from) * i as f64 / (n - 1) as f64)
                    .collect()
            }
        }
    };
    if values.is_empty() {
        return fail(field, "is empty: give at least one value");
    }
    for (i, v) in values.iter().enumerate() {
        finite(&format!("{field}.{i}"), *v)?;
    }
    Ok(values)
}

/// Output data rates, Hz: from one sample per 1000 s (slow drift logging) to 1 MHz, far
/// above any MEMS output data rate; the sample period (at most 1e12 ns) fits a time stamp.
pub const RATE_HZ: (f64, f64) = (1e-3, 1e6);
/// Length of one segment (a hold, a rotation, a slew), seconds: from one period of the
/// fastest rate to [`MAX_TOTAL_DURATION_S`].
pub const SEGMENT_DURATION_S: (f64, f64) = (1e-6, MAX_TOTAL_DURATION_S);
/// The longest a whole scenario may last, seconds (about 3.2 years): nanosecond time
/// stamps reach 1e17 at most, 92 times below `i64::MAX`, so no sum or sample time of a
/// valid scenario overflows.
pub const MAX_TOTAL_DURATION_S: f64 = 1e8;
/// Accelerometer full scale, g: 1 milli-g to 100 000 g (shock sensors); beyond it the
/// converter's LSB and readings would leave f64's useful range.
pub const RANGE_G: (f64, f64) = (1e-3, 1e5);
/// Gyroscope full scale, deg/s: 1 milli-deg/s to 1e6 deg/s (MEMS parts stop at 4000).
pub const RANGE_DPS: (f64, f64) = (1e-3, 1e6);
/// The largest arm rotation rate, deg/s (about 280 turns a second).
pub const MAX_ARM_RATE_DPS: f64 = 1e5;
/// Gauss-Markov correlation time, seconds: a microsecond to about 300 years.
pub const CORRELATION_TIME_S: (f64, f64) = (1e-6, 1e10);
/// Settling oscillation frequency, Hz.
pub const SETTLING_FREQUENCY_HZ: (f64, f64) = (1e-3, 1e4);
/// Settling decay time constant, seconds.
pub const SETTLING_DECAY_S: (f64, f64) = (1e-6, MAX_TOTAL_DURATION_S);

/// `v` in `lo..=hi`; a range of positive quantities first says "must be > 0" of a value
/// that is not.
fn within_range(field: &str, v: f64, (lo, hi): (f64, f64)) -> Result<f64> {
    if lo > 0.0 {
        positive(field, v)?;
    }
    finite(field, v)?;
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        fail(
            field,
            format!("{v:e} is out of range: allowed {lo:e}..={hi:e}"),
        )
    }
}

/// A noise, drift or bias-field magnitude: at least 0 and at most the full-scale range
/// (a larger one only saturates the converter, and its squares overflow f64).
fn at_most_range(field: &str, values: [f64; 3], range: f64) -> Result<[f64; 3]> {
    for (i, v) in values.iter().enumerate() {
        if v.abs() > range {
            return fail(
                &format!("{field}.{i}"),
                format!(
                    "is larger than the full-scale range: {v:e} against a range of {range} (both in g or deg/s)"
                ),
            );
        }
    }
    Ok(values)
}

/// The whole trajectory's length must stay below [`MAX_TOTAL_DURATION_S`]; summed in
/// i128, so that no count of segments can wrap the sum.
fn check_total_duration(field: &str, segments: &[Segment]) -> Result<()> {
    let total_ns: i128 = segments.iter().map(|s| s.duration_ns as i128).sum();
    let max_ns = (MAX_TOTAL_DURATION_S * 1e9) as i128;
    if total_ns > max_ns {
        return fail(
            field,
            format!(
                "the trajectory lasts {:e} s in total: at most {MAX_TOTAL_DURATION_S:e} s",
                total_ns as f64 * 1e-9
            ),
        );
    }
    Ok(())
}

/// The most segments a scenario may have: the most a dataset file may hold for `analyze`
/// ([`crate::dataset::read::MAX_SEGMENTS`] is the same number), so every scenario that
/// generates can be analysed; no arm protocol needs more.
pub const MAX_SEGMENTS: usize = 100_000;

fn check_segment_count(field: &str, n: usize) -> Result<()> {
    if n > MAX_SEGMENTS {
        return fail(
            field,
            format!("the grid has {n} poses or rotations: at most {MAX_SEGMENTS}"),
        );
    }
    Ok(())
}

fn seconds_to_ns(s: f64) -> i64 {
    (s * 1e9).round() as i64
}

/// `[start, end)` inside `[0, length]`, seconds.
fn window(field: &str, raw: &[f64], length_s: f64) -> Result<[f64; 2]> {
    if raw.len() != 2 {
        return fail(
            field,
            format!("has {} values: give [start, end] in seconds", raw.len()),
        );
    }
    let (a, b) = (raw[0], raw[1]);
    finite(&format!("{field}.0"), a)?;
    finite(&format!("{field}.1"), b)?;
    if !(a >= 0.0 && a < b && b <= length_s) {
        return fail(
            field,
            format!(
                "[{a}, {b}] must satisfy 0 <= start < end <= {length_s} (the segment's length)"
            ),
        );
    }
    Ok([a, b])
}

fn pose(field: &str, phi: f64, psi: f64, theta: f64) -> Result<Pose> {
    Ok(Pose {
        phi_deg: within(&format!("{field}phi_deg"), phi, -90.0, 90.0)?,
        psi_deg: within(&format!("{field}psi_deg"), psi, -360.0, 360.0)?,
        theta_deg: within(&format!("{field}theta_deg"), theta, -360.0, 360.0)?,
    })
}

fn unused(field: &str, present: bool, protocol: &str) -> Result<()> {
    if present {
        fail(
            field,
            format!("is not used by protocol \"{protocol}\": remove it"),
        )
    } else {
        Ok(())
    }
}

/// `[("arm.KEY", raw.KEY.is_some()), ...]`: the named keys of an arm table, in order, with
/// whether each is given.
macro_rules! given_keys {
    ($raw:expr, $($key:ident),+ $(,)?) => {
        [$((concat!("arm.", stringify!($key)), $raw.$key.is_some())),+]
    };
}

/// Refuses every key of `keys` that is present, in order: none is used by `protocol`.
fn refuse_all(keys: &[(&str, bool)], protocol: &str) -> Result<()> {
    for &(key, present) in keys {
        unused(key, present, protocol)?;
    }
    Ok(())
}

/// As [`refuse_all`], but for the keys named in `used` (those `protocol` takes).
fn refuse_all_but(keys: &[(&str, bool)], used: &[&str], protocol: &str) -> Result<()> {
    for &(key, present) in keys {
        unused(key, present && !used.contains(&key), protocol)?;
    }
    Ok(())
}

/// The keys of the arm protocols (`static_grid`, `rate_grid`, `segments`), with whether
/// each is given: a hold's pose and timing, the rates and the arm's imperfections.
fn arm_keys(raw: &RawArm) -> [(&'static str, bool); 12] {
    given_keys!(
        raw,
        phi_deg,
        psi_deg,
        theta_deg,
        hold_s,
        acquire_s,
        rates_dps,
        rotation_s,
        discard_s,
        ramp_s,
        segments,
        repeatability_deg,
        settling
    )
}

/// The keys only the hand-held protocols take (`ferraris`, `multi_position`), with
/// whether each is given.
fn hand_held_keys(raw: &RawArm) -> [(&'static str, bool); 7] {
    given_keys!(
        raw,
        turn_s,
        slew_s,
        poses,
        face_error_deg,
        turn_axis_error_deg,
        turn_rate_variation,
        tremor
    )
}

/// The keys only protocol `rotating_arm` takes, with whether each is given.
fn rotating_arm_keys(raw: &RawArm) -> [(&'static str, bool); 2] {
    given_keys!(raw, radius_mm, radial_axes)
}

/// Defaults and ranges of the hand-held protocols' keys.
pub const HAND_HOLD_S: (f64, f64) = (0.5, 3600.0);
/// Length of a turn or a move, seconds.
pub const HAND_MOVE_S: (f64, f64) = (0.2, 600.0);
/// Most multi_position orientations.
pub const MAX_HAND_POSES: i64 = 1000;
/// Fewest multi_position orientations: nine parameters per sensor (Tedaldi et al.).
pub const MIN_HAND_POSES: i64 = 9;

fn validate_hand_held(raw: &mut RawArm) -> Result<HandHeld> {
    let protocol = raw.protocol;
    let name = protocol.name();
    refuse_all_but(&arm_keys(raw), &["arm.hold_s"], name)?;
    refuse_all(&rotating_arm_keys(raw), name)?;
    refuse_shake_keys(raw, name)?;
    let ferraris = protocol == Protocol::Ferraris;
    if ferraris {
        unused("arm.poses", raw.poses.is_some(), name)?;
    } else {
        refuse_all(
            &given_keys!(
                raw,
                turn_s,
                face_error_deg,
                turn_axis_error_deg,
                turn_rate_variation
            ),
            name,
        )?;
    }
    let hold_s = within_range("arm.hold_s", *raw.hold_s.get_or_insert(5.0), HAND_HOLD_S)?;
    let slew_s = within_range("arm.slew_s", *raw.slew_s.get_or_insert(3.0), HAND_MOVE_S)?;
    let (turn_s, face, axis, variation, poses) = if ferraris {
        (
            within_range("arm.turn_s", *raw.turn_s.get_or_insert(8.0), HAND_MOVE_S)?,
            within(
                "arm.face_error_deg",
                *raw.face_error_deg.get_or_insert(0.5),
                0.0,
                10.0,
            )?,
            within(
                "arm.turn_axis_error_deg",
                *raw.turn_axis_error_deg.get_or_insert(1.0),
                0.0,
                10.0,
            )?,
            within(
                "arm.turn_rate_variation",
                *raw.turn_rate_variation.get_or_insert(0.5),
                0.0,
                0.9,
            )?,
            8,
        )
    } else {
        let n = *raw.poses.get_or_insert(12);
        if !(MIN_HAND_POSES..=MAX_HAND_POSES).contains(&n) {
            return fail(
                "arm.poses",
                format!(
                    "{n} is out of range: allowed {MIN_HAND_POSES}..={MAX_HAND_POSES} (nine parameters per sensor need at least nine orientations)"
                ),
            );
        }
        (0.0, 0.0, 0.0, 0.0, n as usize)
    };
    Ok(HandHeld {
        hold_s,
        turn_s,
        slew_s,
        poses,
        face_error_rad: face.to_radians(),
        turn_axis_error_rad: axis.to_radians(),
        turn_rate_variation: variation,
    })
}

fn validate_tremor(raw: &RawArm) -> Result<Option<Tremor>> {
    match &raw.tremor {
        None => Ok(None),
        Some(t) => Ok(Some(Tremor {
            amplitude_rad: within("arm.tremor.amplitude_deg", t.amplitude_deg, 0.0, 1.0)?
                .to_radians(),
            frequency_hz: within("arm.tremor.frequency_hz", t.frequency_hz, 0.1, 50.0)?,
        })),
    }
}

fn validate_arm(raw: &mut RawArm, gravity_mps2: f64) -> Result<ArmSpec> {
    let protocol = raw.protocol;
    let name = protocol.name();
    let mut segments = Vec::new();
    if matches!(protocol, Protocol::Ferraris | Protocol::MultiPosition) {
        let hh = validate_hand_held(raw)?;
        let tremor = validate_tremor(raw)?;
        let nodes: Vec<_> = (0..hand_nodes(protocol, hh.poses))
            .map(|k| placement_rotation(nominal_gravity_a(protocol, hh.poses, k), 0.0))
            .collect();
        let axes = [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let segments = hand_segments(protocol, &hh, &nodes, &axes);
        check_total_duration("arm.hold_s", &segments)?;
        return Ok(ArmSpec {
            protocol,
            segments,
            repeatability_rad: 0.0,
            settling: None,
            tremor,
            hand_held: Some(hh),
        });
    }
    if protocol == Protocol::RotatingArm {
        refuse_shake_keys(raw, name)?;
        return validate_rotating_arm(raw, gravity_mps2);
    }
    if protocol == Protocol::Shake {
        return validate_shake(raw, gravity_mps2);
    }
    refuse_all(&rotating_arm_keys(raw), name)?;
    refuse_shake_keys(raw, name)?;
    refuse_all(&hand_held_keys(raw), name)?;
    match protocol {
        Protocol::StaticGrid => {
            unused("arm.rates_dps", raw.rates_dps.is_some(), name)?;
            unused("arm.rotation_s", raw.rotation_s.is_some(), name)?;
            unused("arm.discard_s", raw.discard_s.is_some(), name)?;
            unused("arm.ramp_s", raw.ramp_s.is_some(), name)?;
            unused("arm.segments", raw.segments.is_some(), name)?;
            let phis = grid("arm.phi_deg", &raw.phi_deg)?;
            raw.psi_deg.get_or_insert(RawGrid::One(0.0));
            let psis = grid("arm.psi_deg", &raw.psi_deg)?;
            let thetas = grid("arm.theta_deg", &raw.theta_deg)?;
            let hold_s = within_range(
                "arm.hold_s",
                *raw.hold_s.get_or_insert(3.0),
                SEGMENT_DURATION_S,
            )?;
            let acquire = window(
                "arm.acquire_s",
                raw.acquire_s.get_or_insert(vec![1.0, 2.0]),
                hold_s,
            )?;
            check_segment_count("arm", phis.len() * psis.len() * thetas.len())?;
            for &phi in &phis {
                for &psi in &psis {
                    for &theta in &thetas {
                        let p = pose("arm.", phi, psi, theta)?;
                        segments.push(Segment {
                            motion: Motion::Hold(p),
                            duration_ns: seconds_to_ns(hold_s),
                            acquire_ns: [seconds_to_ns(acquire[0]), seconds_to_ns(acquire[1])],
                        });
                    }
                }
            }
        }
        Protocol::RateGrid => {
            unused("arm.theta_deg", raw.theta_deg.is_some(), name)?;
            unused("arm.hold_s", raw.hold_s.is_some(), name)?;
            unused("arm.acquire_s", raw.acquire_s.is_some(), name)?;
            unused("arm.segments", raw.segments.is_some(), name)?;
            let phis = grid("arm.phi_deg", &raw.phi_deg)?;
            let psis = grid("arm.psi_deg", &raw.psi_deg)?;
            let rates = grid("arm.rates_dps", &raw.rates_dps)?;
            check_segment_count("arm", phis.len() * psis.len() * rates.len())?;
            for (i, r) in rates.iter().enumerate() {
                if r.is_nan() || *r <= 0.0 || *r > MAX_ARM_RATE_DPS {
                    return fail(
                        &format!("arm.rates_dps.{i}"),
                        format!("{r} is out of range: must be > 0 and <= {MAX_ARM_RATE_DPS}"),
                    );
                }
            }
            let rotation_s = within_range(
                "arm.rotation_s",
                *raw.rotation_s.get_or_insert(12.0),
                SEGMENT_DURATION_S,
            )?;
            let discard_s = non_negative("arm.discard_s", *raw.discard_s.get_or_insert(3.0))?;
            let ramp_s = non_negative("arm.ramp_s", *raw.ramp_s.get_or_insert(1.0))?;
            if 2.0 * discard_s >= rotation_s {
                return fail(
                    "arm.discard_s",
                    format!(
                        "{discard_s} s at each end leaves nothing of a {rotation_s} s rotation: need 2 discard_s < rotation_s"
                    ),
                );
            }
            if 2.0 * ramp_s > rotation_s {
                return fail(
                    "arm.ramp_s",
                    format!("{ramp_s} s: need 2 ramp_s <= rotation_s ({rotation_s} s)"),
                );
            }
            for &phi in &phis {
                for &psi in &psis {
                    for &rate in &rates {
                        let start = pose("arm.", phi, psi, 0.0)?;
                        segments.push(Segment {
                            motion: Motion::Rotation {
                                start,
                                rate_dps: rate,
                                ramp_s,
                            },
                            duration_ns: seconds_to_ns(rotation_s),
                            acquire_ns: [
                                seconds_to_ns(discard_s),
                                seconds_to_ns(rotation_s - discard_s),
                            ],
                        });
                    }
                }
            }
        }
        Protocol::Segments
        | Protocol::Ferraris
        | Protocol::MultiPosition
        | Protocol::RotatingArm
        | Protocol::Shake => {
            refuse_all_but(
                &arm_keys(raw),
                &["arm.segments", "arm.repeatability_deg", "arm.settling"],
                name,
            )?;
            let list = match raw.segments.as_mut() {
                Some(l) if !l.is_empty() => l,
                _ => {
                    return fail(
                        "arm.segments",
                        "is required by protocol \"segments\" and must not be empty",
                    );
                }
            };
            // A hold without its own window starts acquiring once the settling
            // oscillation's envelope A e^(-t/decay) is below 1e-3 of A (t = decay ln 1000),
            // so the default window measures the sensor, not the arm's transient.
            let settle_s = match &raw.settling {
                Some(st)
                    if st.amplitude_deg > 0.0 && st.decay_s > 0.0 && st.decay_s.is_finite() =>
                {
                    st.decay_s * 1000f64.ln()
                }
                _ => 0.0,
            };
            for (i, s) in list.iter_mut().enumerate() {
                segments.push(validate_segment(
                    &format!("arm.segments.{i}."),
                    s,
                    settle_s,
                )?);
            }
        }
    }
    let total_key = match protocol {
        Protocol::StaticGrid => "arm.hold_s",
        Protocol::RateGrid => "arm.rotation_s",
        _ => "arm.segments",
    };
    check_total_duration(total_key, &segments)?;
    let repeatability_deg = non_negative(
        "arm.repeatability_deg",
        *raw.repeatability_deg.get_or_insert(0.0),
    )?;
    if repeatability_deg > 10.0 {
        return fail(
            "arm.repeatability_deg",
            format!("{repeatability_deg} is out of range: allowed 0..=10"),
        );
    }
    let settling = match &raw.settling {
        None => None,
        Some(s) => Some(Settling {
            amplitude_rad: within("arm.settling.amplitude_deg", s.amplitude_deg, 0.0, 10.0)?
                .to_radians(),
            frequency_hz: within_range(
                "arm.settling.frequency_hz",
                s.frequency_hz,
                SETTLING_FREQUENCY_HZ,
            )?,
            decay_s: within_range("arm.settling.decay_s", s.decay_s, SETTLING_DECAY_S)?,
        }),
    };
    Ok(ArmSpec {
        protocol,
        segments,
        repeatability_rad: repeatability_deg.to_radians(),
        settling,
        tremor: None,
        hand_held: None,
    })
}

/// Radius of a rotating arm, millimetres: a millimetre (a centrifuge's smallest rotor) to
/// five metres (a large test turntable).
pub const ROTATING_ARM_RADIUS_MM: (f64, f64) = (1.0, 5000.0);
/// The largest centripetal acceleration a rotating-arm scenario may ask for, g: beyond
/// every phone and tactical accelerometer's full scale (16 to 32 g), short of shock
/// sensors, whose tests are not a turntable's.
pub const MAX_CENTRIPETAL_G: f64 = 100.0;
/// Spin-up / spin-down time of a rotating arm, seconds.
pub const ROTATING_ARM_RAMP_S: (f64, f64) = (0.0, 600.0);

/// The mounting of a rotating arm named `name` (`"+x"` ... `"-z"`): the device axis that
/// points outward, its pose on the turntable, the spin axis in A and the radius'
/// direction in A. An x or y radial lies flat (A's z down, along the spin axis); a z
/// radial stands with A's x down (`R_WA = Rot(y, -90 deg)`), x the spin axis.
pub fn rotating_arm_mounting(name: &str) -> Option<(Pose, [f64; 3], [f64; 3])> {
    let sign = match name.as_bytes().first() {
        Some(b'+') => 1.0,
        Some(b'-') => -1.0,
        _ => return None,
    };
    let axis = ["x", "y", "z"].iter().position(|a| *a == &name[1..])?;
    let mut radial = [0.0; 3];
    radial[axis] = sign;
    let flat = Pose {
        phi_deg: 0.0,
        psi_deg: 0.0,
        theta_deg: 0.0,
    };
    let standing = Pose {
        phi_deg: 0.0,
        psi_deg: 90.0,
        theta_deg: -90.0,
    };
    Some(if axis == 2 {
        (standing, [1.0, 0.0, 0.0], radial)
    } else {
        (flat, [0.0, 0.0, 1.0], radial)
    })
}

/// A turntable or shaker mounting: the pose, the spin axis in A and the radial (shaken)
/// direction in A, as [`rotating_arm_mounting`] gives them.
type Mounting = (Pose, [f64; 3], [f64; 3]);

/// The mountings a turntable or shaker list names (`key`: `arm.radial_axes` or
/// `arm.shake_axes`), in order: all six when the list is absent (written back, so the
/// manifest records them); refused by element when empty, unknown or repeated.
fn mountings(key: &str, names: &mut Option<Vec<String>>) -> Result<Vec<Mounting>> {
    let names = names.get_or_insert_with(|| {
        ["+x", "-x", "+y", "-y", "+z", "-z"]
            .map(String::from)
            .to_vec()
    });
    if names.is_empty() {
        return fail(
            key,
            "is empty: give at least one mounting, e.g. [\"+x\", \"-x\"]",
        );
    }
    let mut found = Vec::with_capacity(names.len());
    for (m, n) in names.iter().enumerate() {
        let Some(mounting) = rotating_arm_mounting(n) else {
            return fail(
                &format!("{key}.{m}"),
                format!(
                    "{n:?} is not a mounting: one of \"+x\", \"-x\", \"+y\", \"-y\", \"+z\", \"-z\""
                ),
            );
        };
        if names[..m].contains(n) {
            return fail(&format!("{key}.{m}"), format!("{n:?} is listed twice"));
        }
        found.push(mounting);
    }
    Ok(found)
}

/// Protocol `rotating_arm`: per mounting (in `radial_axes` order) a hold at rest
/// (`hold_s`, acquired whole), then per rate a spin of `ramp_s` up, `hold_s` at the rate
/// (acquired) and `ramp_s` down.
fn validate_rotating_arm(raw: &mut RawArm, gravity: f64) -> Result<ArmSpec> {
    let name = Protocol::RotatingArm.name();
    refuse_all_but(
        &arm_keys(raw),
        &["arm.hold_s", "arm.rates_dps", "arm.ramp_s"],
        name,
    )?;
    refuse_all(&hand_held_keys(raw), name)?;
    let radius_mm = match raw.radius_mm {
        Some(r) => within_range("arm.radius_mm", r, ROTATING_ARM_RADIUS_MM)?,
        None => return fail("arm.radius_mm", "is required by protocol \"rotating_arm\""),
    };
    let radius_m = radius_mm * 1e-3;
    let rates = grid("arm.rates_dps", &raw.rates_dps)?;
    if rates.is_empty() {
        return fail("arm.rates_dps", "is empty: give at least one spin rate");
    }
    for (i, r) in rates.iter().enumerate() {
        let key = format!("arm.rates_dps.{i}");
        if r.is_nan() || *r <= 0.0 || *r > MAX_ARM_RATE_DPS {
            return fail(
                &key,
                format!(
                    "{} is out of range: must be > 0 and <= {MAX_ARM_RATE_DPS}",
                    number(*r)
                ),
            );
        }
        let g = r.to_radians().powi(2) * radius_m / gravity;
        if g > MAX_CENTRIPETAL_G {
            return fail(
                &key,
                format!(
                    "{} deg/s at {} mm gives {} g of centripetal acceleration: at most {MAX_CENTRIPETAL_G} g",
                    number(*r),
                    number(radius_mm),
                    number((g * 1e4).round() / 1e4)
                ),
            );
        }
    }
    let hold_s = within_range("arm.hold_s", *raw.hold_s.get_or_insert(5.0), HAND_HOLD_S)?;
    let ramp_s = within(
        "arm.ramp_s",
        *raw.ramp_s.get_or_insert(2.0),
        ROTATING_ARM_RAMP_S.0,
        ROTATING_ARM_RAMP_S.1,
    )?;
    let mut segments = Vec::new();
    for (mount, axis_a, radial) in mountings("arm.radial_axes", &mut raw.radial_axes)? {
        let radius_a_m = radial.map(|v| v * radius_m);
        let spin = |rate_dps: f64, ramp_s: f64| Motion::Spin {
            mount,
            axis_a,
            radius_a_m,
            rate_dps,
            ramp_s,
        };
        segments.push(Segment {
            motion: spin(0.0, 0.0),
            duration_ns: seconds_to_ns(hold_s),
            acquire_ns: [0, seconds_to_ns(hold_s)],
        });
        for &rate in &rates {
            segments.push(Segment {
                motion: spin(rate, ramp_s),
                duration_ns: seconds_to_ns(hold_s + 2.0 * ramp_s),
                acquire_ns: [seconds_to_ns(ramp_s), seconds_to_ns(ramp_s + hold_s)],
            });
        }
    }
    check_segment_count("arm", segments.len())?;
    check_total_duration("arm.hold_s", &segments)?;
    Ok(ArmSpec {
        protocol: Protocol::RotatingArm,
        segments,
        repeatability_rad: 0.0,
        settling: None,
        tremor: None,
        hand_held: None,
    })
}

/// The keys only protocol `shake` takes, refused by every other protocol.
fn refuse_shake_keys(raw: &RawArm, protocol: &str) -> Result<()> {
    refuse_all(
        &given_keys!(
            raw,
            shake_axes,
            frequency_hz,
            amplitude_mm,
            amplitude_g,
            cycles,
            waveform,
            band_hz,
            rms_g,
            duration_s
        ),
        protocol,
    )
}

/// The largest acceleration amplitude a shake scenario may ask for, g: the rotating
/// arm's limit (beyond every phone and tactical accelerometer's full scale).
pub const MAX_SHAKE_G: f64 = MAX_CENTRIPETAL_G;
/// Stroke frequency of a shaker, Hz: a millihertz to 10 kHz (an electrodynamic
/// shaker's top); the sensors' Nyquist frequency and output filter bound it further.
pub const SHAKE_FREQUENCY_HZ: (f64, f64) = (1e-3, 1e4);
/// Displacement amplitude of a shaker, millimetres: a micrometre to a metre (a long-
/// stroke linear stage).
pub const SHAKE_AMPLITUDE_MM: (f64, f64) = (1e-3, 1e3);
/// Whole strokes per mounting.
pub const SHAKE_CYCLES: (i64, i64) = (1, 10_000_000);

/// Protocol `shake`: per mounting (in `shake_axes` order) `cycles` whole strokes at
/// `frequency_hz` along the named device axis, held as the rotating arm's mountings are
/// (an x or y axis lying flat with A's z down, a z axis standing with A's x down, so the
/// shaken axis is horizontal and gravity adds nothing to it), acquired whole. The
/// amplitude is `amplitude_mm` (displacement) or `amplitude_g` (acceleration), exactly
/// one (the manifest keeps the one given: the other follows from the frequency).
fn validate_shake(raw: &mut RawArm, gravity: f64) -> Result<ArmSpec> {
    let name = Protocol::Shake.name();
    refuse_all(&arm_keys(raw), name)?;
    refuse_all(&hand_held_keys(raw), name)?;
    refuse_all(&rotating_arm_keys(raw), name)?;
    let random = raw.waveform == Some(ShakeWaveform::Random);
    let (own, other, own_keys) = if random {
        ("random", "sine", "band_hz, rms_g and duration_s")
    } else {
        (
            "sine",
            "random",
            "frequency_hz, amplitude_g or amplitude_mm, and cycles",
        )
    };
    let foreign: &[(&str, bool)] = if random {
        &given_keys!(raw, frequency_hz, amplitude_mm, amplitude_g, cycles)
    } else {
        &given_keys!(raw, band_hz, rms_g, duration_s)
    };
    if let Some((key, _)) = foreign.iter().find(|(_, present)| *present) {
        let default = if raw.waveform.is_none() {
            " (the default)"
        } else {
            ""
        };
        return fail(
            key,
            format!(
                "is a key of a {other} stroke, and arm.waveform is \"{own}\"{default}, whose stroke takes {own_keys}"
            ),
        );
    }
    let (stroke, stroke_s) = if random {
        random_stroke(raw, gravity)?
    } else {
        sine_stroke(raw, gravity)?
    };
    let duration_ns = seconds_to_ns(stroke_s);
    let mut segments = Vec::new();
    for (mount, _, axis_a) in mountings("arm.shake_axes", &mut raw.shake_axes)? {
        segments.push(Segment {
            motion: Motion::Shake {
                mount,
                axis_a,
                stroke,
            },
            duration_ns,
            acquire_ns: [0, duration_ns],
        });
    }
    check_segment_count("arm", segments.len())?;
    let length_key = if random {
        "arm.duration_s"
    } else {
        "arm.cycles"
    };
    check_total_duration(length_key, &segments)?;
    Ok(ArmSpec {
        protocol: Protocol::Shake,
        segments,
        repeatability_rad: 0.0,
        settling: None,
        tremor: None,
        hand_held: None,
    })
}

/// A sinusoidal stroke's keys: the stroke and its length per mounting, seconds.
fn sine_stroke(raw: &mut RawArm, gravity: f64) -> Result<(Stroke, f64)> {
    let frequency_hz = match raw.frequency_hz {
        Some(f) => within_range("arm.frequency_hz", f, SHAKE_FREQUENCY_HZ)?,
        None => return fail("arm.frequency_hz", "is required by protocol \"shake\""),
    };
    let omega = 2.0 * std::f64::consts::PI * frequency_hz;
    let amplitude_m = match (raw.amplitude_mm, raw.amplitude_g) {
        (Some(_), Some(_)) => {
            return fail(
                "arm.amplitude_g",
                "and arm.amplitude_mm are both given: give one (the other follows from the frequency)",
            );
        }
        (None, None) => {
            return fail(
                "arm.amplitude_mm",
                "is required by protocol \"shake\" (or arm.amplitude_g)",
            );
        }
        (Some(mm), None) => within_range("arm.amplitude_mm", mm, SHAKE_AMPLITUDE_MM)? * 1e-3,
        (None, Some(g)) => {
            within_range("arm.amplitude_g", g, (1e-6, MAX_SHAKE_G))? * gravity / (omega * omega)
        }
    };
    let amplitude_g = amplitude_m * omega * omega / gravity;
    if amplitude_g > MAX_SHAKE_G {
        // Only a displacement can ask for too much acceleration: print it as written.
        return fail(
            "arm.amplitude_mm",
            format!(
                "{} mm at {} Hz gives {amplitude_g:.4} g of acceleration: at most {MAX_SHAKE_G} g",
                number(raw.amplitude_mm.unwrap_or(amplitude_m * 1e3)),
                number(frequency_hz)
            ),
        );
    }
    if !(SHAKE_AMPLITUDE_MM.0..=SHAKE_AMPLITUDE_MM.1).contains(&(amplitude_m * 1e3)) {
        return fail(
            "arm.amplitude_g",
            format!(
                "{} g at {} Hz is a displacement of {} mm: allowed {}..={} mm",
                // As written, not recomputed from the displacement (1e-4, not 9.99...e-5).
                number(raw.amplitude_g.unwrap_or(amplitude_g)),
                number(frequency_hz),
                number(amplitude_m * 1e3),
                number(SHAKE_AMPLITUDE_MM.0),
                number(SHAKE_AMPLITUDE_MM.1)
            ),
        );
    }
    let cycles = *raw.cycles.get_or_insert(20);
    if !(SHAKE_CYCLES.0..=SHAKE_CYCLES.1).contains(&cycles) {
        return fail(
            "arm.cycles",
            format!(
                "{cycles} is out of range: allowed {}..={}",
                SHAKE_CYCLES.0, SHAKE_CYCLES.1
            ),
        );
    }
    // At least 1e-4 s (one cycle at the top frequency), so only the upper end can fail.
    let stroke_s = cycles as f64 / frequency_hz;
    if stroke_s > SEGMENT_DURATION_S.1 {
        return fail(
            "arm.cycles",
            format!(
                "{cycles} cycles at {} Hz last {stroke_s:e} s per mounting: at most {:e} s",
                number(frequency_hz),
                SEGMENT_DURATION_S.1
            ),
        );
    }
    Ok((
        Stroke::Sine {
            amplitude_m,
            frequency_hz,
        },
        stroke_s,
    ))
}

/// The most tones a random stroke has: its cost per sample grows with them, and 128
/// random phases already give the multisine a Gaussian-like amplitude distribution.
pub const MAX_SHAKE_TONES: u32 = 128;
/// The largest rms a random stroke may ask for, g: a quarter of the sine's limit, since
/// a random-phase multisine's peaks reach 3 to 4.5 times its rms.
pub const MAX_SHAKE_RMS_G: f64 = MAX_SHAKE_G / 4.0;
/// The fewest cycles of a random stroke's lowest tone per mounting: each taper takes a
/// tenth of the stroke, so it spans at least one of them.
pub const MIN_SHAKE_LOW_CYCLES: f64 = 10.0;

/// A band-limited random stroke's keys: the stroke and its length per mounting, seconds.
/// Tones every `1 / duration_s` Hz across the band (its frequency resolution), at most
/// [`MAX_SHAKE_TONES`] (spread evenly from the lowest to the highest if more would fit).
fn random_stroke(raw: &RawArm, gravity: f64) -> Result<(Stroke, f64)> {
    let need = "is required by a random stroke (arm.waveform = \"random\")";
    let Some(band) = &raw.band_hz else {
        return fail("arm.band_hz", format!("{need}: [lowest, highest] Hz"));
    };
    if band.len() != 2 {
        return fail(
            "arm.band_hz",
            format!("has {} values: give two, [lowest, highest] Hz", band.len()),
        );
    }
    let lo = within_range("arm.band_hz.0", band[0], SHAKE_FREQUENCY_HZ)?;
    let hi = within_range("arm.band_hz.1", band[1], SHAKE_FREQUENCY_HZ)?;
    if hi <= lo {
        return fail(
            "arm.band_hz.1",
            format!(
                "{} Hz is not above arm.band_hz.0 ({} Hz): give [lowest, highest]",
                number(hi),
                number(lo)
            ),
        );
    }
    let rms_g = match raw.rms_g {
        Some(v) => within_range("arm.rms_g", v, (1e-6, MAX_SHAKE_RMS_G))?,
        None => return fail("arm.rms_g", format!("{need}: the rms acceleration, g")),
    };
    let duration_s = match raw.duration_s {
        Some(v) => within_range("arm.duration_s", v, SEGMENT_DURATION_S)?,
        None => {
            return fail(
                "arm.duration_s",
                format!("{need}: each mounting's stroke, seconds"),
            );
        }
    };
    if lo * duration_s < MIN_SHAKE_LOW_CYCLES {
        return fail(
            "arm.duration_s",
            format!(
                "{} s is {} cycles of the band's lowest frequency ({} Hz): at least {MIN_SHAKE_LOW_CYCLES} (each taper takes a tenth of the stroke)",
                number(duration_s),
                number(lo * duration_s),
                number(lo)
            ),
        );
    }
    let resolution = (hi - lo) * duration_s;
    if resolution < 1.0 {
        return fail(
            "arm.band_hz",
            format!(
                "[{}, {}] Hz is narrower than the stroke's frequency resolution (1 / arm.duration_s = {} Hz): a multisine needs two tones",
                number(lo),
                number(hi),
                number(1.0 / duration_s)
            ),
        );
    }
    // A float-to-int cast saturates: a huge band times a long stroke is MAX_SHAKE_TONES.
    let tones = (resolution.floor() as u64)
        .saturating_add(1)
        .min(MAX_SHAKE_TONES as u64) as u32;
    let stroke = RandomStroke {
        band_hz: [lo, hi],
        rms_g,
        tones,
        spacing_hz: (hi - lo) / (tones - 1) as f64,
        tone_accel_mps2: rms_g * gravity * (2.0 / tones as f64).sqrt(),
        phase_key: 0,
    };
    let stroke_mm = stroke.stroke_bound_m() * 1e3;
    if stroke_mm > SHAKE_AMPLITUDE_MM.1 {
        return fail(
            "arm.band_hz.0",
            format!(
                "{} g rms from {} Hz may need a stroke of {stroke_mm:.1} mm (the tones' displacements summed): at most {} mm; raise the band's lowest frequency or lower arm.rms_g",
                number(rms_g),
                number(lo),
                number(SHAKE_AMPLITUDE_MM.1)
            ),
        );
    }
    Ok((Stroke::Random(stroke), duration_s))
}

/// A shake's stroke frequency against the accelerometer that must see it: below its
/// Nyquist frequency (half the output data rate) and within its output low-pass filter's
/// band (at most the -3 dB cutoff), or the reading is not the applied acceleration.
fn shake_fits_sensor(arm: &ArmSpec, accelerometer: Option<&SensorSpec>) -> Result<()> {
    // The highest frequency the stroke puts in, and the key that sets it.
    let Some((f, key)) = arm.segments.iter().find_map(|s| match s.motion {
        Motion::Shake {
            stroke: Stroke::Sine { frequency_hz, .. },
            ..
        } => Some((frequency_hz, "arm.frequency_hz")),
        Motion::Shake {
            stroke: Stroke::Random(r),
            ..
        } => Some((r.band_hz[1], "arm.band_hz.1")),
        _ => None,
    }) else {
        return Ok(());
    };
    let Some(a) = accelerometer else {
        return fail(
            "accelerometer",
            "is required by protocol \"shake\": it is the sensor a shaker tests",
        );
    };
    if f >= a.rate_hz / 2.0 {
        return fail(
            key,
            format!(
                "{} Hz is at or above the accelerometer's Nyquist frequency ({} Hz, half of accelerometer.rate_hz)",
                number(f),
                number(a.rate_hz / 2.0)
            ),
        );
    }
    if let Some(lp) = &a.physics.lowpass
        && f > lp.cutoff_hz
    {
        return fail(
            key,
            format!(
                "{} Hz is above the accelerometer's output filter band (accelerometer.lowpass cutoff {} Hz)",
                number(f),
                number(lp.cutoff_hz)
            ),
        );
    }
    Ok(())
}

fn validate_segment(prefix: &str, s: &mut RawSegment, settle_s: f64) -> Result<Segment> {
    let f = |k: &str| format!("{prefix}{k}");
    let duration_s = within_range(&f("duration_s"), s.duration_s, SEGMENT_DURATION_S)?;
    // At most half a hold goes to the settling; other kinds keep the whole segment.
    let start_s = match s.kind {
        SegmentKind::Hold => settle_s.min(duration_s / 2.0),
        _ => 0.0,
    };
    let acquire = window(
        &f("acquire_s"),
        s.acquire_s.get_or_insert(vec![start_s, duration_s]),
        duration_s,
    )?;
    let require = |v: Option<f64>, k: &str| -> Result<f64> {
        match v {
            Some(x) => Ok(x),
            None => fail(
                &f(k),
                format!("is required by a \"{}\" segment", s.kind.name()),
            ),
        }
    };
    let here = |s: &RawSegment| -> Result<Pose> {
        pose(
            prefix,
            require(s.phi_deg, "phi_deg")?,
            s.psi_deg.unwrap_or(0.0),
            require(s.theta_deg, "theta_deg")?,
        )
    };
    let motion = match s.kind {
        SegmentKind::Hold => {
            unused(&f("rate_dps"), s.rate_dps.is_some(), "hold")?;
            unused(&f("ramp_s"), s.ramp_s.is_some(), "hold")?;
            unused(&f("to"), s.to.is_some(), "hold")?;
            Motion::Hold(here(s)?)
        }
        SegmentKind::Rotation => {
            unused(&f("to"), s.to.is_some(), "rotation")?;
            let start = pose(
                prefix,
                require(s.phi_deg, "phi_deg")?,
                s.psi_deg.unwrap_or(0.0),
                s.theta_deg.unwrap_or(0.0),
            )?;
            let rate_dps = within(
                &f("rate_dps"),
                require(s.rate_dps, "rate_dps")?,
                -MAX_ARM_RATE_DPS,
                MAX_ARM_RATE_DPS,
            )?;
            let ramp_s = non_negative(&f("ramp_s"), *s.ramp_s.get_or_insert(0.0))?;
            if 2.0 * ramp_s > duration_s {
                return fail(
                    &f("ramp_s"),
                    format!("{ramp_s} s: need 2 ramp_s <= duration_s ({duration_s} s)"),
                );
            }
            Motion::Rotation {
                start,
                rate_dps,
                ramp_s,
            }
        }
        SegmentKind::Slew => {
            unused(&f("rate_dps"), s.rate_dps.is_some(), "slew")?;
            unused(&f("ramp_s"), s.ramp_s.is_some(), "slew")?;
            let from = here(s)?;
            let to = match &s.to {
                Some(t) => pose(&f("to."), t.phi_deg, t.psi_deg, t.theta_deg)?,
                None => {
                    return fail(
                        &f("to"),
                        "is required by a \"slew\" segment: { phi_deg, psi_deg, theta_deg }",
                    );
                }
            };
            Motion::Slew { from, to }
        }
    };
    Ok(Segment {
        motion,
        duration_ns: seconds_to_ns(duration_s),
        acquire_ns: [seconds_to_ns(acquire[0]), seconds_to_ns(acquire[1])],
    })
}

/// The largest scale-factor non-linearity a scenario may give, % of full scale: ten times
/// the worst phone-grade data sheet (about 1 %); beyond it the "second-order term" is no
/// longer a small correction to a linear sensor.
pub const MAX_NONLINEARITY_PCT_FS: f64 = 10.0;

/// The checks both sensors share, on the keys of either table.
fn validate_sensor(c: SensorParts<'_>) -> Result<SensorSpec> {
    let p = c.prefix;
    let f = |k: &str| format!("{p}.{k}");
    let range = within_range(
        &f(c.range.key),
        *c.range.value,
        match c.kind {
            SensorKind::Accelerometer => RANGE_G,
            SensorKind::Gyroscope => RANGE_DPS,
        },
    )?;
    bits(&f("bits"), c.bits)?;
    let rate_hz = within_range(&f("rate_hz"), c.rate_hz, RATE_HZ)?;
    let rounding = *c.rounding.get_or_insert(Rounding::Nearest);
    let noise_std = match (c.noise_std.value, c.noise_density.value) {
        (Some(_), Some(_)) => {
            return fail(
                &f(c.noise_density.key),
                format!(
                    "give either {} or {}, not both",
                    c.noise_std.key, c.noise_density.key
                ),
            );
        }
        (Some(_), None) => axes(&f(c.noise_std.key), c.noise_std.value, non_negative)?
            .map(|v| v * c.noise_std.unit),
        (None, Some(_)) => axes(&f(c.noise_density.key), c.noise_density.value, non_negative)?
            .map(|v| v * c.noise_density.unit * rate_hz.sqrt()),
        (None, None) => [0.0; 3],
    };
    let noise_key = if c.noise_std.value.is_some() {
        c.noise_std.key
    } else {
        c.noise_density.key
    };
    at_most_range(&f(noise_key), noise_std, range)?;
    let bias = axes(&f(c.bias.key), c.bias.value, any_finite)?.map(|v| v * c.bias.unit);
    for (i, b) in bias.iter().enumerate() {
        if b.abs() >= range {
            return fail(
                &format!("{}.{i}", f(c.bias.key)),
                "exceeds the full-scale range",
            );
        }
    }
    let scale = axes(&f("scale_ppm"), c.scale_ppm, |k, v| {
        within(k, v, -500_000.0, 500_000.0)
    })?
    .map(|v| v * 1e-6);
    let mis = axes(&f("misalignment_deg"), c.misalignment_deg, any_finite)?;
    if (mis[0] * mis[0] + mis[1] * mis[1] + mis[2] * mis[2]).sqrt() > 180.0 {
        return fail(
            &f("misalignment_deg"),
            "is a rotation vector longer than 180 degrees",
        );
    }
    let nonorth = axes(
        &f("nonorthogonality_deg"),
        c.nonorthogonality_deg,
        |k, v| within(k, v, -30.0, 30.0),
    )?
    .map(f64::to_radians);
    let nonlinearity_pct_fs = axes(&f("nonlinearity_pct_fs"), c.nonlinearity_pct_fs, |k, v| {
        within(k, v, -MAX_NONLINEARITY_PCT_FS, MAX_NONLINEARITY_PCT_FS)
    })?;
    let random_walk = axes(&f(c.random_walk.key), c.random_walk.value, non_negative)?
        .map(|v| v * c.random_walk.unit);
    // Per sqrt(second): a walk that crosses the full scale within a second is no bias.
    at_most_range(&f(c.random_walk.key), random_walk, range)?;
    let (bi_std, bi_tau) = match c.bias_instability {
        None => ([0.0; 3], [0.0; 3]),
        Some((std_keyed, tau)) => {
            let std_key = f(&format!("bias_instability.{}", std_keyed.key));
            let std = axes(&std_key, &Some(std_keyed.value.clone()), non_negative)?
                .map(|v| v * std_keyed.unit);
            at_most_range(&std_key, std, range)?;
            let tau = axes(
                &f("bias_instability.correlation_time_s"),
                &Some(tau.clone()),
                |k, v| within_range(k, v, CORRELATION_TIME_S),
            )?;
            (std, tau)
        }
    };
    let bias_field = match c.bias_field {
        None => None,
        Some(BiasFieldParts {
            degree,
            rms,
            coefficients,
        }) => {
            let (rms_key, rms, unit) = (rms.key, rms.value, rms.unit);
            let (coef_key, coef) = (coefficients.key, coefficients.value);
            if !(2..=MAX_BIAS_FIELD_DEGREE as i64).contains(&degree) {
                return fail(
                    &f("bias_field.degree"),
                    format!("{degree} is out of range: allowed 2..={MAX_BIAS_FIELD_DEGREE}"),
                );
            }
            let degree = degree as usize;
            let n = (degree + 1) * (degree + 1) - 4;
            let source = match (rms, coef) {
                (Some(_), Some(_)) | (None, None) => {
                    return fail(
                        &f("bias_field"),
                        format!("give exactly one of {rms_key} and {coef_key}"),
                    );
                }
                (Some(_), None) => {
                    let key = f(&format!("bias_field.{rms_key}"));
                    let rms = axes(&key, rms, non_negative)?.map(|v| v * unit);
                    BiasFieldSource::Rms(at_most_range(&key, rms, range)?)
                }
                (None, Some(rows)) => {
                    let key = f(&format!("bias_field.{coef_key}"));
                    if rows.len() != 3 {
                        return fail(
                            &key,
                            format!("has {} rows: give one list per axis x, y, z", rows.len()),
                        );
                    }
                    let mut out: [Vec<f64>; 3] = Default::default();
                    for (i, row) in rows.iter().enumerate() {
                        if row.len() != n {
                            return fail(
                                &format!("{key}.{i}"),
                                format!(
                                    "has {} coefficients: degree {degree} needs (L+1)^2 - 4 = {n}",
                                    row.len()
                                ),
                            );
                        }
                        for (j, v) in row.iter().enumerate() {
                            let v = finite(&format!("{key}.{i}.{j}"), *v)?;
                            if (v * unit).abs() > range {
                                return fail(
                                    &format!("{key}.{i}.{j}"),
                                    "is larger than the full-scale range",
                                );
                            }
                        }
                        out[i] = row.iter().map(|v| v * unit).collect();
                    }
                    BiasFieldSource::Coefficients(out)
                }
            };
            Some(BiasFieldSpec { degree, source })
        }
    };
    let period_ns = 1e9 / rate_hz;
    let jitter = non_negative(&f("time_jitter_ns"), *c.time_jitter_ns.get_or_insert(0.0))?;
    if jitter > period_ns / 10.0 {
        return fail(
            &f("time_jitter_ns"),
            format!(
                "{jitter} is out of range: allowed 0..={} (a tenth of the sample period)",
                period_ns / 10.0
            ),
        );
    }
    let lowpass = match (c.lowpass_cutoff_hz, c.lowpass_order.as_ref()) {
        (None, Some(_)) => {
            return fail(
                &f("lowpass_order"),
                "needs lowpass_cutoff_hz (the filter's -3 dB frequency)",
            );
        }
        (None, None) => None,
        (Some(fc), _) => {
            let fc = positive(&f("lowpass_cutoff_hz"), *fc)?;
            if fc >= rate_hz / 2.0 {
                return fail(
                    &f("lowpass_cutoff_hz"),
                    format!(
                        "{fc} is out of range: must be below half the output data rate ({} Hz)",
                        rate_hz / 2.0
                    ),
                );
            }
            let order = *c.lowpass_order.get_or_insert(1);
            if !(1..=2).contains(&order) {
                return fail(
                    &f("lowpass_order"),
                    format!("{order} is out of range: allowed 1 or 2"),
                );
            }
            Some(LowpassSpec {
                cutoff_hz: fc,
                order: order as u32,
            })
        }
    };
    let tb = c.temperature_bias;
    let temperature_bias_per_k = axes(&f(tb.key), tb.value, any_finite)?.map(|v| v * tb.unit);
    // Per kelvin: the full scale within one kelvin is already far beyond any part.
    at_most_range(&f(tb.key), temperature_bias_per_k, range)?;
    let temperature_scale_per_k = axes(
        &f("temperature_scale_ppm_per_k"),
        c.temperature_scale_ppm_per_k,
        |k, v| within(k, v, -10_000.0, 10_000.0),
    )?
    .map(|v| v * 1e-6);
    let time_offset_ms = match c.time_offset_ms {
        Some(ms) => within(&f("time_offset_ms"), *ms, -1000.0, 1000.0)?,
        None => 0.0,
    };
    Ok(SensorSpec {
        kind: c.kind,
        range,
        bits: c.bits as u32,
        rate_hz,
        rounding,
        noise_std,
        bias,
        scale,
        misalignment_rotvec_rad: mis.map(f64::to_radians),
        nonorthogonality_rad: nonorth,
        nonlinearity_pct_fs,
        bias_field,
        g_sensitivity: [[0.0; 3]; 3],
        random_walk,
        bias_instability_std: bi_std,
        bias_instability_tau_s: bi_tau,
        time_jitter_ns: jitter,
        physics: PhysicsSpec {
            lowpass,
            temperature_bias_per_k,
            temperature_scale_per_k,
            time_offset_ns: (time_offset_ms * 1e6).round() as i64,
            ..PhysicsSpec::default()
        },
    })
}

fn validate_accelerometer(a: &mut RawAccelerometer) -> Result<SensorSpec> {
    validate_accelerometer_at("accelerometer", a)
}

/// `prefix` is the table's path: `accelerometer` or `reference.accelerometer`.
fn validate_accelerometer_at(prefix: &'static str, a: &mut RawAccelerometer) -> Result<SensorSpec> {
    let mut parts = a.parts();
    parts.prefix = prefix;
    let mut spec = validate_sensor(parts)?;
    spec.physics.lever_arm_m = axes(
        &format!("{prefix}.lever_arm_mm"),
        &a.lever_arm_mm,
        |k, v| within(k, v, -5000.0, 5000.0),
    )?
    .map(|v| v * 1e-3);
    Ok(spec)
}

fn validate_gyroscope(g: &mut RawGyroscope) -> Result<SensorSpec> {
    validate_gyroscope_at("gyroscope", g)
}

/// `prefix` is the table's path: `gyroscope` or `reference.gyroscope`.
fn validate_gyroscope_at(prefix: &'static str, g: &mut RawGyroscope) -> Result<SensorSpec> {
    let mut parts = g.parts();
    parts.prefix = prefix;
    let mut spec = validate_sensor(parts)?;
    if let Some(lat) = g.earth_latitude_deg {
        spec.physics.earth_latitude_deg = Some(within(
            &format!("{prefix}.earth_latitude_deg"),
            lat,
            -90.0,
            90.0,
        )?);
    }
    if let Some(rows) = &g.g_sensitivity_dps_per_g {
        let key = &format!("{prefix}.g_sensitivity_dps_per_g");
        if rows.len() != 3 || rows.iter().any(|r| r.len() != 3) {
            return fail(
                key,
                "must be a 3x3 matrix: [[xx, xy, xz], [yx, yy, yz], [zx, zy, zz]]",
            );
        }
        for i in 0..3 {
            for j in 0..3 {
                // Per g: a full scale's worth of rate per g is beyond any part.
                spec.g_sensitivity[i][j] = within(
                    &format!("{key}.{i}.{j}"),
                    rows[i][j],
                    -spec.range,
                    spec.range,
                )?;
            }
        }
    }
    Ok(spec)
}

/// Checks a raw scenario, fills in its defaults, and converts it.
pub fn validate(raw: &mut RawScenario) -> Result<Scenario> {
    let name = raw.scenario.name.clone();
    if name.is_empty()
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "._-".contains(c))
    {
        return fail(
            "scenario.name",
            format!(
                "\"{name}\" is not allowed: use letters, digits, '.', '_' and '-' (it names a directory)"
            ),
        );
    }
    // `.` and `..` are the directory itself and its parent, not a directory of their own:
    // `runs/.` would replace `runs/`, and `selftest-..` reads as a path trick.
    if name == "." || name == ".." {
        return fail(
            "scenario.name",
            format!(
                "\"{name}\" is not allowed: it names the current or parent directory, not one of its own"
            ),
        );
    }
    let gravity_mps2 = within(
        "scenario.gravity_mps2",
        *raw.scenario.gravity_mps2.get_or_insert(9.80665),
        1.0,
        100.0,
    )?;
    let arm = validate_arm(&mut raw.arm, gravity_mps2)?;
    let accelerometer = raw
        .accelerometer
        .as_mut()
        .map(validate_accelerometer)
        .transpose()?;
    let gyroscope = raw.gyroscope.as_mut().map(validate_gyroscope).transpose()?;
    if accelerometer.is_none() && gyroscope.is_none() {
        return fail(
            "accelerometer",
            "no sensor: give [accelerometer], [gyroscope] or both",
        );
    }
    shake_fits_sensor(&arm, accelerometer.as_ref())?;
    let temperature = raw
        .temperature
        .as_mut()
        .map(validate_temperature)
        .transpose()?;
    let (mut accelerometer, mut gyroscope) = (accelerometer, gyroscope);
    for (spec, key) in [
        (
            accelerometer.as_mut(),
            "accelerometer.temperature_bias_mg_per_k",
        ),
        (gyroscope.as_mut(), "gyroscope.temperature_bias_dps_per_k"),
    ] {
        let Some(spec) = spec else { continue };
        temperature_coefficients(spec, key, temperature.as_ref())?;
    }
    let reference = raw
        .reference
        .as_mut()
        .map(|r| validate_reference(r, temperature.as_ref()))
        .transpose()?;
    if let Some(r) = &reference {
        reference_fits_device(r, accelerometer.as_ref(), gyroscope.as_ref())?;
    }
    let euroc = raw.output.as_ref().and_then(|o| o.euroc).unwrap_or(false);
    Ok(Scenario {
        name,
        description: raw.scenario.description.clone().unwrap_or_default(),
        seed: raw.scenario.seed,
        gravity_mps2,
        arm,
        accelerometer,
        gyroscope,
        euroc,
        temperature,
        ideal: false,
        reference,
    })
}

/// The largest |`reference.time_offset_ns`|: one second, the bound of a sensor's own
/// `time_offset_ms` (the two add up in the reference's stream, so at most 2 s together).
pub const MAX_REFERENCE_OFFSET_NS: f64 = 1e9;

/// The largest lag between the reference's gyroscope stream and the device's that a
/// scenario may set (pose offset plus the two sensors' own): the comparison searches
/// this far (`estimate::reference::MAX_SEARCHED_OFFSET_NS`).
pub const MAX_REFERENCE_LAG_NS: f64 = 2e9;

/// What a reference must share with the device for its comparison to be made: a sensor
/// of a kind the device has, and a gyroscope lag (the pose's offset plus the reference
/// gyroscope's own minus the device's) within the comparison's search
/// ([`MAX_REFERENCE_LAG_NS`]); each key is in range alone,
/// their sum need not be.
fn reference_fits_device(
    r: &ReferenceSpec,
    accelerometer: Option<&SensorSpec>,
    gyroscope: Option<&SensorSpec>,
) -> Result<()> {
    let shared = (r.accelerometer.is_some() && accelerometer.is_some())
        || (r.gyroscope.is_some() && gyroscope.is_some());
    if !shared {
        return fail(
            "reference",
            "has no sensor of a kind the device has: nothing to compare (give the reference an [reference.accelerometer] or [reference.gyroscope] the device also has)",
        );
    }
    if let (Some(rg), Some(dg)) = (&r.gyroscope, gyroscope) {
        let lag_ns = r.time_offset_ns as f64 + rg.physics.time_offset_ns as f64
            - dg.physics.time_offset_ns as f64;
        let max = MAX_REFERENCE_LAG_NS;
        if lag_ns.abs() > max {
            return fail(
                "reference.time_offset_ns",
                format!(
                    "with reference.gyroscope.time_offset_ms and gyroscope.time_offset_ms puts the reference gyroscope {:.3} s from the device's, beyond the comparison's search of +-{:.0} s",
                    lag_ns * 1e-9,
                    max * 1e-9
                ),
            );
        }
    }
    Ok(())
}

/// The largest |`reference.lever_arm_m`| per axis, metres: the bound of a sensor's own
/// `lever_arm_mm` (5 m).
pub const MAX_REFERENCE_LEVER_ARM_M: f64 = 5.0;

/// `[reference]`: its sensors through the main sensors' validation (errors name
/// `reference.accelerometer.<key>`), then its pose to the device.
fn validate_reference(
    r: &mut RawReference,
    temperature: Option<&TemperatureSpec>,
) -> Result<ReferenceSpec> {
    let mut accelerometer = r
        .accelerometer
        .as_mut()
        .map(|a| validate_accelerometer_at("reference.accelerometer", a))
        .transpose()?;
    let mut gyroscope = r
        .gyroscope
        .as_mut()
        .map(|g| validate_gyroscope_at("reference.gyroscope", g))
        .transpose()?;
    if accelerometer.is_none() && gyroscope.is_none() {
        return fail(
            "reference",
            "no reference sensor: give [reference.accelerometer], [reference.gyroscope] or both",
        );
    }
    for (spec, key) in [
        (
            accelerometer.as_mut(),
            "reference.accelerometer.temperature_bias_mg_per_k",
        ),
        (
            gyroscope.as_mut(),
            "reference.gyroscope.temperature_bias_dps_per_k",
        ),
    ] {
        let Some(spec) = spec else { continue };
        temperature_coefficients(spec, key, temperature)?;
    }
    let rot = axes("reference.rotation_deg", &r.rotation_deg, any_finite)?;
    if (rot[0] * rot[0] + rot[1] * rot[1] + rot[2] * rot[2]).sqrt() > 180.0 {
        return fail(
            "reference.rotation_deg",
            "is a rotation vector longer than 180 degrees",
        );
    }
    let lever_arm_m = axes("reference.lever_arm_m", &r.lever_arm_m, |k, v| {
        within(k, v, -MAX_REFERENCE_LEVER_ARM_M, MAX_REFERENCE_LEVER_ARM_M)
    })?;
    let offset = match r.time_offset_ns {
        Some(ns) => within(
            "reference.time_offset_ns",
            ns,
            -MAX_REFERENCE_OFFSET_NS,
            MAX_REFERENCE_OFFSET_NS,
        )?,
        None => 0.0,
    };
    Ok(ReferenceSpec {
        accelerometer,
        gyroscope,
        rotation_rotvec_rad: rot.map(f64::to_radians),
        lever_arm_m,
        time_offset_ns: offset.round() as i64,
    })
}

/// `[temperature]`: reference and points (times strictly increasing, from 0).
fn validate_temperature(t: &mut RawTemperature) -> Result<TemperatureSpec> {
    let reference_c = within(
        "temperature.reference_c",
        *t.reference_c.get_or_insert(25.0),
        -100.0,
        200.0,
    )?;
    if t.points.is_empty() {
        return fail(
            "temperature.points",
            "is empty: give at least one { t_s, temp_c } (one point: a constant temperature)",
        );
    }
    let mut points: Vec<[f64; 2]> = Vec::with_capacity(t.points.len());
    for (i, p) in t.points.iter().enumerate() {
        let t_s = within(
            &format!("temperature.points.{i}.t_s"),
            p.t_s,
            0.0,
            MAX_TOTAL_DURATION_S,
        )?;
        let c = within(
            &format!("temperature.points.{i}.temp_c"),
            p.temp_c,
            -100.0,
            200.0,
        )?;
        if let Some([prev, _]) = points.last()
            && t_s <= *prev
        {
            return fail(
                &format!("temperature.points.{i}.t_s"),
                format!("{t_s} must be later than the point before ({prev} s)"),
            );
        }
        points.push([t_s, c]);
    }
    Ok(TemperatureSpec {
        reference_c,
        points,
    })
}

/// A sensor's temperature coefficients need the profile; the bias they add must stay
/// inside the converter's range. Copies the profile into the spec.
fn temperature_coefficients(
    spec: &mut SensorSpec,
    bias_key: &str,
    profile: Option<&TemperatureSpec>,
) -> Result<()> {
    let p = &mut spec.physics;
    let on = p.temperature_bias_per_k.iter().any(|v| *v != 0.0)
        || p.temperature_scale_per_k.iter().any(|v| *v != 0.0);
    if !on {
        return Ok(());
    }
    let Some(profile) = profile else {
        return fail(
            bias_key,
            "temperature coefficients need a [temperature] profile (points = [{ t_s, temp_c }, ...])",
        );
    };
    let max_dt = profile
        .points
        .iter()
        .map(|[_, c]| (c - profile.reference_c).abs())
        .fold(0.0, f64::max);
    for (i, k) in p.temperature_bias_per_k.iter().enumerate() {
        if (k * max_dt + spec.bias[i]).abs() >= spec.range {
            return fail(
                &format!("{bias_key}.{i}"),
                format!(
                    "with the profile's largest |T - T_ref| = {max_dt} K the bias leaves the full-scale range"
                ),
            );
        }
    }
    p.temperature = Some(profile.clone());
    Ok(())
}
