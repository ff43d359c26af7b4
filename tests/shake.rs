//! Beyond 1 g by translation (issue 21, protocol `shake`): the strokes' kinematics out of
//! the physics path, the shaker fit's checks: size (seeds pass), power (a wrong truth
//! fails), noise-free data pass, what a shaker cannot identify said so, bad keys refused
//! by name.

use crate::common::*;
use imubench::analysis::{Analysis, analyze};
use imubench::dataset::read::Dataset;
use imubench::pipeline::simulate_in_memory;
use imubench::scenario::{Loaded, Motion, SensorKind, Stroke};
use imubench::sensor::{Row, SensorTruth};
use imubench::validate::{Estimator, Quantity};

const CONF: f64 = imubench::validate::DEFAULT_CONFIDENCE;

fn shaken(sets: &[&str]) -> Dataset {
    simulate_in_memory(&load(&preset("shake"), sets))
}

fn shake_checks(a: &Analysis) -> Vec<&imubench::validate::Check> {
    a.validation
        .as_ref()
        .unwrap()
        .checks
        .iter()
        .filter(|c| c.check.estimator == Estimator::Shake)
        .collect()
}

/// The noise-free accelerometer rows of preset `name` at 24 bits, shaken along `+x`, `-y`
/// and `+z`: the scenario, the truth the rows were made with, and the rows.
fn noise_free_24_bit_rows(name: &str) -> (Loaded, SensorTruth, Vec<Row>) {
    let l = load(
        &preset(name),
        &[
            "accelerometer.bits=24",
            "arm.shake_axes=[\"+x\", \"-y\", \"+z\"]",
        ],
    );
    let spec = l.scenario.accelerometer.as_ref().unwrap().ideal();
    let truth = SensorTruth::resolve(&spec, 1);
    let mut rows = Vec::new();
    imubench::generate::simulate::<()>(&l.scenario, SensorKind::Accelerometer, &truth, |r| {
        rows.push(*r);
        Ok(())
    })
    .unwrap();
    (l, truth, rows)
}

#[test]
fn a_noise_free_24_bit_stroke_reads_the_closed_form_kinematics_to_half_an_lsb() {
    // No sensor error, 24 bits: the reading is gravity at the held orientation minus the
    // stroke's acceleration X w^2 cos(w tau) / g along the shaken axis.
    let (l, truth, rows) = noise_free_24_bit_rows("shake");
    let bounds = l.scenario.arm.boundaries_ns();
    let g = l.scenario.gravity_mps2;
    let mut peak = [0.0f64; 3];
    for r in &rows {
        let i = r.segment as usize;
        let Motion::Shake {
            axis_a,
            stroke:
                Stroke::Sine {
                    amplitude_m,
                    frequency_hz,
                },
            ..
        } = l.scenario.arm.segments[i].motion
        else {
            panic!("segment {i} is not a stroke")
        };
        let tau = (r.t_ns - bounds[i]) as f64 * 1e-9;
        let w = 2.0 * std::f64::consts::PI * frequency_hz;
        // Held flat (z down) for x and y strokes; standing (x down) for a z stroke.
        let gravity = if axis_a[2] != 0.0 {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 0.0, 1.0]
        };
        for j in 0..3 {
            let expect = gravity[j] - axis_a[j] * amplitude_m * w * w * (w * tau).cos() / g;
            assert!(
                (r.meas[j] - expect).abs() <= truth.lsb / 2.0 + 1e-12,
                "segment {i} tau {tau}: axis {j} {} vs {expect}",
                r.meas[j]
            );
            if axis_a[j] != 0.0 {
                peak[j] = peak[j].max(r.meas[j].abs());
            }
        }
    }
    // Each shaken axis reaches the preset's 4 g within a sample's phase (9.7 Hz at 100 Hz).
    for (j, p) in peak.iter().enumerate() {
        assert!(*p > 3.95 && *p <= 4.0 + truth.lsb, "axis {j}: {p}");
    }
    assert_eq!(rows.len(), 3000);
}

#[test]
fn the_shake_checks_pass_over_seeds_and_cover_every_axis() {
    for seed in ["1", "2", "3"] {
        let a = analyze(&shaken(&[&format!("scenario.seed={seed}")]), CONF).unwrap();
        let checks = shake_checks(&a);
        assert_eq!(checks.len(), 6, "seed {seed}");
        for c in &checks {
            assert!(c.passed(), "seed {seed}: {c:?}");
        }
        assert!(a.validation.as_ref().unwrap().passed(), "seed {seed}");
        let names: Vec<String> = checks.iter().map(|c| c.check.to_string()).collect();
        for want in [
            "accelerometer.shake.scale.x",
            "accelerometer.shake.nonlinearity.y",
            "accelerometer.shake.nonlinearity.z",
        ] {
            assert!(names.contains(&want.to_string()), "{names:?}");
        }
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

/// Whether `ds` edited by `f` fails a shake check of quantity `q`.
fn fails_a_check(ds: &Dataset, f: &dyn Fn(&mut Dataset), q: Quantity) -> bool {
    let mut d = ds.clone();
    f(&mut d);
    let a = analyze(&d, CONF).unwrap();
    shake_checks(&a)
        .iter()
        .any(|c| c.check.quantity == q && c.failed())
}

#[test]
fn a_wrong_nonlinearity_or_scale_truth_fails_its_check() {
    let ds = shaken(&[]);
    let fails = |f: &dyn Fn(&mut Dataset), q: Quantity| fails_a_check(&ds, f, q);
    // The tolerance is about 0.02 % FS: 10 % of the 0.5 % injected fails, and none at all.
    assert!(fails(
        &|d| truth(d).nonlinearity_pct_fs[0] *= 0.9,
        Quantity::Nonlinearity
    ));
    assert!(fails(
        &|d| truth(d).nonlinearity_pct_fs = [0.0; 3],
        Quantity::Nonlinearity
    ));
    // 200 ppm of scale (tolerance about 50 ppm).
    assert!(fails(&|d| truth(d).scale[1] += 2e-4, Quantity::Scale));
    // A stroke amplitude 0.1 % off (the scenario's, which the lab states).
    assert!(fails(
        &|d| {
            for s in &mut d.scenario.arm.segments {
                if let Motion::Shake {
                    stroke: Stroke::Sine { amplitude_m, .. },
                    ..
                } = &mut s.motion
                {
                    *amplitude_m *= 1.001;
                }
            }
        },
        Quantity::Scale
    ));
    // And the unedited truth passes (the edits above are what fails).
    assert!(!fails(&|_| {}, Quantity::Scale) && !fails(&|_| {}, Quantity::Nonlinearity));
}

#[test]
fn what_a_shaker_cannot_check_is_not_applicable_with_its_reason() {
    // x only: y and z are never shaken.
    let a = analyze(&shaken(&["arm.shake_axes=[\"+x\", \"-x\"]"]), CONF).unwrap();
    let v = a.validation.as_ref().unwrap();
    let made = shake_checks(&a);
    assert_eq!(made.len(), 2);
    assert!(made.iter().all(|c| c.passed()));
    let not: Vec<String> = v
        .not_applicable
        .iter()
        .map(|c| format!("{} {:?}", c.check, c.status))
        .collect();
    let has = |id: &str, why: &str| not.iter().any(|n| n.contains(id) && n.contains(why));
    assert!(has("accelerometer.shake.scale.y", "not shaken"), "{not:?}");
    assert!(
        has("accelerometer.shake.nonlinearity.z", "not shaken"),
        "{not:?}"
    );
    assert!(has("accelerometer.bias", "protocol shake"), "{not:?}");
    // An output filter: its effect on the strokes is not in the tolerance.
    let a = analyze(&shaken(&["accelerometer.lowpass_cutoff_hz=20.0"]), CONF).unwrap();
    let v = a.validation.as_ref().unwrap();
    assert!(shake_checks(&a).is_empty());
    assert!(
        v.not_applicable
            .iter()
            .any(|c| c.check.estimator == Estimator::Shake
                && matches!(&c.status, imubench::validate::Status::NotApplicable(w) if w.contains("low-pass"))),
        "{:?}",
        v.not_applicable
    );
}

#[test]
fn noise_free_shake_runs_pass_and_bad_keys_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ideal");
    let (code, _, stderr) = imubench(
        &[
            "run",
            "shake",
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
        .filter(|c| c["check"].as_str().unwrap().contains(".shake."))
        .collect();
    assert_eq!(ours.len(), 6);
    assert!(ours.iter().all(|c| c["pass"] == true), "{ours:?}");
    assert!(out.join("figures/accelerometer-shake-error.svg").is_file());
    for (set, field) in [
        ("arm.frequency_hz=0.0", "arm.frequency_hz"),
        ("arm.frequency_hz=-5.0", "arm.frequency_hz"),
        ("arm.frequency_hz=nan", "arm.frequency_hz"),
        ("arm.frequency_hz=1e300", "arm.frequency_hz"),
        // At and above the 50 Hz Nyquist frequency of the 100 Hz accelerometer.
        ("arm.frequency_hz=50.0", "arm.frequency_hz"),
        // Above the output filter's band.
        ("accelerometer.lowpass_cutoff_hz=5.0", "arm.frequency_hz"),
        ("arm.amplitude_g=0.0", "arm.amplitude_g"),
        ("arm.amplitude_g=-1.0", "arm.amplitude_g"),
        ("arm.amplitude_g=nan", "arm.amplitude_g"),
        ("arm.amplitude_g=1e300", "arm.amplitude_g"),
        // Beyond the 100 g limit.
        ("arm.amplitude_g=101.0", "arm.amplitude_g"),
        ("arm.cycles=0", "arm.cycles"),
        ("arm.cycles=-3", "arm.cycles"),
        ("arm.cycles=9223372036854775807", "arm.cycles"),
        ("arm.shake_axes=[]", "arm.shake_axes"),
        ("arm.shake_axes=[\"+w\"]", "arm.shake_axes.0"),
        ("arm.shake_axes=[\"+x\", \"+x\"]", "arm.shake_axes.1"),
        // Other protocols' keys on shake.
        ("arm.radius_mm=250.0", "arm.radius_mm"),
        ("arm.hold_s=5.0", "arm.hold_s"),
        ("arm.rates_dps=[90.0]", "arm.rates_dps"),
    ] {
        let out = dir.path().join("bad");
        let (code, _, stderr) = imubench(
            &[
                "generate",
                "shake",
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
    // Both amplitudes, no amplitude, and an amplitude in mm beyond the limit.
    let text = preset("shake");
    for (edit, field) in [
        ("amplitude_g = 4.0\namplitude_mm = 10.0", "arm.amplitude_g"),
        ("", "arm.amplitude_mm"),
        // 1 m at 9.7 Hz is 379 g.
        ("amplitude_mm = 1000.0", "arm.amplitude_mm"),
        ("amplitude_mm = 0.0", "arm.amplitude_mm"),
        ("amplitude_mm = nan", "arm.amplitude_mm"),
    ] {
        let path = dir.path().join("s.toml");
        std::fs::write(&path, text.replace("amplitude_g = 4.0", edit)).unwrap();
        let out = dir.path().join("bad");
        let (code, _, stderr) = imubench(
            &[
                "generate",
                path.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ],
            dir.path(),
        );
        assert_eq!(code, 2, "{edit}: {stderr}");
        assert!(stderr.contains(field), "{edit}: {stderr}");
        assert!(!out.exists(), "{edit}: partial output");
    }
    // A stroke longer than a segment may last: 1e7 cycles at 1 mHz is 1e10 s.
    let long = preset("shake")
        .replace("frequency_hz = 9.7", "frequency_hz = 0.001")
        .replace("cycles = 97", "cycles = 10000000")
        .replace("amplitude_g = 4.0", "amplitude_mm = 1.0");
    let path = dir.path().join("long.toml");
    std::fs::write(&path, long).unwrap();
    let out = dir.path().join("bad");
    let (code, _, stderr) = imubench(
        &[
            "generate",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        dir.path(),
    );
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("arm.cycles") && stderr.contains("1e10 s"),
        "{stderr}"
    );
    assert!(!out.exists());
    // Shake's keys on another protocol.
    for set in [
        "arm.frequency_hz=5.0",
        "arm.shake_axes=[\"+x\"]",
        "arm.cycles=3",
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
        assert!(
            stderr.contains(set.split('=').next().unwrap()),
            "{set}: {stderr}"
        );
    }
}

#[test]
fn a_shake_run_gives_the_same_bytes_for_any_thread_count() {
    let tmp = tempfile::tempdir().unwrap();
    let mut outputs = Vec::new();
    for (i, (preset, threads)) in [
        ("shake", "1"),
        ("shake", "3"),
        ("shake-random", "1"),
        ("shake-random", "3"),
    ]
    .iter()
    .enumerate()
    {
        let out = tmp.path().join(format!("o{i}"));
        let status = std::process::Command::new(env!("CARGO_BIN_EXE_imubench"))
            .args(["run", preset, "--quiet", "--out"])
            .arg(&out)
            .env("RAYON_NUM_THREADS", threads)
            .status()
            .unwrap();
        assert!(status.success());
        let read = |name: &str| std::fs::read(out.join(name)).unwrap();
        outputs.push((
            read("accel.csv"),
            read("manifest.json"),
            read("report.json"),
            read("figures/accelerometer-shake-error.svg"),
        ));
    }
    assert!(outputs[0] == outputs[1]);
    assert!(outputs[2] == outputs[3]);
    assert!(outputs[0] != outputs[2]);
}

/// How many of seeds 1..=400 of the datasets `make` simulates fail some check.
fn seeds_failing_of_400(make: fn(&[&str]) -> Dataset) -> usize {
    let failed = (1..=400)
        .filter(|seed| {
            let a = analyze(&make(&[&format!("scenario.seed={seed}")]), CONF).unwrap();
            !a.validation.as_ref().unwrap().passed()
        })
        .count();
    eprintln!("{failed} of 400 seeds fail some check");
    failed
}

/// The size over many seeds (heavy: `cargo test --release --test main shake_size -- --ignored`):
/// at run confidence 0.99 a correct estimator fails some check in about 1 % of seeds; in
/// 400 seeds more than 11 such runs has probability 8.5e-4 (binomial, p = 0.01).
/// The always-on version is `the_shake_checks_pass_over_seeds_and_cover_every_axis`.
#[test]
#[ignore]
fn shake_size_over_400_seeds() {
    let failed = seeds_failing_of_400(shaken);
    assert!(failed <= 11, "{failed} of 400");
}

// ---- The band-limited random stroke (waveform = "random", preset shake-random) ----

fn random_shaken(sets: &[&str]) -> Dataset {
    simulate_in_memory(&load(&preset("shake-random"), sets))
}

#[test]
fn a_noise_free_24_bit_random_stroke_reads_gravity_minus_its_analytic_acceleration() {
    // No sensor error, 24 bits: the reading is gravity at the held orientation minus the
    // stroke's closed-form acceleration (arm::shake::kinematics, whose acceleration the
    // unit tests match to the displacement's numerical second derivative) over g.
    let (l, truth, rows) = noise_free_24_bit_rows("shake-random");
    let arm = imubench::arm::realise(&l.scenario.arm, l.scenario.seed);
    let bounds = arm.boundaries_ns();
    let g = l.scenario.gravity_mps2;
    let mut peak = [0.0f64; 3];
    for r in &rows {
        let i = r.segment as usize;
        let seg = &arm.segments[i];
        let Motion::Shake {
            axis_a,
            stroke: stroke @ Stroke::Random(_),
            ..
        } = seg.motion
        else {
            panic!("segment {i} is not a random stroke")
        };
        let length_s = seg.duration_ns as f64 * 1e-9;
        let tau = (r.t_ns - bounds[i]) as f64 * 1e-9;
        let a = imubench::arm::shake::kinematics(&stroke, length_s, tau)[2];
        let gravity = if axis_a[2] != 0.0 {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 0.0, 1.0]
        };
        for j in 0..3 {
            let expect = gravity[j] - axis_a[j] * a / g;
            assert!(
                (r.meas[j] - expect).abs() <= truth.lsb / 2.0 + 1e-12,
                "segment {i} tau {tau}: axis {j} {} vs {expect}",
                r.meas[j]
            );
            if axis_a[j] != 0.0 {
                peak[j] = peak[j].max((r.meas[j] - gravity[j]).abs());
            }
        }
    }
    // 2 g rms: the peaks of 1000 samples of a random-phase multisine lie well past 2.5 g
    // (a Gaussian's 1 - 2e-10 quantile over a thousand samples) and within the 8 g scale.
    for (j, p) in peak.iter().enumerate() {
        assert!(*p > 5.0 && *p < 8.0, "axis {j}: {p}");
    }
    assert_eq!(rows.len(), 3000);
}

#[test]
fn a_random_stroke_starts_and_ends_at_rest_and_stays_within_its_stated_stroke() {
    let l = load(&preset("shake-random"), &[]);
    let arm = imubench::arm::realise(&l.scenario.arm, l.scenario.seed);
    let mut phase_keys = Vec::new();
    for seg in &arm.segments {
        let Motion::Shake {
            stroke: stroke @ Stroke::Random(r),
            ..
        } = seg.motion
        else {
            panic!("not a random stroke")
        };
        phase_keys.push(r.phase_key);
        let len = seg.duration_ns as f64 * 1e-9;
        let k = |t: f64| imubench::arm::shake::kinematics(&stroke, len, t);
        assert_eq!(k(0.0).map(f64::abs), [0.0; 3]);
        assert!(k(len).iter().all(|v| v.abs() < 1e-12), "{:?}", k(len));
        // Every 0.5 ms (a ninth of the 45 Hz period's half): the bound holds.
        let bound = r.stroke_bound_m();
        let peak = (0..=20_000)
            .map(|i| k(i as f64 * len / 20_000.0)[0].abs())
            .fold(0.0f64, f64::max);
        assert!(peak <= bound && peak > 0.1 * bound, "{peak} vs {bound}");
        // The rms of the acceleration between the tapers is the stated 2 g (the tones'
        // powers add: the cross terms average out over 8 s to about 1/(8 s 0.315 Hz)).
        let n = 8000;
        let ms: f64 = (0..n)
            .map(|i| k(0.1 * len + 0.8 * len * i as f64 / n as f64)[2].powi(2))
            .sum::<f64>()
            / n as f64;
        let rms_g = ms.sqrt() / l.scenario.gravity_mps2;
        assert!((rms_g - 2.0).abs() < 0.2, "{rms_g}");
    }
    // One phase key per segment, from the seed: another seed, other phases.
    phase_keys.dedup();
    assert_eq!(phase_keys.len(), 6);
    assert!(!phase_keys.contains(&0));
    let other = imubench::arm::realise(&l.scenario.arm, l.scenario.seed + 1);
    assert_ne!(other.segments, arm.segments);
}

#[test]
fn the_random_shake_checks_pass_over_seeds_and_noise_free() {
    for seed in ["1", "2", "3"] {
        let a = analyze(&random_shaken(&[&format!("scenario.seed={seed}")]), CONF).unwrap();
        let checks = shake_checks(&a);
        assert_eq!(checks.len(), 6, "seed {seed}");
        assert!(checks.iter().all(|c| c.passed()), "seed {seed}: {checks:?}");
        assert!(a.validation.as_ref().unwrap().passed(), "seed {seed}");
        let est = a.shake.as_ref().unwrap().as_ref().unwrap();
        let r = est.random.as_ref().unwrap();
        assert!(est.frequency_hz.is_none() && est.amplitude_g.is_none());
        assert_eq!((r.band_hz, r.tones), ([5.0, 45.0], 128));
        assert!(r.peak_displacement_mm <= r.stroke_bound_mm && r.peak_displacement_mm > 0.0);
    }
    let mut l = load(&preset("shake-random"), &[]);
    l.scenario = l.scenario.ideal();
    let a = analyze(&simulate_in_memory(&l), CONF).unwrap();
    let checks = shake_checks(&a);
    assert_eq!(checks.len(), 6);
    assert!(checks.iter().all(|c| c.passed()), "{checks:?}");
}

#[test]
fn a_wrong_truth_or_drive_signal_fails_the_random_shake_checks() {
    let ds = random_shaken(&[]);
    let fails = |f: &dyn Fn(&mut Dataset), q: Quantity| fails_a_check(&ds, f, q);
    // Tolerances about 0.02 % FS and 70 ppm: 10 % of the 0.5 % FS, and 300 ppm, fail.
    assert!(fails(
        &|d| truth(d).nonlinearity_pct_fs[0] *= 0.9,
        Quantity::Nonlinearity
    ));
    assert!(fails(&|d| truth(d).scale[2] += 3e-4, Quantity::Scale));
    // The drive as the lab states it, 0.1 % louder: every tone's amplitude.
    assert!(fails(
        &|d| {
            for s in &mut d.scenario.arm.segments {
                if let Motion::Shake {
                    stroke: Stroke::Random(r),
                    ..
                } = &mut s.motion
                {
                    r.tone_accel_mps2 *= 1.001;
                }
            }
        },
        Quantity::Scale
    ));
    // Another seed's phases: the fit reads the data against the wrong drive.
    assert!(fails(&|d| d.scenario.seed += 1, Quantity::Scale));
    assert!(!fails(&|_| {}, Quantity::Scale) && !fails(&|_| {}, Quantity::Nonlinearity));
}

#[test]
fn bad_random_shake_keys_are_refused_by_field() {
    let dir = tempfile::tempdir().unwrap();
    let run = |scenario: &str, sets: &[&str]| {
        let out = dir.path().join("bad");
        let mut args = vec!["generate", scenario, "--out", out.to_str().unwrap()];
        for s in sets {
            args.extend(["--set", s]);
        }
        let (code, _, stderr) = imubench(&args, dir.path());
        assert!(!out.exists(), "{sets:?}: partial output");
        (code, stderr)
    };
    for (set, field) in [
        ("arm.band_hz=[0.0, 45.0]", "arm.band_hz.0"),
        ("arm.band_hz=[-5.0, 45.0]", "arm.band_hz.0"),
        ("arm.band_hz=[nan, 45.0]", "arm.band_hz.0"),
        ("arm.band_hz=[5.0, 1e300]", "arm.band_hz.1"),
        // At the 50 Hz Nyquist frequency of the 100 Hz accelerometer.
        ("arm.band_hz=[5.0, 50.0]", "arm.band_hz.1"),
        ("arm.band_hz=[45.0, 5.0]", "arm.band_hz.1"),
        ("arm.band_hz=[5.0, 5.0]", "arm.band_hz.1"),
        ("arm.band_hz=[5.0]", "arm.band_hz"),
        ("arm.band_hz=[5.0, 10.0, 20.0]", "arm.band_hz"),
        // 10 s resolves 0.1 Hz: a band of 0.05 Hz holds one tone.
        ("arm.band_hz=[5.0, 5.05]", "arm.band_hz"),
        ("arm.rms_g=0.0", "arm.rms_g"),
        ("arm.rms_g=-1.0", "arm.rms_g"),
        ("arm.rms_g=nan", "arm.rms_g"),
        ("arm.rms_g=1e300", "arm.rms_g"),
        ("arm.rms_g=26.0", "arm.rms_g"),
        ("arm.duration_s=0.0", "arm.duration_s"),
        ("arm.duration_s=nan", "arm.duration_s"),
        ("arm.duration_s=1e300", "arm.duration_s"),
        // Ten cycles of the 5 Hz lowest tone need 2 s.
        ("arm.duration_s=1.5", "arm.duration_s"),
        // 6 mountings of 1e9 s each pass the whole run's limit.
        ("arm.duration_s=1e9", "arm.duration_s"),
        ("arm.waveform=\"square\"", "arm.waveform"),
        // Sine keys on a random stroke.
        ("arm.frequency_hz=9.7", "arm.frequency_hz"),
        ("arm.amplitude_g=4.0", "arm.amplitude_g"),
        ("arm.cycles=97", "arm.cycles"),
        ("accelerometer.lowpass_cutoff_hz=20.0", "arm.band_hz.1"),
    ] {
        let (code, stderr) = run("shake-random", &[set]);
        assert_eq!(code, 2, "{set}: {stderr}");
        assert!(stderr.contains(field), "{set}: {stderr}");
    }
    // 25 g rms over 1-2 Hz may need a stroke of 15 m (the limit is 1 m).
    let (code, stderr) = run(
        "shake-random",
        &["arm.band_hz=[1.0, 2.0]", "arm.rms_g=25.0"],
    );
    assert!(
        code == 2 && stderr.contains("arm.band_hz.0") && stderr.contains("mm"),
        "{stderr}"
    );
    // Random keys on a sine stroke, and on another protocol.
    for set in [
        "arm.band_hz=[5.0, 45.0]",
        "arm.rms_g=2.0",
        "arm.duration_s=10.0",
    ] {
        let (code, stderr) = run("shake", &[set]);
        assert_eq!(code, 2, "{set}: {stderr}");
        assert!(
            stderr.contains(set.split('=').next().unwrap())
                && stderr.contains("random")
                // The preset names no waveform: the message says the sine is the default.
                && stderr.contains("arm.waveform is \"sine\" (the default)"),
            "{set}: {stderr}"
        );
    }
    let (code, stderr) = run("rotating-arm", &["arm.waveform=\"random\""]);
    assert!(code == 2 && stderr.contains("arm.waveform"), "{stderr}");
    // A random shake missing its keys.
    let text = preset("shake-random");
    for (line, field) in [
        ("band_hz = [5.0, 45.0]\n", "arm.band_hz"),
        ("rms_g = 2.0\n", "arm.rms_g"),
        ("duration_s = 10.0\n", "arm.duration_s"),
    ] {
        let path = dir.path().join("s.toml");
        std::fs::write(&path, text.replace(line, "")).unwrap();
        let (code, stderr) = run(path.to_str().unwrap(), &[]);
        assert!(code == 2 && stderr.contains(field), "{line}: {stderr}");
    }
    // The amplitude is printed as written: 1e-4 g, not 9.999999999999999e-5.
    let (code, stderr) = run("shake", &["arm.amplitude_g=1e-4"]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("0.0001 g at 9.7 Hz") && !stderr.contains("9.99"),
        "{stderr}"
    );
}

#[test]
fn an_edited_shake_arm_in_the_manifest_is_refused_as_not_matching_the_data() {
    let dir = tempfile::tempdir().unwrap();
    let axes = |names: [&str; 6]| serde_json::json!(names);
    for (preset, edits) in [
        (
            "shake",
            vec![
                ("cycles", serde_json::json!(96)),
                ("frequency_hz", serde_json::json!(9.8)),
                // +x and +z swapped: a standing mounting where the data lay flat.
                ("shake_axes", axes(["+z", "-x", "+y", "-y", "+x", "-z"])),
                // A mounting dropped (the check every synthetic record has).
                (
                    "shake_axes",
                    serde_json::json!(["+x", "-x", "+y", "-y", "+z"]),
                ),
            ],
        ),
        ("shake-random", vec![("duration_s", serde_json::json!(9.0))]),
    ] {
        let data = dir.path().join(preset);
        let (code, _, stderr) = imubench(
            &[
                "generate",
                preset,
                "--quiet",
                "--out",
                data.to_str().unwrap(),
            ],
            dir.path(),
        );
        assert_eq!(code, 0, "{stderr}");
        let manifest = std::fs::read_to_string(data.join("manifest.json")).unwrap();
        let (code, _, stderr) = imubench(&["analyze", data.to_str().unwrap()], dir.path());
        assert_eq!(code, 0, "unedited {preset}: {stderr}");
        for (key, value) in edits {
            let mut v: serde_json::Value = serde_json::from_str(&manifest).unwrap();
            v["scenario"]["arm"][key] = value.clone();
            std::fs::write(
                data.join("manifest.json"),
                serde_json::to_string_pretty(&v).unwrap(),
            )
            .unwrap();
            let (code, _, stderr) = imubench(&["analyze", data.to_str().unwrap()], dir.path());
            assert_eq!(code, 2, "{preset} {key} = {value}: {stderr}");
            assert!(
                stderr.contains("no longer matches the data"),
                "{key} = {value}: {stderr}"
            );
        }
        std::fs::write(data.join("manifest.json"), &manifest).unwrap();
    }
}

/// The random shake's size over many seeds (heavy: `cargo test --release --test main
/// random_shake_size -- --ignored`): as `shake_size_over_400_seeds`, at most 11 of 400.
/// The always-on version is `the_random_shake_checks_pass_over_seeds_and_noise_free`.
#[test]
#[ignore]
fn random_shake_size_over_400_seeds() {
    let failed = seeds_failing_of_400(random_shaken);
    assert!(failed <= 11, "{failed} of 400");
}
