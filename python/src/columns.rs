//! One sensor's rows as columns: what numpy is handed, and what [`Columns::for_each_row`]
//! turns back into the library's [`Row`]s to write the CSV file.

use anyhow::Context;
use imubench::dataset::csv::HEADER;
use imubench::dataset::read::{self, SegmentAccumulator};
use imubench::generate;
use imubench::scenario::{Scenario, SensorKind};
use imubench::sensor::{Row, SensorTruth};
use std::io::BufRead;
use std::path::Path;

/// A sensor's rows, column by column; vectors flattened row-major (x, y, z per row).
#[derive(Debug, Clone)]
pub struct Columns {
    pub kind: SensorKind,
    pub t_ns: Vec<i64>,
    pub used: Vec<bool>,
    pub true_a: Vec<f64>,
    pub meas: Vec<f64>,
    pub raw: Vec<i64>,
    /// `(segment, first row, [phi_deg, psi_deg, theta_deg, rate_dps])` per run of one
    /// segment: the segment and pose columns are constant inside a run (the reader
    /// checks it), so they are kept once per run, not per row.
    pub poses: Vec<(u64, usize, [f64; 4])>,
}

impl Columns {
    fn with_capacity(kind: SensorKind, n: usize) -> Columns {
        Columns {
            kind,
            t_ns: Vec::with_capacity(n),
            used: Vec::with_capacity(n),
            true_a: Vec::with_capacity(3 * n),
            meas: Vec::with_capacity(3 * n),
            raw: Vec::with_capacity(3 * n),
            poses: Vec::new(),
        }
    }

    fn push(&mut self, row: &Row) {
        let pose = [row.phi_deg, row.psi_deg, row.theta_deg, row.rate_dps];
        if self.poses.last().is_none_or(|p| p.0 != row.segment) {
            self.poses.push((row.segment, self.t_ns.len(), pose));
        }
        self.t_ns.push(row.t_ns);
        self.used.push(row.used);
        self.true_a.extend_from_slice(&row.true_a);
        self.meas.extend_from_slice(&row.meas);
        self.raw.extend_from_slice(&row.raw);
    }

    /// The rows `first..end` of each run with its segment and pose.
    fn runs(&self) -> impl Iterator<Item = (std::ops::Range<usize>, u64, &[f64; 4])> {
        let n = self.t_ns.len();
        self.poses
            .iter()
            .enumerate()
            .map(move |(i, (seg, first, pose))| {
                let end = self.poses.get(i + 1).map_or(n, |p| p.1);
                (*first..end, *seg, pose)
            })
    }

    /// The segment column, one value per row.
    /// The time stamps and measured values alone, for the hand-held calibrations.
    pub fn series(&self) -> imubench::dataset::series::Series {
        let mut out = imubench::dataset::series::Series::new(self.kind);
        for (k, &t) in self.t_ns.iter().enumerate() {
            out.push(t, [self.meas[3 * k], self.meas[3 * k + 1], self.meas[3 * k + 2]]);
        }
        out
    }

    pub fn segment_rows(&self) -> Vec<u64> {
        let mut out = Vec::with_capacity(self.t_ns.len());
        for (rows, seg, _) in self.runs() {
            out.extend(std::iter::repeat_n(seg, rows.len()));
        }
        out
    }

    /// The pose columns, one row of four per sample, flattened.
    pub fn pose_rows(&self) -> Vec<f64> {
        let mut out = Vec::with_capacity(4 * self.t_ns.len());
        for (rows, _, pose) in self.runs() {
            for _ in rows {
                out.extend_from_slice(pose);
            }
        }
        out
    }

    /// Calls `f` with each row, in order, rebuilt from the columns.
    pub fn for_each_row<E>(&self, mut f: impl FnMut(&Row) -> Result<(), E>) -> Result<(), E> {
        for (rows, segment, pose) in self.runs() {
            for r in rows {
                let v3f = |v: &[f64]| [v[3 * r], v[3 * r + 1], v[3 * r + 2]];
                f(&Row {
                    t_ns: self.t_ns[r],
                    segment,
                    phi_deg: pose[0],
                    psi_deg: pose[1],
                    theta_deg: pose[2],
                    rate_dps: pose[3],
                    used: self.used[r],
                    true_a: v3f(&self.true_a),
                    meas: v3f(&self.meas),
                    raw: [self.raw[3 * r], self.raw[3 * r + 1], self.raw[3 * r + 2]],
                })?;
            }
        }
        Ok(())
    }
}

/// Simulates one sensor into its columns.
pub fn simulate(scn: &Scenario, kind: SensorKind, truth: &SensorTruth) -> Columns {
    let expected = scn.sensor(kind).map_or(0, |s| {
        (scn.arm.duration_ns() as f64 * 1e-9 * s.rate_hz).ceil() as usize + 1
    });
    let mut cols = Columns::with_capacity(kind, expected);
    generate::simulate::<std::convert::Infallible>(scn, kind, truth, |row| {
        cols.push(row);
        Ok(())
    })
    .unwrap_or_else(|never| match never {});
    cols
}

impl Columns {
    /// The per-segment statistics the estimators read, as [`read::read_dataset`] and
    /// [`imubench::pipeline::simulate_in_memory`] make them (the same accumulator fed the
    /// same rows in the same order, so the same bits), keeping the Allan record where
    /// the rate is known.
    pub fn statistics(&self, rate_hz: Option<f64>) -> read::SensorData {
        let mut acc = match rate_hz {
            Some(r) => SegmentAccumulator::keeping_longest((read::ALLAN_MIN_S * r).ceil() as u64),
            None => SegmentAccumulator::default(),
        };
        self.for_each_row::<std::convert::Infallible>(|row| {
            acc.push_row(row);
            Ok(())
        })
        .unwrap_or_else(|never| match never {});
        acc.finish(self.kind)
    }
}

/// Reads the columns of a sensor file that [`read::read_dataset`] has already checked
/// line by line (so a field that does not parse here is still reported, never assumed).
pub fn read(path: &Path, kind: SensorKind) -> anyhow::Result<Columns> {
    // `accel.csv.zst` (`--compress zstd`) is decompressed as it is read, as the CLI does.
    let file = read::open_sensor_file(path)?;
    let mut lines = std::io::BufReader::with_capacity(1 << 20, file).lines();
    let bad = |lineno: usize, what: &str| format!("{}:{lineno}: {what}", path.display());
    let header = lines
        .next()
        .transpose()
        .with_context(|| bad(1, "cannot read"))?;
    if header.as_deref() != Some(HEADER) {
        anyhow::bail!(bad(1, "wrong header"));
    }
    let mut cols = Columns::with_capacity(kind, 0);
    for (i, line) in lines.enumerate() {
        let lineno = i + 2;
        let line = line.with_context(|| bad(lineno, "cannot read"))?;
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 16 {
            anyhow::bail!(bad(lineno, "not 16 fields"));
        }
        let int = |j: usize| -> anyhow::Result<i64> {
            f[j].parse()
                .with_context(|| bad(lineno, &format!("field {j} is not an integer")))
        };
        let num = |j: usize| -> anyhow::Result<f64> {
            f[j].parse()
                .with_context(|| bad(lineno, &format!("field {j} is not a number")))
        };
        cols.push(&Row {
            t_ns: int(0)?,
            segment: int(1)? as u64,
            phi_deg: num(2)?,
            psi_deg: num(3)?,
            theta_deg: num(4)?,
            rate_dps: num(5)?,
            used: f[6] == "1",
            // A recording (`imubench import`) leaves `true_*` and `raw_*` empty, all three
            // or none (the reader above has checked it): unknown truth is NaN, as the CLI's
            // reader takes it; unknown counts are 0 (docs/dataset.md).
            true_a: if f[7..10].iter().all(|v| v.is_empty()) {
                [f64::NAN; 3]
            } else {
                [num(7)?, num(8)?, num(9)?]
            },
            meas: [num(10)?, num(11)?, num(12)?],
            raw: if f[13..16].iter().all(|v| v.is_empty()) {
                [0; 3]
            } else {
                [int(13)?, int(14)?, int(15)?]
            },
        });
    }
    Ok(cols)
}
