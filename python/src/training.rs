//! `train` and `study`: learners and study files run from Python, their rows as numpy arrays.

use crate::model::PyModel;
use crate::{bar, value_error};
use ftql::engine::deep::DeepSummary;
use ftql::learn::EpisodeRecord;
use ftql::learn::deep::DeepConfig;
use ftql::learn::deep::model::Model;
use ftql::learn::options::{Learner, Options};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// A Python value as JSON, for the option names of study files (`alpha`, `r_star`, ...).
pub(crate) fn to_json(v: &Bound<'_, PyAny>) -> PyResult<serde_json::Value> {
    if v.is_none() {
        return Ok(serde_json::Value::Null);
    }
    if let Ok(b) = v.extract::<bool>() {
        return Ok(serde_json::Value::Bool(b));
    }
    if let Ok(i) = v.extract::<i64>() {
        return Ok(serde_json::Value::from(i));
    }
    if let Ok(f) = v.extract::<f64>() {
        return Ok(serde_json::Number::from_f64(f)
            .map(serde_json::Value::Number)
            .unwrap_or_else(|| serde_json::Value::String(f.to_string())));
    }
    if let Ok(s) = v.extract::<String>() {
        return Ok(serde_json::Value::String(s));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut m = serde_json::Map::new();
        for (k, x) in d.iter() {
            m.insert(k.extract::<String>()?, to_json(&x)?);
        }
        return Ok(serde_json::Value::Object(m));
    }
    if let Ok(l) = v.cast::<PyList>() {
        return l
            .iter()
            .map(|x| to_json(&x))
            .collect::<PyResult<Vec<_>>>()
            .map(serde_json::Value::Array);
    }
    Err(value_error(format!("unsupported option value {v}")))
}

/// The learner that `options` (the study-file names) describe, validated as the CLI validates it.
fn learner_from(options: &Bound<'_, PyDict>) -> PyResult<Learner> {
    let mut m = serde_json::Map::new();
    for (k, v) in options.iter() {
        let key: String = k.extract()?;
        let val = to_json(&v).map_err(|e| value_error(format!("option `{key}`: {e}")))?;
        // One key at a time, so an error names the option (serde would name the first only).
        let one: serde_json::Map<String, serde_json::Value> =
            std::iter::once((key.clone(), val.clone())).collect();
        if let Err(e) = serde_json::from_value::<Options>(serde_json::Value::Object(one)) {
            return Err(value_error(format!("option `{key}` = {val}: {e}")));
        }
        m.insert(key, val);
    }
    let o: Options = serde_json::from_value(serde_json::Value::Object(m)).map_err(value_error)?;
    o.to_learner()
        .map_err(|e| value_error(e.to_string().replace("--", "")))
}

/// Train one tabular learner per seed on the batch engine; returns a dict of numpy arrays: the
/// per-seed rows (the columns of `ftql run --seeds`) and `returns`, `(seeds, episodes)`.
#[pyfunction]
#[pyo3(signature = (seeds, options, threads=None, progress=false, models=true))]
pub(crate) fn train<'py>(
    py: Python<'py>,
    seeds: Vec<u64>,
    options: &Bound<'py, PyDict>,
    threads: Option<usize>,
    progress: bool,
    models: bool,
) -> PyResult<Bound<'py, PyDict>> {
    if seeds.is_empty() {
        return Err(value_error("seeds must not be empty"));
    }
    let learner = learner_from(options)?;
    let cfg = match learner {
        Learner::Tabular(c) => c,
        Learner::Deep(c) => return train_deep(py, &seeds, &c, threads, progress, models),
    };
    let plan = ftql::engine::parallel::Plan {
        threads,
        ..Default::default()
    };
    ftql::engine::parallel::check_plan(&cfg, &plan).map_err(value_error)?;
    // In slices of seeds, so Ctrl-C is seen between them and a bar can move.
    let slice = 64usize.max(seeds.len() / 100);
    let mut rows = Vec::with_capacity(seeds.len());
    let mut returns: Vec<Vec<f64>> = Vec::with_capacity(seeds.len());
    let mut tables: Vec<Vec<f64>> = Vec::new();
    let mut done = 0usize;
    let pb = bar(progress, seeds.len() as u64, "ftql.train learners");
    for part in seeds.chunks(slice) {
        let out = py
            .detach(|| {
                ftql::engine::parallel::run_seeds_map(&cfg, part, &plan, &|_, _| {}, &|o| {
                    (
                        ftql::engine::parallel::RunSummary::from_output(o),
                        o.returns(),
                        models.then(|| o.q.values().to_vec()),
                    )
                })
            })
            .map_err(value_error)?;
        for (r, ret, q) in out {
            rows.push(r);
            returns.push(ret);
            tables.extend(q);
        }
        done += part.len();
        pb.set_position(done as u64);
        if py.check_signals().is_err() {
            pb.abandon();
            return Err(PyKeyboardInterrupt::new_err(format!(
                "interrupted after {done} of {} learners",
                seeds.len()
            )));
        }
    }
    pb.finish();
    let d = PyDict::new(py);
    summary_columns(&d, &rows)?;
    d.set_item(
        "re_success",
        PyArray1::from_vec(
            py,
            rows.iter()
                .map(|r| r.re_success.map_or(f64::NAN, f64::from))
                .collect(),
        ),
    )?;
    let episodes = returns.first().map_or(0, Vec::len);
    let flat: Vec<f64> = returns.into_iter().flatten().collect();
    let arr = PyArray1::from_vec(py, flat).reshape([rows.len(), episodes])?;
    d.set_item("returns", arr)?;
    if models {
        d.set_item("q_tables", q_tables(py, tables, &cfg)?)?;
    }
    Ok(d)
}

/// Each learner's final table in the shape `--save-q` writes (the grid's counts, actions).
fn q_tables<'py>(
    py: Python<'py>,
    tables: Vec<Vec<f64>>,
    cfg: &ftql::learn::LearnerConfig,
) -> PyResult<Vec<Bound<'py, PyAny>>> {
    let shape: Vec<usize> = ftql::learn::qfile::shape(cfg.grid, cfg.n_actions())
        .into_iter()
        .map(|n| n as usize)
        .collect();
    tables
        .into_iter()
        .map(|q| Ok(PyArray1::from_vec(py, q).reshape(shape.clone())?.into_any()))
        .collect()
}

/// The per-seed columns every learner has (`ftql run --seeds --out`'s first columns; NaN = never).
fn summary_columns(
    d: &Bound<'_, PyDict>,
    rows: &[ftql::engine::parallel::RunSummary],
) -> PyResult<()> {
    let py = d.py();
    let col = |f: &dyn Fn(&ftql::engine::parallel::RunSummary) -> Option<f64>| -> Vec<f64> {
        rows.iter().map(|r| f(r).unwrap_or(f64::NAN)).collect()
    };
    d.set_item(
        "seed",
        PyArray1::from_vec(py, rows.iter().map(|r| r.seed).collect()),
    )?;
    d.set_item(
        "first_success_episode",
        PyArray1::from_vec(py, col(&|r| r.first_success_episode.map(f64::from))),
    )?;
    d.set_item(
        "a",
        PyArray1::from_vec(py, col(&|r| r.a.map(|a| a.hi as f64))),
    )?;
    d.set_item(
        "b",
        PyArray1::from_vec(py, col(&|r| r.b.map(|b| b.hi as f64))),
    )?;
    d.set_item(
        "c",
        PyArray1::from_vec(py, col(&|r| r.c.and_then(|c| c.fraction()))),
    )?;
    d.set_item(
        "steps_to_first_success",
        PyArray1::from_vec(py, col(&|r| r.steps_to_first_success.map(|v| v as f64))),
    )?;
    d.set_item(
        "total_steps",
        PyArray1::from_vec(py, rows.iter().map(|r| r.total_steps).collect()),
    )?;
    d.set_item(
        "ft_corrections",
        PyArray1::from_vec(py, rows.iter().map(|r| r.ft_corrections as u64).collect()),
    )?;
    Ok(())
}

/// Train one deep learner per seed (`ftql run --algo dqn ... --seeds`): the per-seed rows (the
/// columns of `ftql run --seeds --out`), the per-episode rows of every seed (long form) and each
/// seed's trained network (`models`, [`PyModel`]). Seeds run a slice of `threads` at a time, with
/// the GIL released, so Ctrl-C is seen between slices.
fn train_deep<'py>(
    py: Python<'py>,
    seeds: &[u64],
    cfg: &DeepConfig,
    threads: Option<usize>,
    progress: bool,
    keep_models: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let workers = threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let pb = bar(
        progress,
        cfg.total_steps * seeds.len() as u64,
        "ftql.train env steps",
    );
    let mut rows: Vec<DeepSummary> = Vec::with_capacity(seeds.len());
    let mut episodes: Vec<(u64, Vec<EpisodeRecord>)> = Vec::with_capacity(seeds.len());
    let mut models = Vec::with_capacity(seeds.len());
    for part in seeds.chunks(workers.max(1)) {
        let out = py
            .detach(|| {
                ftql::engine::deep::run_seeds_map(cfg, part, threads, &|n| pb.inc(n), &|o| {
                    (
                        DeepSummary::from_output(&o),
                        keep_models.then(|| Model::from_run(cfg, &o)),
                        o.episodes,
                    )
                })
            })
            .map_err(value_error)?;
        for (row, model, eps) in out {
            episodes.push((row.seed, eps));
            rows.push(row);
            models.extend(model);
        }
        if py.check_signals().is_err() {
            pb.abandon();
            return Err(PyKeyboardInterrupt::new_err(format!(
                "interrupted after {} of {} learners",
                rows.len(),
                seeds.len()
            )));
        }
    }
    pb.finish();
    let d = PyDict::new(py);
    deep_columns(&d, &rows, cfg)?;
    d.set_item("episode_rows", episode_rows(py, &episodes)?)?;
    if keep_models {
        let models: Vec<PyModel> = models.into_iter().map(PyModel::new).collect();
        d.set_item("models", models)?;
    }
    Ok(d)
}

/// A deep learner's summary columns, one entry per seed: those every learner has, then the deep
/// ones (gradient steps, greedy evaluation, the robustness suite's when it ran).
fn deep_columns(d: &Bound<'_, PyDict>, rows: &[DeepSummary], cfg: &DeepConfig) -> PyResult<()> {
    let py = d.py();
    let col = |f: &dyn Fn(&DeepSummary) -> Option<f64>| -> Vec<f64> {
        rows.iter().map(|r| f(r).unwrap_or(f64::NAN)).collect()
    };
    let common: Vec<ftql::engine::parallel::RunSummary> =
        rows.iter().map(DeepSummary::run_summary).collect();
    summary_columns(d, &common)?;
    d.set_item(
        "wall_ns_to_first_success",
        PyArray1::from_vec(py, col(&|r| r.wall_ns_to_first_success.map(|v| v as f64))),
    )?;
    for (name, f) in [
        (
            "episodes",
            (|r: &DeepSummary| r.episodes as u64) as fn(&DeepSummary) -> u64,
        ),
        ("gradient_steps", |r| r.gradient_steps),
        ("wall_ns", |r| r.wall_ns),
    ] {
        d.set_item(name, PyArray1::from_vec(py, rows.iter().map(f).collect()))?;
    }
    d.set_item(
        "eval_mean_return",
        PyArray1::from_vec(py, col(&|r| r.eval_mean_return)),
    )?;
    d.set_item(
        "eval_success_rate",
        PyArray1::from_vec(py, col(&|r| r.eval_success_rate)),
    )?;
    if rows.iter().any(|r| r.robust_success.is_some()) {
        for (k, c) in ftql::learn::robustness::suite(cfg.env).iter().enumerate() {
            d.set_item(
                c.column,
                PyArray1::from_vec(py, col(&|r| r.robust_success.map(|v| v[k]))),
            )?;
        }
    }
    Ok(())
}

/// Every episode of every seed, one row each (`seed`, `episode`, `return`, `steps`, `epsilon`,
/// `success`, `ft_fired`), as columns.
fn episode_rows<'py>(
    py: Python<'py>,
    episodes: &[(u64, Vec<EpisodeRecord>)],
) -> PyResult<Bound<'py, PyDict>> {
    let e = PyDict::new(py);
    let seed_col: Vec<u64> = episodes
        .iter()
        .flat_map(|(s, eps)| std::iter::repeat_n(*s, eps.len()))
        .collect();
    e.set_item("seed", PyArray1::from_vec(py, seed_col))?;
    fn column<T>(
        episodes: &[(u64, Vec<EpisodeRecord>)],
        f: impl Fn(&EpisodeRecord) -> T,
    ) -> Vec<T> {
        episodes
            .iter()
            .flat_map(|(_, eps)| eps.iter().map(&f))
            .collect()
    }
    macro_rules! columns {
        ($($name:literal => $field:ident),*) => {
            $(e.set_item($name, PyArray1::from_vec(py, column(episodes, |r| r.$field)))?;)*
        };
    }
    columns!("episode" => episode, "return" => ret, "steps" => steps, "epsilon" => epsilon,
        "success" => success, "ft_fired" => ft_fired);
    Ok(e)
}

/// Run a study file as `ftql study` does (every variant on the same seeds, the batch engine),
/// without writing files: returns the per-run rows (with a `variant` column) and the report's
/// tidy statistics as columns `variant, metric, statistic, value`.
#[pyfunction]
#[pyo3(signature = (path, seeds=None, threads=None, progress=false))]
pub(crate) fn study<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
    seeds: Option<u64>,
    threads: Option<usize>,
    progress: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let mut s = ftql::study::config::load(&path).map_err(value_error)?;
    if let Some(n) = seeds {
        if !(1..=100_000_000).contains(&n) {
            return Err(value_error(format!(
                "seeds must be in 1..=100000000, got {n}"
            )));
        }
        s.seeds = n;
    }
    let plan = ftql::engine::parallel::Plan {
        threads,
        ..Default::default()
    };
    s.validate(&plan).map_err(value_error)?;
    let seed_list = s.seed_list();
    let mut results = Vec::with_capacity(s.variants.len());
    let pb = bar(progress, s.variants.len() as u64, "ftql.study variants");
    for (k, v) in s.variants.iter().enumerate() {
        let r = py
            .detach(|| ftql::study::run_variant(&v.cfg, &seed_list, &plan, &|_, _| {}))
            .map_err(value_error)?;
        results.push(r);
        pb.set_position(k as u64 + 1);
        if py.check_signals().is_err() {
            pb.abandon();
            return Err(PyKeyboardInterrupt::new_err(format!(
                "interrupted after {} of {} variants",
                k + 1,
                s.variants.len()
            )));
        }
    }
    pb.finish();
    let stats = ftql::study::analysis::analyse(&s, &results);
    let d = PyDict::new(py);
    let mut variant = Vec::new();
    let mut seed = Vec::new();
    let mut first = Vec::new();
    let mut a_hi = Vec::new();
    let mut re = Vec::new();
    for (v, r) in s.variants.iter().zip(&results) {
        for run in &r.runs {
            variant.push(v.name.clone());
            seed.push(run.seed);
            first.push(run.first_success_episode.map_or(f64::NAN, f64::from));
            a_hi.push(run.a.map_or(f64::NAN, |a| a.hi as f64));
            re.push(run.re_success.map_or(f64::NAN, f64::from));
        }
    }
    d.set_item("variant", variant)?;
    d.set_item("seed", PyArray1::from_vec(py, seed))?;
    d.set_item("first_success_episode", PyArray1::from_vec(py, first))?;
    d.set_item("a", PyArray1::from_vec(py, a_hi))?;
    d.set_item("re_success", PyArray1::from_vec(py, re))?;
    let tidy = ftql::report::tidy_csv(&stats).map_err(value_error)?;
    let rows: Vec<csv::StringRecord> = csv::Reader::from_reader(tidy.as_slice())
        .records()
        .collect::<Result<_, _>>()
        .map_err(value_error)?;
    let t = PyDict::new(py);
    for (k, col) in ["variant", "metric", "statistic", "value"]
        .iter()
        .enumerate()
    {
        t.set_item(
            *col,
            rows.iter().map(|r| r[k].to_string()).collect::<Vec<_>>(),
        )?;
    }
    d.set_item("stats", t)?;
    Ok(d)
}
