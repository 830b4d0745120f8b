//! Thin PyO3 layer over paretoswarm-core: conversions ([`conversion`]), errors mapped to the
//! exception classes of `paretoswarm.errors` ([`error`]), and one file per exposed area.
//! No algorithm lives here. `python/paretoswarm/_core.pyi` describes the module.

mod conversion;
mod coordination;
mod error;
mod grid;
mod mapf;
mod search;
mod transform;

use paretoswarm_core as core;
use pyo3::prelude::*;

// Kept at the crate root for the binding files that name them there.
#[allow(unused_imports)]
pub(crate) use error::{detached, to_py_err};
pub(crate) use grid::PyGrid;

mod pareto;

/// Every planner as (name, family, summary), the default first: the one list the scenario
/// schema and the command line read.
#[pyfunction]
fn planners() -> Vec<(&'static str, &'static str, &'static str)> {
    core::planner::PLANNERS
        .iter()
        .map(|p| {
            let family = match p.family {
                core::planner::Family::Auto => "auto",
                core::planner::Family::Coordination => "coordination",
                core::planner::Family::Mapf => "mapf",
            };
            (p.name, family, p.summary)
        })
        .collect()
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<grid::PyGrid>()?;
    m.add_class::<transform::PyTransform>()?;
    m.add_function(wrap_pyfunction!(planners, m)?)?;
    m.add_function(wrap_pyfunction!(search::candidate_paths, m)?)?;
    m.add_function(wrap_pyfunction!(coordination::coordinate, m)?)?;
    m.add_function(wrap_pyfunction!(coordination::pair_figure, m)?)?;
    m.add_function(wrap_pyfunction!(coordination::dense_space, m)?)?;
    m.add_function(wrap_pyfunction!(mapf::solve_mapf, m)?)?;
    pareto::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
