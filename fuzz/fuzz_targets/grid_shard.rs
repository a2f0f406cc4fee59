//! `--grid NxM` and `--shard I/N`: parsed or refused; what parses is in range and behaves.
#![no_main]
use libfuzzer_sys::fuzz_target;

// The check lives in the library (ftql::fuzzing), so tests/fuzz_regressions.rs runs the same one.
fuzz_target!(|data: &[u8]| ftql::fuzzing::grid_shard(data));
