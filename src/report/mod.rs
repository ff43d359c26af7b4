//! Reports: `report.json` (stable keys, full precision, values in the manifest's unit),
//! `report.md` (tables laid out like the thesis' Tables 3.1-3.4), the thesis' figures as
//! SVG ([`figures`]) and one self-contained `report.html` ([`html`]). Writers return bytes
//! or text; the caller writes the files.

pub mod figures;
pub mod html;
pub mod markdown;
pub mod sections;
pub mod table;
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

/// `imu.yaml` in the layout of Kalibr's IMU configuration (flat keys, SI units), where a
/// sensor has an Allan record: noise densities and random walks from its identified terms,
/// the root-mean-square over the three axes. `None` when no sensor has one.
pub fn imu_yaml(report: &Report, gravity_mps2: f64) -> Option<String> {
    use std::fmt::Write;
    let rms = |c: [Option<f64>; 3]| -> Option<f64> {
        let v: Vec<f64> = c.into_iter().collect::<Option<Vec<f64>>>()?;
        Some((v.iter().map(|x| x * x).sum::<f64>() / 3.0).sqrt())
    };
    let mut out = String::from(
        "# imubench: noise terms identified from the Allan deviation of the longest static stretch\n",
    );
    let mut rate = None;
    for (name, b, to_si, nd_unit, rw_unit) in [
        (
            "accelerometer",
            report.accelerometer.as_ref(),
            gravity_mps2,
            "m/s^2/sqrt(Hz)",
            "m/s^3/sqrt(Hz)",
        ),
        (
            "gyroscope",
            report.gyroscope.as_ref(),
            std::f64::consts::PI / 180.0,
            "rad/s/sqrt(Hz)",
            "rad/s^2/sqrt(Hz)",
        ),
    ] {
        let Some(a) = b.and_then(|b| b.allan.as_ref()) else {
            continue;
        };
        rate = Some(a.rate_hz);
        let axes =
            |f: fn(&crate::estimate::allan::AxisCurve) -> Option<f64>| [f(&a.x), f(&a.y), f(&a.z)];
        match rms(axes(|c| c.white_noise_density)) {
            Some(n) => {
                let _ = writeln!(out, "{name}_noise_density: {}  # [{nd_unit}]", n * to_si);
            }
            None => {
                let _ = writeln!(
                    out,
                    "# {name}_noise_density: not identified (no slope -1/2 part on some axis)"
                );
            }
        }
        match rms(axes(|c| c.random_walk)) {
            Some(k) => {
                let _ = writeln!(out, "{name}_random_walk: {}  # [{rw_unit}]", k * to_si);
            }
            None => {
                let _ = writeln!(
                    out,
                    "# {name}_random_walk: not identified (no slope +1/2 part on some axis: record longer)"
                );
            }
        }
    }
    let rate = rate?;
    let _ = writeln!(out, "rostopic: /imu0\nupdate_rate: {rate}  # [Hz]");
    Some(out)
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
        // A gyroscope's g-sensitivity is fitted against the accelerometer on the same arm.
        let riding = (data.kind == SensorKind::Gyroscope)
            .then(|| {
                dataset
                    .sensors
                    .iter()
                    .find(|s| s.kind == SensorKind::Accelerometer)
            })
            .flatten();
        match crate::estimate::benchmark::benchmark(
            &steady,
            &unit,
            t.map(|t| t.lsb),
            left_out,
            riding,
        ) {
            Ok(mut b) => {
                let rate = t
                    .map(|t| t.rate_hz)
                    .or_else(|| m.scenario[data.kind.key()]["rate_hz"].as_f64());
                if let (Some(rec), Some(rate)) = (&data.longest_static, rate) {
                    b.allan = Some(crate::estimate::allan::allan_report(
                        rec.segment,
                        &rec.samples,
                        rate,
                    ));
                    if data.kind == SensorKind::Gyroscope {
                        b.dead_reckoning = dead_reckoning(dataset, &b, rec, rate);
                    }
                }
                benches.push((steady, b))
            }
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

/// Dead reckoning on the gyroscope's long stretch where it is static (zero true rate),
/// with the accelerometer's tilt where it holds the same segment.
fn dead_reckoning(
    dataset: &crate::dataset::read::Dataset,
    gyro: &Benchmark,
    rec: &crate::dataset::read::LongRecord,
    rate: f64,
) -> Option<crate::estimate::dead_reckoning::DeadReckoning> {
    use crate::scenario::SensorKind;
    let seg = gyro.per_segment.iter().find(|s| s.segment == rec.segment)?;
    if seg.mean_true.iter().any(|w| *w != 0.0) {
        return None;
    }
    let g = crate::estimate::tilt::gravity_in_arm(seg.phi_deg, seg.psi_deg, seg.theta_deg);
    let m = &dataset.manifest;
    let accel = dataset
        .sensors
        .iter()
        .find(|d| d.kind == SensorKind::Accelerometer)
        .and_then(|d| {
            let r = d
                .longest_static
                .as_ref()
                .filter(|r| r.segment == rec.segment)?;
            let s = d.segments.iter().find(|s| s.segment == rec.segment)?;
            let rate = m
                .truth
                .as_ref()
                .and_then(|t| t.get(SensorKind::Accelerometer.key()))
                .map(|t| t.rate_hz)
                .or_else(|| m.scenario[SensorKind::Accelerometer.key()]["rate_hz"].as_f64())?;
            Some((r.samples.as_slice(), rate, s.mean_true))
        });
    crate::estimate::dead_reckoning::dead_reckoning(
        rec.segment,
        rec.first_row,
        &rec.samples,
        rate,
        g,
        accel,
    )
}
