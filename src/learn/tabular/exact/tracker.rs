//! The exact columns of a learner's run (docs#exact-values): the solution shared by every run
//! of a task and discount, and the tracker of the greedy policy's distance to the optimum, episode
//! by episode.

use super::{Solution, check, greedy, value_iteration};
use crate::env::Environment;
use crate::env::discrete::DiscreteTask;
use crate::error::ConfigError;
use crate::learn::tabular::argmax;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

/// What a run records against Q* (docs#exact-values).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExactResult {
    /// The first episode at whose end the greedy policy was optimal (`None`: never).
    pub first_optimal_episode: Option<u32>,
    /// Whether it stayed optimal at the end of every later episode.
    pub stays_optimal: bool,
    /// Whether the final greedy policy is optimal.
    pub optimal_at_end: bool,
    /// `|Q - Q*|_inf` of the final table over the reachable states.
    pub q_distance: f64,
    /// The final greedy policy's exact value over the start distribution (V*(s0) when optimal).
    pub policy_value: f64,
}

/// Points of a run's exact curves over its episode budget ([`Tracker::every`]).
pub const CURVE_POINTS: u32 = 50;

/// One point of a run's exact curves (docs#exact-values): at the end of `episode`, `|Q - Q*|_inf`
/// over the reachable states and the greedy policy's exact value from the start distribution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExactPoint {
    pub episode: u32,
    pub q_distance: f64,
    pub policy_value: f64,
}

/// Follows a run's table episode by episode against a [`Solution`]: the engines call
/// [`Tracker::end_episode`] after each episode's update (and Algorithm 2's correction), before a
/// damage, with the same table in both engines.
///
/// Incremental, and exact: an episode changes Q only at the pairs it visited (its updates and
/// Algorithm 2's correction), so the greedy action can change only at the states it visited;
/// the walk of [`Solution::is_optimal`] depends only on the greedy actions of the states it looked
/// at, so when none of those changed the answer is the last one. A damage changes every row:
/// [`Tracker::invalidate`] then makes the next check start afresh.
#[derive(Clone, Debug, Default)]
pub struct Tracker {
    first: Option<u32>,
    broke_after_first: bool,
    pub(super) last: bool,
    /// The greedy action per state (empty: to be computed from the whole table).
    pi: Vec<usize>,
    /// The states the last walk looked at.
    looked: Vec<bool>,
    /// Episodes between two curve points (0: no curve).
    every: u32,
    points: Vec<ExactPoint>,
    /// Whether the greedy policy changed since the last point (its value is then evaluated
    /// afresh; otherwise it is the last point's, exactly).
    pi_changed: bool,
    /// Per state, the [`end_episode`](Self::end_episode) call that last recomputed its greedy
    /// action: an episode lists a state once per visit, and a long episode's repeats (thousands
    /// of steps over 48 states on CliffWalkingSlippery) would otherwise redo the same argmax.
    checked: Vec<u32>,
    calls: u32,
}

impl Tracker {
    /// A tracker that also records the exact curves: a point at the end of every episode
    /// `k * every`, with `every = ceil(episodes / CURVE_POINTS)`.
    pub fn every(episodes: u32) -> Tracker {
        Tracker {
            every: episodes.div_ceil(CURVE_POINTS).max(1),
            pi_changed: true,
            ..Tracker::default()
        }
    }

    /// The curve points recorded so far, in episode order.
    pub fn points(&self) -> &[ExactPoint] {
        &self.points
    }

    /// The run's curve points (none when it was never followed: no [`Solution`]).
    pub fn into_points(self) -> Vec<ExactPoint> {
        self.points
    }

    /// After the episode that ended with table `q` and visited the states `visited`.
    pub fn end_episode<T: DiscreteTask + ?Sized>(
        &mut self,
        sol: &Solution,
        task: &T,
        q: &[f64],
        episode: u32,
        visited: impl Iterator<Item = usize>,
    ) {
        let na = sol.actions;
        let ok = if self.pi.is_empty() {
            self.pi = greedy(q, na);
            self.looked = vec![false; sol.states];
            self.checked = vec![0; sol.states];
            self.calls = 0;
            self.pi_changed = true;
            sol.walk(task, &self.pi, &mut self.looked)
        } else {
            // Stamps from 1; 0 marks a state never checked (the counter would wrap only after
            // 2^32 episodes, beyond any budget).
            self.calls += 1;
            let mut changed = false;
            for s in visited {
                if self.checked[s] == self.calls {
                    continue;
                }
                self.checked[s] = self.calls;
                let a = argmax(&q[s * na..(s + 1) * na]);
                if a != self.pi[s] {
                    self.pi[s] = a;
                    self.pi_changed = true;
                    changed |= self.looked[s];
                }
            }
            if changed {
                sol.walk(task, &self.pi, &mut self.looked)
            } else {
                self.last
            }
        };
        if ok && self.first.is_none() {
            self.first = Some(episode);
        }
        if !ok && self.first.is_some() {
            self.broke_after_first = true;
        }
        self.last = ok;
        if self.every > 0 && episode.is_multiple_of(self.every) {
            let policy_value = match self.points.last() {
                Some(p) if !self.pi_changed => p.policy_value,
                _ => sol.policy_value(task, &self.pi),
            };
            self.points.push(ExactPoint {
                episode,
                q_distance: sol.sup_distance(q),
                policy_value,
            });
            self.pi_changed = false;
        }
    }

    /// The whole table changed (a damage): the next check recomputes every greedy action.
    pub fn invalidate(&mut self) {
        self.pi.clear();
    }

    /// The run's result from its final table.
    pub fn finish<T: DiscreteTask + ?Sized>(
        &self,
        sol: &Solution,
        task: &T,
        q: &[f64],
    ) -> ExactResult {
        let pi = greedy(q, sol.actions);
        ExactResult {
            first_optimal_episode: self.first,
            stays_optimal: self.first.is_some() && !self.broke_after_first,
            optimal_at_end: self.last,
            q_distance: sol.sup_distance(q),
            policy_value: sol.policy_value(task, &pi),
        }
    }
}

/// The tolerance of the solutions the runs are measured against.
pub const RUN_TOL: f64 = 1e-10;

/// Q* of `env` at `gamma` to [`RUN_TOL`], computed once per process, task and gamma (the runs of
/// a study share it); `None` for a task without a finite model or with a hidden part of its state
/// (Taxi's fickle passenger), at gamma 1 (value iteration's bound needs gamma < 1), or where value
/// iteration cannot reach the tolerance (which [`check_config`] reports before a run).
pub fn shared_solution<E: Environment>(env: &E, gamma: f64) -> Option<Arc<Solution>> {
    solution_for(env, gamma).ok().flatten()
}

/// [`shared_solution`], with the reason when value iteration stops short of [`RUN_TOL`].
pub fn solution_for<E: Environment>(
    env: &E,
    gamma: f64,
) -> Result<Option<Arc<Solution>>, crate::Error> {
    static CACHE: OnceLock<Mutex<HashMap<String, Arc<Solution>>>> = OnceLock::new();
    let Some(task) = env.as_discrete() else {
        return Ok(None);
    };
    if task.observations() < task.states() {
        // A hidden part of the state (Taxi's fickle passenger): Q* of the states is not a table
        // over the observations the learner keeps (docs#exact-values).
        return Ok(None);
    }
    let actions = E::N_ACTIONS;
    if check(gamma, RUN_TOL).is_err() {
        return Ok(None);
    }
    let key = format!(
        "{}|{}",
        crate::env::discrete::task_key(env),
        gamma.to_bits()
    );
    let cache = CACHE.get_or_init(Default::default);
    if let Some(s) = cache.lock().expect("not poisoned").get(&key) {
        return Ok(Some(s.clone()));
    }
    let sol = Arc::new(value_iteration(task, actions, gamma, RUN_TOL)?);
    cache.lock().expect("not poisoned").insert(key, sol.clone());
    Ok(Some(sol))
}

/// Why the runs of `c` get no columns against Q* although their task has a model: an option
/// that changes the task Q* is computed for (docs#exact-values). `None`: they get them.
pub fn refusal(c: &crate::learn::LearnerConfig) -> Option<String> {
    let noise = crate::with_env!(c.task.kind(), E => {
        let env: E = c.env_for(false);
        env.as_discrete().map(|_| env.settings().action_noise)
    })?;
    if noise != 0.0 {
        return Some(format!(
            "--action-noise {noise} changes the task's dynamics, and Q* is the noise-free task's"
        ));
    }
    if c.shift.is_some() {
        return Some(
            "a shift changes the task during the run, and Q* is the unshifted task's".into(),
        );
    }
    None
}

/// Q* for the runs of `c` on `env` (its unshifted task): [`shared_solution`], or `None` when
/// [`refusal`] gives a reason.
pub fn run_solution<E: Environment>(
    c: &crate::learn::LearnerConfig,
    env: &E,
) -> Option<Arc<Solution>> {
    if refusal(c).is_some() {
        return None;
    }
    shared_solution(env, c.gamma)
}

/// A config whose task has a model but whose Q* value iteration cannot compute to [`RUN_TOL`]
/// (the sweep cap, or the rounding of doubles at the values' size): an error before any run,
/// rather than runs whose exact columns are missing or wrong.
pub fn check_config(c: &crate::learn::LearnerConfig) -> Result<(), ConfigError> {
    if refusal(c).is_some() {
        return Ok(());
    }
    let r = crate::with_env!(c.task.kind(), E => {
        let env: E = c.env_for(false);
        solution_for(&env, c.gamma).map(|_| ())
    });
    r.map_err(|e| ConfigError::Invalid {
        name: "gamma",
        value: c.gamma.to_string(),
        reason: format!("the runs' columns against Q* need it to {RUN_TOL:e}, and {e}"),
    })
}
