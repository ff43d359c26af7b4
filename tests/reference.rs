//! The reference IMU (issue 21): the scenario's `[reference]`, its files and manifest
//! keys, the comparison's validation (size, power, `--ideal`), and the streams'
//! independence and determinism.

use crate::common::*;
use imubench::dataset::read;
use imubench::pipeline;
use imubench::validate::Estimator;
use std::path::Path;

fn dataset(sets: &[&str], dir: &Path, ideal: bool) -> read::Dataset {
    let mut loaded = load(&preset("reference-handheld"), sets);
    if ideal {
        loaded.scenario = loaded.scenario.ideal();
    }
    pipeline::write_dataset(&loaded, dir).unwrap();
    read::read_dataset(dir).unwrap()
}

/// The reference comparison's checks of a dataset: (name, passed).
fn reference_checks(ds: &read::Dataset) -> Vec<(String, bool)> {
    let rep = imubench::analysis::analyze(ds, 0.99).unwrap();
    rep.validation
        .unwrap()
        .checks
        .iter()
        .filter(|c| c.check.estimator == Estimator::Reference)
        .map(|c| (c.check.to_string(), c.passed()))
        .collect()
}

/// Every estimate the comparison makes is checked.
const EXPECTED: [&str; 10] = [
    "gyroscope.reference.time_offset_ns",
    "accelerometer.reference.rotation.x",
    "accelerometer.reference.bias.z",
    "accelerometer.reference.bias_rms.after_mean_removal.y",
    "accelerometer.reference.orientation",
    "accelerometer.reference.noise_std.x",
    "gyroscope.reference.rotation.z",
    "gyroscope.reference.bias.x",
    "gyroscope.reference.bias_rms.after_mean_removal.x",
    "gyroscope.reference.noise_std.y",
];

#[test]
fn reference_handheld_validates_every_estimate_on_noisy_and_ideal_data() {
    let tmp = tempfile::tempdir().unwrap();
    for (ideal, dir) in [(false, "noisy"), (true, "ideal")] {
        let ds = dataset(&[], &tmp.path().join(dir), ideal);
        let checks = reference_checks(&ds);
        assert_eq!(checks.len(), 26, "{dir}: {checks:?}");
        for name in EXPECTED {
            assert!(
                checks.iter().any(|(n, _)| n == name),
                "{dir}: {name} missing"
            );
        }
        let failed: Vec<_> = checks.iter().filter(|(_, p)| !p).collect();
        assert!(failed.is_empty(), "{dir}: {failed:?}");
    }
}

/// Size over seeds: at run confidence 0.99 a seed fails with probability at most 1%
/// (Sidak over the run's checks), so at most `allowed` failing seeds, with `allowed` the
/// smallest count whose binomial tail P(X > allowed) at 1% is below 0.5%: 0 of 4 seeds
/// (P(X > 0) = 3.9% is the always-on test's false-alarm chance), 2 of 30 (P(X > 2) =
/// 0.33%).
fn size(seeds: std::ops::Range<u64>, allowed: usize) {
    let tmp = tempfile::tempdir().unwrap();
    let mut failing = Vec::new();
    for seed in seeds {
        let ds = dataset(
            &[&format!("scenario.seed={seed}")],
            &tmp.path().join(seed.to_string()),
            false,
        );
        let failed: Vec<_> = reference_checks(&ds)
            .into_iter()
            .filter(|(_, p)| !p)
            .collect();
        if !failed.is_empty() {
            failing.push((seed, failed));
        }
    }
    assert!(failing.len() <= allowed, "{failing:?}");
}

#[test]
fn seeds_pass_at_the_stated_rate() {
    size(1..5, 0);
}

#[test]
#[ignore = "Monte-Carlo: 30 seeds (about 20 s)"]
fn thirty_seeds_pass_at_the_stated_rate() {
    size(100..130, 2);
}

/// Power: a wrong truth in manifest.json fails `analyze` on the check it concerns.
#[test]
fn a_wrong_pose_or_reference_truth_in_the_manifest_fails_analyze() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("ds");
    generate_cli(&preset_path("reference-handheld"), &dir, &[], tmp.path());
    let original = std::fs::read_to_string(dir.join("manifest.json")).unwrap();
    let (code, _, stderr) = imubench(&["analyze", dir.to_str().unwrap(), "--quiet"], tmp.path());
    assert_eq!(code, 0, "{stderr}");
    type Edit = fn(&mut serde_json::Value);
    let edits: [(Edit, &str); 3] = [
        // A tenth of a sample (1 ms at 100 Hz) on the offset.
        (
            |m| {
                let t = &mut m["reference"]["pose"]["time_offset_ns"];
                *t = (t.as_i64().unwrap() + 1_000_000).into();
            },
            "gyroscope.reference.time_offset_ns",
        ),
        // The pose turned by 0.1 deg about z.
        (
            |m| {
                let q = wxyz(&m["reference"]["pose"]["rotation_quat"]);
                let q =
                    nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                        q[0], q[1], q[2], q[3],
                    )) * nalgebra::UnitQuaternion::from_euler_angles(0.0, 0.0, 0.1f64.to_radians());
                m["reference"]["pose"]["rotation_quat"] =
                    serde_json::json!(imubench::frames::quat_to_wxyz(&q));
            },
            "accelerometer.reference.rotation",
        ),
        // The reference accelerometer's bias off by 0.5 mg on x.
        (
            |m| {
                let b = &mut m["reference"]["truth"]["accelerometer"]["bias"][0];
                *b = (b.as_f64().unwrap() + 5e-4).into();
            },
            "accelerometer.reference.bias.x",
        ),
    ];
    for (edit, check) in edits {
        let mut m: serde_json::Value = serde_json::from_str(&original).unwrap();
        edit(&mut m);
        std::fs::write(
            dir.join("manifest.json"),
            serde_json::to_string(&m).unwrap(),
        )
        .unwrap();
        let (code, _, stderr) =
            imubench(&["analyze", dir.to_str().unwrap(), "--quiet"], tmp.path());
        assert_ne!(code, 0, "{check}: a wrong truth passed");
        assert!(stderr.contains(check), "{check}: {stderr}");
    }
}

#[test]
fn the_reference_files_and_manifest_keys_are_written_and_omitted_without_one() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("ds");
    generate_cli(
        &preset_path("reference-handheld"),
        &dir,
        &["--compress", "zstd"],
        tmp.path(),
    );
    let m = read_manifest(&dir);
    assert_eq!(
        m["reference"]["files"]["accelerometer"],
        "ref_accel.csv.zst"
    );
    assert_eq!(m["reference"]["files"]["gyroscope"], "ref_gyro.csv.zst");
    assert!(dir.join("ref_gyro.csv.zst").is_file());
    assert_eq!(m["reference"]["pose"]["time_offset_ns"], -3_700_000);
    assert_eq!(
        m["reference"]["samples"]["gyroscope"],
        m["samples"]["gyroscope"]
    );
    let ds = read::read_dataset(&dir).unwrap();
    let r = ds.reference.as_ref().unwrap();
    assert_eq!(r.series.len(), 2);
    // The same header as the device's files.
    let plain = tmp.path().join("plain");
    generate_cli(&preset_path("reference-handheld"), &plain, &[], tmp.path());
    let head = |p: &str| {
        std::fs::read_to_string(plain.join(p))
            .unwrap()
            .lines()
            .next()
            .unwrap()
            .to_string()
    };
    assert_eq!(head("ref_accel.csv"), head("accel.csv"));
    // Without [reference], no key and no file.
    let other = tmp.path().join("other");
    generate_cli(&preset_path("multi-position"), &other, &[], tmp.path());
    assert!(read_manifest(&other).get("reference").is_none());
    assert!(!other.join("ref_accel.csv").exists());
}

#[test]
fn the_reference_draws_from_its_own_streams_and_any_thread_count_gives_the_same_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let mut outputs = Vec::new();
    for (i, threads) in ["1", "3"].iter().enumerate() {
        let out = tmp.path().join(format!("o{i}"));
        let status = std::process::Command::new(env!("CARGO_BIN_EXE_imubench"))
            .args([
                "generate",
                &preset_path("reference-handheld"),
                "--quiet",
                "--out",
            ])
            .arg(&out)
            .env("RAYON_NUM_THREADS", threads)
            .status()
            .unwrap();
        assert!(status.success());
        outputs.push(
            [
                "accel.csv",
                "gyro.csv",
                "ref_accel.csv",
                "ref_gyro.csv",
                "manifest.json",
            ]
            .map(|f| std::fs::read(out.join(f)).unwrap()),
        );
    }
    assert_eq!(outputs[0], outputs[1]);
    // The device's files do not change when the reference's noise does.
    let a = tmp.path().join("a");
    let b = tmp.path().join("b");
    generate_cli(&preset_path("reference-handheld"), &a, &[], tmp.path());
    generate_cli(
        &preset_path("reference-handheld"),
        &b,
        &["--set", "reference.accelerometer.noise_std_mg=0.05"],
        tmp.path(),
    );
    for f in ["accel.csv", "gyro.csv", "ref_gyro.csv"] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f}"
        );
    }
    assert_ne!(
        std::fs::read(a.join("ref_accel.csv")).unwrap(),
        std::fs::read(b.join("ref_accel.csv")).unwrap()
    );
}

#[test]
fn bad_reference_keys_are_refused_by_name() {
    let text = preset("reference-handheld");
    for (set, field) in [
        (
            "reference.accelerometer.noise_std_mg=nan",
            "reference.accelerometer.noise_std_mg",
        ),
        ("reference.gyroscope.bits=40", "reference.gyroscope.bits"),
        ("reference.time_offset_ns=1e300", "reference.time_offset_ns"),
        ("reference.time_offset_ns=-2e9", "reference.time_offset_ns"),
        (
            "reference.rotation_deg=[200.0, 0.0, 0.0]",
            "reference.rotation_deg",
        ),
        (
            "reference.lever_arm_m=[0.0, nan, 0.0]",
            "reference.lever_arm_m.1",
        ),
        ("reference.lever_arm_m=6.0", "reference.lever_arm_m.0"),
    ] {
        let err = imubench::scenario::load_str(&text, Path::new("t.toml"), &[set.to_string()])
            .expect_err(set)
            .to_string();
        assert!(err.contains(field), "{set}: {err}");
    }
    // A [reference] with no sensor.
    let bare = text.split("\n[reference]").next().unwrap().to_string()
        + "\n[reference]\nrotation_deg = 1.0\n";
    let err = imubench::scenario::load_str(&bare, Path::new("t.toml"), &[])
        .expect_err("no sensor")
        .to_string();
    assert!(err.contains("reference"), "{err}");
    // Each offset in range, their sum beyond the comparison's search: refused at load.
    let sets: Vec<String> = [
        "reference.time_offset_ns=1000000000",
        "reference.gyroscope.time_offset_ms=1000",
        "gyroscope.time_offset_ms=-1000",
    ]
    .map(String::from)
    .to_vec();
    let err = imubench::scenario::load_str(&text, Path::new("t.toml"), &sets)
        .expect_err("3 s apart")
        .to_string();
    assert!(
        err.contains("reference.time_offset_ns") && err.contains("3.000 s"),
        "{err}"
    );
    // A reference sharing no sensor kind with the device: nothing to compare.
    let gyro_only = text.replace("[reference.accelerometer]", "[unused_accelerometer]");
    assert!(gyro_only.contains("[reference.gyroscope]"));
    let no_gyro_device: String = {
        // The device keeps its accelerometer only; the reference its gyroscope only.
        let device_end = gyro_only.find("\n[reference]").unwrap();
        let (device, reference) = gyro_only.split_at(device_end);
        let device = device.split("\n[gyroscope]").next().unwrap();
        let reference: String = reference
            .split("\n[unused_accelerometer]")
            .next()
            .unwrap()
            .to_string()
            + "\n[reference.gyroscope]"
            + reference.split("\n[reference.gyroscope]").nth(1).unwrap();
        format!("{device}{reference}")
    };
    if let Err(e) = imubench::scenario::load_str(&no_gyro_device, Path::new("t.toml"), &[]) {
        assert!(
            e.to_string().contains("no sensor of a kind the device has"),
            "{e}"
        );
    } else {
        panic!("a reference with no sensor the device has was accepted");
    }
}

#[test]
fn force_replaces_a_reference_dataset_and_a_cut_reference_file_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("r");
    let d = dir.to_str().unwrap();
    for extra in [None, Some("--force")] {
        let mut args = vec!["generate", "reference-handheld", "--quiet", "--out", d];
        args.extend(extra);
        let (code, _, stderr) = imubench(&args, tmp.path());
        assert_eq!(code, 0, "{extra:?}: {stderr}");
    }
    // Cut at a line boundary: a shorter record, told apart by the manifest's count.
    let path = dir.join("ref_accel.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    let cut: String = text.lines().take(1000).map(|l| format!("{l}\n")).collect();
    std::fs::write(&path, cut).unwrap();
    let (code, _, stderr) = imubench(&["analyze", d, "--quiet"], tmp.path());
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("ref_accel.csv")
            && stderr.contains("999 rows")
            && stderr.contains("reference.samples.accelerometer"),
        "{stderr}"
    );
}
