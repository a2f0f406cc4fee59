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
    #[error("invalid value {value} for --{name}: allowed range is {allowed}")]
    OutOfRange {
        name: &'static str,
        value: String,
        allowed: &'static str,
    },
    #[error("--{name} applies only to --algo ftql (Algorithm 2)")]
    OnlyForFtql { name: &'static str },
    /// A key of one family of learners given to another (`algos` lists the ones it applies to).
    #[error("--{name} applies only to --algo {algos}")]
    OnlyFor {
        name: &'static str,
        algos: &'static str,
    },
    /// A key given without the other it needs, or to the wrong environment: no value to blame.
    #[error("--{name}: {reason}")]
    Misplaced { name: &'static str, reason: String },
    #[error("invalid value '{value}' for --{name}: {reason}")]
    Invalid {
        name: &'static str,
        value: String,
        reason: String,
    },
}

/// Every error the library reports.
#[derive(Debug, Error)]
pub enum Error {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("{0}")]
    Input(String),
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
            allowed: "any finite number",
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
            allowed,
        })
    }
}
