//! Binding of the core's Pareto fronts (`paretoswarm_core::pareto`): module functions
//! taking cells as (x, y, z) on a grid of `dims` (no obstacles needed: the paths are
//! given), returning plain Python data.

use paretoswarm_core as core;
use paretoswarm_core::pareto::{FrontOptions, Point};
use pyo3::prelude::*;

use crate::conversion::{self, Cell, Count, Dims, EnvelopeArg, Xyz};
use crate::error::{enter, BindingResult};
use crate::stop::PyStop;

/// One point of a front, as plain data.
#[derive(IntoPyObject)]
pub(crate) struct PointOutput {
    /// Per robot, the step from which it stays at its goal.
    arrivals: Vec<usize>,
    /// Per robot, its path index at t = 0..=makespan.
    schedules: Vec<Vec<u32>>,
    /// (cell, first robot, second robot): who passed a shared cell first.
    orders: Vec<(Xyz, usize, usize)>,
    /// Candidate path chosen per robot.
    choice: Vec<usize>,
}

#[derive(IntoPyObject)]
pub(crate) struct FrontOutput {
    points: Vec<PointOutput>,
    exact: bool,
    approximations: Vec<&'static str>,
    work: u64,
    combinations_searched: usize,
    combinations_skipped: usize,
}

#[derive(IntoPyObject)]
pub(crate) struct MinSumOutput {
    point: Option<PointOutput>,
    proven: bool,
    approximations: Vec<&'static str>,
}

fn point_output(dims: Dims, p: Point) -> PointOutput {
    let choice = if p.choice.is_empty() { vec![0; p.arrivals.len()] } else { p.choice };
    PointOutput {
        arrivals: p.arrivals,
        schedules: p.schedules,
        orders: p.orders.iter().map(|o| (dims.xyz(o.cell), o.first, o.second)).collect(),
        choice,
    }
}

/// The Pareto front of arrival vectors. `candidates[r]` are robot r's candidate paths
/// (cell lists, start first); without `over_combinations` only each robot's first path
/// is used; `seed_choice` (a candidate index per robot) is searched first. `model` is
/// "cell", "strict" or "envelope" (with `envelope` = (cell size xyz, radii xyz) in metres).
/// At `stop`'s deadline, or once it is cancelled, the front is the points found so far,
/// flagged "time_limit" or "cancelled".
#[pyfunction]
#[pyo3(signature = (dims, candidates, model="cell", envelope=None, backing_up=true, max_points=Count(10_000), stop=None, over_combinations=false, seed_choice=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn pareto_front(
    py: Python<'_>,
    dims: Dims,
    candidates: Vec<Vec<Vec<Cell>>>,
    model: &str,
    envelope: Option<EnvelopeArg>,
    backing_up: bool,
    max_points: Count,
    stop: Option<PyRef<'_, PyStop>>,
    over_combinations: bool,
    seed_choice: Option<Vec<Count>>,
) -> BindingResult<FrontOutput> {
    let collision = conversion::collision(dims, model, envelope)?;
    let used: Vec<Vec<Vec<Cell>>> = if over_combinations {
        candidates
    } else {
        candidates.into_iter().map(|cands| cands.into_iter().take(1).collect()).collect()
    };
    let paths = dims.candidates(&used)?;
    let options = FrontOptions {
        backing_up,
        max_points: max_points.get(),
        stop: conversion::stop(stop.as_deref()),
        seed_choice: seed_choice.filter(|_| over_combinations).map(|c| c.into_iter().map(Count::get).collect()),
        ..FrontOptions::default()
    };
    let front = enter(py, || core::pareto::pareto_front_combinations(&paths, &collision, &options))?;
    Ok(FrontOutput {
        exact: front.exact(),
        approximations: front.approximations.iter().map(|a| a.name()).collect(),
        work: front.work,
        combinations_searched: front.combinations_searched,
        combinations_skipped: front.combinations_skipped,
        points: front.points.into_iter().map(|p| point_output(dims, p)).collect(),
    })
}

/// Among the coordinations of `paths` with makespan ≤ `makespan`, one of minimal sum of
/// arrivals; `proven` when the search was exact (then nothing dominates it). At `stop`'s
/// deadline, or once it is cancelled, the best point so far (if any), not proven.
#[pyfunction]
#[pyo3(signature = (dims, paths, makespan, model="cell", envelope=None, backing_up=true, stop=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn min_sum_at_makespan(
    py: Python<'_>,
    dims: Dims,
    paths: Vec<Vec<Cell>>,
    makespan: Count,
    model: &str,
    envelope: Option<EnvelopeArg>,
    backing_up: bool,
    stop: Option<PyRef<'_, PyStop>>,
) -> BindingResult<MinSumOutput> {
    let collision = conversion::collision(dims, model, envelope)?;
    let paths = paths
        .iter()
        .enumerate()
        .map(|(r, p)| dims.path(p, &format!("robot {r}")))
        .collect::<BindingResult<Vec<_>>>()?;
    let options = FrontOptions { backing_up, stop: conversion::stop(stop.as_deref()), ..FrontOptions::default() };
    let found = enter(py, || core::pareto::min_sum_at_makespan(&paths, &collision, makespan.get(), &options))?;
    Ok(MinSumOutput {
        proven: found.proven,
        approximations: found.front.approximations.iter().map(|a| a.name()).collect(),
        point: found.point.map(|p| point_output(dims, p)),
    })
}
