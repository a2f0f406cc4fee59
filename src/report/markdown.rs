//! The Markdown report of a study: its provenance, definitions, every metric beside the paper's
//! numbers, effect sizes, the wall clock and the figures.

use super::{
    Meta, fmt_num, has_change, md_cell, med_iqr, pct, per_sec, plots, pvalue, steps_word, vs_base,
};
use crate::study::analysis::{MetricStats, VariantStats};
use crate::study::{Study, VariantRuns};
use std::fmt::Write as _;

/// The markdown report: how it was made and what A, B, C are, the effects and the main table,
/// every metric, the wall-clock times, and the figures.
pub fn markdown(
    study: &Study,
    results: &[VariantRuns],
    stats: &[VariantStats],
    meta: &Meta,
    ov: &plots::Overlaps,
) -> String {
    let mut s = String::new();
    provenance(&mut s, study, meta);
    definitions(&mut s, study);
    effects(&mut s, stats);
    if stats.len() <= 6 {
        side_by_side(&mut s, stats);
    } else {
        one_row_per_variant(&mut s, stats);
    }
    every_metric(&mut s, stats);
    wall_clock(&mut s, stats);
    figures(&mut s, study, results, ov);
    s
}

/// The title and how the study was made.
fn provenance(s: &mut String, study: &Study, meta: &Meta) {
    let _ = writeln!(s, "# {}: {} seeds per variant\n", study.name, study.seeds);
    let steps = steps_word(study);
    let _ = writeln!(
        s,
        "Made by `{}` (ftql {}, git {}) in {:.1} s on {} ({} cores, {} engine, {} lanes): {} {steps}, {} {steps}/s. \
         Seeds {}..{} for every variant.\n",
        meta.command,
        meta.ftql_version,
        meta.git_revision,
        meta.wall_secs,
        meta.machine.cpu,
        meta.threads,
        meta.engine,
        meta.width,
        meta.total_steps,
        per_sec(meta.total_steps as f64 / meta.wall_secs),
        study.base_seed,
        study.base_seed + study.seeds - 1
    );
}

/// What the metrics and the tests are (docs#metrics, docs#statistics-conventions).
fn definitions(s: &mut String, study: &Study) {
    let _ = writeln!(
        s,
        "A = end episode of the first successful window (one that holds a successful episode: {}), B = end of the first three successful windows in a row, \
         C = share of successful windows after B. Medians with the interquartile range in brackets; \"never\" when more than that share of runs \
         never got there. P(better) is the probability that a run of the variant beats a run of its baseline (Vargha–Delaney A; 0.5 = no difference), \
         from a two-sided Mann–Whitney U test; \"Holm p\" is its p value after Holm's correction over all of this study's comparisons of that metric.\n",
        plots::study_env(study).map_or(
            "each variant's environment's rule",
            crate::env::EnvKind::success_rule
        )
    );
}

/// Every statistic of every metric and variant.
fn every_metric(s: &mut String, stats: &[VariantStats]) {
    let _ = writeln!(s, "\n## Every metric\n");
    let _ = writeln!(
        s,
        "| variant | metric | n | never | median | IQR | 5–95% | mean [95% bootstrap CI] | vs baseline: P(better), rank-biserial, p, Holm p |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
    for v in stats {
        for m in &v.metrics {
            let x = &m.summary;
            let mean = match (x.mean, x.mean_ci95) {
                (Some(mu), Some((lo, hi))) => {
                    format!("{} [{}, {}]", fmt_num(mu), fmt_num(lo), fmt_num(hi))
                }
                _ => "n/a".into(),
            };
            let vs = match &m.vs_baseline {
                None => "–".into(),
                Some(t) => format!(
                    "{:.3}, {:+.3}, {}, {}",
                    t.prob_lower,
                    t.rank_biserial,
                    pvalue(t.p_value),
                    m.p_holm.map(pvalue).unwrap_or_else(|| "–".into())
                ),
            };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {}–{} | {}–{} | {} | {} |",
                md_cell(&v.name),
                m.metric,
                x.n,
                pct(Some(x.share_never)),
                fmt_num(x.median),
                fmt_num(x.q25),
                fmt_num(x.q75),
                fmt_num(x.p5),
                fmt_num(x.p95),
                mean,
                vs
            );
        }
    }
}

/// Wall-clock time to first success, per variant.
fn wall_clock(s: &mut String, stats: &[VariantStats]) {
    let _ = writeln!(
        s,
        "\n## Wall-clock time to first success (hdrhistogram, ms)\n"
    );
    let _ = writeln!(
        s,
        "| variant | runs that succeeded | group clock p50 | p90 | p99 | max | per learner p50 | per learner p90 |\n|---|---|---|---|---|---|---|---|"
    );
    for v in stats {
        let w = &v.wall_to_first_success;
        let l = &v.wall_per_learner;
        // No successful run: no percentiles (an empty histogram would print 0.00).
        let ms = |x: u64| {
            if w.count == 0 {
                "–".to_string()
            } else {
                format!("{:.2}", x as f64 / 1e6)
            }
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            md_cell(&v.name),
            w.count,
            ms(w.p50_ns),
            ms(w.p90_ns),
            ms(w.p99_ns),
            ms(w.max_ns),
            ms(l.p50_ns),
            ms(l.p90_ns)
        );
    }
    let _ = writeln!(
        s,
        "\nOn the batch engine a learner's clock starts with its group of lanes, which are stepped together: the \
         group clock is the time the learner waited. The per-learner columns divide it by the learners in the group \
         (the group's lanes), which is the compute one learner cost, comparable with a single scalar run.\n"
    );
}

/// The figures ([`plots::FIGURES`]), with the overlaps drawn specially.
fn figures(s: &mut String, study: &Study, results: &[VariantRuns], ov: &plots::Overlaps) {
    let _ = writeln!(s, "## Figures\n");
    for &(figure, hidden, under) in &ov.exact {
        let _ = writeln!(
            s,
            "- In `{figure}`, **{}** coincides with **{}** exactly: it is drawn dashed on top of it.",
            study.variants[hidden].name, study.variants[under].name
        );
    }
    for &(figure, low, high, share) in &ov.covered {
        let _ = writeln!(
            s,
            "- In `{figure}`, **{}** lies under **{}** over {:.0}% of its points: it is drawn wider, beneath it.",
            study.variants[low].name,
            study.variants[high].name,
            100.0 * share
        );
    }
    if !ov.exact.is_empty() || !ov.covered.is_empty() {
        let _ = writeln!(s);
    }
    for f in plots::FIGURES {
        let _ = writeln!(s, "![{}]({}.png)\n", f.alt(), f.name());
    }
    // The note follows the last figure, the one against environment steps.
    let _ = writeln!(
        s,
        "The curves are read off exact histograms of the runs' window means (one per point; their size \
         does not grow with the runs), so their quantiles are those of every run's value. Against environment steps, each run's \
         value at a point is the mean of the window in which that step falls; the points are every {} steps, as far as every run got \
         in whole windows.\n",
        results.first().map_or(0, |r| r.curves.step())
    );
    let svgs: Vec<String> = plots::FIGURES
        .iter()
        .map(|f| format!("[{0}.svg]({0}.svg)", f.name()))
        .collect();
    let _ = writeln!(
        s,
        "Also as SVG: {}. Every run: [runs.csv](runs.csv).",
        svgs.join(", ")
    );
}

/// Metrics of the effect-size table (the wall clock is left to its own section: it is not
/// reproducible).
const EFFECT_METRICS: [&str; 7] = [
    "A",
    "B",
    "C",
    "first_success_episode",
    "steps_to_first_success",
    "re_success",
    "after_change",
];

/// The effect sizes, first: with many runs every p value is 0, and what a reader needs is how
/// large a difference is and how well it is known.
fn effects(s: &mut String, stats: &[VariantStats]) {
    let rows: Vec<(&VariantStats, &MetricStats, &crate::stats::Effect)> = stats
        .iter()
        .flat_map(|v| {
            v.metrics
                .iter()
                .filter(|m| EFFECT_METRICS.contains(&m.metric))
                .filter_map(move |m| m.effect.as_ref().map(|e| (v, m, e)))
        })
        .collect();
    if rows.is_empty() {
        return;
    }
    let _ = writeln!(
        s,
        "## Effect sizes against the baseline
"
    );
    let _ = writeln!(
        s,
        "Read these first. The difference of medians is on the metric's own scale (episodes, steps; for C and after_change a fraction, \
         positive = more successful windows), with a 95% percentile-bootstrap interval; P(better) is the probability that a run \
         of the variant beats a run of its baseline, with DeLong's 95% interval, \"degenerate\" where every pair of runs compares \
         the same way (the interval has no width and says nothing; the point decides). \"better\" or \"worse\" when that \
         interval excludes 0.5, \"no difference detected\" otherwise, which is not \"the same\" (docs/statistics.md). With \
         thousands of runs a p value is 0 for any effect however small, so the p values (below) say little; these \
         intervals say how large the effect is and how well it is known.\n"
    );
    let _ = writeln!(
        s,
        "| variant | baseline | metric | median | baseline's | difference [95% CI] | P(better) [95% CI] | reading |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for (v, m, e) in rows {
        let base = v.baseline.as_deref().unwrap_or("–");
        let base_median = stats
            .iter()
            .find(|b| b.name == base)
            .and_then(|b| b.metric_opt(m.metric))
            .map_or("n/a".into(), |b| fmt_num(b.summary.median));
        let reading = p_better_reading(e);
        let signed = |x: f64| {
            if x.is_infinite() {
                if x > 0.0 { "+never" } else { "-never" }.to_string()
            } else if x > 0.0 {
                format!("+{}", fmt_num(x))
            } else {
                fmt_num(x)
            }
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} [{}, {}] | {:.3} {} | {reading} |",
            md_cell(&v.name),
            md_cell(base),
            m.metric,
            fmt_num(m.summary.median),
            base_median,
            signed(e.median_diff),
            signed(e.median_diff_ci95.0),
            signed(e.median_diff_ci95.1),
            e.p_better,
            p_better_interval(e)
        );
    }
    let _ = writeln!(s);
}

/// DeLong's interval of P(better), or "degenerate" where it has no width: every pair of runs
/// compares the same way (one side never succeeds, say), and [0.000, 0.000] would claim a
/// certainty the interval does not have (docs/statistics.md, "When an interval degenerates").
pub(super) fn p_better_interval(e: &crate::stats::Effect) -> String {
    let (lo, hi) = e.p_better_ci95;
    if lo == hi {
        "degenerate".into()
    } else {
        format!("[{lo:.3}, {hi:.3}]")
    }
}

/// The words of docs/statistics.md for P(better): its interval above 0.5 is "better", below
/// "worse", and otherwise "no difference detected"; a degenerate interval leaves the point.
pub(super) fn p_better_reading(e: &crate::stats::Effect) -> &'static str {
    let (lo, hi) = e.p_better_ci95;
    let (lo, hi) = if lo == hi {
        (e.p_better, e.p_better)
    } else {
        (lo, hi)
    };
    if lo > 0.5 {
        "better"
    } else if hi < 0.5 {
        "worse"
    } else {
        "no difference detected"
    }
}

/// Variants as columns, beside the paper's single runs (few variants).
// One piece: the table's rows, top to bottom, as the reader sees them.
fn side_by_side(s: &mut String, stats: &[VariantStats]) {
    let _ = writeln!(s, "## Side by side with the paper\n");
    let _ = write!(s, "| |");
    for v in stats {
        let _ = write!(s, " {} |", md_cell(&v.name));
    }
    let _ = write!(s, "\n|---|");
    for _ in stats {
        let _ = write!(s, "---|");
    }
    let _ = writeln!(s);
    let row = |s: &mut String, label: &str, f: &dyn Fn(&VariantStats) -> String| {
        let _ = write!(s, "| {label} |");
        for v in stats {
            let _ = write!(s, " {} |", f(v));
        }
        let _ = writeln!(s);
    };
    for (m, label, paper) in [
        ("A", "A (ours, median [IQR])", "A (paper, one run)"),
        ("B", "B (ours)", "B (paper)"),
        ("C", "C (ours)", "C (paper)"),
    ] {
        row(s, label, &|v| {
            let x = &v.metric(m).summary;
            format!(
                "{} [{}–{}]",
                fmt_num(x.median),
                fmt_num(x.q25),
                fmt_num(x.q75)
            )
        });
        row(s, paper, &|v| match &v.paper {
            None => "–".into(),
            Some(p) => match m {
                "A" => p.a.to_string(),
                "B" => p.b.to_string(),
                _ => format!("{} = {:.3}", p.c, p.c.fraction().unwrap_or(f64::NAN)),
            },
        });
        row(
            s,
            &format!("runs at least as good as the paper's {m}"),
            &|v| pct(v.metric(m).share_as_good_as_paper),
        );
    }
    row(s, "never a successful window", &|v| {
        pct(Some(v.metric("A").summary.share_never))
    });
    row(s, "speed increase, paper's formula on median A", &|v| {
        if v.baseline.is_none() && v.cfg.tabular().is_some_and(|c| c.finite_time.is_none()) {
            "100% (baseline)".into()
        } else {
            pct(v.speed_increase_medians)
        }
    });
    row(s, "speed increase in the paper", &|v| {
        v.paper
            .and_then(|p| p.speed_increase_pct)
            .map(|p| format!("{p:.2}%"))
            .unwrap_or_else(|| "–".into())
    });
    row(s, "median first success episode", &|v| {
        fmt_num(v.metric("first_success_episode").summary.median)
    });
    row(
        s,
        "ratio of medians, first success (baseline / variant)",
        &|v| {
            v.ratio_median_first_success
                .map(|r| format!("{r:.3}"))
                .unwrap_or_else(|| "–".into())
        },
    );
    row(s, "ratio of medians, wall time to first success", &|v| {
        v.ratio_median_wall
            .map(|r| format!("{r:.3}"))
            .unwrap_or_else(|| "–".into())
    });
    row(
        s,
        "P(better than baseline) on A, Mann–Whitney p (Holm)",
        &|v| vs_base(v, "A"),
    );
    row(s, "finite-time corrections per run (mean)", &|v| {
        format!("{:.0}", v.mean_ft_corrections)
    });
    if has_change(stats) {
        row(
            s,
            "re-success: episodes from the change to a successful window, median [IQR]",
            &|v| med_iqr(v, "re_success"),
        );
        row(s, "never re-succeeded", &|v| {
            pct(v.metric_opt("re_success").map(|m| m.summary.share_never))
        });
        row(s, "P(better than baseline) on re-success, Holm p", &|v| {
            vs_base(v, "re_success")
        });
        row(
            s,
            "share of successful windows after the change, median [IQR]",
            &|v| med_iqr(v, "after_change"),
        );
        row(s, "P(better than baseline) on that share, Holm p", &|v| {
            vs_base(v, "after_change")
        });
    }
}

/// One row per variant (studies with many variants).
fn one_row_per_variant(s: &mut String, stats: &[VariantStats]) {
    let _ = writeln!(
        s,
        "## Every variant against its baseline
"
    );
    let change = has_change(stats);
    let _ = writeln!(
        s,
        "| variant | baseline | A: median [IQR] | never | first success: median | speed increase (paper's formula, medians) | P(better) on A | p (Holm) | corrections/run |{}",
        if change {
            " re-success: median [IQR] | never re-succeeded | P(better) on re-success, Holm p | share after the change: median [IQR] |"
        } else {
            ""
        }
    );
    let _ = writeln!(
        s,
        "|---|---|---|---|---|---|---|---|---|{}",
        if change { "---|---|---|---|" } else { "" }
    );
    for v in stats {
        let extra = if change {
            format!(
                " {} | {} | {} | {} |",
                med_iqr(v, "re_success"),
                pct(v.metric_opt("re_success").map(|m| m.summary.share_never)),
                vs_base(v, "re_success"),
                med_iqr(v, "after_change")
            )
        } else {
            String::new()
        };
        let a = &v.metric("A").summary;
        let am = v.metric("A");
        let (pb, p) = match &am.vs_baseline {
            None => ("–".to_string(), "–".to_string()),
            Some(t) => (
                format!("{:.3}", t.prob_lower),
                pvalue(am.p_holm.unwrap_or(t.p_value)),
            ),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} [{}–{}] | {} | {} | {} | {} | {} | {:.0} |{extra}",
            md_cell(&v.name),
            md_cell(v.baseline.as_deref().unwrap_or("–")),
            fmt_num(a.median),
            fmt_num(a.q25),
            fmt_num(a.q75),
            pct(Some(a.share_never)),
            fmt_num(v.metric("first_success_episode").summary.median),
            pct(v.speed_increase_medians),
            pb,
            p,
            v.mean_ft_corrections
        );
    }
}
