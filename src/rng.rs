//! Per-learner random streams (SPEC §5).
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

/// Convert one uniform `u` in [0, 1) to an action index in {0, 1, 2}.
#[inline]
pub fn unit_to_action(u: f64) -> usize {
    (3.0 * u).floor() as usize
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
        lo + (hi - lo) * self.next_f64()
    }

    #[inline]
    pub fn action(&mut self) -> usize {
        unit_to_action(self.next_f64())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
