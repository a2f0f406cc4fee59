//! Typed errors of the library. The binary maps every one of them to exit code 2 (bad input) or 1.

use thiserror::Error;

/// A hyper-parameter or option outside its allowed range. `name` is the option's name as the CLI
/// and study files spell it (`alpha`, `r-star`, ...), so messages point at what the user typed.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ConfigError {
    /// An environment's parameter outside its range (its name is only known at run time).
    #[error("invalid value {value} for --{name}: allowed range is {allowed}")]
    Param {
        name: String,
        value: String,
        allowed: String,
    },
    #[error(
        "invalid value {value} for --{}: allowed range is {allowed}",
        flag(name)
    )]
    OutOfRange {
        name: &'static str,
        value: String,
        allowed: String,
    },
    /// A key of one family of learners given to another (`algos` lists the ones it applies to).
    #[error("--{name} applies only to --algo {algos}")]
    OnlyFor { name: String, algos: &'static str },
    /// A key given without the other it needs, or to the wrong environment: no value to blame.
    #[error("--{name}: {reason}")]
    Misplaced { name: String, reason: String },
    #[error("invalid value '{value}' for --{}: {reason}", flag(name))]
    Invalid {
        name: &'static str,
        value: String,
        reason: String,
    },
}

/// An option's flag from its key (`batch_size` → `batch-size`): the declared options name their
/// errors by field.
pub(crate) fn flag(name: &str) -> String {
    name.replace('_', "-")
}

/// Every error the library reports.
#[derive(Debug, Error)]
pub enum Error {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("{0}")]
    Input(String),
    /// A computation stopped short of its stated accuracy (exit code 1): the sweep cap or the
    /// rounding of doubles, named in the message with what would reach it.
    #[error("{0}")]
    Accuracy(String),
    #[error("cannot write {path}: {source}")]
    Write {
        path: String,
        #[source]
        source: std::io::Error,
    },
    /// A write that failed while work was under way (disk full, file size limit, permission lost):
    /// the environment's fault, not the input's (exit code 1).
    #[error("could not write {path}: {source}")]
    WriteFailed {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot read {path}: {source}")]
    Read {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("csv error in {path}: {source}")]
    Csv {
        path: String,
        #[source]
        source: csv::Error,
    },
}

impl Error {
    /// Whether the error is the user's input (exit code 2) rather than the environment's.
    pub fn is_usage(&self) -> bool {
        matches!(
            self,
            Error::Config(_) | Error::Input(_) | Error::Write { .. } | Error::Read { .. }
        )
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

pub(crate) fn check_finite(name: &'static str, v: f64) -> Result<f64, ConfigError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ConfigError::OutOfRange {
            name,
            value: v.to_string(),
            allowed: "any finite number".into(),
        })
    }
}

/// `lo < v <= hi`, or `lo <= v <= hi` etc., spelled out in `allowed`.
pub(crate) fn check_range(
    name: &'static str,
    v: f64,
    ok: impl Fn(f64) -> bool,
    allowed: &'static str,
) -> Result<f64, ConfigError> {
    if v.is_finite() && ok(v) {
        Ok(v)
    } else {
        Err(ConfigError::OutOfRange {
            name,
            value: v.to_string(),
            allowed: allowed.into(),
        })
    }
}

/// An option's allowed values, declared once: [`Range::check`] tests a value against it and
/// [`Range::text`] writes it for error messages and `--help` (`0 < lr <= 1`, `1..=65536`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    pub lo: f64,
    pub hi: f64,
    /// `lo < v` rather than `lo <= v` (and the same for `hi`).
    pub lo_open: bool,
    pub hi_open: bool,
    /// A count, written `lo..=hi` or `lo or more`.
    pub int: bool,
}

impl Range {
    /// `lo <= v <= hi`, a count.
    pub const fn count(lo: u64, hi: u64) -> Range {
        Range {
            lo: lo as f64,
            hi: hi as f64,
            lo_open: false,
            hi_open: false,
            int: true,
        }
    }
    /// `lo` or more, a count.
    pub const fn count_from(lo: u64) -> Range {
        Range {
            hi: f64::INFINITY,
            ..Range::count(lo, 0)
        }
    }
    /// `lo <= v <= hi`.
    pub const fn closed(lo: f64, hi: f64) -> Range {
        Range {
            lo,
            hi,
            lo_open: false,
            hi_open: false,
            int: false,
        }
    }
    /// `lo < v <= hi`.
    pub const fn above_to(lo: f64, hi: f64) -> Range {
        Range {
            lo_open: true,
            ..Range::closed(lo, hi)
        }
    }
    /// `lo < v < hi`.
    pub const fn open(lo: f64, hi: f64) -> Range {
        Range {
            hi_open: true,
            ..Range::above_to(lo, hi)
        }
    }
    /// `v > lo` (finite).
    pub const fn above(lo: f64) -> Range {
        Range::above_to(lo, f64::INFINITY)
    }

    pub fn contains(&self, v: f64) -> bool {
        let lo = if self.lo_open {
            v > self.lo
        } else {
            v >= self.lo
        };
        let hi = if self.hi_open {
            v < self.hi
        } else {
            v <= self.hi
        };
        !v.is_nan() && lo && hi && (v.is_finite() || self.int && v == self.hi)
    }

    /// As an error message and `--help` write it, for the option `name` (a key or a flag).
    pub fn text(&self, name: &str) -> String {
        let name = flag(name);
        let (lo, hi) = (self.lo, self.hi);
        let rel = |open: bool| if open { "<" } else { "<=" };
        match (self.int, hi.is_finite()) {
            (true, true) => format!("{lo}..={hi}"),
            (true, false) => format!("{lo} or more"),
            (false, true) => format!(
                "{lo} {} {name} {} {hi}",
                rel(self.lo_open),
                rel(self.hi_open)
            ),
            (false, false) => format!("{name} {} {lo}", if self.lo_open { ">" } else { ">=" }),
        }
    }

    /// `Ok(v)` inside the range, else the error naming `name`, `v` and the range.
    pub fn check(&self, name: &'static str, v: f64) -> Result<f64, ConfigError> {
        if self.contains(v) {
            Ok(v)
        } else {
            Err(ConfigError::OutOfRange {
                name,
                value: v.to_string(),
                allowed: self.text(name),
            })
        }
    }
}
