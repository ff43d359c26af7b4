//! Reading and analysis of written datasets (issue 17): a sensor CSV read and reduced
//! (rows/s), and the whole analysis of a dataset from its files (rows/s).
//! `cd benches && cargo bench --bench reading -- --warm-up-time 1 --measurement-time 3`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use imubench::scenario::SensorKind;
use imubench_benches::{ACCEL_ALL, GYRO_ALL, hold};
use std::hint::black_box;

/// A two-sensor static hold of 1000 s at 200 Hz (2 x 200 000 rows, 38 MB), written once.
fn dataset() -> (tempfile::TempDir, std::path::PathBuf) {
    let loaded = hold(1000.0, &format!("{ACCEL_ALL}{GYRO_ALL}"));
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("d");
    imubench::pipeline::write_dataset(&loaded, &dir).unwrap();
    (tmp, dir)
}

fn reading(c: &mut Criterion) {
    let (_tmp, dir) = dataset();
    let mut g = c.benchmark_group("reading");
    g.sample_size(10);
    g.throughput(Throughput::Elements(200_000));
    let accel = dir.join("accel.csv");
    g.bench_function("accel_csv_200k_rows", |b| {
        b.iter(|| {
            imubench::dataset::read::read_sensor(black_box(&accel), SensorKind::Accelerometer)
                .unwrap()
        })
    });
    g.throughput(Throughput::Elements(400_000));
    g.bench_function("dataset_2x200k_rows", |b| {
        b.iter(|| imubench::dataset::read::read_dataset(black_box(&dir)).unwrap())
    });
    // Reading, every estimator and the validation (no report files written).
    g.bench_function("read_and_analyze_2x200k_rows", |b| {
        b.iter(|| {
            let ds = imubench::dataset::read::read_dataset(black_box(&dir)).unwrap();
            imubench::analysis::analyze(&ds, 0.99).unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, reading);
criterion_main!(benches);
