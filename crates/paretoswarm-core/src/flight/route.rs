//! From a plan's schedules to the nodes a flight is made of, their regions and the order
//! between them (docs/flight.md, "Regions and orders").
//!
//! Per robot the schedule, waits dropped, is a chain of visits joined by moves (as in the
//! action dependency graph of `execution/adg.py`). Its flight is a chain of *nodes*: a hold
//! at the start cell, then alternately a move and a hold at the next visit, ending with the
//! hold at the goal. A hold rests at its cell's centre (a point; it may last no time at
//! all); a move flies inside a box around its two cells (a corridor). Two nodes of
//! different robots *conflict* when their regions come within the required clearance; every
//! conflicting pair is ordered — the earlier one in the plan first — and a node may start
//! only once every node ordered before it has ended (but the moves of a ring, which rotate
//! in one step and are flown together on one clock: see [`Ring`]). Time only ever orders regions, so any
//! timing that respects the order is safe, delays included (Hönig et al., "Persistent and
//! Robust Execution of MAPF Schedules in Warehouses", RA-L 2019, with regions instead of
//! cells).

use rustc_hash::FxHashMap;

use super::certify::Aabb;
use crate::error::{invalid, Error, Result};
use crate::stop::{Poll, Stop};
use crate::world::grid::Grid;

/// Nodes a move is split into, equal shares of its time: each is ordered on the box its
/// share of the flight stays in, so a follower may enter a move while the leader still
/// flies the far end of the one before (sub-segment regions; with whole moves it waits
/// until the leader has left). Four: a follower under delays keeps a quarter of a move
/// behind, not half (at ¼-cell corridors the doughnut flew 17.8 s with two parts, 17.1 s
/// with four, medians of 30 delayed runs; a room of 50 drones 41.1 s and 37.7 s); eight
/// gained nothing more on the doughnut and oval20 and made more nodes to order.
pub const PARTS: usize = 4;

/// What a node of a robot's chain is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NodeKind {
    /// Rest at visit `k`'s cell centre.
    Hold(usize),
    /// Fly from visit `k` to visit `k + 1`.
    Move(usize),
}

/// A robot's route: visited cells (waits dropped) with the plan steps it arrives at and
/// leaves each.
#[derive(Debug, Clone)]
pub struct Route {
    pub cells: Vec<[i64; 3]>,
    pub arrive: Vec<usize>,
    pub leave: Vec<usize>,
    /// Nodes each move is split into ([`PARTS`] unless the timing needs whole moves).
    pub parts: usize,
}

impl Route {
    /// The route of a schedule (one cell per step, moves of one cell along one axis).
    pub fn of(schedule: &[[i64; 3]], robot: usize) -> Result<Route> {
        if schedule.is_empty() {
            return invalid(format!("robot {robot}: empty schedule"));
        }
        let (mut cells, mut arrive, mut leave) = (vec![schedule[0]], vec![0], vec![]);
        for (t, w) in schedule.windows(2).enumerate() {
            if w[0] != w[1] {
                let step: i64 = (0..3).map(|a| (w[1][a] - w[0][a]).abs()).sum();
                if step != 1 {
                    return invalid(format!("robot {robot}: its schedule moves by more than one cell at step {t}"));
                }
                leave.push(t);
                cells.push(w[1]);
                arrive.push(t + 1);
            }
        }
        leave.push(usize::MAX);
        Ok(Route { cells, arrive, leave, parts: PARTS })
    }

    /// Moves of the route.
    pub fn moves(&self) -> usize {
        self.cells.len() - 1
    }

    /// Nodes of the chain: a hold per visit, [`self.parts`] per move.
    pub fn nodes(&self) -> usize {
        (self.parts + 1) * self.moves() + 1
    }

    pub fn kind(&self, node: usize) -> NodeKind {
        if node % (self.parts + 1) == 0 {
            NodeKind::Hold(node / (self.parts + 1))
        } else {
            NodeKind::Move(node / (self.parts + 1))
        }
    }

    /// Which part of its move a move node is (0 for a hold).
    pub fn part(&self, node: usize) -> usize {
        (node % (self.parts + 1)).saturating_sub(1)
    }

    /// The node of the hold at visit `k`.
    pub fn hold_node(&self, k: usize) -> usize {
        (self.parts + 1) * k
    }

    /// The node of part `j` of move `k`.
    pub fn move_node(&self, k: usize, j: usize) -> usize {
        (self.parts + 1) * k + 1 + j
    }

    /// The plan-time interval of a node, in steps: a hold from arrival to departure (the
    /// goal's hold never ends), a move (every part of it) over its step. The parts of a
    /// move share its interval, so they follow one another in the order: were they keyed
    /// by their shares, two moves of one step would interleave (a's first half, b's, a's
    /// second, b's), which rigid moves cannot fly.
    pub fn plan_interval(&self, node: usize) -> (f64, f64) {
        match self.kind(node) {
            NodeKind::Hold(k) => {
                let end = if self.leave[k] == usize::MAX { f64::INFINITY } else { self.leave[k] as f64 };
                (self.arrive[k] as f64, end)
            }
            NodeKind::Move(k) => (self.leave[k] as f64, self.leave[k] as f64 + 1.0),
        }
    }
}

/// Metres of the cell centres: `origin + index · cell`.
#[derive(Debug, Clone, Copy)]
pub struct Frame {
    pub cell: [f64; 3],
    pub origin: [f64; 3],
}

impl Frame {
    pub fn centre(&self, c: [i64; 3]) -> [f64; 3] {
        std::array::from_fn(|a| self.origin[a] + c[a] as f64 * self.cell[a])
    }
}

/// How far a move's corridor reaches: 0 is the segment between the two centres, 1 to 3 a
/// quarter, a half and all of the way to the faces of its two cells (less the wall
/// clearance), 4 also one free cell across the move towards each corner it cuts, where the
/// map has one (corners are cut wider). Corridors shrink a level at a time where they conflict.
pub const LEVELS: u8 = 5;

/// The corridor of move `k` of `route` at `level`.
pub fn corridor(route: &Route, k: usize, level: u8, frame: &Frame, grid: &Grid, wall: f64) -> Aabb {
    let (a, b) = (route.cells[k], route.cells[k + 1]);
    let flat = grid.dims()[2] == 1;
    // The cells the box spans, per axis (first, last): the move's two, then at level 4 one
    // more across the move towards each corner it cuts — axis by axis, each kept only where
    // every cell of the box stays free (growing across two axes also takes the cells
    // diagonal to the move, which a side cell's being free says nothing about).
    let mut span: [(i64, i64); 3] = std::array::from_fn(|axis| (a[axis].min(b[axis]), a[axis].max(b[axis])));
    if level >= 4 {
        for axis in 0..3 {
            if a[axis] != b[axis] || (flat && axis == 2) {
                continue;
            }
            // Only towards the corners the move cuts: the side the previous move came from,
            // the side the next one goes to (growth elsewhere only comes near others).
            let came = if k > 0 { (route.cells[k - 1][axis] - a[axis]).signum() } else { 0 };
            let goes = if k + 2 < route.cells.len() { (route.cells[k + 2][axis] - b[axis]).signum() } else { 0 };
            for low_side in [true, false] {
                let side = if low_side { -1 } else { 1 };
                if came != side && goes != side {
                    continue;
                }
                let mut grown = span;
                if low_side {
                    grown[axis].0 -= 1;
                } else {
                    grown[axis].1 += 1;
                }
                if all_free(grid, &grown) {
                    span = grown;
                }
            }
        }
    }
    let share = [0.0, 0.25, 0.5, 1.0, 1.0][level.min(LEVELS - 1) as usize];
    let mut lo = [0.0; 3];
    let mut hi = [0.0; 3];
    for axis in 0..3 {
        let half = if flat && axis == 2 { 0.0 } else { share * (0.5 * frame.cell[axis] - wall).max(0.0) };
        lo[axis] = frame.origin[axis] + span[axis].0 as f64 * frame.cell[axis] - half;
        hi[axis] = frame.origin[axis] + span[axis].1 as f64 * frame.cell[axis] + half;
    }
    Aabb { lo, hi }
}

/// Whether every cell of the box of cells `span` (per axis first, last) is on the grid and free.
fn all_free(grid: &Grid, span: &[(i64, i64); 3]) -> bool {
    (span[0].0..=span[0].1)
        .all(|x| (span[1].0..=span[1].1).all(|y| (span[2].0..=span[2].1).all(|z| !grid.blocked_at([x, y, z]))))
}

/// Scaled least distance between two boxes (envelope units of `radii`, x/y/z).
pub fn gap(a: &Aabb, b: &Aabb, radii: [f64; 3]) -> f64 {
    (0..3)
        .map(|k| {
            let g = (a.lo[k] - b.hi[k]).max(b.lo[k] - a.hi[k]).max(0.0) / radii[k];
            g * g
        })
        .sum::<f64>()
        .sqrt()
}

/// A point as a box.
pub fn point(p: [f64; 3]) -> Aabb {
    Aabb { lo: p, hi: p }
}

/// Node `n` of robot `r`: (robot, node).
pub type NodeId = (usize, usize);

/// (before, after): `after` starts only once `before` has ended.
pub type Edge = (NodeId, NodeId);

/// Every node's region and the ordered conflicting pairs.
#[derive(Debug, Clone)]
pub struct Ordering {
    /// Per robot, per node, its region.
    pub regions: Vec<Vec<Aabb>>,
    /// Per robot, per move, the corridor level used.
    pub levels: Vec<Vec<u8>>,
    /// (before, after): `after` starts only once `before` has ended. Only the latest
    /// conflicting node of each other robot is kept per node (the rest is implied by the
    /// chains).
    pub edges: Vec<Edge>,
    /// Moves of the plan that rotate in a ring (each flies to near where the next one
    /// leaves, in one step) on their segments: flown together, on one clock, and not
    /// ordered among themselves (see [`Ring`]).
    pub rings: Vec<Ring>,
}

/// Spatial buckets of boxes, for conflict queries: each box is listed in every bucket it
/// touches, with the bucket of its lower corner (which names the one bucket a query
/// reports it from).
struct Buckets {
    size: [f64; 3],
    map: FxHashMap<[i64; 3], Vec<(NodeId, [i64; 3])>>,
}

impl Buckets {
    fn new(size: [f64; 3]) -> Buckets {
        Buckets { size, map: FxHashMap::default() }
    }

    fn cell(&self, x: f64, a: usize) -> i64 {
        (x / self.size[a]).floor() as i64
    }

    fn range(&self, b: &Aabb, grow: [f64; 3]) -> [(i64, i64); 3] {
        std::array::from_fn(|a| (self.cell(b.lo[a] - grow[a], a), self.cell(b.hi[a] + grow[a], a)))
    }

    fn insert(&mut self, b: &Aabb, id: NodeId) {
        let r = self.range(b, [0.0; 3]);
        let first = r.map(|(lo, _)| lo);
        for x in r[0].0..=r[0].1 {
            for y in r[1].0..=r[1].1 {
                for z in r[2].0..=r[2].1 {
                    self.map.entry([x, y, z]).or_default().push((id, first));
                }
            }
        }
    }

    /// Ids of the boxes sharing a bucket with `b` grown by `grow` (each once: a box is
    /// reported from the first bucket the two share — on every axis the later of their
    /// first buckets — so no sort is needed to drop repeats).
    fn near(&self, b: &Aabb, grow: [f64; 3]) -> Vec<NodeId> {
        let r = self.range(b, grow);
        let mut out = Vec::new();
        for x in r[0].0..=r[0].1 {
            for y in r[1].0..=r[1].1 {
                for z in r[2].0..=r[2].1 {
                    let Some(v) = self.map.get(&[x, y, z]) else { continue };
                    let here = [x, y, z];
                    out.extend(
                        v.iter()
                            .filter(|(_, first)| (0..3).all(|a| first[a].max(r[a].0) == here[a]))
                            .map(|&(id, _)| id),
                    );
                }
            }
        }
        out
    }
}

/// What the ordering says it was doing when it is stopped.
const ORDERING: &str = "ordering the flight's robots";

/// Inputs of the ordering.
pub struct OrderInput<'a> {
    pub routes: &'a [Route],
    pub frame: Frame,
    pub grid: &'a Grid,
    /// Metres kept from the faces of cells (walls).
    pub wall: f64,
    /// Envelope radii x/y/z (metres, grown by the margin).
    pub radii: [f64; 3],
    /// Required clearance in envelope units (1, or the plan's own where it is less).
    pub required: f64,
    /// Highest corridor level to try (0..LEVELS), per robot.
    pub max_level: Vec<u8>,
    /// Shrink corridors whose growth makes two moves of the same step conflict (keeps
    /// trains of robots as tight as the plan has them, at the cost of cut corners).
    pub tight_trains: bool,
    /// The refinement's stop: the ordering, which grows as robots x robots x steps, ends
    /// with `LimitReached` when it says stop.
    pub stop: &'a Stop,
}

fn overlaps(a: (f64, f64), b: (f64, f64)) -> bool {
    a.0 < b.1 && b.0 < a.1
}

/// Regions, levels and ordered conflicts (see the module text).
pub fn order(input: &OrderInput) -> Result<Ordering> {
    let OrderInput { routes, frame, grid, wall, radii, required, .. } = *input;
    let mut levels: Vec<Vec<u8>> =
        routes.iter().enumerate().map(|(r, route)| vec![input.max_level[r].min(LEVELS - 1); route.moves()]).collect();
    let holds: Vec<Vec<Aabb>> =
        routes.iter().map(|r| r.cells.iter().map(|&c| point(frame.centre(c))).collect()).collect();
    let reach: [f64; 3] = std::array::from_fn(|a| radii[a] * required);
    let bucket = [0, 1, 2].map(|a| (2.0 * frame.cell[a]).max(reach[a]).max(1e-6));
    // Positive-length holds (waits, starts, goals) indexed for the shrinking rule.
    let mut hold_buckets = Buckets::new(bucket);
    for (r, route) in routes.iter().enumerate() {
        for k in 0..route.cells.len() {
            let (s, e) = route.plan_interval(route.hold_node(k));
            if e > s {
                hold_buckets.insert(&holds[r][k], (r, route.hold_node(k)));
            }
        }
    }
    // Shrink to a fixpoint: a corridor may not come near a robot resting, in the plan, while
    // it flies (no order could then be kept), nor (with tight trains) near a move of the
    // same step that its segment keeps clear of.
    let mut poll = Poll::new(input.stop, 16);
    loop {
        input.stop.check(ORDERING)?;
        let boxes: Vec<Vec<Aabb>> = routes
            .iter()
            .enumerate()
            .map(|(r, route)| {
                (0..route.moves()).map(|k| corridor(route, k, levels[r][k], &frame, grid, wall)).collect()
            })
            .collect();
        let mut shrink: Vec<(usize, usize)> = Vec::new();
        for (r, route) in routes.iter().enumerate() {
            poll.check(ORDERING)?;
            for k in 0..route.moves() {
                if levels[r][k] == 0 {
                    continue;
                }
                let when = (route.leave[k] as f64, route.leave[k] as f64 + 1.0);
                let hit = hold_buckets.near(&boxes[r][k], reach).into_iter().any(|(o, n)| {
                    o != r
                        && overlaps(when, routes[o].plan_interval(n))
                        && gap(&boxes[r][k], &holds[o][n / (routes[o].parts + 1)], radii) < required
                });
                if hit {
                    shrink.push((r, k));
                }
            }
        }
        // Two moves of one step whose corridors conflict are flown one after the other: one
        // of them must keep clear of where the other waits before and after; where neither
        // order does, both corridors shrink (and, with tight trains, wherever only the
        // growth makes them conflict).
        let mut moves = Buckets::new(bucket);
        for (r, route) in routes.iter().enumerate() {
            for k in 0..route.moves() {
                moves.insert(&boxes[r][k], (r, k));
            }
        }
        for (r, route) in routes.iter().enumerate() {
            poll.check(ORDERING)?;
            for k in 0..route.moves() {
                for (o, l) in moves.near(&boxes[r][k], reach) {
                    if o <= r || routes[o].leave[l] != route.leave[k] || (levels[r][k] == 0 && levels[o][l] == 0) {
                        continue;
                    }
                    if gap(&boxes[r][k], &boxes[o][l], radii) >= required {
                        continue;
                    }
                    let seg = |rr: usize, kk: usize| corridor(&routes[rr], kk, 0, &frame, grid, wall);
                    let growth_only = gap(&seg(r, k), &seg(o, l), radii) >= required;
                    // The moves that keep `x` first from fitting: x's flight comes near where
                    // y waits before, or y's near where x rests after.
                    let failing = |(x, kx): (usize, usize), (y, ky): (usize, usize)| {
                        [
                            (gap(&boxes[x][kx], &holds[y][ky], radii) < required).then_some((x, kx)),
                            (gap(&boxes[y][ky], &holds[x][kx + 1], radii) < required).then_some((y, ky)),
                        ]
                    };
                    if input.tight_trains && growth_only {
                        shrink.push((r, k));
                        shrink.push((o, l));
                        continue;
                    }
                    let (r_first, o_first) = (failing((r, k), (o, l)), failing((o, l), (r, k)));
                    let count = |f: &[Option<(usize, usize)>; 2]| f.iter().flatten().count();
                    if count(&r_first) == 0 || count(&o_first) == 0 {
                        continue;
                    }
                    // Neither order fits: shrink only what keeps the likelier one from fitting
                    // (the one fewer moves stand in the way of), so that a move which need
                    // not shrink keeps its width; where those are segments already, both.
                    let fewer = if count(&r_first) <= count(&o_first) { r_first } else { o_first };
                    if fewer.iter().flatten().all(|&(x, kx)| levels[x][kx] == 0) {
                        shrink.push((r, k));
                        shrink.push((o, l));
                    } else {
                        shrink.extend(fewer.into_iter().flatten());
                    }
                }
            }
        }
        shrink.retain(|&(r, k)| levels[r][k] > 0);
        if shrink.is_empty() {
            let regions: Vec<Vec<Aabb>> = routes
                .iter()
                .enumerate()
                .map(|(r, route)| {
                    (0..route.nodes())
                        .map(|n| match route.kind(n) {
                            NodeKind::Hold(k) => holds[r][k],
                            NodeKind::Move(k) => boxes[r][k],
                        })
                        .collect()
                })
                .collect();
            let (edges, rings) = edges_and_rings(input, &regions)?;
            // A ring of grown corridors may vanish on narrower ones (the plan's own straight
            // moves rotate less often than boxes round them): the moves of every ring with
            // a grown one shrink a level; a ring of segments is the plan's own, flown
            // together.
            let grown: Vec<&Ring> =
                rings.iter().filter(|ring| ring.moves.iter().any(|&(r, k)| levels[r][k] > 0)).collect();
            if grown.is_empty() {
                return Ok(Ordering { regions, levels, edges, rings });
            }
            for ring in grown {
                for &(r, k) in &ring.moves {
                    levels[r][k] = levels[r][k].saturating_sub(1);
                }
            }
            continue;
        }
        shrink.sort_unstable();
        shrink.dedup();
        for (r, k) in shrink {
            levels[r][k] -= 1;
        }
    }
}

/// The ordered edges of `regions` where their rings are `rings` (those of the corridors'
/// ordering, which the flight was made for: its ring moves fly together); a ring they do
/// not name is refused (see [`Ring::refusal`]).
pub fn ordered_edges(input: &OrderInput, regions: &[Vec<Aabb>], rings: &[Ring]) -> Result<Vec<Edge>> {
    let (edges, found) = edges_and_rings(input, regions)?;
    match found.iter().find(|ring| !rings.contains(ring)) {
        Some(other) => Err(other.refusal()),
        None => Ok(edges),
    }
}

/// Moves that rotate in a ring (see [`same_step_ranks`]): (robot, move) of each, at one
/// step, in robot order. Their synchronized straight moves keep clear (the plan flies them
/// so), but no order of them does: they are flown together, starting at one instant and
/// keeping one progress along their segments, and the executor holds each at its ring
/// move's start until all are there, then runs their clocks as one.
#[derive(Debug, Clone, PartialEq)]
pub struct Ring {
    pub moves: Vec<(usize, usize)>,
    pub step: usize,
}

impl Ring {
    /// The one line a ring that the flight was not made for is refused with.
    pub fn refusal(&self) -> Error {
        let mut robots: Vec<usize> = self.moves.iter().map(|&(r, _)| r).collect();
        robots.sort_unstable();
        robots.dedup();
        Error::NoSolution(format!(
            "robots {} move in a ring at step {}: each flies to near where the next one leaves, so they can \
             pass only all at once, and this flight was not made to fly them together",
            robots.iter().map(|r| r.to_string()).collect::<Vec<_>>().join(", "),
            self.step
        ))
    }
}

/// The ordered edges, the rings (every step's, the earliest first) whose moves are not
/// ordered among themselves. The order key of a node: twice the middle of its plan interval
/// (the goal hold last), then for moves of one step a rank that lets the one whose flight
/// keeps clear of the other's resting points go first (a ring's moves share one).
fn edges_and_rings(input: &OrderInput, regions: &[Vec<Aabb>]) -> Result<(Vec<Edge>, Vec<Ring>)> {
    let OrderInput { routes, radii, required, frame, .. } = *input;
    let reach: [f64; 3] = std::array::from_fn(|a| radii[a] * required);
    let bucket = [0, 1, 2].map(|a| (2.0 * frame.cell[a]).max(reach[a]).max(1e-6));
    let mut all = Buckets::new(bucket);
    for (r, nodes) in regions.iter().enumerate() {
        for (n, b) in nodes.iter().enumerate() {
            all.insert(b, (r, n));
        }
    }
    let (rank, rings) = same_step_ranks(input, regions, &all, reach);
    // A ring's moves fly on one clock: no order between their parts.
    let ring_of: FxHashMap<(usize, usize), usize> =
        rings.iter().enumerate().flat_map(|(i, ring)| ring.moves.iter().map(move |&m| (m, i))).collect();
    let ring_move = |(r, n): NodeId| match routes[r].kind(n) {
        NodeKind::Move(k) => ring_of.get(&(r, k)).copied(),
        NodeKind::Hold(_) => None,
    };
    let key = |(r, n): NodeId| {
        let (s, e) = routes[r].plan_interval(n);
        let middle = if e.is_infinite() { f64::INFINITY } else { s + e };
        (middle, rank.get(&(r, n)).copied().unwrap_or(0), r)
    };
    // For each node, per other robot, the latest conflicting node ordered before it.
    let mut latest: FxHashMap<(NodeId, usize), usize> = FxHashMap::default();
    let mut poll = Poll::new(input.stop, 16);
    for (r, nodes) in regions.iter().enumerate() {
        poll.check(ORDERING)?;
        for (n, b) in nodes.iter().enumerate() {
            for (o, m) in all.near(b, reach) {
                if o <= r || gap(b, &regions[o][m], radii) >= required {
                    continue;
                }
                if ring_move((r, n)).is_some() && ring_move((r, n)) == ring_move((o, m)) {
                    continue;
                }
                let (ka, kb) = (key((r, n)), key((o, m)));
                let (before, after) =
                    if (ka.0, ka.1, ka.2) < (kb.0, kb.1, kb.2) { ((r, n), (o, m)) } else { ((o, m), (r, n)) };
                if routes[before.0].plan_interval(before.1).1.is_infinite() {
                    return invalid(format!(
                        "robot {} would pass robot {} resting at its goal too closely (node {} of robot {})",
                        after.0, before.0, after.1, after.0
                    ));
                }
                let slot = latest.entry((after, before.0)).or_insert(before.1);
                *slot = (*slot).max(before.1);
            }
        }
    }
    let mut edges: Vec<(NodeId, NodeId)> = latest.into_iter().map(|((after, o), n)| ((o, n), after)).collect();
    edges.sort_unstable();
    Ok((edges, rings))
}

/// Ranks of the moves of each step: where one of two conflicting moves may go first and
/// the other not (its flight would pass the other's resting start or end point), that one
/// first; the rest by robot number. Kahn's algorithm per step over the strongly connected
/// components of that relation, the one with the smallest robot first.
///
/// Robots that each must go before the next, round a ring, rotate (each moves to near
/// where the next one leaves, in the same step): their synchronized moves may keep clear,
/// but no order of them does. A component of more than one move is such a ring: its moves
/// share a rank, and are returned (a ring per component, the earliest step first).
fn same_step_ranks(
    input: &OrderInput,
    regions: &[Vec<Aabb>],
    all: &Buckets,
    reach: [f64; 3],
) -> (FxHashMap<NodeId, usize>, Vec<Ring>) {
    let OrderInput { routes, radii, required, .. } = *input;
    let mut before: FxHashMap<NodeId, Vec<NodeId>> = FxHashMap::default();
    let mut members: std::collections::BTreeMap<usize, Vec<NodeId>> = std::collections::BTreeMap::new();
    for (r, route) in routes.iter().enumerate() {
        for k in 0..route.moves() {
            members.entry(route.leave[k]).or_default().push((r, route.move_node(k, 0)));
        }
    }
    // A move as a whole (its parts' boxes joined), named by its first part.
    let whole = |(r, n): NodeId| -> Aabb {
        (n..n + routes[r].parts).map(|p| regions[r][p]).reduce(|a, b| join(&a, &b)).expect("a move has parts")
    };
    for (r, route) in routes.iter().enumerate() {
        for k in 0..route.moves() {
            let a = (r, route.move_node(k, 0));
            for (o, m) in all.near(&whole(a), reach) {
                let first = m - routes[o].part(m);
                if o <= r
                    || routes[o].kind(m) != NodeKind::Move(first / (routes[o].parts + 1))
                    || routes[o].leave[first / (routes[o].parts + 1)] != route.leave[k]
                {
                    continue;
                }
                let b = (o, first);
                if gap(&whole(a), &whole(b), radii) >= required {
                    continue;
                }
                // `x` first: the other waits at its start while x flies, then x rests at its
                // end while the other flies.
                let fits = |x: NodeId, y: NodeId| {
                    gap(&whole(x), &regions[y.0][y.1 - 1], radii) >= required
                        && gap(&whole(y), &regions[x.0][x.1 + routes[x.0].parts], radii) >= required
                };
                match (fits(a, b), fits(b, a)) {
                    (true, false) => before.entry(b).or_default().push(a),
                    (false, true) => before.entry(a).or_default().push(b),
                    _ => {}
                }
            }
        }
    }
    let mut rank = FxHashMap::default();
    let mut rings = Vec::new();
    for (&step, nodes) in &members {
        let mut after: FxHashMap<NodeId, Vec<NodeId>> = FxHashMap::default();
        for &n in nodes {
            for &p in before.get(&n).into_iter().flatten() {
                after.entry(p).or_default().push(n);
            }
        }
        let component = strong_components(nodes, &after);
        let count = component.values().copied().max().map_or(0, |c| c + 1);
        let mut parts: Vec<Vec<NodeId>> = vec![vec![]; count];
        for &n in nodes {
            parts[component[&n]].push(n);
        }
        let mut indegree = vec![0usize; count];
        let mut next_of: Vec<Vec<usize>> = vec![vec![]; count];
        for (&p, succ) in &after {
            for s in succ {
                let (cp, cs) = (component[&p], component[s]);
                if cp != cs {
                    indegree[cs] += 1;
                    next_of[cp].push(cs);
                }
            }
        }
        // Components by their smallest node: the smallest robot first.
        let least = |c: usize| *parts[c].iter().min().expect("a component has a node");
        let mut ready: std::collections::BTreeSet<(NodeId, usize)> =
            (0..count).filter(|&c| indegree[c] == 0).map(|c| (least(c), c)).collect();
        let mut next = 0;
        while let Some((_, c)) = ready.pop_first() {
            for &n in &parts[c] {
                rank.insert(n, next);
            }
            next += 1;
            for &s in &next_of[c] {
                indegree[s] -= 1;
                if indegree[s] == 0 {
                    ready.insert((least(s), s));
                }
            }
        }
        for part in parts.iter().filter(|p| p.len() > 1) {
            let mut moves: Vec<(usize, usize)> = part.iter().map(|&(r, n)| (r, n / (routes[r].parts + 1))).collect();
            moves.sort_unstable();
            rings.push(Ring { moves, step });
        }
    }
    // Every part of a move has its move's rank.
    let firsts: Vec<(NodeId, usize)> = rank.iter().map(|(&n, &k)| (n, k)).collect();
    for ((r, n), k) in firsts {
        for p in 1..routes[r].parts {
            rank.insert((r, n + p), k);
        }
    }
    (rank, rings)
}

/// The strongly connected components of the graph `after` on `nodes` (Tarjan's algorithm,
/// iterative): per node its component's number.
fn strong_components(nodes: &[NodeId], after: &FxHashMap<NodeId, Vec<NodeId>>) -> FxHashMap<NodeId, usize> {
    let index_of: FxHashMap<NodeId, usize> = nodes.iter().enumerate().map(|(i, &n)| (n, i)).collect();
    let succ: Vec<Vec<usize>> = nodes
        .iter()
        .map(|n| after.get(n).into_iter().flatten().filter_map(|s| index_of.get(s).copied()).collect())
        .collect();
    let count = nodes.len();
    let (mut index, mut low, mut on_stack) = (vec![usize::MAX; count], vec![0; count], vec![false; count]);
    let mut component = vec![usize::MAX; count];
    let (mut visited, mut components) = (0, 0);
    let mut stack = Vec::new();
    for root in 0..count {
        if index[root] != usize::MAX {
            continue;
        }
        let mut work: Vec<(usize, usize)> = vec![(root, 0)];
        index[root] = visited;
        low[root] = visited;
        visited += 1;
        stack.push(root);
        on_stack[root] = true;
        while let Some(&(v, i)) = work.last() {
            if i < succ[v].len() {
                work.last_mut().expect("not empty").1 += 1;
                let w = succ[v][i];
                if index[w] == usize::MAX {
                    index[w] = visited;
                    low[w] = visited;
                    visited += 1;
                    stack.push(w);
                    on_stack[w] = true;
                    work.push((w, 0));
                } else if on_stack[w] {
                    low[v] = low[v].min(index[w]);
                }
                continue;
            }
            work.pop();
            if let Some(&(u, _)) = work.last() {
                low[u] = low[u].min(low[v]);
            }
            if low[v] == index[v] {
                while let Some(w) = stack.pop() {
                    on_stack[w] = false;
                    component[w] = components;
                    if w == v {
                        break;
                    }
                }
                components += 1;
            }
        }
    }
    nodes.iter().enumerate().map(|(i, &n)| (n, component[i])).collect()
}

/// The least box holding both.
pub fn join(a: &Aabb, b: &Aabb) -> Aabb {
    Aabb { lo: std::array::from_fn(|i| a.lo[i].min(b.lo[i])), hi: std::array::from_fn(|i| a.hi[i].max(b.hi[i])) }
}

/// The least clearance (envelope units) of the plan flown the way `execution/trajectory.py`
/// flies it — every robot along straight segments between cell centres, all on one clock —
/// over pairs within `cap`; exact (the closest point of two linear motions in closed form).
pub fn plan_clearance(schedules: &[Vec<[i64; 3]>], frame: &Frame, radii: [f64; 3], cap: f64) -> f64 {
    let steps = schedules.iter().map(Vec::len).max().unwrap_or(0);
    let at = |r: usize, t: usize| frame.centre(schedules[r][t.min(schedules[r].len() - 1)]);
    let mut best = cap;
    let bucket = [0, 1, 2].map(|a| (radii[a] * cap + 2.0 * frame.cell[a]).max(1e-6));
    for t in 0..steps.max(1) {
        let mut buckets: FxHashMap<[i64; 3], Vec<usize>> = FxHashMap::default();
        for r in 0..schedules.len() {
            let p = at(r, t);
            buckets.entry(std::array::from_fn(|a| (p[a] / bucket[a]).floor() as i64)).or_default().push(r);
        }
        for (key, members) in &buckets {
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let other = [key[0] + dx, key[1] + dy, key[2] + dz];
                        let Some(others) = buckets.get(&other) else { continue };
                        for &a in members {
                            for &b in others {
                                if a >= b {
                                    continue;
                                }
                                let next = (t + 1).min(steps.saturating_sub(1));
                                let d0: [f64; 3] = std::array::from_fn(|k| (at(a, t)[k] - at(b, t)[k]) / radii[k]);
                                let d1: [f64; 3] =
                                    std::array::from_fn(|k| (at(a, next)[k] - at(b, next)[k]) / radii[k]);
                                best = best.min(segment_origin_distance(d0, d1));
                            }
                        }
                    }
                }
            }
        }
    }
    best
}

/// Distance from the origin to the segment [d0, d1].
fn segment_origin_distance(d0: [f64; 3], d1: [f64; 3]) -> f64 {
    let dd: [f64; 3] = std::array::from_fn(|k| d1[k] - d0[k]);
    let den: f64 = dd.iter().map(|x| x * x).sum();
    let s = if den == 0.0 { 0.0 } else { (-(0..3).map(|k| d0[k] * dd[k]).sum::<f64>() / den).clamp(0.0, 1.0) };
    (0..3).map(|k| (d0[k] + s * dd[k]).powi(2)).sum::<f64>().sqrt()
}

#[cfg(test)]
mod bucket_tests {
    use super::*;

    fn aabb(lo: [f64; 3], size: [f64; 3]) -> Aabb {
        Aabb { lo, hi: std::array::from_fn(|a| lo[a] + size[a]) }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
        #[test]
        fn near_lists_each_box_sharing_a_bucket_once(
            boxes in proptest::collection::vec(
                (proptest::array::uniform3(-2.0f64..2.0), proptest::array::uniform3(0.0f64..1.0)), 1..40),
            query in (proptest::array::uniform3(-2.0f64..2.0), proptest::array::uniform3(0.0f64..1.0)),
            grow in proptest::array::uniform3(0.0f64..0.6),
        ) {
            let mut buckets = Buckets::new([0.4, 0.4, 0.5]);
            let boxes: Vec<Aabb> = boxes.iter().map(|&(lo, size)| aabb(lo, size)).collect();
            for (k, b) in boxes.iter().enumerate() {
                buckets.insert(b, (k % 3, k));
            }
            let q = aabb(query.0, query.1);
            let mut got = buckets.near(&q, grow);
            let count = got.len();
            got.sort_unstable();
            got.dedup();
            proptest::prop_assert_eq!(count, got.len(), "a box listed twice");
            // the oracle: the boxes whose bucket ranges meet the grown query's on every axis
            let (qr, ranges) = (buckets.range(&q, grow), boxes.iter().map(|b| buckets.range(b, [0.0; 3])));
            let mut want: Vec<NodeId> = ranges
                .enumerate()
                .filter(|(_, r)| (0..3).all(|a| r[a].0 <= qr[a].1 && qr[a].0 <= r[a].1))
                .map(|(k, _)| (k % 3, k))
                .collect();
            want.sort_unstable();
            proptest::prop_assert_eq!(got, want);
        }
    }
}

#[cfg(test)]
mod component_tests {
    use super::*;

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(128))]
        #[test]
        fn components_are_the_classes_of_mutual_reachability(
            arcs in proptest::collection::vec((0usize..9, 0usize..9), 0..24),
        ) {
            let nodes: Vec<NodeId> = (0..9).map(|k| (k, 5 * k)).collect();
            let mut after: FxHashMap<NodeId, Vec<NodeId>> = FxHashMap::default();
            for &(a, b) in &arcs {
                after.entry(nodes[a]).or_default().push(nodes[b]);
            }
            let component = strong_components(&nodes, &after);
            // the oracle: reachability by repeated relaxation
            let mut reach = [[false; 9]; 9];
            for k in 0..9 {
                reach[k][k] = true;
            }
            for _ in 0..9 {
                for &(a, b) in &arcs {
                    for k in 0..9 {
                        if reach[k][a] {
                            reach[k][b] = true;
                        }
                    }
                }
            }
            for a in 0..9 {
                for b in 0..9 {
                    let same = component[&nodes[a]] == component[&nodes[b]];
                    proptest::prop_assert_eq!(same, reach[a][b] && reach[b][a], "{} {}", a, b);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_widest_corridor_never_takes_a_blocked_cell_diagonal_to_its_move() {
        // A move along x in a 4 x 4 x 4 room, coming from low y and going on to high z: its
        // widest box grows towards those two corners; the cells beside it there are free,
        // the one diagonal to it (y - 1, z + 1) is not. Each side alone may grow; both
        // together would take the blocked cell, so the box must keep out of it.
        let dims = [4u32, 4, 4];
        let blocked_cell = [1i64, 0, 2];
        let mut blocked = vec![false; 64];
        let probe = Grid::empty(dims).unwrap();
        blocked[probe.index([1, 0, 2]) as usize] = true;
        let grid = Grid::new(dims, blocked).unwrap();
        let route = Route::of(&[[1, 0, 1], [1, 1, 1], [2, 1, 1], [2, 1, 2]], 0).unwrap();
        let frame = Frame { cell: [0.5; 3], origin: [0.0; 3] };
        let wall = 0.02;
        let c = corridor(&route, 1, 4, &frame, &grid, wall);
        let cell_box = Aabb {
            lo: std::array::from_fn(|a| (blocked_cell[a] as f64 - 0.5) * 0.5 + wall),
            hi: std::array::from_fn(|a| (blocked_cell[a] as f64 + 0.5) * 0.5 - wall),
        };
        let inside_blocked = (0..3).all(|a| c.lo[a] < cell_box.hi[a] && cell_box.lo[a] < c.hi[a]);
        assert!(!inside_blocked, "{c:?} reaches into the blocked cell {cell_box:?}");
        // It still grows a cell where the box stays free (the y side it came from).
        let half = 0.5 * 0.5 - wall;
        assert!((c.lo[1] - (0.0 - half)).abs() < 1e-9 && (c.hi[2] - (0.5 + half)).abs() < 1e-9, "{c:?}");
        // Without the blocked cell it grows towards both corners, and only towards them.
        let open = corridor(&route, 1, 4, &frame, &probe, wall);
        assert!((open.hi[2] - (1.0 + half)).abs() < 1e-9 && (open.lo[1] - (0.0 - half)).abs() < 1e-9, "{open:?}");
        assert!((open.lo[2] - (0.5 - half)).abs() < 1e-9 && (open.hi[1] - (0.5 + half)).abs() < 1e-9, "{open:?}");
    }
}
