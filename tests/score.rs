//! `imubench score` and `imubench::score`: external estimates against a dataset's truth.
//! Size (correct estimates pass), power (estimates 3 tolerances off fail), the file
//! format's errors (exit 2 naming the field), skipped quantities, JUnit output and the
//! Python example end to end.

use crate::common::*;
use imubench::dataset::read;
use imubench::frames::{quat_from_wxyz, quat_to_wxyz};
use imubench::pipeline;

use imubench::score::{self, Estimate, MisalignmentKind, Scorecard, SensorEstimate, Tally};
use imubench::validate::{Check, Part, PoseAngle, Quantity, Status};
use nalgebra::{Matrix3, Matrix4, UnitQuaternion, Vector3, Vector4};
use std::path::{Path, PathBuf};

/// Generates a preset (optionally with another seed) into `dir` and reads it back.
fn dataset_for(preset_name: &str, seed: Option<u64>, dir: &Path) -> (PathBuf, read::Dataset) {
    let sets: Vec<String> = seed.iter().map(|s| format!("scenario.seed={s}")).collect();
    let sets: Vec<&str> = sets.iter().map(|s| s.as_str()).collect();
    let loaded = load(&preset(preset_name), &sets);
    let out = dir.join(format!("{preset_name}-{seed:?}"));
    pipeline::write_dataset(&loaded, &out).unwrap();
    let ds = read::read_dataset(&out).unwrap();
    (out, ds)
}

fn sensor_key(preset_name: &str) -> &'static str {
    if preset_name.contains("gyro") {
        "gyroscope"
    } else {
        "accelerometer"
    }
}

fn sensor_mut<'a>(est: &'a mut Estimate, key: &str) -> &'a mut SensorEstimate {
    let slot = if key == "gyroscope" {
        &mut est.gyroscope
    } else {
        &mut est.accelerometer
    };
    slot.get_or_insert_with(SensorEstimate::default)
}

fn check<'a>(card: &'a Scorecard, name: &str) -> &'a Check {
    card.checks
        .iter()
        .find(|c| c.check.to_string() == name)
        .unwrap_or_else(|| panic!("no check {name}"))
}

/// An affine least-squares calibration written here, independently of the library:
/// `meas_mean = M true_mean + b` per axis over the steady segments, `M = (D T) R_SA`
/// split by Gram-Schmidt on its rows.
fn affine_calibration(ds: &read::Dataset, key: &str) -> SensorEstimate {
    let data = ds.sensors.iter().find(|s| s.kind.key() == key).unwrap();
    let (steady, _) = data.steady();
    let xs: Vec<Vector4<f64>> = steady
        .segments
        .iter()
        .map(|s| Vector4::new(s.mean_true.x, s.mean_true.y, s.mean_true.z, 1.0))
        .collect();
    let xtx: Matrix4<f64> = xs.iter().map(|x| x * x.transpose()).sum();
    let inv = xtx.try_inverse().unwrap();
    let mut m = Matrix3::zeros();
    let mut b = [0.0; 3];
    for j in 0..3 {
        let xty: Vector4<f64> = xs
            .iter()
            .zip(&steady.segments)
            .map(|(x, s)| x * s.mean_meas[j])
            .sum();
        let beta = inv * xty;
        for k in 0..3 {
            m[(j, k)] = beta[k];
        }
        b[j] = beta[3];
    }
    let rows: Vec<Vector3<f64>> = (0..3).map(|j| m.row(j).transpose()).collect();
    let q0 = rows[0].normalize();
    let q1 = (rows[1] - rows[1].dot(&q0) * q0).normalize();
    let q2 = q0.cross(&q1);
    let r = Matrix3::from_rows(&[q0.transpose(), q1.transpose(), q2.transpose()]);
    let q = UnitQuaternion::from_matrix(&r);
    SensorEstimate {
        misalignment_quat: Some(quat_to_wxyz(&q)),
        misalignment_kind: Some(MisalignmentKind::FullCalibration),
        scale: Some(std::array::from_fn(|j| rows[j].norm() - 1.0)),
        nonorthogonality_rad: Some([
            (rows[1].dot(&q0) / rows[1].norm()).asin(),
            (rows[2].dot(&q0) / rows[2].norm()).asin(),
            (rows[2].dot(&q1) / rows[2].norm()).asin(),
        ]),
        bias: Some(b),
        ..SensorEstimate::default()
    }
}

/// Turns a quaternion by `angle_deg` about an axis off every coordinate axis.
fn turned(q: [f64; 4], angle_deg: f64) -> [f64; 4] {
    let axis = nalgebra::Unit::new_normalize(Vector3::new(1.0, -2.0, 2.0));
    let turn = UnitQuaternion::from_axis_angle(&axis, angle_deg.to_radians());
    quat_to_wxyz(&(turn * quat_from_wxyz(q).unwrap()))
}

#[test]
fn own_estimates_pass_on_the_thesis_presets_and_fail_three_tolerances_off() {
    let tmp = tempfile::tempdir().unwrap();
    for name in [
        "thesis-iphone4-accel",
        "thesis-n97-accel",
        "thesis-iphone4-gyro",
    ] {
        let key = sensor_key(name);
        let (_, ds) = dataset_for(name, None, tmp.path());
        let own = Estimate::from_report(&imubench::analysis::analyze(&ds, 0.99).unwrap());
        let card = score::score(&ds, &own, 0.99).unwrap();
        assert!(card.passed(), "{name}:\n{}", card.to_text());
        let made = card.count(Tally::Pass);
        assert!(made >= 4, "{name}: {made} checks made");
        if key == "accelerometer" {
            // Hundreds of poses are checked (the unobservable ones are skipped).
            let poses = card
                .checks
                .iter()
                .filter(|c| c.check.quantity == Quantity::Orientation && c.status == Status::Pass)
                .count();
            assert!(poses > 400, "{name}: {poses} orientation checks");
        }
        // Power, one quantity at a time: 3 tolerances off fails and names the check.
        let mis = check(&card, &format!("{key}.misalignment"));
        let mut bad = own.clone();
        let s = sensor_mut(&mut bad, key);
        s.misalignment_quat = Some(turned(
            s.misalignment_quat.unwrap(),
            3.0 * mis.measured.unwrap().tolerance,
        ));
        let bad_card = score::score(&ds, &bad, 0.99).unwrap();
        assert_eq!(
            check(&bad_card, &format!("{key}.misalignment")).status,
            Status::Fail,
            "{name}"
        );
        let noise = check(&card, &format!("{key}.noise_std.y"));
        let mut bad = own.clone();
        let s = sensor_mut(&mut bad, key);
        s.noise_std.as_mut().unwrap()[1] =
            noise.measured.unwrap().truth + 3.0 * noise.measured.unwrap().tolerance;
        let bad_card = score::score(&ds, &bad, 0.99).unwrap();
        assert_eq!(
            check(&bad_card, &format!("{key}.noise_std.y")).status,
            Status::Fail
        );
        if key == "accelerometer" {
            let pose = card
                .checks
                .iter()
                .find(|c| {
                    matches!(
                        c.check.part,
                        Part::Pose {
                            angle: PoseAngle::Theta,
                            ..
                        }
                    ) && c.status == Status::Pass
                })
                .unwrap();
            let Part::Pose { segment, .. } = pose.check.part else {
                unreachable!("an orientation check is on a pose")
            };
            let mut bad = own.clone();
            let s = sensor_mut(&mut bad, key);
            let p = s
                .orientation
                .as_mut()
                .unwrap()
                .iter_mut()
                .find(|p| p.segment == segment)
                .unwrap();
            p.theta_deg = pose.measured.unwrap().truth + 3.0 * pose.measured.unwrap().tolerance;
            let bad_card = score::score(&ds, &bad, 0.99).unwrap();
            assert_eq!(
                check(&bad_card, &pose.check.to_string()).status,
                Status::Fail
            );
        }
    }
}

#[test]
fn a_full_calibration_passes_and_each_parameter_three_tolerances_off_fails() {
    let tmp = tempfile::tempdir().unwrap();
    for name in ["thesis-iphone4-gyro", "thesis-n97-accel"] {
        let key = sensor_key(name);
        let (_, ds) = dataset_for(name, Some(11), tmp.path());
        let mut est = Estimate::default();
        *sensor_mut(&mut est, key) = affine_calibration(&ds, key);
        let card = score::score(&ds, &est, 0.99).unwrap();
        assert!(card.passed(), "{name}:\n{}", card.to_text());
        assert!(
            check(&card, &format!("{key}.misalignment"))
                .note
                .contains("full_calibration")
        );
        // The same rotation judged as a Horn estimate: Horn converges elsewhere here.
        let mis = check(&card, &format!("{key}.misalignment"))
            .measured
            .unwrap()
            .tolerance;
        let mut bad = est.clone();
        let s = sensor_mut(&mut bad, key);
        s.misalignment_quat = Some(turned(s.misalignment_quat.unwrap(), 3.0 * mis));
        assert_eq!(
            check(
                &score::score(&ds, &bad, 0.99).unwrap(),
                &format!("{key}.misalignment")
            )
            .status,
            Status::Fail
        );
        for (q, idx) in [("scale.x", 0), ("nonorthogonality_rad.b", 1), ("bias.z", 2)] {
            let c = check(&card, &format!("{key}.{q}"));
            let mut bad = est.clone();
            let s = sensor_mut(&mut bad, key);
            let slot = match q {
                "scale.x" => s.scale.as_mut(),
                "bias.z" => s.bias.as_mut(),
                _ => s.nonorthogonality_rad.as_mut(),
            }
            .unwrap();
            slot[idx] = c.measured.unwrap().truth - 3.0 * c.measured.unwrap().tolerance;
            let bad_card = score::score(&ds, &bad, 0.99).unwrap();
            assert_eq!(
                check(&bad_card, &c.check.to_string()).status,
                Status::Fail,
                "{name} {q}"
            );
            assert_eq!(bad_card.count(Tally::Fail), 1, "{name} {q}");
        }
    }
}

#[test]
fn cli_exit_codes_name_the_failed_check_and_the_bad_field() {
    let tmp = tempfile::tempdir().unwrap();
    let (dir, ds) = dataset_for("thesis-n97-accel", None, tmp.path());
    let dir_s = dir.to_str().unwrap();
    let own = Estimate::from_report(&imubench::analysis::analyze(&ds, 0.99).unwrap());
    let write = |name: &str, text: &str| {
        let p = tmp.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let good = write("good.json", &own.to_json("imubench"));
    let (code, stdout, stderr) = imubench(&["score", dir_s, &good], tmp.path());
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(
        stdout
            .lines()
            .all(|l| l.starts_with("pass ") || l.starts_with("skip "))
    );
    assert!(stdout.contains("pass accelerometer.misalignment:"));

    let card = score::score(&ds, &own, 0.99).unwrap();
    let tol = check(&card, "accelerometer.misalignment")
        .measured
        .unwrap()
        .tolerance;
    let mut bad = own.clone();
    let s = sensor_mut(&mut bad, "accelerometer");
    s.misalignment_quat = Some(turned(s.misalignment_quat.unwrap(), 3.0 * tol));
    let bad = write("bad.json", &bad.to_json("test"));
    let (code, stdout, _) = imubench(&["score", dir_s, &bad], tmp.path());
    assert_eq!(code, 1);
    assert!(
        stdout.contains("FAIL accelerometer.misalignment:"),
        "{stdout}"
    );

    // Wrong shape or type: exit 2, the field named, nothing on stdout.
    for (text, field) in [
        (
            r#"{"accelerometer": {"scale": [0.1, "x", 0.0]}}"#,
            "accelerometer.scale[1]",
        ),
        (
            r#"{"accelerometer": {"scale": [0.1, 0.2]}}"#,
            "accelerometer.scale",
        ),
        (
            r#"{"accelerometer": {"misalignment_quat": 1.0}}"#,
            "accelerometer.misalignment_quat",
        ),
        (
            r#"{"accelerometer": {"biass": [0, 0, 0]}}"#,
            "accelerometer.biass",
        ),
        (
            r#"{"accelerometer": {"misalignment_quat": [1, 0, 0, 0], "misalignment_kind": "svd"}}"#,
            "accelerometer.misalignment_kind",
        ),
        (
            r#"{"accelerometer": {"orientation": [{"segment": 3, "phi_deg": 1.0}]}}"#,
            "accelerometer.orientation[0]",
        ),
        (
            r#"{"accelerometer": {"misalignment_quat": [2, 0, 0, 0]}}"#,
            "accelerometer.misalignment_quat",
        ),
        (
            r#"{"accelerometer": {"noise_std": [0.01, -0.01, 0.01]}}"#,
            "accelerometer.noise_std[1]",
        ),
        (r#"{"accelerometer": {"unit": "mg"}}"#, "accelerometer.unit"),
        (
            r#"{"gyroscope": {"noise_std": [0.1, 0.1, 0.1]}}"#,
            "gyroscope",
        ),
        (
            r#"{"accelerometer": {"orientation": [{"segment": 99999, "phi_deg": 1, "theta_deg": 2}]}}"#,
            "accelerometer.orientation[0].segment",
        ),
        (r#"[1, 2]"#, "."),
        (r#"{"accelerometer": ["g", [1, 0, 0, 0]]}"#, "accelerometer"),
        (
            r#"{"accelerometer": {"orientation": [[3, 1.0, 2.0]]}}"#,
            "accelerometer.orientation[0]",
        ),
        (r#"{"accelerometer": {"noise_std": [0.1, 0.1, 0.1]"#, "."),
    ] {
        let p = write("shape.json", text);
        let (code, stdout, stderr) = imubench(&["score", dir_s, &p], tmp.path());
        assert_eq!(code, 2, "{text}: {stderr}");
        assert!(stdout.is_empty(), "{text}: {stdout}");
        assert!(stderr.contains(&format!("`{field}`")), "{text}: {stderr}");
    }
    // A missing dataset, a dataset without truth, a bad confidence: exit 2.
    let (code, _, stderr) = imubench(&["score", "no-such-dir", &good], tmp.path());
    assert_eq!(code, 2, "{stderr}");
    let rec = tmp.path().join("recording");
    std::fs::create_dir(&rec).unwrap();
    std::fs::copy(dir.join("accel.csv"), rec.join("accel.csv")).unwrap();
    let mut manifest = read_manifest(&dir);
    manifest.as_object_mut().unwrap().remove("truth");
    std::fs::write(rec.join("manifest.json"), manifest.to_string()).unwrap();
    let (code, stdout, stderr) = imubench(&["score", rec.to_str().unwrap(), &good], tmp.path());
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stdout.is_empty() && stderr.contains("no `truth`"),
        "{stderr}"
    );
    let (code, _, stderr) = imubench(&["score", dir_s, &good, "--confidence", "1.5"], tmp.path());
    assert_eq!(code, 2, "{stderr}");
}

#[test]
fn skipped_quantities_are_listed_and_do_not_change_the_exit_code() {
    let tmp = tempfile::tempdir().unwrap();
    let (dir, ds) = dataset_for("thesis-iphone4-gyro", None, tmp.path());
    let own = Estimate::from_report(&imubench::analysis::analyze(&ds, 0.99).unwrap());
    let noise = own.gyroscope.as_ref().unwrap().noise_std.unwrap();
    // Only the noise, plus two quantities without a derived tolerance.
    let text = format!(
        r#"{{"format_version": 1, "source": "test", "gyroscope": {{"noise_std": {noise:?}, "random_walk": [0, 0, 0], "bias_field": {{"degree": 0, "coefficients": [[], [], []]}}}}}}"#
    );
    let p = tmp.path().join("e.json");
    std::fs::write(&p, &text).unwrap();
    let (code, stdout, stderr) = imubench(
        &["score", dir.to_str().unwrap(), p.to_str().unwrap()],
        tmp.path(),
    );
    assert_eq!(code, 0, "{stdout}{stderr}");
    for q in [
        "misalignment",
        "scale",
        "nonorthogonality_rad",
        "bias",
        "bias_instability",
        "g_sensitivity",
        "orientation",
    ] {
        assert!(
            stdout.contains(&format!("skip gyroscope.{q}: not in the estimate")),
            "{q}: {stdout}"
        );
    }
    assert!(
        stdout.contains("skip gyroscope.random_walk: no tolerance derived"),
        "{stdout}"
    );
    assert!(
        stdout.contains("skip gyroscope.bias_field: no tolerance derived"),
        "{stdout}"
    );
    assert_eq!(stdout.lines().filter(|l| l.starts_with("pass ")).count(), 3);
    assert!(stderr.contains("3 checks made"), "{stderr}");
    // Skipped checks do not change a failure either; and an empty estimate makes none.
    let card = score::score(&ds, &score::parse_estimate("{}").unwrap(), 0.99).unwrap();
    assert!(card.passed());
    assert_eq!(card.count(Tally::Skipped), card.checks.len());
}

#[test]
fn junit_output_parses_with_one_testcase_per_check() {
    let tmp = tempfile::tempdir().unwrap();
    let (dir, ds) = dataset_for("thesis-n97-accel", None, tmp.path());
    let mut est = Estimate::from_report(&imubench::analysis::analyze(&ds, 0.99).unwrap());
    let s = sensor_mut(&mut est, "accelerometer");
    s.noise_std = Some([1.0, 1.0, 1.0]); // three failures
    s.random_walk = Some([0.0; 3]); // one more skip with a reason
    let p = tmp.path().join("e.json");
    std::fs::write(&p, est.to_json("test <&> \"quoted\"")).unwrap();
    let args = |f: &'static str| {
        vec![
            "score".to_string(),
            dir.to_str().unwrap().to_string(),
            p.to_str().unwrap().to_string(),
            "--format".to_string(),
            f.to_string(),
        ]
    };
    let run = |f: &'static str| {
        let a = args(f);
        let a: Vec<&str> = a.iter().map(|s| s.as_str()).collect();
        imubench(&a, tmp.path())
    };
    let (code, xml, _) = run("junit");
    assert_eq!(code, 1);
    let (code, json, _) = run("json");
    assert_eq!(code, 1);
    let json: serde_json::Value = serde_json::from_str(&json).unwrap();
    let checks = json["checks"].as_array().unwrap();
    assert_eq!(json["passed"], false);
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let cases: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("testcase"))
        .collect();
    assert_eq!(cases.len(), checks.len());
    for (case, c) in cases.iter().zip(checks) {
        assert_eq!(case.attribute("name"), c["check"].as_str());
        let has = |tag| case.children().any(|n| n.has_tag_name(tag));
        match c["status"].as_str().unwrap() {
            "fail" => assert!(has("failure")),
            "skipped" => assert!(has("skipped")),
            _ => assert!(!has("failure") && !has("skipped")),
        }
    }
    let suite = doc
        .descendants()
        .find(|n| n.has_tag_name("testsuite"))
        .unwrap();
    assert_eq!(suite.attribute("failures"), Some("3"));
    let skipped = checks.iter().filter(|c| c["status"] == "skipped").count();
    assert_eq!(
        suite.attribute("skipped"),
        Some(skipped.to_string().as_str())
    );
    assert!(skipped > 5);
}

#[test]
fn python_example_estimates_and_scores_end_to_end() {
    let python = std::process::Command::new("python3")
        .arg("--version")
        .output();
    if !python.is_ok_and(|o| o.status.success()) {
        println!("skipped: python3 is not on PATH");
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let script = format!("{}/examples/python/run.sh", env!("CARGO_MANIFEST_DIR"));
    for (preset, key) in [
        ("thesis-n97-accel", "accelerometer"),
        ("thesis-iphone4-gyro", "gyroscope"),
    ] {
        let work = tmp.path().join(preset);
        let out = std::process::Command::new("sh")
            .arg(&script)
            .arg(preset_path(preset))
            .arg(&work)
            .env("IMUBENCH", env!("CARGO_BIN_EXE_imubench"))
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{preset}: {stdout}{}",
            String::from_utf8_lossy(&out.stderr)
        );
        // Horn, Eq. 3.1 and the affine calibration: 13 checks, all passing.
        assert_eq!(
            stdout.lines().filter(|l| l.starts_with("pass ")).count(),
            13,
            "{stdout}"
        );
        assert!(stdout.contains(&format!("pass {key}.misalignment:")));
        assert!(stdout.contains(&format!("pass {key}.bias.x:")));
    }
}

#[test]
fn the_json_schema_lists_exactly_the_keys_the_reader_accepts() {
    let schema: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(format!(
            "{}/docs/estimate.schema.json",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap(),
    )
    .unwrap();
    let mut in_schema: Vec<String> = schema["$defs"]["sensor"]["properties"]
        .as_object()
        .unwrap()
        .keys()
        .cloned()
        .collect();
    let full = r#"{"unit": "g", "misalignment_quat": [1, 0, 0, 0], "misalignment_kind": "horn",
        "scale": [0, 0, 0], "nonorthogonality_rad": [0, 0, 0], "bias": [0, 0, 0],
        "noise_std": [0, 0, 0], "random_walk": [0, 0, 0],
        "bias_instability": {"std": [0, 0, 0], "correlation_time_s": [0, 0, 0]},
        "bias_field": {"degree": 0, "coefficients": [[], [], []]},
        "g_sensitivity": [[0, 0, 0], [0, 0, 0], [0, 0, 0]],
        "orientation": [{"segment": 0, "phi_deg": 0, "theta_deg": 0}]}"#;
    let est = score::parse_estimate(&format!(r#"{{"accelerometer": {full}}}"#)).unwrap();
    let v = serde_json::to_value(est.accelerometer.unwrap()).unwrap();
    let mut accepted: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
    in_schema.sort();
    accepted.sort();
    assert_eq!(in_schema, accepted);
}
