//! Reading limits, bad files that must not read as good, and output safety, each case run
//! as a process under a memory limit and a time limit (docs/reliability.md lists
//! the limits).
//!
//! A refused input gives exit code 2, one `error:` line naming the file and the line or
//! field, no panic text and nothing written. Every case here was accepted, hung, grew
//! without bound or destroyed data before the limits existed.

use crate::common::*;
use crate::limited::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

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

/// Class 4: a shard whose `sweep.json` or `trials.csv` is a FIFO (merge blocked, waiting
/// for a writer) or a directory.
#[test]
fn merge_refuses_a_shard_file_that_is_not_regular() {
    let tmp = tempfile::tempdir().unwrap();
    let s = write(tmp.path(), "sweep.toml", &small_sweep());
    let shard = tmp.path().join("shard");
    let o = run_limited(
        &["sweep", &s, "-q", "--out", shard.to_str().unwrap()],
        tmp.path(),
        Stdout::Piped,
    );
    assert_eq!(o.code, Some(0), "{}", describe("sweep", &o));
    let merged = tmp.path().join("merged");
    let merge = |case: &str, file: &str, kind: &str| {
        let o = run_limited(
            &[
                "merge",
                shard.to_str().unwrap(),
                "--out",
                merged.to_str().unwrap(),
                "-q",
            ],
            tmp.path(),
            Stdout::Piped,
        );
        assert_refused(case, &o, file, &merged);
        assert!(o.stderr.contains(kind), "{}", describe(case, &o));
    };
    for file in ["trials.csv", "sweep.json"] {
        let path = shard.join(file);
        let kept = std::fs::read(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        mkfifo(&path);
        merge(&format!("{file} is a FIFO"), file, "FIFO");
        std::fs::remove_file(&path).unwrap();
        std::fs::create_dir(&path).unwrap();
        merge(&format!("{file} is a directory"), file, "a directory");
        std::fs::remove_dir(&path).unwrap();
        std::fs::write(&path, kept).unwrap();
    }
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

/// Class 5: `generate NAME` does not remove a user's recording under `runs/NAME/` (its
/// manifest has an `imubench_version` key too), and `--force` removes nothing imubench did
/// not write.
#[test]
fn only_imubench_own_output_is_replaced() {
    let tmp = tempfile::tempdir().unwrap();
    let runs = tmp.path().join("runs");
    let rec = runs.join("thesis-n97-accel");
    generate_cli("thesis-n97-accel", &rec, &[], tmp.path());
    // Make it a recording: no ownership marker, and the user's notes beside it.
    std::fs::remove_file(rec.join(".imubench-output")).unwrap();
    std::fs::write(rec.join("notes.txt"), "lab book, 3 March\n").unwrap();
    let before = listing(&rec);
    let manifest = std::fs::read(rec.join("manifest.json")).unwrap();
    let generate_default = |extra: &[&str]| {
        let mut args = vec!["generate", "thesis-n97-accel", "-q"];
        args.extend_from_slice(extra);
        run_limited(&args, tmp.path(), Stdout::Piped)
    };
    let o = generate_default(&[]);
    assert_refused(
        "generate over a recording",
        &o,
        "runs/thesis-n97-accel",
        &tmp.path().join("none"),
    );
    assert!(
        o.stderr.contains("--force"),
        "{}",
        describe("no marker", &o)
    );
    let o = generate_default(&["--force"]);
    assert_refused(
        "--force over foreign files",
        &o,
        "notes.txt",
        &tmp.path().join("none"),
    );
    assert_eq!(listing(&rec), before, "the recording changed");
    assert_eq!(std::fs::read(rec.join("manifest.json")).unwrap(), manifest);
    // Without the notes, --force replaces it; then it is imubench's own, and the default
    // directory follows the rule of any --out: replaced again only with --force.
    std::fs::remove_file(rec.join("notes.txt")).unwrap();
    assert_eq!(generate_default(&["--force"]).code, Some(0));
    assert!(rec.join(".imubench-output").is_file());
    let o = generate_default(&[]);
    assert_eq!(
        o.code,
        Some(2),
        "{}",
        describe("own output, no --force", &o)
    );
    assert!(
        o.stderr.contains("--force"),
        "{}",
        describe("own output, no --force", &o)
    );
    assert_eq!(generate_default(&["--force"]).code, Some(0));
    // An own output that has gained a user's file is not replaced, even with --force.
    std::fs::write(rec.join("notes.txt"), "x\n").unwrap();
    let o = generate_default(&["--force"]);
    assert_refused(
        "own output with notes",
        &o,
        "notes.txt",
        &tmp.path().join("none"),
    );
    assert!(rec.join("notes.txt").is_file());
}

/// Class 5: a report set is replaced whole or not at all, with no temporary left.
#[test]
fn a_failing_analyze_replaces_no_report() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = dataset(tmp.path(), "ds");
    let o = run_limited(
        &["analyze", dir.to_str().unwrap(), "-q"],
        tmp.path(),
        Stdout::Piped,
    );
    assert!(matches!(o.code, Some(0 | 1)), "{}", describe("analyze", &o));
    // Make the old reports recognisable, and report.html a directory (it replaced
    // report.json and report.md, kept the old report.html and left temporaries).
    for name in ["report.json", "report.md"] {
        std::fs::write(dir.join(name), "old\n").unwrap();
    }
    std::fs::remove_file(dir.join("report.html")).unwrap();
    std::fs::create_dir(dir.join("report.html")).unwrap();
    let figures_before = listing(&dir.join("figures"));
    analyze_refused(
        "report.html is a directory",
        &dir,
        "report.html",
        tmp.path(),
    );
    for name in ["report.json", "report.md"] {
        assert_eq!(
            std::fs::read_to_string(dir.join(name)).unwrap(),
            "old\n",
            "{name}"
        );
    }
    assert_eq!(listing(&dir.join("figures")), figures_before);
    // Once report.html can be written, the set is; a killed writer's temporary goes.
    std::fs::remove_dir(dir.join("report.html")).unwrap();
    let stale = dir.join(".report.json.tmp-4000000");
    std::fs::write(&stale, "half").unwrap();
    let o = run_limited(
        &["analyze", dir.to_str().unwrap(), "-q"],
        tmp.path(),
        Stdout::Piped,
    );
    assert!(
        matches!(o.code, Some(0 | 1)),
        "{}",
        describe("analyze again", &o)
    );
    assert!(dir.join("report.html").is_file());
    assert_ne!(
        std::fs::read_to_string(dir.join("report.json")).unwrap(),
        "old\n"
    );
    assert!(!stale.exists(), "a dead writer's temporary stayed");
}

/// Class 5: `kill -9` during `run` leaves a staging directory that holds a complete
/// dataset; nothing reads it as one, and the next write removes it.
#[test]
fn a_killed_run_leaves_no_staging_directory_read_as_a_dataset() {
    let tmp = tempfile::tempdir().unwrap();
    // Long enough that the analysis after the manifest takes a moment.
    let s = write(
        tmp.path(),
        "long.toml",
        &holds(&["4000.0"], "500.0", "noise_std_mg = 1.0\n"),
    );
    let out = tmp.path().join("d");
    let mut child = Command::new(env!("CARGO_BIN_EXE_imubench"))
        .args(["run", &s, "-q", "--out", out.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let staged = tmp.path().join(format!(".d.tmp-{}", child.id()));
    let start = Instant::now();
    // The manifest is written last, once the dataset is complete: then the run analyses.
    while !staged.join("manifest.json").exists() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "run ended before the kill"
        );
        assert!(start.elapsed() < TIME_LIMIT, "no manifest in time");
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!out.exists(), "the destination appeared");
    assert!(staged.join("accel.csv").is_file());
    let o = run_limited(
        &["analyze", staged.to_str().unwrap(), "-q"],
        tmp.path(),
        Stdout::Piped,
    );
    assert_refused(
        "analyze the staging directory",
        &o,
        ".imubench-staging",
        &tmp.path().join("none"),
    );
    let o = run_limited(
        &[
            "score",
            staged.to_str().unwrap(),
            &write(tmp.path(), "e.json", "{}"),
        ],
        tmp.path(),
        Stdout::Piped,
    );
    assert_refused(
        "score the staging directory",
        &o,
        ".imubench-staging",
        &tmp.path().join("none"),
    );
    // The next write to the same place removes the dead writer's staging directory.
    generate_cli("thesis-n97-accel", &out, &[], tmp.path());
    assert!(!staged.exists(), "stale staging directory left");
}

/// Class 5: a sweep's destination is checked before any unit runs.
#[test]
fn a_sweep_destination_is_checked_before_the_work() {
    let tmp = tempfile::tempdir().unwrap();
    // Many units of a long hold: minutes if they ran.
    let s = write(
        tmp.path(),
        "sweep.toml",
        &small_sweep().replace("trials = 2", "trials = 500"),
    );
    for (dest, says) in [
        ("/", "file-system root"),
        ("/proc/imubench-sweep", "cannot be written"),
    ] {
        let start = Instant::now();
        let o = run_limited(
            &["sweep", &s, "-q", "--force", "--out", dest],
            tmp.path(),
            Stdout::Piped,
        );
        assert_refused(
            &format!("sweep --out {dest}"),
            &o,
            dest,
            &tmp.path().join("none"),
        );
        assert!(o.stderr.contains(says), "{}", describe(dest, &o));
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "{dest}: work ran first"
        );
    }
    // A directory of foreign files, even with --force.
    let foreign = tmp.path().join("mine");
    std::fs::create_dir(&foreign).unwrap();
    std::fs::write(foreign.join("thesis.tex"), "x").unwrap();
    let o = run_limited(
        &[
            "sweep",
            &s,
            "-q",
            "--force",
            "--out",
            foreign.to_str().unwrap(),
        ],
        tmp.path(),
        Stdout::Piped,
    );
    assert_refused(
        "sweep over foreign files",
        &o,
        "thesis.tex",
        &tmp.path().join("none"),
    );
    assert!(foreign.join("thesis.tex").is_file());
}
