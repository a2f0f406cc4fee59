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
//! let shifted = base.with(&changes);
//! assert_eq!((shifted.force, shifted.velocity_noise), (0.0008, 0.001));
//! assert_eq!(shifted.gravity, base.gravity);
//! assert!(!base.noisy() && shifted.noisy());
//! assert!("mass=2".parse::<EnvChanges>().unwrap_err().contains("mass"));
//! ```

use crate::env::{CosKind, Noise, Params};
use crate::error::{ConfigError, check_range};
use serde::{Deserialize, Serialize};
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
pub const MAX_STEPS: u32 = 1_000_000;

impl EnvSettings {
    pub fn validate(&self) -> Result<(), ConfigError> {
        let nonneg = |v: f64| v >= 0.0;
        check_range("force", self.force, nonneg, ">= 0 (finite)")?;
        check_range("gravity", self.gravity, nonneg, ">= 0 (finite)")?;
        let track = |v: f64| (-1.2..=0.6).contains(&v);
        check_range(
            "start-low",
            self.start_low,
            track,
            "-1.2 <= start-low <= 0.6",
        )?;
        check_range(
            "start-high",
            self.start_high,
            track,
            "-1.2 <= start-high <= 0.6",
        )?;
        if self.start_low > self.start_high {
            return Err(ConfigError::Invalid {
                name: "start-low",
                value: self.start_low.to_string(),
                reason: format!(
                    "the start range is empty: start-low must be <= start-high ({})",
                    self.start_high
                ),
            });
        }
        if !(1..=MAX_STEPS).contains(&self.max_steps) {
            return Err(ConfigError::OutOfRange {
                name: "max-steps",
                value: self.max_steps.to_string(),
                allowed: "1..=1000000",
            });
        }
        check_range(
            "action-noise",
            self.action_noise,
            |v| (0.0..=1.0).contains(&v),
            "0 <= p <= 1",
        )?;
        check_range(
            "velocity-noise",
            self.velocity_noise,
            nonneg,
            ">= 0 (finite)",
        )?;
        check_range(
            "obs-noise-position",
            self.obs_noise_position,
            nonneg,
            ">= 0 (finite)",
        )?;
        check_range(
            "obs-noise-velocity",
            self.obs_noise_velocity,
            nonneg,
            ">= 0 (finite)",
        )?;
        Ok(())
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

    /// These settings with `c`'s values where it has one.
    pub fn with(&self, c: &EnvChanges) -> EnvSettings {
        EnvSettings {
            force: c.force.unwrap_or(self.force),
            gravity: c.gravity.unwrap_or(self.gravity),
            start_low: c.start_low.unwrap_or(self.start_low),
            start_high: c.start_high.unwrap_or(self.start_high),
            max_steps: c.max_steps.unwrap_or(self.max_steps),
            action_noise: c.action_noise.unwrap_or(self.action_noise),
            velocity_noise: c.velocity_noise.unwrap_or(self.velocity_noise),
            obs_noise_position: c.obs_noise_position.unwrap_or(self.obs_noise_position),
            obs_noise_velocity: c.obs_noise_velocity.unwrap_or(self.obs_noise_velocity),
        }
    }
}

/// Values of [`EnvSettings`] to change, each optional: a study's `shift = { force = 0.0008 }`, the
/// CLI's `--shift force=0.0008,gravity=0.003` (names with `_` or `-`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvChanges {
    pub force: Option<f64>,
    pub gravity: Option<f64>,
    pub start_low: Option<f64>,
    pub start_high: Option<f64>,
    pub max_steps: Option<u32>,
    pub action_noise: Option<f64>,
    pub velocity_noise: Option<f64>,
    pub obs_noise_position: Option<f64>,
    pub obs_noise_velocity: Option<f64>,
    // CartPole's and Acrobot's parameters (docs#parameters); Mountain Car refuses them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub masscart: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub masspole: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_mag: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tau: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link_length_1: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link_length_2: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link_mass_1: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link_mass_2: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link_com_pos_1: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link_com_pos_2: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link_moi: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque_noise_max: Option<f64>,
}

/// The names a change may use.
pub const CHANGE_KEYS: &str = "force, gravity, start_low, start_high, max_steps, action_noise, \
                               velocity_noise, obs_noise_position, obs_noise_velocity (mountaincar); \
                               gravity, masscart, masspole, length, force_mag, tau (cartpole); \
                               link_length_1, link_length_2, link_mass_1, link_mass_2, \
                               link_com_pos_1, link_com_pos_2, link_moi, torque_noise_max (acrobot); \
                               start_low, start_high, max_steps, action_noise (every environment)";

impl EnvChanges {
    pub fn is_empty(&self) -> bool {
        *self == EnvChanges::default()
    }

    /// CartPole's and Acrobot's keys, by name (`None` where not changed).
    pub fn task_keys(&self) -> [(&'static str, Option<f64>); 13] {
        [
            ("masscart", self.masscart),
            ("masspole", self.masspole),
            ("length", self.length),
            ("force_mag", self.force_mag),
            ("tau", self.tau),
            ("link_length_1", self.link_length_1),
            ("link_length_2", self.link_length_2),
            ("link_mass_1", self.link_mass_1),
            ("link_mass_2", self.link_mass_2),
            ("link_com_pos_1", self.link_com_pos_1),
            ("link_com_pos_2", self.link_com_pos_2),
            ("link_moi", self.link_moi),
            ("torque_noise_max", self.torque_noise_max),
        ]
    }

    /// Mountain Car's own keys that are set.
    pub fn mountaincar_keys(&self) -> Vec<&'static str> {
        [
            ("force", self.force.is_some()),
            ("velocity_noise", self.velocity_noise.is_some()),
            ("obs_noise_position", self.obs_noise_position.is_some()),
            ("obs_noise_velocity", self.obs_noise_velocity.is_some()),
        ]
        .into_iter()
        .filter(|(_, s)| *s)
        .map(|(k, _)| k)
        .collect()
    }
}

impl FromStr for EnvChanges {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let mut c = EnvChanges::default();
        for item in s.split(',').map(str::trim).filter(|t| !t.is_empty()) {
            let (k, v) = item
                .split_once('=')
                .ok_or_else(|| format!("'{item}' is not name=value (names: {CHANGE_KEYS})"))?;
            let k = k.trim().replace('-', "_");
            let f = || {
                v.trim()
                    .parse::<f64>()
                    .map_err(|_| format!("'{item}': {v} is not a number"))
            };
            match k.as_str() {
                "force" => c.force = Some(f()?),
                "gravity" => c.gravity = Some(f()?),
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
                "velocity_noise" => c.velocity_noise = Some(f()?),
                "obs_noise_position" => c.obs_noise_position = Some(f()?),
                "obs_noise_velocity" => c.obs_noise_velocity = Some(f()?),
                "masscart" => c.masscart = Some(f()?),
                "masspole" => c.masspole = Some(f()?),
                "length" => c.length = Some(f()?),
                "force_mag" => c.force_mag = Some(f()?),
                "tau" => c.tau = Some(f()?),
                "link_length_1" => c.link_length_1 = Some(f()?),
                "link_length_2" => c.link_length_2 = Some(f()?),
                "link_mass_1" => c.link_mass_1 = Some(f()?),
                "link_mass_2" => c.link_mass_2 = Some(f()?),
                "link_com_pos_1" => c.link_com_pos_1 = Some(f()?),
                "link_com_pos_2" => c.link_com_pos_2 = Some(f()?),
                "link_moi" => c.link_moi = Some(f()?),
                "torque_noise_max" => c.torque_noise_max = Some(f()?),
                other => {
                    return Err(format!(
                        "unknown name '{other}' in '{item}': allowed names are {CHANGE_KEYS}"
                    ));
                }
            }
        }
        if c.is_empty() {
            return Err(format!("no change given: name=value, names: {CHANGE_KEYS}"));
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
        push("force", self.force.map(|v| v.to_string()));
        push("gravity", self.gravity.map(|v| v.to_string()));
        push("start_low", self.start_low.map(|v| v.to_string()));
        push("start_high", self.start_high.map(|v| v.to_string()));
        push("max_steps", self.max_steps.map(|v| v.to_string()));
        push("action_noise", self.action_noise.map(|v| v.to_string()));
        push("velocity_noise", self.velocity_noise.map(|v| v.to_string()));
        push(
            "obs_noise_position",
            self.obs_noise_position.map(|v| v.to_string()),
        );
        push(
            "obs_noise_velocity",
            self.obs_noise_velocity.map(|v| v.to_string()),
        );
        for (k, v) in self.task_keys() {
            push(k, v.map(|v| v.to_string()));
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
