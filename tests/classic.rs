//! CartPole-v1 and Acrobot-v1 against Gymnasium's own trajectories
//! (`tests/data/*-gymnasium.csv`, made by `scripts/gym_classic_fixtures.py`): every state bit for
//! bit, every observation, reward and flag, with the C library's trigonometry; and the polynomial
//! trigonometry within a documented distance of them.

use crate::common::data;
use ftql::env::acrobot::Acrobot;
use ftql::env::cartpole::CartPole;
use ftql::env::{CosKind, Environment, Vector};

/// One fixture row: the action, state, observation, reward and flags of a step (step 0: reset).
struct Row {
    traj: u32,
    policy: String,
    step: u32,
    action: usize,
    state: Vec<f64>,
    obs: Vec<f64>,
    reward: f64,
    terminated: bool,
    truncated: bool,
}

fn fixture<E: Environment>(file: &str) -> Vec<Vec<Row>> {
    let mut rdr = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .from_path(data(file))
        .unwrap();
    let header: Vec<String> = rdr.headers().unwrap().iter().map(str::to_string).collect();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let states: Vec<usize> = E::SPEC.state_names.iter().map(|n| col(n)).collect();
    let obs: Vec<usize> = E::SPEC
        .obs_names
        .iter()
        .map(|n| col(&format!("obs_{n}")))
        .collect();
    let (ra, rr, rt, rtr) = (
        col("action"),
        col("reward"),
        col("terminated"),
        col("truncated"),
    );
    let mut out: Vec<Vec<Row>> = Vec::new();
    for rec in rdr.records() {
        let r = rec.unwrap();
        let f = |i: usize| r[i].parse::<f64>().unwrap();
        let step: u32 = r[col("step")].parse().unwrap();
        let row = Row {
            traj: r[col("traj")].parse().unwrap(),
            policy: r[col("policy")].to_string(),
            step,
            action: if step == 0 { 0 } else { r[ra].parse().unwrap() },
            state: states.iter().map(|&i| f(i)).collect(),
            obs: obs.iter().map(|&i| f(i)).collect(),
            reward: if step == 0 { 0.0 } else { f(rr) },
            terminated: step > 0 && &r[rt] == "1",
            truncated: step > 0 && &r[rtr] == "1",
        };
        if step == 0 {
            out.push(Vec::new());
        }
        out.last_mut().unwrap().push(row);
    }
    out
}

fn to_state<E: Environment>(v: &[f64]) -> E::State {
    let mut s = E::State::splat(0.0);
    s.as_mut().copy_from_slice(v);
    s
}

/// Steps `env` through every trajectory of `file` and counts each disagreement with Gymnasium
/// (printing the first few); returns (failures, reset observations off by one f32 ulp, steps).
fn replay<E: Environment>(env: E, file: &str) -> (u32, u32, usize) {
    let mut failures = 0;
    let mut reset_ulps = 0;
    let mut steps = 0;
    let mut fail = |what: String| {
        failures += 1;
        if failures <= 10 {
            eprintln!("{}: {what}", E::SPEC.name);
        }
    };
    for traj in fixture::<E>(file) {
        let first = &traj[0];
        let mut s = to_state::<E>(&first.state);
        // The reset observation: bit for bit, except Acrobot's float32-trig one (module docs).
        for (i, (&ours, &gym)) in env.observe(&s).as_ref().iter().zip(&first.obs).enumerate() {
            let (a, b) = (ours as f32, gym as f32);
            if a != b {
                if (a.to_bits() as i64 - b.to_bits() as i64).abs() == 1 {
                    reset_ulps += 1;
                } else {
                    fail(format!("traj {} reset obs[{i}] {a} != {b}", first.traj));
                }
            }
        }
        for row in &traj[1..] {
            s = env.step(&s, row.action, None);
            steps += 1;
            let term = env.terminated(&s);
            let ftql::env::Rewards {
                step: step_r,
                terminal: goal_r,
            } = env.rewards();
            let reward = if term { goal_r } else { step_r };
            let same_state = s
                .as_ref()
                .iter()
                .zip(&row.state)
                .all(|(a, b)| a.to_bits() == b.to_bits());
            let obs = env.observe(&s);
            let same_obs = obs
                .as_ref()
                .iter()
                .zip(&row.obs)
                .all(|(&a, &b)| a as f32 == b as f32);
            // Gymnasium's TimeLimit sets truncated on the last step, terminating or not.
            let truncated = row.step >= env.settings().max_steps;
            let checks = [
                ("state", same_state),
                ("obs", same_obs),
                ("reward", reward == row.reward),
                ("terminated", term == row.terminated),
                ("truncated", truncated == row.truncated),
            ];
            for (name, ok) in checks {
                if !ok {
                    fail(format!(
                        "traj {} ({}) step {}: {name} differs: ours {:?} gym {:?}",
                        row.traj,
                        row.policy,
                        row.step,
                        s.as_ref(),
                        row.state
                    ));
                }
            }
        }
    }
    (failures, reset_ulps, steps)
}

#[test]
fn fixtures_cover_both_endings() {
    fn ends<E: Environment>(file: &str) -> (usize, usize, usize) {
        let t = fixture::<E>(file);
        let last = |f: fn(&Row) -> bool| t.iter().filter(|tr| f(tr.last().unwrap())).count();
        (t.len(), last(|r| r.terminated), last(|r| r.truncated))
    }
    let (n, term, trunc) = ends::<CartPole>("cartpole-v1-gymnasium.csv");
    assert_eq!(n, 24);
    assert!(term >= 8 && trunc >= 8, "{term} {trunc}");
    let (n, term, trunc) = ends::<Acrobot>("acrobot-v1-gymnasium.csv");
    assert_eq!(n, 18);
    assert!(term >= 6 && trunc >= 6, "{term} {trunc}");
}

#[test]
fn cartpole_libm_reproduces_gymnasium_bit_for_bit() {
    let (failures, ulps, steps) = replay(CartPole::default(), "cartpole-v1-gymnasium.csv");
    assert!(steps > 4000);
    assert_eq!((failures, ulps), (0, 0));
}

#[test]
fn acrobot_libm_reproduces_gymnasium_bit_for_bit() {
    let (failures, ulps, steps) = replay(Acrobot::default(), "acrobot-v1-gymnasium.csv");
    assert!(steps > 3000);
    assert_eq!(failures, 0);
    // At most one of the 4 trigonometric components of each of the 12 float32 resets.
    assert!(
        ulps <= 4,
        "{ulps} reset components one f32 ulp off numpy's float32 trig"
    );
}

/// The reset draws of docs#cartpole-and-acrobot from ftql's stream: the box, in state order, Acrobot's cast to f32.
#[test]
fn resets_draw_one_uniform_per_component_in_order() {
    let us = [0.0, 0.25, 0.5, 0.999];
    let mut it = us.iter().copied();
    let s = CartPole::default().reset(&mut || it.next().unwrap());
    let want: Vec<f64> = us.iter().map(|u| -0.05 + (0.05 - -0.05) * u).collect();
    assert_eq!(s.to_vec(), want);
    let mut it = us.iter().copied();
    let s = Acrobot::default().reset(&mut || it.next().unwrap());
    let want: Vec<f64> = us
        .iter()
        .map(|u| (-0.1 + (0.1 - -0.1) * u) as f32 as f64)
        .collect();
    assert_eq!(s.to_vec(), want);
    assert!(s.iter().all(|&x| x as f32 as f64 == x));
}

/// With the lanes' polynomial trigonometry the scalar step stays within a small distance of
/// Gymnasium over every recorded trajectory (it cannot be bit for bit: the polynomial differs from
/// libm in the last bits). The measured worst distance is printed; the bound is what docs#cartpole-and-acrobot allows.
#[test]
fn poly_trig_tracks_gymnasium() {
    fn worst<E: Environment>(file: &str, horizon: u32) -> f64 {
        let env = ftql::env::with_trig(E::default(), CosKind::Poly);
        let mut worst: f64 = 0.0;
        for traj in fixture::<E>(file) {
            let mut s = to_state::<E>(&traj[0].state);
            for row in traj[1..].iter().take_while(|r| r.step <= horizon) {
                s = env.step(&s, row.action, None);
                for (a, b) in s.as_ref().iter().zip(&row.state) {
                    worst = worst.max((a - b).abs());
                }
            }
        }
        worst
    }
    // Both tasks are chaotic over hundreds of steps, so the distance is bounded over the first 50
    // steps, where rounding differences have not yet grown.
    let cp = worst::<CartPole>("cartpole-v1-gymnasium.csv", 50);
    let ac = worst::<Acrobot>("acrobot-v1-gymnasium.csv", 50);
    eprintln!("poly vs libm over 50 steps: cartpole {cp:e}, acrobot {ac:e}");
    assert!(cp < 1e-12 && ac < 1e-9, "{cp:e} {ac:e}");
}

/// `ftql replay --env`: one CSV row per step, floats as Python's repr, equal to what Gymnasium
/// prints for the same state and actions (expected rows produced by Gymnasium 1.4.0, inline).
#[test]
fn replay_prints_gymnasiums_states() {
    use crate::common::{ftql, stdout};
    let o = ftql(&[
        "replay",
        "--env",
        "cartpole",
        "--state",
        "0.01,0,0.02,0",
        "--actions",
        "1,0,1",
    ]);
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(
        stdout(&o),
        "step,action,x,x_dot,theta,theta_dot,reward,terminated,truncated\n\
         0,,0.01,0.0,0.02,0.0,,,\n\
         1,1,0.01,0.19482949686643772,0.02,-0.28630619039102573,1.0,0,0\n\
         2,0,0.013896589937328754,-0.0005718895051174955,0.014273876192179485,0.01261687871222339,1.0,0,0\n\
         3,1,0.013885152147226404,0.19434247786356748,0.014526213766423953,-0.2755285113392109,1.0,0,0\n"
    );
    let o = ftql(&[
        "replay",
        "--env",
        "acrobot",
        "--state",
        "0,0,0,0",
        "--actions",
        "2 2",
    ]);
    assert_eq!(
        stdout(&o),
        "step,action,theta1,theta2,dtheta1,dtheta2,reward,terminated,truncated\n\
         0,,0.0,0.0,0.0,0.0,,,\n\
         1,2,-0.013262967177227795,0.03428722934738544,-0.12866185280996106,0.33450108998660194,-1.0,0,0\n\
         2,2,-0.0484896538093726,0.12748779480535294,-0.2132848732767469,0.5754630640496233,-1.0,0,0\n"
    );
}

/// Bad input names the option, the environment and what is allowed, exits 2, writes nothing.
#[test]
fn options_of_another_environment_are_refused() {
    use crate::common::{assert_run_refused, ftql, stderr};
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("runs.csv");
    assert_run_refused(
        &out,
        &[
            (&["--env", "cartpole", "--force", "0.002"], "--force"),
            (
                &["--env", "cartpole", "--velocity-noise", "0.1"],
                "--velocity-noise",
            ),
            (&["--env", "acrobot", "--gravity", "9"], "--gravity"),
            (&["--env", "mountaincar", "--masscart", "2"], "--masscart"),
            (
                &["--env", "cartpole", "--link-mass-1", "2"],
                "--link-mass-1",
            ),
            (
                &["--env", "cartpole", "--goal-reward", "0.5"],
                "--goal-reward",
            ),
        ],
        &[
            "--env cartpole takes",
            "--env acrobot takes",
            "--env mountaincar takes",
        ],
    );
    assert_run_refused(
        &out,
        &[
            (&["--env", "cartpole", "--grid", "6x6"], "--grid"),
            (&["--env", "acrobot", "--grid", "tutorial"], "--grid"),
            (&["--grid", "2x2x2"], "--grid"),
        ],
        &["observes", "tutorial grid is Mountain Car's"],
    );
    assert_run_refused(
        &out,
        &[
            (
                &[
                    "--env",
                    "cartpole",
                    "--start-low",
                    "0.1",
                    "--start-high",
                    "0",
                ],
                "start-low",
            ),
            (&["--env", "cartpole", "--masspole", "0"], "masspole"),
            (
                &["--env", "acrobot", "--torque-noise-max", "-1"],
                "torque-noise-max",
            ),
            (
                &["--env", "cartpole", "--obs-noise", "0.1,0.1"],
                "obs-noise",
            ),
            (
                &[
                    "--env",
                    "cartpole",
                    "--grid-low",
                    "0,0,0,0",
                    "--grid-high",
                    "1,1,1,-1",
                ],
                "grid-low",
            ),
            (&["--env", "cartpole", "--grid-low", "0,0,0,0"], "grid-low"),
        ],
        &[
            "allowed",
            "start range is empty",
            "dimensions",
            "below high",
            "needs both",
        ],
    );
    let o = ftql(&["run", "--env", "pendulum", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("mountaincar"), "{}", stderr(&o));
    assert!(!out.exists());
}

/// A study file takes `env` in `[defaults]` and per variant; each variant's rows equal what
/// `ftql run --env ... --seeds` computes for the same seeds.
#[test]
fn studies_run_every_environment() {
    use crate::common::{EXECUTION_COLUMNS, ftql, stderr};
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("envs.toml");
    std::fs::write(
        &file,
        "name = \"envs\"\nseeds = 5\nbase_seed = 3\n\n[defaults]\nenv = \"cartpole\"\nepisodes = 60\n\n\
         [[variant]]\nname = \"QL cartpole\"\nalgo = \"ql\"\nmax_steps = 40\n\n\
         [[variant]]\nname = \"FTQL acrobot\"\nalgo = \"ftql\"\nenv = \"acrobot\"\nk = 10\nr_star = 0\n",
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
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // Rows as (column, value) maps without the execution columns.
    type Row = std::collections::BTreeMap<String, String>;
    let rows = |path: &std::path::Path| -> Vec<Row> {
        let mut r = csv::Reader::from_path(path).unwrap();
        let h: Vec<String> = r.headers().unwrap().iter().map(str::to_string).collect();
        r.records()
            .map(|x| {
                let x = x.unwrap();
                h.iter()
                    .zip(x.iter())
                    .filter(|(k, _)| !EXECUTION_COLUMNS.contains(&k.as_str()))
                    .map(|(k, v)| (k.clone(), v.to_string()))
                    .collect()
            })
            .collect()
    };
    let study = rows(&out.join("runs.csv"));
    assert_eq!(study.len(), 10);
    let runs = [
        vec!["--env", "cartpole", "--max-steps", "40"],
        vec![
            "--env", "acrobot", "--algo", "ftql", "--k", "10", "--r-star", "0",
        ],
    ];
    for (variant, args) in runs.iter().enumerate() {
        let csv = dir.path().join(format!("run{variant}.csv"));
        let mut a = vec![
            "run",
            "--seeds",
            "5",
            "--seed",
            "3",
            "--episodes",
            "60",
            "--out",
        ];
        a.push(csv.to_str().unwrap());
        a.extend(args);
        let o = ftql(&a);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let run = rows(&csv);
        let mut shared = 0;
        for (r, s) in run.iter().zip(&study[variant * 5..variant * 5 + 5]) {
            for (k, v) in r {
                if let Some(w) = s.get(k) {
                    assert_eq!(v, w, "variant {variant} column {k}");
                    shared += 1;
                }
            }
        }
        assert!(
            shared >= 5 * 8,
            "variant {variant}: {shared} cells compared"
        );
    }
    // A key of another environment is refused with the file and the variant named.
    std::fs::write(
        &file,
        "name = \"bad\"\nseeds = 2\n[defaults]\nenv = \"acrobot\"\n[[variant]]\nname = \"X\"\nalgo = \"ql\"\nmasscart = 2.0\n",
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
        stderr(&o).contains("masscart") && stderr(&o).contains("acrobot"),
        "{}",
        stderr(&o)
    );
    assert!(!bad.exists());
}

/// A shift during training on CartPole: from episode E + 1 the changed parameters apply (here a
/// 15-step time limit, so success means lasting 15 steps), the table and epsilon carry on, and the
/// re-success metrics count from the shift. A key of another environment is refused by name.
#[test]
fn shifts_change_the_new_tasks_mid_training() {
    use ftql::engine::scalar;
    use ftql::learn::options::Options;
    let cfg = Options::from_toml(
        "env = 'cartpole'\nepisodes = 80\nshift_at = 30\nshift = { max_steps = 15, masspole = 0.2 }",
    )
    .unwrap()
    .to_config()
    .unwrap();
    let out = scalar::run(&cfg, 4);
    assert!(out.episodes[..30].iter().any(|e| e.steps > 15));
    assert!(out.episodes[30..].iter().all(|e| e.steps <= 15));
    // A success is an episode that lasted the new limit (one that falls on its 15th step is not).
    let wins: Vec<_> = out.episodes[30..].iter().filter(|e| e.success).collect();
    assert!(wins.len() > 10 && wins.iter().all(|e| e.steps == 15));
    assert_eq!(out.after_change.unwrap().at, 30);
    let dir = tempfile::tempdir().unwrap();
    crate::common::assert_run_refused(
        &dir.path().join("x.csv"),
        &[
            (
                &[
                    "--env",
                    "cartpole",
                    "--shift-at",
                    "5",
                    "--shift",
                    "force=0.1",
                ],
                "force",
            ),
            (
                &[
                    "--env",
                    "acrobot",
                    "--shift-at",
                    "5",
                    "--shift",
                    "masspole=0.2",
                ],
                "masspole",
            ),
            (&["--shift-at", "5", "--shift", "link_moi=2"], "link_moi"),
            (
                &["--env", "cartpole", "--shift-at", "5", "--shift", "tau=0"],
                "tau",
            ),
        ],
        &["not a parameter of --env", "allowed"],
    );
}

/// A per-component start range (docs#parameters): each component drawn in its own box, in state order.
#[test]
fn start_ranges_per_component() {
    use ftql::learn::Task;
    use ftql::learn::options::Options;
    let cfg = Options::from_toml(
        "env = 'cartpole'\nstart_low = [-0.2, 0, 0.1, -0.01]\nstart_high = [0.2, 0, 0.1, 0.01]",
    )
    .unwrap()
    .to_config()
    .unwrap();
    let Task::CartPole(p) = cfg.task else {
        panic!()
    };
    assert_eq!(
        (p.start_low, p.start_high),
        ([-0.2, 0.0, 0.1, -0.01], [0.2, 0.0, 0.1, 0.01])
    );
    let mut us = [0.25, 0.5, 0.75, 1.0 - 1e-9].into_iter();
    let s = p.reset(|| us.next().unwrap());
    assert_eq!((s[1], s[2]), (0.0, 0.1));
    assert_eq!(s[0], -0.2 + (0.2 - -0.2) * 0.25);
    assert!(s[3] < 0.01 && s[3] > 0.0099);
}

/// Summaries count Mountain Car's car-steps and the other tasks' env steps (a CartPole run must not
/// report car-steps).
#[test]
fn summaries_name_the_steps_of_their_environment() {
    use crate::common::{ftql, stdout};
    for (env, word, not) in [
        ("cartpole", "M env steps/s", "car-steps"),
        ("acrobot", "M env steps/s", "car-steps"),
        ("mountaincar", "M car-steps/s", "env steps"),
    ] {
        let o = ftql(&[
            "run",
            "--env",
            env,
            "--seeds",
            "2",
            "--episodes",
            "20",
            "--threads",
            "1",
        ]);
        assert_eq!(o.status.code(), Some(0), "{env}");
        assert!(stdout(&o).contains(word), "{env}: {}", stdout(&o));
        assert!(!stdout(&o).contains(not), "{env}: {}", stdout(&o));
    }
}
