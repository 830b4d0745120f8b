//! Single-robot search: candidate paths under the reuse penalty.

use paretoswarm_core as core;
use pyo3::prelude::*;

use crate::conversion::{self, Cell, Count, Dims};
use crate::error::{enter, error_class, BindingResult};
use crate::grid::PyGrid;
use crate::stop::PyStop;

/// Candidate paths for each (start, goal) pair on `grid`. Returns one entry per query, in
/// order: a list of paths (each a list of (x, y, z) cells, the first a shortest path), or a
/// tuple (error class, message) for a query without a path. LimitReachedError when `stop`
/// says stop before every query is answered.
#[pyfunction]
#[pyo3(signature = (grid, queries, k=Count(1), penalty=2.0, heuristic="l1", threads=None, stop=None))]
#[allow(clippy::too_many_arguments)]
pub fn candidate_paths(
    py: Python<'_>,
    grid: &PyGrid,
    queries: Vec<(Cell, Cell)>,
    k: Count,
    penalty: f64,
    heuristic: &str,
    threads: Option<Count>,
    stop: Option<PyRef<'_, PyStop>>,
) -> BindingResult<Vec<Py<PyAny>>> {
    let grid = &grid.inner;
    let dims = Dims::of(grid);
    let options = core::PathOptions { k: k.get(), penalty, heuristic: conversion::heuristic(heuristic)? };
    let flat = queries
        .iter()
        .enumerate()
        .map(|(q, &(s, g))| Ok((dims.at(s, &format!("query {q}: start"))?, dims.at(g, &format!("query {q}: goal"))?)))
        .collect::<BindingResult<Vec<_>>>()?;
    let threads = conversion::threads(threads)?;
    let stop = conversion::stop(stop.as_deref());
    let results = enter(py, || core::candidate_paths(grid, &flat, &options, threads, &stop))?;
    results
        .into_iter()
        .map(|r| match r {
            Ok(paths) => {
                let cells: Vec<Vec<_>> = paths.iter().map(|p| dims.cells_of(p)).collect();
                Ok(cells.into_pyobject(py)?.into_any().unbind())
            }
            Err(e) => Ok((error_class(&e), e.to_string()).into_pyobject(py)?.into_any().unbind()),
        })
        .collect()
}
