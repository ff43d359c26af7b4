//! Fuzz target: see `imubench::fuzzing::manifest_bytes`.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| imubench::fuzzing::manifest_bytes(data));
