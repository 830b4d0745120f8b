//! Flight at hardware speed: smooth, certified trajectories from any valid plan
//! (docs/flight.md).
//!
//! 1. [`route`]: each robot's schedule becomes a chain of nodes — holds at cell centres and
//!    moves (in [`route::PARTS`] nodes each) inside box corridors grown into free space —
//!    and every pair of conflicting nodes of two robots is ordered as the plan orders them;
//!    once the robots are smoothed, again on the boxes their flights keep to.
//! 2. [`smooth`]: per robot, in parallel (a robot's smoothing depends only on its own
//!    route and where it rests), block by block between rests, a cone program gives
//!    degree-7 pieces inside the corridors within the speed, acceleration and jerk limits,
//!    for its solo time-optimal durations (stretched until a solution exists); a block
//!    without one flies rest to rest along its cells (its legs), always possible. A robot
//!    rests only at its start and goal at first, and between blocks of a long route.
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
use self::route::{order, plan_clearance, Frame, NodeId, NodeKind, OrderInput, Ordering, Route};
use crate::error::{invalid, Error, Result};
use crate::stop::Stop;
use crate::world::grid::Grid;

/// Per move of a robot, its Bézier control points (x, y, z × 8).
type Controls = Vec<[[f64; COEFFS]; 3]>;

/// A smoothed block: its stretch factor, move durations and control points.
type BlockFlight = (f64, Vec<f64>, Controls);

/// Smoothed blocks by their inputs (robot, block, starting factor, corridors, turn radii as
/// bits), shared by the rounds and both choices of trains of one refinement.
type BlockCache = std::sync::Mutex<rustc_hash::FxHashMap<Vec<u64>, Option<BlockFlight>>>;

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
    /// Highest corridor level (see [`route::LEVELS`]); the first tries reach at most
    /// [`FIRST_LEVEL`].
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
    /// Moves flown together (see [`route::Ring`]), each by its first part's node: they
    /// start at one instant and keep one progress along their segments, and no order is
    /// kept between them.
    pub rings: Vec<Vec<NodeId>>,
    pub clearance: Clearance,
    /// Clearance the refinement had to keep: 1, or the plan's own where that is less (less
    /// [`CLEARANCE_RESOLUTION`]).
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
/// A first smooth flight is sought up to this multiple of the legs' time (the time scaling
/// per move then takes back what its moves do not need; it is kept only where it ends up
/// quicker than the legs).
const FIRST_SOLUTION_SHARE: f64 = 1.6;
/// A block is smoothed only where its flight is at least this share quicker than its legs.
const MIN_GAIN: f64 = 0.05;
/// How much quicker than the smooth flight the solo profile is at least (its ramps take
/// no time; on a room of 50 drones the smooth blocks ended 1.6–9.5 % slower than it, most
/// 2–5 %): a block is tried only where its solo profile beats its legs by this and
/// [`MIN_GAIN`], since the programs that find a block gains less cost as much as the others.
/// At 0.02, of a room of 200's blocks within 0.91–0.93 of their legs 61 of 75 ended barely
/// quicker than their legs (kept as legs); 0.03 gave the same flights of the doughnut,
/// oval20 and rooms of 50 and 100 with 7–20 % less CPU on the rooms, 0.04 one drone of
/// oval20 fewer smoothed (18.19 s, not 17.85).
const SOLO_OPTIMISM: f64 = 0.03;
/// Share of the acceleration limit the solo speed profile uses (its ramps are
/// instantaneous: the rest is room for the jerk limit and the corridors' corners).
const ACCEL_SHARE: f64 = 0.8;

/// Robots whose first blocks are smoothed at most, and how many at once (a constant, not
/// the machine's threads: the same probes, so the same flight, on every machine), to find
/// the stretch every robot starts from (`State::probe_stretch`).
const PROBES: usize = 4;
const PROBES_AT_ONCE: usize = 2;

/// Re-timings of a smooth flight (`State::retime`), the least share of its time a move is
/// shortened to in one, and the least gain of the whole flight's time worth another one.
/// (Eight re-timings gave the same flights of the doughnut, oval20 and a room of 200, with
/// 3 % more programs.)
const RETIMES: u32 = 4;
const SHORTEST_SCALE: f64 = 0.5;
const RETIME_GAIN: f64 = 0.01;

/// A cone program smooths at most this many moves (a block between two rests); a longer
/// route rests at turns between blocks (`with_windows`). The programs of a route's blocks
/// are independent, so its cost grows with its length, not faster, and one block that
/// has no smooth flight flies its legs without the others doing so.
const BLOCK_MOVES: usize = 40;

/// One robot's flight before timing: the resting visits it was made for, its move
/// durations, and either its smooth control points (per move) or its legs.
#[derive(Debug, Clone)]
struct Smoothed {
    rest: Vec<bool>,
    /// How much its solo durations were stretched.
    factor: f64,
    durations: Vec<f64>,
    /// Per move its smooth control points; None where its block flies legs.
    controls: Vec<Option<[[f64; COEFFS]; 3]>>,
    /// (first visit, last visit, profile) of each leg of the blocks flown as legs.
    legs: Vec<(usize, usize, legs::Profile)>,
}

impl Smoothed {
    fn any_smooth(&self) -> bool {
        self.controls.iter().any(Option::is_some)
    }
}

/// `robots` with the most moves first (ties in robot order: a stable sort).
fn longest_first(routes: &[Route], mut robots: Vec<usize>) -> Vec<usize> {
    robots.sort_by_key(|&r| std::cmp::Reverse(routes[r].moves()));
    robots
}

/// The blocks of a route resting at `rest`: (first visit, last visit) between two rests.
fn blocks(rest: &[bool]) -> Vec<(usize, usize)> {
    let stops: Vec<usize> = (0..rest.len()).filter(|&k| rest[k] || k == 0 || k + 1 == rest.len()).collect();
    stops.windows(2).map(|w| (w[0], w[1])).collect()
}

/// `rest` with more rests where a block would hold more than [`BLOCK_MOVES`] moves: at the
/// last reversal, else the last turn, in the second half of the window (the flight slows
/// down there anyway), else at the window's end.
fn with_windows(route: &Route, rest: &[bool]) -> Vec<bool> {
    let m = route.moves();
    let mut out = rest.to_vec();
    let d = |i: usize| -> [i64; 3] { std::array::from_fn(|x| route.cells[i + 1][x] - route.cells[i][x]) };
    let dot = |k: usize| -> i64 { (0..3).map(|x| d(k - 1)[x] * d(k)[x]).sum() };
    let mut a = 0;
    while a < m {
        let next = (a + 1..=m).find(|&k| out[k] || k == m).unwrap_or(m);
        if next - a <= BLOCK_MOVES {
            a = next;
            continue;
        }
        let window = (a + BLOCK_MOVES / 2..=a + BLOCK_MOVES).rev();
        let k = window
            .clone()
            .find(|&k| dot(k) < 0)
            .or_else(|| window.clone().find(|&k| dot(k) == 0))
            .unwrap_or(a + BLOCK_MOVES);
        out[k] = true;
        a = k;
    }
    out
}

/// Refines `request` into a certified flight within `stop` (see the module text): every
/// robot on its legs first (milliseconds; the flight to beat, and what is left when time
/// runs out), then smoothed as asked in corridors of [`FIRST_LEVEL`] (or `max_level` where
/// lower) and — while time is left, and where that beat the legs — with the other choice
/// of `tight_trains`; small problems also in corridors of `max_level`. The quickest
/// certified flight is kept (the earlier on a tie; a smoothed attempt that fails leaves
/// the legs). Tight trains keep followers close but shrink
/// corridors, so corners are cut less; which one wins depends on the plan. Moves are split
/// into [`route::PARTS`] nodes; where rigid stretches of parts cannot be timed (two moves
/// whose parts interleave in the order, which no rest at a visit resolves) the attempt is
/// made again on whole moves, which always can (its smoothed blocks mostly cached).
pub fn refine(request: &Request, stop: &Stop) -> Result<Flight> {
    let cache = BlockCache::default();
    let started = std::time::Instant::now();
    // Every robot on its legs first, on whole moves: milliseconds, and what is left when
    // time runs out (the time a command keeps for this grows with the nodes).
    let first = Request { max_level: request.max_level.min(FIRST_LEVEL), ..request.clone() };
    let whole = refine_as(&first, stop, &cache, &[], false, 1, std::time::Duration::ZERO)?;
    let parts = route::PARTS;
    // A later attempt ends with what the legs took once more (its order, timing and
    // certificate) on its parts' nodes: that much, and half again for the load, is kept
    // from its smoothing, and it is not begun without time for as much smoothing as well.
    let keep = started.elapsed().mul_f64(1.5 * (parts + 1) as f64 / 2.0);
    let moving =
        request.schedules.iter().enumerate().any(|(r, s)| Route::of(s, r).is_ok_and(|route| route.moves() > 0));
    let no_time = stop.remaining().is_some_and(|left| left < keep.mul_f64(2.0));
    if !moving || stop.reason().is_some() || no_time {
        return Ok(noting_stop(whole, stop));
    }
    // Then the legs on parts, the flight to beat: a leg's part lies on the piece of its
    // segment it flies in its share of the move's time, so a follower may enter a move
    // while a leader's leg still flies the far end of the one before (a room of 100 drones
    // on legs plans 29.4 s against 31.4 on whole moves, and flies 40.0 s against 41.0 under
    // delays); where its rigid stretches cannot be timed, the whole moves' legs stay.
    let legs = match refine_as(&first, stop, &cache, &[], false, parts, keep) {
        Ok(on_parts) if duration(&on_parts) < duration(&whole) - 1e-9 => on_parts,
        _ => whole,
    };
    if request.max_level == 0 || stop.reason().is_some() {
        return Ok(noting_stop(legs, stop));
    }
    let waited = waits(&legs);
    let attempt = |request: &Request, waited: &[Vec<bool>], parts: usize| {
        refine_as(request, stop, &cache, waited, true, parts, keep)
    };
    let legs_time = duration(&legs);
    let mut best = legs;
    let other = Request { tight_trains: !request.tight_trains, ..first.clone() };
    // In the widest corridors asked, trains are loose: tight ones shrink the corridors
    // whose growth alone makes moves of one step conflict, mostly back to the first
    // level's (on four plans of the doughnut and oval20's, the widest tight trains never
    // flew quickest).
    let wide = Request { max_level: request.max_level, tight_trains: false, ..first.clone() };
    // The other choice of trains, then — for small problems — the widest corridors
    // where wider, and each without the rests where the legs waited
    // (`State::with_waits`): where others' smooth flights clear the way sooner than
    // their legs did, flying through is quicker (the doughnut's hole). The widest come
    // before the first level's without rests: on the doughnut's and oval20's plans they
    // won more often, and the budget of programs may not reach the last tries.
    let mut tries = vec![(&first, &waited[..], 0), (&other, &waited[..], SECOND_TRY_SOLVES)];
    if wide.max_level > first.max_level {
        tries.extend([(&wide, &waited[..], LATER_TRY_SOLVES), (&wide, &[][..], LATER_TRY_SOLVES)]);
    }
    tries.extend([(&first, &[][..], LATER_TRY_SOLVES), (&other, &[][..], LATER_TRY_SOLVES)]);
    let (mut solves, mut promising) = (0, true);
    let mut took = std::time::Duration::ZERO;
    for (request, waited, budget) in tries {
        // Stopped by the deadline, more programs solved than another try is worth (a bound
        // on the work, the same on every machine), or — beyond a small problem's work — a
        // try before that smoothed nothing (narrow corridors) or was no quicker than the
        // legs (rigid smooth blocks that others wait for: on the generated rooms another
        // try never fared better).
        let small = solves <= LATER_TRY_SOLVES;
        // Nor without as much time left as the try before took: its orders and timing
        // alone, which run to the end, could take what is left (a room of 200 drones
        // overran a 12 s limit by 3 s that way), and it would gain little in less.
        let late = stop.remaining().is_some_and(|left| left < took);
        if solves > budget || stop.reason().is_some() || late || !(small || promising) {
            break;
        }
        let begun = std::time::Instant::now();
        let flight = match attempt(request, waited, parts) {
            Err(Error::NoSolution(_)) if parts > 1 => attempt(request, waited, 1),
            other => other,
        };
        took = begun.elapsed();
        let Ok(flight) = flight else { break };
        solves += flight.stats.smoothing_solves;
        promising = flight.stats.smoothed > 0 && duration(&flight) < legs_time - 1e-9;
        let cut = flight.stats.stopped.is_some();
        if duration(&flight) < duration(&best) - 1e-9 {
            best = flight;
        }
        if cut {
            break;
        }
    }
    Ok(noting_stop(best, stop))
}

/// `flight` with why the refinement stopped early, where `stop` says it did (a Ctrl-C after
/// the legs: the flight so far, said to be cut short).
fn noting_stop(mut flight: Flight, stop: &Stop) -> Flight {
    flight.stats.stopped = flight.stats.stopped.or(stop.reason().map(|r| r.name()));
    flight
}

/// Corridor level of the first tries (half a cell, see [`route::corridor`]): wider ones
/// (`Request::max_level`) fly small problems quicker — oval20's six drones 17.91 s
/// against 22.79 s at level 4 — but cost a room of 50 drones 60 % more time for 3 %, so
/// they come last, within the small problems' budget of programs.
pub const FIRST_LEVEL: u8 = 2;

/// Cone programs the attempts before may have solved for the second (each later) to be made:
/// beyond, another would double a long refinement (the room of 200 drones: about 2000
/// programs, 50 s at load 3, each) for a few per cent.
const SECOND_TRY_SOLVES: u32 = 1000;
const LATER_TRY_SOLVES: u32 = 150;

/// Per robot and visit, whether `flight` waits there for others (a hold that lasts, other
/// than at the start and the goal).
fn waits(flight: &Flight) -> Vec<Vec<bool>> {
    flight
        .robots
        .iter()
        .map(|robot| {
            let visits = robot.nodes.iter().filter(|n| matches!(n.kind, NodeKind::Hold(_))).count();
            let mut out = vec![false; visits];
            for node in &robot.nodes {
                if let NodeKind::Hold(k) = node.kind {
                    out[k] = k > 0 && node.end.is_finite() && node.end - node.start > WAITED;
                }
            }
            out
        })
        .collect()
}

/// Seconds a hold lasts at least to count as a wait.
const WAITED: f64 = 1e-6;

/// Seconds until the last robot is home.
fn duration(flight: &Flight) -> f64 {
    flight.robots.iter().map(|r| r.trajectory.end()).fold(0.0, f64::max)
}

/// One refinement with the request's own choices, each move split into `parts` nodes;
/// without `smooth` every robot flies its legs. `waited[r][k]`: robot r's legs wait at
/// visit k for others (empty: no such knowledge), see [`State::smooth_block`].
fn refine_as(
    request: &Request,
    stop: &Stop,
    cache: &BlockCache,
    waited: &[Vec<bool>],
    smooth: bool,
    parts: usize,
    keep: std::time::Duration,
) -> Result<Flight> {
    check(request)?;
    let routes: Vec<Route> = request
        .schedules
        .iter()
        .enumerate()
        .map(|(r, s)| Route::of(s, r).map(|route| Route { parts, ..route }))
        .collect::<Result<_>>()?;
    let frame = Frame { cell: request.cell, origin: request.origin };
    let radii = [request.radii[0], request.radii[0], request.radii[1]];
    let plan_cl = plan_clearance(&request.schedules, &frame, radii, 2.0);
    if plan_cl <= 1e-9 {
        return invalid("the plan brings two robots to the same place at the same time");
    }
    // A ring is flown as the plan flies it, so its flight may come exactly as close as the
    // plan: its own clearance, where less than 1, is kept to within what the certificate
    // resolves.
    let required = (plan_cl - CLEARANCE_RESOLUTION).min(1.0);
    // A robot that flies legs flies on the segments between cell centres: its regions are
    // those (level 0), which keeps others' orders with it as tight as the plan's. Every
    // robot is taken to be smoothed until its smoothing says otherwise.
    let mut input = OrderInput {
        routes: &routes,
        frame,
        grid: request.grid,
        wall: request.wall,
        radii,
        required,
        // Legs alone are ordered on their segments from the start.
        max_level: vec![if smooth { request.max_level } else { 0 }; routes.len()],
        tight_trains: request.tight_trains,
        stop,
    };
    let mut ordering = order(&input)?;
    let mut state = State::new(&routes, &ordering, &frame, request);
    state.take_rings(&ordering.rings);
    state.waited = waited.to_vec();
    // The certificate gets a quarter of what is left (at least `keep`); smoothing stops at the rest.
    let main = stop.keeping(stop.remaining().map_or(std::time::Duration::ZERO, |left| left.mul_f64(0.25).max(keep)));
    let key = |(r, n): NodeId| {
        let (s, e) = routes[r].plan_interval(n);
        (if e.is_infinite() { f64::INFINITY } else { s + e }, n, r)
    };
    let mut stats = Stats::default();
    if smooth {
        stats.smoothing_solves += state.probe_stretch(&main, cache)?;
    }
    let mut smoothed: Vec<Option<Smoothed>> = vec![None; routes.len()];
    let mut reorder = false;
    loop {
        stats.rounds += 1;
        // The longest routes first, so that no long one is left to one thread at the end
        // (longest processing time first); the results are taken in robot order.
        let todo = longest_first(
            &routes,
            (0..routes.len()).filter(|&r| smoothed[r].as_ref().is_none_or(|s| s.rest != state.rest[r])).collect(),
        );
        let expired = main.reason().map(|r| r.name());
        stats.stopped = stats.stopped.or(expired);
        let mut results: Vec<(usize, Result<(Smoothed, u32)>)> =
            todo.par_iter().map(|&r| (r, state.smooth_robot(r, &main, smooth && expired.is_none(), cache))).collect();
        results.sort_by_key(|&(r, _)| r);
        for (r, result) in results {
            let (done, solves) = result?;
            stats.smoothing_solves += solves;
            state.slower[r] = done.factor;
            state.rest[r].clone_from(&done.rest);
            if !done.any_smooth() && input.max_level[r] > 0 {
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
            // Should a corridor have shrunk after all, or a ring have appeared (its moves
            // rest on both sides), that robot is smoothed again.
            let mut outside = state.take_rings(&ordering.rings);
            for (r, s) in smoothed.iter_mut().enumerate() {
                let leaves = s.as_ref().is_some_and(|s| {
                    s.controls.iter().enumerate().any(|(k, p)| {
                        p.as_ref().is_some_and(|p| !state.regions[r][routes[r].move_node(k, 0)].holds(p, 1e-9))
                    })
                });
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
        // The order is made again on where the flights go, not where they may go: a node's
        // region shrinks to the box of its piece's control points (the curve lies in their
        // convex hull), or of its segment for a leg, so fewer nodes conflict than the
        // corridors would have.
        let regions = flown_regions(&state, &smoothed);
        let edges = route::ordered_edges(&input, &regions, &ordering.rings)?;
        let flown = Ordering { regions, levels: ordering.levels.clone(), edges, rings: ordering.rings.clone() };
        stats.timing_solves += 1;
        // The timing, like the ordering, stops only with the refinement (the smoothing has
        // stopped by now): without it there is no flight at all. A ring's moves start at
        // one instant.
        let timed = [flown.edges.clone(), ring_starts(&routes, &flown.rings)].concat();
        match timing::earliest(&routes, &moves, &state.rest, &timed, &key, stop)? {
            timing::Outcome::Timed(t) => {
                let smooth: Vec<Smoothed> = smoothed.into_iter().map(|s| s.expect("every robot smoothed")).collect();
                return finish(request, &routes, &flown, &state, &t, &smooth, required, plan_cl, stats, stop);
            }
            timing::Outcome::Split(visits) => {
                for (r, k) in visits {
                    state.rest[r][k] = true;
                }
            }
        }
    }
}

/// Both ways between every two moves of a ring: one starts no earlier than the other (the
/// hold before a move ends as the move starts), so the timing starts them at one instant.
fn ring_starts(routes: &[Route], rings: &[route::Ring]) -> Vec<(NodeId, NodeId)> {
    let mut out = Vec::new();
    for ring in rings {
        for &(x, kx) in &ring.moves {
            for &(y, ky) in ring.moves.iter().filter(|m| m.0 != x) {
                out.push(((x, routes[x].hold_node(kx)), (y, routes[y].move_node(ky, 0))));
            }
        }
    }
    out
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
    /// Per robot and visit, whether its legs wait there for others (empty: unknown).
    waited: Vec<Vec<bool>>,
    /// (robot, move) of every ring move, with the length of its ring's longest move: it
    /// is flown as that one's leg, scaled onto its own segment (one progress for all).
    together: rustc_hash::FxHashMap<(usize, usize), f64>,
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
                        let (b0, b1) = (
                            &ordering.regions[r][route.move_node(k - 1, 0)],
                            &ordering.regions[r][route.move_node(k, 0)],
                        );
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
            waited: vec![],
            limits: request.limits,
            together: rustc_hash::FxHashMap::default(),
        }
    }

    /// The moves of `rings` flown together: each rests before and after its ring move and
    /// flies it as the leg of its ring's longest move, scaled onto its own segment — one
    /// progress along their segments for all, as the plan's synchronized steps have them,
    /// whose clearance the plan's own is. Returns whether anything changed.
    fn take_rings(&mut self, rings: &[route::Ring]) -> bool {
        let mut changed = false;
        for ring in rings {
            let longest = ring.moves.iter().map(|&(r, k)| self.lengths[r][k]).fold(0.0, f64::max);
            for &(r, k) in &ring.moves {
                changed |= self.together.insert((r, k), longest) != Some(longest);
                for visit in [k, k + 1] {
                    changed |= !self.rest[r][visit];
                    self.rest[r][visit] = true;
                }
            }
        }
        changed
    }

    /// Robot `r`'s flight for its resting visits, block by block (a block: the moves
    /// between two resting visits; a route longer than [`BLOCK_MOVES`] rests at turns
    /// chosen by [`with_windows`] so that every block fits): while `smooth`, each block's
    /// cone program at its solo durations stretched until it has a solution, where that is
    /// quicker than the block's legs; otherwise the block's legs (straight runs between
    /// turns and rests, each flown rest to rest in the least time). A leg lies on its
    /// segments, inside every corridor, so blocks of either kind mix in one flight.
    /// Returns the flight and the cone programs solved.
    fn smooth_robot(&self, r: usize, stop: &Stop, smooth: bool, cache: &BlockCache) -> Result<(Smoothed, u32)> {
        let route = &self.routes[r];
        let m = route.moves();
        let mut rest = if smooth { self.smoothing_rests(r) } else { self.rest[r].clone() };
        let mut flight = Smoothed {
            rest: vec![],
            factor: self.slower[r],
            durations: vec![0.0; m],
            controls: vec![None; m],
            legs: vec![],
        };
        let mut solves = 0;
        let mut factor = f64::INFINITY;
        // Each block's first solution is sought from the stretch the block before needed
        // (a robot's blocks are alike: the same corridors and limits), the first from the
        // robot's own.
        let mut start = self.slower[r];
        for (a, b) in blocks(&rest) {
            let done =
                if smooth { self.cached_block(r, (a, b), &rest, start, stop, &mut solves, cache)? } else { None };
            match done {
                Some((f, durations, controls)) => {
                    factor = factor.min(f);
                    start = f;
                    flight.durations[a..b].copy_from_slice(&durations);
                    for (k, c) in controls.into_iter().enumerate() {
                        flight.controls[a + k] = Some(c);
                    }
                }
                None => {
                    let (turns, durations, legs) = self.legs(r, (a, b), &rest);
                    for k in turns {
                        rest[k] = true;
                    }
                    flight.durations[a..b].copy_from_slice(&durations);
                    flight.legs.extend(legs);
                }
            }
        }
        if factor.is_finite() {
            flight.factor = factor;
        }
        flight.rest = rest;
        Ok((flight, solves))
    }

    /// Every robot's first stretch of its solo durations taken from one robot's first
    /// block, smoothed before the others: a fleet's robots share their limits and cells, so
    /// the stretch one block needs for a first solution is about what every other's needs
    /// (on a room of 50 drones every first solution came at 1.15² or more, so starting each
    /// robot at 1 cost two infeasible programs apiece, a third of all the programs solved).
    /// The probes are the robots with the most moves, [`PROBES_AT_ONCE`] at a time (the
    /// others wait for them); the first of them whose first block gets a smooth flight
    /// gives its stretch, up to [`PROBES`] that solved programs. The probes' own stretches
    /// are left, so that their smoothing finds their blocks in `cache`. Returns the
    /// programs solved.
    fn probe_stretch(&mut self, stop: &Stop, cache: &BlockCache) -> Result<u32> {
        let (mut solves, mut probed) = (0, 0);
        for probes in longest_first(self.routes, (0..self.routes.len()).collect()).chunks(PROBES_AT_ONCE) {
            if probed >= PROBES || stop.reason().is_some() {
                break;
            }
            let results: Vec<Result<(Option<BlockFlight>, u32)>> = probes
                .par_iter()
                .map(|&r| {
                    let rest = self.smoothing_rests(r);
                    let Some(&first) = blocks(&rest).first() else { return Ok((None, 0)) };
                    let mut solved = 0;
                    let done = self.cached_block(r, first, &rest, self.slower[r], stop, &mut solved, cache)?;
                    Ok((done, solved))
                })
                .collect();
            let mut found = None;
            for result in results {
                let (done, solved) = result?;
                solves += solved;
                probed += usize::from(solved > 0);
                found = found.or(done.map(|(factor, _, _)| factor));
            }
            if let Some(factor) = found {
                for (other, slower) in self.slower.iter_mut().enumerate() {
                    if !probes.contains(&other) {
                        *slower = factor;
                    }
                }
                break;
            }
        }
        Ok(solves)
    }

    /// Where robot `r`'s smoothing rests: at its resting visits, where its legs waited, and
    /// where its route is windowed into blocks that fit. The probe and the robot's own
    /// smoothing make their blocks from this alike, so that the probe's are found cached.
    fn smoothing_rests(&self, r: usize) -> Vec<bool> {
        with_windows(&self.routes[r], &self.with_waits(r))
    }

    /// Robot `r`'s resting visits, and a rest wherever its legs waited for others: a smooth
    /// block is rigid, so one through such a visit would pass it no earlier than the legs
    /// left it (the same order holds it back) and start that much later; resting there, the
    /// moves before and after it are smoothed apart and the robot waits where its legs did.
    fn with_waits(&self, r: usize) -> Vec<bool> {
        let waited = self.waited.get(r).map_or(&[][..], Vec::as_slice);
        self.rest[r].iter().enumerate().map(|(k, &rest)| rest || waited.get(k) == Some(&true)).collect()
    }

    /// [`State::smooth_block`], or what it gave before for the same inputs (another round, or
    /// the other choice of trains, often leaves a block's corridors as they were).
    #[allow(clippy::too_many_arguments)]
    fn cached_block(
        &self,
        r: usize,
        (a, b): (usize, usize),
        rest: &[bool],
        start: f64,
        stop: &Stop,
        solves: &mut u32,
        cache: &BlockCache,
    ) -> Result<Option<BlockFlight>> {
        let boxes = (a..b).flat_map(|k| {
            let region = self.regions[r][self.routes[r].move_node(k, 0)];
            region.lo.into_iter().chain(region.hi)
        });
        let key: Vec<u64> = [r as f64, a as f64, b as f64, start]
            .into_iter()
            .chain(boxes)
            .chain(self.radius[r][a..=b].iter().copied())
            .map(f64::to_bits)
            .collect();
        if let Some(done) = cache.lock().expect("no panics while locked").get(&key) {
            return Ok(done.clone());
        }
        let before = *solves;
        let done = self.smooth_block(r, (a, b), rest, start, stop, solves)?;
        // A block cut short by the deadline is not kept: it might have had a flight.
        if stop.reason().is_none() || *solves == before {
            cache.lock().expect("no panics while locked").insert(key, done.clone());
        }
        Ok(done)
    }

    /// Block `(a, b)` of robot `r` (visits a to b, resting at both) smoothed: (stretch
    /// factor, durations, control points per move), or None where its legs are quicker
    /// than any smooth flight found.
    fn smooth_block(
        &self,
        r: usize,
        (a, b): (usize, usize),
        rest: &[bool],
        start: f64,
        stop: &Stop,
        solves: &mut u32,
    ) -> Result<Option<BlockFlight>> {
        let route = &self.routes[r];
        let (turns, leg_durations, _) = self.legs(r, (a, b), rest);
        if turns.is_empty() {
            // One straight leg, rest to rest: flown in the least time already (any flight's
            // component along the segment is such a motion, within the same limits).
            return Ok(None);
        }
        let quickest: f64 = leg_durations.iter().sum();
        let solo = |factor: f64| -> Vec<f64> {
            let all = timing::solo_durations(
                route,
                &self.lengths[r],
                &self.radius[r],
                rest,
                &self.limits,
                ACCEL_SHARE,
                factor,
            );
            all[a..b].to_vec()
        };
        // Worth no program where even the solo profile, which is optimistic, gains little.
        if solo(1.0).iter().sum::<f64>() > (1.0 - MIN_GAIN - SOLO_OPTIMISM) * quickest {
            return Ok(None);
        }
        let mut factor = start;
        for _ in 0..TRIES {
            if stop.reason().is_some() {
                break; // each program would set up only to find no time left
            }
            let durations = solo(factor);
            if durations.iter().sum::<f64>() >= FIRST_SOLUTION_SHARE * quickest {
                break; // too slow to be cut below the legs by the time scaling per move
            }
            *solves += 1;
            match self.smooth(r, (a, b), &durations, stop) {
                Ok(controls) => {
                    let (durations, controls, more) = self.retime(r, (a, b), durations, controls, stop);
                    *solves += more;
                    if durations.iter().sum::<f64>() > (1.0 - MIN_GAIN) * quickest {
                        // Barely quicker than its legs: the legs may wait at every turn,
                        // a smooth block only before it starts, so the legs are kept.
                        return Ok(None);
                    }
                    return Ok(Some((factor, durations, controls)));
                }
                Err(Error::InvalidInput(m)) => return Err(Error::InvalidInput(m)),
                Err(Error::LimitReached(_)) => break,
                Err(Error::NoSolution(_)) => {
                    factor *= SLOWER;
                }
            }
        }
        Ok(None)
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
        block: (usize, usize),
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
            if after > before * (1.0 - RETIME_GAIN) || stop.reason().is_some() {
                break; // nothing worth another program, or no time for one
            }
            solves += 1;
            match self.smooth(r, block, &next, stop) {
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

    /// Block `(a, b)` of robot `r` flown as legs: it rests where `rest` says and wherever
    /// its route turns. Returns the visits where it turns (new rests), the move
    /// durations of the block and its legs (first visit, last visit, profile).
    #[allow(clippy::type_complexity)]
    fn legs(
        &self,
        r: usize,
        (a, b): (usize, usize),
        rest: &[bool],
    ) -> (Vec<usize>, Vec<f64>, Vec<(usize, usize, legs::Profile)>) {
        let route = &self.routes[r];
        let d = |i: usize| -> [i64; 3] { std::array::from_fn(|x| route.cells[i + 1][x] - route.cells[i][x]) };
        let turns: Vec<usize> = (a + 1..b).filter(|&k| !rest[k] && d(k - 1) != d(k)).collect();
        let stops = |k: usize| k == b || rest[k] || turns.binary_search(&k).is_ok();
        let mut durations = Vec::with_capacity(b - a);
        let mut legs = Vec::new();
        let mut first = a;
        for k in a + 1..=b {
            if !stops(k) {
                continue;
            }
            let along: Vec<f64> = std::iter::once(0.0)
                .chain(self.lengths[r][first..k].iter().scan(0.0, |sum, l| {
                    *sum += l;
                    Some(*sum)
                }))
                .collect();
            // A ring move (a leg of its own: it rests on both sides) flies its ring's
            // longest move's profile, its progress the same share of its own segment.
            let (profile, times) = match self.together.get(&(r, first)) {
                Some(&longest) => {
                    let profile = legs::Profile::new(longest, &self.limits);
                    let times = vec![0.0, profile.duration()];
                    (profile, times)
                }
                None => {
                    let profile = legs::Profile::new(along[along.len() - 1], &self.limits);
                    let times: Vec<f64> = along.iter().map(|&d| profile.time_at(d)).collect();
                    (profile, times)
                }
            };
            durations.extend(times.windows(2).map(|w| w[1] - w[0]));
            legs.push((first, k, profile));
            first = k;
        }
        (turns, durations, legs)
    }

    /// The smooth block's control points: its program solved loosely first, and again in
    /// full where that result leaves its corridor or limits (see [`smooth::Refinement`]).
    fn smooth(&self, r: usize, block: (usize, usize), durations: &[f64], stop: &Stop) -> Result<Controls> {
        let (mut controls, used) = self.smooth_with(r, block, durations, stop, smooth::Refinement::Loose)?;
        if controls.is_none() && used == smooth::Refinement::Loose {
            controls = self.smooth_with(r, block, durations, stop, smooth::Refinement::Full)?.0;
        }
        controls.ok_or_else(|| {
            Error::NoSolution(format!(
                "robot {r}: the smooth flight left its corridor or limits by more than the tolerance"
            ))
        })
    }

    /// The control points of the program solved with `refinement` at first (None where
    /// they leave their corridor or limits by more than the tolerance), and the
    /// refinement that solved it.
    fn smooth_with(
        &self,
        r: usize,
        (a, b): (usize, usize),
        durations: &[f64],
        stop: &Stop,
        refinement: smooth::Refinement,
    ) -> Result<(Option<Controls>, smooth::Refinement)> {
        let boxes: Vec<Aabb> = (a..b).map(|k| self.regions[r][self.routes[r].move_node(k, 0)]).collect();
        let rest: Vec<bool> = (a..=b).map(|k| k == a || k == b).collect();
        let input = smooth::SmoothInput {
            points: &self.points[r][a..=b],
            durations,
            boxes: &boxes,
            rest: &rest,
            limits: &self.limits,
        };
        let (mut points, used) = smooth::smooth(&input, stop, refinement)?;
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
        Ok(((inside && within).then_some(points), used))
    }
}

const ROUNDING: f64 = 1e-9;

/// Envelope units to which the certificate resolves the least clearance (its branch and
/// bound stops within them): a flight must keep 1, or the plan's own clearance less this
/// where that is below 1.
pub const CLEARANCE_RESOLUTION: f64 = 1e-4;

/// Halvings of a piece before its control points' box is said to touch a wall, and the
/// share of the wall clearance the check forgives (pieces are clamped into their corridors
/// exactly, so a flight may lie on a corridor's face).
const WALL_DEPTH: u32 = 12;
const WALL_ROUNDING: f64 = 1e-6;

/// Per robot, per node, the box its flight stays in: a hold's point, a smooth move's
/// control points' box, a leg's segment.
fn flown_regions(state: &State, smoothed: &[Option<Smoothed>]) -> Vec<Vec<Aabb>> {
    state
        .routes
        .iter()
        .enumerate()
        .map(|(r, route)| {
            let p = &state.points[r];
            (0..route.nodes())
                .map(|n| match route.kind(n) {
                    NodeKind::Hold(k) => route::point(p[k]),
                    NodeKind::Move(k) => match smoothed[r].as_ref().and_then(|s| s.controls[k].as_ref()) {
                        Some(c) => {
                            // The part's own control points (de Casteljau), their box.
                            let j = route.part(n) as f64;
                            let part: [[f64; COEFFS]; 3] = std::array::from_fn(|a| {
                                restrict_bernstein(&c[a], j / route.parts as f64, (j + 1.0) / route.parts as f64)
                            });
                            // Grown by 1e-9 m, far above what the conversions round.
                            Aabb {
                                lo: std::array::from_fn(|a| {
                                    part[a].iter().copied().fold(f64::INFINITY, f64::min) - ROUNDING
                                }),
                                hi: std::array::from_fn(|a| {
                                    part[a].iter().copied().fold(f64::NEG_INFINITY, f64::max) + ROUNDING
                                }),
                            }
                        }
                        // A leg's part: the piece of its segment the leg's profile covers
                        // in the part's share of the move's time (the whole segment, were
                        // the move in no leg).
                        None => {
                            let (from, to) = smoothed[r]
                                .as_ref()
                                .and_then(|s| leg_part(s, p, k, route.part(n), route.parts))
                                .unwrap_or((p[k], p[k + 1]));
                            Aabb {
                                lo: std::array::from_fn(|a| from[a].min(to[a]) - ROUNDING),
                                hi: std::array::from_fn(|a| from[a].max(to[a]) + ROUNDING),
                            }
                        }
                    },
                })
                .collect()
        })
        .collect()
}

/// Where part `j` of `parts` of move `k` begins and ends, flown as its leg (`points`: the
/// robot's cell centres): the leg's profile at the part's share of the move's time,
/// scaled onto its segment as its pieces are. None where move k flies no leg.
fn leg_part(flight: &Smoothed, points: &[[f64; 3]], k: usize, j: usize, parts: usize) -> Option<([f64; 3], [f64; 3])> {
    let &(a, b, ref profile) = flight.legs.iter().find(|&&(a, b, _)| a <= k && k < b)?;
    let begun: f64 = flight.durations[a..k].iter().sum();
    let along = |share: f64| {
        let s = profile.at(begun + flight.durations[k] * share);
        let unit = if profile.length > 0.0 { s / profile.length } else { 0.0 };
        std::array::from_fn(|x| points[a][x] + (points[b][x] - points[a][x]) * unit)
    };
    Some((along(j as f64 / parts as f64), along((j + 1) as f64 / parts as f64)))
}

/// Control points of the part [u0, u1] of a Bézier curve on [0, 1].
fn restrict_bernstein(b: &[f64; COEFFS], u0: f64, u1: f64) -> [f64; COEFFS] {
    use self::bezier::{monomial_to_bernstein, restrict_monomial};
    monomial_to_bernstein(&restrict_monomial(&bernstein_to_monomial(b, 1.0), u0, u1), 1.0)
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
                // A move's pieces at its first part (its parts are shares of the same pieces).
                NodeKind::Move(_) if route.part(n) > 0 => {}
                NodeKind::Move(k) => match &smoothed[r].controls[k] {
                    Some(p) => {
                        let arrival = timing.start((r, route.hold_node(k + 1)));
                        pieces.push(to_pieces(&[*p], &[arrival - start]).remove(0));
                    }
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
        let smooth = smoothed[r].any_smooth();
        robots.push(RobotFlight { trajectory: Trajectory { start: 0.0, pieces }, nodes, smoothed: smooth });
    }
    stats.smoothed = robots.iter().filter(|r| r.smoothed).count();
    stats.fallback = robots.iter().filter(|r| !r.smoothed && r.nodes.len() > 1).count();
    let trajectories: Vec<Trajectory> = robots.iter().map(|r| r.trajectory.clone()).collect();
    let cl = clearance(&trajectories, request.radii, CLEARANCE_RESOLUTION, 2.0, stop)?;
    if cl.lower < required - 1e-6 && !cl.converged {
        stop.check("certifying the flight")?;
    }
    if cl.lower < required - 1e-6 {
        return Err(Error::NoSolution(format!(
            "internal: the refined flight brings robots {} and {} to {:.4} envelope units at {:.3} s, below the {:.4} required",
            cl.pair.0, cl.pair.1, cl.lower, cl.time, required
        )));
    }
    // Free space, certified like the rest: the corridors keep `wall` from blocked cells by
    // construction, and this says so independently of how they were grown.
    let blocked = |c: [i64; 3]| request.grid.blocked_at(c);
    let kept = request.wall * (1.0 - WALL_ROUNDING);
    if let Some((r, _, t)) =
        certify::obstacle_contact(&trajectories, &blocked, request.cell, request.origin, kept, WALL_DEPTH)?
    {
        return Err(Error::NoSolution(format!(
            "internal: the refined flight of robot {r} may come within {kept:.4} m of a blocked cell at {t:.3} s"
        )));
    }
    let bounds = derivative_bounds(&trajectories)?;
    let rings = ordering
        .rings
        .iter()
        .map(|ring| ring.moves.iter().map(|&(r, k)| (r, routes[r].move_node(k, 0))).collect())
        .collect();
    Ok(Flight {
        robots,
        order: ordering.edges.clone(),
        rings,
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
        Request { tight_trains, ..request_of(grid, vec![a, b], 1) }
    }

    /// A request on 0.5 m cells of drones of 0.2 x 0.3 m within the Crazyflie's limits.
    fn request_of(grid: &Grid, schedules: Vec<Vec<[i64; 3]>>, max_level: u8) -> Request<'_> {
        Request {
            grid,
            cell: [0.5, 0.5, 0.5],
            origin: [0.0, 0.0, 1.0],
            schedules,
            radii: [0.2, 0.3],
            wall: 0.05,
            limits: Limits { v_max: 1.0, a_max: 2.0, j_max: 10.0 },
            max_level,
            tight_trains: true,
        }
    }

    /// When the move whose first node is `(r, n)` starts and ends (its parts are nodes up
    /// to the next hold).
    fn move_span(flight: &Flight, (r, n): NodeId) -> (f64, f64) {
        let nodes = &flight.robots[r].nodes;
        let hold = (n..nodes.len()).find(|&k| matches!(nodes[k].kind, NodeKind::Hold(_))).expect("a hold after");
        (nodes[n].start, nodes[hold].start)
    }

    /// Asserts that at 21 instants of `(start, end)` every robot of the ring round `corners`
    /// (robot r from corner r to the next) has flown the same share of its move.
    fn assert_one_progress(flight: &Flight, frame: &Frame, corners: &[[i64; 3]; 4], (start, end): (f64, f64)) {
        let share = |r: usize, t: f64| {
            let (a, b) = (frame.centre(corners[r]), frame.centre(corners[(r + 1) % 4]));
            let p = flight.robots[r].trajectory.at(t);
            let axis = (0..3).find(|&x| a[x] != b[x]).expect("a move");
            (p[axis] - a[axis]) / (b[axis] - a[axis])
        };
        for i in 0..=20 {
            let t = start + (end - start) * i as f64 / 20.0;
            let shares: Vec<f64> = (0..4).map(|r| share(r, t)).collect();
            assert!(shares.iter().all(|x| (x - shares[0]).abs() < 1e-9), "at {t}: {shares:?}");
        }
    }

    #[test]
    fn robots_rotating_round_a_square_in_one_step_fly_their_ring_together() {
        // Each moves onto the corner the next one leaves: the synchronized straight moves
        // keep 1.77 envelope units, but whichever goes first ends on another's start, so
        // no order of them fits. Robot 0 comes in from (0, 0) while the others wait: the
        // ring is flown together all the same — one start, one duration, one progress.
        let grid = Grid::empty([5, 5, 1]).unwrap();
        let corners = [[1, 1, 0], [2, 1, 0], [2, 2, 0], [1, 2, 0]];
        let mut schedules: Vec<Vec<[i64; 3]>> = (0..4)
            .map(|r| vec![corners[r], corners[r], corners[r], corners[(r + 1) % 4], corners[(r + 1) % 4]])
            .collect();
        schedules[0][0] = [0, 0, 0];
        schedules[0][1] = [0, 1, 0];
        let flight = refine(&request_of(&grid, schedules.clone(), 2), &Stop::never()).expect("flown together");
        assert_eq!(flight.rings.len(), 1, "{:?}", flight.rings);
        let ring = &flight.rings[0];
        assert_eq!(ring.iter().map(|m| m.0).collect::<Vec<_>>(), vec![0, 1, 2, 3]);
        let span = |&m: &NodeId| move_span(&flight, m);
        let (start, end) = span(&ring[0]);
        assert!(start > 1.0, "robot 0 comes in first: {start}");
        for m in ring {
            let (s, e) = span(m);
            assert!((s - start).abs() < 1e-9 && (e - end).abs() < 1e-9, "{m:?}: {s}..{e} against {start}..{end}");
        }
        // No order between the ring's moves; the clearance certified is the plan's own.
        let in_ring = |(r, n): NodeId| {
            ring.iter().any(|&(x, first)| {
                x == r
                    && n >= first
                    && flight.robots[r].nodes[first..=n].iter().all(|node| matches!(node.kind, NodeKind::Move(_)))
            })
        };
        assert!(!flight.order.iter().any(|&(a, b)| in_ring(a) && in_ring(b)), "{:?}", flight.order);
        assert!(flight.clearance.lower >= flight.required - 1e-6 && flight.required > 0.5, "{:?}", flight.clearance);
        // At any instant of the ring, every robot has flown the same share of its move.
        let frame = Frame { cell: [0.5; 3], origin: [0.0, 0.0, 1.0] };
        assert_one_progress(&flight, &frame, &corners, (start, end));
        // one robot fewer is no ring: the one whose corner is free goes first
        let schedules = (0..3).map(|r| vec![corners[r], corners[(r + 1) % 4], corners[(r + 1) % 4]]).collect();
        let three = refine(&request_of(&grid, schedules, 2), &Stop::never()).expect("ordered");
        assert!(three.rings.is_empty());
    }

    #[test]
    fn a_ring_of_moves_of_different_lengths_keeps_one_progress() {
        // Four drones round a square standing in x-z, on cells 0.5 m wide and 0.3 m high:
        // two of the ring's moves are 0.5 m, two 0.3 m. Each flies the longest one's leg
        // scaled onto its own segment, so all have flown the same share at every instant
        // (the plan's synchronized steps, whose clearance the flight keeps).
        let grid = Grid::empty([4, 1, 4]).unwrap();
        let corners = [[1, 0, 1], [2, 0, 1], [2, 0, 2], [1, 0, 2]];
        let schedules = (0..4).map(|r| vec![corners[r], corners[(r + 1) % 4], corners[(r + 1) % 4]]).collect();
        let request = Request { cell: [0.5, 0.5, 0.3], ..request_of(&grid, schedules, 2) };
        let flight = refine(&request, &Stop::never()).expect("flown together");
        assert_eq!(flight.rings.len(), 1, "{:?}", flight.rings);
        assert!(flight.clearance.lower >= flight.required - 1e-6, "{:?}", flight.clearance);
        let frame = Frame { cell: request.cell, origin: request.origin };
        let (start, end) = move_span(&flight, flight.rings[0][0]);
        assert_one_progress(&flight, &frame, &corners, (start, end));
        // the short moves take as long as the long ones: their own legs would be quicker
        let alone = legs::Profile::new(0.3, &request.limits).duration();
        assert!(end - start > alone + 0.05, "{} against {alone}", end - start);
    }

    #[test]
    fn a_refinement_past_its_deadline_says_so_and_one_within_it_flies() {
        // Even the legs (ordering, timing, certificate) stop at the deadline: a command
        // then writes its plan without a flight in time, rather than late with one.
        let grid = Grid::empty([5, 5, 1]).unwrap();
        let request = swap(&grid, true);
        match refine(&request, &Stop::after(std::time::Duration::ZERO)) {
            Err(Error::LimitReached(why)) => assert!(why.contains("time limit"), "{why}"),
            other => panic!("not stopped: {:?}", other.map(|f| f.robots.len())),
        }
        let flight = refine(&request, &Stop::after(std::time::Duration::from_secs(60))).expect("time enough");
        assert_eq!(flight.robots.len(), 2);
    }

    #[test]
    fn a_ring_only_grown_corridors_make_is_untied_by_shrinking_them() {
        // Four Crazyflies (0.23 x 0.38 m with the margin, 0.2 m cells) on two layers, each
        // turning a corner of a square, as a 500-drone room plan had them: their segments
        // keep every order clear, but half-cell corridors make each go before the next.
        let grid = Grid::empty([5, 5, 4]).unwrap();
        let moves = [([1, 1, 1], [2, 1, 1]), ([3, 3, 1], [2, 3, 1]), ([1, 3, 2], [1, 2, 2]), ([3, 1, 2], [3, 2, 2])];
        let schedules: Vec<Vec<[i64; 3]>> = moves.iter().map(|&(a, b)| vec![a, b, b]).collect();
        let request = |max_level| Request {
            cell: [0.2; 3],
            radii: [0.23, 0.38],
            wall: 0.08,
            ..request_of(&grid, schedules.clone(), max_level)
        };
        let routes: Vec<Route> = schedules.iter().enumerate().map(|(r, s)| Route::of(s, r).unwrap()).collect();
        let frame = Frame { cell: [0.2; 3], origin: [0.0, 0.0, 1.0] };
        let never = Stop::never();
        let input = |level: u8| OrderInput {
            routes: &routes,
            frame,
            grid: &grid,
            wall: 0.08,
            radii: [0.23, 0.23, 0.38],
            required: 1.0,
            max_level: vec![level; 4],
            tight_trains: false,
            stop: &never,
        };
        let grown: Vec<Vec<Aabb>> = (0..4)
            .map(|r| {
                let c = route::corridor(&routes[r], 0, 2, &frame, &grid, 0.08);
                let p = |k: usize| route::point(frame.centre(routes[r].cells[k]));
                [vec![p(0)], vec![c; route::PARTS], vec![p(1)]].concat()
            })
            .collect();
        let ring = route::ordered_edges(&input(2), &grown, &[]).expect_err("half-cell corridors rotate");
        assert!(ring.to_string().contains("robots 0, 1, 2, 3 move in a ring"), "{ring}");
        let ordering = order(&input(2)).expect("shrunk until the ring is gone");
        assert!(ordering.rings.is_empty(), "{:?}", ordering.rings);
        assert!(ordering.levels.iter().flatten().any(|&l| l < 2), "some corridor shrank: {:?}", ordering.levels);
        let flight = refine(&request(2), &Stop::never()).expect("flown");
        assert_eq!(flight.robots.len(), 4);
    }

    #[test]
    fn of_two_moves_of_one_step_only_the_one_in_the_way_shrinks() {
        // b follows a into the cell a leaves (0.25 m cells, bodies 0.2 m apart): a first
        // fits once a's half-cell box keeps clear of b's start; b's quarter-cell box already
        // keeps clear of where a ends, so it keeps its width (both shrank before).
        let grid = Grid::empty([4, 1, 1]).unwrap();
        let schedules = [vec![[1, 0, 0], [2, 0, 0]], vec![[0, 0, 0], [1, 0, 0]]];
        let routes: Vec<Route> = schedules.iter().enumerate().map(|(r, s)| Route::of(s, r).unwrap()).collect();
        let never = Stop::never();
        let input = OrderInput {
            routes: &routes,
            frame: Frame { cell: [0.25; 3], origin: [0.0; 3] },
            grid: &grid,
            wall: 0.02,
            radii: [0.2, 0.2, 0.3],
            required: 1.0,
            max_level: vec![2, 1],
            tight_trains: false,
            stop: &never,
        };
        let ordering = order(&input).expect("ordered");
        assert_eq!(ordering.levels, vec![vec![1], vec![1]]);
    }

    #[test]
    fn the_refinement_keeps_the_quickest_of_legs_tight_and_loose_trains_and_certifies_it() {
        let grid = Grid::empty([5, 5, 1]).unwrap();
        let attempt = |request: &Request, smooth: bool| {
            let cache = BlockCache::default();
            refine_as(request, &Stop::never(), &cache, &[], smooth, route::PARTS, std::time::Duration::ZERO).unwrap()
        };
        for tight in [true, false] {
            let request = swap(&grid, tight);
            let best = refine(&request, &Stop::never()).unwrap();
            let asked = attempt(&request, true);
            let mut other = request.clone();
            other.tight_trains = !tight;
            let other = attempt(&other, true);
            let legs = attempt(&request, false);
            assert!(legs.robots.iter().all(|r| !r.smoothed));
            let quickest = duration(&asked).min(duration(&other)).min(duration(&legs));
            assert!((duration(&best) - quickest).abs() < 1e-9);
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

    #[test]
    fn a_small_problem_is_flown_in_its_widest_corridors_too_and_the_quicker_flight_kept() {
        // One drone alone on the swap's first route: corridors a free cell wider let it cut
        // its corners more, and the refinement asked for them keeps that flight; asked for
        // the first level, it never leaves those corridors.
        let grid = Grid::empty([5, 5, 1]).unwrap();
        let mut request = swap(&grid, true);
        request.schedules.truncate(1);
        let route = Route::of(&request.schedules[0], 0).unwrap();
        let frame = Frame { cell: request.cell, origin: request.origin };
        let at = |level: u8| refine(&Request { max_level: level, ..request.clone() }, &Stop::never()).unwrap();
        // How far (m) a flight's move regions leave the first level's corridors.
        let beyond_first = |flight: &Flight| -> f64 {
            let mut most: f64 = 0.0;
            for node in &flight.robots[0].nodes {
                if let NodeKind::Move(k) = node.kind {
                    let c = route::corridor(&route, k, FIRST_LEVEL, &frame, &grid, request.wall);
                    for a in 0..3 {
                        most = most.max(c.lo[a] - node.region.lo[a]).max(node.region.hi[a] - c.hi[a]);
                    }
                }
            }
            most
        };
        let (first, widest) = (at(FIRST_LEVEL), at(4));
        assert!(beyond_first(&first) <= 1e-6, "{}", beyond_first(&first));
        assert!(beyond_first(&widest) > 0.01, "{}", beyond_first(&widest));
        assert!(duration(&widest) < duration(&first) - 0.05, "{} vs {}", duration(&widest), duration(&first));
        for bound in [widest.bounds.max[0].0, widest.bounds.max[1].0 / 2.0, widest.bounds.max[2].0 / 10.0] {
            assert!(bound <= 1.0 + 1e-6, "{bound}");
        }
    }

    #[test]
    fn a_straight_block_flies_its_leg_without_a_program() {
        // Rest to rest along one segment the leg is time-optimal: no cone program is solved
        // for it, even with corridors of whole cells, and the flight takes the leg's time.
        let grid = Grid::empty([8, 3, 1]).unwrap();
        let straight: Vec<[i64; 3]> = (0..6).map(|x| [x, 1, 0]).chain(std::iter::once([5, 1, 0])).collect();
        let request = request_of(&grid, vec![straight], 3);
        let flight = refine(&request, &Stop::never()).unwrap();
        assert_eq!(flight.stats.smoothing_solves, 0);
        assert!(!flight.robots[0].smoothed);
        let leg = legs::Profile::new(2.5, &request.limits).duration();
        assert!((duration(&flight) - leg).abs() < 1e-9, "{} vs {leg}", duration(&flight));
    }

    #[test]
    fn a_smoothed_robot_waits_where_its_legs_waited() {
        // b turns at (2, 3) and waits there for a, which comes round a corner from afar,
        // to cross (2, 2): its legs wait at that visit, and so does its smoothed flight (a
        // rest there, not a rigid block begun late).
        let grid = Grid::empty([5, 5, 1]).unwrap();
        let a: Vec<[i64; 3]> =
            [[0, 0, 0], [0, 1, 0]].into_iter().chain((0..5).map(|x| [x, 2, 0])).chain([[4, 2, 0]; 3]).collect();
        let b: Vec<[i64; 3]> =
            [[1, 3, 0]].into_iter().chain([[2, 3, 0]; 6]).chain((0..3).map(|y| [2, 2 - y, 0])).collect();
        let request = request_of(&grid, vec![a, b], 3);
        let cache = BlockCache::default();
        let none = std::time::Duration::ZERO;
        let legs = refine_as(&request, &Stop::never(), &cache, &[], false, route::PARTS, none).unwrap();
        let waited = waits(&legs);
        assert!(waited[1][1], "{waited:?}");
        assert!(!waited[0].iter().any(|&w| w) && !waited[1][0]);
        let flight = refine_as(&request, &Stop::never(), &cache, &waited, true, route::PARTS, none).unwrap();
        let hold = flight.robots[1].nodes.iter().find(|n| n.kind == NodeKind::Hold(1)).unwrap();
        assert!(hold.end - hold.start > WAITED, "{hold:?}");
        assert!(flight.clearance.lower >= flight.required - 1e-6);
        // A problem this small is smoothed every way: the kept flight is the quickest of
        // resting where the legs waited and flying through, for both choices of trains.
        let best = refine(&request, &Stop::never()).unwrap();
        for tight in [true, false] {
            let asked = Request { tight_trains: tight, ..request.clone() };
            for w in [&waited[..], &[][..]] {
                let f = refine_as(&asked, &Stop::never(), &cache, w, true, route::PARTS, none).unwrap();
                assert!(duration(&best) <= duration(&f) + 1e-9, "{} vs {}", duration(&best), duration(&f));
            }
        }
    }

    /// A zigzag of `moves` moves through an empty room: two cells along x, one along y.
    fn zigzag(moves: usize) -> Vec<[i64; 3]> {
        let mut cells = vec![[0i64, 0, 0]];
        for k in 0..moves {
            let mut c = *cells.last().unwrap();
            if k % 3 == 2 {
                c[1] += 1;
            } else {
                c[0] += if (k / 3) % 2 == 0 { 1 } else { -1 };
            }
            cells.push(c);
        }
        cells.push(*cells.last().unwrap());
        cells
    }

    #[test]
    fn robots_alike_start_their_smoothing_from_the_probes_stretch_and_need_no_more() {
        // Four zigzags alike, far apart (0.2 m cells: the solo profile is optimistic
        // there, so a first solution needs a stretch above 1).
        let grid = Grid::empty([12, 52, 1]).unwrap();
        let schedules: Vec<Vec<[i64; 3]>> =
            (0..4).map(|r| zigzag(24).into_iter().map(|c| [c[0], c[1] + 12 * r, c[2]]).collect()).collect();
        let request = Request { cell: [0.2; 3], radii: [0.06, 0.12], wall: 0.03, ..request_of(&grid, schedules, 2) };
        let routes: Vec<Route> = request.schedules.iter().enumerate().map(|(r, s)| Route::of(s, r).unwrap()).collect();
        let never = Stop::never();
        let input = OrderInput {
            routes: &routes,
            frame: Frame { cell: request.cell, origin: request.origin },
            grid: &grid,
            wall: request.wall,
            radii: [0.06, 0.06, 0.12],
            required: 1.0,
            max_level: vec![2; 4],
            tight_trains: true,
            stop: &never,
        };
        let ordering = order(&input).unwrap();
        let cache = BlockCache::default();
        let mut state = State::new(&routes, &ordering, &input.frame, &request);
        let probed = state.probe_stretch(&never, &cache).unwrap();
        // The probes are the first of the longest, robots 0 and 1, left at their own start.
        assert_eq!(&state.slower[..PROBES_AT_ONCE], &[1.0, 1.0]);
        let found = state.slower[2];
        assert!(found > 1.0 && state.slower[3] == found, "{:?}", state.slower);
        // Their blocks needed that stretch: programs failed before it, one per SLOWER.
        let failed = (found.ln() / SLOWER.ln()).round() as u32;
        assert!(failed >= 1 && probed > 2 * failed, "{probed} programs, stretch {found}");
        // The other robots' first blocks take their first solution at that stretch.
        for r in [2, 3] {
            let rest = state.smoothing_rests(r);
            let first = blocks(&rest)[0];
            let mut solves = 0;
            let done = state.smooth_block(r, first, &rest, state.slower[r], &never, &mut solves).unwrap();
            assert_eq!(done.map(|d| d.0), Some(found), "robot {r}");
        }
    }

    #[test]
    fn windows_split_a_long_route_into_blocks_that_fit_resting_at_turns() {
        let route = Route::of(&zigzag(100), 0).unwrap();
        let rest: Vec<bool> = (0..=100).map(|k| k == 0 || k == 100).collect();
        let windowed = with_windows(&route, &rest);
        let blocks = blocks(&windowed);
        assert_eq!(blocks.first().unwrap().0, 0);
        assert_eq!(blocks.last().unwrap().1, 100);
        for (a, b) in &blocks {
            assert!(b - a <= BLOCK_MOVES, "{a}..{b}");
        }
        for &(_, b) in &blocks[..blocks.len() - 1] {
            let d = |i: usize| -> [i64; 3] { std::array::from_fn(|x| route.cells[i + 1][x] - route.cells[i][x]) };
            assert_ne!(d(b - 1), d(b), "the rest at visit {b} is not at a turn");
        }
        // Idempotent: a route that already fits gets no more rests.
        assert_eq!(with_windows(&route, &windowed), windowed);
    }

    #[test]
    fn a_route_longer_than_a_block_is_smoothed_and_certified() {
        let grid = Grid::empty([40, 40, 1]).unwrap();
        let moves = BLOCK_MOVES + 20;
        let request = request_of(&grid, vec![zigzag(moves)], 3);
        let flight = refine(&request, &Stop::never()).unwrap();
        assert!(flight.robots[0].smoothed);
        let route = Route::of(&request.schedules[0], 0).unwrap();
        let state_points: Vec<[f64; 3]> =
            route.cells.iter().map(|&c| Frame { cell: request.cell, origin: request.origin }.centre(c)).collect();
        let lengths: Vec<f64> =
            state_points.windows(2).map(|w| (0..3).map(|a| (w[1][a] - w[0][a]).powi(2)).sum::<f64>().sqrt()).collect();
        // Its legs: a rest at every turn, runs of 1 m and 0.5 m.
        let legs_time: f64 = {
            let (mut total, mut run, mut k) = (0.0, 0.0, 0);
            while k < moves {
                run += lengths[k];
                let turns = k + 1 == moves || (k % 3 == 1) || (k % 3 == 2);
                if turns {
                    total += legs::Profile::new(run, &request.limits).duration();
                    run = 0.0;
                }
                k += 1;
            }
            total
        };
        assert!(duration(&flight) < legs_time, "{} vs legs {legs_time}", duration(&flight));
        for bound in [flight.bounds.max[0].0, flight.bounds.max[1].0 / 2.0, flight.bounds.max[2].0 / 10.0] {
            assert!(bound <= 1.0 + 1e-6, "{bound}");
        }
    }

    #[test]
    fn every_robot_stays_in_the_flown_region_of_the_node_it_is_in() {
        // The order is made on these regions: the flight must lie in them (sampled densely,
        // the boxes held to 1e-9 m), for smooth moves and legs alike. A visit flown through
        // lasts no time: its instant lies in both moves' regions, which cover it.
        let grid = Grid::empty([5, 5, 1]).unwrap();
        for level in [0, 1, 3] {
            let mut request = swap(&grid, true);
            request.max_level = level;
            let flight = refine(&request, &Stop::never()).unwrap();
            for robot in &flight.robots {
                for node in robot.nodes.iter().filter(|n| n.end.is_finite() && n.end > n.start) {
                    for i in 0..=50 {
                        let t = node.start + (node.end - node.start) * i as f64 / 50.0;
                        let p = robot.trajectory.at(t);
                        let inside =
                            (0..3).all(|a| node.region.lo[a] - 1e-9 <= p[a] && p[a] <= node.region.hi[a] + 1e-9);
                        assert!(inside, "level {level}: {p:?} at {t} outside {:?}", node.region);
                    }
                }
            }
        }
    }

    /// Two robots in a train along a staircase (`ups`: per step up or right), `gap` moves
    /// apart: the follower flies the cells the leader has just left.
    fn train(ups: &[bool], gap: usize) -> Vec<Vec<[i64; 3]>> {
        let mut walk = vec![[0i64, 0, 0]];
        for &up in ups {
            let mut c = *walk.last().unwrap();
            c[usize::from(up)] += 1;
            walk.push(c);
        }
        let n = walk.len() - 1;
        let leader = (0..=n - gap).map(|t| walk[t + gap]).collect();
        let follower = (0..=n - gap).map(|t| walk[t]).collect();
        vec![leader, follower]
    }

    /// Per robot, when it arrives at each visit (its holds' starts).
    fn arrivals(flight: &Flight) -> Vec<Vec<f64>> {
        let holds =
            |r: &RobotFlight| r.nodes.iter().filter(|n| matches!(n.kind, NodeKind::Hold(_))).map(|n| n.start).collect();
        flight.robots.iter().map(holds).collect()
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(16))]
        #[test]
        fn legs_arrive_no_later_on_parts_than_on_whole_moves(
            ups in proptest::collection::vec(proptest::bool::ANY, 4..30),
            gap in 1usize..3,
            crossing in proptest::collection::vec(proptest::bool::ANY, 4..30),
        ) {
            // A train and a third robot across it: a leg's part lies on the piece of its
            // segment it flies in its share of the time, inside the whole move's segment, so
            // every order of parts is implied by the whole moves' and no robot arrives later
            // on parts.
            let grid = Grid::empty([64, 64, 1]).unwrap();
            let mut schedules = train(&ups, gap);
            let steps = schedules[0].len();
            let mut third = vec![[0i64, 6, 0]];
            for t in 1..steps {
                let mut c = third[t - 1];
                if crossing.get(t).copied().unwrap_or(false) {
                    c[0] += 1;
                }
                third.push(c);
            }
            schedules.push(third);
            let request = request_of(&grid, schedules, 1);
            let cache = BlockCache::default();
            let none = std::time::Duration::ZERO;
            let legs = |parts| refine_as(&request, &Stop::never(), &cache, &[], false, parts, none);
            let (whole, parted) = (legs(1), legs(route::PARTS));
            proptest::prop_assume!(whole.is_ok() && parted.is_ok());
            let (whole, parted) = (arrivals(&whole.unwrap()), arrivals(&parted.unwrap()));
            for (w, p) in whole.iter().zip(&parted) {
                proptest::prop_assert!(w.iter().zip(p).all(|(a, b)| b <= &(a + 1e-9)), "{:?} {:?}", w, p);
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(4))]
        #[test]
        fn any_train_is_refined_into_a_certified_flight_inside_its_regions(
            ups in proptest::collection::vec(proptest::bool::ANY, 20..60),
            gap in 1usize..3,
        ) {
            let grid = Grid::empty([64, 64, 1]).unwrap();
            let request = request_of(&grid, train(&ups, gap), 1);
            let flight = refine(&request, &Stop::never()).unwrap();
            proptest::prop_assert!(flight.clearance.lower >= flight.required - 1e-6);
            for bound in [flight.bounds.max[0].0, flight.bounds.max[1].0 / 2.0, flight.bounds.max[2].0 / 10.0] {
                proptest::prop_assert!(bound <= 1.0 + 1e-6, "{}", bound);
            }
            let frame = Frame { cell: request.cell, origin: request.origin };
            for (r, robot) in flight.robots.iter().enumerate() {
                let goal = frame.centre(*request.schedules[r].last().unwrap());
                let end = robot.trajectory.at(robot.trajectory.end());
                proptest::prop_assert!((0..3).all(|a| (end[a] - goal[a]).abs() < 1e-6));
                for node in robot.nodes.iter().filter(|n| n.end.is_finite() && n.end > n.start) {
                    for i in 0..=8 {
                        let p = robot.trajectory.at(node.start + (node.end - node.start) * i as f64 / 8.0);
                        proptest::prop_assert!((0..3).all(|a| node.region.lo[a] - 1e-9 <= p[a] && p[a] <= node.region.hi[a] + 1e-9));
                    }
                }
            }
        }
    }
}
