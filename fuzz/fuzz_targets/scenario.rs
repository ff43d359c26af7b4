//! Fuzz target: see `imubench::fuzzing::scenario_bytes`.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| imubench::fuzzing::scenario_bytes(data));
