//! Greedy evaluation of a trained policy, in the paper's Mountain Car and under SPEC §8's
//! perturbations without retraining: the robustness columns of the paper's Table 2, measured.
//!
//! [`greedy`] runs `episodes` episodes of a policy (a function of the observation) from start
//! states of an evaluation stream, with the draws of SPEC §5/§8 in their order (start, start
//! observation's noise; per step the action noise, the velocity disturbance, the observation's
//! noise), and reports the mean return and the success rate (the share of episodes that reach
//! the goal within the time limit). [`SUITE`] is the fixed set of perturbations every learner is
//! evaluated under, each one at the middle level of the uncertainty study
//! (`studies/uncertainty.toml`):
//!
//! | name | change |
//! |---|---|
//! | `action_noise` | the executed action is a uniform one with probability 0.1 |
//! | `velocity_noise` | a disturbance `0.001 (2u - 1)` on the velocity before its clamp |
//! | `force` | force 0.0008 (-20%) |
//! | `gravity` | gravity 0.0028 (+12%) |
//!
//! Every condition starts from the same state of the evaluation stream, so the start positions of
//! its episodes are the plain evaluation's as long as no noise draw comes between them.
//!
//! ```
//! use ftql::learn::perturb::EnvSettings;
//! use ftql::learn::robustness::greedy;
//! use ftql::env::CosKind;
//! use ftql::rng::Stream;
//! // "Always push right" never reaches the goal from the valley floor within 200 steps.
//! let e = greedy(&EnvSettings::default(), -1.0, CosKind::Libm, 5, &mut Stream::new(1), &mut |_| 2);
//! assert_eq!((e.success_rate, e.mean_return), (0.0, -200.0));
//! ```

use crate::env::{Action, CosKind, MountainCar};
use crate::learn::perturb::EnvSettings;
use crate::learn::{LearnerConfig, QTable};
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

/// One perturbation of the evaluation suite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Condition {
    /// Column-name part (`eval_success_<name>`).
    pub name: &'static str,
    /// What changes, as `--shift` spells it.
    pub changes: &'static str,
}

/// The perturbations every evaluated learner meets, in column order.
pub const SUITE: [Condition; 4] = [
    Condition {
        name: "action_noise",
        changes: "action_noise=0.1",
    },
    Condition {
        name: "velocity_noise",
        changes: "velocity_noise=0.001",
    },
    Condition {
        name: "force",
        changes: "force=0.0008",
    },
    Condition {
        name: "gravity",
        changes: "gravity=0.0028",
    },
];

/// `base` with condition `c` applied.
pub fn perturbed(base: &EnvSettings, c: &Condition) -> EnvSettings {
    base.with(&c.changes.parse().expect("the suite's changes parse"))
}

/// `episodes` greedy episodes of `policy` in `env`.
pub fn greedy(
    env: &EnvSettings,
    goal_reward: f64,
    cos: CosKind,
    episodes: u32,
    stream: &mut Stream,
    policy: &mut dyn FnMut([f32; 2]) -> usize,
) -> EvalResult {
    let mut car = MountainCar::new(env.params(goal_reward, cos));
    let noise = car.params().noise;
    let (mut total, mut successes) = (0.0f64, 0u32);
    for _ in 0..episodes {
        let pos = car.params().start_position(stream.next_f64());
        car.reset_to(pos, 0.0);
        let mut obs = noise.observe(car.state(), || stream.next_f64());
        loop {
            let a = policy(obs);
            let executed = noise.executed(a, || stream.next_f64());
            let dv = noise.disturbance(|| stream.next_f64());
            let out = car.step_with(Action::from_index(executed).expect("action in 0..3"), dv);
            total += out.reward;
            if out.terminated {
                successes += 1;
            }
            if out.terminated || out.truncated {
                break;
            }
            obs = noise.observe(car.state(), || stream.next_f64());
        }
    }
    let n = episodes.max(1) as f64;
    EvalResult {
        episodes,
        mean_return: total / n,
        success_rate: successes as f64 / n,
        robust_success: None,
    }
}

/// The plain evaluation in `base`, then (with `robustness`) the success rate under each of
/// [`SUITE`]'s conditions, every one from a copy of `stream` as it was at the start.
pub fn evaluate(
    base: &EnvSettings,
    goal_reward: f64,
    cos: CosKind,
    episodes: u32,
    robustness: bool,
    stream: &mut Stream,
    policy: &mut dyn FnMut([f32; 2]) -> usize,
) -> EvalResult {
    let start = stream.clone();
    let mut e = greedy(base, goal_reward, cos, episodes, stream, policy);
    if robustness {
        e.robust_success = Some(std::array::from_fn(|k| {
            let env = perturbed(base, &SUITE[k]);
            greedy(&env, goal_reward, cos, episodes, &mut start.clone(), policy).success_rate
        }));
    }
    e
}

/// The evaluation of a tabular learner's final table `q` (greedy, ties to the lowest action), in
/// the environment it trained in (before any shift), from the evaluation stream of SPEC-DEEP D8
/// (the fifth split of the seed), so a tabular and a deep learner with the same seed start their
/// plain evaluation episodes from the same positions.
pub fn evaluate_table(cfg: &LearnerConfig, q: &QTable, seed: u64) -> EvalResult {
    let [.., mut stream] = Stream::split::<5>(seed);
    evaluate(
        &cfg.env,
        cfg.goal_reward,
        cfg.cos,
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
        let base = EnvSettings::default();
        let e: Vec<EnvSettings> = SUITE.iter().map(|c| perturbed(&base, c)).collect();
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
        let base = EnvSettings::default();
        let e = evaluate(
            &base,
            -1.0,
            CosKind::Libm,
            50,
            true,
            &mut Stream::new(3),
            &mut swing,
        );
        assert_eq!(e.success_rate, 1.0);
        assert!(e.mean_return > -130.0, "{e:?}");
        let r = e.robust_success.unwrap();
        assert!(r.iter().all(|&x| (0.0..=1.0).contains(&x)));
        // The plain evaluation again from the same stream gives the same numbers.
        let again = greedy(
            &base,
            -1.0,
            CosKind::Libm,
            50,
            &mut Stream::new(3),
            &mut swing,
        );
        assert_eq!(again.mean_return, e.mean_return);
        // With a much weaker engine the swing needs more time: the mean return falls.
        let weak = EnvSettings {
            force: 0.0006,
            ..base
        };
        let w = greedy(
            &weak,
            -1.0,
            CosKind::Libm,
            50,
            &mut Stream::new(3),
            &mut swing,
        );
        assert!(w.mean_return < e.mean_return, "{w:?} vs {e:?}");
    }
}
