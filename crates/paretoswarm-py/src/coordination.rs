//! The seed's method from Python: branch and bound over candidate combinations, and the
//! coordination-space pictures (pair figure, dense space).

use std::sync::Arc;

use paretoswarm_core as core;
use paretoswarm_core::coordination::combinations::{
    plan_combinations, PlanOptions, Progress, ProgressSink, SolverKind,
};
use paretoswarm_core::coordination::pair_figure::pair_figure as core_pair_figure;
use paretoswarm_core::coordination::projection::Projections;
use paretoswarm_core::coordination::schedule::{costs, robot_schedule};
use paretoswarm_core::coordination::solvers::SolveOptions;
use pyo3::prelude::*;

use crate::conversion::{self, Cell, Count, Dims, EnvelopeArg};
use crate::error::{enter, invalid, BindingResult};
use crate::grid::PyGrid;
use crate::stop::PyStop;

/// Choose one candidate path per robot and coordinate them (branch and bound over the
/// combinations; see the core's `coordination::combinations`). `candidates[r]` lists
/// robot r's paths as cell lists; `names` has one name per robot; `collision` is "cell",
/// "strict" or "envelope" (with `envelope` = (cell size xyz, radii xyz) in metres).
/// `stop` bounds the whole search (None: no limit).
///
/// `progress`, if given, is called at the first plan and about every 0.1 s as
/// progress(phase, evaluated, best_makespan_or_None, elapsed_s); a true return value
/// cancels `stop` (the search then returns its best plan, as at the deadline). An
/// exception it raises stops the search and is re-raised.
// Python keyword arguments, each one option: a struct would only move them around.
#[allow(clippy::too_many_arguments)]
#[pyfunction]
#[pyo3(signature = (grid, candidates, names, solver="auto", collision="cell", envelope=None, stop=None, auto_budget=Count(1_000_000), progress=None))]
pub fn coordinate(
    py: Python<'_>,
    grid: &PyGrid,
    candidates: Vec<Vec<Vec<Cell>>>,
    names: Vec<String>,
    solver: &str,
    collision: &str,
    envelope: Option<EnvelopeArg>,
    stop: Option<PyRef<'_, PyStop>>,
    auto_budget: Count,
    progress: Option<Py<PyAny>>,
) -> BindingResult<PlanOutput> {
    let grid = &grid.inner;
    let dims = Dims::of(grid);
    let flat = candidates
        .iter()
        .enumerate()
        .map(|(r, cands)| conversion::walks(grid, cands, |c| format!("robot {r}, candidate {c}")))
        .collect::<BindingResult<Vec<_>>>()?;
    conversion::per_robot(&names, flat.len(), "names")?;
    let progress = progress.map(conversion::Progress::new);
    let options = PlanOptions {
        solver: solver_kind(solver)?,
        solve: SolveOptions { stop: conversion::stop(stop.as_deref()), ..SolveOptions::default() },
        auto_budget: auto_budget.0,
        names,
        progress: progress.clone().map(progress_sink),
        collision: conversion::collision(dims, collision, envelope)?,
        ..PlanOptions::default()
    };
    let result = enter(py, || plan_combinations(&flat, &options));
    conversion::Progress::reraise(progress.as_ref())?;
    let result = result?;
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

/// The core's progress sink of a Python progress callable.
fn progress_sink(progress: conversion::Progress) -> ProgressSink {
    ProgressSink(Arc::new(move |p: &Progress| progress.call((p.phase, p.evaluated, p.best, p.elapsed_s))))
}

/// The coordination solver a planner name stands for.
fn solver_kind(name: &str) -> BindingResult<SolverKind> {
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
            Err(invalid(format!("{other:?} is not a fixed-path solver (expected one of {})", names.join(", "))))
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
    a: Vec<Cell>,
    b: Vec<Cell>,
    collision: &str,
    envelope: Option<EnvelopeArg>,
) -> BindingResult<PairFigureOutput> {
    let grid = &grid.inner;
    let mut paths = conversion::walks(grid, &[a, b], |k| format!("path {}", ["a", "b"][k]))?.into_iter();
    let (pa, pb) = (paths.next().unwrap_or_default(), paths.next().unwrap_or_default());
    let model = conversion::collision(Dims::of(grid), collision, envelope)?;
    let fig = enter(py, || core_pair_figure(&pa, &pb, &model))?;
    Ok(PairFigureOutput {
        len_a: fig.len_a,
        len_b: fig.len_b,
        obstacles: fig.obstacles,
        convexified: fig.convexified,
        reference: fig.reference,
        critical: fig.critical,
    })
}

/// States a dense space is built with at most (one byte each).
const MAX_DENSE_STATES: u128 = 50_000_000;

/// The blocked states of the dense coordination space of two or three robots on the
/// given paths (cell lists), as index tuples — the seed's Figure 9 (n <= 3 only: the
/// planner itself never builds a dense space).
#[pyfunction]
pub fn dense_space(grid: &PyGrid, paths: Vec<Vec<Cell>>) -> BindingResult<(Vec<u32>, Vec<Vec<u32>>)> {
    if !(2..=3).contains(&paths.len()) {
        return Err(invalid(format!("a dense space takes 2 or 3 paths, got {}", paths.len())));
    }
    let flat = conversion::walks(&grid.inner, &paths, |r| format!("robot {r}"))?;
    let states = flat.iter().map(|p| p.len() as u128).product::<u128>();
    if states > MAX_DENSE_STATES {
        return Err(invalid(format!(
            "a dense space of {states} states is too large for a figure (at most {MAX_DENSE_STATES})"
        )));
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
