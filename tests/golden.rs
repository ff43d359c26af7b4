//! Value stability ("did the numbers change"), not correctness: the SHA-256 of every file
//! of a small dataset with every error term on, and of its report, pinned. A change that
//! alters them must be deliberate: bump the dataset `format_version` (src/dataset/
//! manifest.rs) and update the hashes here in the same commit.

use crate::common::*;
use sha2::{Digest, Sha256};

const PINNED: &[(&str, &str)] = &[
    (
        "accel.csv",
        "2bcd9b95ace8cf475e32c9f07d8ca6d2c5efb9330e93cdf16776eb30a0509e92",
    ),
    (
        "gyro.csv",
        "eb483c5af5b7422bd24c6f0cb8691479a9a9485479c5d70a74e23a2edca80614",
    ),
    (
        "manifest.json",
        "18638296bc4f3b4a709e8387bc04ab1895362cf0846ded770faf5f82de3243ca",
    ),
    (
        "report.json",
        "682398b3b704ce59e0177459be15fba22923b623b1012d16fbc74a3a95e15430",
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
