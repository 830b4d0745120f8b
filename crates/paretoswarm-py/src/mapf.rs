//! The MAPF planner (LaCAM* with PIBT, `paretoswarm_core::mapf`) as a module function.

use std::sync::Arc;

use paretoswarm_core as core;
use pyo3::prelude::*;

use crate::conversion::{self, Cell, Count, Dims, Xyz};
use crate::error::{enter, BindingResult};
use crate::grid::PyGrid;
use crate::stop::PyStop;

/// How the search went, as a dict.
#[derive(IntoPyObject)]
pub(crate) struct StatsOutput {
    first_solution_s: f64,
    elapsed_s: f64,
    iterations: u64,
    nodes: u64,
    refinements_tried: u64,
    refinements_accepted: u64,
    exhausted: bool,
    makespan_optimal: bool,
    sum_of_costs_optimal: bool,
    table_bytes: usize,
    search_bytes: usize,
    phases: PhasesOutput,
}

/// Seconds per phase of the search, as a dict.
#[derive(IntoPyObject)]
pub(crate) struct PhasesOutput {
    tables: f64,
    spread: f64,
    search: f64,
    prioritized: f64,
    refine: f64,
}

/// The result of `solve_mapf`, as a dict.
#[derive(IntoPyObject)]
pub(crate) struct MapfOutput {
    /// Per robot its cell (x, y, z) at every step 0..=makespan.
    cells: Vec<Vec<Xyz>>,
    /// Per robot the first step from which it stays at its goal.
    arrivals: Vec<usize>,
    makespan: usize,
    sum_of_costs: usize,
    /// Σ and max of the single-robot shortest distances.
    lower_bound_sum: usize,
    lower_bound_max: usize,
    stats: StatsOutput,
}

/// Plans paths and timing together on the full grid graph (LaCAM* with PIBT, refined by
/// large-neighbourhood search), for `starts[r] -> goals[r]` given as (x, y, z) cells.
///
/// `collision` is "cell", "strict" or "envelope"; "envelope" needs `envelope` = (cell size
/// xyz, radii xyz) in metres. `stop` bounds the search (None: run until the search space
/// is exhausted, small instances only). `objective` is "soc" or "makespan": the one the
/// improvement phase minimises. `guidance`, per robot a path of cells from its start to its
/// goal, is followed where it helps. `progress(phase, elapsed_s, nodes, makespan, soc)` is
/// called about every 0.1 s; a truthy return cancels `stop` (the search ends with the best
/// plan so far).
///
/// Returns a dict: cells, arrivals, makespan, sum_of_costs, lower_bound_sum,
/// lower_bound_max, stats (a dict). Raises NoSolutionError when no plan exists,
/// LimitReachedError when stopped before a first plan, InvalidInputError on bad input.
#[pyfunction]
#[pyo3(signature = (grid, starts, goals, collision="cell", envelope=None, stop=None, seed=Count(0), objective="soc", guidance=None, progress=None, refine=true))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve_mapf(
    py: Python<'_>,
    grid: &PyGrid,
    starts: Vec<Cell>,
    goals: Vec<Cell>,
    collision: &str,
    envelope: Option<conversion::EnvelopeArg>,
    stop: Option<PyRef<'_, PyStop>>,
    seed: Count,
    objective: &str,
    guidance: Option<Vec<Vec<Cell>>>,
    progress: Option<Py<PyAny>>,
    refine: bool,
) -> BindingResult<MapfOutput> {
    let grid = &grid.inner;
    let dims = Dims::of(grid);
    let robot_cells = |cells: &[Cell], what: &str| -> BindingResult<Vec<core::CellIndex>> {
        cells.iter().enumerate().map(|(r, &c)| dims.at(c, &format!("robot {r}: {what}"))).collect()
    };
    let model = conversion::collision(dims, collision, envelope)?;
    let instance =
        core::Instance::new(grid.clone(), robot_cells(&starts, "start")?, robot_cells(&goals, "goal")?, model)?;
    let guidance =
        guidance.map(|paths| conversion::walks(grid, &paths, |r| format!("robot {r}: guidance"))).transpose()?;
    let progress = progress.map(conversion::Progress::new);
    let sink = progress.clone().map(|progress| {
        let f: core::mapf::ProgressFn = Arc::new(move |p: &core::mapf::MapfProgress| {
            progress.call((p.phase, p.elapsed_s, p.nodes, p.makespan, p.sum_of_costs))
        });
        f
    });
    let options = core::mapf::MapfOptions {
        stop: conversion::stop(stop.as_deref()),
        seed: seed.0,
        objective: core::mapf::Objective::named(objective)?,
        guidance,
        progress: sink,
        refine,
        ..core::mapf::MapfOptions::default()
    };
    let result = enter(py, || core::mapf::solve(&instance, &options));
    conversion::Progress::reraise(progress.as_ref())?;
    let r = result?;
    let s = &r.stats;
    Ok(MapfOutput {
        cells: r.solution.cells.iter().map(|p| dims.cells_of(p)).collect(),
        arrivals: r.solution.costs.arrivals.clone(),
        makespan: r.solution.costs.makespan,
        sum_of_costs: r.solution.costs.sum_of_costs,
        lower_bound_sum: r.lower_bounds.sum_of_costs,
        lower_bound_max: r.lower_bounds.makespan,
        stats: StatsOutput {
            first_solution_s: s.first_solution_s,
            elapsed_s: s.elapsed_s,
            iterations: s.iterations,
            nodes: s.nodes,
            refinements_tried: s.refinements_tried,
            refinements_accepted: s.refinements_accepted,
            exhausted: s.exhausted,
            makespan_optimal: s.makespan_optimal,
            sum_of_costs_optimal: s.sum_of_costs_optimal,
            table_bytes: s.table_bytes,
            search_bytes: s.search_bytes,
            phases: PhasesOutput {
                tables: s.phases.tables,
                spread: s.phases.spread,
                search: s.phases.search,
                prioritized: s.phases.prioritized,
                refine: s.phases.refine,
            },
        },
    })
}
