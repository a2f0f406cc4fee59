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

use super::deep::c51::default_support_for;
use super::deep::{DeepConfig, NoisyLayers, ObsScale};
use super::perturb::{EnvChanges, EnvSettings, Perturb, Shift};
use super::qfile::QFile;
use super::{FiniteTime, LearnerConfig, QInit, Reference, Schedule, Target, Task};
use crate::env::acrobot::Acrobot;
use crate::env::cartpole::CartPole;
use crate::env::{CosKind, EnvKind, Environment};
use crate::error::ConfigError;
use crate::grid::Grid;
use serde::{Deserialize, Serialize};

/// Which algorithm.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum,
)]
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
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// rl-baselines3-zoo's tuned MountainCar-v0 DQN (the default of the deep learners).
    Zoo,
}

/// A validated learner of either family. Serialised untagged, so a tabular learner's JSON (in
/// `study.json` manifests and reports) is exactly the `LearnerConfig` it was before deep learners.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
// A study holds one of these per variant, so the size difference (a tabular config carries every
// environment's parameters) costs nothing worth a box.
#[allow(clippy::large_enum_variant)]
pub enum Learner {
    Tabular(LearnerConfig),
    Deep(DeepConfig),
}

impl Learner {
    pub fn validate(&self) -> Result<(), ConfigError> {
        match self {
            Learner::Tabular(c) => c.validate(),
            Learner::Deep(c) => c.validate(),
        }
    }

    /// Window length of the A/B/C metrics and of the learning curves.
    pub fn window(&self) -> u32 {
        match self {
            Learner::Tabular(c) => c.window,
            Learner::Deep(c) => c.window,
        }
    }

    /// The episode budget, when the learner has one (a deep learner may run on steps alone).
    pub fn episodes(&self) -> Option<u32> {
        match self {
            Learner::Tabular(c) => Some(c.episodes),
            Learner::Deep(c) => c.episodes,
        }
    }

    pub fn algo_name(&self) -> String {
        match self {
            Learner::Tabular(c) => c.algo_name().to_string(),
            Learner::Deep(c) => c.algo_name(),
        }
    }

    pub fn tabular(&self) -> Option<&LearnerConfig> {
        match self {
            Learner::Tabular(c) => Some(c),
            Learner::Deep(_) => None,
        }
    }

    pub fn is_deep(&self) -> bool {
        matches!(self, Learner::Deep(_))
    }

    /// Whether each run carries an evaluation slot (deep learners always; tabular ones with
    /// `eval_episodes > 0`).
    pub fn has_evals(&self) -> bool {
        match self {
            Learner::Tabular(c) => c.eval_episodes > 0,
            Learner::Deep(_) => true,
        }
    }

    /// The environment the learner runs on.
    pub fn env(&self) -> EnvKind {
        match self {
            Learner::Tabular(c) => c.task.kind(),
            Learner::Deep(c) => c.env,
        }
    }

    /// Whether the evaluation includes the robustness suite.
    pub fn robustness(&self) -> bool {
        match self {
            Learner::Tabular(c) => c.robustness,
            Learner::Deep(c) => c.robustness,
        }
    }
}

const TABULAR_ALGOS: &str = "ql or ftql";
const DEEP_ALGOS: &str = "dqn, double-dqn, dueling-dqn, rainbow, ft-dqn or ft-rainbow";
const FT_ALGOS: &str = "ftql, ft-dqn or ft-rainbow";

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
    // Deep learners (docs#dqn, docs#evaluation), SB3's names.
    pub preset: Option<Preset>,
    pub net: Option<Vec<usize>>,
    pub lr: Option<f64>,
    pub adam_eps: Option<f64>,
    pub batch_size: Option<usize>,
    pub buffer_size: Option<usize>,
    pub learning_starts: Option<u64>,
    pub train_freq: Option<u64>,
    pub gradient_steps: Option<i64>,
    pub target_update_interval: Option<u64>,
    pub exploration_fraction: Option<f64>,
    pub initial_eps: Option<f64>,
    pub final_eps: Option<f64>,
    pub max_grad_norm: Option<f64>,
    pub total_steps: Option<u64>,
    pub eval_episodes: Option<u32>,
    pub obs_scale: Option<ObsScale>,
    // Rainbow's parts (docs#rainbow), each a switch of any deep learner.
    pub double: Option<bool>,
    pub dueling: Option<bool>,
    pub per: Option<bool>,
    pub per_alpha: Option<f64>,
    pub per_beta0: Option<f64>,
    pub per_eps: Option<f64>,
    pub n_step: Option<u32>,
    pub c51: Option<bool>,
    pub atoms: Option<u32>,
    pub v_min: Option<f64>,
    pub v_max: Option<f64>,
    pub noisy: Option<bool>,
    pub noisy_sigma0: Option<f64>,
    pub noisy_layers: Option<NoisyLayers>,
    /// Evaluate docs#perturbations's final policy under the perturbations too (both families).
    pub robustness: Option<bool>,
    // The perturbations of docs#perturbations (tabular learners).
    pub force: Option<f64>,
    pub gravity: Option<f64>,
    /// The start range: one value for every state component, or one per component (CartPole and
    /// Acrobot; Mountain Car draws only its position).
    pub start_low: Option<StartBound>,
    pub start_high: Option<StartBound>,
    pub max_steps: Option<u32>,
    pub action_noise: Option<f64>,
    pub velocity_noise: Option<f64>,
    pub obs_noise_position: Option<f64>,
    pub obs_noise_velocity: Option<f64>,
    pub shift_at: Option<u32>,
    pub shift: Option<EnvChanges>,
    pub perturb_at: Option<u32>,
    pub perturb_q: Option<f64>,
    /// The `.npy` start table of `q_init = "file"` (in a study file, relative to the file's folder).
    pub q_file: Option<std::path::PathBuf>,
    /// The environment (docs#cartpole-and-acrobot; Mountain Car by default).
    pub env: Option<EnvKind>,
    /// A uniform grid's box, one value per observation dimension (default: the environment's).
    pub grid_low: Option<Vec<f64>>,
    pub grid_high: Option<Vec<f64>>,
    /// docs#perturbations's observation noise per observation dimension (CartPole, Acrobot; Mountain Car
    /// names its two `obs_noise_position` and `obs_noise_velocity`).
    pub obs_noise: Option<Vec<f64>>,
    // CartPole-v1's parameters (docs#parameters), Gymnasium's names.
    pub masscart: Option<f64>,
    pub masspole: Option<f64>,
    pub length: Option<f64>,
    pub force_mag: Option<f64>,
    pub tau: Option<f64>,
    // Acrobot-v1's parameters (docs#parameters), Gymnasium's names (lower case).
    pub link_length_1: Option<f64>,
    pub link_length_2: Option<f64>,
    pub link_mass_1: Option<f64>,
    pub link_mass_2: Option<f64>,
    pub link_com_pos_1: Option<f64>,
    pub link_com_pos_2: Option<f64>,
    pub link_moi: Option<f64>,
    pub torque_noise_max: Option<f64>,
}

/// A bound of the start range (docs#parameters): one value for every drawn state component
/// (`start_low = -0.1`, `--start-low -0.1`) or one per component (`start_low = [-0.1, 0, 0, 0]`,
/// `--start-low -0.1,0,0,0`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum StartBound {
    One(f64),
    Each(Vec<f64>),
}

impl StartBound {
    /// The bound of each of `n` components; `name` names the key in the error.
    pub fn per_component(&self, name: &'static str, n: usize) -> Result<Vec<f64>, ConfigError> {
        match self {
            StartBound::One(v) => Ok(vec![*v; n]),
            StartBound::Each(v) if v.len() == n => Ok(v.clone()),
            StartBound::Each(v) => Err(ConfigError::Invalid {
                name,
                value: format!("{v:?}"),
                reason: format!(
                    "one value for every component, or {n} (one per drawn state component)"
                ),
            }),
        }
    }
}

impl std::str::FromStr for StartBound {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let v = s
            .split(',')
            .map(|t| t.trim().parse::<f64>())
            .collect::<Result<Vec<f64>, _>>()
            .map_err(|_| format!("'{s}' is not a number or a comma-separated list of numbers"))?;
        Ok(if v.len() == 1 {
            StartBound::One(v[0])
        } else {
            StartBound::Each(v)
        })
    }
}

/// The keys that belong to one environment only, with the environments that take each.
const ENV_KEYS: &[(&str, &[EnvKind])] = &[
    ("force", &[EnvKind::MountainCar]),
    ("gravity", &[EnvKind::MountainCar, EnvKind::CartPole]),
    ("velocity-noise", &[EnvKind::MountainCar]),
    ("obs-noise-position", &[EnvKind::MountainCar]),
    ("obs-noise-velocity", &[EnvKind::MountainCar]),
    ("goal-reward", &[EnvKind::MountainCar]),
    ("obs-noise", &[EnvKind::CartPole, EnvKind::Acrobot]),
    ("masscart", &[EnvKind::CartPole]),
    ("masspole", &[EnvKind::CartPole]),
    ("length", &[EnvKind::CartPole]),
    ("force-mag", &[EnvKind::CartPole]),
    ("tau", &[EnvKind::CartPole]),
    ("link-length-1", &[EnvKind::Acrobot]),
    ("link-length-2", &[EnvKind::Acrobot]),
    ("link-mass-1", &[EnvKind::Acrobot]),
    ("link-mass-2", &[EnvKind::Acrobot]),
    ("link-com-pos-1", &[EnvKind::Acrobot]),
    ("link-com-pos-2", &[EnvKind::Acrobot]),
    ("link-moi", &[EnvKind::Acrobot]),
    ("torque-noise-max", &[EnvKind::Acrobot]),
];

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
            reference,
            preset,
            net,
            lr,
            adam_eps,
            batch_size,
            buffer_size,
            learning_starts,
            train_freq,
            gradient_steps,
            target_update_interval,
            exploration_fraction,
            initial_eps,
            final_eps,
            max_grad_norm,
            total_steps,
            eval_episodes,
            obs_scale,
            double,
            dueling,
            per,
            per_alpha,
            per_beta0,
            per_eps,
            n_step,
            c51,
            atoms,
            v_min,
            v_max,
            noisy,
            noisy_sigma0,
            noisy_layers,
            robustness,
            force,
            gravity,
            start_low,
            start_high,
            max_steps,
            action_noise,
            velocity_noise,
            obs_noise_position,
            obs_noise_velocity,
            shift_at,
            shift,
            perturb_at,
            perturb_q,
            q_file,
            env,
            grid_low,
            grid_high,
            obs_noise,
            masscart,
            masspole,
            length,
            force_mag,
            tau,
            link_length_1,
            link_length_2,
            link_mass_1,
            link_mass_2,
            link_com_pos_1,
            link_com_pos_2,
            link_moi,
            torque_noise_max
        )
    }

    /// The environment-specific keys that are set, by their CLI names.
    fn env_keys_set(&self) -> Vec<&'static str> {
        let set = [
            self.force.is_some(),
            self.gravity.is_some(),
            self.velocity_noise.is_some(),
            self.obs_noise_position.is_some(),
            self.obs_noise_velocity.is_some(),
            self.goal_reward.is_some(),
            self.obs_noise.is_some(),
            self.masscart.is_some(),
            self.masspole.is_some(),
            self.length.is_some(),
            self.force_mag.is_some(),
            self.tau.is_some(),
            self.link_length_1.is_some(),
            self.link_length_2.is_some(),
            self.link_mass_1.is_some(),
            self.link_mass_2.is_some(),
            self.link_com_pos_1.is_some(),
            self.link_com_pos_2.is_some(),
            self.link_moi.is_some(),
            self.torque_noise_max.is_some(),
        ];
        ENV_KEYS
            .iter()
            .zip(set)
            .filter(|(_, s)| *s)
            .map(|((k, _), _)| *k)
            .collect()
    }

    /// Refuse a key of another environment, naming it, the environment and the keys it takes.
    fn check_env_keys(&self, env: EnvKind) -> Result<(), ConfigError> {
        for key in self.env_keys_set() {
            let (_, envs) = ENV_KEYS.iter().find(|(k, _)| *k == key).expect("listed");
            if !envs.contains(&env) {
                let own: Vec<&str> = ENV_KEYS
                    .iter()
                    .filter(|(_, e)| e.contains(&env))
                    .map(|(k, _)| *k)
                    .collect();
                let owners: Vec<String> = envs.iter().map(|e| e.to_string()).collect();
                return Err(ConfigError::Misplaced {
                    name: key,
                    reason: format!(
                        "a parameter of {}, not of --env {env}; --env {env} takes {} \
                         (and start-low, start-high, max-steps, action-noise)",
                        owners.join(" and "),
                        own.iter()
                            .map(|k| format!("--{k}"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                });
            }
        }
        Ok(())
    }

    /// CartPole or Acrobot with these options over Gymnasium's defaults (a single start bound
    /// applies to every state component).
    fn task(&self, env: EnvKind) -> Result<Task, ConfigError> {
        let start = |low: &mut [f64; 4], high: &mut [f64; 4]| -> Result<(), ConfigError> {
            if let Some(l) = &self.start_low {
                low.copy_from_slice(&l.per_component("start-low", 4)?);
            }
            if let Some(h) = &self.start_high {
                high.copy_from_slice(&h.per_component("start-high", 4)?);
            }
            Ok(())
        };
        let obs_noise = |out: &mut [f64]| -> Result<(), ConfigError> {
            if let Some(v) = &self.obs_noise {
                if v.len() != out.len() {
                    return Err(ConfigError::Invalid {
                        name: "obs-noise",
                        value: format!("{v:?}"),
                        reason: format!(
                            "--env {env} observes {} dimensions: give one half-width each",
                            out.len()
                        ),
                    });
                }
                out.copy_from_slice(v);
            }
            Ok(())
        };
        let task = match env {
            EnvKind::MountainCar => Task::MountainCar,
            EnvKind::CartPole => {
                let d = CartPole::default();
                let mut p = CartPole {
                    gravity: self.gravity.unwrap_or(d.gravity),
                    masscart: self.masscart.unwrap_or(d.masscart),
                    masspole: self.masspole.unwrap_or(d.masspole),
                    length: self.length.unwrap_or(d.length),
                    force_mag: self.force_mag.unwrap_or(d.force_mag),
                    tau: self.tau.unwrap_or(d.tau),
                    max_steps: self.max_steps.unwrap_or(d.max_steps),
                    action_noise: self.action_noise.unwrap_or(d.action_noise),
                    ..d
                };
                start(&mut p.start_low, &mut p.start_high)?;
                obs_noise(&mut p.obs_noise)?;
                p.validate()?;
                Task::CartPole(p)
            }
            EnvKind::Acrobot => {
                let d = Acrobot::default();
                let mut p = Acrobot {
                    link_length_1: self.link_length_1.unwrap_or(d.link_length_1),
                    link_length_2: self.link_length_2.unwrap_or(d.link_length_2),
                    link_mass_1: self.link_mass_1.unwrap_or(d.link_mass_1),
                    link_mass_2: self.link_mass_2.unwrap_or(d.link_mass_2),
                    link_com_pos_1: self.link_com_pos_1.unwrap_or(d.link_com_pos_1),
                    link_com_pos_2: self.link_com_pos_2.unwrap_or(d.link_com_pos_2),
                    link_moi: self.link_moi.unwrap_or(d.link_moi),
                    torque_noise_max: self.torque_noise_max.unwrap_or(d.torque_noise_max),
                    max_steps: self.max_steps.unwrap_or(d.max_steps),
                    action_noise: self.action_noise.unwrap_or(d.action_noise),
                    ..d
                };
                start(&mut p.start_low, &mut p.start_high)?;
                obs_noise(&mut p.obs_noise)?;
                p.validate()?;
                Task::Acrobot(p)
            }
        };
        Ok(task)
    }

    /// These options with the keys of the other family cleared: a study's `[defaults]` are shared
    /// by tabular and deep variants, so each takes only the keys that apply to it (the shared ones,
    /// `gamma`, `episodes`, `goal_reward`, `window` and `cos`, apply to both).
    pub fn for_family(&self, deep: bool) -> Options {
        self.for_algo(if deep { Algo::Dqn } else { Algo::Ql })
    }

    /// [`Options::for_family`] for `algo`'s family; the finite-time deep learners also keep
    /// Algorithm 2's keys.
    pub fn for_algo(&self, algo: Algo) -> Options {
        let o = self.clone();
        if algo.is_deep() {
            let ft = algo.is_finite_time();
            let keep = |v: Option<f64>| if ft { v } else { None };
            return Options {
                alpha: None,
                epsilon: None,
                schedule: None,
                q_init: None,
                grid: None,
                k: keep(o.k),
                r: keep(o.r),
                r_star: keep(o.r_star),
                eta: keep(o.eta),
                target: if ft { o.target } else { None },
                reference: if ft { o.reference } else { None },
                force: None,
                gravity: None,
                start_low: None,
                start_high: None,
                max_steps: None,
                action_noise: None,
                velocity_noise: None,
                obs_noise_position: None,
                obs_noise_velocity: None,
                shift_at: None,
                shift: None,
                perturb_at: None,
                perturb_q: None,
                q_file: None,
                grid_low: None,
                grid_high: None,
                obs_noise: None,
                masscart: None,
                masspole: None,
                length: None,
                force_mag: None,
                tau: None,
                link_length_1: None,
                link_length_2: None,
                link_mass_1: None,
                link_mass_2: None,
                link_com_pos_1: None,
                link_com_pos_2: None,
                link_moi: None,
                torque_noise_max: None,
                ..o
            };
        }
        // Tabular: the shared and tabular keys, every deep key left unset.
        Options {
            algo: o.algo,
            alpha: o.alpha,
            gamma: o.gamma,
            epsilon: o.epsilon,
            episodes: o.episodes,
            schedule: o.schedule,
            q_init: o.q_init,
            goal_reward: o.goal_reward,
            grid: o.grid,
            window: o.window,
            cos: o.cos,
            k: o.k,
            r: o.r,
            r_star: o.r_star,
            eta: o.eta,
            target: o.target,
            reference: o.reference,
            force: o.force,
            gravity: o.gravity,
            start_low: o.start_low,
            start_high: o.start_high,
            max_steps: o.max_steps,
            action_noise: o.action_noise,
            velocity_noise: o.velocity_noise,
            obs_noise_position: o.obs_noise_position,
            obs_noise_velocity: o.obs_noise_velocity,
            shift_at: o.shift_at,
            shift: o.shift,
            perturb_at: o.perturb_at,
            perturb_q: o.perturb_q,
            q_file: o.q_file,
            eval_episodes: o.eval_episodes,
            robustness: o.robustness,
            env: o.env,
            grid_low: o.grid_low,
            grid_high: o.grid_high,
            obs_noise: o.obs_noise,
            masscart: o.masscart,
            masspole: o.masspole,
            length: o.length,
            force_mag: o.force_mag,
            tau: o.tau,
            link_length_1: o.link_length_1,
            link_length_2: o.link_length_2,
            link_mass_1: o.link_mass_1,
            link_mass_2: o.link_mass_2,
            link_com_pos_1: o.link_com_pos_1,
            link_com_pos_2: o.link_com_pos_2,
            link_moi: o.link_moi,
            torque_noise_max: o.torque_noise_max,
            ..Options::default()
        }
    }

    /// The tabular-only keys that are set (Algorithm 2's keys among them unless `with_ft` is
    /// false).
    fn tabular_keys(&self, with_ft: bool) -> Vec<&'static str> {
        let mut v = if with_ft {
            self.finite_time_keys()
        } else {
            Vec::new()
        };
        for (name, set) in [
            ("alpha", self.alpha.is_some()),
            ("epsilon", self.epsilon.is_some()),
            ("schedule", self.schedule.is_some()),
            ("q-init", self.q_init.is_some()),
            ("grid", self.grid.is_some()),
            ("force", self.force.is_some()),
            ("gravity", self.gravity.is_some()),
            ("start-low", self.start_low.is_some()),
            ("start-high", self.start_high.is_some()),
            ("max-steps", self.max_steps.is_some()),
            ("action-noise", self.action_noise.is_some()),
            ("velocity-noise", self.velocity_noise.is_some()),
            ("obs-noise-position", self.obs_noise_position.is_some()),
            ("obs-noise-velocity", self.obs_noise_velocity.is_some()),
            ("shift-at", self.shift_at.is_some()),
            ("shift", self.shift.is_some()),
            ("perturb-at", self.perturb_at.is_some()),
            ("perturb-q", self.perturb_q.is_some()),
            ("q-file", self.q_file.is_some()),
            ("grid-low", self.grid_low.is_some()),
            ("grid-high", self.grid_high.is_some()),
            ("obs-noise", self.obs_noise.is_some()),
            ("masscart", self.masscart.is_some()),
            ("masspole", self.masspole.is_some()),
            ("length", self.length.is_some()),
            ("force-mag", self.force_mag.is_some()),
            ("tau", self.tau.is_some()),
            ("link-length-1", self.link_length_1.is_some()),
            ("link-length-2", self.link_length_2.is_some()),
            ("link-mass-1", self.link_mass_1.is_some()),
            ("link-mass-2", self.link_mass_2.is_some()),
            ("link-com-pos-1", self.link_com_pos_1.is_some()),
            ("link-com-pos-2", self.link_com_pos_2.is_some()),
            ("link-moi", self.link_moi.is_some()),
            ("torque-noise-max", self.torque_noise_max.is_some()),
        ] {
            if set {
                v.push(name);
            }
        }
        v
    }

    /// The deep-only keys that are set.
    fn deep_keys(&self) -> Vec<&'static str> {
        let mut v = Vec::new();
        for (name, set) in [
            ("preset", self.preset.is_some()),
            ("net", self.net.is_some()),
            ("lr", self.lr.is_some()),
            ("adam-eps", self.adam_eps.is_some()),
            ("batch-size", self.batch_size.is_some()),
            ("buffer-size", self.buffer_size.is_some()),
            ("learning-starts", self.learning_starts.is_some()),
            ("train-freq", self.train_freq.is_some()),
            ("gradient-steps", self.gradient_steps.is_some()),
            (
                "target-update-interval",
                self.target_update_interval.is_some(),
            ),
            ("exploration-fraction", self.exploration_fraction.is_some()),
            ("initial-eps", self.initial_eps.is_some()),
            ("final-eps", self.final_eps.is_some()),
            ("max-grad-norm", self.max_grad_norm.is_some()),
            ("total-steps", self.total_steps.is_some()),
            ("obs-scale", self.obs_scale.is_some()),
            ("double", self.double.is_some()),
            ("dueling", self.dueling.is_some()),
            ("per", self.per.is_some()),
            ("per-alpha", self.per_alpha.is_some()),
            ("per-beta0", self.per_beta0.is_some()),
            ("per-eps", self.per_eps.is_some()),
            ("n-step", self.n_step.is_some()),
            ("c51", self.c51.is_some()),
            ("atoms", self.atoms.is_some()),
            ("v-min", self.v_min.is_some()),
            ("v-max", self.v_max.is_some()),
            ("noisy", self.noisy.is_some()),
            ("noisy-sigma0", self.noisy_sigma0.is_some()),
            ("noisy-layers", self.noisy_layers.is_some()),
        ] {
            if set {
                v.push(name);
            }
        }
        v
    }

    /// The validated learner, tabular or deep, with each family's defaults for every key not set:
    /// the paper's for `ql`/`ftql`, the zoo preset's for the deep learners. A key of the other
    /// family is refused by name.
    pub fn to_learner(&self) -> Result<Learner, ConfigError> {
        let algo = self.algo.unwrap_or_default();
        if !algo.is_deep() {
            if let Some(k) = self.deep_keys().first() {
                return Err(ConfigError::OnlyFor {
                    name: k,
                    algos: DEEP_ALGOS,
                });
            }
            return self.to_config().map(Learner::Tabular);
        }
        if let Some(k) = self.tabular_keys(false).first() {
            return Err(ConfigError::OnlyFor {
                name: k,
                algos: TABULAR_ALGOS,
            });
        }
        if let Some(env) = self.env.filter(|e| *e != EnvKind::MountainCar) {
            self.check_env_keys(env)?;
        }
        if !algo.is_finite_time()
            && let Some(k) = self.finite_time_keys().first()
        {
            return Err(ConfigError::OnlyFor {
                name: k,
                algos: FT_ALGOS,
            });
        }
        let rainbow = matches!(algo, Algo::Rainbow | Algo::FtRainbow);
        if rainbow && self.preset.is_some() {
            return Err(ConfigError::Invalid {
                name: "preset",
                value: "zoo".into(),
                reason: "the zoo preset is DQN's; --algo rainbow is its own preset (its switches and options can still be set one by one)".into(),
            });
        }
        let env = self.env.unwrap_or_default();
        let z = if rainbow {
            DeepConfig::rainbow_for(env)
        } else {
            match self.preset.unwrap_or(Preset::Zoo) {
                Preset::Zoo => DeepConfig::zoo_for(env),
            }
        };
        let noisy = self.noisy.unwrap_or(z.noisy);
        // With noisy nets epsilon is 0 unless set (docs#dqn), whatever the base preset says;
        // noisy nets switched off a noisy preset (`rainbow --noisy=false`) bring back the zoo's
        // epsilon schedule, since nothing else would explore.
        let (initial_eps, final_eps) = match (noisy, z.noisy, self.initial_eps, self.final_eps) {
            (true, false, None, None) => (0.0, 0.0),
            (false, true, None, None) => {
                let zoo = DeepConfig::zoo();
                (zoo.initial_eps, zoo.final_eps)
            }
            (_, _, i, f) => (i.unwrap_or(z.initial_eps), f.unwrap_or(z.final_eps)),
        };
        let gamma = self.gamma.unwrap_or(z.gamma);
        let goal_reward = self.goal_reward.unwrap_or(z.goal_reward);
        let (v_min, v_max) = if self.gamma.is_some() || self.goal_reward.is_some() {
            default_support_for(env, gamma, goal_reward)
        } else {
            (z.v_min, z.v_max)
        };
        let finite_time = algo.is_finite_time().then(|| {
            let p = FiniteTime::paper(1.0);
            FiniteTime {
                k: self.k.unwrap_or(p.k),
                r: self.r.unwrap_or(p.r),
                r_star: self.r_star.unwrap_or(p.r_star),
                eta: self.eta.unwrap_or(p.eta),
                target: self.target.unwrap_or(p.target),
                reference: self.reference.unwrap_or(p.reference),
            }
        });
        let cfg = DeepConfig {
            double: self.double.unwrap_or(z.double || algo == Algo::DoubleDqn),
            dueling: self
                .dueling
                .unwrap_or(z.dueling || algo == Algo::DuelingDqn),
            net: self.net.clone().unwrap_or(z.net),
            lr: self.lr.unwrap_or(z.lr),
            adam_eps: self.adam_eps.unwrap_or(z.adam_eps),
            batch_size: self.batch_size.unwrap_or(z.batch_size),
            buffer_size: self.buffer_size.unwrap_or(z.buffer_size),
            learning_starts: self.learning_starts.unwrap_or(z.learning_starts),
            train_freq: self.train_freq.unwrap_or(z.train_freq),
            gradient_steps: self.gradient_steps.unwrap_or(z.gradient_steps),
            target_update_interval: self
                .target_update_interval
                .unwrap_or(z.target_update_interval),
            exploration_fraction: self.exploration_fraction.unwrap_or(z.exploration_fraction),
            initial_eps,
            final_eps,
            gamma,
            max_grad_norm: self.max_grad_norm.unwrap_or(z.max_grad_norm),
            total_steps: self.total_steps.unwrap_or(z.total_steps),
            episodes: self.episodes.or(z.episodes),
            eval_episodes: self.eval_episodes.unwrap_or(z.eval_episodes),
            obs_scale: self.obs_scale.unwrap_or(z.obs_scale),
            goal_reward,
            window: self.window.unwrap_or(z.window),
            cos: self.cos.unwrap_or(z.cos),
            per: self.per.unwrap_or(z.per),
            per_alpha: self.per_alpha.unwrap_or(z.per_alpha),
            per_beta0: self.per_beta0.unwrap_or(z.per_beta0),
            per_eps: self.per_eps.unwrap_or(z.per_eps),
            n_step: self.n_step.unwrap_or(z.n_step),
            c51: self.c51.unwrap_or(z.c51),
            atoms: self.atoms.unwrap_or(z.atoms),
            v_min: self.v_min.unwrap_or(v_min),
            v_max: self.v_max.unwrap_or(v_max),
            noisy,
            noisy_sigma0: self.noisy_sigma0.unwrap_or(z.noisy_sigma0),
            noisy_layers: self.noisy_layers.unwrap_or(z.noisy_layers),
            ft: finite_time,
            robustness: self.robustness.unwrap_or(z.robustness),
            env,
        };
        cfg.validate()?;
        Ok(Learner::Deep(cfg))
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

    /// The validated tabular configuration, with the paper's defaults for every key not set.
    /// Deep algorithms and keys are refused here: see [`Options::to_learner`].
    pub fn to_config(&self) -> Result<LearnerConfig, ConfigError> {
        let d = LearnerConfig::default();
        let alpha = self.alpha.unwrap_or(d.alpha);
        if let Some(k) = self.deep_keys().first() {
            return Err(ConfigError::OnlyFor {
                name: k,
                algos: DEEP_ALGOS,
            });
        }
        let finite_time = match self.algo.unwrap_or_default() {
            a if a.is_deep() => {
                return Err(ConfigError::Invalid {
                    name: "algo",
                    value: format!("{a:?}").to_lowercase(),
                    reason: "this command runs the tabular learners (ql, ftql) only".into(),
                });
            }
            Algo::Ql => {
                if let Some(k) = self.finite_time_keys().first() {
                    return Err(ConfigError::OnlyFor {
                        name: k,
                        algos: FT_ALGOS,
                    });
                }
                None
            }
            _ => {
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
        let kind = self.env.unwrap_or_default();
        self.check_env_keys(kind)?;
        let task = self.task(kind)?;
        let (env, shift, perturb, shifted_task) = if kind == EnvKind::MountainCar {
            if let Some(k) = self
                .shift
                .and_then(|c| c.task_keys().into_iter().find(|(_, v)| v.is_some()))
            {
                return Err(ConfigError::Invalid {
                    name: "shift",
                    value: self.shift.map(|c| c.to_string()).unwrap_or_default(),
                    reason: format!("{} is not a parameter of --env mountaincar", k.0),
                });
            }
            let (env, shift, perturb) = self.perturbations()?;
            (env, shift, perturb, None)
        } else {
            // The other tasks carry their settings in `task`, and a shift's in `shifted_task`.
            let (shift, shifted) = match self.shift_changes()? {
                Some((at, c)) => (
                    Some(Shift {
                        at,
                        env: EnvSettings::default(),
                    }),
                    Some(task.changed(c)?),
                ),
                None => (None, None),
            };
            let perturb = self.damage()?;
            (EnvSettings::default(), shift, perturb, shifted)
        };
        let grid = self
            .grid
            .unwrap_or_else(|| crate::with_env!(kind, E => E::default().default_grid()));
        let grid_bounds = match (&self.grid_low, &self.grid_high) {
            (None, None) => None,
            (Some(l), Some(h)) => Some(crate::grid::Bounds::new(l, h)?),
            (Some(_), None) | (None, Some(_)) => {
                return Err(ConfigError::Misplaced {
                    name: if self.grid_low.is_some() {
                        "grid-low"
                    } else {
                        "grid-high"
                    },
                    reason: "a grid's box needs both --grid-low and --grid-high".into(),
                });
            }
        };
        let q_file = match &self.q_file {
            None => None,
            Some(path) => Some(QFile::load(path, grid, kind.n_actions()).map_err(|e| {
                ConfigError::Invalid {
                    name: "q-file",
                    value: path.display().to_string(),
                    reason: match e {
                        crate::Error::Input(m) => m,
                        other => other.to_string(),
                    },
                }
            })?),
        };
        let cfg = LearnerConfig {
            alpha,
            gamma: self.gamma.unwrap_or(d.gamma),
            epsilon: self.epsilon.unwrap_or(d.epsilon),
            episodes: self.episodes.unwrap_or(d.episodes),
            schedule: self.schedule.unwrap_or(d.schedule),
            q_init: self.q_init.unwrap_or(d.q_init),
            goal_reward: self.goal_reward.unwrap_or(d.goal_reward),
            grid,
            // The default window (10) shrinks to a shorter run's length: a user who asked for 3
            // episodes and no window gets windows of 3, not an error about a flag they never
            // passed. A window given explicitly is checked as it is.
            window: self
                .window
                .unwrap_or(d.window.min(self.episodes.unwrap_or(d.episodes))),
            cos: self.cos.unwrap_or(d.cos),
            finite_time,
            env,
            shift,
            perturb,
            q_file,
            eval_episodes: self
                .eval_episodes
                .unwrap_or(if self.robustness == Some(true) {
                    100
                } else {
                    0
                }),
            robustness: self.robustness.unwrap_or(false),
            task,
            grid_bounds,
            shifted_task,
        };
        cfg.validate()?;
        Ok(cfg)
    }

    /// The environment settings, the shift and the damage these options describe.
    fn perturbations(&self) -> Result<(EnvSettings, Option<Shift>, Option<Perturb>), ConfigError> {
        let d = EnvSettings::default();
        let env = EnvSettings {
            force: self.force.unwrap_or(d.force),
            gravity: self.gravity.unwrap_or(d.gravity),
            start_low: match &self.start_low {
                Some(b) => b.per_component("start-low", 1)?[0],
                None => d.start_low,
            },
            start_high: match &self.start_high {
                Some(b) => b.per_component("start-high", 1)?[0],
                None => d.start_high,
            },
            max_steps: self.max_steps.unwrap_or(d.max_steps),
            action_noise: self.action_noise.unwrap_or(d.action_noise),
            velocity_noise: self.velocity_noise.unwrap_or(d.velocity_noise),
            obs_noise_position: self.obs_noise_position.unwrap_or(d.obs_noise_position),
            obs_noise_velocity: self.obs_noise_velocity.unwrap_or(d.obs_noise_velocity),
        };
        let shift = self.shift_changes()?.map(|(at, c)| Shift {
            at,
            env: env.with(c),
        });
        let perturb = self.damage()?;
        Ok((env, shift, perturb))
    }

    /// The episode and the changes of a shift during training, checked as a pair: `shift_at`
    /// needs non-empty changes, and changes need `shift_at`.
    fn shift_changes(&self) -> Result<Option<(u32, &EnvChanges)>, ConfigError> {
        match (self.shift_at, &self.shift) {
            (None, None) => Ok(None),
            (Some(at), Some(c)) if !c.is_empty() => Ok(Some((at, c))),
            (Some(at), _) => Err(ConfigError::Invalid {
                name: "shift-at",
                value: at.to_string(),
                reason: "needs the changed values: --shift force=0.0008 (study files: shift = { force = 0.0008 })".into(),
            }),
            (None, Some(c)) => Err(ConfigError::Invalid {
                name: "shift",
                value: c.to_string(),
                reason: "needs --shift-at E, the episode after which it applies".into(),
            }),
        }
    }

    /// The damaged policy, checked as a pair (`perturb_at` with `perturb_q`).
    fn damage(&self) -> Result<Option<Perturb>, ConfigError> {
        match (self.perturb_at, self.perturb_q) {
            (None, None) => Ok(None),
            (Some(at), Some(q)) => Ok(Some(Perturb { at, q })),
            (Some(at), None) => Err(ConfigError::Invalid {
                name: "perturb-at",
                value: at.to_string(),
                reason: "needs --perturb-q S, the size of the damage".into(),
            }),
            (None, Some(q)) => Err(ConfigError::Invalid {
                name: "perturb-q",
                value: q.to_string(),
                reason: "needs --perturb-at E, the episode after which it applies".into(),
            }),
        }
    }
}
