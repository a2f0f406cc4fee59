//! Study files: any text is either refused with an error or parsed into a study that validates;
//! never a panic or a hang.
#![no_main]
use libfuzzer_sys::fuzz_target;

// The check lives in the library (ftql::fuzzing), so tests/fuzz_regressions.rs runs the same one.
fuzz_target!(|data: &[u8]| ftql::fuzzing::study_file(data));
