//! The start-up check that this build may run on this CPU: the x86-64 features the compiler was
//! allowed to use (`-C target-cpu=native` in `.cargo/config.toml`, or the level a build asks for)
//! against those the running CPU reports through CPUID (and, for the AVX families, that the
//! operating system saves their registers: XCR0).
//!
//! A binary built on an AVX-512 login node and started on an older compute node would otherwise
//! die with SIGILL at its first AVX-512 instruction, in every task of a job array. The binary
//! runs the check before its runtime starts and stops with exit code 2 naming the missing
//! features and the build to use instead; the Python package raises `ImportError` the same way.
//!
//! Two details about the check itself:
//! - std's `is_x86_feature_detected!` cannot be used: it answers `true` at compile time for
//!   every feature the build enables, so it would never see one missing. CPUID is read here.
//! - the check is C (`src/cpu.c`), compiled by `build.rs` for the x86-64 baseline whatever
//!   `target-cpu` the Rust code has: Rust cannot compile one function for less than its crate, and
//!   a check compiled for the build's CPU faulted on the CPU it was checking (LLVM chose BMI1's
//!   `andn`; seen under `qemu-x86_64 -cpu Nehalem`). The binary registers `gate` in
//!   `.init_array`, so that it runs before any Rust code the compiler vectorised.
//!
//! ```
//! // On the machine that built it, nothing is missing.
//! assert_eq!(ftql::cpu::missing_mask(), 0);
//! assert!(ftql::cpu::missing().is_empty());
//! // Every build is compiled for the x86-64 baseline at least; SSE2 is not even listed.
//! assert!(ftql::cpu::features().iter().all(|f| f.0 != "sse2"));
//! ```

#[cfg(target_arch = "x86_64")]
mod c {
    use std::ffi::c_char;
    unsafe extern "C" {
        pub fn ftql_cpu_feature_count() -> usize;
        pub fn ftql_cpu_feature_name(i: usize) -> *const c_char;
        pub fn ftql_cpu_feature_compiled(i: usize) -> i32;
        pub fn ftql_cpu_advice() -> *const c_char;
        pub fn ftql_cpu_missing_mask() -> u64;
        pub fn ftql_cpu_missing_names(buf: *mut c_char, len: usize) -> usize;
        pub fn ftql_cpu_gate();
    }
}

/// Stops the process with exit code 2 and a message on standard error when this CPU lacks a
/// feature the build uses; returns otherwise. Baseline code: safe to run on any x86-64 CPU, from
/// `.init_array` before `main` (src/main.rs).
#[cfg(target_arch = "x86_64")]
pub use c::ftql_cpu_gate as gate;

/// The same names as the C functions, for the Python extension to export to `ctypes` (it calls
/// them before it imports its Rust code: python/ftql/__init__.py).
#[cfg(target_arch = "x86_64")]
pub use c::{ftql_cpu_advice as advice_c, ftql_cpu_missing_names as missing_names_c};

/// Bit `i` set when [`features`]`()[i]` was compiled for and this CPU (or its OS) lacks it.
pub fn missing_mask() -> u64 {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a baseline-compiled C function without arguments.
    unsafe {
        c::ftql_cpu_missing_mask()
    }
    #[cfg(not(target_arch = "x86_64"))]
    0
}

/// Every feature the check knows, with whether this build was compiled for it.
pub fn features() -> Vec<(&'static str, bool)> {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: the C table's names are static NUL-terminated ASCII strings, one per index below
    // its count.
    unsafe {
        (0..c::ftql_cpu_feature_count())
            .map(|i| {
                let name = std::ffi::CStr::from_ptr(c::ftql_cpu_feature_name(i));
                (
                    name.to_str().expect("ASCII"),
                    c::ftql_cpu_feature_compiled(i) == 1,
                )
            })
            .collect()
    }
    #[cfg(not(target_arch = "x86_64"))]
    Vec::new()
}

/// The names of the missing features (empty: this build runs here).
pub fn missing() -> Vec<&'static str> {
    let mask = missing_mask();
    features()
        .into_iter()
        .enumerate()
        .filter(|(i, _)| mask >> i & 1 == 1)
        .map(|(_, f)| f.0)
        .collect()
}

/// What a build for another CPU says after the missing features: which build to use instead.
pub fn advice() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a static NUL-terminated ASCII string.
    unsafe {
        std::ffi::CStr::from_ptr(c::ftql_cpu_advice())
            .to_str()
            .expect("ASCII")
    }
    #[cfg(not(target_arch = "x86_64"))]
    ""
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_c_check_knows_what_rustc_compiled_for() {
        let compiled = |name: &str| features().iter().find(|f| f.0 == name).map(|f| f.1);
        if cfg!(target_arch = "x86_64") {
            assert_eq!(compiled("avx2"), Some(cfg!(target_feature = "avx2")));
            assert_eq!(compiled("fma"), Some(cfg!(target_feature = "fma")));
            assert_eq!(compiled("sse4.2"), Some(cfg!(target_feature = "sse4.2")));
            assert_eq!(compiled("bmi1"), Some(cfg!(target_feature = "bmi1")));
            assert_eq!(compiled("avx512f"), Some(cfg!(target_feature = "avx512f")));
            assert_eq!(compiled("sse3"), Some(cfg!(target_feature = "sse3")));
            let names: Vec<_> = features().iter().map(|f| f.0).collect();
            let mut unique = names.clone();
            unique.sort();
            unique.dedup();
            assert_eq!(unique.len(), names.len(), "{names:?}");
            assert!(advice().contains("x86-64-v3"), "{}", advice());
        }
    }

    #[test]
    fn missing_names_fit_the_buffer_they_are_given() {
        #[cfg(target_arch = "x86_64")]
        {
            let mut buf = [0x55 as std::ffi::c_char; 4];
            // SAFETY: buf is 4 bytes long and the function writes at most len bytes.
            let n = unsafe { missing_names_c(buf.as_mut_ptr(), buf.len()) };
            assert_eq!(n, 0);
            assert_eq!(buf[0], 0);
        }
    }
}
