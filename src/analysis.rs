//! The analysis stage: every estimator on a dataset, and its validation where the
//! manifest has truth, into one [`Analysis`]. `report` renders it, `score` and `sweep`
//! read it; none of them runs an estimator.
//!
//! Per sensor, on its steady segments:
//!
//! | estimator | module | where its result lives |
//! | --- | --- | --- |
//! | the thesis benchmark (Horn, Eqs. 3.1, 3.2, orientation) | [`crate::estimate::benchmark`] | [`Benchmark`] |
//! | full calibration | [`crate::estimate::calibration`] | [`Benchmark::calibration`] |
//! | Allan deviation (longest static stretch) | [`crate::estimate::allan`] | [`Benchmark::allan`] |
//! | time-stamp jitter, output low-pass, lever arm | [`crate::estimate::terms`] | [`Benchmark::terms`] |
//! | dead reckoning (gyroscope, static stretch) | [`crate::estimate::dead_reckoning`] | [`Benchmark::dead_reckoning`] |
//! | the device against a reference IMU (`[reference]`: offset, rotation, bias per pose, noise) | [`crate::estimate::reference`] | [`Analysis::reference`] |
//! | hand-held calibration (protocols `ferraris`, `multi_position`: static intervals, then Ferraris or multi-position) | [`crate::estimate::statics`], [`crate::estimate::hand`] | [`Analysis::hand_calibration`] |
//!
//! then [`crate::validate::validate`] over all of them. Adding an estimator: its pure
//! function in `estimate/`, one call in [`analyze_sensor`], its checks in `validate/`, its
//! rendering in `report/`.

use crate::dataset::read::{Dataset, LongRecord, SensorData};
use crate::estimate::benchmark::{self, Benchmark};
use crate::estimate::calibration::Calibration;
use crate::estimate::dead_reckoning::DeadReckoning;
use crate::estimate::{allan, dead_reckoning, horn, tilt};
use crate::scenario::SensorKind;
use crate::validate::Validation;
use crate::validate::check::{Check, Measurement, Status};
use nalgebra::Vector3;
use serde::Serialize;

/// Layout version of the serialised analysis (`report.json`).
pub const REPORT_VERSION: u32 = 7;

/// Everything the estimators found on one dataset, and its validation. Serialised as
/// `report.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Analysis {
    /// Report layout version.
    pub report_version: u32,
    /// The writer.
    pub imubench_version: String,
    /// Scenario name from the manifest.
    pub scenario: String,
    /// Scenario description.
    pub description: String,
    /// Seed.
    pub seed: u64,
    /// The accelerometer benchmark, if the dataset has one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accelerometer: Option<Benchmark>,
    /// The gyroscope benchmark, if the dataset has one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gyroscope: Option<Benchmark>,
    /// Sensors the benchmark could not be run on, and why.
    pub not_applicable: Vec<NotApplicable>,
    /// The hand-held calibration (protocols `ferraris`, `multi_position`), as `imubench
    /// calibrate` finds it; or why it could not be made.
    /// report.json writes the calibration itself, or `{"error": "..."}`.
    #[serde(
        skip_serializing_if = "Option::is_none",
        serialize_with = "calibration_or_error"
    )]
    pub hand_calibration: Option<Result<crate::estimate::hand::HandCalibration, String>>,
    /// The device against the reference IMU (`[reference]`), if the dataset has one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference: Option<crate::estimate::reference::ReferenceBenchmark>,
    /// The accelerometer's rotating-arm fit beyond 1 g (protocol `rotating_arm`), or why
    /// it could not be made; report.json writes it like the hand-held calibration.
    #[serde(
        skip_serializing_if = "Option::is_none",
        serialize_with = "calibration_or_error"
    )]
    pub rotating_arm: Option<Result<crate::estimate::rotating::RotatingArmEstimate, String>>,
    /// The gyroscope's fit on the turntable's commanded spin rates (protocol
    /// `rotating_arm` with a gyroscope).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rotating_arm_gyroscope: Option<crate::estimate::rotating::GyroscopeTurntableEstimate>,
    /// The accelerometer's shaker fit beyond 1 g (protocol `shake`), or why it could not
    /// be made; written like the rotating arm's, omitted on other protocols.
    #[serde(
        skip_serializing_if = "Option::is_none",
        serialize_with = "calibration_or_error"
    )]
    pub shake: Option<Result<crate::estimate::shake::ShakeEstimate, String>>,
    /// Validation against the truth (synthetic datasets); null for a recording.
    pub validation: Option<Validation>,
}

impl Analysis {
    /// The benchmark of sensor `kind`, if it has one.
    pub fn benchmark(&self, kind: SensorKind) -> Option<&Benchmark> {
        match kind {
            SensorKind::Accelerometer => self.accelerometer.as_ref(),
            SensorKind::Gyroscope => self.gyroscope.as_ref(),
        }
    }
}

/// A sensor of the dataset the benchmark could not be run on (and so no estimator).
/// Renders (and serialises) as `"<sensor>: <reason>"`.
#[derive(Debug, Clone, PartialEq)]
pub struct NotApplicable {
    /// The sensor.
    pub sensor: SensorKind,
    /// Why.
    pub reason: benchmark::BenchmarkError,
}

impl std::fmt::Display for NotApplicable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.sensor.key(), self.reason)
    }
}

impl Serialize for NotApplicable {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// Why a dataset could not be analysed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    /// A run confidence outside (0, 1).
    #[error("confidence {0}: must lie strictly between 0 and 1")]
    Confidence(f64),
}

/// Runs every estimator on every sensor of a dataset and validates them where the
/// manifest has truth, at run confidence `confidence`.
///
/// # Errors
/// [`AnalysisError::Confidence`] for a confidence outside (0, 1).
pub fn analyze(dataset: &Dataset, confidence: f64) -> Result<Analysis, AnalysisError> {
    if !(confidence > 0.0 && confidence < 1.0) {
        return Err(AnalysisError::Confidence(confidence));
    }
    let m = &dataset.manifest;
    let mut benches = Vec::new();
    let mut not_applicable = Vec::new();
    // Each sensor's result depends on the dataset alone, and they are collected in the
    // sensors' order: the same whether they run one after the other or side by side.
    let one = |data: &SensorData| {
        let (steady, left_out) = data.steady();
        let result = analyze_sensor(dataset, data, &steady, left_out);
        (data.kind, steady, result)
    };
    let analysed: Vec<_> = if sensors_side_by_side(&dataset.sensors) {
        use rayon::prelude::*;
        dataset.sensors.par_iter().map(one).collect()
    } else {
        dataset.sensors.iter().map(one).collect()
    };
    for (sensor, steady, result) in analysed {
        match result {
            Ok(b) => benches.push((steady, b)),
            Err(reason) => not_applicable.push(NotApplicable { sensor, reason }),
        }
    }
    let hand = hand_calibration(dataset, None);
    let windows = reference_windows(dataset);
    let reference = reference_benchmark(dataset, &windows);
    let rotating = rotating_arm(dataset);
    let rotating_gyro = rotating_arm_gyroscope(dataset);
    let shaken = shake(dataset);
    let validation = m.truth.as_ref().map(|t| {
        // The hand-held calibration's checks: the same estimate, its uncertainty from the
        // truth's noise and the scenario's placements (validate::hand).
        let extra = match &hand {
            Some(Ok(cal)) => {
                let noise = crate::validate::hand::noise_model(t, &dataset.scenario, &cal.statics);
                match hand_calibration(dataset, Some(&noise)) {
                    Some(Ok(c)) => {
                        saturated_hand_checks(dataset, crate::validate::hand::hand_checks(t, &c))
                    }
                    Some(Err(why)) => (Vec::new(), hand_not_made(dataset, t, &why)),
                    None => (Vec::new(), Vec::new()),
                }
            }
            // A calibration that could not be made (a face not found, a singular fit) is
            // listed with its reason, not left out silently (the run then made no check).
            Some(Err(why)) => (Vec::new(), hand_not_made(dataset, t, why)),
            None => (Vec::new(), Vec::new()),
        };
        let mut extra = extra;
        // The reference comparison's checks: against its noise-free twin (validate::reference).
        if let (Some(bench), Some(r)) = (&reference, &m.reference) {
            let (made, not) = crate::validate::reference::reference_checks(
                &dataset.scenario,
                t,
                r,
                bench,
                &windows,
            );
            extra.0.extend(made);
            extra.1.extend(not);
        }
        // The rotating-arm checks: the fit's, and the thesis benchmark of the
        // accelerometer listed as not applicable with the reason.
        if let Some(r) = &rotating {
            let (made, not) = rotating_arm_checks(t, dataset, r);
            extra.0.extend(made);
            extra.1.extend(not);
        }
        if let (Some(g), Some(tg)) = (&rotating_gyro, t.get(&SensorKind::Gyroscope)) {
            let (made, not) = crate::validate::rotating::gyroscope_checks(tg, &dataset.scenario, g);
            extra.0.extend(made);
            extra.1.extend(not);
        }
        // The shaker checks: the fit's, and the thesis benchmark of the accelerometer
        // listed as not applicable with the reason.
        if let Some(s) = &shaken {
            let (made, not) = accelerometer_fit_checks(
                t,
                s,
                crate::validate::check::Estimator::Shake,
                "protocol shake: the strokes' acceleration is what the thesis benchmark would take for bias and noise; the shaker fit checks this accelerometer",
                |t, e| crate::validate::shake::shake_checks(t, &dataset.scenario, e),
            );
            extra.0.extend(made);
            extra.1.extend(not);
        }
        // A hand-held protocol's holds tremble: the thesis benchmark's predictions (a
        // still arm) do not hold there, so only the hand-held calibration is checked.
        let checked: Vec<(SensorData, Benchmark)> = if dataset.scenario.arm.hand_held.is_some() {
            Vec::new()
        } else if rotating.is_some() || shaken.is_some() {
            // On a turntable (a shaker) the accelerometer reads the centripetal term (the
            // stroke's acceleration) the thesis benchmark takes for bias: only the
            // gyroscope's is checked (a rigid body turns the same wherever the gyroscope
            // sits).
            benches
                .iter()
                .filter(|(d, _)| d.kind == SensorKind::Gyroscope)
                .cloned()
                .collect()
        } else {
            benches.clone()
        };
        crate::validate::validate_with(t, &dataset.scenario, &checked, extra, confidence)
    });
    let take = |k: SensorKind| {
        benches
            .iter()
            .find(|(data, _)| data.kind == k)
            .map(|(_, b)| b.clone())
    };
    Ok(Analysis {
        report_version: REPORT_VERSION,
        imubench_version: env!("CARGO_PKG_VERSION").to_string(),
        scenario: dataset.scenario.name.clone(),
        description: dataset.scenario.description.clone(),
        seed: m.seed,
        accelerometer: take(SensorKind::Accelerometer),
        gyroscope: take(SensorKind::Gyroscope),
        not_applicable,
        hand_calibration: hand,
        reference,
        rotating_arm: rotating,
        rotating_arm_gyroscope: rotating_gyro,
        shake: shaken,
        validation,
    })
}

/// Checks made and checks not made (with their reasons), as the validate modules return them.
pub type CheckLists = (Vec<Measurement>, Vec<Check>);

/// Most rows of a sensor for the sensors to be analysed side by side: 2^21.
///
/// A sensor's analysis is parallel inside (its Allan factors, its dead reckoning), but
/// parts of it run on one core (the steady split, the calibration, the record's copies
/// and cumulative sums); two sensors side by side keep both cores busy. What it costs is
/// memory: both sensors' working memory at once, beside the records. The largest part is
/// the Allan deviation's, about 16 bytes a sample (one axis's copy, turned into its
/// cumulative sums in place, and the block means of the identification, about one more
/// axis; the 5000 s cut of static-6h, 1 M rows a sensor, peaked 16 MB higher side by
/// side), on at most all of a sensor's rows: at 2^21 rows about 32 MB more than one
/// sensor at a time. Full static-6h (4.32 M rows a sensor, 100 MB of record each) stays
/// one sensor at a time, under its 300 MB budget (docs/performance.md).
pub const SIDE_BY_SIDE_MAX_ROWS: u64 = 1 << 21;

/// Whether the sensors are analysed side by side ([`SIDE_BY_SIDE_MAX_ROWS`]).
fn sensors_side_by_side(sensors: &[SensorData]) -> bool {
    sensors.len() > 1 && sensors.iter().all(|s| s.rows <= SIDE_BY_SIDE_MAX_ROWS)
}

/// The holds the device is compared with its reference on, device time, half a second
/// off each end ([`crate::estimate::reference::HOLD_MARGIN_NS`]): the scenario's holds for
/// a synthetic dataset, the static intervals the detector finds in the device's
/// accelerometer (and gyroscope) for an imported recording, whose scenario is one
/// placeholder hold. Empty when the detector finds none (the comparison then says so).
pub fn reference_windows(dataset: &Dataset) -> Vec<[i64; 2]> {
    use crate::estimate::reference::HOLD_MARGIN_NS;
    if dataset.manifest.import.is_none() {
        return crate::estimate::reference::hold_windows(&dataset.scenario.arm, HOLD_MARGIN_NS);
    }
    let dev = |k: SensorKind| dataset.series.iter().find(|s| s.kind == Some(k));
    let Some(accel) = dev(SensorKind::Accelerometer) else {
        return Vec::new();
    };
    let settings = crate::estimate::statics::Settings::default();
    match crate::estimate::statics::detect(accel, dev(SensorKind::Gyroscope), &settings) {
        Ok(seg) => seg
            .statics
            .iter()
            .map(|i| [i.t_start_ns + HOLD_MARGIN_NS, i.t_end_ns - HOLD_MARGIN_NS])
            .filter(|w| w[1] > w[0])
            .collect(),
        Err(_) => Vec::new(),
    }
}

/// The device against its reference IMU on the holds `windows` (device time), if the
/// dataset has a reference.
pub fn reference_benchmark(
    dataset: &Dataset,
    windows: &[[i64; 2]],
) -> Option<crate::estimate::reference::ReferenceBenchmark> {
    let r = dataset.reference.as_ref()?;
    let dev = |k: SensorKind| dataset.series.iter().find(|s| s.kind == Some(k));
    Some(crate::estimate::reference::benchmark(
        (dev(SensorKind::Accelerometer), dev(SensorKind::Gyroscope)),
        (
            r.series(SensorKind::Accelerometer),
            r.series(SensorKind::Gyroscope),
        ),
        windows,
        dataset.rate_hz(SensorKind::Gyroscope),
        &reference_rails(dataset),
        dataset.scenario.gravity_mps2,
    ))
}

/// The converters' rails of the device and the reference, from the truth (a synthetic
/// dataset); none for an imported recording, which states no range.
pub fn reference_rails(dataset: &Dataset) -> crate::estimate::reference::Rails {
    use crate::estimate::reference::Rails;
    let kinds = [SensorKind::Accelerometer, SensorKind::Gyroscope];
    let device = dataset.manifest.truth.as_ref();
    let own = dataset
        .manifest
        .reference
        .as_ref()
        .and_then(|r| r.truth.as_ref());
    Rails {
        device: kinds.map(|k| {
            device
                .and_then(|t| t.get(&k))
                .map(|t| Rails::of(t.range, t.lsb))
        }),
        reference: kinds.map(|k| {
            own.and_then(|t| t.get(&k))
                .map(|t| Rails::of(t.range, t.lsb))
        }),
    }
}

/// `Ok(calibration)` as the calibration, `Err(why)` as `{"error": why}` (not serde's
/// `{"Ok": ...}` / `{"Err": ...}`, which names Rust rather than the report).
fn calibration_or_error<S: serde::Serializer, T: Serialize>(
    value: &Option<Result<T, String>>,
    s: S,
) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeMap;
    match value {
        Some(Ok(c)) => c.serialize(s),
        Some(Err(why)) => {
            let mut m = s.serialize_map(Some(1))?;
            m.serialize_entry("error", why)?;
            m.end()
        }
        None => s.serialize_none(),
    }
}

/// The accelerometer's rotating-arm fit of a dataset of protocol `rotating_arm` (None
/// for the others or without an accelerometer).
pub fn rotating_arm(
    dataset: &Dataset,
) -> Option<Result<crate::estimate::rotating::RotatingArmEstimate, String>> {
    if dataset.scenario.arm.protocol != crate::scenario::Protocol::RotatingArm {
        return None;
    }
    let data = sensor(dataset, SensorKind::Accelerometer)?;
    let range_g = match sensor_truth(dataset, SensorKind::Accelerometer) {
        Some(t) => t.range,
        None => dataset.scenario.accelerometer.as_ref()?.range,
    };
    Some(crate::estimate::rotating::estimate(
        &dataset.scenario.arm,
        &data.segments,
        dataset.scenario.gravity_mps2,
        range_g,
    ))
}

/// The gyroscope's fit on the turntable's commanded spin rates (None for other
/// protocols or without a gyroscope).
pub fn rotating_arm_gyroscope(
    dataset: &Dataset,
) -> Option<crate::estimate::rotating::GyroscopeTurntableEstimate> {
    if dataset.scenario.arm.protocol != crate::scenario::Protocol::RotatingArm {
        return None;
    }
    let data = sensor(dataset, SensorKind::Gyroscope)?;
    let range_dps = match sensor_truth(dataset, SensorKind::Gyroscope) {
        Some(t) => t.range,
        None => dataset.scenario.gyroscope.as_ref()?.range,
    };
    Some(crate::estimate::rotating::gyroscope(
        &dataset.scenario.arm,
        &data.segments,
        range_dps,
    ))
}

/// The rotating-arm checks: the fit's, and the thesis benchmark of the accelerometer
/// listed as not applicable with the reason (`score` makes the same list).
pub fn rotating_arm_checks(
    truth: &std::collections::BTreeMap<SensorKind, crate::sensor::SensorTruth>,
    dataset: &Dataset,
    estimate: &Result<crate::estimate::rotating::RotatingArmEstimate, String>,
) -> CheckLists {
    accelerometer_fit_checks(
        truth,
        estimate,
        crate::validate::check::Estimator::RotatingArm,
        "protocol rotating_arm: the spins' centripetal term is what the thesis benchmark would take for bias and misalignment; the rotating-arm fit checks this accelerometer",
        |t, e| crate::validate::rotating::rotating_checks(t, &dataset.scenario, e),
    )
}

/// The checks of an accelerometer fit beyond the static range (`fit`, a turntable's or a
/// shaker's): `checks`' when the fit was made, else its scale listed as not applicable
/// with the reason; with either, the thesis benchmark of the accelerometer, which the
/// protocol's motion would mislead, listed as not applicable with `why_not_thesis`.
fn accelerometer_fit_checks<E>(
    truth: &std::collections::BTreeMap<SensorKind, crate::sensor::SensorTruth>,
    estimate: &Result<E, String>,
    fit: crate::validate::check::Estimator,
    why_not_thesis: &str,
    checks: impl FnOnce(&crate::sensor::SensorTruth, &E) -> CheckLists,
) -> CheckLists {
    use crate::validate::check::{CheckId, Estimator, Part, Quantity};
    let Some(t) = truth.get(&SensorKind::Accelerometer) else {
        return (Vec::new(), Vec::new());
    };
    let mut not: Vec<Check> = [Quantity::Misalignment, Quantity::Bias, Quantity::NoiseStd]
        .into_iter()
        .map(|q| {
            Check::not_made(
                CheckId::new(SensorKind::Accelerometer, Estimator::Thesis, q, Part::Whole),
                Status::NotApplicable(why_not_thesis.into()),
            )
        })
        .collect();
    match estimate {
        Ok(e) => {
            let (made, n) = checks(t, e);
            not.extend(n);
            (made, not)
        }
        Err(why) => {
            not.push(Check::not_made(
                CheckId::new(SensorKind::Accelerometer, fit, Quantity::Scale, Part::Whole),
                Status::NotApplicable(why.clone()),
            ));
            (Vec::new(), not)
        }
    }
}

/// The accelerometer's shaker fit of a dataset of protocol `shake` (None for the others
/// or without an accelerometer).
pub fn shake(dataset: &Dataset) -> Option<Result<crate::estimate::shake::ShakeEstimate, String>> {
    if dataset.scenario.arm.protocol != crate::scenario::Protocol::Shake {
        return None;
    }
    sensor(dataset, SensorKind::Accelerometer)?;
    let range_g = match sensor_truth(dataset, SensorKind::Accelerometer) {
        Some(t) => t.range,
        None => dataset.scenario.accelerometer.as_ref()?.range,
    };
    let Some(series) = dataset
        .series
        .iter()
        .find(|s| s.kind == Some(SensorKind::Accelerometer))
    else {
        return Some(Err(
            "the accelerometer's samples were not read: the shaker fit needs them".into(),
        ));
    };
    Some(crate::estimate::shake::estimate(
        &dataset.scenario.arm,
        dataset.scenario.seed,
        series,
        dataset.scenario.gravity_mps2,
        range_g,
    ))
}

/// The hand-held calibration's checks of every sensor with truth, not made: `why` the
/// calibration's own error.
fn hand_not_made(
    dataset: &Dataset,
    truth: &std::collections::BTreeMap<SensorKind, crate::sensor::SensorTruth>,
    why: &str,
) -> Vec<Check> {
    use crate::validate::check::{CheckId, Estimator, Part, Quantity};
    let estimator = match dataset.scenario.arm.protocol {
        crate::scenario::Protocol::MultiPosition => Estimator::MultiPosition,
        _ => Estimator::Ferraris,
    };
    truth
        .keys()
        .map(|&kind| {
            Check::not_made(
                CheckId::new(kind, estimator, Quantity::Scale, Part::Whole),
                Status::NotApplicable(format!(
                    "the hand-held calibration could not be made on these data: {why}"
                )),
            )
        })
        .collect()
}

/// The hand-held calibration of a dataset of protocol `ferraris` or `multi_position`
/// (None for the others, or without the samples), with the uncertainty of `noise` or,
/// without it, of the data.
pub fn hand_calibration(
    dataset: &Dataset,
    noise: Option<&crate::estimate::hand::NoiseModel>,
) -> Option<Result<crate::estimate::hand::HandCalibration, String>> {
    use crate::estimate::{hand, statics};
    let protocol = match dataset.scenario.arm.protocol {
        crate::scenario::Protocol::Ferraris => hand::HandProtocol::Ferraris,
        crate::scenario::Protocol::MultiPosition => hand::HandProtocol::MultiPosition,
        _ => return None,
    };
    let accel = dataset
        .series
        .iter()
        .find(|s| s.kind == Some(SensorKind::Accelerometer))?;
    let gyro = dataset
        .series
        .iter()
        .find(|s| s.kind == Some(SensorKind::Gyroscope));
    let seg = match statics::detect(accel, gyro, &statics::Settings::default()) {
        Ok(s) => s,
        Err(e) => return Some(Err(e.to_string())),
    };
    Some(
        match protocol {
            hand::HandProtocol::Ferraris => hand::ferraris(accel, gyro, &seg, noise),
            hand::HandProtocol::MultiPosition => hand::multi_position(accel, gyro, &seg, noise),
        }
        .map_err(|e| e.to_string()),
    )
}

/// The hand-held calibration's checks with those of a saturated sensor listed not
/// applicable, with the reason: a reading at a converter's rail (from the truth's range
/// and step) is the range, not the motion. An accelerometer at its rail anywhere in the
/// record takes the gyroscope's checks too (its turns are judged against the
/// accelerometer's statics); a gyroscope at its rail takes its own.
fn saturated_hand_checks(dataset: &Dataset, (made, mut not): CheckLists) -> CheckLists {
    let at_rail = |k: SensorKind| {
        let t = sensor_truth(dataset, k)?;
        let [lo, hi] = crate::estimate::reference::Rails::of(t.range, t.lsb);
        let s = dataset.series.iter().find(|s| s.kind == Some(k))?;
        let n = s
            .meas
            .iter()
            .filter(|m| m.iter().any(|v| *v <= lo || *v >= hi))
            .count();
        (n > 0).then_some(n)
    };
    let (accel, gyro) = (
        at_rail(SensorKind::Accelerometer),
        at_rail(SensorKind::Gyroscope),
    );
    let reason = |k: SensorKind| match (k, accel, gyro) {
        (_, Some(n), _) => Some(format!(
            "hand-held calibration: {n} accelerometer reading(s) at the converter's rail: a saturated reading is the range, not gravity{}",
            if k == SensorKind::Gyroscope {
                " (the gyroscope's turns are judged against the accelerometer's statics)"
            } else {
                ""
            }
        )),
        (SensorKind::Gyroscope, None, Some(n)) => Some(format!(
            "hand-held calibration: {n} gyroscope reading(s) at the converter's rail: a saturated rate is the range, not the motion"
        )),
        _ => None,
    };
    let mut kept = Vec::new();
    for m in made {
        match reason(m.id.sensor) {
            Some(why) => not.push(Check::not_made(m.id, Status::NotApplicable(why))),
            None => kept.push(m),
        }
    }
    (kept, not)
}

/// Every estimator on one sensor: `steady` is its steady part (`left_out` segments
/// dropped), `data` the full record (for the long static stretch). Fails only where the
/// thesis benchmark does (no steady segment): the others are then not run either.
fn analyze_sensor(
    dataset: &Dataset,
    data: &SensorData,
    steady: &SensorData,
    left_out: usize,
) -> Result<Benchmark, benchmark::BenchmarkError> {
    let truth = sensor_truth(dataset, data.kind);
    let mut b = benchmark::benchmark(steady, data.kind, truth.map(|t| t.lsb), left_out)?;
    // A gyroscope's g-sensitivity is fitted against the accelerometer on the same arm.
    let riding = (data.kind == SensorKind::Gyroscope)
        .then(|| sensor(dataset, SensorKind::Accelerometer))
        .flatten();
    match full_calibration(data.kind, steady, riding) {
        Ok(c) => b.calibration = Some(c),
        Err(why) => b.calibration_not_applicable = Some(why.to_string()),
    }
    b.terms = crate::estimate::terms::estimate_terms(dataset, data, steady);
    if let (Some(cal), Some(rate)) = (&b.calibration, dataset.rate_hz(data.kind)) {
        match crate::estimate::terms::estimate_temperature(&dataset.scenario, rate, cal, steady) {
            Some(Ok(t)) => b.terms.temperature = Some(t),
            Some(Err(why)) => b.terms.temperature_not_applicable = Some(why),
            None => {}
        }
        // The ramps are in segments the steady analysis leaves out: the full record.
        if data.kind == SensorKind::Gyroscope {
            b.terms.time_offset = crate::estimate::terms::estimate_time_offset(
                &dataset.scenario,
                rate,
                cal,
                data,
                riding,
            )
            .ok();
        }
    }
    if let (Some(rec), Some(rate)) = (&data.longest_static, dataset.rate_hz(data.kind)) {
        // Two independent passes over the long record, side by side.
        let (allan, dead_reckoning) = rayon::join(
            || allan::allan_report(rec.segment, &rec.samples, rate),
            || {
                (data.kind == SensorKind::Gyroscope)
                    .then(|| gyro_dead_reckoning(dataset, &b, rec, rate))
                    .flatten()
            },
        );
        b.allan = Some(allan);
        b.dead_reckoning = dead_reckoning;
    }
    Ok(b)
}

/// The full calibration of one sensor's steady segments. An accelerometer is calibrated
/// on its segments at rest (gravity alone: a steady rotation about the vertical adds the
/// lever arm's centripetal term, which the model does not have); a gyroscope on all its
/// steady segments, with the g-sensitivity where `riding` (the accelerometer on the same
/// arm) has every one of them.
///
/// # Errors
/// The reason, "not applicable: ...", when the segments do not determine the model.
pub fn full_calibration(
    kind: SensorKind,
    steady: &SensorData,
    riding: Option<&SensorData>,
) -> Result<Calibration, crate::estimate::calibration::CalibrationError> {
    let segs = &steady.segments;
    let truths: Vec<Vector3<f64>> = segs.iter().map(|s| s.mean_true).collect();
    let means: Vec<Vector3<f64>> = segs.iter().map(|s| s.mean_meas).collect();
    // Horn's rotation as the thesis benchmark found it (the same deterministic solve on
    // the same means), for how far the calibration's rotation is from it.
    let horn = horn::horn(&truths, &means).ok();
    let used: Vec<usize> = (0..segs.len())
        .filter(|&i| kind == SensorKind::Gyroscope || segs[i].rate_dps == 0.0)
        .collect();
    let pick = |v: &[Vector3<f64>]| used.iter().map(|&i| v[i]).collect::<Vec<_>>();
    let accel = riding
        .and_then(|a| benchmark::accel_means(segs, a))
        .map(|a| pick(&a));
    let mut c = crate::estimate::calibration::calibrate(
        &pick(&truths),
        &pick(&means),
        kind == SensorKind::Accelerometer,
        accel.as_deref(),
        horn.as_ref(),
    )?;
    c.used = used;
    Ok(c)
}

fn sensor(dataset: &Dataset, kind: SensorKind) -> Option<&SensorData> {
    dataset.sensors.iter().find(|s| s.kind == kind)
}

fn sensor_truth(dataset: &Dataset, kind: SensorKind) -> Option<&crate::sensor::SensorTruth> {
    dataset.manifest.truth.as_ref()?.get(&kind)
}

/// Dead reckoning on the gyroscope's long stretch where it is static (zero true rate),
/// with the accelerometer's tilt where it holds the same segment.
fn gyro_dead_reckoning(
    dataset: &Dataset,
    gyro: &Benchmark,
    rec: &LongRecord,
    rate: f64,
) -> Option<DeadReckoning> {
    let seg = gyro.per_segment.iter().find(|s| s.segment == rec.segment)?;
    if seg.mean_true.iter().any(|w| *w != 0.0) {
        return None;
    }
    let g = tilt::gravity_in_arm(seg.phi_deg, seg.psi_deg, seg.theta_deg);
    let accel = sensor(dataset, SensorKind::Accelerometer).and_then(|d| {
        let r = d
            .longest_static
            .as_ref()
            .filter(|r| r.segment == rec.segment)?;
        let s = d.segments.iter().find(|s| s.segment == rec.segment)?;
        let rate = dataset.rate_hz(SensorKind::Accelerometer)?;
        Some((r.samples.as_slice(), rate, s.mean_true))
    });
    dead_reckoning::dead_reckoning(rec.segment, rec.first_row, &rec.samples, rate, g, accel)
}
