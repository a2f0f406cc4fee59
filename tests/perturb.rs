//! docs#perturbations by hand: each perturbation changes what it should and nothing else, draws in the order
//! §8 gives (replayed here from a bare Xoshiro256++ stream), and the reset follows numpy's
//! `uniform(low, high)`. The engines' agreement with every option on is in `engines` and `oracle`.

use ftql::engine::scalar;
use ftql::env::{
    Action, Environment, Params, State, executed_action, observe_noisy, step_disturbed, step_state,
};
use ftql::learn::perturb::{Perturb, Shift};
use ftql::learn::{LearnerConfig, Task};
use ftql::rng::Stream;

/// Draws as docs#random-streams converts them, from a stream of the same seed.
fn units(seed: u64, n: usize) -> Vec<f64> {
    let mut s = Stream::new(seed);
    (0..n).map(|_| s.next_f64()).collect()
}

#[test]
fn reset_is_numpy_uniform_with_its_f64_width() {
    let p = Params::default();
    // numpy: low + (high - low) * random(); high - low = 0.19999999999999996, not 0.2.
    let width = -0.4f64 - -0.6f64;
    assert_eq!(width.to_bits(), 0.19999999999999996f64.to_bits());
    assert_ne!(width, 0.2);
    for u in [0.0, 0.25, 0.5, 0.999_999_999_999_999_9, 0.123_456_789] {
        assert_eq!(p.start_position(u).to_bits(), (-0.6 + width * u).to_bits());
    }
    // u = 0.7 is one of the draws where the superseded literal 0.2 gives another position.
    assert_ne!(
        (-0.6f64 + 0.2 * 0.7).to_bits(),
        p.start_position(0.7).to_bits()
    );
    let q = Params {
        start_low: -1.2,
        start_high: 0.5,
        ..p
    };
    assert_eq!(q.start_position(0.5), -1.2 + (0.5 - -1.2) * 0.5);
}

#[test]
fn velocity_noise_is_added_before_the_clamp() {
    let p = Params::default();
    let s = State {
        position: -0.5,
        velocity: 0.0,
    };
    let plain = step_state(&p, s, Action::Right);
    let d = 0.000_37;
    let noisy = step_disturbed(&p, s, Action::Right, Some(d));
    // velocity = 0 + (1 * 0.001 + cos(-1.5) * -0.0025) + d, then position += velocity.
    let v = (0.001 + (-1.5f64).cos() * -0.0025) + d;
    assert_eq!(noisy.velocity, v);
    assert_eq!(noisy.position, -0.5 + v);
    assert_eq!(plain.velocity, 0.001 + (-1.5f64).cos() * -0.0025);
    // Before the clamp: a huge disturbance is clipped to max_speed.
    let fast = step_disturbed(&p, s, Action::Right, Some(1.0));
    assert_eq!(fast.velocity, p.max_speed);
    assert_eq!(step_disturbed(&p, s, Action::Right, None), plain);
}

#[test]
fn noise_draws_only_when_on_and_in_order() {
    let u = units(5, 6);
    let k = std::cell::Cell::new(0);
    let next = || {
        k.set(k.get() + 1);
        u[k.get() - 1]
    };
    // Off: nothing drawn, the chosen action stands, the observation is the state.
    let off = Params::default();
    assert_eq!(executed_action(&off, 2, next), 2);
    assert!(!off.dynamics_noisy());
    let st = [-0.52, 0.013];
    assert_eq!(observe_noisy(&off, &st, next), st);
    assert_eq!(k.get(), 0);
    // p = 1: the test always fires, then the pick is floor(3 u').
    let on = Params {
        action_noise: 1.0,
        velocity_noise: 0.01,
        obs_noise_position: 0.1,
        obs_noise_velocity: 0.002,
        ..Params::default()
    };
    assert_eq!(executed_action(&on, 2, next), (3.0 * u[1]).floor() as usize);
    // The disturbance 0.01 (2u - 1), added before the clamp.
    assert!(on.dynamics_noisy());
    let dv = 0.01 * (2.0 * u[2] - 1.0);
    let car = State {
        position: st[0],
        velocity: st[1],
    };
    let s2 = step_disturbed(&on, car, Action::Right, Some(dv));
    assert_eq!(on.step(&st, 2, Some(next())), [s2.position, s2.velocity]);
    let obs = observe_noisy(&on, &st, next);
    assert_eq!(obs[0], -0.52 + 0.1 * (2.0 * u[3] - 1.0));
    assert_eq!(obs[1], 0.013 + 0.002 * (2.0 * u[4] - 1.0));
    assert_eq!(k.get(), 5);
    // A test that does not fire takes one draw and keeps the action.
    let rare = Params {
        action_noise: 1e-300,
        ..Params::default()
    };
    let mut n = 0;
    assert_eq!(
        executed_action(&rare, 0, || {
            n += 1;
            0.5
        }),
        0
    );
    assert_eq!(n, 1);
}

#[test]
fn car_with_observation_noise_keeps_its_true_state() {
    let p = Params {
        obs_noise_position: 0.2,
        ..Params::default()
    };
    let st = [-0.5, 0.0];
    let seen = observe_noisy(&p, &st, || 0.9);
    assert_eq!(seen[0], -0.5 + 0.2 * 0.8f64);
    assert_eq!(st, [-0.5, 0.0]);
}

/// 300 episodes with a 1000-step limit: the car reaches the top in most episodes, so episode
/// lengths tell runs apart from the first episode on.
fn base() -> LearnerConfig {
    LearnerConfig {
        episodes: 300,
        task: car(Params {
            max_steps: 1000,
            ..Params::default()
        }),
        ..LearnerConfig::default()
    }
}

fn car(p: Params) -> Task {
    Task::from_env(p)
}

/// The Mountain Car parameters of `cfg`'s task.
fn car_of(cfg: &LearnerConfig) -> Params {
    cfg.task.get().unwrap()
}

fn steps(o: &ftql::engine::RunOutput) -> Vec<u32> {
    o.episodes.iter().map(|e| e.steps).collect()
}

#[test]
fn each_option_changes_the_run() {
    let reference = scalar::run(&base(), 3);
    let d = car_of(&base());
    for (name, env) in [
        ("force", Params { force: 0.0011, ..d }),
        (
            "gravity",
            Params {
                gravity: 0.0024,
                ..d
            },
        ),
        (
            "start_low",
            Params {
                start_low: -0.7,
                ..d
            },
        ),
        (
            "start_high",
            Params {
                start_high: -0.3,
                ..d
            },
        ),
        (
            "max_steps",
            Params {
                max_steps: 400,
                ..d
            },
        ),
        (
            "action_noise",
            Params {
                action_noise: 0.01,
                ..d
            },
        ),
        (
            "velocity_noise",
            Params {
                velocity_noise: 1e-4,
                ..d
            },
        ),
        (
            "obs_noise_position",
            Params {
                obs_noise_position: 0.01,
                ..d
            },
        ),
        (
            "obs_noise_velocity",
            Params {
                obs_noise_velocity: 0.001,
                ..d
            },
        ),
    ] {
        let cfg = LearnerConfig {
            task: car(env),
            ..base()
        };
        cfg.validate().unwrap();
        let out = scalar::run(&cfg, 3);
        assert_ne!(steps(&out), steps(&reference), "{name}");
        assert_ne!(out.q, reference.q, "{name}");
    }
    // Every noise at 0 is the plain run, to the bit.
    let zero = LearnerConfig {
        task: car(Params {
            action_noise: 0.0,
            velocity_noise: 0.0,
            obs_noise_position: 0.0,
            obs_noise_velocity: 0.0,
            ..d
        }),
        ..base()
    };
    let out = scalar::run(&zero, 3);
    assert_eq!((steps(&out), out.q), (steps(&reference), reference.q));
}

#[test]
fn max_steps_is_the_time_limit() {
    let cfg = LearnerConfig {
        task: car(Params {
            max_steps: 37,
            ..Params::default()
        }),
        episodes: 50,
        ..LearnerConfig::default()
    };
    let out = scalar::run(&cfg, 1);
    assert!(out.episodes.iter().all(|e| e.steps <= 37));
    assert!(out.episodes.iter().any(|e| e.steps == 37 && e.ret == -37.0));
}

#[test]
fn a_shift_changes_only_the_episodes_after_it() {
    let at = 120;
    let plain = scalar::run(&base(), 4);
    let cfg = LearnerConfig {
        shift: Some(Shift {
            at,
            task: car(Params {
                force: 0.0007,
                ..car_of(&base())
            }),
        }),
        ..base()
    };
    let shifted = scalar::run(&cfg, 4);
    let (a, b) = (steps(&plain), steps(&shifted));
    assert_eq!(a[..at as usize], b[..at as usize]);
    assert_ne!(a[at as usize..], b[at as usize..]);
    let after = shifted.after_change.unwrap();
    assert_eq!(after.at, at);
    assert_eq!(after.share.den, (300 - at) / 10);
    assert!(plain.after_change.is_none());
}

#[test]
fn a_damage_adds_s_2u_minus_1_to_every_entry_in_table_order() {
    let mut q = vec![1.0, -2.0, 0.5, 0.0];
    let u = units(11, 4);
    let mut s = Stream::new(11);
    Perturb { at: 1, q: 2.5 }.apply(&mut q, || s.next_f64());
    let want: Vec<f64> = [1.0, -2.0, 0.5, 0.0]
        .iter()
        .zip(&u)
        .map(|(v, u)| v + 2.5 * (2.0 * u - 1.0))
        .collect();
    assert_eq!(q, want);
}

#[test]
fn a_damage_changes_only_the_episodes_after_it() {
    // Where the damage sits in the stream (after episode E's end logic, before E + 1's start draw)
    // is replayed by hand in `oracle`; here: nothing before it moves, the run after it does.
    let at = 150;
    let plain = scalar::run(&base(), 8);
    let cfg = LearnerConfig {
        perturb: Some(Perturb { at, q: 3.0 }),
        ..base()
    };
    cfg.validate().unwrap();
    let damaged = scalar::run(&cfg, 8);
    let (a, b) = (steps(&plain), steps(&damaged));
    assert_eq!(a[..at as usize], b[..at as usize]);
    assert_ne!(a[at as usize..], b[at as usize..]);
    assert_ne!(plain.q, damaged.q);
    let after = damaged.after_change.unwrap();
    assert_eq!((after.at, after.share.den), (at, 15));
}

#[test]
fn changes_are_refused_outside_the_run_or_together() {
    let shift = Shift {
        at: 100,
        task: Task::default(),
    };
    let cases = [
        (
            LearnerConfig {
                shift: Some(Shift { at: 300, ..shift }),
                ..base()
            },
            "--shift-at",
        ),
        (
            LearnerConfig {
                perturb: Some(Perturb { at: 0, q: 1.0 }),
                ..base()
            },
            "--perturb-at",
        ),
        (
            LearnerConfig {
                perturb: Some(Perturb { at: 10, q: 0.0 }),
                ..base()
            },
            "--perturb-q",
        ),
        (
            LearnerConfig {
                shift: Some(shift),
                perturb: Some(Perturb { at: 10, q: 1.0 }),
                ..base()
            },
            "--perturb-at",
        ),
        (
            LearnerConfig {
                shift: Some(Shift {
                    task: car(Params {
                        action_noise: 1.5,
                        ..Params::default()
                    }),
                    ..shift
                }),
                ..base()
            },
            "action-noise=1.5",
        ),
    ];
    for (cfg, named) in cases {
        let e = cfg.validate().unwrap_err().to_string();
        assert!(e.contains(named), "{e}");
    }
}

mod npy {
    use super::{car, car_of};
    use crate::common::{data, ftql, stderr, stdout};
    use ftql::engine::scalar;
    use ftql::env::Params;
    use ftql::grid::Grid;
    use ftql::learn::qfile::{self, QFile};
    use ftql::learn::{LearnerConfig, QInit};

    fn formula() -> Vec<f64> {
        (0..19 * 15 * 3).map(|i| i as f64 / 7.0).collect()
    }

    #[test]
    fn a_file_written_by_numpy_is_read_and_ours_has_its_data_bytes_and_header() {
        // scripts/npy_fixtures.py: numpy.save of arange(855) / 7 reshaped to (19, 15, 3).
        let bytes = std::fs::read(data("q_numpy.npy")).unwrap();
        assert_eq!(qfile::from_npy(&bytes, Grid::Tutorial).unwrap(), formula());
        // Ours: the same data bytes; a header numpy reads (npyz writes the shape as
        // `(19, 15, 3, )`, which numpy.load parses as the same tuple; checked with numpy 2.4).
        let ours = qfile::to_npy(&formula(), Grid::Tutorial).unwrap();
        assert_eq!(ours.len(), bytes.len());
        let data = 855 * 8;
        assert!(ours[ours.len() - data..] == bytes[bytes.len() - data..]);
        assert_eq!(&ours[..8], b"\x93NUMPY\x01\x00");
        let header_len = u16::from_le_bytes([ours[8], ours[9]]) as usize;
        assert_eq!(
            (10 + header_len) % 64,
            0,
            "numpy aligns the data to 64 bytes"
        );
        let header = std::str::from_utf8(&ours[10..10 + header_len]).unwrap();
        assert!(header.starts_with("{'descr': '<f8', 'fortran_order': False, 'shape': (19, 15, 3"));
        assert!(header.ends_with('\n'));
    }

    #[test]
    fn files_that_do_not_fit_are_refused_by_what_is_wrong() {
        for (file, says) in [
            ("q_numpy_f32.npy", "not float64"),
            ("q_numpy_fortran.npy", "Fortran order"),
            (
                "q_numpy_40x30.npy",
                "(40, 30, 3) does not fit grid tutorial",
            ),
        ] {
            let bytes = std::fs::read(data(file)).unwrap();
            let e = qfile::from_npy(&bytes, Grid::Tutorial).unwrap_err();
            assert!(e.contains(says), "{file}: {e}");
        }
        assert!(qfile::from_npy(b"not numpy", Grid::Tutorial).is_err());
        let mut nan = formula();
        nan[17] = f64::NAN;
        let bytes = qfile::to_npy(&nan, Grid::Tutorial).unwrap();
        assert!(
            qfile::from_npy(&bytes, Grid::Tutorial)
                .unwrap_err()
                .contains("entry 17")
        );
    }

    #[test]
    fn save_q_then_retrain_from_it_on_the_cli() {
        let dir = tempfile::tempdir().unwrap();
        let q = dir.path().join("q.npy");
        let o = ftql(&[
            "run",
            "--seed",
            "2",
            "--episodes",
            "200",
            "--save-q",
            q.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(
            stdout(&o).contains("wrote the Q table (19, 15, 3)"),
            "{}",
            stdout(&o)
        );
        let cfg = LearnerConfig {
            episodes: 200,
            ..LearnerConfig::default()
        };
        let saved = qfile::from_npy(&std::fs::read(&q).unwrap(), Grid::Tutorial).unwrap();
        assert_eq!(saved, scalar::run(&cfg, 2).q.values());
        // Re-train from it: the CLI's run is the library's run from the same table.
        let out = dir.path().join("r.csv");
        let o = ftql(&[
            "run",
            "--seed",
            "3",
            "--episodes",
            "50",
            "--force",
            "0.0009",
            "--q-init",
            "file",
            "--q-file",
            q.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let lib = scalar::run(
            &LearnerConfig {
                episodes: 50,
                q_init: QInit::File,
                q_file: Some(QFile::new("q".into(), saved)),
                task: car(Params {
                    force: 0.0009,
                    ..Default::default()
                }),
                ..LearnerConfig::default()
            },
            3,
        );
        let mut rdr = csv::Reader::from_path(&out).unwrap();
        let returns: Vec<f64> = rdr
            .deserialize::<std::collections::HashMap<String, String>>()
            .map(|r| r.unwrap()["return"].parse().unwrap())
            .collect();
        assert_eq!(returns, lib.returns());
    }

    #[test]
    fn bad_perturbation_flags_exit_2_name_the_flag_and_write_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("never.csv");
        let o = out.to_str().unwrap();
        let f32 = data("q_numpy_f32.npy");
        // A folder that cannot be made: a file stands in its way.
        let blocker = dir.path().join("a-file");
        std::fs::write(&blocker, "").unwrap();
        let under_a_file = blocker.join("dir/q.npy").display().to_string();
        let blocker_dir = blocker.join("dir").display().to_string();
        let cases: Vec<(Vec<&str>, &str)> = vec![
            (vec!["--action-noise", "1.5"], "--action-noise"),
            (vec!["--velocity-noise", "-0.1"], "--velocity-noise"),
            (vec!["--obs-noise-position", "nan"], "--obs-noise-position"),
            (vec!["--obs-noise-velocity", "inf"], "--obs-noise-velocity"),
            (vec!["--force", "-0.001"], "--force"),
            (vec!["--gravity", "-1"], "--gravity"),
            (vec!["--start-low", "-1.5"], "--start-low"),
            (
                vec!["--start-low", "-0.3", "--start-high", "-0.4"],
                "--start-low",
            ),
            (vec!["--start-high", "0.7"], "--start-high"),
            (vec!["--max-steps", "0"], "--max-steps"),
            (vec!["--shift-at", "10"], "--shift-at"),
            (vec!["--shift", "force=0.0008"], "--shift"),
            (vec!["--shift-at", "10", "--shift", "mass=2"], "mass"),
            (vec!["--shift-at", "10", "--shift", "force=-2"], "--shift"),
            (
                vec!["--shift-at", "3000", "--shift", "force=0.002"],
                "--shift-at",
            ),
            (vec!["--perturb-at", "10"], "--perturb-at"),
            (
                vec!["--perturb-at", "10", "--perturb-q", "0"],
                "--perturb-q",
            ),
            (vec!["--perturb-q", "1"], "--perturb-q"),
            (vec!["--q-init", "file"], "--q-init"),
            (vec!["--q-file", f32.to_str().unwrap()], "--q-file"),
            (
                vec!["--q-init", "file", "--q-file", f32.to_str().unwrap()],
                "not float64",
            ),
            (
                vec!["--q-init", "file", "--q-file", "/nonexistent/q.npy"],
                "/nonexistent/q.npy",
            ),
            (vec!["--algo", "dqn", "--force", "0.002"], "--force"),
            (vec!["--seeds", "3", "--save-q", "/tmp/x.npy"], "--save-q"),
            (
                vec!["--save-q", under_a_file.as_str()],
                blocker_dir.as_str(),
            ),
        ];
        for (extra, named) in cases {
            let mut args = vec!["run", "--episodes", "100", "--out", o];
            args.extend(&extra);
            let r = ftql(&args);
            assert_eq!(r.status.code(), Some(2), "{extra:?}: {}", stderr(&r));
            assert!(stderr(&r).contains(named), "{extra:?}: {}", stderr(&r));
            assert!(!out.exists(), "{extra:?} left a file");
        }
    }

    #[test]
    fn study_files_take_every_perturbation_key() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::copy(data("q_numpy.npy"), dir.path().join("start.npy")).unwrap();
        let study = dir.path().join("p.toml");
        std::fs::write(
            &study,
            r#"
name = "p"
seeds = 3
[defaults]
episodes = 60
[[variant]]
name = "noisy shift"
action_noise = 0.1
velocity_noise = 0.001
obs_noise_position = 0.01
obs_noise_velocity = 0.001
force = 0.0011
gravity = 0.0024
start_low = -0.7
start_high = -0.3
max_steps = 180
shift_at = 30
shift = { force = 0.0009, max_steps = 220 }
[[variant]]
name = "damaged"
perturb_at = 20
perturb_q = 1.0
[[variant]]
name = "from a file"
q_init = "file"
q_file = "start.npy"
"#,
        )
        .unwrap();
        let s = ftql::study::config::load(&study).unwrap();
        let c = s.variants[0].cfg.tabular().unwrap();
        assert_eq!(car_of(c).action_noise, 0.1);
        let sh = c.shift.unwrap();
        let after: Params = sh.task.get().unwrap();
        assert_eq!((sh.at, after.force, after.max_steps), (30, 0.0009, 220));
        assert_eq!(
            after.gravity, 0.0024,
            "a shift keeps what it does not change"
        );
        let f = s.variants[2].cfg.tabular().unwrap().q_file.unwrap();
        assert_eq!(f.values, formula());
        // Run it: the change metrics reach runs.csv and the report.
        let out = dir.path().join("out");
        let o = ftql(&[
            "study",
            "--config",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let runs = std::fs::read_to_string(out.join("runs.csv")).unwrap();
        assert!(
            runs.lines()
                .next()
                .unwrap()
                .contains("change_at,re_success,after_change")
        );
        let md = std::fs::read_to_string(out.join("p.md")).unwrap();
        assert!(md.contains("re_success"), "{md}");
        // Bad keys: named, exit 2, nothing written.
        for (bad, named) in [
            ("shift = { mass = 2.0 }\nshift_at = 10", "mass"),
            ("action_noise = 2.0", "action_noise"),
            ("perturb_at = 10", "perturb_at"),
            ("q_init = \"file\"\nq_file = \"missing.npy\"", "missing.npy"),
        ] {
            let f = dir.path().join("bad.toml");
            std::fs::write(
                &f,
                format!("name = \"bad\"\nseeds = 2\n[[variant]]\nname = \"v\"\n{bad}\n"),
            )
            .unwrap();
            let target = dir.path().join("bad-out");
            let o = ftql(&[
                "study",
                "--config",
                f.to_str().unwrap(),
                "--out",
                target.to_str().unwrap(),
            ]);
            assert_eq!(o.status.code(), Some(2), "{bad}: {}", stderr(&o));
            assert!(stderr(&o).contains(named), "{bad}: {}", stderr(&o));
            assert!(!target.exists(), "{bad}");
        }
    }
}
