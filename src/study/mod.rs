//! Monte-Carlo studies: named variants of the learner, each trained on the same list of seeds, with
//! the statistics of [`analysis`] and the outputs of [`crate::report`].
//!
//! [`Study::table3`] is the paper's Table 3 (Algorithm 1 and Algorithm 2 with k = 10, 1, 0.1);
//! [`config`] reads any study from a TOML file (`studies/*.toml`). A variant is any learner,
//! tabular or deep ([`Learner`]); every variant gets the same episode statistics, and deep
//! variants also their greedy evaluation.
//!
//! ```
//! use ftql::study::{Study, run_study};
//! use ftql::engine::parallel::Plan;
//! use ftql::learn::options::Learner;
//! let mut s = Study::table3(8, 0);
//! for v in &mut s.variants {
//!     if let Learner::Tabular(c) = &mut v.cfg { c.episodes = 50; c.window = 10; }
//! }
//! let res = run_study(&s, &Plan::default(), &|_, _| {}).unwrap();
//! assert_eq!(res.len(), 4);
//! assert_eq!(res[0].runs.len(), 8);
//! assert_eq!(res[0].curves.by_episode().len(), 5); // 50 episodes / window 10
//! ```

pub mod analysis;
pub mod config;
pub mod curves;
pub mod store;

use crate::engine::parallel::{self, Plan, RunSummary};
use crate::engine::{EpisodeRecord, deep};
use crate::error::Error;
use crate::learn::LearnerConfig;
use crate::learn::deep::eval::EvalResult;
use crate::learn::options::Learner;
use crate::learn::tabular::exact::{self, ExactRow};
use crate::metrics::{Interval, Ratio};
use curves::{CurveSummary, RunCurve};
use serde::{Deserialize, Serialize};

/// The paper's single-run figures for a variant (its Table 3 column).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PaperColumn {
    pub a: Interval,
    pub b: Interval,
    pub c: Ratio,
    /// The paper's "speed increase", in percent.
    pub speed_increase_pct: Option<f64>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Variant {
    pub name: String,
    pub cfg: Learner,
    pub paper: Option<PaperColumn>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Study {
    /// Stem of the output files (`table3.md`, ...).
    pub name: String,
    pub variants: Vec<Variant>,
    /// Learners per variant; every variant uses seeds `base_seed .. base_seed + seeds`.
    pub seeds: u64,
    pub base_seed: u64,
    /// Variants drawn in the figures (all when empty).
    pub plot: Vec<String>,
}

impl Study {
    /// The paper's Table 3: alpha 0.2, gamma 0.9, epsilon 0.8, M 3000; Algorithm 2 with r = 0.5,
    /// R* = 200 and k = 10, 1, 0.1.
    pub fn table3(seeds: u64, base_seed: u64) -> Study {
        let col = |a: (u32, u32), b: (u32, u32), c: (u32, u32), s: f64| PaperColumn {
            a: Interval::new(a.0, a.1),
            b: Interval::new(b.0, b.1),
            c: Ratio { num: c.0, den: c.1 },
            speed_increase_pct: Some(s),
        };
        let ft = |k: f64| Learner::Tabular(LearnerConfig::paper_ftql(k));
        Study {
            name: "table3".into(),
            variants: vec![
                Variant {
                    name: "QL".into(),
                    cfg: Learner::Tabular(LearnerConfig::default()),
                    paper: Some(col((680, 690), (810, 840), (134, 215), 100.0)),
                },
                Variant {
                    name: "FTQL k=10".into(),
                    cfg: ft(10.0),
                    paper: Some(col((540, 550), (710, 740), (151, 225), 120.59)),
                },
                Variant {
                    name: "FTQL k=1".into(),
                    cfg: ft(1.0),
                    paper: Some(col((670, 680), (670, 700), (184, 230), 101.47)),
                },
                Variant {
                    name: "FTQL k=0.1".into(),
                    cfg: ft(0.1),
                    paper: Some(col((540, 550), (680, 710), (145, 229), 120.59)),
                },
            ],
            seeds,
            base_seed,
            plot: Vec::new(),
        }
    }

    pub fn seed_list(&self) -> Vec<u64> {
        (self.base_seed..self.base_seed + self.seeds).collect()
    }

    pub fn total_learners(&self) -> u64 {
        self.seeds * self.variants.len() as u64
    }

    /// The environment of the variants evaluated under the robustness suite, whose conditions
    /// name `runs.csv`'s columns (`None`: no variant is).
    pub fn robust_env(&self) -> Option<crate::env::EnvKind> {
        self.variants
            .iter()
            .find(|v| v.cfg.robustness())
            .map(|v| v.cfg.env())
    }

    /// Check every variant and the seed range.
    pub fn validate(&self, plan: &Plan) -> Result<(), Error> {
        if self.seeds == 0 || self.base_seed.checked_add(self.seeds).is_none() {
            return Err(Error::Input(format!(
                "invalid seeds {} (base seed {}): need 1..=100000000 seeds without overflowing u64",
                self.seeds, self.base_seed
            )));
        }
        if self.variants.is_empty() {
            return Err(Error::Input("the study has no variants".into()));
        }
        let mut names = std::collections::HashSet::new();
        for v in &self.variants {
            if !names.insert(&v.name) {
                return Err(Error::Input(format!("two variants are named '{}'", v.name)));
            }
            v.cfg.validate()?;
            if let Learner::Tabular(c) = &v.cfg {
                crate::learn::tabular::exact::check_config(c)?;
            }
            if let Some(env) = self.robust_env()
                && v.cfg.robustness()
                && v.cfg.env() != env
            {
                return Err(Error::Input(format!(
                    "variant '{}' is evaluated under the robustness suite of {}, another variant \
                     under {}'s: each environment has its own perturbations (runs.csv's columns), \
                     so run one study per environment",
                    v.name,
                    v.cfg.env(),
                    env
                )));
            }
            if let Learner::Tabular(c) = &v.cfg {
                parallel::check_plan(c, plan)?;
            }
        }
        for p in &self.plot {
            if !names.contains(p) {
                return Err(Error::Input(format!(
                    "plot names '{p}', which is not a variant"
                )));
            }
        }
        Ok(())
    }
}

/// What a study keeps of one variant: a summary row per seed, the learning curves of all its runs
/// as one mergeable summary (its size does not grow with the runs) and, for deep learners, each
/// run's greedy evaluation.
#[derive(Clone, Debug)]
pub struct VariantRuns {
    pub runs: Vec<RunSummary>,
    pub curves: CurveSummary,
    /// One per run for deep variants (`None` with `eval_episodes = 0`) and for tabular ones with
    /// `eval_episodes > 0`; empty for other tabular ones.
    pub evals: Vec<Option<EvalResult>>,
    /// One per run on the toy-text tasks (docs#exact-values; `None` at gamma 1); empty elsewhere.
    pub exact: Vec<Option<ExactRow>>,
}

impl VariantRuns {
    /// No runs yet, on `cfg`'s curve axes.
    pub fn empty(cfg: &Learner) -> Self {
        VariantRuns {
            runs: Vec::new(),
            curves: CurveSummary::for_learner(cfg),
            evals: Vec::new(),
            exact: Vec::new(),
        }
    }
}

/// Mean return of each whole window of `w` episodes (one point of a learning curve each).
pub(crate) fn window_means(episodes: &[EpisodeRecord], w: usize) -> Vec<f32> {
    episodes
        .chunks_exact(w)
        .map(|c| (c.iter().map(|e| e.ret).sum::<f64>() / w as f64) as f32)
        .collect()
}

/// Seeds trained before their curves are folded into the summary: bounds the per-run curves held
/// at once, whatever the number of seeds.
const SLICE: usize = 2048;

/// Train one variant on `seeds`: its rows and evaluations in seed order, and the summary of its
/// curves. Tabular learners run on the plan's engine, in slices of seeds that are whole batch
/// groups (so the groups, and every column, are those of one call over all the seeds); deep
/// learners one seed per thread on the plan's threads.
pub fn run_variant(
    cfg: &Learner,
    seeds: &[u64],
    plan: &Plan,
    progress: &(dyn Fn(usize, u64) + Sync),
) -> Result<VariantRuns, Error> {
    let w = cfg.window() as usize;
    let mut v = VariantRuns::empty(cfg);
    v.runs.reserve_exact(seeds.len());
    match cfg {
        Learner::Tabular(c) => {
            let group = plan.group_size();
            let kind = c.task.kind();
            let readings = exact::readings_of(c);
            for slice in seeds.chunks(SLICE.div_ceil(group) * group) {
                let rows = parallel::run_seeds_map(c, slice, plan, progress, &|o| {
                    let eval = (c.eval_episodes > 0)
                        .then(|| crate::learn::robustness::evaluate_table(c, &o.q, o.seed));
                    let curve =
                        RunCurve::from_episodes(&o.episodes, w, o.metrics.first_success_episode)
                            .with_exact(&o.exact_curve);
                    let ex = o.exact_row(c.finite_time.as_ref(), readings.as_ref());
                    (RunSummary::from_output(o), curve, eval, ex)
                })?;
                for (r, cv, e, ex) in rows {
                    v.runs.push(r);
                    v.curves.add(&cv);
                    if c.eval_episodes > 0 {
                        v.evals.push(e);
                    }
                    if kind.is_discrete() {
                        v.exact.push(ex);
                    }
                }
            }
            Ok(v)
        }
        Learner::Deep(c) => {
            let rows = deep::run_seeds_map(c, seeds, plan.threads, &|n| progress(0, n), &|o| {
                progress(1, 0);
                let s = deep::DeepSummary::from_output(&o).run_summary();
                let curve = RunCurve::from_episodes(&o.episodes, w, s.first_success_episode);
                (s, curve, o.eval)
            })?;
            for (r, c, e) in rows {
                v.runs.push(r);
                v.curves.add(&c);
                v.evals.push(e);
            }
            Ok(v)
        }
    }
}

/// Run every variant on the study's seeds, in variant order. `progress(learners, steps)` is called
/// as groups of learners finish.
pub fn run_study(
    study: &Study,
    plan: &Plan,
    progress: &(dyn Fn(usize, u64) + Sync),
) -> Result<Vec<VariantRuns>, Error> {
    study.validate(plan)?;
    let seeds = study.seed_list();
    study
        .variants
        .iter()
        .map(|v| run_variant(&v.cfg, &seeds, plan, progress))
        .collect()
}
