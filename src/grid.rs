//! Discretisation of the observation into a Q-table row (SPEC §2).
//!
//! The default, [`Grid::Tutorial`], is the widely copied tutorial's rounding grid, reproduced with its
//! numpy dtypes: `round((obs - low) * [10, 100])` where `obs` and `low` are float32 arrays (so the
//! subtraction happens in f32), the product is float64 (an int64 array promotes it), and `np.round`
//! rounds half to even. That gives 19 position bins x 15 velocity bins.
//!
//! ```
//! use ftql::grid::Grid;
//! let g = Grid::Tutorial;
//! assert_eq!(g.dims(), (19, 15));
//! assert_eq!(g.bins([-0.5, 0.0]), (7, 7));
//! assert_eq!("40x30".parse::<Grid>().unwrap(), Grid::Uniform { n_p: 40, n_v: 30 });
//! ```

use crate::error::ConfigError;
use crate::simd::Lanes;
use std::fmt;
use std::str::FromStr;

const LOW_P: f32 = -1.2;
const HIGH_P: f32 = 0.6;
const LOW_V: f32 = -0.07;
const HIGH_V: f32 = 0.07;

/// The largest N or M a uniform grid may have (a 1000 x 1000 x 3 table is 24 MB per learner).
pub const MAX_BINS: usize = 1000;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Grid {
    /// The tutorial's 19 x 15 rounding grid.
    Tutorial,
    /// `n_p` x `n_v` equal-width bins over the observation box, truncating:
    /// `floor((x - low) / (high - low) * N)` clamped to `N - 1`, computed in f64 from the f32
    /// observation.
    Uniform { n_p: usize, n_v: usize },
}

impl Grid {
    /// (position bins, velocity bins).
    pub fn dims(&self) -> (usize, usize) {
        match *self {
            Grid::Tutorial => (19, 15),
            Grid::Uniform { n_p, n_v } => (n_p, n_v),
        }
    }

    /// Number of discrete states.
    pub fn states(&self) -> usize {
        let (a, b) = self.dims();
        a * b
    }

    /// (bin_p, bin_v) of an observation.
    #[inline]
    pub fn bins(&self, obs: [f32; 2]) -> (usize, usize) {
        match *self {
            Grid::Tutorial => (
                tutorial_bin(obs[0], LOW_P, 10.0),
                tutorial_bin(obs[1], LOW_V, 100.0),
            ),
            Grid::Uniform { n_p, n_v } => (
                uniform_bin(obs[0], LOW_P, HIGH_P, n_p),
                uniform_bin(obs[1], LOW_V, HIGH_V, n_v),
            ),
        }
    }

    /// Row of the Q table (state index in C order, `bin_p * n_v + bin_v`).
    #[inline]
    pub fn state_index(&self, obs: [f32; 2]) -> usize {
        let (p, v) = self.bins(obs);
        p * self.dims().1 + v
    }

    /// [`Grid::state_index`] on N lanes of f64 *states* (the f32 observation is taken here), as
    /// f64 integers, bit-identical to the scalar version: the tutorial's subtraction is done in
    /// f32 ([`Lanes::f32_sub`]), and `round_ties_even` of a non-negative value below 2^51 is
    /// `(x + 2^52) - 2^52`.
    #[inline(always)]
    pub fn state_index_lanes<V: Lanes>(&self, position: V, velocity: V) -> V {
        let s = V::splat;
        let (bp, bv, n_v) = match *self {
            Grid::Tutorial => {
                let bin = |x: V, low: f32, scale: f64| {
                    let d = x.f32_sub(low) * s(scale);
                    let r = (d + s(ROUND_MAGIC)) - s(ROUND_MAGIC);
                    V::select(r.lt(s(0.0)), s(0.0), r)
                };
                (
                    bin(position, LOW_P, 10.0),
                    bin(velocity, LOW_V, 100.0),
                    15.0,
                )
            }
            Grid::Uniform { n_p, n_v } => {
                let (op, ov) = (position.round_f32(), velocity.round_f32());
                let bin = |x: V, low: f32, high: f32, n: usize| {
                    let (low, high, nf) = (s(low as f64), s(high as f64), s(n as f64));
                    let b = ((x - low) / (high - low) * nf).floor();
                    let b = V::select(b.lt(s(0.0)), s(0.0), b);
                    let top = s((n - 1) as f64);
                    V::select(b.gt(top), top, b)
                };
                (
                    bin(op, LOW_P, HIGH_P, n_p),
                    bin(ov, LOW_V, HIGH_V, n_v),
                    n_v as f64,
                )
            }
        };
        bp * s(n_v) + bv
    }
}

/// 2^52: `(x + 2^52) - 2^52` rounds a non-negative `x < 2^51` to the nearest integer, ties to even.
const ROUND_MAGIC: f64 = 4_503_599_627_370_496.0;

#[inline]
fn tutorial_bin(x: f32, low: f32, scale: f64) -> usize {
    let b = (((x - low) as f64) * scale).round_ties_even();
    // Observations are clipped to the box, so b is in 0..=18 / 0..=14; the clamp only guards
    // against a caller handing us an observation from outside it.
    b.max(0.0) as usize
}

#[inline]
fn uniform_bin(x: f32, low: f32, high: f32, n: usize) -> usize {
    let (x, low, high) = (x as f64, low as f64, high as f64);
    let b = ((x - low) / (high - low) * n as f64).floor();
    (b.max(0.0) as usize).min(n - 1)
}

impl fmt::Display for Grid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Grid::Tutorial => f.write_str("tutorial"),
            Grid::Uniform { n_p, n_v } => write!(f, "{n_p}x{n_v}"),
        }
    }
}

impl FromStr for Grid {
    type Err = ConfigError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = |reason: &str| ConfigError::Invalid {
            name: "grid",
            value: s.to_string(),
            reason: reason.to_string(),
        };
        if s == "tutorial" {
            return Ok(Grid::Tutorial);
        }
        let (a, b) = s
            .split_once(['x', 'X'])
            .ok_or_else(|| bad("allowed values are 'tutorial' or NxM, e.g. 40x30"))?;
        let parse = |t: &str| -> Result<usize, ConfigError> {
            let n: usize = t
                .trim()
                .parse()
                .map_err(|_| bad("N and M must be whole numbers, e.g. 40x30"))?;
            if (1..=MAX_BINS).contains(&n) {
                Ok(n)
            } else {
                Err(bad("N and M must each be in 1..=1000"))
            }
        };
        Ok(Grid::Uniform {
            n_p: parse(a)?,
            n_v: parse(b)?,
        })
    }
}

impl serde::Serialize for Grid {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> serde::Deserialize<'de> for Grid {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tutorial_extremes_stay_in_table() {
        let g = Grid::Tutorial;
        assert_eq!(g.bins([-1.2, -0.07]), (0, 0));
        assert_eq!(g.bins([0.6, 0.07]), (18, 14));
    }

    #[test]
    fn tutorial_rounds_half_to_even() {
        // Exact f32 ties (offsets of 0.25 and 0.75 from low = 0): numpy's round gives 2 and 8,
        // where rounding half away from zero would give 3 and 8.
        assert_eq!(tutorial_bin(0.25, 0.0, 10.0), 2);
        assert_eq!(tutorial_bin(0.75, 0.0, 10.0), 8);
        assert_eq!(tutorial_bin(0.125, 0.0, 100.0), 12);
    }

    #[test]
    fn uniform_grid_truncates_and_clamps() {
        let g = Grid::Uniform { n_p: 4, n_v: 2 };
        assert_eq!(g.bins([-1.2, -0.07]), (0, 0));
        assert_eq!(g.bins([0.6, 0.07]), (3, 1));
        assert_eq!(g.bins([-0.3, 0.0]), (2, 1));
        assert_eq!(g.state_index([0.6, 0.07]), 7);
    }

    /// Lane discretisation against the scalar one on a dense sweep of states, including values
    /// that sit on bin edges after f32 rounding.
    #[test]
    fn lanes_match_scalar_state_index() {
        use wide::{f64x4, f64x8};
        fn check<V: Lanes>(g: Grid) {
            let mut bad = 0;
            let mut ps = vec![0.0; V::N];
            let mut vs = vec![0.0; V::N];
            let n = 40_000;
            for k in (0..n).step_by(V::N) {
                for l in 0..V::N {
                    let t = (k + l) as f64 / n as f64;
                    ps[l] = -1.2 + 1.8 * t;
                    vs[l] = -0.07 + 0.14 * ((t * 7919.0).fract());
                    if l == 0 {
                        ps[l] = -1.2 + 0.05 * (k % 37) as f64; // edges of the rounding grid
                        vs[l] = -0.07 + 0.005 * (k % 29) as f64;
                    }
                }
                let got = g.state_index_lanes(V::load(&ps), V::load(&vs));
                for l in 0..V::N {
                    let want = g.state_index([ps[l] as f32, vs[l] as f32]) as f64;
                    bad += (got.lane(l) != want) as u32;
                }
            }
            assert_eq!(bad, 0, "{g}");
        }
        for g in [
            Grid::Tutorial,
            Grid::Uniform { n_p: 7, n_v: 11 },
            Grid::Uniform { n_p: 1, n_v: 1 },
        ] {
            check::<f64x4>(g);
            check::<f64x8>(g);
        }
    }

    #[test]
    fn bad_grids_name_the_problem() {
        for s in ["", "10", "0x5", "5x0", "axb", "1001x2", "-3x4"] {
            let e = s.parse::<Grid>().unwrap_err().to_string();
            assert!(e.contains("--grid"), "{s}: {e}");
        }
    }
}
