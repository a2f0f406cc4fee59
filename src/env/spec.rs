//! The environment abstraction every engine is written against (docs#cartpole-and-acrobot).
//!
//! An environment is its *parameters* (gymnax's `EnvParams`, envpool's spec): a `Copy` value that
//! implements [`Environment`]. The per-car state is a plain array of f64 kept apart from it, and
//! the step is a pure function of `(params, state, action)`, written once over [`Real`] so that
//! the scalar reference (`f64`) and the SIMD lanes ([`Lanes`]) compute the same operations in the
//! same order. What differs between tasks is data of the environment: state and observation
//! widths, the number of actions, the reset box, the time limit, the success rule (docs#success) and the
//! default grid (docs#tabular-learners). The engines own the stream draws, the step counter, the time limit and
//! auto-reset, once for every task.
//!
//! ```
//! use ftql::env::Environment;
//! use ftql::env::cartpole::CartPole;
//! let env = CartPole::default();
//! let mut u = [0.5, 0.5, 0.5, 0.5].into_iter();
//! let s = env.reset(&mut || u.next().unwrap());
//! assert_eq!(s, [0.0; 4]); // the middle of uniform(-0.05, 0.05), four times
//! let s = env.step(&s, 1, None);
//! assert!(s[1] > 0.0 && !env.terminated(&s)); // action 1 pushes right
//! assert_eq!(env.rewards(), (1.0, 1.0));
//! ```

use super::CosKind;
use crate::error::{ConfigError, check_finite, check_range};
use crate::grid::{Bounds, Grid};
use crate::simd::Lanes;
#[cfg(doc)]
use crate::simd::Real;
use std::fmt::Debug;

/// A fixed-width array of numbers, the shape of states and observations.
pub trait Vector<T: Copy>: Copy + AsRef<[T]> + AsMut<[T]> {
    /// Every component `x`.
    fn splat(x: T) -> Self;
}

impl<T: Copy, const N: usize> Vector<T> for [T; N] {
    #[inline(always)]
    fn splat(x: T) -> Self {
        [x; N]
    }
}

/// A discrete-action environment as Gymnasium defines it (docs#cartpole-and-acrobot), implemented by its
/// parameters. See the module docs.
/// `Default` is the environment as Gymnasium registers it.
pub trait Environment: Copy + Default + Debug + PartialEq + Send + Sync + 'static {
    /// The name `--env` takes, e.g. `cartpole`.
    const NAME: &'static str;
    /// Gymnasium's id, e.g. `CartPole-v1`.
    const GYM_ID: &'static str;
    const N_ACTIONS: usize;
    /// Gymnasium's names of the state components (`ftql replay` column names).
    const STATE_NAMES: &'static [&'static str];
    /// Names of the observation components.
    const OBS_NAMES: &'static [&'static str];
    /// The state, in f64 as Gymnasium keeps it.
    type State: Vector<f64> + Debug + PartialEq + Send + Sync;
    /// The observation *before* its cast to f32: the agent sees `obs[i] as f32`. Kept in f64 so
    /// that observation noise (docs#perturbations) is added before the cast, and so the lanes can delay the
    /// cast to the discretisation.
    type Obs: Vector<f64> + Debug + PartialEq + Send + Sync;
    /// The state on N lanes, one vector per component.
    type LaneState<V: Lanes>: Vector<V>;
    /// The observation on N lanes.
    type LaneObs<V: Lanes>: Vector<V>;

    /// Episode time limit (Gymnasium's `TimeLimit`; an option, docs#perturbations).
    fn max_steps(&self) -> u32;
    /// The trigonometry of the dynamics (docs#cartpole-and-acrobot: the C library's for Gymnasium-exactness, or the
    /// polynomial the lanes share).
    fn trig(&self) -> CosKind;
    /// A copy using another trigonometry.
    fn with_trig(self, trig: CosKind) -> Self;
    /// The reset, from the learner's stream: one draw per state component in state order
    /// (docs#cartpole-and-acrobot; Mountain Car draws one, docs#mountain-car).
    fn reset(&self, unit: impl FnMut() -> f64) -> Self::State;
    /// One step of the physics. `dyn_u` is the draw of the environment's dynamics noise (docs#perturbations:
    /// Mountain Car's velocity noise, Acrobot's torque noise), `Some` exactly when
    /// [`Environment::dynamics_noisy`].
    fn step(&self, s: &Self::State, action: usize, dyn_u: Option<f64>) -> Self::State;
    /// Whether the episode terminated in state `s` (the goal for Mountain Car and Acrobot, the
    /// fall for CartPole).
    fn terminated(&self, s: &Self::State) -> bool;
    /// `(reward of a step that does not terminate, reward of the terminating step)`.
    fn rewards(&self) -> (f64, f64);
    /// The observation of `s`, before its f32 cast.
    fn observe(&self, s: &Self::State) -> Self::Obs;
    /// Whether a step draws a dynamics-noise `u` from the stream.
    fn dynamics_noisy(&self) -> bool {
        false
    }
    /// docs#success: whether an episode with return `ret` that ended after `steps` steps (by termination
    /// when `terminated`) is a success.
    fn success(&self, ret: f64, terminated: bool, steps: u32) -> bool;
    /// The box of a uniform grid by default (docs#tabular-learners).
    fn grid_bounds(&self) -> Bounds;
    /// The grid of the tabular learners by default (docs#tabular-learners).
    fn default_grid(&self) -> Grid;
    /// docs#perturbations's action noise `p`: after the agent chose, one draw; if below `p`, a second draw
    /// picks the executed action uniformly (0: off, draws nothing).
    fn action_noise(&self) -> f64;
    /// docs#perturbations's observation noise, the half-width per observation dimension (0: off).
    fn obs_noise(&self) -> Self::Obs;

    /// The lanes' copy of the parameters (splatted once, outside the hot loop).
    type LaneParams<V: Lanes>: Copy + Send + Sync;
    fn lane_params<V: Lanes>(&self) -> Self::LaneParams<V>;
    /// Set lane `i` of `p` to this environment's values, the other lanes keep theirs (a shift
    /// during training reaches lanes one by one).
    fn set_lane<V: Lanes>(&self, p: &mut Self::LaneParams<V>, i: usize);
    /// One step on N lanes, the same operations as [`Environment::step`] with the polynomial
    /// trigonometry; `action` holds small integers as f64; `dyn_u` the lanes' draws and the mask
    /// of the lanes that drew. Returns the terminated mask.
    fn step_lanes<V: Lanes>(
        p: &Self::LaneParams<V>,
        s: &mut Self::LaneState<V>,
        action: V,
        dyn_u: Option<(V, V)>,
    ) -> V;
    /// [`Environment::reset`] on N lanes: `draw` yields the next uniform draw of every lane (the
    /// caller decides which lanes' streams advance), called as often, and for the same
    /// components, as the scalar reset draws.
    fn reset_lanes<V: Lanes>(&self, draw: impl FnMut() -> V) -> Self::LaneState<V>;
    /// The observation on N lanes (before the f32 cast), as [`Environment::observe`].
    fn observe_lanes<V: Lanes>(p: &Self::LaneParams<V>, s: &Self::LaneState<V>)
    -> Self::LaneObs<V>;
}

/// What the agent sees of `state` (before the f32 cast), with docs#perturbations's observation noise drawn
/// in observation order for the dimensions that have it (nothing drawn when off).
#[inline]
pub fn observe_noisy<E: Environment>(
    env: &E,
    state: &E::State,
    mut unit: impl FnMut() -> f64,
) -> E::Obs {
    let mut obs = env.observe(state);
    for (x, &s) in obs.as_mut().iter_mut().zip(env.obs_noise().as_ref()) {
        if s > 0.0 {
            *x += s * (2.0 * unit() - 1.0);
        }
    }
    obs
}

/// The executed action after the agent chose `chosen` (docs#perturbations: the test, then the pick
/// `floor(n_actions * u)` only when it fires; nothing drawn when `p = 0`).
#[inline]
pub fn executed_action<E: Environment>(
    env: &E,
    chosen: usize,
    mut unit: impl FnMut() -> f64,
) -> usize {
    let p = env.action_noise();
    if p > 0.0 && unit() < p {
        crate::rng::unit_to_index(unit(), E::N_ACTIONS)
    } else {
        chosen
    }
}

/// Checks shared by the environments' parameter validation: each value finite and inside its
/// range (the error names the key and the range), the start box non-empty, the time limit and the
/// noises in range.
pub(crate) fn check_common(
    max_steps: u32,
    start_low: &[f64],
    start_high: &[f64],
    action_noise: f64,
    obs_noise: &[f64],
) -> Result<(), ConfigError> {
    if !(1..=1_000_000).contains(&max_steps) {
        return Err(ConfigError::OutOfRange {
            name: "max-steps",
            value: max_steps.to_string(),
            allowed: "1..=1000000",
        });
    }
    for (&l, &h) in start_low.iter().zip(start_high) {
        check_finite("start-low", l)?;
        check_finite("start-high", h)?;
        if l > h {
            return Err(ConfigError::Invalid {
                name: "start-low",
                value: l.to_string(),
                reason: format!("the start range is empty: start-low must be <= start-high ({h})"),
            });
        }
    }
    check_range(
        "action-noise",
        action_noise,
        |v| (0.0..=1.0).contains(&v),
        "0 <= p <= 1",
    )?;
    for &s in obs_noise {
        check_range("obs-noise", s, |v| v >= 0.0, ">= 0 (finite) per dimension")?;
    }
    Ok(())
}

/// Whether any of docs#perturbations's per-step noises of `env` is on (each then draws from the stream).
pub fn draws_noise<E: Environment>(env: &E) -> bool {
    env.action_noise() > 0.0
        || env.dynamics_noisy()
        || env.obs_noise().as_ref().iter().any(|&s| s > 0.0)
}
