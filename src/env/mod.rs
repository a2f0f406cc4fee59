//! The environments: Gymnasium's three discrete-action classic-control tasks and its toy-text
//! tasks, each in its own folder with its Gymnasium source named, all behind one abstraction
//! ([`Environment`]).
//!
//! | `--env` | Gymnasium id | module | state | actions |
//! |---|---|---|---|---|
//! | `mountaincar` (default) | `MountainCar-v0` | [`mountaincar`] | 2 | 3 |
//! | `cartpole` | `CartPole-v1` | [`cartpole`] | 4 | 2 |
//! | `acrobot` | `Acrobot-v1` | [`acrobot`] | 4 (observation 6) | 3 |
//! | `frozenlake`, `frozenlake8x8` | `FrozenLake-v1`, `FrozenLake8x8-v1` | [`frozenlake`] | 16, 64 states | 4 |
//! | `cliffwalking`, `cliffwalkingslippery` | `CliffWalking-v1`, `CliffWalkingSlippery-v1` | [`cliffwalking`] | 48 states | 4 |
//! | `taxi` | `Taxi-v4` | [`taxi`] | 500 states | 6 |
//!
//! Each environment is its parameters (a `Copy` value) with a pure step written once over
//! [`Real`](crate::simd::Real) for the scalar reference and the SIMD lanes; [`cos`] holds the
//! trigonometry they share. The toy-text tasks write their known model once ([`model`]) and take
//! the rest from [`discrete`]. [`EnvKind`] is the registry the CLI and study files name them by:
//! adding a task is one folder and one line there.
//!
//! Mountain Car's types stay where they have always been (`ftql::env::Params`, `MountainCar`,
//! ...), re-exported from [`mountaincar`].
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

pub mod acrobot;
pub mod batch_env;
pub mod cartpole;
pub mod cliffwalking;
pub mod cos;
pub mod discrete;
pub mod frozenlake;
pub mod model;
pub mod mountaincar;
pub mod params;
mod registry;
pub mod spec;
pub mod taxi;
pub mod vector_gym;

pub use cos::{CosKind, poly_cos, poly_cos_lanes, poly_sin, poly_sin_lanes};
pub use mountaincar::{
    Action, MountainCar, Params, State, StepOutcome, batch, parse_actions, step_disturbed,
    step_state,
};
pub use params::{MAX_STEPS, Param, ParamKind};
pub use registry::EnvKind;
pub use spec::{
    Environment, LaneEnv, MAX_START, Rewards, Settings, Space, Spec, StartBox, TaskParams, Vector,
    discounted_horizon, draws_noise, executed_action, observe_noisy, space_bounds, with_trig,
};
