//! The perturbations of docs#perturbations, which turn the paper's robustness claims into measurable options:
//! a change of the environment's parameters and settings ([`EnvChanges`]), during training
//! ([`Shift`]) or for an evaluation, and a damaged policy ([`Perturb`]). Everything defaults to
//! the environment as Gymnasium registers it and draws nothing when off, so default results
//! never move.
//!
//! ```
//! use ftql::env::{Environment, Params, draws_noise};
//! use ftql::learn::perturb::EnvChanges;
//! let base = Params::default();
//! let changes: EnvChanges = "force=0.0008,velocity_noise=0.001".parse().unwrap();
//! let shifted = changes.shift(base).unwrap();
//! assert_eq!((shifted.force, shifted.velocity_noise), (0.0008, 0.001));
//! assert_eq!(shifted.gravity, base.gravity);
//! assert!(!draws_noise(&base) && draws_noise(&shifted));
//! assert!("goal_reward=0.5".parse::<EnvChanges>().unwrap().shift(base).is_err());
//! assert!("mass=2".parse::<EnvChanges>().unwrap_err().contains("mass"));
//! ```

use crate::env::{EnvKind, Environment};
use crate::error::ConfigError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;
use std::str::FromStr;

/// Longest time limit (keeps an episode's visit list and step counters small).
pub use crate::env::MAX_STEPS;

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
    /// The environment's parameters by name ([`TaskParams::PARAMS`](crate::env::TaskParams::PARAMS); a switch as 1 or 0).
    #[serde(flatten, deserialize_with = "given_params")]
    pub params: BTreeMap<String, f64>,
}

/// A study file's parameters (`shift = { is_slippery = false }`): each a parameter of some
/// environment, a switch given as `true` or `false` (or 1, 0), a number as a number.
fn given_params<'de, D: serde::Deserializer<'de>>(d: D) -> Result<BTreeMap<String, f64>, D::Error> {
    let given = BTreeMap::<String, serde_json::Value>::deserialize(d)?;
    let mut out = BTreeMap::new();
    for (k, v) in given {
        let k = k.replace('-', "_");
        let g = crate::env::params::Given::of(&k, &v).map_err(serde::de::Error::custom)?;
        let p = EnvKind::param_named(&k).ok_or_else(|| {
            serde::de::Error::custom(format!(
                "unknown name '{k}': allowed names are {}",
                change_keys()
            ))
        })?;
        let v = p
            .take(g)
            .map_err(|e| serde::de::Error::custom(format!("`{k}`: {e}")))?;
        out.insert(k, v);
    }
    Ok(out)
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

    /// `env` after these changes made during training ([`Shift`]): as [`EnvChanges::apply`], but
    /// the reward, which defines the task being learned, stays.
    pub fn shift<E: Environment>(&self, env: E) -> Result<E, ConfigError> {
        if self.params.contains_key(FIXED_DURING_TRAINING) {
            return Err(ConfigError::Invalid {
                name: "shift",
                value: self.to_string(),
                reason: "goal_reward cannot change during training".into(),
            });
        }
        self.apply(env)
    }

    /// `env` after these changes, validated; a parameter `env` does not have is refused by name.
    pub fn apply<E: Environment>(&self, mut env: E) -> Result<E, ConfigError> {
        for (k, &v) in &self.params {
            if !env.set_param(k, v) {
                return Err(ConfigError::Invalid {
                    name: "shift",
                    value: self.to_string(),
                    reason: format!("{k} is not a parameter of --env {}", E::SPEC.name),
                });
            }
        }
        let mut s = env.settings();
        let n = s.start.dims();
        if let Some(l) = self.start_low {
            s.start.set_low(&vec![l; n]);
        }
        if let Some(h) = self.start_high {
            s.start.set_high(&vec![h; n]);
        }
        if let Some(m) = self.max_steps {
            s.max_steps = m;
        }
        if let Some(p) = self.action_noise {
            s.action_noise = p;
        }
        env.set_settings(s);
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
                other if let Some(p) = EnvKind::param_named(other) => {
                    let v = p.parse(v).map_err(|e| format!("'{item}': {e}"))?;
                    c.params.insert(other.to_string(), v);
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
        for (k, &v) in &self.params {
            let shown = EnvKind::param_named(k).map_or_else(|| v.to_string(), |p| p.show(v));
            push(k, Some(shown));
        }
        write!(f, "{}", parts.join(","))
    }
}

/// A change of the environment during training: from episode `at + 1` on, the learner trains in
/// `task` (the Q table, epsilon and the finite-time reference carry on).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shift {
    pub at: u32,
    pub task: crate::learn::Task,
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
