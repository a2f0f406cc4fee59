//! A task's known model: Gymnasium's `env.P[s][a]` as outcome lists ([`DiscreteTask`]) and
//! the categorical draw that picks one (docs#toy-text). The toy-text tasks implement it in their
//! folders; [`super::discrete`] builds their `Environment` on it and the exact solver reads it.
//!
//! ```
//! use ftql::env::model::categorical;
//! // Slippery FrozenLake: [1/3, 1/3, 1/3] sums to [1/3, 2/3, 1.0].
//! let p = [1.0 / 3.0; 3];
//! assert_eq!(categorical(&p, 0.0), 0);
//! assert_eq!(categorical(&p, 0.5), 1);
//! assert_eq!(categorical(&p, 0.9), 2);
//! // A certain move still takes its draw, and any draw picks it.
//! assert_eq!(categorical(&[1.0], 0.999), 0);
//! ```

/// The most outcomes one (state, action) has (a slippery move: intended and two perpendicular).
pub const MAX_OUTCOMES: usize = 3;

/// One entry of Gymnasium's `env.P[s][a]`: `(prob, next_state, reward, terminated)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    pub prob: f64,
    pub next: usize,
    pub reward: f64,
    pub terminated: bool,
}

/// The outcomes of one (state, action), in Gymnasium's list order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcomes {
    list: [Outcome; MAX_OUTCOMES],
    len: usize,
}

impl Outcomes {
    /// Outcomes from a list (at most [`MAX_OUTCOMES`]).
    pub fn new(list: &[Outcome]) -> Outcomes {
        assert!(!list.is_empty() && list.len() <= MAX_OUTCOMES);
        let mut o = Outcomes {
            list: [list[0]; MAX_OUTCOMES],
            len: list.len(),
        };
        o.list[..list.len()].copy_from_slice(list);
        o
    }

    /// A single certain outcome.
    pub fn certain(next: usize, reward: f64, terminated: bool) -> Outcomes {
        Outcomes::new(&[Outcome {
            prob: 1.0,
            next,
            reward,
            terminated,
        }])
    }

    pub fn as_slice(&self) -> &[Outcome] {
        &self.list[..self.len]
    }

    /// The outcomes, to change in place.
    pub fn list_mut(&mut self) -> &mut [Outcome] {
        &mut self.list[..self.len]
    }

    /// The outcome Gymnasium's `categorical_sample` picks with draw `u`.
    #[inline]
    pub fn sample(&self, u: f64) -> Outcome {
        let mut probs = [0.0; MAX_OUTCOMES];
        for (p, o) in probs.iter_mut().zip(self.as_slice()) {
            *p = o.prob;
        }
        self.list[categorical(&probs[..self.len], u)]
    }
}

/// Gymnasium's `categorical_sample(prob_n, np_random)` with `np_random.random()` = `u`:
/// `argmax(cumsum(prob_n) > u)`, the running sum taken left to right as numpy's `cumsum` does.
#[inline]
pub fn categorical(probs: &[f64], u: f64) -> usize {
    let mut sum = 0.0;
    for (i, &p) in probs.iter().enumerate() {
        sum += p;
        if sum > u {
            return i;
        }
    }
    0
}

/// [`categorical`] over a running sum computed beforehand (`cdf[i]` = numpy's `cumsum(p)[i]`),
/// by bisection: the first index with `cdf[i] > u`, 0 when none is.
#[inline]
pub fn categorical_cdf(cdf: &[f64], u: f64) -> usize {
    let i = cdf.partition_point(|&c| c <= u);
    if i == cdf.len() { 0 } else { i }
}

/// A task with a known, finite model (docs#toy-text): what the step, the reset and the exact
/// solver share.
pub trait DiscreteTask {
    /// The number of states (Gymnasium's `observation_space.n`).
    fn states(&self) -> usize;
    /// Gymnasium's `env.P[s][a]`.
    fn outcomes(&self, s: usize, a: usize) -> Outcomes;
    /// Gymnasium's `initial_state_distrib`, as it normalises it.
    fn start_distribution(&self) -> Vec<f64>;
    /// The start state `categorical_sample(initial_state_distrib)` picks with draw `u`.
    fn start(&self, u: f64) -> usize;
    /// The number of observations, the state index modulo it (Gymnasium's `observation_space.n`):
    /// [`states`](Self::states) but where the task keeps a hidden part in its state (Taxi's
    /// fickle passenger).
    fn observations(&self) -> usize {
        self.states()
    }
    /// `reset(seed)`'s start drawn from Gymnasium's own generator, as Gymnasium draws it
    /// (`ftql replay`): one `random()` for [`start`](Self::start), unless the task draws more.
    fn gym_reset(&self, rng: &mut crate::numpy_random::Pcg64) -> usize {
        self.start(rng.random())
    }
    /// A step drawn from Gymnasium's own generator as Gymnasium draws it: one `random()` against
    /// the outcomes, unless the task draws more.
    fn gym_step(&self, s: usize, a: usize, rng: &mut crate::numpy_random::Pcg64) -> Outcome {
        self.outcomes(s, a).sample(rng.random())
    }
}
