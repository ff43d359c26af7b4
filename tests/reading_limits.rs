//! Reading limits, bad files that must not read as good, and output safety, each case run
//! as a process under a memory limit and a time limit (docs/reliability-reading.md lists
//! the limits).
//!
//! A refused input gives exit code 2, one `error:` line naming the file and the line or
//! field, no panic text and nothing written. Every case here was accepted, hung, grew
//! without bound or destroyed data before the limits existed.

use crate::common::*;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Address-space limit of the child: far above what any case needs (tens of MB), far
/// below what the runaway cases asked for (64 GB).
const MEMORY_LIMIT_KB: u64 = 2 * 1024 * 1024;
/// Wall-clock limit of one case (the machine is shared: generous, but finite).
const TIME_LIMIT: Duration = Duration::from_secs(120);

/// What a limited run did.
struct Outcome {
    /// Exit code; `None` if killed (time limit) or ended by a signal.
    code: Option<i32>,
    stdout: String,
    stderr: String,
    timed_out: bool,
}

/// How the child's stdout is connected.
#[derive(Clone, Copy, PartialEq)]
enum Stdout {
    /// Captured.
    Piped,
}

/// Runs the binary under `ulimit -v` and [`TIME_LIMIT`] (killed when it runs over).
fn run_limited(args: &[&str], cwd: &Path, stdout: Stdout) -> Outcome {
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v {MEMORY_LIMIT_KB} && exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_imubench"))
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("sh runs");
    let out_pipe = child.stdout.take().unwrap();
    let out_reader = match stdout {
        Stdout::Piped => Some(std::thread::spawn(move || {
            let mut s = String::new();
            let _ = { out_pipe }.read_to_string(&mut s);
            s
        })),
    };
    let mut err_pipe = child.stderr.take().unwrap();
    let err_reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = err_pipe.read_to_string(&mut s);
        s
    });
    let start = Instant::now();
    let (status, timed_out) = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break (Some(status), false);
        }
        if start.elapsed() > TIME_LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            break (None, true);
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Outcome {
        code: status.and_then(|s| s.code()),
        stdout: out_reader.map(|r| r.join().unwrap()).unwrap_or_default(),
        stderr: err_reader.join().unwrap(),
        timed_out,
    }
}

fn describe(what: &str, o: &Outcome) -> String {
    format!(
        "{what}: code {:?}, timed out {}\nstderr: {}\nstdout (start): {}",
        o.code,
        o.timed_out,
        o.stderr,
        o.stdout.chars().take(400).collect::<String>()
    )
}

/// Exit 2, one `error:` line that names `field`, no panic, nothing at `out`.
fn assert_refused(what: &str, o: &Outcome, field: &str, out: &Path) {
    let d = describe(what, o);
    assert_eq!(o.code, Some(2), "{d}");
    assert!(!o.stderr.contains("panicked"), "{d}");
    let errors: Vec<&str> = o
        .stderr
        .lines()
        .filter(|l| l.starts_with("error:"))
        .collect();
    assert_eq!(errors.len(), 1, "{d}");
    assert!(errors[0].contains(field), "{d}: must name {field}");
    assert!(!out.exists(), "{d}: left {} behind", out.display());
}

/// Segments protocol: holds of `hold_s` seconds each, one accelerometer at `rate_hz`.
fn holds(hold_s: &[&str], rate_hz: &str, extra: &str) -> String {
    let mut s =
        String::from("[scenario]\nname = \"limits\"\nseed = 3\n\n[arm]\nprotocol = \"segments\"\n");
    for (i, d) in hold_s.iter().enumerate() {
        s.push_str(&format!(
            "\n[[arm.segments]]\nkind = \"hold\"\nduration_s = {d}\nphi_deg = {}\ntheta_deg = 0.0\n",
            10 * i
        ));
    }
    s.push_str(&format!(
        "\n[accelerometer]\nrange_g = 2.0\nbits = 12\nrate_hz = {rate_hz}\n{extra}\n"
    ));
    s
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

/// Names of the entries of `dir`, sorted (hidden ones included).
fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|r| {
            r.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

/// A small good dataset (no report yet).
fn dataset(tmp: &Path, name: &str) -> PathBuf {
    let dir = tmp.join(name);
    generate_cli("thesis-n97-accel", &dir, &[], tmp);
    dir
}

/// `analyze DIR` must be refused naming `what`, leaving `dir` as it was.
fn analyze_refused(case: &str, dir: &Path, what: &str, cwd: &Path) {
    let before = listing(dir);
    let o = run_limited(
        &["analyze", dir.to_str().unwrap(), "-q"],
        cwd,
        Stdout::Piped,
    );
    assert_refused(case, &o, what, &cwd.join("no-output-expected"));
    assert_eq!(
        listing(dir),
        before,
        "{case}: analyze wrote into the dataset"
    );
}

fn mkfifo(path: &Path) {
    let ok = Command::new("mkfifo").arg(path).status().unwrap().success();
    assert!(ok, "mkfifo {}", path.display());
}

/// Class 2: a sensor file of one endless line, or one that is not a regular file.
#[test]
fn sensor_files_are_read_within_a_line_cap_and_must_be_regular() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = dataset(tmp.path(), "ds");
    let accel = dir.join("accel.csv");
    // A header and then 3 GB of NUL bytes without a newline (sparse: no disk used). It was
    // read whole into memory, past the memory limit.
    let header = std::fs::read_to_string(&accel)
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .to_string();
    std::fs::write(&accel, format!("{header}\n")).unwrap();
    let f = std::fs::OpenOptions::new()
        .append(true)
        .open(&accel)
        .unwrap();
    f.set_len(3 << 30).unwrap();
    drop(f);
    analyze_refused("one endless line", &dir, "accel.csv:2", tmp.path());
    // A link to /dev/zero: a device, refused before a byte is read (it grew without end).
    std::fs::remove_file(&accel).unwrap();
    std::os::unix::fs::symlink("/dev/zero", &accel).unwrap();
    analyze_refused("accel.csv -> /dev/zero", &dir, "accel.csv", tmp.path());
    let o = run_limited(
        &["analyze", dir.to_str().unwrap(), "-q"],
        tmp.path(),
        Stdout::Piped,
    );
    assert!(
        o.stderr.contains("character device"),
        "{}",
        describe("/dev/zero", &o)
    );
    // A FIFO where the CSV belongs (it blocked, waiting for a writer).
    std::fs::remove_file(&accel).unwrap();
    mkfifo(&accel);
    analyze_refused("accel.csv is a FIFO", &dir, "accel.csv", tmp.path());
    // A directory where the CSV belongs.
    std::fs::remove_file(&accel).unwrap();
    std::fs::create_dir(&accel).unwrap();
    analyze_refused("accel.csv is a directory", &dir, "accel.csv", tmp.path());
}

/// Class 2: the dataset, its manifest and an estimate file must be what they claim.
#[test]
fn non_regular_inputs_say_what_the_path_is() {
    let tmp = tempfile::tempdir().unwrap();
    let fifo = tmp.path().join("fifo");
    mkfifo(&fifo);
    let fifo_s = fifo.to_str().unwrap();
    // A FIFO given as the dataset (it read "not a directory").
    let o = run_limited(&["analyze", fifo_s, "-q"], tmp.path(), Stdout::Piped);
    assert_refused("analyze FIFO", &o, "fifo", &tmp.path().join("none"));
    assert!(
        o.stderr.contains("FIFO"),
        "{}",
        describe("analyze FIFO", &o)
    );
    // A FIFO as the estimate of `score` (it hung until the time limit).
    let dir = dataset(tmp.path(), "ds");
    let o = run_limited(
        &["score", dir.to_str().unwrap(), fifo_s],
        tmp.path(),
        Stdout::Piped,
    );
    assert_refused("score DIR FIFO", &o, "fifo", &tmp.path().join("none"));
    assert!(
        o.stderr.contains("FIFO"),
        "{}",
        describe("score DIR FIFO", &o)
    );
    // A FIFO as the manifest.
    let manifest = dir.join("manifest.json");
    std::fs::remove_file(&manifest).unwrap();
    mkfifo(&manifest);
    analyze_refused("manifest.json is a FIFO", &dir, "manifest.json", tmp.path());
}

/// Class 2: more segments with used rows than a file may hold (every one was reduced,
/// tabulated and drawn: 1e6 of them took 3.9 GB and wrote 4.3 GB of reports).
#[test]
fn too_many_segments_are_refused_on_reading() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = dataset(tmp.path(), "ds");
    let accel = dir.join("accel.csv");
    let text = std::fs::read_to_string(&accel).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let row: Vec<&str> = lines.next().unwrap().split(',').collect();
    let mut out = String::with_capacity(25 << 20);
    out.push_str(header);
    out.push('\n');
    // One used sample per segment, 100 001 segments.
    for k in 0..100_001u64 {
        let mut f: Vec<String> = row.iter().map(|s| s.to_string()).collect();
        f[0] = (k * 1_000_000).to_string();
        f[1] = k.to_string();
        f[6] = "1".into();
        out.push_str(&f.join(","));
        out.push('\n');
    }
    std::fs::write(&accel, out).unwrap();
    analyze_refused("100 001 segments", &dir, "accel.csv:100002", tmp.path());
    let o = run_limited(
        &["analyze", dir.to_str().unwrap(), "-q"],
        tmp.path(),
        Stdout::Piped,
    );
    assert!(
        o.stderr.contains("100000 segments"),
        "{}",
        describe("segments", &o)
    );
}

/// Class 4: a manifest of an unknown format version, or with text after its JSON.
#[test]
fn manifests_of_another_format_or_with_trailing_text_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = dataset(tmp.path(), "ds");
    let path = dir.join("manifest.json");
    let good = std::fs::read_to_string(&path).unwrap();
    let v: serde_json::Value = serde_json::from_str(&good).unwrap();
    let mut future = v.clone();
    future["format_version"] = serde_json::json!(99);
    std::fs::write(&path, serde_json::to_string_pretty(&future).unwrap()).unwrap();
    analyze_refused("format_version 99", &dir, "format_version", tmp.path());
    for garbage in ["\n{}", "\ngarbage", "]", "\n{\"format_version\": 2}"] {
        std::fs::write(&path, format!("{good}{garbage}")).unwrap();
        analyze_refused(
            &format!("manifest + {garbage:?}"),
            &dir,
            "manifest.json",
            tmp.path(),
        );
    }
}

/// Class 4: an estimate followed by anything but white space.
#[test]
fn an_estimate_followed_by_garbage_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = dataset(tmp.path(), "ds");
    let good = write(tmp.path(), "good.json", "{\"accelerometer\": {}}\n");
    let o = run_limited(
        &["score", dir.to_str().unwrap(), &good],
        tmp.path(),
        Stdout::Piped,
    );
    assert!(
        matches!(o.code, Some(0 | 1)),
        "{}",
        describe("good estimate", &o)
    );
    for (i, garbage) in ["{}", "garbage", "{\"gyroscope\": {}}", "]"]
        .iter()
        .enumerate()
    {
        let bad = write(
            tmp.path(),
            &format!("bad{i}.json"),
            &format!("{{\"accelerometer\": {{}}}}\n{garbage}\n"),
        );
        let o = run_limited(
            &["score", dir.to_str().unwrap(), &bad],
            tmp.path(),
            Stdout::Piped,
        );
        assert_refused(
            &format!("estimate + {garbage:?}"),
            &o,
            &format!("bad{i}.json"),
            &tmp.path().join("none"),
        );
    }
}

/// A sweep of two trials over two settings of one small hold.
fn small_sweep() -> String {
    let mut s = String::from(
        "[sweep]\ntrials = 2\nvary = [ { path = \"accelerometer.bits\", values = [8, 12] } ]\n\n",
    );
    s.push_str(&holds(&["2.0", "2.0"], "50.0", "noise_std_mg = 1.0\n"));
    s
}

/// Class 4: a shard whose `trials.csv` was cut inside its last value.
#[test]
fn merge_refuses_a_shard_cut_mid_value() {
    let tmp = tempfile::tempdir().unwrap();
    let s = write(tmp.path(), "sweep.toml", &small_sweep());
    let mut shards = Vec::new();
    for k in 1..=2 {
        let d = tmp.path().join(format!("shard{k}"));
        let spec = format!("{k}/2");
        let o = run_limited(
            &[
                "sweep",
                &s,
                "-q",
                "--shard",
                &spec,
                "--out",
                d.to_str().unwrap(),
            ],
            tmp.path(),
            Stdout::Piped,
        );
        assert_eq!(o.code, Some(0), "{}", describe("sweep shard", &o));
        shards.push(d);
    }
    // Cut the last line two bytes before its end: inside its last number.
    let trials = shards[1].join("trials.csv");
    let bytes = std::fs::read(&trials).unwrap();
    std::fs::write(&trials, &bytes[..bytes.len() - 3]).unwrap();
    let merged = tmp.path().join("merged");
    let o = run_limited(
        &[
            "merge",
            shards[0].to_str().unwrap(),
            shards[1].to_str().unwrap(),
            "--out",
            merged.to_str().unwrap(),
            "-q",
        ],
        tmp.path(),
        Stdout::Piped,
    );
    assert_refused("shard cut mid-value", &o, "shard2/trials.csv:", &merged);
}

/// Class 4: a `--set` value that smuggles a TOML table or key after a newline.
#[test]
fn a_set_value_holds_one_toml_value() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    for value in [
        "scenario.name=\"x\"\n[evil]\na=1",
        "scenario.name=\"x\"\nseed = 5",
        "accelerometer.bits=8\n[accelerometer.extra]\nb=2",
    ] {
        let o = run_limited(
            &[
                "generate",
                "thesis-n97-accel",
                "-q",
                "--out",
                out.to_str().unwrap(),
                "--set",
                value,
            ],
            tmp.path(),
            Stdout::Piped,
        );
        assert_refused(&format!("--set {value:?}"), &o, "--set", &out);
        assert!(
            o.stderr.contains("more than one TOML value"),
            "{}",
            describe(value, &o)
        );
    }
    // A multi-line value that is one TOML value stays accepted.
    let o = run_limited(
        &[
            "generate",
            "thesis-n97-accel",
            "-q",
            "--out",
            out.to_str().unwrap(),
            "--set",
            "accelerometer.bias_mg=[1.0,\n2.0,\n3.0]",
        ],
        tmp.path(),
        Stdout::Piped,
    );
    assert_eq!(o.code, Some(0), "{}", describe("multi-line array", &o));
}
