//! The Q table, `states x actions` in C order, and the per-step and per-episode rules every engine
//! applies to it: initialisation, argmax and max (numpy's tie rule), epsilon-greedy, the epsilon
//! schedule.

use crate::rng::Stream;
use serde::{Deserialize, Serialize};

/// Initial Q values (docs#algorithm-1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum QInit {
    /// All zero (the paper's text).
    Zero,
    /// Uniform in [-1, 1), drawn from the learner's stream in table order (the tutorial).
    Uniform,
    /// A table read from a `.npy` file (`--q-file`; docs#perturbations), for re-training; draws nothing.
    File,
}

/// The Q table, `states x actions` in C order (numpy's `Q[bin_p, bin_v, action]` for Mountain
/// Car).
#[derive(Clone, Debug, PartialEq)]
pub struct QTable {
    values: Vec<f64>,
    actions: usize,
}

/// Mountain Car's actions (the tables of the paper's task).
pub const N_ACTIONS: usize = 3;

impl QTable {
    /// A new Mountain Car table, initialised as `init` says (drawing from `stream` for
    /// [`QInit::Uniform`]).
    pub fn new(states: usize, init: QInit, stream: &mut Stream) -> Self {
        debug_assert!(init != QInit::File, "use LearnerConfig::initial_q");
        QTable {
            values: initial_values(states * N_ACTIONS, init, || stream.next_f64()),
            actions: N_ACTIONS,
        }
    }

    /// A table of `actions` actions from its values.
    pub fn with_actions(values: Vec<f64>, actions: usize) -> Self {
        assert!(actions > 0 && values.len().is_multiple_of(actions));
        QTable { values, actions }
    }

    pub fn actions(&self) -> usize {
        self.actions
    }

    #[inline]
    pub fn row(&self, s: usize) -> &[f64] {
        &self.values[s * self.actions..(s + 1) * self.actions]
    }

    #[inline]
    pub fn get(&self, s: usize, a: usize) -> f64 {
        self.values[s * self.actions + a]
    }

    #[inline]
    pub fn set(&mut self, s: usize, a: usize, v: f64) {
        self.values[s * self.actions + a] = v;
    }

    #[inline]
    pub fn add(&mut self, s: usize, a: usize, dv: f64) {
        self.values[s * self.actions + a] += dv;
    }

    pub fn values(&self) -> &[f64] {
        &self.values
    }

    pub fn values_mut(&mut self) -> &mut [f64] {
        &mut self.values
    }

    /// `max_a Q[s, a]`, as [`max_of`].
    #[inline]
    pub fn max(&self, s: usize) -> f64 {
        max_of(self.row(s))
    }

    /// `argmax_a Q[s, a]`, ties to the lowest index as numpy's argmax.
    #[inline]
    pub fn argmax(&self, s: usize) -> usize {
        argmax(self.row(s))
    }
}

/// `n` initial Q values in table order; `unit` supplies the learner's uniform draws (uniform init
/// only).
pub fn initial_values(n: usize, init: QInit, mut unit: impl FnMut() -> f64) -> Vec<f64> {
    match init {
        QInit::Zero => vec![0.0; n],
        QInit::Uniform => (0..n)
            .map(|_| crate::rng::unit_to_uniform(-1.0, 1.0, unit()))
            .collect(),
        QInit::File => panic!("a file's table comes from LearnerConfig::initial_q"),
    }
}

/// Argmax of a row, ties to the lowest index (numpy). NaN never occurs: updates are finite.
#[inline]
pub fn argmax(r: &[f64]) -> usize {
    let mut best = 0;
    for k in 1..r.len() {
        if r[k] > r[best] {
            best = k;
        }
    }
    best
}

/// Max of a row by the same comparisons as [`argmax`] (`f64::max` may return either zero for
/// `max(0.0, -0.0)`; this never does, so every engine gets the same bits).
#[inline]
pub fn max_of(r: &[f64]) -> f64 {
    let mut m = r[0];
    for &x in &r[1..] {
        m = if x > m { x } else { m };
    }
    m
}

/// Epsilon-greedy choice (docs#algorithm-1, docs#tabular-learners): draw `u`; greedy if `u < 1 - epsilon`, else a fresh draw
/// picks a uniform action, `floor(n_actions * u)`.
#[inline]
pub fn epsilon_greedy(q: &QTable, s: usize, epsilon: f64, stream: &mut Stream) -> usize {
    let u = stream.next_f64();
    if u < 1.0 - epsilon {
        q.argmax(s)
    } else {
        crate::rng::unit_to_index(stream.next_f64(), q.actions())
    }
}
