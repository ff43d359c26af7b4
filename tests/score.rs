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

/// imubench's own estimate of `ds`: what its analysis at confidence 0.99 found.
fn own_estimate(ds: &read::Dataset) -> Estimate {
    Estimate::from_report(&imubench::analysis::analyze(ds, 0.99).unwrap())
}

/// Writes `text` to `dir/name`; returns the path as the CLI takes it.
fn write_file(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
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
        let own = own_estimate(&ds);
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
    let own = own_estimate(&ds);
    let write = |name: &str, text: &str| write_file(tmp.path(), name, text);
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
    let own = own_estimate(&ds);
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
    let mut est = own_estimate(&ds);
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
    // Per-pose checks are one test case per family; every other check is its own.
    let per_pose = |c: &serde_json::Value| c["check"].as_str().unwrap().contains(".orientation.");
    let singles: Vec<&serde_json::Value> = checks.iter().filter(|c| !per_pose(c)).collect();
    let poses = checks.iter().filter(|c| per_pose(c)).count();
    assert!(poses > 100, "{poses}");
    assert_eq!(cases.len(), singles.len() + 1);
    let mut single_cases = cases
        .iter()
        .filter(|c| c.attribute("name") != Some("accelerometer.orientation"));
    for c in &singles {
        let case = single_cases.next().unwrap();
        assert_eq!(case.attribute("name"), c["check"].as_str());
        let has = |tag| case.children().any(|n| n.has_tag_name(tag));
        match c["status"].as_str().unwrap() {
            "fail" => assert!(has("failure")),
            "skipped" => assert!(has("skipped")),
            _ => assert!(!has("failure") && !has("skipped")),
        }
    }
    let orientation = cases
        .iter()
        .find(|c| c.attribute("name") == Some("accelerometer.orientation"))
        .unwrap();
    let out = orientation
        .children()
        .find(|n| n.has_tag_name("system-out"))
        .and_then(|n| n.text())
        .unwrap();
    assert!(
        out.contains("0 of ") && out.contains("worst accelerometer.orientation."),
        "{out}"
    );
    let suite = doc
        .descendants()
        .find(|n| n.has_tag_name("testsuite"))
        .unwrap();
    assert_eq!(suite.attribute("failures"), Some("3"));
    let skipped = singles.iter().filter(|c| c["status"] == "skipped").count();
    assert_eq!(
        suite.attribute("skipped"),
        Some(skipped.to_string().as_str())
    );
    assert!(skipped > 5);
    assert!(xml.len() < 40_000, "{} bytes", xml.len());

    // A pose off by three tolerances fails the family's one test case, which names it.
    let card = score::score(&ds, &est, 0.99).unwrap();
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
            ) && c.passed()
        })
        .unwrap();
    let Part::Pose { segment, .. } = pose.check.part else {
        unreachable!()
    };
    let tol = pose.measured.unwrap().tolerance;
    let s = sensor_mut(&mut est, "accelerometer");
    s.noise_std = None;
    for p in s.orientation.as_mut().unwrap() {
        if p.segment == segment {
            p.theta_deg += 3.0 * tol;
        }
    }
    std::fs::write(&p, est.to_json("test")).unwrap();
    let (code, xml, _) = run("junit");
    assert_eq!(code, 1);
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let failure = doc
        .descendants()
        .find(|n| n.has_tag_name("failure"))
        .unwrap();
    let message = failure.attribute("message").unwrap();
    assert!(
        message.starts_with("1 of ")
            && message.contains(&format!(
                "worst accelerometer.orientation.{segment}.theta_deg"
            )),
        "{message}"
    );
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
        // Horn, Eq. 3.1 and the affine calibration: 13 checks, all passing; and the
        // accelerometer's per-pose orientation, all passing too.
        assert!(!stdout.contains("FAIL "), "{stdout}");
        assert_eq!(
            stdout
                .lines()
                .filter(|l| l.starts_with("pass ") && !l.contains(".orientation."))
                .count(),
            13,
            "{stdout}"
        );
        let poses = stdout
            .lines()
            .filter(|l| l.starts_with(&format!("pass {key}.orientation.")))
            .count();
        assert_eq!(poses > 100, key == "accelerometer", "{poses} poses");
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

/// An estimate file's text with `change` applied to its JSON value.
fn edited(est: &Estimate, change: impl FnOnce(&mut serde_json::Value)) -> String {
    let mut v: serde_json::Value = serde_json::from_str(&est.to_json("test")).unwrap();
    change(&mut v);
    v.to_string()
}

#[test]
fn nothing_checked_fails_ci_and_a_misspelt_sensor_names_the_nearest_key() {
    let tmp = tempfile::tempdir().unwrap();
    let (dir, ds) = dataset_for("thesis-n97-accel", None, tmp.path());
    let dir_s = dir.to_str().unwrap();
    let own = own_estimate(&ds);
    let write = |name: &str, text: &str| write_file(tmp.path(), name, text);
    let run = |args: &[&str]| imubench(&[&["score", dir_s][..], args].concat(), tmp.path());
    // The schema's own top-level keys are not "unused".
    let good = write("good.json", &own.to_json("imubench"));
    let (code, _, stderr) = run(&[&good]);
    assert_eq!(code, 0, "{stderr}");
    assert!(!stderr.contains("unknown top-level key"), "{stderr}");
    // A misspelt sensor key: exit 1, the unknown key and the nearest known one named.
    let misspelt = write(
        "misspelt.json",
        &edited(&own, |v| {
            let s = v.as_object_mut().unwrap().remove("accelerometer").unwrap();
            v["accelerometers"] = s;
        }),
    );
    let (code, stdout, stderr) = run(&[&misspelt]);
    assert_eq!(code, 1, "{stdout}{stderr}");
    assert!(
        stderr.contains("unknown top-level key `accelerometers` (nearest known: `accelerometer`)"),
        "{stderr}"
    );
    // Even --allow-empty does not accept a key the schema does not define.
    let (code, _, _) = run(&[&misspelt, "--allow-empty"]);
    assert_eq!(code, 1);
    // No check made: exit 1 unless --allow-empty.
    let empty = write("empty.json", r#"{"format_version": 1, "source": "x"}"#);
    let (code, _, stderr) = run(&[&empty]);
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("no check was made"), "{stderr}");
    let (code, _, stderr) = run(&[&empty, "--allow-empty"]);
    assert_eq!(code, 0, "{stderr}");
    // --require: a prefix at a dot matches; a required quantity left out fails.
    let mut only_noise = own.clone();
    sensor_mut(&mut only_noise, "accelerometer").misalignment_quat = None;
    sensor_mut(&mut only_noise, "accelerometer").misalignment_kind = None;
    let only_noise = write("noise.json", &only_noise.to_json("test"));
    let (code, _, stderr) = run(&[&only_noise, "--require", "accelerometer.noise_std"]);
    assert_eq!(code, 0, "{stderr}");
    let (code, _, stderr) = run(&[
        &only_noise,
        "--require",
        "accelerometer.misalignment,accelerometer.noise_std",
    ]);
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("--require accelerometer.misalignment: no such check was made")
            && !stderr.contains("--require accelerometer.noise_std"),
        "{stderr}"
    );
    // A prefix must end at a dot: `accelerometer.noise` names no check.
    let (code, _, stderr) = run(&[&only_noise, "--require", "accelerometer.noise"]);
    assert_eq!(code, 1, "{stderr}");
    // --min-checks counts the checks made.
    let made = score::score(
        &ds,
        &score::parse_estimate(&std::fs::read_to_string(&only_noise).unwrap()).unwrap(),
        0.99,
    )
    .unwrap()
    .checks
    .iter()
    .filter(|c| c.measured.is_some())
    .count();
    let (code, _, _) = run(&[&only_noise, "--min-checks", &made.to_string()]);
    assert_eq!(code, 0);
    let (code, _, stderr) = run(&[&only_noise, "--min-checks", &(made + 1).to_string()]);
    assert_eq!(code, 1);
    assert!(
        stderr.contains(&format!("only {made} checks made")),
        "{stderr}"
    );
}

#[test]
fn a_nan_in_the_estimate_is_named_by_its_field() {
    for (text, field) in [
        (
            r#"{"accelerometer": {"noise_std": [0.01, NaN, 0.01]}}"#,
            "accelerometer.noise_std[1]",
        ),
        (
            r#"{"source": "NaN in a string is text", "accelerometer": {"orientation": [{"segment": 3, "phi_deg": 1, "theta_deg": -Infinity}]}}"#,
            "accelerometer.orientation[0].theta_deg",
        ),
    ] {
        let e = score::parse_estimate(text).unwrap_err();
        assert_eq!(e.field, field, "{e}");
        assert!(e.message.contains("json.dump"), "{e}");
    }
    // Not JSON for another reason: still the parser's message.
    let e = score::parse_estimate(r#"{"accelerometer": {"noise_std": [0.1, 0.1"#).unwrap_err();
    assert!(e.message.starts_with("not JSON"), "{e}");
}

/// `reference`, its sensors and `uncertainty` are objects (never read positionally), and
/// `format_version` is the schema's constant 1.
#[test]
fn reference_arrays_and_another_format_version_are_refused_by_field() {
    for (text, field, words) in [
        (
            r#"{"reference": [-3710290.99, {}, {}]}"#,
            "reference",
            "expected an object",
        ),
        (
            r#"{"reference": {"gyroscope": [[1, 2, 3], [0.1, 0.2, 0.3]]}}"#,
            "reference.gyroscope",
            "expected an object",
        ),
        (
            r#"{"reference": {"accelerometer": [[1, 2, 3], null]}}"#,
            "reference.accelerometer",
            "expected an object",
        ),
        (
            r#"{"uncertainty": {"gyroscope": [0.1]}}"#,
            "uncertainty.gyroscope",
            "expected an object",
        ),
        (r#"{"format_version": 99}"#, "format_version", "version 1"),
        (r#"{"format_version": "1"}"#, "format_version", "version 1"),
        (r#"{"format_version": 1.5}"#, "format_version", "version 1"),
    ] {
        let e = score::parse_estimate(text).unwrap_err();
        assert_eq!(e.field, field, "{text}: {e}");
        assert!(e.message.contains(words), "{text}: {e}");
    }
    assert!(score::parse_estimate(r#"{"format_version": 1, "reference": null}"#).is_ok());
}

/// Values that cannot be what their key says are refused by field, as the schema's bounds
/// say: a negative sd under `uncertainty` (`minimum: 0`), and a reference rotation vector
/// longer than half a turn (the same rotation as a shorter one, which the run's
/// principal-angle truth would never match component by component).
#[test]
fn negative_uncertainties_and_rotations_beyond_half_a_turn_are_refused_by_field() {
    for (text, field) in [
        (
            r#"{"uncertainty": {"gyroscope": {"scale": [0.1, -1e-9, 0]}}}"#,
            "uncertainty.gyroscope.scale[1]",
        ),
        (
            r#"{"uncertainty": {"accelerometer": {"misalignment_rad": -5}}}"#,
            "uncertainty.accelerometer.misalignment_rad",
        ),
        (
            r#"{"uncertainty": {"accelerometer": {"bias": [-1e300, 0, 0]}}}"#,
            "uncertainty.accelerometer.bias[0]",
        ),
        (
            r#"{"uncertainty": {"gyroscope": {"nonorthogonality_rad": [0, 0, -0.1]}}}"#,
            "uncertainty.gyroscope.nonorthogonality_rad[2]",
        ),
        (
            r#"{"reference": {"gyroscope": {"rotation_deg": [360.98, 0, 0]}}}"#,
            "reference.gyroscope.rotation_deg",
        ),
        (
            r#"{"reference": {"accelerometer": {"rotation_deg": [1e300, 1e300, 1e300]}}}"#,
            "reference.accelerometer.rotation_deg",
        ),
    ] {
        let e = score::parse_estimate(text).unwrap_err();
        assert_eq!(e.field, field, "{text}: {e}");
        // A huge value is echoed short (1e300, not 301 digits).
        assert!(e.message.len() < 200, "{e}");
    }
    // Zero and positive sds, and rotations up to half a turn (either sign) are read.
    for text in [
        r#"{"uncertainty": {"gyroscope": {"misalignment_rad": 0, "scale": [0, 1e-6, 1e300]}}}"#,
        r#"{"reference": {"gyroscope": {"rotation_deg": [0, -180, 0]}}}"#,
        r#"{"reference": {"accelerometer": {"rotation_deg": [103.9, 103.9, -103.9]}}}"#,
    ] {
        assert!(score::parse_estimate(text).is_ok(), "{text}");
    }
}

#[test]
fn tolerances_do_not_move_with_unrelated_checks() {
    let tmp = tempfile::tempdir().unwrap();
    let (_, ds) = dataset_for("thesis-iphone4-accel", None, tmp.path());
    let own = own_estimate(&ds);
    let mut alone = own.clone();
    sensor_mut(&mut alone, "accelerometer").orientation = None;
    let with = score::score(&ds, &own, 0.99).unwrap();
    let without = score::score(&ds, &alone, 0.99).unwrap();
    let poses = with
        .checks
        .iter()
        .filter(|c| c.check.quantity == Quantity::Orientation && c.measured.is_some())
        .count();
    assert!(poses >= 1000, "{poses} orientation checks");
    for name in ["accelerometer.misalignment", "accelerometer.noise_std.x"] {
        let t = |card: &Scorecard| check(card, name).measured.unwrap().tolerance;
        assert_eq!(t(&with), t(&without), "{name}");
    }
    // The run's rate: the families' confidences multiply back to the run's.
    assert!((with.family_confidence.powi(6) - 0.99).abs() < 1e-12);
    for f in &with.families {
        let p = f.per_check_confidence.powi(f.checks as i32);
        assert!((p - with.family_confidence).abs() < 1e-9, "{f:?}");
    }
    assert!(
        with.confidence_statement()
            .contains("Sidak over the 6 check families")
    );
}

/// The hints of check `name`.
fn hints<'a>(card: &'a Scorecard, name: &str) -> &'a [String] {
    let i = card
        .checks
        .iter()
        .position(|c| c.check.to_string() == name)
        .unwrap_or_else(|| panic!("no check {name}"));
    &card.details[i].hints
}

#[test]
fn each_classic_mistake_fails_with_its_hint_and_other_failures_get_none() {
    let tmp = tempfile::tempdir().unwrap();
    let (_, ds) = dataset_for("thesis-iphone4-accel", None, tmp.path());
    let own = own_estimate(&ds);
    let mut right = own.clone();
    let calibration = affine_calibration(&ds, "accelerometer");
    {
        let s = sensor_mut(&mut right, "accelerometer");
        s.scale = calibration.scale;
        s.nonorthogonality_rad = calibration.nonorthogonality_rad;
        s.bias = calibration.bias;
    }
    let card = score::score(&ds, &right, 0.99).unwrap();
    assert!(card.passed(), "{}", card.to_text());
    let theta = card
        .checks
        .iter()
        .find(|c| {
            matches!(
                c.check.part,
                Part::Pose {
                    angle: PoseAngle::Theta,
                    ..
                }
            )
        })
        .unwrap()
        .check
        .to_string();
    let psi_of = |segment: u64| {
        let data = ds
            .sensors
            .iter()
            .find(|s| s.kind.key() == "accelerometer")
            .unwrap();
        data.segments
            .iter()
            .find(|s| s.segment == segment)
            .unwrap()
            .psi_deg
    };
    type Mistake<'a> = Box<dyn Fn(&mut SensorEstimate) + 'a>;
    let mistakes: [(&str, Mistake, &str, &str); 7] = [
        (
            "accelerometer.misalignment",
            Box::new(|s| {
                let [w, x, y, z] = s.misalignment_quat.unwrap();
                s.misalignment_quat = Some([x, y, z, w]);
            }),
            "read as [x, y, z, w]",
            "deg",
        ),
        (
            "accelerometer.bias.z",
            Box::new(|s| s.bias = s.bias.map(|b| b.map(|x| -x))),
            "opposite sign",
            "g",
        ),
        (
            "accelerometer.noise_std.x",
            Box::new(|s| s.noise_std = s.noise_std.map(|b| b.map(|x| x * 1000.0))),
            "a factor 1000",
            "g",
        ),
        (
            "accelerometer.scale.x",
            Box::new(|s| s.scale = s.scale.map(|b| b.map(|x| (1.0 + x) * 9.81 / 9.80665 - 1.0))),
            "9.81/9.80665",
            "",
        ),
        (
            "accelerometer.nonorthogonality_rad.a",
            Box::new(|s| {
                s.nonorthogonality_rad = s.nonorthogonality_rad.map(|b| b.map(f64::to_degrees))
            }),
            "read as degrees",
            "rad",
        ),
        (
            "THETA",
            Box::new(|s| {
                for p in s.orientation.as_mut().unwrap() {
                    p.phi_deg = p.phi_deg.to_radians();
                    p.theta_deg = p.theta_deg.to_radians();
                }
            }),
            "read as radians",
            "deg",
        ),
        (
            "THETA",
            Box::new(|s| {
                // The pose read from the specific force, -g.
                for p in s.orientation.as_mut().unwrap() {
                    let psi = psi_of(p.segment);
                    let g = -imubench::estimate::tilt::gravity_in_arm(p.phi_deg, psi, p.theta_deg);
                    let t = imubench::estimate::tilt::tilt_from_gravity(&g, psi).unwrap();
                    p.phi_deg = t.phi_deg;
                    p.theta_deg = t.theta_deg;
                }
            }),
            "opposite sign",
            "deg",
        ),
    ];
    for (name, mistake, hint, unit) in mistakes {
        let name = if name == "THETA" {
            theta.as_str()
        } else {
            name
        };
        let mut est = right.clone();
        mistake(sensor_mut(&mut est, "accelerometer"));
        let card = score::score(&ds, &est, 0.99).unwrap();
        assert!(check(&card, name).failed(), "{name} ({hint}) passed");
        let got = hints(&card, name);
        assert!(got.iter().any(|h| h.contains(hint)), "{name}: {got:?}");
        let line = card
            .to_text()
            .lines()
            .find(|l| l.starts_with(&format!("FAIL {name}:")))
            .unwrap()
            .to_string();
        assert!(line.contains("-- hint: "), "{line}");
        if !unit.is_empty() {
            assert!(line.contains(&format!(" {unit} tolerance")), "{line}");
        }
    }
    // Divided by N - k: the ratio is named with its value.
    let pred_ratio = {
        let data = ds
            .sensors
            .iter()
            .find(|s| s.kind.key() == "accelerometer")
            .unwrap();
        let (steady, _) = data.steady();
        let n: f64 = steady.segments.iter().map(|s| s.count as f64).sum();
        let k = steady.segments.len() as f64;
        (n / (n - k)).sqrt()
    };
    let mut est = right.clone();
    let s = sensor_mut(&mut est, "accelerometer");
    s.noise_std = s.noise_std.map(|b| b.map(|x| x * pred_ratio));
    let card = score::score(&ds, &est, 0.99).unwrap();
    let noise = check(&card, "accelerometer.noise_std.x");
    if noise.failed() {
        assert!(
            hints(&card, "accelerometer.noise_std.x")
                .iter()
                .any(|h| h.contains("sqrt(N/(N-k))"))
        );
    } else {
        // The check cannot tell that ratio here: no hint on a pass.
        assert!(hints(&card, "accelerometer.noise_std.x").is_empty());
    }
    // A rotation three tolerances off has no classic signature: no hint.
    let tol = check(&card, "accelerometer.misalignment")
        .measured
        .unwrap()
        .tolerance;
    let mut est = right.clone();
    let s = sensor_mut(&mut est, "accelerometer");
    s.misalignment_quat = Some(turned(s.misalignment_quat.unwrap(), 3.0 * tol));
    let card = score::score(&ds, &est, 0.99).unwrap();
    assert!(check(&card, "accelerometer.misalignment").failed());
    assert!(hints(&card, "accelerometer.misalignment").is_empty());
}

#[test]
fn an_orientation_is_printed_as_written() {
    let tmp = tempfile::tempdir().unwrap();
    let (_, ds) = dataset_for("thesis-iphone4-accel", None, tmp.path());
    let mut est = own_estimate(&ds);
    let s = sensor_mut(&mut est, "accelerometer");
    let pose = s
        .orientation
        .as_mut()
        .unwrap()
        .iter_mut()
        .find(|p| p.theta_deg < -100.0)
        .unwrap();
    let written = pose.theta_deg + 360.0;
    pose.theta_deg = written;
    let segment = pose.segment;
    let card = score::score(&ds, &est, 0.99).unwrap();
    let name = format!("accelerometer.orientation.{segment}.theta_deg");
    assert!(check(&card, &name).passed());
    let line = card
        .to_text()
        .lines()
        .find(|l| l.contains(&format!("{name}:")))
        .unwrap()
        .to_string();
    let shown: f64 = line
        .split("estimate ")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((shown - written).abs() < 1e-3, "{line}");
    assert!(line.contains(" deg (compared as its equivalent "), "{line}");
}

/// Six holds, one per body axis up and down, joined by slews, with the arm's settling
/// after each segment start and no `acquire_s` (a Ferraris-style session); `hold_window`
/// is written on every hold when given.
fn ferraris_scenario(hold_window: Option<[f64; 2]>) -> String {
    let poses = [
        (0.0, 0.0, 0.0),
        (0.0, 0.0, 180.0),
        (0.0, 0.0, 90.0),
        (0.0, 0.0, -90.0),
        (0.0, 90.0, 90.0),
        (0.0, 90.0, -90.0),
    ];
    let mut text = String::from(
        "[scenario]\nname = \"ferraris\"\nseed = 7\n[arm]\nprotocol = \"segments\"\nsettling = { amplitude_deg = 0.5, frequency_hz = 4.0, decay_s = 0.3 }\n",
    );
    for (i, (phi, psi, theta)) in poses.iter().enumerate() {
        text.push_str(&format!(
            "[[arm.segments]]\nkind = \"hold\"\nduration_s = 10.0\nphi_deg = {phi:?}\npsi_deg = {psi:?}\ntheta_deg = {theta:?}\n"
        ));
        if let Some([a, b]) = hold_window {
            text.push_str(&format!("acquire_s = [{a:?}, {b:?}]\n"));
        }
        if let Some((p2, s2, t2)) = poses.get(i + 1) {
            text.push_str(&format!(
                "[[arm.segments]]\nkind = \"slew\"\nduration_s = 3.0\nphi_deg = {phi:?}\npsi_deg = {psi:?}\ntheta_deg = {theta:?}\nto = {{ phi_deg = {p2:?}, psi_deg = {s2:?}, theta_deg = {t2:?} }}\n"
            ));
        }
    }
    text.push_str(
        "[gyroscope]\nrange_dps = 250.0\nbits = 16\nrate_hz = 100.0\nnoise_std_dps = 0.1\nbias_dps = [0.5, -0.3, 0.2]\nscale_ppm = [2000.0, -1000.0, 500.0]\nmisalignment_deg = [0.5, -0.3, 0.2]\n",
    );
    text
}

fn ferraris_dataset(dir: &Path, hold_window: Option<[f64; 2]>) -> read::Dataset {
    let loaded = load(&ferraris_scenario(hold_window), &[]);
    pipeline::write_dataset(&loaded, dir).unwrap();
    read::read_dataset(dir).unwrap()
}

#[test]
fn a_ferraris_session_scores_the_gyroscope_bias_from_its_holds() {
    let tmp = tempfile::tempdir().unwrap();
    let ds = ferraris_dataset(&tmp.path().join("ds"), None);
    let truth = ds.manifest.truth.as_ref().unwrap();
    let b0 = truth
        .get(&imubench::scenario::SensorKind::Gyroscope)
        .unwrap()
        .bias;
    let est = |bias: [f64; 3]| {
        score::parse_estimate(&format!(r#"{{"gyroscope": {{"bias": {bias:?}}}}}"#)).unwrap()
    };
    let card = score::score(&ds, &est(b0), 0.99).unwrap();
    assert!(card.passed(), "{}", card.to_text());
    let bias = check(&card, "gyroscope.bias.x");
    let tol = bias.measured.unwrap().tolerance;
    assert!(bias.note.contains("zero true input alone"), "{}", bias.note);
    assert!(tol > 0.0 && tol < 0.01, "{tol}");
    // The misalignment still has nothing to be judged on, and says so.
    assert!(
        score::score(
            &ds,
            &score::parse_estimate(r#"{"gyroscope": {"scale": [0, 0, 0]}}"#).unwrap(),
            0.99
        )
        .unwrap()
        .checks
        .iter()
        .any(|c| c.check.to_string() == "gyroscope.scale" && c.note.contains("not determined"))
    );
    // Three tolerances off fails.
    let off = [b0[0] + 3.0 * tol, b0[1], b0[2]];
    let card = score::score(&ds, &est(off), 0.99).unwrap();
    assert!(check(&card, "gyroscope.bias.x").failed());
}

#[test]
fn the_default_hold_window_leaves_the_settling_out_and_a_wide_tolerance_is_flagged() {
    let tmp = tempfile::tempdir().unwrap();
    let ds = ferraris_dataset(&tmp.path().join("default"), None);
    // The default window of a hold starts when the settling envelope is below 1e-3 of
    // its amplitude: decay_s ln 1000.
    let window = ds.scenario.arm.segments[0].acquire_ns;
    let start_s = window[0] as f64 / 1e9;
    assert!((start_s - 0.3 * 1000f64.ln()).abs() < 1e-6, "{start_s}");
    let noise = |ds: &read::Dataset, v: f64| {
        score::score(
            ds,
            &score::parse_estimate(&format!(
                r#"{{"gyroscope": {{"noise_std": [{v:?}, {v:?}, {v:?}]}}}}"#
            ))
            .unwrap(),
            0.99,
        )
        .unwrap()
    };
    let right = noise(&ds, 0.1);
    assert!(right.passed(), "{}", right.to_text());
    assert!(right.details.iter().all(|d| d.warning.is_none()));
    // A wrong noise of 0.128 deg/s (28% high) fails now.
    assert!(check(&noise(&ds, 0.128), "gyroscope.noise_std.x").failed());

    // Acquiring from each hold's start keeps the transient: the check cannot tell, and
    // its line says so.
    let whole = ferraris_dataset(&tmp.path().join("whole"), Some([0.0, 10.0]));
    let card = noise(&whole, 0.128);
    let c = check(&card, "gyroscope.noise_std.x");
    let m = c.measured.unwrap();
    assert!(c.passed() && m.tolerance > 0.5 * m.truth, "{m:?}");
    let line = card
        .to_text()
        .lines()
        .find(|l| l.starts_with("pass gyroscope.noise_std.x:"))
        .unwrap()
        .to_string();
    assert!(
        line.contains("-- warning: cannot tell: the tolerance is"),
        "{line}"
    );
    assert!(line.contains("settling"), "{line}");
}

#[test]
fn bad_gate_flags_exit_2_naming_the_flag() {
    let tmp = tempfile::tempdir().unwrap();
    let (dir, ds) = dataset_for("thesis-n97-accel", None, tmp.path());
    let dir_s = dir.to_str().unwrap();
    let own = own_estimate(&ds);
    let good = tmp.path().join("good.json");
    std::fs::write(&good, own.to_json("imubench")).unwrap();
    let good = good.to_str().unwrap();
    let run = |args: &[&str]| imubench(&[&["score", dir_s, good][..], args].concat(), tmp.path());
    // Bad input: exit 2, the flag named.
    for (args, flag) in [
        (&["--require", ""][..], "--require"),
        (
            &[
                "--require",
                "accelerometer.noise_std,,accelerometer.misalignment",
            ],
            "--require",
        ),
        (&["--min-checks", "-1"], "--min-checks"),
        (&["--min-checks=-1"], "--min-checks"),
        (&["--min-checks", "99999999999999999999999"], "--min-checks"),
        (&["--min-checks", "two"], "--min-checks"),
        (&["--min-checks", ""], "--min-checks"),
    ] {
        let (code, stdout, stderr) = run(args);
        assert_eq!(code, 2, "{args:?}: {stdout}{stderr}");
        assert!(stderr.contains(flag), "{args:?}: {stderr}");
        assert!(stdout.is_empty(), "{args:?}: {stdout}");
    }
    // A well-formed name no check has: the gate fails (exit 1, the name given back).
    let (code, _, stderr) = run(&["--require", "accelerometer.no_such_check"]);
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("--require accelerometer.no_such_check: no check of that name exists"),
        "{stderr}"
    );
    // A huge --min-checks that parses is a gate failure, not bad input.
    let (code, _, stderr) = run(&["--min-checks", &usize::MAX.to_string()]);
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains(&format!("--min-checks {}: only", usize::MAX)),
        "{stderr}"
    );
}
