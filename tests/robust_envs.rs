//! The robustness suite on CartPole-v1 and Acrobot-v1 (docs#parameters; Table 2 per environment):
//! each condition changes exactly the documented parameter, the evaluation follows the training
//! engines' draws and docs#success's success rule, and tabular and deep learners of a study get the suite's
//! columns, equal to the evaluation recomputed through the library.

use ftql::env::acrobot::Acrobot;
use ftql::env::cartpole::CartPole;
use ftql::env::{CosKind, EnvKind};
use ftql::learn::Task;
use ftql::learn::robustness::{evaluate_task, greedy_env, suite};
use ftql::rng::Stream;

/// A hand controller that balances the pole: push toward where the pole is falling.
fn balance(obs: &[f64]) -> usize {
    (obs[2] + 0.5 * obs[3] > 0.0) as usize
}

#[test]
fn each_condition_changes_one_documented_parameter() {
    let conditions = suite(EnvKind::CartPole);
    let cp = |k: usize| match Task::of(EnvKind::CartPole)
        .changed(&conditions[k].changes.parse().unwrap())
        .unwrap()
    {
        Task::CartPole(p) => p,
        _ => unreachable!(),
    };
    let d = CartPole::default();
    assert_eq!(
        cp(0),
        CartPole {
            action_noise: 0.1,
            ..d
        }
    );
    assert_eq!(
        cp(1),
        CartPole {
            force_mag: 8.0,
            ..d
        }
    );
    assert_eq!(
        cp(2),
        CartPole {
            gravity: 10.976,
            ..d
        }
    );
    assert_eq!(
        cp(3),
        CartPole {
            start_low: [-0.1; 4],
            start_high: [0.1; 4],
            ..d
        }
    );
    let conditions = suite(EnvKind::Acrobot);
    let ac = |k: usize| match Task::of(EnvKind::Acrobot)
        .changed(&conditions[k].changes.parse().unwrap())
        .unwrap()
    {
        Task::Acrobot(p) => p,
        _ => unreachable!(),
    };
    let d = Acrobot::default();
    assert_eq!(
        ac(0),
        Acrobot {
            action_noise: 0.1,
            ..d
        }
    );
    assert_eq!(
        ac(1),
        Acrobot {
            torque_noise_max: 0.2,
            ..d
        }
    );
    assert_eq!(
        ac(2),
        Acrobot {
            link_mass_2: 1.2,
            ..d
        }
    );
    assert_eq!(
        ac(3),
        Acrobot {
            start_low: [-0.2; 4],
            start_high: [0.2; 4],
            ..d
        }
    );
    for env in [EnvKind::MountainCar, EnvKind::CartPole, EnvKind::Acrobot] {
        for c in suite(env) {
            assert_eq!(c.column, format!("eval_success_{}", c.name));
        }
    }
}

/// The suite's success rates are those of each perturbed environment built by hand, evaluated
/// from the same stream state; the plain rate is the controller's in the default task.
#[test]
fn the_suite_evaluates_each_perturbed_task_from_the_same_stream() {
    let task = Task::of(EnvKind::CartPole);
    let e = evaluate_task::<CartPole>(
        &task,
        CosKind::Libm,
        30,
        true,
        &mut Stream::new(11),
        &mut balance,
    );
    // The controller balances the plain task to the limit in every episode: return 500.
    assert_eq!((e.success_rate, e.mean_return), (1.0, 500.0));
    let by_hand = [
        CartPole {
            action_noise: 0.1,
            ..CartPole::default()
        },
        CartPole {
            force_mag: 8.0,
            ..CartPole::default()
        },
        CartPole {
            gravity: 10.976,
            ..CartPole::default()
        },
        CartPole {
            start_low: [-0.1; 4],
            start_high: [0.1; 4],
            ..CartPole::default()
        },
    ];
    let r = e.robust_success.unwrap();
    for (k, env) in by_hand.iter().enumerate() {
        let h = greedy_env(
            &ftql::env::with_trig(*env, CosKind::Libm),
            30,
            &mut Stream::new(11),
            &mut balance,
        );
        assert_eq!(r[k], h.success_rate, "condition {k}");
    }
    // A policy that always pushes right falls within a few dozen steps, under every condition.
    let right = evaluate_task::<CartPole>(
        &task,
        CosKind::Libm,
        10,
        true,
        &mut Stream::new(11),
        &mut |_| 1,
    );
    assert_eq!(right.success_rate, 0.0);
    assert!(right.mean_return < 60.0, "{right:?}");
    assert_eq!(right.robust_success, Some([0.0; 4]));
}

/// Acrobot: success is termination (the tip above the bar) before 500 steps; a policy that
/// pumps energy (torque with the lower link's velocity) gets there, doing nothing never does;
/// Gymnasium's torque noise draws from the stream after the action, so it changes the episodes.
#[test]
fn acrobot_success_and_its_torque_noise() {
    let pump = |o: &[f64]| if o[5] >= 0.0 { 2 } else { 0 };
    let task = Task::of(EnvKind::Acrobot);
    let e = evaluate_task::<Acrobot>(&task, CosKind::Libm, 20, true, &mut Stream::new(5), &mut {
        pump
    });
    assert!(e.success_rate > 0.5, "{e:?}");
    // A terminating episode of L steps returns -(L - 1); all of them end before the limit.
    assert!(e.mean_return > -500.0 && e.mean_return < 0.0, "{e:?}");
    let idle = evaluate_task::<Acrobot>(
        &task,
        CosKind::Libm,
        5,
        false,
        &mut Stream::new(5),
        &mut |_| 1,
    );
    assert_eq!((idle.success_rate, idle.mean_return), (0.0, -500.0));
    assert_eq!(idle.robust_success, None);
    let noisy = Acrobot {
        torque_noise_max: 0.2,
        ..Acrobot::default()
    };
    let plain = greedy_env(&Acrobot::default(), 20, &mut Stream::new(5), &mut { pump });
    let with_noise = greedy_env(&noisy, 20, &mut Stream::new(5), &mut { pump });
    assert_eq!(
        e.robust_success.unwrap()[1],
        with_noise.success_rate,
        "the suite's torque noise"
    );
    assert_ne!(plain.mean_return, with_noise.mean_return);
}

/// A CartPole study with `robustness = true` gets CartPole's columns for a tabular and a deep
/// variant; the tabular rows equal the library's evaluation of the table the scalar reference
/// learns, the deep rows what `ftql run --seeds --out` writes. Studies that would mix two
/// environments' suites are refused, and so is nothing else.
#[test]
fn cartpole_study_has_its_suite_columns() {
    use crate::common::{ftql, stderr};
    use ftql::learn::robustness::evaluate_table;
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("rob.toml");
    std::fs::write(
        &file,
        "name = \"rob\"\nseeds = 2\n[defaults]\nenv = \"cartpole\"\nrobustness = true\neval_episodes = 8\n\
         [[variant]]\nname = \"QL\"\nalgo = \"ql\"\nepisodes = 300\ngamma = 0.99\n\
         [[variant]]\nname = \"DQN\"\nalgo = \"dqn\"\nnet = [8]\ntotal_steps = 600\n\
         learning_starts = 200\nbatch_size = 16\nbuffer_size = 300\ntrain_freq = 16\ngradient_steps = 4\n",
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
    let mut r = csv::Reader::from_path(out.join("runs.csv")).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(str::to_string).collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("{name} in {header:?}"))
    };
    for c in suite(EnvKind::CartPole) {
        col(c.column);
    }
    assert!(!header.iter().any(|h| h == "eval_success_velocity_noise"));
    let rows: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 4);
    let ql = ftql::learn::options::Options::from_toml(
        "env = 'cartpole'\nepisodes = 300\ngamma = 0.99\neval_episodes = 8\nrobustness = true",
    )
    .unwrap()
    .to_config()
    .unwrap();
    for row in rows.iter().filter(|r| &r[0] == "QL") {
        let seed: u64 = row[1].parse().unwrap();
        let e = evaluate_table(&ql, &ftql::engine::scalar::run(&ql, seed).q, seed);
        let got = |name: &str| row[col(name)].parse::<f64>().unwrap();
        assert_eq!(got("eval_mean_return"), e.mean_return);
        let rs = e.robust_success.unwrap();
        for (k, c) in suite(EnvKind::CartPole).iter().enumerate() {
            assert_eq!(got(c.column), rs[k], "{}", c.column);
        }
    }
    // The deep rows are what `ftql run --seeds` writes, suite columns included.
    let seeds_csv = dir.path().join("dqn.csv");
    let o = ftql(&[
        "run",
        "--env",
        "cartpole",
        "--algo",
        "dqn",
        "--net",
        "8",
        "--total-steps",
        "600",
        "--learning-starts",
        "200",
        "--batch-size",
        "16",
        "--buffer-size",
        "300",
        "--train-freq",
        "16",
        "--gradient-steps",
        "4",
        "--eval-episodes",
        "8",
        "--robustness",
        "--seeds",
        "2",
        "--out",
        seeds_csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut s = csv::Reader::from_path(&seeds_csv).unwrap();
    let sh: Vec<String> = s.headers().unwrap().iter().map(str::to_string).collect();
    let srows: Vec<csv::StringRecord> = s.records().map(Result::unwrap).collect();
    for (k, row) in rows.iter().filter(|r| &r[0] == "DQN").enumerate() {
        for c in suite(EnvKind::CartPole)
            .iter()
            .map(|c| c.column)
            .chain(["eval_mean_return", "eval_success_rate"])
        {
            let j = sh.iter().position(|h| h == c).unwrap();
            let (a, b) = (&row[col(c)], &srows[k][j]);
            assert_eq!(a.parse::<f64>().unwrap(), b.parse::<f64>().unwrap(), "{c}");
        }
    }
    // Two environments' suites in one study: refused, naming both, no output.
    std::fs::write(
        &file,
        "name = \"mixed\"\nseeds = 2\n[defaults]\nrobustness = true\n\
         [[variant]]\nname = \"MC\"\nalgo = \"ql\"\n\
         [[variant]]\nname = \"CP\"\nalgo = \"ql\"\nenv = \"cartpole\"\n",
    )
    .unwrap();
    let bad = dir.path().join("bad");
    let o = ftql(&[
        "study",
        "--config",
        file.to_str().unwrap(),
        "--out",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("cartpole") && stderr(&o).contains("mountaincar"),
        "{}",
        stderr(&o)
    );
    assert!(!bad.exists());
}
