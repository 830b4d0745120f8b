//! Binding of the core's flight refinement and certificates (`paretoswarm_core::flight`):
//! module functions on plain data (metres, seconds), returning dicts.
//!
//! The budget is the command's `_core.Stop` (None: no limit).

use paretoswarm_core::flight::certify::{self, Piece, Trajectory};
use paretoswarm_core::flight::route::NodeKind;
use paretoswarm_core::flight::{self, Limits, Request};
use pyo3::prelude::*;

use crate::conversion;
use crate::error::{enter, BindingResult};
use crate::grid::PyGrid;
use crate::stop::PyStop;

/// Add the module's functions to `m`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(refine_flight, m)?)?;
    m.add_function(wrap_pyfunction!(flight_clearance, m)?)?;
    m.add_function(wrap_pyfunction!(flight_bounds, m)?)?;
    m.add_function(wrap_pyfunction!(flight_obstacle_contact, m)?)?;
    m.add("CLEARANCE_RESOLUTION", flight::CLEARANCE_RESOLUTION)?;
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
    /// Per ring, its moves' first parts (robot, node): flown together, on one clock.
    rings: Vec<Vec<(usize, usize)>>,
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
/// m/s, m/s², m/s³; `stop` the command's budget (None: no limit).
#[pyfunction]
#[pyo3(signature = (grid, cell_size, origin, schedules, radii, wall, v_max, a_max, j_max, max_level=4, tight_trains=true, stop=None))]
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
    stop: Option<PyRef<'_, PyStop>>,
) -> BindingResult<FlightOutput> {
    let stop = conversion::stop(stop.as_deref());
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
    let f = enter(py, || flight::refine(&request, &stop))?;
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
        rings: f.rings.clone(),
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
#[pyo3(signature = (trajectories, radii, tolerance=1e-4, cap=2.0, stop=None))]
fn flight_clearance(
    py: Python<'_>,
    trajectories: Vec<TrajectoryArg>,
    radii: [f64; 2],
    tolerance: f64,
    cap: f64,
    stop: Option<PyRef<'_, PyStop>>,
) -> BindingResult<ClearanceOutput> {
    let stop = conversion::stop(stop.as_deref());
    let flights = self::trajectories(trajectories);
    let c = enter(py, || certify::clearance(&flights, radii, tolerance, cap, &stop))?;
    Ok(clearance_output(&c))
}

/// Certified upper bounds of speed, acceleration and jerk: [(bound, robot, piece)] × 3.
#[pyfunction]
fn flight_bounds(py: Python<'_>, trajectories: Vec<TrajectoryArg>) -> BindingResult<Vec<(f64, usize, usize)>> {
    let flights = self::trajectories(trajectories);
    let b = enter(py, || certify::derivative_bounds(&flights))?;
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
) -> BindingResult<Option<(usize, usize, f64)>> {
    let flights = self::trajectories(trajectories);
    let g = &grid.inner;
    let blocked = |c: [i64; 3]| g.blocked_at(c);
    enter(py, || certify::obstacle_contact(&flights, &blocked, cell_size, origin, clearance, depth))
}
