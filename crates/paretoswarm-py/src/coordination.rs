//! The seed's method from Python: branch and bound over candidate combinations, and the
//! coordination-space pictures (pair figure, dense space).

use std::sync::{Arc, Mutex};

use paretoswarm_core as core;
use paretoswarm_core::coordination::combinations::{
    plan_combinations, PlanOptions, Progress, ProgressSink, SolverKind,
};
use paretoswarm_core::coordination::pair_figure::pair_figure as core_pair_figure;
use paretoswarm_core::coordination::projection::Projections;
use paretoswarm_core::coordination::schedule::{costs, robot_schedule};
use paretoswarm_core::coordination::solvers::SolveOptions;
use pyo3::prelude::*;

use crate::conversion::{self, EnvelopeArg, Xyz};
use crate::error::{detached, py_result};
use crate::grid::PyGrid;

/// Choose one candidate path per robot and coordinate them (branch and bound over the
/// combinations; see the core's `coordination::combinations`). `candidates[r]` lists
/// robot r's paths as cell lists; `collision` is "cell", "strict" or "envelope" (with
/// `envelope` = (cell size xyz, radii xyz) in metres). Time limit in seconds.
///
/// `progress`, if given, is called at the first plan and about every 0.1 s as
/// progress(phase, evaluated, best_makespan_or_None, elapsed_s); a true return value stops the search (it then
/// returns its best plan, as at the time limit). An exception it raises stops the search
/// and is re-raised.
// Python keyword arguments, each one option: a struct would only move them around.
#[allow(clippy::too_many_arguments)]
#[pyfunction]
#[pyo3(signature = (grid, candidates, names, solver="auto", collision="cell", envelope=None, time_limit=None, auto_budget=1_000_000, progress=None))]
pub fn coordinate(
    py: Python<'_>,
    grid: &PyGrid,
    candidates: Vec<Vec<Vec<Xyz>>>,
    names: Vec<String>,
    solver: &str,
    collision: &str,
    envelope: Option<EnvelopeArg>,
    time_limit: Option<f64>,
    auto_budget: u64,
    progress: Option<Py<PyAny>>,
) -> PyResult<PlanOutput> {
    let grid = &grid.inner;
    let flat: Vec<Vec<core::Path>> = py_result(
        candidates
            .iter()
            .map(|cands| cands.iter().map(|p| conversion::path(grid, p)).collect())
            .collect::<core::Result<_>>(),
    )?;
    let raised: Arc<Mutex<Option<PyErr>>> = Arc::new(Mutex::new(None));
    let options = PlanOptions {
        solver: py_result(solver_kind(solver))?,
        solve: SolveOptions { deadline: py_result(conversion::deadline(time_limit))?, ..SolveOptions::default() },
        auto_budget,
        names,
        progress: progress.map(|callback| progress_sink(callback, raised.clone())),
        collision: py_result(conversion::collision(grid, collision, envelope))?,
        ..PlanOptions::default()
    };
    let result = detached(py, || plan_combinations(&flat, &options))?;
    if let Some(err) = raised.lock().ok().and_then(|mut e| e.take()) {
        return Err(err);
    }
    let result = py_result(result)?;
    let c = &result.coordination;
    let s = &result.stats;
    let lens: Vec<u32> = result.choice.iter().enumerate().map(|(r, &k)| flat[r][k].len() as u32).collect();
    let k = costs(c, &lens);
    Ok(PlanOutput {
        choice: result.choice.clone(),
        schedules: (0..flat.len()).map(|r| robot_schedule(c, r)).collect(),
        arrivals: k.arrivals,
        makespan: k.makespan,
        sum_of_costs: k.sum_of_costs,
        solver: c.stats.solver.to_string(),
        solvers_used: s.solvers_used.iter().map(|x| x.to_string()).collect(),
        expanded: c.stats.expanded,
        generated: c.stats.generated,
        backtracks: c.stats.backtracks,
        groups: c.stats.groups,
        combinations_total: s.total,
        combinations_evaluated: s.evaluated,
        combinations_pruned: s.pruned,
        pair_searches: s.pair_searches,
        lower_bound_all_combinations: s.lower_bound,
        proven_optimal: s.proven_optimal,
        first_plan_s: s.first_plan_s,
    })
}

/// The result of `coordinate`, as plain Python data.
#[derive(IntoPyObject)]
pub struct PlanOutput {
    /// Chosen candidate index per robot.
    choice: Vec<usize>,
    /// Per robot, its path index at each time step 0..=makespan.
    schedules: Vec<Vec<u32>>,
    /// Per robot, the first time from which it stays at the end of its path.
    arrivals: Vec<usize>,
    makespan: usize,
    sum_of_costs: usize,
    solver: String,
    solvers_used: Vec<String>,
    expanded: u64,
    generated: u64,
    backtracks: u64,
    groups: usize,
    combinations_total: f64,
    combinations_evaluated: u64,
    combinations_pruned: f64,
    pair_searches: u64,
    lower_bound_all_combinations: usize,
    proven_optimal: bool,
    /// Seconds from the start of the combination search to its first plan.
    first_plan_s: f64,
}

/// A progress sink that calls the Python `callback`; an exception it raises is kept in
/// `raised` and stops the search.
fn progress_sink(callback: Py<PyAny>, raised: Arc<Mutex<Option<PyErr>>>) -> ProgressSink {
    ProgressSink(Arc::new(move |p: &Progress| {
        Python::attach(|py| match callback.call1(py, (p.phase, p.evaluated, p.best, p.elapsed_s)) {
            Ok(value) => value.is_truthy(py).unwrap_or(true),
            Err(err) => {
                if let Ok(mut slot) = raised.lock() {
                    slot.get_or_insert(err);
                }
                true
            }
        })
    }))
}

/// The coordination solver a planner name stands for.
fn solver_kind(name: &str) -> core::Result<SolverKind> {
    match name {
        "exact" => Ok(SolverKind::Exact),
        "lg" => Ok(SolverKind::Lg),
        "lg2" => Ok(SolverKind::Lg2),
        "pp" => Ok(SolverKind::Pp),
        "auto" => Ok(SolverKind::Auto),
        other => {
            let names: Vec<&str> = core::planner::PLANNERS
                .iter()
                .filter(|p| p.family != core::planner::Family::Mapf)
                .map(|p| p.name)
                .collect();
            Err(core::Error::InvalidInput(format!(
                "{other:?} is not a fixed-path solver (expected one of {})",
                names.join(", ")
            )))
        }
    }
}

/// The layers of one pair's coordination space (see the core's `pair_figure`).
#[derive(IntoPyObject)]
pub struct PairFigureOutput {
    len_a: u32,
    len_b: u32,
    obstacles: Vec<(u32, u32)>,
    convexified: Vec<(u32, u32)>,
    reference: Vec<(u32, u32)>,
    critical: Vec<(u32, u32)>,
}

/// The seed's Figure 6-7 layers for robots on paths `a` and `b` (cell lists):
/// obstacles, convexification additions, the monotone reference, critical events.
#[pyfunction]
#[pyo3(signature = (grid, a, b, collision="cell", envelope=None))]
pub fn pair_figure(
    py: Python<'_>,
    grid: &PyGrid,
    a: Vec<Xyz>,
    b: Vec<Xyz>,
    collision: &str,
    envelope: Option<EnvelopeArg>,
) -> PyResult<PairFigureOutput> {
    let grid = &grid.inner;
    let (pa, pb) = (py_result(conversion::path(grid, &a))?, py_result(conversion::path(grid, &b))?);
    if pa.is_empty() || pb.is_empty() {
        return py_result(Err(core::Error::InvalidInput("both paths need at least one cell".into())));
    }
    let model = py_result(conversion::collision(grid, collision, envelope))?;
    let fig = py_result(detached(py, || core_pair_figure(&pa, &pb, &model))?)?;
    Ok(PairFigureOutput {
        len_a: fig.len_a,
        len_b: fig.len_b,
        obstacles: fig.obstacles,
        convexified: fig.convexified,
        reference: fig.reference,
        critical: fig.critical,
    })
}

/// The blocked states of the dense coordination space of two or three robots on the
/// given paths (cell lists), as index tuples — the seed's Figure 9 (n <= 3 only: the
/// planner itself never builds a dense space).
#[pyfunction]
pub fn dense_space(grid: &PyGrid, paths: Vec<Vec<Xyz>>) -> PyResult<(Vec<u32>, Vec<Vec<u32>>)> {
    let grid = &grid.inner;
    let flat: Vec<core::Path> =
        py_result(paths.iter().map(|p| conversion::path(grid, p)).collect::<core::Result<_>>())?;
    if !(2..=3).contains(&flat.len()) || flat.iter().any(|p| p.is_empty()) {
        return py_result(Err(core::Error::InvalidInput("a dense space takes 2 or 3 non-empty paths".into())));
    }
    let proj = Projections::build(&flat, &core::CollisionModel::Cell);
    let dense = proj.dense().unwrap_or_default();
    let lens = proj.lens.clone();
    let mut blocked = Vec::new();
    for (k, _) in dense.iter().enumerate().filter(|(_, &b)| b) {
        let mut rest = k;
        let mut x = vec![0u32; lens.len()];
        for r in (0..lens.len()).rev() {
            x[r] = (rest % lens[r] as usize) as u32;
            rest /= lens[r] as usize;
        }
        blocked.push(x);
    }
    Ok((lens, blocked))
}
