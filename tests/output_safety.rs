//! Output safety: a killed `generate` leaves nothing that `analyze` accepts, and the next
//! run cleans up after it.

use crate::common::*;

#[test]
fn kill_9_during_generate_leaves_no_dataset_that_analyze_accepts() {
    let tmp = tempfile::tempdir().unwrap();
    // One long hold: about 2 million rows, seconds of writing.
    let text = holds_scenario(&[(10.0, 0.0, 20.0)], 16, "noise_std_mg = 1.0")
        .replace("duration_s = 1.0", "duration_s = 10000.0")
        .replace("rate_hz = 50.0", "rate_hz = 200.0");
    let scenario = tmp.path().join("long.toml");
    std::fs::write(&scenario, text).unwrap();
    let out = tmp.path().join("d");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_imubench"))
        .args([
            "generate",
            scenario.to_str().unwrap(),
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ])
        .spawn()
        .unwrap();
    // Wait until the staging directory holds some data, then kill without warning.
    let staged = tmp.path().join(format!(".d.tmp-{}", child.id()));
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    loop {
        let size = std::fs::metadata(staged.join("accel.csv"))
            .map(|m| m.len())
            .unwrap_or(0);
        if size > 1_000_000 {
            break;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "generate wrote nothing in 60 s"
        );
        if child.try_wait().unwrap().is_some() {
            panic!("generate finished before it could be killed; make the scenario longer");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();
    assert!(!out.exists(), "the destination appeared");
    for dir in [&out, &staged] {
        let (code, _, stderr) = imubench(&["analyze", dir.to_str().unwrap()], tmp.path());
        assert_eq!(code, 2, "analyze accepted {}: {stderr}", dir.display());
    }
    // The next run to the same place removes the dead writer's staging directory.
    generate_cli("thesis-n97-accel", &out, &[], tmp.path());
    assert!(!staged.exists(), "stale staging directory left");
    assert!(out.join("manifest.json").is_file());
}
