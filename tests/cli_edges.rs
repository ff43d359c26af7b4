//! Edges of the command line: failed writes to stdout/stderr, interrupts, odd scenario
//! paths and names, long topics, another kind of output: each test runs the binary and
//! checks the exit code and message.

use crate::common::dev_full_present;
use std::path::Path;
use std::process::{Command, Stdio};

/// Runs the binary in `cwd` with stdout and/or stderr sent to `/dev/full` (every write
/// fails with ENOSPC); returns (exit code, stderr where it was captured).
fn run_into_full(args: &[&str], cwd: &Path, stdout_full: bool, stderr_full: bool) -> (i32, String) {
    let full = || {
        Stdio::from(
            std::fs::OpenOptions::new()
                .write(true)
                .open("/dev/full")
                .expect("/dev/full opens"),
        )
    };
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_imubench"));
    cmd.args(args).current_dir(cwd);
    cmd.stdout(if stdout_full { full() } else { Stdio::null() });
    cmd.stderr(if stderr_full { full() } else { Stdio::piped() });
    let out = cmd.output().expect("binary runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Runs the binary in `cwd` with its stdout a pipe closed before it writes (`| head -0`);
/// returns (exit code, stderr).
fn run_into_closed_pipe(args: &[&str], cwd: &Path) -> (Option<i32>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_imubench"))
        .args(args)
        .current_dir(cwd)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_failed_write_to_stdout_or_stderr_is_exit_2_not_a_panic() {
    if !dev_full_present("a_failed_write_to_stdout_or_stderr_is_exit_2_not_a_panic") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    // stdout full: exit 2 and the reason on stderr, no panic message.
    let (code, err) = run_into_full(&["scenarios"], dir.path(), true, false);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("cannot write to stdout"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    // stderr full on a bad-input error: still exit 2, not 101.
    let (code, _) = run_into_full(
        &["selftest", "whatif-bits", "--trials", "0"],
        dir.path(),
        false,
        true,
    );
    assert_eq!(code, 2);
    // Both full, on a command that writes a dataset and prints after it.
    let out = dir.path().join("g");
    let (code, _) = run_into_full(
        &[
            "generate",
            "static-6h",
            "--set",
            "arm.segments.0.duration_s=2",
            "--out",
            out.to_str().unwrap(),
        ],
        dir.path(),
        true,
        true,
    );
    assert_eq!(code, 2);
    assert!(!out.exists(), "a failed stdout leaves no dataset");
    // A closed pipe still ends quietly with exit 0 (the reader asked for no more).
    let (code, err) = run_into_closed_pipe(&["scenarios"], dir.path());
    assert_eq!(code, Some(0), "{err}");
}

/// Runs the binary in `cwd`; returns (exit code, stdout, stderr).
fn run(args: &[&str], cwd: &Path) -> (i32, String, String) {
    crate::common::imubench(args, cwd)
}

#[test]
fn a_scenario_argument_that_exists_but_is_no_regular_file_is_named_as_such() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("fifo.toml");
    let made = Command::new("mkfifo").arg(&fifo).status();
    let mut cases = vec![("/dev/zero".to_string(), "a character device")];
    if made.is_ok_and(|s| s.success()) {
        cases.push((fifo.to_str().unwrap().to_string(), "a FIFO (named pipe)"));
    }
    cases.push((dir.path().to_str().unwrap().to_string(), "a directory"));
    for (arg, kind) in &cases {
        for cmd in ["generate", "run", "sweep", "selftest"] {
            let (code, _, err) = run(&[cmd, arg, "--quiet"], dir.path());
            assert_eq!(code, 2, "{cmd} {arg}: {err}");
            assert!(
                err.contains(&format!("is {kind}, not a regular file")),
                "{cmd} {arg}: {err}"
            );
            assert!(!err.contains("no such file"), "{cmd} {arg}: {err}");
        }
    }
    // A path that does not exist still says so.
    let (code, _, err) = run(&["generate", "absent.toml"], dir.path());
    assert_eq!(code, 2);
    assert!(err.contains("no such file"), "{err}");
}

#[test]
fn a_scenario_named_dot_or_dot_dot_is_refused_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    for name in [".", ".."] {
        let set = format!("scenario.name=\"{name}\"");
        for cmd in ["generate", "selftest", "sweep"] {
            let (code, _, err) = run(&[cmd, "whatif-bits", "--quiet", "--set", &set], dir.path());
            assert_eq!(code, 2, "{cmd} {name}: {err}");
            assert!(err.contains("scenario.name"), "{cmd} {name}: {err}");
        }
    }
    assert!(!dir.path().join("runs").exists(), "nothing was written");
    // A name with dots in it is still a name.
    let out = dir.path().join("ok");
    let (code, _, err) = run(
        &[
            "generate",
            "whatif-bits",
            "--quiet",
            "--set",
            "scenario.name=\"v1.2\"",
            "--out",
            out.to_str().unwrap(),
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
}

#[test]
fn selftest_over_its_sample_budget_says_it_simulates_in_memory() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, err) = run(
        &["selftest", "whatif-bits", "--quiet", "--max-samples", "0"],
        dir.path(),
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--max-samples"), "{err}");
    assert!(err.contains("in memory"), "{err}");
    assert!(!err.contains("write it"), "{err}");
}

#[test]
fn replacing_another_kind_of_imubench_output_is_refused_as_such() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let st = dir.path().join("st");
    let p = |d: &Path| d.to_str().unwrap().to_string();
    let (code, _, err) = run(
        &["generate", "whatif-bits", "--quiet", "--out", &p(&data)],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = run(
        &[
            "selftest",
            "whatif-bits",
            "--quiet",
            "--trials",
            "2",
            "--out",
            &p(&st),
        ],
        dir.path(),
    );
    assert!(code == 0 || code == 1, "{err}");
    let (code, _, err) = run(
        &[
            "selftest",
            "whatif-bits",
            "--quiet",
            "--trials",
            "2",
            "--out",
            &p(&data),
            "--force",
        ],
        dir.path(),
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("another kind of imubench output (a dataset)"),
        "{err}"
    );
    assert!(!err.contains("did not write"), "{err}");
    let (code, _, err) = run(
        &[
            "generate",
            "whatif-bits",
            "--quiet",
            "--out",
            &p(&st),
            "--force",
        ],
        dir.path(),
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("another kind of imubench output (a selftest)"),
        "{err}"
    );
    // Both were left as they were.
    assert!(data.join("manifest.json").is_file() && st.join("selftest.json").is_file());
    // A user's file in a directory imubench did not commit is still named as foreign.
    let mine = dir.path().join("mine");
    std::fs::create_dir(&mine).unwrap();
    std::fs::write(mine.join("manifest.json"), "{}").unwrap();
    let (code, _, err) = run(
        &[
            "selftest",
            "whatif-bits",
            "--quiet",
            "--trials",
            "2",
            "--out",
            &p(&mine),
            "--force",
        ],
        dir.path(),
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("imubench did not write (manifest.json)"),
        "{err}"
    );
}

#[test]
fn mcap_topic_and_frame_id_are_capped_and_follow_the_ros2_underscore_rule() {
    use imubench::dataset::mcap::{
        MAX_FRAME_ID_BYTES, MAX_TOPIC_BYTES, frame_id_problem, topic_problem,
    };
    // At the limit passes, one byte over fails.
    let at = format!("/{}", "a".repeat(MAX_TOPIC_BYTES - 1));
    assert_eq!(topic_problem(&at), None);
    assert!(topic_problem(&format!("{at}b")).is_some());
    assert_eq!(frame_id_problem(&"f".repeat(MAX_FRAME_ID_BYTES)), None);
    assert!(frame_id_problem(&"f".repeat(MAX_FRAME_ID_BYTES + 1)).is_some());
    assert_eq!(topic_problem("/a_b/c_"), None);
    assert!(topic_problem("/a__b").is_some());

    let dir = tempfile::tempdir().unwrap();
    let long_topic = format!("/{}", "a".repeat(100_000));
    let long_frame = "f".repeat(100_000);
    for (flag, value) in [
        ("--topic", long_topic.as_str()),
        ("--topic", "/a__b"),
        ("--frame-id", long_frame.as_str()),
    ] {
        let out = dir.path().join("g");
        let (code, _, err) = run(
            &[
                "generate",
                "static-6h",
                "--quiet",
                "--set",
                "arm.segments.0.duration_s=2",
                "--mcap",
                flag,
                value,
                "--out",
                out.to_str().unwrap(),
            ],
            dir.path(),
        );
        assert_eq!(code, 2, "{flag}: {err}");
        assert!(err.contains(flag), "{err}");
        // The long value is echoed cut short, not whole.
        assert!(err.len() < 400, "{} bytes of error", err.len());
        assert!(!out.exists());
    }
}

/// The staging directories (`.NAME.tmp-PID`) beside `dest`.
fn staging_dirs(dest: &Path) -> Vec<String> {
    let prefix = format!(".{}.", dest.file_name().unwrap().to_string_lossy());
    std::fs::read_dir(dest.parent().unwrap())
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(&prefix))
        .collect()
}

#[test]
fn an_interrupt_removes_the_staging_directory_and_exits_128_plus_the_signal() {
    for (signal, code) in [("INT", 130), ("TERM", 143)] {
        let dir = tempfile::tempdir().unwrap();
        let dest = dir.path().join("big");
        // Long enough that it is still writing when the signal comes: the whole 6 h
        // (8.64 M rows and the bag, several seconds; one hour took under 0.3 s once the
        // generator was pipelined, and finished before the signal on an idle machine).
        let mut child = Command::new(env!("CARGO_BIN_EXE_imubench"))
            .args([
                "generate",
                "static-6h",
                "--quiet",
                "--mcap",
                "--out",
                dest.to_str().unwrap(),
            ])
            .current_dir(dir.path())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let started = std::time::Instant::now();
        while staging_dirs(&dest).is_empty() {
            assert!(
                started.elapsed().as_secs() < 20,
                "no staging directory appeared"
            );
            assert!(
                child.try_wait().unwrap().is_none(),
                "finished before the signal"
            );
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        // Let it write into the staging directory a little.
        std::thread::sleep(std::time::Duration::from_millis(200));
        let sent = Command::new("kill")
            .args(["-s", signal, &child.id().to_string()])
            .status()
            .unwrap();
        assert!(sent.success());
        let out = child.wait_with_output().unwrap();
        assert_eq!(
            out.status.code(),
            Some(code),
            "SIG{signal}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(staging_dirs(&dest), Vec::<String>::new(), "SIG{signal}");
        assert!(
            !dest.exists(),
            "SIG{signal}: a partial output was committed"
        );
    }
}

#[test]
fn selftest_prints_percentages_and_confidences_short() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, err) = run(
        &["selftest", "whatif-bits", "--quiet", "--confidence=1e300"],
        dir.path(),
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--confidence 1e300"), "{err}");
    assert!(!err.contains("00000"), "{err}");
    for (trials, confidence) in [("5", "0.9973"), ("2", "1e-300")] {
        let out = dir.path().join(format!("st{trials}"));
        let (code, stdout, err) = run(
            &[
                "selftest",
                "whatif-bits",
                "--trials",
                trials,
                &format!("--confidence={confidence}"),
                "--out",
                out.to_str().unwrap(),
            ],
            dir.path(),
        );
        assert!(code == 0 || code == 1, "{err}");
        let md = std::fs::read_to_string(out.join("selftest.md")).unwrap();
        for text in [&md, &stdout] {
            assert!(!text.contains("00000"), "a row of zeros:\n{text}");
            assert!(!text.contains("100.0%"), "four digits at 100%:\n{text}");
            // No false alarm in 2 or 5 trials: the interval starts at exactly 0.
            assert!(!text.contains("e-1"), "a rounding residue shown:\n{text}");
        }
    }
}

/// The entries of `dir`, sorted (what a failed command must leave unchanged).
fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// The three commands that write a dataset and print about it: generate, run, import (a
/// small accelerometer table in `dir`, written here). Each writes to `dir/<name>`.
fn dataset_commands(dir: &Path) -> Vec<(&'static str, Vec<String>)> {
    let mut table = String::from("t_s,ax,ay,az\n");
    for k in 0..1000u32 {
        table.push_str(&format!("{:?},0.001,-0.002,1.0\n", f64::from(k) * 0.01));
    }
    std::fs::write(dir.join("table.csv"), table).unwrap();
    let v = |a: &[&str]| a.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    vec![
        (
            "generate",
            v(&[
                "generate",
                "static-6h",
                "--set",
                "arm.segments.0.duration_s=2",
                "--out",
                "generate",
            ]),
        ),
        ("run", v(&["run", "whatif-bits", "--out", "run"])),
        (
            "import",
            v(&[
                "import",
                "csv",
                "table.csv",
                "--accel",
                "ax,ay,az",
                "--accel-unit",
                "g",
                "--accel-convention",
                "gravity",
                "--time",
                "t_s",
                "--time-unit",
                "s",
                "--out",
                "import",
            ]),
        ),
    ]
}

#[test]
fn a_stdout_that_cannot_be_written_leaves_no_new_dataset_and_a_closed_pipe_keeps_it() {
    if !dev_full_present(
        "a_stdout_that_cannot_be_written_leaves_no_new_dataset_and_a_closed_pipe_keeps_it",
    ) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for (name, args) in dataset_commands(dir.path()) {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        // stdout full: exit 2 naming stdout and the destination, nothing new on disk (no
        // dataset, no staging sibling).
        let before = listing(dir.path());
        let (code, err) = run_into_full(&args, dir.path(), true, false);
        assert_eq!(code, 2, "{name}: {err}");
        assert!(err.contains("cannot write to stdout"), "{name}: {err}");
        assert!(
            err.contains(&format!("{name} not written")),
            "{name}: {err}"
        );
        assert!(!err.contains("panicked"), "{name}: {err}");
        assert_eq!(listing(dir.path()), before, "{name}: output left behind");
        // Power: the same command with a working stdout writes the dataset (so the absence
        // above is the failed write's doing).
        let (code, _, err) = run(&args, dir.path());
        assert_eq!(code, 0, "{name}: {err}");
        assert!(
            dir.path().join(name).join("manifest.json").is_file(),
            "{name}"
        );
        std::fs::remove_dir_all(dir.path().join(name)).unwrap();
        // A closed pipe (`| head -0`): the reader asked for no more; exit 0 and the whole
        // dataset, committed.
        let (code, err) = run_into_closed_pipe(&args, dir.path());
        assert_eq!(code, Some(0), "{name}: {err}");
        let d = dir.path().join(name);
        assert!(d.join("manifest.json").is_file(), "{name}: {err}");
        assert!(
            d.join(".imubench-output").is_file(),
            "{name}: not committed"
        );
        assert!(
            !d.join(".imubench-staging").exists(),
            "{name}: still staging"
        );
        std::fs::remove_dir_all(&d).unwrap();
    }
}

/// `analyze`, `sweep` and `selftest` print before they commit, as the dataset writers do:
/// a stdout that cannot be written (`> /dev/full`) leaves no report, no `sw1/`, no `st1/`
/// (exit 2 naming stdout and what was not written); a closed pipe (`| head -0`) still
/// commits with exit 0. A sweep keeps its hidden partial file, so a rerun resumes.
#[test]
fn analyze_sweep_and_selftest_print_before_they_commit() {
    if !dev_full_present("analyze_sweep_and_selftest_print_before_they_commit") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (code, _, err) = run(
        &["generate", "whatif-bits", "--out", "ds", "--quiet"],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let commands: [(&str, &[&str], &str); 3] = [
        ("ds/report.*", &["analyze", "ds"], "ds/report.json"),
        (
            "sw1",
            &[
                "sweep",
                "whatif-bits",
                "--vary",
                "accelerometer.bits=8,10",
                "--trials",
                "1",
                "--out",
                "sw1",
            ],
            "sw1/summary.json",
        ),
        (
            "st1",
            &["selftest", "whatif-bits", "--trials", "2", "--out", "st1"],
            "st1/selftest.json",
        ),
    ];
    for (name, args, written) in commands {
        let (code, err) = run_into_full(args, dir.path(), true, false);
        assert_eq!(code, 2, "{name}: {err}");
        assert!(err.contains("stdout"), "{name}: {err}");
        assert!(
            err.contains(&format!("{name} not written")),
            "{name}: {err}"
        );
        assert!(!err.contains("panicked"), "{name}: {err}");
        assert!(
            !dir.path().join(written).exists(),
            "{name}: output committed"
        );
        if name == "ds/report.*" {
            assert_eq!(
                listing(&dir.path().join("ds")).len(),
                3,
                "{name}: report left"
            );
        }
        // A closed pipe: exit 0 and the output committed (so the absence above is the
        // failed write's doing).
        let (code, err) = run_into_closed_pipe(args, dir.path());
        assert_eq!(code, Some(0), "{name}: {err}");
        assert!(dir.path().join(written).is_file(), "{name}: not committed");
    }
}

/// `nope/../u` names `u` once `nope` is made, but `u` looked absent while `nope` was
/// missing: a user's directory was replaced without `--force`. Refused, the notes kept.
#[test]
fn an_out_with_dot_dot_after_a_missing_folder_is_refused_and_the_directory_kept() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::create_dir(tmp.path().join("u")).unwrap();
    std::fs::write(tmp.path().join("u/notes.txt"), "lab book\n").unwrap();
    for force in [false, true] {
        let mut args = vec!["generate", "whatif-bits", "--out", "nope/../u", "--quiet"];
        if force {
            args.push("--force");
        }
        let (code, _, err) = run(&args, tmp.path());
        assert_eq!(code, 2, "{err}");
        assert!(
            err.contains("nope/../u") && err.contains("`..` after nope"),
            "{err}"
        );
        assert_eq!(
            std::fs::read_to_string(tmp.path().join("u/notes.txt")).unwrap(),
            "lab book\n"
        );
        assert!(!tmp.path().join("nope").exists());
    }
    // Power: the same directory named plainly is refused as existing, and a `..` after a
    // folder that exists is resolved as before.
    let (code, _, err) = run(
        &["generate", "whatif-bits", "--out", "u", "--quiet"],
        tmp.path(),
    );
    assert_eq!(code, 2, "{err}");
    std::fs::create_dir(tmp.path().join("there")).unwrap();
    let (code, _, err) = run(
        &[
            "generate",
            "whatif-bits",
            "--out",
            "there/../new",
            "--quiet",
        ],
        tmp.path(),
    );
    assert_eq!(code, 0, "{err}");
    assert!(tmp.path().join("new/manifest.json").exists());
}
