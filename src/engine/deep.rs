//! Many deep learners over the cores: one seed per rayon task, each trained start to end on one
//! thread ([`crate::learn::deep::dqn::run`]), results in seed order. Seeds never share data and
//! every sum inside a run has a fixed order, so a seed's records and final weights are the same
//! alone, beside other seeds, and at any thread count (docs#deep-random-streams; tested).
//!
//! ```
//! use ftql::engine::deep::run_seeds;
//! use ftql::learn::deep::DeepConfig;
//! let cfg = DeepConfig { total_steps: 1500, net: vec![8], eval_episodes: 1, ..DeepConfig::zoo() };
//! let one = run_seeds(&cfg, &[7], Some(1), &|_| {}).unwrap();
//! let many = run_seeds(&cfg, &[5, 6, 7], Some(2), &|_| {}).unwrap();
//! assert_eq!(one[0].params, many[2].params);
//! ```

use super::EpisodeRecord;
use super::parallel::{Plan, RunSummary, check_threads, opt_display, pool};
use crate::env::EnvKind;
use crate::error::Error;
use crate::learn::deep::DeepConfig;
use crate::learn::deep::dqn::{self, DeepRunOutput};
use crate::learn::robustness::suite;
use crate::metrics::{Interval, Ratio};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// One deep learner's result, as a row of `ftql run --algo dqn --seeds N --out`: the tabular
/// row's episode columns, then the greedy evaluation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DeepSummary {
    pub seed: u64,
    pub first_success_episode: Option<u32>,
    #[serde(with = "opt_display")]
    pub a: Option<Interval>,
    #[serde(with = "opt_display")]
    pub b: Option<Interval>,
    #[serde(with = "opt_display")]
    pub c: Option<Ratio>,
    pub steps_to_first_success: Option<u64>,
    pub wall_ns_to_first_success: Option<u64>,
    pub total_steps: u64,
    /// Episodes whose end fired Algorithm 2's correction (ft-dqn, ft-rainbow; 0 otherwise).
    #[serde(default)]
    pub ft_corrections: u32,
    pub episodes: u32,
    pub gradient_steps: u64,
    pub wall_ns: u64,
    pub eval_mean_return: Option<f64>,
    pub eval_success_rate: Option<f64>,
    /// Success rates under the environment's robustness suite (`--robustness`), in its order:
    /// written after the other columns under the suite's names ([`DeepSummary::to_csv`]).
    #[serde(skip)]
    pub robust_success: Option<[f64; 4]>,
}

impl DeepSummary {
    /// The columns a tabular run has too (a study's statistics are over these).
    pub fn run_summary(&self) -> RunSummary {
        RunSummary {
            seed: self.seed,
            first_success_episode: self.first_success_episode,
            a: self.a,
            b: self.b,
            c: self.c,
            steps_to_first_success: self.steps_to_first_success,
            wall_ns_to_first_success: self.wall_ns_to_first_success,
            total_steps: self.total_steps,
            ft_corrections: self.ft_corrections,
            change_at: None,
            re_success: None,
            after_change: None,
            group_lanes: 1,
            first_optimal_episode: None,
        }
    }

    pub fn from_output(o: &DeepRunOutput) -> Self {
        DeepSummary {
            seed: o.seed,
            first_success_episode: o.metrics.first_success_episode,
            a: o.metrics.a,
            b: o.metrics.b,
            c: o.metrics.c,
            steps_to_first_success: o.steps_to_first_success,
            wall_ns_to_first_success: o.wall_ns_to_first_success,
            total_steps: o.total_steps,
            ft_corrections: EpisodeRecord::corrections(&o.episodes),
            episodes: o.episodes.len() as u32,
            gradient_steps: o.gradient_steps,
            wall_ns: o.wall_ns,
            eval_mean_return: o.eval.map(|e| e.mean_return),
            eval_success_rate: o.eval.map(|e| e.success_rate),
            robust_success: o.eval.and_then(|e| e.robust_success),
        }
    }

    /// `rows` as `ftql run --seeds --out` writes them: the serialised columns, then (when the
    /// rows have them) the success rates under `env`'s robustness suite, named by its columns.
    pub fn to_csv(rows: &[DeepSummary], env: EnvKind) -> Result<Vec<u8>, csv::Error> {
        let mut plain = csv::Writer::from_writer(Vec::new());
        for r in rows {
            plain.serialize(r)?;
        }
        let plain = plain.into_inner().map_err(|e| e.into_error())?;
        if rows.iter().all(|r| r.robust_success.is_none()) {
            return Ok(plain);
        }
        // serde writes the struct's columns; the suite's are appended record by record.
        let mut read = csv::Reader::from_reader(plain.as_slice());
        let mut out = csv::Writer::from_writer(Vec::new());
        let mut header = read.headers()?.clone();
        for c in suite(env) {
            header.push_field(c.column);
        }
        out.write_record(&header)?;
        for (rec, r) in read.records().zip(rows) {
            let mut rec = rec?;
            for k in 0..4 {
                // Formatted as serde formats the other columns' floats (`1.0`, not `1`).
                let v = r.robust_success.map(|v| serde_json::to_string(&v[k]));
                rec.push_field(&v.transpose().expect("a finite rate").unwrap_or_default());
            }
            out.write_record(&rec)?;
        }
        out.into_inner().map_err(|e| e.into_error().into())
    }
}

/// Train one deep learner per seed on `threads` workers (`None`: every core) and keep `f(output)`
/// of each, in seed order. `on_steps(n)` is called from the workers every 1000 environment steps
/// of any learner with `n` = 1000 (for progress bars).
pub fn run_seeds_map<T: Send>(
    cfg: &DeepConfig,
    seeds: &[u64],
    threads: Option<usize>,
    on_steps: &(dyn Fn(u64) + Sync),
    f: &(dyn Fn(DeepRunOutput) -> T + Sync),
) -> Result<Vec<T>, Error> {
    cfg.validate()?;
    check_threads(threads)?;
    let pool = pool(&Plan {
        threads,
        ..Plan::default()
    })?;
    Ok(pool.install(|| {
        seeds
            .par_iter()
            .with_max_len(1)
            .map(|&s| {
                let mut last = 0;
                let out = dqn::run_with_progress(cfg, s, &mut |t| {
                    on_steps(t - last);
                    last = t;
                });
                f(out)
            })
            .collect()
    }))
}

/// [`run_seeds_map`] keeping whole outputs.
pub fn run_seeds(
    cfg: &DeepConfig,
    seeds: &[u64],
    threads: Option<usize>,
    on_steps: &(dyn Fn(u64) + Sync),
) -> Result<Vec<DeepRunOutput>, Error> {
    run_seeds_map(cfg, seeds, threads, on_steps, &|o| o)
}
