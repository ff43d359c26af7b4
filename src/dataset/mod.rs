//! The dataset contract other tools read: `manifest.json`, `accel.csv` / `gyro.csv`
//! (header, one row per sample, round-trip floats) and, on request, the EuRoC file and the
//! ROS 2 bag (`imu.mcap`).
//! This module writes the samples it is handed ([`SensorFileWriter`], [`write_manifest`])
//! and never runs the simulator: [`crate::pipeline`] wires the two together, through a
//! staging directory renamed into place when complete.

pub mod atomic;
pub mod cdr;
pub mod csv;
pub mod euroc;
pub mod manifest;
pub mod mcap;
pub mod read;
pub mod series;
pub mod stamps;

use crate::scenario::{Loaded, SensorKind};
use crate::sensor::{Row, SensorTruth};
use atomic::DestinationError;
use manifest::{FORMAT_VERSION, Manifest};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

/// Builds the manifest of a scenario (before its files are counted).
pub fn manifest_of(loaded: &Loaded) -> (Manifest, BTreeMap<SensorKind, SensorTruth>) {
    let scn = &loaded.scenario;
    let truths: BTreeMap<SensorKind, SensorTruth> = scn
        .sensors()
        .map(|s| (s.kind, SensorTruth::resolve(s, scn.seed)))
        .collect();
    let mut resolved = loaded.resolved.clone();
    // A sweep trial runs the resolved scenario under its own seed.
    resolved.scenario.seed = scn.seed;
    let manifest = Manifest {
        format_version: FORMAT_VERSION,
        imubench_version: env!("CARGO_PKG_VERSION").to_string(),
        scenario: resolved,
        seed: scn.seed,
        ideal: scn.ideal,
        files: truths
            .keys()
            .map(|k| (*k, k.file_name().to_string()))
            .collect(),
        samples: BTreeMap::new(),
        truth: Some(truths.clone()),
    };
    (manifest, truths)
}

fn write_err(path: &Path) -> impl Fn(std::io::Error) -> DestinationError + '_ {
    move |source| DestinationError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes one sensor's CSV file from the rows it is handed, in order: the header first,
/// then one line per [`SensorFileWriter::push`].
pub struct SensorFileWriter {
    path: std::path::PathBuf,
    file: std::fs::File,
    buf: Vec<u8>,
    formatter: csv::RowWriter,
    rows: u64,
}

impl SensorFileWriter {
    /// Rows are formatted straight into one buffer, written out when it holds this much
    /// (no per-row copy through a line and a `BufWriter`).
    const WRITE_AT: usize = 1 << 20;

    /// Creates (or truncates) the file at `path`.
    pub fn create(path: &Path) -> Result<Self, DestinationError> {
        let file = std::fs::File::create(path).map_err(write_err(path))?;
        let mut buf = Vec::with_capacity(Self::WRITE_AT + 512);
        buf.extend_from_slice(csv::HEADER.as_bytes());
        buf.push(b'\n');
        Ok(SensorFileWriter {
            path: path.to_path_buf(),
            file,
            buf,
            formatter: csv::RowWriter::default(),
            rows: 0,
        })
    }

    /// Appends one row.
    pub fn push(&mut self, row: &Row) -> Result<(), DestinationError> {
        self.formatter.push(&mut self.buf, row);
        self.rows += 1;
        if self.buf.len() >= Self::WRITE_AT {
            self.file
                .write_all(&self.buf)
                .map_err(write_err(&self.path))?;
            self.buf.clear();
        }
        Ok(())
    }

    /// Rows pushed so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Writes out what is buffered; returns the number of rows.
    pub fn finish(mut self) -> Result<u64, DestinationError> {
        self.file
            .write_all(&self.buf)
            .map_err(write_err(&self.path))?;
        Ok(self.rows)
    }
}

/// Writes `manifest.json` into `dir` (last, once the sensor files are complete).
pub fn write_manifest(dir: &Path, manifest: &Manifest) -> Result<(), DestinationError> {
    let path = dir.join("manifest.json");
    let mut text = serde_json::to_string_pretty(manifest).expect("a manifest always serialises");
    text.push('\n');
    std::fs::write(&path, text).map_err(write_err(&path))
}
