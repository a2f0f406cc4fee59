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

/// The number after `key` in `text` (`key` ends before it).
fn number_after(text: &str, key: &str) -> f64 {
    let at = text
        .find(key)
        .unwrap_or_else(|| panic!("no {key:?} in {text}"))
        + key.len();
    let s: String = text[at..]
        .chars()
        .take_while(|c| c.is_ascii_digit() || "-.".contains(*c))
        .collect();
    s.parse().unwrap_or_else(|_| panic!("{key:?} in {text}"))
}

#[test]
fn eval_draws_the_first_greedy_episode_as_a_gif_and_a_strip() {
    let dir = tempfile::tempdir().unwrap();
    let (gif, png) = (dir.path().join("e.gif"), dir.path().join("e.png"));
    let model = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/results/models/cartpole-dqn-zoo.safetensors"
    );
    let out = ftql(&[
        "eval",
        "--model",
        model,
        "--episodes",
        "1",
        "--gif",
        gif.to_str().unwrap(),
        "--strip",
        png.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    // The episode drawn is the evaluation's: with one episode, its return is the mean return.
    let steps = number_after(&text, "greedy episode 1 of seed 0: ");
    assert_eq!(
        number_after(&text, "mean return "),
        number_after(&text, "steps, return ")
    );
    let mut decoder = gif::DecodeOptions::new();
    decoder.set_color_output(gif::ColorOutput::Indexed);
    let mut frames = decoder
        .read_info(std::fs::File::open(&gif).unwrap())
        .unwrap();
    let (w, h) = (frames.width(), frames.height());
    let mut pictures = Vec::new();
    while let Some(f) = frames.read_next_frame().unwrap() {
        assert_eq!((f.width, f.height), (w, h));
        pictures.push(f.buffer.to_vec());
    }
    // One frame per state: the start's and one per step.
    assert_eq!(pictures.len() as f64, steps + 1.0, "{text}");
    assert!(pictures.windows(2).any(|p| p[0] != p[1]), "the frames move");
    let strip = png::Decoder::new(std::fs::File::open(&png).unwrap());
    let info = strip.read_info().unwrap().info().clone();
    assert_eq!(
        (info.width, info.height as u16),
        (6 * (w as u32 + 4) - 4, h)
    );
}

#[test]
fn a_q_tables_episode_is_its_evaluations_first() {
    let dir = tempfile::tempdir().unwrap();
    let q = dir.path().join("q.npy");
    let gif = dir.path().join("q.gif");
    for env in ["frozenlake", "taxi", "mountaincar"] {
        let train = sh(&format!(
            "run --env {env} --algo ql --seed 2 --episodes 300 --save-q {}",
            q.display()
        ));
        assert!(train.status.success(), "{}", stderr(&train));
        for seed in ["0", "5"] {
            let out = ftql(&[
                "eval",
                "--q-file",
                q.to_str().unwrap(),
                "--env",
                env,
                "--episodes",
                "1",
                "--seed",
                seed,
                "--gif",
                gif.to_str().unwrap(),
            ]);
            assert!(out.status.success(), "{}", stderr(&out));
            let text = stdout(&out);
            assert_eq!(
                number_after(&text, "mean return "),
                number_after(&text, "steps, return "),
                "{env} seed {seed}: {text}"
            );
        }
    }
    // A picture that cannot be written (a file where its folder would be) fails before the
    // evaluation, and leaves no file.
    let blocker = dir.path().join("a-file");
    std::fs::write(&blocker, "").unwrap();
    let target = blocker.join("dir/e.gif");
    let bad = ftql(&[
        "eval",
        "--q-file",
        q.to_str().unwrap(),
        "--gif",
        target.to_str().unwrap(),
    ]);
    assert_eq!(bad.status.code(), Some(2));
    let want = format!("cannot write {}", target.display());
    assert!(stderr(&bad).contains(&want), "{}", stderr(&bad));
    assert!(
        !stdout(&bad).contains("greedy evaluation"),
        "{}",
        stdout(&bad)
    );
}

#[test]
fn the_gallery_is_what_its_script_makes() {
    let dir = tempfile::tempdir().unwrap();
    let root = env!("CARGO_MANIFEST_DIR");
    let out = std::process::Command::new("bash")
        .arg("scripts/gallery.sh")
        .arg(dir.path())
        .current_dir(root)
        .env("FTQL", env!("CARGO_BIN_EXE_ftql"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let committed = std::path::Path::new(root).join("docs/guide/gallery");
    let mut names: Vec<_> = std::fs::read_dir(&committed)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    let mut made: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    made.sort();
    assert_eq!(names, made);
    for n in &names {
        let (a, b) = (
            std::fs::read(committed.join(n)).unwrap(),
            std::fs::read(dir.path().join(n)).unwrap(),
        );
        assert!(
            a == b,
            "docs/guide/gallery/{} differs from what scripts/gallery.sh makes",
            n.to_string_lossy()
        );
    }
}
