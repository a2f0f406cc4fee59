//! `ftql run --save-model` and `ftql eval`: a saved network reproduces the training run's final
//! evaluation exactly, a saved Q table likewise, and bad files and flags are refused with exit 2.

use crate::common::{ftql, stderr, stdout};
use std::process::Output;

/// `ftql` with the words of `cmd` (paths here have no spaces).
fn sh(cmd: &str) -> Output {
    ftql(&cmd.split_whitespace().collect::<Vec<_>>())
}

/// The lines of the final evaluation (`greedy evaluation ...`, `under perturbations ...`).
fn eval_lines(out: &str) -> Vec<String> {
    out.lines()
        .filter(|l| l.contains("greedy evaluation") || l.contains("under perturbations"))
        .map(str::to_string)
        .collect()
}

#[test]
fn eval_of_a_saved_model_reproduces_training() {
    let dir = tempfile::tempdir().unwrap();
    for (algo, env) in [
        ("dqn", "cartpole"),
        ("dueling-dqn", "acrobot"),
        ("rainbow", "mountaincar"),
    ] {
        let m = dir.path().join(format!("{algo}-{env}.safetensors"));
        let m = m.to_str().unwrap();
        let train = sh(&format!(
            "run --algo {} --env {} --total-steps 1500 --learning-starts 200 --net 12 --eval-episodes 3 --robustness --seed 4 --save-model {}",
            algo, env, m
        ));
        assert!(train.status.success(), "{}", stderr(&train));
        let expected = eval_lines(&stdout(&train));
        assert_eq!(expected.len(), 2, "{}", stdout(&train));
        let ev = ftql(&["eval", "--model", m]);
        assert!(ev.status.success(), "{}", stderr(&ev));
        assert_eq!(eval_lines(&stdout(&ev)), expected, "{algo} on {env}");
        assert!(
            stdout(&ev).contains("the training run's final evaluation is the same"),
            "{}",
            stdout(&ev)
        );
        // Another seed's stream or a shift is another evaluation, and says nothing of training.
        let other = sh(&format!(
            "eval --model {} --episodes 7 --shift max_steps=20",
            m
        ));
        assert!(other.status.success(), "{}", stderr(&other));
        let o = stdout(&other);
        assert!(o.contains("greedy evaluation (7 episodes)"), "{o}");
        assert!(!o.contains("the training run's"), "{o}");
    }
}

#[test]
fn eval_of_a_saved_q_table_reproduces_training() {
    let dir = tempfile::tempdir().unwrap();
    let q = dir.path().join("q.npy");
    let q = q.to_str().unwrap();
    let train = sh(&format!(
        "run --env cartpole --grid 6x6x8x8 --episodes 300 --eval-episodes 20 --robustness --seed 0 --save-q {}",
        q
    ));
    assert!(train.status.success(), "{}", stderr(&train));
    let ev = sh(&format!(
        "eval --q-file {} --env cartpole --grid 6x6x8x8 --episodes 20 --robustness",
        q
    ));
    assert!(ev.status.success(), "{}", stderr(&ev));
    assert_eq!(eval_lines(&stdout(&ev)), eval_lines(&stdout(&train)));
    // The table read under another grid is refused, naming the shape.
    let bad = sh(&format!(
        "eval --q-file {} --env cartpole --grid 6x6x8x9",
        q
    ));
    assert_eq!(bad.status.code(), Some(2), "{}", stderr(&bad));
    assert!(stderr(&bad).contains("shape"), "{}", stderr(&bad));
}

#[test]
fn bad_models_and_flags_exit_2_without_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("m.safetensors");
    let ms = m.to_str().unwrap();
    let ok = sh(&format!(
        "run --algo dqn --env acrobot --total-steps 600 --learning-starts 100 --net 8 --eval-episodes 1 --save-model {}",
        ms
    ));
    assert!(ok.status.success(), "{}", stderr(&ok));
    let bytes = std::fs::read(&m).unwrap();
    let cut = dir.path().join("cut.safetensors");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let text = dir.path().join("text.safetensors");
    std::fs::write(&text, "not a model").unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["eval", "--model", cut.to_str().unwrap()],
            "not a safetensors file",
        ),
        (
            vec!["eval", "--model", text.to_str().unwrap()],
            "not a safetensors file",
        ),
        (
            vec!["eval", "--model", ms, "--env", "cartpole"],
            "trained on Acrobot-v1, not CartPole-v1",
        ),
        (
            vec!["eval", "--model", ms, "--shift", "force_mag=8"],
            "force_mag is not a parameter of --env acrobot",
        ),
        (vec!["eval", "--model", ms, "--episodes", "0"], "--episodes"),
        (
            vec!["eval", "--model", ms, "--grid", "4x4"],
            "--grid applies only to --q-file",
        ),
        (
            vec!["eval", "--model", "/no/such/file.safetensors"],
            "cannot read",
        ),
        (vec!["eval"], "--model"),
    ];
    for (args, needle) in cases {
        let o = ftql(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{args:?}: {}", stderr(&o));
    }
    // --save-model with --seeds, on a tabular learner, or to an unwritable path: exit 2, no file.
    let out = dir.path().join("never.safetensors");
    let os = out.to_str().unwrap();
    for args in [
        vec![
            "run",
            "--algo",
            "dqn",
            "--total-steps",
            "300",
            "--seeds",
            "2",
            "--save-model",
            os,
        ],
        vec!["run", "--episodes", "5", "--save-model", os],
        vec![
            "run",
            "--algo",
            "dqn",
            "--total-steps",
            "300",
            "--save-model",
            "/no/such/dir/m.safetensors",
        ],
    ] {
        let o = ftql(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(!out.exists());
    }
}

#[test]
fn committed_models_still_reproduce_their_training_evaluation() {
    // results/models/: written by `ftql run --save-model`; a change to the format, the network or
    // the evaluation that breaks them shows here.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("results/models");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "safetensors") {
            let o = ftql(&["eval", "--model", p.to_str().unwrap()]);
            assert!(o.status.success(), "{}", stderr(&o));
            assert!(
                stdout(&o).contains("the training run's final evaluation is the same"),
                "{}: {}",
                p.display(),
                stdout(&o)
            );
            n += 1;
        }
    }
    assert_eq!(n, 3);
}
