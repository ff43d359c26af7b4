//! `imubench import FORMAT INPUT --out DIR`: a real recording as a dataset `analyze` reads.

use super::CmdResult;
use crate::dataset::import::formats::{self, ImportOptions};
use crate::dataset::import::{
    self, AccelConvention, Decided, Format, ImportRecord, SourceUnit, TimeBase, TimeUnit,
};
use clap::Args;
use std::path::PathBuf;

/// A source format as the command line spells it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FormatArg {
    /// A generic table: columns, units, time base and sign convention given as flags.
    Csv,
    /// phyphox's "Raw Data.csv" (accelerometer and gyroscope experiments).
    Phyphox,
    /// The Sensor Logger app's unpacked export folder.
    SensorLogger,
    /// EuRoC MAV's imu0/data.csv (the layout imubench writes with --euroc).
    Euroc,
}

/// An accelerometer sign convention as the flag spells it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ConventionArg {
    /// +1 g on the up axis at rest.
    SpecificForce,
    /// -1 g on the up axis at rest.
    Gravity,
}

/// A time unit as the flag spells it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TimeUnitArg {
    /// Seconds.
    S,
    /// Milliseconds.
    Ms,
    /// Microseconds.
    Us,
    /// Nanoseconds.
    Ns,
}

/// An accelerometer unit as the flag spells it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum AccelUnitArg {
    /// Metres per second squared.
    #[value(name = "m/s^2")]
    MetresPerSecondSquared,
    /// Standard gravities.
    #[value(name = "g")]
    StandardGravity,
}

/// A gyroscope unit as the flag spells it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum GyroUnitArg {
    /// Degrees per second.
    #[value(name = "deg/s")]
    DegreesPerSecond,
    /// Radians per second.
    #[value(name = "rad/s")]
    RadiansPerSecond,
}

/// `imubench import` arguments.
#[derive(Debug, Clone, Args)]
pub struct ImportArgs {
    /// The source format.
    #[arg(value_enum)]
    pub format: FormatArg,
    /// The recording: a table (csv, phyphox's Raw Data.csv, EuRoC's data.csv) or a folder
    /// (Sensor Logger's export; a phyphox or EuRoC folder holding its file).
    pub input: PathBuf,
    /// The dataset directory to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Replace an existing dataset directory (only imubench's own files are ever removed).
    #[arg(long)]
    pub force: bool,
    /// csv: the accelerometer's three columns, imubench's x,y,z (e.g. acc_x,acc_y,acc_z).
    #[arg(long, value_name = "X,Y,Z")]
    pub accel: Option<String>,
    /// The accelerometer's unit (where the header does not state it).
    #[arg(long, value_enum)]
    pub accel_unit: Option<AccelUnitArg>,
    /// The accelerometer's sign: specific-force (+1 g up at rest: Android, IMU boards,
    /// EuRoC, Kalibr) or gravity (-1 g up at rest: iOS CoreMotion, the thesis).
    #[arg(long, value_enum)]
    pub accel_convention: Option<ConventionArg>,
    /// csv: the gyroscope's three columns, imubench's x,y,z.
    #[arg(long, value_name = "X,Y,Z")]
    pub gyro: Option<String>,
    /// The gyroscope's unit (where the header does not state it).
    #[arg(long, value_enum)]
    pub gyro_unit: Option<GyroUnitArg>,
    /// csv, phyphox: the gyroscope's own table (csv: same time column or rate).
    #[arg(long)]
    pub gyro_file: Option<PathBuf>,
    /// csv: the time column.
    #[arg(long, value_name = "COL")]
    pub time: Option<String>,
    /// csv: the time column's unit (where the header does not state it).
    #[arg(long, value_enum)]
    pub time_unit: Option<TimeUnitArg>,
    /// csv: a constant sample rate instead of a time column, Hz.
    #[arg(long, value_name = "R")]
    pub rate_hz: Option<f64>,
    /// The accelerometer's full scale written into the scenario, g (not recorded by the
    /// sources; a reading beyond it is refused).
    #[arg(long, value_name = "G")]
    pub accel_range_g: Option<f64>,
    /// The gyroscope's full scale written into the scenario, deg/s.
    #[arg(long, value_name = "DPS")]
    pub gyro_range_dps: Option<f64>,
    /// Seconds left out at each end of each sensor's record: the touch that starts and
    /// stops a phone's recording moves it.
    #[arg(long, value_name = "S", default_value_t = 0.0)]
    pub trim_s: f64,
    /// Keep a record whose stamps have gaps (a step beyond the record's own jitter, see
    /// docs/real-data.md): each gap is listed on stderr and in the manifest instead of
    /// refused; the stamps are kept as recorded.
    #[arg(long)]
    pub allow_gaps: bool,
    /// A second recording, a csv table from a reference IMU rigidly attached to the
    /// device (docs/reference.md): written as ref_accel.csv / ref_gyro.csv, compared by
    /// `analyze` on the holds it detects. Its time column must share the device's time
    /// base (within +-2 s).
    #[arg(long, value_name = "FILE")]
    pub reference: Option<PathBuf>,
    /// --reference: the accelerometer's three columns, the reference's x,y,z.
    #[arg(long, value_name = "X,Y,Z", requires = "reference")]
    pub reference_accel: Option<String>,
    /// --reference: the accelerometer's unit (where the header does not state it).
    #[arg(long, value_enum, requires = "reference")]
    pub reference_accel_unit: Option<AccelUnitArg>,
    /// --reference: the accelerometer's sign (as --accel-convention).
    #[arg(long, value_enum, requires = "reference")]
    pub reference_accel_convention: Option<ConventionArg>,
    /// --reference: the gyroscope's three columns, the reference's x,y,z.
    #[arg(long, value_name = "X,Y,Z", requires = "reference")]
    pub reference_gyro: Option<String>,
    /// --reference: the gyroscope's unit (where the header does not state it).
    #[arg(long, value_enum, requires = "reference")]
    pub reference_gyro_unit: Option<GyroUnitArg>,
    /// --reference: the gyroscope's own table, as --gyro-file (same time column or rate):
    /// for loggers that write each sensor apart (PX4's ulog2csv: sensor_accel_N.csv,
    /// sensor_gyro_N.csv).
    #[arg(long, value_name = "FILE", requires = "reference")]
    pub reference_gyro_file: Option<PathBuf>,
    /// --reference: the time column.
    #[arg(long, value_name = "COL", requires = "reference")]
    pub reference_time: Option<String>,
    /// --reference: the time column's unit (where the header does not state it).
    #[arg(long, value_enum, requires = "reference")]
    pub reference_time_unit: Option<TimeUnitArg>,
    /// --reference: a constant sample rate instead of a time column, Hz (its first row at
    /// the same instant as the device's first: the tables must start together).
    #[arg(long, value_name = "R", requires = "reference")]
    pub reference_rate_hz: Option<f64>,
    /// Print nothing but errors (the assumptions are still in the manifest).
    #[arg(long, short)]
    pub quiet: bool,
}

/// Three comma-separated column names.
fn columns(flag: &str, text: &str) -> anyhow::Result<[String; 3]> {
    let cols: Vec<String> = text.split(',').map(|c| c.trim().to_string()).collect();
    match <[String; 3]>::try_from(cols) {
        Ok(c) if c.iter().all(|n| !n.is_empty()) => Ok(c),
        _ => anyhow::bail!(
            "{flag} {}: expected three column names separated by commas, x,y,z",
            super::echo(text)
        ),
    }
}

/// The options of the command line, as the importer takes them.
fn options(a: &ImportArgs) -> anyhow::Result<ImportOptions> {
    Ok(ImportOptions {
        accel: a
            .accel
            .as_deref()
            .map(|t| columns("--accel", t))
            .transpose()?,
        accel_unit: a.accel_unit.map(accel_unit),
        gyro: a
            .gyro
            .as_deref()
            .map(|t| columns("--gyro", t))
            .transpose()?,
        gyro_unit: a.gyro_unit.map(gyro_unit),
        time: a.time.clone(),
        time_unit: a.time_unit.map(time_unit),
        rate_hz: a.rate_hz,
        accel_convention: a.accel_convention.map(convention),
        gyro_file: a.gyro_file.clone(),
        accel_range_g: a.accel_range_g,
        gyro_range_dps: a.gyro_range_dps,
        trim_s: a.trim_s,
        allow_gaps: a.allow_gaps,
        flag_prefix: "",
    })
}

/// The `--reference-*` options, as the importer takes a csv table's (ranges, trim and
/// gap policy the device's).
fn reference_options(a: &ImportArgs) -> anyhow::Result<ImportOptions> {
    // Checked here, ahead of the plan's own `> 0` check, so that every rate out of range
    // (0 and NaN as 1e300 Hz, which would make every stamp 0, and 1e-300 Hz, which would
    // overflow them) is refused with the one message the import's own check also gives.
    let (lo, hi) = crate::scenario::validate::RATE_HZ;
    if let Some(r) = a.reference_rate_hz
        && !(r.is_finite() && (lo..=hi).contains(&r))
    {
        anyhow::bail!("--reference-rate-hz {r:e}: outside imubench's {lo:e}..={hi:e} Hz");
    }
    Ok(ImportOptions {
        accel: a
            .reference_accel
            .as_deref()
            .map(|t| columns("--reference-accel", t))
            .transpose()?,
        accel_unit: a.reference_accel_unit.map(accel_unit),
        gyro: a
            .reference_gyro
            .as_deref()
            .map(|t| columns("--reference-gyro", t))
            .transpose()?,
        gyro_unit: a.reference_gyro_unit.map(gyro_unit),
        time: a.reference_time.clone(),
        time_unit: a.reference_time_unit.map(time_unit),
        rate_hz: a.reference_rate_hz,
        accel_convention: a.reference_accel_convention.map(convention),
        gyro_file: a.reference_gyro_file.clone(),
        accel_range_g: a.accel_range_g,
        gyro_range_dps: a.gyro_range_dps,
        trim_s: a.trim_s,
        allow_gaps: a.allow_gaps,
        flag_prefix: "reference-",
    })
}

fn accel_unit(u: AccelUnitArg) -> SourceUnit {
    match u {
        AccelUnitArg::MetresPerSecondSquared => SourceUnit::MetresPerSecondSquared,
        AccelUnitArg::StandardGravity => SourceUnit::StandardGravity,
    }
}

fn gyro_unit(u: GyroUnitArg) -> SourceUnit {
    match u {
        GyroUnitArg::DegreesPerSecond => SourceUnit::DegreesPerSecond,
        GyroUnitArg::RadiansPerSecond => SourceUnit::RadiansPerSecond,
    }
}

fn time_unit(u: TimeUnitArg) -> TimeUnit {
    match u {
        TimeUnitArg::S => TimeUnit::S,
        TimeUnitArg::Ms => TimeUnit::Ms,
        TimeUnitArg::Us => TimeUnit::Us,
        TimeUnitArg::Ns => TimeUnit::Ns,
    }
}

fn convention(c: ConventionArg) -> AccelConvention {
    match c {
        ConventionArg::SpecificForce => AccelConvention::SpecificForce,
        ConventionArg::Gravity => AccelConvention::Gravity,
    }
}

fn decided(d: Decided) -> &'static str {
    match d {
        Decided::Header => "from the header",
        Decided::Flag => "from a flag",
        Decided::Format => "as the format documents",
    }
}

/// The block on stderr that says what an import assumed (the manifest's `import` key,
/// short).
pub fn assumptions(rec: &ImportRecord) -> String {
    let mut s = format!("import {}: {}\n", rec.format.key(), rec.input);
    let reference = rec.reference.iter().flat_map(|r| {
        r.sensors
            .iter()
            .map(|(k, i)| (*k, crate::sensor::reference::file_name(*k), i))
    });
    if let Some(r) = &rec.reference {
        s.push_str(&format!("  reference: {}\n", r.input));
    }
    let device = rec
        .sensors
        .iter()
        .map(|(k, i)| (*k, k.file_name().to_string(), i));
    for (kind, written, i) in device.chain(reference) {
        let time = match &i.time {
            TimeBase::Column { name, unit } => format!(
                "time {name:?} in {} ({})",
                unit.key(),
                i.time_unit_from.map(decided).unwrap_or("")
            ),
            TimeBase::Rate { rate_hz } => format!("constant rate {rate_hz} Hz (no time column)"),
        };
        s.push_str(&format!(
            "  {}: {} <- columns {} of {}\n",
            kind.key(),
            written,
            i.columns
                .iter()
                .map(|c| format!("{c:?}"))
                .collect::<Vec<_>>()
                .join(", "),
            i.file
        ));
        s.push_str(&format!(
            "    unit {} ({}){}; {}\n",
            i.unit.key(),
            decided(i.unit_from),
            match (i.convention, i.convention_from) {
                (Some(c), Some(d)) => format!(", sign {} ({})", c.key(), decided(d)),
                _ => String::new(),
            },
            i.conversion
        ));
        s.push_str(&format!(
            "    {}; {} rows over {:.3} s, rate {:.6} Hz (steps {}..{} ns){}\n",
            time,
            i.rows,
            i.span_s,
            i.rate_hz,
            i.step_ns[0],
            i.step_ns[1],
            if i.rows_trimmed.iter().sum::<u64>() > 0 {
                format!(
                    "; --trim-s {} left out {} rows at the start, {} at the end",
                    rec.trim_s, i.rows_trimmed[0], i.rows_trimmed[1]
                )
            } else {
                String::new()
            }
        ));
        if !i.gaps.is_empty() {
            s.push_str(&format!(
                "    {} gap(s) kept (--allow-gaps), {} sample(s) missing; first at line {} ({} ns step, median {} ns)\n",
                i.gaps.len(),
                i.gaps.iter().map(|g| g.missing).sum::<u64>(),
                i.gaps[0].line,
                i.gaps[0].step_ns,
                i.step_median_ns
            ));
        }
        match i.mean_magnitude_g {
            Some(m) => s.push_str(&format!(
                "    mean [{:.5}, {:.5}, {:.5}] g, mean magnitude {m:.5} g\n",
                i.mean[0], i.mean[1], i.mean[2]
            )),
            None => s.push_str(&format!(
                "    mean [{:.5}, {:.5}, {:.5}] deg/s\n",
                i.mean[0], i.mean[1], i.mean[2]
            )),
        }
    }
    for n in &rec.notes {
        s.push_str(&format!("  note: {n}\n"));
    }
    s
}

/// `imubench import`.
pub fn run(args: &ImportArgs) -> CmdResult {
    let opts = options(args)?;
    let format = match args.format {
        FormatArg::Csv => Format::Csv,
        FormatArg::Phyphox => Format::Phyphox,
        FormatArg::SensorLogger => Format::SensorLogger,
        FormatArg::Euroc => Format::Euroc,
    };
    let plan = formats::plan(format, &args.input, &opts)?;
    let reference = match &args.reference {
        Some(file) => Some(formats::plan(Format::Csv, file, &reference_options(args)?)?),
        None => None,
    };
    let (staged, done) =
        import::stage_with_reference(&plan, reference.as_ref(), &args.out, args.force)?;
    if !args.quiet
        && let Some(rec) = &done.manifest.import
    {
        eprint!("{}", assumptions(rec));
        // What goes to stdout goes first: if it cannot be written, nothing is committed.
        super::print_before_commit(&format!("wrote {}\n", args.out.display()), &args.out)?;
    }
    staged.commit().map_err(import::ImportError::from)?;
    Ok(())
}
