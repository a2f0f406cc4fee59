//! The one declaration of an environment's parameters ([`env_params!`](crate::env_params)): a
//! struct whose fields are Gymnasium's parameters, each with its doc line, default and allowed
//! range, from which the struct, its `Default` and its [`TaskParams`](super::TaskParams) (the
//! name-keyed access and the range checks) are generated. The options of `ftql run`, study
//! files, `--shift`, Python's keyword arguments and the docs' tables read
//! [`TaskParams::PARAMS`](super::TaskParams::PARAMS), so a parameter added here reaches all
//! of them (docs#parameters). A parameter is a number or a switch ([`ParamKind`]); the checks
//! every task's settings share (time limit, start box, noises) are here too.

use crate::error::{ConfigError, check_finite, check_range};

/// One physics parameter of an environment (docs#parameters): the name Gymnasium gives it, which
/// is also its study-file key, its `--shift` name and, with `-` for `_`, its CLI flag.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Param {
    pub name: &'static str,
    /// One line for `--help` and the docs' tables.
    pub doc: &'static str,
    /// The allowed range, as error messages and `--help` print it.
    pub allowed: &'static str,
    /// Gymnasium's value (a switch's as 1 or 0).
    pub default: f64,
    pub kind: ParamKind,
}

/// What a parameter holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamKind {
    /// A finite number.
    Number,
    /// A switch, `true` or `false` (by name: 1 or 0).
    Switch,
}

impl Param {
    /// The CLI flag's name (`force_mag` → `force-mag`).
    pub fn flag(&self) -> String {
        self.name.replace('_', "-")
    }

    /// `v` as a user writes it: a switch as `true` or `false`.
    pub fn show(&self, v: f64) -> String {
        match (self.kind, v == 1.0) {
            (ParamKind::Switch, true) => "true".into(),
            (ParamKind::Switch, false) => "false".into(),
            (ParamKind::Number, _) => v.to_string(),
        }
    }

    /// The value of `text` (a command line's): a number, or a switch's `true`, `false`, `1` or
    /// `0`; the error names what is allowed.
    pub fn parse(&self, text: &str) -> Result<f64, String> {
        let t = text.trim();
        match self.kind {
            ParamKind::Switch => match t {
                "true" | "1" => Ok(1.0),
                "false" | "0" => Ok(0.0),
                _ => Err(format!("'{t}' is not a switch: allowed {}", self.allowed)),
            },
            ParamKind::Number => t.parse().map_err(|_| format!("'{t}' is not a number")),
        }
    }

    /// The value of `given` (a study file's or Python's): a switch takes `true` or `false` (or 1,
    /// 0), a number a number.
    pub fn take(&self, given: Given) -> Result<f64, String> {
        match (self.kind, given) {
            (ParamKind::Number, Given::Number(x)) => Ok(x),
            (ParamKind::Switch, Given::Switch(b)) => Ok(if b { 1.0 } else { 0.0 }),
            (ParamKind::Switch, Given::Number(x)) if x == 0.0 || x == 1.0 => Ok(x),
            (ParamKind::Switch, Given::Number(x)) => {
                Err(format!("{x} is not a switch: allowed {}", self.allowed))
            }
            (ParamKind::Number, Given::Switch(b)) => {
                Err(format!("{b} is not a number: allowed {}", self.allowed))
            }
        }
    }
}

/// Declare an environment's parameter struct. The first block lists the parameters an option
/// sets: numbers (`name: f64 = default, if |v| ok, "allowed range";`) and switches
/// (`name: bool = default;`), the second the other fields with their defaults; the type's
/// [`TaskParams`](super::TaskParams) is generated from the first. By name (`param`, `set_param`, a shift's
/// changes) a switch is the number 1 or 0, and it is stored so (`study.json`).
#[macro_export]
macro_rules! env_params {
    (
        $(#[$meta:meta])*
        pub struct $T:ident {
            params {
                $( $(#[doc = $doc:literal])+ $p:ident: $pt:ident = $def:expr $(, if $ok:expr, $allowed:literal)?; )*
            }
            $( $(#[$fmeta:meta])* $f:ident: $ft:ty = $fdef:expr; )*
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
        pub struct $T {
            $( $(#[doc = $doc])+ #[serde(with = "crate::env::params::stored")] pub $p: $pt, )*
            $( $(#[$fmeta])* pub $f: $ft, )*
        }

        impl Default for $T {
            fn default() -> Self {
                $T { $( $p: $def, )* $( $f: $fdef, )* }
            }
        }

        impl $crate::env::TaskParams for $T {
            const PARAMS: &'static [$crate::env::Param] = &[
                $( $crate::env::Param {
                    name: stringify!($p),
                    doc: concat!($($doc),+),
                    allowed: $crate::__param_allowed!($pt $(, $allowed)?),
                    default: $crate::__param_number!($pt, $def),
                    kind: $crate::__param_kind!($pt),
                }, )*
            ];

            fn param(&self, name: &str) -> Option<f64> {
                match name {
                    $( stringify!($p) => Some($crate::env::params::Value::number(self.$p)), )*
                    _ => None,
                }
            }

            fn set_param(&mut self, name: &str, value: f64) -> bool {
                match name {
                    $( stringify!($p) => match $crate::env::params::Value::of_number(value) {
                        Some(v) => { self.$p = v; true }
                        None => false,
                    }, )*
                    _ => false,
                }
            }

            fn check_params(&self) -> Result<(), $crate::error::ConfigError> {
                $( $crate::__param_check!(self, $p, $pt $(, $ok, $allowed)?); )*
                Ok(())
            }
        }
    };
}

/// The settings of an [`Environment`](super::Environment) impl whose parameter struct has the
/// fields `max_steps`, `start_low` and `start_high` (arrays, one value per drawn state
/// component), `action_noise`, `obs_noise` (an array, one value per observed dimension) and
/// `trig`: `settings`, `set_settings` and `validate` (the parameters' ranges, then the
/// settings').
#[macro_export]
macro_rules! env_common_settings {
    () => {
        fn validate(&self) -> Result<(), $crate::error::ConfigError> {
            $crate::env::TaskParams::check_params(self)?;
            $crate::env::params::check_common(&$crate::env::Environment::settings(self))
        }
        // Read on every step (the noises, the time limit): inlined, only the fields used remain.
        #[inline]
        fn settings(&self) -> $crate::env::Settings<Self::Obs> {
            $crate::env::Settings {
                max_steps: self.max_steps,
                start: $crate::env::StartBox::new(&self.start_low, &self.start_high),
                action_noise: self.action_noise,
                obs_noise: self.obs_noise,
                trig: self.trig,
            }
        }
        fn set_settings(&mut self, s: $crate::env::Settings<Self::Obs>) {
            self.max_steps = s.max_steps;
            self.start_low.copy_from_slice(s.start.low());
            self.start_high.copy_from_slice(s.start.high());
            self.action_noise = s.action_noise;
            self.obs_noise = s.obs_noise;
            self.trig = s.trig;
        }
    };
}

/// A parameter's `allowed` text: a number's own, a switch's fixed one.
#[doc(hidden)]
#[macro_export]
macro_rules! __param_allowed {
    (f64, $allowed:literal) => {
        $allowed
    };
    (bool) => {
        $crate::env::params::SWITCH_ALLOWED
    };
}

/// A parameter's default as a number (a switch as 1 or 0), in a `const`.
#[doc(hidden)]
#[macro_export]
macro_rules! __param_number {
    (f64, $v:expr) => {
        $v
    };
    (bool, $v:expr) => {
        if $v { 1.0 } else { 0.0 }
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __param_kind {
    (f64) => {
        $crate::env::ParamKind::Number
    };
    (bool) => {
        $crate::env::ParamKind::Switch
    };
}

/// A number finite and in its range (a switch is always one of its two values).
#[doc(hidden)]
#[macro_export]
macro_rules! __param_check {
    ($s:ident, $p:ident, f64, $ok:expr, $allowed:literal) => {{
        let ok: fn(f64) -> bool = $ok;
        $crate::env::params::check(stringify!($p), $s.$p, ok, $allowed)?;
    }};
    ($s:ident, $p:ident, bool) => {};
}

/// What a switch allows, as `--help` and errors print it.
pub const SWITCH_ALLOWED: &str = "true or false (or 1, 0)";

/// The types a parameter can have, seen by name as a number (a switch as 1 or 0).
pub trait Value: Copy {
    fn number(self) -> f64;
    /// The value of `v`; `None` when `v` is not one (a switch takes 1 or 0).
    fn of_number(v: f64) -> Option<Self>;
}

impl Value for f64 {
    fn number(self) -> f64 {
        self
    }
    fn of_number(v: f64) -> Option<Self> {
        Some(v)
    }
}

impl Value for bool {
    fn number(self) -> f64 {
        if self { 1.0 } else { 0.0 }
    }
    fn of_number(v: f64) -> Option<Self> {
        (v == 0.0 || v == 1.0).then_some(v == 1.0)
    }
}

/// A parameter's value as a study file or Python gives it: a number, or a switch's `true` or
/// `false`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(untagged)]
pub enum Given {
    Switch(bool),
    Number(f64),
}

impl Given {
    /// The value a study file gives `name`; the error names it.
    pub fn of(name: &str, v: &serde_json::Value) -> Result<Given, String> {
        match v {
            serde_json::Value::Bool(b) => Ok(Given::Switch(*b)),
            serde_json::Value::Number(n) => Ok(Given::Number(n.as_f64().unwrap_or(f64::NAN))),
            other => Err(format!(
                "`{name}` = {other}: give a number, or true or false"
            )),
        }
    }
}

/// The stored form of a parameter (`study.json`): a number, a switch as 1 or 0, read from either.
pub mod stored {
    use super::{Given, Value};

    pub fn serialize<T: Value, S: serde::Serializer>(v: &T, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f64(v.number())
    }

    pub fn deserialize<'de, T: Value, D: serde::Deserializer<'de>>(d: D) -> Result<T, D::Error> {
        let n = match <Given as serde::Deserialize>::deserialize(d)? {
            Given::Switch(b) => b.number(),
            Given::Number(x) => x,
        };
        T::of_number(n).ok_or_else(|| serde::de::Error::custom(format!("{n} is not 1 or 0")))
    }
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

/// Longest time limit (keeps an episode's visit list and step counters small).
pub const MAX_STEPS: u32 = 1_000_000;

/// Checks shared by the environments' validation: each value finite and inside its
/// range (the error names the key and the range), the start box non-empty, the time limit and the
/// noises in range.
pub fn check_common<O: super::Vector<f64>>(s: &super::Settings<O>) -> Result<(), ConfigError> {
    check_max_steps(s.max_steps)?;
    check_start(s.start.low(), s.start.high())?;
    check_action_noise(s.action_noise)?;
    for &s in s.obs_noise.as_ref() {
        check_range("obs-noise", s, |v| v >= 0.0, ">= 0 (finite) per dimension")?;
    }
    Ok(())
}

/// The time limit in `1..=MAX_STEPS`.
pub fn check_max_steps(max_steps: u32) -> Result<(), ConfigError> {
    if !(1..=MAX_STEPS).contains(&max_steps) {
        return Err(ConfigError::OutOfRange {
            name: "max-steps",
            value: max_steps.to_string(),
            allowed: "1..=1000000".into(),
        });
    }
    Ok(())
}

/// Each start bound finite, and each component's range non-empty.
pub fn check_start(start_low: &[f64], start_high: &[f64]) -> Result<(), ConfigError> {
    for (&l, &h) in start_low.iter().zip(start_high) {
        check_finite("start-low", l)?;
        check_finite("start-high", h)?;
        if l > h {
            return Err(ConfigError::Invalid {
                name: "start-low",
                value: l.to_string(),
                reason: format!("the start range is empty: start-low must be <= start-high ({h})"),
            });
        }
    }
    Ok(())
}

/// The action noise a probability.
pub fn check_action_noise(p: f64) -> Result<(), ConfigError> {
    check_range(
        "action-noise",
        p,
        |v| (0.0..=1.0).contains(&v),
        "0 <= p <= 1",
    )?;
    Ok(())
}
