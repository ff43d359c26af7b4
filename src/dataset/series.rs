//! A sensor file as a time series: every row's time stamp and measured value, for the
//! estimators that need the samples themselves rather than per-segment statistics
//! (static-interval detection and the hand-held calibrations of `imubench calibrate`).
//!
//! It reads only what a recording is sure to have: `t_ns` (column 1) and `meas_*`
//! (columns 11-13), in the sensor's unit (g or deg/s); the other columns are not parsed,
//! so an imported recording may leave `true_*` and `raw_*` empty. The header must be
//! [`super::csv::HEADER`]; every row must have its 16 fields, a strictly increasing
//! integer `t_ns` and finite `meas_*`.

use super::csv::HEADER;
use super::read::{DatasetError, MAX_LINE_BYTES, open_sensor_file};
use crate::scenario::SensorKind;
use std::io::{BufRead, Read};
use std::path::Path;

/// The most rows one series holds: 20 million (about 55 hours at 100 Hz, 640 MB).
pub const MAX_SERIES_ROWS: usize = 20_000_000;

/// One sensor's samples in file order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Series {
    /// Which sensor.
    pub kind: Option<SensorKind>,
    /// Time stamps, ns, strictly increasing.
    pub t_ns: Vec<i64>,
    /// Measured values, in the sensor's unit.
    pub meas: Vec<[f64; 3]>,
}

impl Series {
    /// An empty series of sensor `kind`.
    pub fn new(kind: SensorKind) -> Series {
        Series {
            kind: Some(kind),
            ..Series::default()
        }
    }

    /// Appends one sample.
    pub fn push(&mut self, t_ns: i64, meas: [f64; 3]) {
        self.t_ns.push(t_ns);
        self.meas.push(meas);
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t_ns.len()
    }

    /// True if there is no sample.
    pub fn is_empty(&self) -> bool {
        self.t_ns.is_empty()
    }

    /// The mean sample rate, Hz, from the first and last stamps (None below two samples).
    pub fn rate_hz(&self) -> Option<f64> {
        let n = self.len();
        if n < 2 {
            return None;
        }
        let span = (self.t_ns[n - 1] - self.t_ns[0]) as f64 * 1e-9;
        (span > 0.0).then(|| (n - 1) as f64 / span)
    }
}

fn err(path: &Path, line: Option<u64>, message: impl Into<String>) -> DatasetError {
    DatasetError {
        path: path.to_path_buf(),
        line,
        message: message.into(),
    }
}

/// Reads a sensor CSV's time stamps and measured values.
///
/// # Errors
/// The file and line of the first problem: not a regular file, wrong header, a row with
/// the wrong number of fields, a `t_ns` that is no integer or does not increase, a
/// `meas_*` that is no finite number, no row at all, more than [`MAX_SERIES_ROWS`].
pub fn read_series(path: &Path, kind: SensorKind) -> Result<Series, DatasetError> {
    // `accel.csv.zst` is decompressed as it is read, as the statistics' reader does.
    let file = open_sensor_file(path)?;
    read_series_from(std::io::BufReader::with_capacity(1 << 20, file), path, kind)
}

/// As [`read_series`], from any buffered reader; `path` names the data in messages.
pub fn read_series_from(
    mut reader: impl BufRead,
    path: &Path,
    kind: SensorKind,
) -> Result<Series, DatasetError> {
    let columns = HEADER.split(',').count();
    let mut out = Series::new(kind);
    let mut buf = Vec::new();
    let mut lineno: u64 = 0;
    loop {
        buf.clear();
        lineno += 1;
        let n = (&mut reader)
            .take(MAX_LINE_BYTES as u64 + 1)
            .read_until(b'\n', &mut buf)
            .map_err(|e| err(path, Some(lineno), format!("cannot read: {e}")))?;
        if n == 0 {
            break;
        }
        if n > MAX_LINE_BYTES {
            return Err(err(
                path,
                Some(lineno),
                format!("line longer than {MAX_LINE_BYTES} bytes: not a sensor row"),
            ));
        }
        let line = std::str::from_utf8(&buf)
            .map_err(|_| err(path, Some(lineno), "not UTF-8 text"))?
            .trim_end_matches(['\n', '\r']);
        if lineno == 1 {
            if line != HEADER {
                return Err(err(
                    path,
                    Some(1),
                    format!("wrong header: expected exactly\n  {HEADER}"),
                ));
            }
            continue;
        }
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != columns {
            return Err(err(
                path,
                Some(lineno),
                format!("{} fields, expected {columns}", fields.len()),
            ));
        }
        let t: i64 = fields[0].parse().map_err(|_| {
            err(
                path,
                Some(lineno),
                format!("column t_ns: {:?} is not an integer", fields[0]),
            )
        })?;
        if let Some(&p) = out.t_ns.last()
            && t <= p
        {
            return Err(err(
                path,
                Some(lineno),
                format!("t_ns {t} does not increase (previous {p})"),
            ));
        }
        let mut meas = [0.0; 3];
        for (j, m) in meas.iter_mut().enumerate() {
            let text = fields[10 + j];
            let name = ["meas_x", "meas_y", "meas_z"][j];
            let v: f64 = text.parse().map_err(|_| {
                err(
                    path,
                    Some(lineno),
                    format!("column {name}: {text:?} is not a number"),
                )
            })?;
            if !v.is_finite() {
                return Err(err(
                    path,
                    Some(lineno),
                    format!("column {name}: {v} is not finite"),
                ));
            }
            *m = v;
        }
        if out.len() >= MAX_SERIES_ROWS {
            return Err(err(
                path,
                Some(lineno),
                format!("more than {MAX_SERIES_ROWS} rows, the most one series holds"),
            ));
        }
        out.push(t, meas);
    }
    if lineno <= 1 && out.is_empty() {
        return Err(err(path, Some(1), "empty file: expected the header"));
    }
    if out.is_empty() {
        return Err(err(path, Some(2), "no data rows after the header"));
    }
    Ok(out)
}
