//! The perturbations of docs#perturbations, which turn the paper's robustness claims into measurable options:
//! the environment a learner trains in ([`EnvSettings`]: parameters, start range, time limit, action,
//! dynamics and observation noise), a change of it during training ([`Shift`]) and a damaged policy
//! ([`Perturb`]). Everything defaults to the paper's Mountain Car and draws nothing when off, so
//! default results never move.
//!
//! ```
//! use ftql::learn::perturb::{EnvChanges, EnvSettings};
//! let base = EnvSettings::default();
//! let changes: EnvChanges = "force=0.0008,velocity_noise=0.001".parse().unwrap();
//! let shifted = base.with(&changes).unwrap();
//! assert_eq!((shifted.force, shifted.velocity_noise), (0.0008, 0.001));
//! assert_eq!(shifted.gravity, base.gravity);
//! assert!(!base.noisy() && shifted.noisy());
//! assert!("mass=2".parse::<EnvChanges>().unwrap_err().contains("mass"));
//! ```

use crate::env::{CosKind, EnvKind, Environment, Noise, Params};
use crate::error::ConfigError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;
use std::str::FromStr;

/// The environment one learner trains in (docs#perturbations "Parameters", and the three noises).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvSettings {
    pub force: f64,
    pub gravity: f64,
    pub start_low: f64,
    pub start_high: f64,
    pub max_steps: u32,
    pub action_noise: f64,
    pub velocity_noise: f64,
    pub obs_noise_position: f64,
    pub obs_noise_velocity: f64,
}

impl Default for EnvSettings {
    fn default() -> Self {
        let p = Params::default();
        EnvSettings {
            force: p.force,
            gravity: p.gravity,
            start_low: p.start_low,
            start_high: p.start_high,
            max_steps: p.max_steps,
            action_noise: 0.0,
            velocity_noise: 0.0,
            obs_noise_position: 0.0,
            obs_noise_velocity: 0.0,
        }
    }
}

/// Longest time limit (keeps an episode's visit list and step counters small).
pub use crate::env::MAX_STEPS;

impl EnvSettings {
    /// Mountain Car's checks ([`Environment::validate`] of its parameters).
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.params(-1.0, CosKind::Libm).validate()
    }

    /// Whether any option draws from the learner's stream during an episode.
    pub fn noisy(&self) -> bool {
        !self.noise().is_off()
    }

    pub fn noise(&self) -> Noise {
        Noise {
            action: self.action_noise,
            velocity: self.velocity_noise,
            obs_position: self.obs_noise_position,
            obs_velocity: self.obs_noise_velocity,
        }
    }

    /// The environment's parameters with these settings.
    pub fn params(&self, goal_reward: f64, cos: CosKind) -> Params {
        Params {
            force: self.force,
            gravity: self.gravity,
            start_low: self.start_low,
            start_high: self.start_high,
            max_steps: self.max_steps,
            noise: self.noise(),
            goal_reward,
            cos,
            ..Params::default()
        }
    }

    /// These settings with `c`'s values where it has one (Mountain Car's parameters and the
    /// settings every environment has), validated.
    pub fn with(&self, c: &EnvChanges) -> Result<EnvSettings, ConfigError> {
        if c.params.contains_key(FIXED_DURING_TRAINING) {
            return Err(ConfigError::Invalid {
                name: "shift",
                value: c.to_string(),
                reason: "goal_reward cannot change during training".into(),
            });
        }
        Ok(EnvSettings::of(&c.apply(self.params(-1.0, CosKind::Libm))?))
    }

    /// The settings of Mountain Car's parameters `p`.
    pub fn of(p: &Params) -> EnvSettings {
        EnvSettings {
            force: p.force,
            gravity: p.gravity,
            start_low: p.start_low,
            start_high: p.start_high,
            max_steps: p.max_steps,
            action_noise: p.noise.action,
            velocity_noise: p.noise.velocity,
            obs_noise_position: p.noise.obs_position,
            obs_noise_velocity: p.noise.obs_velocity,
        }
    }
}

/// Values of an environment to change, each optional: a study's `shift = { force = 0.0008 }`, the
/// CLI's `--shift force=0.0008,gravity=0.003` (names with `_` or `-`): the settings every
/// environment has, and the parameters of the environment's own (docs#parameters).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EnvChanges {
    /// Every drawn state component's lower start bound.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_low: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_high: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_steps: Option<u32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub action_noise: Option<f64>,
    /// The environment's parameters by name ([`Environment::PARAMS`]).
    #[serde(flatten)]
    pub params: BTreeMap<String, f64>,
}

/// The one parameter a shift may not change: the reward defines the task being learned.
const FIXED_DURING_TRAINING: &str = "goal_reward";

/// The names a change may use.
pub fn change_keys() -> String {
    let mut parts: Vec<String> = EnvKind::ALL
        .iter()
        .map(|k| {
            let names: Vec<&str> = k
                .params()
                .iter()
                .map(|p| p.name)
                .filter(|n| *n != FIXED_DURING_TRAINING)
                .collect();
            format!("{} ({k})", names.join(", "))
        })
        .collect();
    parts.push("start_low, start_high, max_steps, action_noise (every environment)".into());
    parts.join("; ")
}

impl EnvChanges {
    pub fn is_empty(&self) -> bool {
        *self == EnvChanges::default()
    }

    /// `env` after these changes, validated; a parameter `env` does not have is refused by name.
    pub fn apply<E: Environment>(&self, mut env: E) -> Result<E, ConfigError> {
        for (k, &v) in &self.params {
            if !env.set_param(k, v) {
                return Err(ConfigError::Invalid {
                    name: "shift",
                    value: self.to_string(),
                    reason: format!("{k} is not a parameter of --env {}", E::NAME),
                });
            }
        }
        let n = env.start_dims();
        if let Some(l) = self.start_low {
            env.set_start_low(&vec![l; n]);
        }
        if let Some(h) = self.start_high {
            env.set_start_high(&vec![h; n]);
        }
        if let Some(m) = self.max_steps {
            env.set_max_steps(m);
        }
        if let Some(p) = self.action_noise {
            env.set_action_noise(p);
        }
        env.validate().map_err(|e| ConfigError::Invalid {
            name: "shift",
            value: self.to_string(),
            reason: e.to_string(),
        })?;
        Ok(env)
    }
}

impl FromStr for EnvChanges {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let mut c = EnvChanges::default();
        for item in s.split(',').map(str::trim).filter(|t| !t.is_empty()) {
            let (k, v) = item
                .split_once('=')
                .ok_or_else(|| format!("'{item}' is not name=value (names: {})", change_keys()))?;
            let k = k.trim().replace('-', "_");
            let f = || {
                v.trim()
                    .parse::<f64>()
                    .map_err(|_| format!("'{item}': {v} is not a number"))
            };
            match k.as_str() {
                "start_low" => c.start_low = Some(f()?),
                "start_high" => c.start_high = Some(f()?),
                "max_steps" => {
                    c.max_steps = Some(
                        v.trim()
                            .parse::<u32>()
                            .map_err(|_| format!("'{item}': {v} is not a whole number of steps"))?,
                    )
                }
                "action_noise" => c.action_noise = Some(f()?),
                other if !EnvKind::owners_of(other).is_empty() => {
                    c.params.insert(other.to_string(), f()?);
                }
                other => {
                    return Err(format!(
                        "unknown name '{other}' in '{item}': allowed names are {}",
                        change_keys()
                    ));
                }
            }
        }
        if c.is_empty() {
            return Err(format!(
                "no change given: name=value, names: {}",
                change_keys()
            ));
        }
        Ok(c)
    }
}

impl fmt::Display for EnvChanges {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut parts = Vec::new();
        let mut push = |k: &str, v: Option<String>| {
            if let Some(v) = v {
                parts.push(format!("{k}={v}"));
            }
        };
        push("start_low", self.start_low.map(|v| v.to_string()));
        push("start_high", self.start_high.map(|v| v.to_string()));
        push("max_steps", self.max_steps.map(|v| v.to_string()));
        push("action_noise", self.action_noise.map(|v| v.to_string()));
        for (k, v) in &self.params {
            push(k, Some(v.to_string()));
        }
        write!(f, "{}", parts.join(","))
    }
}

/// A change of the environment during training: from episode `at + 1` on, the learner trains in
/// `env` (the Q table, epsilon and the finite-time reference carry on).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shift {
    pub at: u32,
    pub env: EnvSettings,
}

/// A damaged policy: after episode `at`, every Q entry gets `q (2u - 1)` added, drawn in table order.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Perturb {
    pub at: u32,
    pub q: f64,
}

impl Perturb {
    /// Add the damage to `q` (docs#perturbations: `s (2u - 1)` per entry, in table order).
    pub fn apply(&self, q: &mut [f64], mut unit: impl FnMut() -> f64) {
        for v in q {
            *v += self.q * (2.0 * unit() - 1.0);
        }
    }
}

/// The episode after which the learner's world changed, if it did (a shift or a damaged policy).
pub fn change_at(shift: &Option<Shift>, perturb: &Option<Perturb>) -> Option<u32> {
    shift.map(|s| s.at).or(perturb.map(|p| p.at))
}
