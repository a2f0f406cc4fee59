//! The registry of environments: the one place that lists them. [`EnvKind`], the name `--env`
//! and study files use, and [`with_env!`](crate::with_env), the one `match` that reaches a concrete
//! type, are generated from the list in [`env_registry!`](crate::env_registry); everything else
//! is generic over [`Environment`](super::Environment) and reads what a task is from its folder.

use super::{Environment, TaskParams};
use crate::error::ConfigError;
use std::fmt;
use std::str::FromStr;

/// The list of environments, `Variant => parameter type`, in the order `--help` shows them (the
/// first is the default). Registering an environment is its line here; the variant's name in
/// lower case is the environment's [`Spec::name`](super::Spec::name) (tested). `$cb` is a macro of this crate
/// that receives the list after `($args)`.
#[macro_export]
#[doc(hidden)]
macro_rules! env_registry {
    ($cb:ident ! ($($args:tt)*)) => {
        $crate::$cb! { ($($args)*)
            MountainCar => $crate::env::mountaincar::Params,
            CartPole => $crate::env::cartpole::CartPole,
            Acrobot => $crate::env::acrobot::Acrobot,
            FrozenLake => $crate::env::frozenlake::FrozenLake,
            FrozenLake8x8 => $crate::env::frozenlake::FrozenLake8x8,
            CliffWalking => $crate::env::cliffwalking::CliffWalking,
            CliffWalkingSlippery => $crate::env::cliffwalking::CliffWalkingSlippery,
            Taxi => $crate::env::taxi::Taxi,
        }
    };
}

#[macro_export]
#[doc(hidden)]
macro_rules! __with_env {
    (($kind:expr, $E:ident, $body:expr) $($V:ident => $T:ty,)*) => {
        match $kind {
            $( $crate::env::EnvKind::$V => {
                type $E = $T;
                $body
            } )*
        }
    };
}

/// Run `$body` with `$E` the parameter type of the environment `$kind` (its default parameters
/// are `$E::default()`), the one `match` over environments.
#[macro_export]
macro_rules! with_env {
    ($kind:expr, $E:ident => $body:expr) => {
        $crate::env_registry!(__with_env!($kind, $E, $body))
    };
}

#[macro_export]
#[doc(hidden)]
macro_rules! __env_kind {
    (() $first:ident => $FT:ty, $($V:ident => $T:ty,)*) => {
        /// Which environment (`--env`, `env = "..."` in study files), by its
        /// [`Spec::name`](crate::env::Spec::name) or Gymnasium id.
        #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum EnvKind {
            #[default]
            $first,
            $( $V, )*
        }

        impl EnvKind {
            /// Every environment, in the registry's order.
            pub const ALL: &'static [EnvKind] = &[EnvKind::$first, $( EnvKind::$V, )*];
        }
    };
}

crate::env_registry!(__env_kind!());

/// Generate `pub enum $name`, one variant per environment holding its parameters, serialised as
/// `{"name": "cartpole", ...parameters}`, with `kind`, `of` and `get`.
#[macro_export]
#[doc(hidden)]
macro_rules! __env_value {
    (($(#[$m:meta])* $name:ident) $($V:ident => $T:ty,)*) => {
        $(#[$m])*
        #[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
        #[serde(tag = "name", rename_all = "lowercase")]
        pub enum $name {
            $( $V($T), )*
        }

        impl $name {
            /// Which environment.
            pub fn kind(&self) -> $crate::env::EnvKind {
                match self {
                    $( $name::$V(_) => $crate::env::EnvKind::$V, )*
                }
            }

            /// The default parameters of `kind`.
            pub fn of(kind: $crate::env::EnvKind) -> Self {
                match kind {
                    $( $crate::env::EnvKind::$V => $name::$V(<$T>::default()), )*
                }
            }

            /// The parameters, when they are `E`'s.
            pub fn get<E: $crate::env::Environment>(&self) -> Option<E> {
                match self {
                    $( $name::$V(p) => (p as &dyn std::any::Any).downcast_ref::<E>().copied(), )*
                }
            }

            /// The value holding `env`'s parameters.
            pub fn from_env<E: $crate::env::Environment>(env: E) -> Self {
                let any = &env as &dyn std::any::Any;
                $( if let Some(p) = any.downcast_ref::<$T>() {
                    return $name::$V(*p);
                } )*
                unreachable!("every environment is registered")
            }

            /// The parameters as `E`, with trigonometry `cos`; `E` must be this value's
            /// environment.
            pub fn env<E: $crate::env::Environment>(&self, cos: $crate::env::CosKind) -> E {
                let env = self.get::<E>().unwrap_or_else(|| {
                    panic!("a {} task is not {}", self.kind(), <E as $crate::env::Environment>::SPEC.name)
                });
                $crate::env::with_trig(env, cos)
            }
        }

        impl Default for $name {
            fn default() -> Self {
                Self::of($crate::env::EnvKind::default())
            }
        }
    };
}

impl EnvKind {
    /// The allowed names, for error messages and `--help`.
    pub fn names() -> String {
        EnvKind::ALL
            .iter()
            .map(|k| k.name())
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The tasks with a known finite model (docs#toy-text), for error messages.
    pub fn discrete_names() -> String {
        EnvKind::ALL
            .iter()
            .filter(|k| k.is_discrete())
            .map(|k| k.name())
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Whether the task has a known finite model and observes a state index (docs#toy-text).
    pub fn is_discrete(self) -> bool {
        crate::with_env!(self, E => E::default().as_discrete().is_some())
    }

    pub fn is_mountaincar(&self) -> bool {
        *self == EnvKind::MountainCar
    }

    pub fn name(self) -> &'static str {
        crate::with_env!(self, E => E::SPEC.name)
    }

    pub fn gym_id(self) -> &'static str {
        crate::with_env!(self, E => E::SPEC.gym_id)
    }

    pub fn n_actions(self) -> usize {
        crate::with_env!(self, E => E::N_ACTIONS)
    }

    /// Observation dimensions.
    pub fn obs_dims(self) -> usize {
        crate::with_env!(self, E => E::SPEC.obs_names.len())
    }

    /// The physics parameters an option can set (docs#parameters).
    pub fn params(self) -> &'static [super::Param] {
        crate::with_env!(self, E => E::PARAMS)
    }

    /// Gymnasium's observation space with the default parameters, a box's bounds as vectors.
    pub fn observation_space(self) -> super::Space<Vec<f64>> {
        crate::with_env!(self, E => match E::default().observation_space() {
            super::Space::Box { low, high } => super::Space::Box {
                low: low.as_ref().to_vec(),
                high: high.as_ref().to_vec(),
            },
            super::Space::Discrete(n) => super::Space::Discrete(n),
        })
    }

    /// Gymnasium's `reward_threshold` for this id, where it registers one.
    pub fn reward_threshold(self) -> Option<f64> {
        crate::with_env!(self, E => E::SPEC.reward_threshold)
    }

    /// The time limit with the default parameters (Gymnasium's `max_episode_steps`).
    pub fn max_steps(self) -> u32 {
        crate::with_env!(self, E => E::default().settings().max_steps)
    }

    /// The environments that have a parameter `name`.
    /// The declaration of the parameter `name`, from the first environment that has it (every
    /// environment that shares a name shares its kind, tested).
    pub fn param_named(name: &str) -> Option<super::Param> {
        EnvKind::ALL
            .iter()
            .find_map(|k| k.params().iter().find(|p| p.name == name).copied())
    }

    pub fn owners_of(name: &str) -> Vec<EnvKind> {
        EnvKind::ALL
            .iter()
            .copied()
            .filter(|k| k.params().iter().any(|p| p.name == name))
            .collect()
    }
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
            .iter()
            .copied()
            .find(|k| k.name() == s || k.gym_id() == s)
            .ok_or_else(|| ConfigError::Invalid {
                name: "env",
                value: s.to_string(),
                reason: format!("unknown environment; allowed: {}", EnvKind::names()),
            })
    }
}

impl serde::Serialize for EnvKind {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> serde::Deserialize<'de> for EnvKind {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

#[cfg(feature = "cli")]
impl clap::ValueEnum for EnvKind {
    fn value_variants<'a>() -> &'a [Self] {
        EnvKind::ALL
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(
            clap::builder::PossibleValue::new(self.name())
                .alias(self.gym_id())
                .help(self.gym_id()),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_variant_is_its_environment_name_in_lower_case() {
        for k in EnvKind::ALL {
            assert_eq!(format!("{k:?}").to_lowercase(), k.name());
            assert_eq!(k.name().parse::<EnvKind>().unwrap(), *k);
            assert_eq!(k.gym_id().parse::<EnvKind>().unwrap(), *k);
        }
        let e = "pendulum".parse::<EnvKind>().unwrap_err().to_string();
        assert!(e.contains("pendulum") && e.contains("cartpole"), "{e}");
    }

    #[test]
    fn every_parameter_has_a_doc_line_and_its_default_is_in_range() {
        for k in EnvKind::ALL {
            crate::with_env!(*k, E => {
                let e = E::default();
                e.validate().unwrap();
                for p in E::PARAMS {
                    assert!(!p.doc.trim().is_empty(), "{} {}", k, p.name);
                    assert_eq!(e.param(p.name), Some(p.default), "{} {}", k, p.name);
                    let mut f = e;
                    assert!(f.set_param(p.name, p.default));
                    assert_eq!(f, e);
                }
                assert_eq!(e.param("no_such"), None);
            });
        }
    }
}
