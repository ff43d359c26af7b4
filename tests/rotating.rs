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
        assert_eq!(checks.len(), 9, "seed {seed}");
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
    assert_eq!(ours.len(), 9);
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
    }
}
