//! Seeded, fixed-input benchmarks with throughput figures (samples/s, pairs/s, rows/s).
//! `cd benches && cargo bench`; docs/performance.md records the figures of this machine.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use imubench::scenario::{self, Loaded, SensorKind};
use imubench::sensor::SensorTruth;
use nalgebra::{UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use std::hint::black_box;
use std::path::Path;

fn load(text: &str) -> Loaded {
    scenario::load_str(text, Path::new("bench.toml"), &[]).unwrap()
}

/// One static hold of `seconds` at 200 Hz with the given sensor tables.
fn hold(seconds: f64, sensors: &str) -> Loaded {
    load(&format!(
        "[scenario]\nname = \"b\"\nseed = 1\n[arm]\nprotocol = \"segments\"\n[[arm.segments]]\nkind = \"hold\"\nduration_s = {seconds}\nphi_deg = 10.0\ntheta_deg = 20.0\n{sensors}"
    ))
}

const ACCEL_WHITE: &str =
    "[accelerometer]\nrange_g = 4.0\nbits = 16\nrate_hz = 200.0\nnoise_density_ug_rthz = 100.0\n";
const ACCEL_ALL: &str = "[accelerometer]\nrange_g = 4.0\nbits = 16\nrate_hz = 200.0\nnoise_density_ug_rthz = 100.0\nbias_mg = [5.0, -3.0, 1.0]\nscale_ppm = [1000.0, -500.0, 200.0]\nmisalignment_deg = [1.0, -2.0, 0.5]\nnonorthogonality_deg = [0.1, 0.2, -0.1]\nbias_field = { degree = 3, rms_mg = 10.0 }\nrandom_walk_ug_rths = 20.0\nbias_instability = { std_mg = 0.1, correlation_time_s = 100.0 }\n";
const GYRO_ALL: &str = "[gyroscope]\nrange_dps = 2000.0\nbits = 16\nrate_hz = 200.0\nnoise_density_mdps_rthz = 5.0\nbias_dps = [0.1, -0.2, 0.05]\nscale_ppm = 1000.0\nmisalignment_deg = [0.5, 0.5, -0.5]\nnonorthogonality_deg = [0.1, 0.1, 0.1]\nbias_field = { degree = 2, rms_dps = 0.02 }\ng_sensitivity_dps_per_g = [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.01]]\nrandom_walk_dps_rths = 0.001\nbias_instability = { std_dps = 0.01, correlation_time_s = 100.0 }\n";

/// Simulates every sensor, discarding the rows: the error chain and arm, no I/O.
fn simulate_all(loaded: &Loaded) -> u64 {
    let mut n = 0;
    for spec in loaded.scenario.sensors() {
        let truth = SensorTruth::resolve(spec, loaded.scenario.seed);
        n += imubench::generate::simulate::<()>(&loaded.scenario, spec.kind, &truth, |r| {
            black_box(r);
            Ok(())
        })
        .unwrap();
    }
    n
}

fn error_chain(c: &mut Criterion) {
    let mut g = c.benchmark_group("error_chain");
    for (name, sensors) in [
        ("accel_white_noise", ACCEL_WHITE.to_string()),
        ("accel_every_term", ACCEL_ALL.to_string()),
        ("gyro_every_term", GYRO_ALL.to_string()),
        ("six_axis_every_term", format!("{ACCEL_ALL}{GYRO_ALL}")),
    ] {
        let loaded = hold(1000.0, &sensors); // 200 000 samples per sensor
        let samples = simulate_all(&loaded);
        g.throughput(Throughput::Elements(samples));
        g.bench_function(name, |b| b.iter(|| simulate_all(&loaded)));
    }
    g.finish();
}

fn horn(c: &mut Criterion) {
    let mut g = c.benchmark_group("horn");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let r = UnitQuaternion::from_scaled_axis(Vector3::new(0.3, -1.1, 0.7));
    for n in [1_000usize, 10_000, 100_000, 1_000_000] {
        let truth: Vec<Vector3<f64>> = (0..n)
            .map(|_| {
                let v: [f64; 3] = std::array::from_fn(|_| StandardNormal.sample(&mut rng));
                Vector3::from(v).normalize()
            })
            .collect();
        let meas: Vec<Vector3<f64>> = truth
            .iter()
            .map(|t| {
                let e: [f64; 3] = std::array::from_fn(|_| {
                    let z: f64 = StandardNormal.sample(&mut rng);
                    1e-3 * z
                });
                r * t + Vector3::from(e)
            })
            .collect();
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| imubench::estimate::horn(black_box(&truth), black_box(&meas)).unwrap())
        });
    }
    g.finish();
}

fn csv_rows(c: &mut Criterion) {
    let loaded = hold(500.0, ACCEL_ALL);
    let truth = SensorTruth::resolve(loaded.scenario.accelerometer.as_ref().unwrap(), 1);
    let mut rows = Vec::new();
    imubench::generate::simulate::<()>(&loaded.scenario, SensorKind::Accelerometer, &truth, |r| {
        rows.push(*r);
        Ok(())
    })
    .unwrap();
    let mut g = c.benchmark_group("csv");
    g.throughput(Throughput::Elements(rows.len() as u64));
    g.bench_function("format_rows", |b| {
        b.iter(|| {
            let mut w = imubench::dataset::csv::RowWriter::default();
            let mut out = Vec::with_capacity(rows.len() * 160);
            for r in &rows {
                w.push(&mut out, r);
            }
            out.len()
        })
    });
    g.finish();
}

fn thesis_runs(c: &mut Criterion) {
    let mut g = c.benchmark_group("run");
    g.sample_size(10);
    for name in [
        "thesis-iphone4-accel",
        "thesis-n97-accel",
        "thesis-iphone4-gyro",
    ] {
        let path = format!("{}/../scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        let loaded = scenario::load(Path::new(&path), &[]).unwrap();
        g.bench_function(name, |b| {
            b.iter(|| {
                let tmp = tempfile::tempdir().unwrap();
                let dir = tmp.path().join("d");
                imubench::dataset::write_dataset(&loaded, &dir).unwrap();
                imubench::cli::analyze::analyze_dir(&dir, 0.99).unwrap()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, error_chain, horn, csv_rows, thesis_runs);
criterion_main!(benches, allan_benches);

fn allan(c: &mut Criterion) {
    let mut g = c.benchmark_group("allan_octave");
    g.sample_size(10);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    for n in [100_000usize, 1_000_000, 10_000_000] {
        let y: Vec<f64> = (0..n).map(|_| StandardNormal.sample(&mut rng)).collect();
        let factors = imubench::estimate::allan::octave_factors(n);
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                imubench::estimate::allan::overlapping_adev(black_box(&y), 200.0, &factors, 0.95)
            })
        });
    }
    g.finish();
}

criterion_group!(allan_benches, allan);
