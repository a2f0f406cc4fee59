//! The vector envs' one core: any task of the registry as `gymnasium.vector.SyncVectorEnv` gives
//! it, the library's [`VectorEnvs`] behind its type-erased [`AnyVectorEnvs`].

use crate::single::reset_bounds;
use crate::{seed_arg, task_arg, value_error};
use ftql::env::vector_gym::{AnyVectorEnvs, Autoreset, Mode, StepOut, VectorEnvs};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A vector env's actions: one per sub-env, each in `0..n_actions` (`ValueError` naming the first
/// that is not).
fn checked_actions<'a>(
    actions: &'a PyReadonlyArray1<'_, i64>,
    n: usize,
    n_actions: i64,
) -> PyResult<&'a [i64]> {
    let a = actions.as_slice().map_err(value_error)?;
    if a.len() != n {
        return Err(value_error(format!(
            "actions has {} entries, the env has num_envs = {n}",
            a.len()
        )));
    }
    if let Some(i) = a.iter().position(|&x| !(0..n_actions).contains(&x)) {
        return Err(value_error(format!(
            "actions[{i}] = {} is not a valid action: allowed are 0..={}",
            a[i],
            n_actions - 1
        )));
    }
    Ok(a)
}

/// What a step returns, numpy arrays the step writes into: fresh, or the env's own with
/// `copy=False` (Gymnasium's vector-env option), overwritten by every step so that nothing is
/// allocated or first-touched per call.
struct Arrays {
    obs: Py<PyArray2<f32>>,
    rewards: Py<PyArray1<f64>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
    /// Which sub-envs' observation is a reset's.
    reset: Py<PyArray1<bool>>,
    /// SameStep only: the observation before the reset, and whether the sub-env ended.
    final_obs: Option<Py<PyArray2<f32>>>,
    ended: Option<Py<PyArray1<bool>>>,
    /// A `Discrete` observation only: `obs` and `final_obs` cast to int64 state indices,
    /// Gymnasium's batch dtype.
    index: Option<Py<PyArray1<i64>>>,
    final_index: Option<Py<PyArray1<i64>>>,
}

impl Arrays {
    /// The arrays a step of `n` sub-envs with `d` observation components returns; only those
    /// the mode returns are allocated (an allocation is a good part of a small env's step).
    fn new(py: Python<'_>, n: usize, d: usize, same_step: bool, discrete: bool) -> Arrays {
        // SAFETY: the step writes every entry of these before they reach Python (zeroing them
        // first cost ~10% at 65536 sub-envs, measured on Mountain Car); the final rows are only
        // written for the sub-envs that ended, so they start at zero.
        let (obs, rewards, terminated, truncated, reset) = unsafe {
            (
                PyArray2::<f32>::new(py, [n, d], false),
                PyArray1::<f64>::new(py, n, false),
                PyArray1::<bool>::new(py, n, false),
                PyArray1::<bool>::new(py, n, false),
                PyArray1::<bool>::new(py, n, false),
            )
        };
        let both = same_step && discrete;
        Arrays {
            obs: obs.unbind(),
            rewards: rewards.unbind(),
            terminated: terminated.unbind(),
            truncated: truncated.unbind(),
            reset: reset.unbind(),
            final_obs: same_step.then(|| PyArray2::<f32>::zeros(py, [n, d], false).unbind()),
            ended: same_step.then(|| PyArray1::<bool>::zeros(py, n, false).unbind()),
            // SAFETY: as above, `cast_indices` writes every entry.
            index: discrete.then(|| unsafe { PyArray1::<i64>::new(py, n, false) }.unbind()),
            final_index: both.then(|| PyArray1::<i64>::zeros(py, n, false).unbind()),
        }
    }

    fn clone_ref(&self, py: Python<'_>) -> Arrays {
        Arrays {
            obs: self.obs.clone_ref(py),
            rewards: self.rewards.clone_ref(py),
            terminated: self.terminated.clone_ref(py),
            truncated: self.truncated.clone_ref(py),
            reset: self.reset.clone_ref(py),
            final_obs: self.final_obs.as_ref().map(|a| a.clone_ref(py)),
            ended: self.ended.as_ref().map(|a| a.clone_ref(py)),
            index: self.index.as_ref().map(|a| a.clone_ref(py)),
            final_index: self.final_index.as_ref().map(|a| a.clone_ref(py)),
        }
    }
}

/// Observations carried as f32 (state indices are exact below 2^24) into int64 `out`.
fn cast_indices(obs: &Bound<'_, PyArray2<f32>>, out: &Bound<'_, PyArray1<i64>>) {
    let o = obs.readonly();
    let mut w = out.readwrite();
    for (y, &x) in w
        .as_slice_mut()
        .expect("contiguous")
        .iter_mut()
        .zip(o.as_slice().expect("contiguous"))
    {
        *y = x as i64;
    }
}

/// Observations as a step returns them: cast into `index`, int64 state indices, for a
/// `Discrete` task; as they are otherwise.
fn returned<'py>(
    obs: &Bound<'py, PyArray2<f32>>,
    index: Option<&Py<PyArray1<i64>>>,
) -> Bound<'py, PyAny> {
    match index {
        Some(index) => {
            let index = index.bind(obs.py());
            cast_indices(obs, index);
            index.clone().into_any()
        }
        None => obs.clone().into_any(),
    }
}

/// `num_envs` sub-envs of any task of the registry with Gymnasium 1.x's vector semantics (see
/// `ftql.CartPoleVectorEnv`): sub-env `i` seeded with `seed + i`, `TimeLimit`, both autoreset
/// modes, exact or on SIMD lanes.
#[pyclass(module = "ftql._core")]
pub(crate) struct VectorCore {
    envs: Box<dyn AnyVectorEnvs>,
    n_actions: i64,
    /// The task observes a state index (`Discrete`): observations come back as int64.
    discrete: bool,
    same_step: bool,
    own: Option<Arrays>,
}

impl VectorCore {
    /// The library's step of every sub-env into `arrays`, with the GIL released.
    fn step_into(&mut self, py: Python<'_>, actions: &[i64], arrays: &Arrays) {
        let (obs, rew) = (arrays.obs.bind(py), arrays.rewards.bind(py));
        let (term, trunc) = (arrays.terminated.bind(py), arrays.truncated.bind(py));
        let (mut o, mut r) = (obs.readwrite(), rew.readwrite());
        let (mut t, mut u) = (term.readwrite(), trunc.readwrite());
        let reset = arrays.reset.bind(py);
        let mut z = reset.readwrite();
        let mut f = arrays.final_obs.as_ref().map(|x| x.bind(py).readwrite());
        let mut e = arrays.ended.as_ref().map(|x| x.bind(py).readwrite());
        let out = StepOut {
            obs: o.as_slice_mut().expect("contiguous"),
            rewards: r.as_slice_mut().expect("contiguous"),
            terminated: t.as_slice_mut().expect("contiguous"),
            truncated: u.as_slice_mut().expect("contiguous"),
            // NextStep: empty, the library keeps its own.
            final_obs: f
                .as_mut()
                .map_or(&mut [][..], |x| x.as_slice_mut().expect("contiguous")),
            ended: e
                .as_mut()
                .map_or(&mut [][..], |x| x.as_slice_mut().expect("contiguous")),
        };
        let z = z.as_slice_mut().expect("contiguous");
        let envs = &mut self.envs;
        py.detach(|| envs.step(actions, out, z));
    }
}

#[pymethods]
impl VectorCore {
    /// `env` with `params` as `EnvCore` takes them; `max_episode_steps` `None` for no time
    /// limit (CliffWalking's registration).
    #[new]
    #[pyo3(signature = (env, params, num_envs, fast, same_step, max_episode_steps))]
    fn new(
        env: &str,
        params: Option<&Bound<'_, PyDict>>,
        num_envs: usize,
        fast: bool,
        same_step: bool,
        max_episode_steps: Option<u32>,
    ) -> PyResult<Self> {
        if num_envs == 0 || num_envs > 100_000_000 {
            return Err(value_error(format!(
                "num_envs must be in 1..=100000000, got {num_envs}"
            )));
        }
        if max_episode_steps == Some(0) {
            return Err(value_error(
                "max_episode_steps must be at least 1 (None: no time limit), got 0",
            ));
        }
        let limit = max_episode_steps.unwrap_or(u32::MAX);
        let mode = if fast { Mode::Fast } else { Mode::Exact };
        let autoreset = if same_step {
            Autoreset::SameStep
        } else {
            Autoreset::NextStep
        };
        let task = task_arg(env, params)?;
        let envs: Box<dyn AnyVectorEnvs> = ftql::with_env!(task.kind(), E => {
            let e: E = task.get().expect("the task's own type");
            Box::new(VectorEnvs::new(e, num_envs, mode, autoreset, limit))
        });
        Ok(VectorCore {
            envs,
            n_actions: task.kind().n_actions() as i64,
            discrete: task.kind().is_discrete(),
            same_step,
            own: None,
        })
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.envs.num_envs()
    }

    /// Every sub-env's state, `(num_envs, state components)` float64 (the toy-text tasks'
    /// `[state, reward, prob, terminated]`).
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        PyArray1::from_vec(py, self.envs.states()).reshape([self.num_envs(), self.envs.state_dim()])
    }

    /// SameStep: the state each sub-env ended in at its last end, as `states`.
    fn final_states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        PyArray1::from_vec(py, self.envs.final_states())
            .reshape([self.num_envs(), self.envs.state_dim()])
    }

    /// Reset every sub-env (sub-env `i` seeded with `seed + i`; `low` and `high` the reset box of
    /// every component, Gymnasium's `options`): the observations, `(num_envs, obs_dim)` float32
    /// or `(num_envs,)` int64 state indices.
    #[pyo3(signature = (seed=None, low=None, high=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
        low: Option<f64>,
        high: Option<f64>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let seed = seed_arg(seed)?;
        let bounds = reset_bounds(low, high)?;
        let (n, d) = (self.num_envs(), self.envs.obs_dim());
        let obs = PyArray2::<f32>::zeros(py, [n, d], false);
        self.envs.reset(
            seed,
            bounds,
            obs.readwrite().as_slice_mut().expect("contiguous"),
        );
        if !self.discrete {
            return Ok(obs.into_any());
        }
        let index = PyArray1::<i64>::zeros(py, n, false);
        cast_indices(&obs, &index);
        Ok(index.into_any())
    }

    /// One step: `(obs, rewards, terminated, truncated, reset, final_obs, ended)`; `reset` marks
    /// the sub-envs whose observation is a reset's, and the last two are `None` in next-step
    /// mode. `actions` is int64 of shape `(num_envs,)`. With `copy=False` the arrays are the
    /// env's own, overwritten by the next step.
    #[allow(clippy::type_complexity)]
    #[pyo3(signature = (actions, copy=true))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray1<'py, i64>,
        copy: bool,
    ) -> PyResult<(
        Bound<'py, PyAny>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Option<Bound<'py, PyAny>>,
        Option<Bound<'py, PyArray1<bool>>>,
    )> {
        let (n, d) = (self.num_envs(), self.envs.obs_dim());
        let a = checked_actions(&actions, n, self.n_actions)?;
        let (same_step, discrete) = (self.same_step, self.discrete);
        let arrays = if copy {
            Arrays::new(py, n, d, same_step, discrete)
        } else {
            self.own
                .get_or_insert_with(|| Arrays::new(py, n, d, same_step, discrete))
                .clone_ref(py)
        };
        self.step_into(py, a, &arrays);
        let obs = arrays.obs.bind(py);
        let (rew, term) = (arrays.rewards.bind(py), arrays.terminated.bind(py));
        let (trunc, reset) = (arrays.truncated.bind(py), arrays.reset.bind(py));
        let fin_obs = arrays.final_obs.as_ref().map(|x| x.bind(py));
        let ended = arrays.ended.as_ref().map(|x| x.bind(py));
        let obs_out = returned(obs, arrays.index.as_ref());
        let fin_out = fin_obs.map(|f| returned(f, arrays.final_index.as_ref()));
        Ok((
            obs_out,
            rew.clone(),
            term.clone(),
            trunc.clone(),
            reset.clone(),
            fin_out,
            ended.cloned(),
        ))
    }
}
