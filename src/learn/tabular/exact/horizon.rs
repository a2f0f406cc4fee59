//! The task with its time limit (docs#exact-values): the best return within it, the optimum of the
//! task cut at `T` steps, Lemma 1 on a return sequence, and the readings of R* a study compares.

use super::{ExactResult, Solution, backup, dot, run_solution};
use crate::env::Environment;
use crate::env::discrete::{DiscreteTask, Outcome};
use crate::learn::tabular::max_of;
use serde::{Deserialize, Serialize};

/// The best return any episode of `task` can have from its start distribution within its time
/// limit of `max_steps` steps: the largest undiscounted return over policies and outcomes, by
/// backward induction over the steps left (`U_t(s) = max_a max_outcome r + U_{t-1}(s')`, `U_0 =
/// 0`, a terminating outcome adding nothing after it), maximised over the start states. Exact
/// whatever the rewards: a cycle that pays is paid for as often as the limit allows.
pub fn best_return<T: DiscreteTask + ?Sized>(task: &T, actions: usize, max_steps: u32) -> f64 {
    let n = task.states();
    let outs: Vec<Vec<Outcome>> = (0..n * actions)
        .map(|i| task.outcomes(i / actions, i % actions).as_slice().to_vec())
        .collect();
    let mut u = vec![0.0f64; n];
    for _ in 0..max_steps {
        let next: Vec<f64> = (0..n)
            .map(|s| {
                outs[s * actions..(s + 1) * actions]
                    .iter()
                    .flatten()
                    .filter(|o| o.prob > 0.0)
                    .map(|o| o.reward + if o.terminated { 0.0 } else { u[o.next] })
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .collect();
        if next == u {
            // A fixed point: every later step gives the same values.
            break;
        }
        u = next;
    }
    let start = task.start_distribution();
    (0..n)
        .filter(|&s| start[s] > 0.0)
        .map(|s| u[s])
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The optimum of the task cut at `horizon` steps (docs#exact-values): backward induction over
/// the steps left, `Q_t(s, a) = sum over outcomes of p * (r + gamma * V_{t-1}(s') * (1 -
/// terminated))`, `V_0 = 0`. Its optimal policy depends on the steps left; `q` is `Q_horizon`,
/// the first step's, and `v_start` its value over the start distribution.
#[derive(Clone, Debug, PartialEq)]
pub struct FiniteHorizon {
    pub horizon: u32,
    pub q: Vec<f64>,
    pub v: Vec<f64>,
    pub v_start: f64,
}

/// [`FiniteHorizon`] of `task` at `gamma` in [0, 1] (a finite horizon needs no discount).
pub fn finite_horizon<T: DiscreteTask + ?Sized>(
    task: &T,
    actions: usize,
    gamma: f64,
    horizon: u32,
) -> FiniteHorizon {
    let n = task.states();
    let mut q = vec![0.0; n * actions];
    let mut v = vec![0.0; n];
    for _ in 0..horizon {
        for s in 0..n {
            for a in 0..actions {
                q[s * actions + a] = backup(task.outcomes(s, a).as_slice(), gamma, &v);
            }
        }
        for (s, vs) in v.iter_mut().enumerate() {
            *vs = max_of(&q[s * actions..(s + 1) * actions]);
        }
    }
    let v_start = dot(&task.start_distribution(), &v);
    FiniteHorizon {
        horizon,
        q,
        v,
        v_start,
    }
}

/// Lemma 1 on one run of Algorithm 2 (docs#exact-values): the bound `T(x0) = V(x0)^(1-r) /
/// (k (1-r))` with `V = (R - R*)^2 / 2` of the first episode's return, in episodes after the
/// first, and whether a return reached `R*` (`R >= R*`, V = 0 for the bound's purpose) by then.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Lemma1 {
    pub r_star: f64,
    /// `T(x0)`, in episodes after the first.
    pub bound: f64,
    /// The first episode whose return was at least `R*`.
    pub reached: Option<u32>,
    /// `reached - 1 <= bound`.
    pub met: bool,
}

impl Lemma1 {
    pub fn of(returns: &[f64], r_star: f64, k: f64, r: f64) -> Lemma1 {
        let v0 = (returns[0] - r_star).powi(2) / 2.0;
        let bound = crate::finite_time::settling_bound(v0, r, k);
        let reached = returns
            .iter()
            .position(|&x| x >= r_star)
            .map(|i| i as u32 + 1);
        Lemma1 {
            r_star,
            bound,
            reached,
            met: reached.is_some_and(|e| (e - 1) as f64 <= bound),
        }
    }
}

/// The R* readings Lemma 1 is checked under (docs#exact-values), in column order: the best
/// return within the time limit ([`best_return`]), V*(s0) and Gymnasium's `reward_threshold` (absent for CliffWalking).
pub const READINGS: [&str; 3] = ["best", "vstar", "threshold"];

/// The values of [`READINGS`] for `env` at `sol`'s gamma.
pub fn readings<E: Environment>(env: &E, sol: &Solution) -> [Option<f64>; 3] {
    let task = env.as_discrete().expect("a toy-text task");
    [
        Some(best_return(task, E::N_ACTIONS, env.settings().max_steps)),
        Some(sol.v_start),
        E::SPEC.reward_threshold,
    ]
}

/// [`readings`] of `c`'s task at its gamma, from the shared solution; `None` where the task has
/// no exact solution ([`shared_solution`](super::shared_solution)). The one place a run's and a study's rows get them.
pub fn readings_of(c: &crate::learn::LearnerConfig) -> Option<[Option<f64>; 3]> {
    crate::with_env!(c.task.kind(), E => {
        let env: E = c.env_for(false);
        run_solution(c, &env).map(|sol| readings(&env, &sol))
    })
}

/// A run's row against the exact solution: [`ExactResult`], and for Algorithm 2 Lemma 1 under
/// each of [`READINGS`] (`None` where the reading is absent).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExactRow {
    pub result: ExactResult,
    pub lemma1: Option<[Option<Lemma1>; 3]>,
}

impl ExactRow {
    /// The row of a run with these episode returns, `ft` its Algorithm 2 settings.
    pub fn new(
        result: ExactResult,
        returns: &[f64],
        ft: Option<&crate::learn::FiniteTime>,
        readings: &[Option<f64>; 3],
    ) -> ExactRow {
        ExactRow {
            result,
            lemma1: ft.map(|ft| readings.map(|r| r.map(|r| Lemma1::of(returns, r, ft.k, ft.r)))),
        }
    }

    /// The column names of [`ExactRow::fields`] (docs#exact-values): the run's five against
    /// Q*, then with `lemma` Lemma 1's bound, reached episode and met flag per reading.
    pub fn header(lemma: bool) -> Vec<String> {
        let mut h: Vec<String> = [
            "first_optimal_episode",
            "stays_optimal",
            "optimal_at_end",
            "q_distance",
            "policy_value",
        ]
        .map(String::from)
        .to_vec();
        if lemma {
            for r in READINGS {
                h.extend([
                    format!("lemma1_bound_{r}"),
                    format!("lemma1_reached_{r}"),
                    format!("lemma1_met_{r}"),
                ]);
            }
        }
        h
    }

    /// A run's cells under [`ExactRow::header`], empty where a value is absent (no row, never
    /// optimal, not Algorithm 2, a reading the task lacks); flags are 0 or 1.
    pub fn fields(row: Option<&ExactRow>, lemma: bool) -> Vec<String> {
        let opt = |x: Option<String>| x.unwrap_or_default();
        let e = row.map(|r| r.result);
        let mut f = vec![
            opt(e.and_then(|e| e.first_optimal_episode.map(|x| x.to_string()))),
            opt(e.map(|e| (e.stays_optimal as u8).to_string())),
            opt(e.map(|e| (e.optimal_at_end as u8).to_string())),
            opt(e.map(|e| e.q_distance.to_string())),
            opt(e.map(|e| e.policy_value.to_string())),
        ];
        if lemma {
            for j in 0..READINGS.len() {
                let l = row.and_then(|r| r.lemma1).and_then(|l| l[j]);
                f.push(opt(l.map(|l| l.bound.to_string())));
                f.push(opt(l.and_then(|l| l.reached.map(|x| x.to_string()))));
                f.push(opt(l.map(|l| (l.met as u8).to_string())));
            }
        }
        f
    }
}
