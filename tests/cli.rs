//! The command line: sample counts of the presets, clear errors with exit code 2 and no
//! output on bad input.

use crate::common::*;
use std::path::Path;

fn count_used_per_segment(csv: &Path) -> Vec<usize> {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let seg = header.iter().position(|h| *h == "segment").unwrap();
    let used = header.iter().position(|h| *h == "used").unwrap();
    let mut counts = Vec::new();
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        let s: usize = f[seg].parse().unwrap();
        if counts.len() <= s {
            counts.resize(s + 1, 0);
        }
        counts[s] += (f[used] == "1") as usize;
    }
    counts
}

#[test]
fn presets_write_the_thesis_pose_and_rotation_counts() {
    let tmp = tempfile::tempdir().unwrap();
    for (preset, file, segments, used) in [
        ("thesis-iphone4-accel", "accel.csv", 595, 56),
        ("thesis-n97-accel", "accel.csv", 595, 10),
        // 12 s rotations with 3 s discarded at each end: 6 s at 56 Hz.
        ("thesis-iphone4-gyro", "gyro.csv", 196, 336),
    ] {
        let out = tmp.path().join(preset);
        let (code, stdout, stderr) = imubench(
            &[
                "generate",
                &preset_path(preset),
                "--out",
                out.to_str().unwrap(),
            ],
            tmp.path(),
        );
        assert_eq!(code, 0, "{stderr}");
        assert!(
            stdout.contains(&format!("over {segments} segments")),
            "{stdout}"
        );
        let counts = count_used_per_segment(&out.join(file));
        assert_eq!(counts.len(), segments, "{preset}");
        assert!(
            counts.iter().all(|c| *c == used),
            "{preset}: {:?}",
            &counts[..5]
        );
        assert!(out.join("manifest.json").is_file());
    }
}

#[test]
fn generate_refuses_to_overwrite_without_force() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("d");
    let args = [
        "generate",
        "thesis-n97-accel",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ];
    assert_eq!(imubench(&args, tmp.path()).0, 0);
    let (code, _, stderr) = imubench(&args, tmp.path());
    assert_eq!(code, 2);
    assert!(
        stderr.contains("already exists") && stderr.contains("--force"),
        "{stderr}"
    );
    let mut forced = args.to_vec();
    forced.push("--force");
    assert_eq!(imubench(&forced, tmp.path()).0, 0);
    // The default directory runs/<name>/ follows the same rule as --out.
    assert_eq!(
        imubench(&["generate", "thesis-n97-accel", "--quiet"], tmp.path()).0,
        0
    );
    let (code, _, stderr) = imubench(&["generate", "thesis-n97-accel", "--quiet"], tmp.path());
    assert!(code == 2 && stderr.contains("--force"), "{stderr}");
    assert_eq!(
        imubench(
            &["generate", "thesis-n97-accel", "--quiet", "--force"],
            tmp.path()
        )
        .0,
        0
    );
    assert!(
        tmp.path()
            .join("runs/thesis-n97-accel/manifest.json")
            .is_file()
    );
}

#[test]
fn bad_set_and_missing_file_give_exit_2() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let cases: &[(&[&str], &[&str])] = &[
        (
            &["--set", "accelerometer.bits=0"],
            &["accelerometer.bits", "--set", "2..=32"],
        ),
        (&["--set", "accelerometer.bits"], &["PATH=VALUE"]),
        (&["--set", "accelerometer.bitz=3"], &["bitz"]),
        (&["--set", "scenario.name=x y"], &["not a TOML value"]),
        (&["--set", "arm.acquire_s.5=1.0"], &["past the end"]),
        (
            &[
                "--set",
                "arm.acquire_s=[1.0,2.5]",
                "--set",
                "arm.hold_s=2.0",
            ],
            &["arm.acquire_s"],
        ),
    ];
    for (extra, needles) in cases {
        let mut args = vec![
            "generate",
            "thesis-iphone4-accel",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let (code, _, stderr) = imubench(&args, tmp.path());
        assert_eq!(code, 2, "{extra:?}: {stderr}");
        for n in *needles {
            assert!(stderr.contains(n), "{extra:?}: {n:?} not in {stderr}");
        }
        assert!(!out.exists());
    }
    let (code, _, stderr) = imubench(
        &[
            "generate",
            "no/such/file.toml",
            "--out",
            out.to_str().unwrap(),
        ],
        tmp.path(),
    );
    assert_eq!(code, 2);
    assert!(stderr.contains("no/such/file.toml"), "{stderr}");
    assert!(!out.exists());
}

#[test]
fn set_overrides_reach_the_dataset() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    generate_cli(
        "thesis-n97-accel",
        &out,
        &["--set", "accelerometer.bits=10", "--seed", "5"],
        tmp.path(),
    );
    let m = read_manifest(&out);
    assert_eq!(m["truth"]["accelerometer"]["bits"], 10);
    assert_eq!(m["seed"], 5);
    assert_eq!(m["truth"]["accelerometer"]["lsb"], 4.0 / 1024.0);
}

#[test]
fn too_large_a_scenario_asks_for_allow_large() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    let (code, _, stderr) = imubench(
        &[
            "generate",
            "thesis-iphone4-accel",
            "--out",
            out.to_str().unwrap(),
            "--max-samples",
            "1000",
        ],
        tmp.path(),
    );
    assert_eq!(code, 2);
    assert!(
        stderr.contains("99960 samples") && stderr.contains("--allow-large"),
        "{stderr}"
    );
    assert!(!out.exists());
}

#[test]
fn euroc_export_pairs_the_sensors_in_si_units_with_the_specific_force_sign() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("e");
    let golden = format!("{}/scenarios/golden-small.toml", env!("CARGO_MANIFEST_DIR"));
    generate_cli(&golden, &out, &["--euroc"], tmp.path());
    let text = std::fs::read_to_string(out.join("euroc/imu0/data.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]"
    );
    let accel = std::fs::read_to_string(out.join("accel.csv")).unwrap();
    let gyro = std::fs::read_to_string(out.join("gyro.csv")).unwrap();
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), accel.lines().count() - 1);
    for (k, (e, (a, g))) in rows
        .iter()
        .zip(accel.lines().skip(1).zip(gyro.lines().skip(1)))
        .enumerate()
    {
        let e: Vec<f64> = e.split(',').map(|v| v.parse().unwrap()).collect();
        let a: Vec<f64> = a.split(',').map(|v| v.parse().unwrap()).collect();
        let g: Vec<f64> = g.split(',').map(|v| v.parse().unwrap()).collect();
        assert_eq!(e[0], a[0], "row {k}: the accelerometer's stamp");
        for i in 0..3 {
            assert!((e[1 + i] - g[10 + i].to_radians()).abs() < 1e-12, "row {k}");
            // Specific force: at rest the accelerometer reads +1 g down (gravity direction),
            // EuRoC wants -9.80665 m/s^2 along it.
            assert!((e[4 + i] + 9.80665 * a[10 + i]).abs() < 1e-12, "row {k}");
        }
    }
    // A scenario with one sensor cannot be exported: exit 2 before anything is written.
    let out2 = tmp.path().join("e2");
    let (code, _, stderr) = imubench(
        &[
            "generate",
            "thesis-n97-accel",
            "--euroc",
            "--out",
            out2.to_str().unwrap(),
        ],
        tmp.path(),
    );
    assert_eq!(code, 2);
    assert!(
        stderr.contains("EuRoC") && stderr.contains("gyroscope"),
        "{stderr}"
    );
    assert!(!out2.exists());
}

#[test]
fn errors_about_a_preset_name_the_preset_not_a_repository_file() {
    let tmp = tempfile::tempdir().unwrap();
    let (code, _, stderr) = imubench(
        &[
            "generate",
            "thesis-n97-accel",
            "--set",
            "accelerometer.bits=99",
            "--out",
            tmp.path().join("o").to_str().unwrap(),
        ],
        tmp.path(),
    );
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("preset thesis-n97-accel") && !stderr.contains("scenarios/"),
        "{stderr}"
    );
}
