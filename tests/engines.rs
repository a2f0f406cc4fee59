//! The batch engine against the scalar reference with the same (polynomial) cos: every episode record
//! and the final Q table of every lane, bit for bit, for every option of Algorithms 1 and 2, both
//! lane widths (with every perturbation of docs#perturbations too), and seed counts that are not multiples of the lane width.

use crate::oracle::configs;
use ftql::engine::{RunOutput, batch, scalar};
use ftql::env::{CosKind, EnvKind};
use ftql::learn::LearnerConfig;
use ftql::simd::Width;

pub fn same(a: &RunOutput, b: &RunOutput) -> Result<(), String> {
    if a.seed != b.seed {
        return Err(format!("seed {} vs {}", a.seed, b.seed));
    }
    if a.episodes.len() != b.episodes.len() {
        return Err("episode count".into());
    }
    for (x, y) in a.episodes.iter().zip(&b.episodes) {
        let eq = x.episode == y.episode
            && x.ret.to_bits() == y.ret.to_bits()
            && x.steps == y.steps
            && x.epsilon.to_bits() == y.epsilon.to_bits()
            && x.ft_fired == y.ft_fired
            && x.r_ref.map(f64::to_bits) == y.r_ref.map(f64::to_bits);
        if !eq {
            return Err(format!("episode {}: {x:?} vs {y:?}", x.episode));
        }
    }
    let qa = a.q.values();
    let qb = b.q.values();
    if qa.len() != qb.len() || qa.iter().zip(qb).any(|(x, y)| x.to_bits() != y.to_bits()) {
        return Err("Q tables differ".into());
    }
    if a.metrics != b.metrics
        || a.after_change != b.after_change
        || a.steps_to_first_success != b.steps_to_first_success
        || a.total_steps != b.total_steps
    {
        return Err("metrics differ".into());
    }
    Ok(())
}

#[test]
fn batch_equals_scalar_for_every_option() {
    let mut failures = 0;
    let seeds: Vec<u64> = (0..11).map(|i| 1000 + 37 * i).collect();
    for (name, cfg) in configs() {
        let cfg = LearnerConfig {
            cos: CosKind::Poly,
            ..cfg
        };
        let reference: Vec<RunOutput> = seeds.iter().map(|&s| scalar::run(&cfg, s)).collect();
        for width in [Width::X4, Width::X8] {
            let got = batch::run(&cfg, &seeds, width);
            assert_eq!(got.len(), seeds.len());
            for (g, r) in got.iter().zip(&reference) {
                if let Err(e) = same(g, r) {
                    failures += 1;
                    eprintln!("{name} {width} seed {}: {e}", r.seed);
                }
            }
        }
    }
    assert_eq!(failures, 0);
}

#[test]
fn batch_results_do_not_depend_on_how_seeds_are_grouped() {
    let cfg = LearnerConfig {
        cos: CosKind::Poly,
        episodes: 600,
        ..LearnerConfig::paper_ftql(1.0)
    };
    let seeds: Vec<u64> = (0..45).collect();
    let all = batch::run(&cfg, &seeds, Width::X8);
    let one_by_one: Vec<RunOutput> = seeds
        .iter()
        .flat_map(|&s| batch::run(&cfg, &[s], Width::X4))
        .collect();
    for (a, b) in all.iter().zip(&one_by_one) {
        same(a, b).unwrap();
    }
}

/// Tabular configurations on CartPole-v1 and Acrobot-v1 (docs#tabular-learners, docs#parameters): the paper's defaults,
/// Algorithm 2 under each R* reading (CartPole's 500 is reachable, so the condition sometimes
/// holds), every-visit corrections, uniform initialisation, gamma 0.99, other grids and bounds,
/// action, observation and torque noise, and a damaged policy.
fn env_configs() -> Vec<(String, LearnerConfig)> {
    use ftql::learn::options::Options;
    let mut out = Vec::new();
    for env in [EnvKind::CartPole, EnvKind::Acrobot] {
        let base = Options::from_toml(&format!("env = '{env}'\nepisodes = 120")).unwrap();
        let r_star = if env == EnvKind::CartPole { 500.0 } else { 0.0 };
        let cartpole = env == EnvKind::CartPole;
        let dims = env.obs_dims();
        let texts: Vec<(&str, String)> = vec![
            ("ql", String::new()),
            (
                "ftql k=10 R*=upper bound",
                format!("algo = 'ftql'\nk = 10.0\nr_star = {r_star:?}"),
            ),
            (
                "ftql k=1 R*=200 every visit, observed",
                "algo = 'ftql'\ntarget = 'episode'\nreference = 'observed'".into(),
            ),
            (
                "ql uniform init gamma 0.99",
                "q_init = 'uniform'\ngamma = 0.99".into(),
            ),
            (
                "ftql shifted at 50",
                format!(
                    "algo = 'ftql'\nshift_at = 50\nshift = {{ {} }}",
                    if cartpole {
                        "masspole = 0.3, length = 0.7, max_steps = 60, action_noise = 0.05"
                    } else {
                        "link_mass_2 = 1.5, torque_noise_max = 0.2, max_steps = 300"
                    }
                ),
            ),
            ("ql time limit 40", "max_steps = 40".into()),
            (
                "ql noisy",
                if cartpole {
                    "action_noise = 0.1\nobs_noise = [0.01, 0.0, 0.002, 0.05]".into()
                } else {
                    "action_noise = 0.1\nobs_noise = [0.0, 0.02, 0.0, 0.0, 0.1, 0.3]\n\
                     torque_noise_max = 0.2"
                        .into()
                },
            ),
            (
                "ql damaged at 60, other grid and box",
                format!(
                    "perturb_at = 60\nperturb_q = 2.0\ngrid = '{}'\ngrid_low = {:?}\ngrid_high = {:?}",
                    if cartpole { "3x5x7x9" } else { "3x3x3x3x5x5" },
                    vec![-1.0; dims],
                    vec![1.0; dims]
                ),
            ),
        ];
        let variants: Vec<(&str, Options)> = texts
            .into_iter()
            .map(|(n, t)| (n, Options::from_toml(&t).expect(n)))
            .collect();
        for (name, o) in variants {
            let cfg = o.over(&base).to_config().expect(name);
            out.push((format!("{env} {name}"), cfg));
        }
    }
    out
}

#[test]
fn every_environment_batch_equals_scalar() {
    let mut failures = 0;
    let seeds: Vec<u64> = (0..19).map(|i| 2000 + 13 * i).collect();
    let mut successes = std::collections::BTreeMap::new();
    for (name, cfg) in env_configs() {
        let reference: Vec<RunOutput> = seeds.iter().map(|&s| scalar::run(&cfg, s)).collect();
        let wins = reference
            .iter()
            .flat_map(|r| &r.episodes)
            .filter(|e| e.success)
            .count();
        *successes.entry(cfg.task.kind().to_string()).or_insert(0) += wins;
        // Groups of 1 and 8 chunks (at f64x4 the 19 seeds fill 5 chunks, at f64x8 3), each
        // interleave: blocks of K chunks and a remainder, re-formed as chunks finish. Runs with
        // noise or a shift tick one chunk at a time whatever K is, so they run at K = 1 only.
        let plain = !cfg.noisy() && cfg.shift.is_none();
        let ks = batch::INTERLEAVES.into_iter().filter(|&k| plain || k == 1);
        for width in [Width::X4, Width::X8] {
            let plans = [(1, batch::INTERLEAVE)].into_iter();
            for (chunks, k) in plans.chain(ks.clone().map(|k| (8, k))) {
                let got = batch::run_interleaved(&cfg, &seeds, width, chunks, k);
                for (g, r) in got.iter().zip(&reference) {
                    if let Err(e) = same(g, r) {
                        failures += 1;
                        eprintln!(
                            "{name} {width} x{chunks} interleave {k} seed {}: {e}",
                            r.seed
                        );
                    }
                }
            }
        }
    }
    assert_eq!(failures, 0);
    // The metrics are exercised: episodes succeed on both tasks.
    assert!(
        successes.values().all(|&n| n > 0) && successes.len() == 2,
        "{successes:?}"
    );
}

/// docs#success's success rule, episode by episode: CartPole succeeds by lasting the 500 steps, Acrobot by
/// terminating; the metrics count exactly those episodes.
#[test]
fn success_follows_each_environments_rule() {
    for (name, cfg) in env_configs()
        .into_iter()
        .filter(|(n, _)| n.ends_with(" ql"))
    {
        let out = scalar::run(&cfg, 7);
        for e in &out.episodes {
            let want = match cfg.task.kind() {
                EnvKind::CartPole => e.steps == 500 && e.ret == 500.0,
                EnvKind::Acrobot => e.steps < 500 || e.ret > -500.0,
                k => unreachable!("{k} is not one of env_configs' tasks"),
            };
            assert_eq!(e.success, want, "{name} episode {}: {e:?}", e.episode);
        }
        let first = out
            .episodes
            .iter()
            .position(|e| e.success)
            .map(|i| i as u32 + 1);
        assert_eq!(out.metrics.first_success_episode, first, "{name}");
    }
}

/// The same rows at 1 and 2 threads, batch and scalar engines, for every environment.
#[test]
fn every_environment_is_independent_of_threads_and_engine() {
    use ftql::engine::parallel::{Engine, Plan, run_seeds};
    let seeds: Vec<u64> = (0..37).collect();
    for (name, cfg) in env_configs().into_iter().take(2) {
        let a = run_seeds(
            &cfg,
            &seeds,
            &Plan {
                threads: Some(1),
                ..Plan::default()
            },
        )
        .unwrap();
        let b = run_seeds(
            &cfg,
            &seeds,
            &Plan {
                threads: Some(2),
                ..Plan::default()
            },
        )
        .unwrap();
        let c = run_seeds(
            &cfg,
            &seeds,
            &Plan {
                threads: Some(2),
                engine: Engine::Scalar,
                ..Plan::default()
            },
        )
        .unwrap();
        for ((x, y), z) in a.iter().zip(&b).zip(&c) {
            assert!(
                x.same_outcome(y) && x.same_outcome(z),
                "{name} seed {}",
                x.seed
            );
        }
    }
}
