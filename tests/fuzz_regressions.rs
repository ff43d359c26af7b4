//! Replays the inputs kept in `tests/fuzz_regressions/<target>/` through the fuzz entry
//! points (`imubench::fuzzing`): each must return without a panic. Inputs found by the
//! fuzzers, and hand-made extremes (non-finite and huge values, degenerate geometry).

fn replay(target: &str, f: fn(&[u8])) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fuzz_regressions")
        .join(target);
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let bytes = std::fs::read(&path).unwrap();
        let caught = std::panic::catch_unwind(|| f(&bytes));
        assert!(caught.is_ok(), "{} panicked", path.display());
        n += 1;
    }
    assert!(n > 0, "no inputs in {}", dir.display());
}

#[test]
fn scenario_inputs() {
    replay("scenario", imubench::fuzzing::scenario_bytes);
}

#[test]
fn dataset_inputs() {
    replay("dataset", imubench::fuzzing::dataset_bytes);
}

#[test]
fn estimator_inputs() {
    replay("estimators", imubench::fuzzing::estimator_bytes);
}

#[test]
fn manifest_inputs() {
    replay("manifest", imubench::fuzzing::manifest_bytes);
}

#[test]
fn estimate_inputs() {
    replay("estimate", imubench::fuzzing::estimate_bytes);
}
