//! `C = (C +) A · B` in f32, the one kernel every layer, forward and backward, is made of.
//!
//! * `A` is `m x k`, read through arbitrary strides (`a[i * rsa + p * csa]`), so `X^T` (the weight
//!   gradient's left factor) needs no copy;
//! * `B` is `k x n`, row-major with leading dimension `ldb` (rows loaded as vectors);
//! * `C` is `m x n`, row-major with leading dimension `ldc`.
//!
//! **Fixed summation order.** Every `C[i, j]` is `fma(A[i, k-1], B[k-1, j], ... fma(A[i, 0],
//! B[0, j], c0))` with `c0` = 0, the old `C[i, j]` or `bias[j]` ([`Start`]), then optionally
//! ReLU'd (`x > 0 ? x : 0`), in that order and no other, whatever the
//! tiling, the lane width or the CPU path. So results do not depend on the shape of the call, the
//! AVX-512 path and the portable path ([`f32::mul_add`], a correctly rounded fused multiply-add
//! on every CPU) give the same bits, and a seed's numbers never depend on what runs beside it.
//!
//! **Why hand-written.** The networks here are tiny (`2 -> 256 -> 256 -> 3`, batch 128): a training
//! step is about 34 M multiply-adds in a dozen small products, where a framework's dispatch and
//! packing cost as much as the arithmetic. The AVX-512 micro-kernel keeps a `6 x 64` tile of `C` in
//! 24 zmm registers, broadcasts `A` and streams rows of `B`: 24 FMAs per 4 vector loads. The
//! measurement against PyTorch and candle that justifies it is in `results/dqn/throughput.md`.

/// What each `C[i, j]` starts from before the multiply-adds.
#[derive(Clone, Copy, Debug)]
pub enum Start<'a> {
    /// 0.
    Zero,
    /// The value in `C` (accumulate).
    C,
    /// `bias[j]` (a linear layer's bias, without a separate pass over `C`).
    Bias(&'a [f32]),
}

/// `C[m x n] = relu?(start + A[m x k] · B[k x n])`; see the module docs for layouts.
#[allow(clippy::too_many_arguments)]
pub fn gemm(
    m: usize,
    n: usize,
    k: usize,
    a: &[f32],
    rsa: usize,
    csa: usize,
    b: &[f32],
    ldb: usize,
    c: &mut [f32],
    ldc: usize,
    start: Start,
    relu: bool,
) {
    if m == 0 || n == 0 {
        return;
    }
    assert!(a.len() > (m - 1) * rsa + k.saturating_sub(1) * csa || k == 0);
    assert!(k == 0 || b.len() >= (k - 1) * ldb + n);
    assert!(c.len() >= (m - 1) * ldc + n);
    if let Start::Bias(bias) = start {
        assert!(bias.len() >= n);
    }
    #[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
    {
        // SAFETY: the asserts above bound every index the kernel touches; the target feature is
        // enabled at compile time.
        unsafe { avx512::gemm(m, n, k, a, rsa, csa, b, ldb, c, ldc, start, relu) }
    }
    #[cfg(all(target_arch = "x86_64", not(target_feature = "avx512f")))]
    {
        if avx2_fma() {
            // SAFETY: as above; the CPU has AVX2 and FMA (compiled for, or detected).
            unsafe { avx2::gemm(m, n, k, a, rsa, csa, b, ldb, c, ldc, start, relu) }
        } else {
            portable(m, n, k, a, rsa, csa, b, ldb, c, ldc, start, relu)
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    portable(m, n, k, a, rsa, csa, b, ldb, c, ldc, start, relu)
}

/// Whether the AVX2 kernel may run: a constant `true` in builds for AVX2 and FMA (native, v3),
/// read from CPUID once (std caches it) in a portable build. The portable build's deep learners
/// would otherwise run the element-by-element reference, about 80 times slower (16 against 1,334
/// gradient steps a second, results/dqn/), on every CPU since 2013. The bits are the same either way.
#[cfg(all(target_arch = "x86_64", not(target_feature = "avx512f")))]
#[inline]
pub fn avx2_fma() -> bool {
    std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
}

/// The reference: the same order of fused multiply-adds, one element at a time.
#[allow(clippy::too_many_arguments)]
pub fn portable(
    m: usize,
    n: usize,
    k: usize,
    a: &[f32],
    rsa: usize,
    csa: usize,
    b: &[f32],
    ldb: usize,
    c: &mut [f32],
    ldc: usize,
    start: Start,
    relu: bool,
) {
    for i in 0..m {
        for j in 0..n {
            let mut acc = match start {
                Start::Zero => 0.0,
                Start::C => c[i * ldc + j],
                Start::Bias(bias) => bias[j],
            };
            for p in 0..k {
                acc = a[i * rsa + p * csa].mul_add(b[p * ldb + j], acc);
            }
            if relu {
                // `x > 0 ? x : 0`: NaN and -0.0 become 0, as PyTorch's relu and MAXPS do.
                acc = if acc > 0.0 { acc } else { 0.0 };
            }
            c[i * ldc + j] = acc;
        }
    }
}

#[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
mod avx512 {
    use super::Start;
    use std::arch::x86_64::*;

    /// Rows of the register tile.
    const MR: usize = 6;
    /// Vectors of 16 lanes per tile row (64 columns).
    const NV: usize = 4;

    #[allow(clippy::too_many_arguments)]
    pub unsafe fn gemm(
        m: usize,
        n: usize,
        k: usize,
        a: &[f32],
        rsa: usize,
        csa: usize,
        b: &[f32],
        ldb: usize,
        c: &mut [f32],
        ldc: usize,
        start: Start,
        relu: bool,
    ) {
        let (ap, bp, cp) = (a.as_ptr(), b.as_ptr(), c.as_mut_ptr());
        // Column panels of 64 outside, row tiles inside: a panel of B (k x 64) stays in L1/L2 while
        // every row tile streams through it.
        let mut j = 0;
        while j < n {
            let cols = (n - j).min(16 * NV);
            let mut i = 0;
            while i < m {
                let rows = (m - i).min(MR);
                unsafe {
                    let (a0, b0, c0) = (ap.add(i * rsa), bp.add(j), cp.add(i * ldc + j));
                    let o = Out {
                        start: match start {
                            Start::Zero => Init::Zero,
                            Start::C => Init::C,
                            Start::Bias(bias) => Init::Bias(bias.as_ptr().add(j)),
                        },
                        relu,
                    };
                    match rows {
                        6 => tile::<6>(k, a0, rsa, csa, b0, ldb, c0, ldc, cols, o),
                        5 => tile::<5>(k, a0, rsa, csa, b0, ldb, c0, ldc, cols, o),
                        4 => tile::<4>(k, a0, rsa, csa, b0, ldb, c0, ldc, cols, o),
                        3 => tile::<3>(k, a0, rsa, csa, b0, ldb, c0, ldc, cols, o),
                        2 => tile::<2>(k, a0, rsa, csa, b0, ldb, c0, ldc, cols, o),
                        _ => tile::<1>(k, a0, rsa, csa, b0, ldb, c0, ldc, cols, o),
                    }
                }
                i += rows;
            }
            j += cols;
        }
    }

    #[derive(Clone, Copy)]
    enum Init {
        Zero,
        C,
        /// The bias at the tile's first column.
        Bias(*const f32),
    }

    /// The start and the epilogue of a tile.
    #[derive(Clone, Copy)]
    struct Out {
        start: Init,
        relu: bool,
    }

    /// `x > 0 ? x : 0` (MAXPS returns its second operand for NaN and for two zeros).
    #[inline(always)]
    unsafe fn relu(x: __m512) -> __m512 {
        unsafe { _mm512_max_ps(x, _mm512_setzero_ps()) }
    }

    /// Masks of the four vectors of a tile `cols` wide (1..=64).
    #[inline(always)]
    fn masks(cols: usize) -> [__mmask16; NV] {
        let mut m = [0u16; NV];
        for (v, mv) in m.iter_mut().enumerate() {
            let lo = v * 16;
            *mv = if cols >= lo + 16 {
                0xffff
            } else if cols > lo {
                (1u16 << (cols - lo)) - 1
            } else {
                0
            };
        }
        m
    }

    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    unsafe fn tile<const R: usize>(
        k: usize,
        a: *const f32,
        rsa: usize,
        csa: usize,
        b: *const f32,
        ldb: usize,
        c: *mut f32,
        ldc: usize,
        cols: usize,
        o: Out,
    ) {
        let mk = masks(cols);
        let nv = cols.div_ceil(16);
        unsafe {
            if nv == NV && cols == 16 * NV {
                full::<R>(k, a, rsa, csa, b, ldb, c, ldc, o);
                return;
            }
            let mut acc = [[_mm512_setzero_ps(); NV]; R];
            for (r, row) in acc.iter_mut().enumerate() {
                for v in 0..nv {
                    row[v] = match o.start {
                        Init::Zero => _mm512_setzero_ps(),
                        Init::C => _mm512_maskz_loadu_ps(mk[v], c.add(r * ldc + v * 16)),
                        Init::Bias(bias) => _mm512_maskz_loadu_ps(mk[v], bias.add(v * 16)),
                    };
                }
            }
            for p in 0..k {
                let brow = b.add(p * ldb);
                let mut bv = [_mm512_setzero_ps(); NV];
                for v in 0..nv {
                    bv[v] = _mm512_maskz_loadu_ps(mk[v], brow.add(v * 16));
                }
                for (r, row) in acc.iter_mut().enumerate() {
                    let av = _mm512_set1_ps(*a.add(r * rsa + p * csa));
                    for v in 0..nv {
                        row[v] = _mm512_fmadd_ps(av, bv[v], row[v]);
                    }
                }
            }
            for (r, row) in acc.iter().enumerate() {
                for v in 0..nv {
                    let x = if o.relu { relu(row[v]) } else { row[v] };
                    _mm512_mask_storeu_ps(c.add(r * ldc + v * 16), mk[v], x);
                }
            }
        }
    }

    /// The full `R x 64` tile: no masks, everything unrolled, so the accumulators stay in registers.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    unsafe fn full<const R: usize>(
        k: usize,
        a: *const f32,
        rsa: usize,
        csa: usize,
        b: *const f32,
        ldb: usize,
        c: *mut f32,
        ldc: usize,
        o: Out,
    ) {
        unsafe {
            let mut acc = [[_mm512_setzero_ps(); NV]; R];
            for (r, row) in acc.iter_mut().enumerate() {
                for (v, x) in row.iter_mut().enumerate() {
                    *x = match o.start {
                        Init::Zero => _mm512_setzero_ps(),
                        Init::C => _mm512_loadu_ps(c.add(r * ldc + v * 16)),
                        Init::Bias(bias) => _mm512_loadu_ps(bias.add(v * 16)),
                    };
                }
            }
            for p in 0..k {
                let brow = b.add(p * ldb);
                let bv = [
                    _mm512_loadu_ps(brow),
                    _mm512_loadu_ps(brow.add(16)),
                    _mm512_loadu_ps(brow.add(32)),
                    _mm512_loadu_ps(brow.add(48)),
                ];
                let ak = a.add(p * csa);
                for (r, row) in acc.iter_mut().enumerate() {
                    let av = _mm512_set1_ps(*ak.add(r * rsa));
                    for (x, bx) in row.iter_mut().zip(bv) {
                        *x = _mm512_fmadd_ps(av, bx, *x);
                    }
                }
            }
            for (r, row) in acc.iter().enumerate() {
                for (v, x) in row.iter().enumerate() {
                    let x = if o.relu { relu(*x) } else { *x };
                    _mm512_storeu_ps(c.add(r * ldc + v * 16), x);
                }
            }
        }
    }
}

/// The AVX-512 kernel's scheme on 8-lane ymm registers, for CPUs without AVX-512 (AMD EPYC
/// before Zen 4, most Intel client parts): a 6 x 16 register tile (12 accumulators, two B
/// vectors and a broadcast: 15 of the 16 ymm registers). Each lane runs the reference's chain of
/// fused multiply-adds over k in the same order, so the bits are the portable kernel's (tested).
/// Measured on an AMD EPYC (AVX2, no AVX-512): the portable kernel trained the CartPole zoo DQN at
/// 16 gradient steps a second, far below the AVX-512 machine's 1,334; see results/dqn/.
// In a build without AVX2 (portable) the kernel is compiled for it function by function
// (`target_feature`) and chosen at run time ([`avx2_fma`]). There the intrinsics need no `unsafe`,
// in a build for AVX2 they do: one source for both.
#[cfg(all(target_arch = "x86_64", not(target_feature = "avx512f")))]
#[allow(unused_unsafe)]
mod avx2 {
    use super::Start;
    use std::arch::x86_64::*;

    /// Rows of the register tile.
    const MR: usize = 6;
    /// Vectors of 8 lanes per tile row.
    const NV: usize = 2;
    /// Columns of the register tile.
    const W: usize = 8 * NV;

    #[allow(clippy::too_many_arguments)]
    #[cfg_attr(
        not(all(target_feature = "avx2", target_feature = "fma")),
        target_feature(enable = "avx2,fma")
    )]
    pub unsafe fn gemm(
        m: usize,
        n: usize,
        k: usize,
        a: &[f32],
        rsa: usize,
        csa: usize,
        b: &[f32],
        ldb: usize,
        c: &mut [f32],
        ldc: usize,
        start: Start,
        relu: bool,
    ) {
        let (ap, bp, cp) = (a.as_ptr(), b.as_ptr(), c.as_mut_ptr());
        let mut j = 0;
        while j < n {
            let cols = (n - j).min(W);
            let mut i = 0;
            while i < m {
                let rows = (m - i).min(MR);
                unsafe {
                    let (a0, b0, c0) = (ap.add(i * rsa), bp.add(j), cp.add(i * ldc + j));
                    let o = Out {
                        start: match start {
                            Start::Zero => Init::Zero,
                            Start::C => Init::C,
                            Start::Bias(bias) => Init::Bias(bias.as_ptr().add(j)),
                        },
                        relu,
                    };
                    match rows {
                        6 => tile::<6>(k, a0, rsa, csa, b0, ldb, c0, ldc, cols, o),
                        5 => tile::<5>(k, a0, rsa, csa, b0, ldb, c0, ldc, cols, o),
                        4 => tile::<4>(k, a0, rsa, csa, b0, ldb, c0, ldc, cols, o),
                        3 => tile::<3>(k, a0, rsa, csa, b0, ldb, c0, ldc, cols, o),
                        2 => tile::<2>(k, a0, rsa, csa, b0, ldb, c0, ldc, cols, o),
                        _ => tile::<1>(k, a0, rsa, csa, b0, ldb, c0, ldc, cols, o),
                    }
                }
                i += rows;
            }
            j += cols;
        }
    }

    #[derive(Clone, Copy)]
    enum Init {
        Zero,
        C,
        /// The bias at the tile's first column.
        Bias(*const f32),
    }

    #[derive(Clone, Copy)]
    struct Out {
        start: Init,
        relu: bool,
    }

    /// `x > 0 ? x : 0` (MAXPS returns its second operand for NaN and for two zeros).
    #[cfg_attr(all(target_feature = "avx2", target_feature = "fma"), inline(always))]
    #[cfg_attr(
        not(all(target_feature = "avx2", target_feature = "fma")),
        inline,
        target_feature(enable = "avx2,fma")
    )]
    unsafe fn relu(x: __m256) -> __m256 {
        unsafe { _mm256_max_ps(x, _mm256_setzero_ps()) }
    }

    /// The lanes of vector `v` that lie inside a tile `cols` wide (sign bit set).
    #[cfg_attr(all(target_feature = "avx2", target_feature = "fma"), inline(always))]
    #[cfg_attr(
        not(all(target_feature = "avx2", target_feature = "fma")),
        inline,
        target_feature(enable = "avx2,fma")
    )]
    unsafe fn mask(cols: usize, v: usize) -> __m256i {
        unsafe {
            let lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
            _mm256_cmpgt_epi32(_mm256_set1_epi32(cols as i32 - 8 * v as i32), lanes)
        }
    }

    #[allow(clippy::too_many_arguments)]
    #[cfg_attr(all(target_feature = "avx2", target_feature = "fma"), inline(always))]
    #[cfg_attr(
        not(all(target_feature = "avx2", target_feature = "fma")),
        inline,
        target_feature(enable = "avx2,fma")
    )]
    unsafe fn tile<const R: usize>(
        k: usize,
        a: *const f32,
        rsa: usize,
        csa: usize,
        b: *const f32,
        ldb: usize,
        c: *mut f32,
        ldc: usize,
        cols: usize,
        o: Out,
    ) {
        unsafe {
            if cols == W {
                full::<R>(k, a, rsa, csa, b, ldb, c, ldc, o);
                return;
            }
            let nv = cols.div_ceil(8);
            let mk = [mask(cols, 0), mask(cols, 1)];
            let mut acc = [[_mm256_setzero_ps(); NV]; R];
            for (r, row) in acc.iter_mut().enumerate() {
                for v in 0..nv {
                    row[v] = match o.start {
                        Init::Zero => _mm256_setzero_ps(),
                        Init::C => _mm256_maskload_ps(c.add(r * ldc + v * 8), mk[v]),
                        Init::Bias(bias) => _mm256_maskload_ps(bias.add(v * 8), mk[v]),
                    };
                }
            }
            for p in 0..k {
                let brow = b.add(p * ldb);
                let mut bv = [_mm256_setzero_ps(); NV];
                for v in 0..nv {
                    bv[v] = _mm256_maskload_ps(brow.add(v * 8), mk[v]);
                }
                for (r, row) in acc.iter_mut().enumerate() {
                    let av = _mm256_set1_ps(*a.add(r * rsa + p * csa));
                    for v in 0..nv {
                        row[v] = _mm256_fmadd_ps(av, bv[v], row[v]);
                    }
                }
            }
            for (r, row) in acc.iter().enumerate() {
                for v in 0..nv {
                    let x = if o.relu { relu(row[v]) } else { row[v] };
                    _mm256_maskstore_ps(c.add(r * ldc + v * 8), mk[v], x);
                }
            }
        }
    }

    /// The full `R x 16` tile: no masks, so the accumulators stay in registers.
    #[allow(clippy::too_many_arguments)]
    #[cfg_attr(all(target_feature = "avx2", target_feature = "fma"), inline(always))]
    #[cfg_attr(
        not(all(target_feature = "avx2", target_feature = "fma")),
        inline,
        target_feature(enable = "avx2,fma")
    )]
    unsafe fn full<const R: usize>(
        k: usize,
        a: *const f32,
        rsa: usize,
        csa: usize,
        b: *const f32,
        ldb: usize,
        c: *mut f32,
        ldc: usize,
        o: Out,
    ) {
        unsafe {
            let mut acc = [[_mm256_setzero_ps(); NV]; R];
            for (r, row) in acc.iter_mut().enumerate() {
                for (v, x) in row.iter_mut().enumerate() {
                    *x = match o.start {
                        Init::Zero => _mm256_setzero_ps(),
                        Init::C => _mm256_loadu_ps(c.add(r * ldc + v * 8)),
                        Init::Bias(bias) => _mm256_loadu_ps(bias.add(v * 8)),
                    };
                }
            }
            for p in 0..k {
                let brow = b.add(p * ldb);
                let bv = [_mm256_loadu_ps(brow), _mm256_loadu_ps(brow.add(8))];
                let ak = a.add(p * csa);
                for (r, row) in acc.iter_mut().enumerate() {
                    let av = _mm256_set1_ps(*ak.add(r * rsa));
                    for (x, bx) in row.iter_mut().zip(bv) {
                        *x = _mm256_fmadd_ps(av, bx, *x);
                    }
                }
            }
            for (r, row) in acc.iter().enumerate() {
                for (v, x) in row.iter().enumerate() {
                    let x = if o.relu { relu(*x) } else { *x };
                    _mm256_storeu_ps(c.add(r * ldc + v * 8), x);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Stream;

    fn rand_vec(s: &mut Stream, n: usize) -> Vec<f32> {
        (0..n).map(|_| s.uniform(-1.0, 1.0) as f32).collect()
    }

    /// Every shape class (full tiles, row and column edges, k = 0 and 1, strided A) gives the same
    /// bits as the one-element-at-a-time reference.
    #[test]
    fn kernel_equals_the_reference_bit_for_bit() {
        let mut s = Stream::new(11);
        let shapes = [
            (1, 1, 1),
            (6, 64, 7),
            (7, 65, 3),
            (128, 256, 2),
            (13, 3, 256),
            (5, 200, 0),
            (128, 256, 256),
            (2, 17, 128),
        ];
        for &(m, n, k) in &shapes {
            for transposed in [false, true] {
                for (start, relu) in [(0, false), (1, false), (2, false), (2, true), (0, true)] {
                    let a = rand_vec(&mut s, m * k.max(1));
                    let bias = rand_vec(&mut s, n);
                    let start = [Start::Zero, Start::C, Start::Bias(&bias)][start];
                    let (rsa, csa) = if transposed { (1, m) } else { (k.max(1), 1) };
                    let b = rand_vec(&mut s, k.max(1) * (n + 5));
                    let c0 = rand_vec(&mut s, m * (n + 2));
                    let (mut c1, mut c2) = (c0.clone(), c0.clone());
                    gemm(
                        m,
                        n,
                        k,
                        &a,
                        rsa,
                        csa,
                        &b,
                        n + 5,
                        &mut c1,
                        n + 2,
                        start,
                        relu,
                    );
                    portable(
                        m,
                        n,
                        k,
                        &a,
                        rsa,
                        csa,
                        &b,
                        n + 5,
                        &mut c2,
                        n + 2,
                        start,
                        relu,
                    );
                    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&c1), bits(&c2), "shape {m}x{n}x{k} t={transposed}");
                }
            }
        }
    }

    #[test]
    fn small_product_by_hand() {
        // [1 2; 3 4] . [5 6; 7 8] = [19 22; 43 50]
        let (a, b) = ([1.0f32, 2.0, 3.0, 4.0], [5.0f32, 6.0, 7.0, 8.0]);
        let mut c = [0.0f32; 4];
        gemm(2, 2, 2, &a, 2, 1, &b, 2, &mut c, 2, Start::Zero, false);
        assert_eq!(c, [19.0, 22.0, 43.0, 50.0]);
        // A transposed through strides: A^T . B = [1 3; 2 4] . B = [26 30; 38 44]
        gemm(2, 2, 2, &a, 1, 2, &b, 2, &mut c, 2, Start::Zero, false);
        assert_eq!(c, [26.0, 30.0, 38.0, 44.0]);
        // Start::C adds onto C
        gemm(2, 2, 2, &a, 1, 2, &b, 2, &mut c, 2, Start::C, false);
        assert_eq!(c, [52.0, 60.0, 76.0, 88.0]);
        // a bias start and the ReLU epilogue: [19-100 22+1; 43-100 50+1] -> [0 23; 0 51]
        gemm(
            2,
            2,
            2,
            &a,
            2,
            1,
            &b,
            2,
            &mut c,
            2,
            Start::Bias(&[-100.0, 1.0]),
            true,
        );
        assert_eq!(c, [0.0, 23.0, 0.0, 51.0]);
    }
}
