//! The MAPF planner (LaCAM* with PIBT, `paretoswarm_core::mapf`) as a module function.

use std::sync::{Arc, Mutex};

use paretoswarm_core as core;
use pyo3::prelude::*;

use crate::conversion::{self, Xyz};
use crate::{detached, to_py_err, PyGrid};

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

fn cells_of(grid: &core::Grid, cells: &[Xyz], what: &str) -> Result<Vec<core::CellIndex>, core::Error> {
    cells
        .iter()
        .enumerate()
        .map(|(r, &(x, y, z))| {
            grid.checked_index([x, y, z]).map_err(|e| core::Error::InvalidInput(format!("robot {r}: {what}: {e}")))
        })
        .collect()
}

/// Plans paths and timing together on the full grid graph (LaCAM* with PIBT, refined by
/// large-neighbourhood search), for `starts[r] -> goals[r]` given as (x, y, z) cells.
///
/// `collision` is "cell", "strict" or "envelope"; "envelope" needs `envelope` = (cell size
/// xyz, radii xyz) in metres. `time_limit` in seconds (None: run until the search space is
/// exhausted, small instances only). `objective` is "soc" or "makespan": the one the
/// improvement phase minimises. `guidance`, per robot a path of cells from its start to its
/// goal, is followed where it helps. `progress(phase, elapsed_s, nodes, makespan, soc)` is
/// called about every 0.1 s; a truthy return stops the search with the best plan so far.
///
/// Returns a dict: cells, arrivals, makespan, sum_of_costs, lower_bound_sum,
/// lower_bound_max, stats (a dict). Raises NoSolutionError when no plan exists,
/// LimitReachedError when stopped before a first plan, InvalidInputError on bad input.
#[pyfunction]
#[pyo3(signature = (grid, starts, goals, collision="cell", envelope=None, time_limit=None, seed=0, objective="soc", guidance=None, progress=None, refine=true))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve_mapf(
    py: Python<'_>,
    grid: PyRef<'_, PyGrid>,
    starts: Vec<Xyz>,
    goals: Vec<Xyz>,
    collision: &str,
    envelope: Option<conversion::EnvelopeArg>,
    time_limit: Option<f64>,
    seed: u64,
    objective: &str,
    guidance: Option<Vec<Vec<Xyz>>>,
    progress: Option<Py<PyAny>>,
    refine: bool,
) -> PyResult<MapfOutput> {
    let grid = &grid.inner;
    let prepared = (|| -> Result<_, core::Error> {
        let model = conversion::collision(grid, collision, envelope)?;
        let instance = core::Instance::new(
            grid.clone(),
            cells_of(grid, &starts, "start")?,
            cells_of(grid, &goals, "goal")?,
            model,
        )?;
        let guidance = guidance
            .map(|paths| paths.iter().map(|p| cells_of(grid, p, "guidance")).collect::<Result<Vec<_>, _>>())
            .transpose()?;
        let stop = core::Stop::after_seconds(time_limit)?;
        Ok((instance, guidance, core::mapf::Objective::named(objective)?, stop))
    })();
    let (instance, guidance, objective, stop) = prepared.map_err(|e| to_py_err(py, e))?;
    let raised: Arc<Mutex<Option<PyErr>>> = Arc::new(Mutex::new(None));
    let sink = progress.map(|callback| {
        let raised = raised.clone();
        let f: core::mapf::ProgressFn = Arc::new(move |p: &core::mapf::MapfProgress| {
            Python::attach(|py| match callback.call1(py, (p.phase, p.elapsed_s, p.nodes, p.makespan, p.sum_of_costs)) {
                Ok(value) => value.is_truthy(py).unwrap_or(true),
                Err(err) => {
                    if let Ok(mut slot) = raised.lock() {
                        slot.get_or_insert(err);
                    }
                    true
                }
            })
        });
        f
    });
    let options = core::mapf::MapfOptions {
        stop,
        seed,
        objective,
        guidance,
        progress: sink,
        refine,
        ..core::mapf::MapfOptions::default()
    };
    let result = detached(py, || core::mapf::solve(&instance, &options))?;
    if let Some(err) = raised.lock().ok().and_then(|mut e| e.take()) {
        return Err(err);
    }
    let r = result.map_err(|e| to_py_err(py, e))?;
    let s = &r.stats;
    let xyz = |c: core::CellIndex| {
        let [x, y, z] = grid.cell(c);
        (x, y, z)
    };
    Ok(MapfOutput {
        cells: r.solution.cells.iter().map(|p| p.iter().map(|&c| xyz(c)).collect()).collect(),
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
        },
    })
}
