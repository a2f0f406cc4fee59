//! The toy-text tasks against Gymnasium 1.4 (tests/data/toy-text-*, made by
//! scripts/toy_text_fixtures.py): the model equals `env.P` outcome for outcome, trajectories
//! after `reset(seed)` equal Gymnasium's bit for bit (numpy's PCG64 draws), and Q* equals a numpy
//! value iteration on `env.P` to 1e-9.

use ftql::env::Environment;
use ftql::env::cliffwalking::{CliffWalking, CliffWalkingSlippery};
use ftql::env::discrete::{DiscreteTask, gym_episode};
use ftql::env::frozenlake::{FrozenLake, FrozenLake8x8};
use ftql::env::taxi::Taxi;
use ftql::grid::Grid;
use ftql::learn::qfile::from_npy_for;
use ftql::learn::tabular::exact::value_iteration;
use std::collections::BTreeMap;

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data");

fn rows(file: &str) -> Vec<BTreeMap<String, String>> {
    csv_maps(&std::path::Path::new(DATA).join(file))
}

/// A CSV file's rows as column -> cell maps (ftql's files and the fixtures: no quoted commas;
/// the fixtures' `#` lines say what made them).
fn csv_maps(path: &std::path::Path) -> Vec<BTreeMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .map(|l| {
            head.iter()
                .cloned()
                .zip(l.split(',').map(String::from))
                .collect()
        })
        .collect()
}

/// Each fixture variant: its name and a check run on the task it names.
fn each_variant(mut f: impl FnMut(&str, &dyn Fn(&mut dyn FnMut(&dyn Task)))) {
    let lake_dry = FrozenLake {
        is_slippery: false,
        ..FrozenLake::default()
    };
    let lake_custom = FrozenLake {
        success_rate: 0.75,
        reward_goal: 2.0,
        reward_hole: -1.0,
        reward_frozen: -0.01,
        ..FrozenLake::default()
    };
    let lake8_dry = FrozenLake8x8 {
        is_slippery: false,
        ..FrozenLake8x8::default()
    };
    let rainy = Taxi {
        is_rainy: true,
        ..Taxi::default()
    };
    let rainy06 = Taxi {
        is_rainy: true,
        rainy_probability: 0.6,
        ..Taxi::default()
    };
    macro_rules! v {
        ($name:literal, $e:expr) => {
            f($name, &|g: &mut dyn FnMut(&dyn Task)| g(&$e))
        };
    }
    v!("frozenlake", FrozenLake::default());
    v!("frozenlake-dry", lake_dry);
    v!("frozenlake-custom", lake_custom);
    v!("frozenlake8x8", FrozenLake8x8::default());
    v!("frozenlake8x8-dry", lake8_dry);
    v!("cliffwalking", CliffWalking::default());
    v!("cliffwalkingslippery", CliffWalkingSlippery::default());
    v!("taxi", Taxi::default());
    v!("taxi-rainy", rainy);
    v!("taxi-rainy-06", rainy06);
}

/// A variant's fixture rows, by seed, in step order.
fn by_seed<'a>(
    all: &'a [BTreeMap<String, String>],
    name: &str,
) -> BTreeMap<u64, Vec<&'a BTreeMap<String, String>>> {
    let mut out: BTreeMap<u64, Vec<_>> = BTreeMap::new();
    for r in all.iter().filter(|r| r["variant"] == name) {
        out.entry(r["seed"].parse().unwrap()).or_default().push(r);
    }
    out
}

/// What the checks need of a task, object-safe.
trait Task {
    fn actions(&self) -> usize;
    fn outcomes(&self, s: usize, a: usize) -> Vec<(f64, usize, f64, bool)>;
    fn states(&self) -> usize;
    fn episode(&self, seed: u64, actions: &[usize]) -> Vec<ftql::env::discrete::GymStep>;
    fn qstar(&self, gamma: f64) -> Vec<f64>;
    fn validate(&self) -> bool;
}

impl<E: Environment<State = [f64; 4]> + DiscreteTask> Task for E {
    fn actions(&self) -> usize {
        E::N_ACTIONS
    }
    fn outcomes(&self, s: usize, a: usize) -> Vec<(f64, usize, f64, bool)> {
        DiscreteTask::outcomes(self, s, a)
            .as_slice()
            .iter()
            .map(|o| (o.prob, o.next, o.reward, o.terminated))
            .collect()
    }
    fn states(&self) -> usize {
        DiscreteTask::states(self)
    }
    fn episode(&self, seed: u64, actions: &[usize]) -> Vec<ftql::env::discrete::GymStep> {
        gym_episode(self, seed, actions).unwrap()
    }
    fn qstar(&self, gamma: f64) -> Vec<f64> {
        value_iteration(self, E::N_ACTIONS, gamma, 1e-10).unwrap().q
    }
    fn validate(&self) -> bool {
        Environment::validate(self).is_ok()
    }
}

#[test]
fn the_model_is_gymnasiums_env_p_outcome_for_outcome() {
    let all = rows("toy-text-P.csv");
    let mut checked = 0;
    each_variant(|name, with| {
        let mine: Vec<_> = all.iter().filter(|r| r["variant"] == name).collect();
        assert!(!mine.is_empty(), "{name}: no rows");
        with(&mut |t| {
            assert!(t.validate(), "{name}");
            let mut k = 0;
            for s in 0..t.states() {
                for a in 0..t.actions() {
                    for (i, o) in t.outcomes(s, a).into_iter().enumerate() {
                        let r = mine[k];
                        let at = format!("{name} s={s} a={a} #{i}");
                        assert_eq!(
                            (
                                r["state"].parse::<usize>().unwrap(),
                                r["action"].parse().unwrap()
                            ),
                            (s, a),
                            "{at}: outcome count differs"
                        );
                        assert_eq!(r["index"].parse::<usize>().unwrap(), i, "{at}");
                        assert_eq!(
                            r["prob"].parse::<f64>().unwrap().to_bits(),
                            o.0.to_bits(),
                            "{at}"
                        );
                        assert_eq!(r["next"].parse::<usize>().unwrap(), o.1, "{at}");
                        assert_eq!(r["reward"].parse::<f64>().unwrap(), o.2, "{at}");
                        assert_eq!(r["terminated"] == "1", o.3, "{at}");
                        k += 1;
                    }
                }
            }
            assert_eq!(k, mine.len(), "{name}: Gymnasium has more outcomes");
            checked += 1;
        });
    });
    assert_eq!(checked, 10);
}

#[test]
fn trajectories_after_a_seeded_reset_are_gymnasiums() {
    let all = rows("toy-text-gymnasium.csv");
    let mut episodes = 0;
    let (mut holes, mut cliffs, mut illegal, mut truncated, mut slips) = (0, 0, 0, 0, 0);
    each_variant(|name, with| {
        let by_seed = by_seed(&all, name);
        assert!(by_seed.len() >= 10, "{name}");
        with(&mut |t| {
            for (&seed, gym) in &by_seed {
                let actions: Vec<usize> = gym[1..]
                    .iter()
                    .map(|r| r["action"].parse().unwrap())
                    .collect();
                let mine = t.episode(seed, &actions);
                assert_eq!(mine.len(), gym.len(), "{name} seed {seed}");
                for (k, (m, g)) in mine.iter().zip(gym).enumerate() {
                    let at = format!("{name} seed {seed} step {k}");
                    assert_eq!(m.state, g["state"].parse::<usize>().unwrap(), "{at}: state");
                    assert_eq!(
                        m.prob.to_bits(),
                        g["prob"].parse::<f64>().unwrap().to_bits(),
                        "{at}: prob"
                    );
                    if k == 0 {
                        continue;
                    }
                    let reward: f64 = g["reward"].parse().unwrap();
                    assert_eq!(m.reward, reward, "{at}: reward");
                    assert_eq!(m.terminated, g["terminated"] == "1", "{at}: terminated");
                    assert_eq!(m.truncated, g["truncated"] == "1", "{at}: truncated");
                    if !g["action_mask"].is_empty() {
                        let mask: String = Taxi::action_mask(m.state)
                            .iter()
                            .map(|&b| if b { '1' } else { '0' })
                            .collect();
                        assert_eq!(mask, g["action_mask"], "{at}: action_mask");
                    }
                    holes +=
                        (name.starts_with("frozenlake") && m.terminated && reward <= 0.0) as u32;
                    cliffs += (reward == -100.0) as u32;
                    illegal += (reward == -10.0) as u32;
                    truncated += m.truncated as u32;
                    // An outcome of a slippery or rainy move.
                    slips += (m.prob < 0.5) as u32;
                }
                episodes += 1;
            }
        });
    });
    assert_eq!(episodes, 120);
    // The fixtures reach what they are meant to test.
    assert!(
        holes > 5 && cliffs > 5 && illegal > 5 && truncated > 5 && slips > 5,
        "holes {holes}, cliffs {cliffs}, illegal {illegal}, truncated {truncated}, slips {slips}"
    );
}

#[test]
fn qstar_is_numpys_value_iteration_on_env_p_to_1e_9() {
    let mut checked = 0;
    each_variant(|name, with| {
        for gamma in ["0.9", "0.99"] {
            let path = format!("{DATA}/toy-text-qstar-{name}-{gamma}.npy");
            let Ok(bytes) = std::fs::read(&path) else {
                continue;
            };
            with(&mut |t| {
                let grid = Grid::uniform(&[t.states()]).unwrap();
                let numpy = from_npy_for(&bytes, grid, t.actions()).unwrap();
                let mine = t.qstar(gamma.parse().unwrap());
                let d = mine
                    .iter()
                    .zip(&numpy)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                assert!(d <= 1e-9, "{name} gamma {gamma}: |Q - Q_numpy| = {d}");
                checked += 1;
            });
        }
    });
    assert_eq!(checked, 12);
}

/// Algorithms 1 and 2 on every toy-text task: the batch engine's lanes equal the scalar learner
/// (every episode record and the final Q tables, bit for bit) at both widths and every
/// interleave, and the rows do not depend on the thread count.
#[test]
fn lanes_equal_the_scalar_learner_on_every_task() {
    use crate::engines::same;
    use ftql::engine::parallel::{Engine, Plan, run_seeds};
    use ftql::engine::{batch, scalar};
    use ftql::learn::options::Options;
    use ftql::simd::Width;
    let seeds: Vec<u64> = (0..19).map(|i| 300 + 7 * i).collect();
    let mut wins = BTreeMap::new();
    for env in [
        "frozenlake",
        "frozenlake8x8",
        "cliffwalking",
        "cliffwalkingslippery",
        "taxi",
    ] {
        // A shift mid-run: the lanes of a chunk then hold two models (the one-by-one path).
        let shift = if env == "taxi" {
            "algo = 'ftql'\nshift_at = 60\nshift = { is_rainy = 1.0, max_steps = 40 }"
        } else {
            "algo = 'ftql'\nshift_at = 60\nshift = { is_slippery = 1.0, max_steps = 40 }"
        };
        for (name, text) in [
            ("ftql shifted", shift),
            ("ql", ""),
            ("ftql k=10", "algo = 'ftql'\nk = 10.0\nr_star = 0.0"),
            (
                "ftql every visit",
                "algo = 'ftql'\ntarget = 'episode'\nreference = 'observed'",
            ),
            ("ql gamma 0.99 noisy", "gamma = 0.99\naction_noise = 0.1"),
            ("ql time limit 30", "max_steps = 30\nq_init = 'uniform'"),
            // Taxi's hidden state: 2000 states, 500 observations (the lanes' modulo).
            (
                "ql fickle",
                "fickle_passenger = 1.0\nfickle_probability = 0.9",
            ),
        ] {
            if name == "ql fickle" && env != "taxi" {
                continue;
            }
            let o = Options::from_toml(&format!("env = '{env}'\nepisodes = 150\n{text}")).unwrap();
            let cfg = o
                .to_config()
                .unwrap_or_else(|e| panic!("{env} {name}: {e}"));
            let reference: Vec<_> = seeds.iter().map(|&s| scalar::run(&cfg, s)).collect();
            *wins.entry(env).or_insert(0) += reference
                .iter()
                .flat_map(|r| &r.episodes)
                .filter(|e| e.success)
                .count();
            for (width, k) in [Width::X4, Width::X8]
                .into_iter()
                .flat_map(|w| batch::INTERLEAVES.map(|k| (w, k)))
            {
                let lanes = batch::run_interleaved(&cfg, &seeds, width, batch::GROUP_CHUNKS, k);
                for (g, r) in lanes.iter().zip(&reference) {
                    let at = format!("{env} {name} {width} interleave {k} seed {}", r.seed);
                    same(g, r).unwrap_or_else(|e| panic!("{at}: {e}"));
                    // The runs against Q* too: the lanes' tracker sees only the states whose
                    // greedy action moved, the scalar one every visit (docs#exact-values).
                    assert_eq!(g.exact, r.exact, "{at}");
                    assert_eq!(g.exact_curve, r.exact_curve, "{at}");
                }
            }
            let plan = |threads, engine| Plan {
                threads: Some(threads),
                engine,
                ..Plan::default()
            };
            let one = run_seeds(&cfg, &seeds, &plan(1, Engine::Batch)).unwrap();
            let two = run_seeds(&cfg, &seeds, &plan(2, Engine::Batch)).unwrap();
            for (a, b) in one.iter().zip(&two) {
                assert!(a.same_outcome(b), "{env} {name} seed {}", a.seed);
            }
        }
    }
    assert!(
        wins.values().all(|&n| n > 0),
        "every task has successes: {wins:?}"
    );
}

/// The tracker and Lemma 1's columns by hand (docs#exact-values).
#[test]
fn optimality_lemma_1_and_the_best_return_by_hand() {
    use ftql::env::discrete::DiscreteTask;
    use ftql::learn::tabular::exact::{Lemma1, Tracker, best_return};
    let lake = FrozenLake {
        is_slippery: false,
        ..FrozenLake::default()
    };
    let sol = value_iteration(&lake, 4, 0.9, 1e-12).unwrap();
    // Q*'s own greedy policy is optimal; the all-zero table's (always left, from the start) is not.
    let mut t = Tracker::default();
    let all = || 0..16;
    t.end_episode(&sol, &lake, &vec![0.0; 64], 1, all());
    t.end_episode(&sol, &lake, &sol.q, 2, all());
    t.end_episode(&sol, &lake, &vec![0.0; 64], 3, all());
    let r = t.finish(&sol, &lake, &vec![0.0; 64]);
    assert_eq!(r.first_optimal_episode, Some(2));
    assert!(!r.stays_optimal && !r.optimal_at_end);
    // Left forever from the start: value 0, and |Q - Q*| is V*(s0) = 0.9^5 at the start.
    assert_eq!(r.policy_value, 0.0);
    assert!((r.q_distance - sol.q.iter().copied().fold(0.0, f64::max)).abs() < 1e-12);
    let r = t.finish(&sol, &lake, &sol.q);
    assert!((r.policy_value - 0.9f64.powi(5)).abs() < 1e-12 && r.q_distance == 0.0);
    // The goal's state and the holes are never updated: not reachable.
    assert!(!sol.reachable[15] && !sol.reachable[5] && sol.reachable[14]);
    assert_eq!(DiscreteTask::states(&lake), 16);
    // Lemma 1: V0 = (0 - 1)^2 / 2, T = 0.5^0.5 / (1 * 0.5) = 1.414 episodes after the first.
    let l = Lemma1::of(&[0.0, 0.0, 1.0], 1.0, 1.0, 0.5);
    assert!((l.bound - 2f64.sqrt()).abs() < 1e-12);
    assert_eq!((l.reached, l.met), (Some(3), false));
    assert!(Lemma1::of(&[0.0, 1.0], 1.0, 1.0, 0.5).met);
    assert_eq!(Lemma1::of(&[0.0, 0.5], 1.0, 1.0, 0.5).reached, None);
    // The best returns: the goal (1), the 13-step path (-13), and Taxi from R to Y: pick up,
    // four moves south, drop off (-1 - 4 + 20).
    assert_eq!(best_return(&FrozenLake8x8::default(), 4, 200), 1.0);
    assert_eq!(best_return(&CliffWalking::default(), 4, 1000), -13.0);
    assert_eq!(
        best_return(&CliffWalkingSlippery::default(), 4, 1000),
        -13.0
    );
    assert_eq!(best_return(&Taxi::default(), 6, 200), 15.0);
    // Within the time limit, a paying cycle is paid for: 99 frozen tiles at 0.1, then the goal
    // on the last step (the goal is 6 moves away, an even number, so a back-and-forth fills the
    // rest); 5 steps cannot reach the goal, 6 can.
    let paying = FrozenLake {
        is_slippery: false,
        reward_frozen: 0.1,
        ..FrozenLake::default()
    };
    assert!((best_return(&paying, 4, 100) - 10.9).abs() < 1e-12);
    assert_eq!(best_return(&lake, 4, 5), 0.0);
    assert_eq!(best_return(&lake, 4, 6), 1.0);
}

/// docs#exact-values at reward scales and discounts no study used, against Gymnasium's own
/// `env.P` solved by numpy with linear solves (scripts/exact_scales_fixture.py): V* to a
/// millionth of its size, the optimum of the task cut at its time limit, the best return within
/// it; a run's tolerance relative to the values below 1, and value iteration refusing what doubles
/// cannot give.
#[test]
fn the_exact_optimum_at_every_scale() {
    let text = std::fs::read_to_string(format!("{DATA}/exact-scales.json")).unwrap();
    let doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    let cases = doc["cases"].as_array().unwrap();
    for c in cases {
        let f = |k: &str| c[k].as_f64().unwrap();
        let (goal, hole, frozen) = (f("reward_goal"), f("reward_hole"), f("reward_frozen"));
        if c["env"] == "FrozenLake8x8-v1" {
            let lake = FrozenLake8x8 {
                reward_goal: goal,
                reward_hole: hole,
                reward_frozen: frozen,
                ..FrozenLake8x8::default()
            };
            exact_case(&lake, c);
        } else {
            let lake = FrozenLake {
                reward_goal: goal,
                reward_hole: hole,
                reward_frozen: frozen,
                ..FrozenLake::default()
            };
            exact_case(&lake, c);
        }
    }
    assert_eq!(cases.len(), 7);
}

fn exact_case<T: DiscreteTask>(lake: &T, c: &serde_json::Value) {
    use ftql::learn::tabular::exact::{RUN_TOL, best_return, finite_horizon};
    let f = |k: &str| c[k].as_f64().unwrap();
    let vec = |k: &str| -> Vec<f64> {
        c[k].as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let (goal, gamma, horizon) = (f("reward_goal"), f("gamma"), f("horizon") as u32);
    let at = format!(
        "{} goal {goal} frozen {} gamma {gamma}",
        c["env"],
        f("reward_frozen")
    );
    let scale = goal.max(f("reward_frozen")) / (1.0 - gamma);
    let near = |a: &[f64], b: &[f64], rel: f64| {
        let d = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(
            d <= rel * scale,
            "{at}: |ftql - numpy| = {d:e}, scale {scale:e}"
        );
    };
    let sol = match value_iteration(lake, 4, gamma, RUN_TOL) {
        Ok(sol) => {
            // Relative below 1: a tenth of a billionth of the values' scale, not an absolute
            // 1e-10 that every value of a 1e-10 task lies within.
            let rel = sol.tol / (RUN_TOL * scale.min(1.0));
            assert!((rel - 1.0).abs() < 1e-12, "{at}: tol {}", sol.tol);
            // The all-zero table's greedy policy (always left) never reaches the goal.
            assert!(!sol.is_optimal(lake, &vec![0.0; sol.q.len()]), "{at}");
            assert!(sol.is_optimal(lake, &sol.q), "{at}");
            sol
        }
        Err(e) => {
            // Only at 1e8, where doubles round values of 1e7 by 1e-9 and more.
            assert!(goal >= 1e8, "{at}: {e}");
            assert!(e.to_string().contains("rounding of doubles"), "{at}: {e}");
            let sol = value_iteration(lake, 4, gamma, 1e-3).unwrap();
            assert_eq!(sol.tol, 1e-3, "{at}");
            // Q*'s own greedy policy, ties computed apart by rounding included, is optimal.
            assert!(sol.is_optimal(lake, &sol.q), "{at}");
            sol
        }
    };
    near(&sol.v, &vec("v_star"), 1e-9);
    let fh = finite_horizon(lake, 4, gamma, horizon);
    near(&fh.v, &vec("v_horizon"), 1e-9);
    // The time limit costs: the cut task's optimum lies below the discounted one's.
    assert!(fh.v_start <= sol.v_start + sol.tol, "{at}");
    let best = best_return(lake, 4, f("max_steps") as u32);
    assert!(
        (best - f("best_return")).abs() <= 1e-12 * best.abs(),
        "{at}: {best}"
    );
}

/// The runs against Q* are the same on both engines and at any thread count, and a learner on
/// deterministic CliffWalking finds the optimal path.
#[test]
fn exact_columns_agree_between_engines() {
    use ftql::engine::{batch, scalar};
    use ftql::learn::options::Options;
    use ftql::simd::Width;
    for env in ["cliffwalking", "frozenlake", "taxi"] {
        let o =
            Options::from_toml(&format!("env = '{env}'\nepisodes = 400\ngamma = 0.99")).unwrap();
        let cfg = o.to_config().unwrap();
        let seeds: Vec<u64> = (0..9).collect();
        let reference: Vec<_> = seeds.iter().map(|&s| scalar::run(&cfg, s)).collect();
        for (g, r) in batch::run(&cfg, &seeds, Width::X8).iter().zip(&reference) {
            assert!(r.exact.is_some(), "{env}");
            assert_eq!(g.exact, r.exact, "{env} seed {}", r.seed);
            assert_eq!(g.exact_curve, r.exact_curve, "{env} seed {}", r.seed);
        }
        // The curve: a point every 400 / 50 = 8 episodes, the last at the end of the run and
        // equal to the run's final columns.
        for r in &reference {
            let c = &r.exact_curve;
            let eps: Vec<u32> = c.iter().map(|p| p.episode).collect();
            assert_eq!(eps, (1..=50).map(|k| 8 * k).collect::<Vec<_>>(), "{env}");
            let (last, ex) = (c[49], r.exact.unwrap());
            assert_eq!(last.q_distance, ex.q_distance, "{env}");
            assert_eq!(last.policy_value, ex.policy_value, "{env}");
        }
        if env == "cliffwalking" {
            assert!(
                reference
                    .iter()
                    .all(|r| r.exact.unwrap().first_optimal_episode.is_some())
            );
        }
    }
}

/// `ftql run --seeds N --out` rows carry the columns against Q* (and Lemma 1's for Algorithm 2)
/// that a study's runs.csv has, with the same values for the same runs.
#[test]
fn run_rows_carry_the_exact_columns_of_a_study() {
    use crate::common::{ftql, stderr};
    use ftql::learn::tabular::exact::ExactRow;
    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("s.toml");
    std::fs::write(
        &study,
        "name = \"s\"\nseeds = 4\n[defaults]\nenv = \"cliffwalking\"\nepisodes = 120\n[cross]\n\
         a = [ { label = \"QL\", algo = \"ql\" }, { label = \"FT\", algo = \"ftql\", k = 1.0, r_star = -13.0 } ]\n",
    )
    .unwrap();
    let out = dir.path().join("out");
    let o = ftql(&[
        "study",
        "--config",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let studied = csv_maps(&out.join("runs.csv"));
    for (label, algo, lemma) in [
        ("QL", &["--algo", "ql"][..], false),
        (
            "FT",
            &["--algo", "ftql", "--k", "1", "--r-star", "-13"][..],
            true,
        ),
    ] {
        let csv = dir.path().join(format!("{label}.csv"));
        let mut args = vec![
            "run",
            "--env",
            "cliffwalking",
            "--episodes",
            "120",
            "--seeds",
            "4",
            "--out",
            csv.to_str().unwrap(),
        ];
        args.extend(algo);
        let o = ftql(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let run = csv_maps(&csv);
        let want: Vec<_> = studied.iter().filter(|r| r["variant"] == label).collect();
        assert_eq!(run.len(), 4);
        assert_eq!(want.len(), 4);
        // Lemma 1's columns only for Algorithm 2.
        assert_eq!(run[0].contains_key("lemma1_bound_best"), lemma, "{label}");
        for (r, w) in run.iter().zip(&want) {
            assert_eq!(r["seed"], w["seed"]);
            for col in ExactRow::header(lemma) {
                assert_eq!(r[&col], w[&col], "{label} seed {} column {col}", r["seed"]);
            }
        }
        assert!(
            run.iter().any(|r| !r["first_optimal_episode"].is_empty()),
            "{label}"
        );
    }
}

/// `ftql solve`, `ftql replay --seed` and the refusals, as a user runs them.
#[test]
fn solve_replay_and_bad_input_from_the_command_line() {
    use crate::common::{ftql, stderr, stdout};
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("qstar.npy");
    let o = ftql(&[
        "solve",
        "--env",
        "Taxi-v4",
        "--gamma",
        "0.99",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("500 states x 6 actions"), "{text}");
    assert_eq!(
        text.lines()
            .filter(|l| l.contains(",0.0033333333333333335,"))
            .count(),
        300
    );
    let bytes = std::fs::read(&out).unwrap();
    let q = from_npy_for(&bytes, Grid::uniform(&[500]).unwrap(), 6).unwrap();
    let numpy = std::fs::read(format!("{DATA}/toy-text-qstar-taxi-0.99.npy")).unwrap();
    let numpy = from_npy_for(&numpy, Grid::uniform(&[500]).unwrap(), 6).unwrap();
    assert!(q.iter().zip(&numpy).all(|(a, b)| (a - b).abs() <= 1e-9));
    // Gymnasium's trajectory of fixture seed 3 on the rainy-free taxi.
    let gym = rows("toy-text-gymnasium.csv");
    let mine: Vec<_> = gym
        .iter()
        .filter(|r| r["variant"] == "taxi" && r["seed"] == "3")
        .collect();
    let acts: Vec<&str> = mine[1..].iter().map(|r| r["action"].as_str()).collect();
    let o = ftql(&[
        "replay",
        "--env",
        "taxi",
        "--seed",
        "3",
        "--actions",
        &acts.join(","),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let lines: Vec<String> = stdout(&o).lines().skip(1).map(String::from).collect();
    assert_eq!(lines.len(), mine.len());
    for (l, r) in lines.iter().zip(&mine) {
        let want = format!(
            "{},{},{},{},{},{},{}",
            r["step"],
            r["action"],
            r["state"],
            r["reward"],
            r["terminated"],
            r["truncated"],
            r["prob"]
        );
        assert_eq!(l, &want);
    }
    for (args, says) in [
        (vec!["solve", "--env", "taxi", "--gamma", "1.5"], "--gamma"),
        (vec!["solve", "--env", "cartpole"], "known finite model"),
        (
            vec!["run", "--env", "frozenlake", "--grid", "4x4"],
            "one row per state",
        ),
        (
            vec!["run", "--env", "frozenlake", "--map-name", "5x5"],
            "map-name",
        ),
        (
            vec!["run", "--env", "frozenlake", "--is-slippery", "2"],
            "true or false (or 1, 0)",
        ),
        (
            vec!["run", "--env", "frozenlake", "--success-rate", "true"],
            "'true' is not a number",
        ),
        (
            vec!["run", "--env", "taxi", "--start-low", "0"],
            "start distribution",
        ),
        (
            vec![
                "run",
                "--env",
                "taxi",
                "--algo",
                "dqn",
                "--obs-scale",
                "unit",
            ],
            "one-hot",
        ),
        (
            vec!["run", "--env", "taxi", "--algo", "dqn", "--is-rainy", "1"],
            "is-rainy",
        ),
        (vec!["replay", "--env", "taxi", "--actions", "0"], "--seed"),
        (
            vec!["replay", "--env", "taxi", "--seed", "1", "--actions", "7"],
            "allowed actions are 0..5",
        ),
    ] {
        let o = ftql(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(says), "{args:?}: {}", stderr(&o));
        assert!(stdout(&o).is_empty(), "{args:?}");
    }
}

/// The deep learners on the toy-text tasks: the network's input is the state's one-hot vector
/// (docs#toy-text), the run the same at 1 and 2 threads, and the saved model's Q values those of
/// the network on that vector, computed here by hand from its tensors in f64.
#[test]
fn deep_learners_take_one_hot_states() {
    use crate::common::{ftql, stderr, stdout};
    let dir = tempfile::tempdir().unwrap();
    for (env, algo, states) in [
        ("frozenlake", "dqn", 16),
        ("frozenlake8x8", "rainbow", 64),
        ("cliffwalking", "double-dqn", 48),
        ("taxi", "ft-dqn", 500),
    ] {
        let model = dir.path().join(format!("{env}.safetensors"));
        let m = model.to_str().unwrap().to_string();
        let run = |threads: &str, save: bool| {
            let mut args = vec![
                "run",
                "--algo",
                algo,
                "--env",
                env,
                "--total-steps",
                "1500",
                "--learning-starts",
                "200",
                "--net",
                "8",
                // CliffWalking has no time limit: a greedy policy that never reaches the goal
                // would walk to the engines' cap of 10^6 steps.
                "--eval-episodes",
                if env == "cliffwalking" { "0" } else { "3" },
                "--threads",
                threads,
            ];
            if save {
                args.extend(["--save-model", m.as_str()]);
            } else {
                args.extend(["--seeds", "2"]);
            }
            let o = ftql(&args);
            assert!(o.status.success(), "{env} {algo}: {}", stderr(&o));
            // Every line but the wall clock's and the command as given (its --threads).
            stdout(&o)
                .lines()
                .filter(|l| !l.contains("steps/s") && !l.starts_with("ftql run "))
                .map(String::from)
                .collect::<Vec<_>>()
        };
        assert_eq!(run("1", false), run("2", false), "{env} {algo}");
        run("1", true);
        let bytes = std::fs::read(&model).unwrap();
        let m = ftql::learn::deep::model::Model::from_bytes(&bytes).unwrap();
        let mut policy = m.policy();
        assert_eq!(policy.obs_dim(), 1);
        let obs: Vec<f32> = (0..states).map(|s| s as f32).collect();
        let q = policy.q_values(&obs);
        let na = policy.actions();
        let t = m.tensors();
        let get = |k: &str| {
            t.iter()
                .find(|x| x.name == k)
                .unwrap_or_else(|| panic!("{k}"))
        };
        let w1 = get("trunk.0.weight");
        assert_eq!(
            w1.shape,
            vec![8, states],
            "{env}: the first layer takes the one-hot vector"
        );
        let (w1, b1) = (&w1.data, &get("trunk.0.bias").data);
        if algo == "rainbow" {
            continue; // C51's head: checked through the shape only
        }
        let (wh, bh) = (&get("head.weight").data, &get("head.bias").data);
        for s in 0..states {
            // W1 times the one-hot vector of s is W1's column s.
            let h: Vec<f64> = (0..8)
                .map(|i| (w1[i * states + s] as f64 + b1[i] as f64).max(0.0))
                .collect();
            for a in 0..na {
                let want: f64 =
                    (0..8).map(|i| wh[a * 8 + i] as f64 * h[i]).sum::<f64>() + bh[a] as f64;
                let got = q[s * na + a] as f64;
                assert!(
                    (got - want).abs() <= 1e-5 * (1.0 + want.abs()),
                    "{env} s {s} a {a}: {got} {want}"
                );
            }
        }
    }
}

/// Taxi's fickle passenger: Gymnasium's trajectories, bit for bit, with the destination changes
/// they contain (the fixtures pick the passenger up whenever that is legal); the learners' model
/// of 2000 states agrees with them in law (each change goes to one of the three other stands).
#[test]
fn a_fickle_passenger_changes_destination_as_gymnasiums() {
    use ftql::env::taxi::decode;
    let all = rows("toy-text-gymnasium.csv");
    let mut changes = 0;
    for (name, fickle_probability, is_rainy) in [
        ("taxi-fickle", 0.3, false),
        ("taxi-fickle-1", 1.0, false),
        ("taxi-fickle-rainy", 0.7, true),
    ] {
        let env = Taxi {
            fickle_passenger: true,
            fickle_probability,
            is_rainy,
            ..Taxi::default()
        };
        assert!(Environment::validate(&env).is_ok());
        let by_seed = by_seed(&all, name);
        assert_eq!(by_seed.len(), 12, "{name}");
        for (&seed, gym) in &by_seed {
            let actions: Vec<usize> = gym[1..]
                .iter()
                .map(|r| r["action"].parse().unwrap())
                .collect();
            let mine = gym_episode(&env, seed, &actions).unwrap();
            assert_eq!(mine.len(), gym.len(), "{name} seed {seed}");
            for (k, (m, g)) in mine.iter().zip(gym).enumerate() {
                let at = format!("{name} seed {seed} step {k}");
                assert_eq!(m.state, g["state"].parse::<usize>().unwrap(), "{at}: state");
                assert_eq!(m.prob, g["prob"].parse::<f64>().unwrap(), "{at}: prob");
                if k > 0 {
                    assert_eq!(m.reward, g["reward"].parse::<f64>().unwrap(), "{at}");
                    assert_eq!(m.terminated, g["terminated"] == "1", "{at}");
                    assert_eq!(m.truncated, g["truncated"] == "1", "{at}");
                    changes += (decode(m.state).3 != decode(mine[k - 1].state).3) as u32;
                }
            }
        }
    }
    assert!(changes >= 10, "destination changes exercised: {changes}");
    // The learners' model: a fickle start is a block of its own, and the change leaves it.
    let env = Taxi {
        fickle_passenger: true,
        ..Taxi::default()
    };
    assert_eq!(
        (DiscreteTask::states(&env), env.observations()),
        (2000, 500)
    );
    let d = env.start_distribution();
    assert!((d.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    assert!((d[500..].iter().sum::<f64>() - 0.3).abs() < 1e-12);
    // Aboard at R (to G), fickle to the first other stand (R): south changes it, in block 0.
    let s = ftql::env::taxi::encode(0, 0, 4, 1) + 500;
    let o = DiscreteTask::outcomes(&env, s, 0).as_slice()[0];
    assert_eq!(o.next, ftql::env::taxi::encode(1, 0, 4, 0));
    // A move against the wall keeps the passenger fickle (block 1 again).
    let o = DiscreteTask::outcomes(&env, s, 1).as_slice()[0];
    assert_eq!(o.next, s);
    assert!(ftql::learn::tabular::exact::shared_solution(&env, 0.9).is_none());
}

/// A switch (`is_slippery`, `is_rainy`, `fickle_passenger`) takes `true` or `false`, or 1 or 0,
/// on the command line, in study files, in a shift and from Python's JSON, and each form is the
/// same learner; a switch given another number, or a number given a switch, is refused by name.
#[test]
fn switches_take_true_and_false_everywhere() {
    use crate::common::{ftql, stderr, stdout};
    use ftql::learn::options::Options;
    let learner = |text: &str| {
        Options::from_toml(&format!("env = 'frozenlake'\nepisodes = 20\n{text}"))
            .unwrap()
            .to_config()
            .unwrap()
    };
    let lake = |text: &str| learner(text).task.get::<FrozenLake>().unwrap();
    for (text, slippery) in [
        ("is_slippery = false", false),
        ("is_slippery = 0", false),
        ("is_slippery = 0.0", false),
        ("is_slippery = true", true),
        ("is_slippery = 1", true),
        ("", true),
    ] {
        assert_eq!(lake(text).is_slippery, slippery, "{text}");
    }
    let json: Options =
        serde_json::from_str(r#"{"env": "frozenlake", "is_slippery": false}"#).unwrap();
    assert!(
        !json
            .to_config()
            .unwrap()
            .task
            .get::<FrozenLake>()
            .unwrap()
            .is_slippery
    );
    let shifted = learner(
        "algo = 'ftql'\nis_slippery = false\nshift_at = 10\nshift = { is_slippery = true }",
    );
    let after: FrozenLake = shifted.shift.unwrap().task.get().unwrap();
    assert!(after.is_slippery && !lake("is_slippery = false").is_slippery);
    let cli: ftql::learn::perturb::EnvChanges = "is_slippery=false".parse().unwrap();
    assert_eq!(cli.to_string(), "is_slippery=false");
    for (text, says) in [
        ("is_slippery = 2", "true or false"),
        ("is_slippery = 'no'", "is_slippery"),
        ("success_rate = true", "not a number"),
        (
            "algo = 'ftql'\nshift_at = 10\nshift = { is_slippery = 0.5 }",
            "true or false",
        ),
    ] {
        let e = Options::from_toml(&format!("env = 'frozenlake'\n{text}")).unwrap_err();
        assert!(e.contains(says), "{text}: {e}");
    }
    // The command line: `false`, `0` and the stored form agree; a flag alone is `true`.
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("run.csv");
    let run = |flag: &[&str]| {
        let out = csv.to_str().unwrap();
        let mut args = vec![
            "run",
            "--env",
            "FrozenLake-v1",
            "--episodes",
            "300",
            "--seed",
            "4",
        ];
        args.extend(flag);
        args.extend(["--out", out]);
        let o = ftql(&args);
        assert!(o.status.success(), "{flag:?}: {}", stderr(&o));
        let mut rdr = csv::Reader::from_path(&csv).unwrap();
        rdr.deserialize::<BTreeMap<String, String>>()
            .map(|r| r.unwrap()["return"].clone())
            .collect::<Vec<_>>()
    };
    assert_eq!(
        run(&["--is-slippery", "false"]),
        run(&["--is-slippery", "0"])
    );
    assert_eq!(run(&["--is-slippery"]), run(&[]));
    assert_ne!(run(&["--is-slippery", "false"]), run(&[]));
    let o = ftql(&[
        "replay",
        "--env",
        "FrozenLake-v1",
        "--is-slippery",
        "false",
        "--seed",
        "1",
        "--actions",
        "2,2,1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Right, right, down on a lake that does not slip: states 1, 2, then 6.
    let states: Vec<String> = stdout(&o)
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(2).unwrap().to_string())
        .collect();
    assert_eq!(states, ["0", "1", "2", "6"]);
}
