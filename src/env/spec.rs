//! The environment abstraction every engine is written against (docs#cartpole-and-acrobot).
//!
//! An environment is its *parameters* (gymnax's `EnvParams`, envpool's spec): a `Copy` value that
//! implements [`Environment`]. The per-car state is a plain array of f64 kept apart from it, and
//! the step is a pure function of `(params, state, action)`, written once over [`Real`] so that
//! the scalar reference (`f64`) and the SIMD lanes ([`Lanes`]) compute the same operations in the
//! same order. What differs between tasks is data of the environment: its [`Spec`], state and
//! observation widths, the number of actions, its [`Settings`] and its spaces ([`Space`]). The
//! engines own the stream draws, the step counter, the time limit and auto-reset, once for every
//! task. What a task means to the learners and reports (its success rule, default grid, report
//! words) is not here: it is the task's profile, `ftql::learn::profile`.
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
//! assert_eq!((env.rewards().step, env.rewards().terminal), (1.0, 1.0));
//! ```

use super::CosKind;
use super::params::Param;
use crate::error::ConfigError;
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

/// What a step pays: every step that does not terminate, and the terminating one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rewards {
    pub step: f64,
    pub terminal: f64,
}

/// What a task is called and what it shows (envpool's spec): its names, Gymnasium's registration
/// data and the names of its state and observation components.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spec {
    /// The name `--env` takes, e.g. `cartpole`.
    pub name: &'static str,
    /// Gymnasium's id, e.g. `CartPole-v1`.
    pub gym_id: &'static str,
    /// Gymnasium's `reward_threshold` for this id, where it registers one.
    pub reward_threshold: Option<f64>,
    /// Gymnasium's names of the state components (`ftql replay` column names).
    pub state_names: &'static [&'static str],
    /// Names of the observation components.
    pub obs_names: &'static [&'static str],
}

/// Most state components a reset box bounds (CartPole's and Acrobot's four).
pub const MAX_START: usize = 4;

/// The settings every task shares (docs#perturbations), one struct that the options set and the
/// engines apply: the time limit, the reset box, action and observation noise, and the
/// trigonometry. A task holds them as its own fields (their stored names); [`Environment::settings`]
/// reads them and [`Environment::set_settings`] writes them back, leaving alone what the task does
/// not have (a toy-text task has no reset box and a fixed trigonometry).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings<O> {
    /// The time limit (Gymnasium's `TimeLimit`).
    pub max_steps: u32,
    /// The reset box, one bound per drawn state component.
    pub start: StartBox,
    /// The executed action replaced by a uniform one with this probability (0: off).
    pub action_noise: f64,
    /// The half-width of uniform noise per observation dimension (0: off).
    pub obs_noise: O,
    /// The trigonometry of the dynamics (docs#cartpole-and-acrobot).
    pub trig: CosKind,
}

/// A reset box: `dims` components, each drawn uniformly from `[low, high]`; none when the task
/// draws its start from its own distribution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StartBox {
    low: [f64; MAX_START],
    high: [f64; MAX_START],
    dims: usize,
}

impl StartBox {
    /// The box `[low, high]`, one bound per component (at most [`MAX_START`]).
    pub fn new(low: &[f64], high: &[f64]) -> StartBox {
        assert!(low.len() == high.len() && low.len() <= MAX_START);
        let mut b = StartBox::NONE;
        b.dims = low.len();
        b.low[..b.dims].copy_from_slice(low);
        b.high[..b.dims].copy_from_slice(high);
        b
    }

    /// No box: the task draws its start itself.
    pub const NONE: StartBox = StartBox {
        low: [0.0; MAX_START],
        high: [0.0; MAX_START],
        dims: 0,
    };

    /// How many state components the reset draws from the box.
    pub fn dims(&self) -> usize {
        self.dims
    }

    pub fn low(&self) -> &[f64] {
        &self.low[..self.dims]
    }

    pub fn high(&self) -> &[f64] {
        &self.high[..self.dims]
    }

    /// Every component's lower bound `l` (a flag's one value for every component).
    pub fn set_low(&mut self, l: &[f64]) {
        self.low[..self.dims].copy_from_slice(l);
    }

    pub fn set_high(&mut self, h: &[f64]) {
        self.high[..self.dims].copy_from_slice(h);
    }
}

/// Gymnasium's spaces, computed from a task's parameters; the Python package turns them into
/// `gymnasium.spaces`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Space<O> {
    /// `Box(low, high, dtype=float32)`: unbounded components are infinite.
    Box { low: O, high: O },
    /// `Discrete(n)`: the integers `0..n`.
    Discrete(usize),
}

/// A discrete-action environment as Gymnasium defines it (docs#cartpole-and-acrobot),
/// implemented by its parameters: what it is, its physics on one state, and its spaces. The
/// parameters an option sets come from [`env_params!`](crate::env_params) ([`TaskParams`]); what
/// the learners and reports take from a task (its success rule, grid, report words) is its
/// profile in `learn::profile`. Its SIMD form is [`LaneEnv`]. See the module docs. `Default` is
/// the environment as Gymnasium registers it.
pub trait Environment: TaskParams {
    /// Its names and Gymnasium's registration data.
    const SPEC: Spec;
    const N_ACTIONS: usize;
    /// The state, in f64 as Gymnasium keeps it.
    type State: Vector<f64> + Debug + PartialEq + Send + Sync;
    /// The observation *before* its cast to f32: the agent sees `obs[i] as f32`. Kept in f64 so
    /// that observation noise (docs#perturbations) is added before the cast, and so the lanes can
    /// delay the cast to the discretisation.
    type Obs: Vector<f64> + Debug + PartialEq + Send + Sync;

    /// Every parameter and setting in range; the error names the first that is not (exit 2 at
    /// the CLI).
    fn validate(&self) -> Result<(), ConfigError>;
    /// The settings every task has (docs#perturbations).
    fn settings(&self) -> Settings<Self::Obs>;
    /// Take `s` (what the task has of it).
    fn set_settings(&mut self, s: Settings<Self::Obs>);
    /// The reset, from the learner's stream: one draw per state component in state order
    /// (docs#cartpole-and-acrobot; Mountain Car draws one, docs#mountain-car).
    fn reset(&self, unit: impl FnMut() -> f64) -> Self::State;
    /// One step of the physics. `dyn_u` is the draw of the environment's dynamics noise
    /// (docs#perturbations: Mountain Car's velocity noise, Acrobot's torque noise), `Some`
    /// exactly when [`Environment::dynamics_noisy`].
    fn step(&self, s: &Self::State, action: usize, dyn_u: Option<f64>) -> Self::State;
    /// Whether a step draws a dynamics-noise `u` from the stream.
    fn dynamics_noisy(&self) -> bool {
        false
    }
    /// Whether the episode terminated in state `s` (the goal for Mountain Car and Acrobot, the
    /// fall for CartPole).
    fn terminated(&self, s: &Self::State) -> bool;
    fn rewards(&self) -> Rewards;
    /// The reward of the step that led to `s` (terminating when `terminated`), with `r` this
    /// environment's [`Environment::rewards`] read once by the caller: `r.terminal` on the
    /// terminating step, `r.step` otherwise; the discrete tasks (docs#toy-text) read it from `s`.
    #[inline(always)]
    fn reward(&self, _s: &Self::State, terminated: bool, r: Rewards) -> f64 {
        if terminated { r.terminal } else { r.step }
    }
    /// The observation of `s`, before its f32 cast.
    fn observe(&self, s: &Self::State) -> Self::Obs;
    /// Gymnasium's observation space, computed from the parameters.
    fn observation_space(&self) -> Space<Self::Obs>;
    /// Gymnasium's action space, `Discrete(N_ACTIONS)`.
    fn action_space(&self) -> Space<Self::Obs> {
        Space::Discrete(Self::N_ACTIONS)
    }
    /// The model of a discrete-state task (docs#toy-text), whose observation is the state index;
    /// `None` for the continuous tasks.
    fn as_discrete(&self) -> Option<&dyn super::model::DiscreteTask> {
        None
    }
}

/// The parameters an option can set (docs#parameters), by name: generated for a task by
/// [`env_params!`](crate::env_params), never written by hand.
pub trait TaskParams: Copy + Default + Debug + PartialEq + Send + Sync + 'static {
    /// The parameters, in declaration order.
    const PARAMS: &'static [Param];
    /// A parameter by its name (`None`: not one of [`TaskParams::PARAMS`]; a switch as 1 or 0).
    fn param(&self, name: &str) -> Option<f64>;
    /// Set a parameter by its name; false when it is not one, or a switch is not given 1 or 0.
    fn set_param(&mut self, name: &str, value: f64) -> bool;
    /// Each parameter finite and in its range, the first that is not named.
    fn check_params(&self) -> Result<(), ConfigError>;
}

/// `env` with the trigonometry `trig` (the C library's for Gymnasium-exactness, or the
/// polynomial the lanes share; a toy-text task has none).
pub fn with_trig<E: Environment>(mut env: E, trig: CosKind) -> E {
    let mut s = env.settings();
    s.trig = trig;
    env.set_settings(s);
    env
}

/// The low and high of a [`Space::Box`] (a discrete space's `[0, n - 1]` in its one component).
pub fn space_bounds<O: Vector<f64>>(space: Space<O>) -> (O, O) {
    match space {
        Space::Box { low, high } => (low, high),
        Space::Discrete(n) => (O::splat(0.0), O::splat(n as f64 - 1.0)),
    }
}

/// An environment on N SIMD lanes: the same operations as [`Environment`]'s scalar step, in the
/// same order, with the polynomial trigonometry (the scalar path is the oracle, tested lane for
/// lane).
pub trait LaneEnv: Environment {
    /// The state on N lanes, one vector per component.
    type LaneState<V: Lanes>: Vector<V> + Send + Sync;
    /// The observation on N lanes.
    type LaneObs<V: Lanes>: Vector<V>;
    /// A row of Q values on N lanes, one vector per action, which the batch learner carries from
    /// tick to tick (`[V; N]` with N at least [`Environment::N_ACTIONS`]).
    type Row<V: Lanes>: Vector<V>;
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
    /// [`Environment::reward`] on N lanes: `goal` in the terminated lanes `term`, `step` in the
    /// others.
    #[inline(always)]
    fn reward_lanes<V: Lanes>(_s: &Self::LaneState<V>, term: V, goal: V, step: V) -> V {
        V::select(term, goal, step)
    }
}

/// `1/(1 - gamma)`, the discounted sum of a reward of 1 on every step, rounded to 1e-9 (so that
/// gamma = 0.99 gives 100, not 99.99999999999991); `limit` at gamma = 1 (the time limit's).
pub fn discounted_horizon(gamma: f64, limit: f64) -> f64 {
    if gamma < 1.0 {
        ((1.0 / (1.0 - gamma)).min(1e9) * 1e9).round() / 1e9
    } else {
        limit
    }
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
    for (x, &s) in obs
        .as_mut()
        .iter_mut()
        .zip(env.settings().obs_noise.as_ref())
    {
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
    let p = env.settings().action_noise;
    if p > 0.0 && unit() < p {
        crate::rng::unit_to_index(unit(), E::N_ACTIONS)
    } else {
        chosen
    }
}

/// Whether any of docs#perturbations's per-step noises of `env` is on (each then draws from the stream).
pub fn draws_noise<E: Environment>(env: &E) -> bool {
    let s = env.settings();
    s.action_noise > 0.0 || env.dynamics_noisy() || s.obs_noise.as_ref().iter().any(|&x| x > 0.0)
}
