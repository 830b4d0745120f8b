//! Binding of the core's Pareto fronts (`paretoswarm_core::pareto`): module functions
//! taking cells as (x, y, z) on a grid of `dims`, returning plain Python data.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use paretoswarm_core as core;
use paretoswarm_core::pareto::{FrontOptions, Point};
use pyo3::prelude::*;

use crate::{detached, to_py_err};

type Xyz = (u32, u32, u32);

/// Add the module's functions to `m`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<ParetoCancel>()?;
    m.add_function(wrap_pyfunction!(pareto_front, m)?)?;
    m.add_function(wrap_pyfunction!(min_sum_at_makespan, m)?)?;
    Ok(())
}

/// A flag that stops a running front search (set from another thread, e.g. on an
/// interrupt); the search then returns the points found so far, flagged `cancelled`.
#[pyclass(module = "paretoswarm._core", frozen)]
struct ParetoCancel {
    flag: Arc<AtomicBool>,
}

#[pymethods]
impl ParetoCancel {
    #[new]
    fn new() -> ParetoCancel {
        ParetoCancel { flag: Arc::new(AtomicBool::new(false)) }
    }

    /// Ask the search to stop.
    fn set(&self) {
        self.flag.store(true, Ordering::Relaxed);
    }

    /// True once `set` was called.
    fn is_set(&self) -> bool {
        self.flag.load(Ordering::Relaxed)
    }
}

/// One point of a front, as plain data.
#[derive(IntoPyObject)]
struct PointOutput {
    arrivals: Vec<usize>,
    /// Per robot, its path index at t = 0..=makespan.
    schedules: Vec<Vec<u32>>,
    /// (cell, first robot, second robot).
    orders: Vec<(Xyz, usize, usize)>,
    /// Candidate path chosen per robot.
    choice: Vec<usize>,
}

#[derive(IntoPyObject)]
struct FrontOutput {
    points: Vec<PointOutput>,
    exact: bool,
    approximations: Vec<&'static str>,
    work: u64,
    combinations_searched: usize,
    combinations_skipped: usize,
}

#[derive(IntoPyObject)]
struct MinSumOutput {
    point: Option<PointOutput>,
    proven: bool,
    approximations: Vec<&'static str>,
}

fn flat(dims: Xyz, cell: Xyz) -> Result<u32, core::Error> {
    let (x, y, z) = cell;
    if x >= dims.0 || y >= dims.1 || z >= dims.2 {
        return Err(core::Error::InvalidInput(format!("cell {cell:?} is outside the grid {dims:?}")));
    }
    Ok(x + dims.0 * (y + dims.1 * z))
}

fn xyz(dims: Xyz, c: u32) -> Xyz {
    (c % dims.0, (c / dims.0) % dims.1, c / (dims.0 * dims.1))
}

fn model(dims: Xyz, name: &str, envelope: Option<([f64; 3], [f64; 3])>) -> Result<core::CollisionModel, core::Error> {
    let envelope = envelope
        .map(|(cell, radii)| core::collision::envelope::Envelope::new([dims.0, dims.1, dims.2], cell, radii))
        .transpose()?;
    core::CollisionModel::named(name, envelope)
}

fn point_output(dims: Xyz, p: Point) -> PointOutput {
    let choice = if p.choice.is_empty() { vec![0; p.arrivals.len()] } else { p.choice };
    PointOutput {
        arrivals: p.arrivals,
        schedules: p.schedules,
        orders: p.orders.iter().map(|o| (xyz(dims, o.cell), o.first, o.second)).collect(),
        choice,
    }
}

fn options(backing_up: bool, max_points: usize, time_limit: Option<f64>) -> FrontOptions {
    FrontOptions {
        backing_up,
        max_points,
        deadline: time_limit.map(|s| Instant::now() + Duration::from_secs_f64(s.max(0.0))),
        ..FrontOptions::default()
    }
}

/// The Pareto front of arrival vectors. `candidates[r]` are robot r's candidate paths
/// (cell lists, start first); without `over_combinations` only each robot's first path
/// is used; `seed_choice` (a candidate index per robot) is searched first. `model` is
/// "cell", "strict" or "envelope" (with `envelope` = (cell size xyz,
/// radii xyz) in metres).
#[pyfunction]
#[pyo3(signature = (dims, candidates, model="cell", envelope=None, backing_up=true, max_points=10_000, time_limit=None, over_combinations=false, seed_choice=None, cancel=None))]
#[allow(clippy::too_many_arguments)]
fn pareto_front(
    py: Python<'_>,
    dims: Xyz,
    candidates: Vec<Vec<Vec<Xyz>>>,
    model: &str,
    envelope: Option<([f64; 3], [f64; 3])>,
    backing_up: bool,
    max_points: usize,
    time_limit: Option<f64>,
    over_combinations: bool,
    seed_choice: Option<Vec<usize>>,
    cancel: Option<PyRef<'_, ParetoCancel>>,
) -> PyResult<FrontOutput> {
    let collision = self::model(dims, model, envelope).map_err(|e| to_py_err(py, e))?;
    let flat_paths: Result<Vec<Vec<Vec<u32>>>, core::Error> = candidates
        .iter()
        .map(|cands| {
            let used = if over_combinations { &cands[..] } else { &cands[..cands.len().min(1)] };
            used.iter().map(|p| p.iter().map(|&c| flat(dims, c)).collect()).collect()
        })
        .collect();
    let flat_paths = flat_paths.map_err(|e| to_py_err(py, e))?;
    let opts = FrontOptions {
        seed_choice: seed_choice.filter(|_| over_combinations),
        cancel: cancel.map(|c| c.flag.clone()),
        ..options(backing_up, max_points, time_limit)
    };
    let front = detached(py, || core::pareto::pareto_front_combinations(&flat_paths, &collision, &opts))?
        .map_err(|e| to_py_err(py, e))?;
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
/// arrivals; `proven` when the search was exact (then nothing dominates it).
#[pyfunction]
#[pyo3(signature = (dims, paths, makespan, model="cell", envelope=None, backing_up=true, time_limit=None))]
#[allow(clippy::too_many_arguments)]
fn min_sum_at_makespan(
    py: Python<'_>,
    dims: Xyz,
    paths: Vec<Vec<Xyz>>,
    makespan: usize,
    model: &str,
    envelope: Option<([f64; 3], [f64; 3])>,
    backing_up: bool,
    time_limit: Option<f64>,
) -> PyResult<MinSumOutput> {
    let collision = self::model(dims, model, envelope).map_err(|e| to_py_err(py, e))?;
    let flat_paths: Result<Vec<Vec<u32>>, core::Error> =
        paths.iter().map(|p| p.iter().map(|&c| flat(dims, c)).collect()).collect();
    let flat_paths = flat_paths.map_err(|e| to_py_err(py, e))?;
    let opts = options(backing_up, 1, time_limit);
    let found = detached(py, || core::pareto::min_sum_at_makespan(&flat_paths, &collision, makespan, &opts))?
        .map_err(|e| to_py_err(py, e))?;
    Ok(MinSumOutput {
        proven: found.proven,
        approximations: found.front.approximations.iter().map(|a| a.name()).collect(),
        point: found.point.map(|p| point_output(dims, p)),
    })
}
