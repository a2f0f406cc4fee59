//! `EnvCore`, what the single envs step: one task of the registry with its parameters, its
//! reset, step, reward and observation the library's scalar reference with the C library's
//! trigonometry (Gymnasium-exact), and a toy-text task's model (Gymnasium's `env.P`). The draws
//! stay Python's: the reset and step call Gymnasium's own `np_random.random` as often as the
//! library asks.

use crate::{space_items, task_arg, value_error};
use ftql::env::vector_gym::GymReset;
use ftql::env::{EnvKind, Environment, Vector};
use ftql::learn::Task;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// `$body` with `$e` the task's parameters as their concrete type `$E` (the registry's one
/// `match`).
macro_rules! with_task {
    ($task:expr, $e:ident: $E:ident => $body:expr) => {
        ftql::with_env!($task.kind(), $E => {
            let $e: $E = $task.get().expect("the task's own type");
            $body
        })
    };
}

/// Uniform draws from a Python callable (`np_random.random`), as the library's closures take
/// them; the first error is kept for the caller to raise.
struct Draws<'a, 'py> {
    f: &'a Bound<'py, PyAny>,
    err: Option<PyErr>,
}

impl Draws<'_, '_> {
    fn next(&mut self) -> f64 {
        match self.f.call0().and_then(|x| x.extract()) {
            Ok(u) => u,
            Err(e) => {
                self.err.get_or_insert(e);
                0.0
            }
        }
    }

    fn result<T>(self, v: T) -> PyResult<T> {
        self.err.map_or(Ok(v), Err)
    }
}

/// One task of the registry with its parameters, for the single envs.
#[pyclass(module = "ftql._core", frozen)]
pub(crate) struct EnvCore {
    task: Task,
}

#[pymethods]
impl EnvCore {
    /// `env` by name or Gymnasium id; `params` Gymnasium's keyword arguments by the library's
    /// names (`is_slippery`, `success_rate`, ..., Mountain Car's `goal_velocity`).
    #[new]
    #[pyo3(signature = (env, params=None))]
    fn new(env: &str, params: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        Ok(EnvCore {
            task: task_arg(env, params)?,
        })
    }

    /// The task from its stored form (`fields`, as JSON), for pickling.
    #[staticmethod]
    fn from_stored(text: &str) -> PyResult<Self> {
        let task: Task = serde_json::from_str(text).map_err(value_error)?;
        with_task!(task, e: E => e.validate().map_err(crate::param_error))?;
        Ok(EnvCore { task })
    }

    /// Pickled (and deep-copied, as a single env is) as its stored form.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let text = serde_json::to_string(&self.task).expect("a task serialises");
        Ok((py.get_type::<EnvCore>().getattr("from_stored")?, (text,)))
    }

    /// The registry's name of the task.
    #[getter]
    fn name(&self) -> &'static str {
        self.task.kind().name()
    }

    #[getter]
    fn n_actions(&self) -> usize {
        self.task.kind().n_actions()
    }

    /// Gymnasium's observation space with these parameters, in `env_info`'s keys.
    #[getter]
    fn observation_space<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        with_task!(self.task, e: E => space_items(&d, e.observation_space()))?;
        Ok(d)
    }

    /// The reset box `(low, high)`, one bound per drawn state component (empty where the task
    /// draws its start from its own distribution).
    #[getter]
    fn start_box(&self) -> (Vec<f64>, Vec<f64>) {
        with_task!(self.task, e: E => {
            let s = e.settings().start;
            (s.low().to_vec(), s.high().to_vec())
        })
    }

    /// The task's stored form (study.json's): every field by name, parameters and constants.
    #[getter]
    fn fields<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = serde_json::to_string(&self.task).expect("a task serialises");
        py.import("json")?.call_method1("loads", (text,))
    }

    /// The library's reset, each uniform it draws one call of `draw`; with `low` and `high`
    /// (Gymnasium's reset `options`) every component's box. Returns the state and its
    /// observation (before the float32 cast).
    #[pyo3(signature = (draw, low=None, high=None))]
    fn reset(
        &self,
        draw: &Bound<'_, PyAny>,
        low: Option<f64>,
        high: Option<f64>,
    ) -> PyResult<(Vec<f64>, Vec<f64>)> {
        let bounds = reset_bounds(low, high)?;
        let mut d = Draws { f: draw, err: None };
        let out = with_task!(self.task, e: E => {
            let e = match bounds {
                Some((l, h)) => e.with_reset_bounds(l, h),
                None => e,
            };
            let s = e.reset(|| d.next());
            (s.as_ref().to_vec(), e.observe(&s).as_ref().to_vec())
        });
        d.result(out)
    }

    /// One step from `state` (a state of this task, as `reset` or `step` returned it): the
    /// next state, whether it terminated, the step's reward (`Environment::reward`) and the
    /// observation before its float32 cast. `draw` gives the dynamics' uniform when the task
    /// draws one.
    fn step(
        &self,
        state: Vec<f64>,
        action: usize,
        draw: &Bound<'_, PyAny>,
    ) -> PyResult<(Vec<f64>, bool, f64, Vec<f64>)> {
        let mut d = Draws { f: draw, err: None };
        let out = with_task!(self.task, e: E => {
            let names = E::SPEC.state_names;
            if state.len() != names.len() || state.iter().any(|x| !x.is_finite()) {
                return Err(value_error(format!(
                    "the state of {} is {} finite numbers ({}), got {state:?}",
                    E::SPEC.gym_id,
                    names.len(),
                    names.join(", ")
                )));
            }
            check_action(action, E::N_ACTIONS)?;
            let mut s = <E as Environment>::State::splat(0.0);
            s.as_mut().copy_from_slice(&state);
            let u = e.dynamics_noisy().then(|| d.next());
            let next = e.step(&s, action, u);
            let t = e.terminated(&next);
            let r = e.reward(&next, t, e.rewards());
            (next.as_ref().to_vec(), t, r, e.observe(&next).as_ref().to_vec())
        });
        d.result(out)
    }

    /// A toy-text task's states, the hidden part included (Taxi's fickle passenger).
    #[getter]
    fn n_states(&self) -> PyResult<usize> {
        self.model(|t| Ok(t.states()))
    }

    /// A toy-text task's observations (Gymnasium's `observation_space.n`): a state's
    /// observation is its index modulo them.
    #[getter]
    fn n_observations(&self) -> PyResult<usize> {
        self.model(|t| Ok(t.observations()))
    }

    /// Gymnasium's `env.P[s][a]`: `(prob, next, reward, terminated)` per outcome.
    fn outcomes(&self, s: usize, action: usize) -> PyResult<Vec<(f64, usize, f64, bool)>> {
        self.model(|t| {
            Ok(checked_outcomes(t, s, action, self.n_actions())?
                .as_slice()
                .iter()
                .map(|o| (o.prob, o.next, o.reward, o.terminated))
                .collect())
        })
    }

    /// The start state `categorical_sample(initial_state_distrib, np_random)` picks with `u`.
    fn start(&self, u: f64) -> PyResult<usize> {
        self.model(|t| Ok(t.start(u)))
    }

    /// The outcome of `action` in state `s` that `categorical_sample` picks with `u`:
    /// `(next, reward, terminated, prob)`.
    fn sample(&self, s: usize, action: usize, u: f64) -> PyResult<(usize, f64, bool, f64)> {
        self.model(|t| {
            let o = checked_outcomes(t, s, action, self.n_actions())?.sample(u);
            Ok((o.next, o.reward, o.terminated, o.prob))
        })
    }
}

impl EnvCore {
    /// `f` of the task's model; a `ValueError` for a task without one.
    fn model<R>(
        &self,
        f: impl FnOnce(&dyn ftql::env::model::DiscreteTask) -> PyResult<R>,
    ) -> PyResult<R> {
        with_task!(self.task, e: E => match e.as_discrete() {
            Some(t) => f(t),
            None => Err(value_error(format!(
                "{} has no known model: the toy-text tasks are {}",
                E::SPEC.gym_id,
                EnvKind::discrete_names()
            ))),
        })
    }
}

/// Gymnasium's reset `options` bounds: both or neither, finite with `low <= high`.
pub(crate) fn reset_bounds(low: Option<f64>, high: Option<f64>) -> PyResult<Option<(f64, f64)>> {
    match (low, high) {
        (None, None) => Ok(None),
        (Some(l), Some(h)) if l.is_finite() && h.is_finite() && l <= h => Ok(Some((l, h))),
        (l, h) => Err(value_error(format!(
            "reset bounds must be finite with low <= high, got low={l:?} high={h:?}"
        ))),
    }
}

fn check_action(action: usize, n: usize) -> PyResult<()> {
    if action >= n {
        return Err(value_error(format!(
            "{action} is not a valid action: allowed are 0..={}",
            n - 1
        )));
    }
    Ok(())
}

/// `env.P[s][action]`, the error naming the ranges when either is outside them.
fn checked_outcomes(
    t: &dyn ftql::env::model::DiscreteTask,
    s: usize,
    action: usize,
    n_actions: usize,
) -> PyResult<ftql::env::model::Outcomes> {
    if s >= t.states() || action >= n_actions {
        return Err(value_error(format!(
            "state {s} or action {action} out of range: states 0..={}, actions 0..={}",
            t.states() - 1,
            n_actions - 1
        )));
    }
    Ok(t.outcomes(s, action))
}
