//! Per-learner random streams (docs#random-streams).
//!
//! Each learner owns one Xoshiro256++ stream seeded with `Xoshiro256PlusPlus::seed_from_u64(seed)`.
//! The conversions are fixed so every engine — scalar or one-stream-per-SIMD-lane — draws the same
//! numbers:
//!
//! * `u = (x >> 11) as f64 * 2^-53` (53 random bits, in [0, 1));
//! * `uniform(lo, hi) = lo + (hi - lo) * u`;
//! * a random action is `floor(3 * u)` of a fresh `u`.
//!
//! ```
//! use ftql::rng::Stream;
//! let mut a = Stream::new(7);
//! let mut b = Stream::new(7);
//! let u = a.next_f64();
//! assert!((0.0..1.0).contains(&u));
//! assert_eq!(u.to_bits(), b.next_f64().to_bits());
//! ```

use rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// 2^-53.
pub const U53_SCALE: f64 = 1.0 / (1u64 << 53) as f64;

/// Convert one raw 64-bit draw to a uniform f64 in [0, 1).
#[inline]
pub fn u64_to_unit(x: u64) -> f64 {
    (x >> 11) as f64 * U53_SCALE
}

/// `uniform(lo, hi) = lo + (hi - lo) * u`.
#[inline]
pub fn unit_to_uniform(lo: f64, hi: f64, u: f64) -> f64 {
    lo + (hi - lo) * u
}

/// Convert one uniform `u` in [0, 1) to an action index in {0, 1, 2}.
#[inline]
pub fn unit_to_action(u: f64) -> usize {
    (3.0 * u).floor() as usize
}

/// `floor(n * u)`: a uniform index in `0..n` from one `u` in [0, 1) (docs#tabular-learners's exploring
/// draw; for n = 3 the same as [`unit_to_action`]).
#[inline]
pub fn unit_to_index(u: f64, n: usize) -> usize {
    (n as f64 * u).floor() as usize
}

/// One learner's stream.
#[derive(Clone, Debug)]
pub struct Stream(Xoshiro256PlusPlus);

impl Stream {
    pub fn new(seed: u64) -> Self {
        Stream(Xoshiro256PlusPlus::seed_from_u64(seed))
    }

    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }

    #[inline]
    pub fn next_f64(&mut self) -> f64 {
        u64_to_unit(self.next_u64())
    }

    #[inline]
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        unit_to_uniform(lo, hi, self.next_f64())
    }

    #[inline]
    pub fn action(&mut self) -> usize {
        unit_to_action(self.next_f64())
    }

    /// `N` independent streams from one seed (docs#deep-random-streams): the first is
    /// `Xoshiro256PlusPlus::seed_from_u64(seed)` itself, each next one is the previous advanced by
    /// `jump()` (2^128 draws), so they never overlap in any run.
    pub fn split<const N: usize>(seed: u64) -> [Stream; N] {
        let mut g = Xoshiro256PlusPlus::seed_from_u64(seed);
        std::array::from_fn(|_| {
            let s = Stream(g.clone());
            g.jump();
            s
        })
    }

    /// A standard normal draw by the Box–Muller transform (docs#deep-random-streams's fixed method): two
    /// draws `u1`, `u2`, then `sqrt(-2 ln(1 - u1)) cos(2 pi u2)` in f64 (`1 - u1` is in `(0, 1]`,
    /// so the logarithm is finite). The sine half is not kept: one normal costs two draws.
    #[inline]
    pub fn normal(&mut self) -> f64 {
        let u1 = self.next_f64();
        let u2 = self.next_f64();
        (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// A uniform index in `0..n`: `floor(n * u)` of a fresh `u` (n < 2^53, so every index is
    /// reachable and the result is below n).
    #[inline]
    pub fn index(&mut self, n: usize) -> usize {
        ((n as f64 * self.next_f64()) as usize).min(n - 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_draws_are_box_muller_and_standard() {
        let mut a = Stream::new(11);
        let mut b = Stream::new(11);
        let (u1, u2) = (b.next_f64(), b.next_f64());
        let want = (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
        assert_eq!(a.normal(), want);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| a.normal()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n as f64;
        // Standard errors: 1/sqrt(n) = 0.0022 for the mean, sqrt(2/n) = 0.0032 for the variance.
        assert!(mean.abs() < 0.01, "{mean}");
        assert!((var - 1.0).abs() < 0.015, "{var}");
        let beyond2 = xs.iter().filter(|x| x.abs() > 2.0).count() as f64 / n as f64;
        assert!((beyond2 - 0.0455).abs() < 0.003, "{beyond2}");
    }

    #[test]
    fn conversions_cover_their_ranges() {
        assert_eq!(u64_to_unit(0), 0.0);
        let top = u64_to_unit(u64::MAX);
        assert!(top < 1.0 && top > 1.0 - 2.0 * f64::EPSILON);
        assert_eq!(unit_to_action(0.0), 0);
        assert_eq!(unit_to_action(1.0 / 3.0 - 1e-12), 0);
        assert_eq!(unit_to_action(0.5), 1);
        assert_eq!(unit_to_action(top), 2);
    }

    #[test]
    fn streams_differ_by_seed_and_repeat_by_seed() {
        let a: Vec<u64> = (0..8)
            .map({
                let mut s = Stream::new(1);
                move |_| s.next_u64()
            })
            .collect();
        let b: Vec<u64> = (0..8)
            .map({
                let mut s = Stream::new(1);
                move |_| s.next_u64()
            })
            .collect();
        let c: Vec<u64> = (0..8)
            .map({
                let mut s = Stream::new(2);
                move |_| s.next_u64()
            })
            .collect();
        assert_eq!(a, b);
        assert_ne!(a, c);
    }
}

/// Xoshiro256++ written out, so its state can live in struct-of-arrays lanes. The crate's type keeps
/// its state private; this twin reproduces `Xoshiro256PlusPlus::seed_from_u64` (SplitMix64 expansion)
/// and `next_u64` exactly (tested against the crate for many seeds).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RawXoshiro {
    pub s: [u64; 4],
}

impl RawXoshiro {
    pub fn seed_from_u64(seed: u64) -> Self {
        let mut x = seed;
        let mut s = [0u64; 4];
        for w in &mut s {
            x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            *w = z ^ (z >> 31);
        }
        // SplitMix64 never yields four zero words, so the crate's all-zero fallback cannot trigger.
        RawXoshiro { s }
    }

    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    #[inline]
    pub fn next_f64(&mut self) -> f64 {
        u64_to_unit(self.next_u64())
    }
}

/// N Xoshiro256++ streams in lanes, state as struct of arrays.
pub mod lanes {
    use crate::simd::{Lanes, ULanes};

    /// One step of N streams: returns the raw outputs and the advanced state.
    #[inline(always)]
    pub fn next<U: ULanes>(s: [U; 4]) -> (U, [U; 4]) {
        let [s0, s1, s2, s3] = s;
        let result = (s0 + s3).rotl(23) + s0;
        let t = s1 << 17;
        let s2 = s2 ^ s0;
        let s3 = s3 ^ s1;
        let s1 = s1 ^ s2;
        let s0 = s0 ^ s3;
        let s2 = s2 ^ t;
        let s3 = s3.rotl(45);
        (result, [s0, s1, s2, s3])
    }

    /// `(x >> 11) as f64 * 2^-53` for every lane, bit for bit (every value is below 2^53, so the
    /// integer-to-float conversion is exact); see [`Lanes::unit_from_raw`] for how.
    #[inline(always)]
    pub fn to_unit<V: Lanes>(x: V::U) -> V {
        V::unit_from_raw(x)
    }

    /// Lane i of a state array.
    pub fn extract<U: ULanes>(s: &[U; 4], n: usize, i: usize) -> [u64; 4] {
        let mut out = [0u64; 4];
        let mut buf = vec![0u64; n];
        for (w, v) in out.iter_mut().zip(s) {
            v.store(&mut buf);
            *w = buf[i];
        }
        out
    }
}

#[cfg(test)]
mod raw_tests {
    use super::*;
    use crate::simd::{Lanes, ULanes};
    use wide::{f64x4, f64x8};

    #[test]
    fn raw_xoshiro_matches_the_crate() {
        let mut bad = 0;
        for seed in (0..2000u64).chain([u64::MAX, 1 << 63, 0xdead_beef]) {
            let mut a = Stream::new(seed);
            let mut b = RawXoshiro::seed_from_u64(seed);
            for _ in 0..50 {
                if a.next_u64() != b.next_u64() {
                    bad += 1;
                }
            }
        }
        assert_eq!(bad, 0);
    }

    fn lanes_match<V: Lanes>() {
        let n = V::N;
        let mut raws: Vec<RawXoshiro> = (0..n as u64)
            .map(|i| RawXoshiro::seed_from_u64(100 + i))
            .collect();
        let mut st: [V::U; 4] =
            std::array::from_fn(|w| V::U::load(&raws.iter().map(|r| r.s[w]).collect::<Vec<_>>()));
        let mut buf = vec![0f64; n];
        for _ in 0..1000 {
            let (x, next) = lanes::next(st);
            st = next;
            lanes::to_unit::<V>(x).store(&mut buf);
            for (i, r) in raws.iter_mut().enumerate() {
                assert_eq!(buf[i].to_bits(), r.next_f64().to_bits());
            }
        }
        assert_eq!(lanes::extract(&st, n, n - 1), raws[n - 1].s);
    }

    #[test]
    fn lane_streams_match_scalar_streams() {
        lanes_match::<f64x4>();
        lanes_match::<f64x8>();
    }

    #[test]
    fn unit_conversion_is_exact_at_the_edges() {
        // Bit 11 (the 53rd bit, the one the lanes subtract back) on and off, with the bits around
        // it and below it set and clear, at the bottom and top of the range.
        let mut xs = vec![
            0u64,
            1 << 11,
            (1 << 11) - 1,
            (1 << 12) - 1,
            1 << 12,
            (1 << 12) | (1 << 11),
            u64::MAX,
            u64::MAX - (1 << 11),
            1 << 63,
            (1 << 63) - 1,
            (1 << 63) | (1 << 11),
            0x0000_0800_0000_0000,
        ];
        let mut r = RawXoshiro::seed_from_u64(5);
        xs.extend((0..10_000).map(|_| r.next_u64()));
        for x in xs {
            let want = u64_to_unit(x).to_bits();
            let v4 = lanes::to_unit::<f64x4>(wide::u64x4::splat(x));
            let v8 = lanes::to_unit::<f64x8>(wide::u64x8::splat(x));
            assert_eq!(v4.lane(2).to_bits(), want, "{x:#x}");
            assert_eq!(v8.lane(7).to_bits(), want, "{x:#x}");
        }
    }
}
