//! Rainbow's parts in the learner and the network room: noisy layers and the distributional
//! dueling head against PyTorch, and the learner's switches (determinism, refusals).

use crate::nn::assert_close;
use ftql::nn::noisy::{Noise, NoisyLayers, NoisyNet};
use ftql::nn::{NetSpec, Workspace, forward_with, net::backward_with};
use serde_json::Value;

fn floats(v: &Value) -> Vec<f32> {
    match v {
        Value::Array(a) => a.iter().flat_map(floats).collect(),
        Value::Number(n) => vec![n.as_f64().unwrap() as f32],
        _ => panic!("not a number array: {v}"),
    }
}

/// A `[out][in]` PyTorch weight and its bias into ftql's `[in][out]` block.
fn put(dst: &mut [f32], w_at: usize, b_at: usize, inp: usize, out: usize, w: &[f32], b: &[f32]) {
    for o in 0..out {
        for i in 0..inp {
            dst[w_at + i * out + o] = w[o * inp + i];
        }
    }
    dst[b_at..b_at + out].copy_from_slice(b);
}

/// Noisy layers (factorised Gaussian) and the dueling C51 head, forward and backward, against
/// PyTorch's autograd (`scripts/torch_noisy_fixtures.py`): the output, and the gradients of every
/// mean and sigma.
#[test]
fn noisy_layers_and_distributional_dueling_match_pytorch() {
    let text = std::fs::read_to_string(crate::common::data("torch_noisy.json")).unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    for c in v["cases"].as_array().unwrap() {
        let name = c["name"].as_str().unwrap();
        let hidden: Vec<usize> = c["hidden"]
            .as_array()
            .unwrap()
            .iter()
            .map(|h| h.as_u64().unwrap() as usize)
            .collect();
        let (actions, atoms) = (
            c["actions"].as_u64().unwrap() as usize,
            c["atoms"].as_u64().unwrap() as usize,
        );
        let spec =
            NetSpec::distributional(2, &hidden, actions, atoms, c["dueling"].as_bool().unwrap());
        let which = if c["noisy_all"].as_bool().unwrap() {
            NoisyLayers::All
        } else {
            NoisyLayers::Heads
        };
        let net = NoisyNet::new(spec.clone(), which);
        let layers = c["layers"].as_array().unwrap();
        assert_eq!(layers.len(), spec.layers.len());
        let mut params = vec![0.0f32; net.n_params];
        let mut want_grads = vec![0.0f32; net.n_params];
        let (mut eps_in, mut eps_out) = (Vec::new(), Vec::new());
        for ((l, s), t) in spec.layers.iter().zip(&net.sigma).zip(layers) {
            assert_eq!(
                t["noisy"].as_bool().unwrap(),
                s.is_some(),
                "{name}: which layers"
            );
            let (i, o) = (l.inp, l.out);
            put(
                &mut params,
                l.w,
                l.b,
                i,
                o,
                &floats(&t["w_mu"]),
                &floats(&t["b_mu"]),
            );
            put(
                &mut want_grads,
                l.w,
                l.b,
                i,
                o,
                &floats(&t["grad_w_mu"]),
                &floats(&t["grad_b_mu"]),
            );
            if let Some(s) = *s {
                put(
                    &mut params,
                    s,
                    s + i * o,
                    i,
                    o,
                    &floats(&t["w_sigma"]),
                    &floats(&t["b_sigma"]),
                );
                put(
                    &mut want_grads,
                    s,
                    s + i * o,
                    i,
                    o,
                    &floats(&t["grad_w_sigma"]),
                    &floats(&t["grad_b_sigma"]),
                );
                eps_in.push(floats(&t["eps_in"]));
                eps_out.push(floats(&t["eps_out"]));
            } else {
                eps_in.push(Vec::new());
                eps_out.push(Vec::new());
            }
        }
        let noise = Noise::from_raw(&net, &eps_in, &eps_out);
        let mut eff = vec![0.0f32; spec.n_params];
        net.effective(&params, &noise, &mut eff);
        let batch = c["batch"].as_u64().unwrap() as usize;
        let x = floats(&c["x"]);
        let mut ws = Workspace::new(&spec, batch);
        let out = forward_with(&spec, &eff, &x, batch, &mut ws).to_vec();
        assert_close(&format!("{name}: output"), &out, &floats(&c["out"]), 1e-5);
        let mut d_eff = vec![0.0f32; spec.n_params];
        backward_with(
            &spec,
            &eff,
            &x,
            batch,
            &mut ws,
            &floats(&c["dy"]),
            &mut d_eff,
        );
        let mut grads = vec![0.0f32; net.n_params];
        net.grads(&d_eff, &noise, &mut grads);
        assert_close(&format!("{name}: gradients"), &grads, &want_grads, 1e-4);
    }
}

/// Initialisation (docs#dqn): the means are `Net::init`'s draws, every sigma `sigma0/sqrt(p)`;
/// zero noise is the mean network.
#[test]
fn noisy_init_and_zero_noise() {
    use ftql::nn::Net;
    use ftql::rng::Stream;
    let spec = NetSpec::new(2, &[9, 4], 3, true);
    let net = NoisyNet::new(spec.clone(), NoisyLayers::All);
    let p = net.init(&mut Stream::new(4), 0.5);
    let plain = Net::init(&spec, &mut Stream::new(4));
    assert_eq!(p[..spec.n_params], plain.params[..]);
    for (l, s) in spec.layers.iter().zip(&net.sigma) {
        let s = s.unwrap();
        let want = (0.5 / (l.inp as f64).sqrt()) as f32;
        assert!(p[s..s + l.inp * l.out + l.out].iter().all(|&v| v == want));
    }
    let mut eff = vec![1.0; spec.n_params];
    net.effective(&p, &Noise::new(&net), &mut eff);
    assert_eq!(eff, plain.params);
}

use ftql::engine::deep::run_seeds;
use ftql::learn::deep::dqn::run;
use ftql::learn::deep::{DeepConfig, NoisyLayers as Layers};
use ftql::learn::{FiniteTime, Target};

fn tiny() -> DeepConfig {
    DeepConfig {
        net: vec![8],
        total_steps: 1800,
        learning_starts: 400,
        batch_size: 16,
        // Small enough to wrap around, so overwriting and (PER) re-prioritising are exercised.
        buffer_size: 500,
        target_update_interval: 300,
        eval_episodes: 2,
        atoms: 11,
        ..DeepConfig::zoo()
    }
}

/// Every switch and preset of the deep learners, on the tiny config.
fn switches() -> Vec<(&'static str, DeepConfig)> {
    let t = tiny();
    let ft = |target| {
        Some(FiniteTime {
            target,
            ..FiniteTime::paper(1.0)
        })
    };
    vec![
        (
            "per",
            DeepConfig {
                per: true,
                ..t.clone()
            },
        ),
        (
            "n-step 3",
            DeepConfig {
                n_step: 3,
                ..t.clone()
            },
        ),
        (
            "c51",
            DeepConfig {
                c51: true,
                ..t.clone()
            },
        ),
        (
            "c51 double dueling",
            DeepConfig {
                c51: true,
                double: true,
                dueling: true,
                ..t.clone()
            },
        ),
        (
            "noisy heads",
            DeepConfig {
                noisy: true,
                ..t.clone()
            },
        ),
        (
            "noisy all, no epsilon",
            DeepConfig {
                noisy: true,
                noisy_layers: Layers::All,
                initial_eps: 0.0,
                final_eps: 0.0,
                ..t.clone()
            },
        ),
        (
            "rainbow",
            DeepConfig {
                net: vec![8],
                atoms: 11,
                ..rainbow_tiny()
            },
        ),
        (
            "ft-dqn last",
            DeepConfig {
                ft: ft(Target::Last),
                ..t.clone()
            },
        ),
        (
            "ft-rainbow episode",
            DeepConfig {
                ft: ft(Target::Episode),
                ..rainbow_tiny()
            },
        ),
    ]
}

fn rainbow_tiny() -> DeepConfig {
    let t = tiny();
    DeepConfig {
        net: t.net.clone(),
        total_steps: t.total_steps,
        learning_starts: t.learning_starts,
        batch_size: t.batch_size,
        buffer_size: t.buffer_size,
        target_update_interval: t.target_update_interval,
        eval_episodes: t.eval_episodes,
        atoms: t.atoms,
        ..DeepConfig::rainbow()
    }
}

/// docs#deep-random-streams for every switch: a seed's records, final weights and evaluation are the same
/// alone, batched with other seeds, and at 1 and 2 threads; and each switch changes the run.
#[test]
fn every_switch_is_deterministic_alone_batched_and_at_any_thread_count() {
    let plain = run(&tiny(), 12);
    for (name, cfg) in switches() {
        cfg.validate().unwrap();
        let alone = run_seeds(&cfg, &[12], Some(1), &|_| {}).unwrap().remove(0);
        let batched = run_seeds(&cfg, &[10, 11, 12, 13], Some(2), &|_| {}).unwrap();
        let one_thread = run_seeds(&cfg, &[11, 12], Some(1), &|_| {}).unwrap();
        for other in [&batched[2], &one_thread[1]] {
            assert_eq!(alone.seed, other.seed);
            assert_eq!(alone.episodes, other.episodes, "{name}");
            assert_eq!(alone.params, other.params, "{name}");
            assert_eq!(alone.eval, other.eval, "{name}");
        }
        assert_ne!(batched[0].params, batched[1].params, "{name}: seeds differ");
        assert!(alone.gradient_steps > 0, "{name}: trained");
        assert!(
            alone.params.iter().all(|p| p.is_finite()),
            "{name}: finite weights"
        );
        // The switch is wired: the run is not plain DQN's.
        let differs = alone.params.len() != plain.params.len() || alone.params != plain.params;
        assert!(differs, "{name} trained exactly as plain DQN");
        if cfg.ft.is_some() {
            assert!(
                alone.episodes.iter().skip(1).any(|e| e.ft_fired),
                "{name}: the check fired"
            );
            assert!(
                alone.episodes.iter().all(|e| e.r_ref.is_some()),
                "{name}: R_ref recorded"
            );
        }
        // The summary row (runs.csv, `ftql run --seeds`) counts the episodes that fired.
        let fired = alone.episodes.iter().filter(|e| e.ft_fired).count() as u32;
        let row = ftql::engine::deep::DeepSummary::from_output(&alone);
        assert_eq!(row.ft_corrections, fired, "{name}");
        assert_eq!(row.run_summary().ft_corrections, fired, "{name}");
        assert_eq!(fired > 0, cfg.ft.is_some(), "{name}");
    }
}

/// docs#finite-time-deep-learners: after a correction the buffer holds exactly what it would hold had the changed rewards
/// been the environment's from the start (n-step windows included), the changed slots get the
/// largest priority, and slots of the episode already overwritten are not touched.
#[test]
fn finite_time_corrections_rewrite_the_replay_as_if_from_the_start() {
    use ftql::learn::deep::finite_time::EpisodeLog;
    use ftql::learn::deep::nstep::{NStepQueue, Transition};
    use ftql::learn::deep::replay::Replay;
    use ftql::learn::ftql::FtState;
    let gamma = 0.9;
    // An episode of 7 steps, truncated, rewards -1 except a -0.5 in the middle.
    let steps: Vec<Transition> = (0..7)
        .map(|k| Transition {
            obs: ftql::learn::deep::nstep::obs(&[k as f32, 0.0]),
            action: k % 3,
            reward: if k == 3 { -0.5 } else { -1.0 },
            next_obs: ftql::learn::deep::nstep::obs(&[k as f32 + 1.0, 0.0]),
            terminated: false,
            truncated: k == 6,
        })
        .collect();
    let fill = |steps: &[Transition], n: usize, cap: usize, log: Option<&mut EpisodeLog>| {
        let mut replay = Replay::prioritized(cap, 0.5, 1e-6);
        let mut q = NStepQueue::new(n, gamma);
        let mut log = log;
        for &t in steps {
            if let Some(l) = log.as_deref_mut() {
                l.step(t);
            }
            for w in q.push(t) {
                let slot = replay.push(&w);
                if let Some(l) = log.as_deref_mut() {
                    l.stored(w, slot);
                }
            }
        }
        replay
    };
    for (target, n, cap) in [
        (Target::Last, 3, 16),
        (Target::Episode, 3, 16),
        (Target::Last, 1, 16),
        (Target::Episode, 4, 5), // the buffer keeps only the last 5 of 7 windows
    ] {
        let ft = FiniteTime {
            target,
            ..FiniteTime::paper(1.0)
        };
        let mut log = EpisodeLog::default();
        let mut replay = fill(&steps, n, cap, Some(&mut log));
        // Lower every priority so that "the largest" is visible.
        for s in 0..replay.len() {
            replay.update_priorities(&[s], &[0.0]);
        }
        let ret: f64 = steps.iter().map(|t| t.reward as f64).sum();
        let mut st = FtState { r_ref: Some(ret) };
        let c = log
            .end_episode(&ft, &mut st, ret, n, gamma, &mut replay)
            .expect("dV = 0 fires");
        // The same episode with the corrected rewards, stored from the start.
        let changed: Vec<Transition> = steps
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let hit = target == Target::Episode || i == steps.len() - 1;
                Transition {
                    reward: if hit {
                        (t.reward as f64 + c.per_pair) as f32
                    } else {
                        t.reward
                    },
                    ..*t
                }
            })
            .collect();
        let want = fill(&changed, n, cap, None);
        let before = fill(&steps, n, cap, None);
        let (mut rewritten, mut kept) = (0, 0);
        for s in 0..replay.len() {
            assert_eq!(replay.slot(s), want.slot(s), "{target:?} n={n} slot {s}");
            let p = replay.priorities().unwrap().priority(s);
            if before.slot(s) != want.slot(s) {
                rewritten += 1;
                assert_eq!(p, 1.0, "a changed slot gets the largest priority");
            } else {
                kept += 1;
                assert!(p < 0.01, "an unchanged slot keeps its priority");
            }
        }
        let expect_rewritten = match target {
            Target::Last => n.min(replay.len()),
            Target::Episode => replay.len(),
        };
        assert_eq!(rewritten, expect_rewritten, "{target:?} n={n} cap={cap}");
        assert_eq!(rewritten + kept, replay.len());
    }
}

/// Who explores (docs#dqn, and the tuned preset): the `rainbow` preset's noise alone
/// (epsilon 0); `rainbow --noisy=false` gets the zoo's epsilon back, since nothing else would
/// explore; noisy nets on a DQN turn epsilon off; an epsilon that is set always wins.
#[test]
fn epsilon_is_off_exactly_when_the_noise_explores() {
    use ftql::learn::options::{Algo, Learner, Options};
    let eps = |algo: Algo, noisy: Option<bool>, initial: Option<f64>| {
        let mut o = Options::default();
        o.common.algo = Some(algo);
        o.deep.noisy = noisy;
        o.deep.initial_eps = initial;
        match o.to_learner().unwrap() {
            Learner::Deep(c) => (c.initial_eps, c.final_eps, c.noisy),
            Learner::Tabular(_) => unreachable!(),
        }
    };
    let zoo = DeepConfig::zoo();
    assert_eq!(eps(Algo::Rainbow, None, None), (0.0, 0.0, true));
    assert_eq!(eps(Algo::FtRainbow, None, None), (0.0, 0.0, true));
    let rainbow_off = eps(Algo::Rainbow, Some(false), None);
    assert_eq!(rainbow_off, (zoo.initial_eps, zoo.final_eps, false));
    assert_eq!(rainbow_off.1, 0.07);
    assert_eq!(eps(Algo::Dqn, Some(true), None), (0.0, 0.0, true));
    assert_eq!(eps(Algo::Dqn, None, None), (1.0, 0.07, false));
    assert_eq!(eps(Algo::Rainbow, None, Some(0.5)), (0.5, 0.0, true));
    assert_eq!(eps(Algo::Dqn, Some(true), Some(0.5)), (0.5, 0.07, true));
    // The preset's tuned training schedule (results/rainbow-tuning/), the rest the zoo's.
    let r = DeepConfig::rainbow();
    assert_eq!((r.train_freq, r.gradient_steps, r.lr), (4, 1, 1e-3));
    assert_eq!(
        (r.batch_size, r.buffer_size, r.net.clone()),
        (128, 10_000, vec![256, 256])
    );
}

/// C51's support follows gamma and the goal reward when not set (docs#rainbow: it must cover
/// Mountain Car's returns).
#[test]
fn the_default_support_covers_the_returns() {
    use ftql::learn::deep::c51::default_support;
    assert_eq!(default_support(0.98, -1.0), (-50.0, 0.0));
    let r = DeepConfig::rainbow();
    assert_eq!((r.v_min, r.v_max), default_support(r.gamma, r.goal_reward));
    assert_eq!(default_support(0.99, -1.0).1, 0.0);
    assert!((default_support(0.99, -1.0).0 + 100.0).abs() < 1e-9);
    assert_eq!(default_support(1.0, -1.0), (-200.0, 0.0));
    assert_eq!(default_support(0.9, 0.5).1, 0.5);
    // The worst discounted return of a 200-step episode of -1 rewards lies inside.
    let worst: f64 = (0..200).map(|k| -(0.98f64.powi(k))).sum();
    assert!(worst > default_support(0.98, -1.0).0);
}

/// Bad values of every new flag, and keys given to the wrong learner, exit 2 with the name and
/// what is allowed, and write no file.
#[test]
fn cli_refuses_bad_rainbow_flags_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.csv");
    let cases: &[(&[&str], &str)] = &[
        (&["--algo", "rainbow", "--per-alpha", "1.5"], "--per-alpha"),
        (&["--algo", "rainbow", "--per-alpha", "nan"], "--per-alpha"),
        (&["--algo", "rainbow", "--per-beta0", "-0.1"], "--per-beta0"),
        (&["--algo", "rainbow", "--per-eps", "0"], "--per-eps"),
        (&["--algo", "rainbow", "--n-step", "0"], "--n-step"),
        (&["--algo", "rainbow", "--n-step", "5000"], "--n-step"),
        (&["--algo", "rainbow", "--atoms", "1"], "--atoms"),
        (&["--algo", "rainbow", "--v-min", "5"], "--v-min"),
        (&["--algo", "rainbow", "--v-max", "-60"], "--v-min"),
        (&["--algo", "rainbow", "--v-min", "inf"], "--v-min"),
        (
            &["--algo", "rainbow", "--noisy-sigma0", "0"],
            "--noisy-sigma0",
        ),
        (
            &["--algo", "rainbow", "--noisy-layers", "some"],
            "--noisy-layers",
        ),
        (&["--algo", "dqn", "--per", "maybe"], "--per"),
        (&["--algo", "rainbow", "--preset", "zoo"], "--preset"),
        (&["--algo", "rainbow", "--k", "1"], "--k"),
        (&["--algo", "dqn", "--eta", "0.1"], "--eta"),
        (&["--algo", "ft-dqn", "--k", "0"], "--k"),
        (&["--algo", "ft-rainbow", "--r", "1"], "--r"),
        (&["--algo", "ft-dqn", "--eta", "nan"], "--eta"),
        (&["--algo", "ft-dqn", "--target", "first"], "--target"),
        (&["--algo", "ft-dqn", "--alpha", "0.2"], "--alpha"),
        (&["--algo", "ql", "--per"], "--per"),
        (&["--algo", "ftql", "--n-step", "3"], "--n-step"),
        (&["--algo", "ql", "--c51"], "--c51"),
    ];
    crate::common::assert_run_refused(
        &out,
        cases,
        &[
            "allowed",
            "possible values",
            "applies only",
            "is not in",
            "needs",
            "invalid value",
        ],
    );
    // The same keys in a study file.
    for (line, key) in [
        ("per_alpha = 2.0", "per_alpha"),
        ("n_step = 0", "n_step"),
        ("atoms = 1", "atoms"),
        ("noisy_layers = \"some\"", "noisy_layers"),
        ("per = 3", "per"),
        ("k = 1.0", "k"),
    ] {
        let text = format!(
            "name = \"t\"\nseeds = 2\n[[variant]]\nname = \"d\"\nalgo = \"rainbow\"\n{line}\n"
        );
        let e = ftql::study::config::parse("t.toml", &text)
            .unwrap_err()
            .to_string();
        assert!(e.contains(key), "{line}: {e}");
    }
}

/// `ftql run --algo rainbow` and `ft-rainbow` from the command line: the preset's parts are on,
/// switches turn them off one by one, and a seed's CSV is reproducible.
#[test]
fn cli_runs_rainbow_and_switches_its_parts() {
    use crate::common::{ftql, stderr};
    let dir = tempfile::tempdir().unwrap();
    let tiny = [
        "--net",
        "8",
        "--total-steps",
        "1200",
        "--learning-starts",
        "300",
        "--batch-size",
        "16",
        "--buffer-size",
        "400",
        "--eval-episodes",
        "1",
        "--atoms",
        "11",
    ];
    let go = |algo: &str, extra: &[&str], file: &str| {
        let out = dir.path().join(file);
        let mut args = vec![
            "run",
            "--algo",
            algo,
            "--seed",
            "4",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(&tiny);
        args.extend_from_slice(extra);
        let o = ftql(&args);
        assert!(o.status.success(), "{algo} {extra:?}: {}", stderr(&o));
        (
            String::from_utf8_lossy(&o.stdout).to_string(),
            std::fs::read_to_string(out).unwrap(),
        )
    };
    let (head, a) = go("rainbow", &[], "a.csv");
    assert!(
        head.contains("--algo rainbow")
            && head.contains(" --per true ")
            && head.contains(" --c51 true "),
        "{head}"
    );
    assert!(
        head.contains("--n-step 3") && head.contains(" --noisy true "),
        "{head}"
    );
    let (_, b) = go("rainbow", &[], "b.csv");
    assert_eq!(a, b, "one seed, one CSV");
    let (head, _) = go("rainbow", &["--per=false", "--noisy", "false"], "c.csv");
    assert!(
        head.contains("--algo dqn ")
            && head.contains("# dqn+double+dueling+n3+c51")
            && head.contains(" --per false "),
        "{head}"
    );
    let (head, ft) = go(
        "ft-rainbow",
        &["--target", "episode", "--eta", "0.5"],
        "d.csv",
    );
    assert!(
        head.contains("--algo ft-rainbow") && head.contains("--eta 0.5 --target episode"),
        "{head}"
    );
    assert!(ft.lines().next().unwrap().contains("ft_fired"), "{ft}");
    let (head, _) = go("dqn", &["--per", "--n-step", "2"], "e.csv");
    assert!(
        head.contains("--algo dqn ") && head.contains("# dqn+per+n2"),
        "{head}"
    );
}

/// One gradient step with Rainbow's arithmetic against PyTorch (`scripts/torch_rainbow_fixtures.py`):
/// C51's target distribution (double or not), the per-atom dueling head, per-sample n-step
/// discounts, importance weights, the weighted loss, the per-sample errors that set priorities,
/// clipping and Adam.
#[test]
fn one_rainbow_gradient_step_matches_pytorch() {
    use crate::nn::params_from_torch;
    use ftql::learn::deep::dqn::{Trainer, net_spec};
    use ftql::learn::deep::replay::Batch;
    let text = std::fs::read_to_string(crate::common::data("torch_rainbow.json")).unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    for c in v["cases"].as_array().unwrap() {
        let name = c["name"].as_str().unwrap();
        let actions: Vec<usize> = c["actions"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| a.as_u64().unwrap() as usize)
            .collect();
        let cfg = DeepConfig {
            c51: c["c51"].as_bool().unwrap(),
            double: c["double"].as_bool().unwrap(),
            dueling: c["dueling"].as_bool().unwrap(),
            atoms: c["atoms"].as_u64().unwrap() as u32,
            v_min: c["v_min"].as_f64().unwrap(),
            v_max: c["v_max"].as_f64().unwrap(),
            per: true,
            net: vec![6, 5],
            batch_size: actions.len(),
            lr: 4e-3,
            adam_eps: 1e-8,
            max_grad_norm: 10.0,
            ..DeepConfig::zoo()
        };
        cfg.validate().unwrap();
        let spec = net_spec(&cfg);
        let mut tr = Trainer::new(params_from_torch(&spec, &c["online"]), &cfg);
        tr.target = params_from_torch(&spec, &c["target"]);
        let mut b = Batch::new(cfg.batch_size);
        b.obs = floats(&c["obs"]);
        b.next_obs = floats(&c["next_obs"]);
        b.actions = actions;
        b.rewards = floats(&c["rewards"]);
        b.dones = floats(&c["dones"]);
        b.discounts = floats(&c["discounts"]);
        b.weights = floats(&c["weights"]);
        b.weighted = true;
        let st = tr.step(&b, None);
        let want_loss = c["loss"].as_f64().unwrap() as f32;
        assert_close(&format!("{name}: loss"), &[st.loss], &[want_loss], 1e-5);
        assert_close(
            &format!("{name}: errors"),
            tr.errors(),
            &floats(&c["errors"]),
            1e-5,
        );
        let norm = c["grad_norm"].as_f64().unwrap() as f32;
        assert_close(
            &format!("{name}: grad norm"),
            &[st.grad_norm],
            &[norm],
            1e-5,
        );
        let want = params_from_torch(&spec, &c["after"]);
        assert_close(
            &format!("{name}: params after Adam"),
            &tr.params,
            &want,
            1e-5,
        );
    }
}

/// Greedy evaluation under docs#perturbations's perturbations (Table 2's robustness): a study file's runs.csv
/// has the columns for tabular and deep variants; a tabular row is the evaluation of the table the
/// scalar reference learns for that seed, a deep row the one `ftql run` prints.
#[test]
fn robustness_columns_in_a_study_match_the_learners() {
    use crate::common::{ftql, stderr};
    use ftql::learn::robustness::evaluate_table;
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("rob.toml");
    std::fs::write(
        &file,
        "name = \"rob\"\nseeds = 2\n[defaults]\nrobustness = true\neval_episodes = 15\n\
         [[variant]]\nname = \"QL\"\nalgo = \"ql\"\nepisodes = 400\n\
         [[variant]]\nname = \"Rainbow\"\nalgo = \"rainbow\"\nnet = [8]\natoms = 11\ntotal_steps = 900\n\
         learning_starts = 300\nbatch_size = 16\nbuffer_size = 300\n",
    )
    .unwrap();
    let out = dir.path().join("out");
    let o = ftql(&[
        "study",
        "--config",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("{name}"))
    };
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 4);
    let ql = ftql::learn::LearnerConfig {
        episodes: 400,
        eval_episodes: 15,
        robustness: true,
        ..Default::default()
    };
    for r in &rows {
        for name in [
            "eval_success_rate",
            "eval_success_action_noise",
            "eval_success_gravity",
        ] {
            let v: f64 = r[col(name)].parse().unwrap();
            assert!((0.0..=1.0).contains(&v), "{name} {v}");
        }
        if r[0] == "QL" {
            let seed: u64 = r[1].parse().unwrap();
            let e = evaluate_table(&ql, &ftql::engine::scalar::run(&ql, seed).q, seed);
            assert_eq!(
                r[col("eval_mean_return")].parse::<f64>().unwrap(),
                e.mean_return
            );
            let rs = e.robust_success.unwrap();
            assert_eq!(r[col("eval_success_force")].parse::<f64>().unwrap(), rs[2]);
        }
    }
    // Robustness without evaluation episodes is refused by name.
    let o = ftql(&[
        "run",
        "--algo",
        "dqn",
        "--robustness",
        "--eval-episodes",
        "0",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--robustness"), "{}", stderr(&o));
}
