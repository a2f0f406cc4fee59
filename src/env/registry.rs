//! The registry of environments: the one place that lists them, by the name `--env` and study
//! files use. Everything else is generic over [`Environment`](super::Environment) and reaches a
//! concrete type through [`with_env!`](crate::with_env).

use crate::error::ConfigError;
use std::fmt;
use std::str::FromStr;

/// Which environment (`--env`, `env = "..."` in study files).
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    Eq,
    Hash,
    serde::Serialize,
    serde::Deserialize,
    clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum EnvKind {
    /// Gymnasium's `MountainCar-v0` (the paper's task).
    #[default]
    #[serde(rename = "mountaincar")]
    #[value(name = "mountaincar")]
    MountainCar,
    /// Gymnasium's `CartPole-v1`.
    #[serde(rename = "cartpole")]
    #[value(name = "cartpole")]
    CartPole,
    /// Gymnasium's `Acrobot-v1`.
    Acrobot,
}

impl EnvKind {
    pub const ALL: [EnvKind; 3] = [EnvKind::MountainCar, EnvKind::CartPole, EnvKind::Acrobot];
    /// The allowed names, for error messages.
    pub const NAMES: &'static str = "mountaincar, cartpole, acrobot";

    pub fn is_mountaincar(&self) -> bool {
        *self == EnvKind::MountainCar
    }

    pub fn name(self) -> &'static str {
        crate::with_env!(self, E => <E as super::Environment>::NAME)
    }

    pub fn gym_id(self) -> &'static str {
        crate::with_env!(self, E => <E as super::Environment>::GYM_ID)
    }

    pub fn n_actions(self) -> usize {
        crate::with_env!(self, E => <E as super::Environment>::N_ACTIONS)
    }

    /// What a successful episode is (docs#success), for reports.
    pub fn success_rule(self) -> &'static str {
        match self {
            EnvKind::MountainCar => "the car reached the top: a return above -200",
            EnvKind::CartPole => "the pole stayed up for the 500 steps of the time limit",
            EnvKind::Acrobot => "the tip swung above the bar before the time limit",
        }
    }

    /// What a first success is called in figure titles.
    pub fn success_phrase(self) -> &'static str {
        match self {
            EnvKind::MountainCar => "reached the top",
            EnvKind::CartPole => "balanced the pole for 500 steps",
            EnvKind::Acrobot => "swung up",
        }
    }

    /// What reports call a step: Mountain Car's have always counted car-steps.
    pub fn step_word(self) -> &'static str {
        match self {
            EnvKind::MountainCar => "car-steps",
            _ => "env steps",
        }
    }

    /// Observation dimensions.
    pub fn obs_dims(self) -> usize {
        crate::with_env!(self, E => <E as super::Environment>::OBS_NAMES.len())
    }
}

/// Run `$body` with `$E` the parameter type of the environment `$kind` (its default parameters
/// are `$E::default()`). The one `match` over environments; adding one is a line here.
#[macro_export]
macro_rules! with_env {
    ($kind:expr, $E:ident => $body:expr) => {
        match $kind {
            $crate::env::EnvKind::MountainCar => {
                type $E = $crate::env::Params;
                $body
            }
            $crate::env::EnvKind::CartPole => {
                type $E = $crate::env::cartpole::CartPole;
                $body
            }
            $crate::env::EnvKind::Acrobot => {
                type $E = $crate::env::acrobot::Acrobot;
                $body
            }
        }
    };
}

impl fmt::Display for EnvKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for EnvKind {
    type Err = ConfigError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        EnvKind::ALL
            .into_iter()
            .find(|k| k.name() == s || k.gym_id() == s)
            .ok_or_else(|| ConfigError::Invalid {
                name: "env",
                value: s.to_string(),
                reason: format!("unknown environment; allowed: {}", EnvKind::NAMES),
            })
    }
}
