//! The bad-input catalogue: malformed scenarios and datasets, each with the error it must
//! give. Every case: exit code 2, a message naming the file and the field (scenarios) or
//! the 1-based line (CSV), no panic, and no output (no dataset directory, no report).

use crate::common::*;
use std::path::Path;

/// A broken scenario: the iPhone preset with `from` replaced by `to` (first occurrence);
/// `line` is the text of the line the message must name (by default the last line of
/// `to`); `None` where no single line is to blame.
struct BadScenario {
    what: &'static str,
    from: &'static str,
    to: &'static str,
    needles: &'static [&'static str],
    line: Option<&'static str>,
}

const fn bad(
    what: &'static str,
    from: &'static str,
    to: &'static str,
    needles: &'static [&'static str],
) -> BadScenario {
    let mut last = to;
    // The last line of `to`, in a const fn.
    let bytes = to.as_bytes();
    let mut i = bytes.len();
    while i > 0 {
        i -= 1;
        if bytes[i] == b'\n' {
            last = to.split_at(i + 1).1;
            break;
        }
    }
    BadScenario {
        what,
        from,
        to,
        needles,
        line: Some(last),
    }
}

const BAD_SCENARIOS: &[BadScenario] = &[
    bad(
        "unknown key",
        "bits = 12",
        "bits = 12\nbitz = 3",
        &["unknown field", "bitz"],
    ),
    BadScenario {
        what: "unknown table",
        from: "[accelerometer]",
        to: "[gyro]\nx = 1\n[accelerometer]",
        needles: &["unknown field", "gyro"],
        line: Some("[gyro]"),
    },
    bad(
        "bits = 0",
        "bits = 12",
        "bits = 0",
        &["accelerometer.bits", "2..=32"],
    ),
    bad(
        "bits = 33",
        "bits = 12",
        "bits = 33",
        &["accelerometer.bits", "2..=32"],
    ),
    bad(
        "bits as text",
        "bits = 12",
        "bits = \"twelve\"",
        &["invalid type", "twelve"],
    ),
    bad(
        "bits as float",
        "bits = 12",
        "bits = 12.5",
        &["invalid type"],
    ),
    bad(
        "negative range",
        "range_g = 2.0",
        "range_g = -2.0",
        &["accelerometer.range_g", "> 0"],
    ),
    bad(
        "zero range",
        "range_g = 2.0",
        "range_g = 0.0",
        &["accelerometer.range_g", "> 0"],
    ),
    bad(
        "NaN rate",
        "rate_hz = 56.0",
        "rate_hz = nan",
        &["accelerometer.rate_hz", "finite"],
    ),
    bad(
        "infinite rate",
        "rate_hz = 56.0",
        "rate_hz = inf",
        &["accelerometer.rate_hz", "finite"],
    ),
    bad(
        "zero rate",
        "rate_hz = 56.0",
        "rate_hz = 0.0",
        &["accelerometer.rate_hz", "> 0"],
    ),
    bad(
        "absurd rate",
        "rate_hz = 56.0",
        "rate_hz = 1e9",
        &["accelerometer.rate_hz", "1e6"],
    ),
    bad(
        "window outside the hold",
        "acquire_s = [1.0, 2.0]",
        "acquire_s = [1.0, 3.5]",
        &["arm.acquire_s", "<= 3"],
    ),
    bad(
        "reversed window",
        "acquire_s = [1.0, 2.0]",
        "acquire_s = [2.0, 1.0]",
        &["arm.acquire_s", "start < end"],
    ),
    bad(
        "window of three values",
        "acquire_s = [1.0, 2.0]",
        "acquire_s = [1.0, 2.0, 3.0]",
        &["arm.acquire_s", "3 values"],
    ),
    bad(
        "negative hold",
        "hold_s = 3.0",
        "hold_s = -3.0",
        &["arm.hold_s", "> 0"],
    ),
    bad(
        "empty grid",
        "theta_deg = { from = -170, to = 170, count = 35 }",
        "theta_deg = []",
        &["arm.theta_deg", "empty"],
    ),
    bad(
        "grid of count 0",
        "phi_deg = { from = -80, to = 80, count = 17 }",
        "phi_deg = { from = -80, to = 80, count = 0 }",
        &["arm.phi_deg.count", "1..=100000"],
    ),
    bad(
        "elevation past the pole",
        "phi_deg = { from = -80, to = 80, count = 17 }",
        "phi_deg = [95.0]",
        &["arm.phi_deg", "-90..=90"],
    ),
    bad(
        "duplicate table",
        "[accelerometer]",
        "[accelerometer]\n[accelerometer]",
        &["duplicate", "accelerometer"],
    ),
    bad(
        "unknown protocol",
        "protocol = \"static_grid\"",
        "protocol = \"zigzag\"",
        &["unknown variant", "zigzag", "static_grid"],
    ),
    bad(
        "key of another protocol",
        "hold_s = 3.0",
        "hold_s = 3.0\nrates_dps = [10.0]",
        &["arm.rates_dps", "not used"],
    ),
    bad(
        "negative seed",
        "seed = 2012",
        "seed = -1",
        &["invalid value", "-1", "expected u64"],
    ),
    bad(
        "name with a slash",
        "name = \"thesis-iphone4-accel\"",
        "name = \"a/b\"",
        &["scenario.name", "directory"],
    ),
    bad(
        "two noise values",
        "noise_std_mg = [0.28, 0.41, 0.16]",
        "noise_std_mg = [0.28, 0.41]",
        &["accelerometer.noise_std_mg", "2 values"],
    ),
    bad(
        "negative noise",
        "noise_std_mg = [0.28, 0.41, 0.16]",
        "noise_std_mg = [0.28, -0.41, 0.16]",
        &["accelerometer.noise_std_mg.1", ">= 0"],
    ),
    bad(
        "noise as std and density",
        "noise_std_mg = [0.28, 0.41, 0.16]",
        "noise_std_mg = 0.3\nnoise_density_ug_rthz = 50.0",
        &["noise_density_ug_rthz", "not both"],
    ),
    bad(
        "absurd scale",
        "rounding = \"nearest\"",
        "rounding = \"nearest\"\nscale_ppm = 2e6",
        &["accelerometer.scale_ppm.0", "500000"],
    ),
    bad(
        "unknown rounding",
        "rounding = \"nearest\"",
        "rounding = \"up\"",
        &["unknown variant", "up", "truncate"],
    ),
    // A trailing comment swallows the rest of the preset's own line.
    bad(
        "bias beyond the range",
        "bias_mg = [",
        "bias_mg = [0.0, 2500.0, 0.0] #",
        &["accelerometer.bias_mg.1", "full-scale"],
    ),
    bad(
        "bias-field degree 9",
        "bias_field.degree = 3",
        "bias_field.degree = 9",
        &["accelerometer.bias_field.degree", "2..=8"],
    ),
    bad(
        "non-orthogonality of 45 deg",
        "rounding = \"nearest\"",
        "rounding = \"nearest\"\nnonorthogonality_deg = [45.0, 0.0, 0.0]",
        &["accelerometer.nonorthogonality_deg.0", "-30..=30"],
    ),
    bad(
        "jitter of a whole period",
        "rounding = \"nearest\"",
        "rounding = \"nearest\"\ntime_jitter_ns = 2e7",
        &["accelerometer.time_jitter_ns", "tenth"],
    ),
    bad(
        "settling of negative decay",
        "decay_s = 0.15",
        "decay_s = -0.15",
        &["arm.settling.decay_s", "> 0"],
    ),
    BadScenario {
        what: "TOML syntax error",
        from: "bits = 12",
        to: "bits = [12",
        needles: &["TOML parse error at line 3"],
        line: None,
    },
    BadScenario {
        what: "no sensor",
        from: "[accelerometer]",
        to: "[output]\n[unused_accelerometer]",
        needles: &["unknown field"],
        line: None,
    },
];

fn run_generate(scenario: &Path, out: &Path, cwd: &Path) -> (i32, String, String) {
    imubench(
        &[
            "generate",
            scenario.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        cwd,
    )
}

fn assert_clean_failure(what: &str, code: i32, stdout: &str, stderr: &str, out: &Path) {
    assert_eq!(code, 2, "{what}: exit code, stderr: {stderr}");
    assert!(stdout.is_empty(), "{what}: printed {stdout}");
    assert!(!stderr.contains("panicked"), "{what}: {stderr}");
    assert!(!out.exists(), "{what}: output written");
    let parent = out.parent().unwrap();
    let leftovers: Vec<_> = std::fs::read_dir(parent)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".out") || n == "runs")
        .collect();
    assert!(leftovers.is_empty(), "{what}: left {leftovers:?}");
}

#[test]
fn malformed_scenarios() {
    let tmp = tempfile::tempdir().unwrap();
    let good = preset("thesis-iphone4-accel");
    assert!(BAD_SCENARIOS.len() >= 30);
    for case in BAD_SCENARIOS {
        assert!(
            good.contains(case.from),
            "{}: preset no longer contains {}",
            case.what,
            case.from
        );
        let text = good.replacen(case.from, case.to, 1);
        let path = tmp.path().join("bad.toml");
        std::fs::write(&path, &text).unwrap();
        let out = tmp.path().join("out");
        let (code, stdout, stderr) = run_generate(&path, &out, tmp.path());
        assert_clean_failure(case.what, code, &stdout, &stderr, &out);
        assert!(
            stderr.contains("bad.toml"),
            "{}: no file name in {stderr}",
            case.what
        );
        for n in case.needles {
            assert!(stderr.contains(n), "{}: {n:?} not in {stderr}", case.what);
        }
        if let Some(last) = case.line {
            let lines: Vec<&str> = text.lines().collect();
            let line = lines.iter().rposition(|l| l.contains(last)).unwrap() + 1;
            assert!(
                stderr.contains(&format!(":{line}:")) || stderr.contains(&format!("line {line}")),
                "{}: line {line} not named in {stderr}",
                case.what
            );
        }
    }
}

#[test]
fn scenario_files_that_are_not_text_or_not_there() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let path = tmp.path().join("latin1.toml");
    std::fs::write(&path, b"[scenario]\nname = \"caf\xe9\"\n").unwrap();
    let (code, stdout, stderr) = run_generate(&path, &out, tmp.path());
    assert_clean_failure("non-UTF-8 scenario", code, &stdout, &stderr, &out);
    assert!(
        stderr.contains("latin1.toml") && stderr.contains("UTF-8"),
        "{stderr}"
    );
    let (code, stdout, stderr) = run_generate(&tmp.path().join("missing.toml"), &out, tmp.path());
    assert_clean_failure("missing scenario", code, &stdout, &stderr, &out);
    assert!(stderr.contains("missing.toml"), "{stderr}");
    // A directory is not a scenario file; one named like a preset does not shadow it.
    let dir = tmp.path().join("somedir");
    std::fs::create_dir(&dir).unwrap();
    let (code, stdout, stderr) = run_generate(&dir, &out, tmp.path());
    assert_clean_failure("a directory", code, &stdout, &stderr, &out);
    assert!(stderr.contains("is a directory"), "{stderr}");
    std::fs::create_dir(tmp.path().join("thesis-n97-accel")).unwrap();
    let (code, _, stderr) = run_generate(Path::new("thesis-n97-accel"), &out, tmp.path());
    assert_eq!(code, 0, "{stderr}");
    std::fs::remove_dir_all(&out).unwrap();
    // Absurd sizes: a 100000 x 100000 grid is refused before anything is built.
    let big = preset("thesis-iphone4-accel")
        .replace("count = 17", "count = 100000")
        .replace("count = 35", "count = 100000");
    let path = tmp.path().join("big.toml");
    std::fs::write(&path, big).unwrap();
    let (code, stdout, stderr) = run_generate(&path, &out, tmp.path());
    assert_clean_failure("absurd size", code, &stdout, &stderr, &out);
    assert!(
        stderr.contains("10000000000 poses") && stderr.contains("big.toml"),
        "{stderr}"
    );
}

/// A dataset broken by `edit` (applied to a good N97 dataset's files); `needles` must be in the message.
struct BadDataset {
    what: &'static str,
    edit: fn(&Path),
    needles: &'static [&'static str],
}

fn edit_csv_line(dir: &Path, line: usize, f: impl Fn(&str) -> String) {
    let p = dir.join("accel.csv");
    let text = std::fs::read_to_string(&p).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    lines[line - 1] = f(&lines[line - 1]);
    std::fs::write(&p, lines.join("\n") + "\n").unwrap();
}

fn set_field(dir: &Path, line: usize, column: usize, value: &str) {
    edit_csv_line(dir, line, |l| {
        let mut f: Vec<&str> = l.split(',').collect();
        f[column] = value;
        f.join(",")
    });
}

fn edit_manifest(dir: &Path, f: impl Fn(&mut serde_json::Value)) {
    let mut m = read_manifest(dir);
    f(&mut m);
    std::fs::write(
        dir.join("manifest.json"),
        serde_json::to_string_pretty(&m).unwrap(),
    )
    .unwrap();
}

const BAD_DATASETS: &[BadDataset] = &[
    BadDataset {
        what: "wrong header",
        edit: |d| edit_csv_line(d, 1, |h| h.replace("meas_x", "m_x")),
        needles: &["accel.csv:1:", "header"],
    },
    BadDataset {
        what: "time not increasing",
        edit: |d| set_field(d, 8, 0, "0"),
        needles: &["accel.csv:8:", "does not increase"],
    },
    BadDataset {
        what: "pose changes inside a segment",
        edit: |d| set_field(d, 5, 4, "123.0"),
        needles: &["accel.csv:5:", "pose"],
    },
    BadDataset {
        what: "segment decreasing",
        edit: |d| set_field(d, 40, 1, "0"),
        needles: &["accel.csv:40:", "must not decrease"],
    },
    BadDataset {
        what: "used is 2",
        edit: |d| set_field(d, 12, 6, "2"),
        needles: &["accel.csv:12:", "column used"],
    },
    BadDataset {
        what: "NaN in a value",
        edit: |d| set_field(d, 6, 10, "NaN"),
        needles: &["accel.csv:6:", "meas_x", "finite"],
    },
    BadDataset {
        what: "truncated row",
        edit: |d| edit_csv_line(d, 10, |r| r[..r.len() / 2].to_string()),
        needles: &["accel.csv:10:", "fields"],
    },
    BadDataset {
        what: "truncated file",
        edit: |d| {
            let p = d.join("accel.csv");
            let text = std::fs::read_to_string(&p).unwrap();
            std::fs::write(&p, &text[..text.len() - 30]).unwrap();
        },
        needles: &["accel.csv:", "fields"],
    },
    BadDataset {
        what: "empty file",
        edit: |d| std::fs::write(d.join("accel.csv"), "").unwrap(),
        needles: &["accel.csv:1:", "empty"],
    },
    BadDataset {
        what: "non-UTF-8 row",
        edit: |d| {
            let p = d.join("accel.csv");
            let mut bytes = std::fs::read(&p).unwrap();
            let pos = bytes
                .iter()
                .enumerate()
                .filter(|(_, b)| **b == b'\n')
                .nth(3)
                .unwrap()
                .0
                + 1;
            bytes[pos] = 0xff;
            std::fs::write(&p, bytes).unwrap();
        },
        needles: &["accel.csv:5:", "UTF-8"],
    },
    BadDataset {
        what: "missing manifest",
        edit: |d| std::fs::remove_file(d.join("manifest.json")).unwrap(),
        needles: &["manifest.json", "cannot read"],
    },
    BadDataset {
        what: "manifest not JSON",
        edit: |d| std::fs::write(d.join("manifest.json"), "{ \"format_version\": ").unwrap(),
        needles: &["manifest.json", "not a valid manifest"],
    },
    BadDataset {
        what: "manifest field of the wrong type",
        edit: |d| edit_manifest(d, |m| m["format_version"] = "one".into()),
        needles: &["manifest.json", "format_version"],
    },
    BadDataset {
        what: "manifest naming a missing file",
        edit: |d| edit_manifest(d, |m| m["files"]["accelerometer"] = "nothere.csv".into()),
        needles: &["nothere.csv", "cannot open"],
    },
    BadDataset {
        what: "manifest naming a file outside",
        edit: |d| edit_manifest(d, |m| m["files"]["accelerometer"] = "../x.csv".into()),
        needles: &["manifest.json", "inside the dataset"],
    },
    BadDataset {
        what: "manifest with an unknown sensor",
        edit: |d| edit_manifest(d, |m| m["files"]["magnetometer"] = "mag.csv".into()),
        needles: &["manifest.json", "magnetometer"],
    },
    BadDataset {
        what: "manifest scenario out of range",
        edit: |d| edit_manifest(d, |m| m["scenario"]["arm"]["hold_s"] = (-1.0).into()),
        needles: &["manifest.json", "scenario.arm.hold_s", "> 0"],
    },
    BadDataset {
        what: "manifest scenario with an unknown protocol",
        edit: |d| edit_manifest(d, |m| m["scenario"]["arm"]["protocol"] = "zigzag".into()),
        needles: &["manifest.json", "scenario.arm.protocol", "zigzag"],
    },
    BadDataset {
        what: "truth misalignment not a unit quaternion",
        edit: |d| {
            edit_manifest(d, |m| {
                m["truth"]["accelerometer"]["misalignment_quat"] =
                    serde_json::json!([1.0, 0.1, 0.0, 0.0])
            })
        },
        needles: &[
            "manifest.json",
            "truth.accelerometer.misalignment_quat",
            "unit quaternion",
        ],
    },
    BadDataset {
        what: "truth lsb of zero",
        edit: |d| edit_manifest(d, |m| m["truth"]["accelerometer"]["lsb"] = 0.0.into()),
        needles: &["manifest.json", "truth.accelerometer.lsb", "must be > 0"],
    },
    BadDataset {
        what: "truth rate of zero",
        edit: |d| edit_manifest(d, |m| m["truth"]["accelerometer"]["rate_hz"] = 0.0.into()),
        needles: &[
            "manifest.json",
            "truth.accelerometer.rate_hz",
            "must be > 0",
        ],
    },
    BadDataset {
        what: "truth negative noise std",
        edit: |d| {
            edit_manifest(d, |m| {
                m["truth"]["accelerometer"]["noise_std"] = serde_json::json!([0.001, -0.001, 0.0])
            })
        },
        needles: &["manifest.json", "truth.accelerometer.noise_std.1", ">= 0"],
    },
    BadDataset {
        what: "truth negative bias instability std",
        edit: |d| {
            edit_manifest(d, |m| {
                m["truth"]["accelerometer"]["bias_instability"]["std"] =
                    serde_json::json!([0.0, 0.0, -1.0])
            })
        },
        needles: &[
            "manifest.json",
            "truth.accelerometer.bias_instability.std.2",
            ">= 0",
        ],
    },
    BadDataset {
        what: "truth bias field with too few coefficients",
        edit: |d| {
            edit_manifest(d, |m| {
                m["truth"]["accelerometer"]["bias_field"] = serde_json::json!({
                    "degree": 2,
                    "coefficients": [[0.0, 0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0, 0.0], [0.0]]
                })
            })
        },
        needles: &[
            "manifest.json",
            "truth.accelerometer.bias_field.coefficients.2",
            "needs 5",
        ],
    },
    BadDataset {
        what: "truth bias field degree out of range",
        edit: |d| {
            edit_manifest(d, |m| {
                m["truth"]["accelerometer"]["bias_field"]["degree"] = 9.into()
            })
        },
        needles: &[
            "manifest.json",
            "truth.accelerometer.bias_field.degree",
            "2..=8",
        ],
    },
    BadDataset {
        what: "truth unknown rounding",
        edit: |d| edit_manifest(d, |m| m["truth"]["accelerometer"]["rounding"] = "up".into()),
        needles: &[
            "manifest.json",
            "truth.accelerometer.rounding",
            "unknown variant",
        ],
    },
    BadDataset {
        what: "truth unit of the other sensor",
        edit: |d| edit_manifest(d, |m| m["truth"]["accelerometer"]["unit"] = "deg/s".into()),
        needles: &["manifest.json", "truth.accelerometer.unit", "deg/s"],
    },
    BadDataset {
        what: "manifest without a scenario",
        edit: |d| edit_manifest(d, |m| m["scenario"] = serde_json::Value::Null),
        needles: &["manifest.json", "scenario"],
    },
];

#[test]
fn malformed_datasets() {
    let tmp = tempfile::tempdir().unwrap();
    let good = tmp.path().join("good");
    generate_cli("thesis-n97-accel", &good, &[], tmp.path());
    let mut cases = 0;
    for case in BAD_DATASETS {
        let dir = tmp.path().join(case.what.replace(' ', "_"));
        std::fs::create_dir(&dir).unwrap();
        for f in ["manifest.json", "accel.csv"] {
            std::fs::copy(good.join(f), dir.join(f)).unwrap();
        }
        (case.edit)(&dir);
        let (code, stdout, stderr) = imubench(&["analyze", dir.to_str().unwrap()], tmp.path());
        assert_eq!(code, 2, "{}: {stderr}", case.what);
        assert!(
            stdout.is_empty() && !stderr.contains("panicked"),
            "{}: {stdout} {stderr}",
            case.what
        );
        for n in case.needles {
            assert!(stderr.contains(n), "{}: {n:?} not in {stderr}", case.what);
        }
        assert!(
            !dir.join("report.json").exists(),
            "{}: a report was written",
            case.what
        );
        cases += 1;
    }
    // Text in every numeric column, each named with its line.
    let header: Vec<String> = imubench::dataset::csv::HEADER
        .split(',')
        .map(String::from)
        .collect();
    for (column, name) in header.iter().enumerate() {
        let dir = tmp.path().join(format!("text_in_{name}"));
        std::fs::create_dir(&dir).unwrap();
        for f in ["manifest.json", "accel.csv"] {
            std::fs::copy(good.join(f), dir.join(f)).unwrap();
        }
        set_field(&dir, 7, column, "x1");
        let (code, _, stderr) = imubench(&["analyze", dir.to_str().unwrap()], tmp.path());
        assert_eq!(code, 2, "{name}: {stderr}");
        assert!(
            stderr.contains("accel.csv:7:") && stderr.contains(name.as_str()),
            "{name}: {stderr}"
        );
        cases += 1;
    }
    assert!(cases >= 30, "{cases} dataset cases");
    // The control: the untouched copy analyses fine (the edits above are what fails).
    let (code, _, stderr) = imubench(&["analyze", good.to_str().unwrap(), "--quiet"], tmp.path());
    assert_eq!(code, 0, "{stderr}");
}
