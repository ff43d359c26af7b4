//! The hand-held protocols (ferraris, multi_position), the static-interval detector and
//! `imubench calibrate`: recovery within the derived tolerances (size), a wrong truth
//! failing (power), noise-free data passing, and bad input refused.

use crate::common::*;
use imubench::analysis;
use imubench::arm;
use imubench::estimate::statics::{self, Settings};
use imubench::pipeline;
use imubench::scenario::Motion;
use imubench::validate::Validation;

fn dataset(preset_name: &str, sets: &[&str], ideal: bool) -> imubench::dataset::read::Dataset {
    let mut loaded = load(&preset(preset_name), sets);
    if ideal {
        loaded.scenario = loaded.scenario.ideal();
    }
    pipeline::simulate_in_memory(&loaded)
}

fn hand_checks(v: &Validation, prefix: &str) -> usize {
    v.checks
        .iter()
        .filter(|c| c.check.to_string().contains(prefix))
        .count()
}

/// Every static interval lies inside one hold, within this many samples of the hold's
/// ends (25 samples of half a window at 100 Hz, plus the gentle start and end of a
/// minimum-jerk move until its rate leaves the noise; measured at most 19 samples on the
/// presets' seeds below, the bound leaves room for other seeds); every hold has exactly
/// one; none lies in a turn or a move.
const BOUNDARY_SAMPLES: i64 = 60;

fn detector_matches_the_holds(preset_name: &str, seed: u64) {
    let seed_set = format!("scenario.seed={seed}");
    let ds = dataset(preset_name, &[&seed_set], false);
    let accel = &ds.series[0];
    let gyro = ds.series.get(1);
    let seg = statics::detect(accel, gyro, &Settings::default()).unwrap();
    let realised = arm::realise(&ds.scenario.arm, ds.scenario.seed);
    let bounds = realised.boundaries_ns();
    let period_ns = 10_000_000i64;
    let mut holds = 0;
    for (i, s) in realised.segments.iter().enumerate() {
        let (t0, t1) = (bounds[i], bounds[i + 1]);
        let inside: Vec<_> = seg
            .statics
            .iter()
            .filter(|iv| iv.t_start_ns < t1 && iv.t_end_ns >= t0)
            .collect();
        match s.motion {
            Motion::Hold(_) => {
                holds += 1;
                assert_eq!(
                    inside.len(),
                    1,
                    "{preset_name}: hold {i} has {} statics",
                    inside.len()
                );
                let iv = inside[0];
                assert!(
                    iv.t_start_ns >= t0 && iv.t_end_ns < t1,
                    "hold {i}: a static runs over its ends"
                );
                let early = (iv.t_start_ns - t0) / period_ns;
                let late = (t1 - iv.t_end_ns) / period_ns;
                assert!(
                    early <= BOUNDARY_SAMPLES && late <= BOUNDARY_SAMPLES,
                    "{preset_name} seed {seed}: hold {i} found {early} samples after its start, {late} before its end"
                );
            }
            _ => {
                // No static sample in the interior of a move or a turn.
                for iv in seg.statics.iter() {
                    assert!(
                        !(iv.t_start_ns > t0 && iv.t_end_ns < t1),
                        "{preset_name}: a false static interval inside segment {i}"
                    );
                }
            }
        }
    }
    // A hold after a turn at the same node merges with nothing: holds and statics pair up.
    assert_eq!(seg.statics.len(), holds);
}

#[test]
fn the_detector_finds_each_hold_near_its_boundaries_and_nothing_in_the_turns() {
    for seed in [1995, 7, 8] {
        detector_matches_the_holds("ferraris", seed);
    }
    detector_matches_the_holds("multi-position", 2014);
}

#[test]
fn ferraris_identifies_the_faces_and_turns_and_passes_its_checks() {
    let ds = dataset("ferraris", &[], false);
    let a = analysis::analyze(&ds, 0.99).unwrap();
    let cal = a.hand_calibration.clone().unwrap().unwrap();
    assert_eq!(cal.turns.len(), 3);
    for (axis, t) in cal.turns.iter().enumerate() {
        assert_eq!(t.axis, axis);
        assert!((t.integral_deg[axis].abs() - 360.0).abs() < 10.0);
    }
    let faces: Vec<_> = cal.statics.iter().filter_map(|s| s.face).collect();
    assert_eq!(
        faces.len(),
        cal.statics.len(),
        "every Ferraris hold is a face"
    );
    let v = a.validation.unwrap();
    // Misalignment, 3 scale, 3 non-orthogonality, 3 bias per sensor.
    assert_eq!(hand_checks(&v, "calibration.ferraris."), 20);
    for c in &v.checks {
        assert!(c.passed(), "{}: {}", c.check, c.note);
    }
}

#[test]
fn multi_position_passes_its_checks_and_says_misalignment_is_not_observable() {
    let ds = dataset("multi-position", &[], false);
    let a = analysis::analyze(&ds, 0.99).unwrap();
    let v = a.validation.unwrap();
    assert_eq!(hand_checks(&v, "calibration.multi_position."), 18);
    for c in &v.checks {
        assert!(c.passed(), "{}: {}", c.check, c.note);
    }
    let na: Vec<String> = v
        .not_applicable
        .iter()
        .map(|c| c.check.to_string())
        .collect();
    assert!(na.contains(&"accelerometer.calibration.multi_position.misalignment".to_string()));
    assert!(na.contains(&"gyroscope.calibration.multi_position.misalignment".to_string()));
}

#[test]
fn noise_free_data_pass_and_recover_the_truth() {
    for name in ["ferraris", "multi-position"] {
        let ds = dataset(name, &[], true);
        let a = analysis::analyze(&ds, 0.99).unwrap();
        let v = a.validation.unwrap();
        assert!(!v.checks.is_empty());
        for c in &v.checks {
            assert!(c.passed(), "{name} --ideal: {}: {}", c.check, c.note);
        }
    }
    // Multi-position on noise-free data: the injected (zero) errors to the converter's
    // rounding (each static mean off by at most LSB / 2 = 1.2e-4 g; a fit of 20 of them
    // stays within one LSB, 2.4e-4, in scale and bias).
    let ds = dataset("multi-position", &[], true);
    let lsb = 16.0 / 65536.0;
    let cal = analysis::hand_calibration(&ds, None).unwrap().unwrap();
    for j in 0..3 {
        assert!(
            cal.accelerometer.scale[j].abs() < lsb,
            "{:?}",
            cal.accelerometer.scale
        );
        assert!(
            cal.accelerometer.bias[j].abs() < lsb,
            "{:?}",
            cal.accelerometer.bias
        );
    }
}

/// Power: the same estimates against a truth moved by a few tolerances fail.
#[test]
fn a_wrong_truth_fails() {
    for name in ["ferraris", "multi-position"] {
        let ds = dataset(name, &[], false);
        let a = analysis::analyze(&ds, 0.99).unwrap();
        let v = a.validation.unwrap();
        for c in v
            .checks
            .iter()
            .filter(|c| c.check.to_string().contains("calibration."))
        {
            let m = c.measured.unwrap();
            assert!(m.tolerance > 0.0 && m.tolerance.is_finite(), "{}", c.check);
            assert_eq!(
                c.passes_with_truth(m.truth + 3.0 * m.tolerance),
                Some(false),
                "{}",
                c.check
            );
            assert_eq!(
                c.passes_with_truth(m.truth - 3.0 * m.tolerance),
                Some(false),
                "{}",
                c.check
            );
        }
        // A truth with the wrong scale (1 % off on x) fails outright.
        let mut wrong = ds.clone();
        let t = wrong.manifest.truth.as_mut().unwrap();
        t.get_mut(&imubench::scenario::SensorKind::Accelerometer)
            .unwrap()
            .scale[0] += 0.01;
        let v = analysis::analyze(&wrong, 0.99).unwrap().validation.unwrap();
        assert!(
            v.checks
                .iter()
                .any(|c| c.failed() && c.check.to_string().ends_with("scale.x")),
            "{name}: a 1 % scale error passed"
        );
    }
}

#[test]
fn calibrate_writes_an_estimate_score_accepts_and_refuses_to_overwrite() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("f");
    let d = dir.to_str().unwrap();
    let (code, _, err) = imubench(&["generate", "ferraris", "--out", d], tmp.path());
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = imubench(&["calibrate", d], tmp.path());
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("calibrate: ferraris"),
        "auto says which: {err}"
    );
    let json = std::fs::read_to_string(dir.join("calibration.json")).unwrap();
    let est = imubench::score::parse_estimate(&json).unwrap();
    assert!(est.other_keys.is_empty(), "{:?}", est.other_keys);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert!(v["uncertainty"]["gyroscope"]["scale"].is_array());
    assert!(dir.join("calibration.md").is_file());
    // score judges it with the hand-held families and tolerances: calibrate's own passes.
    let est_path = dir.join("calibration.json");
    let (code, out, err) = imubench(&["score", d, est_path.to_str().unwrap()], tmp.path());
    assert_eq!(code, 0, "score failed calibrate's own estimate: {out}{err}");
    assert!(out.contains("calibration.ferraris.bias.x"), "{out}");
    // A second run without --force changes nothing and exits 2.
    let (code, _, err) = imubench(&["calibrate", d], tmp.path());
    assert_eq!(code, 2);
    assert!(err.contains("--force"), "{err}");
    assert_eq!(std::fs::read_to_string(&est_path).unwrap(), json);
    let (code, _, _) = imubench(
        &["calibrate", d, "--force", "--protocol", "multi-position"],
        tmp.path(),
    );
    // Ferraris' 11 holds are enough orientations for the multi-position fit too.
    assert_eq!(code, 0);
}

#[test]
fn calibrate_refuses_bad_input_with_the_file_and_line() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("f");
    let d = dir.to_str().unwrap();
    assert_eq!(
        imubench(&["generate", "ferraris", "--out", d], tmp.path()).0,
        0
    );
    // Truncated in the middle of a row.
    let path = dir.join("accel.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, &text[..text.len() / 2]).unwrap();
    let (code, _, err) = imubench(&["calibrate", d], tmp.path());
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("accel.csv:"), "names the file and line: {err}");
    assert!(!dir.join("calibration.json").exists(), "no partial output");
    // A missing directory, a FIFO for the accelerometer file.
    let (code, _, err) = imubench(&["calibrate", "/nonexistent/x"], tmp.path());
    assert_eq!(code, 2, "{err}");
    std::fs::remove_file(&path).unwrap();
    let status = std::process::Command::new("mkfifo")
        .arg(&path)
        .status()
        .unwrap();
    assert!(status.success());
    let (code, _, err) = imubench(&["calibrate", d], tmp.path());
    assert_eq!(code, 2);
    assert!(err.contains("FIFO"), "{err}");
    // A static record has no faces: ferraris says which are missing.
    let s = tmp.path().join("s");
    let toml = preset("multi-position").replace("poses = 20", "poses = 9");
    std::fs::write(tmp.path().join("mp.toml"), toml).unwrap();
    assert_eq!(
        imubench(
            &[
                "generate",
                tmp.path().join("mp.toml").to_str().unwrap(),
                "--out",
                s.to_str().unwrap()
            ],
            tmp.path()
        )
        .0,
        0
    );
    let (code, _, err) = imubench(
        &["calibrate", s.to_str().unwrap(), "--protocol", "ferraris"],
        tmp.path(),
    );
    assert_eq!(code, 2);
    assert!(
        err.contains("ferraris: no static interval shows face"),
        "{err}"
    );
}

#[test]
fn hand_held_keys_are_validated_by_name() {
    let bad = [
        ("arm.poses=5", "multi-position", "arm.poses"),
        ("arm.hold_s=-1", "ferraris", "arm.hold_s"),
        ("arm.turn_s=nan", "ferraris", "arm.turn_s"),
        (
            "arm.turn_rate_variation=0.95",
            "ferraris",
            "arm.turn_rate_variation",
        ),
        ("arm.face_error_deg=1e300", "ferraris", "arm.face_error_deg"),
        (
            "arm.tremor.amplitude_deg=2.0",
            "ferraris",
            "arm.tremor.amplitude_deg",
        ),
        (
            "arm.tremor.frequency_hz=0",
            "multi-position",
            "arm.tremor.frequency_hz",
        ),
        ("arm.poses=12", "ferraris", "arm.poses"),
        ("arm.turn_s=3", "multi-position", "arm.turn_s"),
        (
            "arm.repeatability_deg=0.1",
            "ferraris",
            "arm.repeatability_deg",
        ),
    ];
    for (set, name, field) in bad {
        let e = imubench::scenario::load_str(
            &preset(name),
            std::path::Path::new("x.toml"),
            &[set.to_string()],
        )
        .err()
        .unwrap_or_else(|| panic!("{set} should be refused"));
        assert!(format!("{e:#}").contains(field), "{set}: {e:#}");
    }
    // The arm protocols refuse the hand-held keys.
    let e = imubench::scenario::load_str(
        &preset("thesis-iphone4-accel"),
        std::path::Path::new("x.toml"),
        &["arm.slew_s=2".to_string()],
    )
    .err()
    .unwrap();
    assert!(format!("{e:#}").contains("arm.slew_s"), "{e:#}");
}

#[test]
fn hand_held_datasets_are_deterministic_and_seeded() {
    let a = dataset("ferraris", &[], false);
    let b = dataset("ferraris", &[], false);
    assert_eq!(a.series, b.series);
    let c = dataset("ferraris", &["scenario.seed=1"], false);
    assert_ne!(
        a.series[0].meas, c.series[0].meas,
        "the placements follow the seed"
    );
}

#[test]
fn calibrate_refuses_a_cut_file_a_reading_beyond_full_scale_and_its_own_inputs_as_output() {
    let tmp = tempfile::tempdir().unwrap();
    let generate = |name: &str| {
        let d = tmp.path().join(name);
        let code = imubench(
            &["generate", "ferraris", "--out", d.to_str().unwrap()],
            tmp.path(),
        )
        .0;
        assert_eq!(code, 0);
        d
    };
    // Cut at a line end: a well-formed but shorter file; the manifest's count tells.
    let cut = generate("cut");
    let gyro = cut.join("gyro.csv");
    let text = std::fs::read_to_string(&gyro).unwrap();
    let keep: String = text.split_inclusive('\n').take(9901).collect();
    std::fs::write(&gyro, keep).unwrap();
    let (code, _, err) = imubench(&["calibrate", cut.to_str().unwrap()], tmp.path());
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("gyro.csv: 9900 rows, the manifest says"),
        "{err}"
    );
    assert!(!cut.join("calibration.json").exists());
    // 1e300 in the accelerometer's x at line 200: beyond its full scale, line named.
    let big = generate("big");
    let accel = big.join("accel.csv");
    let text = std::fs::read_to_string(&accel).unwrap();
    let edited: String = text
        .split_inclusive('\n')
        .enumerate()
        .map(|(i, line)| {
            if i == 199 {
                let mut f: Vec<&str> = line.trim_end().split(',').collect();
                f[10] = "1e300";
                f.join(",") + "\n"
            } else {
                line.to_string()
            }
        })
        .collect();
    std::fs::write(&accel, edited).unwrap();
    let (code, _, err) = imubench(&["calibrate", big.to_str().unwrap()], tmp.path());
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("accel.csv:200:") && err.contains("full scale"),
        "{err}"
    );
    // --out naming one of the dataset's inputs is refused even with --force.
    let own = generate("own");
    let before = std::fs::read(own.join("accel.csv")).unwrap();
    let out = own.join("accel.csv");
    let (code, _, err) = imubench(
        &[
            "calibrate",
            own.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--force",
        ],
        tmp.path(),
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("one of the dataset's own files"), "{err}");
    assert_eq!(std::fs::read(own.join("accel.csv")).unwrap(), before);
    // calibrate's own files do not stop `run --force` from replacing the directory.
    let (code, _, err) = imubench(&["calibrate", own.to_str().unwrap()], tmp.path());
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = imubench(
        &[
            "generate",
            "ferraris",
            "--out",
            own.to_str().unwrap(),
            "--force",
        ],
        tmp.path(),
    );
    assert_eq!(code, 0, "{err}");
}

/// Power of a scored check: `est` with `c`'s quantity moved by 3 of its tolerances fails it
/// on `ds` (`name` the case, for the messages).
fn moved_by_three_tolerances_fails(
    name: &str,
    ds: &imubench::dataset::read::Dataset,
    est: &imubench::score::Estimate,
    c: &imubench::validate::Check,
) {
    use imubench::validate::{Part, Quantity};
    let m = c.measured.unwrap();
    let mut wrong = est.clone();
    let sensor = match c.check.sensor {
        imubench::scenario::SensorKind::Accelerometer => wrong.accelerometer.as_mut(),
        imubench::scenario::SensorKind::Gyroscope => wrong.gyroscope.as_mut(),
    }
    .unwrap();
    let step = 3.0 * m.tolerance;
    match (c.check.quantity, c.check.part) {
        (Quantity::Scale, Part::Axis(a)) => sensor.scale.as_mut().unwrap()[a as usize] += step,
        (Quantity::Bias, Part::Axis(a)) => sensor.bias.as_mut().unwrap()[a as usize] += step,
        (Quantity::NonorthogonalityRad, Part::Angle(a)) => {
            sensor.nonorthogonality_rad.as_mut().unwrap()[a as usize] += step
        }
        (Quantity::Misalignment, Part::Whole) => {
            // Turn the estimate by 3 tolerances (deg) about x: its angle from the
            // injected rotation is then at least 3 tol - estimate > tolerance.
            let q = sensor.misalignment_quat.unwrap();
            let est_q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                q[0], q[1], q[2], q[3],
            ));
            let turned = nalgebra::UnitQuaternion::from_axis_angle(
                &nalgebra::Vector3::x_axis(),
                step.to_radians(),
            ) * est_q;
            sensor.misalignment_quat = Some([turned.w, turned.i, turned.j, turned.k]);
        }
        other => panic!("{name}: unexpected check {other:?}"),
    }
    let card = imubench::score::score(ds, &wrong, 0.99).unwrap();
    let again = card.checks.iter().find(|x| x.check == c.check).unwrap();
    assert!(
        again.failed(),
        "{name}: {} moved by 3 tolerances passed",
        c.check
    );
}

/// `score` on a hand-held dataset uses the hand-held families and tolerances (score::hand):
/// calibrate's own estimate passes every check (size), and each check fails once its
/// quantity is moved by 3 times its tolerance (power); an estimate naming another
/// protocol is refused (exit 2, field `protocol`).
#[test]
fn score_judges_a_hand_held_calibration_with_the_hand_held_tolerances() {
    let tmp = tempfile::tempdir().unwrap();
    for (name, made_expected) in [("ferraris", 20), ("multi-position", 18)] {
        let dir = tmp.path().join(name);
        let d = dir.to_str().unwrap();
        let (code, _, err) = imubench(&["generate", name, "--out", d], tmp.path());
        assert_eq!(code, 0, "{err}");
        let (code, _, err) = imubench(&["calibrate", d], tmp.path());
        assert_eq!(code, 0, "{err}");
        let json = std::fs::read_to_string(dir.join("calibration.json")).unwrap();
        let est = imubench::score::parse_estimate(&json).unwrap();
        let ds = imubench::dataset::read::read_dataset(&dir).unwrap();
        let card = imubench::score::score(&ds, &est, 0.99).unwrap();
        assert!(card.passed(), "{name}: {}", card.to_text());
        let made: Vec<_> = card
            .checks
            .iter()
            .filter(|c| c.measured.is_some())
            .collect();
        assert_eq!(made.len(), made_expected, "{name}: {}", card.to_text());
        assert!(made.iter().all(|c| {
            c.check
                .to_string()
                .contains(&format!("calibration.{}", name.replace('-', "_")))
        }));
        for c in &made {
            moved_by_three_tolerances_fails(name, &ds, &est, c);
        }
        // An estimate naming the other hand-held protocol is refused with the field.
        let other = if name == "ferraris" {
            "multi-position"
        } else {
            "ferraris"
        };
        let bad = json.replacen(
            &format!("\"protocol\": \"{name}\""),
            &format!("\"protocol\": \"{other}\""),
            1,
        );
        assert_ne!(bad, json, "the estimate names its protocol");
        let bad_path = tmp.path().join(format!("{name}-other.json"));
        std::fs::write(&bad_path, bad).unwrap();
        let (code, _, err) = imubench(&["score", d, bad_path.to_str().unwrap()], tmp.path());
        assert_eq!(code, 2, "{err}");
        assert!(err.contains("protocol"), "{err}");
    }
}

/// `calibrate --protocol known-poses` writes a linearised uncertainty from the data alone
/// (the numerical Jacobian of the whole solve times each segment mean's own scatter): on
/// the thesis presets it agrees with the sd behind `score`'s tolerance for the same affine
/// model, which is derived from the truth's noise and quantization (`tolerance / z(p)`, z
/// at the family's per-check Sidak confidence), within 25 % (the data's scatter of a few
/// hundred samples per segment estimates the noise to a few %; the undithered rounding is
/// modelled as its average over the input's offset, where the truth knows the offset).
/// Measured on thesis-iphone4-accel, whose z axis is undithered (noise far below its
/// LSB), the data's sd is 0.66x to 2x the truth's: that preset is left out.
#[test]
fn known_poses_writes_a_linearised_uncertainty_that_matches_the_validation() {
    let tmp = tempfile::tempdir().unwrap();
    for (preset, sensor) in [
        ("thesis-iphone4-gyro", "gyroscope"),
        ("thesis-n97-accel", "accelerometer"),
    ] {
        let dir = tmp.path().join(preset);
        let d = dir.to_str().unwrap();
        let (code, _, err) = imubench(&["generate", preset, "--out", d], tmp.path());
        assert_eq!(code, 0, "{err}");
        let (code, _, err) = imubench(&["calibrate", d, "--protocol", "known-poses"], tmp.path());
        assert_eq!(code, 0, "{err}");
        let est: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("calibration.json")).unwrap())
                .unwrap();
        let path = dir.join("calibration.json");
        let (code, out, err) = imubench(
            &["score", d, path.to_str().unwrap(), "--format", "json"],
            tmp.path(),
        );
        assert_eq!(code, 0, "{preset}: {out}{err}");
        let card: serde_json::Value = serde_json::from_str(&out).unwrap();
        let unc = &est["uncertainty"][sensor];
        let mut compared = 0;
        for check in card["checks"].as_array().unwrap() {
            let name = check["check"].as_str().unwrap();
            let Some(rest) = name.strip_prefix(&format!("{sensor}.")) else {
                continue;
            };
            let parts: Vec<&str> = rest.split('.').collect();
            let (key, index) = match parts.as_slice() {
                [q @ ("scale" | "bias"), axis] => (*q, "xyz".find(axis).unwrap()),
                ["nonorthogonality_rad", angle] => {
                    ("nonorthogonality_rad", "abc".find(angle).unwrap())
                }
                _ => continue,
            };
            let family = format!("{sensor}.{key}");
            let p = card["families"]
                .as_array()
                .unwrap()
                .iter()
                .find(|f| f["family"] == family.as_str())
                .unwrap()["per_check_confidence"]
                .as_f64()
                .unwrap();
            let z = imubench::estimate::allan::chi2_quantile(p, 1.0).sqrt();
            let sd_truth = check["tolerance"].as_f64().unwrap() / z;
            let sd_data = unc[key][index].as_f64().unwrap();
            let ratio = sd_data / sd_truth;
            assert!(
                (0.75..=1.25).contains(&ratio),
                "{preset} {name}: sd from the data {sd_data:e}, from the truth {sd_truth:e}"
            );
            compared += 1;
        }
        assert_eq!(
            compared, 9,
            "{preset}: scale, non-orthogonality and bias per axis"
        );
        assert!(unc["misalignment_rad"].as_f64().unwrap() > 0.0);
    }
}

/// `calibrate --protocol known-poses` then `score` on the same dataset: the file's
/// `full_calibration` rotation, scale, non-orthogonality and bias are the affine
/// least-squares calibration score judges (docs/score.md, "The affine calibration"), so on
/// every thesis preset and every-term (seeds as the presets have them) each check made
/// passes and `score` exits 0; a family the data do not determine is not applicable with
/// its reason, and the families the file does not hold (noise, orientation, ...) are
/// skipped with "not in the estimate". Power: each made check fails, and `score` exits 1,
/// once its quantity alone is moved by 3 times its tolerance (the misalignment by turning
/// the quaternion 3 tolerances about x: its angle from the truth is then at least
/// 3 tol - |estimate| > tol). Before the fix calibrate wrote the affine part of the fit
/// with the bias field (analyze's full calibration), which converges elsewhere: every check
/// of thesis-n97-accel failed.
#[test]
fn known_poses_calibration_passes_score_and_a_moved_estimate_fails() {
    use imubench::validate::{Quantity, Status};
    let tmp = tempfile::tempdir().unwrap();
    for name in [
        "thesis-iphone4-accel",
        "thesis-iphone4-gyro",
        "thesis-n97-accel",
        "every-term",
    ] {
        let dir = tmp.path().join(name);
        let d = dir.to_str().unwrap();
        let (code, _, err) = imubench(&["generate", name, "--out", d], tmp.path());
        assert_eq!(code, 0, "{err}");
        let (code, _, err) = imubench(&["calibrate", d, "--protocol", "known-poses"], tmp.path());
        assert_eq!(code, 0, "{err}");
        let path = dir.join("calibration.json");
        let (code, out, err) = imubench(&["score", d, path.to_str().unwrap()], tmp.path());
        assert_eq!(code, 0, "{name}: {out}{err}");
        let json = std::fs::read_to_string(&path).unwrap();
        let est = imubench::score::parse_estimate(&json).unwrap();
        let ds = imubench::dataset::read::read_dataset(&dir).unwrap();
        let card = imubench::score::score(&ds, &est, 0.99).unwrap();
        assert!(card.passed(), "{name}: {}", card.to_text());
        let in_file = [
            Quantity::Misalignment,
            Quantity::Scale,
            Quantity::NonorthogonalityRad,
            Quantity::Bias,
        ];
        for c in &card.checks {
            match &c.status {
                Status::Pass => assert!(in_file.contains(&c.check.quantity), "{name}: {c:?}"),
                Status::NotApplicable(why) => {
                    assert!(in_file.contains(&c.check.quantity), "{name}: {c:?}");
                    assert!(why.starts_with("not applicable"), "{name}: {c:?}");
                }
                Status::Skipped(why) => {
                    assert!(!in_file.contains(&c.check.quantity), "{name}: {c:?}");
                    assert!(why.contains("not in the estimate"), "{name}: {c:?}");
                }
                Status::Fail => unreachable!("card.passed() above"),
            }
        }
        let made: Vec<_> = card
            .checks
            .iter()
            .filter(|c| c.measured.is_some())
            .collect();
        // Each sensor of the dataset: a rotation, three scales, three angles, three biases.
        assert_eq!(made.len(), 10 * ds.sensors.len(), "{}", card.to_text());
        for c in &made {
            moved_by_three_tolerances_fails(name, &ds, &est, c);
        }
        // And the command's exit code says so: the first sensor's x bias moved in the file.
        let bias = made
            .iter()
            .find(|c| c.check.quantity == Quantity::Bias)
            .unwrap();
        let mut moved: serde_json::Value = serde_json::from_str(&json).unwrap();
        let x = &mut moved[bias.check.sensor.key()]["bias"][0];
        *x = serde_json::json!(x.as_f64().unwrap() + 3.0 * bias.measured.unwrap().tolerance);
        let moved_path = tmp.path().join(format!("{name}-moved.json"));
        std::fs::write(&moved_path, moved.to_string()).unwrap();
        let (code, out, err) = imubench(&["score", d, moved_path.to_str().unwrap()], tmp.path());
        assert_eq!(code, 1, "{name}: {out}{err}");
        assert!(
            out.contains(&format!("FAIL {}", bias.check)),
            "{name}: {out}"
        );
    }
}

/// `--out` naming a file the manifest lists is refused, --force or not, whatever the
/// file's name (here the accelerometer's table renamed `rec.csv`) and however the path
/// is spelt (through a link to the dataset directory); the table is untouched.
#[test]
fn calibrate_refuses_as_output_any_file_the_manifest_names() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().join("renamed");
    let (code, _, err) = imubench(
        &["generate", "ferraris", "--out", d.to_str().unwrap()],
        tmp.path(),
    );
    assert_eq!(code, 0, "{err}");
    std::fs::rename(d.join("accel.csv"), d.join("rec.csv")).unwrap();
    let mpath = d.join("manifest.json");
    let mut m = read_manifest(&d);
    m["files"]["accelerometer"] = "rec.csv".into();
    std::fs::write(&mpath, serde_json::to_string_pretty(&m).unwrap()).unwrap();
    std::os::unix::fs::symlink(&d, tmp.path().join("link")).unwrap();
    let before = std::fs::read(d.join("rec.csv")).unwrap();
    for out in ["renamed/rec.csv", "link/rec.csv", "renamed/../link/rec.csv"] {
        for force in [false, true] {
            let mut args = vec!["calibrate", "renamed", "--out", out];
            if force {
                args.push("--force");
            }
            let (code, _, err) = imubench(&args, tmp.path());
            assert_eq!(code, 2, "{out} {force}: {err}");
            assert!(
                err.contains(out) && err.contains("a file the dataset's manifest names"),
                "{out} {force}: {err}"
            );
        }
    }
    assert_eq!(std::fs::read(d.join("rec.csv")).unwrap(), before);
    // Beside the table under another name: written.
    let (code, _, err) = imubench(
        &["calibrate", "renamed", "--out", "renamed/cal.json"],
        tmp.path(),
    );
    assert_eq!(code, 0, "{err}");
}

/// The gyroscope's statics are taken over the whole holds: each end moved out to the
/// fitted start of the neighbouring move (`estimate::hand`'s `hold_span`). The detector's
/// own ends lie 12-25 samples inside a hold (half its window); the moved ends lie within
/// 2 samples of the hold's on the median and never more than 3 samples into a move (3
/// samples into a 90 deg minimum-jerk slew of 3 s the rate is 0.09 deg/s, about one
/// noise sd, so a sample there barely moves the mean; the prototype of the fit put no end more than 2 samples
/// out on seeds 1..40).
#[test]
fn the_gyroscope_means_reach_the_ends_of_the_holds() {
    let period_ns = 10_000_000i64;
    for (preset_name, seed) in [
        ("ferraris", 1995),
        ("ferraris", 7),
        ("multi-position", 2014),
    ] {
        let seed_set = format!("scenario.seed={seed}");
        let ds = dataset(preset_name, &[&seed_set], false);
        let (accel, gyro) = (&ds.series[0], &ds.series[1]);
        let seg = statics::detect(accel, Some(gyro), &Settings::default()).unwrap();
        let means = imubench::estimate::hand::static_means(accel, Some(gyro), &seg);
        let realised = arm::realise(&ds.scenario.arm, ds.scenario.seed);
        let bounds = realised.boundaries_ns();
        let (mut detected, mut moved) = (Vec::new(), Vec::new());
        for s in &means {
            let [t0, t1] = s.gyro_span_ns.expect("every static is moved to its hold");
            let h = (0..realised.segments.len())
                .find(|&i| {
                    matches!(realised.segments[i].motion, Motion::Hold(_))
                        && bounds[i] <= s.interval.t_start_ns
                        && s.interval.t_end_ns < bounds[i + 1]
                })
                .expect("each static lies in a hold");
            // Signed: positive is inside the hold. The last sample at rest is one period
            // before the move's first.
            let (start, end) = (bounds[h], bounds[h + 1] - period_ns);
            detected.push((s.interval.t_start_ns - start) / period_ns);
            detected.push((end - s.interval.t_end_ns) / period_ns);
            for inside in [(t0 - start) / period_ns, (end - t1) / period_ns] {
                assert!(
                    inside >= -3,
                    "{preset_name} seed {seed}: a static runs {} samples into a move",
                    -inside
                );
                moved.push(inside.abs());
            }
            assert_eq!(
                s.gyro_count as i64,
                (t1 - t0) / period_ns + 1,
                "the count is the span's"
            );
        }
        detected.sort_unstable();
        moved.sort_unstable();
        let median = |v: &[i64]| v[v.len() / 2];
        assert!(
            median(&moved) <= 2 && median(&detected) >= 10,
            "{preset_name} seed {seed}: median end {} samples from the hold's (detector: {})",
            median(&moved),
            median(&detected)
        );
    }
}

/// Size and power of the gyroscope bias' tolerance over sessions: on 12 Ferraris seeds
/// the 36 normalised errors `z = (b - b_true) / sd` (sd the check's tolerance over
/// `z(p)`) have a sum of squares below chi2_36(0.999) = 67.99 when the sd is right
/// (expected 36); against a truth moved by 1.5 sd on every axis the expected sum is
/// 36 (1 + 1.5^2) = 117 and it must exceed that quantile.
#[test]
fn the_gyroscope_bias_tolerance_holds_its_size_over_sessions_and_a_moved_truth_fails() {
    let (mut ss, mut moved) = (0.0, 0.0);
    for seed in 1..=12u64 {
        let seed_set = format!("scenario.seed={seed}");
        let ds = dataset("ferraris", &[&seed_set], false);
        let v = analysis::analyze(&ds, 0.99).unwrap().validation.unwrap();
        let z = imubench::validate::z_two_sided(v.per_check_confidence);
        for c in v.checks.iter().filter(|c| {
            c.check
                .to_string()
                .starts_with("gyroscope.calibration.ferraris.bias.")
        }) {
            let m = c.measured.unwrap();
            let sd = m.tolerance / z;
            ss += ((m.estimate - m.truth) / sd).powi(2);
            moved += ((m.estimate - m.truth - 1.5 * sd) / sd).powi(2);
        }
    }
    let chi2_36_999 = 67.985;
    assert!(ss < chi2_36_999, "sum z^2 = {ss} over 36 (expected 36)");
    assert!(moved > chi2_36_999, "moved truth: sum z^2 = {moved}");
}
