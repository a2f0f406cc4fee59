//! The two trigonometries an engine may use (docs#mountain-car, docs#cartpole-and-acrobot): Mountain Car needs `cos`,
//! CartPole and Acrobot `sin` and `cos`.
//!
//! * [`CosKind::Libm`] — the C library's `sin` and `cos` (Rust's `f64::sin`/`f64::cos`; numpy's
//!   float64 `np.sin`/`np.cos` equal them on this project's machines: 0 mismatches in 300,000
//!   draws, checked with numpy 2.4.6). The scalar environments with it reproduce Gymnasium bit for
//!   bit.
//! * [`CosKind::Poly`] — [`poly_cos`], a polynomial written out with plain `*` and `+` in a fixed order
//!   (no fused multiply-add, no table, no libm). SIMD lanes cannot call libm, and `wide`'s own `cos`
//!   is documented as not deterministic across versions and platforms, so the batch engine and the
//!   scalar reference share this one definition and stay bit-identical to each other. It stays within
//!   a few 1e-17 of libm (absolute), far inside docs#mountain-car's 1e-12 budget over whole episodes.
//!
//! ```
//! use ftql::env::cos::poly_cos;
//! for i in 0..=1000 {
//!     let x = -3.6 + 5.4 * (i as f64) / 1000.0;
//!     assert!((poly_cos(x) - x.cos()).abs() < 1e-15);
//! }
//! ```

use crate::simd::Real;
use std::fmt;
use std::str::FromStr;

/// Which trigonometry (cos, and sin where an environment needs it) the dynamics use.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum CosKind {
    /// The C library's cos: Gymnasium-exact.
    #[default]
    Libm,
    /// The shared deterministic polynomial ([`poly_cos`]).
    Poly,
}

impl CosKind {
    #[inline]
    pub fn cos(self, x: f64) -> f64 {
        match self {
            CosKind::Libm => x.cos(),
            CosKind::Poly => poly_cos(x),
        }
    }

    #[inline]
    pub fn sin(self, x: f64) -> f64 {
        match self {
            CosKind::Libm => x.sin(),
            CosKind::Poly => poly_sin(x),
        }
    }

    /// `x**2` as Python computes it on floats: the C library's `pow(x, 2.0)` under `Libm` (it
    /// differs from `x * x` in the last bit for about 0.09% of inputs on this project's machines,
    /// measured with CPython 3.11 and numpy 2.4.6; Acrobot's dynamics square with it), `x * x`
    /// under `Poly`, which the lanes share.
    #[inline]
    pub fn square(self, x: f64) -> f64 {
        match self {
            // black_box keeps LLVM from folding pow(x, 2.0) into x * x.
            CosKind::Libm => x.powf(std::hint::black_box(2.0)),
            CosKind::Poly => x * x,
        }
    }
}

impl fmt::Display for CosKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            CosKind::Libm => "libm",
            CosKind::Poly => "poly",
        })
    }
}

impl FromStr for CosKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "libm" => Ok(CosKind::Libm),
            "poly" => Ok(CosKind::Poly),
            other => Err(format!(
                "unknown cos '{other}': allowed values are libm, poly"
            )),
        }
    }
}

// Cody–Waite reduction by pi, with pi split into its first 33 bits and the rest (twice fdlibm's
// pio2_1 / pio2_1t, so `n * PI_1` is exact for |n| < 2^20).
pub(crate) const INV_PI: f64 = std::f64::consts::FRAC_1_PI;
pub(crate) const PI_1: f64 = f64::from_bits(0x400921FB54400000); // 3.1415926534682512
pub(crate) const PI_1T: f64 = f64::from_bits(0x3DE0B4611A626331); // 1.2154201013012384e-10
/// 1.5 * 2^52: adding and subtracting it rounds to the nearest integer (ties to even) with plain
/// additions, which SIMD lanes do identically.
pub(crate) const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;

/// Taylor coefficients of cos in `z = r^2`, `a_j = (-1)^j / (2j)!`, j = 0..=11. On |r| <= pi/2 the
/// first omitted term is below 1e-19.
pub(crate) const A: [f64; 12] = [
    1.0,
    -0.5,
    1.0 / 24.0,
    -1.0 / 720.0,
    1.0 / 40_320.0,
    -1.0 / 3_628_800.0,
    1.0 / 479_001_600.0,
    -1.0 / 87_178_291_200.0,
    1.0 / 20_922_789_888_000.0,
    -1.0 / 6_402_373_705_728_000.0,
    1.0 / 2_432_902_008_176_640_000.0,
    -1.0 / 1_124_000_727_777_607_680_000.0,
];

/// Deterministic cosine for |x| < 2^19 (Mountain Car needs |x| <= 3.6): `x = n pi + r` with
/// |r| <= pi/2, then `cos x = (-1)^n cos r` with cos r by its Taylor polynomial in `z = r^2`,
/// evaluated by Estrin's scheme (8 dependent operations deep instead of Horner's 22, which matters
/// because every engine is latency-bound on the position -> cos -> velocity chain). Absolute error
/// below 4e-16.
///
/// [`poly_cos_lanes`] runs the same reduction and polynomial (written once over [`Real`]); only
/// the sign flip is a branch here and a select there (the scalar-vs-SIMD tests check the bits).
#[inline]
pub fn poly_cos(x: f64) -> f64 {
    let (n, r) = reduce(x);
    let c = estrin(r * r, &A);
    if odd(n) != 0.0 { -c } else { c }
}

/// `x = n pi + r` with `n` the nearest integer to `x / pi` (ties to even, by the 1.5 * 2^52 trick)
/// and `r` by Cody–Waite's two-part pi. Written once over [`Real`] for the scalar and the lanes.
#[inline(always)]
fn reduce<T: Real>(x: T) -> (T, T) {
    let n = (x * T::c(INV_PI) + T::c(ROUND_MAGIC)) - T::c(ROUND_MAGIC);
    let r = (x - n * T::c(PI_1)) - n * T::c(PI_1T);
    (n, r)
}

/// The polynomial `sum_j a_j z^j`, j = 0..=11, by Estrin's scheme (8 dependent operations deep).
#[inline(always)]
fn estrin<T: Real>(z: T, a: &[f64; 12]) -> T {
    let (z2, b) = (z * z, |i: usize| T::c(a[2 * i]) + T::c(a[2 * i + 1]) * z);
    let z4 = z2 * z2;
    let c0 = b(0) + b(1) * z2;
    let c1 = b(2) + b(3) * z2;
    let c2 = b(4) + b(5) * z2;
    (c0 + c1 * z4) + c2 * (z4 * z4)
}

/// `n - 2 round(n / 2)`: +-1 for odd `n`, 0 for even `n` (the sign flip of the quadrant).
#[inline(always)]
fn odd<T: Real>(n: T) -> T {
    n - T::c(2.0) * ((n * T::c(0.5) + T::c(ROUND_MAGIC)) - T::c(ROUND_MAGIC))
}

/// [`poly_cos`] on N lanes: the same operations in the same order, so every lane equals the scalar
/// result bit for bit (tested in `tests`, and through whole learner runs in the engine tests).
#[inline(always)]
pub fn poly_cos_lanes<V: crate::simd::Lanes>(x: V) -> V {
    let (n, r) = reduce(x);
    let c = estrin(r * r, &A);
    V::select(odd(n).eq(V::splat(0.0)), c, -c)
}

/// Taylor coefficients of sin in `z = r^2` after the factor `r`, `b_j = (-1)^j / (2j + 1)!`,
/// j = 0..=11. On |r| <= pi/2 the first omitted term is below 1e-21.
pub(crate) const B: [f64; 12] = [
    1.0,
    -1.0 / 6.0,
    1.0 / 120.0,
    -1.0 / 5_040.0,
    1.0 / 362_880.0,
    -1.0 / 39_916_800.0,
    1.0 / 6_227_020_800.0,
    -1.0 / 1_307_674_368_000.0,
    1.0 / 355_687_428_096_000.0,
    -1.0 / 121_645_100_408_832_000.0,
    1.0 / 51_090_942_171_709_440_000.0,
    -1.0 / 25_852_016_738_884_976_640_000.0,
];

/// Deterministic sine for |x| < 2^19, the twin of [`poly_cos`]: the same reduction `x = n pi + r`,
/// then `sin x = (-1)^n r P(r^2)` with P the Taylor polynomial of `sin r / r`, by Estrin's scheme.
/// Absolute error below 4e-16 on the domain CartPole and Acrobot reach (tested against libm on
/// [-8, 8]).
///
/// [`poly_sin_lanes`] is its lane-wise twin, sharing the reduction and the polynomial.
#[inline]
pub fn poly_sin(x: f64) -> f64 {
    let (n, r) = reduce(x);
    let c = r * estrin(r * r, &B);
    if odd(n) != 0.0 { -c } else { c }
}

/// [`poly_sin`] on N lanes, bit for bit.
#[inline(always)]
pub fn poly_sin_lanes<V: crate::simd::Lanes>(x: V) -> V {
    let (n, r) = reduce(x);
    let c = r * estrin(r * r, &B);
    V::select(odd(n).eq(V::splat(0.0)), c, -c)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Count every disagreement with libm beyond 2 ulp of 1 (absolute 4.4e-16: the dynamics add
    /// `cos * 0.0025` to the velocity, so absolute error is what matters) on a dense grid of the
    /// domain the dynamics reach (3 * [-1.2, 0.6]) plus a wider band, then assert none.
    #[test]
    fn poly_cos_tracks_libm() {
        let mut bad = 0;
        let mut worst: f64 = 0.0;
        let n = 200_000;
        for i in 0..=n {
            let x = -8.0 + 16.0 * (i as f64) / (n as f64);
            let (p, l) = (poly_cos(x), x.cos());
            worst = worst.max((p - l).abs());
            if (p - l).abs() > 2.0 * f64::EPSILON {
                bad += 1;
                if bad < 10 {
                    eprintln!("x={x:e} poly={p:e} libm={l:e}");
                }
            }
        }
        eprintln!("poly cos: worst |poly - libm| = {worst:e}");
        assert_eq!(bad, 0);
    }

    /// As `poly_cos_tracks_libm`, for the sine (CartPole's and Acrobot's angles and their sums lie
    /// well inside [-8, 8]).
    #[test]
    fn poly_sin_tracks_libm() {
        let mut bad = 0;
        let mut worst: f64 = 0.0;
        let n = 200_000;
        for i in 0..=n {
            let x = -8.0 + 16.0 * (i as f64) / (n as f64);
            let (p, l) = (poly_sin(x), x.sin());
            worst = worst.max((p - l).abs());
            if (p - l).abs() > 2.0 * f64::EPSILON {
                bad += 1;
                if bad < 10 {
                    eprintln!("x={x:e} poly={p:e} libm={l:e}");
                }
            }
        }
        eprintln!("poly sin: worst |poly - libm| = {worst:e}");
        assert_eq!(bad, 0);
        assert_eq!(poly_sin(0.0), 0.0);
        assert!((poly_sin(1e-300) - 1e-300).abs() == 0.0);
    }

    #[test]
    fn poly_cos_quadrant_anchors() {
        assert_eq!(poly_cos(0.0), 1.0);
        assert!((poly_cos(std::f64::consts::PI) + 1.0).abs() < 1e-16);
        assert!(poly_cos(std::f64::consts::FRAC_PI_2).abs() < 1e-16);
        assert!(poly_cos(-std::f64::consts::FRAC_PI_2).abs() < 1e-16);
        assert!((poly_cos(-3.6) - (-3.6f64).cos()).abs() < 1e-16);
    }
}

#[cfg(test)]
mod lane_tests {
    use super::*;
    use crate::simd::Lanes;
    use wide::{f64x4, f64x8};

    fn same_bits<V: Lanes>() {
        let mut bad = 0;
        let n = 100_000;
        let mut xs = vec![0.0; V::N];
        let mut out = vec![0.0; V::N];
        for i in (0..n).step_by(V::N) {
            for (j, x) in xs.iter_mut().enumerate() {
                *x = -8.0 + 16.0 * ((i + j) as f64) / (n as f64);
            }
            poly_cos_lanes(V::load(&xs)).store(&mut out);
            for j in 0..V::N {
                bad += (out[j].to_bits() != poly_cos(xs[j]).to_bits()) as u32;
            }
            poly_sin_lanes(V::load(&xs)).store(&mut out);
            for j in 0..V::N {
                bad += (out[j].to_bits() != poly_sin(xs[j]).to_bits()) as u32;
            }
        }
        assert_eq!(bad, 0);
    }

    #[test]
    fn lanes_equal_scalar_bit_for_bit() {
        same_bits::<f64x4>();
        same_bits::<f64x8>();
    }
}
