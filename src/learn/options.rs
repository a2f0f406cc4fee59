//! Learner options as users write them, every one optional: the CLI flags of `ftql run` and the
//! tables of a study file both become an [`Options`], layered with [`Options::over`], and turned into
//! a validated [`LearnerConfig`] by [`Options::to_config`] — one place for defaults and for the rule
//! that finite-time keys belong to `algo = "ftql"`.
//!
//! ```
//! use ftql::learn::options::{Algo, Options};
//! let defaults = Options { episodes: Some(500), ..Options::default() };
//! let variant = Options { algo: Some(Algo::Ftql), k: Some(10.0), ..Options::default() };
//! let cfg = variant.over(&defaults).to_config().unwrap();
//! assert_eq!(cfg.episodes, 500);
//! assert_eq!(cfg.finite_time.unwrap().k, 10.0);
//! assert_eq!(cfg.finite_time.unwrap().eta, cfg.alpha); // eta defaults to alpha
//! ```

use super::{FiniteTime, LearnerConfig, QInit, Reference, Schedule, Target};
use crate::env::CosKind;
use crate::error::ConfigError;
use crate::grid::Grid;
use serde::{Deserialize, Serialize};

/// Which algorithm.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum Algo {
    /// Algorithm 1: tabular Q-learning.
    #[default]
    Ql,
    /// Algorithm 2: finite-time Q-learning.
    Ftql,
}

/// Every learner option, each optional (absent = inherit, then the paper's default).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Options {
    pub algo: Option<Algo>,
    pub alpha: Option<f64>,
    pub gamma: Option<f64>,
    pub epsilon: Option<f64>,
    pub episodes: Option<u32>,
    pub schedule: Option<Schedule>,
    pub q_init: Option<QInit>,
    pub goal_reward: Option<f64>,
    pub grid: Option<Grid>,
    pub window: Option<u32>,
    pub cos: Option<CosKind>,
    pub k: Option<f64>,
    pub r: Option<f64>,
    pub r_star: Option<f64>,
    pub eta: Option<f64>,
    pub target: Option<Target>,
    pub reference: Option<Reference>,
}

macro_rules! layer {
    ($top:expr, $base:expr, $($f:ident),*) => {
        Options { $($f: $top.$f.clone().or_else(|| $base.$f.clone()),)* }
    };
}

impl Options {
    /// `self` on top of `base`: keys set here win.
    pub fn over(&self, base: &Options) -> Options {
        layer!(
            self,
            base,
            algo,
            alpha,
            gamma,
            epsilon,
            episodes,
            schedule,
            q_init,
            goal_reward,
            grid,
            window,
            cos,
            k,
            r,
            r_star,
            eta,
            target,
            reference
        )
    }

    /// The finite-time keys that are set (they need `algo = ftql`).
    fn finite_time_keys(&self) -> Vec<&'static str> {
        let mut v = Vec::new();
        for (name, set) in [
            ("k", self.k.is_some()),
            ("r", self.r.is_some()),
            ("r-star", self.r_star.is_some()),
            ("eta", self.eta.is_some()),
            ("target", self.target.is_some()),
            ("reference", self.reference.is_some()),
        ] {
            if set {
                v.push(name);
            }
        }
        v
    }

    /// The validated configuration, with the paper's defaults for every key not set.
    pub fn to_config(&self) -> Result<LearnerConfig, ConfigError> {
        let d = LearnerConfig::default();
        let alpha = self.alpha.unwrap_or(d.alpha);
        let finite_time = match self.algo.unwrap_or_default() {
            Algo::Ql => {
                if let Some(k) = self.finite_time_keys().first() {
                    return Err(ConfigError::OnlyForFtql { name: k });
                }
                None
            }
            Algo::Ftql => {
                let p = FiniteTime::paper(1.0);
                Some(FiniteTime {
                    k: self.k.unwrap_or(p.k),
                    r: self.r.unwrap_or(p.r),
                    r_star: self.r_star.unwrap_or(p.r_star),
                    eta: self.eta.unwrap_or(alpha),
                    target: self.target.unwrap_or(p.target),
                    reference: self.reference.unwrap_or(p.reference),
                })
            }
        };
        let cfg = LearnerConfig {
            alpha,
            gamma: self.gamma.unwrap_or(d.gamma),
            epsilon: self.epsilon.unwrap_or(d.epsilon),
            episodes: self.episodes.unwrap_or(d.episodes),
            schedule: self.schedule.unwrap_or(d.schedule),
            q_init: self.q_init.unwrap_or(d.q_init),
            goal_reward: self.goal_reward.unwrap_or(d.goal_reward),
            grid: self.grid.unwrap_or(d.grid),
            window: self.window.unwrap_or(d.window),
            cos: self.cos.unwrap_or(d.cos),
            finite_time,
        };
        cfg.validate()?;
        Ok(cfg)
    }
}
