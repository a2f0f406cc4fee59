//! Chunk and manifest files as bytes: refused with a reason or read; never a panic. A file that
//! reads has a body whose checksum matched.
#![no_main]
use libfuzzer_sys::fuzz_target;

// The check lives in the library (ftql::fuzzing), so tests/fuzz_regressions.rs runs the same one.
fuzz_target!(|data: &[u8]| ftql::fuzzing::chunk_manifest(data));
