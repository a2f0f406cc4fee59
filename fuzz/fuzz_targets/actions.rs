//! `ftql replay` action lists: parsed or refused, and what parses replays without a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

// The check lives in the library (ftql::fuzzing), so tests/fuzz_regressions.rs runs the same one.
fuzz_target!(|data: &[u8]| ftql::fuzzing::actions(data));
