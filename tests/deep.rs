//! The deep learners: one SB3 training step against PyTorch, determinism across batching and
//! threads, and the loop's bookkeeping (budgets, learning starts, target copies).

use crate::nn::{assert_close, fixture, params_from_torch, spec_of};
use ftql::engine::deep::run_seeds;
use ftql::learn::deep::dqn::{Trainer, run};
use ftql::learn::deep::replay::Batch;
use ftql::learn::deep::{DeepConfig, ObsScale};
use ftql::nn::Net;
use serde_json::Value;

fn f32s(v: &Value) -> Vec<f32> {
    match v {
        Value::Array(a) => a.iter().flat_map(f32s).collect(),
        Value::Number(n) => vec![n.as_f64().unwrap() as f32],
        _ => panic!("{v}"),
    }
}

/// SB3's `DQN.train` step (plain, double, double + dueling) equals PyTorch's: TD targets, loss,
/// gradient norm, and the parameters after clipping and one Adam step.
#[test]
fn one_gradient_step_matches_sb3_in_pytorch() {
    let fx = fixture();
    for case in fx["dqn"].as_array().unwrap() {
        let name = case["name"].as_str().unwrap();
        let spec = spec_of(case);
        let cfg = DeepConfig {
            double: case["double"].as_bool().unwrap(),
            dueling: case["dueling"].as_bool().unwrap(),
            net: spec.hidden.clone(),
            gamma: case["gamma"].as_f64().unwrap(),
            lr: case["lr"].as_f64().unwrap(),
            adam_eps: case["eps"].as_f64().unwrap(),
            max_grad_norm: case["max_norm"].as_f64().unwrap(),
            batch_size: case["actions"].as_array().unwrap().len(),
            ..DeepConfig::zoo()
        };
        let online = Net::from_params(&spec, params_from_torch(&spec, &case["online"]));
        let mut tr = Trainer::new(online, &cfg);
        tr.target = params_from_torch(&spec, &case["target"]);
        let mut b = Batch::new(cfg.batch_size);
        b.obs = f32s(&case["obs"]);
        b.next_obs = f32s(&case["next_obs"]);
        b.actions = case["actions"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| a.as_u64().unwrap() as usize)
            .collect();
        b.rewards = f32s(&case["rewards"]);
        b.dones = f32s(&case["dones"]);
        let st = tr.step(&b);
        assert_close(&format!("{name} y"), tr.targets(), &f32s(&case["y"]), 1e-6);
        assert_close(
            &format!("{name} loss"),
            &[st.loss],
            &[case["loss"].as_f64().unwrap() as f32],
            1e-6,
        );
        assert_close(
            &format!("{name} grad norm"),
            &[st.grad_norm],
            &[case["grad_norm"].as_f64().unwrap() as f32],
            1e-5,
        );
        let want = params_from_torch(&spec, &case["after"]);
        assert_close(
            &format!("{name} params after Adam"),
            &tr.online.params,
            &want,
            1e-5,
        );
    }
}

fn tiny() -> DeepConfig {
    DeepConfig {
        net: vec![16, 16],
        total_steps: 2600,
        learning_starts: 500,
        batch_size: 32,
        buffer_size: 1000,
        target_update_interval: 300,
        eval_episodes: 3,
        ..DeepConfig::zoo()
    }
}

/// A seed's records and final weights are the same alone, batched with other seeds, at 1 and 2
/// threads, for every switch.
#[test]
fn a_seed_is_the_same_alone_batched_and_at_any_thread_count() {
    for (double, dueling) in [(false, false), (true, false), (false, true), (true, true)] {
        let cfg = DeepConfig {
            double,
            dueling,
            ..tiny()
        };
        let alone = run_seeds(&cfg, &[12], Some(1), &|_| {}).unwrap().remove(0);
        let batched = run_seeds(&cfg, &[10, 11, 12, 13], Some(2), &|_| {}).unwrap();
        let one_thread = run_seeds(&cfg, &[11, 12], Some(1), &|_| {}).unwrap();
        for other in [&batched[2], &one_thread[1]] {
            assert_eq!(alone.seed, other.seed);
            assert_eq!(
                alone.episodes, other.episodes,
                "double={double} dueling={dueling}"
            );
            assert_eq!(
                alone.params, other.params,
                "double={double} dueling={dueling}"
            );
            assert_eq!(alone.eval, other.eval);
        }
        // Seeds differ from each other (the test would pass vacuously otherwise).
        assert_ne!(batched[0].params, batched[1].params);
    }
}

/// Budgets, learning starts and training cadence as SB3 counts them.
#[test]
fn budgets_and_training_cadence() {
    let cfg = tiny();
    let out = run(&cfg, 1);
    assert_eq!(out.total_steps, 2600);
    // Training at t = 512, 528, ..., 2592 (t % 16 == 0, t > 500): 131 calls of 8 steps.
    assert_eq!(out.gradient_steps, ((2592 - 512) / 16 + 1) * 8);
    // Whole episodes only; each at most 200 steps; their steps add up to at most the budget.
    let steps: u64 = out.episodes.iter().map(|e| e.steps as u64).sum();
    assert!(steps <= 2600 && 2600 - steps < 200, "{steps}");
    assert!(
        out.episodes
            .iter()
            .all(|e| e.steps <= 200 && e.ret >= -200.0)
    );
    // Epsilon recorded per episode follows the linear schedule (1 -> 0.07 over 520 steps).
    let last = out.episodes.last().unwrap();
    assert!((last.epsilon - 0.07).abs() < 1e-12, "{}", last.epsilon);
    // An episode budget stops earlier.
    let short = run(
        &DeepConfig {
            episodes: Some(3),
            ..cfg.clone()
        },
        1,
    );
    assert_eq!(short.episodes.len(), 3);
    assert_eq!(
        short.total_steps,
        short.episodes.iter().map(|e| e.steps as u64).sum::<u64>()
    );
    // Without training (learning_starts = total) the weights stay the initial ones of the seed.
    let frozen = run(
        &DeepConfig {
            learning_starts: 2600,
            ..cfg.clone()
        },
        1,
    );
    assert_eq!(frozen.gradient_steps, 0);
    let again = run(
        &DeepConfig {
            learning_starts: 10,
            total_steps: 10,
            ..cfg.clone()
        },
        1,
    );
    assert_eq!(frozen.params, again.params);
    assert_ne!(frozen.params, out.params);
    // The unit observation scale changes the learner.
    let unit = run(
        &DeepConfig {
            obs_scale: ObsScale::Unit,
            ..cfg
        },
        1,
    );
    assert_ne!(unit.params, out.params);
}
