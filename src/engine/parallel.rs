//! Many learners on all cores: a study's seeds are cut into groups (a batch-engine group of lanes, or
//! one seed for the scalar engine), rayon spreads the groups over a thread pool of the size asked
//! for, and the results come back in seed order. Learners never interact, so every column but the
//! wall-clock ones is identical whatever the thread count, group size or engine (tested).
//!
//! ```
//! use ftql::engine::parallel::{Engine, Plan, run_seeds};
//! use ftql::learn::LearnerConfig;
//! let cfg = LearnerConfig { episodes: 200, ..LearnerConfig::default() };
//! let seeds: Vec<u64> = (10..20).collect();
//! let a = run_seeds(&cfg, &seeds, &Plan { threads: Some(1), ..Plan::default() }).unwrap();
//! let b = run_seeds(&cfg, &seeds, &Plan { threads: Some(2), engine: Engine::Scalar, ..Plan::default() }).unwrap();
//! assert_eq!(a.len(), 10);
//! for (x, y) in a.iter().zip(&b) {
//!     assert!(x.same_outcome(y));
//! }
//! ```

use super::{EpisodeRecord, RunOutput, batch, scalar};
use crate::env::CosKind;
use crate::error::{ConfigError, Error};
use crate::learn::LearnerConfig;
use crate::metrics::{Interval, Ratio};
use crate::simd::Width;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Which runner trains the learners.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Engine {
    /// One learner at a time (the reference).
    Scalar,
    /// One learner per SIMD lane.
    #[default]
    Batch,
}

impl std::fmt::Display for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Engine::Scalar => "scalar",
            Engine::Batch => "batch",
        })
    }
}

/// How to run a set of seeds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Plan {
    pub engine: Engine,
    pub width: Width,
    /// Worker threads; `None` = every core.
    pub threads: Option<usize>,
    /// Chunks of lanes per batch-engine group.
    pub group_chunks: usize,
    /// Chunks a batch-engine tick advances side by side (one of [`batch::INTERLEAVES`]).
    pub interleave: usize,
}

impl Plan {
    /// Learners stepped together as one batch group (1 on the scalar engine): seeds are dealt to
    /// threads in groups of this many.
    pub fn group_size(&self) -> usize {
        match self.engine {
            Engine::Scalar => 1,
            Engine::Batch => self.group_chunks * self.width.lanes(),
        }
    }
}

impl Default for Plan {
    fn default() -> Self {
        Plan {
            engine: Engine::Batch,
            width: Width::default(),
            threads: None,
            group_chunks: batch::GROUP_CHUNKS,
            interleave: batch::INTERLEAVE,
        }
    }
}

/// Most threads a plan may ask for.
pub const MAX_THREADS: usize = 1024;

/// One learner's result, as a row of `ftql run --seeds ... --out`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    pub seed: u64,
    pub first_success_episode: Option<u32>,
    #[serde(with = "opt_display")]
    pub a: Option<Interval>,
    #[serde(with = "opt_display")]
    pub b: Option<Interval>,
    #[serde(with = "opt_display")]
    pub c: Option<Ratio>,
    pub steps_to_first_success: Option<u64>,
    /// Wall-clock ns from the start of the learner's run (for the batch engine: of its group of
    /// lanes, which are stepped together) to the end of its first successful episode.
    pub wall_ns_to_first_success: Option<u64>,
    pub total_steps: u64,
    /// Episodes in which Algorithm 2's correction fired.
    pub ft_corrections: u32,
    /// The episode after which a shift or a damage came (docs#perturbations); empty without one.
    #[serde(default)]
    pub change_at: Option<u32>,
    /// Episodes from the change to the end of the first successful window after it.
    #[serde(default)]
    pub re_success: Option<u32>,
    /// Successful windows after the change over all windows after it, `num/den`.
    #[serde(default, with = "opt_display")]
    pub after_change: Option<Ratio>,
    /// Learners that shared the wall clock (the batch group's lanes; 1 for scalar and deep runs).
    #[serde(default = "one")]
    pub group_lanes: u32,
    /// docs#exact-values, on the toy-text tasks: the first episode at whose end the greedy
    /// policy was optimal. Kept beside the row (a study's `exact` column set), not in it.
    #[serde(skip)]
    pub first_optimal_episode: Option<u32>,
}

fn one() -> u32 {
    1
}

impl RunSummary {
    pub fn from_output(o: &RunOutput) -> Self {
        RunSummary {
            seed: o.seed,
            first_success_episode: o.metrics.first_success_episode,
            a: o.metrics.a,
            b: o.metrics.b,
            c: o.metrics.c,
            steps_to_first_success: o.steps_to_first_success,
            wall_ns_to_first_success: o.wall_ns_to_first_success,
            total_steps: o.total_steps,
            ft_corrections: EpisodeRecord::corrections(&o.episodes),
            change_at: o.after_change.map(|c| c.at),
            re_success: o.after_change.and_then(|c| c.re_success),
            after_change: o.after_change.map(|c| c.share),
            group_lanes: o.group_lanes,
            first_optimal_episode: o.exact.and_then(|e| e.first_optimal_episode),
        }
    }

    /// Equal in every column but the execution ones (the wall clock and the learners sharing it).
    pub fn same_outcome(&self, o: &RunSummary) -> bool {
        RunSummary {
            wall_ns_to_first_success: None,
            group_lanes: 1,
            ..self.clone()
        } == RunSummary {
            wall_ns_to_first_success: None,
            group_lanes: 1,
            ..o.clone()
        }
    }
}

/// Interval and ratio columns as the paper writes them (`680-690`, `134/215`), empty when absent.
pub(crate) mod opt_display {
    use serde::{Deserialize, Deserializer, Serializer};
    use std::fmt::Display;
    use std::str::FromStr;

    pub fn serialize<T: Display, S: Serializer>(v: &Option<T>, s: S) -> Result<S::Ok, S::Error> {
        match v {
            Some(x) => s.collect_str(x),
            None => s.serialize_str(""),
        }
    }

    pub fn deserialize<'de, T, D>(d: D) -> Result<Option<T>, D::Error>
    where
        T: FromStr,
        T::Err: Display,
        D: Deserializer<'de>,
    {
        let s = String::deserialize(d)?;
        if s.is_empty() {
            Ok(None)
        } else {
            s.parse().map(Some).map_err(serde::de::Error::custom)
        }
    }
}

/// Check a plan against a config (the batch engine needs the shared polynomial cos).
pub fn check_plan(cfg: &LearnerConfig, plan: &Plan) -> Result<(), Error> {
    if plan.engine == Engine::Batch && cfg.cos != CosKind::Poly {
        return Err(ConfigError::Invalid {
            name: "cos",
            value: cfg.cos.to_string(),
            reason: "the batch engine computes cos with the shared polynomial: use --cos poly, or --engine scalar".into(),
        }
        .into());
    }
    check_threads(plan.threads)?;
    if plan.group_chunks == 0 || plan.group_chunks > 4096 {
        return Err(ConfigError::OutOfRange {
            name: "group",
            value: plan.group_chunks.to_string(),
            allowed: "1..=4096".into(),
        }
        .into());
    }
    Ok(())
}

/// A thread count within `1..=MAX_THREADS` (`None`: every core).
pub fn check_threads(threads: Option<usize>) -> Result<(), Error> {
    match threads {
        Some(t) if !(1..=MAX_THREADS).contains(&t) => Err(ConfigError::OutOfRange {
            name: "threads",
            value: t.to_string(),
            allowed: "1..=1024".into(),
        }
        .into()),
        _ => Ok(()),
    }
}

/// A rayon pool of the plan's size.
pub fn pool(plan: &Plan) -> Result<rayon::ThreadPool, Error> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(t) = plan.threads {
        b = b.num_threads(t);
    }
    b.build().map_err(|e| {
        Error::Input(format!(
            "cannot start {:?} worker threads: {e}",
            plan.threads
        ))
    })
}

/// Train one learner per seed and keep `f(output)` of each, in seed order. `on_done(n, steps)` is
/// called from worker threads as groups of `n` learners finish (for progress reporting).
pub fn run_seeds_map<T: Send>(
    cfg: &LearnerConfig,
    seeds: &[u64],
    plan: &Plan,
    on_done: &(dyn Fn(usize, u64) + Sync),
    f: &(dyn Fn(&RunOutput) -> T + Sync),
) -> Result<Vec<T>, Error> {
    cfg.validate()?;
    crate::learn::tabular::exact::check_config(cfg)?;
    check_plan(cfg, plan)?;
    let pool = pool(plan)?;
    let group = plan.group_size();
    Ok(pool.install(|| {
        seeds
            .par_chunks(group)
            .map(|chunk| {
                let outs: Vec<RunOutput> = match plan.engine {
                    Engine::Scalar => chunk.iter().map(|&s| scalar::run(cfg, s)).collect(),
                    Engine::Batch => batch::run_interleaved(
                        cfg,
                        chunk,
                        plan.width,
                        plan.group_chunks,
                        plan.interleave,
                    ),
                };
                on_done(chunk.len(), outs.iter().map(|o| o.total_steps).sum());
                outs.iter().map(f).collect::<Vec<_>>()
            })
            .flatten_iter()
            .collect()
    }))
}

/// Train one learner per seed; summaries in seed order.
pub fn run_seeds_with(
    cfg: &LearnerConfig,
    seeds: &[u64],
    plan: &Plan,
    on_done: &(dyn Fn(usize, u64) + Sync),
) -> Result<Vec<RunSummary>, Error> {
    run_seeds_map(cfg, seeds, plan, on_done, &RunSummary::from_output)
}

/// [`run_seeds_with`] without progress reporting.
pub fn run_seeds(
    cfg: &LearnerConfig,
    seeds: &[u64],
    plan: &Plan,
) -> Result<Vec<RunSummary>, Error> {
    run_seeds_with(cfg, seeds, plan, &|_, _| {})
}
