//! The scalar reference runner: Algorithm 1 or 2 (docs#algorithm-1–4), one learner on any environment, in
//! docs#random-streams's exact draw order: Q initialisation (if uniform), then per episode the reset's
//! draws (one per state component, docs#cartpole-and-acrobot; Mountain Car's one), per step one draw for the epsilon test
//! and one more only when exploring; with docs#perturbations's perturbations on, their draws in docs#perturbations's order
//! (each only when its option is on): action noise, dynamics noise, observation noise per
//! dimension in observation order.
//!
//! ```
//! use ftql::engine::scalar::run;
//! use ftql::learn::LearnerConfig;
//! let cfg = LearnerConfig { episodes: 50, ..LearnerConfig::default() };
//! let a = run(&cfg, 1);
//! let b = run(&cfg, 1);
//! assert_eq!(a.returns(), b.returns());
//! assert_eq!(a.episodes.len(), 50);
//! ```

use super::{EpisodeRecord, RunOutput};
use crate::env::{executed_action, observe_noisy};
use crate::learn::tabular::exact;
use crate::learn::{self, LearnerConfig, QTable, TabularEnv, ftql::FtState, ql::td_update};
use crate::metrics::{AfterChange, WindowMetrics};
use crate::rng::Stream;
use std::time::Instant;

/// Train one learner with `seed`. The config must have been validated.
pub fn run(cfg: &LearnerConfig, seed: u64) -> RunOutput {
    crate::with_env!(cfg.task.kind(), E => run_env::<E>(cfg, seed))
}

/// [`run`] on environment `E` (the config's task must be `E`).
pub fn run_env<E: TabularEnv>(cfg: &LearnerConfig, seed: u64) -> RunOutput {
    // The noise draws are compiled in only when some noise is on (measured: the default path
    // lost a quarter of its speed with them checked at every step).
    if cfg.noisy() {
        run_with::<E, true>(cfg, seed)
    } else {
        run_with::<E, false>(cfg, seed)
    }
}

// One piece, longer than a screen: this is the reference every other engine is tested against,
// and it reads top to bottom in the order the stream is drawn (reset, action, step, update, episode
// end), which a split into helpers passing a dozen locals would hide.
fn run_with<E: TabularEnv, const NOISY: bool>(cfg: &LearnerConfig, seed: u64) -> RunOutput {
    debug_assert!(cfg.validate().is_ok());
    let start = Instant::now();
    let mut stream = Stream::new(seed);
    let mut env: E = cfg.env_for(false);
    let env0 = env;
    let grid = cfg.discretiser::<E>();
    let mut q = QTable::with_actions(cfg.initial_q(|| stream.next_f64()), E::N_ACTIONS);
    let mut ft_state = FtState::default();
    let mut epsilon = cfg.epsilon;
    let mut visited: Vec<(u32, u8)> = Vec::with_capacity(env.settings().max_steps as usize);
    let mut records = Vec::with_capacity(cfg.episodes as usize);
    let mut total_steps = 0u64;
    let mut first: Option<(u64, u64)> = None;
    let rewards = env.rewards();
    // docs#exact-values: the toy-text tasks' runs are followed against Q* of the unshifted task.
    let exact = exact::run_solution(cfg, &env);
    let mut tracker = exact::Tracker::every(cfg.episodes);

    for episode in 1..=cfg.episodes {
        if cfg.shift.is_some_and(|sh| episode == sh.at + 1) {
            env = cfg.env_for(true);
        }
        let max_steps = env.settings().max_steps;
        // docs#random-streams and docs#perturbations: the reset draws, then the start observation's noise draws.
        let mut state = env.reset(&mut || stream.next_f64());
        let obs = if NOISY {
            observe_noisy(&env, &state, || stream.next_f64())
        } else {
            env.observe(&state)
        };
        let mut s = grid.index(obs.as_ref());
        let mut ret = 0.0;
        let mut steps = 0u32;
        let mut terminated;
        visited.clear();
        loop {
            let a = learn::epsilon_greedy(&q, s, epsilon, &mut stream);
            // docs#perturbations per step: action noise, the dynamics noise, then observation noise.
            let (act, dyn_u) = if NOISY {
                let e = executed_action(&env, a, || stream.next_f64());
                (e, env.dynamics_noisy().then(|| stream.next_f64()))
            } else {
                (a, None)
            };
            state = env.step(&state, act, dyn_u);
            steps += 1;
            terminated = env.terminated(&state);
            // docs#mountain-car: a step that terminates is never also reported as truncated.
            let truncated = !terminated && steps >= max_steps;
            let reward = env.reward(&state, terminated, rewards);
            let obs = if NOISY {
                observe_noisy(&env, &state, || stream.next_f64())
            } else {
                env.observe(&state)
            };
            let s2 = grid.index(obs.as_ref());
            let new_q = td_update(
                q.get(s, a),
                reward,
                q.max(s2),
                terminated,
                cfg.alpha,
                cfg.gamma,
            );
            q.set(s, a, new_q);
            visited.push((s as u32, a as u8));
            ret += reward;
            s = s2;
            if terminated || truncated {
                break;
            }
        }
        total_steps += steps as u64;
        let mut ft_fired = false;
        if let Some(ft) = &cfg.finite_time
            && let Some(c) = ft_state.end_episode(ft, ret, steps)
        {
            learn::ftql::apply(q.values_mut(), E::N_ACTIONS, &c, &visited);
            ft_fired = true;
        }
        if let (Some(sol), Some(task)) = (&exact, env0.as_discrete()) {
            let states = visited.iter().map(|&(s, _)| s as usize);
            tracker.end_episode(sol, task, q.values(), episode, states);
        }
        let success = env.success(ret, terminated, steps);
        if first.is_none() && success {
            first = Some((total_steps, start.elapsed().as_nanos() as u64));
        }
        records.push(EpisodeRecord {
            episode,
            ret,
            steps,
            epsilon,
            ft_fired,
            r_ref: ft_state.r_ref,
            success,
        });
        epsilon = learn::next_epsilon(epsilon, cfg);
        if let Some(p) = cfg.perturb.filter(|p| p.at == episode) {
            p.apply(q.values_mut(), || stream.next_f64());
            tracker.invalidate();
        }
    }
    let wall_ns = start.elapsed().as_nanos() as u64;
    let successes: Vec<bool> = records.iter().map(|r| r.success).collect();
    RunOutput {
        seed,
        metrics: WindowMetrics::from_successes(&successes, cfg.window),
        after_change: cfg
            .change_at()
            .map(|at| AfterChange::from_successes(&successes, cfg.window, at)),
        episodes: records,
        steps_to_first_success: first.map(|f| f.0),
        wall_ns_to_first_success: first.map(|f| f.1),
        total_steps,
        wall_ns,
        group_lanes: 1,
        exact: exact
            .as_ref()
            .zip(env0.as_discrete())
            .map(|(sol, task)| tracker.finish(sol, task, q.values())),
        exact_curve: tracker.into_points(),
        q,
    }
}
