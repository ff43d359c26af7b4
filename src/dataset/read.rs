//! Reading a dataset back (synthetic or recorded), streaming: each sensor file is reduced
//! to per-segment statistics of its used rows while it is checked line by line.

use super::csv::HEADER;
use super::manifest::Manifest;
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
        self.true_span.amax() <= 1e-9 * (1.0 + self.mean_true.amax())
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
    /// (the hand-held protocols, for `estimate::hand`); empty otherwise.
    pub series: Vec<super::series::Series>,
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

/// As [`read_dataset`], also reading a staging directory: for the writer that staged it
/// (`imubench run` analyses its dataset before committing the two together).
pub fn read_dataset_staged(dir: &Path) -> Result<Dataset, DatasetError> {
    check_dir(dir)?;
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
    let mut sensors = Vec::new();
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
        // Ten minutes of one steady segment make an Allan record (where the rate is known).
        let keep = rate_hz(&manifest, &scenario, kind).map(|r| (ALLAN_MIN_S * r).ceil() as u64);
        let path = dir.join(name);
        let file = open_regular(&path)?;
        let reader = std::io::BufReader::with_capacity(1 << 20, file);
        sensors.push(read_sensor_keeping(reader, &path, kind, keep)?);
    }
    if let Some(truth) = &manifest.truth {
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
    // The hand-held calibrations work on the samples, not on segment statistics.
    let mut series = Vec::new();
    if scenario.arm.hand_held.is_some() {
        for (&kind, name) in &manifest.files {
            series.push(super::series::read_series(&dir.join(name), kind)?);
        }
    }
    Ok(Dataset {
        dir: dir.to_path_buf(),
        manifest,
        scenario,
        sensors,
        series,
    })
}

/// Reads one sensor CSV, checking the contract on every line.
pub fn read_sensor(path: &Path, kind: SensorKind) -> Result<SensorData, DatasetError> {
    let file = open_regular(path)?;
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
        let s =
            std::str::from_utf8(&buf).map_err(|_| err(path, Some(*lineno), "not UTF-8 text"))?;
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
                    format!("column {}: {v} is not finite", names[i]),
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
        let tr = Vector3::new(num(7)?, num(8)?, num(9)?);
        let me = Vector3::new(num(10)?, num(11)?, num(12)?);
        for i in 13..16 {
            int(i)?;
        }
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
