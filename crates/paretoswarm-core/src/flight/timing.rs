//! When each node of each robot starts: a simple temporal network solved by longest paths,
//! as MAPF-POST does (Hönig et al., "Multi-Agent Path Finding with Kinematic Constraints",
//! ICAPS 2016, §4: a precedence graph, earliest times by a longest-path pass), with the
//! regions' order as the precedence constraints.
//!
//! A robot's flight between two resting visits is a *stretch*: its moves keep the
//! durations the smoothing gave them (the smooth pieces are made for those durations and
//! the flight does not stop inside a stretch), so a stretch is rigid and only its start is
//! free. A robot waits only where it rests. The variables are the stretches' starts; every
//! ordered pair of nodes and every robot's chain is a difference constraint
//! `start_j ≥ start_i + w`, and the earliest starts are the longest paths from time 0
//! (Bellman–Ford sweeps in the nodes' order key, which is a topological order of the
//! nodes: one or two sweeps in practice).
//!
//! Rigid stretches can ask for a cycle of positive length (robot a's stretch must start
//! after a node late in robot b's stretch, and b's after a node late in a's): then the
//! nodes whose constraints still pushed in the last sweep get a rest before them (their
//! stretch splits, the robot may wait there) and the caller smooths those robots again.
//! With every visit a rest the network is the nodes' own order, which has no cycle.

use super::route::{NodeId, NodeKind, Route};
use super::Limits;
use crate::error::{Error, Result};
use crate::stop::{Poll, Stop};

/// Seconds a piece between junction speeds `v0`, `v1` over `length` metres takes at
/// acceleration `a` and speed `v`, accelerating first (a trapezoid).
fn piece_time(length: f64, v0: f64, v1: f64, v: f64, a: f64) -> f64 {
    let peak = ((2.0 * a * length + v0 * v0 + v1 * v1) / 2.0).sqrt().min(v);
    let ramps = (peak * peak - v0 * v0) / (2.0 * a) + (peak * peak - v1 * v1) / (2.0 * a);
    (peak - v0) / a + (peak - v1) / a + (length - ramps).max(0.0) / peak
}

/// Shortest durations of a route's moves flown alone, times `stretch`: junction speeds are
/// the limit on a straight run, what a turn of radius `turn_radius[k]` allows at the
/// acceleration at a turn, 0 at a rest (`rest[k]`) or where the route turns back; forward
/// and backward passes at `accel_share` of the acceleration limit bound them by what the
/// robot can reach (the time-optimal profile of a point with bounded speed and
/// acceleration along the route; the share leaves room for the jerk limit).
pub fn solo_durations(
    route: &Route,
    lengths: &[f64],
    turn_radius: &[f64],
    rest: &[bool],
    limits: &Limits,
    accel_share: f64,
    stretch: f64,
) -> Vec<f64> {
    let m = route.moves();
    if m == 0 {
        return vec![];
    }
    let a = accel_share * limits.a_max;
    let mut v = vec![0.0; m + 1];
    for k in 1..m {
        let d0: [i64; 3] = std::array::from_fn(|x| route.cells[k][x] - route.cells[k - 1][x]);
        let d1: [i64; 3] = std::array::from_fn(|x| route.cells[k + 1][x] - route.cells[k][x]);
        let dot: i64 = (0..3).map(|x| d0[x] * d1[x]).sum();
        v[k] = if rest[k] || dot < 0 {
            0.0
        } else if dot > 0 {
            limits.v_max
        } else {
            (a * turn_radius[k]).sqrt().min(limits.v_max)
        };
    }
    for k in 0..m {
        v[k + 1] = v[k + 1].min((v[k] * v[k] + 2.0 * a * lengths[k]).sqrt());
    }
    for k in (0..m).rev() {
        v[k] = v[k].min((v[k + 1] * v[k + 1] + 2.0 * a * lengths[k]).sqrt());
    }
    // One factor for all: the profile stays consistent (a slower copy of itself).
    (0..m).map(|k| stretch * piece_time(lengths[k], v[k], v[k + 1], limits.v_max, a)).collect()
}

/// The timing of every node: `times[r][n]` is when node n of robot r starts (node n ends
/// when node n + 1 starts; the goal hold never ends). Times are in seconds from 0.
#[derive(Debug, Clone)]
pub struct Timing {
    pub times: Vec<Vec<f64>>,
}

impl Timing {
    pub fn start(&self, (r, n): NodeId) -> f64 {
        self.times[r][n]
    }
    pub fn end(&self, (r, n): NodeId) -> f64 {
        self.times[r].get(n + 1).copied().unwrap_or(f64::INFINITY)
    }
    pub fn duration(&self, id: NodeId) -> f64 {
        self.end(id) - self.start(id)
    }
}

/// What the longest-path pass found: the timing, or the visits that must rest before it
/// can be had.
pub enum Outcome {
    Timed(Timing),
    Split(Vec<(usize, usize)>),
}

/// Sweeps before a network that still changes is taken to hold a positive cycle.
const SWEEPS: usize = 64;

/// A node's start or end as `stretch start + offset` (`stretch` None: the constant
/// `offset`, the start hold's start at 0; offset +∞: the goal hold's end).
#[derive(Debug, Clone, Copy)]
struct Anchor {
    stretch: Option<usize>,
    offset: f64,
}

/// One robot's chain as stretches: per node its start anchor (stretches numbered over all
/// robots from `first`); node n ends where node n + 1 starts, the goal hold never.
struct Chain {
    starts: Vec<Anchor>,
    /// Per stretch of this robot, its global number and duration.
    stretches: Vec<(usize, f64)>,
}

impl Chain {
    fn end(&self, n: usize) -> Anchor {
        self.starts.get(n + 1).copied().unwrap_or(Anchor { stretch: None, offset: f64::INFINITY })
    }
}

fn chain(route: &Route, moves: &[f64], rest: &[bool], first: usize) -> Chain {
    let mut starts = Vec::with_capacity(route.nodes());
    let mut stretches: Vec<(usize, f64)> = Vec::new();
    starts.push(Anchor { stretch: None, offset: 0.0 });
    let mut offset = 0.0;
    for k in 0..route.moves() {
        if k == 0 || rest[k] {
            // A stretch departs from this resting visit.
            if let Some(last) = stretches.last_mut() {
                last.1 = offset;
            }
            stretches.push((first + stretches.len(), 0.0));
            offset = 0.0;
        }
        let stretch = Some(stretches.last().map_or(first, |s| s.0));
        for j in 0..route.parts {
            // part j of move k: its share of the move's time
            starts.push(Anchor { stretch, offset: offset + moves[k] * j as f64 / route.parts as f64 });
        }
        offset += moves[k];
        starts.push(Anchor { stretch, offset }); // the hold at visit k + 1 (its arrival)
    }
    if let Some(last) = stretches.last_mut() {
        last.1 = offset;
    }
    Chain { starts, stretches }
}

/// Earliest starts of every node (see the module text). `moves[r][k]`: the duration of move
/// k of robot r; `rest[r][k]`: visit k rests (the first and last always do).
pub fn earliest(
    routes: &[Route],
    moves: &[Vec<f64>],
    rest: &[Vec<bool>],
    edges: &[(NodeId, NodeId)],
    key: &dyn Fn(NodeId) -> (f64, usize, usize),
    stop: &Stop,
) -> Result<Outcome> {
    let mut chains: Vec<Chain> = Vec::with_capacity(routes.len());
    let mut stretches = 0;
    for (r, route) in routes.iter().enumerate() {
        let c = chain(route, &moves[r], &rest[r], stretches);
        stretches += c.stretches.len();
        chains.push(c);
    }
    // Constraints start[to] ≥ start[from] + weight (from None: ≥ weight), with the node
    // each comes from (for splitting), processed in the order key of the node constrained.
    struct Constraint {
        from: Option<usize>,
        to: usize,
        weight: f64,
        node: Option<NodeId>,
        key: (f64, usize, usize),
    }
    let mut constraints: Vec<Constraint> = Vec::new();
    for (r, c) in chains.iter().enumerate() {
        // Each stretch departs once the one before it has arrived (the robot may rest).
        for w in c.stretches.windows(2) {
            let (prev, length) = w[0];
            let node = c.starts.iter().position(|a| a.stretch == Some(w[1].0)).unwrap_or(0);
            constraints.push(Constraint {
                from: Some(prev),
                to: w[1].0,
                weight: length,
                node: None,
                key: key((r, node)),
            });
        }
    }
    for &(before, after) in edges {
        let end = chains[before.0].end(before.1);
        let start = chains[after.0].starts[after.1];
        if end.offset.is_infinite() {
            return Err(Error::NoSolution(format!(
                "robot {} would pass robot {} resting at its goal too closely",
                after.0, before.0
            )));
        }
        match (start.stretch, end.stretch) {
            (Some(to), from) => constraints.push(Constraint {
                from,
                to,
                weight: end.offset - start.offset,
                node: Some(after),
                key: key(after),
            }),
            (None, None) if end.offset <= 0.0 => {}
            (None, _) => {
                return Err(Error::NoSolution(format!(
                    "internal: robot {} would have to wait for robot {} before its flight starts",
                    after.0, before.0
                )))
            }
        }
    }
    constraints.sort_by(|a, b| a.key.partial_cmp(&b.key).unwrap_or(std::cmp::Ordering::Equal));
    let mut start = vec![0.0f64; stretches];
    let mut poll = Poll::new(stop, 16);
    let mut pushed: Vec<usize> = Vec::new();
    for _ in 0..SWEEPS {
        if let Some(reason) = poll.reason() {
            return Err(reason.error("the flight's timing"));
        }
        pushed.clear();
        for (i, c) in constraints.iter().enumerate() {
            let least = c.from.map_or(0.0, |f| start[f]) + c.weight;
            // Relative slack: rounding of long sums must not count as a push.
            if least > start[c.to] + 1e-12 * (1.0 + least.abs()) {
                start[c.to] = least;
                pushed.push(i);
            }
        }
        if pushed.is_empty() {
            return Ok(Outcome::Timed(times(&chains, &start)));
        }
    }
    // A positive cycle: rest before every node whose order still pushed.
    let mut splits: Vec<(usize, usize)> = pushed
        .iter()
        .filter_map(|&i| constraints[i].node)
        // Rest before the move that starts the node: a move's own first visit, for a hold
        // (whose start is its arrival) the visit the move into it departs from.
        .map(|(r, n)| match routes[r].kind(n) {
            NodeKind::Move(k) => (r, k),
            NodeKind::Hold(k) => (r, k - 1),
        })
        .filter(|&(r, k)| !rest[r][k])
        .collect();
    splits.sort_unstable();
    splits.dedup();
    if splits.is_empty() {
        return Err(Error::NoSolution("internal: the order of the flight's regions has a cycle".into()));
    }
    Ok(Outcome::Split(splits))
}

fn times(chains: &[Chain], start: &[f64]) -> Timing {
    let at = |a: &Anchor| a.stretch.map_or(0.0, |s| start[s]) + a.offset;
    Timing { times: chains.iter().map(|c| c.starts.iter().map(at).collect()).collect() }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(cells: &[[i64; 3]]) -> Route {
        let mut schedule = cells.to_vec();
        schedule.push(*cells.last().unwrap());
        Route::of(&schedule, 0).unwrap()
    }

    fn key_of(routes: &[Route]) -> impl Fn(NodeId) -> (f64, usize, usize) + '_ {
        move |(r, n)| {
            let (s, e) = routes[r].plan_interval(n);
            (if e.is_infinite() { f64::INFINITY } else { s + e }, 0, r)
        }
    }

    /// Start of the hold at each visit and of each move (its first part), per robot.
    fn visits_and_moves(t: &Timing, route: &Route, r: usize) -> (Vec<f64>, Vec<f64>) {
        let holds = (0..route.cells.len()).map(|k| t.start((r, route.hold_node(k)))).collect();
        let moves = (0..route.moves()).map(|k| t.start((r, route.move_node(k, 0)))).collect();
        (holds, moves)
    }

    #[test]
    fn a_robot_alone_flies_its_moves_back_to_back_its_parts_in_equal_shares() {
        let routes = vec![line(&[[0, 0, 0], [1, 0, 0], [2, 0, 0]])];
        let moves = vec![vec![1.0, 2.0]];
        let rest = vec![vec![true, false, true]];
        let Outcome::Timed(t) = earliest(&routes, &moves, &rest, &[], &key_of(&routes), &Stop::never()).unwrap() else {
            panic!("split")
        };
        assert_eq!(visits_and_moves(&t, &routes[0], 0), (vec![0.0, 1.0, 3.0], vec![0.0, 1.0]));
        let parts = routes[0].parts;
        for j in 0..parts {
            assert!((t.start((0, routes[0].move_node(1, j))) - (1.0 + 2.0 * j as f64 / parts as f64)).abs() < 1e-12);
        }
    }

    #[test]
    fn an_order_into_the_middle_of_a_stretch_delays_its_start_not_a_stop() {
        // Robot 1's second move may start only once robot 0's first move has ended at 5 s:
        // robot 1 leaves later and flies through its middle visit.
        let routes = vec![line(&[[0, 0, 0], [1, 0, 0]]), line(&[[0, 5, 0], [1, 5, 0], [2, 5, 0]])];
        let moves = vec![vec![5.0], vec![1.0, 1.0]];
        let rest = vec![vec![true, true], vec![true, false, true]];
        let (last, first) = ((0, routes[0].move_node(0, routes[0].parts - 1)), (1, routes[1].move_node(1, 0)));
        let edges = vec![(last, first)];
        let Outcome::Timed(t) = earliest(&routes, &moves, &rest, &edges, &key_of(&routes), &Stop::never()).unwrap()
        else {
            panic!("split")
        };
        assert_eq!(visits_and_moves(&t, &routes[1], 1), (vec![0.0, 5.0, 6.0], vec![4.0, 5.0]));
        assert!(t.end(last) <= t.start(first));
    }

    #[test]
    fn a_cycle_of_rigid_stretches_asks_for_a_rest() {
        // Robot 0's second move waits for robot 1's first, robot 1's second for robot 0's
        // second (the nodes' order b0, a0, a1, b1 has no cycle): rigid stretches cannot be
        // timed, both robots must rest at their middle visit, and then can.
        let routes = vec![line(&[[0, 0, 0], [1, 0, 0], [2, 0, 0]]), line(&[[0, 5, 0], [1, 5, 0], [2, 5, 0]])];
        let moves = vec![vec![3.0, 1.0], vec![3.0, 1.0]];
        let mut rest = vec![vec![true, false, true], vec![true, false, true]];
        let (first, last) =
            (|k: usize| routes[0].move_node(k, 0), |k: usize| routes[0].move_node(k, routes[0].parts - 1));
        let edges = vec![((1, last(0)), (0, first(1))), ((0, last(1)), (1, first(1)))];
        let key = key_of(&routes);
        let got = earliest(&routes, &moves, &rest, &edges, &key, &Stop::never()).unwrap();
        let Outcome::Split(splits) = got else { panic!("timed a positive cycle") };
        assert_eq!(splits, vec![(0, 1), (1, 1)]);
        for (r, k) in splits {
            rest[r][k] = true;
        }
        let Outcome::Timed(t) = earliest(&routes, &moves, &rest, &edges, &key, &Stop::never()).unwrap() else {
            panic!("split again")
        };
        assert_eq!(visits_and_moves(&t, &routes[0], 0), (vec![0.0, 3.0, 4.0], vec![0.0, 3.0]));
        assert_eq!(visits_and_moves(&t, &routes[1], 1), (vec![0.0, 3.0, 5.0], vec![0.0, 4.0]));
    }
}
