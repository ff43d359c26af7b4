//! `imubench sweep` and `imubench merge`: determinism across thread counts, shards and
//! merge, resume, the expected trends of the what-if examples, common random numbers.

use crate::common::{imubench, preset, preset_path};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Every file under `dir`, by relative path.
fn read_tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(root: &Path, d: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                let rel = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

fn assert_same_tree(a: &Path, b: &Path) {
    let (ta, tb) = (read_tree(a), read_tree(b));
    assert_eq!(
        ta.keys().collect::<Vec<_>>(),
        tb.keys().collect::<Vec<_>>(),
        "{} and {} hold different files",
        a.display(),
        b.display()
    );
    for (k, v) in &ta {
        assert!(
            tb[k] == *v,
            "{k} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

/// A small static grid (3 x 6 poses, 1 s acquired per 2 s hold at 56 Hz) with a [sweep]
/// of 2 x 2 settings; `trials` trials.
fn small_scenario(trials: u64) -> String {
    format!(
        r#"
[sweep]
trials = {trials}
vary = [
  {{ path = "accelerometer.bits", values = [8, 12] }},
  {{ path = "accelerometer.noise_std_mg", values = "0.5,[0.2,0.3,0.4]" }},
]

[scenario]
name = "small-sweep"
seed = 99

[arm]
protocol = "static_grid"
phi_deg = {{ from = -60, to = 60, count = 3 }}
theta_deg = {{ from = -150, to = 150, count = 6 }}
psi_deg = 0.0
hold_s = 2.0
acquire_s = [1.0, 2.0]
repeatability_deg = 0.01
settling = {{ amplitude_deg = 0.5, frequency_hz = 2.5, decay_s = 0.15 }}

[accelerometer]
range_g = 2.0
bits = 12
rate_hz = 56.0
bias_mg = [3.0, -2.0, 1.0]
misalignment_deg = [1.0, -2.0, 0.5]
bias_field = {{ degree = 2, rms_mg = 5.0 }}
"#
    )
}

fn write_scenario(dir: &Path, text: &str) -> String {
    let p = dir.join("s.toml");
    std::fs::write(&p, text).unwrap();
    p.to_string_lossy().into_owned()
}

fn sweep_ok(args: &[&str], cwd: &Path) -> String {
    let mut a = vec!["sweep"];
    a.extend_from_slice(args);
    let (code, out, err) = imubench(&a, cwd);
    assert_eq!(code, 0, "sweep {args:?}: {err}");
    out
}

fn sweep_with_threads(threads: &str, args: &[&str], cwd: &Path) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_imubench"))
        .arg("sweep")
        .args(args)
        .env("RAYON_NUM_THREADS", threads)
        .current_dir(cwd)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// trials.csv as (header, rows of fields).
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let head = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r
        .records()
        .map(|x| x.unwrap().iter().map(str::to_string).collect())
        .collect();
    (head, rows)
}

fn col(head: &[String], name: &str) -> usize {
    head.iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {head:?}"))
}

#[test]
fn sweep_outputs_are_byte_identical_for_one_and_two_threads() {
    let tmp = tempfile::tempdir().unwrap();
    let s = write_scenario(tmp.path(), &small_scenario(5));
    for t in ["1", "2"] {
        let out = tmp.path().join(format!("t{t}"));
        sweep_with_threads(
            t,
            &[&s, "--quiet", "--out", out.to_str().unwrap()],
            tmp.path(),
        );
    }
    let t1 = tmp.path().join("t1");
    for f in ["sweep.json", "trials.csv", "summary.csv", "summary.json"] {
        assert!(t1.join(f).exists(), "{f} written");
    }
    assert!(t1.join("plots/validation_pass.svg").exists());
    assert!(!t1.join("trials.partial.csv").exists());
    assert_same_tree(&t1, &tmp.path().join("t2"));
    // 4 settings x 5 trials, one row each, in (setting, trial) order.
    let (head, rows) = read_csv(&t1.join("trials.csv"));
    assert_eq!(
        &head[..5],
        [
            "setting",
            "accelerometer.bits",
            "accelerometer.noise_std_mg",
            "trial",
            "seed"
        ]
    );
    assert_eq!(rows.len(), 20);
    assert_eq!(rows[6][..4], ["1", "8", "[0.2, 0.3, 0.4]", "1"]);
    // Trial 0 runs with the scenario's own seed.
    assert_eq!(rows[0][4], "99");
}

#[test]
fn merge_of_three_shards_is_byte_identical_to_the_unsharded_run() {
    let tmp = tempfile::tempdir().unwrap();
    let s = write_scenario(tmp.path(), &small_scenario(7));
    let full = tmp.path().join("full");
    sweep_ok(&[&s, "-q", "--out", full.to_str().unwrap()], tmp.path());
    let mut shards = Vec::new();
    for k in 1..=3 {
        let d = tmp.path().join(format!("shard{k}"));
        let spec = format!("{k}/3");
        sweep_ok(
            &[&s, "-q", "--shard", &spec, "--out", d.to_str().unwrap()],
            tmp.path(),
        );
        // A shard holds the trials t with t mod 3 == k - 1, and no summary.
        let (head, rows) = read_csv(&d.join("trials.csv"));
        let t = col(&head, "trial");
        assert!(
            rows.iter()
                .all(|r| r[t].parse::<u64>().unwrap() % 3 == k - 1)
        );
        assert!(!d.join("summary.csv").exists());
        shards.push(d.to_string_lossy().into_owned());
    }
    let merged = tmp.path().join("merged");
    let mut args = vec!["merge"];
    args.extend(shards.iter().map(String::as_str));
    args.extend(["--out", merged.to_str().unwrap(), "-q"]);
    let (code, _, err) = imubench(&args, tmp.path());
    assert_eq!(code, 0, "{err}");
    assert_same_tree(&full, &merged);
    // A missing shard, or a shard given twice, is refused (exit 2, nothing written).
    let bad = tmp.path().join("bad");
    let (code, _, err) = imubench(
        &[
            "merge",
            &shards[0],
            &shards[1],
            "--out",
            bad.to_str().unwrap(),
        ],
        tmp.path(),
    );
    assert_eq!(code, 2);
    assert!(err.contains("is a shard missing"), "{err}");
    let (code, _, err) = imubench(
        &[
            "merge",
            &shards[0],
            &shards[0],
            &shards[1],
            &shards[2],
            "--out",
            bad.to_str().unwrap(),
        ],
        tmp.path(),
    );
    assert_eq!(code, 2);
    assert!(err.contains("more than one shard"), "{err}");
    assert!(!bad.exists());
}

#[test]
fn merge_refuses_shards_of_different_sweeps() {
    let tmp = tempfile::tempdir().unwrap();
    let s = write_scenario(tmp.path(), &small_scenario(2));
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    sweep_ok(
        &[&s, "-q", "--shard", "1/2", "--out", a.to_str().unwrap()],
        tmp.path(),
    );
    sweep_ok(
        &[
            &s,
            "-q",
            "--shard",
            "2/2",
            "--seed",
            "5",
            "--out",
            b.to_str().unwrap(),
        ],
        tmp.path(),
    );
    let out = tmp.path().join("m");
    let (code, _, err) = imubench(
        &[
            "merge",
            a.to_str().unwrap(),
            b.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        tmp.path(),
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("not shards of the same sweep"), "{err}");
}

/// Resume: the partial directory of an interrupted run holds `sweep.json` and
/// `trials.partial.csv`. Pre-seeded with some finished rows (one of them altered, and a
/// last line cut short as by a kill), the run must keep the finished rows as they are
/// (the altered value survives: it was not recomputed), recompute the cut row and all
/// the others, and, with honest rows, give exactly the bytes of an uninterrupted run.
#[test]
fn an_interrupted_sweep_resumes_without_redoing_finished_trials() {
    let tmp = tempfile::tempdir().unwrap();
    let s = write_scenario(tmp.path(), &small_scenario(6));
    let full = tmp.path().join("full");
    sweep_ok(&[&s, "-q", "--out", full.to_str().unwrap()], tmp.path());
    let trials = std::fs::read_to_string(full.join("trials.csv")).unwrap();
    let lines: Vec<&str> = trials.lines().collect();
    let (header, rows) = (lines[0], &lines[1..]);
    let seed_partial = |dest: &Path, body: &str| {
        let partial = tmp.path().join(format!(
            ".{}.partial",
            dest.file_name().unwrap().to_string_lossy()
        ));
        std::fs::create_dir_all(&partial).unwrap();
        std::fs::copy(full.join("sweep.json"), partial.join("sweep.json")).unwrap();
        std::fs::write(
            partial.join("trials.partial.csv"),
            format!("{header}\n{body}"),
        )
        .unwrap();
    };
    // Honest rows, out of order, the last one cut in the middle.
    let honest = tmp.path().join("honest");
    let cut = &rows[3][..rows[3].len() / 2];
    seed_partial(
        &honest,
        &format!(
            "{}\n{}\n{}\n{}\n{cut}",
            rows[10], rows[0], rows[17], rows[5]
        ),
    );
    let out = sweep_ok(&[&s, "--out", honest.to_str().unwrap()], tmp.path());
    assert!(
        out.contains("resumed: 4 units already done, 20 computed now"),
        "{out}"
    );
    assert_same_tree(&full, &honest);
    assert!(!tmp.path().join(".honest.partial").exists());
    // An altered finished row is kept as it is: proof that it was not redone.
    let altered = tmp.path().join("altered");
    let fields: Vec<&str> = rows[2].split(',').collect();
    let last = fields.len() - 2;
    let mut changed: Vec<String> = fields.iter().map(|f| f.to_string()).collect();
    changed[last] = "12345.5".into();
    seed_partial(&altered, &format!("{}\n", changed.join(",")));
    let out = sweep_ok(&[&s, "--out", altered.to_str().unwrap()], tmp.path());
    assert!(
        out.contains("resumed: 1 units already done, 23 computed now"),
        "{out}"
    );
    let got = std::fs::read_to_string(altered.join("trials.csv")).unwrap();
    assert!(
        got.contains(&changed.join(",")),
        "the finished row was recomputed"
    );
    // A partial directory of another sweep is discarded, not mixed in.
    let other = tmp.path().join("other");
    seed_partial(&other, &format!("{}\n", rows[1]));
    let partial = tmp.path().join(".other.partial/sweep.json");
    std::fs::write(&partial, "{}").unwrap();
    let (code, _, err) = imubench(&["sweep", &s, "--out", other.to_str().unwrap()], tmp.path());
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("discarded"), "{err}");
    assert_same_tree(&full, &other);
}

/// The same, by killing a real run part-way and starting it again.
#[test]
fn a_killed_sweep_resumes_and_gives_the_same_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let s = write_scenario(tmp.path(), &small_scenario(150));
    let full = tmp.path().join("full");
    sweep_ok(&[&s, "-q", "--out", full.to_str().unwrap()], tmp.path());
    let killed = tmp.path().join("killed");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_imubench"))
        .args(["sweep", &s, "-q", "--out", killed.to_str().unwrap()])
        .current_dir(tmp.path())
        .spawn()
        .unwrap();
    let partial = tmp.path().join(".killed.partial/trials.partial.csv");
    let start = std::time::Instant::now();
    let mut lines = 0;
    while start.elapsed().as_secs() < 20 {
        lines = std::fs::read_to_string(&partial)
            .map(|t| t.lines().count())
            .unwrap_or(0);
        if lines > 20 || child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let killed_early = child.try_wait().unwrap().is_none();
    let _ = child.kill();
    let _ = child.wait();
    let out = sweep_ok(&[&s, "--out", killed.to_str().unwrap()], tmp.path());
    if killed_early && lines > 20 {
        assert!(out.contains("resumed: "), "{out}");
    }
    assert_same_tree(&full, &killed);
}

fn summary_means(dir: &Path) -> BTreeMap<(String, String), f64> {
    // (first varied value, metric) -> mean
    let (head, rows) = read_csv(&dir.join("summary.csv"));
    let (m, mean) = (col(&head, "metric"), col(&head, "mean"));
    rows.iter()
        .filter(|r| !r[mean].is_empty())
        .map(|r| ((r[1].clone(), r[m].clone()), r[mean].parse().unwrap()))
        .collect()
}

/// The whatif-bits example, 4 trials: the noise std and the tilt error against bits.
///
/// Noise: where sigma >= LSB/2 the quantization error is nearly uniform and independent
/// of the noise (Sheppard), so the within-pose variance is `sigma^2 + LSB^2/12` (the rest
/// is below 0.1% of it at sigma = LSB/2). Eq. 3.1 pools deviations from each pose's mean
/// over n = 56 samples and divides by n, so its expectation is that times (1 - 1/n). Its
/// sampling sd is about `std / sqrt(2 (N - poses))` per trial (N = 595 x 56 samples), and
/// `/ sqrt(trials)` for the mean over trials: asserted within 4 such sd plus 0.2% for the
/// model. Where sigma is far below one LSB (8 bits) the reading rarely leaves its count and
/// the std is far below that formula.
///
/// Tilt: with the preset's 10-20 mg bias and bias field, the tilt error is bias-dominated
/// from about 11 bits on (LSB/2 <= 1 mg): asserted flat within 1% from 12 to 16 bits; at 8
/// bits the rounding error of each pose's mean (up to LSB/2 = 7.8 mg) adds to it, so the
/// p95 is larger than at 16 bits (the same trials: common random numbers).
#[test]
fn whatif_bits_noise_follows_the_quantized_gaussian_and_tilt_error_falls_with_bits() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("bits");
    let trials: f64 = 4.0;
    sweep_ok(
        &[
            &preset_path("whatif-bits"),
            "-q",
            "--trials",
            "4",
            "--out",
            out.to_str().unwrap(),
        ],
        tmp.path(),
    );
    let means = summary_means(&out);
    let sigma = [0.28, 0.41, 0.16];
    let (n, poses): (f64, f64) = (56.0, 595.0);
    let mut checked = 0;
    for bits in 8..=16 {
        let lsb = 4000.0 / 2f64.powi(bits);
        for (j, a) in ["x", "y", "z"].iter().enumerate() {
            let got = means[&(bits.to_string(), format!("accelerometer.noise_std_mg.{a}"))];
            let formula = (sigma[j] * sigma[j] + lsb * lsb / 12.0).sqrt();
            if sigma[j] >= lsb / 2.0 {
                let want = formula * (1.0 - 1.0 / n).sqrt();
                let sd = want / (2.0 * (n * poses - poses)).sqrt() / f64::sqrt(trials);
                let tol = 4.0 * sd + 0.002 * want;
                assert!(
                    (got - want).abs() <= tol,
                    "{bits} bits, axis {a}: noise std {got} mg, expected {want} +- {tol}"
                );
                checked += 1;
            } else if lsb > 20.0 * sigma[j] {
                assert!(
                    got < 0.6 * formula,
                    "{bits} bits, axis {a}: {got} vs {formula}"
                );
            }
        }
    }
    assert!(
        checked >= 10,
        "only {checked} (bits, axis) pairs with sigma >= LSB/2"
    );
    for q in ["phi", "theta"] {
        let p95 = |b: u32| {
            means[&(
                b.to_string(),
                format!("accelerometer.tilt_{q}_error_deg.p95"),
            )]
        };
        assert!(
            p95(8) > 1.03 * p95(16),
            "{q}: p95 {} at 8 bits vs {} at 16",
            p95(8),
            p95(16)
        );
        for b in 12..16 {
            assert!(
                (p95(b) - p95(16)).abs() <= 0.01 * p95(16),
                "{q}: p95 {} at {b} bits vs {} at 16",
                p95(b),
                p95(16)
            );
        }
    }
}

/// Without the bias and the bias field, Horn's misalignment error comes from the
/// rounding of each pose's mean while sigma << LSB (up to LSB/2 = 7.8 mg at 8 bits; on
/// this regular grid the rounding errors of symmetric poses are correlated, so the error
/// does not simply halve with each bit: 9 bits happens to be no better than 8). Once
/// sigma ~ LSB/2 (13 bits on) what is left is the arm's pose repeatability (0.005 deg per
/// axis and pose, about 0.005 deg * sqrt(3 / 595) = 0.00036 deg after averaging over the
/// poses) and the noise (sigma / sqrt(N) = 0.00009 deg): a floor. Asserted: 8 to 10 bits
/// are well above the floor (> 5x at 8 and 9, > 3x at 10), 13 to 16 bits agree within
/// 20% (the floor), and the floor is within a factor 2 of the repeatability estimate.
#[test]
fn misalignment_error_falls_with_bits_until_noise_dominates() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("bits");
    sweep_ok(
        &[
            &preset_path("whatif-bits"),
            "-q",
            "--trials",
            "4",
            "--metric",
            "misalignment",
            "--set",
            "accelerometer.bias_mg=0.0",
            "--set",
            "accelerometer.bias_field={ degree = 2, coefficients_mg = [[0,0,0,0,0],[0,0,0,0,0],[0,0,0,0,0]] }",
            "--out",
            out.to_str().unwrap(),
        ],
        tmp.path(),
    );
    let means = summary_means(&out);
    let err = |b: u32| {
        means[&(
            b.to_string(),
            "accelerometer.misalignment_error_deg".to_string(),
        )]
    };
    let floor = err(16);
    for (b, k) in [(8, 5.0), (9, 5.0), (10, 3.0)] {
        assert!(
            err(b) > k * floor,
            "{} deg at {b} bits, floor {floor}",
            err(b)
        );
    }
    for b in 13..16 {
        assert!(
            (err(b) / floor - 1.0).abs() < 0.2,
            "no floor: {} at {b} bits, {floor} at 16",
            err(b)
        );
    }
    let repeatability = 0.005 * (3.0f64 / 595.0).sqrt();
    assert!(
        floor > 0.5 * repeatability && floor < 2.0 * repeatability,
        "floor {floor} deg vs repeatability estimate {repeatability}"
    );
}

/// Common random numbers: trial t draws the same noise under every setting. Two settings
/// that differ only in the constant bias (with a 24-bit converter, LSB = 0.24 micro-g,
/// so rounding hardly interacts with the 0.5 mg noise) give the same noise std at the same
/// trial to 1e-4 (relative), while different trials differ by far more (the std's own
/// sampling spread, ~1/sqrt(2N) = 2% here).
#[test]
fn the_same_trial_draws_the_same_noise_under_every_setting() {
    let tmp = tempfile::tempdir().unwrap();
    let s = write_scenario(tmp.path(), &small_scenario(6));
    let out = tmp.path().join("crn");
    sweep_ok(
        &[
            &s,
            "-q",
            "--set",
            "accelerometer.bits=24",
            "--set",
            "accelerometer.noise_std_mg=0.5",
            "--vary",
            "accelerometer.bias_mg=0.0,20.0",
            "--metric",
            "noise_std",
            "--out",
            out.to_str().unwrap(),
        ],
        tmp.path(),
    );
    let (head, rows) = read_csv(&out.join("trials.csv"));
    let (t, s_col, seed) = (
        col(&head, "trial"),
        col(&head, "setting"),
        col(&head, "seed"),
    );
    let x = col(&head, "accelerometer.noise_std_mg.x");
    let at = |setting: &str, trial: &str| {
        rows.iter()
            .find(|r| r[s_col] == setting && r[t] == trial)
            .unwrap()
    };
    let mut spread: f64 = 0.0;
    for trial in 0..6 {
        let tr = trial.to_string();
        let (a, b) = (at("0", &tr), at("1", &tr));
        assert_eq!(a[seed], b[seed]);
        let (va, vb): (f64, f64) = (a[x].parse().unwrap(), b[x].parse().unwrap());
        assert!((va - vb).abs() <= 1e-4 * va, "trial {trial}: {va} vs {vb}");
        let v0: f64 = at("0", "0")[x].parse().unwrap();
        spread = spread.max((va - v0).abs() / v0);
    }
    assert!(
        spread > 1e-3,
        "different trials should draw different noise ({spread})"
    );
}

/// The in-memory path of the sweep gives exactly the report `run` writes for the same
/// scenario: a one-trial sweep's trial 0 is the scenario with its own seed.
#[test]
fn in_memory_simulation_reduces_to_the_same_report_as_the_files() {
    let tmp = tempfile::tempdir().unwrap();
    // static-6h cut to 11 minutes at 50 Hz: one long record (Allan, dead reckoning).
    let short_static: &[&str] = &[
        "arm.segments.0.duration_s=660",
        "accelerometer.rate_hz=50",
        "gyroscope.rate_hz=50",
    ];
    for (name, sets) in [
        ("golden-small", &[][..]),
        ("thesis-n97-accel", &[][..]),
        ("static-6h", short_static),
    ] {
        let text = preset(name);
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let loaded = imubench::scenario::load_str(&text, Path::new("x.toml"), &sets).unwrap();
        let dir = tmp.path().join(name);
        imubench::pipeline::write_dataset(&loaded, &dir).unwrap();
        let from_files = imubench::dataset::read::read_dataset(&dir).unwrap();
        let in_memory = imubench::pipeline::simulate_in_memory(&loaded);
        assert_eq!(from_files.manifest, in_memory.manifest, "{name}: manifest");
        for (a, b) in from_files.sensors.iter().zip(&in_memory.sensors) {
            assert_eq!(a.rows, b.rows);
            assert_eq!(a.segments, b.segments, "{name}: segment statistics");
            assert_eq!(
                a.longest_static.as_ref().map(|r| r.samples.len()),
                b.longest_static.as_ref().map(|r| r.samples.len()),
                "{name}: long record"
            );
        }
        let conf = imubench::validate::DEFAULT_CONFIDENCE;
        let ra = imubench::analysis::analyze(&from_files, conf).unwrap();
        let rb = imubench::analysis::analyze(&in_memory, conf).unwrap();
        assert_eq!(
            imubench::report::to_json(&ra),
            imubench::report::to_json(&rb),
            "{name}"
        );
    }
}

#[test]
fn bad_sweep_input_exits_2_with_a_message_naming_the_problem() {
    let tmp = tempfile::tempdir().unwrap();
    let s = write_scenario(tmp.path(), &small_scenario(2));
    let out = tmp.path().join("o");
    let o = out.to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["--vary", "accelerometer.bits"], "expected PATH=V1,V2"),
        (&["--vary", "accelerometer.bits=8,,10"], "empty value"),
        (&["--vary", "accelerometer.bits=8:4:1"], "the step must"),
        (
            &["--vary", "accelerometer.bits=8,40"],
            "setting 1 (accelerometer.bits=40)",
        ),
        (&["--vary", "accelerometer.bitz=8,9"], "bitz"),
        (&["--vary", "scenario.seed=1,2"], "trials vary the seed"),
        (&["--shard", "4/3"], "--shard 4/3"),
        (&["--shard", "x"], "--shard x"),
        (
            &["--metric", "heading_drift"],
            "does not apply to this scenario (a gyroscope with a hold of at least 10 minutes)",
        ),
        (&["--metric", "speed"], "unknown metric"),
        (&["--trials", "0"], "--trials 0"),
    ];
    for (extra, want) in cases {
        let mut args = vec!["sweep", s.as_str(), "--out", o];
        args.extend_from_slice(extra);
        let (code, _, err) = imubench(&args, tmp.path());
        assert_eq!(code, 2, "{extra:?}: {err}");
        assert!(err.contains(want), "{extra:?}: expected {want:?} in {err}");
        assert!(!out.exists(), "{extra:?} left output");
    }
    // Nothing to vary.
    let plain = tmp.path().join("plain.toml");
    std::fs::write(&plain, preset("thesis-n97-accel")).unwrap();
    let (code, _, err) = imubench(&["sweep", plain.to_str().unwrap(), "--out", o], tmp.path());
    assert_eq!(code, 2);
    assert!(err.contains("nothing to vary"), "{err}");
    // An unknown key in [sweep] is a scenario error, for generate too.
    let bad = write_scenario(
        tmp.path(),
        &small_scenario(2).replace("trials =", "trails ="),
    );
    let (code, _, err) = imubench(&["generate", &bad, "--out", o], tmp.path());
    assert_eq!(code, 2);
    assert!(err.contains("trails"), "{err}");
}

#[test]
fn the_whatif_examples_load_and_plan() {
    for name in ["whatif-bits", "whatif-bias", "whatif-gyro-drift"] {
        let req = imubench::sweep::Request {
            confidence: 0.99,
            ..Default::default()
        };
        let plan = imubench::sweep::Plan::new(&preset(name), &PathBuf::from(name), &req)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(plan.settings.len() >= 5, "{name}");
        assert_eq!(plan.config.name, name);
    }
}

/// The whatif-bias example at a field of 0 and 40 mg RMS, 2 trials: Horn leaves the field
/// in the bias (its RMS after mean removal grows by tens of mg), the full calibration fits
/// it. What is left is the noise of the pose means (sigma / sqrt(56) ~ 0.02-0.06 mg) and
/// the part of the converter's rounding they keep (LSB ~ 1 mg at 12 bits, noise 0.16-0.41
/// mg, so the rounding does not average out fully): measured 0.10-0.15 mg at either RMS.
/// Asserted: after Horn at least 10 mg more at 40 mg than at 0; after the full calibration
/// below 0.25 mg at both and within 20% of each other (the same trials' noise: common
/// random numbers; the 20% allows for the rounding the field moves).
#[test]
fn the_full_calibration_removes_the_bias_field_that_horn_leaves() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("bias");
    sweep_ok(
        &[
            &preset_path("whatif-bias"),
            "-q",
            "--trials",
            "2",
            "--vary",
            "accelerometer.bias_field.rms_mg=0,40",
            "--metric",
            "bias_rms_mean_removed",
            "--metric",
            "calibration_residual",
            "--out",
            out.to_str().unwrap(),
        ],
        tmp.path(),
    );
    let means = summary_means(&out);
    for a in ["x", "y", "z"] {
        let horn = |v: &str| {
            means[&(
                v.to_string(),
                format!("accelerometer.bias_rms_mean_removed_mg.{a}"),
            )]
        };
        let full = |v: &str| {
            means[&(
                v.to_string(),
                format!("accelerometer.calibration_residual_mg.{a}"),
            )]
        };
        assert!(
            horn("40") > horn("0") + 10.0,
            "{a}: {} vs {}",
            horn("40"),
            horn("0")
        );
        assert!(
            full("0") < 0.2 && full("40") < 0.2,
            "{a}: {} {}",
            full("0"),
            full("40")
        );
        assert!(
            (full("40") / full("0") - 1.0).abs() < 0.2,
            "{a}: {} vs {}",
            full("40"),
            full("0")
        );
    }
}

/// Heading drift of gyroscope-only dead reckoning on an 11-minute hold (static-6h cut,
/// 50 Hz), swept over the gyroscope's constant bias 0 and 0.01 deg/s: the bias about the
/// vertical (z at the home pose) turns the heading by 0.01 * 600 = 6 deg after 600 s. The
/// metric is the heading's magnitude |n| without bias and |n + 6 deg| with it, n the
/// noise's own heading error in that trial (the same draws under both settings: common
/// random numbers), so |h_bias - 6| <= h_none + 0.5 deg (the triangle inequality; the 0.5
/// covers the x and y biases' part in the twist, second order). Two trials: one of them
/// has a small n here (0.13 deg), which makes the check sharp.
#[test]
fn heading_drift_grows_with_the_gyroscope_bias() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("hd");
    sweep_ok(
        &[
            &preset_path("static-6h"),
            "-q",
            "--trials",
            "2",
            "--set",
            "arm.segments.0.duration_s=660",
            "--set",
            "accelerometer.rate_hz=50",
            "--set",
            "gyroscope.rate_hz=50",
            "--vary",
            "gyroscope.bias_dps=0.0,0.01",
            "--metric",
            "heading_drift",
            "--out",
            out.to_str().unwrap(),
        ],
        tmp.path(),
    );
    let (head, rows) = read_csv(&out.join("trials.csv"));
    let (c, setting) = (
        col(&head, "gyroscope.heading_drift_deg.t600"),
        col(&head, "setting"),
    );
    let h = |set: &str| -> Vec<f64> {
        rows.iter()
            .filter(|r| r[setting] == set)
            .map(|r| r[c].parse().unwrap())
            .collect()
    };
    let (none, biased) = (h("0"), h("1"));
    assert_eq!((none.len(), biased.len()), (2, 2));
    for (n, b) in none.iter().zip(&biased) {
        assert!(
            (b - 6.0).abs() <= n + 0.5,
            "heading after 600 s: {n} without bias, {b} with"
        );
    }
}
