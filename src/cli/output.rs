//! Output helpers shared by the training commands (tabular and deep): seed ranges, CSV files,
//! medians and the A/B/C lines of a summary.

use super::args::MAX_SEEDS;
use super::help;
use super::usage;
use ftql::fsio::AtomicFile;
use ftql::metrics::{Interval, Ratio, cell};

/// Settings in flag form (`--k 0.1 --r 0.7`), so that a log's header reads back as a command.
#[derive(Debug, Default)]
pub struct Flags(Vec<String>, Option<String>);

impl Flags {
    /// `--flag value` (a value the shell would split, quoted).
    pub fn set(&mut self, flag: &str, value: impl std::fmt::Display) {
        self.0
            .push(format!("--{flag} {}", help::quoted(&value.to_string())));
    }

    /// A shell comment after the flags (a paste runs without it).
    pub fn comment(&mut self, text: &str) {
        self.1 = Some(text.to_string());
    }

    /// `--flag name`, a choice by the name its flag parses (clap's, not the Rust variant's).
    pub fn choice(&mut self, flag: &str, value: &impl clap::ValueEnum) {
        let name = value.to_possible_value().expect("no choice is hidden");
        self.set(flag, name.get_name());
    }

    /// `--flag a,b,c`.
    pub fn list<T: std::fmt::Display>(&mut self, flag: &str, values: &[T]) {
        let joined: Vec<String> = values.iter().map(ToString::to_string).collect();
        self.set(flag, joined.join(","));
    }
}

impl std::fmt::Display for Flags {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0.join(" "))?;
        match &self.1 {
            Some(c) => write!(f, "   # {c}"),
            None => Ok(()),
        }
    }
}

/// A training command's header: the command line as given, then every setting it ran with, the
/// defaults included, both in flag form.
pub fn header(all: &Flags) -> String {
    format!(
        "{}
  all settings: {all}
",
        help::given()
    )
}

/// Seeds `S..S+n` of `--seed S --seeds n`, checked.
pub fn seed_range(seed: u64, n: u64) -> anyhow::Result<Vec<u64>> {
    if !(1..=MAX_SEEDS).contains(&n) {
        return Err(usage(format!(
            "invalid value {n} for --seeds: allowed range is 1..=100000000"
        )));
    }
    let Some(last) = seed.checked_add(n - 1) else {
        return Err(usage(format!("--seed {seed} + --seeds {n} overflows u64")));
    };
    Ok((seed..=last).collect())
}

pub fn write_csv<T: serde::Serialize>(
    file: &mut AtomicFile,
    path: &std::path::Path,
    rows: &[T],
) -> anyhow::Result<()> {
    let mut w = csv::Writer::from_writer(file.writer());
    for r in rows {
        w.serialize(r).map_err(|source| ftql::Error::Csv {
            path: path.display().to_string(),
            source,
        })?;
    }
    w.flush()?;
    Ok(())
}

/// [`write_csv`] with more columns after each row's own: `header` names them and `extra[i]` is
/// row `i`'s cells. The rows' columns come from serde, read back as records to be extended.
pub fn write_csv_extra<T: serde::Serialize>(
    file: &mut AtomicFile,
    path: &std::path::Path,
    rows: &[T],
    header: &[String],
    extra: &[Vec<String>],
) -> anyhow::Result<()> {
    let err = |source| ftql::Error::Csv {
        path: path.display().to_string(),
        source,
    };
    let mut own = csv::Writer::from_writer(Vec::new());
    for r in rows {
        own.serialize(r).map_err(err)?;
    }
    let own = own.into_inner().map_err(|e| anyhow::anyhow!("csv: {e}"))?;
    let mut read = csv::Reader::from_reader(own.as_slice());
    let mut head = read.headers().map_err(err)?.clone();
    head.extend(header);
    let mut w = csv::Writer::from_writer(file.writer());
    w.write_record(&head).map_err(err)?;
    for (rec, cells) in read.records().zip(extra) {
        let mut rec = rec.map_err(err)?;
        rec.extend(cells);
        w.write_record(&rec).map_err(err)?;
    }
    w.flush()?;
    Ok(())
}

pub fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    Some(ftql::stats::quantile(&v, 0.5))
}

/// The summary's A, B and C lines ("never" where a run has none); shared with the deep learners.
pub fn abc_lines(a: &Option<Interval>, b: &Option<Interval>, c: &Option<Ratio>) -> String {
    let or_never = |s: String| if s.is_empty() { "never".to_string() } else { s };
    format!(
        "  A (first successful window)      {}\n  B (3 successful windows in a row) {}\n  C (successful windows after B)    {}\n",
        or_never(cell(a)),
        or_never(cell(b)),
        or_never(cell(c))
    )
}

/// Where the summary lines go: standard output, or standard error when the rows themselves go
/// to standard output (`--out -`), so that `ftql run --seeds 1000 --out - | head` reads CSV only.
pub fn summary_sink(out: Option<&std::path::Path>) -> Box<dyn std::io::Write> {
    if out.is_some_and(ftql::fsio::is_stdout) {
        Box::new(std::io::stderr())
    } else {
        Box::new(std::io::stdout())
    }
}
