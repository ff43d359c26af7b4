//! `imubench calibrate DIR`: a calibration from a dataset or an imported recording, with
//! or without known poses, written as a `score` estimate file (`calibration.json`) and a
//! short page (`calibration.md`).

use super::{CmdResult, Failure};
use crate::dataset::manifest::Manifest;
use crate::dataset::read;
use crate::dataset::series::{Series, read_series};
use crate::estimate::hand::{self, HandCalibration, SensorResult};
use crate::estimate::statics::{self, Settings};
use crate::scenario::{Protocol, Scenario, SensorKind};
use clap::{Args, ValueEnum};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

/// Which calibration `calibrate` runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ProtocolArg {
    /// known-poses for an arm grid, else ferraris where six faces and three turns are
    /// found, else multi-position.
    Auto,
    /// Six faces and three 360 deg turns (Ferraris et al., 1995).
    Ferraris,
    /// At least nine unknown static orientations (Tedaldi et al., 2014).
    MultiPosition,
    /// The manifest's arm poses (the full calibration of `analyze`).
    KnownPoses,
}

/// `imubench calibrate` arguments.
#[derive(Debug, Clone, Args)]
pub struct CalibrateArgs {
    /// A dataset directory (manifest.json, accel.csv, gyro.csv), synthetic or imported.
    pub dir: PathBuf,
    /// The calibration procedure.
    #[arg(long, value_enum, default_value_t = ProtocolArg::Auto)]
    pub protocol: ProtocolArg,
    /// The estimate file to write (default DIR/calibration.json); the page goes beside
    /// it with the extension .md.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace existing output files.
    #[arg(long)]
    pub force: bool,
}

/// The series of one sensor, where the manifest lists its file (a name inside the
/// directory: [`read::read_manifest`] checked it).
fn series_of(
    dir: &Path,
    m: &Manifest,
    scenario: &Scenario,
    kind: SensorKind,
) -> anyhow::Result<Option<Series>> {
    let Some(name) = m.files.get(&kind) else {
        return Ok(None);
    };
    let path = dir.join(name);
    let series = read_series(&path, kind)?;
    // A file cut at a line end reads as a shorter, well-formed file: the
    // manifest's row count is what tells.
    if let Some(&rows) = m.samples.get(&kind)
        && rows != series.t_ns.len() as u64
    {
        anyhow::bail!(
            "{}: {} rows, the manifest says {rows} (a truncated or replaced file?)",
            path.display(),
            series.t_ns.len()
        );
    }
    // Readings beyond the sensor's full scale cannot come from it.
    if let Some(range) = scenario.sensor(kind).map(|s| s.range)
        && let Some((i, v)) = series
            .meas
            .iter()
            .enumerate()
            .find(|(_, v)| v.iter().any(|x| x.abs() > 1.001 * range))
    {
        anyhow::bail!(
            "{}:{}: meas {:?} is beyond the sensor's full scale {range} (manifest scenario)",
            path.display(),
            i + 2,
            v
        );
    }
    Ok(Some(series))
}

/// What `calibrate` computed.
pub enum Outcome {
    /// A hand-held calibration.
    Hand(Box<HandCalibration>),
    /// The arm grid's full calibration, per sensor.
    KnownPoses(
        Vec<(
            SensorKind,
            crate::estimate::calibration::Calibration,
            KnownPosesSd,
        )>,
    ),
}

/// The linearised uncertainty of a known-poses calibration (sds).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KnownPosesSd {
    /// Sd of each component of the rotation error, radians: `sqrt(lambda_max)` of its
    /// covariance.
    pub rotation_rad: f64,
    /// Sd of each scale factor.
    pub scale: [f64; 3],
    /// Sd of each non-orthogonality angle, radians.
    pub nonorthogonality_rad: [f64; 3],
    /// Sd of each bias, in the sensor's unit.
    pub bias: [f64; 3],
}

/// `[rotation vector of R R_ref^T, s, abc, b]` of a calibration.
fn derived_values(
    c: &crate::estimate::calibration::Calibration,
    r_ref: &nalgebra::UnitQuaternion<f64>,
) -> [f64; 12] {
    let q = c.misalignment_quat;
    let r = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        q[0], q[1], q[2], q[3],
    ));
    let rv = (r * r_ref.inverse()).scaled_axis();
    let (s, a, b) = (c.scale, c.nonorthogonality_rad, c.bias);
    [
        rv.x, rv.y, rv.z, s[0], s[1], s[2], a[0], a[1], a[2], b[0], b[1], b[2],
    ]
}

/// The known-poses calibration: the affine least-squares fit `meas = D T R_SA true + b0`
/// per axis on every steady segment's means, the model the estimate file's
/// `full_calibration`, `scale`, `nonorthogonality_rad` and `bias` are defined in
/// (docs/score.md, "The affine calibration"; docs/estimate.schema.json) and `score`
/// judges. Not `analysis::full_calibration`: that one also fits the bias field (and a
/// gyroscope's g-sensitivity) and leaves out an accelerometer's rotating segments, so its
/// affine part converges elsewhere (on thesis-n97-accel a scale of -2e-5 where the affine
/// fit gives -2.1e-3, the field's pull; `score` failed every check).
fn known_poses_fit(
    steady: &read::SensorData,
) -> Result<crate::estimate::calibration::Calibration, crate::estimate::calibration::CalibrationError>
{
    let truths: Vec<nalgebra::Vector3<f64>> = steady.segments.iter().map(|s| s.mean_true).collect();
    let means: Vec<nalgebra::Vector3<f64>> = steady.segments.iter().map(|s| s.mean_meas).collect();
    // `static_directions = false`: no field degree; no accelerometer: no g-sensitivity.
    crate::estimate::calibration::calibrate(&truths, &means, false, None, None)
}

/// The known-poses calibration's linearised covariance from the data alone: the numerical
/// Jacobian of the whole solve ([`known_poses_fit`], the same model) with respect to each
/// fitted segment mean, times the variance
/// of that mean, `sigma^2 / count` per axis with `sigma^2 = m2 / (count - 1)` the
/// segment's own scatter as white noise (segments independent), plus, where the
/// converter's step `lsb` is known (a synthetic dataset; an import's range and bits are
/// placeholders), the rounding that noise does not dither, `lsb^2 / 12 exp(-2 pi^2
/// sigma^2 / lsb^2)`, which averaging does not shrink and the scatter cannot show.
/// Central differences with a step of one sd of the mean (the scale on which the
/// linearisation is used), 1e-9 where a mean has no scatter.
fn known_poses_sd(
    kind: SensorKind,
    steady: &read::SensorData,
    c: &crate::estimate::calibration::Calibration,
    lsb: Option<f64>,
) -> anyhow::Result<KnownPosesSd> {
    let q = c.misalignment_quat;
    let r_ref = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        q[0], q[1], q[2], q[3],
    ));
    let mut cov = nalgebra::SMatrix::<f64, 12, 12>::zeros();
    let mut moved = steady.clone();
    for &i in &c.used {
        let seg = &steady.segments[i];
        for j in 0..3 {
            let sigma2 = if seg.count > 1 {
                seg.m2_meas[j] / (seg.count - 1) as f64
            } else {
                0.0
            };
            let floor = lsb.map_or(0.0, |q| {
                q * q / 12.0 * (-2.0 * std::f64::consts::PI.powi(2) * sigma2 / (q * q)).exp()
            });
            let var = sigma2 / seg.count as f64 + floor;
            let h = var.sqrt().max(1e-9);
            let mut f = |delta: f64| -> anyhow::Result<[f64; 12]> {
                moved.segments[i].mean_meas[j] = seg.mean_meas[j] + delta;
                let out = known_poses_fit(&moved)
                    .map_err(|e| anyhow::anyhow!("known-poses: {}: uncertainty: {e}", kind.key()));
                moved.segments[i].mean_meas[j] = seg.mean_meas[j];
                Ok(derived_values(&out?, &r_ref))
            };
            let (up, down) = (f(h)?, f(-h)?);
            let col: nalgebra::SVector<f64, 12> =
                nalgebra::SVector::from_fn(|k, _| (up[k] - down[k]) / (2.0 * h));
            cov += col * col.transpose() * var;
        }
    }
    let rot = cov.fixed_view::<3, 3>(0, 0).into_owned();
    let sd = |k: usize| cov[(k, k)].max(0.0).sqrt();
    Ok(KnownPosesSd {
        rotation_rad: rot.symmetric_eigenvalues().max().max(0.0).sqrt(),
        scale: [sd(3), sd(4), sd(5)],
        nonorthogonality_rad: [sd(6), sd(7), sd(8)],
        bias: [sd(9), sd(10), sd(11)],
    })
}

/// Runs the calibration of `dir` with `protocol`; `chosen` says which ran and why.
///
/// # Errors
/// Bad input (the file, line or field), or data that do not determine the calibration.
pub fn calibrate_dir(dir: &Path, protocol: ProtocolArg) -> anyhow::Result<(Outcome, String)> {
    // The manifest as every reader checks it: field named, scenario validated.
    let (m, scenario) = read::read_manifest(dir)?;
    let grid = matches!(
        m.scenario.arm.protocol,
        Protocol::StaticGrid | Protocol::RateGrid
    );
    if protocol == ProtocolArg::KnownPoses || (protocol == ProtocolArg::Auto && grid) {
        let ds = read::read_dataset(dir)?;
        let mut out = Vec::new();
        for data in &ds.sensors {
            let (steady, _) = data.steady();
            let c = known_poses_fit(&steady)
                .map_err(|e| anyhow::anyhow!("known-poses: {}: {e}", data.kind.key()))?;
            let lsb = m
                .import
                .is_none()
                .then(|| {
                    ds.scenario
                        .sensors()
                        .find(|s| s.kind == data.kind)
                        .map(|s| s.lsb())
                })
                .flatten();
            let sd = known_poses_sd(data.kind, &steady, &c, lsb)?;
            out.push((data.kind, c, sd));
        }
        let why = if protocol == ProtocolArg::Auto {
            format!(
                "known-poses (the manifest's arm protocol is \"{}\")",
                m.scenario.arm.protocol.name()
            )
        } else {
            "known-poses (as asked)".into()
        };
        return Ok((Outcome::KnownPoses(out), why));
    }
    let accel = series_of(dir, &m, &scenario, SensorKind::Accelerometer)?.ok_or_else(|| {
        anyhow::anyhow!(
            "{}: `files` has no accelerometer: every calibration without known poses needs one",
            dir.join("manifest.json").display()
        )
    })?;
    let gyro = series_of(dir, &m, &scenario, SensorKind::Gyroscope)?;
    let seg = statics::detect(&accel, gyro.as_ref(), &Settings::default())
        .map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
    let run = |p: ProtocolArg| match p {
        ProtocolArg::Ferraris => hand::ferraris(&accel, gyro.as_ref(), &seg, None),
        _ => hand::multi_position(&accel, gyro.as_ref(), &seg, None),
    };
    match protocol {
        ProtocolArg::Auto => match run(ProtocolArg::Ferraris) {
            Ok(c) => Ok((
                Outcome::Hand(Box::new(c)),
                "ferraris (six faces and three full turns found)".into(),
            )),
            Err(why) => {
                let c = run(ProtocolArg::MultiPosition)
                    .map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
                Ok((
                    Outcome::Hand(Box::new(c)),
                    format!("multi-position (not ferraris: {why})"),
                ))
            }
        },
        p => {
            let c = run(p).map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
            Ok((
                Outcome::Hand(Box::new(c)),
                format!("{} (as asked)", hand_name(p)),
            ))
        }
    }
}

fn hand_name(p: ProtocolArg) -> &'static str {
    match p {
        ProtocolArg::Ferraris => "ferraris",
        ProtocolArg::MultiPosition => "multi-position",
        ProtocolArg::KnownPoses => "known-poses",
        ProtocolArg::Auto => "auto",
    }
}

fn sensor_json(kind: SensorKind, r: &SensorResult) -> Value {
    let mut v = json!({
        "unit": kind.unit(),
        "scale": r.scale,
        "nonorthogonality_rad": r.nonorthogonality_rad,
        "bias": r.bias,
        "noise_std": r.noise_std,
    });
    if r.rotation_is_misalignment
        && let Some(q) = r.rotation_wxyz
    {
        v["misalignment_quat"] = json!(q);
        v["misalignment_kind"] = json!("full_calibration");
    }
    v
}

fn uncertainty_json(r: &SensorResult) -> Value {
    let u = &r.uncertainty;
    let mut v = json!({
        "scale": u.scale,
        "nonorthogonality_rad": u.nonorthogonality_rad,
        "bias": u.bias,
    });
    if r.rotation_is_misalignment
        && let Some(rot) = u.rotation_rad
    {
        v["misalignment_rad"] = json!(rot);
    }
    v
}

/// The estimate file of an outcome.
pub fn estimate_json(outcome: &Outcome, chosen: &str) -> Value {
    let mut v = json!({
        "format_version": 1,
        "source": format!("imubench {} calibrate: {chosen}", env!("CARGO_PKG_VERSION")),
    });
    match outcome {
        Outcome::Hand(c) => {
            v["protocol"] = json!(c.protocol.name());
            v["accelerometer"] = sensor_json(SensorKind::Accelerometer, &c.accelerometer);
            let mut unc = json!({ "accelerometer": uncertainty_json(&c.accelerometer) });
            if let Some(g) = &c.gyroscope {
                v["gyroscope"] = sensor_json(SensorKind::Gyroscope, g);
                unc["gyroscope"] = uncertainty_json(g);
            }
            v["uncertainty"] = unc;
            v["not_applicable"] = json!(c.not_applicable);
        }
        Outcome::KnownPoses(list) => {
            v["protocol"] = json!("known-poses");
            let mut unc = json!({});
            for (kind, c, sd) in list {
                v[kind.key()] = json!({
                    "unit": kind.unit(),
                    "misalignment_quat": c.misalignment_quat,
                    "misalignment_kind": "full_calibration",
                    "scale": c.scale,
                    "nonorthogonality_rad": c.nonorthogonality_rad,
                    "bias": c.bias,
                });
                unc[kind.key()] = json!({
                    "misalignment_rad": sd.rotation_rad,
                    "scale": sd.scale,
                    "nonorthogonality_rad": sd.nonorthogonality_rad,
                    "bias": sd.bias,
                });
            }
            v["uncertainty"] = unc;
            v["not_applicable"] = json!([]);
        }
    }
    v
}

fn fmt3(v: &[f64; 3], k: f64) -> String {
    format!("{:.4}, {:.4}, {:.4}", v[0] * k, v[1] * k, v[2] * k)
}

/// The page of an outcome (Markdown).
pub fn page(dir: &Path, outcome: &Outcome, chosen: &str) -> String {
    let mut s = format!(
        "# Calibration of {}\n\nProcedure: {chosen}.\n\n",
        dir.display()
    );
    match outcome {
        Outcome::Hand(c) => {
            s.push_str(&format!(
                "{} static intervals, {} full turns detected (docs/calibration.md).\n\n",
                c.statics.len(),
                c.turns.len()
            ));
            s.push_str("| sensor | quantity | x / a | y / b | z / c | sd (x, y, z) |\n| --- | --- | --- | --- | --- | --- |\n");
            let mut rows = |name: &str, r: &SensorResult, unit: &str, k: f64| {
                let u = &r.uncertainty;
                s.push_str(&format!(
                    "| {name} | scale (ppm) | {} | {} |\n",
                    fmt3(&r.scale, 1e6).replace(", ", " | "),
                    fmt3(&u.scale, 1e6)
                ));
                s.push_str(&format!(
                    "| {name} | non-orthogonality (deg) | {} | {} |\n",
                    fmt3(&r.nonorthogonality_rad, 180.0 / std::f64::consts::PI)
                        .replace(", ", " | "),
                    fmt3(&u.nonorthogonality_rad, 180.0 / std::f64::consts::PI)
                ));
                s.push_str(&format!(
                    "| {name} | bias ({unit}) | {} | {} |\n",
                    fmt3(&r.bias, k).replace(", ", " | "),
                    fmt3(&u.bias, k)
                ));
                s.push_str(&format!(
                    "| {name} | noise std ({unit}) | {} | |\n",
                    fmt3(&r.noise_std, k).replace(", ", " | ")
                ));
            };
            rows("accelerometer", &c.accelerometer, "mg", 1e3);
            if let Some(g) = &c.gyroscope {
                rows("gyroscope", g, "deg/s", 1.0);
            }
            s.push_str("\nThe noise std holds the hand's tremor where the device was held.\n");
            if !c.turns.is_empty() {
                s.push_str("\n| turn | about | starts (s) | ends (s) | integrated (deg) |\n| --- | --- | --- | --- | --- |\n");
                for (i, t) in c.turns.iter().enumerate() {
                    s.push_str(&format!(
                        "| {} | {} | {:.2} | {:.2} | {:.1} |\n",
                        i + 1,
                        ["x", "y", "z"][t.axis],
                        t.interval.t_start_ns as f64 * 1e-9,
                        t.interval.t_end_ns as f64 * 1e-9,
                        t.integral_deg[t.axis]
                    ));
                }
            }
            if !c.not_applicable.is_empty() {
                s.push_str("\nNot observable here:\n\n");
                for n in &c.not_applicable {
                    s.push_str(&format!("- {}\n", n));
                }
            }
        }
        Outcome::KnownPoses(list) => {
            for (kind, c, sd) in list {
                s.push_str(&format!(
                    "- {}: misalignment {:.4} deg (sd {:.4} deg per axis), scale {} ppm (sd {}), bias {} (sd {})\n",
                    kind.key(),
                    c.misalignment_angle_deg,
                    sd.rotation_rad.to_degrees(),
                    fmt3(&c.scale, 1e6),
                    fmt3(&sd.scale, 1e6),
                    fmt3(&c.bias, 1.0),
                    fmt3(&sd.bias, 1.0)
                ));
            }
            s.push_str(
                "\nThe sds are linearised from the segments' own scatter (docs/calibration.md).\n",
            );
        }
    }
    s
}

/// `imubench calibrate`.
pub fn run(args: &CalibrateArgs) -> CmdResult {
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.dir.join("calibration.json"));
    let md = out.with_extension("md");
    if let Some(parent) = out.parent()
        && !parent.as_os_str().is_empty()
        && !parent.is_dir()
    {
        return Err(Failure::Input(anyhow::anyhow!(
            "--out {}: the directory {} does not exist; nothing was written",
            out.display(),
            parent.display()
        )));
    }
    // The estimate must not replace what it is computed from, --force or not.
    let inputs = crate::dataset::atomic::DATASET_INPUTS;
    let dir = args.dir.canonicalize().ok();
    for p in [&out, &md] {
        let same_dir = p.parent().map(|d| {
            let d = if d.as_os_str().is_empty() {
                Path::new(".")
            } else {
                d
            };
            d.canonicalize().ok() == dir
        });
        let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if same_dir == Some(true) && inputs.contains(&name) {
            return Err(Failure::Input(anyhow::anyhow!(
                "--out {}: is one of the dataset's own files; nothing was written",
                p.display()
            )));
        }
    }
    // Nor any file the manifest names (a sensor's table may have any name), compared
    // canonical: `--out` through `..` or a link to the directory is the same file.
    let (manifest, _) = read::read_manifest(&args.dir)?;
    let named = manifest
        .files
        .values()
        .chain(manifest.reference.iter().flat_map(|r| r.files.values()));
    let named: Vec<PathBuf> = named
        .filter_map(|n| args.dir.join(n).canonicalize().ok())
        .collect();
    for p in [&out, &md] {
        if crate::dataset::import::resolved(p).is_some_and(|c| named.contains(&c)) {
            return Err(Failure::Input(anyhow::anyhow!(
                "--out {}: is a file the dataset's manifest names (an input of the \
                 calibration); nothing was written",
                p.display()
            )));
        }
    }
    if md == out {
        return Err(Failure::Input(anyhow::anyhow!(
            "--out {}: the page would overwrite the estimate; give the estimate a .json name",
            out.display()
        )));
    }
    for p in [&out, &md] {
        if let Ok(meta) = std::fs::symlink_metadata(p) {
            if !meta.is_file() {
                return Err(Failure::Input(anyhow::anyhow!(
                    "{}: exists and is not a regular file; nothing was written",
                    p.display()
                )));
            }
            if !args.force {
                return Err(Failure::Input(anyhow::anyhow!(
                    "{}: exists; pass --force to replace it (nothing was written)",
                    p.display()
                )));
            }
        }
    }
    let (outcome, chosen) = calibrate_dir(&args.dir, args.protocol)?;
    eprintln!("calibrate: {chosen}");
    let json = serde_json::to_string_pretty(&estimate_json(&outcome, &chosen))? + "\n";
    let text = page(&args.dir, &outcome, &chosen);
    crate::dataset::atomic::write_file(&out, json.as_bytes())?;
    crate::dataset::atomic::write_file(&md, text.as_bytes())?;
    eprintln!("calibrate: {} and {}", out.display(), md.display());
    Ok(())
}
