//! Q tables as numpy `.npy` files (docs#perturbations "A learned start"): float64, shape `(N, M, 3)` for an
//! `N x M` grid (`(19, 15, 3)` for the tutorial's; in general the grid's counts, then the
//! environment's actions: `(6, 6, 12, 12, 2)` for CartPole's default), C order, so `numpy.load` reads what `ftql run
//! --save-q` writes and `--q-init file --q-file` reads what numpy saves. The format is handled by
//! the `npyz` crate.
//!
//! ```
//! use ftql::grid::Grid;
//! use ftql::learn::qfile;
//! let q: Vec<f64> = (0..19 * 15 * 3).map(|i| i as f64 / 7.0).collect();
//! let bytes = qfile::to_npy(&q, Grid::Tutorial).unwrap();
//! assert_eq!(qfile::from_npy(&bytes, Grid::Tutorial).unwrap(), q);
//! let e = qfile::from_npy(&bytes, "40x30".parse().unwrap()).unwrap_err();
//! assert!(e.contains("(19, 15, 3)") && e.contains("(40, 30, 3)"), "{e}");
//! ```

use crate::error::Error;
use crate::grid::Grid;
use crate::learn::N_ACTIONS;
use npyz::WriterBuilder;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::path::Path;

fn shape_text(s: &[u64]) -> String {
    let inner: Vec<String> = s.iter().map(u64::to_string).collect();
    if inner.len() == 1 {
        format!("({},)", inner[0])
    } else {
        format!("({})", inner.join(", "))
    }
}

/// The shape of a grid's table of `actions` actions, `(N, M, ..., actions)`.
pub fn shape(grid: Grid, actions: usize) -> Vec<u64> {
    let mut s: Vec<u64> = grid.shape().iter().map(|&n| n as u64).collect();
    s.push(actions as u64);
    s
}

/// A table as `.npy` bytes (its actions: `q.len() / grid.states()`).
pub fn to_npy(q: &[f64], grid: Grid) -> std::io::Result<Vec<u8>> {
    assert_eq!(q.len() % grid.states(), 0);
    let actions = q.len() / grid.states();
    let mut out = Vec::with_capacity(128 + 8 * q.len());
    let mut w = npyz::WriteOptions::new()
        .default_dtype()
        .shape(&shape(grid, actions))
        .writer(&mut out)
        .begin_nd()?;
    w.extend(q.iter().copied())?;
    w.finish()?;
    Ok(out)
}

/// A Mountain Car table from `.npy` bytes ([`from_npy_for`] with 3 actions).
pub fn from_npy(bytes: &[u8], grid: Grid) -> Result<Vec<f64>, String> {
    from_npy_for(bytes, grid, N_ACTIONS)
}

/// A table from `.npy` bytes, checked against the grid and the actions: float64, C order, shape
/// `(N, M, ..., actions)`, every value finite. The error says what was found and what was
/// expected.
pub fn from_npy_for(bytes: &[u8], grid: Grid, actions: usize) -> Result<Vec<f64>, String> {
    let npy = npyz::NpyFile::new(bytes).map_err(|e| format!("not a .npy file: {e}"))?;
    let want = shape(grid, actions);
    if npy.shape() != want.as_slice() {
        return Err(format!(
            "shape {} does not fit grid {grid}: expected {}",
            shape_text(npy.shape()),
            shape_text(&want)
        ));
    }
    if npy.order() != npyz::Order::C {
        return Err("the array is in Fortran order: save it in C order (numpy's default)".into());
    }
    let descr = npy.dtype().descr();
    let dtype = descr.trim_matches(|c| c == '\'' || c == '"');
    if !matches!(dtype, "<f8" | ">f8" | "=f8" | "|f8") {
        return Err(format!(
            "dtype {dtype} is not float64: save it with .astype(numpy.float64)"
        ));
    }
    let values = npy
        .into_vec::<f64>()
        .map_err(|e| format!("cannot read the values: {e}"))?;
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(format!(
            "entry {i} (flat, C order) is {}: every value must be finite",
            values[i]
        ));
    }
    Ok(values)
}

/// Write a table to `path` (atomically).
pub fn save(path: &Path, q: &[f64], grid: Grid) -> Result<(), Error> {
    let bytes = to_npy(q, grid).map_err(|source| Error::Write {
        path: path.display().to_string(),
        source,
    })?;
    crate::fsio::write_atomic(path, &bytes)
}

/// A start table read from a file, shared by every learner that starts from it.
///
/// A [`LearnerConfig`](super::LearnerConfig) is `Copy` (every lane group gets its own), so the
/// table is kept for the life of the process (`'static`): one small table per file and variant.
/// It serialises with its path and its values, so a study's manifest is complete without the file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QFile {
    pub path: &'static str,
    pub values: &'static [f64],
}

impl QFile {
    /// Read `path` for `grid` and `actions`; errors name the file.
    pub fn load(path: &Path, grid: Grid, actions: usize) -> Result<QFile, Error> {
        let bytes = std::fs::read(path).map_err(|source| Error::Read {
            path: path.display().to_string(),
            source,
        })?;
        let values = from_npy_for(&bytes, grid, actions)
            .map_err(|e| Error::Input(format!("{}: {e}", path.display())))?;
        Ok(QFile::new(path.display().to_string(), values))
    }

    /// A start table from values in memory (`path` names where they came from).
    pub fn new(path: String, values: Vec<f64>) -> QFile {
        QFile {
            path: Box::leak(path.into_boxed_str()),
            values: Box::leak(values.into_boxed_slice()),
        }
    }
}

#[derive(Serialize, Deserialize)]
struct QFileRepr {
    path: String,
    values: Vec<f64>,
}

impl Serialize for QFile {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        QFileRepr {
            path: self.path.to_string(),
            values: self.values.to_vec(),
        }
        .serialize(s)
    }
}

impl<'de> Deserialize<'de> for QFile {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let r = QFileRepr::deserialize(d)?;
        Ok(QFile::new(r.path, r.values))
    }
}
