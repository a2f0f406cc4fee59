//! Figures of a study, as PNG (rasterised with an embedded DejaVu Sans, so they render on a machine
//! without system fonts) and SVG:
//!
//! * `curves` — the learning curve of each plotted variant: median and interquartile band of the
//!   10-episode window return over the runs (the study's version of the paper's Figure 3);
//! * `curves_steps` — the same over environment steps (every run's own episode lengths);
//! * `reached_top` — the share of runs that have reached the top (a first successful episode) by
//!   each episode, per variant: the most direct picture of "sooner";
//! * `a_distribution` — the distribution of A (end episode of the first successful window) per
//!   variant, as the share of runs per 100-episode bin, with the share that never get there.
//!
//! A variant whose line would lie exactly on an earlier one's is drawn dashed on top of it and
//! named in the legend (`X (= Y)`), so coinciding lines stay visible; a line that later ones cover
//! over most of its points is drawn wider, beneath them ([`Overlaps`]).

use crate::env::EnvKind;
use crate::error::Error;
use crate::study::analysis::value;
use crate::study::{Study, VariantRuns};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::sync::Once;

mod exact;
mod overlaps;

use exact::draw_exact;
pub use exact::has_exact_curves;
pub use overlaps::{Overlaps, overlaps};

static FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();
const SIZE: (u32, u32) = (1200, 750);
const COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// Registers the embedded DejaVu Sans as plotters' `sans-serif` (idempotent).
///
/// The crate enables plotters' `ab_glyph` text backend, which only knows fonts registered this way;
/// Cargo unifies features, so criterion's report plots (in `cargo bench`) use the same backend and
/// need this call too, or they fail with `FontUnavailable` on any machine.
pub fn register_font() {
    REGISTER.call_once(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
            .unwrap_or_else(|_| panic!("the embedded DejaVu Sans is a valid font"));
    });
}

fn plot_err(e: impl std::fmt::Display) -> Error {
    Error::Input(format!("plotting failed: {e}"))
}

/// The variants to draw: the study's `plot` list, or every variant.
fn plotted(study: &Study) -> Vec<usize> {
    if study.plot.is_empty() {
        (0..study.variants.len()).collect()
    } else {
        study
            .plot
            .iter()
            .filter_map(|n| study.variants.iter().position(|v| &v.name == n))
            .collect()
    }
}

type Chart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// The frame both figures share: title, margins, label areas, axes.
fn frame<'a, DB: DrawingBackend>(
    root: &'a DrawingArea<DB, Shift>,
    title: String,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
) -> Result<Chart<'a, DB>, Error> {
    ChartBuilder::on(root)
        .caption(title, ("sans-serif", 26))
        .margin(20)
        .x_label_area_size(55)
        .y_label_area_size(75)
        .build_cartesian_2d(x, y)
        .map_err(plot_err)
}

/// The legend both figures share.
fn legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    position: SeriesLabelPosition,
) -> Result<(), Error> {
    chart
        .configure_series_labels()
        .position(position)
        .label_font(("sans-serif", 20))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()
        .map_err(plot_err)
}

/// (episode, q25, median, q75) per window of a variant, over the windows every run completed
/// (from the variant's [`crate::study::curves::CurveSummary`]).
pub fn curve_quantiles(r: &VariantRuns) -> Vec<(f64, f64, f64, f64)> {
    r.curves.by_episode()
}

/// (environment steps, q25, median, q75) of a variant's window means, every
/// [`step`](crate::study::curves::CurveSummary::step) environment steps up to where every run
/// reached in whole windows. The steps are the runs' own (each episode's length), so the curve is
/// drawn on every environment.
pub fn curve_by_steps(r: &VariantRuns) -> Vec<(f64, f64, f64, f64)> {
    r.curves.by_steps()
}

/// The environment every plotted variant runs on, if they share one.
pub fn study_env(study: &Study) -> Option<EnvKind> {
    let idx = plotted(study);
    let env = study.variants[*idx.first()?].cfg.env();
    idx.iter()
        .all(|&i| study.variants[i].cfg.env() == env)
        .then_some(env)
}

/// The share of runs whose first success came at or before each episode `1..=m`.
pub fn reached_top(r: &VariantRuns, m: u32) -> Vec<f64> {
    r.curves.reached_top(m)
}

/// The longest episode axis of the plotted variants.
fn episode_axis(study: &Study, results: &[VariantRuns], idx: &[usize]) -> u32 {
    idx.iter()
        .map(|&i| {
            // A deep learner on a step budget has no episode count: its longest run's windows.
            let v = &study.variants[i].cfg;
            v.episodes().unwrap_or_else(|| {
                let windows = results[i].curves.longest_windows().max(1);
                windows as u32 * v.window()
            })
        })
        .max()
        .unwrap_or(1)
}

/// How a line is drawn: dashed when it lies exactly on an earlier one (`under`), and wider by 3 px
/// for each later line that covers most of it (`over`), so that it shows beneath them.
struct Look<'s> {
    under: Option<String>,
    over: Vec<(&'s str, f64)>,
}

/// The interquartile band of a curve's `(x, q25, median, q75)` points, lightly filled.
fn draw_band<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    c: &[(f64, f64, f64, f64)],
    color: RGBColor,
) -> Result<(), Error> {
    let band: Vec<(f64, f64)> = c
        .iter()
        .map(|p| (p.0, p.1))
        .chain(c.iter().rev().map(|p| (p.0, p.3)))
        .collect();
    chart
        .draw_series(std::iter::once(Polygon::new(band, color.mix(0.15))))
        .map_err(plot_err)?;
    Ok(())
}

/// A line of a figure, drawn as its [`Look`] says, with its legend entry.
fn draw_line<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    pts: Vec<(f64, f64)>,
    color: RGBColor,
    label: String,
    look: &Look,
) -> Result<(), Error> {
    let mut label = match &look.under {
        Some(u) => format!("{label} (= {u}, dashed)"),
        None => label,
    };
    if !look.over.is_empty() {
        let names: Vec<&str> = look.over.iter().map(|o| o.0).collect();
        label = format!("{label} (under {}, drawn wider)", names.join(", "));
    }
    let width = 3 + 3 * look.over.len() as u32;
    let anno = match look.under {
        None => chart
            .draw_series(LineSeries::new(pts, color.stroke_width(width)))
            .map_err(plot_err)?,
        Some(_) => chart
            .draw_series(DashedLineSeries::new(
                pts,
                14,
                10,
                color.stroke_width(width),
            ))
            .map_err(plot_err)?,
    };
    anno.label(label).legend(move |(x, y)| {
        PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(width + 1))
    });
    Ok(())
}

/// The [`Look`] of variant `i`'s line in `figure`.
fn look<'s>(study: &'s Study, ov: &Overlaps, figure: &str, i: usize) -> Look<'s> {
    Look {
        under: ov
            .exact
            .iter()
            .find(|&&(f, k, _)| f == figure && k == i)
            .map(|&(_, _, j)| study.variants[j].name.clone()),
        over: ov
            .covered
            .iter()
            .filter(|c| c.0 == figure && c.1 == i)
            .map(|c| (study.variants[c.2].name.as_str(), c.3))
            .collect(),
    }
}

fn draw_reached_top<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    study: &Study,
    results: &[VariantRuns],
    ov: &Overlaps,
) -> Result<(), Error> {
    root.fill(&WHITE).map_err(plot_err)?;
    let idx = plotted(study);
    let m = episode_axis(study, results, &idx);
    let mut chart = frame(
        &root,
        format!(
            "{}: share of runs that have {}, over {} seeds",
            study.name,
            study_env(study).map_or("had a successful episode", EnvKind::success_phrase),
            study.seeds
        ),
        0.0..m as f64,
        -0.02..1.02,
    )?;
    chart
        .configure_mesh()
        .x_desc("episode")
        .y_desc("share of runs with a successful episode so far")
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| format!("{:.0}%", 100.0 * y))
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 20))
        .draw()
        .map_err(plot_err)?;
    for (k, &i) in idx.iter().enumerate() {
        let share = reached_top(&results[i], m);
        // A step line: the share holds from one episode to the next.
        let mut pts = vec![(0.0, 0.0)];
        for (e, &y) in share.iter().enumerate() {
            let x = (e + 1) as f64;
            pts.push((x, pts.last().map_or(0.0, |p| p.1)));
            pts.push((x, y));
        }
        let look = look(study, ov, Figure::ReachedTop.name(), i);
        let label = format!(
            "{} ({:.1}% by episode {m})",
            study.variants[i].name,
            100.0 * share.last().copied().unwrap_or(0.0)
        );
        draw_line(&mut chart, pts, COLORS[k % COLORS.len()], label, &look)?;
    }
    // Lower right: the lines rise from the left and end at the top.
    legend(&mut chart, SeriesLabelPosition::LowerRight)?;
    root.present().map_err(plot_err)
}

/// The y axis of a curve figure. Mountain Car keeps the axis its figures have always had ([-201,
/// top + 5], the top at most 0); another environment's axis spans its bands with a margin.
fn curve_y_range(study: &Study, curves: &[Vec<(f64, f64, f64, f64)>]) -> std::ops::Range<f64> {
    let (lo, hi) = curves
        .iter()
        .flatten()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.1), hi.max(p.3))
        });
    match study_env(study) {
        Some(EnvKind::MountainCar) | None if hi <= 0.0 || !hi.is_finite() => {
            -201.0..hi.clamp(-190.0, 0.0) + 5.0
        }
        _ if lo.is_finite() => {
            let pad = ((hi - lo) * 0.03).max(1.0);
            lo - pad..hi + pad
        }
        _ => -201.0..5.0,
    }
}

/// The plotted variants' indices and each one's curve of `(x, q25, median, q75)` points.
type Quartiles = Vec<(f64, f64, f64, f64)>;
fn plotted_curves(
    study: &Study,
    results: &[VariantRuns],
    curve: impl Fn(&VariantRuns) -> Quartiles,
) -> (Vec<usize>, Vec<Quartiles>) {
    let idx = plotted(study);
    let curves = idx.iter().map(|&i| curve(&results[i])).collect();
    (idx, curves)
}

fn draw_curves<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    study: &Study,
    results: &[VariantRuns],
    ov: &Overlaps,
    by_steps: bool,
) -> Result<(), Error> {
    root.fill(&WHITE).map_err(plot_err)?;
    let (idx, curves) = plotted_curves(study, results, |r| {
        if by_steps {
            curve_by_steps(r)
        } else {
            curve_quantiles(r)
        }
    });
    let x_max = curves
        .iter()
        .flat_map(|c| c.last().map(|p| p.0))
        .fold(1.0, f64::max);
    let y_range = curve_y_range(study, &curves);
    let mut chart = frame(
        &root,
        format!(
            "{}: learning curves, median and interquartile band over {} seeds",
            study.name, study.seeds
        ),
        0.0..x_max,
        y_range,
    )?;
    chart
        .configure_mesh()
        .x_desc(if by_steps {
            "environment steps"
        } else {
            "episode"
        })
        .y_desc(format!(
            "mean return of the {}-episode window",
            study.variants[idx[0]].cfg.window()
        ))
        .x_label_formatter(&|x| {
            if *x >= 10_000.0 {
                format!("{:.0}k", x / 1000.0)
            } else {
                format!("{x:.0}")
            }
        })
        .y_label_formatter(&|y| format!("{y:.0}"))
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 20))
        .draw()
        .map_err(plot_err)?;
    for (k, (&i, c)) in idx.iter().zip(&curves).enumerate() {
        let color = COLORS[k % COLORS.len()];
        draw_band(&mut chart, c, color)?;
        let figure = if by_steps {
            Figure::CurvesSteps
        } else {
            Figure::Curves
        }
        .name();
        let look = look(study, ov, figure, i);
        draw_line(
            &mut chart,
            c.iter().map(|p| (p.0, p.2)).collect(),
            color,
            study.variants[i].name.clone(),
            &look,
        )?;
    }
    legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
    root.present().map_err(plot_err)
}

// One piece: the figure in drawing order (the binned counts, axes, series, legend).
fn draw_a<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    study: &Study,
    results: &[VariantRuns],
) -> Result<(), Error> {
    root.fill(&WHITE).map_err(plot_err)?;
    let idx = plotted(study);
    let bin = 100.0;
    let m = episode_axis(study, results, &idx) as f64;
    let bins = (m / bin).ceil() as usize;
    let hist: Vec<(Vec<f64>, f64)> = idx
        .iter()
        .map(|&i| {
            let runs = &results[i].runs;
            let mut h = vec![0.0; bins];
            let mut never = 0.0;
            for r in runs {
                match value(r, "A") {
                    Some(a) => h[(((a - 1.0) / bin) as usize).min(bins - 1)] += 1.0,
                    None => never += 1.0,
                }
            }
            let n = runs.len().max(1) as f64;
            (h.into_iter().map(|x| x / n).collect(), never / n)
        })
        .collect();
    let y_max = hist
        .iter()
        .flat_map(|h| h.0.iter().copied())
        .fold(0.01, f64::max)
        * 1.15;
    let mut chart = frame(
        &root,
        format!(
            "{}: distribution of A (first successful window) over {} seeds",
            study.name, study.seeds
        ),
        0.0..m,
        0.0..y_max,
    )?;
    chart
        .configure_mesh()
        .x_desc("A: end episode of the first successful window (100-episode bins; dashed: the paper's single run)")
        .y_desc("share of runs")
        .x_label_formatter(&|x| format!("{x:.0}"))
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 20))
        .draw()
        .map_err(plot_err)?;
    for (k, (&i, (h, never))) in idx.iter().zip(&hist).enumerate() {
        let color = COLORS[k % COLORS.len()];
        // A step outline per variant, so overlapping distributions stay readable.
        let mut pts = vec![(0.0, 0.0)];
        for (b, &y) in h.iter().enumerate() {
            pts.push((b as f64 * bin, y));
            pts.push(((b + 1) as f64 * bin, y));
        }
        pts.push((m, 0.0));
        if let Some(p) = &study.variants[i].paper {
            let x = p.a.hi as f64;
            // Dashed vertical line: the paper's A for this variant.
            let dashes = (0..20).map(|d| {
                let (y0, y1) = (y_max * d as f64 / 20.0, y_max * (d as f64 + 0.5) / 20.0);
                PathElement::new(vec![(x, y0), (x, y1)], color.stroke_width(2))
            });
            chart.draw_series(dashes).map_err(plot_err)?;
        }
        chart
            .draw_series(LineSeries::new(pts, color.stroke_width(3)))
            .map_err(plot_err)?
            .label(format!(
                "{} (never: {:.1}%)",
                study.variants[i].name,
                100.0 * never
            ))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(4))
            });
    }
    legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    root.present().map_err(plot_err)
}

/// One figure of a study's report.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Figure {
    Curves,
    CurvesSteps,
    ReachedTop,
    ADistribution,
    /// A toy-text study's: `|Q - Q*|_inf` over episodes (docs#exact-values).
    ExactQDistance,
    /// A toy-text study's: the greedy policy's exact value over episodes.
    ExactPolicyValue,
}

/// The figures of a toy-text study beside [`FIGURES`], drawn when its runs have exact curves.
pub const EXACT_FIGURES: [Figure; 2] = [Figure::ExactQDistance, Figure::ExactPolicyValue];

/// Every figure, in the report's order (the one against environment steps last: the report's
/// note on reading the curves follows it).
pub const FIGURES: [Figure; 4] = [
    Figure::ReachedTop,
    Figure::Curves,
    Figure::ADistribution,
    Figure::CurvesSteps,
];

impl Figure {
    /// Its file name without the extension (`.png`, `.svg`).
    pub fn name(self) -> &'static str {
        match self {
            Figure::Curves => "curves",
            Figure::CurvesSteps => "curves_steps",
            Figure::ReachedTop => "reached_top",
            Figure::ADistribution => "a_distribution",
            Figure::ExactQDistance => "exact_q_distance",
            Figure::ExactPolicyValue => "exact_policy_value",
        }
    }

    /// Its alternative text in the report.
    pub fn alt(self) -> &'static str {
        match self {
            Figure::Curves => "learning curves",
            Figure::CurvesSteps => "learning curves against environment steps",
            Figure::ReachedTop => "share of runs that have had a first success",
            Figure::ADistribution => "distribution of A",
            Figure::ExactQDistance => "distance of Q to Q* over episodes",
            Figure::ExactPolicyValue => "exact value of the greedy policy over episodes",
        }
    }
}

fn draw<DB: DrawingBackend>(
    f: Figure,
    root: DrawingArea<DB, Shift>,
    study: &Study,
    results: &[VariantRuns],
    ov: &Overlaps,
) -> Result<(), Error> {
    match f {
        Figure::Curves => draw_curves(root, study, results, ov, false),
        Figure::CurvesSteps => draw_curves(root, study, results, ov, true),
        Figure::ReachedTop => draw_reached_top(root, study, results, ov),
        Figure::ADistribution => draw_a(root, study, results),
        Figure::ExactQDistance => draw_exact(root, study, results, false),
        Figure::ExactPolicyValue => draw_exact(root, study, results, true),
    }
}

fn png(f: Figure, study: &Study, results: &[VariantRuns], ov: &Overlaps) -> Result<Vec<u8>, Error> {
    let (w, h) = SIZE;
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    draw(
        f,
        BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area(),
        study,
        results,
        ov,
    )?;
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(plot_err)?;
        writer.write_image_data(&rgb).map_err(plot_err)?;
    }
    Ok(out)
}

fn svg(f: Figure, study: &Study, results: &[VariantRuns], ov: &Overlaps) -> Result<Vec<u8>, Error> {
    let mut s = String::new();
    draw(
        f,
        SVGBackend::with_string(&mut s, SIZE).into_drawing_area(),
        study,
        results,
        ov,
    )?;
    Ok(s.into_bytes())
}

/// Every figure as (file name, bytes), with the [`Overlaps`] they are drawn with (the report
/// lists them).
pub fn all(
    study: &Study,
    results: &[VariantRuns],
    ov: &Overlaps,
) -> Result<Vec<(String, Vec<u8>)>, Error> {
    register_font();
    let mut out = Vec::new();
    let exact = has_exact_curves(study, results);
    for f in FIGURES.iter().chain(EXACT_FIGURES.iter().filter(|_| exact)) {
        out.push((format!("{}.png", f.name()), png(*f, study, results, ov)?));
        out.push((format!("{}.svg", f.name()), svg(*f, study, results, ov)?));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::overlaps::at;

    #[test]
    fn a_line_is_read_between_its_points_and_not_beyond() {
        let line = [(0.0, -200.0), (10.0, -100.0), (20.0, -100.0)];
        assert_eq!(at(&line, 0.0), Some(-200.0));
        assert_eq!(at(&line, 5.0), Some(-150.0));
        assert_eq!(at(&line, 10.0), Some(-100.0));
        assert_eq!(at(&line, 15.0), Some(-100.0));
        assert_eq!(at(&line, -1.0), None);
        assert_eq!(at(&line, 20.5), None);
        assert_eq!(at(&[], 1.0), None);
    }
}
