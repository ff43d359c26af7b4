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

/// The checks of `card` that failed.
pub(crate) fn failed_checks(card: &imubench::score::Scorecard) -> Vec<&imubench::validate::Check> {
    card.checks.iter().filter(|c| c.failed()).collect()
}

/// The names of the checks of `card` that failed.
pub(crate) fn failed_names(card: &imubench::score::Scorecard) -> Vec<String> {
    failed_checks(card)
        .iter()
        .map(|c| c.check.to_string())
        .collect()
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
const EXPECTED: [&str; 13] = [
    "gyroscope.reference.time_offset_ns",
    "accelerometer.reference.lever_arm_m.x",
    "accelerometer.reference.lever_arm_m.y",
    "accelerometer.reference.lever_arm_m.z",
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
        assert_eq!(checks.len(), 29, "{dir}: {checks:?}");
        for name in EXPECTED {
            assert!(
                checks.iter().any(|(n, _)| n == name),
                "{dir}: {name} missing"
            );
        }
        let failed: Vec<_> = checks.iter().filter(|(_, p)| !p).collect();
        assert!(failed.is_empty(), "{dir}: {failed:?}");
        // The lever arm comes out in the device accelerometer's frame, which is A turned
        // by its misalignment (at most 1.5 deg: 1.1 mm at 4 cm) and exactly A on --ideal.
        let rep = imubench::analysis::analyze(&ds, 0.99).unwrap();
        let l = rep.reference.unwrap().lever_arm.unwrap();
        let injected = [0.04, 0.0, -0.01];
        let off = if ideal { 1e-4 } else { 1.5e-3 };
        for j in 0..3 {
            assert!((l.lever_arm_m[j] - injected[j]).abs() < off, "{dir}: {l:?}");
        }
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
    let edits: [(Edit, &str); 4] = [
        // The lever arm 2 mm longer on x: about 4 of its tolerances (0.49 mm).
        (
            |m| {
                let x = &mut m["reference"]["pose"]["lever_arm_m"][0];
                *x = (x.as_f64().unwrap() + 2e-3).into();
            },
            "accelerometer.reference.lever_arm_m.x",
        ),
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

/// Writes a dataset's pair of sensor files as one plain csv table `t_s,ax,ay,az,gx,gy,gz`
/// (g in the gravity direction, deg/s; the stamps in seconds with all nine decimals, so
/// exact), as a second logger would. The two files share their stamps (the preset has no
/// stamp jitter), which one table needs.
fn export_table(accel: &Path, gyro: &Path, out: &Path, shift_ns: i64, turn_z_deg: f64) {
    use imubench::dataset::series::read_series;
    use imubench::scenario::SensorKind;
    use std::fmt::Write;
    let a = read_series(accel, SensorKind::Accelerometer).unwrap();
    let g = read_series(gyro, SensorKind::Gyroscope).unwrap();
    assert_eq!(a.t_ns, g.t_ns, "one table needs shared stamps");
    // A turn of the recorded axes about z: the power test's wrong rotation.
    let (s, c) = turn_z_deg.to_radians().sin_cos();
    let turn = |v: [f64; 3]| [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]];
    let mut text = String::from("t_s,ax,ay,az,gx,gy,gz\n");
    for ((t, am), gm) in a.t_ns.iter().zip(&a.meas).zip(&g.meas) {
        let t = t + shift_ns + 1_000_000_000; // positive stamps whatever the shift
        let (am, gm) = (turn(*am), turn(*gm));
        writeln!(
            text,
            "{}.{:09},{:e},{:e},{:e},{:e},{:e},{:e}",
            t / 1_000_000_000,
            t % 1_000_000_000,
            am[0],
            am[1],
            am[2],
            gm[0],
            gm[1],
            gm[2]
        )
        .unwrap();
    }
    std::fs::write(out, text).unwrap();
}

/// `imubench import csv` of the two tables with `--reference`, quietly.
fn import_pair(device: &Path, reference: &Path, out: &Path) -> (i32, String) {
    let (code, _, err) = imubench(
        &[
            "import",
            "csv",
            device.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--accel",
            "ax,ay,az",
            "--accel-unit",
            "g",
            "--accel-convention",
            "gravity",
            "--gyro",
            "gx,gy,gz",
            "--gyro-unit",
            "deg/s",
            "--time",
            "t_s",
            "--time-unit",
            "s",
            "--accel-range-g",
            "16",
            "--gyro-range-dps",
            "2000",
            "--reference",
            reference.to_str().unwrap(),
            "--reference-accel",
            "ax,ay,az",
            "--reference-accel-unit",
            "g",
            "--reference-accel-convention",
            "gravity",
            "--reference-gyro",
            "gx,gy,gz",
            "--reference-gyro-unit",
            "deg/s",
            "--reference-time",
            "t_s",
            "--reference-time-unit",
            "s",
            "--quiet",
        ],
        out.parent().unwrap(),
    );
    (code, err)
}

/// Real data: a generated `reference-handheld` dataset exported to two plain tables (the
/// device's, the reference's), imported with `--reference` and analysed with the holds
/// the static detector finds, recovers the offset and both rotations.
///
/// The figures to meet are the synthetic dataset's own validated ones: its check's
/// `truth` (what a correct estimator converges to on these sensors: the pose's rotation
/// composed with the device's own misalignment, the pose's offset plus the parabola's
/// sub-sample bias) and its `tolerance` (the random terms of both sensors propagated at
/// 99 %, Sidak-corrected; docs/reference.md). The gyroscope's rotation and the offset use
/// the whole record, not the holds, so on the same samples they must equal the synthetic
/// analysis's to the arithmetic floor (1e-9 deg, 1e-3 ns: the stamps and readings round-trip
/// exactly). Power: the reference's table shifted by 1 ms (a tenth of a sample) or turned
/// by 0.5 deg about z is out of those tolerances (64 773 ns; about 0.05 deg).
#[test]
fn a_reference_recording_imported_from_two_tables_recovers_the_offset_and_rotations() {
    let tmp = tempfile::tempdir().unwrap();
    let gen_dir = tmp.path().join("gen");
    let synthetic = dataset(&[], &gen_dir, false);
    let rep = imubench::analysis::analyze(&synthetic, 0.99).unwrap();
    let checks = rep.validation.as_ref().unwrap();
    let expected = |name: &str| {
        let c = checks
            .checks
            .iter()
            .find(|c| c.check.to_string() == name)
            .unwrap_or_else(|| panic!("{name} missing"));
        assert!(c.passed(), "{name}: the synthetic analysis fails");
        c.numbers()
    };
    let (dev_csv, ref_csv) = (tmp.path().join("phone.csv"), tmp.path().join("ref.csv"));
    export_table(
        &gen_dir.join("accel.csv"),
        &gen_dir.join("gyro.csv"),
        &dev_csv,
        0,
        0.0,
    );
    let analyse = |shift_ns: i64, turn_deg: f64, name: &str| {
        export_table(
            &gen_dir.join("ref_accel.csv"),
            &gen_dir.join("ref_gyro.csv"),
            &ref_csv,
            shift_ns,
            turn_deg,
        );
        let out = tmp.path().join(name);
        let (code, err) = import_pair(&dev_csv, &ref_csv, &out);
        assert_eq!(code, 0, "{err}");
        let m = read_manifest(&out);
        assert_eq!(m["reference"]["files"]["gyroscope"], "ref_gyro.csv");
        assert_eq!(m["reference"]["samples"]["accelerometer"], 13_700);
        assert!(m["reference"].get("truth").is_none() && m["reference"].get("pose").is_none());
        assert!(m.get("truth").is_none());
        let (code, _, err) = imubench(&["analyze", out.to_str().unwrap(), "-q"], tmp.path());
        assert_eq!(code, 0, "{err}");
        let ds = read::read_dataset(&out).unwrap();
        let r = imubench::analysis::analyze(&ds, 0.99).unwrap();
        assert!(r.validation.is_none(), "a recording has no truth");
        r.reference.expect("the comparison is made")
    };
    let got = analyse(0, 0.0, "imported");
    assert!(got.not_estimated.is_empty(), "{:?}", got.not_estimated);
    let synth = rep.reference.as_ref().unwrap();
    // The offset: the synthetic estimate to the floor, so within its validated tolerance.
    let offset = got.time_offset.unwrap().offset_ns;
    assert!((offset - synth.time_offset.unwrap().offset_ns).abs() < 1e-3);
    let e = expected("gyroscope.reference.time_offset_ns");
    assert!((offset - e.truth).abs() <= e.tolerance, "{offset} vs {e:?}");
    assert!(
        (offset + 3_700_000.0).abs() <= e.tolerance,
        "{offset} vs injected"
    );
    let acc = got.accelerometer.as_ref().unwrap();
    let gyr = got.gyroscope.as_ref().unwrap();
    // The detector finds the 20 holds (the scenario's, of which the synthetic uses 20).
    assert_eq!(
        acc.poses.len(),
        synth.accelerometer.as_ref().unwrap().poses.len()
    );
    for (i, axis) in ["x", "y", "z"].iter().enumerate() {
        let e = expected(&format!("accelerometer.reference.rotation.{axis}"));
        let a = acc.rotation_deg[i];
        assert!(
            (a - e.truth).abs() <= e.tolerance,
            "accel {axis}: {a} vs {e:?}"
        );
        let e = expected(&format!("gyroscope.reference.rotation.{axis}"));
        let g = gyr.rotation_deg[i];
        let gs = synth.gyroscope.as_ref().unwrap().rotation_deg[i];
        assert!((g - gs).abs() < 1e-9, "gyro {axis}: {g} vs synthetic {gs}");
        assert!(
            (g - e.truth).abs() <= e.tolerance,
            "gyro {axis}: {g} vs {e:?}"
        );
    }
    // Power: a wrong offset and a wrong rotation are seen.
    let e = expected("gyroscope.reference.time_offset_ns");
    let shifted = analyse(1_000_000, 0.0, "shifted");
    let off = shifted.time_offset.unwrap().offset_ns;
    assert!(
        (off - e.truth).abs() > e.tolerance,
        "1 ms shift unseen: {off}"
    );
    let turned = analyse(0, 0.5, "turned");
    for kind in ["accelerometer", "gyroscope"] {
        let e = expected(&format!("{kind}.reference.rotation.z"));
        let side = if kind == "accelerometer" {
            turned.accelerometer.as_ref().unwrap()
        } else {
            turned.gyroscope.as_ref().unwrap()
        };
        let z = side.rotation_deg[2];
        assert!(
            (z - e.truth).abs() > e.tolerance,
            "{kind}: 0.5 deg turn unseen: {z}"
        );
    }
}

/// `--reference` takes the device's checks: a table without a sensor or a truncated one
/// is refused naming the file, exit 2, and nothing is written.
#[test]
fn a_bad_reference_table_is_refused_by_name_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let dev = tmp.path().join("phone.csv");
    let good = "t_s,ax,ay,az,gx,gy,gz\n0.00,0,0,1,0,0,0\n0.01,0,0,1,0,0,0\n0.02,0,0,1,0,0,0\n";
    std::fs::write(&dev, good).unwrap();
    let truncated = tmp.path().join("ref.csv");
    std::fs::write(&truncated, &good[..good.len() - 8]).unwrap();
    let out = tmp.path().join("out");
    let base = [
        "import",
        "csv",
        dev.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--accel",
        "ax,ay,az",
        "--accel-unit",
        "g",
        "--accel-convention",
        "gravity",
        "--time",
        "t_s",
        "--time-unit",
        "s",
        "--reference",
        truncated.to_str().unwrap(),
    ];
    // No reference sensor named.
    let (code, _, err) = imubench(&base, tmp.path());
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("ref.csv"), "{err}");
    assert!(!out.exists());
    // A truncated last line.
    let mut args = base.to_vec();
    args.extend([
        "--reference-accel",
        "ax,ay,az",
        "--reference-accel-unit",
        "g",
        "--reference-accel-convention",
        "gravity",
        "--reference-time",
        "t_s",
        "--reference-time-unit",
        "s",
    ]);
    let (code, _, err) = imubench(&args, tmp.path());
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("ref.csv:4"), "{err}");
    assert!(!out.exists());
    // A whole reference table 100 s after the device's: not one recording.
    let late =
        "t_s,ax,ay,az,gx,gy,gz\n100.00,0,0,1,0,0,0\n100.01,0,0,1,0,0,0\n100.02,0,0,1,0,0,0\n";
    std::fs::write(&truncated, late).unwrap();
    let (code, _, err) = imubench(&args, tmp.path());
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("reference accelerometer file") && err.contains("do not overlap"),
        "{err}"
    );
    assert!(!out.exists());
    // The same table on the device's time base imports.
    std::fs::write(&truncated, good).unwrap();
    let (code, _, err) = imubench(&args, tmp.path());
    assert_eq!(code, 0, "{err}");
}

/// A tactical-grade reference table (reference-handheld's) at `rate_hz`, with its
/// gyroscope unless `accelerometer_only`.
fn reference_table(rate_hz: f64, accelerometer_only: bool) -> String {
    let mut t = format!(
        "\n[reference]\nrotation_deg = [2.0, -3.0, 5.0]\nlever_arm_m = [0.04, 0.0, -0.01]\ntime_offset_ns = -3700000\n\n\
         [reference.accelerometer]\nrange_g = 8.0\nbits = 24\nrate_hz = {rate_hz:?}\nnoise_std_mg = 0.02\n\
         bias_mg = [0.1, -0.05, 0.08]\nscale_ppm = [50.0, -30.0, 40.0]\n"
    );
    if !accelerometer_only {
        t += &format!(
            "\n[reference.gyroscope]\nrange_dps = 500.0\nbits = 24\nrate_hz = {rate_hz:?}\nnoise_std_dps = 0.002\n\
             bias_dps = [0.003, -0.002, 0.001]\nscale_ppm = [30.0, -20.0, 40.0]\n"
        );
    }
    t
}

/// A reference added to a thesis grid (a 12-bit converter whose noise is below its LSB,
/// a different noise per axis) and to every-term (output filters, drift over an
/// 11-minute hold): the difference's noise used to read 0.85 and 0.65 of its prediction
/// there (the largest axis' noise for every axis, Sheppard's correction below the LSB, no
/// filter, no drift). Every reference check passes, on noisy and `--ideal` data.
#[test]
fn a_thesis_grid_and_every_term_with_a_reference_pass_their_reference_checks() {
    let tmp = tempfile::tempdir().unwrap();
    for (name, rate, accel_only) in [
        ("thesis-iphone4-accel", 56.0, true),
        ("every-term", 100.0, false),
    ] {
        let text = preset(name) + &reference_table(rate, accel_only);
        for ideal in [false, true] {
            let mut loaded = load(&text, &[]);
            if ideal {
                loaded.scenario = loaded.scenario.ideal();
            }
            let dir = tmp.path().join(format!("{name}-{ideal}"));
            pipeline::write_dataset(&loaded, &dir).unwrap();
            let ds = read::read_dataset(&dir).unwrap();
            let checks = reference_checks(&ds);
            let noise = checks
                .iter()
                .filter(|(n, _)| n.contains(".reference.noise_std."))
                .count();
            assert_eq!(noise, if accel_only { 3 } else { 6 }, "{name}: {checks:?}");
            let failed: Vec<_> = checks.iter().filter(|(_, p)| !p).collect();
            assert!(failed.is_empty(), "{name} ideal={ideal}: {failed:?}");
        }
    }
}

/// Power of the new noise prediction: the thesis grid's difference noise with the
/// device's noise 10 % off in the manifest fails (the old tolerance, 12 % of the value,
/// could not have caught it).
#[test]
fn a_wrong_device_noise_fails_the_difference_noise_check() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("t");
    let text = preset("thesis-iphone4-accel") + &reference_table(56.0, true);
    let scenario = tmp.path().join("t.toml");
    std::fs::write(&scenario, text).unwrap();
    generate_cli(scenario.to_str().unwrap(), &dir, &[], tmp.path());
    let mut m = read_manifest(&dir);
    let s = &mut m["truth"]["accelerometer"]["noise_std"];
    for i in 0..3 {
        s[i] = (s[i].as_f64().unwrap() * 1.1).into();
    }
    std::fs::write(dir.join("manifest.json"), m.to_string()).unwrap();
    let ds = read::read_dataset(&dir).unwrap();
    let failed: Vec<_> = reference_checks(&ds)
        .into_iter()
        .filter(|(_, p)| !p)
        .map(|(n, _)| n)
        .collect();
    for axis in ["x", "y", "z"] {
        assert!(
            failed.contains(&format!("accelerometer.reference.noise_std.{axis}")),
            "{failed:?}"
        );
    }
}

/// A saturated reference: with a 0.5 g range every hold reads gravity at a rail on some
/// axis, so the accelerometers' comparison is not made and each of its checks says why
/// (it used to pass every check, the twin saturating alike); with 0.9 g the saturated
/// holds are left out, counted, and the rest pass.
#[test]
fn a_saturated_reference_is_not_compared_where_it_saturates() {
    let tmp = tempfile::tempdir().unwrap();
    let ds = dataset(
        &["reference.accelerometer.range_g=0.5"],
        &tmp.path().join("half"),
        false,
    );
    let rep = imubench::analysis::analyze(&ds, 0.99).unwrap();
    let v = rep.validation.unwrap();
    let accel_ref = |c: &imubench::validate::check::Check| {
        c.check.estimator == Estimator::Reference
            && c.check.to_string().starts_with("accelerometer.")
    };
    let made: Vec<_> = v.checks.iter().filter(|c| accel_ref(c)).collect();
    assert!(made.is_empty(), "{made:?}");
    let (lever, not): (Vec<_>, Vec<_>) = v
        .not_applicable
        .iter()
        .filter(|c| accel_ref(c))
        .partition(|c| c.check.to_string().contains("lever_arm_m"));
    assert_eq!(not.len(), 13, "{not:?}");
    assert!(
        not.iter().all(|c| c.note.contains("20 of 20 saturated")),
        "{not:?}"
    );
    // The lever arm's fit turns the reference by the holds' rotation, not made here.
    assert_eq!(lever.len(), 3, "{lever:?}");
    assert!(
        lever
            .iter()
            .all(|c| c.note.contains("rotation from the holds")),
        "{lever:?}"
    );
    let ds = dataset(
        &["reference.accelerometer.range_g=0.9"],
        &tmp.path().join("part"),
        false,
    );
    let rep = imubench::analysis::analyze(&ds, 0.99).unwrap();
    let acc = rep
        .reference
        .as_ref()
        .unwrap()
        .accelerometer
        .as_ref()
        .unwrap();
    assert!(
        acc.saturated_holds > 0 && acc.saturated_holds < 19,
        "{}",
        acc.saturated_holds
    );
    assert_eq!(acc.poses.len() + acc.saturated_holds, 20);
    let checks = reference_checks(&ds);
    // The lever arm's fit takes every sample: with a saturated reading it is not made.
    assert_eq!(checks.len(), 26, "{checks:?}");
    assert!(checks.iter().all(|(_, p)| *p), "{checks:?}");
    let v = imubench::analysis::analyze(&ds, 0.99)
        .unwrap()
        .validation
        .unwrap();
    let lever: Vec<_> = v
        .not_applicable
        .iter()
        .filter(|c| c.check.to_string().contains("reference.lever_arm_m"))
        .collect();
    assert_eq!(lever.len(), 3, "{lever:?}");
    assert!(
        lever
            .iter()
            .all(|c| c.note.contains("at a converter's rail")),
        "{lever:?}"
    );
}

/// A saturated device: with a 0.9 g range the phone reads gravity at a rail in many
/// holds, so the hand-held calibration's checks of both sensors (the gyroscope's turns
/// are judged against the accelerometer's statics) are listed not applicable with the
/// reason; they used to fail (scale x read -0.039 against 0.003). Unsaturated, the same
/// checks are made (and pass, `reference_handheld_validates_every_estimate...`).
#[test]
fn a_saturated_device_lists_its_hand_held_checks_not_applicable() {
    let tmp = tempfile::tempdir().unwrap();
    let hand = |c: &imubench::validate::check::Check| c.check.estimator == Estimator::MultiPosition;
    for (sets, saturated) in [(&["accelerometer.range_g=0.9"][..], true), (&[][..], false)] {
        let ds = dataset(sets, &tmp.path().join(saturated.to_string()), false);
        let v = imubench::analysis::analyze(&ds, 0.99)
            .unwrap()
            .validation
            .unwrap();
        let made: Vec<_> = v.checks.iter().filter(|c| hand(c)).collect();
        let not: Vec<_> = v
            .not_applicable
            .iter()
            .filter(|c| hand(c) && c.note.contains("at the converter's rail"))
            .collect();
        if saturated {
            assert!(made.is_empty(), "{made:?}");
            assert_eq!(not.len(), 18, "{not:?}");
            assert!(
                v.passed(),
                "{:?}",
                v.checks.iter().filter(|c| !c.passed()).collect::<Vec<_>>()
            );
        } else {
            assert_eq!(made.len(), 18, "{made:?}");
            assert!(not.is_empty(), "{not:?}");
        }
    }
}

/// A gyroscope's lever arm in a manifest (the device's or the reference's) is refused by
/// field: the physics gives a lever arm to the accelerometer only, so it was accepted and
/// ignored.
#[test]
fn a_gyroscope_lever_arm_in_a_manifest_is_refused_by_field() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("ds");
    generate_cli(&preset_path("reference-handheld"), &dir, &[], tmp.path());
    let original = read_manifest(&dir);
    for (path, field) in [
        (&["truth", "gyroscope"][..], "truth.gyroscope.lever_arm_m"),
        (
            &["reference", "truth", "gyroscope"][..],
            "reference.truth.gyroscope.lever_arm_m",
        ),
    ] {
        let mut m = original.clone();
        let mut t = &mut m;
        for k in path {
            t = &mut t[*k];
        }
        t["lever_arm_m"] = serde_json::json!([0.01, 0.0, 0.0]);
        std::fs::write(dir.join("manifest.json"), m.to_string()).unwrap();
        let (code, _, stderr) =
            imubench(&["analyze", dir.to_str().unwrap(), "--quiet"], tmp.path());
        assert_eq!(code, 2, "{field}: {stderr}");
        assert!(stderr.contains(field), "{field}: {stderr}");
        assert!(stderr.contains("no lever arm"), "{stderr}");
    }
    // Power of the test: the untouched manifest is read.
    std::fs::write(dir.join("manifest.json"), original.to_string()).unwrap();
    let (code, _, stderr) = imubench(&["analyze", dir.to_str().unwrap(), "--quiet"], tmp.path());
    assert_eq!(code, 0, "{stderr}");
}

/// A renamed sensor file: compressed bytes under a plain name, plain bytes under a `.zst`
/// name, or the named file missing beside its other form, each refused naming the file
/// and what is wrong (was zstd's "Unknown frame descriptor", or "both are there").
#[test]
fn a_renamed_zst_reference_file_is_refused_saying_what_is_wrong() {
    let tmp = tempfile::tempdir().unwrap();
    let z = tmp.path().join("z");
    let p = tmp.path().join("p");
    generate_cli(
        &preset_path("reference-handheld"),
        &z,
        &["--compress", "zstd"],
        tmp.path(),
    );
    generate_cli(&preset_path("reference-handheld"), &p, &[], tmp.path());
    let analyze = |d: &Path| imubench(&["analyze", d.to_str().unwrap(), "--quiet"], tmp.path());
    // The manifest names ref_accel.csv.zst; it was renamed ref_accel.csv.
    std::fs::rename(z.join("ref_accel.csv.zst"), z.join("ref_accel.csv")).unwrap();
    let (code, _, stderr) = analyze(&z);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("ref_accel.csv.zst: not found, but") && stderr.contains("rename it back"),
        "{stderr}"
    );
    // Compressed bytes named ref_accel.csv (the manifest's plain name).
    std::fs::rename(z.join("ref_accel.csv"), p.join("ref_accel.csv")).unwrap();
    let (code, _, stderr) = analyze(&p);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("ref_accel.csv:1: is zstd-compressed") && stderr.contains("not named .zst"),
        "{stderr}"
    );
    // Plain bytes named ref_gyro.csv.zst.
    let plain = std::fs::read(p.join("ref_gyro.csv")).unwrap();
    std::fs::write(z.join("ref_gyro.csv.zst"), plain).unwrap();
    std::fs::rename(p.join("ref_accel.csv"), z.join("ref_accel.csv.zst")).unwrap();
    let (code, _, stderr) = analyze(&z);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("ref_gyro.csv.zst:1: is named .zst but is not zstd-compressed"),
        "{stderr}"
    );
}

/// `score` on the reference comparison: the run's own estimates of the time offset, the
/// rotations and the biases against the reference pass with the run's tolerances, each
/// moved by 3 tolerances fails (its own check, and only its family's), and a reference
/// estimate on a dataset without a reference is refused by field.
#[test]
fn score_passes_the_runs_reference_estimates_and_fails_one_moved_by_three_tolerances() {
    use imubench::score::{ReferenceEstimate, parse_estimate, score};
    let tmp = tempfile::tempdir().unwrap();
    let ds = dataset(&[], &tmp.path().join("r"), false);
    let rep = imubench::analysis::analyze(&ds, 0.99).unwrap();
    let own = ReferenceEstimate::from_benchmark(rep.reference.as_ref().unwrap());
    let est = imubench::score::Estimate {
        reference: Some(own.clone()),
        ..Default::default()
    };
    let est_with = |r: &ReferenceEstimate| imubench::score::Estimate {
        reference: Some(r.clone()),
        ..Default::default()
    };
    let card = score(&ds, &est, 0.99).unwrap();
    let made: Vec<_> = card
        .checks
        .iter()
        .filter(|c| c.check.estimator == Estimator::Reference && c.measured.is_some())
        .collect();
    // The offset, 3 + 3 rotation axes, 3 + 3 bias axes.
    assert_eq!(made.len(), 13, "{made:?}");
    assert!(card.passed(), "{:?}", failed_checks(&card));
    for c in &made {
        let m = c.measured.unwrap();
        let mut moved = own.clone();
        let name = c.check.to_string();
        let axis = match name.chars().last() {
            Some('x') => 0,
            Some('y') => 1,
            _ => 2,
        };
        let delta = 3.0 * m.tolerance;
        let side = |r: &mut ReferenceEstimate| {
            if name.starts_with("accelerometer") {
                r.accelerometer.as_mut().unwrap().clone()
            } else {
                r.gyroscope.as_mut().unwrap().clone()
            }
        };
        if name.ends_with("time_offset_ns") {
            moved.time_offset_ns = moved.time_offset_ns.map(|v| v + delta);
        } else {
            let mut s = side(&mut moved);
            if name.contains(".rotation.") {
                s.rotation_deg.as_mut().unwrap()[axis] += delta;
            } else {
                s.bias.as_mut().unwrap()[axis] += delta;
            }
            if name.starts_with("accelerometer") {
                moved.accelerometer = Some(s);
            } else {
                moved.gyroscope = Some(s);
            }
        }
        let est = imubench::score::Estimate {
            reference: Some(moved),
            ..Default::default()
        };
        let card = score(&ds, &est, 0.99).unwrap();
        assert_eq!(
            failed_names(&card),
            vec![name.clone()],
            "moved {name} by {delta}"
        );
    }
    // The schema: a reference key on a dataset without a reference is refused by field.
    let loaded = load(&preset("thesis-iphone4-accel"), &[]);
    pipeline::write_dataset(&loaded, &tmp.path().join("p")).unwrap();
    let plain = read::read_dataset(&tmp.path().join("p")).unwrap();
    let err = score(&plain, &est_with(&own), 0.99)
        .unwrap_err()
        .to_string();
    assert!(err.contains("reference"), "{err}");
    let text = format!(
        "{{\"reference\": {}}}",
        serde_json::to_string(&own).unwrap()
    );
    let parsed = parse_estimate(&text).unwrap();
    assert_eq!(parsed.reference.as_ref(), Some(&own));
    assert!(parse_estimate("{\"reference\": {\"time_ofset_ns\": 1}}").is_err());
}

/// A `reference.gyroscope` estimate on a dataset whose reference has no gyroscope would
/// be dropped unscored: refused naming the field (as `reference` is without a reference).
#[test]
fn a_reference_sensor_the_dataset_lacks_is_refused_by_field() {
    use imubench::score::{parse_estimate, score};
    let tmp = tempfile::tempdir().unwrap();
    let text = preset("thesis-iphone4-accel") + &reference_table(56.0, true);
    let dir = tmp.path().join("accel-only");
    pipeline::write_dataset(&load(&text, &[]), &dir).unwrap();
    let ds = read::read_dataset(&dir).unwrap();
    let gyro = parse_estimate(r#"{"reference": {"gyroscope": {"bias": [0, 0, 0]}}}"#).unwrap();
    let err = score(&ds, &gyro, 0.99).unwrap_err().to_string();
    assert!(err.contains("field `reference.gyroscope`"), "{err}");
    // The accelerometer both IMUs have is still scored.
    let accel = parse_estimate(r#"{"reference": {"accelerometer": {"bias": [0, 0, 0]}}}"#).unwrap();
    assert!(score(&ds, &accel, 0.99).is_ok());
}

/// A reference without a gyroscope: `score` says why the time offset an estimate gives
/// is not scored (the offset is estimated from both IMUs' rates, and the run takes it as
/// 0), naming the side, and still scores the accelerometers' rotation the run made.
#[test]
fn score_says_why_the_time_offset_is_not_scored_without_a_reference_gyroscope() {
    let tmp = tempfile::tempdir().unwrap();
    let text = preset("reference-handheld");
    let cut = text.find("[reference.gyroscope]").unwrap();
    let loaded = load(&text[..cut], &[]);
    let dir = tmp.path().join("nog");
    pipeline::write_dataset(&loaded, &dir).unwrap();
    let ds = read::read_dataset(&dir).unwrap();
    let own = imubench::analysis::analyze(&ds, 0.99).unwrap();
    let rotation = own
        .reference
        .as_ref()
        .unwrap()
        .accelerometer
        .as_ref()
        .unwrap()
        .rotation_deg;
    let est = imubench::score::parse_estimate(
        &serde_json::json!({
            "reference": {
                "time_offset_ns": -3.7e6,
                "accelerometer": { "rotation_deg": rotation }
            }
        })
        .to_string(),
    )
    .unwrap();
    let card = imubench::score::score(&ds, &est, 0.99).unwrap();
    let offset: Vec<_> = card
        .checks
        .iter()
        .filter(|c| c.check.to_string() == "gyroscope.reference.time_offset_ns")
        .collect();
    assert_eq!(offset.len(), 1, "{:?}", card.checks);
    assert!(offset[0].measured.is_none(), "{:?}", offset[0]);
    assert!(
        offset[0].note.contains("the reference has no gyroscope"),
        "{:?}",
        offset[0]
    );
    // The value the estimate gave is said to be unscored (it was ignored silently).
    assert!(
        offset[0]
            .note
            .contains("the estimate's -3.7e6 is not scored"),
        "{:?}",
        offset[0]
    );
    let rotations: Vec<_> = card
        .checks
        .iter()
        .filter(|c| {
            c.check
                .to_string()
                .starts_with("accelerometer.reference.rotation.")
        })
        .collect();
    assert_eq!(rotations.len(), 3);
    assert!(rotations.iter().all(|c| c.passed()), "{rotations:?}");
}
