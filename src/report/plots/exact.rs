//! The exact-optimum figures of a toy-text study: the distance to Q* and the greedy policy's
//! value, median and interquartile band over the runs.

use super::{COLORS, Look, draw_band, draw_line, frame, legend, plot_err, plotted, plotted_curves};
use crate::error::Error;
use crate::study::{Study, VariantRuns};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Whether every plotted variant has exact curves (a toy-text study's tabular runs).
pub fn has_exact_curves(study: &Study, results: &[VariantRuns]) -> bool {
    let idx = plotted(study);
    !idx.is_empty()
        && idx
            .iter()
            .all(|&i| !results[i].curves.q_distance().is_empty())
}

/// The exact curves of the plotted variants: median and interquartile band over the runs, at the
/// tracker's points; the policy value's figure with each gamma's V*(s0) as a grey line.
// One piece: the figure in drawing order (its ranges, axes, V* lines, bands and medians, legend).
pub(super) fn draw_exact<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    study: &Study,
    results: &[VariantRuns],
    value: bool,
) -> Result<(), Error> {
    root.fill(&WHITE).map_err(plot_err)?;
    let (idx, curves) = plotted_curves(study, results, |r| {
        if value {
            r.curves.policy_value()
        } else {
            r.curves.q_distance()
        }
    });
    let v_stars: Vec<f64> = if value {
        let mut v: Vec<f64> = idx
            .iter()
            .filter_map(|&i| match &study.variants[i].cfg {
                crate::learn::options::Learner::Tabular(c) => c.exact_v_start(),
                _ => None,
            })
            .collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    } else {
        Vec::new()
    };
    let x_max = curves
        .iter()
        .flat_map(|c| c.last().map(|p| p.0))
        .fold(1.0, f64::max);
    let (lo, hi) = curves
        .iter()
        .flatten()
        .map(|p| (p.1, p.3))
        .chain(v_stars.iter().map(|&v| (v, v)))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (a, b)| {
            (lo.min(a), hi.max(b))
        });
    let pad = ((hi - lo) * 0.03).max(1e-9);
    let (what, short) = if value {
        (
            "exact value of the greedy policy from the start distribution",
            "greedy policy's exact value",
        )
    } else {
        ("|Q - Q*|inf over the reachable states", "|Q - Q*|inf")
    };
    let mut chart = frame(
        &root,
        format!(
            "{}: {short}, median and IQR over {} seeds",
            study.name, study.seeds
        ),
        0.0..x_max,
        lo - pad..hi + pad,
    )?;
    chart
        .configure_mesh()
        .x_desc("episode")
        .y_desc(what)
        .x_label_formatter(&|x| format!("{x:.0}"))
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 20))
        .draw()
        .map_err(plot_err)?;
    for &v in &v_stars {
        chart
            .draw_series(LineSeries::new(
                [(0.0, v), (x_max, v)],
                RGBColor(120, 120, 120).stroke_width(2),
            ))
            .map_err(plot_err)?
            .label(format!("V*(s0) = {v:.4}"))
            .legend(|(x, y)| {
                PathElement::new(
                    vec![(x, y), (x + 24, y)],
                    RGBColor(120, 120, 120).stroke_width(3),
                )
            });
    }
    let plain = Look {
        under: None,
        over: Vec::new(),
    };
    for (k, (&i, c)) in idx.iter().zip(&curves).enumerate() {
        let color = COLORS[k % COLORS.len()];
        draw_band(&mut chart, c, color)?;
        draw_line(
            &mut chart,
            c.iter().map(|p| (p.0, p.2)).collect(),
            color,
            study.variants[i].name.clone(),
            &plain,
        )?;
    }
    legend(
        &mut chart,
        if value {
            SeriesLabelPosition::LowerRight
        } else {
            SeriesLabelPosition::UpperRight
        },
    )?;
    root.present().map_err(plot_err)
}
