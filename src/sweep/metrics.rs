//! The per-trial metrics of a sweep, taken from the trial's [`crate::analysis::Analysis`]
//! (the same benchmark and validation `imubench run` writes to `report.json`).
//!
//! | `--metric` | columns (per simulated sensor `s`) | meaning |
//! | --- | --- | --- |
//! | `misalignment` | `s.misalignment_error_deg` | angle between Horn's estimate and the injected `R_SA`, degrees (empty where Horn is not applicable) |
//! | `bias_rms` | `s.bias_rms_U.{x,y,z}` | bias RMS per axis after re-alignment, before mean removal (Tables 3.2 / 3.4, top) |
//! | `bias_rms_mean_removed` | `s.bias_rms_mean_removed_U.{x,y,z}` | the same after mean removal (bottom) |
//! | `noise_std` | `s.noise_std_U.{x,y,z}` | Eq. 3.1 per raw axis |
//! | `tilt` | `accelerometer.tilt_phi_error_deg.{p50,p95}`, `accelerometer.tilt_theta_error_deg.{p50,p95}` | percentiles of \|phi error\| and \|theta error\| of the orientation from gravity, over the poses with \|theta\| >= 30 deg (accelerometer on holds only) |
//! | `calibration_residual` | `s.calibration_residual_U.{x,y,z}` | bias RMS per axis after the full calibration (`<sensor>.calibration.residual_bias_rms`; empty where it is not applicable) |
//! | `heading_drift` | `gyroscope.heading_drift_deg.{t60,t600,end}` | heading part of the gyroscope-only attitude error (`gyroscope.dead_reckoning`) after 60 s, 600 s and at the end of the longest static stretch (a gyroscope with a hold of at least 10 minutes; empty where the stretch is shorter) |
//! | `validation` | `validation_pass` | 1 if every validation check of the trial passed, else 0 |
//!
//! `U` is the unit the value is written in: `mg` (milli-g) for the accelerometer, `dps`
//! (deg/s) for the gyroscope. The default is every metric above that applies to the
//! scenario except `bias_rms_mean_removed`, `calibration_residual` and `heading_drift`.
//! Percentiles interpolate linearly between
//! order statistics (numpy's default).

use super::{SweepError, input};
use crate::analysis::Analysis;
use crate::estimate::benchmark::{Benchmark, MIN_ABS_THETA_DEG};
use crate::estimate::horn;
use crate::frames::quat_from_wxyz;
use crate::scenario::{Motion, Scenario, SensorKind};
use crate::sensor::SensorTruth;
use std::collections::BTreeMap;

/// A metric a sweep records per trial.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    /// Horn's misalignment estimate against the injected `R_SA`, degrees.
    Misalignment,
    /// Bias RMS per axis after re-alignment.
    BiasRms,
    /// Bias RMS per axis after re-alignment and mean removal.
    BiasRmsMeanRemoved,
    /// Noise std per axis (Eq. 3.1).
    NoiseStd,
    /// Orientation-from-gravity error percentiles.
    Tilt,
    /// Bias RMS per axis after the full calibration.
    CalibrationResidual,
    /// Heading drift of gyroscope-only dead reckoning.
    HeadingDrift,
    /// Whole-trial validation pass (1) or fail (0).
    Validation,
}

const ALL: [Metric; 8] = [
    Metric::Misalignment,
    Metric::BiasRms,
    Metric::BiasRmsMeanRemoved,
    Metric::NoiseStd,
    Metric::Tilt,
    Metric::CalibrationResidual,
    Metric::HeadingDrift,
    Metric::Validation,
];

/// The dead-reckoning horizons a `heading_drift` column is taken at, by column suffix.
const HEADING_HORIZONS: [(&str, Option<f64>); 3] =
    [("t60", Some(60.0)), ("t600", Some(600.0)), ("end", None)];

impl Metric {
    /// The `--metric` name.
    pub fn name(self) -> &'static str {
        match self {
            Metric::Misalignment => "misalignment",
            Metric::BiasRms => "bias_rms",
            Metric::BiasRmsMeanRemoved => "bias_rms_mean_removed",
            Metric::NoiseStd => "noise_std",
            Metric::Tilt => "tilt",
            Metric::CalibrationResidual => "calibration_residual",
            Metric::HeadingDrift => "heading_drift",
            Metric::Validation => "validation",
        }
    }

    /// Parses a `--metric` name.
    pub fn parse(name: &str) -> Result<Metric, SweepError> {
        let name = name.trim();
        if let Some(m) = ALL.iter().find(|m| m.name() == name) {
            return Ok(*m);
        }
        let names: Vec<&str> = ALL.iter().map(|m| m.name()).collect();
        Err(input(format!(
            "--metric {name}: unknown metric (use one of {})",
            names.join(", ")
        )))
    }

    /// Where the metric applies, for messages.
    pub fn applies_to(self) -> &'static str {
        match self {
            Metric::Tilt => "an accelerometer on holds (a static grid or hold segments)",
            Metric::HeadingDrift => "a gyroscope with a hold of at least 10 minutes",
            _ => "any scenario",
        }
    }

    /// Whether the metric has columns for this scenario.
    pub fn applies(self, scenario: &Scenario) -> bool {
        match self {
            Metric::Tilt => tilt_applies(scenario),
            Metric::HeadingDrift => heading_applies(scenario),
            _ => true,
        }
    }
}

fn tilt_applies(scenario: &Scenario) -> bool {
    scenario.accelerometer.is_some()
        && scenario
            .arm
            .segments
            .iter()
            .all(|s| matches!(s.motion, Motion::Hold(_)))
}

fn heading_applies(scenario: &Scenario) -> bool {
    scenario.gyroscope.is_some()
        && scenario.arm.segments.iter().any(|s| {
            matches!(s.motion, Motion::Hold(_))
                && (s.acquire_ns[1] - s.acquire_ns[0]) as f64 * 1e-9
                    >= crate::dataset::read::ALLAN_MIN_S
        })
}

/// The default metrics for a scenario.
pub fn defaults(scenario: &Scenario) -> Vec<Metric> {
    [
        Metric::Misalignment,
        Metric::BiasRms,
        Metric::NoiseStd,
        Metric::Tilt,
        Metric::Validation,
    ]
    .into_iter()
    .filter(|m| m.applies(scenario))
    .collect()
}

const AXES: [&str; 3] = ["x", "y", "z"];

fn unit_suffix(kind: SensorKind) -> (&'static str, f64) {
    match kind {
        SensorKind::Accelerometer => ("mg", 1e3),
        SensorKind::Gyroscope => ("dps", 1.0),
    }
}

fn kinds(scenario: &Scenario) -> Vec<SensorKind> {
    SensorKind::ALL
        .into_iter()
        .filter(|k| scenario.sensor(*k).is_some())
        .collect()
}

/// The CSV columns of `metrics` on `scenario`, in order.
pub fn columns(metrics: &[Metric], scenario: &Scenario) -> Vec<String> {
    let mut cols = Vec::new();
    for m in metrics {
        match m {
            Metric::Validation => cols.push("validation_pass".to_string()),
            Metric::HeadingDrift => {
                if heading_applies(scenario) {
                    for (suffix, _) in HEADING_HORIZONS {
                        cols.push(format!("gyroscope.heading_drift_deg.{suffix}"));
                    }
                }
            }
            Metric::Tilt => {
                if tilt_applies(scenario) {
                    for q in ["phi", "theta"] {
                        for p in ["p50", "p95"] {
                            cols.push(format!("accelerometer.tilt_{q}_error_deg.{p}"));
                        }
                    }
                }
            }
            _ => {
                for k in kinds(scenario) {
                    let (u, _) = unit_suffix(k);
                    let key = k.key();
                    match m {
                        Metric::Misalignment => cols.push(format!("{key}.misalignment_error_deg")),
                        Metric::BiasRms
                        | Metric::BiasRmsMeanRemoved
                        | Metric::NoiseStd
                        | Metric::CalibrationResidual => {
                            let stem = match m {
                                Metric::BiasRms => "bias_rms",
                                Metric::BiasRmsMeanRemoved => "bias_rms_mean_removed",
                                Metric::CalibrationResidual => "calibration_residual",
                                _ => "noise_std",
                            };
                            for a in AXES {
                                cols.push(format!("{key}.{stem}_{u}.{a}"));
                            }
                        }
                        _ => {}
                    }
                }
            }
        }
    }
    cols
}

/// The `p`-th percentile (0..=100) of `sorted` (ascending, finite), interpolating
/// linearly between order statistics; NaN for an empty slice.
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        1 => sorted[0],
        n => {
            let h = (n - 1) as f64 * p / 100.0;
            let i = (h.floor() as usize).min(n - 2);
            let f = h - i as f64;
            sorted[i] + f * (sorted[i + 1] - sorted[i])
        }
    }
}

fn sorted_abs(values: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = values.map(f64::abs).filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    v
}

/// The metric values of one trial, in the order of [`columns`]; NaN where a value does
/// not exist in this trial (Horn not applicable, no pose in the tilt range).
pub fn extract(
    metrics: &[Metric],
    report: &Analysis,
    truth: Option<&BTreeMap<SensorKind, SensorTruth>>,
) -> Vec<f64> {
    let mut out = Vec::new();
    let bench = |k: SensorKind| report.benchmark(k);
    // Sensors in the report's dataset: those with a benchmark or a not-applicable note.
    let present: Vec<SensorKind> = SensorKind::ALL
        .into_iter()
        .filter(|k| {
            bench(*k).is_some()
                || truth.is_some_and(|t| t.contains_key(k))
                || report.not_applicable.iter().any(|n| n.sensor == *k)
        })
        .collect();
    for m in metrics {
        match m {
            Metric::Validation => out.push(match &report.validation {
                Some(v) => {
                    if v.passed() {
                        1.0
                    } else {
                        0.0
                    }
                }
                None => f64::NAN,
            }),
            Metric::HeadingDrift => {
                if present.contains(&SensorKind::Gyroscope) {
                    let dr = report
                        .gyroscope
                        .as_ref()
                        .and_then(|b| b.dead_reckoning.as_ref());
                    for (_, at) in HEADING_HORIZONS {
                        let h = dr.and_then(|d| match at {
                            // Horizons fall on the sample nearest the time.
                            Some(t) => d
                                .horizons
                                .iter()
                                .find(|h| (h.t_s - t).abs() <= 0.5 / d.rate_hz + 1e-9),
                            None => d.horizons.last(),
                        });
                        out.push(h.map_or(f64::NAN, |h| h.heading_deg));
                    }
                }
            }
            Metric::Tilt => {
                let o = report
                    .accelerometer
                    .as_ref()
                    .and_then(|b| b.orientation.as_ref());
                let poses = || {
                    o.into_iter()
                        .flat_map(|o| o.per_pose.iter())
                        .filter(|p| p.theta_deg.abs() >= MIN_ABS_THETA_DEG)
                };
                if present.contains(&SensorKind::Accelerometer) {
                    let phi = sorted_abs(poses().map(|p| p.phi_error_deg));
                    let theta = sorted_abs(poses().map(|p| p.theta_error_deg));
                    for v in [&phi, &theta] {
                        out.push(percentile(v, 50.0));
                        out.push(percentile(v, 95.0));
                    }
                }
            }
            _ => {
                for k in &present {
                    let b: Option<&Benchmark> = bench(*k);
                    let (_, scale) = unit_suffix(*k);
                    match m {
                        Metric::Misalignment => {
                            let injected = truth
                                .and_then(|t| t.get(k))
                                .and_then(|t| quat_from_wxyz(t.misalignment_quat));
                            let est = b.and_then(|b| b.misalignment_quat).and_then(quat_from_wxyz);
                            out.push(match (est, injected) {
                                (Some(e), Some(i)) => horn::angle_between(&e, &i).to_degrees(),
                                _ => f64::NAN,
                            });
                        }
                        Metric::BiasRms
                        | Metric::BiasRmsMeanRemoved
                        | Metric::NoiseStd
                        | Metric::CalibrationResidual => {
                            let v = b.and_then(|b| match m {
                                Metric::BiasRms => Some(b.bias_rms.before_mean_removal),
                                Metric::BiasRmsMeanRemoved => Some(b.bias_rms.after_mean_removal),
                                Metric::CalibrationResidual => {
                                    b.calibration.as_ref().map(|c| c.residual_bias_rms)
                                }
                                _ => Some(b.noise_std),
                            });
                            for j in 0..3 {
                                out.push(v.map(|v| v[j] * scale).unwrap_or(f64::NAN));
                            }
                        }
                        _ => {}
                    }
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_interpolate_like_numpy() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(percentile(&v, 50.0), 2.5);
        assert_eq!(percentile(&v, 0.0), 1.0);
        assert_eq!(percentile(&v, 100.0), 4.0);
        assert!((percentile(&v, 95.0) - 3.85).abs() < 1e-12);
        assert!(percentile(&[], 50.0).is_nan());
    }

    #[test]
    fn metric_names_round_trip() {
        for m in ALL {
            assert_eq!(Metric::parse(m.name()).unwrap(), m);
        }
        assert!(Metric::parse("nope").is_err());
    }
}
