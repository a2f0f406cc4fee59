//! FrozenLake-v1 and FrozenLake8x8-v1, as Gymnasium 1.4 defines them
//! (`gymnasium/envs/toy_text/frozen_lake.py`; docs#toy-text).
//!
//! The agent walks from `S` to `G` over frozen tiles `F` without falling into a hole `H`. The
//! state is `row * ncol + col`; actions 0 left, 1 down, 2 right, 3 up. On a slippery lake
//! (`is_slippery = 1`, the default) the intended move happens with probability `success_rate`
//! (1/3) and each perpendicular one with `(1 - success_rate) / 2`, in the order
//! `(a - 1) % 4, a, (a + 1) % 4`. A move off the grid stays put. Entering `G` or `H` terminates;
//! the reward is Gymnasium's `reward_schedule = (goal, hole, frozen)`, here `reward_goal`,
//! `reward_hole` and `reward_frozen` (1, 0, 0). Time limits 100 (4x4) and 200 (8x8).
//! Gymnasium's `map_name` is the task: `frozenlake` is the 4x4 map, `frozenlake8x8` the 8x8 one
//! (custom `desc` maps are not taken).
//!
//! ```
//! use ftql::env::{Environment, frozenlake::FrozenLake};
//! let lake = FrozenLake { is_slippery: false, ..FrozenLake::default() };
//! let s = lake.reset(|| 0.5);
//! assert_eq!(s[0], 0.0); // S is the top-left tile
//! let s = lake.step(&s, 1, Some(0.5)); // down
//! assert_eq!(s[0], 4.0);
//! let s = lake.step(&s, 1, Some(0.5)); // down again: the hole at (2, 0)? no, F at (2, 0)
//! assert_eq!((s[0], lake.terminated(&s)), (8.0, false));
//! ```

use super::discrete::STATE_NAMES;
use super::discrete::{DiscreteTask, Outcome, Outcomes};
use super::spec::{Environment, Spec};
use crate::error::ConfigError;

/// Gymnasium's `MAPS["4x4"]`.
pub const MAP_4X4: [&str; 4] = ["SFFF", "FHFH", "FFFH", "HFFG"];
/// Gymnasium's `MAPS["8x8"]`.
pub const MAP_8X8: [&str; 8] = [
    "SFFFFFFF", "FFFFFFFF", "FFFHFFFF", "FFFFFHFF", "FFFHFFFF", "FHHFFFHF", "FHFFHFHF", "FFFHFFFG",
];

/// The lake's dynamics on a map, shared by both sizes.
#[derive(Clone, Copy, Debug)]
struct Lake {
    map: &'static [&'static str],
    slippery: bool,
    success_rate: f64,
    /// `reward_schedule`: goal, hole, frozen (start included).
    rewards: [f64; 3],
}

impl Lake {
    fn n(&self) -> usize {
        self.map.len()
    }

    fn tile(&self, row: usize, col: usize) -> u8 {
        self.map[row].as_bytes()[col]
    }

    /// Gymnasium's `update_probability_matrix` for direction `b` from `(row, col)`.
    fn moved(&self, row: usize, col: usize, b: usize) -> (usize, f64, bool) {
        let last = self.n() - 1;
        let (r, c) = match b {
            0 => (row, col.saturating_sub(1)),
            1 => ((row + 1).min(last), col),
            2 => (row, (col + 1).min(last)),
            _ => (row.saturating_sub(1), col),
        };
        let letter = self.tile(r, c);
        let reward = match letter {
            b'G' => self.rewards[0],
            b'H' => self.rewards[1],
            _ => self.rewards[2],
        };
        (r * self.n() + c, reward, letter == b'G' || letter == b'H')
    }

    fn outcomes(&self, s: usize, a: usize) -> Outcomes {
        let (row, col) = (s / self.n(), s % self.n());
        if matches!(self.tile(row, col), b'G' | b'H') {
            return Outcomes::certain(s, 0.0, true);
        }
        let outcome = |prob, b| {
            let (next, reward, terminated) = self.moved(row, col, b);
            Outcome {
                prob,
                next,
                reward,
                terminated,
            }
        };
        if self.slippery {
            let fail = (1.0 - self.success_rate) / 2.0;
            Outcomes::new(&[
                outcome(fail, (a + 3) % 4),
                outcome(self.success_rate, a),
                outcome(fail, (a + 1) % 4),
            ])
        } else {
            Outcomes::new(&[outcome(1.0, a)])
        }
    }

    /// The one `S` tile: `initial_state_distrib` is its indicator divided by 1, and any draw in
    /// [0, 1) picks it.
    fn start(&self) -> usize {
        self.map
            .iter()
            .flat_map(|r| r.bytes())
            .position(|t| t == b'S')
            .expect("a map has a start")
    }
}

macro_rules! lake {
    ($(#[$m:meta])* $T:ident, $name:literal, $id:literal, $map:expr, $limit:expr, $threshold:literal) => {
        crate::env_params! {
            $(#[$m])*
            pub struct $T {
                params {
                    /// The lake is slippery: moves succeed with probability success_rate.
                    is_slippery: bool = true;
                    /// Probability of the intended move on a slippery lake.
                    success_rate: f64 = 1.0 / 3.0, if |v| (0.0..=1.0).contains(&v), "0 <= p <= 1";
                    /// The reward for entering the goal (reward_schedule's first entry).
                    reward_goal: f64 = 1.0, if |_v| true, "finite";
                    /// The reward for entering a hole (reward_schedule's second entry).
                    reward_hole: f64 = 0.0, if |_v| true, "finite";
                    /// The reward for entering a frozen tile or the start (reward_schedule's third entry).
                    reward_frozen: f64 = 0.0, if |_v| true, "finite";
                }
                /// Time limit (Gymnasium's `max_episode_steps`).
                max_steps: u32 = $limit;
                /// docs#perturbations's action noise (0: off).
                action_noise: f64 = 0.0;
                /// Always 0: the observation is a state index.
                obs_noise: [f64; 1] = [0.0];
            }
        }

        impl $T {
            fn lake(&self) -> Lake {
                Lake {
                    map: &$map,
                    slippery: self.is_slippery,
                    success_rate: self.success_rate,
                    rewards: [self.reward_goal, self.reward_hole, self.reward_frozen],
                }
            }

            fn check_task(&self) -> Result<(), ConfigError> {
                Ok(())
            }

        }

        impl DiscreteTask for $T {
            fn states(&self) -> usize {
                $map.len() * $map.len()
            }
            fn outcomes(&self, s: usize, a: usize) -> Outcomes {
                self.lake().outcomes(s, a)
            }
            fn start_distribution(&self) -> Vec<f64> {
                let mut d = vec![0.0; self.states()];
                d[self.lake().start()] = 1.0;
                d
            }
            fn start(&self, _u: f64) -> usize {
                self.lake().start()
            }
        }

        impl Environment for $T {
            const SPEC: Spec = Spec {
                name: $name,
                gym_id: $id,
                reward_threshold: Some($threshold),
                state_names: &STATE_NAMES,
                obs_names: &["state"],
            };
            const N_ACTIONS: usize = 4;

            crate::discrete_env_methods!();
        }

        crate::discrete_lane_env!($T, 4);
    };
}

lake!(
    /// FrozenLake-v1: the 4x4 map, time limit 100 (docs#toy-text).
    FrozenLake, "frozenlake", "FrozenLake-v1", MAP_4X4, 100, 0.70
);
lake!(
    /// FrozenLake8x8-v1: the 8x8 map, time limit 200 (docs#toy-text).
    FrozenLake8x8, "frozenlake8x8", "FrozenLake8x8-v1", MAP_8X8, 200, 0.85
);
