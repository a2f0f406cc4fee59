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
use crate::error::{ConfigError, Range, check_finite};
use crate::learn::FiniteTime;
use crate::learn::options::declare::Widths;
#[cfg(feature = "cli")]
use crate::learn::options::declare::{DEEP, RAINBOW};
pub use crate::nn::noisy::NoisyLayers;
use c51::default_support_for;
use serde::{Deserialize, Serialize};

/// Named settings of the deep learners.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// rl-baselines3-zoo's tuned MountainCar-v0 DQN (the default of the deep learners).
    Zoo,
}

#[cfg(feature = "cli")]
fn net_arg(s: &str) -> Result<Widths, String> {
    parse_net(s).map_err(|e| e.to_string())
}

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

crate::learner_config! {
    /// Every hyper-parameter of a DQN-family learner; names follow SB3's `DQN` and, for Rainbow's
    /// parts, docs#rainbow. The declared defaults are [`DeepConfig::zoo`]'s. A key missing from a
    /// serialised config takes its default, so manifests written before a part existed still read.
    // The help texts' `[deep]` is a tag `--help` shows, not a link.
    #[allow(rustdoc::broken_intra_doc_links)]
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    #[serde(default)]
    pub struct DeepConfig;

    /// The deep learners' options (docs#dqn, docs#rainbow), Stable-Baselines3's names.
    #[allow(rustdoc::broken_intra_doc_links)]
    #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
    #[cfg_attr(feature = "cli", derive(clap::Args))]
    pub struct DeepOptions;

    /// [deep] Named settings; zoo (rl-baselines3-zoo's tuned DQN for each task) is the default and
    /// the values shown below.
    flag preset: Preset; arg(value_enum, help_heading = DEEP),
    /// Double DQN: the online network picks the next action, the target network values it.
    pub double: bool = false,
    /// Dueling head: `Q = V + A - mean_a A`.
    pub dueling: bool = false,
    /// [deep] Hidden layer widths, comma-separated (1 to 8 layers, each 1..=4096).
    opt net: Widths = vec![256, 256]; arg(value_parser = net_arg, help_heading = DEEP),
    /// [deep] Adam learning rate.
    opt lr: f64 = 4e-3; in Range::above_to(0.0, 1.0); arg(help_heading = DEEP),
    /// [deep] Adam epsilon (PyTorch's default; SB3's DQN passes none).
    opt adam_eps: f64 = 1e-8; in Range::above_to(0.0, 1.0); arg(help_heading = DEEP),
    /// [deep] Transitions per gradient step (at most --buffer-size).
    opt batch_size: usize = 128; in Range::count(1, 65_536); arg(help_heading = DEEP),
    /// [deep] Replay buffer capacity.
    opt buffer_size: usize = 10_000; in Range::count(1, 100_000_000); arg(help_heading = DEEP),
    /// [deep] Environment steps of random actions before training (0..=total-steps).
    opt learning_starts: u64 = 1000; arg(help_heading = DEEP),
    /// [deep] Train every N environment steps.
    opt train_freq: u64 = 16; in Range::count(1, 1_000_000); arg(help_heading = DEEP),
    /// [deep] Gradient steps per training (0..=10000, or -1: as many as the environment steps
    /// since the last training, SB3's -1).
    opt gradient_steps: i64 = 8; arg(help_heading = DEEP),
    /// [deep] Hard target-network copy every N environment steps.
    opt target_update_interval: u64 = 600; in Range::count_from(1); arg(help_heading = DEEP),
    /// [deep] Share of --total-steps over which epsilon falls linearly.
    opt exploration_fraction: f64 = 0.2; in Range::above_to(0.0, 1.0); arg(help_heading = DEEP),
    /// [deep] Epsilon at the start (0 with noisy nets unless set).
    opt initial_eps: f64 = 1.0; in Range::closed(0.0, 1.0); arg(help_heading = DEEP),
    /// [deep] Epsilon after the decay (0 with noisy nets unless set).
    opt final_eps: f64 = 0.07; in Range::closed(0.0, 1.0); arg(help_heading = DEEP),
    pub gamma: f64 = 0.98; in Range::closed(0.0, 1.0),
    /// [deep] Gradient clipping by global norm.
    opt max_grad_norm: f64 = 10.0; in Range::above(0.0); arg(help_heading = DEEP),
    /// [deep] Environment-step budget.
    opt total_steps: u64 = 120_000; in Range::count(1, 10_000_000_000); arg(help_heading = DEEP),
    /// Optional episode budget; the run stops at whichever budget comes first.
    pub episodes: Option<u32> = None,
    /// Greedy evaluation episodes at the end (0: none).
    pub eval_episodes: u32 = 100; in Range::count(0, 1_000_000),
    /// Also evaluate under [`crate::learn::robustness::SUITE`]'s perturbations.
    pub robustness: bool = false,
    /// [deep] Network input: none (the f32 observation) or unit (the box mapped to [-1, 1]).
    opt obs_scale: ObsScale = ObsScale::None; arg(value_enum, help_heading = DEEP),
    /// Reward of the terminating step (Gymnasium -1).
    pub goal_reward: f64 = -1.0,
    /// Window length of the A/B/C metrics.
    pub window: u32 = 10; in Range::count(1, 1_000_000),
    /// Cosine of the dynamics; `libm` is Gymnasium-exact (the deep learners run the scalar env).
    pub cos: CosKind = CosKind::Libm,
    // Options only: their default follows --algo (double-dqn, dueling-dqn), resolved by hand.
    /// [deep] Double DQN's target: the online network picks the next action (--double,
    /// --double=false).
    flag double: bool; arg(num_args = 0..=1, default_missing_value = "true", value_name = "BOOL", help_heading = RAINBOW),
    /// [deep] Dueling head, Q = V + A - mean A (per atom with --c51).
    flag dueling: bool; arg(num_args = 0..=1, default_missing_value = "true", value_name = "BOOL", help_heading = RAINBOW),
    /// [deep] Prioritized replay (proportional, sum tree).
    opt per: bool = false; arg(num_args = 0..=1, default_missing_value = "true", value_name = "BOOL", help_heading = RAINBOW),
    /// [deep] Priority exponent alpha.
    opt per_alpha: f64 = 0.5; in Range::closed(0.0, 1.0); arg(help_heading = RAINBOW),
    /// [deep] Importance-sampling exponent at the start, annealed linearly to 1.
    opt per_beta0: f64 = 0.4; in Range::closed(0.0, 1.0); arg(help_heading = RAINBOW),
    /// [deep] Added to |delta| before the exponent.
    opt per_eps: f64 = 1e-6; in Range::above_to(0.0, 1.0); arg(help_heading = RAINBOW),
    /// [deep] n-step returns (1: the one-step target).
    opt n_step: u32 = 1; in Range::count(1, 1000); arg(value_name = "N", help_heading = RAINBOW),
    /// [deep] Distributional head C51 (a softmax over --atoms returns per action).
    opt c51: bool = false; arg(num_args = 0..=1, default_missing_value = "true", value_name = "BOOL", help_heading = RAINBOW),
    /// [deep] Atoms of the C51 support.
    opt atoms: u32 = 51; in Range::count(2, 1001); arg(help_heading = RAINBOW),
    /// [deep] Lowest atom, below --v-max. Unless set, the support is the task's range of
    /// discounted returns at this gamma (Mountain Car: [-1/(1 - gamma), 0]).
    opt v_min: f64 = -50.0; arg(allow_negative_numbers = true, help_heading = RAINBOW),
    /// [deep] Highest atom (see --v-min).
    opt v_max: f64 = 0.0; arg(allow_negative_numbers = true, help_heading = RAINBOW),
    /// [deep] Noisy nets (factorised Gaussian); epsilon is then 0 unless set. rainbow --noisy=false
    /// explores with the zoo's epsilon instead.
    opt noisy: bool = false; arg(num_args = 0..=1, default_missing_value = "true", value_name = "BOOL", help_heading = RAINBOW),
    /// [deep] Initial noise scale sigma0 of noisy layers (sigma = sigma0/sqrt(fan_in)).
    opt noisy_sigma0: f64 = 0.5; in Range::above_to(0.0, 10.0); arg(help_heading = RAINBOW),
    /// [deep] Which layers are noisy: heads (the output, or value and advantage) or all.
    opt noisy_layers: NoisyLayers = NoisyLayers::Heads; arg(value_enum, help_heading = RAINBOW),
    /// Algorithm 2's end-of-episode check on the episode return (docs#finite-time-deep-learners: `ft-dqn`,
    /// `ft-rainbow`; [`finite_time`]).
    pub ft: Option<FiniteTime> = None,
    /// The environment (docs#deep-learners-on-cartpole-and-acrobot; left out of Mountain Car's manifests, which read as before).
    pub env: EnvKind = EnvKind::MountainCar; serde(skip_serializing_if = "EnvKind::is_mountaincar"),
}

/// Widest hidden layer accepted.
pub const MAX_WIDTH: usize = 4096;
/// Most hidden layers accepted.
pub const MAX_LAYERS: usize = 8;

impl DeepConfig {
    /// rl-baselines3-zoo's tuned `MountainCar-v0` DQN (`hyperparams/dqn.yml`), value for value;
    /// everything it does not set is SB3's `DQN` default.
    pub fn zoo() -> Self {
        DeepConfig::default()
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
        self.check_ranges()?;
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
