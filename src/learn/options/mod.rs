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

pub mod declare;
mod env_params;
mod learner;
mod resolve;

pub use super::deep::{DeepOptions, Preset};
pub use super::ftql::FiniteTimeOptions;
pub use super::tabular::TabularOptions;
use crate::env::{CosKind, EnvKind};
#[cfg(feature = "cli")]
use declare::ENVS;
pub use declare::{Floats, Widths};
pub use env_params::{EnvParams, StartBound};
pub use learner::Learner;
use serde::{Deserialize, Serialize};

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

const TABULAR_ALGOS: &str = "ql or ftql";
const DEEP_ALGOS: &str = "dqn, double-dqn, dueling-dqn, rainbow, ft-dqn or ft-rainbow";
const FT_ALGOS: &str = "ftql, ft-dqn or ft-rainbow";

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

crate::options_group! {
    /// The options of every learner.
    #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
    #[cfg_attr(feature = "cli", derive(clap::Args))]
    pub struct CommonOptions;

    /// Algorithm: ql (Algorithm 1), ftql (Algorithm 2), or a deep learner. The deep learners:
    /// dqn, double-dqn, dueling-dqn (Stable-Baselines3 semantics), rainbow (all six parts,
    /// tuned), ft-dqn and ft-rainbow (with Algorithm 2's check on the replay rewards).
    flag algo: Algo; arg(value_enum),
    /// The environment, by name or Gymnasium id. mountaincar (MountainCar-v0, the paper's, the
    /// default), cartpole, acrobot, or a toy-text task (frozenlake, frozenlake8x8, cliffwalking,
    /// cliffwalkingslippery, taxi).
    flag env: EnvKind; arg(value_enum, help_heading = ENVS),
    /// Discount factor gamma.
    flag gamma: f64,
    /// Number of episodes M. For deep learners an optional second budget beside
    /// --total-steps (whichever ends first).
    flag episodes: u32,
    /// Window length w for A, B, C. ql, ftql: at most --episodes, and a shorter run's length
    /// when not set.
    flag window: u32,
    /// Cosine of the dynamics: poly or libm. poly is the engines' shared polynomial, within
    /// 1e-12 of Gymnasium; libm is Gymnasium-exact (the scalar engine).
    flag cos: CosKind,
    /// Greedy evaluation episodes of the final policy. From start states of a separate stream
    /// (ql, ftql: 100 with --robustness).
    flag eval_episodes: u32,
    /// Also evaluate the final policy under its environment's four perturbations. Without
    /// retraining (docs#perturbations; success rate under each; `ftql envs` lists them).
    flag robustness: bool; arg(num_args = 0..=1, default_missing_value = "true", value_name = "BOOL"),
}
