//! Study outputs: a markdown report beside the paper's numbers, a tidy CSV and a JSON of every
//! figure, one CSV row per run, and figures (PNG and SVG). Every file is written atomically
//! ([`crate::fsio`]), so a reader never sees a half-written one.

pub mod plots;

use crate::bench::Machine;
use crate::error::Error;
use crate::study::analysis::{METRICS, MetricStats, VariantStats};
use crate::study::{Study, VariantRuns};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// How the study was run (recorded with its results).
#[derive(Clone, Debug, Serialize)]
pub struct Meta {
    pub command: String,
    pub wall_secs: f64,
    pub total_steps: u64,
    pub threads: usize,
    pub engine: String,
    pub width: String,
    pub ftql_version: &'static str,
    pub git_revision: String,
    pub machine: Machine,
}

/// What a study's reports call a step: "car-steps" on Mountain Car (as they always have), "env
/// steps" on the other environments and in studies that mix them.
pub fn steps_word(study: &Study) -> &'static str {
    match plots::study_env(study) {
        Some(e) => e.step_word(),
        None => "env steps",
    }
}

/// The git revision of the working directory, if it is a checkout.
pub fn git_revision() -> String {
    std::process::Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into())
}

fn fmt_num(x: f64) -> String {
    if x.is_nan() {
        "n/a".into()
    } else if x.is_infinite() {
        "never".into()
    } else if x.abs() >= 1e6 {
        format!("{:.3e}", x)
    } else if x.fract() == 0.0 {
        format!("{x:.0}")
    } else if x.abs() < 10.0 {
        format!("{x:.3}")
    } else {
        format!("{x:.1}")
    }
}

fn pct(x: Option<f64>) -> String {
    x.map(|v| format!("{:.1}%", 100.0 * v))
        .unwrap_or_else(|| "n/a".into())
}

fn pvalue(p: f64) -> String {
    if p == 0.0 {
        "< 1e-300".into()
    } else if p < 1e-4 {
        format!("{p:.1e}")
    } else {
        format!("{p:.4}")
    }
}

/// A rate as people read it: `199.5 M`, `5.8 k` or `627` (deep learners step thousands, not
/// millions, of cars a second).
pub fn per_sec(x: f64) -> String {
    if x >= 1e6 {
        format!("{:.1} M", x / 1e6)
    } else if x >= 1e3 {
        format!("{:.1} k", x / 1e3)
    } else {
        format!("{x:.0}")
    }
}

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

/// The summary `ftql study` prints: one row per variant under column headers, widths fitted to
/// the content.
///
/// Columns: median A \[IQR\], the share that never had a successful window, the median first
/// success, P(better than baseline) on A with its p value, the paper's speed-increase formula on
/// medians, and, for studies with a change, the median re-success.
pub fn console_table(stats: &[VariantStats]) -> String {
    let change = has_change(stats);
    let mut header = vec![
        "variant",
        "median A [IQR]",
        "never",
        "first success",
        "P(better) on A, Holm p",
        "speed increase",
    ];
    if change {
        header.push("re-success [IQR]");
    }
    let rows: Vec<Vec<String>> = stats
        .iter()
        .map(|v| {
            let mut r = vec![
                v.name.clone(),
                med_iqr(v, "A"),
                pct(Some(v.metric("A").summary.share_never)),
                fmt_num(v.metric("first_success_episode").summary.median),
                vs_base(v, "A"),
                if v.baseline.is_none() {
                    "–".into()
                } else {
                    pct(v.speed_increase_medians)
                },
            ];
            if change {
                r.push(med_iqr(v, "re_success"));
            }
            r
        })
        .collect();
    let widths: Vec<usize> = (0..header.len())
        .map(|c| {
            rows.iter()
                .map(|r| r[c].chars().count())
                .chain([header[c].chars().count()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let line = |cells: Vec<&str>| {
        let padded: Vec<String> = cells
            .iter()
            .zip(&widths)
            .map(|(c, &w)| format!("{c:<w$}"))
            .collect();
        padded.join("  ").trim_end().to_string() + "\n"
    };
    let mut s = line(header.clone());
    s.push_str(&line(
        widths
            .iter()
            .map(|&w| "-".repeat(w))
            .collect::<Vec<_>>()
            .iter()
            .map(String::as_str)
            .collect(),
    ));
    for r in &rows {
        s.push_str(&line(r.iter().map(String::as_str).collect()));
    }
    s
}

/// Whether any variant has the metrics after a shift or a damage.
fn has_change(stats: &[VariantStats]) -> bool {
    stats.iter().any(|v| v.metric_opt("re_success").is_some())
}

/// `median [q25–q75]` of a metric, "–" when the variant does not have it.
fn med_iqr(v: &VariantStats, m: &str) -> String {
    match v.metric_opt(m) {
        None => "–".into(),
        Some(x) => {
            let x = &x.summary;
            format!(
                "{} [{}–{}]",
                fmt_num(x.median),
                fmt_num(x.q25),
                fmt_num(x.q75)
            )
        }
    }
}

/// `P(better), Holm p = ...` of a metric against the baseline, "–" without one.
fn vs_base(v: &VariantStats, m: &str) -> String {
    match v.metric_opt(m) {
        Some(MetricStats {
            vs_baseline: Some(t),
            p_holm,
            ..
        }) => format!(
            "{:.3}, p = {}",
            t.prob_lower,
            pvalue(p_holm.unwrap_or(t.p_value))
        ),
        _ => "–".into(),
    }
}

/// A variant's name as a Markdown table cell: the `|` of cross-product names (`damage 5 | QL`)
/// escaped, so that it does not split the cell.
fn md_cell(name: &str) -> String {
    name.replace('|', "\\|")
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
fn p_better_interval(e: &crate::stats::Effect) -> String {
    let (lo, hi) = e.p_better_ci95;
    if lo == hi {
        "degenerate".into()
    } else {
        format!("[{lo:.3}, {hi:.3}]")
    }
}

/// The words of docs/statistics.md for P(better): its interval above 0.5 is "better", below
/// "worse", and otherwise "no difference detected"; a degenerate interval leaves the point.
fn p_better_reading(e: &crate::stats::Effect) -> &'static str {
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

/// Tidy CSV: `variant,metric,statistic,value`, every figure of the report.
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

#[derive(Serialize)]
struct JsonReport<'a> {
    study: &'a Study,
    meta: &'a Meta,
    metrics: [&'static str; 6],
    variants: &'a [VariantStats],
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

/// Write every output into `dir`; returns the files written.
pub fn write_all(
    dir: &Path,
    study: &Study,
    results: &[VariantRuns],
    stats: &[VariantStats],
    meta: &Meta,
) -> Result<Vec<PathBuf>, Error> {
    let mut written = Vec::new();
    let mut put = |name: String, bytes: Vec<u8>| -> Result<(), Error> {
        let p = dir.join(name);
        crate::fsio::write_atomic(&p, &bytes)?;
        written.push(p);
        Ok(())
    };
    // Which lines hide which: the figures draw them so, and the report names them.
    let ov = plots::overlaps(study, results);
    put(
        format!("{}.md", study.name),
        markdown(study, results, stats, meta, &ov).into_bytes(),
    )?;
    put(format!("{}.csv", study.name), tidy_csv(stats)?)?;
    let json = serde_json::to_vec_pretty(&JsonReport {
        study,
        meta,
        metrics: METRICS,
        variants: stats,
    })
    .map_err(|e| Error::Input(format!("json: {e}")))?;
    put(format!("{}.json", study.name), json)?;
    put("runs.csv".into(), runs_csv(study, results)?)?;
    if plots::has_exact_curves(study, results) {
        put("exact_curves.csv".into(), exact_curves_csv(study, results)?)?;
    }
    for (name, bytes) in plots::all(study, results, &ov)? {
        put(name, bytes)?;
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::{p_better_interval, p_better_reading};
    use crate::stats::effect;

    #[test]
    fn a_degenerate_interval_is_named_and_the_point_decides() {
        // No run of the variant succeeds, every baseline run does: every pair compares the same
        // way, DeLong's variance is 0, and the interval would print as [0.000, 0.000].
        let never = [f64::INFINITY; 4];
        let sooner = [10.0, 20.0, 30.0, 40.0];
        let e = effect(&never, &sooner, 1);
        assert_eq!(e.p_better_ci95, (0.0, 0.0));
        assert_eq!(p_better_interval(&e), "degenerate");
        assert_eq!(p_better_reading(&e), "worse");
        // Overlapping samples: a real interval, which holds 0.5.
        let e = effect(&[10.0, 20.0, 30.0, 40.0], &[15.0, 25.0, 35.0, 45.0], 1);
        assert!(p_better_interval(&e).starts_with('['));
        assert_eq!(p_better_reading(&e), "no difference detected");
    }
}
