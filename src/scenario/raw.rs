//! The scenario file as written: a serde mirror of the TOML with every key optional where
//! the format allows, unknown keys rejected. Nothing here is checked beyond its type;
//! [`super::validate`] turns it into a [`super::Scenario`] and writes the defaults it
//! chose back into it, so the manifest records the fully resolved scenario.

use serde::{Deserialize, Serialize};

/// A whole scenario file.
#[derive(Debug, Clone, Deserialize, Serialize)]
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
    /// `[sweep]`: the what-if sweep `imubench sweep` runs on this scenario. Type-checked
    /// with the rest of the file, ignored by `generate`, `run` and `validate`, and never
    /// written to a manifest (it does not change what a dataset holds).
    #[serde(default, skip_serializing)]
    pub sweep: Option<RawSweep>,
}

/// `[sweep]` (see `crate::sweep`).
#[derive(Debug, Clone, Deserialize)]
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
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawVary {
    /// Dotted path as `--set` takes it, e.g. `accelerometer.bits`.
    pub path: String,
    /// The values: a TOML array (`[8, 10, 12]`), or a string in the `--vary` syntax
    /// (`"8:16:1"`, `"0.1,0.2,0.4"`).
    pub values: RawVaryValues,
}

/// The values of a varied key.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum RawVaryValues {
    /// A string in the `--vary` syntax.
    Text(String),
    /// A list of TOML values.
    List(Vec<toml::Value>),
}

/// `[temperature]`: a piecewise-linear profile (one point: constant; two: a ramp).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawTemperature {
    /// Reference temperature of the bias and scale values, deg C (default 25).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_c: Option<f64>,
    /// `[{ t_s, temp_c }, ...]`, times strictly increasing.
    pub points: Vec<RawTemperaturePoint>,
}

/// One point of the temperature profile.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawTemperaturePoint {
    /// Time from the start, seconds.
    pub t_s: f64,
    /// Temperature, deg C.
    pub temp_c: f64,
}

/// `[scenario]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawMeta {
    /// Name of the experiment; also the default output directory `runs/<name>/`.
    pub name: String,
    /// One line on what the scenario is.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Seed of every random stream.
    pub seed: i64,
    /// Standard gravity used to convert g to m/s^2 (default 9.80665).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity_mps2: Option<f64>,
}

/// A grid axis: one number, a list, or an evenly spaced range with both ends included.
#[derive(Debug, Clone, Deserialize, Serialize)]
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
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(untagged)]
pub enum RawAxes {
    /// The same value on x, y and z.
    All(f64),
    /// One value per axis.
    PerAxis(Vec<f64>),
}

/// `[arm]`. Which keys apply depends on `protocol`; the validator rejects the others.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawArm {
    /// `"static_grid"`, `"rate_grid"` or `"segments"`.
    pub protocol: String,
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
}

/// `arm.settling`: `amplitude_deg * exp(-t / decay_s) * sin(2 pi frequency_hz t)`.
#[derive(Debug, Clone, Deserialize, Serialize)]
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
#[derive(Debug, Clone, Deserialize, Serialize)]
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

/// One `[[arm.segments]]` entry.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawSegment {
    /// `"hold"`, `"rotation"` or `"slew"`.
    pub kind: String,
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

/// `accelerometer.bias_field`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawAccelBiasField {
    /// Highest spherical-harmonic degree L (2..=8).
    pub degree: i64,
    /// Target RMS over the sphere per axis, milli-g (coefficients drawn from the seed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rms_mg: Option<RawAxes>,
    /// Explicit coefficients per axis, milli-g, `(L+1)^2 - 4` each.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coefficients_mg: Option<Vec<Vec<f64>>>,
}

/// `gyroscope.bias_field`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawGyroBiasField {
    /// Highest spherical-harmonic degree L (2..=8).
    pub degree: i64,
    /// Target RMS over the sphere per axis, deg/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rms_dps: Option<RawAxes>,
    /// Explicit coefficients per axis, deg/s, `(L+1)^2 - 4` each.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coefficients_dps: Option<Vec<Vec<f64>>>,
}

/// `accelerometer.bias_instability`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawAccelBiasInstability {
    /// Stationary std of the Gauss-Markov bias, milli-g.
    pub std_mg: RawAxes,
    /// Correlation time, seconds.
    pub correlation_time_s: RawAxes,
}

/// `gyroscope.bias_instability`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawGyroBiasInstability {
    /// Stationary std of the Gauss-Markov bias, deg/s.
    pub std_dps: RawAxes,
    /// Correlation time, seconds.
    pub correlation_time_s: RawAxes,
}

/// `[accelerometer]`; values in the units their names carry.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawAccelerometer {
    /// Full scale, +-g.
    pub range_g: f64,
    /// Converter resolution, bits.
    pub bits: i64,
    /// Output data rate, Hz.
    pub rate_hz: f64,
    /// `"nearest"` (default) or `"truncate"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rounding: Option<String>,
    /// White-noise std per sample, milli-g.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_std_mg: Option<RawAxes>,
    /// White-noise density, micro-g per sqrt(Hz).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_density_ug_rthz: Option<RawAxes>,
    /// Constant bias, milli-g.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_mg: Option<RawAxes>,
    /// Scale-factor error, ppm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale_ppm: Option<RawAxes>,
    /// Mounting misalignment `R_SA` as a rotation vector, degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub misalignment_deg: Option<RawAxes>,
    /// Non-orthogonality angles `[a, b, c]`, degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nonorthogonality_deg: Option<RawAxes>,
    /// Orientation-dependent bias.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_field: Option<RawAccelBiasField>,
    /// Bias random walk K, micro-g per sqrt(s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub random_walk_ug_rths: Option<RawAxes>,
    /// Gauss-Markov bias instability.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_instability: Option<RawAccelBiasInstability>,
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
    /// Bias change per kelvin, milli-g/K (physics; needs `[temperature]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temperature_bias_mg_per_k: Option<RawAxes>,
    /// Offset of the accelerometer from the centre of rotation, in A, millimetres (physics).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lever_arm_mm: Option<RawAxes>,
}

/// `[gyroscope]`; values in the units their names carry.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawGyroscope {
    /// Full scale, +-deg/s.
    pub range_dps: f64,
    /// Converter resolution, bits.
    pub bits: i64,
    /// Output data rate, Hz.
    pub rate_hz: f64,
    /// `"nearest"` (default) or `"truncate"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rounding: Option<String>,
    /// White-noise std per sample, deg/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_std_dps: Option<RawAxes>,
    /// White-noise density, milli-deg/s per sqrt(Hz).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_density_mdps_rthz: Option<RawAxes>,
    /// Constant bias, deg/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_dps: Option<RawAxes>,
    /// Scale-factor error, ppm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale_ppm: Option<RawAxes>,
    /// Mounting misalignment `R_SA` as a rotation vector, degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub misalignment_deg: Option<RawAxes>,
    /// Non-orthogonality angles `[a, b, c]`, degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nonorthogonality_deg: Option<RawAxes>,
    /// Orientation-dependent bias.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_field: Option<RawGyroBiasField>,
    /// g-sensitivity, deg/s per g, 3x3 (rows: gyro axes; columns: acceleration axes in S).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub g_sensitivity_dps_per_g: Option<Vec<Vec<f64>>>,
    /// Bias random walk K, deg/s per sqrt(s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub random_walk_dps_rths: Option<RawAxes>,
    /// Gauss-Markov bias instability.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_instability: Option<RawGyroBiasInstability>,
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
    /// Bias change per kelvin, deg/s/K (physics; needs `[temperature]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temperature_bias_dps_per_k: Option<RawAxes>,
    /// Latitude of the lab: the gyroscope sees the Earth's rotation there, degrees (physics).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub earth_latitude_deg: Option<f64>,
}

/// `[output]`.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawOutput {
    /// Also write `euroc/imu0/data.csv` (as `--euroc`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub euroc: Option<bool>,
}
