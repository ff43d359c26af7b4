//! `imubench import`: a real recording (a generic CSV table, phyphox, Sensor Logger, EuRoC)
//! turned into an imubench dataset that `analyze` reads.
//!
//! Each sensor's source is streamed once (bounded memory): its values converted to
//! imubench's units and sign (g and deg/s; the accelerometer reads the gravity direction,
//! thesis Eq. 2.1, SPEC.md), its stamps made relative to one origin shared by both
//! sensors, and written as rows of `accel.csv` / `gyro.csv` with `true_*` and `raw_*`
//! empty (unknown). The manifest has no `truth`; its scenario is one `hold` of the
//! record's duration (the record taken as at rest) with each sensor's estimated rate, and
//! its `import` key ([`ImportRecord`]) says everything that was assumed. Ambiguous input
//! is refused before anything is committed: the dataset appears complete or not at all.

pub mod formats;
pub mod table;

use super::atomic::{self, DestinationError, StagedDir};
use super::manifest::{FORMAT_VERSION, Manifest};
use super::read::DatasetError;
use crate::scenario::SensorKind;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Standard gravity, m/s^2: what Android, Sensor Logger and phyphox divide by, and the
/// imported scenario's `gravity_mps2` (so exporting back to m/s^2 is the inverse).
pub const STANDARD_GRAVITY_MPS2: f64 = 9.80665;

/// Samples per block of the rate check ([`MAX_BLOCK_RATE_RATIO`]).
pub const RATE_BLOCK_SAMPLES: u64 = 1000;

/// The largest ratio allowed between the fastest and the slowest block of
/// [`RATE_BLOCK_SAMPLES`] samples. A block's rate is `1000 / (t_last - t_first)`: stamp
/// jitter enters only through its two end stamps, so even a jitter as large as the period
/// itself moves it by about `sqrt(2) / 1000` (0.14 %); a ratio above 1.05 is a rate that
/// changed (phone rates step by factors of two or more) or a gap of 50 periods per
/// block, either of which breaks the one-rate assumption of the Allan deviation.
pub const MAX_BLOCK_RATE_RATIO: f64 = 1.05;

/// Steps the gap check takes its median and spread from: the record's first ones (all of
/// a shorter record), buffered and checked once the threshold is known (one rate block,
/// so that the first block's rate is known net of any gap kept).
pub const GAP_REFERENCE_STEPS: usize = RATE_BLOCK_SAMPLES as usize;
/// A step is a gap when it exceeds `median + GAP_SPREAD_FACTOR x 1.4826 MAD` of the
/// reference steps (the jitter's own spread, a robust sd: a normal jitter passes it with
/// probability 1 - 2e-9 per step, so a record of 1e6 steps is refused by chance with
/// probability 0.2 %) and also `GAP_MIN_RATIO x median` (halfway between one period and
/// the two a single missing sample makes: for a clean clock the boundary that tells them
/// apart). When the jitter's band reaches past two periods a single missing sample cannot
/// be told from jitter; the manifest's `gap_threshold_ns` says how long a gap would be seen.
pub const GAP_SPREAD_FACTOR: f64 = 6.0;
/// See [`GAP_SPREAD_FACTOR`].
pub const GAP_MIN_RATIO: f64 = 1.5;

/// A gap in a record's stamps, kept with `--allow-gaps`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gap {
    /// Line of the row after the gap.
    pub line: u64,
    /// The step from the row before, ns.
    pub step_ns: i64,
    /// Samples missing at the median step: `round(step / median) - 1`.
    pub missing: u64,
}

/// A duration in ns as milliseconds, short.
fn duration_text(ns: i64) -> String {
    format!("{:.6} ms", ns as f64 * 1e-6)
}

/// The per-step gap check (thresholds in [`GAP_SPREAD_FACTOR`]).
struct GapCheck {
    reference: Vec<(i64, u64)>,
    median_ns: i64,
    threshold_ns: Option<i64>,
    allow: bool,
    gaps: Vec<Gap>,
}

impl GapCheck {
    fn new(allow: bool) -> GapCheck {
        GapCheck {
            reference: Vec::with_capacity(GAP_REFERENCE_STEPS),
            median_ns: 0,
            threshold_ns: None,
            allow,
            gaps: Vec::new(),
        }
    }

    /// The step `step_ns` ending at `line`; the time it adds beyond a regular step if it
    /// is a gap kept with `--allow-gaps`.
    fn step(&mut self, step_ns: i64, line: u64, path: &Path) -> Result<i64, DatasetError> {
        match self.threshold_ns {
            Some(_) => self.judge(step_ns, line, path),
            None => {
                self.reference.push((step_ns, line));
                if self.reference.len() == GAP_REFERENCE_STEPS {
                    return self.settle(path);
                }
                Ok(0)
            }
        }
    }

    /// Takes the threshold from the reference steps and judges them.
    fn settle(&mut self, path: &Path) -> Result<i64, DatasetError> {
        if self.reference.is_empty() || self.threshold_ns.is_some() {
            return Ok(0);
        }
        let median = |v: &mut Vec<i64>| {
            v.sort_unstable();
            v[v.len() / 2]
        };
        let mut steps: Vec<i64> = self.reference.iter().map(|s| s.0).collect();
        let m = median(&mut steps);
        let mut dev: Vec<i64> = steps.iter().map(|s| (s - m).abs()).collect();
        let mad = median(&mut dev);
        let spread = m as f64 + GAP_SPREAD_FACTOR * 1.4826 * mad as f64;
        let threshold = spread.max(GAP_MIN_RATIO * m as f64);
        self.median_ns = m;
        self.threshold_ns = Some(threshold.min(i64::MAX as f64) as i64);
        let mut extra = 0;
        for (step, line) in std::mem::take(&mut self.reference) {
            extra += self.judge(step, line, path)?;
        }
        Ok(extra)
    }

    fn judge(&mut self, step_ns: i64, line: u64, path: &Path) -> Result<i64, DatasetError> {
        let thr = self.threshold_ns.unwrap_or(i64::MAX);
        if step_ns <= thr {
            return Ok(0);
        }
        let m = self.median_ns.max(1);
        let missing = ((step_ns as f64 / m as f64).round() as u64).saturating_sub(1);
        if !self.allow {
            return Err(input_err(
                path,
                Some(line),
                format!(
                    "a gap in the stamps: {} since the row before, {:.3} times the record's median \
                     step of {} (the gap threshold is {}: the median plus {GAP_SPREAD_FACTOR} robust sds of its \
                     first {GAP_REFERENCE_STEPS} steps, at least {GAP_MIN_RATIO}x the median); about {missing} sample(s) missing. Cut the \
                     record there, or pass --allow-gaps to keep it",
                    duration_text(step_ns),
                    step_ns as f64 / m as f64,
                    duration_text(m),
                    duration_text(thr),
                ),
            ));
        }
        self.gaps.push(Gap {
            line,
            step_ns,
            missing,
        });
        Ok(step_ns - m)
    }
}

/// The window of the accelerometer's mean magnitude, in g after conversion, outside which
/// the declared unit is refused: at rest gravity reads 1 g, and the two unit mistakes
/// read 9.80665 (m/s^2 declared as g) or 1 / 9.80665 (g declared as m/s^2). The bounds
/// are the geometric midpoints `9.80665^(-1/2)` and `9.80665^(1/2)` (0.319 and 3.13): a
/// magnitude outside is nearer, by ratio, to a mistake than to gravity. A gravity-free
/// ("linear") acceleration also falls below.
pub const MAGNITUDE_WINDOW_G: (f64, f64) = (0.319_329_957, 3.131_557_121);

/// The source formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Format {
    /// A generic table: columns, units, time base and sign convention given as flags.
    Csv,
    /// phyphox's "Raw Data.csv" (accelerometer and gyroscope experiments).
    Phyphox,
    /// The Sensor Logger app's export folder (TotalAcceleration.csv, Gyroscope.csv).
    SensorLogger,
    /// EuRoC MAV's imu0/data.csv (the layout imubench writes with --euroc).
    Euroc,
}

impl Format {
    /// The command-line spelling.
    pub fn key(self) -> &'static str {
        match self {
            Format::Csv => "csv",
            Format::Phyphox => "phyphox",
            Format::SensorLogger => "sensor-logger",
            Format::Euroc => "euroc",
        }
    }
}

/// A source column's unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum SourceUnit {
    /// Metres per second squared (accelerometer).
    #[serde(rename = "m/s^2")]
    MetresPerSecondSquared,
    /// Standard gravities (accelerometer).
    #[serde(rename = "g")]
    StandardGravity,
    /// Degrees per second (gyroscope).
    #[serde(rename = "deg/s")]
    DegreesPerSecond,
    /// Radians per second (gyroscope).
    #[serde(rename = "rad/s")]
    RadiansPerSecond,
}

impl SourceUnit {
    /// The spelling of flags, messages and the manifest.
    pub fn key(self) -> &'static str {
        match self {
            SourceUnit::MetresPerSecondSquared => "m/s^2",
            SourceUnit::StandardGravity => "g",
            SourceUnit::DegreesPerSecond => "deg/s",
            SourceUnit::RadiansPerSecond => "rad/s",
        }
    }

    /// The sensor this unit measures.
    pub fn kind(self) -> SensorKind {
        match self {
            SourceUnit::MetresPerSecondSquared | SourceUnit::StandardGravity => {
                SensorKind::Accelerometer
            }
            SourceUnit::DegreesPerSecond | SourceUnit::RadiansPerSecond => SensorKind::Gyroscope,
        }
    }

    /// The unit a column header states, if it states one: `(m/s^2)`, `[m s^-2]`, `m/s²`,
    /// `(g)`, `[rad/s]`, `[rad s^-1]`, `(deg/s)`, `dps`, `°/s`.
    pub fn in_header(name: &str) -> Option<SourceUnit> {
        let n = name.to_ascii_lowercase().replace(' ', "");
        let has = |pats: &[&str]| pats.iter().any(|p| n.contains(p));
        if has(&["m/s^2", "m/s2", "m/s²", "ms^-2", "m*s^-2", "ms-2"]) {
            Some(SourceUnit::MetresPerSecondSquared)
        } else if has(&["rad/s", "rads^-1", "rad*s^-1", "rads-1"]) {
            Some(SourceUnit::RadiansPerSecond)
        } else if has(&["deg/s", "dps", "°/s", "degs^-1"]) {
            Some(SourceUnit::DegreesPerSecond)
        } else if has(&["(g)", "[g]"]) || n.ends_with("_g") {
            Some(SourceUnit::StandardGravity)
        } else {
            None
        }
    }
}

/// Which way an accelerometer's sign points at rest.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AccelConvention {
    /// Specific force: +1 g on the up axis at rest (Android, most IMU boards, EuRoC,
    /// Kalibr, ROS); imubench's reading is its negative.
    SpecificForce,
    /// The gravity direction: -1 g on the up axis at rest (iOS CoreMotion, the thesis,
    /// imubench itself).
    Gravity,
}

impl AccelConvention {
    /// The spelling of flags and the manifest.
    pub fn key(self) -> &'static str {
        match self {
            AccelConvention::SpecificForce => "specific-force",
            AccelConvention::Gravity => "gravity",
        }
    }
}

/// A time column's unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TimeUnit {
    /// Seconds.
    S,
    /// Milliseconds.
    Ms,
    /// Microseconds.
    Us,
    /// Nanoseconds.
    Ns,
}

impl TimeUnit {
    /// Nanoseconds per unit.
    pub fn ns(self) -> i64 {
        match self {
            TimeUnit::S => 1_000_000_000,
            TimeUnit::Ms => 1_000_000,
            TimeUnit::Us => 1_000,
            TimeUnit::Ns => 1,
        }
    }

    /// The spelling of flags and the manifest.
    pub fn key(self) -> &'static str {
        match self {
            TimeUnit::S => "s",
            TimeUnit::Ms => "ms",
            TimeUnit::Us => "us",
            TimeUnit::Ns => "ns",
        }
    }

    /// The unit a time column's header states, if it states one: `(s)`, `[ns]`, `_ms`...
    pub fn in_header(name: &str) -> Option<TimeUnit> {
        let n = name.to_ascii_lowercase().replace(' ', "");
        [
            (TimeUnit::Ns, "ns"),
            (TimeUnit::Us, "us"),
            (TimeUnit::Us, "µs"),
            (TimeUnit::Ms, "ms"),
            (TimeUnit::S, "s"),
        ]
        .into_iter()
        .find(|(_, u)| {
            n.contains(&format!("({u})"))
                || n.contains(&format!("[{u}]"))
                || n.ends_with(&format!("_{u}"))
        })
        .map(|(t, _)| t)
    }
}

/// Where a sensor's stamps come from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimeBase {
    /// A time column.
    Column {
        /// Its name.
        name: String,
        /// Its unit.
        unit: TimeUnit,
    },
    /// A constant rate: sample k at `round(k 1e9 / rate_hz)` ns.
    Rate {
        /// The rate, Hz.
        rate_hz: f64,
    },
}

/// How a unit or a convention was decided.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Decided {
    /// The column header says it.
    Header,
    /// A command-line flag said it.
    Flag,
    /// The source format documents it.
    Format,
}

/// One sensor's source as planned, before its header is read.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorSource {
    /// The sensor.
    pub kind: SensorKind,
    /// The file.
    pub file: PathBuf,
    /// The stamps: a time column (its unit `None` where the header must say it) or a rate.
    pub time: PlannedTime,
    /// The source columns read as imubench's x, y, z.
    pub columns: [String; 3],
    /// The unit, where a flag or the format gives it; otherwise the header must.
    pub unit: Option<(SourceUnit, Decided)>,
    /// The accelerometer's convention and how it was decided.
    pub convention: Option<(AccelConvention, Decided)>,
    /// Full scale written into the scenario (not recorded by the source).
    pub range: f64,
    /// Lines of the format's own description for the manifest (what it assumed).
    pub notes: Vec<String>,
}

/// A planned time base: a column whose unit may still come from its header, or a rate.
#[derive(Debug, Clone, PartialEq)]
pub enum PlannedTime {
    /// A time column.
    Column {
        /// Its name.
        name: String,
        /// Its unit, where a flag or the format gives it.
        unit: Option<(TimeUnit, Decided)>,
    },
    /// A constant rate, Hz.
    Rate(f64),
}

/// What to import.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportPlan {
    /// The source format.
    pub format: Format,
    /// The input as given.
    pub input: PathBuf,
    /// One source per sensor present.
    pub sensors: Vec<SensorSource>,
    /// Notes on the whole import (what was refused or assumed).
    pub notes: Vec<String>,
    /// Seconds left out at each end of each sensor's record (the touch that starts and
    /// stops a phone's recording), 0 for none.
    pub trim_s: f64,
    /// Keep a record whose stamps have gaps ([`GapCheck`]): each is listed in the
    /// manifest and on stderr instead of refused.
    pub allow_gaps: bool,
    /// What the table's own flags are called after `--` (`""` for the device's,
    /// `"reference-"` for the `--reference` table's), so that an error found in the file
    /// names the flag the user would type.
    pub flag_prefix: &'static str,
}

/// The manifest's `import` key: everything an import assumed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImportRecord {
    /// The source format.
    pub format: Format,
    /// The input as given on the command line.
    pub input: String,
    /// Per sensor: its source and what was assumed.
    pub sensors: BTreeMap<SensorKind, SensorImport>,
    /// The source stamp (ns, in the source's time base) written as `t_ns = 0`: the earlier
    /// of the sensors' first stamps, so both share one time base.
    pub time_origin_ns: i64,
    /// The standard gravity used for m/s^2 -> g.
    pub gravity_mps2: f64,
    /// Seconds left out at each end of each sensor's record (`--trim-s`).
    pub trim_s: f64,
    /// What the dataset is and is not: one hold taken as at rest, no truth.
    pub notes: Vec<String>,
    /// The reference IMU's recording (`--reference`), absent without one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<ReferenceImport>,
}

/// The manifest's `import.reference`: the reference IMU's recording as imported.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceImport {
    /// The reference's table as given on the command line.
    pub input: String,
    /// Per sensor: its source and what was assumed (written as `ref_accel.csv`,
    /// `ref_gyro.csv`).
    pub sensors: BTreeMap<SensorKind, SensorImport>,
}

/// One sensor's import, as the manifest records it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorImport {
    /// The source file.
    pub file: String,
    /// The source columns read as imubench's x, y, z (by name, whatever their order).
    pub columns: [String; 3],
    /// The source's columns in file order.
    pub header: Vec<String>,
    /// The source unit.
    pub unit: SourceUnit,
    /// How the unit was decided.
    pub unit_from: Decided,
    /// The accelerometer's sign convention.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub convention: Option<AccelConvention>,
    /// How the convention was decided.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub convention_from: Option<Decided>,
    /// The conversion applied, as a formula of the source value.
    pub conversion: String,
    /// The stamps' source.
    pub time: TimeBase,
    /// How the time unit was decided (a time column).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_unit_from: Option<Decided>,
    /// Data rows written.
    pub rows: u64,
    /// Rows read but left out by `--trim-s`, at the start and at the end.
    pub rows_trimmed: [u64; 2],
    /// Line of the first data row in the source.
    pub first_line: u64,
    /// Last stamp minus first, seconds.
    pub span_s: f64,
    /// The rate written into the scenario: `(rows - 1) / span_s` (the rate given, for
    /// `--rate-hz`).
    pub rate_hz: f64,
    /// Shortest and longest step between consecutive stamps, ns.
    pub step_ns: [i64; 2],
    /// Slowest and fastest block of [`RATE_BLOCK_SAMPLES`] samples, Hz (empty when there is
    /// no whole block), gaps kept with `--allow-gaps` left out of their blocks' spans.
    pub block_rate_hz: Vec<f64>,
    /// Median step of the gap check's reference steps, ns ([`GAP_SPREAD_FACTOR`]).
    #[serde(default)]
    pub step_median_ns: i64,
    /// A step longer than this is a gap, ns.
    #[serde(default)]
    pub gap_threshold_ns: i64,
    /// The gaps kept with `--allow-gaps` (a gap is refused without it).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub gaps: Vec<Gap>,
    /// Mean of each converted axis (g or deg/s).
    pub mean: [f64; 3],
    /// Accelerometer: mean magnitude of the converted reading, g.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_magnitude_g: Option<f64>,
    /// Largest |converted value| per axis.
    pub max_abs: [f64; 3],
    /// Full scale written into the scenario (g or deg/s): assumed, not recorded.
    pub range_assumed: f64,
    /// Lines on this source's format.
    pub notes: Vec<String>,
}

/// Why an import failed.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// The input is missing, malformed or ambiguous.
    #[error(transparent)]
    Input(#[from] DatasetError),
    /// The destination cannot be written.
    #[error(transparent)]
    Destination(#[from] DestinationError),
}

pub(crate) fn input_err(
    path: &Path,
    line: Option<u64>,
    message: impl Into<String>,
) -> DatasetError {
    DatasetError {
        path: path.to_path_buf(),
        line,
        message: message.into(),
    }
}

/// A field as a message echoes it: cut to its first characters when long.
pub fn shown(field: &str) -> String {
    const SHOWN: usize = 40;
    if field.chars().count() <= SHOWN {
        field.to_string()
    } else {
        format!("{}...", field.chars().take(SHOWN).collect::<String>())
    }
}

/// One source value in imubench's unit and sign: g (the gravity direction, thesis Eq.
/// 2.1) or deg/s. Specific force `f` reads `-f`; m/s^2 are divided by
/// [`STANDARD_GRAVITY_MPS2`]; rad/s are multiplied by `180 / pi` (`f64::to_degrees`).
pub fn to_imubench(value: f64, unit: SourceUnit, convention: Option<AccelConvention>) -> f64 {
    let v = match unit {
        SourceUnit::MetresPerSecondSquared => value / STANDARD_GRAVITY_MPS2,
        SourceUnit::StandardGravity | SourceUnit::DegreesPerSecond => value,
        SourceUnit::RadiansPerSecond => value.to_degrees(),
    };
    match convention {
        Some(AccelConvention::SpecificForce) => -v,
        _ => v,
    }
}

/// [`to_imubench`] as the manifest writes it.
fn conversion_text(unit: SourceUnit, convention: Option<AccelConvention>) -> String {
    let scaled = match unit {
        SourceUnit::MetresPerSecondSquared => format!("value / {STANDARD_GRAVITY_MPS2}"),
        SourceUnit::StandardGravity | SourceUnit::DegreesPerSecond => "value".to_string(),
        SourceUnit::RadiansPerSecond => "value * 180 / pi".to_string(),
    };
    let unit_out = match unit.kind() {
        SensorKind::Accelerometer => "g, the gravity direction",
        SensorKind::Gyroscope => "deg/s",
    };
    match convention {
        Some(AccelConvention::SpecificForce) => format!("meas = -({scaled}) ({unit_out})"),
        _ => format!("meas = {scaled} ({unit_out})"),
    }
}

/// A time field in ns: an integer is taken exactly (times its unit, overflow refused), a
/// decimal is multiplied out and rounded to the nearest ns.
pub fn time_ns(field: &str, unit: TimeUnit, column: &str) -> Result<i64, String> {
    let too_large = || {
        format!(
            "column {column:?}: {} {} does not fit in 64-bit nanoseconds (292 years)",
            shown(field),
            unit.key()
        )
    };
    if let Ok(i) = field.parse::<i64>() {
        return i.checked_mul(unit.ns()).ok_or_else(too_large);
    }
    let v = table::number(field, column)?;
    let ns = v * unit.ns() as f64;
    // Strictly inside i64's range, so the conversion below cannot saturate.
    if ns.abs() >= 9.2e18 {
        return Err(too_large());
    }
    Ok(crate::time::round_ties_away(ns))
}

/// A source whose header has been read: column indices and units resolved.
struct OpenSource {
    table: table::Table,
    value_cols: [usize; 3],
    time: Option<(usize, TimeUnit, Decided)>,
    unit: (SourceUnit, Decided),
}

/// `flags`: the prefix of the table's own flags ([`ImportPlan::flag_prefix`]).
fn open_source(plan: &SensorSource, flags: &str) -> Result<OpenSource, DatasetError> {
    let table = table::Table::open(&plan.file)?;
    let path = plan.file.clone();
    // The header's own line: 1, or after an Xsens-style `//` preamble.
    let header_line = Some(table.header_line());
    let mut value_cols = [0; 3];
    for (i, name) in plan.columns.iter().enumerate() {
        value_cols[i] = table.column(name)?;
        if let Some(j) = value_cols[..i].iter().position(|&c| c == value_cols[i]) {
            return Err(input_err(
                &path,
                header_line,
                format!(
                    "column {name:?} is given for both axis {} and axis {}: each axis needs its own column",
                    ["x", "y", "z"][j],
                    ["x", "y", "z"][i]
                ),
            ));
        }
    }
    // The columns' own units, where their headers state one, must agree with each other
    // and with a flag; a unit nobody states is refused.
    let stated: Vec<(usize, SourceUnit)> = value_cols
        .iter()
        .filter_map(|&c| SourceUnit::in_header(&table.headers[c]).map(|u| (c, u)))
        .collect();
    for &(c, u) in &stated {
        if u.kind() != plan.kind {
            return Err(input_err(
                &path,
                header_line,
                format!(
                    "column {:?} states the unit {}, which is not a {} unit",
                    table.headers[c],
                    u.key(),
                    plan.kind.key()
                ),
            ));
        }
    }
    let header_unit = match stated.first() {
        Some(&(c0, u0)) => {
            if let Some(&(c, u)) = stated.iter().find(|(_, u)| *u != u0) {
                return Err(input_err(
                    &path,
                    header_line,
                    format!(
                        "columns {:?} ({}) and {:?} ({}) state different units",
                        table.headers[c0],
                        u0.key(),
                        table.headers[c],
                        u.key()
                    ),
                ));
            }
            Some(u0)
        }
        None => None,
    };
    let unit = given_or_stated(
        plan.unit,
        header_unit,
        |u, how, h| {
            format!(
                "the {} unit is given as {} ({}), but the header states {} (column {:?}): \
                 one of them is wrong",
                plan.kind.key(),
                u.key(),
                decided_text(how),
                h.key(),
                table.headers[stated[0].0]
            )
        },
        || {
            format!(
                "the {} unit is not given and the header does not state it (columns {}): \
                 pass --{flags}{}-unit",
                plan.kind.key(),
                plan.columns
                    .iter()
                    .map(|c| format!("{c:?}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                match plan.kind {
                    SensorKind::Accelerometer => "accel",
                    SensorKind::Gyroscope => "gyro",
                }
            )
        },
    )
    .map_err(|m| input_err(&path, header_line, m))?;
    let time = match &plan.time {
        PlannedTime::Rate(_) => None,
        PlannedTime::Column { name, unit } => {
            let c = table.column(name)?;
            let header = TimeUnit::in_header(&table.headers[c]);
            let u = given_or_stated(
                *unit,
                header,
                |u, how, h| {
                    format!(
                        "the time unit is given as {} ({}), but the header states {} \
                         (column {name:?})",
                        u.key(),
                        decided_text(how),
                        h.key()
                    )
                },
                || {
                    format!(
                        "the unit of time column {name:?} is not given and the header does \
                         not state it: pass --{flags}time-unit s|ms|us|ns"
                    )
                },
            )
            .map_err(|m| input_err(&path, header_line, m))?;
            Some((c, u.0, u.1))
        }
    };
    Ok(OpenSource {
        table,
        value_cols,
        time,
        unit,
    })
}

/// A unit from what was given (`given`: a flag or the format, and which) and what the
/// header states: the given one, which the header must not contradict (`conflict`'s message
/// with both), else the header's, else `missing`'s message.
fn given_or_stated<U: Copy + PartialEq>(
    given: Option<(U, Decided)>,
    stated: Option<U>,
    conflict: impl FnOnce(U, Decided, U) -> String,
    missing: impl FnOnce() -> String,
) -> Result<(U, Decided), String> {
    match (given, stated) {
        (Some((u, how)), Some(h)) if u != h => Err(conflict(u, how, h)),
        (Some(u), _) => Ok(u),
        (None, Some(h)) => Ok((h, Decided::Header)),
        (None, None) => Err(missing()),
    }
}

fn decided_text(d: Decided) -> &'static str {
    match d {
        Decided::Header => "the header",
        Decided::Flag => "a flag",
        Decided::Format => "the format's documentation",
    }
}

/// The first data row's stamp of a source in ns (0 for a constant rate), read before any
/// row is written so that both sensors share one origin; with `to_end`, also the last
/// row's (one more pass over the file, for `--trim-s`).
fn stamp_span(plan: &SensorSource, flags: &str, to_end: bool) -> Result<(i64, i64), DatasetError> {
    let mut src = open_source(plan, flags)?;
    let path = plan.file.clone();
    let time = src
        .time
        .map(|(c, unit, _)| (c, unit, src.table.headers[c].clone()));
    let stamp = |rec: &csv::StringRecord, line: u64, rows: u64| match (&time, &plan.time) {
        (Some((c, unit, name)), _) => time_ns(rec.get(*c).unwrap_or(""), *unit, name)
            .map_err(|m| input_err(&path, Some(line), m)),
        (None, PlannedTime::Rate(r)) => Ok(crate::time::sample_time_ns(rows, *r)),
        (None, PlannedTime::Column { .. }) => unreachable!("a time column is opened"),
    };
    let first_row_line = src.table.first_row_line();
    let (first, mut last, mut rows) = match src.table.next_record()? {
        None => {
            return Err(input_err(
                &path,
                Some(first_row_line),
                "no data rows after the header",
            ));
        }
        Some((line, rec)) => {
            let t = stamp(rec, line, 0)?;
            (t, t, 1u64)
        }
    };
    if to_end {
        let mut src2 = open_source(plan, flags)?;
        src2.table.next_record()?;
        while let Some((line, rec)) = src2.table.next_record()? {
            last = stamp(rec, line, rows)?;
            rows += 1;
        }
    }
    Ok((first, last))
}

/// Running figures of one sensor's pass.
struct PassStats {
    rows: u64,
    first_line: u64,
    t_first: i64,
    t_last: i64,
    step: [i64; 2],
    block_start: i64,
    block_rate: Option<[f64; 2]>,
    sum: [f64; 3],
    sum_magnitude: f64,
    max_abs: [f64; 3],
}

/// Refuses two sensors whose written records share no instant: the accelerometer and the
/// gyroscope (`--gyro-file`) must come from one recording, or no hold of one is a hold of
/// the other. Names both files and their time ranges in the sources' shared time base.
fn disjoint_time_bases(
    written: &[(&SensorSource, [i64; 2], bool)],
    origin_ns: i64,
) -> Result<(), DatasetError> {
    for (i, (a, [a0, a1], a_ref)) in written.iter().enumerate() {
        for (b, [b0, b1], b_ref) in &written[i + 1..] {
            if !(a1 < b0 || b1 < a0) {
                continue;
            }
            // Seconds in the source's own base (origin added back), short form: an epoch
            // stamp in ns keeps its digits to the microsecond.
            let range = |t0: i64, t1: i64| {
                let s = |t: i64| (t as i128 + origin_ns as i128) as f64 * 1e-9;
                format!("{:.6} s .. {:.6} s", s(t0), s(t1))
            };
            let who = |s: &SensorSource, reference: bool| {
                format!(
                    "{}{}",
                    if reference { "reference " } else { "" },
                    s.kind.key()
                )
            };
            return Err(input_err(
                &b.file,
                None,
                format!(
                    "the {} file {} spans {} and the {} file {} spans {} (source time): the two \
                     records do not overlap in time, so they are not one recording",
                    who(a, *a_ref),
                    a.file.display(),
                    range(*a0, *a1),
                    who(b, *b_ref),
                    b.file.display(),
                    range(*b0, *b1)
                ),
            ));
        }
    }
    Ok(())
}

/// Streams one source into `out` (imubench's sensor CSV), returning what it found and its
/// first and last written stamps (ns after the origin). Rows stamped outside `window`
/// (source ns, both ends included) are checked but not written (`--trim-s`).
fn import_sensor(
    plan: &SensorSource,
    flags: &str,
    origin_ns: i64,
    window: Option<(i64, i64)>,
    allow_gaps: bool,
    out: &Path,
) -> Result<(SensorImport, [i64; 2]), ImportError> {
    let mut src = open_source(plan, flags)?;
    let path = plan.file.clone();
    let (unit, unit_from) = src.unit;
    let convention = plan.convention.map(|c| c.0);
    let file = std::fs::File::create(out).map_err(|source| DestinationError::Io {
        path: out.to_path_buf(),
        source,
    })?;
    let mut w = std::io::BufWriter::with_capacity(1 << 20, file);
    let io = |source| DestinationError::Io {
        path: out.to_path_buf(),
        source,
    };
    w.write_all(super::csv::HEADER.as_bytes()).map_err(io)?;
    w.write_all(b"\n").map_err(io)?;
    let mut line_buf = Vec::with_capacity(256);
    let mut ryu = ryu::Buffer::new();
    let mut st = PassStats {
        rows: 0,
        first_line: 0,
        t_first: 0,
        t_last: 0,
        step: [i64::MAX, i64::MIN],
        block_start: 0,
        block_rate: None,
        sum: [0.0; 3],
        sum_magnitude: 0.0,
        max_abs: [0.0; 3],
    };
    let names: [String; 3] = plan.columns.clone();
    let time_name = src.time.map(|(c, _, _)| src.table.headers[c].clone());
    let first_row_line = src.table.first_row_line();
    let mut last_line = first_row_line - 1;
    // Every row read (kept or trimmed), and the stamp of the one before.
    let (mut seen, mut prev_t): (u64, Option<i64>) = (0, None);
    let mut dropped = [0u64; 2];
    let mut gaps = GapCheck::new(allow_gaps);
    // Time in the current rate block beyond regular steps, from gaps kept.
    let mut block_gap_ns = 0i64;
    while let Some((line, rec)) = src.table.next_record()? {
        last_line = line;
        let at = |m: String| input_err(&path, Some(line), m);
        let t_src = match (src.time, &plan.time) {
            (Some((c, tu, _)), _) => time_ns(
                rec.get(c).unwrap_or(""),
                tu,
                time_name.as_deref().unwrap_or(""),
            )
            .map_err(at)?,
            (None, PlannedTime::Rate(r)) => origin_ns + crate::time::sample_time_ns(seen, *r),
            (None, PlannedTime::Column { .. }) => unreachable!("a time column is opened"),
        };
        let t = t_src.checked_sub(origin_ns).ok_or_else(|| {
            at(format!(
                "time {t_src} ns is too far from the first stamp {origin_ns} ns"
            ))
        })?;
        if let Some(p) = prev_t {
            let step = t - p;
            if step <= 0 {
                let col = time_name.as_deref().unwrap_or("time");
                return Err(at(if step == 0 {
                    format!(
                        "column {col:?}: duplicate time ({} ns after the origin, as the row before): \
                         stamps must increase strictly",
                        t
                    )
                } else {
                    format!(
                        "column {col:?}: time goes back by {} ns (the row before is later): \
                         stamps must increase strictly",
                        -step
                    )
                })
                .into());
            }
        }
        prev_t = Some(t);
        seen += 1;
        let mut meas = [0.0; 3];
        for i in 0..3 {
            let field = rec.get(src.value_cols[i]).unwrap_or("");
            let v = table::number(field, &names[i]).map_err(at)?;
            meas[i] = to_imubench(v, unit, convention);
            if !meas[i].is_finite() {
                return Err(at(format!(
                    "column {:?}: {} {} is out of any sensor's range",
                    names[i],
                    shown(field),
                    unit.key()
                ))
                .into());
            }
            if meas[i].abs() > plan.range {
                return Err(at(format!(
                    "column {:?}: {} {} is {:e} {}, beyond the assumed full scale of {} {}: a \
                     unit mistake, or pass a larger --{}",
                    names[i],
                    shown(field),
                    unit.key(),
                    meas[i],
                    unit_out(plan.kind),
                    plan.range,
                    unit_out(plan.kind),
                    match plan.kind {
                        SensorKind::Accelerometer => "accel-range-g",
                        SensorKind::Gyroscope => "gyro-range-dps",
                    }
                ))
                .into());
            }
        }
        if let Some((lo, hi)) = window
            && !(lo..=hi).contains(&t_src)
        {
            dropped[(t_src > hi) as usize] += 1;
            continue;
        }
        if st.rows > 0 {
            let step = t - st.t_last;
            st.step = [st.step[0].min(step), st.step[1].max(step)];
            block_gap_ns += gaps.step(step, line, &path)?;
        } else {
            st.t_first = t;
            st.first_line = line;
            st.block_start = t;
        }
        for i in 0..3 {
            st.sum[i] += meas[i];
            st.max_abs[i] = st.max_abs[i].max(meas[i].abs());
        }
        st.sum_magnitude += (meas[0] * meas[0] + meas[1] * meas[1] + meas[2] * meas[2]).sqrt();
        st.t_last = t;
        st.rows += 1;
        if st.rows % RATE_BLOCK_SAMPLES == 1 && st.rows > 1 {
            // A block of RATE_BLOCK_SAMPLES steps ends at this row.
            let rate = RATE_BLOCK_SAMPLES as f64 * 1e9 / (t - st.block_start - block_gap_ns) as f64;
            block_gap_ns = 0;
            st.block_rate = Some(match st.block_rate {
                None => [rate, rate],
                Some([lo, hi]) => [lo.min(rate), hi.max(rate)],
            });
            if let Some([lo, hi]) = st.block_rate
                && hi / lo > MAX_BLOCK_RATE_RATIO
            {
                return Err(at(format!(
                    "the sample rate changes: blocks of {RATE_BLOCK_SAMPLES} samples run at \
                     {lo:.4} Hz and {hi:.4} Hz (more than {MAX_BLOCK_RATE_RATIO}x apart) by this \
                     line: mixed sample rates or a gap; imubench's analysis assumes one \
                     constant rate, so cut the record at the change"
                ))
                .into());
            }
            st.block_start = t;
        }
        line_buf.clear();
        super::csv::push_recording_row(&mut line_buf, &mut ryu, t, meas);
        w.write_all(&line_buf).map_err(io)?;
    }
    w.flush().map_err(io)?;
    // A record shorter than the reference is judged on all its steps.
    gaps.settle(&path)?;
    if seen == 0 {
        return Err(input_err(&path, Some(first_row_line), "no data rows after the header").into());
    }
    if st.rows < 2 {
        return Err(input_err(
            &path,
            Some(last_line),
            if dropped.iter().sum::<u64>() > 0 {
                format!(
                    "{} data row(s) left after --trim-s dropped {} at the start and {} at the end: a \
                     rate needs at least two",
                    st.rows, dropped[0], dropped[1]
                )
            } else {
                "one data row: a rate needs at least two".to_string()
            },
        )
        .into());
    }
    let n = st.rows as f64;
    let span_s = (st.t_last - st.t_first) as f64 * 1e-9;
    let rate_hz = match plan.time {
        PlannedTime::Rate(r) => r,
        // From the integer span, one rounding: 100 samples 10 ms apart give 100 Hz exactly.
        // Gaps kept with --allow-gaps count their missing samples.
        PlannedTime::Column { .. } => {
            let missing: u64 = gaps.gaps.iter().map(|g| g.missing).sum();
            (n - 1.0 + missing as f64) * 1e9 / (st.t_last - st.t_first) as f64
        }
    };
    let mean = st.sum.map(|s| s / n);
    let mean_magnitude_g = (plan.kind == SensorKind::Accelerometer).then(|| st.sum_magnitude / n);
    if let Some(m) = mean_magnitude_g
        && !(MAGNITUDE_WINDOW_G.0..=MAGNITUDE_WINDOW_G.1).contains(&m)
    {
        let why = if m > MAGNITUDE_WINDOW_G.1 {
            format!(
                "about {:.2} times gravity: the values look like m/s^2 read as g",
                m
            )
        } else if m * STANDARD_GRAVITY_MPS2 > MAGNITUDE_WINDOW_G.0 {
            "about 1/9.8 of gravity: the values look like g read as m/s^2".to_string()
        } else {
            "far below gravity: a gravity-free (linear) acceleration, which calibration cannot \
             use (it needs gravity's magnitude), or the wrong unit"
                .to_string()
        };
        return Err(input_err(
            &path,
            None,
            format!(
                "columns {}: with the unit {} ({}) the mean magnitude is {m:.4} g, {why}; \
                 imubench accepts {:.3} to {:.3} g",
                plan.columns
                    .iter()
                    .map(|c| format!("{c:?}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                unit.key(),
                decided_text(unit_from),
                MAGNITUDE_WINDOW_G.0,
                MAGNITUDE_WINDOW_G.1
            ),
        )
        .into());
    }
    if !(rate_hz.is_finite()
        && (crate::scenario::validate::RATE_HZ.0..=crate::scenario::validate::RATE_HZ.1)
            .contains(&rate_hz))
    {
        return Err(input_err(
            &path,
            None,
            format!(
                "the stamps give a rate of {rate_hz:e} Hz, outside imubench's {:e}..={:e} Hz: a \
                 wrong time unit?",
                crate::scenario::validate::RATE_HZ.0,
                crate::scenario::validate::RATE_HZ.1
            ),
        )
        .into());
    }
    let written_ns = [st.t_first, st.t_last];
    let import = SensorImport {
        file: plan.file.display().to_string(),
        columns: plan.columns.clone(),
        header: src.table.headers.clone(),
        unit,
        unit_from,
        convention,
        convention_from: plan.convention.map(|c| c.1),
        conversion: conversion_text(unit, convention),
        time: match (&plan.time, src.time) {
            (PlannedTime::Rate(r), _) => TimeBase::Rate { rate_hz: *r },
            (PlannedTime::Column { name, .. }, Some((_, u, _))) => TimeBase::Column {
                name: name.clone(),
                unit: u,
            },
            (PlannedTime::Column { .. }, None) => unreachable!("a time column is opened"),
        },
        time_unit_from: src.time.map(|t| t.2),
        rows: st.rows,
        rows_trimmed: dropped,
        first_line: st.first_line,
        span_s,
        rate_hz,
        step_ns: st.step,
        block_rate_hz: st.block_rate.map(|b| b.to_vec()).unwrap_or_default(),
        step_median_ns: gaps.median_ns,
        gap_threshold_ns: gaps.threshold_ns.unwrap_or(0),
        gaps: gaps.gaps,
        mean,
        mean_magnitude_g,
        max_abs: st.max_abs,
        range_assumed: plan.range,
        notes: plan.notes.clone(),
    };
    Ok((import, written_ns))
}

fn unit_out(kind: SensorKind) -> &'static str {
    match kind {
        SensorKind::Accelerometer => "g",
        SensorKind::Gyroscope => "deg/s",
    }
}

/// The recording's scenario: one hold of the record's duration at a pose of zeros (no
/// pose is known; the segment is taken as at rest), each sensor at its estimated rate with
/// the assumed full scale and 16 bits (neither is recorded; a recording's analysis uses
/// neither: the converter's LSB comes only from a truth).
fn scenario_of(
    plan: &ImportPlan,
    sensors: &BTreeMap<SensorKind, SensorImport>,
) -> serde_json::Value {
    let duration_s = sensors
        .values()
        .map(|s| s.rows as f64 / s.rate_hz)
        .fold(0.0, f64::max);
    let mut scn = serde_json::json!({
        "scenario": {
            "name": format!("{}-recording", plan.format.key()),
            "description": format!(
                "A recording imported from {} ({}): one segment taken as at rest, no truth",
                plan.format.key(),
                plan.input.display()
            ),
            "seed": 0,
            "gravity_mps2": STANDARD_GRAVITY_MPS2,
        },
        "arm": {
            "protocol": "segments",
            "segments": [{ "kind": "hold", "duration_s": duration_s, "phi_deg": 0.0, "psi_deg": 0.0, "theta_deg": 0.0 }],
        },
    });
    for (kind, s) in sensors {
        let (key, range_key) = match kind {
            SensorKind::Accelerometer => ("accelerometer", "range_g"),
            SensorKind::Gyroscope => ("gyroscope", "range_dps"),
        };
        scn[key] =
            serde_json::json!({ range_key: s.range_assumed, "bits": 16, "rate_hz": s.rate_hz });
    }
    scn
}

/// What an import wrote.
#[derive(Debug, Clone)]
pub struct Imported {
    /// The manifest written.
    pub manifest: Manifest,
}

/// Imports `plan` into the dataset directory `dest` (replaced only with `force`, and
/// only if it holds nothing but imubench's own files), staged and committed whole.
pub fn import(plan: &ImportPlan, dest: &Path, force: bool) -> Result<Imported, ImportError> {
    import_with_reference(plan, None, dest, force)
}

/// [`import`], with a second recording `reference` (a reference IMU rigidly attached to
/// the device, docs/reference.md) written as `ref_accel.csv` / `ref_gyro.csv` under the
/// manifest's `reference` key (files and rows; no truth, no pose). Its sensors take the
/// device's checks; its stamps share the device's time origin (the earliest first stamp
/// of all four streams), so the two tables' time columns must count in one time base
/// (`analyze` finds an offset between them within +-2 s). Trim and gap policy are the
/// device plan's.
pub fn import_with_reference(
    plan: &ImportPlan,
    reference: Option<&ImportPlan>,
    dest: &Path,
    force: bool,
) -> Result<Imported, ImportError> {
    let (staged, imported) = stage_with_reference(plan, reference, dest, force)?;
    staged.commit()?;
    Ok(imported)
}

/// Every input (the folder or table given, each sensor's table, the reference's) must lie
/// outside the destination, --force or not: replacing the destination would destroy the
/// recording being read. Paths are compared canonical (symbolic links and `..` resolved);
/// a destination that does not exist yet holds nothing.
fn inputs_outside_destination(
    plan: &ImportPlan,
    reference: Option<&ImportPlan>,
    dest: &Path,
) -> Result<(), DatasetError> {
    let Some(dest_canonical) = resolved(dest) else {
        return Ok(());
    };
    let inputs = std::iter::once(plan)
        .chain(reference)
        .flat_map(|p| std::iter::once(&p.input).chain(p.sensors.iter().map(|s| &s.file)));
    for input in inputs {
        if std::fs::canonicalize(input).is_ok_and(|c| c.starts_with(&dest_canonical)) {
            return Err(input_err(
                input,
                None,
                format!(
                    "lies inside --out {}: writing the dataset there would replace the \
                     recording being read (--force or not); give --out a directory elsewhere",
                    dest.display()
                ),
            ));
        }
    }
    Ok(())
}

/// The path `p` will name once its missing directories are made: each existing prefix
/// canonical (links resolved), a `..` after a missing one taken lexically (so
/// `missing/../dir` is `dir`, which a plain canonicalize cannot resolve). Relative to the
/// working directory; `None` only where that cannot be read.
pub fn resolved(p: &Path) -> Option<PathBuf> {
    let mut at = std::env::current_dir().ok()?;
    for c in p.components() {
        match c {
            std::path::Component::CurDir => {}
            std::path::Component::ParentDir => {
                at.pop();
            }
            std::path::Component::Normal(name) => {
                at.push(name);
                if let Ok(canonical) = at.canonicalize() {
                    at = canonical;
                }
            }
            root => at.push(root.as_os_str()),
        }
    }
    Some(at)
}

/// [`import_with_reference`] up to the commit: the complete dataset in its staging
/// directory, which the caller commits ([`StagedDir::commit`]) once whatever it reports
/// has been written (or drops, which removes it).
pub fn stage_with_reference(
    plan: &ImportPlan,
    reference: Option<&ImportPlan>,
    dest: &Path,
    force: bool,
) -> Result<(StagedDir, Imported), ImportError> {
    inputs_outside_destination(plan, reference, dest)?;
    atomic::check_destination(dest, force, false)?;
    if plan.sensors.is_empty() {
        return Err(input_err(&plan.input, None, "no sensor to import").into());
    }
    if !(plan.trim_s.is_finite() && plan.trim_s >= 0.0 && plan.trim_s < 1e9) {
        return Err(input_err(
            &plan.input,
            None,
            format!(
                "--trim-s {:e}: must be a number of seconds in 0..1e9",
                plan.trim_s
            ),
        )
        .into());
    }
    // A constant rate is checked before any stamp is made from it: 1e300 Hz would make
    // every stamp 0 ("duplicate time"), 1e-300 Hz overflow the nanoseconds.
    let (lo, hi) = crate::scenario::validate::RATE_HZ;
    // Every source (the device's, then the reference's) with its table's flag prefix.
    let sources: Vec<(&SensorSource, &str)> = std::iter::once(plan)
        .chain(reference)
        .flat_map(|p| p.sensors.iter().map(|s| (s, p.flag_prefix)))
        .collect();
    for (s, flags) in &sources {
        if let PlannedTime::Rate(r) = s.time
            && !(r.is_finite() && (lo..=hi).contains(&r))
        {
            return Err(input_err(
                &s.file,
                None,
                format!("--{flags}rate-hz {r:e}: outside imubench's {lo:e}..={hi:e} Hz"),
            )
            .into());
        }
    }
    let trim_ns = crate::time::round_ties_away(plan.trim_s * 1e9);
    if let Some(r) = reference
        && r.sensors.is_empty()
    {
        return Err(input_err(&r.input, None, "--reference: no sensor to import").into());
    }
    let mut spans = Vec::new();
    for (s, flags) in &sources {
        spans.push(stamp_span(s, flags, trim_ns > 0)?);
    }
    // A constant-rate source starts at 0 in its own (and so the shared) time base.
    let origin_ns = spans.iter().map(|s| s.0).min().unwrap_or(0);
    let staged = StagedDir::new(dest)?;
    let mut sensors = BTreeMap::new();
    // Each sensor's first and last written stamp, ns after the origin (and whether it is
    // the reference's): every two must overlap.
    let mut written: Vec<(&SensorSource, [i64; 2], bool)> = Vec::new();
    let mut reference_sensors = BTreeMap::new();
    let device_count = plan.sensors.len();
    for (i, (&(s, flags), span)) in sources.iter().zip(&spans).enumerate() {
        let is_reference = i >= device_count;
        let name = if is_reference {
            crate::sensor::reference::file_name(s.kind)
        } else {
            s.kind.file_name().to_string()
        };
        let out = staged.path().join(name);
        let window = (trim_ns > 0).then(|| {
            let rate_origin = matches!(s.time, PlannedTime::Rate(_)) as i64 * origin_ns;
            (
                span.0 + rate_origin + trim_ns,
                span.1 + rate_origin - trim_ns,
            )
        });
        let (imported, written_ns) =
            import_sensor(s, flags, origin_ns, window, plan.allow_gaps, &out)?;
        written.push((s, written_ns, is_reference));
        let into = if is_reference {
            &mut reference_sensors
        } else {
            &mut sensors
        };
        if into.insert(s.kind, imported).is_some() {
            return Err(input_err(
                &s.file,
                None,
                format!("the {} is given twice", s.kind.key()),
            )
            .into());
        }
    }
    disjoint_time_bases(&written, origin_ns)?;
    let mut notes = plan.notes.clone();
    notes.push(
        "The whole record is one segment (a hold) taken as at rest: `analyze` benchmarks it \
         against zero rate (gyroscope) and 1 g along the mean reading (accelerometer); \
         `true_*` and `raw_*` are empty (unknown)."
            .into(),
    );
    notes.push(
        "The axes are the source's own (a phone's: x to the right of the screen, y up its \
         long side, z out of the screen), not remapped to the thesis' frame A."
            .into(),
    );
    notes.push(
        "Range and bits in the scenario are placeholders the scenario format requires: the \
         source does not record them."
            .into(),
    );
    if reference.is_some() {
        notes.push(
            "A second recording, the reference IMU, is in ref_accel.csv / ref_gyro.csv: its \
             stamps on the device's time origin, its axes its own; no truth and no pose (the \
             rotation and offset between the two are what `analyze` estimates)."
                .into(),
        );
    }
    let reference_manifest = reference.map(|_| super::manifest::ReferenceManifest {
        files: reference_sensors
            .keys()
            .map(|k| (*k, crate::sensor::reference::file_name(*k)))
            .collect(),
        samples: reference_sensors
            .iter()
            .map(|(k, s)| (*k, s.rows))
            .collect(),
        truth: None,
        pose: None,
    });
    let raw: crate::scenario::RawScenario = serde_json::from_value(scenario_of(plan, &sensors))
        .map_err(|e| input_err(&plan.input, None, format!("internal: scenario: {e}")))?;
    let mut manifest = Manifest {
        format_version: FORMAT_VERSION,
        imubench_version: env!("CARGO_PKG_VERSION").to_string(),
        scenario: raw,
        seed: 0,
        ideal: false,
        files: sensors
            .keys()
            .map(|k| (*k, k.file_name().to_string()))
            .collect(),
        samples: sensors.iter().map(|(k, s)| (*k, s.rows)).collect(),
        truth: None,
        import: Some(ImportRecord {
            format: plan.format,
            input: plan.input.display().to_string(),
            sensors,
            time_origin_ns: origin_ns,
            gravity_mps2: STANDARD_GRAVITY_MPS2,
            trim_s: plan.trim_s,
            notes,
            reference: reference.map(|r| ReferenceImport {
                input: r.input.display().to_string(),
                sensors: reference_sensors,
            }),
        }),
        reference: reference_manifest,
    };
    // The scenario as the reader will validate it (its defaults written back).
    let mut resolved = manifest.scenario.clone();
    crate::scenario::validate::validate(&mut resolved).map_err(|e| {
        input_err(
            &plan.input,
            None,
            format!(
                "the recording does not fit a scenario: {}: {}",
                e.field, e.message
            ),
        )
    })?;
    manifest.scenario = resolved;
    super::write_manifest(staged.path(), &manifest)?;
    Ok((staged, Imported { manifest }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_units_are_recognised() {
        use SourceUnit::*;
        for (h, u) in [
            ("Acceleration x (m/s^2)", Some(MetresPerSecondSquared)),
            ("a_RS_S_x [m s^-2]", Some(MetresPerSecondSquared)),
            ("Gyroscope x (rad/s)", Some(RadiansPerSecond)),
            ("w_RS_S_x [rad s^-1]", Some(RadiansPerSecond)),
            ("gyro_x (deg/s)", Some(DegreesPerSecond)),
            ("acc_x (g)", Some(StandardGravity)),
            ("acc_x", None),
            ("x", None),
            ("gx", None),
        ] {
            assert_eq!(SourceUnit::in_header(h), u, "{h}");
        }
        for (h, u) in [
            ("Time (s)", Some(TimeUnit::S)),
            ("#timestamp [ns]", Some(TimeUnit::Ns)),
            ("t_ms", Some(TimeUnit::Ms)),
            ("time", None),
            ("seconds_elapsed", None),
            ("t_ns_total", None),
        ] {
            assert_eq!(TimeUnit::in_header(h), u, "{h}");
        }
    }

    #[test]
    fn the_magnitude_window_is_the_geometric_midpoints_of_the_unit_mistakes() {
        let mid = STANDARD_GRAVITY_MPS2.sqrt();
        assert!((MAGNITUDE_WINDOW_G.1 - mid).abs() < 1e-7);
        assert!((MAGNITUDE_WINDOW_G.0 - 1.0 / mid).abs() < 1e-7);
        // Gravity is inside; both unit mistakes are outside.
        let inside = |m: f64| (MAGNITUDE_WINDOW_G.0..=MAGNITUDE_WINDOW_G.1).contains(&m);
        assert!(inside(1.0) && inside(0.95) && inside(1.05));
        assert!(!inside(STANDARD_GRAVITY_MPS2) && !inside(1.0 / STANDARD_GRAVITY_MPS2));
    }

    #[test]
    fn integer_times_are_exact_and_overflow_is_refused() {
        assert_eq!(
            time_ns("1700000000123456789", TimeUnit::Ns, "t"),
            Ok(1_700_000_000_123_456_789)
        );
        assert_eq!(time_ns("12", TimeUnit::Ms, "t"), Ok(12_000_000));
        assert_eq!(time_ns("0.0125", TimeUnit::S, "t"), Ok(12_500_000));
        assert!(
            time_ns("1e300", TimeUnit::S, "t")
                .unwrap_err()
                .contains("does not fit")
        );
        assert!(
            time_ns("9223372036854775807", TimeUnit::Us, "t")
                .unwrap_err()
                .contains("does not fit")
        );
        assert!(time_ns("nan", TimeUnit::S, "t").is_err());
    }
}
