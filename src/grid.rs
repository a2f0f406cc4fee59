//! Discretisation of the observation into a Q-table row (docs#discretisation, docs#tabular-learners).
//!
//! Mountain Car's default, [`Grid::Tutorial`], is the widely copied tutorial's rounding grid,
//! reproduced with its numpy dtypes: `round((obs - low) * [10, 100])` where `obs` and `low` are
//! float32 arrays (so the subtraction happens in f32), the product is float64 (an int64 array
//! promotes it), and `np.round` rounds half to even. That gives 19 position bins x 15 velocity
//! bins.
//!
//! Every environment takes a [`Grid::Uniform`] grid, one count per observation dimension
//! (`6x6x12x12`): `floor((f64(obs_i) - low_i) / (high_i - low_i) * n_i)` clamped to
//! `[0, n_i - 1]`, the row index in C order over the dimensions. The bounds are the
//! environment's ([`Profile::grid_bounds`](crate::learn::profile::Profile::grid_bounds)) unless
//! given; [`Discretiser`] is a grid resolved against them, what the engines call.
//!
//! ```
//! use ftql::grid::Grid;
//! let g = Grid::Tutorial;
//! assert_eq!(g.dims(), (19, 15));
//! assert_eq!(g.bins([-0.5, 0.0]), (7, 7));
//! assert_eq!("40x30".parse::<Grid>().unwrap(), Grid::uniform(&[40, 30]).unwrap());
//! assert_eq!("6x6x12x12".parse::<Grid>().unwrap().shape(), vec![6, 6, 12, 12]);
//! ```

use crate::error::ConfigError;
use crate::simd::Lanes;
use std::fmt;
use std::str::FromStr;

const LOW_P: f32 = -1.2;
const HIGH_P: f32 = 0.6;
const LOW_V: f32 = -0.07;
const HIGH_V: f32 = 0.07;

/// The largest count one dimension of a uniform grid may have.
pub const MAX_BINS: usize = 1000;
/// The most observation dimensions a grid may have (Acrobot's 6).
pub const MAX_DIMS: usize = 6;
/// The most discrete states of a grid (a 2,000,000 x 3 table is 48 MB per learner).
pub const MAX_STATES: usize = 2_000_000;

/// The bin counts of a uniform grid, one per observation dimension.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Bins {
    n: [u16; MAX_DIMS],
    len: u8,
}

impl Bins {
    pub fn as_vec(&self) -> Vec<usize> {
        self.n[..self.len as usize]
            .iter()
            .map(|&x| x as usize)
            .collect()
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Grid {
    /// The tutorial's 19 x 15 rounding grid (Mountain Car only).
    Tutorial,
    /// Equal-width bins over the observation box, truncating:
    /// `floor((x - low) / (high - low) * N)` clamped to `[0, N - 1]`, computed in f64 from the f32
    /// observation, one count per dimension.
    Uniform(Bins),
}

impl Grid {
    /// A uniform grid with these counts (1..=1000 each, 1..=6 dimensions, at most 2,000,000
    /// states).
    pub fn uniform(counts: &[usize]) -> Result<Grid, ConfigError> {
        let text = counts
            .iter()
            .map(|c| c.to_string())
            .collect::<Vec<_>>()
            .join("x");
        let bad = |reason: &str| ConfigError::Invalid {
            name: "grid",
            value: text.clone(),
            reason: reason.to_string(),
        };
        if counts.is_empty() || counts.len() > MAX_DIMS {
            return Err(bad(
                "a grid has 1 to 6 dimensions, one count per observation dimension",
            ));
        }
        if counts.iter().any(|&n| !(1..=MAX_BINS).contains(&n)) {
            return Err(bad("each count must be in 1..=1000"));
        }
        if counts.iter().product::<usize>() > MAX_STATES {
            return Err(bad("at most 2000000 states (the product of the counts)"));
        }
        let mut n = [1u16; MAX_DIMS];
        for (d, &c) in n.iter_mut().zip(counts) {
            *d = c as u16;
        }
        Ok(Grid::Uniform(Bins {
            n,
            len: counts.len() as u8,
        }))
    }

    /// The bin count of each dimension (the tutorial's `[19, 15]`).
    pub fn shape(&self) -> Vec<usize> {
        match self {
            Grid::Tutorial => vec![19, 15],
            Grid::Uniform(b) => b.as_vec(),
        }
    }

    /// Mountain Car's (position bins, velocity bins); panics for a grid of another dimension.
    /// Allocation-free: the tutorial grid's row index calls it on every step.
    #[inline]
    pub fn dims(&self) -> (usize, usize) {
        match self {
            Grid::Tutorial => (19, 15),
            Grid::Uniform(b) if b.len == 2 => (b.n[0] as usize, b.n[1] as usize),
            _ => panic!("grid {self} is not two-dimensional"),
        }
    }

    /// Number of discrete states.
    pub fn states(&self) -> usize {
        match self {
            Grid::Tutorial => 19 * 15,
            Grid::Uniform(b) => b.n[..b.len as usize].iter().map(|&n| n as usize).product(),
        }
    }

    /// (bin_p, bin_v) of an observation.
    #[inline]
    pub fn bins(&self, obs: [f32; 2]) -> (usize, usize) {
        match *self {
            Grid::Tutorial => (
                tutorial_bin(obs[0], LOW_P, 10.0),
                tutorial_bin(obs[1], LOW_V, 100.0),
            ),
            Grid::Uniform(_) => {
                let (n_p, n_v) = self.dims();
                (
                    uniform_bin(obs[0], LOW_P as f64, HIGH_P as f64, n_p),
                    uniform_bin(obs[1], LOW_V as f64, HIGH_V as f64, n_v),
                )
            }
        }
    }

    /// Row of the Q table (state index in C order, `bin_p * n_v + bin_v`).
    #[inline]
    pub fn state_index(&self, obs: [f32; 2]) -> usize {
        let (p, v) = self.bins(obs);
        p * self.dims().1 + v
    }
}

/// The tutorial grid's row index on N lanes of f64 *states* (the f32 observation is taken here),
/// as f64 integers, bit-identical to [`Grid::state_index`]: the tutorial's subtraction is done in
/// f32 ([`Lanes::f32_sub`]), and `round_ties_even` of a non-negative value below 2^51 is
/// `(x + 2^52) - 2^52`. Uniform grids go through [`Discretiser::index_lanes`].
#[inline(always)]
fn tutorial_index_lanes<V: Lanes>(position: V, velocity: V) -> V {
    let s = V::splat;
    let bin = |x: V, low: f32, scale: f64| {
        let d = x.f32_sub(low) * s(scale);
        let r = (d + s(ROUND_MAGIC)) - s(ROUND_MAGIC);
        V::select(r.lt(s(0.0)), s(0.0), r)
    };
    bin(position, LOW_P, 10.0) * s(15.0) + bin(velocity, LOW_V, 100.0)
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
fn uniform_bin(x: f32, low: f64, high: f64, n: usize) -> usize {
    let b = ((x as f64 - low) / (high - low) * n as f64).floor();
    (b.max(0.0) as usize).min(n - 1)
}

/// Lower and upper bounds of a uniform grid, one pair per observation dimension.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Bounds {
    pub low: [f64; MAX_DIMS],
    pub high: [f64; MAX_DIMS],
    pub len: u8,
}

impl Bounds {
    /// Bounds from two lists of the same length; each `low < high`, finite.
    pub fn new(low: &[f64], high: &[f64]) -> Result<Bounds, ConfigError> {
        let bad = |name: &'static str, value: String, reason: String| ConfigError::Invalid {
            name,
            value,
            reason,
        };
        if low.len() != high.len() || low.is_empty() || low.len() > MAX_DIMS {
            return Err(bad(
                "grid-high",
                format!("{high:?}"),
                format!(
                    "needs as many values as --grid-low ({}), one per observation dimension",
                    low.len()
                ),
            ));
        }
        for (i, (&l, &h)) in low.iter().zip(high).enumerate() {
            if !(l.is_finite() && h.is_finite() && l < h) {
                return Err(bad(
                    "grid-low",
                    format!("{l}"),
                    format!("dimension {i}: low must be below high ({h}), both finite"),
                ));
            }
        }
        let mut b = Bounds {
            low: [0.0; MAX_DIMS],
            high: [1.0; MAX_DIMS],
            len: low.len() as u8,
        };
        b.low[..low.len()].copy_from_slice(low);
        b.high[..high.len()].copy_from_slice(high);
        Ok(b)
    }
}

/// A grid resolved against an environment's observation bounds: the discretisation the engines
/// run, on the observation before its f32 cast (the cast is taken here, as the agent sees it).
#[derive(Clone, Copy, Debug)]
pub struct Discretiser {
    grid: Grid,
    dims: usize,
    n: [f64; MAX_DIMS],
    low: [f64; MAX_DIMS],
    high: [f64; MAX_DIMS],
}

impl Discretiser {
    /// `grid` over `bounds` (ignored by the tutorial grid). The dimensions must agree (checked
    /// by the learner's validation).
    pub fn new(grid: Grid, bounds: &Bounds) -> Discretiser {
        let shape = grid.shape();
        let mut n = [1.0; MAX_DIMS];
        for (d, &c) in n.iter_mut().zip(&shape) {
            *d = c as f64;
        }
        Discretiser {
            grid,
            dims: shape.len(),
            n,
            low: bounds.low,
            high: bounds.high,
        }
    }

    /// The Q-table row of an observation (before its f32 cast).
    #[inline]
    pub fn index(&self, obs: &[f64]) -> usize {
        match self.grid {
            Grid::Tutorial => self.grid.state_index([obs[0] as f32, obs[1] as f32]),
            Grid::Uniform(_) => {
                let mut row = 0;
                for (i, &x) in obs.iter().enumerate().take(self.dims) {
                    let n = self.n[i] as usize;
                    row = row * n + uniform_bin(x as f32, self.low[i], self.high[i], n);
                }
                row
            }
        }
    }

    /// Mountain Car's box, as its grids have always used it: the float32 bounds of Gymnasium's
    /// observation space.
    pub fn mountaincar_bounds() -> Bounds {
        Bounds::new(
            &[LOW_P as f64, LOW_V as f64],
            &[HIGH_P as f64, HIGH_V as f64],
        )
        .expect("valid bounds")
    }

    /// [`Discretiser::index`] on N lanes, as f64 integers, bit-identical to it.
    #[inline(always)]
    pub fn index_lanes<V: Lanes>(&self, obs: &[V]) -> V {
        if self.grid == Grid::Tutorial {
            return tutorial_index_lanes(obs[0], obs[1]);
        }
        let s = V::splat;
        let bin = |i: usize| {
            let (low, high, nf) = (s(self.low[i]), s(self.high[i]), s(self.n[i]));
            let b = ((obs[i].round_f32() - low) / (high - low) * nf).floor();
            let b = V::select(b.lt(s(0.0)), s(0.0), b);
            let top = s(self.n[i] - 1.0);
            V::select(b.gt(top), top, b)
        };
        let mut row = bin(0);
        for i in 1..self.dims.min(obs.len()) {
            row = row * s(self.n[i]) + bin(i);
        }
        row
    }
}

impl fmt::Display for Grid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Grid::Tutorial => f.write_str("tutorial"),
            Grid::Uniform(b) => {
                let parts: Vec<String> = b.as_vec().iter().map(|n| n.to_string()).collect();
                f.write_str(&parts.join("x"))
            }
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
        let parts: Vec<&str> = s.split(['x', 'X']).collect();
        // One count is a one-dimensional grid (a toy-text task's rows, `500`, as it is stored).
        if parts.len() < 2 && parts[0].trim().parse::<usize>().is_err() {
            return Err(bad(
                "allowed values are 'tutorial' or counts per dimension, e.g. 40x30 or 6x6x12x12",
            ));
        }
        let counts = parts
            .iter()
            .map(|t| {
                let n: usize = t
                    .trim()
                    .parse()
                    .map_err(|_| bad("the counts must be whole numbers, e.g. 40x30"))?;
                if (1..=MAX_BINS).contains(&n) {
                    Ok(n)
                } else {
                    Err(bad("each count must be in 1..=1000"))
                }
            })
            .collect::<Result<Vec<_>, _>>()?;
        Grid::uniform(&counts).map_err(|e| match e {
            ConfigError::Invalid { reason, .. } => bad(&reason),
            other => other,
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
        let g = Grid::uniform(&[4, 2]).unwrap();
        assert_eq!(g.bins([-1.2, -0.07]), (0, 0));
        assert_eq!(g.bins([0.6, 0.07]), (3, 1));
        assert_eq!(g.bins([-0.3, 0.0]), (2, 1));
        assert_eq!(g.state_index([0.6, 0.07]), 7);
    }

    /// Lane discretisation against the scalar one on a dense sweep of Mountain Car states,
    /// including values that sit on bin edges after f32 rounding: the lanes equal the
    /// discretiser's scalar index, which equals the grid's own rule (`Grid::state_index`).
    #[test]
    fn lanes_match_scalar_state_index() {
        use wide::{f64x4, f64x8};
        fn check<V: Lanes>(g: Grid) {
            let d = Discretiser::new(g, &Discretiser::mountaincar_bounds());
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
                let got = d.index_lanes(&[V::load(&ps), V::load(&vs)]);
                for l in 0..V::N {
                    let want = g.state_index([ps[l] as f32, vs[l] as f32]);
                    assert_eq!(d.index(&[ps[l], vs[l]]), want, "{g}");
                    bad += (got.lane(l) != want as f64) as u32;
                }
            }
            assert_eq!(bad, 0, "{g}");
        }
        for g in [
            Grid::Tutorial,
            Grid::uniform(&[7, 11]).unwrap(),
            Grid::uniform(&[1, 1]).unwrap(),
        ] {
            check::<f64x4>(g);
            check::<f64x8>(g);
        }
    }

    #[test]
    fn bad_grids_name_the_problem() {
        for s in [
            "",
            "0",
            "0x5",
            "5x0",
            "axb",
            "1001x2",
            "-3x4",
            "2x2x2x2x2x2x2",
            "1000x1000x3",
        ] {
            let e = s.parse::<Grid>().unwrap_err().to_string();
            assert!(e.contains("--grid"), "{s}: {e}");
        }
    }

    /// One count is a one-dimensional grid, as a toy-text task's table is stored (`500`).
    #[test]
    fn a_grid_reads_back_as_it_is_written() {
        for g in [
            Grid::uniform(&[500]).unwrap(),
            Grid::uniform(&[40, 30]).unwrap(),
            Grid::Tutorial,
        ] {
            assert_eq!(g.to_string().parse::<Grid>().unwrap(), g);
        }
    }
}
