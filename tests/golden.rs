//! Value stability ("did the numbers change"), not correctness: the SHA-256 of every file
//! of a small dataset with every error term on, and of its report, pinned. A change that
//! alters them must be deliberate: bump the dataset `format_version` (src/dataset/
//! manifest.rs) and update the hashes here in the same commit.

use crate::common::*;
use sha2::{Digest, Sha256};

const PINNED: &[(&str, &str)] = &[
    (
        "accel.csv",
        "3fd6212c99d311856337e6774479f2629cc04c1f8701dce06533b9eb8814e753",
    ),
    (
        "gyro.csv",
        "063ae7138ecb7ba0ca88cdb20190caa84f063aac91ee8cae6df38bc2bd634068",
    ),
    (
        "manifest.json",
        "4bda5ac37927b167d79ccd5a46efb7992711df082856788982789976ebae4a23",
    ),
    (
        "report.json",
        "77c9f42d0abf709028e93bc085ae83d9a89bcbe53eabd763fd7c9b45c53de555",
    ),
];

#[test]
fn golden_dataset_and_report_bytes_are_pinned() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("g");
    let (code, _, stderr) = imubench(
        &[
            "run",
            &format!("{}/scenarios/golden-small.toml", env!("CARGO_MANIFEST_DIR")),
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ],
        tmp.path(),
    );
    assert!(code == 0 || code == 1, "{stderr}");
    let mut got = Vec::new();
    for (file, _) in PINNED {
        let bytes = std::fs::read(out.join(file)).unwrap();
        let hex: String = Sha256::digest(&bytes)
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect();
        got.push((*file, hex));
    }
    for ((file, want), (_, have)) in PINNED.iter().zip(&got) {
        assert_eq!(have, want, "{file} changed; all hashes now: {got:?}");
    }
}
