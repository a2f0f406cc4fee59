//! `ftql._core`: the thin PyO3 layer under the `ftql` Python package. The Python side
//! (`ftql/`) holds the Gymnasium classes and builds them, their registrations and spaces from
//! the registry this layer reports ([`env_names`], [`env_info`]); this layer moves numpy arrays
//! in and out of the library ([`ftql::env`], [`ftql::env::vector_gym`], [`ftql::learn::options`],
//! [`ftql::engine`]), reaches a task's type only through the registry (`EnvKind`, `with_env!`),
//! and releases the GIL while the library works.

mod model;
mod single;
mod toy;
mod training;
mod vector;

use ftql::env::params::Given;
use ftql::env::{EnvKind, Environment, Space, TaskParams};
use ftql::learn::Task;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict};

/// A progress bar on stderr when asked (hidden otherwise), as the CLI draws its own.
fn bar(show: bool, len: u64, what: &str) -> indicatif::ProgressBar {
    if !show {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::new(len);
    b.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{what} [{{elapsed_precise}}] {{bar:40}} {{pos}}/{{len}} (ETA {{eta}})"
        ))
        .expect("a valid template"),
    );
    b
}

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A seed as numpy's `SeedSequence` takes it: a non-negative integer below 2**128.
fn seed_arg(seed: Option<&Bound<'_, PyAny>>) -> PyResult<Option<u128>> {
    match seed {
        None => Ok(None),
        Some(s) if s.is_none() => Ok(None),
        Some(s) => {
            let v: i128 = s.extract().map_err(|_| {
                value_error(format!(
                    "seed must be a non-negative int below 2**128, got {s}"
                ))
            })?;
            if v < 0 {
                return Err(value_error(format!("seed must be non-negative, got {v}")));
            }
            Ok(Some(v as u128))
        }
    }
}

/// Task `env` (a name or Gymnasium id of the registry) with `params`, Gymnasium's keyword
/// arguments by the library's names, checked, with the C library's trigonometry (the vector
/// envs set their own). A key is a parameter ([`TaskParams::PARAMS`]: a number, a switch as a
/// bool) or another number of the task's stored form (Mountain Car's `goal_velocity`); the
/// `ValueError` names an unknown key or a value out of range.
fn task_arg(env: &str, params: Option<&Bound<'_, PyDict>>) -> PyResult<Task> {
    let kind: EnvKind = env.parse().map_err(value_error)?;
    ftql::with_env!(kind, E => task_with::<E>(params))
}

/// [`task_arg`] of the task `E`.
fn task_with<E: Environment>(params: Option<&Bound<'_, PyDict>>) -> PyResult<Task> {
    let mut e = E::default();
    let mut fields = serde_json::Map::new();
    for (k, v) in params.into_iter().flat_map(|d| d.iter()) {
        let k: String = k.extract()?;
        let given = match v.cast::<PyBool>() {
            Ok(b) => Given::Switch(b.is_true()),
            Err(_) => Given::Number(v.extract().map_err(|_| {
                value_error(format!(
                    "invalid value {v} for {k}: give a number, or True or False"
                ))
            })?),
        };
        match (E::PARAMS.iter().find(|p| p.name == k), given) {
            (Some(p), _) => {
                let x = p
                    .take(given)
                    .map_err(|m| value_error(format!("invalid value for {k}: {m}")))?;
                assert!(e.set_param(&k, x), "a value the parameter takes");
            }
            (None, Given::Number(x)) => {
                let x = serde_json::Number::from_f64(x).ok_or_else(|| {
                    value_error(format!("invalid value {x} for {k}: a finite number"))
                })?;
                fields.insert(k, x.into());
            }
            (None, Given::Switch(_)) => return Err(unknown_param::<E>(&k)),
        }
    }
    if !fields.is_empty() {
        e = with_fields(e, fields)?;
    }
    e.validate().map_err(param_error)?;
    Ok(Task::from_env(ftql::env::with_trig(
        e,
        ftql::env::CosKind::Libm,
    )))
}

/// `e` with `fields` set: numbers of its stored form (study.json's) that are not parameters.
fn with_fields<E: Environment>(
    e: E,
    fields: serde_json::Map<String, serde_json::Value>,
) -> PyResult<E> {
    let mut v = serde_json::to_value(Task::from_env(e)).expect("a task serialises");
    let stored = v.as_object_mut().expect("a task is a map");
    for (k, x) in fields {
        match stored.get(&k) {
            Some(serde_json::Value::Number(n)) if n.is_f64() => stored.insert(k, x),
            _ => return Err(unknown_param::<E>(&k)),
        };
    }
    let t: Task = serde_json::from_value(v).map_err(value_error)?;
    Ok(t.get().expect("the same task"))
}

fn unknown_param<E: Environment>(k: &str) -> PyErr {
    let names: Vec<&str> = E::PARAMS.iter().map(|p| p.name).collect();
    value_error(format!(
        "{} takes no parameter {k}: its parameters are {}",
        E::SPEC.gym_id,
        names.join(", ")
    ))
}

/// A task parameter's error in Python's words: the keyword argument (`success_rate`) where the
/// library names the command line's flag (`--success-rate`).
fn param_error(e: ftql::error::ConfigError) -> PyErr {
    use ftql::error::ConfigError as C;
    let kwarg = |name: &str| name.replace('-', "_");
    match e {
        C::Param {
            name,
            value,
            allowed,
        } => value_error(format!(
            "invalid value {value} for {}: allowed range is {allowed}",
            kwarg(&name)
        )),
        C::OutOfRange {
            name,
            value,
            allowed,
        } => value_error(format!(
            "invalid value {value} for {}: allowed range is {allowed}",
            kwarg(name)
        )),
        C::Invalid {
            name,
            value,
            reason,
        } => value_error(format!(
            "invalid value '{value}' for {}: {reason}",
            kwarg(name)
        )),
        e => value_error(e),
    }
}

/// `space` into `d` as `env_info` reports it: `observation_kind` `"box"` with
/// `observation_low` and `observation_high` (float64 lists of the float32 box), or `"discrete"`
/// with `observation_n`.
fn space_items<O: ftql::env::Vector<f64>>(d: &Bound<'_, PyDict>, space: Space<O>) -> PyResult<()> {
    match space {
        Space::Box { low, high } => {
            d.set_item("observation_kind", "box")?;
            d.set_item("observation_low", low.as_ref().to_vec())?;
            d.set_item("observation_high", high.as_ref().to_vec())
        }
        Space::Discrete(n) => {
            d.set_item("observation_kind", "discrete")?;
            d.set_item("observation_n", n)
        }
    }
}

/// The CPU features this build was compiled for (beyond the x86-64 baseline), in the order of
/// ftql's check (src/cpu.c).
#[pyfunction]
fn cpu_features() -> Vec<&'static str> {
    ftql::cpu::features()
        .into_iter()
        .filter(|f| f.1)
        .map(|f| f.0)
        .collect()
}

/// The registry's environment names (`ftql envs`), in its order: what the package registers.
#[pyfunction]
fn env_names() -> Vec<&'static str> {
    ftql::env::EnvKind::ALL.iter().map(|k| k.name()).collect()
}

/// What the library declares of environment `env` (a name of [`env_names`]), so that Python's
/// registrations, spaces and constants are the library's: its Gymnasium id and
/// `reward_threshold`, its time limit (`max_steps`, and `max_episode_steps`, Gymnasium's
/// registration: `None` where the limit is the engines' cap, [`ftql::env::MAX_STEPS`], as for
/// CliffWalking), its actions, its observation space ([`space_items`]), whether it is a toy-text
/// task, its state and observation names, its reset box (`start_low`, `start_high`: empty where
/// the task draws its start itself), and the defaults of its parameters.
#[pyfunction]
fn env_info<'py>(py: Python<'py>, env: &str) -> PyResult<Bound<'py, PyDict>> {
    let kind: EnvKind = env.parse().map_err(value_error)?;
    let d = PyDict::new(py);
    d.set_item("name", kind.name())?;
    d.set_item("gym_id", kind.gym_id())?;
    d.set_item("reward_threshold", kind.reward_threshold())?;
    d.set_item("toy_text", kind.is_discrete())?;
    d.set_item("n_actions", kind.n_actions())?;
    let params = PyDict::new(py);
    ftql::with_env!(kind, E => {
        let e = E::default();
        space_items(&d, e.observation_space())?;
        for p in E::PARAMS {
            let v = e.param(p.name).expect("a declared parameter");
            match p.kind {
                ftql::env::ParamKind::Switch => params.set_item(p.name, v == 1.0)?,
                ftql::env::ParamKind::Number => params.set_item(p.name, v)?,
            }
        }
        let s = e.settings();
        d.set_item("max_steps", s.max_steps)?;
        d.set_item(
            "max_episode_steps",
            (s.max_steps != ftql::env::MAX_STEPS).then_some(s.max_steps),
        )?;
        d.set_item("start_low", s.start.low())?;
        d.set_item("start_high", s.start.high())?;
        d.set_item("state_names", E::SPEC.state_names)?;
        d.set_item("obs_names", E::SPEC.obs_names)?;
    });
    d.set_item("params", params)?;
    Ok(d)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // The package's ctypes check (ftql/__init__.py) has run; this one keeps an ImportError, not
    // a crash, for a CPU whose gap the init code happens to survive up to here.
    let missing = ftql::cpu::missing();
    if !missing.is_empty() {
        return Err(pyo3::exceptions::PyImportError::new_err(format!(
            "ftql._core: this CPU lacks {}{}",
            missing.join(", "),
            ftql::cpu::advice()
        )));
    }
    m.add_class::<single::EnvCore>()?;
    m.add_class::<vector::VectorCore>()?;
    m.add_class::<model::PyModel>()?;
    m.add_function(wrap_pyfunction!(env_names, m)?)?;
    m.add_function(wrap_pyfunction!(env_info, m)?)?;
    m.add_function(wrap_pyfunction!(toy::taxi_action_mask, m)?)?;
    m.add_function(wrap_pyfunction!(toy::taxi_encode, m)?)?;
    m.add_function(wrap_pyfunction!(toy::taxi_decode, m)?)?;
    m.add_function(wrap_pyfunction!(toy::taxi_locs, m)?)?;
    m.add_function(wrap_pyfunction!(model::load_model, m)?)?;
    m.add_function(wrap_pyfunction!(cpu_features, m)?)?;
    m.add_function(wrap_pyfunction!(training::train, m)?)?;
    m.add_function(wrap_pyfunction!(training::study, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

/// The start-up CPU check for `ctypes` (python/ftql/__init__.py calls it before it imports this
/// module): the names of the features this CPU lacks into `buf`, and how many. A tail call into
/// ftql's baseline C (src/cpu.c), so that it runs on any x86-64 CPU.
///
/// # Safety
/// `buf` must point to `len` writable bytes.
#[cfg(target_arch = "x86_64")]
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ftql_py_cpu_missing(buf: *mut std::ffi::c_char, len: usize) -> usize {
    // SAFETY: the caller's buffer, as documented.
    unsafe { ftql::cpu::missing_names_c(buf, len) }
}

/// The advice after the missing features (which build to use instead), for `ctypes`.
#[cfg(target_arch = "x86_64")]
#[unsafe(no_mangle)]
pub extern "C" fn ftql_py_cpu_advice() -> *const std::ffi::c_char {
    // SAFETY: baseline C returning a static string.
    unsafe { ftql::cpu::advice_c() }
}
