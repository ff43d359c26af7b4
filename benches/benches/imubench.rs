//! Seeded, fixed-input benchmarks with throughput figures (samples/s, pairs/s, rows/s).
//! `cd benches && cargo bench`; docs/performance.md records the figures of this machine.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use imubench::scenario::{self, Loaded, SensorKind};
use imubench::sensor::SensorTruth;
use imubench_benches::{ACCEL_ALL, GYRO_ALL, chains, hold, load, simulate_all};
use nalgebra::{UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use std::hint::black_box;
use std::path::Path;

fn error_chain(c: &mut Criterion) {
    let mut g = c.benchmark_group("error_chain");
    for (name, sensors) in chains() {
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
        let loaded = preset(name);
        g.bench_function(name, |b| {
            b.iter(|| {
                let tmp = tempfile::tempdir().unwrap();
                let dir = tmp.path().join("d");
                imubench::pipeline::write_dataset(&loaded, &dir).unwrap();
                imubench::cli::analyze::analyze_dir(&dir, 0.99).unwrap()
            })
        });
    }
    g.finish();
}

/// The virtual arm alone: commanded and actual state (repeatability, settling) of a
/// ramped rotation at 200 Hz, without any sensor.
fn virtual_arm(c: &mut Criterion) {
    let loaded = load(
        "[scenario]\nname = \"b\"\nseed = 1\n[arm]\nprotocol = \"segments\"\nrepeatability_deg = 0.01\nsettling = { amplitude_deg = 0.5, frequency_hz = 3.0, decay_s = 0.2 }\n[[arm.segments]]\nkind = \"rotation\"\nduration_s = 100.0\nphi_deg = 30.0\npsi_deg = -45.0\nrate_dps = 90.0\nramp_s = 0.3\n[accelerometer]\nrange_g = 4.0\nbits = 16\nrate_hz = 200.0\n",
    );
    let arm_spec = &loaded.scenario.arm;
    let seg = &arm_spec.segments[0];
    let imp = imubench::arm::imperfection(arm_spec, 1, 0);
    let taus: Vec<f64> = (0..20_000).map(|k| k as f64 / 200.0).collect();
    let mut g = c.benchmark_group("arm");
    g.throughput(Throughput::Elements(taus.len() as u64));
    g.bench_function("rotation_with_settling", |b| {
        b.iter(|| {
            for &tau in &taus {
                let cmd = imubench::arm::commanded(seg, tau);
                black_box(imubench::arm::actual(
                    &cmd,
                    &imp,
                    arm_spec.settling.as_ref(),
                    tau,
                ));
            }
        })
    });
    g.finish();
}

fn preset(name: &str) -> Loaded {
    let path = format!("{}/../scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    scenario::load(Path::new(&path), &[]).unwrap()
}

/// The thesis statistics of a dataset already in memory (segment means, Horn, tilt,
/// validation): `analysis::analyze`, per segment.
fn thesis_statistics(c: &mut Criterion) {
    let mut g = c.benchmark_group("statistics");
    for name in ["thesis-iphone4-accel", "thesis-iphone4-gyro"] {
        let ds = imubench::pipeline::simulate_in_memory(&preset(name));
        let segments: usize = ds.sensors.iter().map(|s| s.segments.len()).sum();
        g.throughput(Throughput::Elements(segments as u64));
        g.bench_function(name, |b| {
            b.iter(|| imubench::analysis::analyze(black_box(&ds), 0.99).unwrap())
        });
        // A first analysis, as `imubench analyze` runs it: on a fresh pool of 2 threads,
        // whose thread-local memo of quantized moments is empty (the pool's start is not
        // timed).
        g.bench_function(format!("{name}/first"), |b| {
            b.iter_custom(|iters| {
                let mut total = std::time::Duration::ZERO;
                for _ in 0..iters {
                    let pool = rayon::ThreadPoolBuilder::new()
                        .num_threads(2)
                        .build()
                        .unwrap();
                    let t0 = std::time::Instant::now();
                    pool.install(|| black_box(imubench::analysis::analyze(&ds, 0.99).unwrap()));
                    total += t0.elapsed();
                }
                total
            })
        });
    }
    g.finish();
}

/// EuRoC export of a written two-sensor dataset (100 s at 200 Hz): rows per second.
fn euroc_writing(c: &mut Criterion) {
    let loaded = hold(100.0, &format!("{ACCEL_ALL}{GYRO_ALL}"));
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("d");
    imubench::pipeline::write_dataset(&loaded, &dir).unwrap();
    let mut g = c.benchmark_group("euroc");
    g.sample_size(10);
    g.throughput(Throughput::Elements(20_000));
    g.bench_function("write_20k_rows", |b| {
        b.iter(|| imubench::dataset::euroc::write(&dir, 9.81).unwrap())
    });
    g.finish();
}

/// Issue 17: a one-sensor dataset written to disk (accelerometer, every term, 1000 s at
/// 200 Hz) on a pool of 1 and of 2 threads: the batch pipeline's speed-up is the ratio.
fn one_sensor_generation(c: &mut Criterion) {
    let loaded = hold(1000.0, ACCEL_ALL);
    let tmp = tempfile::tempdir().unwrap();
    let mut g = c.benchmark_group("generate_one_sensor");
    g.sample_size(10);
    g.throughput(Throughput::Elements(200_000));
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let dir = tmp.path().join(format!("t{threads}"));
        g.bench_function(format!("threads_{threads}"), |b| {
            b.iter(|| {
                let _ = std::fs::remove_dir_all(&dir);
                std::fs::create_dir(&dir).unwrap();
                pool.install(|| imubench::pipeline::write_into(&loaded, &dir).unwrap())
            })
        });
    }
    g.finish();
}

/// Issue 17: EuRoC export of 200 000 paired rows (1000 s at 200 Hz, both sensors).
fn euroc_writing_large(c: &mut Criterion) {
    let loaded = hold(1000.0, &format!("{ACCEL_ALL}{GYRO_ALL}"));
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("d");
    imubench::pipeline::write_dataset(&loaded, &dir).unwrap();
    let mut g = c.benchmark_group("euroc");
    g.sample_size(10);
    g.throughput(Throughput::Elements(200_000));
    g.bench_function("write_200k_rows", |b| {
        b.iter(|| imubench::dataset::euroc::write(&dir, 9.81).unwrap())
    });
    g.finish();
    // During generation (issue 17): the EuRoC rows made from the simulated batches. The
    // export's own cost is `with_euroc` minus `plain`.
    let mut with_euroc = loaded.clone();
    with_euroc.scenario.euroc = true;
    let mut g = c.benchmark_group("generate_2x200k_rows");
    g.sample_size(10);
    g.throughput(Throughput::Elements(200_000));
    for (name, l) in [("plain", &loaded), ("with_euroc", &with_euroc)] {
        let out = tmp.path().join(name);
        g.bench_function(name, |b| {
            b.iter(|| {
                let _ = std::fs::remove_dir_all(&out);
                std::fs::create_dir(&out).unwrap();
                imubench::pipeline::write_into(l, &out).unwrap()
            })
        });
    }
    g.finish();
}

/// Issue 17: `--compress zstd` against plain CSV, writing and reading back 200 000 rows
/// per sensor (both sensors, 1000 s at 200 Hz): rows per second over both sensors.
fn zstd_files(c: &mut Criterion) {
    use imubench::dataset::Compression;
    let loaded = hold(1000.0, &format!("{ACCEL_ALL}{GYRO_ALL}"));
    let tmp = tempfile::tempdir().unwrap();
    let mut g = c.benchmark_group("compression");
    g.sample_size(10);
    g.throughput(Throughput::Elements(400_000));
    for (name, compression) in [("plain", Compression::None), ("zstd", Compression::Zstd)] {
        let exports = imubench::pipeline::Exports {
            compression,
            ..Default::default()
        };
        let dir = tmp.path().join(name);
        g.bench_function(format!("write_{name}"), |b| {
            b.iter(|| {
                let _ = std::fs::remove_dir_all(&dir);
                imubench::pipeline::write_dataset_with_exports(&loaded, &dir, &exports, &|_, _| {})
                    .unwrap()
            })
        });
        g.bench_function(format!("read_{name}"), |b| {
            b.iter(|| imubench::dataset::read::read_dataset(&dir).unwrap())
        });
    }
    g.finish();
}

/// One sweep unit (simulate in memory, report, metrics) of the `whatif-bits` settings.
fn sweep_unit(c: &mut Criterion) {
    let path = format!(
        "{}/../scenarios/whatif-bits.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap();
    let req = imubench::sweep::Request {
        sets: vec![],
        seed: None,
        vary: vec![],
        trials: Some(1),
        metrics: vec![],
        shard: None,
        confidence: 0.99,
    };
    let plan = imubench::sweep::Plan::new(&text, Path::new(&path), &req).unwrap();
    let mut g = c.benchmark_group("sweep");
    g.sample_size(10);
    g.bench_function("whatif_bits_one_unit", |b| {
        b.iter(|| plan.run_unit(0, 1).unwrap())
    });
    g.finish();
}

criterion_group!(
    benches,
    error_chain,
    horn,
    csv_rows,
    thesis_runs,
    virtual_arm,
    thesis_statistics,
    euroc_writing,
    sweep_unit
);
criterion_group!(
    issue17_benches,
    one_sensor_generation,
    euroc_writing_large,
    zstd_files
);
criterion_main!(benches, allan_benches, issue17_benches);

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
