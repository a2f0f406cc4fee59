//! The deep learners (docs#dqn): DQN, Double DQN and Dueling DQN with Stable-Baselines3's
//! semantics, Rainbow's parts as switches, and the finite-time deep learners, on the network room
//! ([`crate::nn`]).
//!
//! * [`DeepConfig`] — every hyper-parameter, SB3's names, the rl-baselines3-zoo `MountainCar-v0`
//!   entry as the default ([`DeepConfig::zoo`]) and the tuned Rainbow ([`DeepConfig::rainbow`]);
//! * [`replay`] — the circular replay buffer, uniform or prioritized sampling;
//! * Rainbow's parts (docs#rainbow; one file each, each checkable against its paper):
//!   [`per`] and [`sum_tree`] (prioritized replay), [`nstep`] (n-step returns), [`c51`] (the
//!   categorical projection and its loss); the noisy layers and the dueling head live in the
//!   network room ([`crate::nn::noisy`], [`crate::nn::net`]);
//! * [`finite_time`] — Algorithm 2's check on the replay rewards (docs#finite-time-deep-learners);
//! * [`dqn`] — the training loop of the family (every part is a switch);
//! * [`model`] — a trained network saved as safetensors with its options, loaded, evaluated
//!   and used as a policy;
//! * [`eval`] — greedy evaluation of the trained network (docs#evaluation), also under docs#perturbations's
//!   perturbations ([`crate::learn::robustness`]).
//!
//! ```
//! use ftql::learn::deep::{DeepConfig, dqn};
//! // The zoo's DQN, shortened to 3000 steps and a tiny network for the doc test.
//! let cfg = DeepConfig { total_steps: 3000, net: vec![16], eval_episodes: 2, ..DeepConfig::zoo() };
//! cfg.validate().unwrap();
//! let out = dqn::run(&cfg, 1);
//! assert_eq!(out.total_steps, 3000);
//! assert!(out.episodes.len() >= 15); // at most 200 steps per episode
//! ```

pub mod c51;
pub mod dqn;
pub mod eval;
pub mod finite_time;
pub mod model;
pub mod nstep;
pub mod observe;
pub mod per;
pub mod replay;
pub mod sum_tree;
pub mod trainer;

use crate::env::CosKind;
use crate::env::EnvKind;
use crate::error::{ConfigError, Range, check_fields, check_finite};
use crate::learn::FiniteTime;
pub use crate::nn::noisy::NoisyLayers;
use c51::default_support_for;
use serde::{Deserialize, Serialize};

/// Input scaling of the network (docs#dqn).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum ObsScale {
    /// The f32 observation as Gymnasium returns it.
    #[default]
    None,
    /// The observation box mapped to [-1, 1] (in f32).
    Unit,
}

/// Every hyper-parameter of a DQN-family learner; names follow SB3's `DQN` and, for Rainbow's
/// parts, docs#rainbow. A key missing from a serialised config takes [`DeepConfig::zoo`]'s value,
/// so manifests written before a part existed still read.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DeepConfig {
    /// Double DQN: the online network picks the next action, the target network values it.
    pub double: bool,
    /// Dueling head: `Q = V + A - mean_a A`.
    pub dueling: bool,
    /// Hidden layer widths (each followed by ReLU).
    pub net: Vec<usize>,
    /// Adam learning rate.
    pub lr: f64,
    /// Adam epsilon (SB3's DQN passes none, so PyTorch's default 1e-8).
    pub adam_eps: f64,
    pub batch_size: usize,
    pub buffer_size: usize,
    /// Environment steps of uniform random actions before training starts.
    pub learning_starts: u64,
    /// Train every `train_freq` environment steps ...
    pub train_freq: u64,
    /// ... with this many gradient steps; -1 is SB3's "as many as the environment steps since
    /// the last training" (with one environment, `train_freq`).
    pub gradient_steps: i64,
    /// Hard copy of the online network into the target every this many environment steps.
    pub target_update_interval: u64,
    /// Share of `total_steps` over which epsilon falls linearly from `initial_eps` to `final_eps`.
    pub exploration_fraction: f64,
    pub initial_eps: f64,
    pub final_eps: f64,
    pub gamma: f64,
    pub max_grad_norm: f64,
    /// Environment-step budget.
    pub total_steps: u64,
    /// Optional episode budget; the run stops at whichever budget comes first.
    pub episodes: Option<u32>,
    /// Greedy evaluation episodes at the end (0: none).
    pub eval_episodes: u32,
    /// Also evaluate under [`crate::learn::robustness::SUITE`]'s perturbations.
    pub robustness: bool,
    pub obs_scale: ObsScale,
    /// Reward of the terminating step (Gymnasium -1).
    pub goal_reward: f64,
    /// Window length of the A/B/C metrics.
    pub window: u32,
    /// Cosine of the dynamics; `libm` is Gymnasium-exact (the deep learners run the scalar env).
    pub cos: CosKind,
    /// Prioritized replay (Schaul et al. 2016, proportional; [`per`]).
    pub per: bool,
    /// Priority exponent: priorities are `(|delta| + per_eps)^per_alpha`.
    pub per_alpha: f64,
    /// Importance-sampling exponent at the start, annealed linearly to 1 over `total_steps`.
    pub per_beta0: f64,
    pub per_eps: f64,
    /// n-step returns ([`nstep`]); 1 is the one-step target.
    pub n_step: u32,
    /// The distributional head (C51, [`c51`]).
    pub c51: bool,
    pub atoms: u32,
    pub v_min: f64,
    pub v_max: f64,
    /// Noisy nets (Fortunato et al. 2018, factorised; [`crate::nn::noisy`]).
    pub noisy: bool,
    pub noisy_sigma0: f64,
    pub noisy_layers: NoisyLayers,
    /// Algorithm 2's end-of-episode check on the episode return (docs#finite-time-deep-learners: `ft-dqn`,
    /// `ft-rainbow`; [`finite_time`]).
    pub ft: Option<FiniteTime>,
    /// The environment (docs#deep-learners-on-cartpole-and-acrobot; left out of Mountain Car's manifests, which read as before).
    #[serde(skip_serializing_if = "EnvKind::is_mountaincar")]
    pub env: EnvKind,
}

impl Default for DeepConfig {
    fn default() -> Self {
        Self::zoo()
    }
}

/// Widest hidden layer accepted.
pub const MAX_WIDTH: usize = 4096;
/// Most hidden layers accepted.
pub const MAX_LAYERS: usize = 8;

impl DeepConfig {
    /// rl-baselines3-zoo's tuned `MountainCar-v0` DQN (`hyperparams/dqn.yml`), value for value;
    /// everything it does not set is SB3's `DQN` default.
    pub fn zoo() -> Self {
        DeepConfig {
            double: false,
            dueling: false,
            net: vec![256, 256],
            lr: 4e-3,
            adam_eps: 1e-8,
            batch_size: 128,
            buffer_size: 10_000,
            learning_starts: 1000,
            train_freq: 16,
            gradient_steps: 8,
            target_update_interval: 600,
            exploration_fraction: 0.2,
            initial_eps: 1.0,
            final_eps: 0.07,
            gamma: 0.98,
            max_grad_norm: 10.0,
            total_steps: 120_000,
            episodes: None,
            eval_episodes: 100,
            robustness: false,
            obs_scale: ObsScale::None,
            goal_reward: -1.0,
            window: 10,
            cos: CosKind::Libm,
            per: false,
            per_alpha: 0.5,
            per_beta0: 0.4,
            per_eps: 1e-6,
            n_step: 1,
            c51: false,
            atoms: 51,
            v_min: -50.0,
            v_max: 0.0,
            noisy: false,
            noisy_sigma0: 0.5,
            noisy_layers: NoisyLayers::Heads,
            ft: None,
            env: EnvKind::MountainCar,
        }
    }

    /// rl-baselines3-zoo 2.9.2's tuned DQN for `env` (`hyperparams/dqn.yml`, docs#deep-learners-on-cartpole-and-acrobot);
    /// Mountain Car's is [`DeepConfig::zoo`]. C51's support covers the environment's discounted
    /// returns ([`default_support_for`]).
    pub fn zoo_for(env: EnvKind) -> Self {
        let z = Self::zoo();
        let preset: toml::Table = env
            .deep_preset()
            .parse()
            .expect("an environment's deep preset is TOML");
        if preset.is_empty() {
            return z;
        }
        let mut keys = toml::Table::try_from(&z).expect("a config is a table");
        keys.extend(preset);
        let c: DeepConfig = keys
            .try_into()
            .expect("an environment's deep preset names DeepConfig's keys");
        let (v_min, v_max) = default_support_for(env, c.gamma, c.goal_reward);
        DeepConfig {
            v_min,
            v_max,
            env,
            ..c
        }
    }

    /// [`DeepConfig::rainbow`]'s schedule on `env`, with the environment's gamma, budget and C51
    /// support (docs#deep-learners-on-cartpole-and-acrobot; not tuned on the new tasks).
    pub fn rainbow_for(env: EnvKind) -> Self {
        let z = Self::zoo_for(env);
        DeepConfig {
            gamma: z.gamma,
            total_steps: z.total_steps,
            v_min: z.v_min,
            v_max: z.v_max,
            env,
            ..Self::rainbow()
        }
    }

    /// Gradient steps per training (SB3's -1 resolved).
    pub fn gradient_steps_per_train(&self) -> u64 {
        if self.gradient_steps < 0 {
            self.train_freq
        } else {
            self.gradient_steps as u64
        }
    }

    /// Rainbow (Hessel et al. 2018): all six parts on, each at its paper's defaults, on the zoo's
    /// DQN settings (the one public configuration known to learn MountainCar-v0 with its 200-step
    /// limit) with three changes, tuned in the open (`results/rainbow-tuning/`):
    /// - Rainbow's replay period, one gradient step every 4 environment steps (the zoo takes 8
    ///   every 16), at `lr` 1e-3 (the zoo's 4e-3): with the zoo's schedule, or one step every 2,
    ///   no run with noisy nets ever reached the top;
    /// - epsilon 0: the noise alone explores, as in Rainbow (and docs#dqn's rule for noisy
    ///   nets).
    ///
    /// Over 10 fresh seeds it first succeeded at episode 54 (median), against the zoo DQN's 132.5
    /// on the same seeds, with 100% median greedy success.
    pub fn rainbow() -> Self {
        DeepConfig {
            double: true,
            dueling: true,
            per: true,
            n_step: 3,
            c51: true,
            noisy: true,
            train_freq: 4,
            gradient_steps: 1,
            lr: 1e-3,
            initial_eps: 0.0,
            final_eps: 0.0,
            ..Self::zoo()
        }
    }

    /// Whether every one of Rainbow's six parts is on.
    pub fn is_rainbow(&self) -> bool {
        self.double && self.dueling && self.per && self.n_step > 1 && self.c51 && self.noisy
    }

    /// The algorithm's name as the CLI spells it: a preset's name when the switches are a preset's,
    /// else `dqn` followed by the parts that are on (`dqn+per+n3`).
    pub fn algo_name(&self) -> String {
        let ft = if self.ft.is_some() { "ft-" } else { "" };
        let rainbow_only = self.per || self.n_step > 1 || self.c51 || self.noisy;
        let base = if self.is_rainbow() {
            "rainbow".to_string()
        } else if !rainbow_only {
            match (self.double, self.dueling) {
                (false, false) => "dqn",
                (true, false) => "double-dqn",
                (false, true) => "dueling-dqn",
                (true, true) => "double-dueling-dqn",
            }
            .to_string()
        } else {
            let mut s = String::from("dqn");
            for (on, part) in [
                (self.double, "+double".to_string()),
                (self.dueling, "+dueling".to_string()),
                (self.per, "+per".to_string()),
                (self.n_step > 1, format!("+n{}", self.n_step)),
                (self.c51, "+c51".to_string()),
                (self.noisy, "+noisy".to_string()),
            ] {
                if on {
                    s.push_str(&part);
                }
            }
            s
        };
        format!("{ft}{base}")
    }

    /// The C51 support, when the head is distributional.
    pub fn support(&self) -> Option<c51::Support> {
        self.c51
            .then(|| c51::Support::new(self.v_min as f32, self.v_max as f32, self.atoms as usize))
    }

    /// Importance-sampling exponent after `t` environment steps: `beta0` rising linearly to 1 at
    /// `total_steps`.
    pub fn beta_at(&self, t: u64) -> f64 {
        let frac = (t as f64 / self.total_steps as f64).min(1.0);
        self.per_beta0 + frac * (1.0 - self.per_beta0)
    }

    /// SB3's `get_linear_fn(initial, final, fraction)` at `progress_remaining = 1 - t / total`.
    pub fn epsilon_at(&self, t: u64) -> f64 {
        let done = 1.0 - (1.0 - t as f64 / self.total_steps as f64);
        if done > self.exploration_fraction {
            self.final_eps
        } else {
            self.initial_eps
                + done * (self.final_eps - self.initial_eps) / self.exploration_fraction
        }
    }

    /// Mountain Car's parameters for this learner.
    pub fn env_params(&self) -> crate::env::Params {
        crate::env::Params {
            goal_reward: self.goal_reward,
            trig: self.cos,
            ..crate::env::Params::default()
        }
    }

    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.net.is_empty()
            || self.net.len() > MAX_LAYERS
            || self.net.iter().any(|&w| w == 0 || w > MAX_WIDTH)
        {
            return Err(ConfigError::Invalid {
                name: "net",
                value: format_net(&self.net),
                reason: format!(
                    "allowed: 1 to {MAX_LAYERS} comma-separated hidden widths, each \
                     1..={MAX_WIDTH}, e.g. 256,256"
                ),
            });
        }
        check_fields(self, &RANGES)?;
        if self.batch_size > self.buffer_size {
            return Err(ConfigError::Invalid {
                name: "batch-size",
                value: self.batch_size.to_string(),
                reason: format!(
                    "a batch cannot be larger than the replay buffer (--buffer-size {}); allowed: 1..={}",
                    self.buffer_size, self.buffer_size
                ),
            });
        }
        Range::count(0, self.total_steps).check("learning-starts", self.learning_starts as f64)?;
        if !(-1..=10_000).contains(&self.gradient_steps) {
            return Err(ConfigError::OutOfRange {
                name: "gradient-steps",
                value: self.gradient_steps.to_string(),
                allowed:
                    "-1 (SB3's: as many as environment steps since the last training) or 0..=10000"
                        .into(),
            });
        }
        if let Some(e) = self.episodes {
            Range::count(1, crate::learn::MAX_EPISODES as u64).check("episodes", e as f64)?;
        }
        check_finite("goal-reward", self.goal_reward)?;
        check_finite("v-min", self.v_min)?;
        check_finite("v-max", self.v_max)?;
        if self.v_min >= self.v_max {
            return Err(ConfigError::Invalid {
                name: "v-min",
                value: self.v_min.to_string(),
                reason: format!(
                    "the support needs v-min < v-max (--v-max {}); allowed: below v-max",
                    self.v_max
                ),
            });
        }
        if let Some(ft) = &self.ft {
            ft.validate()?;
        }
        if self.env.is_discrete() && self.obs_scale == ObsScale::Unit {
            return Err(ConfigError::Invalid {
                name: "obs-scale",
                value: "unit".into(),
                reason: format!(
                    "--env {} feeds the network a one-hot vector of the state, which takes no \
                     scaling: none only",
                    self.env
                ),
            });
        }
        if self.robustness && self.eval_episodes == 0 {
            return Err(ConfigError::Invalid {
                name: "robustness",
                value: "true".into(),
                reason: "needs --eval-episodes of at least 1".into(),
            });
        }
        Ok(())
    }
}

/// The allowed values of the deep learners' numeric options, by flag name: what
/// [`DeepConfig::validate`] checks and `--help` prints. The ranges that depend on another option
/// (`learning-starts` up to `total-steps`, `batch-size` up to `buffer-size`, `v-min` below
/// `v-max`) and `gradient-steps`'s -1 are checked beside them.
pub const RANGES: [(&str, Range); 20] = [
    ("lr", Range::above_to(0.0, 1.0)),
    ("adam-eps", Range::above_to(0.0, 1.0)),
    ("batch-size", Range::count(1, 65_536)),
    ("buffer-size", Range::count(1, 100_000_000)),
    ("total-steps", Range::count(1, 10_000_000_000)),
    ("train-freq", Range::count(1, 1_000_000)),
    ("target-update-interval", Range::count_from(1)),
    ("exploration-fraction", Range::above_to(0.0, 1.0)),
    ("initial-eps", Range::closed(0.0, 1.0)),
    ("final-eps", Range::closed(0.0, 1.0)),
    ("gamma", Range::closed(0.0, 1.0)),
    ("max-grad-norm", Range::above(0.0)),
    ("eval-episodes", Range::count(0, 1_000_000)),
    ("window", Range::count(1, 1_000_000)),
    ("per-alpha", Range::closed(0.0, 1.0)),
    ("per-beta0", Range::closed(0.0, 1.0)),
    ("per-eps", Range::above_to(0.0, 1.0)),
    ("n-step", Range::count(1, 1000)),
    ("atoms", Range::count(2, 1001)),
    ("noisy-sigma0", Range::above_to(0.0, 10.0)),
];

/// `256,256`.
pub fn format_net(net: &[usize]) -> String {
    net.iter()
        .map(|w| w.to_string())
        .collect::<Vec<_>>()
        .join(",")
}

/// Parses `256,256` (the `--net` flag); names the bad part.
pub fn parse_net(s: &str) -> Result<Vec<usize>, ConfigError> {
    let bad = |reason: String| ConfigError::Invalid {
        name: "net",
        value: s.to_string(),
        reason,
    };
    let net: Vec<usize> = s
        .split(',')
        .map(|t| {
            t.trim().parse::<usize>().map_err(|_| {
                bad(format!(
                    "'{}' is not a layer width; allowed: 1 to 8 comma-separated widths, each 1..=4096, e.g. 256,256",
                    t.trim()
                ))
            })
        })
        .collect::<Result<_, _>>()?;
    let cfg = DeepConfig {
        net,
        ..DeepConfig::zoo()
    };
    match cfg.validate() {
        Err(ConfigError::Invalid {
            name: "net",
            reason,
            ..
        }) => Err(bad(reason)),
        _ => Ok(cfg.net),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn epsilon_follows_sb3_linear_schedule() {
        let c = DeepConfig::zoo();
        assert_eq!(c.epsilon_at(0), 1.0);
        // Half-way through the 24000-step decay: 1 + 0.1 * (0.07 - 1) / 0.2 = 0.535.
        assert!((c.epsilon_at(12_000) - 0.535).abs() < 1e-12);
        assert!((c.epsilon_at(24_000) - 0.07).abs() < 1e-12);
        assert_eq!(c.epsilon_at(24_001), 0.07);
        assert_eq!(c.epsilon_at(120_000), 0.07);
    }

    #[test]
    fn net_specs_are_parsed_and_refused_by_name() {
        assert_eq!(parse_net("256,256").unwrap(), vec![256, 256]);
        assert_eq!(parse_net(" 64 ").unwrap(), vec![64]);
        for bad in [
            "256,0",
            "abc",
            "",
            "256,,256",
            "5000",
            "1,1,1,1,1,1,1,1,1",
            "-3",
        ] {
            let e = parse_net(bad).unwrap_err().to_string();
            assert!(e.contains("--net") && e.contains("allowed"), "{bad}: {e}");
        }
    }

    #[test]
    fn validation_names_each_parameter() {
        let z = DeepConfig::zoo();
        let cases: Vec<(DeepConfig, &str)> = vec![
            (
                DeepConfig {
                    lr: 0.0,
                    ..z.clone()
                },
                "--lr",
            ),
            (
                DeepConfig {
                    batch_size: 0,
                    ..z.clone()
                },
                "--batch-size",
            ),
            (
                DeepConfig {
                    batch_size: 20_000,
                    ..z.clone()
                },
                "--batch-size",
            ),
            (
                DeepConfig {
                    buffer_size: 0,
                    ..z.clone()
                },
                "--buffer-size",
            ),
            (
                DeepConfig {
                    learning_starts: 200_000,
                    ..z.clone()
                },
                "--learning-starts",
            ),
            (
                DeepConfig {
                    train_freq: 0,
                    ..z.clone()
                },
                "--train-freq",
            ),
            (
                DeepConfig {
                    target_update_interval: 0,
                    ..z.clone()
                },
                "--target-update-interval",
            ),
            (
                DeepConfig {
                    exploration_fraction: 0.0,
                    ..z.clone()
                },
                "--exploration-fraction",
            ),
            (
                DeepConfig {
                    final_eps: 1.5,
                    ..z.clone()
                },
                "--final-eps",
            ),
            (
                DeepConfig {
                    gamma: f64::NAN,
                    ..z.clone()
                },
                "--gamma",
            ),
            (
                DeepConfig {
                    max_grad_norm: -1.0,
                    ..z.clone()
                },
                "--max-grad-norm",
            ),
            (
                DeepConfig {
                    total_steps: 0,
                    ..z.clone()
                },
                "--total-steps",
            ),
            (
                DeepConfig {
                    episodes: Some(0),
                    ..z.clone()
                },
                "--episodes",
            ),
            (
                DeepConfig {
                    net: vec![256, 0],
                    ..z.clone()
                },
                "--net",
            ),
        ];
        for (cfg, flag) in cases {
            let e = cfg.validate().unwrap_err().to_string();
            assert!(e.contains(flag) && e.contains("allowed"), "{flag}: {e}");
        }
        z.validate().unwrap();
    }
}
