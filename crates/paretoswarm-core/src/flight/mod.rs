//! Flight at hardware speed: smooth, certified trajectories from any valid plan
//! (docs/flight.md).
//!
//! 1. [`route`]: each robot's schedule becomes a chain of nodes — holds at cell centres and
//!    moves inside box corridors grown into free space — and every pair of conflicting nodes
//!    of two robots is ordered as the plan orders them.
//! 2. [`smooth`]: per robot, in parallel (a robot's smoothing depends only on its own
//!    route and where it rests), a cone program gives degree-7 pieces inside the corridors
//!    within the speed, acceleration and jerk limits, for its solo time-optimal durations
//!    (stretched until a solution exists); a robot without one flies rest to rest along its
//!    cells (its fallback), always possible. It rests only at its start and goal at first.
//! 3. [`timing`]: the earliest start of every stretch between rests by longest paths over
//!    the order (a simple temporal network); the flight waits only where it rests. Where
//!    rigid stretches cannot be timed, visits become rests and those robots go back to 2.
//! 4. [`certify`]: the result is checked independently — least clearance by branch and
//!    bound on Bernstein bounds, corridors and limits by control points.
//!
//! A delayed robot makes others wait, never collide: a robot may enter a node only once
//! every node ordered before it has ended (`refine/execute.py` flies it that way).

// Loops over parallel per-visit and per-axis arrays read better indexed.
#![allow(clippy::needless_range_loop)]

pub mod bezier;
pub mod certify;
pub mod legs;
pub mod route;
pub mod smooth;
pub mod timing;

use rayon::prelude::*;

use self::bezier::{bernstein_to_monomial, COEFFS};
use self::certify::{clearance, derivative_bounds, Aabb, Clearance, DerivativeBounds, Piece, Trajectory};
use self::route::{order, plan_clearance, Frame, NodeId, NodeKind, OrderInput, Route};
use crate::error::{invalid, Error, Result};
use crate::stop::Stop;
use crate::world::grid::Grid;

/// Per move of a robot, its Bézier control points (x, y, z × 8).
type Controls = Vec<[[f64; COEFFS]; 3]>;

/// Speed (m/s), acceleration (m/s²) and jerk (m/s³) limits, on the norms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    pub v_max: f64,
    pub a_max: f64,
    pub j_max: f64,
}

/// What to refine and how.
#[derive(Clone)]
pub struct Request<'a> {
    pub grid: &'a Grid,
    /// Metres between cell centres, and the centre of cell (0, 0, 0).
    pub cell: [f64; 3],
    pub origin: [f64; 3],
    /// Per robot its cell at every plan step.
    pub schedules: Vec<Vec<[i64; 3]>>,
    /// Envelope radii (x/y, z) in metres, already grown by the margin: the clearance unit.
    pub radii: [f64; 2],
    /// Metres the robots' centres keep from walls.
    pub wall: f64,
    pub limits: Limits,
    /// Highest corridor level (see [`route::LEVELS`]).
    pub max_level: u8,
    /// See [`route::OrderInput::tight_trains`].
    pub tight_trains: bool,
}

/// A node of a robot's flight with its times (seconds) and region.
#[derive(Debug, Clone)]
pub struct TimedNode {
    pub kind: NodeKind,
    pub start: f64,
    /// `f64::INFINITY` for the goal hold.
    pub end: f64,
    pub region: Aabb,
}

/// One robot's refined flight.
#[derive(Debug, Clone)]
pub struct RobotFlight {
    pub trajectory: Trajectory,
    pub nodes: Vec<TimedNode>,
    /// False: flown rest to rest along its cells (the fallback).
    pub smoothed: bool,
}

/// How the refinement went.
#[derive(Debug, Clone, Default)]
pub struct Stats {
    pub rounds: u32,
    pub timing_solves: u32,
    pub smoothing_solves: u32,
    pub smoothed: usize,
    pub fallback: usize,
    /// Why the refinement stopped early ("time_limit", "cancelled"), if it did.
    pub stopped: Option<&'static str>,
}

/// The refined flight of every robot with its certificates.
#[derive(Debug, Clone)]
pub struct Flight {
    pub robots: Vec<RobotFlight>,
    /// (before, after): node `after` may start only once node `before` has ended.
    pub order: Vec<(NodeId, NodeId)>,
    pub clearance: Clearance,
    /// Clearance the refinement had to keep: 1, or the plan's own where that is less.
    pub required: f64,
    /// The plan's own least clearance, flown straight on one clock (capped at 2).
    pub plan_clearance: f64,
    pub bounds: DerivativeBounds,
    pub stats: Stats,
}

/// A robot's smoothing is tried at its solo durations stretched by 1, then each time this
/// much more, this many times; then it flies rest to rest along its cells (its fallback).
const TRIES: u32 = 6;
const SLOWER: f64 = 1.15;
/// Share of the acceleration limit the solo speed profile uses (its ramps are
/// instantaneous: the rest is room for the jerk limit and the corridors' corners).
const ACCEL_SHARE: f64 = 0.8;

/// Re-timings of a smooth flight (`State::retime`), the least share of its time a move is
/// shortened to in one, and the least gain of the whole flight's time worth another one.
const RETIMES: u32 = 8;
const SHORTEST_SCALE: f64 = 0.5;
const RETIME_GAIN: f64 = 0.01;

/// Robots of at most this many moves are smoothed by the cone program (corners cut);
/// longer routes fly their legs (a cone program of hundreds of pieces takes seconds, and
/// a fleet of them more than a command may wait).
const SMOOTH_MOVES: usize = 40;

/// One robot's flight before timing: the resting visits it was made for, its move
/// durations, and either its smooth control points (per move) or its legs.
#[derive(Debug, Clone)]
struct Smoothed {
    rest: Vec<bool>,
    /// How much its solo durations were stretched.
    factor: f64,
    durations: Vec<f64>,
    controls: Option<Controls>,
    /// (first visit, last visit, profile) of each leg, when it flies legs.
    legs: Vec<(usize, usize, legs::Profile)>,
}

/// Refines `request` into a certified flight within `stop` (see the module text): as asked,
/// then — where some route is short enough to be smoothed and time is left — with the
/// other choice of `tight_trains`; the quicker certified flight is kept (the first on a
/// tie). Tight trains keep followers close but shrink corridors, so corners are cut less;
/// which one wins depends on the plan (on the doughnut the loose one, by 5 %).
pub fn refine(request: &Request, stop: &Stop) -> Result<Flight> {
    let first = refine_as(request, stop)?;
    let short = request
        .schedules
        .iter()
        .enumerate()
        .any(|(r, s)| Route::of(s, r).is_ok_and(|route| route.moves() > 0 && route.moves() <= SMOOTH_MOVES));
    if !short || request.max_level == 0 || stop.reason().is_some() || first.stats.stopped.is_some() {
        return Ok(first);
    }
    let mut other = request.clone();
    other.tight_trains = !request.tight_trains;
    match refine_as(&other, stop) {
        Ok(second) if second.stats.stopped.is_none() && duration(&second) < duration(&first) - 1e-9 => Ok(second),
        _ => Ok(first),
    }
}

/// Seconds until the last robot is home.
fn duration(flight: &Flight) -> f64 {
    flight.robots.iter().map(|r| r.trajectory.end()).fold(0.0, f64::max)
}

/// One refinement with the request's own choices.
fn refine_as(request: &Request, stop: &Stop) -> Result<Flight> {
    check(request)?;
    let routes: Vec<Route> =
        request.schedules.iter().enumerate().map(|(r, s)| Route::of(s, r)).collect::<Result<_>>()?;
    let frame = Frame { cell: request.cell, origin: request.origin };
    let radii = [request.radii[0], request.radii[0], request.radii[1]];
    let plan_cl = plan_clearance(&request.schedules, &frame, radii, 2.0);
    if plan_cl <= 1e-9 {
        return invalid("the plan brings two robots to the same place at the same time");
    }
    let required = plan_cl.min(1.0);
    // A robot that flies legs flies on the segments between cell centres: its regions are
    // those (level 0), which keeps others' orders with it as tight as the plan's. Long
    // routes always fly legs; the others until their smoothing says otherwise.
    let mut input = OrderInput {
        routes: &routes,
        frame,
        grid: request.grid,
        wall: request.wall,
        radii,
        required,
        max_level: routes.iter().map(|r| if r.moves() > SMOOTH_MOVES { 0 } else { request.max_level }).collect(),
        tight_trains: request.tight_trains,
    };
    let mut ordering = order(&input)?;
    let mut state = State::new(&routes, &ordering, &frame, request);
    // The certificate gets a quarter of what is left; smoothing stops at the rest.
    let main = stop.keeping(stop.remaining().map_or(std::time::Duration::ZERO, |left| left.mul_f64(0.25)));
    let key = |(r, n): NodeId| {
        let (s, e) = routes[r].plan_interval(n);
        (if e.is_infinite() { f64::INFINITY } else { s + e }, n, r)
    };
    let mut stats = Stats::default();
    let mut smoothed: Vec<Option<Smoothed>> = vec![None; routes.len()];
    let mut reorder = false;
    loop {
        stats.rounds += 1;
        let todo: Vec<usize> =
            (0..routes.len()).filter(|&r| smoothed[r].as_ref().is_none_or(|s| s.rest != state.rest[r])).collect();
        let expired = main.reason().map(|r| r.name());
        stats.stopped = stats.stopped.or(expired);
        let results: Vec<(usize, Result<(Smoothed, u32)>)> =
            todo.par_iter().map(|&r| (r, state.smooth_robot(r, &main, expired.is_none()))).collect();
        for (r, result) in results {
            let (done, solves) = result?;
            stats.smoothing_solves += solves;
            state.slower[r] = done.factor;
            state.rest[r].clone_from(&done.rest);
            if done.controls.is_none() && input.max_level[r] > 0 {
                input.max_level[r] = 0;
                reorder = true;
            }
            smoothed[r] = Some(done);
        }
        if std::mem::take(&mut reorder) {
            // Smaller regions of robots flying legs: others' corridors shrink no more than
            // before (their smooth pieces stay inside), and the order is made again.
            ordering = order(&input)?;
            state.regions.clone_from(&ordering.regions);
            // Should a corridor have shrunk after all, that robot is smoothed again.
            let mut outside = false;
            for (r, s) in smoothed.iter_mut().enumerate() {
                let leaves = s
                    .as_ref()
                    .and_then(|s| s.controls.as_ref())
                    .is_some_and(|c| c.iter().enumerate().any(|(k, p)| !state.regions[r][2 * k + 1].holds(p, 1e-9)));
                if leaves {
                    *s = None;
                    outside = true;
                }
            }
            if outside {
                continue;
            }
        }
        let moves: Vec<Vec<f64>> =
            smoothed.iter().map(|s| s.as_ref().map_or(vec![], |s| s.durations.clone())).collect();
        stats.timing_solves += 1;
        // The timing is not stopped: it takes milliseconds and a bounded number of sweeps,
        // and without it there is no flight at all (the smoothing has stopped by now).
        match timing::earliest(&routes, &moves, &state.rest, &ordering.edges, &key, &Stop::never())? {
            timing::Outcome::Timed(t) => {
                let smooth: Vec<Smoothed> = smoothed.into_iter().map(|s| s.expect("every robot smoothed")).collect();
                return finish(request, &routes, &ordering, &state, &t, &smooth, required, plan_cl, stats, stop);
            }
            timing::Outcome::Split(visits) => {
                for (r, k) in visits {
                    state.rest[r][k] = true;
                }
            }
        }
    }
}

fn check(request: &Request) -> Result<()> {
    let l = request.limits;
    if ![l.v_max, l.a_max, l.j_max].iter().all(|x| x.is_finite() && *x > 0.0) {
        return invalid(format!(
            "speed, acceleration and jerk limits must be positive, got {}, {}, {}",
            l.v_max, l.a_max, l.j_max
        ));
    }
    if !request.radii.iter().all(|r| r.is_finite() && *r > 0.0) {
        return invalid(format!("envelope radii must be positive, got {:?}", request.radii));
    }
    if !request.cell.iter().all(|c| c.is_finite() && *c > 0.0) || !request.origin.iter().all(|c| c.is_finite()) {
        return invalid("cell sizes must be positive and the origin finite");
    }
    if !(request.wall.is_finite() && request.wall >= 0.0) {
        return invalid(format!("the wall clearance must be at least 0 m, got {}", request.wall));
    }
    let steps = request.schedules.first().map_or(0, Vec::len);
    for (r, s) in request.schedules.iter().enumerate() {
        if s.len() != steps {
            return invalid(format!("robot {r}: its schedule has {} steps, robot 0's {steps}", s.len()));
        }
        for (t, c) in s.iter().enumerate() {
            if !request.grid.contains(*c)
                || request.grid.is_blocked(request.grid.index([c[0] as u32, c[1] as u32, c[2] as u32]))
            {
                return invalid(format!("robot {r}: cell {c:?} at step {t} is blocked or off the map"));
            }
        }
    }
    Ok(())
}

/// What the rounds change: which visits rest, how much slower than solo each robot flies.
struct State<'a> {
    routes: &'a [Route],
    regions: Vec<Vec<Aabb>>,
    points: Vec<Vec<[f64; 3]>>,
    lengths: Vec<Vec<f64>>,
    radius: Vec<Vec<f64>>,
    rest: Vec<Vec<bool>>,
    slower: Vec<f64>,
    limits: Limits,
}

impl<'a> State<'a> {
    fn new(routes: &'a [Route], ordering: &route::Ordering, frame: &Frame, request: &Request) -> State<'a> {
        let points: Vec<Vec<[f64; 3]>> =
            routes.iter().map(|r| r.cells.iter().map(|&c| frame.centre(c)).collect()).collect();
        let lengths = points
            .iter()
            .map(|p| p.windows(2).map(|w| (0..3).map(|a| (w[1][a] - w[0][a]).powi(2)).sum::<f64>().sqrt()).collect())
            .collect();
        let radius = routes
            .iter()
            .enumerate()
            .map(|(r, route)| {
                (0..route.cells.len())
                    .map(|k| {
                        if k == 0 || k == route.moves() {
                            return 0.0;
                        }
                        let c = points[r][k];
                        let (b0, b1) = (&ordering.regions[r][2 * k - 1], &ordering.regions[r][2 * k + 1]);
                        // The corner may be cut as far as both corridors reach from the centre.
                        let reach = (0..3)
                            .filter(|&a| {
                                route.cells[k - 1][a] != route.cells[k + 1][a]
                                    || route.cells[k][a] != route.cells[k - 1][a]
                            })
                            .map(|a| (b0.hi[a] - c[a]).min(c[a] - b0.lo[a]).min(b1.hi[a] - c[a]).min(c[a] - b1.lo[a]))
                            .fold(f64::INFINITY, f64::min);
                        2.5 * reach.max(0.0)
                    })
                    .collect()
            })
            .collect();
        let rest = routes.iter().map(|r| (0..r.cells.len()).map(|k| k == 0 || k == r.moves()).collect()).collect();
        State {
            routes,
            regions: ordering.regions.clone(),
            points,
            lengths,
            radius,
            rest,
            slower: vec![1.0; routes.len()],
            limits: request.limits,
        }
    }

    /// Robot `r`'s flight for its resting visits: its legs (straight runs between turns
    /// and rests, each flown rest to rest in the least time), or — for a route of at most
    /// [`SMOOTH_MOVES`] moves while `smooth` — the cone program's smooth flight at its solo
    /// durations stretched until it has a solution, where that is quicker than the legs.
    /// Returns the flight and the cone programs solved.
    fn smooth_robot(&self, r: usize, stop: &Stop, smooth: bool) -> Result<(Smoothed, u32)> {
        let route = &self.routes[r];
        let legs = self.legs(r);
        let mut factor = self.slower[r];
        let mut solves = 0;
        if smooth && route.moves() > 0 && route.moves() <= SMOOTH_MOVES {
            let quickest: f64 = legs.durations.iter().sum();
            for _ in 0..TRIES {
                let durations = timing::solo_durations(
                    route,
                    &self.lengths[r],
                    &self.radius[r],
                    &self.rest[r],
                    &self.limits,
                    ACCEL_SHARE,
                    factor,
                );
                if durations.iter().sum::<f64>() >= quickest {
                    break; // the legs are quicker than any smooth flight still to try
                }
                solves += 1;
                match self.smooth(r, &durations, stop) {
                    Ok(controls) => {
                        let (durations, controls, more) = self.retime(r, durations, controls, stop);
                        solves += more;
                        let rest = self.rest[r].clone();
                        let flight = Smoothed { rest, factor, durations, controls: Some(controls), legs: vec![] };
                        return Ok((flight, solves));
                    }
                    Err(Error::InvalidInput(m)) => return Err(Error::InvalidInput(m)),
                    Err(Error::LimitReached(_)) => break,
                    Err(Error::NoSolution(e)) => {
                        if std::env::var("PS_DEBUG").is_ok() {
                            eprintln!("robot {r} at {factor:.3}: {e}");
                        }
                        factor *= SLOWER;
                    }
                }
            }
        }
        Ok((legs, solves))
    }

    /// Time scaling per move: each piece of a smooth flight is given the time its own
    /// limits need (`smooth::usage`: a piece with time to spare is shortened as far as its
    /// speed, acceleration and jerk allow at its present shape) and the program is solved
    /// again for those durations, which reshapes the flight; kept while it has a solution,
    /// the step halved where it has none. The uniform stretch before it only finds a first
    /// solution; the moves it slowed that did not need it get their time back here.
    /// Returns the durations, their control points and the programs solved.
    fn retime(
        &self,
        r: usize,
        mut durations: Vec<f64>,
        mut controls: Controls,
        stop: &Stop,
    ) -> (Vec<f64>, Controls, u32) {
        let mut solves = 0;
        let mut step = 1.0;
        for _ in 0..RETIMES {
            let used = smooth::usage(&controls, &durations, &self.limits);
            let next: Vec<f64> = durations
                .iter()
                .zip(&used)
                .map(|(d, u)| d * (1.0 - step * (1.0 - u.clamp(SHORTEST_SCALE, 1.0))))
                .collect();
            let (before, after) = (durations.iter().sum::<f64>(), next.iter().sum::<f64>());
            if after > before * (1.0 - RETIME_GAIN) {
                break; // nothing worth another program
            }
            solves += 1;
            match self.smooth(r, &next, stop) {
                Ok(c) => {
                    durations = next;
                    controls = c;
                }
                Err(Error::LimitReached(_)) => break,
                Err(_) => step *= 0.5,
            }
        }
        (durations, controls, solves)
    }

    /// Robot `r` flying legs: it rests where it rests and wherever its route turns.
    fn legs(&self, r: usize) -> Smoothed {
        let route = &self.routes[r];
        let m = route.moves();
        let rest: Vec<bool> = (0..=m)
            .map(|k| {
                self.rest[r][k] || k == 0 || k == m || {
                    let d =
                        |i: usize| -> [i64; 3] { std::array::from_fn(|x| route.cells[i + 1][x] - route.cells[i][x]) };
                    d(k - 1) != d(k)
                }
            })
            .collect();
        let mut durations = Vec::with_capacity(m);
        let mut legs = Vec::new();
        let mut first = 0;
        for k in 1..=m {
            if !rest[k] {
                continue;
            }
            let along: Vec<f64> = std::iter::once(0.0)
                .chain(self.lengths[r][first..k].iter().scan(0.0, |sum, l| {
                    *sum += l;
                    Some(*sum)
                }))
                .collect();
            let profile = legs::Profile::new(along[along.len() - 1], &self.limits);
            let times: Vec<f64> = along.iter().map(|&d| profile.time_at(d)).collect();
            durations.extend(times.windows(2).map(|w| w[1] - w[0]));
            legs.push((first, k, profile));
            first = k;
        }
        Smoothed { rest, factor: self.slower[r], durations, controls: None, legs }
    }

    fn smooth(&self, r: usize, durations: &[f64], stop: &Stop) -> Result<Controls> {
        let route = &self.routes[r];
        let boxes: Vec<Aabb> = (0..route.moves()).map(|k| self.regions[r][2 * k + 1]).collect();
        let input = smooth::SmoothInput {
            points: &self.points[r],
            durations,
            boxes: &boxes,
            rest: &self.rest[r],
            limits: &self.limits,
        };
        let mut points = smooth::smooth(&input, stop)?;
        // Pieces meet exactly and lie inside their boxes exactly (the solver holds its
        // constraints to its tolerance only): clamp, joints into both boxes.
        for (p, b) in points.iter_mut().zip(&boxes) {
            for a in 0..3 {
                for v in p[a].iter_mut() {
                    *v = v.clamp(b.lo[a], b.hi[a]);
                }
            }
        }
        for k in 1..points.len() {
            for a in 0..3 {
                let (lo, hi) = (boxes[k - 1].lo[a].max(boxes[k].lo[a]), boxes[k - 1].hi[a].min(boxes[k].hi[a]));
                let joint = (0.5 * (points[k - 1][a][COEFFS - 1] + points[k][a][0])).clamp(lo, hi.max(lo));
                points[k - 1][a][COEFFS - 1] = joint;
                points[k][a][0] = joint;
            }
        }
        let inside = points.iter().zip(&boxes).all(|(p, b)| b.holds(p, 1e-9));
        let pieces: Vec<Trajectory> = vec![Trajectory { start: 0.0, pieces: to_pieces(&points, durations) }];
        let bounds = derivative_bounds(&pieces)?;
        let within = bounds.max[0].0 <= self.limits.v_max * (1.0 + 1e-6)
            && bounds.max[1].0 <= self.limits.a_max * (1.0 + 1e-6)
            && bounds.max[2].0 <= self.limits.j_max * (1.0 + 1e-6);
        if inside && within {
            Ok(points)
        } else {
            Err(Error::NoSolution(format!(
                "robot {r}: the smooth flight left its corridor or limits by more than the tolerance"
            )))
        }
    }
}

fn to_pieces(points: &[[[f64; COEFFS]; 3]], durations: &[f64]) -> Vec<Piece> {
    points
        .iter()
        .zip(durations)
        .map(|(p, &d)| Piece { duration: d, coeffs: std::array::from_fn(|a| bernstein_to_monomial(&p[a], d)) })
        .collect()
}

#[allow(clippy::too_many_arguments)]
fn finish(
    request: &Request,
    routes: &[Route],
    ordering: &route::Ordering,
    state: &State,
    timing: &timing::Timing,
    smoothed: &[Smoothed],
    required: f64,
    plan_cl: f64,
    mut stats: Stats,
    stop: &Stop,
) -> Result<Flight> {
    let mut robots = Vec::with_capacity(routes.len());
    for (r, route) in routes.iter().enumerate() {
        let mut pieces: Vec<Piece> = Vec::new();
        let mut nodes = Vec::new();
        for n in 0..route.nodes() {
            let (start, end) = (timing.start((r, n)), timing.end((r, n)));
            let kind = route.kind(n);
            nodes.push(TimedNode { kind, start, end, region: ordering.regions[r][n] });
            match kind {
                // Only resting visits last (a stretch is rigid): the robot rests at the centre.
                NodeKind::Hold(k) if end.is_finite() && end > start => {
                    pieces.push(Piece::hold(state.points[r][k], end - start));
                }
                NodeKind::Hold(_) => {}
                NodeKind::Move(k) => match &smoothed[r].controls {
                    Some(p) => pieces.push(to_pieces(&[p[k]], &[end - start]).remove(0)),
                    None => {
                        // A leg's pieces, at its first move (the leg is one rigid stretch).
                        if let Some((a, b, profile)) = smoothed[r].legs.iter().find(|l| l.0 == k) {
                            pieces.extend(profile.pieces(state.points[r][*a], state.points[r][*b]));
                        }
                    }
                },
            }
        }
        if pieces.is_empty() {
            pieces.push(Piece::hold(state.points[r][0], 0.0));
        }
        let smooth = smoothed[r].controls.is_some() && route.moves() > 0;
        robots.push(RobotFlight { trajectory: Trajectory { start: 0.0, pieces }, nodes, smoothed: smooth });
    }
    stats.smoothed = robots.iter().filter(|r| r.smoothed).count();
    stats.fallback = robots.iter().filter(|r| !r.smoothed && r.nodes.len() > 1).count();
    let trajectories: Vec<Trajectory> = robots.iter().map(|r| r.trajectory.clone()).collect();
    let cl = clearance(&trajectories, request.radii, 1e-4, 2.0, stop)?;
    if cl.lower < required - 1e-6 {
        return Err(Error::NoSolution(format!(
            "internal: the refined flight brings robots {} and {} to {:.4} envelope units at {:.3} s, below the {:.4} required",
            cl.pair.0, cl.pair.1, cl.lower, cl.time, required
        )));
    }
    let bounds = derivative_bounds(&trajectories)?;
    Ok(Flight {
        robots,
        order: ordering.edges.clone(),
        clearance: cl,
        required,
        plan_clearance: plan_cl,
        bounds,
        stats,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two drones swapping corners of an empty 5 × 5 room, turning on the way; robot 1
    /// waits two steps at its start (the plan's passing order).
    fn swap(grid: &Grid, tight_trains: bool) -> Request<'_> {
        let a: Vec<[i64; 3]> =
            vec![[0, 0, 0], [1, 0, 0], [2, 0, 0], [2, 1, 0], [2, 2, 0], [3, 2, 0], [4, 2, 0], [4, 2, 0]];
        let b: Vec<[i64; 3]> =
            vec![[2, 4, 0], [2, 4, 0], [2, 4, 0], [2, 3, 0], [1, 3, 0], [1, 2, 0], [0, 2, 0], [0, 1, 0]];
        Request {
            grid,
            cell: [0.5, 0.5, 0.5],
            origin: [0.0, 0.0, 1.0],
            schedules: vec![a, b],
            radii: [0.2, 0.3],
            wall: 0.05,
            limits: Limits { v_max: 1.0, a_max: 2.0, j_max: 10.0 },
            max_level: 1,
            tight_trains,
        }
    }

    #[test]
    fn the_refinement_keeps_the_quicker_of_tight_and_loose_trains_and_certifies_it() {
        let grid = Grid::empty([5, 5, 1]).unwrap();
        for tight in [true, false] {
            let request = swap(&grid, tight);
            let best = refine(&request, &Stop::never()).unwrap();
            let asked = refine_as(&request, &Stop::never()).unwrap();
            let mut other = request.clone();
            other.tight_trains = !tight;
            let other = refine_as(&other, &Stop::never()).unwrap();
            assert!((duration(&best) - duration(&asked).min(duration(&other))).abs() < 1e-9);
            assert!(best.clearance.lower >= best.required - 1e-6);
            for bound in [best.bounds.max[0].0, best.bounds.max[1].0 / 2.0, best.bounds.max[2].0 / 10.0] {
                assert!(bound <= 1.0 + 1e-6, "{bound}");
            }
        }
    }

    #[test]
    fn a_smooth_flight_is_quicker_than_its_legs_after_time_scaling_per_move() {
        // One drone alone on the swap's first route, corridors of whole cells: its smooth
        // flight cuts the corners and beats its legs (a rest at each of its three turns).
        let grid = Grid::empty([5, 5, 1]).unwrap();
        let mut request = swap(&grid, true);
        request.schedules.truncate(1);
        request.max_level = 3;
        let flight = refine(&request, &Stop::never()).unwrap();
        assert!(flight.robots[0].smoothed);
        let legs_time: f64 =
            [1.0f64, 0.5, 1.0].iter().map(|&l| legs::Profile::new(l, &request.limits).duration()).sum();
        assert!(duration(&flight) < legs_time, "{} vs legs {legs_time}", duration(&flight));
    }
}
