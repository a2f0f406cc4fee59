//! The core's f32 multiply-add peak, measured: the denominator of "the training step runs at x% of
//! peak" in `ftql bench`.
//!
//! The loop keeps 24 independent accumulators of 16 lanes (AVX-512) and updates each with one fused
//! multiply-add per iteration, so nothing but the FMA ports limits it: 4 (FMA latency) x 2 (ports)
//! = 8 chains are enough to saturate them, 24 leave headroom. Each FMA counts as 2 flops. With AVX2
//! only (the gemm's other kernel, chosen at run time in a build without AVX2) it runs the same
//! lane-FMAs on 12 ymm accumulators; without either it measures the portable `f32::mul_add` path
//! instead (and says so).

use std::time::Instant;

/// What was measured: GFLOP/s (one FMA = 2 flops), and the instruction set.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Peak {
    pub gflops: f64,
    pub isa: &'static str,
    pub seconds: f64,
}

/// Best of `reps` timings of `iters` iterations (each 24 x 16 FMAs).
pub fn fma_peak(iters: u64, reps: usize) -> Peak {
    let mut best = f64::MAX;
    for _ in 0..reps.max(1) {
        let t = Instant::now();
        std::hint::black_box(kernel(std::hint::black_box(iters)));
        best = best.min(t.elapsed().as_secs_f64());
    }
    Peak {
        gflops: (iters * 24 * 16 * 2) as f64 / best / 1e9,
        isa: isa(),
        seconds: best,
    }
}

/// The instruction set the gemm kernels use on this CPU (src/nn/gemm.rs), which this loop uses too.
fn isa() -> &'static str {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
    return "avx512f (zmm FMA)";
    #[cfg(all(target_arch = "x86_64", not(target_feature = "avx512f")))]
    if crate::nn::gemm::avx2_fma() {
        return "avx2 (ymm FMA)";
    }
    #[allow(unreachable_code)]
    "portable f32::mul_add"
}

#[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
fn kernel(iters: u64) -> f32 {
    use std::arch::x86_64::*;
    // SAFETY: AVX-512F is enabled at compile time.
    unsafe {
        let mut acc = [_mm512_setzero_ps(); 24];
        for (i, a) in acc.iter_mut().enumerate() {
            *a = _mm512_set1_ps(i as f32 * 1e-3);
        }
        let x = _mm512_set1_ps(0.999_999);
        let y = _mm512_set1_ps(1e-7);
        for _ in 0..iters {
            for a in acc.iter_mut() {
                *a = _mm512_fmadd_ps(*a, x, y);
            }
        }
        let mut s = _mm512_setzero_ps();
        for a in acc {
            s = _mm512_add_ps(s, a);
        }
        _mm512_reduce_add_ps(s)
    }
}

/// The same 24 x 16 lane-FMAs an iteration on ymm registers: 12 accumulators (of the 16
/// registers) updated 4 times each, so 12 chains against 2 ports of 4-5 cycles' latency. The
/// portable loop measured 31.2 GFLOP/s on an AMD EPYC, below the AVX2 gemm's 62.8 on one product.
#[cfg(all(target_arch = "x86_64", not(target_feature = "avx512f")))]
fn kernel(iters: u64) -> f32 {
    if crate::nn::gemm::avx2_fma() {
        // SAFETY: the CPU has AVX2 and FMA (compiled for, or detected).
        unsafe { avx2(iters) }
    } else {
        portable(iters)
    }
}

#[cfg(all(target_arch = "x86_64", not(target_feature = "avx512f")))]
#[cfg_attr(
    not(all(target_feature = "avx2", target_feature = "fma")),
    target_feature(enable = "avx2,fma")
)]
unsafe fn avx2(iters: u64) -> f32 {
    use std::arch::x86_64::*;
    // SAFETY: the caller checked AVX2 and FMA.
    unsafe {
        let mut acc = [_mm256_setzero_ps(); 12];
        for (i, a) in acc.iter_mut().enumerate() {
            *a = _mm256_set1_ps(i as f32 * 1e-3);
        }
        let x = _mm256_set1_ps(0.999_999);
        let y = _mm256_set1_ps(1e-7);
        for _ in 0..iters {
            for _ in 0..4 {
                for a in acc.iter_mut() {
                    *a = _mm256_fmadd_ps(*a, x, y);
                }
            }
        }
        let mut s = _mm256_setzero_ps();
        for a in acc {
            s = _mm256_add_ps(s, a);
        }
        let mut lanes = [0.0f32; 8];
        _mm256_storeu_ps(lanes.as_mut_ptr(), s);
        lanes.iter().sum()
    }
}

#[cfg(not(target_arch = "x86_64"))]
fn kernel(iters: u64) -> f32 {
    portable(iters)
}

#[cfg(not(all(target_arch = "x86_64", target_feature = "avx512f")))]
fn portable(iters: u64) -> f32 {
    let mut acc = [0.0f32; 24 * 16];
    for (i, a) in acc.iter_mut().enumerate() {
        *a = i as f32 * 1e-3;
    }
    for _ in 0..iters {
        for a in acc.iter_mut() {
            *a = a.mul_add(0.999_999, 1e-7);
        }
    }
    acc.iter().sum()
}
