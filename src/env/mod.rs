//! Mountain Car, with the semantics of Gymnasium's `MountainCar-v0`
//! (`gymnasium/envs/classic_control/mountain_car.py`, v0.29–1.x).
//!
//! The physics is kept as a pure function of `(params, state, action)` ([`step_state`]), apart from the
//! bookkeeping an episode needs (step counter, time limit, reward), which lives in [`MountainCar`].
//! That split is what lets the batch engine reuse the same definition lane by lane.
//!
//! ```
//! use ftql::env::{Action, MountainCar, Params};
//! let mut car = MountainCar::new(Params::default());
//! car.reset_to(-0.5, 0.0);
//! let out = car.step(Action::Right);
//! assert_eq!(out.reward, -1.0);
//! assert!(!out.terminated && !out.truncated);
//! assert!(car.state().velocity > 0.0);
//! ```

pub mod batch;
pub mod cos;
mod scalar;

pub use cos::CosKind;
pub use scalar::{MountainCar, StepOutcome, step_state};

use crate::error::ConfigError;
use std::fmt;
use std::str::FromStr;

/// Fixed physical constants and episode rules. Kept apart from [`State`] so one `Params` can drive
/// thousands of cars (gymnax/envpool style).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    pub force: f64,
    pub gravity: f64,
    pub min_position: f64,
    pub max_position: f64,
    pub max_speed: f64,
    pub goal_position: f64,
    pub goal_velocity: f64,
    /// Time limit (Gymnasium's `TimeLimit` wrapper, `max_episode_steps = 200`).
    pub max_steps: u32,
    /// Reward of every non-terminating step (Gymnasium: -1).
    pub step_reward: f64,
    /// Reward of the terminating step. Gymnasium gives -1; the paper's text says 0.5 (SPEC option
    /// `goal_reward`).
    pub goal_reward: f64,
    pub cos: CosKind,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            force: 0.001,
            gravity: 0.0025,
            min_position: -1.2,
            max_position: 0.6,
            max_speed: 0.07,
            goal_position: 0.5,
            goal_velocity: 0.0,
            max_steps: 200,
            step_reward: -1.0,
            goal_reward: -1.0,
            cos: CosKind::Libm,
        }
    }
}

impl Params {
    /// Defaults with a different reward for the terminating step.
    pub fn with_goal_reward(goal_reward: f64) -> Result<Self, ConfigError> {
        crate::error::check_finite("goal-reward", goal_reward)?;
        Ok(Params {
            goal_reward,
            ..Params::default()
        })
    }

    /// Start position of an episode from one uniform draw `u` in [0, 1): SPEC §1 writes it as
    /// `-0.6 + 0.2 * u` (numpy's `uniform(-0.6, -0.4)` computes `0.2` as `-0.4 - -0.6`, which is
    /// one ulp smaller; we follow SPEC's literal so every engine agrees).
    #[inline]
    pub fn start_position(&self, u: f64) -> f64 {
        -0.6 + 0.2 * u
    }
}

/// Physical state, in f64 as Gymnasium keeps it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    pub position: f64,
    pub velocity: f64,
}

impl State {
    /// What the agent sees: Gymnasium returns the state as `float32`.
    #[inline]
    pub fn observation(&self) -> [f32; 2] {
        [self.position as f32, self.velocity as f32]
    }
}

/// The three discrete actions of MountainCar-v0.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Action {
    Left = 0,
    Idle = 1,
    Right = 2,
}

impl Action {
    pub const ALL: [Action; 3] = [Action::Left, Action::Idle, Action::Right];

    #[inline]
    pub fn index(self) -> usize {
        self as usize
    }

    /// `action - 1` as Gymnasium computes it (an int times a float in Python).
    #[inline]
    pub fn push(self) -> f64 {
        (self as i32 - 1) as f64
    }

    #[inline]
    pub fn from_index(i: usize) -> Option<Action> {
        Action::ALL.get(i).copied()
    }
}

impl fmt::Display for Action {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", *self as u8)
    }
}

/// An action list as `ftql replay` reads it: actions `0`, `1`, `2` separated by commas and/or white
/// space. The error names the first bad action by its position (from 1).
pub fn parse_actions(text: &str) -> Result<Vec<Action>, String> {
    text.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .enumerate()
        .map(|(i, t)| {
            t.parse::<Action>()
                .map_err(|e| format!("action #{} : {e}", i + 1))
        })
        .collect()
}

impl FromStr for Action {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim() {
            "0" => Ok(Action::Left),
            "1" => Ok(Action::Idle),
            "2" => Ok(Action::Right),
            other => Err(format!(
                "unknown action '{other}': allowed actions are 0, 1, 2"
            )),
        }
    }
}
