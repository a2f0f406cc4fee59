//! What a toy-text task has beyond the registry's trait: Taxi's `encode`, `decode`, stands and
//! `action_mask`, Gymnasium's `TaxiEnv` methods, from the library's [`ftql::env::taxi`].

use crate::value_error;
use ftql::env::taxi;
use pyo3::prelude::*;

/// The grid's rows and columns: Gymnasium's `MAP` without its border (each cell a letter and a
/// wall or gap).
fn grid() -> (i64, i64) {
    let rows = taxi::MAP.len() - 2;
    let cols = (taxi::MAP[0].len() - 1) / 2;
    (rows as i64, cols as i64)
}

/// A value of `what` in `0..n`, or a `ValueError` naming the range.
fn index(what: &str, v: i64, n: i64) -> PyResult<usize> {
    if !(0..n).contains(&v) {
        return Err(value_error(format!(
            "{what} = {v} out of range: allowed are 0..={}",
            n - 1
        )));
    }
    Ok(v as usize)
}

/// Taxi-v4's `action_mask(state)` as 0/1 values.
#[pyfunction]
pub(crate) fn taxi_action_mask(state: i64) -> PyResult<Vec<i8>> {
    let s = index("state", state, taxi::STATES as i64)?;
    Ok(taxi::Taxi::action_mask(s)
        .iter()
        .map(|&b| b as i8)
        .collect())
}

/// Taxi-v4's `encode(taxi_row, taxi_col, pass_loc, dest_idx)`: the state index (`pass_loc` one
/// past the stands: in the taxi).
#[pyfunction]
pub(crate) fn taxi_encode(
    taxi_row: i64,
    taxi_col: i64,
    pass_loc: i64,
    dest_idx: i64,
) -> PyResult<usize> {
    let (rows, cols) = grid();
    let stands = taxi::LOCS.len() as i64;
    Ok(taxi::encode(
        index("taxi_row", taxi_row, rows)?,
        index("taxi_col", taxi_col, cols)?,
        index("pass_loc", pass_loc, stands + 1)?,
        index("dest_idx", dest_idx, stands)?,
    ))
}

/// Taxi-v4's `decode(i)`: `(taxi_row, taxi_col, pass_loc, dest_idx)`.
#[pyfunction]
pub(crate) fn taxi_decode(i: i64) -> PyResult<(usize, usize, usize, usize)> {
    Ok(taxi::decode(index("state", i, taxi::STATES as i64)?))
}

/// Taxi-v4's `locs`: the stands R, G, Y, B as `(row, col)`.
#[pyfunction]
pub(crate) fn taxi_locs() -> Vec<(usize, usize)> {
    taxi::LOCS.to_vec()
}
