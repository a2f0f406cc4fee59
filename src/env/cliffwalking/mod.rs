//! CliffWalking-v1 and CliffWalkingSlippery-v1, as Gymnasium 1.4 defines them
//! (`gymnasium/envs/toy_text/cliffwalking.py`; Sutton and Barto's Example 6.6; docs#toy-text).
//!
//! A 4 x 12 grid; the walker starts at (3, 0) (state 36) and the goal is (3, 11) (state 47). The
//! cliff is (3, 1..=10): a step into it pays -100 and puts the walker back at the start without
//! ending the episode; every other step pays -1; entering the goal terminates. Actions 0 up,
//! 1 right, 2 down, 3 left; a move off the grid stays put. With `is_slippery = 1` the intended
//! move and the two perpendicular ones each happen with probability `1 / 3`, in the order
//! `(a - 1) % 4, a, (a + 1) % 4`. Gymnasium sets no time limit; ftql's is the engines' largest,
//! [`MAX_STEPS`].
//!
//! ```
//! use ftql::env::{Environment, cliffwalking::CliffWalking};
//! let env = CliffWalking::default();
//! let s = env.reset(|| 0.5);
//! assert_eq!(s[0], 36.0);
//! let s = env.step(&s, 1, Some(0.5)); // right: into the cliff, back to the start
//! assert_eq!((s[0], env.reward(&s, false, env.rewards())), (36.0, -100.0));
//! ```

use super::MAX_STEPS;
use super::discrete::STATE_NAMES;
use super::discrete::{DiscreteTask, Outcome, Outcomes};
use super::spec::{Environment, Spec};
use crate::error::ConfigError;

pub const ROWS: usize = 4;
pub const COLS: usize = 12;
/// `np.ravel_multi_index((3, 0), (4, 12))`.
pub const START: usize = 36;
/// Gymnasium's `POSITION_MAPPING`: up, right, down, left as (row, col) deltas.
const DELTAS: [(isize, isize); 4] = [(-1, 0), (0, 1), (1, 0), (0, -1)];

/// Gymnasium's `_calculate_transition_prob(position, move)`.
fn outcomes(slippery: bool, s: usize, a: usize) -> Outcomes {
    let (row, col) = ((s / COLS) as isize, (s % COLS) as isize);
    let moves: &[usize] = if slippery {
        &[(a + 3) % 4, a, (a + 1) % 4]
    } else {
        &[a]
    };
    // Python's `1 / len(deltas)`.
    let prob = 1.0 / moves.len() as f64;
    let mut out = [Outcome {
        prob,
        next: 0,
        reward: 0.0,
        terminated: false,
    }; 3];
    for (o, &m) in out.iter_mut().zip(moves) {
        let (dr, dc) = DELTAS[m];
        let r = (row + dr).clamp(0, ROWS as isize - 1) as usize;
        let c = (col + dc).clamp(0, COLS as isize - 1) as usize;
        let cliff = r == ROWS - 1 && (1..COLS - 1).contains(&c);
        (o.next, o.reward, o.terminated) = if cliff {
            (START, -100.0, false)
        } else {
            (r * COLS + c, -1.0, (r, c) == (ROWS - 1, COLS - 1))
        };
    }
    Outcomes::new(&out[..moves.len()])
}

macro_rules! cliff {
    ($(#[$m:meta])* $T:ident, $name:literal, $id:literal, $slippery:literal) => {
        crate::env_params! {
            $(#[$m])*
            pub struct $T {
                params {
                    /// Each move goes the intended or a perpendicular way with probability 1/3.
                    is_slippery: bool = $slippery;
                }
                /// Time limit: Gymnasium sets none; the engines' largest.
                max_steps: u32 = MAX_STEPS;
                /// docs#perturbations's action noise (0: off).
                action_noise: f64 = 0.0;
                /// Always 0: the observation is a state index.
                obs_noise: [f64; 1] = [0.0];
            }
        }

        impl $T {
            fn check_task(&self) -> Result<(), ConfigError> {
                Ok(())
            }
        }

        impl DiscreteTask for $T {
            fn states(&self) -> usize {
                ROWS * COLS
            }
            fn outcomes(&self, s: usize, a: usize) -> Outcomes {
                outcomes(self.is_slippery, s, a)
            }
            fn start_distribution(&self) -> Vec<f64> {
                let mut d = vec![0.0; ROWS * COLS];
                d[START] = 1.0;
                d
            }
            /// `initial_state_distrib` is the start's indicator: any draw picks it.
            fn start(&self, _u: f64) -> usize {
                START
            }
        }

        impl Environment for $T {
            const SPEC: Spec = Spec {
                name: $name,
                gym_id: $id,
                reward_threshold: None,
                state_names: &STATE_NAMES,
                obs_names: &["state"],
            };
            const N_ACTIONS: usize = 4;

            crate::discrete_env_methods!();
        }

        crate::discrete_lane_env!($T, 4);
    };
}

cliff!(
    /// CliffWalking-v1 (docs#toy-text).
    CliffWalking, "cliffwalking", "CliffWalking-v1", false
);
cliff!(
    /// CliffWalkingSlippery-v1: CliffWalking-v1 with `is_slippery = True` (docs#toy-text).
    CliffWalkingSlippery, "cliffwalkingslippery", "CliffWalkingSlippery-v1", true
);
