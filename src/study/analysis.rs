//! Statistics of a study, per variant and metric, and each variant against its baseline.
//!
//! Metrics (one value per run; "never" when the run never got there):
//!
//! | metric | value | better |
//! |---|---|---|
//! | `A` | end episode of the first successful window (`A_hi`; 690 for `680-690`) | lower |
//! | `B` | end episode of the first three successful windows in a row (`B_hi`) | lower |
//! | `C` | successful windows after B over all windows after B, as a fraction | higher |
//! | `first_success_episode` | first episode with return > -200 | lower |
//! | `steps_to_first_success` | environment steps up to it | lower |
//! | `wall_ns_to_first_success` | wall-clock ns up to it | lower |
//! | `re_success` | after a shift or a damage (docs#perturbations): episodes from it to the end of the first successful window after it | lower |
//! | `after_change` | successful windows after the change over all windows after it, as a fraction | higher |
//! | `first_optimal_episode` | on a toy-text task (docs#exact-values): the first episode at whose end the greedy policy is optimal | lower |
//!
//! `re_success` and `after_change` appear only for variants with a change, `first_optimal_episode`
//! only on the toy-text tasks.
//!
//! A variant's baseline is the Algorithm 1 variant with the same settings otherwise (in Table 3: QL).

use super::{PaperColumn, Study, VariantRuns};
use crate::engine::parallel::RunSummary;
use crate::learn::LearnerConfig;
use crate::learn::options::Learner;
use crate::metrics::{speed_increase, speed_increase_of};
use crate::stats::{self, Effect, MannWhitney, Summary, WallPercentiles};
use serde::Serialize;

/// The metrics, in report order.
pub const METRICS: [&str; 6] = [
    "A",
    "B",
    "C",
    "first_success_episode",
    "steps_to_first_success",
    "wall_ns_to_first_success",
];

/// The metrics after a shift or a damage (docs#perturbations), for the variants that have one.
pub const CHANGE_METRICS: [&str; 2] = ["re_success", "after_change"];

/// The metric against Q* (docs#exact-values), for the variants on a toy-text task.
pub const EXACT_METRICS: [&str; 1] = ["first_optimal_episode"];

/// Whether lower values of a metric are better.
pub fn lower_is_better(metric: &str) -> bool {
    !matches!(metric, "C" | "after_change")
}

/// The greedy-evaluation metrics of deep variants (higher is better; no baseline test).
pub const EVAL_METRICS: [&str; 2] = ["eval_mean_return", "eval_success_rate"];

/// A run's value of a metric, `None` for never.
pub fn value(r: &RunSummary, metric: &str) -> Option<f64> {
    match metric {
        "A" => r.a.map(|a| a.hi as f64),
        "B" => r.b.map(|b| b.hi as f64),
        "C" => r.c.and_then(|c| c.fraction()),
        "first_success_episode" => r.first_success_episode.map(f64::from),
        "steps_to_first_success" => r.steps_to_first_success.map(|v| v as f64),
        "wall_ns_to_first_success" => r.wall_ns_to_first_success.map(|v| v as f64),
        "re_success" => r.re_success.map(f64::from),
        "after_change" => r.after_change.and_then(|c| c.fraction()),
        "first_optimal_episode" => r.first_optimal_episode.map(f64::from),
        other => panic!("unknown metric {other}"),
    }
}

/// Values on the "lower is better" scale, never = +inf (C is negated).
fn ranked(runs: &[RunSummary], metric: &str) -> Vec<f64> {
    runs.iter()
        .map(|r| match value(r, metric) {
            Some(v) if lower_is_better(metric) => v,
            Some(v) => -v,
            None => f64::INFINITY,
        })
        .collect()
}

/// A metric of a variant against its baseline: the Mann–Whitney test and the effect sizes (on
/// the metric's own scale).
fn compare(x: &[RunSummary], y: &[RunSummary], metric: &str, seed: u64) -> (MannWhitney, Effect) {
    let (mut a, mut b) = (ranked(x, metric), ranked(y, metric));
    let t = stats::mann_whitney(&a, &b);
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    let mut e = stats::effect(&a, &b, seed);
    if !lower_is_better(metric) {
        let neg = |v: f64| if v == 0.0 { 0.0 } else { -v };
        e.median_diff = neg(e.median_diff);
        e.median_diff_ci95 = (neg(e.median_diff_ci95.1), neg(e.median_diff_ci95.0));
    }
    (t, e)
}

#[derive(Clone, Debug, Serialize)]
pub struct MetricStats {
    pub metric: &'static str,
    /// On the metric's own scale (for C, a fraction; `share_never` = runs without B).
    pub summary: Summary,
    /// Share of runs at least as good as the paper's single run of this variant.
    pub share_as_good_as_paper: Option<f64>,
    /// Mann–Whitney U of this variant against its baseline; `prob_lower` is the probability that
    /// a run of this variant is *better* (sooner, or a higher C) than a baseline run.
    pub vs_baseline: Option<MannWhitney>,
    /// The p value after Holm's correction over the study's comparisons of this metric (every
    /// variant against its baseline).
    pub p_holm: Option<f64>,
    /// Effect sizes against the baseline with their intervals, the median difference on the
    /// metric's own scale (for C, a fraction: positive = more successful windows).
    pub effect: Option<stats::Effect>,
}

#[derive(Clone, Debug, Serialize)]
pub struct VariantStats {
    pub name: String,
    pub cfg: Learner,
    pub paper: Option<PaperColumn>,
    pub baseline: Option<String>,
    pub runs: usize,
    pub total_steps: u64,
    pub metrics: Vec<MetricStats>,
    /// hdrhistogram of wall-clock time to first success, over the runs that succeeded (the clock
    /// of the run's batch group).
    pub wall_to_first_success: WallPercentiles,
    /// The same divided by the learners that shared the clock (the group's lanes): a per-learner
    /// figure comparable with one scalar run.
    pub wall_per_learner: WallPercentiles,
    /// The paper's speed-increase formula on medians of A:
    /// `1 + (med A_hi(base) - med A_hi(var)) / (med A_hi(base) - w)`; `None` where a median
    /// never comes or the baseline's is the first window (`w`), where the formula divides by 0.
    pub speed_increase_medians: Option<f64>,
    /// `median(base) / median(variant)` of the first success episode (> 1: variant sooner).
    pub ratio_median_first_success: Option<f64>,
    /// The same for wall-clock time to first success.
    pub ratio_median_wall: Option<f64>,
    /// Mean number of finite-time corrections per run.
    pub mean_ft_corrections: f64,
}

impl VariantStats {
    /// A metric the variant may not have (the metrics after a change, the greedy evaluation).
    pub fn metric_opt(&self, m: &str) -> Option<&MetricStats> {
        self.metrics.iter().find(|x| x.metric == m)
    }

    pub fn metric(&self, m: &str) -> &MetricStats {
        self.metrics
            .iter()
            .find(|x| x.metric == m)
            .expect("known metric")
    }
}

/// Summary of a metric on its own scale.
fn summary(runs: &[RunSummary], metric: &str, seed: u64) -> Summary {
    let r = ranked(runs, metric);
    let s = stats::summarize(&r, seed);
    if lower_is_better(metric) {
        return s;
    }
    // Back from the negated scale: quantiles swap ends; never stays never (+inf).
    let neg = |x: f64| if x.is_finite() { -x } else { f64::INFINITY };
    Summary {
        median: neg(s.median),
        q25: neg(s.q75),
        q75: neg(s.q25),
        p5: neg(s.p95),
        p95: neg(s.p5),
        mean: s.mean.map(|m| -m),
        mean_ci95: s.mean_ci95.map(|(a, b)| (-b, -a)),
        ..s
    }
}

fn as_good_as_paper(runs: &[RunSummary], metric: &str, p: &PaperColumn) -> Option<f64> {
    let ok = |r: &RunSummary| match metric {
        "A" => r.a.is_some_and(|a| a.hi <= p.a.hi),
        "B" => r.b.is_some_and(|b| b.hi <= p.b.hi),
        "C" => {
            r.c.and_then(|c| c.fraction())
                .is_some_and(|f| f >= p.c.fraction().unwrap_or(0.0))
        }
        _ => false,
    };
    if !matches!(metric, "A" | "B" | "C") || runs.is_empty() {
        return None;
    }
    Some(runs.iter().filter(|r| ok(r)).count() as f64 / runs.len() as f64)
}

/// The baseline of variant `i`: the first Algorithm 1 variant with the same settings otherwise.
pub fn baseline_of(study: &Study, i: usize) -> Option<usize> {
    let v = study.variants[i].cfg.tabular()?;
    v.finite_time?;
    study.variants.iter().position(|b| {
        b.cfg.tabular().is_some_and(|b| {
            b.finite_time.is_none()
                && LearnerConfig {
                    finite_time: None,
                    ..*v
                } == *b
        })
    })
}

fn finite_median(s: &Summary) -> Option<f64> {
    s.median.is_finite().then_some(s.median)
}

/// Every statistic of every variant.
pub fn analyse(study: &Study, results: &[VariantRuns]) -> Vec<VariantStats> {
    let mut stats = analyse_uncorrected(study, results);
    // Holm over each metric's family of comparisons with a baseline.
    let mut names: Vec<&'static str> = Vec::new();
    for v in &stats {
        for m in &v.metrics {
            if m.vs_baseline.is_some() && !names.contains(&m.metric) {
                names.push(m.metric);
            }
        }
    }
    for name in names {
        let at: Vec<(usize, usize)> = stats
            .iter()
            .enumerate()
            .flat_map(|(i, v)| {
                v.metrics
                    .iter()
                    .enumerate()
                    .filter(|(_, m)| m.metric == name && m.vs_baseline.is_some())
                    .map(move |(k, _)| (i, k))
            })
            .collect();
        let p: Vec<f64> = at
            .iter()
            .map(|&(i, k)| stats[i].metrics[k].vs_baseline.as_ref().unwrap().p_value)
            .collect();
        for (&(i, k), adj) in at.iter().zip(stats::holm(&p)) {
            stats[i].metrics[k].p_holm = Some(adj);
        }
    }
    stats
}

fn analyse_uncorrected(study: &Study, results: &[VariantRuns]) -> Vec<VariantStats> {
    let summaries: Vec<Vec<Summary>> = results
        .iter()
        .enumerate()
        .map(|(i, r)| {
            METRICS
                .iter()
                .enumerate()
                .map(|(m, metric)| summary(&r.runs, metric, (i * 16 + m) as u64))
                .collect()
        })
        .collect();
    study
        .variants
        .iter()
        .zip(results)
        .enumerate()
        .map(|(i, (v, r))| {
            let base = baseline_of(study, i);
            let mut metrics = main_metrics(results, i, base, &summaries[i], v.paper.as_ref());
            // A metric some variants have, with its test against the baseline.
            let against_base = |metric: &'static str, seed: u64| {
                let s = summary(&r.runs, metric, seed);
                tested(results, i, base, metric, seed, s, None)
            };
            if v.cfg.tabular().and_then(|c| c.change_at()).is_some() {
                for (k, &metric) in CHANGE_METRICS.iter().enumerate() {
                    metrics.push(against_base(metric, (i * 16 + 8 + k) as u64));
                }
            }
            if !r.exact.is_empty() {
                for (k, &metric) in EXACT_METRICS.iter().enumerate() {
                    metrics.push(against_base(metric, (i * 16 + 10 + k) as u64));
                }
            }
            metrics.extend(eval_metrics(study, i, r));
            let (speed, ratio_first, ratio_wall) = match base {
                Some(b) => baseline_ratios(study, &summaries, b, i),
                None => (None, None, None),
            };
            VariantStats {
                name: v.name.clone(),
                cfg: v.cfg.clone(),
                paper: v.paper,
                baseline: base.map(|b| study.variants[b].name.clone()),
                runs: r.runs.len(),
                total_steps: r.runs.iter().map(|x| x.total_steps).sum(),
                metrics,
                wall_to_first_success: stats::wall_percentiles(
                    r.runs.iter().filter_map(|x| x.wall_ns_to_first_success),
                ),
                wall_per_learner: stats::wall_percentiles(r.runs.iter().filter_map(|x| {
                    x.wall_ns_to_first_success
                        .map(|w| w / u64::from(x.group_lanes.max(1)))
                })),
                speed_increase_medians: speed,
                ratio_median_first_success: ratio_first,
                ratio_median_wall: ratio_wall,
                mean_ft_corrections: r.runs.iter().map(|x| x.ft_corrections as f64).sum::<f64>()
                    / r.runs.len().max(1) as f64,
            }
        })
        .collect()
}

/// Variant `i`'s metrics of [`METRICS`]: their summaries, the share of runs as good as the
/// paper's column, and the test against its baseline `base`.
fn main_metrics(
    results: &[VariantRuns],
    i: usize,
    base: Option<usize>,
    summaries: &[Summary],
    paper: Option<&PaperColumn>,
) -> Vec<MetricStats> {
    let runs = &results[i].runs;
    METRICS
        .iter()
        .enumerate()
        .map(|(m, &metric)| {
            let share = paper.and_then(|p| as_good_as_paper(runs, metric, p));
            let seed = (i * 16 + m) as u64;
            tested(results, i, base, metric, seed, summaries[m].clone(), share)
        })
        .collect()
}

/// Variant `i`'s `metric`: its summary, the share of its runs as good as the paper's column
/// (given), and its test against the baseline `base` on the stream `seed`.
fn tested(
    results: &[VariantRuns],
    i: usize,
    base: Option<usize>,
    metric: &'static str,
    seed: u64,
    summary: Summary,
    share_as_good_as_paper: Option<f64>,
) -> MetricStats {
    let vs = base.map(|b| compare(&results[i].runs, &results[b].runs, metric, seed));
    MetricStats {
        metric,
        summary,
        share_as_good_as_paper,
        vs_baseline: vs.as_ref().map(|c| c.0.clone()),
        p_holm: None,
        effect: vs.map(|c| c.1),
    }
}

/// A metric's summary with no test and no paper column.
fn plain(metric: &'static str, summary: Summary) -> MetricStats {
    MetricStats {
        metric,
        summary,
        share_as_good_as_paper: None,
        vs_baseline: None,
        p_holm: None,
        effect: None,
    }
}

/// The greedy evaluations' metrics of variant `i` (its runs `r`), and the robustness suite's
/// when it ran; none without evaluations.
fn eval_metrics(study: &Study, i: usize, r: &VariantRuns) -> Vec<MetricStats> {
    let mut out = Vec::new();
    let evals: Vec<_> = r.evals.iter().flatten().collect();
    if evals.is_empty() {
        return out;
    }
    let columns: [Vec<f64>; 2] = [
        evals.iter().map(|e| e.mean_return).collect(),
        evals.iter().map(|e| e.success_rate).collect(),
    ];
    for (k, (metric, vals)) in EVAL_METRICS.iter().zip(columns).enumerate() {
        let seed = (i * 16 + METRICS.len() + k) as u64;
        out.push(plain(metric, stats::summarize(&vals, seed)));
    }
    let robust: Vec<[f64; 4]> = evals.iter().filter_map(|e| e.robust_success).collect();
    if !robust.is_empty() {
        let suite = crate::learn::robustness::suite(study.variants[i].cfg.env());
        for (k, metric) in suite.iter().map(|c| c.column).enumerate() {
            let vals: Vec<f64> = robust.iter().map(|r| r[k]).collect();
            out.push(plain(
                metric,
                stats::summarize(&vals, (i * 16 + 12 + k) as u64),
            ));
        }
    }
    out
}

/// Variant `i` against its baseline `b`: the paper's speed increase of the medians, and the
/// ratios of the median steps and wall clock to a first success.
fn baseline_ratios(
    study: &Study,
    summaries: &[Vec<Summary>],
    b: usize,
    i: usize,
) -> (Option<f64>, Option<f64>, Option<f64>) {
    let a = |k: usize| finite_median(&summaries[k][0]);
    let speed = match (a(b), a(i)) {
        (Some(ab), Some(av)) => {
            let w = study.variants[b].cfg.window() as f64;
            speed_increase_of(ab - w, ab, av)
        }
        _ => None,
    };
    let ratio = |m: usize| match (
        finite_median(&summaries[b][m]),
        finite_median(&summaries[i][m]),
    ) {
        (Some(x), Some(y)) if y > 0.0 => Some(x / y),
        _ => None,
    };
    (speed, ratio(3), ratio(5))
}

/// The paper's own speed increase recomputed from its intervals (a check on our formula).
pub fn paper_speed_increase(base: &PaperColumn, v: &PaperColumn) -> Option<f64> {
    speed_increase(base.a, v.a)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::{Interval, Ratio};

    fn run(seed: u64, a: Option<u32>, c: Option<(u32, u32)>) -> RunSummary {
        RunSummary {
            seed,
            first_success_episode: a.map(|x| x - 5),
            a: a.map(|x| Interval::new(x - 10, x)),
            b: a.map(|x| Interval::new(x - 10, x + 20)),
            c: c.map(|(num, den)| Ratio { num, den }),
            steps_to_first_success: a.map(|x| x as u64 * 200),
            wall_ns_to_first_success: a.map(|x| x as u64 * 1000),
            total_steps: 600_000,
            ft_corrections: 0,
            change_at: None,
            re_success: None,
            after_change: None,
            group_lanes: 1,
            first_optimal_episode: None,
        }
    }

    #[test]
    fn study_statistics_by_hand() {
        let mut study = Study::table3(4, 0);
        study.variants.truncate(2);
        let ql = VariantRuns {
            runs: vec![
                run(0, Some(700), Some((1, 2))),
                run(1, Some(800), Some((3, 4))),
                run(2, Some(900), None),
                run(3, None, None),
            ],
            curves: crate::study::curves::CurveSummary::new(10, 1),
            evals: vec![],
            exact: vec![],
        };
        let ft = VariantRuns {
            runs: vec![
                run(0, Some(500), Some((1, 1))),
                run(1, Some(600), Some((1, 2))),
                run(2, Some(650), Some((2, 3))),
                run(3, Some(690), None),
            ],
            curves: crate::study::curves::CurveSummary::new(10, 1),
            evals: vec![],
            exact: vec![],
        };
        let s = analyse(&study, &[ql, ft]);
        let a_ql = &s[0].metric("A").summary;
        // QL A values: 700, 800, 900, never -> median = (800 + 900) / 2, a quarter never.
        assert_eq!(a_ql.median, 850.0);
        assert_eq!(a_ql.share_never, 0.25);
        assert_eq!(a_ql.mean, Some(800.0));
        // The paper's QL A is 680-690: no run of ours is as good.
        assert_eq!(s[0].metric("A").share_as_good_as_paper, Some(0.0));
        // FTQL k=10's paper A is 540-550: only the 500 run is as good.
        assert_eq!(s[1].metric("A").share_as_good_as_paper, Some(0.25));
        assert_eq!(s[1].baseline.as_deref(), Some("QL"));
        // Medians: A ft = (600 + 650) / 2 = 625; speed = 1 + (850 - 625) / (850 - 10).
        let speed = s[1].speed_increase_medians.unwrap();
        assert!((speed - (1.0 + 225.0 / 840.0)).abs() < 1e-12);
        // First success: 845 vs 620 -> ratio 845 / 620.
        assert!((s[1].ratio_median_first_success.unwrap() - 845.0 / 620.0).abs() < 1e-12);
        // Every FTQL A is below every finite QL A except 690 < 700 too: P(ft better) = 1.
        let mw = s[1].metric("A").vs_baseline.as_ref().unwrap();
        assert_eq!(mw.prob_lower, 1.0);
        // C is higher-is-better: FTQL fractions 1, 0.5, 0.667 (and one never) vs QL 0.5, 0.75.
        let c = &s[1].metric("C").summary;
        assert_eq!(c.n_finite, 3);
        assert!((c.median - 0.5833333333333334).abs() < 1e-12, "{c:?}");
        assert!(s[0].metric("A").vs_baseline.is_none());
    }

    #[test]
    fn speed_increase_is_undefined_when_the_baseline_succeeds_in_the_first_window() {
        // The paper's formula divides by `med A(base) - w`: 0 when the baseline's median A is the
        // first window's end (CliffWalking's best reading). No NaN reaches the report.
        let mut study = Study::table3(2, 0);
        study.variants.truncate(2);
        let runs = |a: [u32; 2]| VariantRuns {
            runs: vec![run(0, Some(a[0]), None), run(1, Some(a[1]), None)],
            curves: crate::study::curves::CurveSummary::new(10, 1),
            evals: vec![],
            exact: vec![],
        };
        let s = analyse(&study, &[runs([10, 10]), runs([10, 20])]);
        assert_eq!(s[1].speed_increase_medians, None);
        // One window later it is defined again: 1 + (20 - 15) / (20 - 10).
        let s = analyse(&study, &[runs([20, 20]), runs([10, 20])]);
        assert_eq!(s[1].speed_increase_medians, Some(1.5));
    }

    #[test]
    fn paper_speed_increase_matches_table3() {
        let s = Study::table3(1, 0);
        let p = |i: usize| s.variants[i].paper.unwrap();
        assert_eq!(
            format!("{:.2}", 100.0 * paper_speed_increase(&p(0), &p(1)).unwrap()),
            "120.59"
        );
        assert_eq!(
            format!("{:.2}", 100.0 * paper_speed_increase(&p(0), &p(2)).unwrap()),
            "101.47"
        );
    }
}
