//! The scenario file as written: a serde mirror of the TOML with every key optional where
//! the format allows, unknown keys rejected. Nothing here is checked beyond its type;
//! [`super::validate`] turns it into a [`super::Scenario`] and writes the defaults it
//! chose back into it, so the manifest records the fully resolved scenario.

use super::spec::{Protocol, Rounding, SensorKind};
use serde::{Deserialize, Serialize};

/// A whole scenario file.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawScenario {
    /// `[scenario]`: name, description, seed.
    pub scenario: RawMeta,
    /// `[arm]`: the protocol and its imperfections.
    pub arm: RawArm,
    /// `[accelerometer]`, if simulated.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accelerometer: Option<RawAccelerometer>,
    /// `[gyroscope]`, if simulated.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gyroscope: Option<RawGyroscope>,
    /// `[temperature]`: the temperature profile over the run (an optional physics term).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temperature: Option<RawTemperature>,
    /// `[output]`: what to write besides the dataset.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub output: Option<RawOutput>,
    /// `[reference]`: a second, reference IMU rigidly attached to the device (issue 21).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<RawReference>,
    /// `[sweep]`: the what-if sweep `imubench sweep` runs on this scenario. Type-checked
    /// with the rest of the file, ignored by `generate`, `run` and `validate`, and never
    /// written to a manifest (it does not change what a dataset holds).
    #[serde(default, skip_serializing)]
    pub sweep: Option<RawSweep>,
}

/// `[sweep]` (see `crate::sweep`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSweep {
    /// The varied keys, in order (the first is the x axis of the plots).
    #[serde(default)]
    pub vary: Option<Vec<RawVary>>,
    /// Monte-Carlo trials per setting.
    #[serde(default)]
    pub trials: Option<i64>,
    /// Metric names (default: every applicable default metric).
    #[serde(default)]
    pub metrics: Option<Vec<String>>,
}

/// One `[[sweep.vary]]` entry (or `vary = [{ path = ..., values = ... }]`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawVary {
    /// Dotted path as `--set` takes it, e.g. `accelerometer.bits`.
    pub path: String,
    /// The values: a TOML array (`[8, 10, 12]`), or a string in the `--vary` syntax
    /// (`"8:16:1"`, `"0.1,0.2,0.4"`).
    pub values: RawVaryValues,
}

/// The values of a varied key.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum RawVaryValues {
    /// A string in the `--vary` syntax.
    Text(String),
    /// A list of TOML values.
    List(Vec<toml::Value>),
}

/// `[temperature]`: a piecewise-linear profile (one point: constant; two: a ramp).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawTemperature {
    /// Reference temperature of the bias and scale values, deg C (default 25).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_c: Option<f64>,
    /// `[{ t_s, temp_c }, ...]`, times strictly increasing.
    pub points: Vec<RawTemperaturePoint>,
}

/// One point of the temperature profile.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawTemperaturePoint {
    /// Time from the start, seconds.
    pub t_s: f64,
    /// Temperature, deg C.
    pub temp_c: f64,
}

/// `[scenario]`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawMeta {
    /// Name of the experiment; also the default output directory `runs/<name>/`.
    pub name: String,
    /// One line on what the scenario is.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Seed of every random stream (a negative one is a type error).
    pub seed: u64,
    /// Standard gravity used to convert g to m/s^2 (default 9.80665).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity_mps2: Option<f64>,
}

/// A grid axis: one number, a list, or an evenly spaced range with both ends included.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(untagged)]
pub enum RawGrid {
    /// A single value.
    One(f64),
    /// An explicit list.
    List(Vec<f64>),
    /// `{ from, to, count }`: `count` values from `from` to `to` inclusive.
    Range {
        /// First value.
        from: f64,
        /// Last value.
        to: f64,
        /// Number of values.
        count: i64,
    },
}

/// A per-axis quantity: one number for all three axes, or `[x, y, z]`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum RawAxes {
    /// The same value on x, y and z.
    All(f64),
    /// One value per axis.
    PerAxis(Vec<f64>),
}

/// By hand rather than `untagged`: the same two shapes (an integer read as its `f64`, as
/// the untagged form read it; the list's length is the validator's to check), but a value
/// of neither shape is refused with the shapes it may take, not with "data did not match
/// any variant of untagged enum RawAxes".
impl<'de> Deserialize<'de> for RawAxes {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct AxesVisitor;
        impl<'de> serde::de::Visitor<'de> for AxesVisitor {
            type Value = RawAxes;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("one number for all three axes or a list [x, y, z] of numbers")
            }
            fn visit_f64<E>(self, v: f64) -> Result<RawAxes, E> {
                Ok(RawAxes::All(v))
            }
            fn visit_i64<E>(self, v: i64) -> Result<RawAxes, E> {
                Ok(RawAxes::All(v as f64))
            }
            fn visit_u64<E>(self, v: u64) -> Result<RawAxes, E> {
                Ok(RawAxes::All(v as f64))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<RawAxes, A::Error> {
                // The hint is the input's claim: capped, so a huge one allocates nothing.
                let mut v = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(3));
                while let Some(x) = seq.next_element::<f64>()? {
                    v.push(x);
                }
                Ok(RawAxes::PerAxis(v))
            }
        }
        d.deserialize_any(AxesVisitor)
    }
}

/// `[arm]`. Which keys apply depends on `protocol`; the validator rejects the others.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawArm {
    /// `"static_grid"`, `"rate_grid"` or `"segments"`.
    pub protocol: Protocol,
    /// Elevation of the rotation axis, degrees (grids).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phi_deg: Option<RawGrid>,
    /// Azimuth of the rotation axis, degrees (grids).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub psi_deg: Option<RawGrid>,
    /// Rotation angle about the axis, degrees (static grid).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta_deg: Option<RawGrid>,
    /// Length of each hold, seconds (static grid).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hold_s: Option<f64>,
    /// Acquisition window `[start, end)` inside each hold, seconds (static grid).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acquire_s: Option<Vec<f64>>,
    /// Rotation rates, deg/s (rate grid).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rates_dps: Option<RawGrid>,
    /// Length of each constant-rate rotation, seconds (rate grid).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation_s: Option<f64>,
    /// Time not acquired at the start and at the end of each rotation, seconds (rate grid).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub discard_s: Option<f64>,
    /// Spin-up and spin-down time of each rotation, seconds (rate grid).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ramp_s: Option<f64>,
    /// The segment list (protocol `segments`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub segments: Option<Vec<RawSegment>>,
    /// Pose repeatability: std of the per-segment orientation error, degrees per axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub repeatability_deg: Option<f64>,
    /// Damped residual oscillation after each move.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settling: Option<RawSettling>,
    /// Length of each 360 deg turn, seconds (ferraris).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turn_s: Option<f64>,
    /// Length of each move between holds, seconds (ferraris, multi_position).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slew_s: Option<f64>,
    /// Number of random static orientations (multi_position, at least 9).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poses: Option<i64>,
    /// Std per axis of how far each face is from lying exactly on an axis, degrees
    /// (ferraris: the phone is laid down by hand).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub face_error_deg: Option<f64>,
    /// Std per perpendicular axis of how far each turn's axis is from the phone's axis,
    /// degrees (ferraris).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turn_axis_error_deg: Option<f64>,
    /// Depth of the pace modulation of each hand-held turn, 0..=0.9 (ferraris).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turn_rate_variation: Option<f64>,
    /// Hand tremor during the holds (ferraris, multi_position).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tremor: Option<RawTremor>,
    /// Distance of the device's origin from the turntable's spin axis, millimetres
    /// (rotating_arm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_mm: Option<f64>,
    /// The mountings, each naming the device axis that points radially outward:
    /// `"+x"`, `"-x"`, `"+y"`, `"-y"`, `"+z"`, `"-z"` (rotating_arm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radial_axes: Option<Vec<String>>,
    /// The mountings of a shaker, each naming the device axis translated along: `"+x"`,
    /// `"-x"`, `"+y"`, `"-y"`, `"+z"`, `"-z"` (shake).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shake_axes: Option<Vec<String>>,
    /// Stroke frequency, Hz (shake).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frequency_hz: Option<f64>,
    /// Displacement amplitude, millimetres (shake; or `amplitude_g`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude_mm: Option<f64>,
    /// Acceleration amplitude, g (shake; or `amplitude_mm`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude_g: Option<f64>,
    /// Whole strokes per mounting (shake).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cycles: Option<i64>,
    /// The stroke's waveform (shake): `"sine"` (the default) or `"random"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub waveform: Option<ShakeWaveform>,
    /// The band of a random stroke, `[lowest, highest]` Hz (shake, waveform random).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub band_hz: Option<Vec<f64>>,
    /// The rms acceleration of a random stroke, g (shake, waveform random).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rms_g: Option<f64>,
    /// The length of each mounting's random stroke, seconds (shake, waveform random).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration_s: Option<f64>,
}

/// A shaker's waveform (`arm.waveform`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ShakeWaveform {
    /// Whole cycles of a sinusoid (`frequency_hz`, `amplitude_g` or `amplitude_mm`,
    /// `cycles`).
    Sine,
    /// A band-limited random-phase multisine (`band_hz`, `rms_g`, `duration_s`).
    Random,
}

/// `arm.tremor`: a sinusoid per axis of `amplitude_deg` near `frequency_hz` during holds.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawTremor {
    /// Amplitude per axis, degrees.
    pub amplitude_deg: f64,
    /// Centre frequency, Hz.
    pub frequency_hz: f64,
}

/// `arm.settling`: `amplitude_deg * exp(-t / decay_s) * sin(2 pi frequency_hz t)`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawSettling {
    /// Initial amplitude of the angular oscillation, degrees.
    pub amplitude_deg: f64,
    /// Oscillation frequency, Hz.
    pub frequency_hz: f64,
    /// Exponential decay time constant, seconds.
    pub decay_s: f64,
}

/// A pose: axis elevation and azimuth, rotation angle (degrees).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawPose {
    /// Axis elevation, degrees.
    pub phi_deg: f64,
    /// Axis azimuth, degrees.
    #[serde(default)]
    pub psi_deg: f64,
    /// Rotation angle, degrees.
    pub theta_deg: f64,
}

/// What one `[[arm.segments]]` entry does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SegmentKind {
    /// Stay at a pose.
    Hold,
    /// Rotate at a constant rate about a fixed axis.
    Rotation,
    /// Move from one pose to another.
    Slew,
}

impl SegmentKind {
    /// The scenario spelling.
    pub fn name(self) -> &'static str {
        match self {
            SegmentKind::Hold => "hold",
            SegmentKind::Rotation => "rotation",
            SegmentKind::Slew => "slew",
        }
    }
}

/// One `[[arm.segments]]` entry.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawSegment {
    /// `"hold"`, `"rotation"` or `"slew"`.
    pub kind: SegmentKind,
    /// Length of the segment, seconds.
    pub duration_s: f64,
    /// Hold pose / rotation axis elevation / slew start, degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phi_deg: Option<f64>,
    /// Hold pose / rotation axis azimuth / slew start, degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub psi_deg: Option<f64>,
    /// Hold pose angle / rotation start angle / slew start, degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta_deg: Option<f64>,
    /// Rotation rate, deg/s (rotation).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate_dps: Option<f64>,
    /// Spin-up / spin-down time, seconds (rotation).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ramp_s: Option<f64>,
    /// Acquisition window `[start, end)` within the segment, seconds (default: all of it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acquire_s: Option<Vec<f64>>,
    /// Target pose of a slew.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to: Option<RawPose>,
}

/// A per-sensor quantity as [`super::validate`] reads it: its key in the sensor's table,
/// the raw value, and the factor from the key's unit to the sensor's (g or deg/s).
#[derive(Debug)]
pub struct Keyed<'a, T> {
    /// Key in the sensor's table, e.g. `noise_std_mg`.
    pub key: &'static str,
    /// The value as written.
    pub value: &'a T,
    /// Multiplies the written value into the sensor's unit.
    pub unit: f64,
}

/// A bias field as [`super::validate`] reads it.
#[derive(Debug)]
pub struct BiasFieldParts<'a> {
    /// Highest spherical-harmonic degree L.
    pub degree: i64,
    /// Target RMS per axis.
    pub rms: Keyed<'a, Option<RawAxes>>,
    /// Explicit coefficients per axis.
    pub coefficients: Keyed<'a, Option<Vec<Vec<f64>>>>,
}

/// The keys both sensor tables share, borrowed for [`super::validate`]; defaults chosen
/// there are written back through the `&mut` ones.
#[derive(Debug)]
pub struct SensorParts<'a> {
    /// `accelerometer` or `gyroscope`: the prefix of every field path.
    pub prefix: &'static str,
    /// The sensor.
    pub kind: SensorKind,
    /// Full scale.
    pub range: Keyed<'a, f64>,
    /// Converter resolution, bits.
    pub bits: i64,
    /// Output data rate, Hz.
    pub rate_hz: f64,
    /// Rounding mode (default written back).
    pub rounding: &'a mut Option<Rounding>,
    /// White-noise std per sample.
    pub noise_std: Keyed<'a, Option<RawAxes>>,
    /// White-noise density (its unit factor is per sqrt(Hz)).
    pub noise_density: Keyed<'a, Option<RawAxes>>,
    /// Constant bias.
    pub bias: Keyed<'a, Option<RawAxes>>,
    /// Scale-factor error, ppm.
    pub scale_ppm: &'a Option<RawAxes>,
    /// Mounting misalignment, degrees.
    pub misalignment_deg: &'a Option<RawAxes>,
    /// Non-orthogonality, degrees.
    pub nonorthogonality_deg: &'a Option<RawAxes>,
    /// Scale-factor non-linearity (second-order term), % of full scale.
    pub nonlinearity_pct_fs: &'a Option<RawAxes>,
    /// Bias random walk.
    pub random_walk: Keyed<'a, Option<RawAxes>>,
    /// Gauss-Markov std (keyed inside `bias_instability`) and correlation time.
    pub bias_instability: Option<(Keyed<'a, RawAxes>, &'a RawAxes)>,
    /// Orientation-dependent bias.
    pub bias_field: Option<BiasFieldParts<'a>>,
    /// Time-stamp jitter, ns (default written back).
    pub time_jitter_ns: &'a mut Option<f64>,
    /// Low-pass cutoff, Hz.
    pub lowpass_cutoff_hz: &'a Option<f64>,
    /// Low-pass order (default written back).
    pub lowpass_order: &'a mut Option<i64>,
    /// Time offset, ms.
    pub time_offset_ms: &'a Option<f64>,
    /// Bias change per kelvin.
    pub temperature_bias: Keyed<'a, Option<RawAxes>>,
    /// Scale change per kelvin, ppm/K.
    pub temperature_scale_ppm_per_k: &'a Option<RawAxes>,
}

/// One sensor's table, its `bias_field` and `bias_instability` sub-tables, and its
/// [`SensorParts`], from one field list: the two sensors differ only in the names (and
/// units) of their unit-carrying keys and in a few keys of their own. (serde's `flatten`
/// would share the list but does not combine with `deny_unknown_fields`.)
macro_rules! raw_sensor {
    (
        $(#[$doc:meta])*
        $name:ident, $bias_field:ident, $bias_instability:ident {
            kind: $kind:expr,
            unit: $unit:literal,
            range: $range:literal,
            noise_std: ($noise_std:literal, $noise_std_unit:expr),
            noise_density: ($noise_density:literal, $noise_density_unit:expr),
            bias: ($bias:literal, $bias_unit:expr),
            random_walk: ($random_walk:literal, $random_walk_unit:expr),
            bias_instability_std: ($bi_std:literal, $bi_std_unit:expr),
            bias_field: ($rms:literal, $coefficients:literal, $bias_field_unit:expr),
            temperature_bias: ($temperature_bias:literal, $temperature_bias_unit:expr),
        }
        own { $( $(#[$own_doc:meta])* $own:ident: $own_ty:ty, )* }
    ) => {
        #[doc = concat!("`", $unit, ".bias_field`.")]
        #[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
        #[serde(deny_unknown_fields)]
        pub struct $bias_field {
            /// Highest spherical-harmonic degree L (2..=8).
            pub degree: i64,
            /// Target RMS over the sphere per axis (coefficients drawn from the seed).
            #[serde(rename = $rms, default, skip_serializing_if = "Option::is_none")]
            pub rms: Option<RawAxes>,
            /// Explicit coefficients per axis, `(L+1)^2 - 4` each.
            #[serde(rename = $coefficients, default, skip_serializing_if = "Option::is_none")]
            pub coefficients: Option<Vec<Vec<f64>>>,
        }

        #[doc = concat!("`", $unit, ".bias_instability`.")]
        #[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
        #[serde(deny_unknown_fields)]
        pub struct $bias_instability {
            /// Stationary std of the Gauss-Markov bias.
            #[serde(rename = $bi_std)]
            pub std: RawAxes,
            /// Correlation time, seconds.
            pub correlation_time_s: RawAxes,
        }

        $(#[$doc])*
        #[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
        #[serde(deny_unknown_fields)]
        pub struct $name {
            /// Full scale, +- the key's unit.
            #[serde(rename = $range)]
            pub range: f64,
            /// Converter resolution, bits.
            pub bits: i64,
            /// Output data rate, Hz.
            pub rate_hz: f64,
            /// `"nearest"` (default) or `"truncate"`.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub rounding: Option<Rounding>,
            /// White-noise std per sample.
            #[serde(rename = $noise_std, default, skip_serializing_if = "Option::is_none")]
            pub noise_std: Option<RawAxes>,
            /// White-noise density, per sqrt(Hz).
            #[serde(rename = $noise_density, default, skip_serializing_if = "Option::is_none")]
            pub noise_density: Option<RawAxes>,
            /// Constant bias.
            #[serde(rename = $bias, default, skip_serializing_if = "Option::is_none")]
            pub bias: Option<RawAxes>,
            /// Scale-factor error, ppm.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub scale_ppm: Option<RawAxes>,
            /// Mounting misalignment `R_SA` as a rotation vector, degrees.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub misalignment_deg: Option<RawAxes>,
            /// Non-orthogonality angles `[a, b, c]`, degrees.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub nonorthogonality_deg: Option<RawAxes>,
            /// Scale-factor non-linearity per axis, % of full scale: the second-order
            /// term's value at a full-scale input (see docs/rotating-arm.md).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub nonlinearity_pct_fs: Option<RawAxes>,
            /// Orientation-dependent bias.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub bias_field: Option<$bias_field>,
            /// Bias random walk K, per sqrt(s).
            #[serde(rename = $random_walk, default, skip_serializing_if = "Option::is_none")]
            pub random_walk: Option<RawAxes>,
            /// Gauss-Markov bias instability.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub bias_instability: Option<$bias_instability>,
            /// Std of the time-stamp jitter, nanoseconds.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub time_jitter_ns: Option<f64>,
            /// Output low-pass filter's -3 dB frequency, Hz (physics).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub lowpass_cutoff_hz: Option<f64>,
            /// Output low-pass filter's order, 1 or 2 (default 1).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub lowpass_order: Option<i64>,
            /// The sample stamped `t_k` measures the motion at `t_k + time_offset_ms`, ms (physics).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub time_offset_ms: Option<f64>,
            /// Scale-factor change per kelvin, ppm/K (physics; needs `[temperature]`).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub temperature_scale_ppm_per_k: Option<RawAxes>,
            /// Bias change per kelvin (physics; needs `[temperature]`).
            #[serde(rename = $temperature_bias, default, skip_serializing_if = "Option::is_none")]
            pub temperature_bias_per_k: Option<RawAxes>,
            $(
                $(#[$own_doc])*
                #[serde(default, skip_serializing_if = "Option::is_none")]
                pub $own: Option<$own_ty>,
            )*
        }

        impl $name {
            /// The shared keys, for the one validation of both sensors.
            pub fn parts(&mut self) -> SensorParts<'_> {
                SensorParts {
                    prefix: $unit,
                    kind: $kind,
                    range: Keyed { key: $range, value: &self.range, unit: 1.0 },
                    bits: self.bits,
                    rate_hz: self.rate_hz,
                    rounding: &mut self.rounding,
                    noise_std: Keyed { key: $noise_std, value: &self.noise_std, unit: $noise_std_unit },
                    noise_density: Keyed { key: $noise_density, value: &self.noise_density, unit: $noise_density_unit },
                    bias: Keyed { key: $bias, value: &self.bias, unit: $bias_unit },
                    scale_ppm: &self.scale_ppm,
                    misalignment_deg: &self.misalignment_deg,
                    nonorthogonality_deg: &self.nonorthogonality_deg,
                    nonlinearity_pct_fs: &self.nonlinearity_pct_fs,
                    random_walk: Keyed { key: $random_walk, value: &self.random_walk, unit: $random_walk_unit },
                    bias_instability: self.bias_instability.as_ref().map(|b| {
                        (Keyed { key: $bi_std, value: &b.std, unit: $bi_std_unit }, &b.correlation_time_s)
                    }),
                    bias_field: self.bias_field.as_ref().map(|b| BiasFieldParts {
                        degree: b.degree,
                        rms: Keyed { key: $rms, value: &b.rms, unit: $bias_field_unit },
                        coefficients: Keyed { key: $coefficients, value: &b.coefficients, unit: $bias_field_unit },
                    }),
                    time_jitter_ns: &mut self.time_jitter_ns,
                    lowpass_cutoff_hz: &self.lowpass_cutoff_hz,
                    lowpass_order: &mut self.lowpass_order,
                    time_offset_ms: &self.time_offset_ms,
                    temperature_bias: Keyed { key: $temperature_bias, value: &self.temperature_bias_per_k, unit: $temperature_bias_unit },
                    temperature_scale_ppm_per_k: &self.temperature_scale_ppm_per_k,
                }
            }
        }
    };
}

raw_sensor! {
    /// `[accelerometer]`; values in the units their keys carry (g, milli-g, micro-g).
    RawAccelerometer, RawAccelBiasField, RawAccelBiasInstability {
        kind: SensorKind::Accelerometer,
        unit: "accelerometer",
        range: "range_g",
        noise_std: ("noise_std_mg", 1e-3),
        noise_density: ("noise_density_ug_rthz", 1e-6),
        bias: ("bias_mg", 1e-3),
        random_walk: ("random_walk_ug_rths", 1e-6),
        bias_instability_std: ("std_mg", 1e-3),
        bias_field: ("rms_mg", "coefficients_mg", 1e-3),
        temperature_bias: ("temperature_bias_mg_per_k", 1e-3),
    }
    own {
        /// Offset of the accelerometer from the centre of rotation, in A, millimetres (physics).
        lever_arm_mm: RawAxes,
    }
}

raw_sensor! {
    /// `[gyroscope]`; values in the units their keys carry (deg/s, milli-deg/s).
    RawGyroscope, RawGyroBiasField, RawGyroBiasInstability {
        kind: SensorKind::Gyroscope,
        unit: "gyroscope",
        range: "range_dps",
        noise_std: ("noise_std_dps", 1.0),
        noise_density: ("noise_density_mdps_rthz", 1e-3),
        bias: ("bias_dps", 1.0),
        random_walk: ("random_walk_dps_rths", 1.0),
        bias_instability_std: ("std_dps", 1.0),
        bias_field: ("rms_dps", "coefficients_dps", 1.0),
        temperature_bias: ("temperature_bias_dps_per_k", 1.0),
    }
    own {
        /// g-sensitivity, deg/s per g, 3x3 (rows: gyro axes; columns: acceleration axes in S).
        g_sensitivity_dps_per_g: Vec<Vec<f64>>,
        /// Latitude of the lab: the gyroscope sees the Earth's rotation there, degrees (physics).
        earth_latitude_deg: f64,
    }
}

/// `[reference]`: a reference IMU rigidly attached to the device under test, its sensors
/// taking the same keys as `[accelerometer]` and `[gyroscope]`, and its pose relative to
/// the device (see `docs/reference.md`).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawReference {
    /// `[reference.accelerometer]`, if simulated.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accelerometer: Option<RawAccelerometer>,
    /// `[reference.gyroscope]`, if simulated.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gyroscope: Option<RawGyroscope>,
    /// Rotation `R_RA` taking device-frame (A) vectors into the reference's frame R, as a
    /// rotation vector, degrees (the convention of `misalignment_deg`; default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation_deg: Option<RawAxes>,
    /// Position of the reference relative to the device's origin, in A, metres (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lever_arm_m: Option<RawAxes>,
    /// The reference's sample stamped `t` measures the motion of the device's instant
    /// `t + time_offset_ns`, nanoseconds (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_offset_ns: Option<f64>,
}

/// `[output]`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawOutput {
    /// Also write `euroc/imu0/data.csv` (as `--euroc`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub euroc: Option<bool>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Deserialize)]
    struct One {
        v: RawAxes,
    }

    fn toml_axes(value: &str) -> Result<RawAxes, String> {
        toml::from_str::<One>(&format!("v = {value}"))
            .map(|o| o.v)
            .map_err(|e| e.to_string())
    }

    #[test]
    fn per_axis_values_read_as_one_number_or_a_list_and_anything_else_is_refused_with_both_shapes()
    {
        assert_eq!(toml_axes("2"), Ok(RawAxes::All(2.0)));
        assert_eq!(toml_axes("-2.5"), Ok(RawAxes::All(-2.5)));
        assert_eq!(toml_axes("1e300"), Ok(RawAxes::All(1e300)));
        assert_eq!(
            toml_axes("[1, -2.5, 3e2]"),
            Ok(RawAxes::PerAxis(vec![1.0, -2.5, 300.0]))
        );
        // The list's length is the validator's to refuse (by field, with the count).
        assert_eq!(toml_axes("[]"), Ok(RawAxes::PerAxis(vec![])));
        assert!(matches!(toml_axes("nan"), Ok(RawAxes::All(v)) if v.is_nan()));
        for bad in ["\"x\"", "true", "{ x = 1 }", "1979-05-27"] {
            let e = toml_axes(bad).unwrap_err();
            assert!(
                e.contains("one number for all three axes or a list [x, y, z] of numbers")
                    && e.contains("line 1")
                    && !e.contains("untagged"),
                "{bad}: {e}"
            );
        }
        let e = toml_axes("[1.0, \"y\", 3.0]").unwrap_err();
        assert!(e.contains("expected f64"), "{e}");
        // The manifest's JSON reads back as before.
        for (json, axes) in [
            ("2", RawAxes::All(2.0)),
            ("0.04", RawAxes::All(0.04)),
            ("[0.04, 0, -0.01]", RawAxes::PerAxis(vec![0.04, 0.0, -0.01])),
        ] {
            assert_eq!(serde_json::from_str::<RawAxes>(json).unwrap(), axes);
            let back = serde_json::to_string(&axes).unwrap();
            assert_eq!(serde_json::from_str::<RawAxes>(&back).unwrap(), axes);
        }
        assert!(serde_json::from_str::<RawAxes>("\"x\"").is_err());
    }
}
