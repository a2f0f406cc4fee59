//! The binary as a user runs it.

use crate::common::*;
use std::path::Path;

#[test]
fn run_defaults_prints_a_b_c_and_writes_episode_csv() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ql.csv");
    let o = ftql(&[
        "run",
        "--algo",
        "ql",
        "--seed",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = stdout(&o);
    for key in [
        "A (first successful window)",
        "B (3 successful",
        "C (successful",
        "first success",
        "steps/s",
    ] {
        assert!(s.contains(key), "{key} missing from\n{s}");
    }
    let mut rdr = csv::Reader::from_path(&out).unwrap();
    assert_eq!(
        rdr.headers().unwrap().iter().collect::<Vec<_>>(),
        ["episode", "return", "steps", "epsilon", "ft_fired", "r_ref"]
    );
    let rows: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 3000);
    assert_eq!(&rows[0][0], "1");
    assert_eq!(&rows[0][3], "0.8");
    assert_eq!(&rows[0][5], "");
    // The summary's A agrees with the CSV's returns.
    let returns: Vec<f64> = rows.iter().map(|r| r[1].parse().unwrap()).collect();
    let m = ftql::metrics::WindowMetrics::from_returns(&returns, 10);
    assert!(s.contains(&format!("window)      {}", m.a.unwrap())), "{s}");
    // No temporary files left behind.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn run_is_deterministic_per_seed() {
    let dir = tempfile::tempdir().unwrap();
    let f = |n: &str, algo: &[&str], seed: &str| {
        let p = dir.path().join(n);
        let mut args = vec![
            "run",
            "--episodes",
            "1500",
            "--seed",
            seed,
            "--out",
            p.to_str().unwrap(),
        ];
        args.extend(algo);
        let o = ftql(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        std::fs::read_to_string(p).unwrap()
    };
    let ft = ["--algo", "ftql", "--k", "0.1"];
    assert!(
        f("a.csv", &ft, "7") == f("b.csv", &ft, "7"),
        "same seed, different output"
    );
    assert!(
        f("a.csv", &[], "7") == f("b.csv", &[], "7"),
        "same seed, different output"
    );
    assert!(
        f("a.csv", &[], "7") != f("c.csv", &[], "8"),
        "seeds 7 and 8 gave the same run"
    );
    let t = f("d.csv", &ft, "7");
    let second = t.lines().nth(2).unwrap();
    assert!(
        second.contains("true"),
        "episode 2 must fire under R* = 200: {second}"
    );
}

#[test]
fn bound_table1_prints_the_table_and_flags_the_misprint() {
    let o = ftql(&["bound", "--table1"]);
    assert!(o.status.success());
    let s = stdout(&o);
    for v in [
        "6.3246", "6.3153", "6.3344", "6.2631", "-0.1513", "-0.1470%", "+0.1550%", "-0.9724%",
        "-9.09%", "+11.11%",
    ] {
        assert!(s.contains(v), "{v} missing");
    }
    assert_eq!(s.matches("NO (see below)").count(), 1);
    assert!(s.contains("DISCREPANCY"));
    let o = ftql(&["bound", "--k", "1", "--r", "0.5", "--v0", "10"]);
    assert!(o.status.success());
    assert!(stdout(&o).contains("6.324555"), "{}", stdout(&o));
}

#[test]
fn replay_reads_stdin_and_rejects_actions_after_the_end() {
    use std::io::Write;
    use std::process::{Command, Stdio};
    let mut child = Command::new(env!("CARGO_BIN_EXE_ftql"))
        .args(["replay", "--position", "-0.5"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(b"2\n2\n0\n").unwrap();
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success());
    assert_eq!(stdout(&o).lines().count(), 5);
    let many = vec!["1"; 201].join(",");
    let o = ftql(&["replay", "--position", "-0.5", "--actions", &many]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("truncated"), "{}", stderr(&o));
    assert!(stdout(&o).is_empty());
}

/// Every kind of bad value: exit code 2, a message naming the flag (and the allowed range), and no
/// output file.
#[test]
fn bad_input_exits_2_names_the_flag_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("never.csv");
    let o = out.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["run", "--alpha", "1.5"], "--alpha"),
        (vec!["run", "--alpha", "0"], "--alpha"),
        (vec!["run", "--alpha", "NaN"], "--alpha"),
        (vec!["run", "--gamma", "1.01"], "--gamma"),
        (vec!["run", "--epsilon", "-0.1"], "--epsilon"),
        (vec!["run", "--epsilon", "inf"], "--epsilon"),
        (vec!["run", "--episodes", "0"], "--episodes"),
        (vec!["run", "--episodes", "-3"], "--episodes"),
        (vec!["run", "--window", "0"], "--window"),
        (vec!["run", "--window", "5000"], "--window"),
        (vec!["run", "--goal-reward", "inf"], "--goal-reward"),
        (vec!["run", "--grid", "0x15"], "--grid"),
        (vec!["run", "--grid", "big"], "--grid"),
        (vec!["run", "--schedule", "cosine"], "--schedule"),
        (vec!["run", "--q-init", "ones"], "--q-init"),
        (vec!["run", "--cos", "fast"], "--cos"),
        (vec!["run", "--seed", "-1"], "--seed"),
        (vec!["run", "--algo", "sarsa"], "--algo"),
        (vec!["run", "--algo", "ftql", "--k", "0"], "--k"),
        (vec!["run", "--algo", "ftql", "--k", "-1"], "--k"),
        (vec!["run", "--algo", "ftql", "--r", "1"], "--r"),
        (vec!["run", "--algo", "ftql", "--r", "0"], "--r"),
        (vec!["run", "--algo", "ftql", "--r-star", "nan"], "--r-star"),
        (vec!["run", "--algo", "ftql", "--eta", "inf"], "--eta"),
        (
            vec!["run", "--algo", "ftql", "--target", "first"],
            "--target",
        ),
        (
            vec!["run", "--algo", "ftql", "--reference", "none"],
            "--reference",
        ),
        (vec!["run", "--algo", "ql", "--k", "1"], "--k"),
        (vec!["run", "--alpha", "abc"], "--alpha"),
    ];
    for (mut args, flag) in cases {
        args.extend(["--out", o]);
        let r = ftql(&args);
        let err = stderr(&r);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(flag),
            "{args:?}: message does not name {flag}: {err}"
        );
        assert!(!out.exists(), "{args:?} wrote a file");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            0,
            "{args:?} left a file"
        );
    }
    // Range messages say what is allowed.
    let r = ftql(&["run", "--alpha", "1.5"]);
    assert!(stderr(&r).contains("0 < alpha <= 1"), "{}", stderr(&r));

    let other: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["replay", "--position", "0.7", "--actions", "1"],
            "--position",
        ),
        (
            vec!["replay", "--position", "-1.3", "--actions", "1"],
            "--position",
        ),
        (
            vec![
                "replay",
                "--position",
                "-0.5",
                "--velocity",
                "0.08",
                "--actions",
                "1",
            ],
            "--velocity",
        ),
        (
            vec!["replay", "--position", "-0.5", "--actions", "0,3"],
            "allowed actions are 0, 1, 2",
        ),
        (
            vec![
                "replay",
                "--position",
                "-0.5",
                "--actions-file",
                "/nonexistent/acts",
            ],
            "/nonexistent/acts",
        ),
        (vec!["bound", "--k", "0", "--r", "0.5", "--v0", "1"], "--k"),
        (vec!["bound", "--k", "1", "--r", "1.5", "--v0", "1"], "--r"),
        (
            vec!["bound", "--k", "1", "--r", "0.5", "--v0", "-1"],
            "--v0",
        ),
        (vec!["bound", "--k", "1"], "--r"),
    ];
    for (args, needle) in other {
        let r = ftql(&args);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {}", stderr(&r));
        assert!(stderr(&r).contains(needle), "{args:?}: {}", stderr(&r));
        assert!(stdout(&r).is_empty(), "{args:?} printed {}", stdout(&r));
    }
}

/// docs#exact-values: what `solve` and the runs cannot compute exactly is an error that names
/// it (2 for the options, 1 for an accuracy doubles cannot give), and no file is written.
#[test]
fn the_exact_optimum_refuses_what_it_cannot_compute() {
    let dir = tempfile::tempdir().unwrap();
    let q = dir.path().join("q.npy");
    let qo = q.to_str().unwrap();
    let cases: Vec<(Vec<&str>, i32, &str)> = vec![
        (
            vec!["solve", "--env", "FrozenLake-v1", "--max-steps", "5"],
            2,
            "--horizon 5",
        ),
        (
            vec!["solve", "--env", "CliffWalking-v1", "--action-noise", "0.3"],
            2,
            "--action-noise",
        ),
        (
            vec!["solve", "--env", "FrozenLake-v1", "--horizon", "0"],
            2,
            "--horizon",
        ),
        (
            vec!["solve", "--env", "FrozenLake-v1", "--tol", "1e-16"],
            1,
            "rounding of doubles",
        ),
        (
            vec![
                "solve",
                "--env",
                "FrozenLake8x8-v1",
                "--gamma",
                "0.99",
                "--reward-goal",
                "1e8",
            ],
            1,
            "rounding of doubles",
        ),
        (
            vec![
                "run",
                "--env",
                "FrozenLake8x8-v1",
                "--gamma",
                "0.99",
                "--reward-goal",
                "1e8",
                "--seeds",
                "2",
                "--episodes",
                "5",
            ],
            2,
            "--gamma",
        ),
    ];
    for (mut args, code, needle) in cases {
        args.extend(["--out", qo]);
        let r = ftql(&args);
        assert_eq!(r.status.code(), Some(code), "{args:?}: {}", stderr(&r));
        assert!(stderr(&r).contains(needle), "{args:?}: {}", stderr(&r));
        assert!(!q.exists(), "{args:?} wrote a file");
    }
    // A coarser accuracy is given, and the cut task's optimum is printed beside Q*'s.
    let r = ftql(&[
        "solve",
        "--env",
        "FrozenLake8x8-v1",
        "--gamma",
        "0.99",
        "--reward-goal",
        "1e8",
        "--tol",
        "1e-3",
        "--horizon",
        "200",
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    assert!(
        stdout(&r).contains("V*_200(s0) of the task cut at 200 steps"),
        "{}",
        stdout(&r)
    );
    // A run whose options change the task gets no columns against Q*, and says so.
    let rows = dir.path().join("rows.csv");
    let r = ftql(&[
        "run",
        "--env",
        "CliffWalking-v1",
        "--action-noise",
        "0.3",
        "--seeds",
        "2",
        "--episodes",
        "5",
        "--out",
        rows.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    assert!(
        stderr(&r).contains("no columns against Q*"),
        "{}",
        stderr(&r)
    );
    let header = std::fs::read_to_string(&rows).unwrap();
    assert!(
        !header
            .lines()
            .next()
            .unwrap()
            .contains("first_optimal_episode")
    );
}

/// A negative count or seed is named as negative, with what is allowed, in every command that
/// takes one (not u64's "invalid digit found in string").
#[test]
fn negative_counts_and_seeds_say_so() {
    let cases: [&[&str]; 6] = [
        &["run", "--seeds", "-5"],
        &["run", "--seed", "-1"],
        &["study", "--config", "studies/table3.toml", "--seeds", "-3"],
        &["study", "--config", "studies/table3.toml", "--chunk", "-3"],
        &["table3", "--base-seed", "-2"],
        &["eval", "--model", "m.safetensors", "--seed", "-4"],
    ];
    for args in cases {
        let r = ftql(args);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {}", stderr(&r));
        let e = stderr(&r);
        assert!(e.contains("is negative: "), "{args:?}: {e}");
        assert!(e.contains("at least"), "{args:?}: {e}");
    }
}

#[test]
fn unwritable_output_fails_before_running() {
    // A folder that cannot be made: a file stands in its way (refused even for root).
    let tmp = tempfile::tempdir().unwrap();
    let blocker = tmp.path().join("a-file");
    std::fs::write(&blocker, "").unwrap();
    let under_a_file = blocker.join("dir/out.csv");
    for target in [under_a_file.to_str().unwrap(), "/proc/ftql.csv"] {
        let r = ftql(&["run", "--out", target]);
        assert_eq!(r.status.code(), Some(2), "{}", stderr(&r));
        assert!(stderr(&r).contains(target), "{}", stderr(&r));
        // The user's path, never the temporary file beside it.
        assert!(!stderr(&r).contains(".ftql-"), "{}", stderr(&r));
        assert!(stdout(&r).is_empty(), "ran before failing: {}", stdout(&r));
        assert!(!Path::new(target).exists());
    }
    let r = ftql(&["run", "--out", under_a_file.to_str().unwrap()]);
    assert!(
        stderr(&r).contains(&format!(
            "cannot make its folder {}",
            blocker.join("dir").display()
        )),
        "{}",
        stderr(&r)
    );
    let dir = tempfile::tempdir().unwrap();
    let r = ftql(&["run", "--out", dir.path().to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(2));
}

/// `ftql run --seeds`: one row per seed, identical (but for wall-clock columns) across engines,
/// thread counts and lane widths.
#[test]
fn run_seeds_is_identical_across_engines_threads_and_widths() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, extra: &[&str]| {
        let p = dir.path().join(name);
        let mut args = vec![
            "run",
            "--algo",
            "ftql",
            "--k",
            "10",
            "--episodes",
            "400",
            "--seeds",
            "21",
            "--base-seed",
            "5",
        ];
        args.extend(extra);
        args.extend(["--out", p.to_str().unwrap()]);
        let o = ftql(&args);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        let mut rdr = csv::Reader::from_path(&p).unwrap();
        let h = rdr.headers().unwrap().clone();
        let execution: Vec<usize> = h
            .iter()
            .enumerate()
            .filter(|(_, c)| crate::common::EXECUTION_COLUMNS.contains(c))
            .map(|(i, _)| i)
            .collect();
        assert_eq!(execution.len(), 2);
        let rows: Vec<Vec<String>> = rdr
            .records()
            .map(|r| {
                r.unwrap()
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| !execution.contains(i))
                    .map(|(_, v)| v.to_string())
                    .collect()
            })
            .collect();
        (h, rows)
    };
    let (h, base) = run("a.csv", &["--threads", "1"]);
    assert_eq!(
        h.iter().collect::<Vec<_>>(),
        [
            "seed",
            "first_success_episode",
            "a",
            "b",
            "c",
            "steps_to_first_success",
            "wall_ns_to_first_success",
            "total_steps",
            "ft_corrections",
            "change_at",
            "re_success",
            "after_change",
            "group_lanes"
        ]
    );
    assert_eq!(base.len(), 21);
    assert_eq!(base[0][0], "5");
    assert_eq!(base[20][0], "25");
    assert!(
        base.iter().all(|r| r[7] == "399"),
        "every episode after the first corrects under R* = 200"
    );
    for extra in [
        &["--threads", "2"][..],
        &["--engine", "scalar", "--threads", "2"],
        &["--width", "x4", "--threads", "2"],
    ] {
        assert_eq!(run("b.csv", extra).1, base, "{extra:?}");
    }
    // With docs#perturbations's noises and a shift on, still one answer whatever the engine, threads or width.
    let perturbed = [
        "--action-noise",
        "0.1",
        "--obs-noise-velocity",
        "0.003",
        "--shift-at",
        "200",
        "--shift",
        "velocity_noise=0.001,force=0.0011",
    ];
    let (_, noisy) = run("n.csv", &[&perturbed[..], &["--threads", "1"]].concat());
    assert_ne!(noisy, base);
    assert!(noisy.iter().all(|r| r[8] == "200"), "change_at column");
    for extra in [
        &["--threads", "2"][..],
        &["--engine", "scalar", "--threads", "2"],
        &["--width", "x4", "--threads", "2"],
    ] {
        let args = [&perturbed[..], extra].concat();
        assert_eq!(run("nb.csv", &args).1, noisy, "{args:?}");
    }
}

#[test]
fn bad_plans_exit_2() {
    for (args, needle) in [
        (vec!["run", "--seeds", "0"], "--seeds"),
        (vec!["run", "--seeds", "4", "--threads", "0"], "--threads"),
        (vec!["run", "--seeds", "4", "--cos", "libm"], "--cos"),
        (
            vec!["run", "--seeds", "2", "--seed", "18446744073709551615"],
            "overflows",
        ),
        (vec!["run", "--engine", "gpu"], "--engine"),
        (vec!["bench", "--reps", "0"], "--reps"),
        (vec!["bench", "--warmup", "61"], "--warmup"),
        (vec!["bench", "--only", "gpu"], "--only"),
    ] {
        let r = ftql(&args);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {}", stderr(&r));
        assert!(stderr(&r).contains(needle), "{args:?}: {}", stderr(&r));
    }
}

#[test]
fn bench_reports_every_workload_as_json() {
    let o = ftql(&[
        "bench",
        "--quick",
        "--reps",
        "1",
        "--threads",
        "2",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    for w in ["scalar_env", "batch_env", "scalar_learner", "batch_learner"] {
        for t in ["threads_1", "threads_all"] {
            let x = v[w][t].as_f64().unwrap_or(0.0);
            assert!(x > 0.0, "{w}.{t} = {x}");
        }
    }
    assert_eq!(v["threads_all"], 2);
    assert!(v["machine"]["cpu"].as_str().is_some_and(|s| !s.is_empty()));
    // A profile runs one workload alone and says how many car-steps it took.
    let o = ftql(&[
        "bench",
        "--quick",
        "--only",
        "batch-env",
        "--reps",
        "1",
        "--threads",
        "1",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    // QUICK: 64 cars x 200 ticks, once on each of the two columns.
    assert_eq!(v["batch_env"]["steps"], 2 * 64 * 200);
    for w in ["scalar_env", "scalar_learner", "batch_learner"] {
        assert!(v[w]["threads_1"].is_null() && v[w]["steps"] == 0, "{w} ran");
    }
}

/// The shipped study files parse; `studies/table3.toml` is exactly what `ftql table3` runs.
#[test]
fn shipped_studies_parse_and_table3_matches() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("studies");
    let t = ftql::study::config::load(&root.join("table3.toml")).unwrap();
    let builtin = ftql::study::Study::table3(t.seeds, t.base_seed);
    assert_eq!(t.variants, builtin.variants);
    let a = ftql::study::config::load(&root.join("ambiguities.toml")).unwrap();
    assert_eq!(a.variants.len(), 300);
    assert_eq!(a.plot.len(), 8);
    // Every FTQL variant has a QL baseline with the same other settings.
    for i in 0..a.variants.len() {
        if a.variants[i].cfg.tabular().unwrap().finite_time.is_some() {
            let b = ftql::study::analysis::baseline_of(&a, i).expect("baseline");
            assert!(a.variants[b].name.ends_with("| QL"));
        }
    }
    // Every shipped study parses and validates.
    for e in std::fs::read_dir(&root).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let s =
                ftql::study::config::load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            assert!(!s.variants.is_empty(), "{}", p.display());
        }
    }
    // The deep studies name what they say they run.
    let names = |f: &str| -> Vec<String> {
        let s = ftql::study::config::load(&root.join(f)).unwrap();
        s.variants.iter().map(|v| v.cfg.algo_name()).collect()
    };
    let five = "dqn+double+dueling+per+n3+c51".to_string();
    let t2 = names("table2.toml");
    assert!(
        t2.contains(&"rainbow".to_string()) && t2.contains(&five),
        "{t2:?}"
    );
    assert!(
        t2.contains(&"ft-rainbow".to_string()) && t2.contains(&"ft-dqn".to_string()),
        "{t2:?}"
    );
    let f4 = names("figure4.toml");
    assert!(
        f4.contains(&"rainbow".to_string()) && f4.contains(&"ft-rainbow".to_string()),
        "{f4:?}"
    );
    let ftc = names("table2-ft-corrections.toml");
    assert_eq!(ftc, ["ft-dqn", "ft-rainbow"]);
    // Stage 5 of the tuning study is the preset itself, beside the zoo's DQN.
    let s5 = ftql::study::config::load(&root.join("rainbow-tuning-5.toml")).unwrap();
    let preset = ftql::learn::deep::DeepConfig::rainbow();
    assert!(s5.variants.iter().any(|v| match &v.cfg {
        ftql::learn::options::Learner::Deep(c) => c == &preset,
        _ => false,
    }));
}

/// A bad study file: exit 2, the key named, nothing written.
#[test]
fn bad_study_file_exits_2_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("bad.toml");
    std::fs::write(
        &cfg,
        "name = 'x'\nseeds = 10\n[[variant]]\nname = 'v'\ngamma = 7\n",
    )
    .unwrap();
    let out = dir.path().join("out");
    let r = ftql(&[
        "study",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(r.status.code(), Some(2), "{}", stderr(&r));
    assert!(stderr(&r).contains("`gamma` = 7"), "{}", stderr(&r));
    assert!(!out.exists());
    std::fs::write(
        &cfg,
        "name = 'x'\nseeds = 10\n[[variant]]\nname = 'v'\nepsilon = 'high'\n",
    )
    .unwrap();
    let r = ftql(&[
        "study",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(r.status.code(), Some(2));
    assert!(stderr(&r).contains("epsilon"), "{}", stderr(&r));
    let r = ftql(&["study", "--config", "/nonexistent.toml"]);
    assert_eq!(r.status.code(), Some(2));
}

/// A small study end to end: every output file, loadable, and the same numbers on 1 and 2 threads.
#[test]
fn table3_writes_every_output() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, threads: &str| {
        let out = dir.path().join(name);
        let r = ftql(&[
            "table3",
            "--seeds",
            "24",
            "--threads",
            threads,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(r.status.success(), "{}", stderr(&r));
        assert!(stdout(&r).contains("M car-steps/s"), "{}", stdout(&r));
        out
    };
    let a = run("a", "1");
    for f in [
        "table3.md",
        "table3.csv",
        "table3.json",
        "runs.csv",
        "curves.png",
        "curves.svg",
        "reached_top.png",
        "reached_top.svg",
        "a_distribution.png",
        "a_distribution.svg",
    ] {
        let p = a.join(f);
        assert!(
            p.metadata().map(|m| m.len() > 100).unwrap_or(false),
            "{f} missing or empty"
        );
    }
    assert!(
        std::fs::read(a.join("curves.png"))
            .unwrap()
            .starts_with(b"\x89PNG")
    );
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(a.join("table3.json")).unwrap()).unwrap();
    assert_eq!(json["variants"].as_array().unwrap().len(), 4);
    assert_eq!(json["study"]["seeds"], 24);
    assert!(json["meta"]["machine"]["cpu"].is_string());
    let runs = std::fs::read_to_string(a.join("runs.csv")).unwrap();
    assert_eq!(runs.lines().count(), 1 + 4 * 24);
    assert!(runs.lines().nth(1).unwrap().starts_with("QL,0,"));
    assert!(runs.lines().last().unwrap().starts_with("FTQL k=0.1,23,"));
    // The tidy CSV is identical across thread counts except for wall-clock figures.
    let b = run("b", "2");
    let strip = |d: &std::path::Path| -> Vec<String> {
        std::fs::read_to_string(d.join("table3.csv"))
            .unwrap()
            .lines()
            .filter(|l| !l.contains("wall_ns"))
            .map(str::to_string)
            .collect()
    };
    assert_eq!(strip(&a), strip(&b));
}

/// What the reports must show at a glance (issue: reports that show the answer).
#[test]
fn reports_show_coinciding_lines_empty_wall_rows_and_a_console_table() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t");
    let r = ftql(&["table3", "--seeds", "8", "--out", out.to_str().unwrap()]);
    assert!(r.status.success(), "{}", stderr(&r));
    // The console summary: a header row, a rule, one row per variant.
    let so = stdout(&r);
    // After the header (the command as given, every setting, the study's variants).
    assert!(so.starts_with("ftql table3 --seeds 8 --out "), "{so}");
    let lines: Vec<&str> = so.lines().skip(3).collect();
    assert!(
        lines[0].starts_with("variant") && lines[0].contains("median A [IQR]"),
        "{so}"
    );
    assert!(lines[0].contains("P(better) on A, Holm p"), "{so}");
    assert!(lines[1].starts_with("-------"), "{so}");
    assert!(lines[2].starts_with("QL "), "{so}");
    assert!(lines[3].starts_with("FTQL k=10 "), "{so}");
    let md = std::fs::read_to_string(out.join("table3.md")).unwrap();
    // FTQL never succeeds under the paper's reading: its hdr rows have no percentiles, not 0.00.
    let row = md
        .lines()
        .find(|l| l.starts_with("| FTQL k=1 | 0 |"))
        .unwrap_or_else(|| panic!("no wall row for FTQL k=1:\n{md}"));
    assert_eq!(row, "| FTQL k=1 | 0 | – | – | – | – | – | – |");
    assert!(md.contains("per learner p50"));
    assert!(md.contains("group clock"));
    // The three FTQL lines lie on one another: named, and drawn dashed.
    assert!(
        md.contains("In `reached_top`, **FTQL k=1** coincides with **FTQL k=10** exactly"),
        "{md}"
    );
    assert!(md.contains("In `curves`, **FTQL k=0.1** coincides with **FTQL k=10**"));
    assert!(!md.contains("**QL** coincides"));
    // QL stays on the -200 floor for most of its curve, under FTQL k=10's flat line (and not under
    // its dashed copies, which add no width): drawn wider beneath it, and named.
    assert!(
        md.contains("In `curves`, **QL** lies under **FTQL k=10** over"),
        "{md}"
    );
    assert!(!md.contains("lies under **FTQL k=1**"), "{md}");
    let curves = std::fs::read_to_string(out.join("curves.svg")).unwrap();
    assert!(
        curves.contains("QL (under FTQL k=10, drawn wider)"),
        "the legend names the line QL lies under"
    );
    let svg = std::fs::read_to_string(out.join("reached_top.svg")).unwrap();
    assert!(svg.contains("FTQL k=1 (0.0% by episode 3000) (= FTQL k=10, dashed)"));
    assert!(
        svg.contains("QL (100.0% by episode 3000)"),
        "QL reaches the top in every run"
    );
    // Holm p values reach the tidy CSV; group lanes reach runs.csv.
    let csv = std::fs::read_to_string(out.join("table3.csv")).unwrap();
    assert!(csv.contains("FTQL k=10,A,mann_whitney_p_holm,"));
    let runs = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    assert!(runs.lines().next().unwrap().ends_with(",group_lanes"));
}

/// The README's examples run in a fresh clone: the default output folders are outside results/.
#[test]
fn default_outputs_go_to_out_not_results() {
    let dir = tempfile::tempdir().unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_ftql"))
        .args(["table3", "--seeds", "2"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.path().join("out/table3/table3.md").exists());
    assert!(!dir.path().join("results").exists());
    let study = dir.path().join("s.toml");
    std::fs::write(
        &study,
        "name = \"s\"\nseeds = 2\n[defaults]\nepisodes = 20\n[[variant]]\nname = \"QL\"\n",
    )
    .unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_ftql"))
        .args(["study", "--config", "s.toml"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.path().join("out/s/s.md").exists());
}

#[test]
fn a_short_run_gets_a_window_that_fits() {
    // The default window (10) shrinks to a 3-episode run; an explicit one is still checked.
    let o = ftql(&["run", "--episodes", "3", "--seed", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains(" --episodes 3 ") && stdout(&o).contains(" --window 3 "));
    let o = ftql(&["run", "--episodes", "3", "--window", "5"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--window"), "{}", stderr(&o));
}

#[test]
fn out_dash_writes_the_rows_to_stdout_and_the_summary_to_stderr() {
    let o = ftql(&["run", "--seeds", "3", "--episodes", "20", "--out", "-"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = stdout(&o);
    let lines: Vec<&str> = rows.lines().collect();
    assert!(
        lines[0].starts_with("seed,first_success_episode,"),
        "{rows}"
    );
    assert_eq!(lines.len(), 4, "{rows}");
    assert!(
        stderr(&o).contains("ftql run --seeds 3 --out - --episodes 20")
            || stderr(&o).contains("--seed 0 --seeds 3"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_closed_pipe_ends_the_program_quietly() {
    use std::io::{BufRead, BufReader};
    use std::os::unix::process::ExitStatusExt;
    use std::process::{Command, Stdio};
    // 20,000 rows are far more than a pipe buffers: the writer meets the closed pipe.
    let mut child = Command::new(env!("CARGO_BIN_EXE_ftql"))
        .args(["run", "--seeds", "20000", "--episodes", "2", "--out", "-"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert!(first.starts_with("seed,"), "{first}");
    let out = child.wait_with_output().unwrap();
    const SIGPIPE: i32 = 13; // Linux's number
    assert_eq!(out.status.signal(), Some(SIGPIPE), "{:?}", out.status);
    assert!(!stderr(&out).contains("panicked"), "{}", stderr(&out));
}

#[test]
fn an_out_path_that_is_not_a_regular_file_is_written_in_place() {
    // A symlink to /dev/null: the atomic rename would replace the link (and, as root, a device)
    // with a regular file.
    let dir = tempfile::tempdir().unwrap();
    let link = dir.path().join("sink.csv");
    std::os::unix::fs::symlink("/dev/null", &link).unwrap();
    let o = ftql(&[
        "run",
        "--seeds",
        "2",
        "--episodes",
        "20",
        "--out",
        link.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let md = std::fs::symlink_metadata(&link).unwrap();
    assert!(md.file_type().is_symlink(), "the link is still a link");
    use std::os::unix::fs::FileTypeExt;
    assert!(
        std::fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device()
    );
}

#[test]
fn a_build_for_another_cpu_stops_with_a_message_not_sigill() {
    // qemu-user emulates older CPUs: Haswell has AVX2, FMA and BMI, and none of ADX, SHA,
    // RDSEED, VAES or AVX-512; Nehalem has SSE4.2 and POPCNT, and neither AVX nor BMI (so the
    // check itself must be baseline code, src/cpu.c). A build that uses what the CPU lacks must
    // say so and exit 2.
    const HASWELL: &[&str] = &[
        "sse3",
        "cmpxchg16b",
        "lahfsahf",
        "pclmulqdq",
        "ssse3",
        "fma",
        "sse4.1",
        "sse4.2",
        "movbe",
        "popcnt",
        "aes",
        "xsave",
        "avx",
        "f16c",
        "rdrand",
        "bmi1",
        "avx2",
        "bmi2",
        "lzcnt",
        "xsaveopt",
    ];
    const NEHALEM: &[&str] = &[
        "sse3",
        "cmpxchg16b",
        "lahfsahf",
        "ssse3",
        "sse4.1",
        "sse4.2",
        "popcnt",
    ];
    for (cpu, has) in [("Haswell", HASWELL), ("Nehalem", NEHALEM)] {
        stops_on(cpu, has);
    }
}

/// The native build under `qemu-x86_64 -cpu <cpu>` (a CPU with the features `has`): runs when it
/// needs nothing more, else exits 2 naming exactly the features beyond `has`.
fn stops_on(cpu: &str, has: &[&str]) {
    let o = match std::process::Command::new("qemu-x86_64")
        .args(["-cpu", cpu, env!("CARGO_BIN_EXE_ftql"), "--version"])
        .output()
    {
        Ok(o) => o,
        Err(_) => {
            assert!(
                std::env::var_os("CI").is_none(),
                "CI installs qemu-user (.ci/run)"
            );
            eprintln!("skipped: qemu-x86_64 is not installed (apt-get install qemu-user)");
            return;
        }
    };
    let beyond: Vec<&str> = ftql::cpu::features()
        .into_iter()
        .filter(|f| f.1 && !has.contains(&f.0))
        .map(|f| f.0)
        .collect();
    let err = stderr(&o);
    if beyond.is_empty() {
        assert!(o.status.success(), "{err}");
    } else {
        assert_eq!(o.status.code(), Some(2), "{cpu}: {err}");
        let line = err.lines().find(|l| l.starts_with("error: ")).unwrap_or("");
        assert!(
            line.starts_with(&format!("error: this CPU lacks {}:", beyond.join(", "))),
            "{line}"
        );
        assert!(line.contains("x86-64-v3"), "{line}");
    }
}

/// `--help` states each default the learners apply, from the code that applies it, and no
/// option's doc comment writes one in prose.
#[test]
fn help_defaults_come_from_the_code() {
    let o = ftql(&["run", "--help"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let help = stdout(&o);
    let t = ftql::learn::LearnerConfig::default();
    let z = ftql::learn::deep::DeepConfig::zoo();
    for want in [
        format!("Default: {} (ql, ftql)", t.alpha),
        format!(
            "Default: {} (ql, ftql); {} (deep on mountaincar)",
            t.gamma, z.gamma
        ),
        format!("Default: {} (ql, ftql)", t.episodes),
        format!(
            "Default: {} (dqn, double-dqn, dueling-dqn, ft-dqn on mountaincar)",
            z.lr
        ),
        "Names: force, gravity, velocity_noise".to_string(),
    ] {
        assert!(help.contains(&want), "{want} missing from --help");
    }
    // Each flag's help says its default once: the appended one.
    for flag in help.split("\n      --").skip(1) {
        let n = flag.matches("Default").count() + flag.matches("Zoo:").count();
        assert!(n <= 1, "a default written twice in --{flag}");
    }
    let d = ftql(&["defaults", "--algo", "ftql"]);
    assert!(stdout(&d).contains(&format!("| `--k` | `{0}` | `{0}` | `{0}` |", 1)));
}

/// A summary without its header and its clock: what a rerun must print again.
fn body(out: &str) -> Vec<String> {
    out.lines()
        .skip(2)
        .filter(|l| !l.contains("steps/s") && !l.contains(" ms") && !l.contains("M car-steps"))
        .map(str::to_string)
        .collect()
}

/// The words of a header line after `ftql run` (no value here holds a space).
fn words(line: &str) -> Vec<String> {
    line.split_whitespace().map(str::to_string).collect()
}

#[test]
fn a_runs_header_pastes_back_as_the_same_run() {
    for cmd in [
        "run --algo ftql --k 0.1 --r 0.7 --r-star 150 --episodes 400 --seed 3",
        "run --env cartpole --episodes 60 --masscart 1.5 --start-low -0.1 --start-high 0.1 --shift-at 30 --shift masspole=0.2",
        "run --env taxi --is-rainy 1 --fickle-passenger true --episodes 50 --seeds 3",
        "run --env frozenlake --is-slippery false --episodes 200 --eval-episodes 5 --robustness",
        "run --algo rainbow --total-steps 600 --learning-starts 100 --net 8 --eval-episodes 1",
        "run --algo dqn --per --n-step 2 --total-steps 600 --learning-starts 100 --net 8 --eval-episodes 1",
    ] {
        let args: Vec<&str> = cmd.split_whitespace().collect();
        let first = ftql(&args);
        assert!(first.status.success(), "{cmd}: {}", stderr(&first));
        let text = stdout(&first);
        let mut lines = text.lines();
        let given = lines.next().unwrap();
        let all = lines.next().unwrap();
        // The first line is the command as given, in the command's order of flags.
        assert!(given.starts_with("ftql run"), "{text}");
        for w in args.iter().filter(|w| w.starts_with("--")) {
            assert!(given.contains(w), "{w} missing from {given}");
        }
        // A switch reads true or false, never 1.0 or 0, even where it was given as 1.
        for switch in [
            "--is-rainy",
            "--is-slippery",
            "--robustness",
            "--fickle-passenger",
        ] {
            for line in [given, all] {
                if let Some(at) = line.find(&format!("{switch} ")) {
                    let v = line[at + switch.len() + 1..].split(' ').next().unwrap();
                    assert!(v == "true" || v == "false", "{switch} {v} in {line}");
                }
            }
        }
        // Both lines, pasted back, run the same learner(s).
        let all = all.strip_prefix("  all settings: ").expect(all);
        // As a shell reads it: a comment (a deep learner's name of its parts) is not a flag.
        let all = all.split(" #").next().unwrap();
        for again in [
            words(given)[1..].to_vec(),
            [vec!["run".to_string()], words(all)].concat(),
        ] {
            let again: Vec<&str> = again.iter().map(String::as_str).collect();
            let second = ftql(&again);
            assert!(second.status.success(), "{again:?}: {}", stderr(&second));
            assert_eq!(body(&stdout(&second)), body(&text), "{cmd} as {again:?}");
        }
    }
}

#[test]
fn algorithm_2s_settings_are_in_the_header() {
    let o = ftql(&["run", "--algo", "ftql", "--k", "0.1", "--episodes", "50"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = stdout(&o);
    let all = s.lines().nth(1).unwrap();
    for flag in [
        "--k 0.1 ",
        "--r 0.5 ",
        "--r-star 200 ",
        "--eta 0.2 ",
        "--target last ",
        "--reference corrected ",
    ] {
        assert!(all.contains(flag), "{flag} missing from {all}");
    }
}

#[test]
fn every_help_opens_with_examples_that_run() {
    let top = stdout(&ftql(&["--help"]));
    assert!(top.contains("Start here"), "{top}");
    let dir = tempfile::tempdir().unwrap();
    for sub in ["studies", "results"] {
        std::os::unix::fs::symlink(
            Path::new(env!("CARGO_MANIFEST_DIR")).join(sub),
            dir.path().join(sub),
        )
        .unwrap();
    }
    for sub in [
        "run", "eval", "replay", "solve", "bound", "table3", "study", "merge", "envs", "defaults",
        "bench",
    ] {
        let help = stdout(&ftql(&[sub, "--help"]));
        let examples: Vec<&str> = help
            .split("Examples:\n")
            .nth(1)
            .unwrap_or_else(|| panic!("{sub} --help has no examples:\n{help}"))
            .lines()
            .take_while(|l| l.starts_with("  ftql"))
            .collect();
        assert!(!examples.is_empty(), "{sub}");
        // `-h` holds them too, and fits a screen of 50 lines at 120 columns.
        let short = stdout(&ftql(&[sub, "-h"]));
        assert!(short.contains(examples[0].trim()), "{sub} -h");
        let rows: usize = short.lines().map(|l| l.len().div_ceil(120).max(1)).sum();
        assert!(rows <= 50, "{sub} -h takes {rows} rows at 120 columns");
        // A timing run is not run here: its numbers would be meaningless on a busy machine.
        if sub == "bench" {
            continue;
        }
        for ex in examples {
            let line = ex.split('#').next().unwrap().trim();
            let args: Vec<&str> = line.split_whitespace().skip(1).collect();
            let o = std::process::Command::new(ftql_bin())
                .args(&args)
                .current_dir(dir.path())
                .output()
                .unwrap();
            assert!(o.status.success(), "`{line}` failed: {}", stderr(&o));
        }
    }
}

#[test]
fn every_out_makes_its_missing_folders_alike() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("new/deeper/runs.csv");
    let r = ftql(&["run", "--episodes", "20", "--out", file.to_str().unwrap()]);
    assert!(r.status.success(), "{}", stderr(&r));
    assert!(file.is_file());
    let folder = dir.path().join("other/study");
    let r = ftql(&["table3", "--seeds", "2", "--out", folder.to_str().unwrap()]);
    assert!(r.status.success(), "{}", stderr(&r));
    assert!(folder.join("table3.md").is_file());
    // And both refuse alike where a file stands in the way.
    let blocker = dir.path().join("a-file");
    std::fs::write(&blocker, "").unwrap();
    for args in [
        vec!["run", "--episodes", "20", "--out"],
        vec!["table3", "--seeds", "2", "--out"],
    ] {
        let target = blocker.join("x/out");
        let mut args = args.clone();
        args.push(target.to_str().unwrap());
        let r = ftql(&args);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {}", stderr(&r));
        assert!(
            stderr(&r).contains(blocker.to_str().unwrap()),
            "{}",
            stderr(&r)
        );
    }
}
