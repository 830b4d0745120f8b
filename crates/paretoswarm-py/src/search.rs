//! Single-robot search: candidate paths under the reuse penalty.

use paretoswarm_core as core;
use pyo3::prelude::*;

use crate::conversion::{self, Xyz};
use crate::error::{detached, error_class, py_result};
use crate::grid::PyGrid;

/// Candidate paths for each (start, goal) pair on `grid`. Returns one entry per query, in
/// order: a list of paths (each a list of (x, y, z) cells, the first a shortest path), or a
/// tuple (error class, message) for a query without a path.
#[pyfunction]
#[pyo3(signature = (grid, queries, k=1, penalty=2.0, heuristic="l1", threads=None))]
pub fn candidate_paths(
    py: Python<'_>,
    grid: &PyGrid,
    queries: Vec<(Xyz, Xyz)>,
    k: usize,
    penalty: f64,
    heuristic: &str,
    threads: Option<usize>,
) -> PyResult<Vec<Py<PyAny>>> {
    let grid = &grid.inner;
    let options = core::PathOptions { k, penalty, heuristic: py_result(conversion::heuristic(heuristic))? };
    let flat = py_result(
        queries
            .iter()
            .map(|&(s, g)| Ok((conversion::cell_index(grid, s)?, conversion::cell_index(grid, g)?)))
            .collect::<core::Result<Vec<_>>>(),
    )?;
    let results = detached(py, || core::candidate_paths(grid, &flat, &options, threads))?;
    results
        .into_iter()
        .map(|r| match r {
            Ok(paths) => {
                let cells: Vec<Vec<Xyz>> = paths.iter().map(|p| conversion::cells(grid, p)).collect();
                Ok(cells.into_pyobject(py)?.into_any().unbind())
            }
            Err(e) => Ok((error_class(&e), e.to_string()).into_pyobject(py)?.into_any().unbind()),
        })
        .collect()
}
