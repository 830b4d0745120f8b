//! Binding of the core's flight refinement and certificates (`paretoswarm_core::flight`):
//! module functions on plain data (metres, seconds), returning dicts.
//!
//! The budget is a `time_limit` in seconds turned into a core `Stop` here; a `_core.Stop`
//! class shared by every command is being added separately and will replace it.

use paretoswarm_core as core;
use paretoswarm_core::flight::certify::{self, Piece, Trajectory};
use paretoswarm_core::flight::route::NodeKind;
use paretoswarm_core::flight::{self, Limits, Request};
use pyo3::prelude::*;

use crate::{detached, to_py_err, PyGrid};

/// Add the module's functions to `m`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(refine_flight, m)?)?;
    m.add_function(wrap_pyfunction!(flight_clearance, m)?)?;
    m.add_function(wrap_pyfunction!(flight_bounds, m)?)?;
    m.add_function(wrap_pyfunction!(flight_obstacle_contact, m)?)?;
    Ok(())
}

/// A piece as Python passes it: (duration s, [[8 x], [8 y], [8 z]]).
type PieceArg = (f64, [[f64; 8]; 3]);
/// A trajectory as Python passes it: (start s, pieces).
type TrajectoryArg = (f64, Vec<PieceArg>);
type Box3 = ([f64; 3], [f64; 3]);

#[derive(IntoPyObject)]
struct NodeOutput {
    kind: &'static str,
    /// Visit index: the hold's visit, or the move's first visit.
    visit: usize,
    start: f64,
    end: f64,
    region: Box3,
}

#[derive(IntoPyObject)]
struct RobotOutput {
    start: f64,
    pieces: Vec<PieceArg>,
    nodes: Vec<NodeOutput>,
    smoothed: bool,
}

#[derive(IntoPyObject)]
struct ClearanceOutput {
    lower: f64,
    upper: f64,
    pair: (usize, usize),
    time: f64,
    windows: u64,
    converged: bool,
}

#[derive(IntoPyObject)]
struct StatsOutput {
    rounds: u32,
    timing_solves: u32,
    smoothing_solves: u32,
    smoothed: usize,
    fallback: usize,
    stopped: Option<&'static str>,
}

#[derive(IntoPyObject)]
struct FlightOutput {
    robots: Vec<RobotOutput>,
    /// ((robot, node), (robot, node)): the second starts only once the first has ended.
    order: Vec<((usize, usize), (usize, usize))>,
    clearance: ClearanceOutput,
    required: f64,
    plan_clearance: f64,
    /// Certified (bound, robot, piece) of speed, acceleration, jerk.
    bounds: Vec<(f64, usize, usize)>,
    stats: StatsOutput,
}

fn clearance_output(c: &certify::Clearance) -> ClearanceOutput {
    ClearanceOutput {
        lower: c.lower,
        upper: c.upper,
        pair: c.pair,
        time: c.time,
        windows: c.windows,
        converged: c.converged,
    }
}

fn trajectories(args: Vec<TrajectoryArg>) -> Vec<Trajectory> {
    args.into_iter()
        .map(|(start, pieces)| Trajectory {
            start,
            pieces: pieces.into_iter().map(|(duration, coeffs)| Piece { duration, coeffs }).collect(),
        })
        .collect()
}

fn pieces_out(t: &Trajectory) -> Vec<PieceArg> {
    t.pieces.iter().map(|p| (p.duration, p.coeffs)).collect()
}

/// Refines a plan's schedules (per robot an (x, y, z) cell per step on `grid`) into
/// certified piecewise degree-7 trajectories: see `paretoswarm.refine.refine`. `radii`
/// (x/y, z) metres already grown by the margin; `wall` metres kept from walls; limits in
/// m/s, m/s², m/s³; `time_limit` seconds (None: no limit).
#[pyfunction]
#[pyo3(signature = (grid, cell_size, origin, schedules, radii, wall, v_max, a_max, j_max, max_level=2, tight_trains=true, time_limit=None))]
#[allow(clippy::too_many_arguments)]
fn refine_flight(
    py: Python<'_>,
    grid: PyRef<'_, PyGrid>,
    cell_size: [f64; 3],
    origin: [f64; 3],
    schedules: Vec<Vec<[i64; 3]>>,
    radii: [f64; 2],
    wall: f64,
    v_max: f64,
    a_max: f64,
    j_max: f64,
    max_level: u8,
    tight_trains: bool,
    time_limit: Option<f64>,
) -> PyResult<FlightOutput> {
    let stop = core::Stop::after_seconds(time_limit).map_err(|e| to_py_err(py, e))?;
    let request = Request {
        grid: &grid.inner,
        cell: cell_size,
        origin,
        schedules,
        radii,
        wall,
        limits: Limits { v_max, a_max, j_max },
        max_level,
        tight_trains,
    };
    let f = detached(py, || flight::refine(&request, &stop))?.map_err(|e| to_py_err(py, e))?;
    let robots = f
        .robots
        .iter()
        .map(|r| RobotOutput {
            start: r.trajectory.start,
            pieces: pieces_out(&r.trajectory),
            nodes: r
                .nodes
                .iter()
                .map(|n| {
                    let (kind, visit) = match n.kind {
                        NodeKind::Hold(k) => ("hold", k),
                        NodeKind::Move(k) => ("move", k),
                    };
                    NodeOutput { kind, visit, start: n.start, end: n.end, region: (n.region.lo, n.region.hi) }
                })
                .collect(),
            smoothed: r.smoothed,
        })
        .collect();
    let s = &f.stats;
    Ok(FlightOutput {
        robots,
        order: f.order.clone(),
        clearance: clearance_output(&f.clearance),
        required: f.required,
        plan_clearance: f.plan_clearance,
        bounds: f.bounds.max.to_vec(),
        stats: StatsOutput {
            rounds: s.rounds,
            timing_solves: s.timing_solves,
            smoothing_solves: s.smoothing_solves,
            smoothed: s.smoothed,
            fallback: s.fallback,
            stopped: s.stopped,
        },
    })
}

/// The certified least clearance of any trajectories (envelope units of `radii`, x/y and
/// z metres): branch and bound on Bernstein bounds to within `tolerance`; pairs never
/// within `cap` are skipped. A dict: lower (certified), upper (attained), pair, time,
/// windows, converged.
#[pyfunction]
#[pyo3(signature = (trajectories, radii, tolerance=1e-4, cap=2.0, time_limit=None))]
fn flight_clearance(
    py: Python<'_>,
    trajectories: Vec<TrajectoryArg>,
    radii: [f64; 2],
    tolerance: f64,
    cap: f64,
    time_limit: Option<f64>,
) -> PyResult<ClearanceOutput> {
    let stop = core::Stop::after_seconds(time_limit).map_err(|e| to_py_err(py, e))?;
    let flights = self::trajectories(trajectories);
    let c =
        detached(py, || certify::clearance(&flights, radii, tolerance, cap, &stop))?.map_err(|e| to_py_err(py, e))?;
    Ok(clearance_output(&c))
}

/// Certified upper bounds of speed, acceleration and jerk: [(bound, robot, piece)] × 3.
#[pyfunction]
fn flight_bounds(py: Python<'_>, trajectories: Vec<TrajectoryArg>) -> PyResult<Vec<(f64, usize, usize)>> {
    let flights = self::trajectories(trajectories);
    let b = detached(py, || certify::derivative_bounds(&flights))?.map_err(|e| to_py_err(py, e))?;
    Ok(b.max.to_vec())
}

/// (robot, piece, time) of the first piece that may come within `clearance` metres of a
/// blocked (or off-map) cell of `grid`, after `depth` halvings; None when certified free.
#[pyfunction]
#[pyo3(signature = (grid, cell_size, origin, trajectories, clearance, depth=12))]
fn flight_obstacle_contact(
    py: Python<'_>,
    grid: PyRef<'_, PyGrid>,
    cell_size: [f64; 3],
    origin: [f64; 3],
    trajectories: Vec<TrajectoryArg>,
    clearance: f64,
    depth: u32,
) -> PyResult<Option<(usize, usize, f64)>> {
    let flights = self::trajectories(trajectories);
    let g = &grid.inner;
    let blocked = |c: [i64; 3]| !g.contains(c) || g.is_blocked(g.index([c[0] as u32, c[1] as u32, c[2] as u32]));
    detached(py, || certify::obstacle_contact(&flights, &blocked, cell_size, origin, clearance, depth))?
        .map_err(|e| to_py_err(py, e))
}
