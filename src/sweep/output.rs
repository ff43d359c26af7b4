//! The files of a sweep. Every float is written in shortest round-trip form (ryu), so a
//! value read back is the same `f64`; a value that does not exist is an empty CSV field
//! and `null` in JSON.
//!
//! - `sweep.json`: what was run ([`SweepConfig`]): the resolved base scenario (after
//!   `--set`, before the varied keys), the varied keys and their values (TOML text, as
//!   passed to `--set`), trials, seed, confidence, metrics and columns, and `shard` (null
//!   for a whole sweep). Shards of one sweep differ only in `shard`.
//! - `trials.csv`: header `setting,<varied paths...>,trial,seed,<metric columns...>`, one
//!   row per (setting, trial) in that order; `seed` is the trial's seed.
//! - `summary.csv`: header `setting,<varied paths...>,metric,n,mean,std,p5,p50,p95`, one
//!   row per setting and metric column: `n` values that exist, their mean, sample std
//!   (n - 1 in the denominator; 0 for one value) and percentiles (linear interpolation).
//! - `summary.json`: the same, per setting: `{ "setting", "values": {path: value},
//!   "metrics": [{ "metric", "n", "mean", "std", "p5", "p50", "p95" }] }`.
//! - `plots/<metric column>.svg`: the mean over trials against the first varied key, with
//!   the p5-p95 band; one line per combination of the other varied keys.
//!
//! A shard writes `sweep.json` and `trials.csv` only; `imubench merge` writes the rest.

use super::{Shard, SweepError, input, io_err, metrics::percentile, value_indices};
use crate::dataset::read;
use crate::report::figures;
use serde::{Deserialize, Serialize};
use std::io::Read;
use std::path::Path;

/// Layout version of the sweep files.
pub const SWEEP_VERSION: u32 = 1;
/// The description file.
pub const CONFIG_FILE: &str = "sweep.json";
/// One row per (setting, trial).
pub const TRIALS_FILE: &str = "trials.csv";
/// Finished rows of an interrupted run (in the partial directory only).
pub const PARTIAL_FILE: &str = "trials.partial.csv";

/// One varied key as `sweep.json` records it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AxisConfig {
    /// Dotted path.
    pub path: String,
    /// The values as TOML text.
    pub values: Vec<String>,
}

/// `sweep.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepConfig {
    /// [`SWEEP_VERSION`].
    pub sweep_version: u32,
    /// The writer's version.
    pub imubench_version: String,
    /// Scenario name.
    pub name: String,
    /// The scenario seed; trial t runs with `rng::trial_seed(seed, t)`.
    pub seed: u64,
    /// Trials per setting.
    pub trials: u64,
    /// Validation confidence of each trial.
    pub confidence: f64,
    /// The varied keys.
    pub axes: Vec<AxisConfig>,
    /// Metric names.
    pub metrics: Vec<String>,
    /// Metric columns.
    pub columns: Vec<String>,
    /// The shard this output holds, or null for a whole sweep.
    pub shard: Option<Shard>,
    /// The resolved base scenario.
    pub scenario: serde_json::Value,
}

/// One (setting, trial) result.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialRow {
    /// Setting index.
    pub setting: usize,
    /// Trial index.
    pub trial: u64,
    /// The trial's seed.
    pub seed: u64,
    /// Metric values in column order; NaN where none exists.
    pub values: Vec<f64>,
}

/// The number of settings of a config.
pub fn n_settings(c: &SweepConfig) -> usize {
    c.axes.iter().map(|a| a.values.len()).product()
}

fn lens(c: &SweepConfig) -> Vec<usize> {
    c.axes.iter().map(|a| a.values.len()).collect()
}

/// `sweep.json` text.
pub fn config_json(c: &SweepConfig) -> String {
    let mut s = serde_json::to_string_pretty(c).unwrap_or_default();
    s.push('\n');
    s
}

/// A float in shortest round-trip form; empty for NaN or infinity.
pub fn fmt_f64(v: f64) -> String {
    if v.is_finite() {
        ryu::Buffer::new().format_finite(v).to_string()
    } else {
        String::new()
    }
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn line(fields: impl IntoIterator<Item = String>) -> String {
    let mut s = fields
        .into_iter()
        .map(|f| csv_field(&f))
        .collect::<Vec<_>>()
        .join(",");
    s.push('\n');
    s
}

fn setting_values(c: &SweepConfig, setting: usize) -> Vec<String> {
    value_indices(setting, &lens(c))
        .iter()
        .zip(&c.axes)
        .map(|(&i, a)| a.values[i].clone())
        .collect()
}

/// The header line of `trials.csv` (and of the partial file).
pub fn trials_header(c: &SweepConfig) -> String {
    let mut f = vec!["setting".to_string()];
    f.extend(c.axes.iter().map(|a| a.path.clone()));
    f.push("trial".into());
    f.push("seed".into());
    f.extend(c.columns.iter().cloned());
    line(f)
}

/// One row of `trials.csv`.
pub fn trial_line(c: &SweepConfig, r: &TrialRow) -> String {
    let mut f = vec![r.setting.to_string()];
    f.extend(setting_values(c, r.setting));
    f.push(r.trial.to_string());
    f.push(r.seed.to_string());
    f.extend(r.values.iter().map(|v| fmt_f64(*v)));
    line(f)
}

/// Why a `trials.csv` record does not belong to this sweep's plan.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RecordError {
    /// The record has the wrong number of fields.
    #[error("{found} fields, expected {expected}")]
    FieldCount {
        /// Fields in the record.
        found: usize,
        /// Fields the plan's header has.
        expected: usize,
    },
    /// The setting field is not an index.
    #[error("setting {0:?} is not an index")]
    SettingNotIndex(String),
    /// The setting index is past the plan's settings.
    #[error("setting {0} does not exist")]
    NoSuchSetting(usize),
    /// An axis value differs from the plan's value for that setting.
    #[error("setting {setting}: {axis} is {found:?}, expected {expected:?}")]
    AxisValue {
        /// The setting index.
        setting: usize,
        /// The axis' scenario path.
        axis: String,
        /// The value in the record.
        found: String,
        /// The plan's value.
        expected: String,
    },
    /// The trial field is not an index.
    #[error("trial {0:?} is not an index")]
    TrialNotIndex(String),
    /// The trial index is past the plan's trials.
    #[error("trial {trial} is past the {trials} trials")]
    TrialPastEnd {
        /// The trial index.
        trial: u64,
        /// Trials in the plan.
        trials: u64,
    },
    /// The seed field is not a number.
    #[error("seed {0:?} is not a number")]
    SeedNotNumber(String),
    /// The seed is not the one this sweep derives for the trial.
    #[error("trial {trial}: seed {seed} is not this sweep's")]
    ForeignSeed {
        /// The trial index.
        trial: u64,
        /// The seed in the record.
        seed: u64,
    },
    /// A metric field is neither empty nor a finite number.
    #[error("{column}: {found:?} is not a number")]
    NotANumber {
        /// The metric column.
        column: String,
        /// The field's text.
        found: String,
    },
}

/// Parses one record against the config.
fn parse_record(c: &SweepConfig, rec: &csv::StringRecord) -> Result<TrialRow, RecordError> {
    let k = c.axes.len();
    if rec.len() != 3 + k + c.columns.len() {
        return Err(RecordError::FieldCount {
            found: rec.len(),
            expected: 3 + k + c.columns.len(),
        });
    }
    let setting: usize = rec[0]
        .parse()
        .map_err(|_| RecordError::SettingNotIndex(rec[0].to_string()))?;
    if setting >= n_settings(c) {
        return Err(RecordError::NoSuchSetting(setting));
    }
    let values = setting_values(c, setting);
    for (i, v) in values.iter().enumerate() {
        if rec[1 + i] != *v {
            return Err(RecordError::AxisValue {
                setting,
                axis: c.axes[i].path.clone(),
                found: rec[1 + i].to_string(),
                expected: v.clone(),
            });
        }
    }
    let trial: u64 = rec[1 + k]
        .parse()
        .map_err(|_| RecordError::TrialNotIndex(rec[1 + k].to_string()))?;
    if trial >= c.trials {
        return Err(RecordError::TrialPastEnd {
            trial,
            trials: c.trials,
        });
    }
    let seed: u64 = rec[2 + k]
        .parse()
        .map_err(|_| RecordError::SeedNotNumber(rec[2 + k].to_string()))?;
    if seed != crate::rng::trial_seed(c.seed, trial) {
        return Err(RecordError::ForeignSeed { trial, seed });
    }
    let values = (3 + k..rec.len())
        .map(|i| {
            let f = &rec[i];
            if f.is_empty() {
                Ok(f64::NAN)
            } else {
                f.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| RecordError::NotANumber {
                        column: c.columns[i - 3 - k].clone(),
                        found: f.to_string(),
                    })
            }
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(TrialRow {
        setting,
        trial,
        seed,
        values,
    })
}

/// Reads the finished rows of an interrupted run: the complete lines (a line cut by a kill
/// has no newline and is dropped) that fit the config, first occurrence of each unit.
/// Anything unreadable counts as not done.
pub fn read_partial(path: &Path, c: &SweepConfig) -> Vec<TrialRow> {
    let Ok(bytes) = std::fs::read(path) else {
        return Vec::new();
    };
    let end = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let header = trials_header(c);
    if !bytes[..end].starts_with(header.as_bytes()) {
        return Vec::new();
    }
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .from_reader(&bytes[..end]);
    let mut seen = std::collections::HashSet::new();
    let mut rows = Vec::new();
    for rec in reader.records().flatten() {
        if let Ok(r) = parse_record(c, &rec)
            && c.shard.is_none_or(|s| s.holds(r.trial))
            && seen.insert((r.setting, r.trial))
        {
            rows.push(r);
        }
    }
    rows
}

/// Reads `dir/sweep.json`.
pub fn read_config(dir: &Path) -> Result<SweepConfig, SweepError> {
    let path = dir.join(CONFIG_FILE);
    let text = read::read_small_text(&path, read::MAX_JSON_BYTES).map_err(|e| SweepError::Io {
        path: path.clone(),
        message: format!("{}: is this a sweep output directory?", e.message),
    })?;
    let c: SweepConfig = serde_json::from_str(&text)
        .map_err(|e| input(format!("{}: not a sweep description: {e}", path.display())))?;
    if c.sweep_version != SWEEP_VERSION {
        return Err(input(format!(
            "{}: sweep_version {} (this imubench writes {SWEEP_VERSION})",
            path.display(),
            c.sweep_version
        )));
    }
    let units = c
        .axes
        .iter()
        .try_fold(1u64, |acc, a| acc.checked_mul(a.values.len() as u64))
        .and_then(|n| n.checked_mul(c.trials));
    if c.axes.is_empty()
        || c.axes.iter().any(|a| a.values.is_empty())
        || c.trials == 0
        || units.is_none_or(|n| n > super::MAX_UNITS)
        || c.shard
            .is_some_and(|s| s.count == 0 || s.index == 0 || s.index > s.count)
    {
        return Err(input(format!(
            "{}: not a valid sweep description (varied keys, trials or shard out of range)",
            path.display()
        )));
    }
    Ok(c)
}

/// Reads `dir/trials.csv` strictly: every line must fit the config.
pub fn read_trials(dir: &Path, c: &SweepConfig) -> Result<Vec<TrialRow>, SweepError> {
    let path = dir.join(TRIALS_FILE);
    let mut bytes = Vec::new();
    read::open_regular(&path)
        .map_err(|e| SweepError::Io {
            path: path.clone(),
            message: e.message,
        })?
        .read_to_end(&mut bytes)
        .map_err(io_err(&path))?;
    let header = trials_header(c);
    if !bytes.starts_with(header.as_bytes()) {
        return Err(input(format!(
            "{}:1: wrong header: expected exactly\n  {}",
            path.display(),
            header.trim_end()
        )));
    }
    // Every line is written whole with its newline: a file that does not end in one was
    // cut, and its last value may read as a shorter number.
    if bytes.last() != Some(&b'\n') {
        let lines = bytes.iter().filter(|&&b| b == b'\n').count() + 1;
        return Err(input(format!(
            "{}:{lines}: the last line has no newline: the file was cut short",
            path.display()
        )));
    }
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .from_reader(&bytes[..]);
    let mut rows = Vec::new();
    for (i, rec) in reader.records().enumerate() {
        let line = i + 2;
        let rec = rec.map_err(|e| input(format!("{}:{line}: {e}", path.display())))?;
        let r =
            parse_record(c, &rec).map_err(|e| input(format!("{}:{line}: {e}", path.display())))?;
        rows.push(r);
    }
    Ok(rows)
}

/// Names the first field in which two configs differ.
pub fn first_difference(a: &SweepConfig, b: &SweepConfig) -> String {
    let (va, vb) = (
        serde_json::to_value(a).unwrap_or_default(),
        serde_json::to_value(b).unwrap_or_default(),
    );
    if let (Some(ma), Some(mb)) = (va.as_object(), vb.as_object()) {
        for (k, x) in ma {
            if mb.get(k) != Some(x) {
                return format!("their sweep.json differ in `{k}`");
            }
        }
    }
    "their sweep.json differ".into()
}

/// Statistics of one metric column at one setting.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stats {
    /// Metric column.
    pub metric: String,
    /// Trials where the value exists.
    pub n: u64,
    /// Mean.
    pub mean: Option<f64>,
    /// Sample standard deviation.
    pub std: Option<f64>,
    /// 5th percentile.
    pub p5: Option<f64>,
    /// Median.
    pub p50: Option<f64>,
    /// 95th percentile.
    pub p95: Option<f64>,
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// The statistics of values in trial order (NaN = missing).
pub fn stats(metric: &str, values: &[f64]) -> Stats {
    let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    let n = v.len();
    let mean = if n > 0 {
        v.iter().sum::<f64>() / n as f64
    } else {
        f64::NAN
    };
    let std = match n {
        0 => f64::NAN,
        1 => 0.0,
        _ => (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt(),
    };
    let mut sorted = v;
    sorted.sort_by(f64::total_cmp);
    Stats {
        metric: metric.to_string(),
        n: n as u64,
        mean: finite(mean),
        std: finite(std),
        p5: finite(percentile(&sorted, 5.0)),
        p50: finite(percentile(&sorted, 50.0)),
        p95: finite(percentile(&sorted, 95.0)),
    }
}

/// One setting of `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct SettingSummary {
    /// Setting index.
    pub setting: usize,
    /// Varied path -> value.
    pub values: serde_json::Map<String, serde_json::Value>,
    /// One entry per metric column.
    pub metrics: Vec<Stats>,
}

/// `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub name: String,
    /// Trials per setting.
    pub trials: u64,
    /// The varied paths, in order.
    pub varied: Vec<String>,
    /// Per setting.
    pub settings: Vec<SettingSummary>,
}

fn toml_text_to_json(text: &str) -> serde_json::Value {
    format!("v = {text}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|t| t.get("v").cloned())
        .and_then(|v| serde_json::to_value(v).ok())
        .unwrap_or_else(|| serde_json::Value::String(text.to_string()))
}

/// The summary of complete rows (every setting, every trial, in order).
pub fn summarise(c: &SweepConfig, rows: &[TrialRow]) -> Summary {
    let n = n_settings(c);
    let mut settings = Vec::with_capacity(n);
    for s in 0..n {
        let mine: Vec<&TrialRow> = rows.iter().filter(|r| r.setting == s).collect();
        let metrics = c
            .columns
            .iter()
            .enumerate()
            .map(|(j, col)| {
                let v: Vec<f64> = mine.iter().map(|r| r.values[j]).collect();
                stats(col, &v)
            })
            .collect();
        let values = c
            .axes
            .iter()
            .zip(setting_values(c, s))
            .map(|(a, v)| (a.path.clone(), toml_text_to_json(&v)))
            .collect();
        settings.push(SettingSummary {
            setting: s,
            values,
            metrics,
        });
    }
    Summary {
        name: c.name.clone(),
        trials: c.trials,
        varied: c.axes.iter().map(|a| a.path.clone()).collect(),
        settings,
    }
}

fn opt(v: Option<f64>) -> String {
    v.map(fmt_f64).unwrap_or_default()
}

/// `summary.csv` text.
pub fn summary_csv(c: &SweepConfig, s: &Summary) -> String {
    let mut head = vec!["setting".to_string()];
    head.extend(c.axes.iter().map(|a| a.path.clone()));
    head.extend(
        ["metric", "n", "mean", "std", "p5", "p50", "p95"]
            .iter()
            .map(|h| h.to_string()),
    );
    let mut out = line(head);
    for st in &s.settings {
        let vals = setting_values(c, st.setting);
        for m in &st.metrics {
            let mut f = vec![st.setting.to_string()];
            f.extend(vals.iter().cloned());
            f.push(m.metric.clone());
            f.push(m.n.to_string());
            f.extend([m.mean, m.std, m.p5, m.p50, m.p95].map(opt));
            out.push_str(&line(f));
        }
    }
    out
}

/// A column key as a plot label: words, the axis or statistic, and the unit
/// (`accelerometer.noise_std_mg.x` -> `accelerometer noise std, X axis (mg)`).
pub fn column_label(col: &str) -> String {
    if col == "validation_pass" {
        return "validation pass rate (share of trials with every check passing)".into();
    }
    let mut parts = col.split('.');
    let (first, stem, part) = (parts.next(), parts.next(), parts.next());
    let (sensor, stem) = match stem {
        Some(stem) => (first.map(|f| format!("{f} ")).unwrap_or_default(), stem),
        None => (String::new(), first.unwrap_or(col)),
    };
    let (words, unit) = [("_mg", "mg"), ("_dps", "deg/s"), ("_deg", "deg")]
        .into_iter()
        .find_map(|(suffix, unit)| stem.strip_suffix(suffix).map(|w| (w, Some(unit))))
        .unwrap_or((stem, None));
    let part = match part {
        Some(a @ ("x" | "y" | "z")) => format!(", {} axis", a.to_uppercase()),
        Some(p) => format!(", {p}"),
        None => String::new(),
    };
    let unit = unit.map(|u| format!(" ({u})")).unwrap_or_default();
    format!("{sensor}{}{part}{unit}", words.replace('_', " "))
}

/// The two-sided 95 % Wilson score interval of a proportion `p` of `n` trials.
pub(crate) fn wilson_interval(p: f64, n: u64) -> (f64, f64) {
    if n == 0 || !p.is_finite() {
        return (f64::NAN, f64::NAN);
    }
    let (z, n) = (1.959964, n as f64);
    let z2n = z * z / n;
    let centre = (p + z2n / 2.0) / (1.0 + z2n);
    let half = z / (1.0 + z2n) * (p * (1.0 - p) / n + z2n / (4.0 * n)).sqrt();
    // At p = 0 (p = 1) the bound is 0 (1) exactly; rounding leaves ~1e-17 otherwise,
    // which prints as a spurious nonzero lower bound.
    let lo = if p == 0.0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if p == 1.0 {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    (lo, hi)
}

/// The plots: one per metric column against the first varied key.
pub fn plots(c: &SweepConfig, s: &Summary) -> Vec<(String, String)> {
    let Some(first) = c.axes.first() else {
        return Vec::new();
    };
    let numeric: Option<Vec<f64>> = first
        .values
        .iter()
        .map(|v| match toml_text_to_json(v) {
            serde_json::Value::Number(n) => n.as_f64(),
            _ => None,
        })
        .collect();
    let x_of = |i: usize| numeric.as_ref().map_or(i as f64, |v| v[i]);
    let ticks = numeric.is_none().then(|| first.values.clone());
    let lens = lens(c);
    let n_first = lens[0];
    let n_rest: usize = lens[1..].iter().product();
    let mut out = Vec::new();
    for (j, col) in c.columns.iter().enumerate() {
        // A pass rate is a proportion: plotted on [0, 1] with its binomial interval, so
        // one failed trial in a hundred is not a zig-zag across the whole axis.
        let pass_rate = col == "validation_pass";
        let mut series = Vec::new();
        for rest in 0..n_rest {
            // Settings with this combination of the other keys, in order of the first key.
            let label = {
                let idx = value_indices(rest, &lens[1..]);
                c.axes[1..]
                    .iter()
                    .zip(idx)
                    .map(|(a, i)| format!("{} = {}", a.path, a.values[i]))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let points = (0..n_first)
                .map(|i| {
                    let st = &s.settings[i * n_rest + rest].metrics[j];
                    let mean = st.mean.unwrap_or(f64::NAN);
                    let (lo, hi) = if pass_rate {
                        wilson_interval(mean, st.n)
                    } else {
                        (st.p5.unwrap_or(f64::NAN), st.p95.unwrap_or(f64::NAN))
                    };
                    [x_of(i), mean, lo, hi]
                })
                .collect();
            series.push(figures::SweepSeries { label, points });
        }
        let label = column_label(col);
        let title = format!("{}: {label} vs {}", c.name, first.path);
        let caption = if pass_rate {
            format!(
                "share of {} trials passing (line), 95% Wilson interval (band)",
                c.trials
            )
        } else {
            format!("mean over {} trials (line), p5-p95 (band)", c.trials)
        };
        let svg = figures::sweep_plot(
            &title,
            &caption,
            (&first.path, &label),
            pass_rate.then_some((0.0, 1.0)),
            ticks.as_deref(),
            &series,
        );
        out.push((format!("{col}.svg"), svg));
    }
    out
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> Result<(), SweepError> {
    let p = dir.join(name);
    std::fs::write(&p, bytes).map_err(io_err(&p))
}

/// Writes the outputs of `rows` (sorted by setting, trial) into `dir`: `sweep.json` and
/// `trials.csv`, and for a whole sweep (no shard) `summary.csv`, `summary.json` and
/// `plots/`.
pub fn write_outputs(dir: &Path, c: &SweepConfig, rows: &[TrialRow]) -> Result<(), SweepError> {
    write(dir, CONFIG_FILE, config_json(c).as_bytes())?;
    let mut text = trials_header(c);
    for r in rows {
        text.push_str(&trial_line(c, r));
    }
    write(dir, TRIALS_FILE, text.as_bytes())?;
    if c.shard.is_some() {
        return Ok(());
    }
    let s = summarise(c, rows);
    write(dir, "summary.csv", summary_csv(c, &s).as_bytes())?;
    let mut json = serde_json::to_string_pretty(&s).unwrap_or_default();
    json.push('\n');
    write(dir, "summary.json", json.as_bytes())?;
    let plots_dir = dir.join("plots");
    if plots_dir.exists() {
        std::fs::remove_dir_all(&plots_dir).map_err(io_err(&plots_dir))?;
    }
    std::fs::create_dir(&plots_dir).map_err(io_err(&plots_dir))?;
    for (name, svg) in plots(c, &s) {
        write(&plots_dir, &name, svg.as_bytes())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_of_known_values() {
        let s = stats("m", &[1.0, f64::NAN, 3.0, 2.0]);
        assert_eq!(s.n, 3);
        assert_eq!(s.mean, Some(2.0));
        assert_eq!(s.std, Some(1.0));
        assert_eq!(s.p50, Some(2.0));
        assert_eq!(stats("m", &[]).mean, None);
    }

    #[test]
    fn column_keys_read_as_labels_with_units() {
        assert_eq!(
            column_label("accelerometer.noise_std_mg.x"),
            "accelerometer noise std, X axis (mg)"
        );
        assert_eq!(
            column_label("gyroscope.heading_drift_deg.t60"),
            "gyroscope heading drift, t60 (deg)"
        );
        assert_eq!(
            column_label("gyroscope.misalignment_error_deg"),
            "gyroscope misalignment error (deg)"
        );
        assert!(column_label("validation_pass").starts_with("validation pass rate"));
    }

    #[test]
    fn wilson_interval_of_known_proportions() {
        // 0 of 100: [0, 0.0370]; 99 of 100: [0.9455, 0.9982] (Wilson 1927, z = 1.96).
        let (lo, hi) = wilson_interval(0.0, 100);
        assert!(lo == 0.0 && (hi - 0.0370).abs() < 1e-4, "{lo} {hi}");
        let (lo, hi) = wilson_interval(0.99, 100);
        assert!(
            (lo - 0.9455).abs() < 1e-4 && (hi - 0.9982).abs() < 1e-4,
            "{lo} {hi}"
        );
    }

    #[test]
    fn csv_fields_with_commas_are_quoted() {
        assert_eq!(
            line(["a".into(), "[1.0, 2.0]".into()]),
            "a,\"[1.0, 2.0]\"\n"
        );
    }
}
