//! The scalar reference runner: Algorithm 1 or 2 (SPEC §3–4), one learner, in the exact draw order of
//! SPEC §5: Q initialisation (if uniform), then per episode one draw for the start position, per step
//! one draw for the epsilon test and one more only when exploring; with SPEC §8's perturbations on,
//! their draws in §8's order (each only when its option is on).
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
use crate::env::{Action, MountainCar};
use crate::learn::{self, LearnerConfig, QTable, ftql::FtState, ql::td_update};
use crate::metrics::{AfterChange, WindowMetrics, is_success};
use crate::rng::Stream;
use std::time::Instant;

/// Train one learner with `seed`. The config must have been validated.
pub fn run(cfg: &LearnerConfig, seed: u64) -> RunOutput {
    // The noise draws are compiled in only when some noise is on (measured: the default path
    // lost a quarter of its speed with them checked at every step).
    if cfg.noisy() {
        run_with::<true>(cfg, seed)
    } else {
        run_with::<false>(cfg, seed)
    }
}

fn run_with<const NOISY: bool>(cfg: &LearnerConfig, seed: u64) -> RunOutput {
    debug_assert!(cfg.validate().is_ok());
    let start = Instant::now();
    let mut stream = Stream::new(seed);
    let mut env = MountainCar::new(cfg.env_params());
    let mut q = QTable::from_values(cfg.initial_q(|| stream.next_f64()));
    let mut ft_state = FtState::default();
    let mut epsilon = cfg.epsilon;
    let mut visited: Vec<(u32, u8)> = Vec::with_capacity(env.params().max_steps as usize);
    let mut records = Vec::with_capacity(cfg.episodes as usize);
    let mut total_steps = 0u64;
    let mut first: Option<(u64, u64)> = None;

    for episode in 1..=cfg.episodes {
        if cfg.shift.is_some_and(|sh| episode == sh.at + 1) {
            env.set_params(cfg.shifted_env_params());
        }
        let noise = env.params().noise;
        // SPEC §5/§8: the start draw, then the start observation's noise draws.
        let pos = env.params().start_position(stream.next_f64());
        env.reset_to(pos, 0.0);
        let mut s = cfg
            .grid
            .state_index(noise.observe(env.state(), || stream.next_f64()));
        let mut ret = 0.0;
        visited.clear();
        loop {
            let a = learn::epsilon_greedy(&q, s, epsilon, &mut stream);
            // SPEC §8 per step: action noise, the velocity disturbance, then observation noise.
            let (executed, dv) = if NOISY {
                let e = noise.executed(a, || stream.next_f64());
                (e, noise.disturbance(|| stream.next_f64()))
            } else {
                (a, None)
            };
            let action = Action::from_index(executed).expect("action in 0..3");
            let out = if NOISY {
                env.step_with(action, dv)
            } else {
                env.step(action)
            };
            let obs = if NOISY {
                noise.observe(env.state(), || stream.next_f64())
            } else {
                out.observation
            };
            let s2 = cfg.grid.state_index(obs);
            let new_q = td_update(
                q.get(s, a),
                out.reward,
                q.max(s2),
                out.terminated,
                cfg.alpha,
                cfg.gamma,
            );
            q.set(s, a, new_q);
            visited.push((s as u32, a as u8));
            ret += out.reward;
            s = s2;
            if out.terminated || out.truncated {
                break;
            }
        }
        let steps = env.steps();
        total_steps += steps as u64;
        let mut ft_fired = false;
        if let Some(ft) = &cfg.finite_time
            && let Some(c) = ft_state.end_episode(ft, ret, steps)
        {
            learn::ftql::apply(q.values_mut(), &c, &visited);
            ft_fired = true;
        }
        if first.is_none() && is_success(ret) {
            first = Some((total_steps, start.elapsed().as_nanos() as u64));
        }
        records.push(EpisodeRecord {
            episode,
            ret,
            steps,
            epsilon,
            ft_fired,
            r_ref: ft_state.r_ref,
        });
        epsilon = learn::next_epsilon(epsilon, cfg);
        if let Some(p) = cfg.perturb.filter(|p| p.at == episode) {
            p.apply(q.values_mut(), || stream.next_f64());
        }
    }
    let wall_ns = start.elapsed().as_nanos() as u64;
    let returns: Vec<f64> = records.iter().map(|r| r.ret).collect();
    RunOutput {
        seed,
        metrics: WindowMetrics::from_returns(&returns, cfg.window),
        after_change: cfg
            .change_at()
            .map(|at| AfterChange::from_returns(&returns, cfg.window, at)),
        episodes: records,
        steps_to_first_success: first.map(|f| f.0),
        wall_ns_to_first_success: first.map(|f| f.1),
        total_steps,
        wall_ns,
        group_lanes: 1,
        q,
    }
}
