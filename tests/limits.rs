//! Hostile but well-formed input, run as a process under a memory limit and a time limit:
//! size guards that arithmetic cannot bypass, accepted values that must run in time and
//! memory proportional to their samples, figures of extreme data, a closed stdout pipe, and
//! verdicts that must mean something (docs/reliability.md lists the limits).
//!
//! A refused input gives exit code 2, one `error:` line naming the field, no panic text and
//! no output directory. Every case here hung, aborted, panicked or passed wrongly before
//! the limits existed.

use crate::common::*;
use crate::limited::*;
use std::path::{Path, PathBuf};

fn generate(scenario: &str, out: &Path, extra: &[&str], cwd: &Path) -> Outcome {
    let mut args = vec!["generate", scenario, "-q", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    run_limited(&args, cwd, Stdout::Piped)
}

fn run(scenario: &str, out: &Path, extra: &[&str], cwd: &Path) -> Outcome {
    let mut args = vec!["run", scenario, "-q", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    run_limited(&args, cwd, Stdout::Piped)
}

/// Class 1: the sample cap and time stamps cannot be bypassed by overflow.
#[test]
fn size_guards_hold_where_arithmetic_would_overflow() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    // A rate so low that a sample time wraps i64 (was: an endless loop).
    let o = generate(
        "thesis-iphone4-accel",
        &out,
        &["--set", "accelerometer.rate_hz=1e-10"],
        tmp.path(),
    );
    assert_refused("rate 1e-10 Hz", &o, "accelerometer.rate_hz", &out);
    // Two holds whose nanosecond sum wraps i64 (was: a count of 0, written without end).
    let s = write(
        tmp.path(),
        "wrap.toml",
        &holds(&["5e9", "5e9"], "100.0", ""),
    );
    let o = generate(&s, &out, &[], tmp.path());
    assert_refused("two holds of 5e9 s", &o, "arm.segments.0.duration_s", &out);
    // Holds each allowed, together over the total: few samples, still refused.
    let s = write(
        tmp.path(),
        "long.toml",
        &holds(&["6e7", "6e7"], "0.001", ""),
    );
    let o = generate(&s, &out, &[], tmp.path());
    assert_refused("1.2e8 s in total", &o, "arm.segments", &out);
    // The gyroscope grid: a rotation too long, and too many of them for the total.
    let o = generate(
        "thesis-iphone4-gyro",
        &out,
        &["--set", "arm.rotation_s=2e8"],
        tmp.path(),
    );
    assert_refused("rotation of 2e8 s", &o, "arm.rotation_s", &out);
    let o = generate(
        "thesis-iphone4-gyro",
        &out,
        &[
            "--set",
            "arm.rotation_s=9e7",
            "--set",
            "gyroscope.rate_hz=0.001",
        ],
        tmp.path(),
    );
    assert_refused("grid of 9e7 s rotations", &o, "arm.rotation_s", &out);
}

/// Class 1: the boundaries of the rate and duration ranges, each side.
#[test]
fn rate_and_duration_boundaries() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let cases: &[(&[&str], &str, Option<&str>)] = &[
        (&["3000.0"], "0.001", None),
        (&["3000.0"], "0.000999", Some("accelerometer.rate_hz")),
        (&["0.001"], "1e6", None),
        (&["0.001"], "1.000001e6", Some("accelerometer.rate_hz")),
        (&["5e7", "5e7"], "0.001", None),
        (&["5e7", "5.00001e7"], "0.001", Some("arm.segments")),
        (&["1e-6"], "1e6", None),
        (&["0.9e-6"], "1e6", Some("arm.segments.0.duration_s")),
    ];
    for (i, (durations, rate, refused)) in cases.iter().enumerate() {
        let s = write(
            tmp.path(),
            &format!("b{i}.toml"),
            &holds(durations, rate, ""),
        );
        let o = generate(&s, &out, &[], tmp.path());
        let what = format!("holds {durations:?} at {rate} Hz");
        match refused {
            Some(field) => assert_refused(&what, &o, field, &out),
            None => {
                assert_eq!(o.code, Some(0), "{}", describe(&what, &o));
                std::fs::remove_dir_all(&out).unwrap();
            }
        }
    }
}

/// Class 1: a sweep caps each trial and all its trials together.
#[test]
fn sweeps_are_capped_per_trial_and_in_total() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("sweep");
    let o_str = out.to_str().unwrap();
    // One trial of 1e8 samples (was: run without a cap).
    let s = write(tmp.path(), "big.toml", &holds(&["1e6"], "100.0", ""));
    let o = run_limited(
        &[
            "sweep",
            &s,
            "--vary",
            "accelerometer.bits=8,10",
            "--trials",
            "1",
            "--out",
            o_str,
        ],
        tmp.path(),
        Stdout::Piped,
    );
    assert_refused("sweep of 1e8-sample trials", &o, "--max-samples", &out);
    // 1e6 samples a trial, 2 settings x 600 trials: 1.2e9 together.
    let s = write(tmp.path(), "many.toml", &holds(&["1e4"], "100.0", ""));
    let o = run_limited(
        &[
            "sweep",
            &s,
            "--vary",
            "accelerometer.bits=8,10",
            "--trials",
            "600",
            "--out",
            o_str,
        ],
        tmp.path(),
        Stdout::Piped,
    );
    assert_refused("sweep of 1.2e9 samples", &o, "--max-total-samples", &out);
}

/// Class 4: sweep's numeric flags hold a u64 (or a bool switch): negative, fractional,
/// NaN, 2^64 and a value given to `--allow-large` are refused naming the flag; a zero cap
/// refuses every trial naming its cap.
#[test]
fn sweep_size_and_seed_flags_refuse_what_is_not_a_u64() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("sweep");
    let s = write(tmp.path(), "small.toml", &holds(&["2.0"], "50.0", ""));
    let sweep = |extra: &[&str]| {
        let mut a = vec![
            "sweep",
            s.as_str(),
            "--vary",
            "accelerometer.bits=8,10",
            "--trials",
            "1",
            "-q",
            "--out",
            out.to_str().unwrap(),
        ];
        a.extend_from_slice(extra);
        run_limited(&a, tmp.path(), Stdout::Piped)
    };
    for flag in ["--max-samples", "--max-total-samples", "--seed"] {
        for bad in ["-1", "18446744073709551616", "1.5", "NaN", ""] {
            let arg = format!("{flag}={bad}");
            let o = sweep(&[&arg]);
            assert_refused(&arg, &o, flag, &out);
        }
    }
    let o = sweep(&["--allow-large=yes"]);
    assert_refused("--allow-large=yes", &o, "--allow-large", &out);
    for flag in ["--max-samples", "--max-total-samples"] {
        let arg = format!("{flag}=0");
        let o = sweep(&[&arg]);
        assert_refused(&arg, &o, flag, &out);
    }
    // The extremes of the u64 range are accepted.
    for arg in [
        "--seed=18446744073709551615",
        "--max-samples=18446744073709551615",
    ] {
        let o = sweep(&[arg]);
        assert_eq!(o.code, Some(0), "{}", describe(arg, &o));
        std::fs::remove_dir_all(&out).unwrap();
    }
}

/// Class 3: accepted values run in time and memory proportional to their samples; values
/// beyond a key's physical range are refused before they turn into NaN or infinity.
#[test]
fn every_accepted_value_runs_and_extreme_ones_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    // 32 bits (was: 64 GB asked for in the quantized moments), and the other extreme.
    for bits in ["32", "2"] {
        let o = run(
            "thesis-iphone4-accel",
            &out,
            &["--set", &format!("accelerometer.bits={bits}")],
            tmp.path(),
        );
        assert_ran(&format!("bits = {bits}"), &o);
        std::fs::remove_dir_all(&out).unwrap();
    }
    let refused: &[(&str, &str, &str)] = &[
        (
            "thesis-iphone4-accel",
            "accelerometer.bits=33",
            "accelerometer.bits",
        ),
        (
            "thesis-iphone4-accel",
            "accelerometer.noise_std_mg=1e300",
            "accelerometer.noise_std_mg",
        ),
        (
            "thesis-iphone4-accel",
            "accelerometer.noise_density_ug_rthz=1e300",
            "accelerometer.noise_density_ug_rthz",
        ),
        (
            "thesis-iphone4-accel",
            "accelerometer.range_g=1.7e308",
            "accelerometer.range_g",
        ),
        (
            "thesis-iphone4-accel",
            "accelerometer.range_g=8e307",
            "accelerometer.range_g",
        ),
        (
            "thesis-iphone4-accel",
            "accelerometer.random_walk_ug_rths=1e300",
            "accelerometer.random_walk_ug_rths",
        ),
        (
            "thesis-iphone4-gyro",
            "arm.rates_dps=[1e300]",
            "arm.rates_dps.0",
        ),
        (
            "thesis-iphone4-gyro",
            "gyroscope.noise_std_dps=1e300",
            "gyroscope.noise_std_dps",
        ),
        (
            "thesis-iphone4-gyro",
            "gyroscope.range_dps=1e300",
            "gyroscope.range_dps",
        ),
    ];
    for (preset, set, field) in refused {
        let o = run(preset, &out, &["--set", set], tmp.path());
        assert_refused(set, &o, field, &out);
    }
    // The full-scale range's boundary, each side.
    let o = generate(
        "thesis-iphone4-accel",
        &out,
        &["--set", "accelerometer.range_g=1e5"],
        tmp.path(),
    );
    assert_eq!(o.code, Some(0), "{}", describe("range_g = 1e5", &o));
    std::fs::remove_dir_all(&out).unwrap();
    let o = generate(
        "thesis-iphone4-accel",
        &out,
        &["--set", "accelerometer.range_g=1.00001e5"],
        tmp.path(),
    );
    assert_refused("range_g above 1e5", &o, "accelerometer.range_g", &out);
}

/// Rewrites one column of every data row of `dir/accel.csv`; `f` gets the row's segment
/// and value (`None` keeps the value).
fn edit_rows(dir: &Path, column: &str, f: impl Fn(&str, &str) -> Option<String>) {
    let p = dir.join("accel.csv");
    let text = std::fs::read_to_string(&p).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let c = header
        .split(',')
        .position(|h| h == column)
        .unwrap_or_else(|| panic!("no column {column} in {header}"));
    let mut out = vec![header.to_string()];
    for l in lines {
        let mut fields: Vec<String> = l.split(',').map(String::from).collect();
        if let Some(v) = f(&fields[1], &fields[c]) {
            fields[c] = v;
        }
        out.push(fields.join(","));
    }
    std::fs::write(&p, out.join("\n") + "\n").unwrap();
}

fn good_dataset(tmp: &Path, name: &str) -> PathBuf {
    let dir = tmp.join(name);
    generate_cli("thesis-n97-accel", &dir, &[], tmp);
    dir
}

/// Class 3: figures of extreme finite data end, with a note where they cannot be drawn.
#[test]
fn figures_of_extreme_data_end_with_a_note() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = good_dataset(tmp.path(), "extreme");
    // A segment's true value at the largest finite magnitude (was: an endless loop in
    // the plotting library).
    edit_rows(&dir, "true_x", |segment, _| {
        (segment == "0").then(|| "1.7e308".to_string())
    });
    let o = run_limited(
        &["analyze", dir.to_str().unwrap(), "-q"],
        tmp.path(),
        Stdout::Piped,
    );
    assert_ran("true_x = 1.7e308", &o);
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(
        html.contains("could not be drawn"),
        "the page must say which figure is left out"
    );
}

/// Class 3: a closed stdout pipe ends every printing command quietly (was: a panic, exit 101).
#[test]
fn a_closed_stdout_pipe_exits_quietly() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let o_str = out.to_str().unwrap().to_string();
    let commands: Vec<Vec<&str>> = vec![
        vec!["scenarios"],
        vec!["validate", "thesis-n97-accel"],
        vec!["generate", "thesis-n97-accel", "--out", &o_str],
        vec!["--help"],
    ];
    for args in &commands {
        let o = run_limited(args, tmp.path(), Stdout::Closed);
        let d = describe(&args.join(" "), &o);
        assert_eq!(o.code, Some(0), "{d}");
        assert!(!o.stderr.contains("panicked"), "{d}");
        assert!(o.stderr.is_empty(), "{d}: must be quiet");
    }
    // `generate` printed after committing: its dataset is complete.
    assert!(out.join("manifest.json").exists());
}

/// Class 6: a dataset with no used rows has no verdict (was: "0 of 0 checks pass", exit 0).
#[test]
fn no_usable_rows_is_not_a_pass() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = good_dataset(tmp.path(), "unused");
    edit_rows(&dir, "used", |_, _| Some("0".to_string()));
    let o = run_limited(
        &["analyze", dir.to_str().unwrap()],
        tmp.path(),
        Stdout::Piped,
    );
    assert_refused(
        "no used rows",
        &o,
        "no usable rows",
        &dir.join("report.json"),
    );
    assert!(!dir.join("report.md").exists() && !dir.join("figures").exists());
    // Acquisition windows that hold no sample: the same, for run.
    let out = tmp.path().join("out");
    let s = write(
        tmp.path(),
        "empty-windows.toml",
        &holds(&["3000.0", "3000.0", "3000.0"], "0.001", "").replace(
            "theta_deg = 0.0\n",
            "theta_deg = 0.0\nacquire_s = [1.0, 2.0]\n",
        ),
    );
    let o = run(&s, &out, &[], tmp.path());
    assert_refused("windows without samples", &o, "no usable rows", &out);
}

/// Class 6: every seed a sweep prints replays with `run --seed` (was: refused above 2^63,
/// blaming `--set scenario.seed`).
#[test]
fn every_printed_trial_seed_replays() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep_dir = tmp.path().join("sweep");
    let o = run_limited(
        &[
            "sweep",
            "thesis-n97-accel",
            "--vary",
            "accelerometer.bits=12",
            "--trials",
            "6",
            "-q",
            "--out",
            sweep_dir.to_str().unwrap(),
        ],
        tmp.path(),
        Stdout::Piped,
    );
    assert_eq!(o.code, Some(0), "{}", describe("sweep", &o));
    let csv = std::fs::read_to_string(sweep_dir.join("trials.csv")).unwrap();
    let mut lines = csv.lines();
    let col = lines
        .next()
        .unwrap()
        .split(',')
        .position(|h| h == "seed")
        .unwrap();
    let seeds: Vec<u64> = lines
        .map(|l| l.split(',').nth(col).unwrap().parse().unwrap())
        .collect();
    let big = *seeds
        .iter()
        .find(|&&s| s > i64::MAX as u64)
        .expect("six trials include a seed above 2^63");
    let out = tmp.path().join("replay");
    let o = run(
        "thesis-n97-accel",
        &out,
        &["--seed", &big.to_string(), "--set", "accelerometer.bits=12"],
        tmp.path(),
    );
    assert_ran(&format!("run --seed {big}"), &o);
    assert_eq!(read_manifest(&out)["seed"].as_u64(), Some(big));
}
