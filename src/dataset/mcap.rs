//! `imu.mcap`: the samples as a ROS 2 bag (MCAP, profile `ros2`), one
//! `sensor_msgs/msg/Imu` per paired sample of the EuRoC export ([`super::euroc::pairs`]:
//! both sensors at one rate, stamped with the accelerometer's time), CDR-encoded
//! ([`super::cdr`]), chunks compressed with zstd. The schema embeds the full message
//! definition (`Imu` and every type it uses) as `ros2 bag record` does, so readers need no
//! ROS installation. Fields: `header.stamp` from `t_ns`, `header.frame_id` (`imu` by
//! default), orientation the message default (0, 0, 0, 1) with `orientation_covariance[0]
//! = -1` (no orientation estimate), `angular_velocity` in rad/s and `linear_acceleration`
//! as specific force in m/s^2 (the EuRoC file's numbers, bit for bit), and the two
//! covariances diagonal, each axis the variance of the white noise injected per sample
//! (converted to SI). They leave out quantization, bias and drift, which a filter tuned
//! from them must add; with the noise off (`--ideal`) they are zero, which ROS reads as
//! "covariance unknown".

use super::atomic::DestinationError;
use super::cdr::{CdrError, CdrReader, CdrWriter};
use super::euroc;
use crate::scenario::Scenario;
use std::collections::BTreeMap;
use std::path::Path;

/// The file name inside a dataset directory.
pub const FILE_NAME: &str = "imu.mcap";
/// The default topic (`--topic`).
pub const DEFAULT_TOPIC: &str = "/imu0";
/// The default `header.frame_id` (`--frame-id`).
pub const DEFAULT_FRAME_ID: &str = "imu";
/// The schema's name.
pub const SCHEMA_NAME: &str = "sensor_msgs/msg/Imu";
/// The schema's encoding: a ROS 2 `.msg` definition.
pub const SCHEMA_ENCODING: &str = "ros2msg";
/// The messages' encoding.
pub const MESSAGE_ENCODING: &str = "cdr";
/// The MCAP profile of ROS 2 bags.
pub const PROFILE: &str = "ros2";

/// `sensor_msgs/msg/Imu` with its dependencies, each after a line of 80 `=` and a
/// `MSG: package/Type` line: the layout rosbag2 writes into a bag's schema.
pub const IMU_DEFINITION: &str = "\
# An IMU sample. Accelerations in m/s^2 (not g), angular velocity in rad/s.
# A covariance of all zeros means \"unknown\"; element 0 set to -1 means the field holds
# no estimate and is to be ignored.

std_msgs/Header header

geometry_msgs/Quaternion orientation
float64[9] orientation_covariance # Row major about x, y, z axes

geometry_msgs/Vector3 angular_velocity
float64[9] angular_velocity_covariance # Row major about x, y, z axes

geometry_msgs/Vector3 linear_acceleration
float64[9] linear_acceleration_covariance # Row major x, y z

================================================================================
MSG: std_msgs/Header
# Stamp and coordinate frame of the data.

builtin_interfaces/Time stamp
string frame_id

================================================================================
MSG: builtin_interfaces/Time
# A point in time: seconds and nanoseconds since the epoch.

int32 sec
uint32 nanosec

================================================================================
MSG: geometry_msgs/Quaternion
# An orientation as a quaternion.

float64 x 0
float64 y 0
float64 z 0
float64 w 1

================================================================================
MSG: geometry_msgs/Vector3
# A vector in free space.

float64 x
float64 y
float64 z
";

/// Where the samples go and what frame they are in (`--topic`, `--frame-id`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct McapOptions {
    /// The channel's topic.
    pub topic: String,
    /// `header.frame_id` of every message.
    pub frame_id: String,
}

impl Default for McapOptions {
    fn default() -> Self {
        McapOptions {
            topic: DEFAULT_TOPIC.into(),
            frame_id: DEFAULT_FRAME_ID.into(),
        }
    }
}

/// The longest topic name, bytes: rmw's `RMW_TOPIC_MAX_NAME_LENGTH` (255 - 8; RTPS bounds a
/// DDS topic name at 256 characters and ROS 2 reserves 8 of them for its `rt/`-style prefixes),
/// so any topic written can be replayed onto a live ROS 2 graph.
pub const MAX_TOPIC_BYTES: usize = 255 - 8;

/// The longest frame id, bytes. ROS 2 sets none, but every message repeats it, so a long one
/// multiplies the bag's size (a 100 kB id makes each 300-byte sample 100 kB); 255 bytes is
/// the same bound as a topic's and far beyond any real frame name.
pub const MAX_FRAME_ID_BYTES: usize = 255;

/// Why a topic name is not a valid ROS 2 topic, if it is not: it follows the rules of
/// rcl's validator for a fully qualified name (`/`, then tokens of letters, digits and
/// `_` separated by single `/`, no token starting with a digit, no trailing `/`), the ROS 2
/// naming rule against repeated underscores (`__` is reserved), and rmw's length limit
/// ([`MAX_TOPIC_BYTES`]).
pub fn topic_problem(topic: &str) -> Option<String> {
    if topic.len() > MAX_TOPIC_BYTES {
        return Some(format!(
            "is {} bytes long, more than ROS 2's limit of {MAX_TOPIC_BYTES}",
            topic.len()
        ));
    }
    if topic.contains("__") {
        return Some("holds `__`: ROS 2 names may not repeat underscores".into());
    }
    let Some(rest) = topic.strip_prefix('/') else {
        return Some("must start with `/`".into());
    };
    if rest.is_empty() {
        return Some("needs a name after `/`".into());
    }
    for token in rest.split('/') {
        if token.is_empty() {
            return Some("has an empty token (`//` or a trailing `/`)".into());
        }
        if let Some(c) = token
            .chars()
            .find(|c| !(c.is_ascii_alphanumeric() || *c == '_'))
        {
            return Some(format!("holds {c:?}: only letters, digits, `_` and `/`"));
        }
        if token.starts_with(|c: char| c.is_ascii_digit()) {
            return Some(format!("token {token:?} starts with a digit"));
        }
    }
    None
}

/// Why a frame id cannot be written, if it cannot: it must be non-empty, at most
/// [`MAX_FRAME_ID_BYTES`] long, and printable (no control characters, so no NUL, which
/// CDR strings cannot hold).
pub fn frame_id_problem(frame_id: &str) -> Option<String> {
    if frame_id.is_empty() {
        Some("must not be empty".into())
    } else if frame_id.len() > MAX_FRAME_ID_BYTES {
        Some(format!(
            "is {} bytes long, more than the limit of {MAX_FRAME_ID_BYTES}",
            frame_id.len()
        ))
    } else if frame_id.chars().any(char::is_control) {
        Some("must not hold control characters".into())
    } else {
        None
    }
}

/// One `sensor_msgs/msg/Imu`.
#[derive(Debug, Clone, PartialEq)]
pub struct ImuMessage {
    /// `header.stamp.sec`.
    pub stamp_sec: i32,
    /// `header.stamp.nanosec`, below 10^9.
    pub stamp_nanosec: u32,
    /// `header.frame_id`.
    pub frame_id: String,
    /// `orientation` as `[x, y, z, w]` (the message's order).
    pub orientation_xyzw: [f64; 4],
    /// Row major.
    pub orientation_covariance: [f64; 9],
    /// rad/s.
    pub angular_velocity_radps: [f64; 3],
    /// Row major, (rad/s)^2.
    pub angular_velocity_covariance: [f64; 9],
    /// m/s^2, specific force.
    pub linear_acceleration_mps2: [f64; 3],
    /// Row major, (m/s^2)^2.
    pub linear_acceleration_covariance: [f64; 9],
}

/// `header.stamp` of a time in ns: whole seconds (rounded down) and the nanoseconds after
/// them; `None` outside the `int32` seconds of `builtin_interfaces/Time`.
pub fn stamp(t_ns: i64) -> Option<(i32, u32)> {
    let sec = i32::try_from(t_ns.div_euclid(1_000_000_000)).ok()?;
    Some((sec, t_ns.rem_euclid(1_000_000_000) as u32))
}

impl ImuMessage {
    /// Encodes the message as CDR into `buf` (cleared first).
    pub fn encode(&self, buf: &mut Vec<u8>) -> Result<(), CdrError> {
        let mut w = CdrWriter::new(buf);
        w.i32(self.stamp_sec);
        w.u32(self.stamp_nanosec);
        w.string(&self.frame_id)?;
        w.f64s(&self.orientation_xyzw);
        w.f64s(&self.orientation_covariance);
        w.f64s(&self.angular_velocity_radps);
        w.f64s(&self.angular_velocity_covariance);
        w.f64s(&self.linear_acceleration_mps2);
        w.f64s(&self.linear_acceleration_covariance);
        Ok(())
    }

    /// Decodes a CDR message [`ImuMessage::encode`] (or any ROS 2 writer) wrote.
    pub fn decode(bytes: &[u8]) -> Result<Self, CdrError> {
        let mut r = CdrReader::new(bytes)?;
        let msg = ImuMessage {
            stamp_sec: r.i32()?,
            stamp_nanosec: r.u32()?,
            frame_id: r.string()?,
            orientation_xyzw: r.f64s()?,
            orientation_covariance: r.f64s()?,
            angular_velocity_radps: r.f64s()?,
            angular_velocity_covariance: r.f64s()?,
            linear_acceleration_mps2: r.f64s()?,
            linear_acceleration_covariance: r.f64s()?,
        };
        r.finish()?;
        Ok(msg)
    }
}

fn diagonal(v: [f64; 3]) -> [f64; 9] {
    [v[0], 0.0, 0.0, 0.0, v[1], 0.0, 0.0, 0.0, v[2]]
}

/// The two covariances of every message, `(angular velocity, linear acceleration)`: the
/// white noise's variance per axis on the diagonal, in (rad/s)^2 and (m/s^2)^2 (zero
/// where a sensor is absent, which the pairing refuses anyway).
pub fn covariances(scn: &Scenario) -> ([f64; 9], [f64; 9]) {
    let var = |spec: Option<&crate::scenario::SensorSpec>, unit: f64| {
        spec.map_or([0.0; 3], |s| s.noise_std.map(|sd| (sd * unit).powi(2)))
    };
    (
        diagonal(var(scn.gyroscope.as_ref(), std::f64::consts::PI / 180.0)),
        diagonal(var(scn.accelerometer.as_ref(), scn.gravity_mps2)),
    )
}

/// Writes `dir/imu.mcap` from `dir/accel.csv` and `dir/gyro.csv` (see the module docs);
/// returns the number of messages.
pub fn write(dir: &Path, scn: &Scenario, opts: &McapOptions) -> Result<u64, DestinationError> {
    let path = dir.join(FILE_NAME);
    let fail = |why: String| DestinationError::Io {
        path: path.clone(),
        source: std::io::Error::other(why),
    };
    let mcap_err = |e: ::mcap::McapError| fail(e.to_string());
    let file = std::fs::File::create(&path).map_err(|source| DestinationError::Io {
        path: path.clone(),
        source,
    })?;
    let mut out = ::mcap::WriteOptions::new()
        .profile(PROFILE)
        .library(concat!("imubench ", env!("CARGO_PKG_VERSION")))
        .compression(Some(::mcap::Compression::Zstd))
        // One thread: the bytes then depend on nothing but the rows, and the cores stay
        // with the simulation that runs beside it in a sweep or CI.
        .compression_threads(0)
        .create(std::io::BufWriter::with_capacity(1 << 20, file))
        .map_err(mcap_err)?;
    let schema = out
        .add_schema(SCHEMA_NAME, SCHEMA_ENCODING, IMU_DEFINITION.as_bytes())
        .map_err(mcap_err)?;
    let channel = out
        .add_channel(schema, &opts.topic, MESSAGE_ENCODING, &BTreeMap::new())
        .map_err(mcap_err)?;
    let (gyro_cov, accel_cov) = covariances(scn);
    let mut orientation_covariance = [0.0; 9];
    orientation_covariance[0] = -1.0;
    let mut msg = ImuMessage {
        stamp_sec: 0,
        stamp_nanosec: 0,
        frame_id: opts.frame_id.clone(),
        orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
        orientation_covariance,
        angular_velocity_radps: [0.0; 3],
        angular_velocity_covariance: gyro_cov,
        linear_acceleration_mps2: [0.0; 3],
        linear_acceleration_covariance: accel_cov,
    };
    let mut buf = Vec::with_capacity(512);
    let mut count: u64 = 0;
    for row in euroc::pairs(dir, scn.gravity_mps2)? {
        let row = row?;
        let (sec, nanosec) = stamp(row.t_ns)
            .filter(|_| row.t_ns >= 0)
            .ok_or_else(|| fail(format!("stamp {} ns is outside 0..2^31 s", row.t_ns)))?;
        msg.stamp_sec = sec;
        msg.stamp_nanosec = nanosec;
        msg.angular_velocity_radps = row.angular_velocity_radps;
        msg.linear_acceleration_mps2 = row.specific_force_mps2;
        msg.encode(&mut buf).map_err(|e| fail(e.to_string()))?;
        out.write_to_known_channel(
            &::mcap::records::MessageHeader {
                channel_id: channel,
                // The message's index; the field is 32 bits wide, so it wraps past 2^32.
                sequence: count as u32,
                log_time: row.t_ns as u64,
                publish_time: row.t_ns as u64,
            },
            &buf,
        )
        .map_err(mcap_err)?;
        count += 1;
    }
    out.finish().map_err(mcap_err)?;
    std::io::Write::flush(&mut out.into_inner()).map_err(|source| DestinationError::Io {
        path: path.clone(),
        source,
    })?;
    Ok(count)
}
