//! Reports: `report.json` (stable keys, full precision, values in the manifest's unit),
//! `report.md` (tables laid out like the thesis' Tables 3.1-3.4), the thesis' figures as
//! SVG ([`figures`]) and one self-contained `report.html` ([`html`]). Writers return bytes
//! or text; the caller writes the files.

pub mod figures;
pub mod html;
pub mod markdown;
pub mod thesis;

use crate::estimate::benchmark::Benchmark;
use crate::validate::Validation;
use serde::Serialize;

/// The report of one dataset.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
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
    pub not_applicable: Vec<String>,
    /// Validation against the truth (synthetic datasets); null for a recording.
    pub validation: Option<Validation>,
}

/// `report.json` bytes.
pub fn to_json(report: &Report) -> Vec<u8> {
    let mut v = serde_json::to_vec_pretty(report).expect("a report always serialises");
    v.push(b'\n');
    v
}

/// Runs the thesis benchmark on every sensor of a dataset and validates it where the
/// manifest has truth.
pub fn build(dataset: &crate::dataset::read::Dataset, confidence: f64) -> Result<Report, String> {
    use crate::scenario::SensorKind;
    let m = &dataset.manifest;
    let truth = m.truth.as_ref();
    let mut benches = Vec::new();
    let mut not_applicable = Vec::new();
    for data in &dataset.sensors {
        let t = truth.and_then(|t| t.get(data.kind.key()));
        let unit = t
            .map(|t| t.unit.clone())
            .unwrap_or_else(|| data.kind.unit().to_string());
        let (steady, left_out) = data.steady();
        match crate::estimate::benchmark::benchmark(&steady, &unit, t.map(|t| t.lsb), left_out) {
            Ok(b) => benches.push((steady, b)),
            Err(why) => not_applicable.push(format!("{}: {why}", data.kind.key())),
        }
    }
    let validation = m
        .truth
        .as_ref()
        .map(|t| crate::validate::validate(t, &m.scenario, &benches, confidence));
    let take = |k: SensorKind| {
        benches
            .iter()
            .find(|(data, _)| data.kind == k)
            .map(|(_, b)| b.clone())
    };
    let meta = &m.scenario["scenario"];
    Ok(Report {
        report_version: 1,
        imubench_version: env!("CARGO_PKG_VERSION").to_string(),
        scenario: meta["name"].as_str().unwrap_or("").to_string(),
        description: meta["description"].as_str().unwrap_or("").to_string(),
        seed: m.seed,
        accelerometer: take(SensorKind::Accelerometer),
        gyroscope: take(SensorKind::Gyroscope),
        not_applicable,
        validation,
    })
}
