use std::path::PathBuf;
use std::process::{Command, Output};

pub fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// The ftql binary this test build made.
pub fn ftql_bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_ftql"))
}

pub fn ftql(args: &[&str]) -> Output {
    Command::new(ftql_bin())
        .args(args)
        .output()
        .expect("run ftql")
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// One golden row: every column of tests/data/mountaincar-v0-gymnasium.csv, as text.
#[derive(Clone, Debug)]
pub struct GoldenRow {
    pub traj: u32,
    pub step: u32,
    pub cols: Vec<String>,
}

impl GoldenRow {
    pub fn f(&self, i: usize) -> f64 {
        self.cols[i].parse().unwrap()
    }
}

pub const ACTION: usize = 3;
pub const POSITION: usize = 4;
pub const VELOCITY: usize = 5;
pub const OBS_P: usize = 6;
pub const OBS_V: usize = 7;
pub const REWARD: usize = 8;
pub const TERMINATED: usize = 9;
pub const TRUNCATED: usize = 10;
pub const BIN_P: usize = 11;
pub const BIN_V: usize = 12;

/// Golden trajectories, each a list of rows starting with its step-0 row.
pub fn golden() -> Vec<Vec<GoldenRow>> {
    let mut rdr = csv::Reader::from_path(data("mountaincar-v0-gymnasium.csv")).unwrap();
    let mut out: Vec<Vec<GoldenRow>> = Vec::new();
    for rec in rdr.records() {
        let rec = rec.unwrap();
        let cols: Vec<String> = rec.iter().map(str::to_string).collect();
        let row = GoldenRow {
            traj: cols[0].parse().unwrap(),
            step: cols[2].parse().unwrap(),
            cols,
        };
        if row.step == 0 {
            out.push(Vec::new());
        }
        out.last_mut().unwrap().push(row);
    }
    out
}

/// Columns that say how a run was executed, not what it learned: the wall clock and the learners
/// that shared it. They differ between an interrupted, sharded or merged run and a whole one.
pub const EXECUTION_COLUMNS: [&str; 2] = ["wall_ns_to_first_success", "group_lanes"];

/// A study folder's runs.csv without the [`EXECUTION_COLUMNS`].
pub fn runs_without_wall(dir: &std::path::Path) -> Vec<String> {
    csv_without_execution(&dir.join("runs.csv"))
}

/// The lines of a CSV file (ftql's: no quoted commas) without the [`EXECUTION_COLUMNS`].
pub fn csv_without_execution(path: &std::path::Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let keep: Vec<bool> = header
        .iter()
        .map(|h| !EXECUTION_COLUMNS.contains(h))
        .collect();
    text.lines()
        .map(|l| {
            l.split(',')
                .zip(&keep)
                .filter(|(_, k)| **k)
                .map(|(v, _)| v)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}

/// Each `ftql run --out OUT FLAGS...` of `cases` exits 2, names the flag given beside it, says what
/// is allowed (one of `allowed` in its message) and leaves no `out` file.
pub fn assert_run_refused(out: &std::path::Path, cases: &[(&[&str], &str)], allowed: &[&str]) {
    for (flags, name) in cases {
        let mut args = vec!["run", "--out", out.to_str().unwrap()];
        args.extend_from_slice(flags);
        let o = ftql(&args);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{flags:?}: {e}");
        assert!(e.contains(name), "{flags:?} should name {name}: {e}");
        assert!(
            allowed.iter().any(|w| e.contains(w)),
            "{flags:?} should say what is allowed: {e}"
        );
        assert!(!out.exists(), "{flags:?} left a file");
    }
}
