//! The study's machine-readable outputs: the tidy CSV of every figure, one CSV row per run, the
//! JSON report and the exact-optimum curves.

#[cfg(feature = "cli")]
use super::Meta;
use crate::error::Error;
use crate::study::analysis::VariantStats;
use crate::study::{Study, VariantRuns};
#[cfg(feature = "cli")]
use serde::Serialize;

/// Tidy CSV: `variant,metric,statistic,value`, every figure of the report.
// One piece: every figure of the report in the order the report prints them.
pub fn tidy_csv(stats: &[VariantStats]) -> Result<Vec<u8>, Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let csv_err = |source| Error::Csv {
        path: "table".into(),
        source,
    };
    w.write_record(["variant", "metric", "statistic", "value"])
        .map_err(csv_err)?;
    for v in stats {
        let mut put = |metric: &str, stat: &str, x: Option<f64>| {
            w.write_record([
                v.name.as_str(),
                metric,
                stat,
                &x.map(|x| x.to_string()).unwrap_or_default(),
            ])
        };
        for m in &v.metrics {
            let x = &m.summary;
            for (k, val) in [
                ("n", Some(x.n as f64)),
                ("share_never", Some(x.share_never)),
                ("median", Some(x.median)),
                ("q25", Some(x.q25)),
                ("q75", Some(x.q75)),
                ("p5", Some(x.p5)),
                ("p95", Some(x.p95)),
                ("mean", x.mean),
                ("mean_ci95_lo", x.mean_ci95.map(|c| c.0)),
                ("mean_ci95_hi", x.mean_ci95.map(|c| c.1)),
                ("share_as_good_as_paper", m.share_as_good_as_paper),
                (
                    "prob_better_than_baseline",
                    m.vs_baseline.as_ref().map(|t| t.prob_lower),
                ),
                (
                    "rank_biserial",
                    m.vs_baseline.as_ref().map(|t| t.rank_biserial),
                ),
                ("mann_whitney_u", m.vs_baseline.as_ref().map(|t| t.u)),
                ("mann_whitney_p", m.vs_baseline.as_ref().map(|t| t.p_value)),
                ("mann_whitney_p_holm", m.p_holm),
                ("median_diff", m.effect.as_ref().map(|e| e.median_diff)),
                (
                    "median_diff_ci95_lo",
                    m.effect.as_ref().map(|e| e.median_diff_ci95.0),
                ),
                (
                    "median_diff_ci95_hi",
                    m.effect.as_ref().map(|e| e.median_diff_ci95.1),
                ),
                (
                    "prob_better_ci95_lo",
                    m.effect.as_ref().map(|e| e.p_better_ci95.0),
                ),
                (
                    "prob_better_ci95_hi",
                    m.effect.as_ref().map(|e| e.p_better_ci95.1),
                ),
            ] {
                put(m.metric, k, val).map_err(csv_err)?;
            }
        }
        let wl = &v.wall_to_first_success;
        for (k, val) in [
            ("p50_ns", wl.p50_ns),
            ("p90_ns", wl.p90_ns),
            ("p99_ns", wl.p99_ns),
            ("max_ns", wl.max_ns),
        ] {
            put("wall_ns_to_first_success_hdr", k, Some(val as f64)).map_err(csv_err)?;
        }
        let pl = &v.wall_per_learner;
        for (k, val) in [("p50_ns", pl.p50_ns), ("p90_ns", pl.p90_ns)] {
            put("wall_ns_per_learner_hdr", k, Some(val as f64)).map_err(csv_err)?;
        }
        put(
            "variant",
            "speed_increase_medians",
            v.speed_increase_medians,
        )
        .map_err(csv_err)?;
        put(
            "variant",
            "ratio_median_first_success",
            v.ratio_median_first_success,
        )
        .map_err(csv_err)?;
        put("variant", "ratio_median_wall", v.ratio_median_wall).map_err(csv_err)?;
        put(
            "variant",
            "mean_ft_corrections",
            Some(v.mean_ft_corrections),
        )
        .map_err(csv_err)?;
        put("variant", "total_steps", Some(v.total_steps as f64)).map_err(csv_err)?;
    }
    w.into_inner()
        .map_err(|e| Error::Input(format!("csv: {e}")))
}

/// `runs.csv`: the variant, then the columns of `ftql run --seeds`, in variant then seed order.
// One piece: the file's columns in the order it writes them, each beside its value.
pub fn runs_csv(study: &Study, results: &[VariantRuns]) -> Result<Vec<u8>, Error> {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    let csv_err = |source| Error::Csv {
        path: "runs.csv".into(),
        source,
    };
    // Studies with deep variants get their greedy evaluation too (empty for tabular runs).
    let deep = study.variants.iter().any(|v| v.cfg.has_evals());
    let robust = study.variants.iter().any(|v| v.cfg.robustness());
    let mut header = vec![
        "variant",
        "seed",
        "first_success_episode",
        "a",
        "b",
        "c",
        "steps_to_first_success",
        "wall_ns_to_first_success",
        "total_steps",
        "ft_corrections",
    ];
    if deep {
        header.extend(["eval_mean_return", "eval_success_rate"]);
    }
    let robust_names: Vec<&str> =
        crate::learn::robustness::suite(study.robust_env().unwrap_or_default())
            .iter()
            .map(|c| c.column)
            .collect();
    if robust {
        header.extend(robust_names.iter().copied());
    }
    let change = study
        .variants
        .iter()
        .any(|v| v.cfg.tabular().and_then(|c| c.change_at()).is_some());
    if change {
        header.extend(["change_at", "re_success", "after_change"]);
    }
    // docs#exact-values: the toy-text runs against Q*, and Lemma 1 for Algorithm 2.
    let exact = results.iter().any(|r| !r.exact.is_empty());
    let lemma = results
        .iter()
        .any(|r| r.exact.iter().flatten().any(|e| e.lemma1.is_some()));
    let exact_names = crate::learn::tabular::exact::ExactRow::header(lemma);
    if exact {
        header.extend(exact_names.iter().map(String::as_str));
    }
    header.push("group_lanes");
    w.write_record(&header).map_err(csv_err)?;
    let opt = |x: Option<String>| x.unwrap_or_default();
    for (v, r) in study.variants.iter().zip(results) {
        for (k, run) in r.runs.iter().enumerate() {
            let mut rec = vec![
                v.name.clone(),
                run.seed.to_string(),
                opt(run.first_success_episode.map(|x| x.to_string())),
                opt(run.a.map(|x| x.to_string())),
                opt(run.b.map(|x| x.to_string())),
                opt(run.c.map(|x| x.to_string())),
                opt(run.steps_to_first_success.map(|x| x.to_string())),
                opt(run.wall_ns_to_first_success.map(|x| x.to_string())),
                run.total_steps.to_string(),
                run.ft_corrections.to_string(),
            ];
            if deep {
                let e = r.evals.get(k).copied().flatten();
                rec.push(opt(e.map(|e| e.mean_return.to_string())));
                rec.push(opt(e.map(|e| e.success_rate.to_string())));
            }
            if robust {
                let r = r
                    .evals
                    .get(k)
                    .copied()
                    .flatten()
                    .and_then(|e| e.robust_success);
                for j in 0..robust_names.len() {
                    rec.push(opt(r.map(|r| r[j].to_string())));
                }
            }
            if change {
                rec.push(opt(run.change_at.map(|x| x.to_string())));
                rec.push(opt(run.re_success.map(|x| x.to_string())));
                rec.push(opt(run.after_change.map(|x| x.to_string())));
            }
            if exact {
                let ex = r.exact.get(k).copied().flatten();
                rec.extend(crate::learn::tabular::exact::ExactRow::fields(
                    ex.as_ref(),
                    lemma,
                ));
            }
            rec.push(run.group_lanes.to_string());
            w.write_record(&rec).map_err(csv_err)?;
        }
    }
    w.into_inner()
        .map_err(|e| Error::Input(format!("csv: {e}")))
}

#[cfg(feature = "cli")]
#[derive(Serialize)]
pub(super) struct JsonReport<'a> {
    pub(super) study: &'a Study,
    pub(super) meta: &'a Meta,
    pub(super) metrics: [&'static str; 6],
    pub(super) variants: &'a [VariantStats],
}

/// A toy-text study's exact curves, one row per variant and point (docs#exact-values): the
/// quartiles over the runs of `|Q - Q*|_inf` and of the greedy policy's exact value (each run's
/// value to three significant digits, as the mergeable summary keeps it), and V*(s0).
pub fn exact_curves_csv(study: &Study, results: &[VariantRuns]) -> Result<Vec<u8>, Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let csv_err = |source| Error::Csv {
        path: "exact_curves.csv".into(),
        source,
    };
    w.write_record([
        "variant",
        "episode",
        "q_distance_q25",
        "q_distance_median",
        "q_distance_q75",
        "policy_value_q25",
        "policy_value_median",
        "policy_value_q75",
        "v_star",
    ])
    .map_err(csv_err)?;
    for (v, r) in study.variants.iter().zip(results) {
        let v_star = match &v.cfg {
            crate::learn::options::Learner::Tabular(c) => c.exact_v_start(),
            _ => None,
        };
        let v_star = v_star.map_or(String::new(), |x| x.to_string());
        for (q, p) in r.curves.q_distance().iter().zip(r.curves.policy_value()) {
            let row = [
                v.name.clone(),
                q.0.to_string(),
                q.1.to_string(),
                q.2.to_string(),
                q.3.to_string(),
                p.1.to_string(),
                p.2.to_string(),
                p.3.to_string(),
                v_star.clone(),
            ];
            w.write_record(&row).map_err(csv_err)?;
        }
    }
    w.into_inner()
        .map_err(|e| Error::Input(format!("exact_curves.csv: {e}")))
}
