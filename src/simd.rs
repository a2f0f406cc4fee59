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

use std::ops::{Add, BitAnd, BitOr, BitXor, Mul, Neg, Not, Shl, Shr, Sub};
use wide::{f64x4, f64x8, u64x4, u64x8};

/// N unsigned 64-bit lanes.
pub trait ULanes:
    Copy
    + Add<Output = Self>
    + BitXor<Output = Self>
    + BitOr<Output = Self>
    + BitAnd<Output = Self>
    + Shl<u32, Output = Self>
    + Shr<u32, Output = Self>
{
    fn splat(x: u64) -> Self;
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
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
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

    /// Exact conversion of integers below 2^53 to f64. `wide` has no u64 -> f64 conversion and AVX2
    /// has no instruction for it, so by default the integer is split into 21 high and 32 low bits,
    /// each made exact with the 2^52 exponent trick, and recombined exactly. On AVX-512DQ, f64x8
    /// uses the native `vcvtuqq2pd` instead: the same values, 7 fewer instructions.
    #[inline(always)]
    fn u53_to_f64(m: Self::U) -> Self {
        const TWO52: u64 = 0x4330_0000_0000_0000; // bits of 2^52
        let lo = m & Self::U::splat(0xFFFF_FFFF);
        let hi = m >> 32;
        let two52 = Self::splat(4_503_599_627_370_496.0);
        let lo_f = Self::from_bits(lo | Self::U::splat(TWO52)) - two52;
        let hi_f = Self::from_bits(hi | Self::U::splat(TWO52)) - two52;
        hi_f * Self::splat(4_294_967_296.0) + lo_f
    }
}

macro_rules! impl_lanes {
    ($f:ident, $u:ident, $n:literal, $name:literal $(, $native:item)*) => {
        impl ULanes for $u {
            #[inline(always)]
            fn splat(x: u64) -> Self {
                $u::splat(x)
            }
            #[inline(always)]
            fn load(s: &[u64]) -> Self {
                let a: [u64; $n] = s[..$n].try_into().unwrap();
                $u::from(a)
            }
            #[inline(always)]
            fn store(self, s: &mut [u64]) {
                s[..$n].copy_from_slice(&self.to_array());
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
                let a: [f64; $n] = s[..$n].try_into().unwrap();
                $f::from(a)
            }
            #[inline(always)]
            fn store(self, s: &mut [f64]) {
                s[..$n].copy_from_slice(&self.to_array());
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

impl_lanes!(f64x4, u64x4, 4, "f64x4");
#[cfg(not(all(target_arch = "x86_64", target_feature = "avx512dq")))]
impl_lanes!(f64x8, u64x8, 8, "f64x8");

#[cfg(all(target_arch = "x86_64", target_feature = "avx512dq"))]
impl_lanes!(
    f64x8,
    u64x8,
    8,
    "f64x8",
    #[inline(always)]
    fn u53_to_f64(m: u64x8) -> Self {
        use std::arch::x86_64::{__m512d, __m512i, _mm512_cvtepu64_pd};
        // SAFETY: u64x8/__m512i and __m512d/f64x8 are 64-byte plain-data types with every bit
        // pattern valid; the intrinsic is compiled only when the target has AVX-512DQ.
        unsafe {
            let m: __m512i = std::mem::transmute::<u64x8, __m512i>(m);
            let f: __m512d = _mm512_cvtepu64_pd(m);
            std::mem::transmute::<__m512d, f64x8>(f)
        }
    }
);

/// Lane widths the engines are built for.
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    Eq,
    Hash,
    clap::ValueEnum,
    serde::Serialize,
    serde::Deserialize,
)]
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
                .map(|i| i * 0x9e37_79b9_7f4a_7c15)
                .collect::<Vec<_>>(),
        );
        let mut out = vec![0u64; V::N];
        u.rotl(23).store(&mut out);
        for (i, o) in out.iter().enumerate() {
            assert_eq!(*o, (i as u64 * 0x9e37_79b9_7f4a_7c15).rotate_left(23));
        }
    }

    #[test]
    fn lanes_behave_like_scalars() {
        check::<f64x4>();
        check::<f64x8>();
    }
}
