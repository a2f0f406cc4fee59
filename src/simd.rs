//! The lane type the batch engines are written against: `V: Lanes` is `N` f64 lanes (one car, one
//! learner per lane) with its `N` u64 twin for the random streams.
//!
//! Implemented for `wide`'s `f64x4` and `f64x8`, so one generic kernel compiles to either width and the
//! width is chosen by measurement (`ftql bench`, `cargo bench`). Masks are wide's: all-ones lanes in
//! the float type, combined with `&`/`|`, consumed by `select` — branches become masks and selects.
//!
//! Only plain IEEE operations are exposed (no fused multiply-add, no approximate reciprocals), so a
//! lane computes exactly what the scalar reference computes for the same inputs.
//!
//! ```
//! use ftql::simd::Lanes;
//! use wide::f64x4;
//! let x = f64x4::from([1.0, -2.0, 3.0, -4.0]);
//! let neg = x.lt(f64x4::splat(0.0));
//! let y = f64x4::select(neg, f64x4::splat(0.0), x);
//! assert_eq!(y.to_array(), [1.0, 0.0, 3.0, 0.0]);
//! ```

use std::ops::{Add, BitAnd, BitOr, BitXor, Div, Mul, Neg, Not, Shl, Shr, Sub};
use wide::{f64x4, f64x8, u64x4, u64x8};

/// N unsigned 64-bit lanes.
pub trait ULanes:
    Copy
    + bytemuck::Pod
    + Sub<Output = Self>
    + Add<Output = Self>
    + BitXor<Output = Self>
    + BitOr<Output = Self>
    + BitAnd<Output = Self>
    + Shl<u32, Output = Self>
    + Shr<u32, Output = Self>
{
    fn splat(x: u64) -> Self;
    /// The lanes as a slice.
    #[inline(always)]
    fn lanes_mut(&mut self) -> &mut [u64] {
        bytemuck::cast_slice_mut(std::slice::from_mut(self))
    }
    fn load(s: &[u64]) -> Self;
    fn store(self, s: &mut [u64]);
    /// Lane-wise `if mask { t } else { f }` with a float mask.
    fn select_by<F: Lanes<U = Self>>(mask: F, t: Self, f: Self) -> Self;
    #[inline(always)]
    fn rotl(self, k: u32) -> Self {
        (self << k) | (self >> (64 - k))
    }
}

/// N f64 lanes.
pub trait Lanes:
    Copy
    + bytemuck::Pod
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + BitAnd<Output = Self>
    + BitOr<Output = Self>
    + Not<Output = Self>
{
    type U: ULanes;
    /// Lane count.
    const N: usize;
    /// A short name for reports, e.g. `f64x4`.
    const NAME: &'static str;

    fn splat(x: f64) -> Self;
    /// The lanes as a slice (for the per-lane scalar code around the vector kernels).
    #[inline(always)]
    fn lanes_mut(&mut self) -> &mut [f64] {
        bytemuck::cast_slice_mut(std::slice::from_mut(self))
    }
    fn load(s: &[f64]) -> Self;
    fn store(self, s: &mut [f64]);
    fn lane(self, i: usize) -> f64;
    fn lt(self, o: Self) -> Self;
    fn le(self, o: Self) -> Self;
    fn gt(self, o: Self) -> Self;
    fn ge(self, o: Self) -> Self;
    fn eq(self, o: Self) -> Self;
    /// Lane-wise `if mask { t } else { f }`.
    fn select(mask: Self, t: Self, f: Self) -> Self;
    fn any(self) -> bool;
    /// Bit i set when lane i of the mask is set.
    fn bitmask(self) -> u32;
    fn floor(self) -> Self;
    fn to_bits(self) -> Self::U;
    fn from_bits(u: Self::U) -> Self;
    /// A mask from per-lane booleans (bit i = lane i).
    fn mask_from_bits(bits: u32) -> Self;
    /// The vector whose lane `i` is `f(i)`, built in registers (lanes stored one by one and
    /// loaded as a vector would stall: a load is not forwarded from several smaller stores).
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;

    /// `[c]`'s lane `l` = `base[start[l] + c]` for `c` in `0..4`: four consecutive values per
    /// lane (one table entry each) as four vectors. `start` holds integral values; every lane's
    /// four are checked to lie inside `base` with one vector comparison (one outside panics).
    /// With AVX2 each lane's four are one 256-bit load and the vectors come from a 4 x 4
    /// transpose in registers (`transpose4`): scalar reads stored into an array and loaded
    /// as vectors stall (a load is not forwarded from several smaller stores), and
    /// `vgatherqpd` is slow on Zen 3 and on Intel machines with the gather (GDS) mitigation.
    #[inline(always)]
    fn gather4(base: &[f64], start: Self) -> [Self; 4] {
        assert_rows_inside(start, 4, base.len());
        let mut idx = [0u64; 16];
        start.to_index().store(&mut idx);
        // SAFETY (both): every lane's entry is inside `base` (checked above); the target has AVX2.
        #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
        if Self::N == 4 {
            let a = unsafe { transpose4(base, &idx[..4]) };
            let c = bytemuck::cast::<f64x4, Self>;
            return [c(a[0]), c(a[1]), c(a[2]), c(a[3])];
        } else if Self::N == 8 {
            let (a, b) = unsafe { (transpose4(base, &idx[..4]), transpose4(base, &idx[4..8])) };
            let c = |x, y| bytemuck::cast::<f64x8, Self>(join8(x, y));
            return [c(a[0], b[0]), c(a[1], b[1]), c(a[2], b[2]), c(a[3], b[3])];
        }
        let mut x = [[0.0; 16]; 4];
        for l in 0..Self::N {
            for (c, v) in x.iter_mut().enumerate() {
                v[l] = base[idx[l] as usize + c];
            }
        }
        x.map(|v| Self::load(&v))
    }

    /// `out[k]` = `base[start[i] + k]` per lane i, for k in `0..out.len()`: a row of `out.len()`
    /// consecutive values per lane (a Q table's row). `start` holds integral values, as the
    /// engines compute indices; every row is checked to lie inside `base` with one vector
    /// comparison (a row outside panics). The reads are scalar loads: they beat `vgatherqpd` on
    /// Zen 3, and one read of the indices serves the whole row (results/zen3/kernels.md).
    #[inline(always)]
    fn gather_rows(base: &[f64], start: Self, out: &mut [Self]) {
        let n = out.len();
        assert_rows_inside(start, n, base.len());
        let mut i = [0u64; 16];
        start.to_index().store(&mut i);
        for (k, o) in out.iter_mut().enumerate() {
            let mut x = [0.0; 16];
            for l in 0..Self::N {
                // SAFETY: 0 <= i[l] and i[l] + n <= base.len() (checked above), k < n.
                x[l] = unsafe { *base.get_unchecked(i[l] as usize + k) };
            }
            *o = Self::load(&x);
        }
    }

    /// `base[idx[i]] = v[i]` for the lanes whose bit is set in `mask`, `idx` holding integral
    /// values (indices must be distinct). The indices of those lanes are checked with one vector
    /// comparison (one outside panics); when every lane is set (the common case) the stores are
    /// straight-line, with no loop over the mask's bits.
    #[inline(always)]
    fn scatter_at(base: &mut [f64], idx: Self, v: Self, mask: u32) {
        assert_lanes_inside(idx, mask, base.len());
        let mut i = [0u64; 16];
        let mut x = [0.0; 16];
        idx.to_index().store(&mut i);
        v.store(&mut x);
        if mask == (1 << Self::N) - 1 {
            for l in 0..Self::N {
                // SAFETY: every lane's index is inside `base` (checked above).
                unsafe { *base.get_unchecked_mut(i[l] as usize) = x[l] };
            }
            return;
        }
        let mut bits = mask;
        while bits != 0 {
            let l = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            // SAFETY: lane l is in `mask`, so its index is inside `base` (checked above).
            unsafe { *base.get_unchecked_mut(i[l] as usize) = x[l] };
        }
    }

    /// Each lane rounded to the nearest f32 and back, `x as f32 as f64`.
    #[inline(always)]
    fn round_f32(self) -> Self {
        let mut x = [0.0; 16];
        self.store(&mut x);
        for v in x.iter_mut().take(Self::N) {
            *v = *v as f32 as f64;
        }
        Self::load(&x)
    }

    /// `(self as f32 - low) as f64` per lane: the f32 cast and an f32 subtraction, as numpy
    /// computes `obs.astype(float32) - low` (float32 arrays).
    #[inline(always)]
    fn f32_sub(self, low: f32) -> Self {
        let mut x = [0.0; 16];
        self.store(&mut x);
        for v in x.iter_mut().take(Self::N) {
            *v = (*v as f32 - low) as f64;
        }
        Self::load(&x)
    }

    /// Integral values in [0, 2^52) as u64 lanes, exactly (the 2^52 exponent trick).
    #[inline(always)]
    fn to_index(self) -> Self::U {
        let two52 = Self::splat(4_503_599_627_370_496.0);
        (self + two52).to_bits() & Self::U::splat((1u64 << 52) - 1)
    }

    /// `(x >> 11) as f64 * 2^-53` per lane, exactly: the 53 high bits of a raw draw as a uniform
    /// in [0, 1) (docs#random-streams). `wide` has no u64 -> f64 conversion and neither has AVX2,
    /// so by default the 52 bits below the top one become the mantissa of `y` in [1, 2)
    /// (`y - 1` is their value times 2^-52, exactly), and the 53rd bit `b` (bit 11) is taken
    /// back by subtracting `c = 1 - b * 2^-53` instead of 1: `c`'s bits are 1.0's minus `b`, and
    /// `y - c` is exact (Sterbenz: `c <= y <= 2c`). Five integer operations and one subtraction;
    /// the split-and-recombine conversion it replaced took four integer and five float
    /// operations (results/zen3/kernels.md). On AVX-512DQ, f64x8 uses the native
    /// `vcvtuqq2pd` and a multiplication instead.
    #[inline(always)]
    fn unit_from_raw(x: Self::U) -> Self {
        const ONE: u64 = 0x3FF0_0000_0000_0000; // bits of 1.0
        let y = Self::from_bits((x >> 12) | Self::U::splat(ONE));
        let c = Self::from_bits(Self::U::splat(ONE) - ((x >> 11) & Self::U::splat(1)));
        y - c
    }
}

/// `[x, y]` as one f64x8: a 256-bit insert in registers with AVX-512 (a cast through memory
/// would store two halves and load them as one, which stalls), two halves otherwise.
#[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
#[inline(always)]
fn join8(x: f64x4, y: f64x4) -> f64x8 {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
    {
        use std::arch::x86_64::*;
        // SAFETY: the target has AVX-512F; plain-data transmutes.
        unsafe {
            let (x, y) = (
                std::mem::transmute::<f64x4, __m256d>(x),
                std::mem::transmute::<f64x4, __m256d>(y),
            );
            std::mem::transmute::<__m512d, f64x8>(_mm512_insertf64x4::<1>(
                _mm512_castpd256_pd512(x),
                y,
            ))
        }
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx512f")))]
    bytemuck::cast([x, y])
}

/// The four entries `base[idx[l]..idx[l] + 4]` of lanes `l` in `0..4` as four vectors, the
/// `c`-th holding value `c` of each lane: four 256-bit loads, then unpacks and 128-bit swaps.
///
/// # Safety
/// Every `idx[l] + 4 <= base.len()`, and the CPU has AVX2.
#[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
#[inline(always)]
unsafe fn transpose4(base: &[f64], idx: &[u64]) -> [f64x4; 4] {
    use std::arch::x86_64::*;
    // SAFETY: the caller's contract; plain-data transmutes.
    unsafe {
        let r = |l: usize| _mm256_loadu_pd(base.as_ptr().add(idx[l] as usize));
        let (r0, r1, r2, r3) = (r(0), r(1), r(2), r(3));
        // [a0 b0 a2 b2] and [a1 b1 a3 b3] from rows a and b.
        let (lo01, hi01) = (_mm256_unpacklo_pd(r0, r1), _mm256_unpackhi_pd(r0, r1));
        let (lo23, hi23) = (_mm256_unpacklo_pd(r2, r3), _mm256_unpackhi_pd(r2, r3));
        let v = std::mem::transmute::<__m256d, f64x4>;
        [
            v(_mm256_permute2f128_pd::<0x20>(lo01, lo23)),
            v(_mm256_permute2f128_pd::<0x20>(hi01, hi23)),
            v(_mm256_permute2f128_pd::<0x31>(lo01, lo23)),
            v(_mm256_permute2f128_pd::<0x31>(hi01, hi23)),
        ]
    }
}

/// Panics unless every lane's row `start[i]..start[i] + n` lies inside a table of `len` values
/// (`start` integral): [`Lanes::gather_rows`]'s one vector check, on every level.
#[inline(always)]
fn assert_rows_inside<V: Lanes>(start: V, n: usize, len: usize) {
    let inside = start.ge(V::splat(0.0)) & (start + V::splat(n as f64)).le(V::splat(len as f64));
    assert_eq!(inside.bitmask(), (1 << V::N) - 1, "row outside the table");
}

/// Panics unless the index of every lane in `mask` lies inside a table of `len` values (`idx`
/// integral): [`Lanes::scatter_at`]'s one vector check, on every level.
#[inline(always)]
fn assert_lanes_inside<V: Lanes>(idx: V, mask: u32, len: usize) {
    let inside = idx.ge(V::splat(0.0)) & idx.lt(V::splat(len as f64));
    assert_eq!(
        inside.bitmask() & mask,
        mask,
        "scatter index outside the table"
    );
}

/// A number the environments' dynamics are written over once: `f64` for the scalar reference and
/// any [`Lanes`] type for the batch engines, so the two cannot drift apart (ultraviolet's "scalar
/// and wide from one definition"). Only what both compute identically is here: IEEE `+ - * /`,
/// negation and constants.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// A constant (a splat for lanes).
    fn c(x: f64) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn c(x: f64) -> Self {
        x
    }
}

impl<V: Lanes> Real for V {
    #[inline(always)]
    fn c(x: f64) -> Self {
        V::splat(x)
    }
}

/// `$f::from([f(0), ..., f(n - 1)])`, spelled out (`std::array::from_fn` is not always inlined).
macro_rules! from_fn_lanes {
    ($f:ident, $g:ident, 4) => {
        $f::from([$g(0), $g(1), $g(2), $g(3)])
    };
    ($f:ident, $g:ident, 8) => {
        $f::from([$g(0), $g(1), $g(2), $g(3), $g(4), $g(5), $g(6), $g(7)])
    };
}

macro_rules! impl_lanes {
    ($f:ident, $u:ident, $n:tt, $name:literal $(, $native:item)*) => {
        impl ULanes for $u {
            #[inline(always)]
            fn splat(x: u64) -> Self {
                $u::splat(x)
            }
            // Loads and stores move the vector type itself: going through a `[u64; N]` would let
            // LLVM split the copy into narrower moves and stall store forwarding.
            #[inline(always)]
            fn load(s: &[u64]) -> Self {
                assert!(s.len() >= $n);
                // SAFETY: in bounds (checked); every bit pattern is a valid vector.
                unsafe { std::ptr::read_unaligned(s.as_ptr().cast::<$u>()) }
            }
            #[inline(always)]
            fn store(self, s: &mut [u64]) {
                assert!(s.len() >= $n);
                // SAFETY: in bounds (checked).
                unsafe { std::ptr::write_unaligned(s.as_mut_ptr().cast::<$u>(), self) }
            }
            #[inline(always)]
            fn select_by<F: Lanes<U = Self>>(mask: F, t: Self, f: Self) -> Self {
                let m: $u = mask.to_bits();
                m.select(t, f)
            }
        }

        impl Lanes for $f {
            type U = $u;
            const N: usize = $n;
            const NAME: &'static str = $name;
            #[inline(always)]
            fn splat(x: f64) -> Self {
                $f::splat(x)
            }
            #[inline(always)]
            fn load(s: &[f64]) -> Self {
                assert!(s.len() >= $n);
                // SAFETY: in bounds (checked); every bit pattern is a valid vector.
                unsafe { std::ptr::read_unaligned(s.as_ptr().cast::<$f>()) }
            }
            #[inline(always)]
            fn store(self, s: &mut [f64]) {
                assert!(s.len() >= $n);
                // SAFETY: in bounds (checked).
                unsafe { std::ptr::write_unaligned(s.as_mut_ptr().cast::<$f>(), self) }
            }
            #[inline(always)]
            fn lane(self, i: usize) -> f64 {
                self.to_array()[i]
            }
            #[inline(always)]
            fn lt(self, o: Self) -> Self {
                self.simd_lt(o)
            }
            #[inline(always)]
            fn le(self, o: Self) -> Self {
                self.simd_le(o)
            }
            #[inline(always)]
            fn gt(self, o: Self) -> Self {
                self.simd_gt(o)
            }
            #[inline(always)]
            fn ge(self, o: Self) -> Self {
                self.simd_ge(o)
            }
            #[inline(always)]
            fn eq(self, o: Self) -> Self {
                self.simd_eq(o)
            }
            #[inline(always)]
            fn select(mask: Self, t: Self, f: Self) -> Self {
                mask.select(t, f)
            }
            #[inline(always)]
            fn any(self) -> bool {
                $f::any(self)
            }
            #[inline(always)]
            fn bitmask(self) -> u32 {
                self.to_bitmask()
            }
            #[inline(always)]
            fn floor(self) -> Self {
                $f::floor(self)
            }
            #[inline(always)]
            fn to_bits(self) -> $u {
                bytemuck::cast(self)
            }
            #[inline(always)]
            fn from_bits(u: $u) -> Self {
                bytemuck::cast(u)
            }
            $($native)*
            #[inline(always)]
            fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
                from_fn_lanes!($f, f, $n)
            }
            #[inline(always)]
            fn mask_from_bits(bits: u32) -> Self {
                let mut a = [0u64; $n];
                for (i, x) in a.iter_mut().enumerate() {
                    if bits >> i & 1 == 1 {
                        *x = u64::MAX;
                    }
                }
                bytemuck::cast($u::from(a))
            }
        }
    };
}

// The native specialisations below are hand-written because `wide` has no u64 -> f64 conversion,
// gather, scatter or f64 <-> f32 conversion. Each computes exactly what the portable default computes (IEEE
// conversions round to nearest even under the default MXCSR; gathers and scatters move bits), and
// the scalar-vs-lane tests run whichever the build selects.

#[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
impl_lanes!(f64x4, u64x4, 4, "f64x4");

#[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
impl_lanes!(
    f64x4,
    u64x4,
    4,
    "f64x4",
    #[inline(always)]
    fn round_f32(self) -> Self {
        use std::arch::x86_64::*;
        // SAFETY: the target has AVX; plain-data transmutes.
        unsafe {
            let x = std::mem::transmute::<f64x4, __m256d>(self);
            std::mem::transmute::<__m256d, f64x4>(_mm256_cvtps_pd(_mm256_cvtpd_ps(x)))
        }
    },
    #[inline(always)]
    fn f32_sub(self, low: f32) -> Self {
        use std::arch::x86_64::*;
        // SAFETY: the target has AVX; plain-data transmutes.
        unsafe {
            let x = std::mem::transmute::<f64x4, __m256d>(self);
            let d = _mm_sub_ps(_mm256_cvtpd_ps(x), _mm_set1_ps(low));
            std::mem::transmute::<__m256d, f64x4>(_mm256_cvtps_pd(d))
        }
    }
);

#[cfg(not(all(
    target_arch = "x86_64",
    target_feature = "avx512f",
    target_feature = "avx512dq"
)))]
impl_lanes!(f64x8, u64x8, 8, "f64x8");

#[cfg(all(
    target_arch = "x86_64",
    target_feature = "avx512f",
    target_feature = "avx512dq"
))]
impl_lanes!(
    f64x8,
    u64x8,
    8,
    "f64x8",
    #[inline(always)]
    fn unit_from_raw(x: u64x8) -> Self {
        use std::arch::x86_64::*;
        // SAFETY: the target has AVX-512DQ; 64-byte plain-data transmutes.
        let m = unsafe {
            let m = std::mem::transmute::<u64x8, __m512i>(x >> 11);
            std::mem::transmute::<__m512d, f64x8>(_mm512_cvtepu64_pd(m))
        };
        m * f64x8::splat(f64::EPSILON / 2.0) // 2^-53
    },
    // AVX-512's gathers and scatters are fast on the Intel machine this path was measured on:
    // one gather per row entry and one masked scatter.
    #[inline(always)]
    fn gather_rows(base: &[f64], start: Self, out: &mut [Self]) {
        use std::arch::x86_64::*;
        assert_rows_inside(start, out.len(), base.len());
        let mut idx = start.to_index();
        for o in out.iter_mut() {
            // SAFETY: every lane's row is inside `base` (checked above); the target has
            // AVX-512F; 64-byte plain-data transmutes.
            *o = unsafe {
                let i = std::mem::transmute::<u64x8, __m512i>(idx);
                std::mem::transmute::<__m512d, f64x8>(_mm512_i64gather_pd::<8>(
                    i,
                    base.as_ptr().cast(),
                ))
            };
            idx += u64x8::splat(1);
        }
    },
    #[inline(always)]
    fn scatter_at(base: &mut [f64], idx: Self, v: Self, mask: u32) {
        use std::arch::x86_64::*;
        assert_lanes_inside(idx, mask, base.len());
        // SAFETY: the index of every lane in `mask` is inside `base` (checked above); the target
        // has AVX-512F; plain-data transmutes.
        unsafe {
            let i = std::mem::transmute::<u64x8, __m512i>(idx.to_index());
            let x = std::mem::transmute::<f64x8, __m512d>(v);
            _mm512_mask_i64scatter_pd::<8>(base.as_mut_ptr().cast(), mask as __mmask8, i, x);
        }
    },
    #[inline(always)]
    fn round_f32(self) -> Self {
        use std::arch::x86_64::*;
        // SAFETY: the target has AVX-512F; plain-data transmutes.
        unsafe {
            let x = std::mem::transmute::<f64x8, __m512d>(self);
            std::mem::transmute::<__m512d, f64x8>(_mm512_cvtps_pd(_mm512_cvtpd_ps(x)))
        }
    },
    #[inline(always)]
    fn f32_sub(self, low: f32) -> Self {
        use std::arch::x86_64::*;
        // SAFETY: the target has AVX-512F (and AVX for the 256-bit subtraction).
        unsafe {
            let x = std::mem::transmute::<f64x8, __m512d>(self);
            let d = _mm256_sub_ps(_mm512_cvtpd_ps(x), _mm256_set1_ps(low));
            std::mem::transmute::<__m512d, f64x8>(_mm512_cvtps_pd(d))
        }
    }
);

/// Lane widths the engines are built for.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize,
)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Width {
    /// 4 lanes (one AVX2 register).
    X4,
    /// 8 lanes (one AVX-512 register, or two AVX2 registers).
    #[default]
    X8,
}

impl Width {
    pub fn lanes(self) -> usize {
        match self {
            Width::X4 => 4,
            Width::X8 => 8,
        }
    }
}

impl std::fmt::Display for Width {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Width::X4 => "x4",
            Width::X8 => "x8",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check<V: Lanes>() {
        let xs: Vec<f64> = (0..V::N).map(|i| i as f64 - 1.5).collect();
        let v = V::load(&xs);
        let z = V::splat(0.0);
        let m = v.lt(z);
        for (i, &x) in xs.iter().enumerate() {
            assert_eq!(V::select(m, z, v).lane(i), if x < 0.0 { 0.0 } else { x });
            assert_eq!(m.bitmask() >> i & 1 == 1, x < 0.0);
            assert_eq!(v.floor().lane(i), x.floor());
        }
        assert_eq!(V::mask_from_bits(m.bitmask()).bitmask(), m.bitmask());
        let u = V::U::load(
            &(0..V::N as u64)
                .map(|i| i.wrapping_mul(0x9e37_79b9_7f4a_7c15))
                .collect::<Vec<_>>(),
        );
        let mut out = vec![0u64; V::N];
        u.rotl(23).store(&mut out);
        for (i, o) in out.iter().enumerate() {
            assert_eq!(
                *o,
                (i as u64)
                    .wrapping_mul(0x9e37_79b9_7f4a_7c15)
                    .rotate_left(23)
            );
        }
    }

    fn check_conversions<V: Lanes>() {
        let xs: Vec<f64> = (0..V::N)
            .map(|i| -1.2 + 0.123_456_789_012_345 * i as f64)
            .collect();
        let r = V::load(&xs).round_f32();
        let ints = V::load(
            &(0..V::N)
                .map(|i| (i * 1_000_003) as f64)
                .collect::<Vec<_>>(),
        )
        .to_index();
        let mut iv = vec![0u64; V::N];
        ints.store(&mut iv);
        let d = V::load(&xs).f32_sub(-1.2);
        for (l, &x) in xs.iter().enumerate() {
            assert_eq!(d.lane(l).to_bits(), ((x as f32 - -1.2f32) as f64).to_bits());
            assert_eq!(r.lane(l).to_bits(), (x as f32 as f64).to_bits());
            assert_eq!(iv[l], (l * 1_000_003) as u64);
        }
    }

    #[test]
    fn memory_and_conversion_ops_match_scalar() {
        check_conversions::<f64x4>();
        check_conversions::<f64x8>();
        check_rows::<f64x4>();
        check_rows::<f64x8>();
    }

    /// gather_rows and scatter_at against plain indexing: rows of 1 to 3 entries from starts up to
    /// the table's last row, and stores with every lane, some lanes and none.
    fn check_rows<V: Lanes>() {
        let table: Vec<f64> = (0..60).map(|i| i as f64 * 0.25 - 3.0).collect();
        for n in 1..=3 {
            let starts: Vec<f64> = (0..V::N).map(|l| ((l * 7) % (61 - n)) as f64).collect();
            let starts = if n == 3 {
                // The last row that fits, in lane 0.
                std::iter::once((60 - n) as f64)
                    .chain(starts[1..].iter().copied())
                    .collect()
            } else {
                starts
            };
            let mut out = [V::splat(f64::NAN); 3];
            V::gather_rows(&table, V::load(&starts), &mut out[..n]);
            for (k, o) in out.iter().enumerate().take(n) {
                for (l, &st) in starts.iter().enumerate() {
                    assert_eq!(o.lane(l), table[st as usize + k], "n {n} k {k} lane {l}");
                }
            }
        }
        // Four per lane, unaligned and overlapping, the last entry that fits in lane 1.
        let starts: Vec<f64> = (0..V::N)
            .map(|l| if l == 1 { 56.0 } else { ((l * 13) % 57) as f64 })
            .collect();
        let four = V::gather4(&table, V::load(&starts));
        for (c, v) in four.iter().enumerate() {
            for (l, &st) in starts.iter().enumerate() {
                assert_eq!(
                    v.lane(l),
                    table[st as usize + c],
                    "gather4 value {c} lane {l}"
                );
            }
        }
        let built = V::from_fn(|l| table[3 * l]);
        for l in 0..V::N {
            assert_eq!(built.lane(l), table[3 * l], "from_fn lane {l}");
        }
        let full = (1u32 << V::N) - 1;
        for mask in [full, 0b101, 0] {
            let mut t = table.clone();
            let idx: Vec<f64> = (0..V::N).map(|l| (59 - 3 * l) as f64).collect();
            let vals: Vec<f64> = (0..V::N).map(|l| 100.0 + l as f64).collect();
            V::scatter_at(&mut t, V::load(&idx), V::load(&vals), mask);
            let mut want = table.clone();
            for l in 0..V::N {
                if mask >> l & 1 == 1 {
                    want[idx[l] as usize] = vals[l];
                }
            }
            assert_eq!(t, want, "mask {mask:#b}");
        }
    }

    #[test]
    #[should_panic(expected = "row outside the table")]
    fn a_row_past_the_end_panics() {
        let table = vec![0.0; 10];
        let mut out = [f64x8::splat(0.0); 3];
        // Lane 7's row would be 8..11.
        let starts = f64x8::from([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0]);
        f64x8::gather_rows(&table, starts, &mut out);
    }

    #[test]
    #[should_panic(expected = "row outside the table")]
    fn four_values_past_the_end_panic() {
        let table = vec![0.0; 10];
        // Lane 2's entry would be 7..11.
        f64x4::gather4(&table, f64x4::from([0.0, 6.0, 7.0, 1.0]));
    }

    #[test]
    #[should_panic(expected = "scatter index outside the table")]
    fn a_store_past_the_end_panics_for_an_active_lane() {
        let mut table = vec![0.0; 10];
        let idx = f64x4::from([0.0, 1.0, 10.0, 3.0]);
        // Lane 2 is outside; with it masked off the store is fine, with it on it panics.
        f64x4::scatter_at(&mut table, idx, f64x4::splat(1.0), 0b1011);
        assert_eq!(table[..4], [1.0, 1.0, 0.0, 1.0]);
        f64x4::scatter_at(&mut table, idx, f64x4::splat(1.0), 0b0100);
    }

    #[test]
    fn lanes_behave_like_scalars() {
        check::<f64x4>();
        check::<f64x8>();
    }
}
