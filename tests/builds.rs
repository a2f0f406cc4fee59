//! Builds for other CPU levels (scripts/build_levels.sh): the same runs give the same results bit
//! for bit, tabular and deep, Q tables and network weights included; and each build runs on the
//! oldest CPU it is meant for, under qemu-user.
//!
//! The other builds come from `FTQL_BUILDS`, `level=path` pairs separated by commas, as
//! `scripts/build_levels.sh --print-env` prints them; CI builds them (.ci/run).

use crate::common::{csv_without_execution, ftql_bin};
use std::path::{Path, PathBuf};
use std::process::Command;

/// `(level, binary)` from `FTQL_BUILDS`; None (with a note) when unset outside CI.
fn other_builds() -> Option<Vec<(String, PathBuf)>> {
    let Some(spec) = std::env::var_os("FTQL_BUILDS") else {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI builds every CPU level and sets FTQL_BUILDS (.ci/run)"
        );
        eprintln!(
            "skipped: set FTQL_BUILDS=$(scripts/build_levels.sh --print-env) to compare builds"
        );
        return None;
    };
    let builds: Vec<(String, PathBuf)> = spec
        .to_str()
        .expect("FTQL_BUILDS is UTF-8")
        .split(',')
        .map(|pair| {
            let (level, path) = pair
                .split_once('=')
                .unwrap_or_else(|| panic!("FTQL_BUILDS entry {pair:?} is not level=path"));
            assert!(Path::new(path).is_file(), "no binary at {path}");
            (level.to_string(), PathBuf::from(path))
        })
        .collect();
    assert!(!builds.is_empty());
    Some(builds)
}

/// The runs every build repeats: the SIMD batch engine on each kind of environment (the toy-text
/// lane step has its own per-level kernel, `Lanes::gather4`), Algorithm 2, and the
/// deep learners whose kernels differ most between CPU levels (AVX-512, AVX2+FMA, or
/// `f32::mul_add`).
const RUNS: &[&str] = &[
    "run --algo ftql --k 10 --episodes 300 --seeds 24 --base-seed 3",
    "run --env cartpole --algo ql --episodes 200 --seeds 16",
    "run --env acrobot --algo ftql --k 10 --r-star -100 --episodes 20 --seeds 8",
    "run --env cliffwalkingslippery --algo ftql --k 1 --r-star -13 --episodes 150 --seeds 16",
    "run --env taxi --algo ql --episodes 150 --seeds 16 --is-rainy 1",
    "run --algo ql --episodes 200 --save-q {dir}/q.npy",
    "run --algo dqn --env cartpole --total-steps 1500 --learning-starts 200 --net 24 --eval-episodes 3 --save-model {dir}/dqn.safetensors",
    "run --algo rainbow --total-steps 1200 --learning-starts 200 --net 16 --eval-episodes 2 --save-model {dir}/rainbow.safetensors",
    "run --algo ft-dqn --env acrobot --total-steps 800 --learning-starts 100 --net 12 --k 10 --r-star -100 --eval-episodes 2",
];

/// What `bin` (run through `wrapper`, e.g. qemu) writes for each run: the CSV without
/// execution columns, then the bytes of each saved file.
fn outputs(wrapper: &[&str], bin: &Path, runs: &[&str], dir: &Path) -> Vec<(String, Vec<u8>)> {
    std::fs::create_dir_all(dir).unwrap();
    let mut out = Vec::new();
    for (i, run) in runs.iter().enumerate() {
        let csv = dir.join(format!("run{i}.csv"));
        let line = run.replace("{dir}", dir.to_str().unwrap());
        let mut args: Vec<&str> = line.split(' ').collect();
        args.extend(["--out", csv.to_str().unwrap()]);
        let (prog, pre) = match wrapper.split_first() {
            Some((p, rest)) => (PathBuf::from(p), rest.to_vec()),
            None => (bin.to_path_buf(), Vec::new()),
        };
        let mut cmd = Command::new(prog);
        cmd.args(pre);
        if !wrapper.is_empty() {
            cmd.arg(bin);
        }
        let o = cmd.args(&args).output().unwrap();
        assert!(
            o.status.success(),
            "{} {line}: {}",
            bin.display(),
            String::from_utf8_lossy(&o.stderr)
        );
        out.push((
            line.clone(),
            csv_without_execution(&csv).join("\n").into_bytes(),
        ));
        for word in line
            .split(' ')
            .filter(|w| w.starts_with(dir.to_str().unwrap()))
        {
            out.push((
                word.replace(dir.to_str().unwrap(), ""),
                std::fs::read(word).unwrap(),
            ));
        }
    }
    out
}

fn assert_same(level: &str, a: &[(String, Vec<u8>)], b: &[(String, Vec<u8>)]) {
    assert_eq!(a.len(), b.len());
    for ((name, x), (_, y)) in a.iter().zip(b) {
        assert!(
            x == y,
            "{level}: {name} differs from the native build's:\n{}\n---\n{}",
            String::from_utf8_lossy(x),
            String::from_utf8_lossy(y)
        );
    }
}

/// The first five runs (the SIMD batch engine, at the default f64x8 and interleave) again at
/// f64x4 with four chunks side by side, and at f64x8 with one.
const BATCH_RUNS: usize = 5;

fn at_x4() -> Vec<String> {
    RUNS[..BATCH_RUNS]
        .iter()
        .flat_map(|r| {
            [
                format!("{r} --width x4 --interleave 4"),
                format!("{r} --width x8 --interleave 1"),
            ]
        })
        .collect()
}

#[test]
fn every_cpu_level_gives_the_same_results_bit_for_bit() {
    let Some(builds) = other_builds() else { return };
    let dir = tempfile::tempdir().unwrap();
    let native = outputs(&[], &ftql_bin(), RUNS, &dir.path().join("native"));
    let x4 = at_x4();
    let x4: Vec<&str> = x4.iter().map(|s| s.as_str()).collect();
    // Both lane widths on every level, this build's included: each equals this build's f64x8.
    let levels = std::iter::once(("native".to_string(), ftql_bin())).chain(builds.clone());
    for (level, bin) in levels {
        if level != "native" {
            let other = outputs(&[], &bin, RUNS, &dir.path().join(&level));
            assert_same(&level, &native, &other);
        }
        let narrow = outputs(&[], &bin, &x4, &dir.path().join(format!("{level}-x4")));
        let twice: Vec<_> = native[..BATCH_RUNS]
            .iter()
            .flat_map(|r| [r.clone(), r.clone()])
            .collect();
        assert_same(
            &format!("{level} at --width x4 --interleave 4 and x8 --interleave 1"),
            &twice,
            &narrow,
        );
    }
}

/// The oldest CPU model each level is for (qemu's names): x86-64-v3 is Haswell's, the portable
/// baseline runs on a Nehalem (and older).
fn oldest_cpu(level: &str) -> Option<&'static str> {
    match level {
        "x86-64-v3" => Some("Haswell"),
        "x86-64" => Some("Nehalem"),
        _ => None,
    }
}

#[test]
fn each_level_runs_on_the_oldest_cpu_it_is_built_for() {
    let Some(builds) = other_builds() else { return };
    if Command::new("qemu-x86_64")
        .arg("--version")
        .output()
        .is_err()
    {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI installs qemu-user (.ci/run)"
        );
        eprintln!("skipped: qemu-x86_64 is not installed (apt-get install qemu-user)");
        return;
    }
    // Short runs: qemu emulates some 20 times slower.
    let runs = [
        RUNS[0].replace("--seeds 24", "--seeds 4"),
        RUNS.iter()
            .find(|r| r.contains("ft-dqn"))
            .expect("an ft-dqn run")
            .to_string(),
    ];
    let runs: Vec<&str> = runs.iter().map(|s| s.as_str()).collect();
    let dir = tempfile::tempdir().unwrap();
    let native = outputs(&[], &ftql_bin(), &runs, &dir.path().join("native"));
    let mut tried = 0;
    for (level, bin) in &builds {
        let Some(cpu) = oldest_cpu(level) else {
            continue;
        };
        let emulated = outputs(
            &["qemu-x86_64", "-cpu", cpu],
            bin,
            &runs,
            &dir.path().join(level),
        );
        assert_same(&format!("{level} under -cpu {cpu}"), &native, &emulated);
        tried += 1;
    }
    assert!(
        tried > 0,
        "FTQL_BUILDS names no level with a known oldest CPU"
    );
}
