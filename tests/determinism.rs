//! Same scenario + seed: the same bytes; streams that do not depend on each other.

use crate::common::*;
use imubench::scenario::SensorKind;

fn read_all(dir: &std::path::Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        // The ownership marker has fixed content; the data files are what is compared.
        .filter(|p| !p.ends_with(".imubench-output"))
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    files.sort();
    files
}

#[test]
fn same_seed_gives_byte_identical_files_for_any_thread_count() {
    // One sensor (N97) and two sensors written in parallel (golden-small).
    let golden = format!("{}/scenarios/golden-small.toml", env!("CARGO_MANIFEST_DIR"));
    for (scenario, files) in [(preset_path("thesis-n97-accel"), 2), (golden, 3)] {
        let tmp = tempfile::tempdir().unwrap();
        let mut outputs = Vec::new();
        for (i, threads) in ["1", "2", "2"].iter().enumerate() {
            let out = tmp.path().join(format!("o{i}"));
            let status = std::process::Command::new(env!("CARGO_BIN_EXE_imubench"))
                .args(["generate", &scenario, "--quiet", "--out"])
                .arg(&out)
                .env("RAYON_NUM_THREADS", threads)
                .status()
                .unwrap();
            assert!(status.success());
            outputs.push(read_all(&out));
        }
        assert_eq!(
            outputs[0].len(),
            files,
            "{scenario}: the manifest and the sensor files"
        );
        assert_eq!(outputs[0], outputs[1], "{scenario}");
        assert_eq!(outputs[1], outputs[2], "{scenario}");
    }
}

#[test]
fn adding_a_pose_leaves_the_other_poses_samples_unchanged() {
    let extra = "noise_std_mg = 2.0\nbias_mg = 3.0\nmisalignment_deg = [1.0, 2.0, 3.0]\nrandom_walk_ug_rths = 50.0\n\
                 bias_field = { degree = 3, rms_mg = 10.0 }";
    let poses = [(10.0, 0.0, 30.0), (-20.0, 0.0, 100.0), (45.0, 0.0, -60.0)];
    let (three, _) = simulate(
        &load(&holds_scenario(&poses, 16, extra), &[]),
        SensorKind::Accelerometer,
    );
    let mut more = poses.to_vec();
    more.push((0.0, 0.0, 170.0));
    let (four, _) = simulate(
        &load(&holds_scenario(&more, 16, extra), &[]),
        SensorKind::Accelerometer,
    );
    assert_eq!(four.len(), three.len() + 50);
    assert_eq!(&four[..three.len()], &three[..]);
    // A different seed does change them (the comparison can fail).
    let (other, _) = simulate(
        &load(&holds_scenario(&poses, 16, extra), &["scenario.seed=8"]),
        SensorKind::Accelerometer,
    );
    assert_ne!(other, three);
}

#[test]
fn switching_one_term_off_leaves_the_other_terms_contributions_unchanged() {
    // 32-bit converter: quantization is negligible, so contributions add. With every term
    // on, removing the white noise must remove exactly the noise-only dataset's deviation.
    let poses = [(10.0, 0.0, 30.0), (-20.0, 0.0, 100.0)];
    let all = "noise_std_mg = 2.0\nrandom_walk_ug_rths = 80.0\nbias_instability = { std_mg = 0.5, correlation_time_s = 0.3 }\n\
               bias_field = { degree = 2, rms_mg = 10.0 }\ntime_jitter_ns = 1000.0";
    let no_noise = all.replace("noise_std_mg = 2.0", "");
    let sim = |extra: &str| {
        simulate(
            &load(&holds_scenario(&poses, 32, extra), &[]),
            SensorKind::Accelerometer,
        )
        .0
    };
    let (full, without, noise_only, none) =
        (sim(all), sim(&no_noise), sim("noise_std_mg = 2.0"), sim(""));
    let mut max_diff: f64 = 0.0;
    let mut max_noise: f64 = 0.0;
    for k in 0..full.len() {
        assert_eq!(
            full[k].t_ns, without[k].t_ns,
            "jitter stream changed with the noise switched off"
        );
        for i in 0..3 {
            let removed = full[k].meas[i] - without[k].meas[i];
            let noise = noise_only[k].meas[i] - none[k].meas[i];
            max_diff = max_diff.max((removed - noise).abs());
            max_noise = max_noise.max(noise.abs());
        }
    }
    assert!(max_noise > 1e-3, "the noise is really there");
    assert!(max_diff < 1e-8, "contributions differ by {max_diff} g");
}

#[test]
fn a_hold_without_settling_gives_the_bytes_of_the_per_sample_path() {
    // The generator computes a settling-free hold once per segment; a settling of zero
    // amplitude takes the per-sample path. Both must give the same rows.
    let extra = "noise_std_mg = 2.0\nbias_mg = 3.0\nmisalignment_deg = [1.0, 2.0, 3.0]\nbias_field = { degree = 3, rms_mg = 10.0 }";
    let poses = [(10.0, 0.0, 30.0), (-20.0, 5.0, 100.0)];
    let text = holds_scenario(&poses, 16, extra);
    let (fixed, _) = simulate(&load(&text, &[]), SensorKind::Accelerometer);
    let with_zero = text.replace("protocol = \"segments\"", "protocol = \"segments\"\nsettling = { amplitude_deg = 0.0, frequency_hz = 1.0, decay_s = 1.0 }");
    let (per_sample, _) = simulate(&load(&with_zero, &[]), SensorKind::Accelerometer);
    assert_eq!(fixed, per_sample);
}
