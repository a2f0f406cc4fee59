//! Greedy evaluation at the end of training (SPEC-DEEP D7, SPEC-ENVS E4): `eval_episodes` episodes
//! with epsilon 0 (mean weights for noisy nets), each from a start state of the evaluation stream,
//! up to the time limit. Reports the mean return and the success rate: on Mountain Car the share of
//! episodes that terminate (reach the goal), with `robustness` also the success rate under each
//! perturbation of [`crate::learn::robustness::SUITE`], without retraining; on the other tasks the
//! share of successful episodes by E2's rule.

use super::DeepConfig;
use super::observe::{DeepEnv, ObsScaler, input, scale_obs};
use super::trainer::Trainer;
use crate::env::EnvKind;
use crate::learn::perturb::EnvSettings;
use crate::learn::robustness;
use crate::rng::Stream;

pub use crate::learn::robustness::EvalResult;

/// Greedy episodes of the trainer's mean network (C51: the largest mean of the distributions).
pub fn greedy(cfg: &DeepConfig, tr: &mut Trainer, stream: &mut Stream) -> EvalResult {
    if cfg.env != EnvKind::MountainCar {
        return crate::with_env!(cfg.env, E => greedy_on::<E>(cfg, tr, stream));
    }
    robustness::evaluate(
        &EnvSettings::default(),
        cfg.goal_reward,
        cfg.cos,
        cfg.eval_episodes,
        cfg.robustness,
        stream,
        &mut |obs| tr.act(&scale_obs(obs, cfg.obs_scale), None),
    )
}

/// [`greedy`] on another environment: each episode's reset from the stream, the greedy action of
/// the scaled observation, success by the environment's rule.
fn greedy_on<E: DeepEnv>(cfg: &DeepConfig, tr: &mut Trainer, stream: &mut Stream) -> EvalResult {
    let env = E::from_deep(cfg);
    let scaler = ObsScaler::new(&env, cfg.obs_scale);
    let (step_reward, goal_reward) = env.rewards();
    let (mut total, mut successes) = (0.0f64, 0u32);
    for _ in 0..cfg.eval_episodes {
        let mut state = env.reset(|| stream.next_f64());
        let (mut steps, mut ret) = (0u32, 0.0f64);
        loop {
            let a = tr.act(&input(&env, &state, &scaler), None);
            state = env.step(&state, a, None);
            steps += 1;
            let terminated = env.terminated(&state);
            ret += if terminated { goal_reward } else { step_reward };
            if terminated || steps >= env.max_steps() {
                successes += env.success(ret, terminated, steps) as u32;
                break;
            }
        }
        total += ret;
    }
    let n = cfg.eval_episodes.max(1) as f64;
    EvalResult {
        episodes: cfg.eval_episodes,
        mean_return: total / n,
        success_rate: successes as f64 / n,
        robust_success: None,
    }
}
