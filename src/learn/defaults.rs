//! Every learner option's default, read from the code that applies it: each algorithm is resolved
//! on each environment with no option set ([`Options::to_learner`]) and the values it took are
//! read back by name. `--help` prints these, so a default is written once, where it takes effect.
//!
//! ```
//! use ftql::learn::defaults::defaults;
//! let d = defaults();
//! assert_eq!(d["alpha"], "0.2 (ql, ftql)");
//! assert_eq!(
//!     d["gamma"],
//!     "0.9 (ql, ftql); 0.98 (deep on mountaincar); 0.99 (deep on cartpole, acrobot, frozenlake, \
//!      frozenlake8x8, cliffwalking, cliffwalkingslippery, taxi)"
//! );
//! assert!(d["start_low"].contains("mountaincar -0.6"));
//! ```

use super::options::{Algo, EnvParams, Learner, Options};
use crate::env::{EnvKind, Environment};
use crate::learn::deep::DeepConfig;
use crate::learn::profile::Profile;
use crate::learn::{FiniteTime, LearnerConfig};
use clap::ValueEnum;
use serde_json::Value;
use std::collections::BTreeMap;

/// Option key (as in a study file, `_` for `-`) → its default, e.g. `gamma` → `0.9 (ql, ftql);
/// 0.98 (deep)`. Keys without a fixed default (`seed`-like or off unless set) are absent.
pub fn defaults() -> BTreeMap<String, String> {
    let keys = Keys::new();
    let mut by_key: BTreeMap<String, Vec<(Algo, EnvKind, String)>> = BTreeMap::new();
    for &algo in Algo::value_variants() {
        for env in envs_of(algo) {
            for (k, v) in resolved(&learner_of(algo, env), &keys) {
                by_key.entry(k).or_default().push((algo, env, v));
            }
        }
    }
    let mut out: BTreeMap<String, String> = by_key
        .into_iter()
        .map(|(k, rows)| (k, describe(&rows)))
        .collect();
    let mut by_env: BTreeMap<String, Vec<(EnvKind, String)>> = BTreeMap::new();
    for &env in EnvKind::ALL {
        for (k, v) in env_settings(env) {
            by_env.entry(k).or_default().push((env, v));
        }
    }
    for (k, rows) in by_env {
        let text = if rows.iter().all(|r| r.1 == rows[0].1) {
            rows[0].1.clone()
        } else {
            let each: Vec<String> = rows.iter().map(|(e, v)| format!("{e} {v}")).collect();
            each.join("; ")
        };
        out.insert(k, text);
    }
    out
}

/// Option key → its allowed values as `--help` writes them, from the ranges declared with the
/// options ([`LearnerConfig::ranges`], [`FiniteTime::ranges`], [`DeepConfig::ranges`]); where
/// the families differ, each family's.
pub fn ranges() -> BTreeMap<String, String> {
    let mut seen: BTreeMap<String, Vec<(&str, crate::error::Range)>> = BTreeMap::new();
    let families = [
        ("ql, ftql", LearnerConfig::ranges()),
        ("ftql, ft-*", FiniteTime::ranges()),
        ("deep", DeepConfig::ranges()),
    ];
    for (family, table) in families {
        for (name, r) in table {
            seen.entry(name.to_string()).or_default().push((family, r));
        }
    }
    seen.into_iter()
        .map(|(k, rs)| {
            let flag = k.replace('_', "-");
            let text = if rs.iter().all(|r| r.1 == rs[0].1) {
                rs[0].1.text(&flag)
            } else {
                let each: Vec<String> = rs
                    .iter()
                    .map(|(f, r)| format!("{} ({f})", r.text(&flag)))
                    .collect();
                each.join("; ")
            };
            (k, text)
        })
        .collect()
}

/// `algo` on `env` with no option set.
fn learner_of(algo: Algo, env: EnvKind) -> Learner {
    let mut o = Options::default();
    o.common.algo = Some(algo);
    o.common.env = Some(env);
    o.to_learner()
        .expect("every algorithm runs on every environment")
}

/// The environments `algo` runs on: every one (the deep learners take a toy-text task's state as
/// its one-hot vector, docs#toy-text).
pub fn envs_of(_algo: Algo) -> Vec<EnvKind> {
    EnvKind::ALL.to_vec()
}

/// `algo`'s defaults as a table, one row per option in `--help`'s order and one column per
/// environment: `(flag, [value on each of envs_of(algo)])`, `-` where the option has no default.
pub fn table(algo: Algo) -> Vec<(String, Vec<String>)> {
    let keys = Keys::new();
    let per_env: Vec<BTreeMap<String, String>> = envs_of(algo)
        .into_iter()
        .map(|env| {
            let mut m: BTreeMap<String, String> = resolved(&learner_of(algo, env), &keys)
                .into_iter()
                .collect();
            if !algo.is_deep() {
                m.extend(env_settings(env));
            }
            m
        })
        .collect();
    keys.options
        .into_iter()
        .filter(|k| per_env.iter().any(|m| m.contains_key(k)))
        .map(|k| {
            let row = per_env
                .iter()
                .map(|m| m.get(&k).cloned().unwrap_or_else(|| "-".into()))
                .collect();
            (format!("--{}", k.replace('_', "-")), row)
        })
        .collect()
}

/// The resolved learner's options by key: its configuration's fields, with Algorithm 2's
/// brought to the top.
fn resolved(learner: &Learner, keys: &Keys) -> Vec<(String, String)> {
    let v = match learner {
        Learner::Tabular(c) => serde_json::to_value(c),
        Learner::Deep(c) => serde_json::to_value(c),
    }
    .expect("configurations serialise");
    let Value::Object(mut m) = v else {
        unreachable!("a configuration is a map")
    };
    for nested in ["finite_time", "ft"] {
        if let Some(Value::Object(ft)) = m.remove(nested) {
            m.extend(ft);
        }
    }
    if let Learner::Tabular(c) = learner {
        // Serialised only when set (manifests stay as they were); their defaults are these.
        m.insert("eval_episodes".into(), c.eval_episodes.into());
        m.insert("robustness".into(), c.robustness.into());
    }
    m.into_iter()
        .filter(|(k, _)| keys.shown(k))
        .filter_map(|(k, v)| text(&v).map(|t| (k, t)))
        .collect()
}

/// The environment's own settings that the tabular learners expose as options (the deep
/// learners run each environment as Gymnasium registers it).
fn env_settings(env: EnvKind) -> Vec<(String, String)> {
    crate::with_env!(env, E => {
        let e = E::default();
        let s = e.settings();
        let grid = e.grid_bounds();
        let list = |v: &[f64]| Value::from(v.to_vec());
        vec![
            ("start_low".to_string(), list(s.start.low())),
            ("start_high".to_string(), list(s.start.high())),
            ("max_steps".to_string(), s.max_steps.into()),
            ("action_noise".to_string(), s.action_noise.into()),
            ("obs_noise".to_string(), list(s.obs_noise.as_ref())),
            ("grid_low".to_string(), list(&grid.low[..grid.len as usize])),
            ("grid_high".to_string(), list(&grid.high[..grid.len as usize])),
        ]
    })
    .into_iter()
    .filter_map(|(k, v)| text(&v).map(|t| (k, t)))
    .collect()
}

/// The keys a resolved configuration is read back for, built once per call of [`defaults`] or
/// [`table`] (clap builds the whole `Options` command to list them).
struct Keys {
    /// Every key of [`Options`], in `--help`'s order.
    options: Vec<String>,
    /// The environments' own parameters: they print their defaults with their declaration
    /// (docs#parameters).
    params: Vec<&'static str>,
}

impl Keys {
    fn new() -> Keys {
        use clap::CommandFactory as _;
        #[derive(clap::Parser)]
        struct Probe {
            #[command(flatten)]
            o: Options,
        }
        Keys {
            options: Probe::command()
                .get_arguments()
                .map(|a| a.get_id().to_string())
                .collect(),
            params: EnvParams::declared().iter().map(|p| p.0.name).collect(),
        }
    }

    /// A learner option with a default of its own (`env` is what is being resolved).
    fn shown(&self, k: &str) -> bool {
        self.options.iter().any(|o| o == k) && k != "env" && !self.params.contains(&k)
    }
}

/// A value as a flag takes it: numbers as Rust prints them, lists comma-separated (one number if
/// all alike), `None` for an unset option.
fn text(v: &Value) -> Option<String> {
    match v {
        Value::Null => None,
        Value::Bool(b) => Some(b.to_string()),
        Value::Number(n) => Some(match n.as_f64() {
            Some(f) if n.is_f64() => number(f),
            _ => n.to_string(),
        }),
        Value::String(s) => Some(s.clone()),
        Value::Array(items) => {
            let parts: Vec<String> = items.iter().filter_map(text).collect();
            // One bound for every component, as the flags accept it (numbers only: `--net
            // 256,256` is two layers).
            let same = parts.len() > 1 && parts.iter().all(|p| *p == parts[0]);
            if same && items.iter().all(Value::is_f64) {
                Some(parts[0].clone())
            } else {
                Some(parts.join(","))
            }
        }
        Value::Object(_) => None,
    }
}

/// The shortest text that reads back as `f`: an f32 widened to f64 prints as the f32 it was
/// (`-1.2`, not `-1.2000000476837158`), tiny values in exponent form (`1e-8`).
fn number(f: f64) -> String {
    let narrow = f as f32;
    let t = if narrow as f64 == f {
        narrow.to_string()
    } else {
        f.to_string()
    };
    if f != 0.0 && f.abs() < 1e-4 {
        format!("{f:e}")
    } else {
        t
    }
}

fn name<T: ValueEnum>(v: &T) -> String {
    v.to_possible_value()
        .expect("no skipped variants")
        .get_name()
        .to_string()
}

/// `0.9 (ql, ftql); 0.98 (deep)`: values in the order first met, each with the algorithms (and,
/// where it varies, the environments) that take it.
fn describe(rows: &[(Algo, EnvKind, String)]) -> String {
    let all_algos: Vec<Algo> = Algo::value_variants()
        .iter()
        .copied()
        .filter(|a| rows.iter().any(|r| r.0 == *a))
        .collect();
    // Per algorithm: one value, or one per environment.
    let mut labelled: Vec<(String, Option<EnvKind>, Algo)> = Vec::new();
    for &a in &all_algos {
        let mine: Vec<_> = rows.iter().filter(|r| r.0 == a).collect();
        if mine.iter().all(|r| r.2 == mine[0].2) {
            labelled.push((mine[0].2.clone(), None, a));
        } else {
            labelled.extend(mine.iter().map(|r| (r.2.clone(), Some(r.1), a)));
        }
    }
    let mut groups: Vec<(String, Option<EnvKind>, Vec<Algo>)> = Vec::new();
    for (v, env, a) in labelled {
        match groups.iter_mut().find(|g| g.0 == v && g.1 == env) {
            Some(g) => g.2.push(a),
            None => groups.push((v, env, vec![a])),
        }
    }
    // The same value for the same algorithms on several environments: one entry.
    let mut merged: Vec<(String, Vec<EnvKind>, Vec<Algo>)> = Vec::new();
    for (v, env, algos) in groups {
        match merged
            .iter_mut()
            .find(|m| m.0 == v && m.2 == algos && !m.1.is_empty() && env.is_some())
        {
            Some(m) => m.1.extend(env),
            None => merged.push((v, env.into_iter().collect(), algos)),
        }
    }
    let deep: Vec<Algo> = Algo::value_variants()
        .iter()
        .copied()
        .filter(|a| a.is_deep())
        .collect();
    let single = merged.len() == 1 && merged[0].1.is_empty();
    merged
        .into_iter()
        .map(|(v, envs, algos)| {
            let who = if single && algos.len() == all_algos.len() && all_algos.len() > 2 {
                String::new()
            } else if algos == deep {
                "deep".to_string()
            } else {
                algos.iter().map(name).collect::<Vec<_>>().join(", ")
            };
            let on = envs
                .iter()
                .map(|e| e.to_string())
                .collect::<Vec<_>>()
                .join(", ");
            match (on.is_empty(), who.is_empty()) {
                (true, true) => v,
                (true, false) => format!("{v} ({who})"),
                (false, true) => format!("{v} (on {on})"),
                (false, false) => format!("{v} ({who} on {on})"),
            }
        })
        .collect::<Vec<_>>()
        .join("; ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::LearnerConfig;
    use crate::learn::deep::DeepConfig;

    #[test]
    fn defaults_are_the_values_the_learners_take() {
        let d = defaults();
        let (t, z) = (LearnerConfig::default(), DeepConfig::zoo());
        assert!(d["gamma"].starts_with(&format!(
            "{} (ql, ftql); {} (deep on mountaincar)",
            t.gamma, z.gamma
        )));
        assert_eq!(d["episodes"], format!("{} (ql, ftql)", t.episodes));
        assert_eq!(d["window"], "10");
        assert_eq!(
            d["max_steps"],
            "mountaincar 200; cartpole 500; acrobot 500; frozenlake 100; frozenlake8x8 200; \
             cliffwalking 1000000; cliffwalkingslippery 1000000; taxi 200"
        );
        assert_eq!(d["k"], "1");
        assert!(d["lr"].starts_with(&format!(
            "{} (dqn, double-dqn, dueling-dqn, ft-dqn on mountaincar)",
            z.lr
        )));
        // The zoo's per-task presets (each environment's folder) show up by environment.
        assert!(
            d["gradient_steps"].contains("128 (dqn, double-dqn, dueling-dqn, ft-dqn on cartpole)")
        );
        assert!(!d.contains_key("seed") && !d.contains_key("q_file"));
    }

    #[test]
    fn lists_print_as_the_flags_take_them() {
        assert_eq!(text(&Value::from(vec![0.5, 0.5])).unwrap(), "0.5");
        assert_eq!(text(&Value::from(vec![256, 256])).unwrap(), "256,256");
        assert_eq!(text(&Value::from(vec![-1.0, 2.0])).unwrap(), "-1,2");
        assert_eq!(text(&Value::Null), None);
        assert_eq!(text(&Value::from(-1.2f32 as f64)).unwrap(), "-1.2");
        assert_eq!(text(&Value::from(1e-8)).unwrap(), "1e-8");
        assert_eq!(text(&Value::from(0.2095)).unwrap(), "0.2095");
    }
}
