//! Thin PyO3 layer over paretoswarm-core, in one dialect: every Python value becomes a core
//! value in [`conversion`], every failure a `paretoswarm.errors` exception through
//! [`error::BindingError`], and every call into the core goes through [`error::enter`]
//! (without the GIL, panics caught), so that each binding function is a chain of `?`.
//! Long-running functions take a [`stop::PyStop`]. One file per exposed area; no algorithm
//! lives here. `python/paretoswarm/_core.pyi` describes the module.

mod conversion;
mod coordination;
mod error;
mod flight;
mod grid;
mod mapf;
mod pareto;
mod search;
mod stop;
mod transform;

use paretoswarm_core as core;
use pyo3::prelude::*;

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
    m.add_class::<stop::PyStop>()?;
    m.add_function(wrap_pyfunction!(planners, m)?)?;
    m.add_function(wrap_pyfunction!(search::candidate_paths, m)?)?;
    m.add_function(wrap_pyfunction!(coordination::coordinate, m)?)?;
    m.add_function(wrap_pyfunction!(coordination::pair_figure, m)?)?;
    m.add_function(wrap_pyfunction!(coordination::dense_space, m)?)?;
    m.add_function(wrap_pyfunction!(mapf::solve_mapf, m)?)?;
    m.add_function(wrap_pyfunction!(pareto::pareto_front, m)?)?;
    m.add_function(wrap_pyfunction!(pareto::min_sum_at_makespan, m)?)?;
    flight::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
