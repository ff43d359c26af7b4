//! Beyond 1 g (issue 21): the scale-factor non-linearity in the chain, the rotating arm's
//! kinematics out of the physics path, and the rotating-arm fit's checks: size (seeds
//! pass), power (a wrong truth fails), noise-free data pass, bad keys refused by name.

use crate::common::*;
use imubench::analysis::{Analysis, analyze};
use imubench::dataset::read::Dataset;
use imubench::frames::Vec3;
use imubench::pipeline::simulate_in_memory;
use imubench::scenario::{Motion, SensorKind};
use imubench::sensor::{Inputs, SensorModel, SensorTruth};
use imubench::validate::{Estimator, Quantity};

const CONF: f64 = imubench::validate::DEFAULT_CONFIDENCE;

fn rotating(sets: &[&str]) -> Dataset {
    simulate_in_memory(&load(&preset("rotating-arm"), sets))
}

fn rotating_checks(a: &Analysis) -> Vec<&imubench::validate::Check> {
    a.validation
        .as_ref()
        .unwrap()
        .checks
        .iter()
        .filter(|c| c.check.estimator == Estimator::RotatingArm)
        .collect()
}

/// The accelerometer truth of the preset with every term off but `nonlinearity_pct_fs`.
fn only_nonlinearity(pct: [f64; 3]) -> SensorTruth {
    let l = load(&preset("rotating-arm"), &[]);
    let spec = l.scenario.accelerometer.as_ref().unwrap().ideal();
    let mut t = SensorTruth::resolve(&spec, 1);
    t.nonlinearity_pct_fs = pct;
    t
}

#[test]
fn the_nonlinearity_is_its_percent_of_full_scale_at_a_full_scale_input_and_even() {
    let t = only_nonlinearity([0.5, -0.3, 0.0]);
    let m = SensorModel::new(SensorKind::Accelerometer, &t);
    let fs = t.range;
    for sign in [1.0, -1.0] {
        let x = Vec3::new(sign * fs, sign * fs, sign * fs);
        let inp = Inputs {
            x_a: x,
            gravity_dir_a: Vec3::new(0.0, 0.0, 1.0),
            accel_a: x,
        };
        let y = m.deterministic(&inp, &mut Vec::new());
        // 0.5 % of 16 g = 80 mg at +-16 g, the same sign at both ends (second order).
        assert!((y.x - sign * fs - 0.005 * fs).abs() < 1e-12, "{y:?}");
        assert!((y.y - sign * fs + 0.003 * fs).abs() < 1e-12, "{y:?}");
        assert!((y.z - sign * fs).abs() < 1e-12, "{y:?}");
    }
    // Off, it is not written (existing manifests keep their bytes).
    let off = serde_json::to_value(only_nonlinearity([0.0; 3])).unwrap();
    assert!(off.get("nonlinearity_pct_fs").is_none());
    let on = serde_json::to_value(&t).unwrap();
    assert_eq!(on["nonlinearity_pct_fs"][0], 0.5);
}

#[test]
fn the_spin_reads_its_centripetal_and_tangential_force_from_the_physics_path() {
    // Noise-free, 24-bit, no sensor error: the reading is the kinematics.
    let l = load(
        &preset("rotating-arm"),
        &["accelerometer.bits=24", "arm.radial_axes=[\"+x\", \"-z\"]"],
    );
    let spec = l.scenario.accelerometer.as_ref().unwrap().ideal();
    let truth = SensorTruth::resolve(&spec, 1);
    let mut rows = Vec::new();
    imubench::generate::simulate::<()>(&l.scenario, SensorKind::Accelerometer, &truth, |r| {
        rows.push(*r);
        Ok(())
    })
    .unwrap();
    let lsb = truth.lsb;
    let bounds = l.scenario.arm.boundaries_ns();
    let g = l.scenario.gravity_mps2;
    let mut ramp_checked = 0;
    for r in &rows {
        let i = r.segment as usize;
        let seg = &l.scenario.arm.segments[i];
        let Motion::Spin {
            axis_a,
            radius_a_m,
            rate_dps,
            ramp_s,
            ..
        } = seg.motion
        else {
            panic!("segment {i} is not a spin")
        };
        let tau = (r.t_ns - bounds[i]) as f64 * 1e-9;
        let len = seg.duration_ns as f64 * 1e-9;
        let pi = std::f64::consts::PI;
        // The raised-cosine profile of arm::rotation_profile, rad/s and rad/s^2.
        let (w, alpha) = if ramp_s > 0.0 && tau < ramp_s {
            let w = rate_dps.to_radians() / 2.0 * (1.0 - (pi * tau / ramp_s).cos());
            (
                w,
                rate_dps.to_radians() / 2.0 * pi / ramp_s * (pi * tau / ramp_s).sin(),
            )
        } else if ramp_s > 0.0 && tau > len - ramp_s {
            let rem = len - tau;
            let w = rate_dps.to_radians() / 2.0 * (1.0 - (pi * rem / ramp_s).cos());
            (
                w,
                -rate_dps.to_radians() / 2.0 * pi / ramp_s * (pi * rem / ramp_s).sin(),
            )
        } else {
            (rate_dps.to_radians(), 0.0)
        };
        let a = nalgebra::Vector3::from(axis_a);
        let rad = nalgebra::Vector3::from(radius_a_m);
        // Specific force in A, g: gravity along the spin axis (down), minus the point's
        // acceleration alpha x r + w x (w x r).
        let acc = (a * alpha).cross(&rad) + (a * w).cross(&(a * w).cross(&rad));
        let expect = a - acc / g;
        for j in 0..3 {
            // Half an LSB of rounding, plus the central difference's O(h^2) in alpha.
            assert!(
                (r.meas[j] - expect[j]).abs() <= lsb / 2.0 + 1e-9,
                "segment {i} tau {tau}: axis {j} {} vs {}",
                r.meas[j],
                expect[j]
            );
        }
        if alpha.abs() > 1.0 {
            ramp_checked += 1;
        }
    }
    assert!(ramp_checked > 100, "{ramp_checked} samples in spin-ups");
    // The largest rate reaches 11.9 g on the radial axis.
    let top = rows.iter().map(|r| r.meas[0]).fold(f64::MIN, f64::max);
    assert!(top > 11.8 && top < 12.0, "{top}");
}

#[test]
fn the_rotating_arm_checks_pass_over_seeds_and_cover_every_axis() {
    for seed in ["1", "2", "3"] {
        let a = analyze(&rotating(&[&format!("scenario.seed={seed}")]), CONF).unwrap();
        let checks = rotating_checks(&a);
        // The accelerometer's 9 fit checks and 3 lever-arm ones; the gyroscope's scale
        // and non-linearity on x and z (y is never along the spin axis).
        assert_eq!(checks.len(), 16, "seed {seed}");
        for c in &checks {
            assert!(c.passed(), "seed {seed}: {c:?}");
        }
        assert!(a.validation.as_ref().unwrap().passed(), "seed {seed}");
        let names: Vec<String> = checks.iter().map(|c| c.check.to_string()).collect();
        assert!(names.contains(&"accelerometer.rotating_arm.nonlinearity.x".to_string()));
        assert!(names.contains(&"accelerometer.rotating_arm.radius_m.z".to_string()));
    }
}

fn truth(d: &mut Dataset) -> &mut SensorTruth {
    d.manifest
        .truth
        .as_mut()
        .unwrap()
        .get_mut(&SensorKind::Accelerometer)
        .unwrap()
}

#[test]
fn a_wrong_nonlinearity_scale_or_radius_truth_fails_its_check() {
    let ds = rotating(&[]);
    let fails = |f: &dyn Fn(&mut Dataset), q: Quantity| {
        let mut d = ds.clone();
        f(&mut d);
        let a = analyze(&d, CONF).unwrap();
        rotating_checks(&a)
            .iter()
            .any(|c| c.check.quantity == q && c.failed())
    };
    // 2 % of the injected non-linearity, and none at all.
    assert!(fails(
        &|d| truth(d).nonlinearity_pct_fs[0] *= 0.98,
        Quantity::Nonlinearity
    ));
    assert!(fails(
        &|d| truth(d).nonlinearity_pct_fs = [0.0; 3],
        Quantity::Nonlinearity
    ));
    // 100 ppm of scale.
    assert!(fails(&|d| truth(d).scale[1] += 1e-4, Quantity::Scale));
    // A radius 0.1 % off (the scenario's, which the lab states).
    assert!(fails(
        &|d| {
            for s in &mut d.scenario.arm.segments {
                if let Motion::Spin { radius_a_m, .. } = &mut s.motion {
                    *radius_a_m = radius_a_m.map(|v| v * 1.001);
                }
            }
        },
        Quantity::RadiusM
    ));
}

#[test]
fn noise_free_rotating_arm_runs_pass_and_bad_keys_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ideal");
    let (code, _, stderr) = imubench(
        &[
            "run",
            "rotating-arm",
            "--ideal",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{stderr}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let checks = report["validation"]["checks"].as_array().unwrap();
    let ours: Vec<_> = checks
        .iter()
        .filter(|c| c["check"].as_str().unwrap().contains("rotating_arm"))
        .collect();
    assert_eq!(ours.len(), 16);
    assert!(ours.iter().all(|c| c["pass"] == true), "{ours:?}");
    for (set, field) in [
        ("arm.radius_mm=0.0", "arm.radius_mm"),
        ("arm.radius_mm=-5.0", "arm.radius_mm"),
        ("arm.radius_mm=nan", "arm.radius_mm"),
        ("arm.radius_mm=1e300", "arm.radius_mm"),
        ("arm.rates_dps=[]", "arm.rates_dps"),
        ("arm.rates_dps=[0.0]", "arm.rates_dps.0"),
        ("arm.rates_dps=[90.0, nan]", "arm.rates_dps.1"),
        ("arm.rates_dps=[1e300]", "arm.rates_dps.0"),
        // 4000 deg/s at 250 mm: 124 g, beyond the 100 g limit.
        ("arm.rates_dps=[4000.0]", "arm.rates_dps.0"),
        ("arm.radial_axes=[]", "arm.radial_axes"),
        ("arm.radial_axes=[\"+w\"]", "arm.radial_axes.0"),
        ("arm.radial_axes=[\"+x\", \"+x\"]", "arm.radial_axes.1"),
        ("arm.hold_s=0.0", "arm.hold_s"),
        ("arm.ramp_s=-1.0", "arm.ramp_s"),
        (
            "accelerometer.nonlinearity_pct_fs=11.0",
            "accelerometer.nonlinearity_pct_fs",
        ),
        (
            "gyroscope.nonlinearity_pct_fs=[0.1, nan, 0.0]",
            "gyroscope.nonlinearity_pct_fs",
        ),
    ] {
        let out = dir.path().join("bad");
        let (code, _, stderr) = imubench(
            &[
                "generate",
                "rotating-arm",
                "--out",
                out.to_str().unwrap(),
                "--set",
                set,
            ],
            dir.path(),
        );
        assert_eq!(code, 2, "{set}: {stderr}");
        assert!(stderr.contains(field), "{set}: {stderr}");
        assert!(!out.exists(), "{set}: partial output");
        // A huge value is echoed short (`1e300`), not as 300 digits.
        if set.contains("1e300") {
            assert!(stderr.contains("1e300"), "{set}: {stderr}");
            assert!(!stderr.contains("0000000000"), "{set}: {stderr}");
        }
    }
}

fn check<'a>(a: &'a Analysis, name: &str) -> &'a imubench::validate::Check {
    a.validation
        .as_ref()
        .unwrap()
        .checks
        .iter()
        .find(|c| c.check.to_string() == name)
        .unwrap_or_else(|| panic!("no check {name}"))
}

fn not_checked(a: &Analysis, name: &str) -> String {
    a.validation
        .as_ref()
        .unwrap()
        .not_applicable
        .iter()
        .find(|c| c.check.to_string() == name)
        .unwrap_or_else(|| panic!("{name} not listed as not applicable"))
        .note
        .clone()
}

#[test]
fn the_lever_arm_from_the_spin_rates_is_recovered_and_a_wrong_one_fails() {
    // 8, -5 and 6 mm from the device's origin: every component is seen by some pair of
    // opposite mountings (x and y with the spin about z, z and y with the spin about x).
    let injected = [8e-3, -5e-3, 6e-3];
    let ds = rotating(&["accelerometer.lever_arm_mm=[8.0, -5.0, 6.0]"]);
    let a = analyze(&ds, CONF).unwrap();
    assert!(a.validation.as_ref().unwrap().passed());
    for (j, axis) in ["x", "y", "z"].iter().enumerate() {
        let c = check(
            &a,
            &format!("accelerometer.rotating_arm.lever_arm_m.{axis}"),
        );
        assert!(c.passed(), "{c:?}");
        let (est, tol) = (c.numbers().estimate, c.numbers().tolerance);
        // The estimate lands on the injected arm within its tolerance plus 1 % (the
        // expected value differs from the injected by the scale's and the cross-axis
        // terms' second-order share).
        assert!(
            (est - injected[j]).abs() < tol + 0.01 * injected[j].abs(),
            "{axis}: {est} vs {} (tolerance {tol})",
            injected[j]
        );
    }
    // Power: the truth moved by 3 tolerances, and no lever arm at all.
    for j in 0..3 {
        let name = format!(
            "accelerometer.rotating_arm.lever_arm_m.{}",
            ["x", "y", "z"][j]
        );
        let tol = check(&a, &name).numbers().tolerance;
        for moved in [injected[j] + 3.0 * tol, 0.0] {
            let mut d = ds.clone();
            truth(&mut d).lever_arm_m[j] = moved;
            let b = analyze(&d, CONF).unwrap();
            assert!(check(&b, &name).failed(), "{name} at {moved}");
        }
    }
    // The preset itself (no lever arm) passes with 0 inside the tolerance, and a 0.1 mm
    // lever arm stated in its manifest fails.
    let plain = rotating(&[]);
    let a = analyze(&plain, CONF).unwrap();
    let c = check(&a, "accelerometer.rotating_arm.lever_arm_m.x");
    assert!(c.passed(), "{c:?}");
    let mut d = plain.clone();
    truth(&mut d).lever_arm_m[0] = 1e-4;
    assert!(
        check(
            &analyze(&d, CONF).unwrap(),
            "accelerometer.rotating_arm.lever_arm_m.x"
        )
        .failed()
    );
}

#[test]
fn a_lever_arm_component_the_mountings_do_not_see_is_not_applicable_with_the_reason() {
    // +x and -x spin about z: x (radial) and y (tangential) are seen, z is not.
    let a = analyze(
        &rotating(&[
            "arm.radial_axes=[\"+x\", \"-x\"]",
            "accelerometer.lever_arm_mm=[8.0, -5.0, 6.0]",
        ]),
        CONF,
    )
    .unwrap();
    assert!(check(&a, "accelerometer.rotating_arm.lever_arm_m.x").passed());
    assert!(check(&a, "accelerometer.rotating_arm.lever_arm_m.y").passed());
    let why = not_checked(&a, "accelerometer.rotating_arm.lever_arm_m.z");
    assert!(why.contains("along the spin axis"), "{why}");
    // One mounting alone: the slopes confound the arm with the scale and the cross-axis
    // sensitivity.
    let a = analyze(&rotating(&["arm.radial_axes=[\"+x\"]"]), CONF).unwrap();
    for axis in ["x", "y", "z"] {
        let why = not_checked(
            &a,
            &format!("accelerometer.rotating_arm.lever_arm_m.{axis}"),
        );
        assert!(why.contains("with its opposite"), "{why}");
    }
}

fn gyro_truth(d: &mut Dataset) -> &mut SensorTruth {
    d.manifest
        .truth
        .as_mut()
        .unwrap()
        .get_mut(&SensorKind::Gyroscope)
        .unwrap()
}

#[test]
fn the_gyroscope_scale_and_nonlinearity_on_the_turntable_pass_and_a_wrong_truth_fails() {
    let ds = rotating(&["gyroscope.nonlinearity_pct_fs=[0.2, 0.0, -0.3]"]);
    let a = analyze(&ds, CONF).unwrap();
    assert!(a.validation.as_ref().unwrap().passed());
    for name in [
        "gyroscope.rotating_arm.scale.x",
        "gyroscope.rotating_arm.scale.z",
        "gyroscope.rotating_arm.nonlinearity.x",
        "gyroscope.rotating_arm.nonlinearity.z",
    ] {
        assert!(check(&a, name).passed(), "{name}");
    }
    let why = not_checked(&a, "gyroscope.rotating_arm.scale.y");
    assert!(why.contains("never along the spin axis"), "{why}");
    // The estimate is the injected non-linearity within its tolerance plus 2 % (the
    // misalignment's share of the axis).
    let c = check(&a, "gyroscope.rotating_arm.nonlinearity.z").numbers();
    let (est, tol) = (c.estimate, c.tolerance);
    assert!((est + 0.3).abs() < tol + 0.006, "{est} (tolerance {tol})");
    let fails = |f: &dyn Fn(&mut Dataset), name: &str| {
        let mut d = ds.clone();
        f(&mut d);
        check(&analyze(&d, CONF).unwrap(), name).failed()
    };
    assert!(fails(
        &|d| gyro_truth(d).scale[2] += 3e-4,
        "gyroscope.rotating_arm.scale.z"
    ));
    assert!(fails(
        &|d| gyro_truth(d).nonlinearity_pct_fs[0] = 0.0,
        "gyroscope.rotating_arm.nonlinearity.x"
    ));
}

/// What `imubench` returns: exit code, stdout, stderr.
type CliOutcome = (i32, String, String);

/// Preset `rotating-arm` generated into `dir`, and a function that writes its manifest as
/// generated edited by `edit` and runs `imubench analyze --quiet` on it (exit code,
/// stdout, stderr).
fn rotating_arm_with_edited_manifest(
    dir: &std::path::Path,
) -> impl Fn(&dyn Fn(&mut serde_json::Value)) -> CliOutcome + '_ {
    let out = dir.join("ra");
    let (code, _, stderr) = imubench(
        &[
            "generate",
            "rotating-arm",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ],
        dir,
    );
    assert_eq!(code, 0, "{stderr}");
    let path = out.join("manifest.json");
    let original = std::fs::read_to_string(&path).unwrap();
    move |edit| {
        let mut m: serde_json::Value = serde_json::from_str(&original).unwrap();
        edit(&mut m);
        std::fs::write(&path, serde_json::to_string_pretty(&m).unwrap()).unwrap();
        imubench(&["analyze", out.to_str().unwrap(), "--quiet"], dir)
    }
}

#[test]
fn a_manifest_whose_radial_axes_no_longer_match_the_data_is_refused_or_fails() {
    let dir = tempfile::tempdir().unwrap();
    let analyze_edited = rotating_arm_with_edited_manifest(dir.path());
    let edit = |axes: serde_json::Value| {
        analyze_edited(&|m| m["scenario"]["arm"]["radial_axes"] = axes.clone())
    };
    // Mountings dropped: the data hold segments the manifest does not: refused.
    let (code, _, stderr) = edit(serde_json::json!(["+x", "-x", "+y", "-y"]));
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("no longer matches the data"), "{stderr}");
    assert!(stderr.contains("accel.csv"), "{stderr}");
    // Mountings swapped or reordered: the fits see another axis' input and fail.
    for axes in [
        serde_json::json!(["-x", "+x", "+y", "-y", "+z", "-z"]),
        serde_json::json!(["+y", "-y", "+x", "-x", "+z", "-z"]),
    ] {
        let (code, _, stderr) = edit(axes.clone());
        assert_eq!(code, 1, "{axes}: {stderr}");
        assert!(
            stderr.contains("accelerometer.rotating_arm.scale.x"),
            "{axes}: {stderr}"
        );
    }
}

/// An edited manifest's accelerometer lever arm beyond the scenario's own bound (5 m per
/// axis) is refused by field, not carried into NaN expectations; one inside it is read.
#[test]
fn a_manifest_lever_arm_beyond_the_scenario_bound_is_refused_by_field() {
    let dir = tempfile::tempdir().unwrap();
    let analyze_edited = rotating_arm_with_edited_manifest(dir.path());
    let edit = |arm: serde_json::Value| {
        analyze_edited(&|m| m["truth"]["accelerometer"]["lever_arm_m"] = arm.clone())
    };
    for bad in [
        serde_json::json!([1e300, 0.0, 0.0]),
        serde_json::json!([0.0, -6.0, 0.0]),
    ] {
        let (code, _, stderr) = edit(bad.clone());
        assert_eq!(code, 2, "{bad}: {stderr}");
        assert!(
            stderr.contains("truth.accelerometer.lever_arm_m."),
            "{bad}: {stderr}"
        );
    }
    // Inside the bound the manifest is read and judged (a 0.1 mm arm the data lack fails).
    let (code, _, stderr) = edit(serde_json::json!([1e-4, 0.0, 0.0]));
    assert_eq!(code, 1, "{stderr}");
}

/// With drift on, every rotating-arm accelerometer check, the lever arm's included, is
/// listed as not applicable with the reason (the lever arm's were neither made nor listed).
#[test]
fn with_drift_every_turntable_fit_check_is_not_applicable_with_the_reason() {
    let ds = rotating(&["accelerometer.random_walk_ug_rths=[3.0, 3.0, 4.0]"]);
    let a = analyze(&ds, CONF).unwrap();
    for q in ["scale", "nonlinearity", "radius_m", "lever_arm_m"] {
        for axis in ["x", "y", "z"] {
            let name = format!("accelerometer.rotating_arm.{q}.{axis}");
            assert!(not_checked(&a, &name).contains("drift"), "{name}");
        }
    }
}

/// The value of check `name` (`<sensor>.rotating_arm.<quantity>.<axis>`) in `e`.
fn turntable_slot<'a>(
    e: &'a mut imubench::score::TurntableEstimate,
    name: &str,
) -> Option<&'a mut f64> {
    let parts: Vec<&str> = name.split('.').collect();
    let side = match parts[0] {
        "accelerometer" => e.accelerometer.as_mut()?,
        _ => e.gyroscope.as_mut()?,
    };
    let values = match parts[2] {
        "scale" => side.scale.as_mut()?,
        "nonlinearity" => side.nonlinearity.as_mut()?,
        "radius_m" => side.radius_m.as_mut()?,
        "lever_arm_m" => side.lever_arm_m.as_mut()?,
        _ => return None,
    };
    let axis = "xyz".find(parts[3])?;
    Some(&mut values[axis])
}

/// `score` of the rotating arm's quantities (docs/score.md): the run's own estimates pass
/// with the run's tolerances, each one moved by 3 tolerances fails alone; a
/// `rotating_arm` key on another protocol, and a gyroscope's radius, are refused by field.
#[test]
fn score_passes_the_runs_rotating_arm_estimates_and_fails_one_moved_by_three_tolerances() {
    use crate::reference::{failed_checks, failed_names};
    use imubench::score::{
        Estimate, TurntableEstimate, TurntableSensorEstimate, parse_estimate, score,
    };
    let ds = rotating(&["accelerometer.lever_arm_mm=[8.0, -5.0, 6.0]"]);
    let a = analyze(&ds, CONF).unwrap();
    let all = Some([0.0; 3]);
    let mut own = TurntableEstimate {
        accelerometer: Some(TurntableSensorEstimate {
            scale: all,
            nonlinearity: all,
            radius_m: all,
            lever_arm_m: all,
        }),
        gyroscope: Some(TurntableSensorEstimate {
            scale: all,
            nonlinearity: all,
            ..Default::default()
        }),
    };
    let run = rotating_checks(&a);
    for c in &run {
        *turntable_slot(&mut own, &c.check.to_string()).unwrap() = c.measured.unwrap().estimate;
    }
    let with = |t: &TurntableEstimate| Estimate {
        rotating_arm: Some(t.clone()),
        ..Default::default()
    };
    let card = score(&ds, &with(&own), CONF).unwrap();
    let made: Vec<_> = card
        .checks
        .iter()
        .filter(|c| c.check.estimator == Estimator::RotatingArm && c.measured.is_some())
        .collect();
    assert_eq!(made.len(), run.len(), "{made:?}");
    // Scale, non-linearity, radius and lever arm of the accelerometer on 3 axes; scale
    // and non-linearity of the gyroscope on x and z (y never turns).
    assert_eq!(made.len(), 16, "{made:?}");
    assert!(card.passed(), "{:?}", failed_checks(&card));
    // A value for an axis the run cannot check (the gyroscope's y) is said to be unscored
    // with the run's reason; without one the reason stands alone.
    let y_note = |card: &imubench::score::Scorecard| {
        let c = card
            .checks
            .iter()
            .find(|c| c.check.to_string() == "gyroscope.rotating_arm.scale.y")
            .unwrap();
        assert!(c.measured.is_none(), "{c:?}");
        assert!(c.note.contains("never along the spin axis"), "{c:?}");
        c.note.clone()
    };
    let mut huge = own.clone();
    huge.gyroscope.as_mut().unwrap().scale.as_mut().unwrap()[1] = 1e30;
    let note = y_note(&score(&ds, &with(&huge), CONF).unwrap());
    assert!(note.contains("the estimate's 1e30 is not scored"), "{note}");
    let mut no_gyro = own.clone();
    no_gyro.gyroscope = None;
    let note = y_note(&score(&ds, &with(&no_gyro), CONF).unwrap());
    assert!(!note.contains("not scored"), "{note}");
    for c in &made {
        let name = c.check.to_string();
        let mut moved = own.clone();
        *turntable_slot(&mut moved, &name).unwrap() += 3.0 * c.measured.unwrap().tolerance;
        let card = score(&ds, &with(&moved), CONF).unwrap();
        assert_eq!(failed_names(&card), vec![name.clone()], "moved {name}");
    }
    // Absent quantities are skipped, and the file format round-trips.
    let text = format!(
        "{{\"rotating_arm\": {}}}",
        serde_json::to_string(&own).unwrap()
    );
    assert_eq!(
        parse_estimate(&text).unwrap().rotating_arm.as_ref(),
        Some(&own)
    );
    assert!(
        parse_estimate("{\"rotating_arm\": {\"accelerometer\": {\"scal\": [0, 0, 0]}}}").is_err()
    );
    assert!(parse_estimate("{\"rotating_arm\": [1, 2]}").is_err());
    let mut radius = own.clone();
    radius.gyroscope.as_mut().unwrap().radius_m = Some([0.1; 3]);
    let err = score(&ds, &with(&radius), CONF).unwrap_err().to_string();
    assert!(err.contains("rotating_arm.gyroscope.radius_m"), "{err}");
    let plain = simulate_in_memory(&load(&preset("thesis-iphone4-accel"), &[]));
    let err = score(&plain, &with(&own), CONF).unwrap_err().to_string();
    assert!(err.contains("rotating_arm"), "{err}");
}
