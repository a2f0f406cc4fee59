//! Mountain Car, with the semantics of Gymnasium's `MountainCar-v0`
//! (`gymnasium/envs/classic_control/mountain_car.py`, v0.29–1.x; Moore 1990). Its [`Params`]
//! implement [`Environment`] (at the bottom of this file); the hand-tuned kernels the engines
//! have always run are its lanes ([`batch`]).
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
mod scalar;

pub use super::CosKind;
pub use scalar::{MountainCar, StepOutcome, step_disturbed, step_state};

use super::spec::{Environment, LaneEnv, Rewards, Settings, Space, Spec, StartBox, TaskParams};
use crate::simd::Lanes;

use crate::error::ConfigError;
use std::fmt;
use std::str::FromStr;

crate::env_params! {
    /// MountainCar-v0's constants and episode rules, with the parameters an option sets
    /// (docs#parameters, docs#perturbations): the physics the paper's robustness claims perturb,
    /// its two noises and the goal reward. Kept apart from [`State`] so one `Params` can drive
    /// thousands of cars (gymnax/envpool style).
    pub struct Params {
        params {
            /// Push of an action.
            force: f64 = 0.001, if |v| v >= 0.0, ">= 0 (finite)";
            /// Gravity.
            gravity: f64 = 0.0025, if |v| v >= 0.0, ">= 0 (finite)";
            /// Half-width s of a uniform velocity disturbance s(2u-1) added before the clamp (0: off).
            velocity_noise: f64 = 0.0, if |v| v >= 0.0, ">= 0 (finite)";
            /// Half-width of uniform noise on the observed position, true state kept (0: off).
            obs_noise_position: f64 = 0.0, if |v| v >= 0.0, ">= 0 (finite)";
            /// Half-width of uniform noise on the observed velocity, true state kept (0: off).
            obs_noise_velocity: f64 = 0.0, if |v| v >= 0.0, ">= 0 (finite)";
            /// Reward of the terminating step (Gymnasium: -1; the paper's text: 0.5).
            goal_reward: f64 = -1.0, if |_| true, "any finite number";
        }
        min_position: f64 = -1.2;
        max_position: f64 = 0.6;
        max_speed: f64 = 0.07;
        goal_position: f64 = 0.5;
        goal_velocity: f64 = 0.0;
        /// Time limit (Gymnasium's `TimeLimit` wrapper, `max_episode_steps = 200`).
        max_steps: u32 = 200;
        /// Start range of the reset, `position = start_low + (start_high - start_low) * u`
        /// (docs#mountain-car).
        start_low: f64 = -0.6;
        start_high: f64 = -0.4;
        /// docs#perturbations's action noise (0: off).
        action_noise: f64 = 0.0;
        /// Reward of every non-terminating step (Gymnasium: -1).
        step_reward: f64 = -1.0;
        /// Not serialised: a learner's `cos` option sets it.
        #[serde(skip)]
        trig: CosKind = CosKind::Libm;
    }
}

impl Params {
    /// Start position of an episode from one uniform draw `u` in [0, 1), as numpy's
    /// `Generator.uniform(low, high)` computes it: `low + (high - low) * u`, the width in f64
    /// (for the default range one ulp under 0.2; docs#mountain-car).
    ///
    /// ```
    /// let p = ftql::env::Params::default();
    /// assert_eq!(p.start_high - p.start_low, 0.19999999999999996);
    /// assert_eq!(p.start_position(0.5), -0.6 + 0.19999999999999996 * 0.5);
    /// ```
    #[inline]
    pub fn start_position(&self, u: f64) -> f64 {
        self.start_low + (self.start_high - self.start_low) * u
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

impl Environment for Params {
    const SPEC: Spec = Spec {
        name: "mountaincar",
        gym_id: "MountainCar-v0",
        reward_threshold: Some(-110.0),
        state_names: &["position", "velocity"],
        obs_names: &["position", "velocity"],
    };
    const N_ACTIONS: usize = 3;
    type State = [f64; 2];
    type Obs = [f64; 2];

    fn validate(&self) -> Result<(), ConfigError> {
        use crate::error::check_range;
        self.check_params()?;
        let track = |v: f64| (-1.2..=0.6).contains(&v);
        check_range(
            "start-low",
            self.start_low,
            track,
            "-1.2 <= start-low <= 0.6",
        )?;
        check_range(
            "start-high",
            self.start_high,
            track,
            "-1.2 <= start-high <= 0.6",
        )?;
        super::params::check_start(&[self.start_low], &[self.start_high])?;
        super::params::check_max_steps(self.max_steps)?;
        super::params::check_action_noise(self.action_noise)
    }

    /// The reset box is the position's; the observation noise is two of the parameters.
    #[inline]
    fn settings(&self) -> Settings<[f64; 2]> {
        Settings {
            max_steps: self.max_steps,
            start: StartBox::new(&[self.start_low], &[self.start_high]),
            action_noise: self.action_noise,
            obs_noise: [self.obs_noise_position, self.obs_noise_velocity],
            trig: self.trig,
        }
    }

    fn set_settings(&mut self, s: Settings<[f64; 2]>) {
        self.max_steps = s.max_steps;
        (self.start_low, self.start_high) = (s.start.low()[0], s.start.high()[0]);
        self.action_noise = s.action_noise;
        [self.obs_noise_position, self.obs_noise_velocity] = s.obs_noise;
        self.trig = s.trig;
    }

    /// One draw for the position, velocity 0 (docs#mountain-car).
    fn reset(&self, mut unit: impl FnMut() -> f64) -> [f64; 2] {
        [self.start_position(unit()), 0.0]
    }

    #[inline]
    fn step(&self, s: &[f64; 2], action: usize, dyn_u: Option<f64>) -> [f64; 2] {
        let a = Action::from_index(action).expect("action in 0..3");
        let dv = dyn_u.map(|u| self.velocity_noise * (2.0 * u - 1.0));
        let st = step_disturbed(
            self,
            State {
                position: s[0],
                velocity: s[1],
            },
            a,
            dv,
        );
        [st.position, st.velocity]
    }

    #[inline]
    fn terminated(&self, s: &[f64; 2]) -> bool {
        s[0] >= self.goal_position && s[1] >= self.goal_velocity
    }

    fn rewards(&self) -> Rewards {
        Rewards {
            step: self.step_reward,
            terminal: self.goal_reward,
        }
    }

    /// Gymnasium's float32 box: the track and the speed limit.
    fn observation_space(&self) -> Space<[f64; 2]> {
        let f = |v: f64| v as f32 as f64;
        Space::Box {
            low: [f(self.min_position), f(-self.max_speed)],
            high: [f(self.max_position), f(self.max_speed)],
        }
    }

    #[inline]
    fn observe(&self, s: &[f64; 2]) -> [f64; 2] {
        *s
    }

    fn dynamics_noisy(&self) -> bool {
        self.velocity_noise > 0.0
    }
}

impl LaneEnv for Params {
    type LaneState<V: Lanes> = [V; 2];
    type LaneObs<V: Lanes> = [V; 2];
    type Row<V: Lanes> = [V; 3];
    type LaneParams<V: Lanes> = batch::LaneParams<V>;

    fn lane_params<V: Lanes>(&self) -> batch::LaneParams<V> {
        batch::LaneParams::new(self)
    }

    fn set_lane<V: Lanes>(&self, p: &mut batch::LaneParams<V>, i: usize) {
        p.set_lane(i, self);
    }

    #[inline(always)]
    fn step_lanes<V: Lanes>(
        p: &batch::LaneParams<V>,
        s: &mut [V; 2],
        action: V,
        dyn_u: Option<(V, V)>,
    ) -> V {
        let dv = dyn_u.map(|(u, on)| (p.velocity_noise * (V::splat(2.0) * u - V::splat(1.0)), on));
        let (x, v) = batch::step_lanes_disturbed(p, s[0], s[1], action - V::splat(1.0), dv);
        *s = [x, v];
        x.ge(p.goal_position) & v.ge(p.goal_velocity)
    }

    fn reset_lanes<V: Lanes>(&self, mut draw: impl FnMut() -> V) -> [V; 2] {
        [batch::start_positions(self, draw()), V::splat(0.0)]
    }

    #[inline(always)]
    fn observe_lanes<V: Lanes>(_p: &batch::LaneParams<V>, s: &[V; 2]) -> [V; 2] {
        *s
    }
}
