//! The dataset contract other tools read: `manifest.json`, `accel.csv` / `gyro.csv`
//! (header, one row per sample, round-trip floats) and, on request, the EuRoC file.
//! Writing goes through a staging directory renamed into place when complete.

pub mod atomic;
pub mod csv;
pub mod euroc;
pub mod manifest;
pub mod read;

use crate::generate;
use crate::scenario::{Loaded, SensorKind};
use crate::sensor::SensorTruth;
use atomic::{DestinationError, StagedDir};
use manifest::{FORMAT_VERSION, Manifest};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

/// What a written dataset holds.
#[derive(Debug, Clone)]
pub struct Written {
    /// The manifest as written.
    pub manifest: Manifest,
    /// Sensor -> (rows, segments).
    pub rows: BTreeMap<SensorKind, (u64, usize)>,
}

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

/// How often [`write_into_with_progress`] reports: every this many rows.
pub const PROGRESS_EVERY: u64 = 1 << 14;

/// Simulates every sensor of a scenario into `dir` (which must exist and be empty):
/// the CSV files first, the manifest last.
pub fn write_into(loaded: &Loaded, dir: &Path) -> Result<Written, DestinationError> {
    write_into_with_progress(loaded, dir, &|_, _| {})
}

/// Writes one sensor's CSV file; returns its rows. `done` counts rows over all sensors.
fn write_sensor(
    loaded: &Loaded,
    kind: SensorKind,
    truth: &SensorTruth,
    path: &Path,
    done: &AtomicU64,
    progress: &(dyn Fn(SensorKind, u64) + Sync),
) -> Result<u64, DestinationError> {
    /// Rows are formatted straight into one buffer, written out when it holds this much
    /// (no per-row copy through a line and a `BufWriter`).
    const WRITE_AT: usize = 1 << 20;
    let mut file = std::fs::File::create(path).map_err(write_err(path))?;
    let mut buf = Vec::with_capacity(WRITE_AT + 512);
    buf.extend_from_slice(csv::HEADER.as_bytes());
    buf.push(b'\n');
    let mut formatter = csv::RowWriter::default();
    let mut mine: u64 = 0;
    let n = generate::simulate(&loaded.scenario, kind, truth, |row| {
        formatter.push(&mut buf, row);
        mine += 1;
        if mine.is_multiple_of(PROGRESS_EVERY) {
            progress(
                kind,
                done.fetch_add(PROGRESS_EVERY, Ordering::Relaxed) + PROGRESS_EVERY,
            );
        }
        if buf.len() >= WRITE_AT {
            file.write_all(&buf)?;
            buf.clear();
        }
        Ok(())
    })
    .and_then(|n| file.write_all(&buf).map(|_| n))
    .map_err(write_err(path))?;
    progress(
        kind,
        done.fetch_add(mine % PROGRESS_EVERY, Ordering::Relaxed) + mine % PROGRESS_EVERY,
    );
    Ok(n)
}

/// [`write_into`], calling `progress(sensor, rows written so far over all sensors)` every
/// [`PROGRESS_EVERY`] rows and after each sensor. The sensors' files are written in
/// parallel (each from its own streams, so the bytes do not depend on the threads).
pub fn write_into_with_progress(
    loaded: &Loaded,
    dir: &Path,
    progress: &(dyn Fn(SensorKind, u64) + Sync),
) -> Result<Written, DestinationError> {
    let scn = &loaded.scenario;
    let done = AtomicU64::new(0);
    let (mut manifest, truths) = manifest_of(loaded);
    let counts: Vec<Result<(SensorKind, u64), DestinationError>> = truths
        .par_iter()
        .map(|(kind, truth)| {
            let n = write_sensor(
                loaded,
                *kind,
                truth,
                &dir.join(kind.file_name()),
                &done,
                progress,
            )?;
            Ok((*kind, n))
        })
        .collect();
    let mut rows = BTreeMap::new();
    for c in counts {
        let (kind, n) = c?;
        manifest.samples.insert(kind, n);
        rows.insert(kind, (n, scn.arm.segments.len()));
    }
    if scn.euroc {
        euroc::write(dir, scn.gravity_mps2)?;
    }
    let path = dir.join("manifest.json");
    let mut text = serde_json::to_string_pretty(&manifest).expect("a manifest always serialises");
    text.push('\n');
    std::fs::write(&path, text).map_err(write_err(&path))?;
    Ok(Written { manifest, rows })
}

/// Simulates every sensor of a scenario in memory and reduces each to what
/// [`read::read_dataset`] would make of the files [`write_into`] writes: the same
/// manifest (with `samples` filled in) and the same per-segment statistics, bit for bit
/// (the files hold round-trip floats and both paths use [`read::SegmentAccumulator`]),
/// without touching the disk. `dir` of the result is empty. Used by `imubench sweep`.
pub fn simulate_in_memory(loaded: &Loaded) -> read::Dataset {
    let scn = &loaded.scenario;
    let (mut manifest, truths) = manifest_of(loaded);
    let mut sensors = Vec::new();
    for (kind, truth) in &truths {
        // The same long record the reader keeps (Allan deviation, dead reckoning).
        let mut acc = read::SegmentAccumulator::keeping_longest(
            (read::ALLAN_MIN_S * truth.rate_hz).ceil() as u64,
        );
        let n = generate::simulate::<std::convert::Infallible>(scn, *kind, truth, |row| {
            acc.push(
                row.segment,
                [row.phi_deg, row.psi_deg, row.theta_deg, row.rate_dps],
                row.used,
                row.true_a.into(),
                row.meas.into(),
            );
            Ok(())
        })
        .unwrap_or_else(|never| match never {});
        manifest.samples.insert(*kind, n);
        sensors.push(acc.finish(*kind));
    }
    read::Dataset {
        dir: std::path::PathBuf::new(),
        manifest,
        scenario: scn.clone(),
        sensors,
    }
}

/// Writes a whole dataset to `dest` atomically (staged, then renamed).
pub fn write_dataset(loaded: &Loaded, dest: &Path) -> Result<Written, DestinationError> {
    write_dataset_with_progress(loaded, dest, &|_, _| {})
}

/// [`write_dataset`] with a progress callback as in [`write_into_with_progress`].
pub fn write_dataset_with_progress(
    loaded: &Loaded,
    dest: &Path,
    progress: &(dyn Fn(SensorKind, u64) + Sync),
) -> Result<Written, DestinationError> {
    let staged = StagedDir::new(dest)?;
    let written = write_into_with_progress(loaded, staged.path(), progress)?;
    staged.commit()?;
    Ok(written)
}
