//! Greedy evaluation of a trained policy, in its task and under docs#perturbations's and docs#parameters's
//! perturbations without retraining: the robustness columns of the paper's Table 2, measured.
//!
//! [`greedy`] (Mountain Car) and [`greedy_env`] (any environment) run `episodes` episodes of a
//! policy (a function of the observation) from start states of an evaluation stream, with the
//! draws in the training engines' order (the reset, the start observation's noise; per step the
//! action noise, the dynamics noise, the observation's noise), and report the mean return and the
//! success rate (docs#success's rule: Mountain Car and Acrobot reach the goal within the time limit,
//! CartPole balances to it). [`suite`] is the fixed set of four perturbations every learner of an
//! environment is evaluated under, declared in the environment's folder
//! ([`crate::learn::profile::Profile::PERTURBATIONS`]; `ftql envs` prints
//! them). Mountain Car's ([`SUITE`]) are the middle levels of the uncertainty study
//! (`studies/uncertainty.toml`); the other tasks' are the same kinds of change in their own
//! parameters, so that a row of Table 2 reads alike on every task: the same action noise, an
//! actuator made weaker or noisier (-20% force, or Acrobot's own torque noise), heavier physics
//! (+12% gravity, or Acrobot's lower link 20% heavier: Gymnasium fixes its gravity inside the
//! dynamics), and start states from twice Gymnasium's range (states the learner rarely trained
//! from).
//!
//! Every condition starts from the same state of the evaluation stream, so the start states of
//! its episodes are the plain evaluation's as long as no noise draw comes between them.
//!
//! ```
//! use ftql::env::Params;
//! use ftql::learn::robustness::greedy;
//! use ftql::rng::Stream;
//! // "Always push right" never reaches the goal from the valley floor within 200 steps.
//! let e = greedy(&Params::default(), 5, &mut Stream::new(1), &mut |_| 2);
//! assert_eq!((e.success_rate, e.mean_return), (0.0, -200.0));
//! ```

use crate::env::{CosKind, EnvKind, Environment, Params, executed_action, observe_noisy};
use crate::learn::profile::Profile;
use crate::learn::{LearnerConfig, QTable, TabularEnv, Task};
use crate::rng::Stream;
use serde::{Deserialize, Serialize};

/// A greedy evaluation's result: its episodes, mean return and success rate, and with the
/// robustness suite the success rate under each of [`SUITE`]'s perturbations.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalResult {
    pub episodes: u32,
    pub mean_return: f64,
    pub success_rate: f64,
    /// Success rates under [`SUITE`]'s perturbations, in its order.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust_success: Option<[f64; 4]>,
}

/// One perturbation of the evaluation suite; each environment declares its own
/// ([`Profile::PERTURBATIONS`]).
pub use super::profile::Perturbation as Condition;

/// Mountain Car's perturbations, in column order.
pub const SUITE: [Condition; 4] = <crate::env::Params as Profile>::PERTURBATIONS;

/// The perturbations every learner of `env` is evaluated under, in column order.
pub fn suite(env: EnvKind) -> &'static [Condition; 4] {
    env.perturbations()
}

/// The summary line's list of success rates under `env`'s suite (`r` in its order).
pub fn describe(env: EnvKind, r: &[f64; 4]) -> String {
    let parts: Vec<String> = suite(env)
        .iter()
        .zip(r)
        .map(|(c, x)| format!("{} {:.1}%", c.label, 100.0 * x))
        .collect();
    parts.join(", ")
}

/// `base` with condition `c` applied.
pub fn perturbed<E: Environment>(base: &E, c: &Condition) -> E {
    let changes: crate::learn::perturb::EnvChanges =
        c.changes.parse().expect("the suite's changes parse");
    changes
        .apply(*base)
        .expect("the suite's changes are the task's")
}

/// `episodes` greedy episodes of `policy` in Mountain Car `env`, its observation cast to f32 as
/// the agent sees it; an episode succeeds when the car reaches the goal within the time limit
/// (docs#success).
pub fn greedy(
    env: &Params,
    episodes: u32,
    stream: &mut Stream,
    policy: &mut dyn FnMut([f32; 2]) -> usize,
) -> EvalResult {
    let mut policy = |obs: &[f64]| policy([obs[0] as f32, obs[1] as f32]);
    run_greedy(env, episodes, stream, &mut policy, |_, terminated, _| {
        terminated
    })
}

/// The plain evaluation in Mountain Car `base`, then (with `robustness`) the success rate under
/// each of [`SUITE`]'s conditions, every one from a copy of `stream` as it was at the start.
pub fn evaluate(
    base: &Params,
    episodes: u32,
    robustness: bool,
    stream: &mut Stream,
    policy: &mut dyn FnMut([f32; 2]) -> usize,
) -> EvalResult {
    let start = stream.clone();
    let mut e = greedy(base, episodes, stream, policy);
    if robustness {
        e.robust_success = Some(std::array::from_fn(|k| {
            let env = perturbed(base, &SUITE[k]);
            greedy(&env, episodes, &mut start.clone(), policy).success_rate
        }));
    }
    e
}

/// `episodes` greedy episodes of `policy` (a function of the observation before its f32 cast) in
/// `env`, any environment, with the training engines' draws from `stream`; success by docs#success's rule.
pub fn greedy_env<E: Profile>(
    env: &E,
    episodes: u32,
    stream: &mut Stream,
    policy: &mut dyn FnMut(&[f64]) -> usize,
) -> EvalResult {
    run_greedy(env, episodes, stream, policy, |ret, terminated, steps| {
        env.success(ret, terminated, steps)
    })
}

/// The episodes of [`greedy_env`], an episode's success decided by `success(return, terminated,
/// steps)`.
fn run_greedy<E: Profile>(
    env: &E,
    episodes: u32,
    stream: &mut Stream,
    policy: &mut dyn FnMut(&[f64]) -> usize,
    success: impl Fn(f64, bool, u32) -> bool,
) -> EvalResult {
    let (mut total, mut successes) = (0.0f64, 0u32);
    for _ in 0..episodes {
        let e = episode(env, stream, policy, &mut |_| {});
        successes += success(e.ret, e.terminated, e.steps) as u32;
        total += e.ret;
    }
    let n = episodes.max(1) as f64;
    EvalResult {
        episodes,
        mean_return: total / n,
        success_rate: successes as f64 / n,
        robust_success: None,
    }
}

/// One greedy episode's end: its return, whether it terminated (or hit the time limit), its steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Episode {
    pub ret: f64,
    pub terminated: bool,
    pub steps: u32,
}

/// One greedy episode of [`greedy_env`] with `seen` called on every state, the start's first:
/// the episode's draws from `stream` are the evaluation's.
pub fn episode<E: Environment>(
    env: &E,
    stream: &mut Stream,
    policy: &mut dyn FnMut(&[f64]) -> usize,
    seen: &mut dyn FnMut(&E::State),
) -> Episode {
    let rewards = env.rewards();
    let max_steps = env.settings().max_steps;
    let mut state = env.reset(|| stream.next_f64());
    seen(&state);
    let mut obs = observe_noisy(env, &state, || stream.next_f64());
    let (mut steps, mut ret) = (0u32, 0.0f64);
    loop {
        let a = executed_action(env, policy(obs.as_ref()), || stream.next_f64());
        let dyn_u = env.dynamics_noisy().then(|| stream.next_f64());
        state = env.step(&state, a, dyn_u);
        seen(&state);
        steps += 1;
        let terminated = env.terminated(&state);
        ret += env.reward(&state, terminated, rewards);
        if terminated || steps >= max_steps {
            return Episode {
                ret,
                terminated,
                steps,
            };
        }
        obs = observe_noisy(env, &state, || stream.next_f64());
    }
}

/// [`evaluate`] on CartPole or Acrobot: the plain evaluation in `task`, then (with `robustness`)
/// the success rate under each condition of [`suite`], every one from a copy of `stream` as it
/// was at the start.
pub fn evaluate_task<E: TabularEnv>(
    task: &Task,
    cos: CosKind,
    episodes: u32,
    robustness: bool,
    stream: &mut Stream,
    policy: &mut dyn FnMut(&[f64]) -> usize,
) -> EvalResult {
    let start = stream.clone();
    let mut e = greedy_env(&task.env::<E>(cos), episodes, stream, policy);
    if robustness {
        let conditions = suite(task.kind());
        e.robust_success = Some(std::array::from_fn(|k| {
            let changes = conditions[k]
                .changes
                .parse()
                .expect("the suite's changes parse");
            let t = task
                .changed(&changes)
                .expect("the suite's changes are valid");
            greedy_env(&t.env::<E>(cos), episodes, &mut start.clone(), policy).success_rate
        }));
    }
    e
}

/// The evaluation of a tabular learner's final table `q` (greedy, ties to the lowest action), in
/// the environment it trained in (before any shift), from docs#deep-random-streams's evaluation stream
/// (the fifth split of the seed), so a tabular and a deep learner with the same seed start their
/// plain evaluation episodes from the same states.
pub fn evaluate_table(cfg: &LearnerConfig, q: &QTable, seed: u64) -> EvalResult {
    let [.., mut stream] = Stream::split::<5>(seed);
    if !cfg.task.is_mountaincar() {
        return crate::with_env!(cfg.task.kind(), E => {
            let grid = cfg.discretiser::<E>();
            evaluate_task::<E>(
                &cfg.task,
                cfg.cos,
                cfg.eval_episodes,
                cfg.robustness,
                &mut stream,
                &mut |obs| q.argmax(grid.index(obs)),
            )
        });
    }
    evaluate(
        &cfg.task.env::<Params>(cfg.cos),
        cfg.eval_episodes,
        cfg.robustness,
        &mut stream,
        &mut |obs| q.argmax(cfg.grid.state_index(obs)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_suite_changes_one_thing_each() {
        let base = Params::default();
        let e: Vec<Params> = SUITE.iter().map(|c| perturbed(&base, c)).collect();
        assert_eq!(e[0].action_noise, 0.1);
        assert_eq!(e[1].velocity_noise, 0.001);
        assert_eq!(e[2].force, 0.0008);
        assert_eq!(e[3].gravity, 0.0028);
        for (k, s) in e.iter().enumerate() {
            let changed = [
                s.action_noise != base.action_noise,
                s.velocity_noise != base.velocity_noise,
                s.force != base.force,
                s.gravity != base.gravity,
            ];
            assert_eq!(changed.iter().filter(|&&c| c).count(), 1, "{k}");
            assert!(changed[k]);
        }
    }

    /// A hand policy that swings (push with the velocity's sign) reaches the top; action noise
    /// and a weaker engine cost it, which the evaluation sees.
    #[test]
    fn a_swinging_policy_and_its_perturbations() {
        let mut swing = |o: [f32; 2]| if o[1] >= 0.0 { 2 } else { 0 };
        let base = Params::default();
        let e = evaluate(&base, 50, true, &mut Stream::new(3), &mut swing);
        assert_eq!(e.success_rate, 1.0);
        assert!(e.mean_return > -130.0, "{e:?}");
        let r = e.robust_success.unwrap();
        assert!(r.iter().all(|&x| (0.0..=1.0).contains(&x)));
        // The plain evaluation again from the same stream gives the same numbers.
        let again = greedy(&base, 50, &mut Stream::new(3), &mut swing);
        assert_eq!(again.mean_return, e.mean_return);
        // With a much weaker engine the swing needs more time: the mean return falls.
        let weak = Params {
            force: 0.0006,
            ..base
        };
        let w = greedy(&weak, 50, &mut Stream::new(3), &mut swing);
        assert!(w.mean_return < e.mean_return, "{w:?} vs {e:?}");
    }
}
