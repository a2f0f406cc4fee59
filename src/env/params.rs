//! The one declaration of an environment's parameters ([`env_params!`](crate::env_params)): a
//! struct whose fields are Gymnasium's parameters, each with its doc line, default and allowed
//! range, from which the struct, its `Default`, the name-keyed access of
//! [`Environment::param`](super::Environment::param) and the range checks are generated. The
//! options of `ftql run`, study files, `--shift`, Python's keyword arguments and the docs' tables
//! read [`Environment::PARAMS`](super::Environment::PARAMS), so a parameter added here reaches all
//! of them (docs#parameters).

use crate::error::ConfigError;

/// Declare an environment's parameter struct. The first block lists the physics parameters
/// (`f64`, each `name: f64 = default, if |v| ok, "allowed range";`), the second the other fields
/// with their defaults. Inside `impl Environment for T`, [`env_param_methods!`](crate::env_param_methods)
/// supplies `PARAMS`, `param`, `set_param` and the parameter checks.
#[macro_export]
macro_rules! env_params {
    (
        $(#[$meta:meta])*
        pub struct $T:ident {
            params {
                $( $(#[doc = $doc:literal])+ $p:ident: f64 = $def:expr, if $ok:expr, $allowed:literal; )*
            }
            $( $(#[$fmeta:meta])* $f:ident: $ft:ty = $fdef:expr; )*
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
        pub struct $T {
            $( $(#[doc = $doc])+ pub $p: f64, )*
            $( $(#[$fmeta])* pub $f: $ft, )*
        }

        impl Default for $T {
            fn default() -> Self {
                $T { $( $p: $def, )* $( $f: $fdef, )* }
            }
        }

        impl $T {
            /// Every parameter of the declaration, in order.
            pub const DECLARED: &'static [$crate::env::Param] = &[
                $( $crate::env::Param {
                    name: stringify!($p),
                    doc: concat!($($doc),+),
                    allowed: $allowed,
                    default: $def,
                }, )*
            ];

            /// The parameter named `name`.
            pub fn get_param(&self, name: &str) -> Option<f64> {
                match name {
                    $( stringify!($p) => Some(self.$p), )*
                    _ => None,
                }
            }

            /// Set the parameter named `name`; false when there is none.
            pub fn put_param(&mut self, name: &str, value: f64) -> bool {
                match name {
                    $( stringify!($p) => { self.$p = value; true } )*
                    _ => false,
                }
            }

            /// Each parameter finite and in its range, the first that is not named.
            pub fn check_params(&self) -> Result<(), $crate::error::ConfigError> {
                $( {
                    let ok: fn(f64) -> bool = $ok;
                    $crate::env::params::check(stringify!($p), self.$p, ok, $allowed)?;
                } )*
                Ok(())
            }
        }
    };
}

/// `PARAMS`, `param` and `set_param` of an [`Environment`](super::Environment) impl whose type was
/// declared with [`env_params!`](crate::env_params).
#[macro_export]
macro_rules! env_param_methods {
    () => {
        const PARAMS: &'static [$crate::env::Param] = Self::DECLARED;
        fn param(&self, name: &str) -> Option<f64> {
            self.get_param(name)
        }
        fn set_param(&mut self, name: &str, value: f64) -> bool {
            self.put_param(name, value)
        }
    };
}

/// The settings every environment has, for a parameter struct with the fields `max_steps`,
/// `start_low`, `start_high` and `obs_noise` (arrays, one value per drawn state component and per
/// observed dimension), `action_noise` and `trig`: their accessors in `impl Environment`, and
/// `validate` (the parameters' ranges, then the settings').
#[macro_export]
macro_rules! env_common_settings {
    () => {
        fn validate(&self) -> Result<(), $crate::error::ConfigError> {
            self.check_params()?;
            $crate::env::spec::check_common(
                self.max_steps,
                &self.start_low,
                &self.start_high,
                self.action_noise,
                &self.obs_noise,
            )
        }
        fn max_steps(&self) -> u32 {
            self.max_steps
        }
        fn set_max_steps(&mut self, steps: u32) {
            self.max_steps = steps;
        }
        fn set_start_low(&mut self, low: &[f64]) {
            self.start_low.copy_from_slice(low);
        }
        fn set_start_high(&mut self, high: &[f64]) {
            self.start_high.copy_from_slice(high);
        }
        fn start_range(&self) -> (Vec<f64>, Vec<f64>) {
            (self.start_low.to_vec(), self.start_high.to_vec())
        }
        fn action_noise(&self) -> f64 {
            self.action_noise
        }
        fn set_action_noise(&mut self, p: f64) {
            self.action_noise = p;
        }
        fn obs_noise(&self) -> Self::Obs {
            self.obs_noise
        }
        fn set_obs_noise(&mut self, s: &[f64]) {
            self.obs_noise.copy_from_slice(s);
        }
        fn trig(&self) -> $crate::env::CosKind {
            self.trig
        }
        fn with_trig(self, trig: $crate::env::CosKind) -> Self {
            Self { trig, ..self }
        }
    };
}

/// A parameter finite and `ok`; the error names its flag and range.
pub fn check(
    name: &str,
    v: f64,
    ok: fn(f64) -> bool,
    allowed: &'static str,
) -> Result<(), ConfigError> {
    if v.is_finite() && ok(v) {
        Ok(())
    } else {
        Err(ConfigError::Param {
            name: name.replace('_', "-"),
            value: v.to_string(),
            allowed: allowed.to_string(),
        })
    }
}
