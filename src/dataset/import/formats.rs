//! Each source format's layout, as documented by its tool, turned into an [`ImportPlan`].
//!
//! - `csv`: columns, units, time base and convention from the options.
//! - `phyphox`: "Raw Data.csv" of the "Acceleration with g" experiment,
//!   `"Time (s)","Acceleration x (m/s^2)","Acceleration y (m/s^2)","Acceleration z (m/s^2)","Absolute acceleration (m/s^2)"`,
//!   and of the "Gyroscope" experiment,
//!   `"Time (s)","Gyroscope x (rad/s)","Gyroscope y (rad/s)","Gyroscope z (rad/s)","Absolute (rad/s)"`;
//!   comma, tab or semicolon separated. phyphox reports acceleration as specific force
//!   (+9.81 m/s^2 on the up axis at rest).
//! - `sensor-logger`: the Sensor Logger app's export folder: `TotalAcceleration.csv` and
//!   `Gyroscope.csv`, `time,seconds_elapsed,z,y,x` (time in ns since the epoch, m/s^2 and
//!   rad/s). `Accelerometer.csv` has gravity removed and is refused. Its sign depends on
//!   the phone (Android, or iOS with "Standardise Units & Frames": specific force; iOS by
//!   default: the opposite), so the convention must be given.
//! - `euroc`: `imu0/data.csv`,
//!   `#timestamp [ns],w_RS_S_x [rad s^-1],...,a_RS_S_x [m s^-2],...`, specific force.

use super::{
    AccelConvention, Decided, Format, ImportPlan, PlannedTime, SensorSource, SourceUnit, TimeUnit,
    input_err,
};
use crate::dataset::read::DatasetError;
use crate::scenario::SensorKind;
use std::path::{Path, PathBuf};

/// The assumed full scale when none is given, g: the largest common MEMS accelerometer
/// range (16 g), so that no phone's reading is refused as beyond it.
pub const DEFAULT_RANGE_G: f64 = 16.0;

/// The assumed full scale when none is given, deg/s: the largest common MEMS gyroscope
/// range.
pub const DEFAULT_RANGE_DPS: f64 = 2000.0;

/// What the command line says about an import.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ImportOptions {
    /// `--accel`: three column names (csv).
    pub accel: Option<[String; 3]>,
    /// `--accel-unit`.
    pub accel_unit: Option<SourceUnit>,
    /// `--gyro`: three column names (csv).
    pub gyro: Option<[String; 3]>,
    /// `--gyro-unit`.
    pub gyro_unit: Option<SourceUnit>,
    /// `--time`: the time column (csv).
    pub time: Option<String>,
    /// `--time-unit`.
    pub time_unit: Option<TimeUnit>,
    /// `--rate-hz`: a constant rate instead of a time column (csv).
    pub rate_hz: Option<f64>,
    /// `--accel-convention`.
    pub accel_convention: Option<AccelConvention>,
    /// `--gyro-file`: the gyroscope's own table (csv, phyphox).
    pub gyro_file: Option<PathBuf>,
    /// `--accel-range-g`.
    pub accel_range_g: Option<f64>,
    /// `--gyro-range-dps`.
    pub gyro_range_dps: Option<f64>,
    /// `--trim-s`: seconds left out at each end of each record.
    pub trim_s: f64,
    /// Keep a record with gaps in its stamps (`--allow-gaps`): listed, not refused.
    pub allow_gaps: bool,
    /// What the table's own flags are called after `--`: `""` for the device's (`--time`),
    /// `"reference-"` for the `--reference` table's (`--reference-time`), so that a mistake
    /// is reported under the flag the user typed.
    pub flag_prefix: &'static str,
}

fn refuse(path: &Path, message: impl Into<String>) -> DatasetError {
    input_err(path, None, message)
}

/// The accelerometer convention of a format whose documentation fixes it as specific force
/// (`format`, `why` the documentation's words): a flag cannot change what the file holds,
/// and flipping it would turn gravity upside down, so `--accel-convention gravity` is
/// refused naming `file`; specific force, given or not, is the convention.
fn documented_specific_force(
    file: &Path,
    convention: Option<(AccelConvention, Decided)>,
    format: &str,
    why: &str,
) -> Result<(AccelConvention, Decided), DatasetError> {
    match convention {
        Some((AccelConvention::Gravity, _)) => Err(refuse(
            file,
            format!(
                "--accel-convention gravity: {format}'s convention is fixed by its \
                 documentation ({why}); leave the flag out"
            ),
        )),
        Some(given) => Ok(given),
        None => Ok((AccelConvention::SpecificForce, Decided::Format)),
    }
}

/// The plan of an import of `input` in `format`.
pub fn plan(format: Format, input: &Path, o: &ImportOptions) -> Result<ImportPlan, DatasetError> {
    // The table's own flags under the name the user typed (the ranges are always the device's).
    let flag = |name: &str| format!("--{}{name}", o.flag_prefix);
    for (given, flag) in [
        (o.accel_range_g, "--accel-range-g".to_string()),
        (o.gyro_range_dps, "--gyro-range-dps".to_string()),
        (o.rate_hz, flag("rate-hz")),
    ] {
        if let Some(v) = given
            && !(v.is_finite() && v > 0.0)
        {
            return Err(refuse(
                input,
                format!("{flag} {v}: must be a finite number > 0"),
            ));
        }
    }
    let only_csv = [
        (o.accel.is_some(), "--accel"),
        (o.gyro.is_some(), "--gyro"),
        (o.time.is_some(), "--time"),
        (o.time_unit.is_some(), "--time-unit"),
        (o.rate_hz.is_some(), "--rate-hz"),
    ];
    if format != Format::Csv
        && let Some((_, flag)) = only_csv.iter().find(|(g, _)| *g)
    {
        return Err(refuse(
            input,
            format!(
                "{flag} applies to the csv format only: {} documents its own columns and time",
                format.key()
            ),
        ));
    }
    if !matches!(format, Format::Csv | Format::Phyphox) && o.gyro_file.is_some() {
        return Err(refuse(
            input,
            format!(
                "--gyro-file applies to the csv and phyphox formats only: {} holds both sensors",
                format.key()
            ),
        ));
    }
    if input
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("zip"))
    {
        return Err(refuse(
            input,
            "a zip archive: unpack it first (`unzip FILE -d DIR`) and import the folder; imubench \
             reads no archives (one more dependency and its attack surface for a step every \
             system already has)",
        ));
    }
    let range = |kind| match kind {
        SensorKind::Accelerometer => o.accel_range_g.unwrap_or(DEFAULT_RANGE_G),
        SensorKind::Gyroscope => o.gyro_range_dps.unwrap_or(DEFAULT_RANGE_DPS),
    };
    let flag_unit = |kind, u: Option<SourceUnit>, flag: &str| -> Result<_, DatasetError> {
        match u {
            Some(u) if u.kind() != kind => Err(refuse(
                input,
                format!("{flag} {}: not a {} unit", u.key(), SensorKind::key(kind)),
            )),
            other => Ok(other.map(|u| (u, Decided::Flag))),
        }
    };
    let accel_unit = flag_unit(SensorKind::Accelerometer, o.accel_unit, &flag("accel-unit"))?;
    let gyro_unit = flag_unit(SensorKind::Gyroscope, o.gyro_unit, &flag("gyro-unit"))?;
    let flag_convention = o.accel_convention.map(|c| (c, Decided::Flag));
    let mut notes = Vec::new();
    let sensors = match format {
        Format::Csv => {
            let time = match (&o.time, o.rate_hz) {
                (Some(_), Some(_)) => {
                    return Err(refuse(
                        input,
                        format!(
                            "{} and {}: give one time base, not both",
                            flag("time"),
                            flag("rate-hz")
                        ),
                    ));
                }
                (None, None) => {
                    return Err(refuse(
                        input,
                        format!(
                            "no time base: pass {} COL (with {} where the header does not say \
                             it) or {} R",
                            flag("time"),
                            flag("time-unit"),
                            flag("rate-hz")
                        ),
                    ));
                }
                (Some(name), None) => PlannedTime::Column {
                    name: name.clone(),
                    unit: o.time_unit.map(|u| (u, Decided::Flag)),
                },
                (None, Some(r)) => {
                    if o.time_unit.is_some() {
                        return Err(refuse(
                            input,
                            format!("{} without {}", flag("time-unit"), flag("time")),
                        ));
                    }
                    PlannedTime::Rate(r)
                }
            };
            let mut sensors = Vec::new();
            if let Some(cols) = &o.accel {
                let Some(convention) = flag_convention else {
                    return Err(refuse(
                        input,
                        format!(
                            "{} is required for a csv table: at rest, specific force (Android, \
                             most IMU boards, EuRoC, Kalibr) reads +1 g on the up axis and the \
                             gravity direction (iOS CoreMotion, the thesis) reads -1 g, and the \
                             numbers alone cannot tell which",
                            flag("accel-convention")
                        ),
                    ));
                };
                sensors.push(SensorSource {
                    kind: SensorKind::Accelerometer,
                    file: input.to_path_buf(),
                    time: time.clone(),
                    columns: cols.clone(),
                    unit: accel_unit,
                    convention: Some(convention),
                    range: range(SensorKind::Accelerometer),
                    notes: Vec::new(),
                });
            } else if o.accel_unit.is_some() || o.accel_convention.is_some() {
                return Err(refuse(
                    input,
                    format!(
                        "{} / {} without {} COLS",
                        flag("accel-unit"),
                        flag("accel-convention"),
                        flag("accel")
                    ),
                ));
            }
            if let Some(cols) = &o.gyro {
                sensors.push(SensorSource {
                    kind: SensorKind::Gyroscope,
                    file: o.gyro_file.clone().unwrap_or_else(|| input.to_path_buf()),
                    time,
                    columns: cols.clone(),
                    unit: gyro_unit,
                    convention: None,
                    range: range(SensorKind::Gyroscope),
                    notes: Vec::new(),
                });
            } else if o.gyro_unit.is_some() || o.gyro_file.is_some() {
                return Err(refuse(
                    input,
                    format!(
                        "{} / {} without {} COLS",
                        flag("gyro-unit"),
                        flag("gyro-file"),
                        flag("gyro")
                    ),
                ));
            }
            if sensors.is_empty() {
                return Err(refuse(
                    input,
                    format!(
                        "no sensor: pass {} COLS and/or {} COLS",
                        flag("accel"),
                        flag("gyro")
                    ),
                ));
            }
            sensors
        }
        Format::Phyphox => {
            let mut sensors = vec![phyphox(
                input,
                &range,
                accel_unit,
                gyro_unit,
                flag_convention,
            )?];
            if let Some(g) = &o.gyro_file {
                sensors.push(phyphox(g, &range, accel_unit, gyro_unit, flag_convention)?);
            }
            if sensors.len() == 2 && sensors[0].kind == sensors[1].kind {
                return Err(refuse(
                    &sensors[1].file,
                    format!(
                        "both files hold the {}: give the accelerometer's and the gyroscope's \
                         Raw Data.csv",
                        sensors[0].kind.key()
                    ),
                ));
            }
            if let Some(s) = sensors.iter().find(|s| s.kind == SensorKind::Gyroscope)
                && o.accel_convention.is_some()
                && sensors.len() == 1
            {
                return Err(refuse(&s.file, "--accel-convention for a gyroscope file"));
            }
            sensors.sort_by_key(|s| s.kind);
            sensors
        }
        Format::SensorLogger => sensor_logger(
            input,
            &range,
            accel_unit,
            gyro_unit,
            flag_convention,
            &mut notes,
        )?,
        Format::Euroc => euroc(input, &range, accel_unit, gyro_unit, flag_convention)?,
    };
    Ok(ImportPlan {
        format,
        input: input.to_path_buf(),
        sensors,
        notes,
        trim_s: o.trim_s,
        allow_gaps: o.allow_gaps,
        flag_prefix: o.flag_prefix,
    })
}

/// `path` itself, or `path/name` when `path` is a directory.
fn file_in(path: &Path, name: &str) -> PathBuf {
    if path.is_dir() {
        path.join(name)
    } else {
        path.to_path_buf()
    }
}

/// The header line of a table (for telling a source's layout).
fn header_of(path: &Path) -> Result<Vec<String>, DatasetError> {
    Ok(super::table::Table::open(path)?.headers)
}

type Unit = Option<(SourceUnit, Decided)>;
type Convention = Option<(AccelConvention, Decided)>;

fn phyphox(
    input: &Path,
    range: &dyn Fn(SensorKind) -> f64,
    accel_unit: Unit,
    gyro_unit: Unit,
    convention: Convention,
) -> Result<SensorSource, DatasetError> {
    const ACCEL: [&str; 3] = [
        "Acceleration x (m/s^2)",
        "Acceleration y (m/s^2)",
        "Acceleration z (m/s^2)",
    ];
    const GYRO: [&str; 3] = [
        "Gyroscope x (rad/s)",
        "Gyroscope y (rad/s)",
        "Gyroscope z (rad/s)",
    ];
    let file = file_in(input, "Raw Data.csv");
    let header = header_of(&file)?;
    let has = |cols: &[&str]| cols.iter().all(|c| header.iter().any(|h| h == c));
    let time = PlannedTime::Column {
        name: "Time (s)".into(),
        unit: Some((TimeUnit::S, Decided::Format)),
    };
    let cols = |c: [&str; 3]| c.map(str::to_string);
    if has(&ACCEL) {
        // "Acceleration with g" is specific force on every platform (phyphox's own
        // documentation).
        let convention = documented_specific_force(
            &file,
            convention,
            "phyphox",
            "\"Acceleration with g\" is specific force, +9.81 m/s^2 on the up axis at rest, \
             on Android and iOS alike",
        )?;
        Ok(SensorSource {
            kind: SensorKind::Accelerometer,
            file,
            time,
            columns: cols(ACCEL),
            unit: accel_unit,
            convention: Some(convention),
            range: range(SensorKind::Accelerometer),
            notes: vec![
                "phyphox \"Acceleration with g\": specific force in m/s^2 (+9.81 on the up axis \
                 at rest), the same axes and sign on Android and iOS"
                    .into(),
            ],
        })
    } else if has(&GYRO) {
        Ok(SensorSource {
            kind: SensorKind::Gyroscope,
            file,
            time,
            columns: cols(GYRO),
            unit: gyro_unit,
            convention: None,
            range: range(SensorKind::Gyroscope),
            notes: vec!["phyphox \"Gyroscope\": rad/s, right-handed".into()],
        })
    } else if header.iter().any(|h| h.starts_with("Linear Acceleration")) {
        Err(input_err(
            &file,
            Some(1),
            "phyphox \"Acceleration (without g)\" (Linear Acceleration): gravity is removed, and \
             calibration and the accelerometer benchmark need it; record \"Acceleration with g\"",
        ))
    } else {
        Err(input_err(
            &file,
            Some(1),
            format!(
                "not a phyphox accelerometer or gyroscope Raw Data.csv: expected the columns {} \
                 or {}, the header has {}",
                quoted(&ACCEL),
                quoted(&GYRO),
                quoted(&header)
            ),
        ))
    }
}

fn quoted(cols: &[impl AsRef<str>]) -> String {
    cols.iter()
        .map(|c| format!("{:?}", c.as_ref()))
        .collect::<Vec<_>>()
        .join(", ")
}

fn sensor_logger(
    input: &Path,
    range: &dyn Fn(SensorKind) -> f64,
    accel_unit: Unit,
    gyro_unit: Unit,
    convention: Convention,
    notes: &mut Vec<String>,
) -> Result<Vec<SensorSource>, DatasetError> {
    if !input.is_dir() {
        return Err(refuse(
            input,
            "not a directory: the sensor-logger format reads the app's unpacked export folder \
             (TotalAcceleration.csv, Gyroscope.csv)",
        ));
    }
    let total = input.join("TotalAcceleration.csv");
    let gyro = input.join("Gyroscope.csv");
    let gravity_free = input.join("Accelerometer.csv");
    let time = PlannedTime::Column {
        name: "time".into(),
        unit: Some((TimeUnit::Ns, Decided::Format)),
    };
    // The app writes the axes in z, y, x order; they are taken by name.
    let xyz = || ["x", "y", "z"].map(str::to_string);
    let mut sensors = Vec::new();
    if total.exists() {
        let Some(convention) = convention else {
            return Err(refuse(
                &total,
                "--accel-convention is required for Sensor Logger: its sign depends on the phone. \
                 Android, or iOS with \"Standardise Units & Frames\" on, reports specific force \
                 (+9.81 m/s^2 on the up axis at rest): pass --accel-convention specific-force; \
                 iOS with it off (the app's default there) reports the opposite sign: pass \
                 --accel-convention gravity",
            ));
        };
        sensors.push(SensorSource {
            kind: SensorKind::Accelerometer,
            file: total,
            time: time.clone(),
            columns: xyz(),
            unit: Some(accel_unit.unwrap_or((SourceUnit::MetresPerSecondSquared, Decided::Format))),
            convention: Some(convention),
            range: range(SensorKind::Accelerometer),
            notes: vec![
                "Sensor Logger TotalAcceleration.csv: gravity included, m/s^2 (g = 9.80665), \
                 columns written z, y, x and taken by name; time in ns since the epoch"
                    .into(),
            ],
        });
        if gravity_free.exists() {
            notes.push(
                "Accelerometer.csv was not used: Sensor Logger removes gravity from it, and \
                 calibration needs gravity (TotalAcceleration.csv was used instead)"
                    .into(),
            );
        }
    } else if gravity_free.exists() {
        return Err(refuse(
            &gravity_free,
            "Sensor Logger's Accelerometer.csv has gravity removed (it is the linear \
             acceleration), and calibration and the accelerometer benchmark need gravity's \
             magnitude: enable \"Total Acceleration\" in the app and import its \
             TotalAcceleration.csv",
        ));
    }
    if gyro.exists() {
        sensors.push(SensorSource {
            kind: SensorKind::Gyroscope,
            file: gyro,
            time,
            columns: xyz(),
            unit: Some(gyro_unit.unwrap_or((SourceUnit::RadiansPerSecond, Decided::Format))),
            convention: None,
            range: range(SensorKind::Gyroscope),
            notes: vec![
                "Sensor Logger Gyroscope.csv: rad/s, columns written z, y, x and taken by name; \
                 time in ns since the epoch"
                    .into(),
            ],
        });
    }
    if sensors.is_empty() {
        return Err(refuse(
            input,
            "neither TotalAcceleration.csv nor Gyroscope.csv: not a Sensor Logger export folder",
        ));
    }
    if sensors.len() == 1 && sensors[0].kind == SensorKind::Gyroscope && convention.is_some() {
        return Err(refuse(
            input,
            "--accel-convention without TotalAcceleration.csv",
        ));
    }
    Ok(sensors)
}

fn euroc(
    input: &Path,
    range: &dyn Fn(SensorKind) -> f64,
    accel_unit: Unit,
    gyro_unit: Unit,
    convention: Convention,
) -> Result<Vec<SensorSource>, DatasetError> {
    let file = if input.is_dir() {
        ["imu0/data.csv", "mav0/imu0/data.csv", "euroc/imu0/data.csv"]
            .iter()
            .map(|p| input.join(p))
            .find(|p| p.exists())
            .ok_or_else(|| {
                refuse(
                    input,
                    "no imu0/data.csv (nor mav0/imu0/data.csv, euroc/imu0/data.csv) in this \
                     directory",
                )
            })?
    } else {
        input.to_path_buf()
    };
    let time = PlannedTime::Column {
        name: "#timestamp [ns]".into(),
        unit: Some((TimeUnit::Ns, Decided::Format)),
    };
    // EuRoC documents its accelerometer as specific force.
    let convention = documented_specific_force(
        &file,
        convention,
        "EuRoC",
        "a_RS_S is specific force, +9.81 m/s^2 on the up axis at rest",
    )?;
    let axes = |prefix: &str, unit: &str| ["x", "y", "z"].map(|a| format!("{prefix}_{a} [{unit}]"));
    Ok(vec![
        SensorSource {
            kind: SensorKind::Accelerometer,
            file: file.clone(),
            time: time.clone(),
            columns: axes("a_RS_S", "m s^-2"),
            unit: accel_unit,
            convention: Some(convention),
            range: range(SensorKind::Accelerometer),
            notes: vec!["EuRoC imu0/data.csv: specific force in m/s^2, time in ns".into()],
        },
        SensorSource {
            kind: SensorKind::Gyroscope,
            file,
            time,
            columns: axes("w_RS_S", "rad s^-1"),
            unit: gyro_unit,
            convention: None,
            range: range(SensorKind::Gyroscope),
            notes: vec!["EuRoC imu0/data.csv: rad/s, time in ns".into()],
        },
    ])
}
