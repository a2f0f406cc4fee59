//! Study outputs: a markdown report beside the paper's numbers, a tidy CSV and a JSON of every
//! figure, one CSV row per run, and figures (PNG and SVG). Every file is written atomically
//! ([`crate::fsio`]), so a reader never sees a half-written one. The markdown report and the
//! figures, which plotters draws, come with the `cli` feature; the tables do not need it.

mod console;
#[cfg(feature = "cli")]
mod markdown;
#[cfg(feature = "cli")]
pub mod plots;
mod tables;

pub use console::console_table;
#[cfg(feature = "cli")]
pub use markdown::markdown;
#[cfg(feature = "cli")]
use tables::JsonReport;
pub use tables::{exact_curves_csv, runs_csv, tidy_csv};

use crate::bench::Machine;
#[cfg(feature = "cli")]
use crate::error::Error;
#[cfg(feature = "cli")]
use crate::study::analysis::METRICS;
use crate::study::analysis::{MetricStats, VariantStats};
#[cfg(feature = "cli")]
use crate::study::{Study, VariantRuns};
use serde::Serialize;
#[cfg(feature = "cli")]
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

#[cfg(feature = "cli")]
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
#[cfg(feature = "cli")]
fn md_cell(name: &str) -> String {
    name.replace('|', "\\|")
}

/// Write every output into `dir`; returns the files written.
#[cfg(feature = "cli")]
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

#[cfg(all(test, feature = "cli"))]
mod tests {
    use super::markdown::{p_better_interval, p_better_reading};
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
