//! The environments' parameters as options ([`EnvParams`]: by name, checked against `--env`
//! when the learner is built, a flag each on the command line) and the start range's bounds
//! ([`StartBound`]).

#[cfg(feature = "cli")]
use super::declare::ENVS;
#[cfg(feature = "cli")]
use crate::env::ParamKind;
use crate::env::params::Given;
use crate::env::{EnvKind, Environment};
use crate::error::ConfigError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Physics parameters by name (docs#parameters): every key is a parameter of some environment
/// ([`TaskParams::PARAMS`](crate::env::TaskParams::PARAMS)), checked against `--env` when the learner is built. On the command
/// line each parameter is a flag (`--masscart 2`), generated from the environments' declarations.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
#[serde(transparent)]
pub struct EnvParams(pub BTreeMap<String, f64>);

impl EnvParams {
    /// Every parameter of every environment, once, with the environments that have it and each
    /// one's default.
    pub fn declared() -> Vec<(crate::env::Param, Vec<(EnvKind, f64)>)> {
        let mut out: Vec<(crate::env::Param, Vec<(EnvKind, f64)>)> = Vec::new();
        for k in EnvKind::ALL {
            for p in k.params() {
                match out.iter_mut().find(|(q, _)| q.name == p.name) {
                    Some((_, owners)) => owners.push((*k, p.default)),
                    None => out.push((*p, vec![(*k, p.default)])),
                }
            }
        }
        out
    }

    /// Set `name` (with `_` or `-`) to `value` (a switch's `true` or `false`, or a number);
    /// refused when no environment has it, or when the value is not of its kind.
    pub fn set(&mut self, name: &str, value: Given) -> Result<(), String> {
        let name = name.replace('-', "_");
        let Some(p) = EnvKind::param_named(&name) else {
            return Err(unknown_key(&name));
        };
        let v = p.take(value).map_err(|e| format!("`{name}`: {e}"))?;
        self.0.insert(name, v);
        Ok(())
    }

    /// `E` with these parameters set; a parameter `E` does not have is refused by name.
    pub fn apply<E: Environment>(&self, env: &mut E) -> Result<(), ConfigError> {
        for (k, &v) in &self.0 {
            if !env.set_param(k, v) {
                let owners: Vec<String> = EnvKind::owners_of(k)
                    .iter()
                    .map(|e| e.to_string())
                    .collect();
                let own: Vec<String> = E::PARAMS
                    .iter()
                    .map(|p| format!("--{}", p.flag()))
                    .collect();
                return Err(ConfigError::Misplaced {
                    name: k.replace('_', "-"),
                    reason: format!(
                        "a parameter of {}, not of --env {}; --env {} takes {} \
                         (and start-low, start-high, max-steps, action-noise)",
                        owners.join(" and "),
                        E::SPEC.name,
                        E::SPEC.name,
                        own.join(", ")
                    ),
                });
            }
        }
        Ok(())
    }
}

fn unknown_key(name: &str) -> String {
    let params: Vec<String> = EnvParams::declared()
        .iter()
        .map(|(p, _)| p.name.to_string())
        .collect();
    format!(
        "unknown key `{name}`: neither a learner option (ftql run --help) nor a parameter of an \
         environment ({})",
        params.join(", ")
    )
}

impl<'de> Deserialize<'de> for EnvParams {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let map = BTreeMap::<String, serde_json::Value>::deserialize(d)?;
        let mut out = EnvParams::default();
        for (k, v) in map {
            let given = Given::of(&k, &v).map_err(serde::de::Error::custom)?;
            out.set(&k, given).map_err(serde::de::Error::custom)?;
        }
        Ok(out)
    }
}

#[cfg(feature = "cli")]
impl clap::FromArgMatches for EnvParams {
    fn from_arg_matches(m: &clap::ArgMatches) -> Result<Self, clap::Error> {
        let mut s = EnvParams::default();
        s.update_from_arg_matches(m)?;
        Ok(s)
    }

    fn update_from_arg_matches(&mut self, m: &clap::ArgMatches) -> Result<(), clap::Error> {
        for (p, _) in EnvParams::declared() {
            if let Some(v) = m.get_one::<f64>(p.name) {
                self.0.insert(p.name.to_string(), *v);
            }
        }
        Ok(())
    }
}

#[cfg(feature = "cli")]
impl clap::Args for EnvParams {
    fn augment_args(mut cmd: clap::Command) -> clap::Command {
        for (p, owners) in EnvParams::declared() {
            let defaults: Vec<String> = owners
                .iter()
                .map(|(k, d)| format!("{k} {}", p.show(*d)))
                .collect();
            let names: Vec<&str> = owners.iter().map(|(k, _)| k.name()).collect();
            let arg = clap::Arg::new(p.name)
                .long(p.flag())
                .value_parser(clap::builder::ValueParser::new(move |s: &str| p.parse(s)));
            let arg = match p.kind {
                ParamKind::Number => arg.value_name("X").allow_negative_numbers(true),
                // `--is-slippery` alone is `--is-slippery true`.
                ParamKind::Switch => arg
                    .value_name("BOOL")
                    .num_args(0..=1)
                    .default_missing_value("true"),
            };
            cmd = cmd.arg(
                arg.help(format!(
                    "[{}] {}. Allowed: {}. Default: {}",
                    names.join(", "),
                    p.doc.trim().trim_end_matches('.'),
                    p.allowed,
                    defaults.join(", ")
                ))
                .help_heading(ENVS),
            );
        }
        cmd
    }

    fn augment_args_for_update(cmd: clap::Command) -> clap::Command {
        Self::augment_args(cmd)
    }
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
