//! The start-up check that this build may run on this CPU: the x86-64 features the compiler was
//! allowed to use (`cfg!(target_feature = ...)`, set by `-C target-cpu=native` in
//! `.cargo/config.toml`) against those the running CPU reports through CPUID (and, for the AVX
//! families, that the operating system saves their registers: XCR0).
//!
//! A binary built on an AVX-512 login node and started on an older compute node would otherwise
//! die with SIGILL at its first AVX-512 instruction, in every task of a job array. The binary
//! calls [`missing_mask`] first thing and stops with exit code 2 naming the missing features
//! ([`report`]); the Python module raises `ImportError` the same way.
//!
//! Two details about the check itself:
//! - std's `is_x86_feature_detected!` cannot be used: it answers `true` at compile time for
//!   every feature the build enables, so it would never see one missing. CPUID is read here.
//! - the check is compiled for the build's CPU like everything else. It works in general
//!   registers (a bit mask) and reports with `write(2)` of static strings, so it runs on any CPU
//!   with the bit-manipulation instructions the compiler may pick (BMI1/BMI2, Haswell and later):
//!   measured under `qemu-x86_64 -cpu Haswell`, a native build of the AMD EPYC (which adds ADX,
//!   SHA, RDSEED, VAES, ...) stops with the message and exit code 2. On a CPU without BMI1 and
//!   AVX (`-cpu Nehalem`) the check itself still faults (LLVM chose `andn`): a check compiled for
//!   the baseline is issue 22's next step.
//!
//! ```
//! // On the machine that built it, nothing is missing.
//! assert_eq!(ftql::cpu::missing_mask(), 0);
//! assert!(ftql::cpu::missing().is_empty());
//! ```

/// `(name, compiled for, CPUID leaf, sub-leaf, register (0 EAX, 1 EBX, 2 ECX, 3 EDX), bit, the
/// XCR0 bits the OS must set)`.
type Feature = (&'static str, bool, u32, u32, u8, u8, u64);

const AVX_OS: u64 = 0b110; // SSE and AVX state
const AVX512_OS: u64 = 0b1110_0110; // and the opmask and ZMM states

macro_rules! feature {
    ($name:tt, $leaf:expr, $sub:expr, $reg:expr, $bit:expr, $os:expr) => {
        (
            $name,
            cfg!(target_feature = $name),
            $leaf,
            $sub,
            $reg,
            $bit,
            $os,
        )
    };
}

/// Every x86-64 feature rustc's `target-cpu=native` may enable that a Slurm cluster's nodes can
/// differ in.
pub const FEATURES: [Feature; 38] = [
    feature!("sse3", 1, 0, 2, 0, 0),
    feature!("pclmulqdq", 1, 0, 2, 1, 0),
    feature!("ssse3", 1, 0, 2, 9, 0),
    feature!("fma", 1, 0, 2, 12, AVX_OS),
    feature!("sse4.1", 1, 0, 2, 19, 0),
    feature!("sse4.2", 1, 0, 2, 20, 0),
    feature!("movbe", 1, 0, 2, 22, 0),
    feature!("popcnt", 1, 0, 2, 23, 0),
    feature!("aes", 1, 0, 2, 25, 0),
    feature!("xsave", 1, 0, 2, 26, 0),
    feature!("avx", 1, 0, 2, 28, AVX_OS),
    feature!("f16c", 1, 0, 2, 29, AVX_OS),
    feature!("rdrand", 1, 0, 2, 30, 0),
    feature!("bmi1", 7, 0, 1, 3, 0),
    feature!("avx2", 7, 0, 1, 5, AVX_OS),
    feature!("bmi2", 7, 0, 1, 8, 0),
    feature!("avx512f", 7, 0, 1, 16, AVX512_OS),
    feature!("avx512dq", 7, 0, 1, 17, AVX512_OS),
    feature!("rdseed", 7, 0, 1, 18, 0),
    feature!("adx", 7, 0, 1, 19, 0),
    feature!("avx512ifma", 7, 0, 1, 21, AVX512_OS),
    feature!("avx512cd", 7, 0, 1, 28, AVX512_OS),
    feature!("sha", 7, 0, 1, 29, 0),
    feature!("avx512bw", 7, 0, 1, 30, AVX512_OS),
    feature!("avx512vl", 7, 0, 1, 31, AVX512_OS),
    feature!("avx512vbmi", 7, 0, 2, 1, AVX512_OS),
    feature!("avx512vbmi2", 7, 0, 2, 6, AVX512_OS),
    feature!("gfni", 7, 0, 2, 8, 0),
    feature!("vaes", 7, 0, 2, 9, AVX_OS),
    feature!("vpclmulqdq", 7, 0, 2, 10, AVX_OS),
    feature!("avx512vnni", 7, 0, 2, 11, AVX512_OS),
    feature!("avx512bitalg", 7, 0, 2, 12, AVX512_OS),
    feature!("avx512vpopcntdq", 7, 0, 2, 14, AVX512_OS),
    feature!("avx512fp16", 7, 0, 3, 23, AVX512_OS),
    feature!("avx512bf16", 7, 1, 0, 5, AVX512_OS),
    feature!("lzcnt", 0x8000_0001, 0, 2, 5, 0),
    feature!("xsaveopt", 0xd, 1, 0, 0, 0),
    feature!("xsavec", 0xd, 1, 0, 1, 0),
];

/// Bit `i` set when [`FEATURES`]`[i]` was compiled for and this CPU (or its OS) lacks it.
#[inline(never)]
pub fn missing_mask() -> u64 {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{__cpuid, __cpuid_count};
        let max = __cpuid(0).eax;
        let max_ext = __cpuid(0x8000_0000).eax;
        let osxsave = max >= 1 && __cpuid(1).ecx >> 27 & 1 == 1;
        let xcr0 = if osxsave { xgetbv0() } else { 0 };
        let mut mask = 0u64;
        let mut i = 0;
        while i < FEATURES.len() {
            let (_, compiled, leaf, sub, reg, bit, os) = FEATURES[i];
            if compiled {
                let known = if leaf >= 0x8000_0000 {
                    leaf <= max_ext
                } else {
                    leaf <= max
                };
                let r = if known {
                    __cpuid_count(leaf, sub)
                } else {
                    std::arch::x86_64::CpuidResult {
                        eax: 0,
                        ebx: 0,
                        ecx: 0,
                        edx: 0,
                    }
                };
                let word = match reg {
                    0 => r.eax,
                    1 => r.ebx,
                    2 => r.ecx,
                    _ => r.edx,
                };
                let has = word >> bit & 1 == 1 && xcr0 & os == os;
                if !has {
                    mask |= 1 << i;
                }
            }
            i += 1;
        }
        mask
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        0
    }
}

/// XCR0, the register states the OS saves (only called when CPUID says OSXSAVE).
#[cfg(target_arch = "x86_64")]
#[inline(never)]
fn xgetbv0() -> u64 {
    let (lo, hi): (u32, u32);
    // SAFETY: XGETBV with ECX = 0 is defined whenever CR4.OSXSAVE is set, which CPUID reported.
    unsafe {
        std::arch::asm!("xgetbv", in("ecx") 0u32, out("eax") lo, out("edx") hi, options(nomem, nostack));
    }
    (hi as u64) << 32 | lo as u64
}

/// The names of the missing features (empty: this build runs here).
pub fn missing() -> Vec<&'static str> {
    let mask = missing_mask();
    FEATURES
        .iter()
        .enumerate()
        .filter(|(i, _)| mask >> i & 1 == 1)
        .map(|(_, f)| f.0)
        .collect()
}

/// What a build for another CPU says before it stops: the features, then which build to use.
pub const ADVICE: &str = ": this ftql was compiled for another CPU (-C target-cpu=native on the \
    machine that built it) and would crash with SIGILL here. Build it on this machine, or for any \
    CPU with AVX2 and FMA (RUSTFLAGS=\"-C target-cpu=x86-64-v3\"), or for any x86-64 CPU \
    (RUSTFLAGS=\"-C target-cpu=x86-64\"): results are the same bit for bit on every build.\n";

/// Write the report for `mask` to standard error with `write(2)` and static strings only (this
/// runs on the CPU that lacks the features, before anything the compiler vectorised).
#[cfg(unix)]
#[inline(never)]
pub fn report(mask: u64) {
    fn put(s: &str) {
        // SAFETY: writes `s`'s bytes to fd 2; a short or failed write only shortens the message.
        unsafe {
            libc::write(2, s.as_ptr().cast(), s.len());
        }
    }
    put("error: this CPU lacks");
    let mut i = 0;
    let mut first = true;
    while i < FEATURES.len() {
        if mask >> i & 1 == 1 {
            put(if first { " " } else { ", " });
            put(FEATURES[i].0);
            first = false;
        }
        i += 1;
    }
    put(ADVICE);
}
