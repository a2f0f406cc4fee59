//! Greedy evaluation at the end of training (SPEC-DEEP D7): `eval_episodes` episodes with epsilon 0
//! (mean weights for noisy nets), each from a start state of the evaluation stream, up to the
//! 200-step limit. Reports the mean return and the success rate, the share of episodes that
//! terminate (reach the goal).

use super::DeepConfig;
use super::dqn::{Trainer, scale_obs};
use crate::env::{Action, MountainCar};
use crate::rng::Stream;
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalResult {
    pub episodes: u32,
    pub mean_return: f64,
    pub success_rate: f64,
}

/// Greedy episodes of the trainer's mean network (C51: the largest mean of the distributions).
pub fn greedy(cfg: &DeepConfig, tr: &mut Trainer, stream: &mut Stream) -> EvalResult {
    let mut env = MountainCar::new(cfg.env_params());
    let (mut total, mut successes) = (0.0f64, 0u32);
    for _ in 0..cfg.eval_episodes {
        let mut obs = scale_obs(env.reset(stream.next_f64()), cfg.obs_scale);
        loop {
            let a = tr.act(&obs, None);
            let out = env.step(Action::from_index(a).expect("action in 0..3"));
            total += out.reward;
            if out.terminated {
                successes += 1;
            }
            if out.terminated || out.truncated {
                break;
            }
            obs = scale_obs(out.observation, cfg.obs_scale);
        }
    }
    let n = cfg.eval_episodes.max(1) as f64;
    EvalResult {
        episodes: cfg.eval_episodes,
        mean_return: total / n,
        success_rate: successes as f64 / n,
    }
}
