//! The deep learners: one SB3 training step against PyTorch, determinism across batching and
//! threads, and the loop's bookkeeping (budgets, learning starts, target copies).

use crate::nn::{assert_close, fixture, params_from_torch, spec_of};
use ftql::engine::deep::run_seeds;
use ftql::learn::deep::dqn::{Trainer, run};
use ftql::learn::deep::replay::Batch;
use ftql::learn::deep::{DeepConfig, ObsScale};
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
        let mut tr = Trainer::new(params_from_torch(&spec, &case["online"]), &cfg);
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
        b.discounts = vec![cfg.gamma as f32; cfg.batch_size];
        let st = tr.step(&b, None);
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
            &tr.params,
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

const TINY: &[&str] = &[
    "--total-steps",
    "1500",
    "--net",
    "8",
    "--learning-starts",
    "500",
    "--eval-episodes",
    "2",
];

#[test]
fn cli_runs_deep_learners_with_episode_and_seed_csvs() {
    use crate::common::{ftql, stderr, stdout};
    let dir = tempfile::tempdir().unwrap();
    let one = dir.path().join("one.csv");
    let mut args = vec![
        "run",
        "--algo",
        "dueling-dqn",
        "--seed",
        "4",
        "--out",
        one.to_str().unwrap(),
    ];
    args.extend_from_slice(TINY);
    let o = ftql(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = stdout(&o);
    for key in [
        "--algo dueling-dqn",
        "--net 8",
        "greedy evaluation (2 episodes)",
        "env steps/s",
    ] {
        assert!(s.contains(key), "{key} missing from\n{s}");
    }
    let mut rdr = csv::Reader::from_path(&one).unwrap();
    assert_eq!(
        rdr.headers().unwrap().iter().collect::<Vec<_>>(),
        ["episode", "return", "steps", "epsilon", "ft_fired", "r_ref"]
    );
    assert_eq!(rdr.records().count(), 7); // 1500 steps, 200 per failed episode: 7 whole episodes

    let many = dir.path().join("many.csv");
    let mut args = vec![
        "run",
        "--algo",
        "dqn",
        "--seeds",
        "3",
        "--seed",
        "3",
        "--threads",
        "2",
    ];
    args.extend_from_slice(TINY);
    args.extend_from_slice(&["--out", many.to_str().unwrap()]);
    let o = ftql(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut rdr = csv::Reader::from_path(&many).unwrap();
    let h: Vec<String> = rdr.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(h.last().unwrap(), "eval_success_rate");
    assert!(h.contains(&"eval_mean_return".to_string()) && h.contains(&"a".to_string()));
    let seeds: Vec<String> = rdr.records().map(|r| r.unwrap()[0].to_string()).collect();
    assert_eq!(seeds, ["3", "4", "5"]);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}

/// Every bad value is refused with exit code 2, the flag named with what is allowed, no file.
#[test]
fn cli_refuses_bad_deep_flags_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.csv");
    let cases: &[(&[&str], &str)] = &[
        (&["--algo", "dqn", "--net", "256,0"], "--net"),
        (&["--algo", "dqn", "--net", "abc"], "--net"),
        (&["--algo", "dqn", "--net", "5000"], "--net"),
        (&["--algo", "dqn", "--batch-size", "20000"], "--batch-size"),
        (
            &[
                "--algo",
                "dqn",
                "--buffer-size",
                "64",
                "--batch-size",
                "128",
            ],
            "--batch-size",
        ),
        (&["--algo", "dqn", "--lr", "0"], "--lr"),
        (&["--algo", "dqn", "--lr", "nan"], "--lr"),
        (&["--algo", "dqn", "--gamma", "1.5"], "--gamma"),
        (&["--algo", "dqn", "--train-freq", "0"], "--train-freq"),
        (&["--algo", "dqn", "--total-steps", "0"], "--total-steps"),
        (
            &["--algo", "dqn", "--learning-starts", "200000"],
            "--learning-starts",
        ),
        (
            &["--algo", "dqn", "--target-update-interval", "0"],
            "--target-update-interval",
        ),
        (
            &["--algo", "dqn", "--exploration-fraction", "2"],
            "--exploration-fraction",
        ),
        (&["--algo", "dqn", "--final-eps", "-0.1"], "--final-eps"),
        (
            &["--algo", "dqn", "--max-grad-norm", "0"],
            "--max-grad-norm",
        ),
        (
            &["--algo", "dqn", "--eval-episodes", "-1"],
            "--eval-episodes",
        ),
        (&["--algo", "dqn", "--obs-scale", "huge"], "--obs-scale"),
        (&["--algo", "dqn", "--preset", "atari"], "--preset"),
        (&["--algo", "dqn", "--alpha", "0.3"], "--alpha"),
        (&["--algo", "dqn", "--k", "1"], "--k"),
        (&["--algo", "dqn", "--engine", "batch"], "--engine"),
        (&["--algo", "ql", "--lr", "0.01"], "--lr"),
        (&["--algo", "ftql", "--net", "64"], "--net"),
        (&["--algo", "deep-q"], "--algo"),
    ];
    crate::common::assert_run_refused(
        &out,
        cases,
        &["allowed", "possible values", "applies only", "is not in"],
    );
}

/// A study file with a tabular and a deep variant: one report with both, the deep variant's
/// greedy evaluation in runs.csv and the statistics; shards merged and a resumed folder equal to
/// the uninterrupted run.
#[test]
fn a_study_holds_tabular_and_deep_variants_and_resumes_and_merges() {
    use crate::common::{ftql, stderr};
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("mixed.toml");
    std::fs::write(
        &file,
        r#"
name = "mixed"
seeds = 4
[defaults]
episodes = 300
alpha = 0.2        # tabular only: skipped for the deep variant
[[variant]]
name = "QL"
algo = "ql"
[[variant]]
name = "DQN"
algo = "dqn"
net = [8]
total_steps = 1500
learning_starts = 500
eval_episodes = 2
"#,
    )
    .unwrap();
    let run = |out: &std::path::Path, extra: &[&str]| {
        let mut a = vec![
            "study",
            "--config",
            file.to_str().unwrap(),
            "--chunk",
            "2",
            "--threads",
            "2",
        ];
        a.extend_from_slice(&["--out", out.to_str().unwrap()]);
        a.extend_from_slice(extra);
        let o = ftql(&a);
        assert!(o.status.success(), "{extra:?}: {}", stderr(&o));
    };
    let whole = dir.path().join("whole");
    run(&whole, &[]);
    let rows = crate::common::runs_without_wall(&whole);
    assert!(
        rows[0].ends_with("eval_mean_return,eval_success_rate"),
        "{}",
        rows[0]
    );
    assert_eq!(rows.len(), 1 + 8);
    assert!(
        rows[1].starts_with("QL,") && rows[1].ends_with(",,"),
        "{}",
        rows[1]
    );
    assert!(
        rows[5].starts_with("DQN,") && !rows[5].ends_with(","),
        "{}",
        rows[5]
    );
    let md = std::fs::read_to_string(whole.join("mixed.md")).unwrap();
    assert!(md.contains("| DQN | eval_mean_return |"), "{md}");
    let csv = std::fs::read_to_string(whole.join("mixed.csv")).unwrap();
    assert!(csv.contains("DQN,eval_success_rate,median,"), "{csv}");

    // Two shards, merged: the same runs.
    let (s0, s1, merged) = (
        dir.path().join("s0"),
        dir.path().join("s1"),
        dir.path().join("m"),
    );
    run(&s0, &["--shard", "0/2"]);
    run(&s1, &["--shard", "1/2"]);
    let o = ftql(&[
        "merge",
        s0.to_str().unwrap(),
        s1.to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(crate::common::runs_without_wall(&merged), rows);

    // A deep chunk lost, then --resume: recomputed, the same runs.
    let chunks: Vec<_> = std::fs::read_dir(whole.join("chunks"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name()
                .unwrap()
                .to_str()
                .unwrap()
                .starts_with("v00001")
        })
        .collect();
    assert_eq!(chunks.len(), 2);
    std::fs::remove_file(&chunks[1]).unwrap();
    run(&whole, &["--resume"]);
    assert_eq!(crate::common::runs_without_wall(&whole), rows);
}

/// Deep keys in study files are validated like the flags, by key name.
#[test]
fn study_files_refuse_bad_deep_keys_by_name() {
    let bad = [
        ("net = [256, 0]", "net"),
        ("batch_size = 20000", "batch_size"),
        ("lr = -1.0", "lr"),
        ("alpha = 0.5", "alpha"),
        ("obs_scale = \"huge\"", "obs_scale"),
    ];
    for (line, key) in bad {
        let text =
            format!("name = \"t\"\nseeds = 2\n[[variant]]\nname = \"d\"\nalgo = \"dqn\"\n{line}\n");
        let e = ftql::study::config::parse("t.toml", &text)
            .unwrap_err()
            .to_string();
        assert!(e.contains(key), "{line}: {e}");
    }
    let e = ftql::study::config::parse(
        "t.toml",
        "name = \"t\"\nseeds = 2\n[[variant]]\nname = \"q\"\nalgo = \"ql\"\nlr = 0.1\n",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("lr") && e.contains("applies only"), "{e}");
}

/// Runs of a step budget end after different numbers of episodes; the learning curve covers the
/// windows every run has (it used to index past the end of the shorter runs).
#[test]
fn learning_curves_of_runs_of_unequal_length() {
    use ftql::study::curves::{CurveSummary, RunCurve};
    let mut s = CurveSummary::new(10, 1000);
    for means in [
        vec![-200.0, -150.0, -120.0],
        vec![-200.0, -100.0],
        vec![-180.0, -160.0, -90.0, -90.0],
    ] {
        let ends = (1..=means.len() as u64).map(|j| 1000 * j).collect();
        s.add(&RunCurve {
            means,
            ends,
            first_success: None,
            exact: Vec::new(),
        });
    }
    let q = s.by_episode();
    assert_eq!(q.len(), 2);
    assert_eq!(q[0], (10.0, -200.0, -200.0, -190.0));
    assert_eq!(q[1].2, -150.0);
    assert_eq!(s.by_steps().len(), 2);
}

/// C51 (Rainbow's distributional part) against PyTorch: CleanRL's projection and the
/// cross-entropy loss with its gradient (`scripts/torch_c51_fixtures.py`).
#[test]
fn c51_projection_loss_and_gradient_match_pytorch() {
    use ftql::learn::deep::c51::{Support, cross_entropy, project};
    let text = std::fs::read_to_string(crate::common::data("torch_c51.json")).unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    for c in v["cases"].as_array().unwrap() {
        let s = Support::new(
            c["v_min"].as_f64().unwrap() as f32,
            c["v_max"].as_f64().unwrap() as f32,
            c["atoms"].as_u64().unwrap() as usize,
        );
        // Our support is torch.linspace's, bit for bit.
        assert_eq!(s.z(), f32s(&c["z"]));
        let rewards = f32s(&c["reward"]);
        let dones = f32s(&c["done"]);
        let gamma_n = c["gamma_n"].as_f64().unwrap() as f32;
        for (b, row) in c["next_pmf"].as_array().unwrap().iter().enumerate() {
            let mut out = vec![0.0; s.atoms];
            project(
                &s,
                &f32s(row),
                rewards[b],
                gamma_n,
                dones[b] == 1.0,
                &mut out,
            );
            let want = f32s(&c["target"][b]);
            assert_close(
                &format!("projection {} row {b}", s.atoms),
                &out,
                &want,
                1e-6,
            );
            let total: f32 = out.iter().sum();
            assert!((total - 1.0).abs() < 1e-5, "mass is kept: {total}");
            let mut grad = vec![0.0; s.atoms];
            let loss = cross_entropy(&f32s(&c["logits"][b]), &want, &mut grad);
            let want_loss = c["loss"][b].as_f64().unwrap() as f32;
            assert!(
                (loss - want_loss).abs() <= 1e-5 * want_loss.abs().max(1.0),
                "loss {loss} vs {want_loss}"
            );
            assert_close(
                &format!("gradient row {b}"),
                &grad,
                &f32s(&c["grad"][b]),
                1e-6,
            );
        }
    }
}

/// docs#deep-learners-on-cartpole-and-acrobot: rl-baselines3-zoo 2.9.2's DQN settings for CartPole-v1 and Acrobot-v1, value for
/// value as docs#dqn lists them, and Rainbow's schedule with each environment's gamma and budget.
#[test]
fn new_environments_take_the_zoo_presets() {
    use ftql::env::EnvKind;
    let c = DeepConfig::zoo_for(EnvKind::CartPole);
    assert_eq!(
        (
            c.total_steps,
            c.lr,
            c.batch_size,
            c.buffer_size,
            c.learning_starts,
            c.gamma
        ),
        (50_000, 2.3e-3, 64, 100_000, 1000, 0.99)
    );
    assert_eq!(
        (
            c.target_update_interval,
            c.train_freq,
            c.gradient_steps,
            c.exploration_fraction
        ),
        (10, 256, 128, 0.16)
    );
    assert_eq!(
        (c.final_eps, c.net.clone(), c.env),
        (0.04, vec![256, 256], EnvKind::CartPole)
    );
    let a = DeepConfig::zoo_for(EnvKind::Acrobot);
    assert_eq!(
        (
            a.total_steps,
            a.lr,
            a.batch_size,
            a.buffer_size,
            a.learning_starts,
            a.gamma
        ),
        (100_000, 6.3e-4, 128, 50_000, 0, 0.99)
    );
    assert_eq!(
        (
            a.target_update_interval,
            a.train_freq,
            a.gradient_steps,
            a.exploration_fraction
        ),
        (250, 4, -1, 0.12)
    );
    assert_eq!((a.final_eps, a.net.clone()), (0.1, vec![256, 256]));
    // C51's support covers each task's discounted returns at gamma 0.99.
    assert_eq!((c.v_min, c.v_max), (0.0, 100.0));
    assert_eq!((a.v_min, a.v_max), (-100.0, 0.0));
    let r = DeepConfig::rainbow_for(EnvKind::Acrobot);
    let mc = DeepConfig::rainbow();
    assert_eq!(
        (r.gamma, r.total_steps, r.train_freq, r.lr),
        (0.99, 100_000, mc.train_freq, mc.lr)
    );
    assert!(r.is_rainbow());
    assert_eq!(DeepConfig::zoo_for(EnvKind::MountainCar), DeepConfig::zoo());
    assert_eq!(
        DeepConfig::rainbow_for(EnvKind::MountainCar),
        DeepConfig::rainbow()
    );
}

/// The deep learners on CartPole and Acrobot: the network takes the environment's observation
/// width and actions; a seed is the same alone and batched at 1 or 2 threads; SB3's
/// `gradient_steps = -1` takes as many gradient steps as environment steps; success follows docs#success.
#[test]
fn deep_learners_run_on_every_environment() {
    use ftql::env::EnvKind;
    use ftql::learn::deep::dqn::net_spec;
    for env in [EnvKind::CartPole, EnvKind::Acrobot] {
        let cfg = DeepConfig {
            net: vec![16],
            total_steps: 1200,
            learning_starts: 200,
            batch_size: 16,
            buffer_size: 500,
            train_freq: 4,
            gradient_steps: -1,
            target_update_interval: 100,
            eval_episodes: 2,
            ..DeepConfig::zoo_for(env)
        };
        cfg.validate().unwrap();
        let spec = net_spec(&cfg);
        assert_eq!(
            (spec.input, spec.actions),
            (env.obs_dims(), env.n_actions())
        );
        let alone = run_seeds(&cfg, &[5], Some(1), &|_| {}).unwrap().remove(0);
        let batched = run_seeds(&cfg, &[4, 5, 6], Some(2), &|_| {}).unwrap();
        assert_eq!(alone.episodes, batched[1].episodes, "{env}");
        assert_eq!(alone.params, batched[1].params, "{env}");
        assert_eq!(alone.eval, batched[1].eval, "{env}");
        assert_ne!(batched[0].params, batched[1].params, "{env}");
        // Trainings at t = 204, 208, ..., 1200 (t > learning_starts), 4 gradient steps each.
        assert_eq!(alone.gradient_steps, 4 * ((1200 - 200) / 4), "{env}");
        for e in &alone.episodes {
            let want = match env {
                EnvKind::CartPole => e.steps == 500,
                _ => e.steps < 500,
            };
            assert_eq!(e.success, want, "{env} {e:?}");
        }
        let ev = alone.eval.unwrap();
        assert_eq!(ev.episodes, 2);
        assert!((0.0..=1.0).contains(&ev.success_rate));
    }
}
