//! Entry points that take arbitrary bytes, shared by the fuzz targets (`fuzz/`) and their
//! regression tests (`tests/fuzz_regressions.rs`): each must return, never panic or hang.

use crate::estimate::{horn, pearson, tilt};
use crate::scenario::SensorKind;
use nalgebra::Vector3;
use std::path::Path;

/// Any text as a scenario file (a first line `--set PATH=VALUE` is applied as an override);
/// a scenario that loads and has at most 20000 samples is simulated.
pub fn scenario_bytes(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let (set, body) = match text.split_once('\n') {
        Some((first, rest)) if first.starts_with("--set ") => (vec![first[6..].to_string()], rest),
        _ => (vec![], text),
    };
    let Ok(loaded) = crate::scenario::load_str(body, Path::new("fuzz.toml"), &set) else {
        return;
    };
    if loaded.scenario.total_samples() > 20_000 {
        return;
    }
    for spec in loaded.scenario.sensors() {
        let truth = crate::sensor::SensorTruth::resolve(spec, loaded.scenario.seed);
        let _ = crate::generate::simulate::<()>(&loaded.scenario, spec.kind, &truth, |_| Ok(()));
    }
}

/// Any bytes as an accelerometer CSV, then the benchmark of what it holds.
pub fn dataset_bytes(data: &[u8]) {
    let Ok(d) = crate::dataset::read::read_sensor_from(
        data,
        Path::new("fuzz.csv"),
        SensorKind::Accelerometer,
    ) else {
        return;
    };
    let (steady, left_out) = d.steady();
    if crate::estimate::benchmark::benchmark(
        &steady,
        SensorKind::Accelerometer,
        Some(1e-3),
        left_out,
    )
    .is_ok()
    {
        let _ = crate::analysis::full_calibration(SensorKind::Accelerometer, &steady, None);
    }
}

/// Any f64 bit patterns (NaN and infinities included) into Horn, the tilt estimator,
/// roll/pitch and the correlation.
pub fn estimator_bytes(data: &[u8]) {
    let values: Vec<f64> = data
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
        .collect();
    let vecs: Vec<Vector3<f64>> = values
        .chunks_exact(3)
        .map(|c| Vector3::new(c[0], c[1], c[2]))
        .collect();
    let (a, b) = vecs.split_at(vecs.len() / 2);
    let n = a.len().min(b.len());
    let _ = horn(&a[..n], &b[..n]);
    for v in &vecs {
        if let Some(t) = tilt::tilt_from_gravity(v, v.z) {
            let _ = tilt::nearest_equivalent(t.phi_deg, t.theta_deg, v.x, v.y);
            let _ = tilt::residual_rotation(t.phi_deg, t.theta_deg, v.x, v.y, v.z);
        }
        let _ = tilt::roll_pitch(v);
    }
    let (x, y) = values.split_at(values.len() / 2);
    let m = x.len().min(y.len());
    let _ = pearson(&x[..m], &y[..m]);
}

/// Any bytes as a dataset's `manifest.json` beside a small valid accelerometer file, read
/// as `analyze` reads it (format version, trailing text, scenario and truth checked).
pub fn manifest_bytes(data: &[u8]) {
    let Ok(dir) = tempfile_dir() else {
        return;
    };
    let ok = std::fs::write(dir.join("manifest.json"), data).is_ok()
        && std::fs::write(
            dir.join("accel.csv"),
            format!(
                "{}\n0,0,0,0,0,0,1,0,0,1,0,0,1,0,0,0\n",
                crate::dataset::csv::HEADER
            ),
        )
        .is_ok();
    if ok {
        let _ = crate::dataset::read::read_dataset(&dir);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A fresh private directory for one fuzz input (no crate beyond std in the library).
fn tempfile_dir() -> std::io::Result<std::path::PathBuf> {
    use std::sync::atomic::{AtomicU64, Ordering};
    static N: AtomicU64 = AtomicU64::new(0);
    let dir = std::env::temp_dir().join(format!(
        "imubench-fuzz-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&dir)?;
    Ok(dir)
}

/// Any bytes as an estimate file for `score` (trailing text included).
pub fn estimate_bytes(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(est) = crate::score::parse_estimate(text) {
        let _ = est.to_json("fuzz");
    }
}
