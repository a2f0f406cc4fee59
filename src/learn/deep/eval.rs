//! Greedy evaluation at the end of training (SPEC-DEEP D7): `eval_episodes` episodes with epsilon 0
//! (mean weights for noisy nets), each from a start state of the evaluation stream, up to the
//! 200-step limit. Reports the mean return and the success rate, the share of episodes that
//! terminate (reach the goal); with `robustness`, also the success rate under each perturbation of
//! [`crate::learn::robustness::SUITE`], without retraining.

use super::DeepConfig;
use super::dqn::{Trainer, scale_obs};
use crate::learn::perturb::EnvSettings;
use crate::learn::robustness;
use crate::rng::Stream;
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalResult {
    pub episodes: u32,
    pub mean_return: f64,
    pub success_rate: f64,
    /// Success rates under [`robustness::SUITE`]'s perturbations, in its order.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust_success: Option<[f64; 4]>,
}

/// Greedy episodes of the trainer's mean network (C51: the largest mean of the distributions).
pub fn greedy(cfg: &DeepConfig, tr: &mut Trainer, stream: &mut Stream) -> EvalResult {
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
