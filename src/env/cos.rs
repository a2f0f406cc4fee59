//! The two cosines an engine may use (SPEC §1).
//!
//! * [`CosKind::Libm`] — the C library's `cos` (Rust's `f64::cos`). The scalar environment with it
//!   reproduces Gymnasium bit for bit.
//! * [`CosKind::Poly`] — [`poly_cos`], a polynomial written out with plain `*` and `+` in a fixed order
//!   (no fused multiply-add, no table, no libm). SIMD lanes cannot call libm, and `wide`'s own `cos`
//!   is documented as not deterministic across versions and platforms, so the batch engine and the
//!   scalar reference share this one definition and stay bit-identical to each other. It stays within
//!   a few ulps of libm, far inside SPEC's 1e-12 budget over whole episodes.
//!
//! ```
//! use ftql::env::cos::poly_cos;
//! for i in 0..=1000 {
//!     let x = -3.6 + 5.4 * (i as f64) / 1000.0;
//!     assert!((poly_cos(x) - x.cos()).abs() < 1e-15);
//! }
//! ```

use std::fmt;
use std::str::FromStr;

/// Which cosine the dynamics use.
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

// Cody–Waite reduction constants and the minimax kernels of fdlibm's __kernel_cos / __kernel_sin
// (Sun Microsystems, freely redistributable), valid on |r| <= pi/4.
pub(crate) const INV_PIO2: f64 = f64::from_bits(0x3FE45F306DC9C883); // 0.6366197723675814
/// First 33 bits of pi/2: `n * PIO2_1` is exact for |n| < 2^20.
pub(crate) const PIO2_1: f64 = f64::from_bits(0x3FF921FB54400000); // 1.5707963267341256
/// pi/2 - PIO2_1.
pub(crate) const PIO2_1T: f64 = f64::from_bits(0x3DD0B4611A626331); // 6.077100506506192e-11
/// 1.5 * 2^52: adding and subtracting it rounds to the nearest integer (ties to even) with plain
/// additions, which SIMD lanes do identically.
pub(crate) const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;

pub(crate) const C1: f64 = f64::from_bits(0x3FA555555555554C); // 0.0416666666666666
pub(crate) const C2: f64 = f64::from_bits(0xBF56C16C16C15177); // -0.001388888888887411
pub(crate) const C3: f64 = f64::from_bits(0x3EFA01A019CB1590); // 2.480158728947673e-05
pub(crate) const C4: f64 = f64::from_bits(0xBE927E4F809C52AD); // -2.7557314351390663e-07
pub(crate) const C5: f64 = f64::from_bits(0x3E21EE9EBDB4B1C4); // 2.087572321298175e-09
pub(crate) const C6: f64 = f64::from_bits(0xBDA8FAE9BE8838D4); // -1.1359647557788195e-11

pub(crate) const S1: f64 = f64::from_bits(0xBFC5555555555549); // -0.16666666666666632
pub(crate) const S2: f64 = f64::from_bits(0x3F8111111110F8A6); // 0.00833333333332249
pub(crate) const S3: f64 = f64::from_bits(0xBF2A01A019C161D5); // -0.0001984126982985795
pub(crate) const S4: f64 = f64::from_bits(0x3EC71DE357B1FE7D); // 2.7557313707070068e-06
pub(crate) const S5: f64 = f64::from_bits(0xBE5AE5E68A2B9CEB); // -2.5050760253406863e-08
pub(crate) const S6: f64 = f64::from_bits(0x3DE5D93A5ACFD57C); // 1.58969099521155e-10

/// Deterministic cosine for |x| < 2^19 (Mountain Car needs |x| <= 3.6).
///
/// Every operation here has a lane-wise twin, [`poly_cos_lanes`]; change both
/// together (the scalar-vs-SIMD tests will tell you if you forget).
#[inline]
pub fn poly_cos(x: f64) -> f64 {
    // n = round(x * 2/pi), r = x - n * pi/2 (two-part Cody–Waite).
    let n = (x * INV_PIO2 + ROUND_MAGIC) - ROUND_MAGIC;
    let r = (x - n * PIO2_1) - n * PIO2_1T;
    let z = r * r;
    let w = z * z;
    // __kernel_cos(r, 0)
    let cr = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let one_m_hz = 1.0 - hz;
    let kcos = one_m_hz + (((1.0 - one_m_hz) - hz) + z * cr);
    // __kernel_sin(r, 0)
    let sr = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let ksin = r + (z * r) * (S1 + z * sr);
    // Quadrant q = n mod 4 in {-2, ..., 2}: 0 -> cos r, +-2 -> -cos r, 1 -> -sin r, -1 -> sin r.
    let q = n - 4.0 * ((n * 0.25 + ROUND_MAGIC) - ROUND_MAGIC);
    let odd = q == 1.0 || q == -1.0;
    let base = if odd { ksin } else { kcos };
    let negate = q == 1.0 || q == 2.0 || q == -2.0;
    if negate { -base } else { base }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Count every disagreement with libm beyond 2 ulp on a dense grid of the domain the dynamics
    /// reach (3 * [-1.2, 0.6]) plus a wider band, then assert none.
    #[test]
    fn poly_cos_tracks_libm() {
        let mut bad = 0;
        let n = 200_000;
        for i in 0..=n {
            let x = -8.0 + 16.0 * (i as f64) / (n as f64);
            let (p, l) = (poly_cos(x), x.cos());
            let ulp = f64::EPSILON * l.abs().max(1e-300);
            if (p - l).abs() > 2.0 * ulp.max(f64::EPSILON * 0.25) {
                bad += 1;
                if bad < 10 {
                    eprintln!("x={x:e} poly={p:e} libm={l:e}");
                }
            }
        }
        assert_eq!(bad, 0);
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

/// [`poly_cos`] on N lanes: the same operations in the same order, so every lane equals the scalar
/// result bit for bit (tested in `tests`, and through whole learner runs in the engine tests).
#[inline(always)]
pub fn poly_cos_lanes<V: crate::simd::Lanes>(x: V) -> V {
    let s = V::splat;
    let n = (x * s(INV_PIO2) + s(ROUND_MAGIC)) - s(ROUND_MAGIC);
    let r = (x - n * s(PIO2_1)) - n * s(PIO2_1T);
    let z = r * r;
    let w = z * z;
    let cr = z * (s(C1) + z * (s(C2) + z * s(C3))) + w * w * (s(C4) + z * (s(C5) + z * s(C6)));
    let hz = s(0.5) * z;
    let one_m_hz = s(1.0) - hz;
    let kcos = one_m_hz + (((s(1.0) - one_m_hz) - hz) + z * cr);
    let sr = s(S2) + z * (s(S3) + z * s(S4)) + z * w * (s(S5) + z * s(S6));
    let ksin = r + (z * r) * (s(S1) + z * sr);
    let q = n - s(4.0) * ((n * s(0.25) + s(ROUND_MAGIC)) - s(ROUND_MAGIC));
    let odd = q.eq(s(1.0)) | q.eq(s(-1.0));
    let base = V::select(odd, ksin, kcos);
    let negate = q.eq(s(1.0)) | q.eq(s(2.0)) | q.eq(s(-2.0));
    V::select(negate, -base, base)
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
        }
        assert_eq!(bad, 0);
    }

    #[test]
    fn lanes_equal_scalar_bit_for_bit() {
        same_bits::<f64x4>();
        same_bits::<f64x8>();
    }
}
