//! Reading a dataset back (synthetic or recorded), streaming: each sensor file is reduced
//! to per-segment statistics of its used rows while it is checked line by line.

use super::csv::HEADER;
use super::manifest::Manifest;
use super::parse::{self, FaultStage, Line};
use crate::scenario::{Scenario, SensorKind};
use nalgebra::Vector3;
use std::io::{BufRead, Read};
use std::path::{Path, PathBuf};

/// A malformed dataset: the file, the 1-based line where known, and what is wrong.
#[derive(Debug, thiserror::Error)]
#[error("{}{}: {message}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct DatasetError {
    /// The file.
    pub path: PathBuf,
    /// 1-based line number, where the problem is on one line.
    pub line: Option<u64>,
    /// What is wrong.
    pub message: String,
}

fn err(path: &Path, line: Option<u64>, message: impl Into<String>) -> DatasetError {
    DatasetError {
        path: path.to_path_buf(),
        line,
        message: message.into(),
    }
}

/// The longest line a sensor CSV may hold, bytes. A written row is at most about 400
/// bytes (16 fields, 17 significant digits each); anything longer is not a row, and a
/// file of one endless line (a link to /dev/zero) must not be read into memory.
pub const MAX_LINE_BYTES: usize = 4096;

/// The most segments with used rows one sensor file may hold: the report tabulates and
/// draws every one. At this cap `analyze` takes 284 MB and writes 160 MB of reports
/// (`/usr/bin/time -v`, one-sample segments); 1e6 took 3.9 GB and wrote 4.3 GB.
pub const MAX_SEGMENTS: usize = 100_000;

/// The largest `manifest.json` read, bytes: the fully resolved scenario of the largest
/// allowed grid fits well within it.
pub const MAX_MANIFEST_BYTES: u64 = 64 << 20;

/// The largest JSON input read whole (an estimate file), bytes.
pub const MAX_JSON_BYTES: u64 = 64 << 20;

/// What a path is when it is not a regular file.
pub fn kind_of(t: std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if t.is_dir() {
        "a directory"
    } else if t.is_fifo() {
        "a FIFO (named pipe)"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a regular file"
    }
}

/// Opens `path` (following links) if it is a regular file; otherwise says what it is.
/// A FIFO or a device would block or never end; a directory cannot be read.
pub fn open_regular(path: &Path) -> Result<std::fs::File, DatasetError> {
    open_regular_to(path, "open")
}

/// As [`open_regular`]; a missing file reads "cannot `verb`".
fn open_regular_to(path: &Path, verb: &str) -> Result<std::fs::File, DatasetError> {
    let cannot = |e: std::io::Error| err(path, None, format!("cannot {verb}: {e}"));
    let meta = std::fs::metadata(path).map_err(cannot)?;
    if !meta.is_file() {
        return Err(err(
            path,
            None,
            format!("is {}, expected a regular file", kind_of(meta.file_type())),
        ));
    }
    std::fs::File::open(path).map_err(cannot)
}

/// A sensor file opened for reading: plain CSV, or a `.zst` one decompressed on the fly.
pub enum SensorFile {
    /// `accel.csv`.
    Plain(std::fs::File),
    /// `accel.csv.zst`: the zstd frame(s) of the CSV, decompressed as it is read. A
    /// truncated or corrupt frame is a read error (`cannot read: ...` at the line reached).
    Zstd(Box<zstd::stream::read::Decoder<'static, std::io::BufReader<std::fs::File>>>),
}

impl Read for SensorFile {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        match self {
            SensorFile::Plain(f) => f.read(buf),
            SensorFile::Zstd(z) => z.read(buf),
        }
    }
}

/// The compressed twin of a sensor file's name: `accel.csv` <-> `accel.csv.zst`.
pub fn compressed_twin(name: &str) -> String {
    match name.strip_suffix(".zst") {
        Some(plain) => plain.to_string(),
        None => format!("{name}.zst"),
    }
}

/// Opens the sensor file `path` ([`open_regular`]): a name ending in `.zst` is read
/// through a zstd decoder. A directory holding both `accel.csv` and `accel.csv.zst` is
/// refused, as it is ambiguous which one the dataset is.
pub fn open_sensor_file(path: &Path) -> Result<SensorFile, DatasetError> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let twin = path.with_file_name(compressed_twin(&name));
    let twin_there = std::fs::symlink_metadata(&twin).is_ok();
    if twin_there && std::fs::symlink_metadata(path).is_err() {
        // The file the manifest names is missing and its other form is there: a renamed
        // (or decompressed / compressed by hand) file.
        return Err(err(
            path,
            None,
            format!(
                "not found, but {} is there: the manifest names the {} file; rename it back \
                 (a renamed file keeps its contents: compressed or not)",
                twin.display(),
                if name.ends_with(".zst") {
                    "zstd-compressed"
                } else {
                    "plain"
                }
            ),
        ));
    }
    if twin_there {
        return Err(err(
            path,
            None,
            format!(
                "{} is also there: a dataset holds a sensor's file either plain or compressed, \
                 not both (remove one)",
                twin.display()
            ),
        ));
    }
    let mut file = open_regular(path)?;
    let compressed = starts_with_zstd_magic(&mut file)
        .map_err(|e| err(path, None, format!("cannot read: {e}")))?;
    match (name.ends_with(".zst"), compressed) {
        (true, false) => {
            return Err(err(
                path,
                Some(1),
                "is named .zst but is not zstd-compressed (it does not start with zstd's \
                 magic number 28 b5 2f fd): a plain file renamed? Name it without .zst and \
                 the manifest's file name to match"
                    .to_string(),
            ));
        }
        (false, true) => {
            return Err(err(
                path,
                Some(1),
                "is zstd-compressed (it starts with zstd's magic number 28 b5 2f fd) but not \
                 named .zst: a compressed file renamed? Name it with .zst and the \
                 manifest's file name to match"
                    .to_string(),
            ));
        }
        _ => {}
    }
    if name.ends_with(".zst") {
        let decoder = zstd::stream::read::Decoder::new(file)
            .map_err(|e| err(path, None, format!("cannot open as zstd: {e}")))?;
        Ok(SensorFile::Zstd(Box::new(decoder)))
    } else {
        Ok(SensorFile::Plain(file))
    }
}

/// True if `file` starts with zstd's frame magic number (`28 b5 2f fd`, little-endian
/// 0xFD2FB528); the file is left at its start.
fn starts_with_zstd_magic(file: &mut std::fs::File) -> std::io::Result<bool> {
    use std::io::{Seek, SeekFrom};
    let mut head = [0u8; 4];
    let mut got = 0;
    while got < head.len() {
        match file.read(&mut head[got..])? {
            0 => break,
            k => got += k,
        }
    }
    file.seek(SeekFrom::Start(0))?;
    Ok(got == 4 && head == [0x28, 0xb5, 0x2f, 0xfd])
}

/// Reads a whole regular UTF-8 file of at most `max_bytes` bytes.
pub fn read_small_text(path: &Path, max_bytes: u64) -> Result<String, DatasetError> {
    use std::io::Read;
    let file = open_regular_to(path, "read")?;
    let mut bytes = Vec::new();
    file.take(max_bytes + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| err(path, None, format!("cannot read: {e}")))?;
    if bytes.len() as u64 > max_bytes {
        return Err(err(
            path,
            None,
            format!("larger than {max_bytes} bytes, the most read for this file"),
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        err(
            path,
            None,
            format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
        )
    })
}

/// Checks that `dir` is a directory, saying what it is when it is not.
fn check_dir(dir: &Path) -> Result<(), DatasetError> {
    let meta = std::fs::metadata(dir)
        .map_err(|e| err(dir, None, format!("cannot open the dataset directory: {e}")))?;
    if meta.is_dir() {
        Ok(())
    } else {
        Err(err(
            dir,
            None,
            format!(
                "is {}, expected a dataset directory",
                kind_of(meta.file_type())
            ),
        ))
    }
}

/// The shortest steady stretch, seconds, whose samples are kept for the Allan deviation.
pub const ALLAN_MIN_S: f64 = 600.0;

/// One segment's used rows, reduced.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentStats {
    /// Segment index as written.
    pub segment: u64,
    /// Commanded pose and rate (constant in the segment).
    pub phi_deg: f64,
    /// Commanded azimuth.
    pub psi_deg: f64,
    /// Commanded angle.
    pub theta_deg: f64,
    /// Commanded plateau rate.
    pub rate_dps: f64,
    /// Number of used rows.
    pub count: u64,
    /// Mean of `meas_*` over the used rows.
    pub mean_meas: Vector3<f64>,
    /// Sum of squared deviations of `meas_*` from their mean (Welford).
    pub m2_meas: Vector3<f64>,
    /// Mean of `true_*` over the used rows.
    pub mean_true: Vector3<f64>,
    /// Largest minus smallest `true_*` over the used rows, per axis: zero where the true
    /// input is constant in the window (a hold; a rotation at its plateau rate).
    pub true_span: Vector3<f64>,
}

impl SegmentStats {
    /// True if the ideal reading is constant over the used rows (to 1e-9 of its size), the
    /// condition under which the thesis' per-segment statistics (Eqs. 3.1, 3.2) measure
    /// the sensor and not the motion.
    pub fn is_steady(&self) -> bool {
        // A recording's rows may carry no truth: its segment is the hold the importer
        // declared (the record taken as at rest), so it counts as steady.
        !self.truth_known() || self.true_span.amax() <= 1e-9 * (1.0 + self.mean_true.amax())
    }

    /// False when some used row of the segment had empty `true_*` (a recording): its
    /// `mean_true` and `true_span` are then NaN.
    pub fn truth_known(&self) -> bool {
        !self.mean_true.iter().any(|v| v.is_nan())
    }
}

/// One sensor's file, reduced to its segments (only those with used rows).
#[derive(Debug, Clone)]
pub struct SensorData {
    /// Which sensor.
    pub kind: SensorKind,
    /// Rows in the file.
    pub rows: u64,
    /// Segments with at least one used row, in file order.
    pub segments: Vec<SegmentStats>,
    /// The samples of the longest steady segment of at least ten minutes, where the
    /// reader was asked to keep one (for the Allan deviation).
    pub longest_static: Option<LongRecord>,
    /// Every row's time stamp, reduced (for the jitter).
    pub stamps: super::stamps::StampStats,
}

impl SensorData {
    /// The same data restricted to its steady segments, and how many were left out.
    pub fn steady(&self) -> (SensorData, usize) {
        let segments: Vec<SegmentStats> = self
            .segments
            .iter()
            .filter(|s| s.is_steady())
            .cloned()
            .collect();
        let left_out = self.segments.len() - segments.len();
        (
            // The long record is for the Allan deviation, taken from the full data.
            SensorData {
                kind: self.kind,
                rows: self.rows,
                segments,
                longest_static: None,
                stamps: self.stamps,
            },
            left_out,
        )
    }
}

/// A dataset read back.
#[derive(Debug, Clone)]
pub struct Dataset {
    /// Its directory.
    pub dir: PathBuf,
    /// The manifest.
    pub manifest: Manifest,
    /// The manifest's scenario, validated (and made ideal for an `--ideal` dataset, as
    /// generation did).
    pub scenario: Scenario,
    /// The sensors present, accelerometer first.
    pub sensors: Vec<SensorData>,
    /// Every sample of each sensor, accelerometer first, where the protocol needs them
    /// (the hand-held protocols, for `estimate::hand`, and a dataset with a reference);
    /// empty otherwise.
    pub series: Vec<super::series::Series>,
    /// The reference IMU's files, if the manifest has a `reference`.
    pub reference: Option<ReferenceData>,
}

/// A reference IMU's files read back: per-segment statistics and every sample, each
/// accelerometer first.
#[derive(Debug, Clone, Default)]
pub struct ReferenceData {
    /// Every sample of each reference sensor.
    pub series: Vec<super::series::Series>,
}

impl ReferenceData {
    /// The series of reference sensor `kind`, if present.
    pub fn series(&self, kind: SensorKind) -> Option<&super::series::Series> {
        self.series.iter().find(|s| s.kind == Some(kind))
    }
}

impl Dataset {
    /// A sensor's output data rate: its truth's, or for a recording its scenario's.
    pub fn rate_hz(&self, kind: SensorKind) -> Option<f64> {
        rate_hz(&self.manifest, &self.scenario, kind)
    }
}

fn rate_hz(manifest: &Manifest, scenario: &Scenario, kind: SensorKind) -> Option<f64> {
    manifest
        .truth
        .as_ref()
        .and_then(|t| t.get(&kind))
        .map(|t| t.rate_hz)
        .or_else(|| scenario.sensor(kind).map(|s| s.rate_hz))
}

/// Reads and checks a dataset directory.
pub fn read_dataset(dir: &Path) -> Result<Dataset, DatasetError> {
    check_dir(dir)?;
    if super::atomic::is_staging(dir) {
        return Err(err(
            &dir.join(super::atomic::STAGING_FILE),
            None,
            "this directory is an imubench output still being written (or left by a killed \
             writer), not a dataset",
        ));
    }
    read_dataset_staged(dir)
}

/// `DIR/manifest.json`, checked as every reader needs it: parsed with the failing field
/// named, of this format version, its scenario validated (and made ideal for `--ideal`),
/// and `files` naming at least one sensor file inside the directory.
pub fn read_manifest(dir: &Path) -> Result<(Manifest, Scenario), DatasetError> {
    let mpath = dir.join("manifest.json");
    let text = read_small_text(&mpath, MAX_MANIFEST_BYTES)?;
    let de = &mut serde_json::Deserializer::from_str(&text);
    let manifest: Manifest = serde_path_to_error::deserialize(&mut *de).map_err(|e| {
        let line = e.inner().line();
        let field = e.path().to_string();
        err(
            &mpath,
            (line > 0).then_some(line as u64),
            format!("not a valid manifest: field `{field}`: {}", e.inner()),
        )
    })?;
    de.end().map_err(|e| {
        err(
            &mpath,
            Some(e.line() as u64),
            format!("text after the manifest's JSON object: {e}"),
        )
    })?;
    if manifest.format_version != super::manifest::FORMAT_VERSION {
        return Err(err(
            &mpath,
            None,
            format!(
                "format_version {}: this imubench reads format version {}",
                manifest.format_version,
                super::manifest::FORMAT_VERSION
            ),
        ));
    }
    let scenario = manifest
        .validated_scenario()
        .map_err(|e| err(&mpath, None, format!("scenario.{}: {}", e.field, e.message)))?;
    if manifest.files.is_empty() {
        return Err(err(&mpath, None, "`files` names no sensor file"));
    }
    for (&kind, name) in &manifest.files {
        if name.contains('/') || name.contains("..") {
            return Err(err(
                &mpath,
                None,
                format!(
                    "files.{}: {name:?} must be a file name inside the dataset",
                    kind.key()
                ),
            ));
        }
    }
    Ok((manifest, scenario))
}

/// As [`read_dataset`], also reading a staging directory: for the writer that staged it
/// (`imubench run` analyses its dataset before committing the two together).
pub fn read_dataset_staged(dir: &Path) -> Result<Dataset, DatasetError> {
    check_dir(dir)?;
    let (manifest, scenario) = read_manifest(dir)?;
    let mpath = dir.join("manifest.json");
    // The sensors' files are read side by side (each reader's in-order checks overlap the
    // other's parsing); each result depends on its file alone, and the first file's error
    // in the manifest's order is the one reported, as when they were read in turn.
    let files: Vec<(SensorKind, std::path::PathBuf)> = manifest
        .files
        .iter()
        .map(|(&kind, name)| (kind, dir.join(name)))
        .collect();
    use rayon::prelude::*;
    let read: Vec<Result<SensorData, DatasetError>> = files
        .par_iter()
        .map(|(kind, path)| {
            // Ten minutes of one steady segment make an Allan record (where the rate is known).
            let keep =
                rate_hz(&manifest, &scenario, *kind).map(|r| (ALLAN_MIN_S * r).ceil() as u64);
            let file = open_sensor_file(path)?;
            let reader = std::io::BufReader::with_capacity(1 << 20, file);
            read_sensor_keeping(reader, path, *kind, keep)
        })
        .collect();
    let mut sensors = Vec::new();
    for r in read {
        sensors.push(r?);
    }
    for ((_, path), s) in files.iter().zip(&sensors) {
        check_row_count(path, s, manifest.samples.get(&s.kind), "samples")?;
    }
    // A synthetic record's rows name the scenario's segments: a manifest whose arm was
    // edited to fewer segments (a rotating arm's `radial_axes` cut short, a smaller grid)
    // no longer describes the data, and every estimator would silently skip the rows it
    // lost.
    if manifest.import.is_none() {
        let n = scenario.arm.segments.len() as u64;
        for ((_, path), s) in files.iter().zip(&sensors) {
            if let Some(g) = s.segments.iter().find(|g| g.segment >= n) {
                return Err(err(
                    path,
                    None,
                    format!(
                        "rows of segment {} where manifest.json's scenario.arm describes {n} segments (0..={}): the manifest no longer matches the data (an edited arm, e.g. radial_axes or the grid?)",
                        g.segment,
                        n.saturating_sub(1)
                    ),
                ));
            }
        }
    }
    if manifest.import.is_none() && scenario.arm.protocol == crate::scenario::Protocol::Shake {
        for ((_, path), s) in files.iter().zip(&sensors) {
            if let Some(rate) = rate_hz(&manifest, &scenario, s.kind) {
                check_stroke_rows(path, &scenario.arm, s, rate)?;
            }
        }
    }
    if let Some(truth) = &manifest.truth {
        check_truth_columns(&mpath, &sensors)?;
        for (kind, t) in truth {
            t.check(*kind).map_err(|e| {
                err(
                    &mpath,
                    None,
                    format!("truth.{}.{}: {}", kind.key(), e.field, e.message),
                )
            })?;
        }
        for k in truth.keys() {
            if !manifest.files.contains_key(k) {
                return Err(err(
                    &mpath,
                    None,
                    format!("truth.{}: no file for this sensor in `files`", k.key()),
                ));
            }
        }
    }
    if manifest.truth.is_none() {
        for s in &mut sensors {
            assume_at_rest(s);
        }
    }
    // The hand-held calibrations, the reference's estimators and the shaker fit work on
    // the samples, not on segment statistics.
    let mut series = Vec::new();
    if keeps_series(&scenario, manifest.reference.is_some()) {
        for (&kind, name) in &manifest.files {
            series.push(super::series::read_series(&dir.join(name), kind)?);
        }
    }
    let reference = read_reference(dir, &manifest)?;
    Ok(Dataset {
        dir: dir.to_path_buf(),
        manifest,
        scenario,
        sensors,
        series,
        reference,
    })
}

/// A shaker record's rows against its manifest's strokes: each segment holds the samples
/// whose instants `round(k 1e9 / rate)` fall in its acquisition window, at the pose its
/// mounting holds. An edited `cycles`, `frequency_hz` or `duration_s` moves the segment
/// boundaries, and reordered `shake_axes` that swap a standing (z) mounting with a flat
/// one change the pose: either way the manifest no longer describes the data, which the
/// fit would read against the wrong strokes. (Swapping mountings that share a pose, such
/// as `+x` and `-x`, changes neither: the fit's checks fail on it instead.)
fn check_stroke_rows(
    path: &Path,
    arm: &crate::scenario::ArmSpec,
    sensor: &SensorData,
    rate_hz: f64,
) -> Result<(), DatasetError> {
    // The first sample at or after t_ns (the generator's clock, k from 0).
    let first_at = |t_ns: i64| -> u64 {
        let mut k = (t_ns.max(0) as f64 * rate_hz / 1e9).ceil().max(0.0) as u64;
        while k > 0 && crate::time::sample_time_ns(k - 1, rate_hz) >= t_ns {
            k -= 1;
        }
        while crate::time::sample_time_ns(k, rate_hz) < t_ns {
            k += 1;
        }
        k
    };
    let bounds = arm.boundaries_ns();
    let want = |i: usize| {
        let [a, b] = arm.segments[i].acquire_ns;
        first_at(bounds[i] + b).saturating_sub(first_at(bounds[i] + a))
    };
    // A stroke the manifest adds (a mounting appended to shake_axes) has no rows at all.
    if let Some(i) = (0..arm.segments.len())
        .find(|&i| want(i) > 0 && !sensor.segments.iter().any(|g| g.segment == i as u64))
    {
        return Err(err(
            path,
            None,
            format!(
                "no rows of segment {i}, a stroke of {} samples in manifest.json's scenario.arm: the manifest no longer matches the data (an edited arm, e.g. shake_axes?)",
                want(i)
            ),
        ));
    }
    for g in &sensor.segments {
        let i = g.segment as usize;
        let Some(seg) = arm.segments.get(i) else {
            continue;
        };
        let want = want(i);
        let (pose, rate_dps) = seg.pose_columns();
        let same = |x: f64, y: f64| (x - y).abs() <= 1e-9 * (1.0 + y.abs());
        let pose_ok = same(g.phi_deg, pose.phi_deg)
            && same(g.psi_deg, pose.psi_deg)
            && same(g.theta_deg, pose.theta_deg)
            && same(g.rate_dps, rate_dps);
        if g.count != want || !pose_ok {
            return Err(err(
                path,
                None,
                format!(
                    "segment {i} has {} rows at pose ({}, {}, {}) deg where manifest.json's scenario.arm describes a stroke of {want} samples at ({}, {}, {}) deg: the manifest no longer matches the data (an edited arm, e.g. cycles, frequency_hz, duration_s or shake_axes?)",
                    g.count,
                    g.phi_deg,
                    g.psi_deg,
                    g.theta_deg,
                    pose.phi_deg,
                    pose.psi_deg,
                    pose.theta_deg
                ),
            ));
        }
    }
    Ok(())
}

/// A file cut at a line boundary reads as a shorter record, not as an error: the
/// manifest's row count (`field`, where it states one) is what tells the two apart.
fn check_row_count(
    path: &Path,
    sensor: &SensorData,
    stated: Option<&u64>,
    field: &str,
) -> Result<(), DatasetError> {
    match stated {
        Some(&n) if n != sensor.rows => Err(err(
            path,
            None,
            format!(
                "{} rows where the manifest's {field}.{} says {n} (a truncated or replaced file?)",
                sensor.rows,
                sensor.kind.key()
            ),
        )),
        _ => Ok(()),
    }
}

/// The reference IMU's files named by the manifest's `reference`, checked as the device's
/// are (names inside the dataset, truth and pose in range).
fn read_reference(dir: &Path, manifest: &Manifest) -> Result<Option<ReferenceData>, DatasetError> {
    let Some(r) = &manifest.reference else {
        return Ok(None);
    };
    let mpath = dir.join("manifest.json");
    if r.files.is_empty() {
        return Err(err(&mpath, None, "reference.files names no sensor file"));
    }
    let mut data = ReferenceData::default();
    for (&kind, name) in &r.files {
        if name.contains('/') || name.contains("..") || manifest.files.values().any(|n| n == name) {
            return Err(err(
                &mpath,
                None,
                format!(
                    "reference.files.{}: {name:?} must be a file name inside the dataset, not the device's",
                    kind.key()
                ),
            ));
        }
        let path = dir.join(name);
        let file = open_sensor_file(&path)?;
        let reader = std::io::BufReader::with_capacity(1 << 20, file);
        // The statistics' reader checks the file as the device's files are checked (the
        // series reader below checks less); its statistics are not needed.
        let sensor = read_sensor_keeping(reader, &path, kind, None)?;
        check_row_count(&path, &sensor, r.samples.get(&kind), "reference.samples")?;
        data.series.push(super::series::read_series(&path, kind)?);
    }
    if let Some(truth) = &r.truth {
        for (kind, t) in truth {
            t.check(*kind).map_err(|e| {
                err(
                    &mpath,
                    None,
                    format!("reference.truth.{}.{}: {}", kind.key(), e.field, e.message),
                )
            })?;
            if !r.files.contains_key(kind) {
                return Err(err(
                    &mpath,
                    None,
                    format!(
                        "reference.truth.{}: no file for this sensor in `reference.files`",
                        kind.key()
                    ),
                ));
            }
        }
    }
    if let Some(pose) = &r.pose {
        pose.check().map_err(|e| {
            err(
                &mpath,
                None,
                format!("reference.pose.{}: {}", e.field, e.message),
            )
        })?;
    }
    Ok(Some(data))
}

/// The reference a recording's segments without `true_*` are benchmarked against: the
/// segment taken as at rest (as the importer declared it), so the gyroscope's ideal
/// reading is zero rate (the Earth's rotation, up to 0.0042 deg/s, is then part of its
/// bias) and the accelerometer's is 1 g along its own mean reading (gravity's direction
/// is not known from anything else, so only the magnitude's error |mean| - 1 g is
/// measured; misalignment is not observable). docs/dataset.md states it; segments with
/// recorded truth are left alone.
pub fn assume_at_rest(data: &mut SensorData) {
    for s in data.segments.iter_mut().filter(|s| !s.truth_known()) {
        s.mean_true = match data.kind {
            SensorKind::Gyroscope => Vector3::zeros(),
            SensorKind::Accelerometer => s
                .mean_meas
                .try_normalize(0.0)
                .unwrap_or_else(Vector3::zeros),
        };
        s.true_span = Vector3::zeros();
    }
}

/// A dataset with `truth` in its manifest is synthetic: every used row must carry
/// `true_*` (only a recording may leave them empty).
fn check_truth_columns(mpath: &Path, sensors: &[SensorData]) -> Result<(), DatasetError> {
    for s in sensors {
        if let Some(seg) = s.segments.iter().find(|seg| !seg.truth_known()) {
            return Err(err(
                mpath,
                None,
                format!(
                    "the manifest has `truth`, but {} segment {} has rows with empty true_*: \
                     only a recording (no `truth`) may leave them empty",
                    s.kind.file_name(),
                    seg.segment
                ),
            ));
        }
    }
    Ok(())
}

/// Reads one sensor CSV, checking the contract on every line.
pub fn read_sensor(path: &Path, kind: SensorKind) -> Result<SensorData, DatasetError> {
    let file = open_sensor_file(path)?;
    read_sensor_from(std::io::BufReader::with_capacity(1 << 20, file), path, kind)
}

/// As [`read_sensor`], from any buffered reader; `path` names the data in messages.
pub fn read_sensor_from(
    reader: impl BufRead,
    path: &Path,
    kind: SensorKind,
) -> Result<SensorData, DatasetError> {
    read_sensor_keeping(reader, path, kind, None)
}

/// As [`read_sensor_from`], also keeping the samples of the longest steady segment of at
/// least `keep_min_rows` used rows ([`SensorData::longest_static`]).
pub fn read_sensor_keeping(
    reader: impl BufRead,
    path: &Path,
    kind: SensorKind,
    keep_min_rows: Option<u64>,
) -> Result<SensorData, DatasetError> {
    read_in_blocks(reader, path, kind, keep_min_rows, BlockSizes::DEFAULT)
}

/// How the reader cuts its input: block and chunk sizes (tests make them tiny, so that
/// lines cross every boundary).
#[derive(Debug, Clone, Copy)]
struct BlockSizes {
    /// Bytes read per block (at least; a block ends after a line's end).
    block: usize,
    /// The smallest chunk worth a parallel task.
    min_chunk: usize,
}

impl BlockSizes {
    /// 2 MB blocks (memory: this buffer plus two blocks of parsed rows, about 1.1 parsed
    /// bytes per text byte, whatever the file's size); chunks of at least 128 kB (a few
    /// thousand rows: a task's cost dwarfs rayon's).
    const DEFAULT: BlockSizes = BlockSizes {
        block: 2 << 20,
        min_chunk: 128 << 10,
    };
}

/// [`read_sensor_keeping`] with the given block sizes.
fn read_in_blocks(
    reader: impl Read,
    path: &Path,
    kind: SensorKind,
    keep_min_rows: Option<u64>,
    sizes: BlockSizes,
) -> Result<SensorData, DatasetError> {
    let mut source = BlockSource::new(reader, sizes.block);
    let mut end = source.fill();
    let complete = source.complete_len(&end);
    // The header: line 1.
    let header = match memchr::memchr(b'\n', &source.buf[..complete]) {
        Some(i) => Line {
            content: &source.buf[..i],
            terminated: true,
        },
        None if complete > 0 => Line {
            content: &source.buf[..complete],
            terminated: false,
        },
        None => {
            return Err(match end {
                BlockEnd::ReadError(e) => err(path, Some(1), format!("cannot read: {e}")),
                BlockEnd::LineTooLong => err(path, Some(1), line_too_long()),
                BlockEnd::Eof | BlockEnd::More => {
                    err(path, Some(1), "empty file: expected the header")
                }
            });
        }
    };
    let header_bytes = header.content.len() + header.terminated as usize;
    let text = parse::line_text(&header, MAX_LINE_BYTES).map_err(|m| err(path, Some(1), m))?;
    if text != HEADER {
        return Err(err(
            path,
            Some(1),
            format!("wrong header: expected exactly\n  {HEADER}"),
        ));
    }
    let mut rows = RowChecker {
        path,
        lineno: 1,
        acc: match keep_min_rows {
            Some(n) => SegmentAccumulator::keeping_longest(n),
            None => SegmentAccumulator::default(),
        },
        last_t: None,
        last_seg: None,
    };
    // Block k is parsed (in parallel chunks) while block k - 1 is checked and reduced
    // in file order: the order of the reduction, and so every bit, is the file's.
    let mut parsed = ParsedBlock::default();
    let mut previous = ParsedBlock::default();
    let mut start = header_bytes;
    loop {
        let complete = source.complete_len(&end);
        let region = &source.buf[start..complete];
        let (checked, ()) = rayon::join(
            || rows.check_block(&previous),
            || parsed.parse(region, sizes.min_chunk),
        );
        checked?;
        std::mem::swap(&mut parsed, &mut previous);
        match end {
            BlockEnd::More => {
                source.consume(complete);
                start = 0;
                end = source.fill();
            }
            terminal => {
                rows.check_block(&previous)?;
                let next_line = Some(rows.lineno + 1);
                match terminal {
                    BlockEnd::ReadError(e) => {
                        return Err(err(path, next_line, format!("cannot read: {e}")));
                    }
                    BlockEnd::LineTooLong => return Err(err(path, next_line, line_too_long())),
                    BlockEnd::Eof | BlockEnd::More => break,
                }
            }
        }
    }
    if rows.acc.rows() == 0 {
        return Err(err(path, Some(2), "no data rows after the header"));
    }
    Ok(rows.acc.finish(kind))
}

fn line_too_long() -> String {
    format!("line longer than {MAX_LINE_BYTES} bytes: not a sensor row")
}

/// How a block read ended.
enum BlockEnd {
    /// More may follow.
    More,
    /// The end of the data.
    Eof,
    /// The unfinished last line is already longer than a line may be.
    LineTooLong,
    /// Reading failed after the block's bytes.
    ReadError(std::io::Error),
}

/// A reader's bytes in blocks of whole lines (the unfinished last line carried over).
struct BlockSource<R> {
    reader: R,
    /// `block + MAX_LINE_BYTES + 1` bytes: a block and the longest line carried over.
    buf: Vec<u8>,
    len: usize,
    block: usize,
}

impl<R: Read> BlockSource<R> {
    fn new(reader: R, block: usize) -> Self {
        BlockSource {
            reader,
            buf: vec![0; block + MAX_LINE_BYTES + 1],
            len: 0,
            block,
        }
    }

    /// Reads until the buffer holds a block, the data ends or reading fails. An
    /// unfinished line already longer than a line may be ends the reading
    /// ([`BlockEnd::LineTooLong`]): that line is refused whatever follows, before any
    /// failure to read past it.
    fn fill(&mut self) -> BlockEnd {
        let mut end = BlockEnd::More;
        // A block, ending after a line's end (or a full buffer: then a line too long).
        while self.len < self.block
            || (self.len < self.buf.len()
                && memchr::memrchr(b'\n', &self.buf[..self.len]).is_none())
        {
            match self.reader.read(&mut self.buf[self.len..]) {
                Ok(0) => return BlockEnd::Eof,
                Ok(n) => self.len += n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => {
                    end = BlockEnd::ReadError(e);
                    break;
                }
            }
        }
        if self.len - self.complete_len(&end) > MAX_LINE_BYTES {
            return BlockEnd::LineTooLong;
        }
        end
    }

    /// The length of the buffer's whole lines: all of it at the end of the data, else up
    /// to its last `\n`.
    fn complete_len(&self, end: &BlockEnd) -> usize {
        match end {
            BlockEnd::Eof => self.len,
            _ => memchr::memrchr(b'\n', &self.buf[..self.len]).map_or(0, |i| i + 1),
        }
    }

    /// Drops the first `n` bytes, keeping the unfinished line.
    fn consume(&mut self, n: usize) {
        self.buf.copy_within(n..self.len, 0);
        self.len -= n;
    }
}

/// A block of lines parsed in chunks.
#[derive(Default)]
struct ParsedBlock {
    chunks: Vec<parse::ParsedChunk>,
    used: usize,
}

impl ParsedBlock {
    /// Parses `region` (whole lines) in chunks cut at line ends, in parallel.
    fn parse(&mut self, region: &[u8], min_chunk: usize) {
        use rayon::prelude::*;
        let want = (rayon::current_num_threads() * 4).clamp(1, region.len() / min_chunk + 1);
        let mut slices: Vec<&[u8]> = Vec::with_capacity(want);
        let mut rest = region;
        for k in 0..want {
            if rest.is_empty() {
                break;
            }
            let target = rest.len() / (want - k);
            let cut = if k + 1 == want {
                rest.len()
            } else {
                memchr::memchr(b'\n', &rest[target..]).map_or(rest.len(), |i| target + i + 1)
            };
            slices.push(&rest[..cut]);
            rest = &rest[cut..];
        }
        if self.chunks.len() < slices.len() {
            self.chunks.resize_with(slices.len(), Default::default);
        }
        self.used = slices.len();
        self.chunks[..slices.len()]
            .par_iter_mut()
            .zip(slices.par_iter())
            .for_each(|(out, s)| parse::parse_chunk(s, MAX_LINE_BYTES, out));
    }
}

/// The checks of each row against the previous one, and the reduction, in file order.
struct RowChecker<'p> {
    path: &'p Path,
    /// Lines checked so far (the header is line 1).
    lineno: u64,
    acc: SegmentAccumulator,
    last_t: Option<i64>,
    last_seg: Option<(u64, [f64; 4])>,
}

impl RowChecker<'_> {
    fn fail(&self, message: impl Into<String>) -> DatasetError {
        err(self.path, Some(self.lineno), message)
    }

    /// The rows of a parsed block, then its first faulty line, if any.
    fn check_block(&mut self, block: &ParsedBlock) -> Result<(), DatasetError> {
        for chunk in &block.chunks[..block.used] {
            for row in &chunk.rows {
                self.lineno += 1;
                self.check_stamp(row.t_ns)?;
                self.check_segment(row.segment, row.pose)?;
                self.check_cap(row.segment, row.used)?;
                self.acc.stamp(row.t_ns);
                self.acc.push(
                    row.segment,
                    row.pose,
                    row.used,
                    row.true_xyz.into(),
                    row.meas_xyz.into(),
                );
            }
            if let Some(f) = &chunk.fault {
                self.lineno += 1;
                // The order checks that come before the fault's column, then the fault.
                if f.stage != FaultStage::BeforeStampOrder {
                    self.check_stamp(f.t_ns)?;
                }
                if f.stage == FaultStage::BeforeSegmentCap {
                    self.check_segment(f.segment, f.pose)?;
                }
                return Err(self.fail(f.message.clone()));
            }
        }
        Ok(())
    }

    #[inline]
    fn check_stamp(&mut self, t: i64) -> Result<(), DatasetError> {
        if let Some(p) = self.last_t
            && t <= p
        {
            return Err(self.fail(format!("t_ns {t} does not increase (previous {p})")));
        }
        self.last_t = Some(t);
        Ok(())
    }

    #[inline]
    fn check_segment(&mut self, seg: u64, pose: [f64; 4]) -> Result<(), DatasetError> {
        match self.last_seg {
            Some((s, _)) if seg < s => {
                return Err(self.fail(format!(
                    "segment {seg} after segment {s}: segments must not decrease"
                )));
            }
            Some((s, p)) if seg == s && p != pose => {
                return Err(self.fail(format!("the pose columns change inside segment {seg}")));
            }
            _ => {}
        }
        self.last_seg = Some((seg, pose));
        Ok(())
    }

    #[inline]
    fn check_cap(&self, seg: u64, used: bool) -> Result<(), DatasetError> {
        if used && self.acc.opens_segment(seg) && self.acc.segment_count() >= MAX_SEGMENTS {
            return Err(self.fail(format!(
                "segment {seg}: more than {MAX_SEGMENTS} segments with used rows, the most one file may hold"
            )));
        }
        Ok(())
    }
}

/// Reduces a sensor's rows, in file order, to the per-segment statistics of their used
/// rows (Welford's streaming mean and sum of squared deviations). The one reduction
/// behind both [`read_sensor_from`] and in-memory simulation
/// ([`crate::pipeline::simulate_in_memory`]), so both give the same bits for the same rows.
#[derive(Debug, Clone, Default)]
pub struct SegmentAccumulator {
    segments: Vec<SegmentStats>,
    rows: u64,
    /// Keep the used samples of the longest steady segment of at least this many used
    /// rows (for the Allan deviation); `None`: keep nothing.
    keep_min_rows: Option<u64>,
    current: Vec<[f64; 3]>,
    /// Row index of the current segment's first used row.
    current_first_row: u64,
    longest: Option<LongRecord>,
    stamps: super::stamps::StampStats,
    /// Smallest and largest true value of the current segment.
    true_range: (Vector3<f64>, Vector3<f64>),
}

/// The used samples of one long steady segment, in order.
#[derive(Debug, Clone, PartialEq)]
pub struct LongRecord {
    /// Segment index.
    pub segment: u64,
    /// Row index in the file (0-based, = sample index k) of its first used row: the
    /// drift's random walk has run for `first_row` samples when the record starts.
    pub first_row: u64,
    /// `meas_*` of its used rows.
    pub samples: Vec<[f64; 3]>,
}

impl SegmentAccumulator {
    /// An accumulator that also keeps the used samples of the longest steady segment with
    /// at least `min_rows` used rows. Memory: that segment's samples (24 bytes a row) plus
    /// the current segment's.
    pub fn keeping_longest(min_rows: u64) -> Self {
        SegmentAccumulator {
            keep_min_rows: Some(min_rows),
            ..Default::default()
        }
    }

    /// Ends the current segment: keeps its samples if it is the longest steady one so far.
    fn close_segment(&mut self) {
        let Some(min) = self.keep_min_rows else {
            return;
        };
        let samples = std::mem::take(&mut self.current);
        let Some(last) = self.segments.last() else {
            return;
        };
        let longer = self
            .longest
            .as_ref()
            .is_none_or(|l| samples.len() > l.samples.len());
        if last.is_steady() && samples.len() as u64 >= min && longer {
            self.longest = Some(LongRecord {
                segment: last.segment,
                first_row: self.current_first_row,
                samples,
            });
        }
    }

    /// Adds one row: its segment, pose columns `[phi, psi, theta, rate]`, `used` flag,
    /// `true_*` and `meas_*`. Rows must come in file order (segments non-decreasing).
    pub fn push(
        &mut self,
        segment: u64,
        pose: [f64; 4],
        used: bool,
        tr: Vector3<f64>,
        me: Vector3<f64>,
    ) {
        self.rows += 1;
        if !used {
            return;
        }
        if self.segments.last().is_none_or(|s| s.segment != segment) {
            self.close_segment();
            self.segments.push(SegmentStats {
                segment,
                phi_deg: pose[0],
                psi_deg: pose[1],
                theta_deg: pose[2],
                rate_dps: pose[3],
                count: 0,
                mean_meas: Vector3::zeros(),
                m2_meas: Vector3::zeros(),
                mean_true: Vector3::zeros(),
                true_span: Vector3::zeros(),
            });
            self.true_range = (tr, tr);
            self.current_first_row = self.rows - 1;
        }
        let Some(s) = self.segments.last_mut() else {
            return;
        };
        self.true_range = (self.true_range.0.inf(&tr), self.true_range.1.sup(&tr));
        s.true_span = self.true_range.1 - self.true_range.0;
        s.count += 1;
        let n = s.count as f64;
        let delta = me - s.mean_meas;
        s.mean_meas += delta / n;
        s.m2_meas += delta.component_mul(&(me - s.mean_meas));
        s.mean_true += (tr - s.mean_true) / n;
        if self.keep_min_rows.is_some() {
            self.current.push([me.x, me.y, me.z]);
        }
    }

    /// Adds a row's time stamp (every row, in file order).
    pub fn stamp(&mut self, t_ns: i64) {
        self.stamps.push(t_ns);
    }

    /// [`Self::stamp`] and [`Self::push`] of one simulated row.
    pub fn push_row(&mut self, row: &crate::sensor::Row) {
        self.stamp(row.t_ns);
        self.push(
            row.segment,
            [row.phi_deg, row.psi_deg, row.theta_deg, row.rate_dps],
            row.used,
            row.true_a.into(),
            row.meas.into(),
        );
    }

    /// True if a used row of `segment` would start a new segment.
    pub fn opens_segment(&self, segment: u64) -> bool {
        self.segments.last().is_none_or(|s| s.segment != segment)
    }

    /// Segments with used rows so far.
    pub fn segment_count(&self) -> usize {
        self.segments.len()
    }

    /// Rows seen so far (used or not).
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// The reduced sensor data.
    pub fn finish(mut self, kind: SensorKind) -> SensorData {
        self.close_segment();
        SensorData {
            kind,
            rows: self.rows,
            segments: self.segments,
            longest_static: self.longest,
            stamps: self.stamps,
        }
    }
}

/// Whether an analysis of this scenario needs each sensor's samples beside its segment
/// statistics: the hand-held calibrations, the reference's estimators (`has_reference`)
/// and the shaker fit work on the samples. The reader and the in-memory path both ask.
pub fn keeps_series(scenario: &crate::scenario::Scenario, has_reference: bool) -> bool {
    scenario.arm.hand_held.is_some()
        || has_reference
        || scenario.arm.protocol == crate::scenario::Protocol::Shake
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// `true_x, true_y, true_z` (fields 7..10) of a row: three finite numbers, or all three
    /// empty where the truth is unknown (an imported recording, docs/dataset.md), read as NaN.
    fn recorded_truth(
        fields: &[&str],
        path: &Path,
        lineno: u64,
    ) -> Result<Vector3<f64>, DatasetError> {
        const NAMES: [&str; 3] = ["true_x", "true_y", "true_z"];
        let cols = &fields[7..10];
        if cols.iter().all(|f| f.is_empty()) {
            return Ok(Vector3::repeat(f64::NAN));
        }
        let mut v = [0.0; 3];
        for (i, f) in cols.iter().enumerate() {
            v[i] = match f.parse::<f64>() {
                Ok(x) if x.is_finite() => x,
                Ok(_) => {
                    return Err(err(
                        path,
                        Some(lineno),
                        format!("column {}: {f:?} is not finite", NAMES[i]),
                    ));
                }
                Err(_) if f.is_empty() => {
                    return Err(err(
                        path,
                        Some(lineno),
                        format!(
                            "column {}: empty while another true_* column is not: all three or none",
                            NAMES[i]
                        ),
                    ));
                }
                Err(_) => {
                    return Err(err(
                        path,
                        Some(lineno),
                        format!("column {}: {f:?} is not a number", NAMES[i]),
                    ));
                }
            };
        }
        Ok(Vector3::from(v))
    }

    /// `raw_x, raw_y, raw_z` (fields 13..16) of a row: three integers, or all three empty
    /// where the counts are unknown (an imported recording).
    fn recorded_counts(fields: &[&str], path: &Path, lineno: u64) -> Result<(), DatasetError> {
        const NAMES: [&str; 3] = ["raw_x", "raw_y", "raw_z"];
        let cols = &fields[13..16];
        if cols.iter().all(|f| f.is_empty()) {
            return Ok(());
        }
        for (i, f) in cols.iter().enumerate() {
            if f.parse::<i64>().is_err() {
                return Err(err(
                    path,
                    Some(lineno),
                    if f.is_empty() {
                        format!(
                            "column {}: empty while another raw_* column is not: all three or none",
                            NAMES[i]
                        )
                    } else {
                        format!("column {}: {f:?} is not an integer", NAMES[i])
                    },
                ));
            }
        }
        Ok(())
    }

    /// The line-by-line reader this module had before the block reader (kept as the
    /// reference: every message, line number and value must be the same;
    /// a recording's empty `true_*`/`raw_*` as the importer's reader took them).
    fn reference_read(
        mut reader: impl BufRead,
        path: &Path,
        kind: SensorKind,
        keep_min_rows: Option<u64>,
    ) -> Result<SensorData, DatasetError> {
        let mut line = String::new();
        let mut lineno: u64 = 0;
        let mut next_line = |line: &mut String, lineno: &mut u64| -> Result<bool, DatasetError> {
            line.clear();
            *lineno += 1;
            let mut buf = Vec::new();
            let n = (&mut reader)
                .take(MAX_LINE_BYTES as u64 + 1)
                .read_until(b'\n', &mut buf)
                .map_err(|e| err(path, Some(*lineno), format!("cannot read: {e}")))?;
            if n == 0 {
                return Ok(false);
            }
            if n > MAX_LINE_BYTES {
                return Err(err(
                    path,
                    Some(*lineno),
                    format!("line longer than {MAX_LINE_BYTES} bytes: not a sensor row"),
                ));
            }
            let s = std::str::from_utf8(&buf)
                .map_err(|_| err(path, Some(*lineno), "not UTF-8 text"))?;
            line.push_str(s.trim_end_matches(['\n', '\r']));
            Ok(true)
        };
        if !next_line(&mut line, &mut lineno)? {
            return Err(err(path, Some(1), "empty file: expected the header"));
        }
        if line != HEADER {
            return Err(err(
                path,
                Some(1),
                format!("wrong header: expected exactly\n  {HEADER}"),
            ));
        }
        let names: Vec<&str> = HEADER.split(',').collect();
        let mut acc = match keep_min_rows {
            Some(n) => SegmentAccumulator::keeping_longest(n),
            None => SegmentAccumulator::default(),
        };
        let mut last_t: Option<i64> = None;
        let mut last_seg: Option<(u64, [f64; 4])> = None;
        while next_line(&mut line, &mut lineno)? {
            if line.is_empty() {
                return Err(err(path, Some(lineno), "empty line"));
            }
            let fields: Vec<&str> = line.split(',').collect();
            if fields.len() != names.len() {
                return Err(err(
                    path,
                    Some(lineno),
                    format!("{} fields, expected {}", fields.len(), names.len()),
                ));
            }
            let int = |i: usize| -> Result<i64, DatasetError> {
                fields[i].parse::<i64>().map_err(|_| {
                    err(
                        path,
                        Some(lineno),
                        format!("column {}: {:?} is not an integer", names[i], fields[i]),
                    )
                })
            };
            let num = |i: usize| -> Result<f64, DatasetError> {
                let v = fields[i].parse::<f64>().map_err(|_| {
                    err(
                        path,
                        Some(lineno),
                        format!("column {}: {:?} is not a number", names[i], fields[i]),
                    )
                })?;
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(err(
                        path,
                        Some(lineno),
                        format!("column {}: {:?} is not finite", names[i], fields[i]),
                    ))
                }
            };
            let t = int(0)?;
            if let Some(p) = last_t
                && t <= p
            {
                return Err(err(
                    path,
                    Some(lineno),
                    format!("t_ns {t} does not increase (previous {p})"),
                ));
            }
            last_t = Some(t);
            let seg = int(1)?;
            if seg < 0 {
                return Err(err(
                    path,
                    Some(lineno),
                    format!("column segment: {seg} is negative"),
                ));
            }
            let seg = seg as u64;
            let pose = [num(2)?, num(3)?, num(4)?, num(5)?];
            match last_seg {
                Some((s, _)) if seg < s => {
                    return Err(err(
                        path,
                        Some(lineno),
                        format!("segment {seg} after segment {s}: segments must not decrease"),
                    ));
                }
                Some((s, p)) if seg == s && p != pose => {
                    return Err(err(
                        path,
                        Some(lineno),
                        format!("the pose columns change inside segment {seg}"),
                    ));
                }
                _ => {}
            }
            last_seg = Some((seg, pose));
            let used = match fields[6] {
                "1" => true,
                "0" => false,
                other => {
                    return Err(err(
                        path,
                        Some(lineno),
                        format!("column used: {other:?} must be 0 or 1"),
                    ));
                }
            };
            let tr = recorded_truth(&fields, path, lineno)?;
            let me = Vector3::new(num(10)?, num(11)?, num(12)?);
            recorded_counts(&fields, path, lineno)?;
            if used && acc.opens_segment(seg) && acc.segment_count() >= MAX_SEGMENTS {
                return Err(err(
                    path,
                    Some(lineno),
                    format!(
                        "segment {seg}: more than {MAX_SEGMENTS} segments with used rows, the most one file may hold"
                    ),
                ));
            }
            acc.stamp(t);
            acc.push(seg, pose, used, tr, me);
        }
        if acc.rows() == 0 {
            return Err(err(path, Some(2), "no data rows after the header"));
        }
        Ok(acc.finish(kind))
    }

    /// A small valid sensor file: `segments` segments of `rows` rows, some unused, the
    /// values formatted as the writer formats them (ryu).
    fn file(segments: u64, rows: u64, seed: u64) -> Vec<u8> {
        let mut out = format!("{HEADER}\n");
        let mut x = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut b = ryu::Buffer::new();
        let mut t = 0i64;
        for s in 0..segments {
            let pose = [10.0 * s as f64, -30.0, 0.5 * s as f64, 0.0];
            let tr = [next(), 0.25, 1.0];
            for r in 0..rows {
                t += 5_000_000;
                out.push_str(&format!("{t},{s}"));
                for v in pose {
                    out.push(',');
                    out.push_str(b.format(v));
                }
                out.push_str(if r == 0 { ",0" } else { ",1" });
                for v in tr {
                    out.push(',');
                    out.push_str(b.format(v));
                }
                for k in 0..3 {
                    let v = if k == 2 {
                        (next() * 4096.0).round() / 4096.0
                    } else {
                        next() * 1e-3
                    };
                    out.push(',');
                    out.push_str(b.format(v));
                }
                out.push_str(&format!(",{},-3,{}\n", r % 7, s));
            }
        }
        out.into_bytes()
    }

    /// A reader that fails after `ok` bytes.
    struct FailingAfter<'a> {
        data: &'a [u8],
        ok: usize,
    }

    impl Read for FailingAfter<'_> {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            if self.ok == 0 {
                return Err(std::io::Error::other("device failed"));
            }
            let n = buf.len().min(self.ok).min(self.data.len());
            if n == 0 {
                return Ok(0);
            }
            buf[..n].copy_from_slice(&self.data[..n]);
            self.data = &self.data[n..];
            self.ok -= n;
            Ok(n)
        }
    }

    fn outcome(r: Result<SensorData, DatasetError>) -> String {
        match r {
            Ok(d) => format!("{d:?}"),
            Err(e) => format!("error: {e}"),
        }
    }

    /// The reference's and the block reader's outcomes on `data`.
    fn both(
        data: &[u8],
        fail_after: Option<usize>,
        sizes: BlockSizes,
        keep: Option<u64>,
    ) -> (String, String) {
        let path = Path::new("accel.csv");
        let kind = SensorKind::Accelerometer;
        let ok = fail_after.unwrap_or(usize::MAX);
        let old = reference_read(
            std::io::BufReader::with_capacity(64, FailingAfter { data, ok }),
            path,
            kind,
            keep,
        );
        let new = read_in_blocks(FailingAfter { data, ok }, path, kind, keep, sizes);
        (outcome(old), outcome(new))
    }

    const TINY: BlockSizes = BlockSizes {
        block: 97,
        min_chunk: 31,
    };

    #[test]
    fn good_files_read_as_before_whatever_the_block_size() {
        for (segments, rows) in [(1, 1), (3, 40), (20, 200)] {
            let data = file(segments, rows, segments);
            let mid = BlockSizes {
                block: 1000,
                min_chunk: 100,
            };
            for sizes in [TINY, mid, BlockSizes::DEFAULT] {
                for keep in [None, Some(5)] {
                    let (old, new) = both(&data, None, sizes, keep);
                    assert!(old.starts_with("SensorData"), "{old}");
                    assert_eq!(old, new, "{sizes:?}");
                }
            }
        }
        // Windows line ends, a last line without its end, plus signs, long digits.
        let text = String::from_utf8(file(2, 30, 9)).unwrap();
        let variants = [
            text.replace('\n', "\r\n"),
            text.trim_end().to_string(),
            text.replace(",-3,", ",+3,")
                .replace(",0.25,", ",+0.25000000000000000000000,"),
        ];
        for v in variants {
            let (old, new) = both(v.as_bytes(), None, TINY, Some(3));
            assert!(old.starts_with("SensorData"), "{old}");
            assert_eq!(old, new);
        }
    }

    #[test]
    fn the_same_result_for_one_and_two_threads() {
        let data = file(40, 3000, 4); // about 12 MB: several blocks, many chunks
        let read = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| {
                    outcome(read_sensor_keeping(
                        &data[..],
                        Path::new("a.csv"),
                        SensorKind::Gyroscope,
                        Some(100),
                    ))
                })
        };
        let one = read(1);
        assert!(one.starts_with("SensorData"), "{one}");
        assert_eq!(one, read(2));
        assert_eq!(one, read(3));
    }

    #[test]
    fn edge_files_fail_as_before() {
        let header = format!("{HEADER}\n");
        let cases: Vec<Vec<u8>> = vec![
            vec![],
            b"\n".to_vec(),
            header.clone().into_bytes(),
            header.trim_end().as_bytes().to_vec(),
            format!("{header}\n").into_bytes(),
            format!("{header}\r\r\n").into_bytes(),
            format!("{header}{}\n", "1".repeat(MAX_LINE_BYTES)).into_bytes(),
            format!("{header}{}", "1".repeat(MAX_LINE_BYTES + 1)).into_bytes(),
            format!("{header}{}", "1".repeat(MAX_LINE_BYTES)).into_bytes(),
            [header.as_bytes(), b"1,0,\xff\n"].concat(),
            [b"t_ns\xfe".as_slice(), b"\n"].concat(),
            vec![b'x'; 3 * MAX_LINE_BYTES],
        ];
        for data in cases {
            for sizes in [TINY, BlockSizes::DEFAULT] {
                let (old, new) = both(&data, None, sizes, None);
                assert!(old.starts_with("error"), "{old}");
                assert_eq!(old, new);
            }
        }
    }

    /// Bytes that make (or break) rows: separators, line ends, signs, digits, letters.
    const MUTATIONS: &[u8] = b",\n\r-+.eE0159x \xff";

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(3000))]

        /// A good file with a few bytes replaced, inserted or deleted, or cut short, or
        /// failing to read part-way: the same data or the same error (file, line,
        /// message) as the reference reader, at any block size.
        #[test]
        fn broken_files_fail_as_before(
            seed in 0u64..1000,
            edits in prop::collection::vec(
                (any::<prop::sample::Index>(), 0usize..3, prop::sample::select(MUTATIONS)),
                1..4,
            ),
            cut in prop::option::of(any::<prop::sample::Index>()),
            fail in prop::option::of(any::<prop::sample::Index>()),
            block in 60usize..400,
            min_chunk in 1usize..200,
        ) {
            let mut data = file(4, 12, seed);
            for (at, op, byte) in edits {
                let i = at.index(data.len());
                match op {
                    0 => data[i] = byte,
                    1 => data.insert(i, byte),
                    _ => {
                        data.remove(i);
                    }
                }
            }
            if let Some(c) = cut {
                data.truncate(c.index(data.len() + 1));
            }
            let fail_after = fail.map(|f| f.index(data.len() + 1));
            let sizes = BlockSizes { block, min_chunk };
            let (old, new) = both(&data, fail_after, sizes, Some(4));
            prop_assert_eq!(old, new);
        }
    }
}
