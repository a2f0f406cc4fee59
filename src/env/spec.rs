//! The environment abstraction every engine is written against (SPEC-ENVS E1–E3).
//!
//! An environment is its *parameters* (gymnax's `EnvParams`, envpool's spec): a `Copy` value that
//! implements [`Environment`]. The per-car state is a plain array of f64 kept apart from it, and
//! the step is a pure function of `(params, state, action)`, written once over [`Real`] so that
//! the scalar reference (`f64`) and the SIMD lanes ([`Lanes`]) compute the same operations in the
//! same order. What differs between tasks is data of the environment: state and observation
//! widths, the number of actions, the reset box, the time limit, the success rule (E2) and the
//! default grid (E3). The engines own the stream draws, the step counter, the time limit and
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

/// A discrete-action environment as Gymnasium defines it (SPEC-ENVS E1), implemented by its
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
    /// that observation noise (SPEC §8) is added before the cast, and so the lanes can delay the
    /// cast to the discretisation.
    type Obs: Vector<f64> + Debug + PartialEq + Send + Sync;
    /// The state on N lanes, one vector per component.
    type LaneState<V: Lanes>: Vector<V>;
    /// The observation on N lanes.
    type LaneObs<V: Lanes>: Vector<V>;

    /// Episode time limit (Gymnasium's `TimeLimit`; an option, SPEC §8).
    fn max_steps(&self) -> u32;
    /// The trigonometry of the dynamics (E1: the C library's for Gymnasium-exactness, or the
    /// polynomial the lanes share).
    fn trig(&self) -> CosKind;
    /// A copy using another trigonometry.
    fn with_trig(self, trig: CosKind) -> Self;
    /// The reset, from the learner's stream: one draw per state component in state order
    /// (E1; Mountain Car draws one, SPEC §1).
    fn reset(&self, unit: &mut dyn FnMut() -> f64) -> Self::State;
    /// One step of the physics. `dyn_u` is the draw of the environment's dynamics noise (SPEC §8:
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
    /// E2: whether an episode with return `ret` that ended after `steps` steps (by termination
    /// when `terminated`) is a success.
    fn success(&self, ret: f64, terminated: bool, steps: u32) -> bool;
    /// The return of an episode that fails at the time limit (the "never" line of the figures):
    /// Mountain Car -200, Acrobot -500; CartPole fails by falling, any return below 500.
    fn fail_return(&self) -> f64;

    /// The lanes' copy of the parameters (splatted once, outside the hot loop).
    type LaneParams<V: Lanes>: Copy + Send + Sync;
    fn lane_params<V: Lanes>(&self) -> Self::LaneParams<V>;
    /// One step on N lanes, the same operations as [`Environment::step`] with the polynomial
    /// trigonometry; `action` holds small integers as f64; `dyn_u` the lanes' draws and the mask
    /// of the lanes that drew. Returns the terminated mask.
    fn step_lanes<V: Lanes>(
        p: &Self::LaneParams<V>,
        s: &mut Self::LaneState<V>,
        action: V,
        dyn_u: Option<(V, V)>,
    ) -> V;
    /// The observation on N lanes (before the f32 cast), as [`Environment::observe`].
    fn observe_lanes<V: Lanes>(p: &Self::LaneParams<V>, s: &Self::LaneState<V>)
    -> Self::LaneObs<V>;
}

/// The f32 observation the agent sees (Gymnasium's `float32` array).
pub fn obs_f32<E: Environment>(obs: &E::Obs) -> Vec<f32> {
    obs.as_ref().iter().map(|&x| x as f32).collect()
}
