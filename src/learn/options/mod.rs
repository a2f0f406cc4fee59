//! Learner options as users write them, every one optional: the CLI flags of `ftql run`, the
//! tables of a study file and Python's keyword arguments all become an [`Options`], layered with
//! [`Options::over`], and turned into a validated learner by [`Options::to_learner`] — one place
//! for defaults and for the rule that each group of keys belongs to its family.
//!
//! ```
//! use ftql::learn::options::Options;
//! let defaults = Options::from_toml("episodes = 500").unwrap();
//! let variant = Options::from_toml("algo = 'ftql'\nk = 10.0\nmasscart = 2.0\nenv = 'cartpole'").unwrap();
//! let cfg = variant.over(&defaults).to_config().unwrap();
//! assert_eq!(cfg.episodes, 500);
//! assert_eq!(cfg.finite_time.unwrap().k, 10.0);
//! assert_eq!(cfg.finite_time.unwrap().eta, cfg.alpha); // eta defaults to alpha
//! assert!(Options::from_toml("masscart = 'heavy'").is_err());
//! assert!(Options::from_toml("alhpa = 0.2").unwrap_err().contains("alhpa"));
//! let e = Options::from_toml("env = 'acrobot'\nmasscart = 2.0").unwrap().to_config().unwrap_err();
//! assert!(e.to_string().contains("masscart") && e.to_string().contains("acrobot"));
//! ```

// The fields' doc comments are `--help` texts, which tag a flag's family as `[deep]` or
// `[ql, ftql]`: plain text, not links.
#![allow(rustdoc::broken_intra_doc_links)]

mod env_params;
mod learner;
mod resolve;

use super::deep::{NoisyLayers, ObsScale};
use super::perturb::EnvChanges;
use super::{QInit, Reference, Schedule, Target};
use crate::env::{CosKind, EnvKind};
use crate::grid::Grid;
pub use env_params::{EnvParams, StartBound};
pub use learner::Learner;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Which algorithm.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum Algo {
    /// Algorithm 1: tabular Q-learning.
    #[default]
    Ql,
    /// Algorithm 2: finite-time Q-learning.
    Ftql,
    /// DQN (Mnih et al. 2015), Stable-Baselines3's semantics.
    Dqn,
    /// Double DQN (van Hasselt et al. 2016).
    DoubleDqn,
    /// Dueling DQN (Wang et al. 2016).
    DuelingDqn,
    /// Rainbow (Hessel et al. 2018): double, dueling, prioritized replay, n-step, C51, noisy nets.
    Rainbow,
    /// DQN with Algorithm 2's end-of-episode check on its replay rewards (docs#finite-time-deep-learners).
    FtDqn,
    /// Rainbow with Algorithm 2's end-of-episode check (docs#finite-time-deep-learners).
    FtRainbow,
}

impl Algo {
    pub fn is_deep(self) -> bool {
        !matches!(self, Algo::Ql | Algo::Ftql)
    }

    /// Whether the algorithm takes Algorithm 2's options (`k`, `r`, `r-star`, `eta`, `target`,
    /// `reference`).
    pub fn is_finite_time(self) -> bool {
        matches!(self, Algo::Ftql | Algo::FtDqn | Algo::FtRainbow)
    }
}

/// Named settings of the deep learners.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// rl-baselines3-zoo's tuned MountainCar-v0 DQN (the default of the deep learners).
    Zoo,
}

const TABULAR_ALGOS: &str = "ql or ftql";
const DEEP_ALGOS: &str = "dqn, double-dqn, dueling-dqn, rainbow, ft-dqn or ft-rainbow";
const FT_ALGOS: &str = "ftql, ft-dqn or ft-rainbow";

// `--help`'s headings and parsers (the `cli` feature's).
#[cfg(feature = "cli")]
const ENVS: &str = "Environments (--env; a parameter of another environment is refused)";
#[cfg(feature = "cli")]
const FT: &str = "Algorithm 2 (--algo ftql, ft-dqn, ft-rainbow)";
#[cfg(feature = "cli")]
const DEEP: &str =
    "Deep learners (--algo dqn, double-dqn, dueling-dqn, rainbow, ft-dqn, ft-rainbow)";
#[cfg(feature = "cli")]
const RAINBOW: &str = "Rainbow's parts, switches of any deep learner (docs#rainbow)";
#[cfg(feature = "cli")]
const PERTURB: &str = "Perturbations, docs#perturbations (--algo ql, ftql; all off by default)";

/// Hidden layer widths (`--net 256,256`; an alias, so that clap reads one comma-separated value).
pub type Widths = Vec<usize>;
/// A list of numbers (`--grid-low -1,-2`; an alias for the same reason).
pub type Floats = Vec<f64>;

#[cfg(feature = "cli")]
fn net_arg(s: &str) -> Result<Widths, String> {
    super::deep::parse_net(s).map_err(|e| e.to_string())
}

#[cfg(feature = "cli")]
fn list_arg(s: &str) -> Result<Floats, String> {
    s.split(',')
        .map(|t| {
            t.trim().parse::<f64>().map_err(|_| {
                format!("'{t}' is not a number (a list is comma-separated, e.g. 0.1,0.2)")
            })
        })
        .collect()
}

/// Every learner option, each optional (absent = inherit, then the family's default): the flags of
/// `ftql run` (each field's doc comment is its `--help`), the keys of a study file and Python's
/// keyword arguments, in one declaration per group. An environment's physics parameters are
/// declared in its folder ([`EnvParams`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
pub struct Options {
    #[serde(flatten)]
    #[cfg_attr(feature = "cli", command(flatten))]
    pub common: CommonOptions,
    #[serde(flatten)]
    #[cfg_attr(feature = "cli", command(flatten))]
    pub tabular: TabularOptions,
    #[serde(flatten)]
    #[cfg_attr(feature = "cli", command(flatten))]
    pub finite_time: FiniteTimeOptions,
    #[serde(flatten)]
    #[cfg_attr(feature = "cli", command(flatten))]
    pub deep: DeepOptions,
    /// Last: it takes the keys the groups do not, and refuses any that is no environment's.
    #[serde(flatten)]
    #[cfg_attr(feature = "cli", command(flatten))]
    pub params: EnvParams,
}

/// The options of every learner.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
pub struct CommonOptions {
    /// Algorithm: ql (Algorithm 1), ftql (Algorithm 2), or a deep learner: dqn, double-dqn,
    /// dueling-dqn (Stable-Baselines3 semantics), rainbow (all six parts, tuned), ft-dqn and
    /// ft-rainbow (with Algorithm 2's check on the replay rewards).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, value_enum))]
    pub algo: Option<Algo>,
    /// The environment, by name or Gymnasium id: mountaincar (MountainCar-v0, the paper's, the
    /// default), cartpole, acrobot, or a toy-text task (frozenlake, frozenlake8x8, cliffwalking,
    /// cliffwalkingslippery, taxi; the tabular learners only, for now).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, value_enum, help_heading = ENVS))]
    pub env: Option<EnvKind>,
    /// Discount factor gamma.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long))]
    pub gamma: Option<f64>,
    /// Number of episodes M; for deep learners an optional second budget beside
    /// --total-steps (whichever ends first).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long))]
    pub episodes: Option<u32>,
    /// Window length w for A, B, C (ql, ftql: at most --episodes, and a shorter run's length when
    /// not set).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long))]
    pub window: Option<u32>,
    /// Cosine of the dynamics: poly (the engines' shared polynomial, within 1e-12 of Gymnasium)
    /// or libm (Gymnasium-exact; scalar engine).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long))]
    pub cos: Option<CosKind>,
    /// Greedy evaluation episodes of the final policy, from start states of a
    /// separate stream (ql, ftql: 100 with --robustness).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long))]
    pub eval_episodes: Option<u32>,
    /// Also evaluate the final policy, without retraining, under its environment's four
    /// perturbations (docs#perturbations; success rate under each; `ftql envs` lists them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, num_args = 0..=1, default_missing_value = "true", value_name = "BOOL"))]
    pub robustness: Option<bool>,
}

/// The tabular learners' options (`ql`, `ftql`; docs#tabular-learners), with the perturbations of docs#perturbations.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
pub struct TabularOptions {
    /// [ql, ftql] Learning rate alpha.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long))]
    pub alpha: Option<f64>,
    /// [ql, ftql] Initial exploration rate epsilon0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long))]
    pub epsilon: Option<f64>,
    /// [ql, ftql] Epsilon schedule: linear (epsilon -= epsilon0/M after each episode) or constant.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, value_enum))]
    pub schedule: Option<Schedule>,
    /// [ql, ftql] Initial Q values: zero (the paper's) or uniform in [-1, 1) (the tutorial's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, value_enum))]
    pub q_init: Option<QInit>,
    /// [ql, ftql] Discretisation: tutorial (Mountain Car's 19 x 15 rounding grid) or uniform bins,
    /// one count per observation dimension, e.g. 40x30.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long))]
    pub grid: Option<Grid>,
    /// [ql, ftql] Lower bounds of a uniform grid's box, one per observation dimension,
    /// comma-separated.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, value_name = "LOW,..", value_parser = list_arg, allow_hyphen_values = true, help_heading = ENVS))]
    pub grid_low: Option<Floats>,
    /// [ql, ftql] Upper bounds of a uniform grid's box (see --grid-low).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, value_name = "HIGH,..", value_parser = list_arg, allow_hyphen_values = true, help_heading = ENVS))]
    pub grid_high: Option<Floats>,
    /// The start table of --q-init file: float64 .npy of shape (N, M, 3) for an NxM grid
    /// ((19, 15, 3) for the tutorial grid; in general the grid's counts then the actions), C
    /// order, as numpy.save writes it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, value_name = "FILE.npy", help_heading = PERTURB))]
    pub q_file: Option<PathBuf>,
    /// Lower end of the start range (Mountain Car: -1.2..=0.6). CartPole and Acrobot: one value for
    /// every state component or one per component, comma-separated.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true, allow_hyphen_values = true, help_heading = PERTURB))]
    pub start_low: Option<StartBound>,
    /// Upper end of the start range (start-low..; Mountain Car: ..=0.6). CartPole and Acrobot: as
    /// --start-low.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true, allow_hyphen_values = true, help_heading = PERTURB))]
    pub start_high: Option<StartBound>,
    /// Time limit of an episode in steps, 1..=1000000.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, help_heading = PERTURB))]
    pub max_steps: Option<u32>,
    /// Probability p (0..=1) that the executed action is replaced by a uniform one; the learner
    /// updates the action it chose.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, help_heading = PERTURB))]
    pub action_noise: Option<f64>,
    /// [ql, ftql] Half-widths >= 0 of uniform noise on each observed dimension (Mountain Car: position, velocity),
    /// comma-separated (true state kept).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, value_name = "S,..", value_parser = list_arg, help_heading = ENVS))]
    pub obs_noise: Option<Floats>,
    /// Change the environment after episode E (1..episodes), with --shift.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, value_name = "E", help_heading = PERTURB))]
    pub shift_at: Option<u32>,
    /// The changed values, name=value[,name=value...].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, value_name = "NAME=VALUE,..", allow_hyphen_values = true, help_heading = PERTURB))]
    pub shift: Option<EnvChanges>,
    /// Damage the policy after episode E (1..episodes): every Q entry += S(2u-1), with --perturb-q.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, value_name = "E", help_heading = PERTURB))]
    pub perturb_at: Option<u32>,
    /// Size S > 0 of the damage of --perturb-at.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, value_name = "S", help_heading = PERTURB))]
    pub perturb_q: Option<f64>,
}

/// Algorithm 2's options (`ftql`, `ft-dqn`, `ft-rainbow`; docs#algorithm-2).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
pub struct FiniteTimeOptions {
    /// [ftql, ft-*] Gain k of the finite-time condition.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, help_heading = FT))]
    pub k: Option<f64>,
    /// [ftql, ft-*] Exponent r.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, help_heading = FT))]
    pub r: Option<f64>,
    /// [ftql, ft-*] Optimal return R* (the default is the paper's, which real returns never reach).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, help_heading = FT))]
    pub r_star: Option<f64>,
    /// [ftql, ft-*] Step size eta of the correction, any finite number (ftql: alpha unless set; ft-dqn,
    /// ft-rainbow: in reward units).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, help_heading = FT))]
    pub eta: Option<f64>,
    /// [ftql, ft-*] Entries corrected: last (the episode's last state-action pair, or its last reward) or episode (every visit or step, by 1/T).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, value_enum, help_heading = FT))]
    pub target: Option<Target>,
    /// [ftql, ft-*] Reference return after a correction: corrected (R_hat) or observed (R_t).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, value_enum, help_heading = FT))]
    pub reference: Option<Reference>,
}

/// The deep learners' options (docs#dqn, docs#rainbow), Stable-Baselines3's names.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
pub struct DeepOptions {
    /// [deep] Named settings; zoo (rl-baselines3-zoo's tuned DQN for each task) is the default and
    /// the values shown below.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, value_enum, help_heading = DEEP))]
    pub preset: Option<Preset>,
    /// [deep] Hidden layer widths, comma-separated (1 to 8 layers, each 1..=4096).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, value_parser = net_arg, help_heading = DEEP))]
    pub net: Option<Widths>,
    /// [deep] Adam learning rate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, help_heading = DEEP))]
    pub lr: Option<f64>,
    /// [deep] Adam epsilon (PyTorch's default; SB3's DQN passes none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, help_heading = DEEP))]
    pub adam_eps: Option<f64>,
    /// [deep] Transitions per gradient step (at most --buffer-size).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, help_heading = DEEP))]
    pub batch_size: Option<usize>,
    /// [deep] Replay buffer capacity.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, help_heading = DEEP))]
    pub buffer_size: Option<usize>,
    /// [deep] Environment steps of random actions before training (0..=total-steps).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, help_heading = DEEP))]
    pub learning_starts: Option<u64>,
    /// [deep] Train every N environment steps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, help_heading = DEEP))]
    pub train_freq: Option<u64>,
    /// [deep] Gradient steps per training (0..=10000, or -1: as many as the environment steps
    /// since the last training, SB3's -1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, help_heading = DEEP))]
    pub gradient_steps: Option<i64>,
    /// [deep] Hard target-network copy every N environment steps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, help_heading = DEEP))]
    pub target_update_interval: Option<u64>,
    /// [deep] Share of --total-steps over which epsilon falls linearly.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, help_heading = DEEP))]
    pub exploration_fraction: Option<f64>,
    /// [deep] Epsilon at the start (0 with noisy nets unless set).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, help_heading = DEEP))]
    pub initial_eps: Option<f64>,
    /// [deep] Epsilon after the decay (0 with noisy nets unless set).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, help_heading = DEEP))]
    pub final_eps: Option<f64>,
    /// [deep] Gradient clipping by global norm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, help_heading = DEEP))]
    pub max_grad_norm: Option<f64>,
    /// [deep] Environment-step budget.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, help_heading = DEEP))]
    pub total_steps: Option<u64>,
    /// [deep] Network input: none (the f32 observation) or unit (the box mapped to [-1, 1]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, value_enum, help_heading = DEEP))]
    pub obs_scale: Option<ObsScale>,
    /// [deep] Double DQN's target: the online network picks the next action (--double,
    /// --double=false).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, num_args = 0..=1, default_missing_value = "true", value_name = "BOOL", help_heading = RAINBOW))]
    pub double: Option<bool>,
    /// [deep] Dueling head, Q = V + A - mean A (per atom with --c51).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, num_args = 0..=1, default_missing_value = "true", value_name = "BOOL", help_heading = RAINBOW))]
    pub dueling: Option<bool>,
    /// [deep] Prioritized replay (proportional, sum tree).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, num_args = 0..=1, default_missing_value = "true", value_name = "BOOL", help_heading = RAINBOW))]
    pub per: Option<bool>,
    /// [deep] Priority exponent alpha.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, help_heading = RAINBOW))]
    pub per_alpha: Option<f64>,
    /// [deep] Importance-sampling exponent at the start, annealed linearly to 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, help_heading = RAINBOW))]
    pub per_beta0: Option<f64>,
    /// [deep] Added to |delta| before the exponent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, help_heading = RAINBOW))]
    pub per_eps: Option<f64>,
    /// [deep] n-step returns (1: the one-step target).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, value_name = "N", help_heading = RAINBOW))]
    pub n_step: Option<u32>,
    /// [deep] Distributional head C51 (a softmax over --atoms returns per action).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, num_args = 0..=1, default_missing_value = "true", value_name = "BOOL", help_heading = RAINBOW))]
    pub c51: Option<bool>,
    /// [deep] Atoms of the C51 support.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, help_heading = RAINBOW))]
    pub atoms: Option<u32>,
    /// [deep] Lowest atom, below --v-max. Unless set, the support is the task's range of
    /// discounted returns at this gamma (Mountain Car: [-1/(1 - gamma), 0]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true, help_heading = RAINBOW))]
    pub v_min: Option<f64>,
    /// [deep] Highest atom (see --v-min).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true, help_heading = RAINBOW))]
    pub v_max: Option<f64>,
    /// [deep] Noisy nets (factorised Gaussian); epsilon is then 0 unless set. rainbow --noisy=false
    /// explores with the zoo's epsilon instead.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, num_args = 0..=1, default_missing_value = "true", value_name = "BOOL", help_heading = RAINBOW))]
    pub noisy: Option<bool>,
    /// [deep] Initial noise scale sigma0 of noisy layers (sigma = sigma0/sqrt(fan_in)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, help_heading = RAINBOW))]
    pub noisy_sigma0: Option<f64>,
    /// [deep] Which layers are noisy: heads (the output, or value and advantage) or all.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "cli", arg(long, value_enum, help_heading = RAINBOW))]
    pub noisy_layers: Option<NoisyLayers>,
}
