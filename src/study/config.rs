//! Study files (TOML). Every learner option of docs#algorithm-1–4 can be set, once for all variants in
//! `[defaults]`, per variant in `[[variant]]`, and as axes of a `[cross]` whose every combination
//! becomes a variant:
//!
//! ```toml
//! name = "example"          # stem of the output files
//! seeds = 1000              # learners per variant (seeds base_seed ..)
//! base_seed = 0
//! plot = ["QL", "FTQL k=10"]  # variants drawn in the figures (default: up to the first 8)
//!
//! [defaults]
//! episodes = 3000
//!
//! [[variant]]
//! name = "QL"
//! algo = "ql"
//! paper = { a = "680-690", b = "810-840", c = "134/215" }   # optional, for side-by-side
//!
//! [[variant]]
//! name = "FTQL k=10"
//! algo = "ftql"
//! k = 10.0
//!
//! [cross]                   # optional: each axis a list of option tables, `label` names them
//! exploration = [
//!   { label = "eps 0.8 linear", schedule = "linear", epsilon = 0.8 },
//!   { label = "eps 0.2 constant", schedule = "constant", epsilon = 0.2 },
//! ]
//! algorithm = [ { label = "QL", algo = "ql" }, { label = "FTQL k=1", algo = "ftql", k = 1.0 } ]
//! ```
//!
//! Keys: `algo alpha gamma epsilon episodes schedule q_init goal_reward grid window cos k r r_star
//! eta target reference`, docs#perturbations's perturbations `force gravity start_low start_high
//! max_steps action_noise velocity_noise obs_noise_position obs_noise_velocity shift_at shift
//! perturb_at perturb_q q_file` (`shift` is a table of changed values, `shift = { force = 0.0008 }`;
//! a relative `q_file` is read from the study file's folder), and for the deep learners (`algo = "dqn"`, `"double-dqn"`,
//! `"dueling-dqn"`) `preset net lr adam_eps batch_size buffer_size learning_starts train_freq
//! gradient_steps target_update_interval exploration_fraction initial_eps final_eps max_grad_norm
//! total_steps eval_episodes obs_scale` (the flags of `ftql run`, with `_` for `-`; `net` is a list,
//! `net = [256, 256]`). The environment is `env = "mountaincar" | "cartpole" | "acrobot"` (per
//! variant or in `[defaults]`), with its parameters (`ftql envs` lists them), `obs_noise` (a
//! list, one per observed dimension),
//! `grid_low grid_high` (lists) and `start_low start_high` as a number or a list per component; a
//! key of another environment is refused by name. Unknown keys, wrong types and out-of-range values
//! are refused with the key, the variant and the allowed values.
//!
//! One study can hold tabular and deep variants side by side. A key of the other family set in a
//! variant is refused; in `[defaults]` it is skipped for the variants it does not apply to. The
//! shared keys (`gamma`, `episodes`, `goal_reward`, `window`, `cos`) in `[defaults]` apply to both
//! families: the tabular default gamma is 0.9, the zoo's 0.98, so set `gamma` per variant in a
//! mixed study.
//!
//! ```
//! let s = ftql::study::config::parse("t.toml", r#"
//! name = "t"
//! seeds = 10
//! [[variant]]
//! name = "QL"
//! "#).unwrap();
//! assert_eq!(s.variants.len(), 1);
//! let e = ftql::study::config::parse("t.toml", "name = 't'\nseeds = 10\n[[variant]]\nname = 'x'\nalpha = 2.0\n").unwrap_err();
//! assert!(e.to_string().contains("alpha"));
//! ```

use super::{PaperColumn, Study, Variant};
use crate::error::{ConfigError, Error};
use crate::learn::options::Options;
use crate::metrics::{Interval, Ratio};
use serde::Deserialize;
use std::collections::BTreeMap;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStudy {
    name: String,
    seeds: u64,
    #[serde(default)]
    base_seed: u64,
    #[serde(default)]
    plot: Vec<String>,
    #[serde(default)]
    defaults: Options,
    #[serde(default)]
    variant: Vec<toml::Table>,
    #[serde(default)]
    cross: BTreeMap<String, Vec<toml::Table>>,
}

struct RawVariant {
    name: String,
    paper: Option<RawPaper>,
    options: Options,
}

struct RawAxisEntry {
    label: Option<String>,
    options: Options,
}

/// Options from a table's remaining keys. serde's flatten would lose which key failed, so a bad
/// table is retried key by key to name it.
fn options_from(file: &str, owner: &str, t: toml::Table) -> Result<Options, Error> {
    let whole = toml::Value::Table(t.clone());
    match Options::deserialize(whole) {
        Ok(o) => Ok(o),
        Err(e) => {
            for (k, v) in t {
                let mut one = toml::Table::new();
                one.insert(k.clone(), v.clone());
                if let Err(e1) = Options::deserialize(toml::Value::Table(one)) {
                    let msg = e1.to_string();
                    let msg = msg.trim_end();
                    return Err(bad(file, format!("{owner}: key `{k}` = {v}: {msg}")));
                }
            }
            Err(bad(file, format!("{owner}: {}", e.to_string().trim_end())))
        }
    }
}

fn take_string(
    file: &str,
    owner: &str,
    t: &mut toml::Table,
    key: &str,
) -> Result<Option<String>, Error> {
    match t.remove(key) {
        None => Ok(None),
        Some(toml::Value::String(s)) => Ok(Some(s)),
        Some(v) => Err(bad(
            file,
            format!("{owner}: key `{key}` = {v}: expected a string"),
        )),
    }
}

fn raw_variant(file: &str, mut t: toml::Table) -> Result<RawVariant, Error> {
    let name = take_string(file, "a [[variant]]", &mut t, "name")?
        .ok_or_else(|| bad(file, "a [[variant]] has no `name`"))?;
    let owner = format!("variant '{name}'");
    let paper = match t.remove("paper") {
        None => None,
        Some(v) => Some(RawPaper::deserialize(v).map_err(|e| {
            bad(
                file,
                format!("{owner}: key `paper`: {}", e.to_string().trim_end()),
            )
        })?),
    };
    let options = options_from(file, &owner, t)?;
    Ok(RawVariant {
        name,
        paper,
        options,
    })
}

fn raw_axis_entry(file: &str, axis: &str, mut t: toml::Table) -> Result<RawAxisEntry, Error> {
    let owner = format!("[cross] axis `{axis}`");
    let label = take_string(file, &owner, &mut t, "label")?;
    let options = options_from(file, &owner, t)?;
    Ok(RawAxisEntry { label, options })
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPaper {
    a: String,
    b: String,
    c: String,
    speed_increase_pct: Option<f64>,
}

/// Most variants a study may have.
pub const MAX_VARIANTS: usize = 10_000;

fn bad(file: &str, msg: impl std::fmt::Display) -> Error {
    Error::Input(format!("{file}: {msg}"))
}

fn out_of_range(name: &str, value: &str, allowed: &str) -> String {
    format!(
        "key `{}` = {value} is out of range: allowed is {allowed}",
        name.replace('-', "_")
    )
}

/// A range or option error, as a study-file user reads it: the key, not the CLI flag.
fn key_error(file: &str, variant: &str, e: ConfigError) -> Error {
    let msg = match e {
        ConfigError::Param {
            name,
            value,
            allowed,
        } => out_of_range(&name, &value, &allowed),
        ConfigError::OutOfRange {
            name,
            value,
            allowed,
        } => out_of_range(name, &value, &allowed),
        ConfigError::Invalid {
            name,
            value,
            reason,
        } => format!("key `{}` ({value}): {reason}", name.replace('-', "_")),
        ConfigError::Misplaced { name, reason } => {
            format!(
                "key `{}`: {}",
                name.replace('-', "_"),
                reason.replace("--", "")
            )
        }
        ConfigError::OnlyFor { name, algos } => {
            format!(
                "key `{}` applies only to algo = {algos}",
                name.replace('-', "_")
            )
        }
    };
    bad(file, format!("variant '{variant}': {msg}"))
}

/// Read a study file.
pub fn load(path: &std::path::Path) -> Result<Study, Error> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Read {
        path: path.display().to_string(),
        source,
    })?;
    parse(&path.display().to_string(), &text)
}

/// Parse a study from TOML text; `file` names it in errors.
pub fn parse(file: &str, text: &str) -> Result<Study, Error> {
    let mut raw: RawStudy =
        toml::from_str(text).map_err(|e| bad(file, e.to_string().trim_end()))?;
    // A relative `q_file` is read from the study file's folder, wherever ftql runs.
    let folder = std::path::Path::new(file)
        .parent()
        .map(std::path::Path::to_path_buf)
        .unwrap_or_default();
    let resolve = |o: &mut Options| {
        if let Some(p) = &o.tabular.q_file
            && p.is_relative()
        {
            o.tabular.q_file = Some(folder.join(p));
        }
    };
    resolve(&mut raw.defaults);
    let mut raw_variants: Vec<RawVariant> = raw
        .variant
        .iter()
        .map(|t| raw_variant(file, t.clone()))
        .collect::<Result<_, _>>()?;
    for v in &mut raw_variants {
        resolve(&mut v.options);
    }
    let raw_cross = raw_axes(file, &raw.cross, &resolve)?;
    let mut variants = Vec::new();
    for v in &raw_variants {
        variants.push(Variant {
            name: v.name.clone(),
            cfg: learner_of(file, &v.name, &v.options, &raw.defaults)?,
            paper: match &v.paper {
                None => None,
                Some(p) => Some(paper_column(file, &v.name, p)?),
            },
        });
    }
    let crossed = cross_variants(file, &raw_cross, &raw.defaults, variants.len())?;
    variants.extend(crossed);
    if variants.is_empty() {
        return Err(bad(
            file,
            "no variants: add [[variant]] tables or a [cross]",
        ));
    }
    if !(1..=100_000_000).contains(&raw.seeds) {
        return Err(bad(
            file,
            format!(
                "key `seeds` = {} is out of range: allowed is 1..=100000000",
                raw.seeds
            ),
        ));
    }
    check_name(file, &raw.name)?;
    let mut plot = raw.plot;
    if plot.is_empty() {
        plot = variants.iter().take(8).map(|v| v.name.clone()).collect();
    }
    let study = Study {
        name: raw.name,
        variants,
        seeds: raw.seeds,
        base_seed: raw.base_seed,
        plot,
    };
    study
        .validate(&crate::engine::parallel::Plan::default())
        .map_err(|e| bad(file, e))?;
    Ok(study)
}

/// The `[cross]` axes, each entry's options read (and its `q_file` resolved).
fn raw_axes(
    file: &str,
    cross: &BTreeMap<String, Vec<toml::Table>>,
    resolve: &dyn Fn(&mut Options),
) -> Result<BTreeMap<String, Vec<RawAxisEntry>>, Error> {
    cross
        .iter()
        .map(|(axis, entries)| {
            let mut e = entries
                .iter()
                .map(|t| raw_axis_entry(file, axis, t.clone()))
                .collect::<Result<Vec<_>, _>>()?;
            for x in &mut e {
                resolve(&mut x.options);
            }
            Ok((axis.clone(), e))
        })
        .collect()
}

/// A variant's learner: its options over the defaults, the defaults taken for its algorithm.
fn learner_of(
    file: &str,
    name: &str,
    opts: &Options,
    defaults: &Options,
) -> Result<crate::learn::options::Learner, Error> {
    let algo = opts.over(defaults).common.algo.unwrap_or_default();
    opts.over(&defaults.for_algo(algo))
        .to_learner()
        .map_err(|e| key_error(file, name, e))
}

/// A variant's `paper` table as the intervals and ratio it states.
fn paper_column(file: &str, name: &str, p: &RawPaper) -> Result<PaperColumn, Error> {
    let err = |key: &str, e: String, example: &str| {
        bad(
            file,
            format!("variant '{name}': key `paper.{key}`: {e} (e.g. \"{example}\")"),
        )
    };
    let iv = |s: &str, key: &str| {
        s.parse::<Interval>()
            .map_err(|e| err(key, e.to_string(), "680-690"))
    };
    Ok(PaperColumn {
        a: iv(&p.a, "a")?,
        b: iv(&p.b, "b")?,
        c: p.c
            .parse::<Ratio>()
            .map_err(|e| err("c", e.to_string(), "134/215"))?,
        speed_increase_pct: p.speed_increase_pct,
    })
}

/// The variants of `[cross]`: the cross product of the axes, in axis order (alphabetical by axis
/// name), each named by its entries' labels; `listed` variants come before them.
fn cross_variants(
    file: &str,
    raw_cross: &BTreeMap<String, Vec<RawAxisEntry>>,
    defaults: &Options,
    listed: usize,
) -> Result<Vec<Variant>, Error> {
    if raw_cross.is_empty() {
        return Ok(Vec::new());
    }
    let count: usize = raw_cross.values().map(|a| a.len().max(1)).product();
    if count + listed > MAX_VARIANTS {
        return Err(bad(
            file,
            format!("[cross] makes {count} variants; at most {MAX_VARIANTS} are allowed"),
        ));
    }
    let mut combos: Vec<(Vec<String>, Options)> = vec![(Vec::new(), Options::default())];
    for (axis, entries) in raw_cross {
        if entries.is_empty() {
            return Err(bad(file, format!("[cross] axis `{axis}` is empty")));
        }
        let mut next = Vec::new();
        for (labels, opts) in &combos {
            for (i, e) in entries.iter().enumerate() {
                let mut l = labels.clone();
                l.push(
                    e.label
                        .clone()
                        .unwrap_or_else(|| format!("{axis}#{}", i + 1)),
                );
                next.push((l, e.options.over(opts)));
            }
        }
        combos = next;
    }
    combos
        .into_iter()
        .map(|(labels, opts)| {
            let name = labels.join(" | ");
            Ok(Variant {
                cfg: learner_of(file, &name, &opts, defaults)?,
                name,
                paper: None,
            })
        })
        .collect()
}

/// The study's name names its output files: letters, digits, `_` and `-` only.
fn check_name(file: &str, name: &str) -> Result<(), Error> {
    if name.is_empty()
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        return Err(bad(
            file,
            format!(
                "key `name` = '{name}': use letters, digits, '_' or '-' (it names the output files)"
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cross_makes_every_combination() {
        let s = parse(
            "x.toml",
            r#"
name = "x"
seeds = 5
[defaults]
episodes = 100
[cross]
a = [ { label = "eps .8", epsilon = 0.8 }, { label = "eps .2", epsilon = 0.2, schedule = "constant" } ]
b = [ { label = "QL", algo = "ql" }, { label = "FT", algo = "ftql", k = 10.0, eta = -0.2 } ]
"#,
        )
        .unwrap();
        let names: Vec<&str> = s.variants.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(
            names,
            ["eps .8 | QL", "eps .8 | FT", "eps .2 | QL", "eps .2 | FT"]
        );
        let ft = s.variants[3].cfg.tabular().unwrap();
        assert_eq!((ft.epsilon, ft.episodes), (0.2, 100));
        assert_eq!(ft.finite_time.unwrap().eta, -0.2);
        assert_eq!(s.plot.len(), 4);
    }

    #[test]
    fn bad_files_name_the_key() {
        let cases = [
            (
                "name = 'x'\nseeds = 1\n[[variant]]\nname = 'v'\nalpah = 0.1\n",
                "alpah",
            ),
            (
                "name = 'x'\nseeds = 1\n[[variant]]\nname = 'v'\nalpha = 1.5\n",
                "`alpha` = 1.5",
            ),
            (
                "name = 'x'\nseeds = 1\n[[variant]]\nname = 'v'\nschedule = 'cosine'\n",
                "cosine",
            ),
            (
                "name = 'x'\nseeds = 1\n[[variant]]\nname = 'v'\nk = 1.0\n",
                "`k`",
            ),
            (
                "name = 'x'\nseeds = 1\n[[variant]]\nname = 'v'\nalgo = 'ftql'\nr = 1.0\n",
                "`r` = 1",
            ),
            (
                "name = 'x'\nseeds = 0\n[[variant]]\nname = 'v'\n",
                "`seeds`",
            ),
            ("name = 'x'\nseeds = 1\n", "no variants"),
            (
                "name = 'a b'\nseeds = 1\n[[variant]]\nname = 'v'\n",
                "`name`",
            ),
            (
                "name = 'x'\nseeds = 1\n[[variant]]\nname = 'v'\n[[variant]]\nname = 'v'\n",
                "named 'v'",
            ),
            (
                "name = 'x'\nseeds = 1\n[[variant]]\nname = 'v'\npaper = { a = '1', b = '1-2', c = '1/2' }\n",
                "paper.a",
            ),
            (
                "name = 'x'\nseeds = 1\n[[variant]]\nname = 'v'\ncos = 'libm'\n",
                "cos",
            ),
            (
                "name = 'x'\nseeds = 1\nplot = ['w']\n[[variant]]\nname = 'v'\n",
                "'w'",
            ),
            ("name = 'x'\nseeds = 1\n[cross]\nz = []\n", "empty"),
        ];
        for (text, needle) in cases {
            let e = parse("bad.toml", text).unwrap_err().to_string();
            assert!(
                e.contains(needle) && e.starts_with("bad.toml"),
                "{text:?} -> {e}"
            );
        }
    }
}
