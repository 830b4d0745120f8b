//! When each node of each robot starts: a linear program over the nodes' boundary times
//! (solved by Clarabel), MAPF-POST's simple temporal network (Hönig et al., "Multi-Agent
//! Path Finding with Kinematic Constraints", ICAPS 2016) with the regions' order as its
//! precedence constraints. Moves last at least their solo flying time (a speed profile along
//! the route under the limits, stopping where the route rests or turns back); holds at
//! least nothing. The program minimises the sum of arrivals and the makespan, and — so that
//! smooth pieces exist for the times it returns — changes of duration between neighbouring
//! moves and stops where the route was not going to rest.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, SupportedConeT,
};

use super::route::{NodeId, Route};
use super::Limits;
use crate::error::{Error, Result};
use crate::stop::Stop;

/// Seconds a piece between junction speeds `v0`, `v1` over `length` metres takes at
/// acceleration `a` and speed `v`, accelerating first (a trapezoid).
fn piece_time(length: f64, v0: f64, v1: f64, v: f64, a: f64) -> f64 {
    let peak = ((2.0 * a * length + v0 * v0 + v1 * v1) / 2.0).sqrt().min(v);
    let ramps = (peak * peak - v0 * v0) / (2.0 * a) + (peak * peak - v1 * v1) / (2.0 * a);
    (peak - v0) / a + (peak - v1) / a + (length - ramps).max(0.0) / peak
}

/// Shortest durations of a route's moves flown alone: junction speeds are the limit on a
/// straight run, what a turn of radius `turn_radius[k]` allows at the acceleration limit at
/// a turn, 0 at a rest (`rest[k]`, visits) or where the route turns back; then forward and
/// backward passes at a reduced acceleration leave room for the jerk limit and the corridor.
pub fn solo_durations(
    route: &Route,
    lengths: &[f64],
    turn_radius: &[f64],
    rest: &[bool],
    limits: &Limits,
    slack: f64,
) -> Vec<f64> {
    let m = route.moves();
    if m == 0 {
        return vec![];
    }
    // Room for the jerk limit (the profile's ramps are instantaneous) and the corridors.
    let a = 0.4 * limits.a_max;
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
    (0..m).map(|k| slack * piece_time(lengths[k], v[k], v[k + 1], limits.v_max, a)).collect()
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

/// Weights of the timing program's objective (per second).
const MAKESPAN_WEIGHT: f64 = 1.0;
const SMOOTH_WEIGHT: f64 = 0.2;
const STOP_WEIGHT: f64 = 0.5;
/// Largest ratio of the stretches of two neighbouring moves where the flight does not rest.
const STRETCH: f64 = 1.25;

/// The timing program (see the module text). `min_move[r][k]`: shortest duration of move
/// k; `rest[r][k]`: visit k is a resting visit (a stop there costs nothing extra).
pub fn solve(
    routes: &[Route],
    min_move: &[Vec<f64>],
    rest: &[Vec<bool>],
    edges: &[(NodeId, NodeId)],
    stop: &Stop,
) -> Result<Timing> {
    // Variables: per robot its boundary times t_1 ..= t_{2m} (t_0 = 0), then one absolute
    // value per junction between moves, then the makespan.
    let mut offset = vec![0usize; routes.len() + 1];
    for (r, route) in routes.iter().enumerate() {
        offset[r + 1] = offset[r] + route.nodes() - 1;
    }
    let times = offset[routes.len()];
    let junctions: Vec<(usize, usize)> =
        routes.iter().enumerate().flat_map(|(r, route)| (1..route.moves()).map(move |k| (r, k))).collect();
    let makespan = times + junctions.len();
    let n = makespan + 1;
    let var = |r: usize, boundary: usize| -> Option<usize> { (boundary > 0).then(|| offset[r] + boundary - 1) };
    let mut rows: Vec<Vec<(usize, f64)>> = Vec::new();
    let mut rhs: Vec<f64> = Vec::new();
    // a·x ≤ b, as Clarabel's A x + s = b, s ≥ 0.
    let mut le = |terms: Vec<(Option<usize>, f64)>, b: f64| {
        rows.push(terms.into_iter().filter_map(|(v, c)| v.map(|v| (v, c))).collect());
        rhs.push(b);
    };
    for (r, route) in routes.iter().enumerate() {
        for node in 0..route.nodes() - 1 {
            let least = if node % 2 == 1 { min_move[r][node / 2] } else { 0.0 };
            // t_node − t_{node+1} ≤ −least
            le(vec![(var(r, node), 1.0), (var(r, node + 1), -1.0)], -least);
        }
        le(vec![(var(r, route.nodes() - 1), 1.0), (Some(makespan), -1.0)], 0.0);
    }
    if std::env::var("PS_DEBUG_EDGES").is_ok() {
        for &((a, na), (b, nb)) in edges {
            eprintln!("edge {a}:{na} {:?} -> {b}:{nb} {:?}", routes[a].plan_interval(na), routes[b].plan_interval(nb));
        }
    }
    for &((a, na), (b, nb)) in edges {
        // end of (a, na) = t_{na+1} ≤ start of (b, nb) = t_nb
        le(vec![(var(a, na + 1), 1.0), (var(b, nb), -1.0)], 0.0);
    }
    // Where the flight does not rest, neighbouring moves are stretched alike: their
    // durations over their least differ by at most STRETCH (the flight stays a slowly
    // time-scaled copy of the solo profile, which smooth pieces can follow). Holds keep the
    // program feasible whatever the order asks.
    for &(r, k) in &junctions {
        if rest[r][k] {
            continue;
        }
        let (m0, m1) = (min_move[r][k - 1], min_move[r][k]);
        let (d1, d0) =
            ([(var(r, 2 * k + 2), 1.0), (var(r, 2 * k + 1), -1.0)], [(var(r, 2 * k), 1.0), (var(r, 2 * k - 1), -1.0)]);
        // d_k · m0 ≤ STRETCH · d_{k−1} · m1, and the other way round
        let scaled = |terms: [(Option<usize>, f64); 2], c: f64| terms.map(|(v, x)| (v, x * c));
        le([scaled(d1, m0), scaled(d0, -STRETCH * m1)].concat(), 0.0);
        le([scaled(d0, m1), scaled(d1, -STRETCH * m0)].concat(), 0.0);
    }
    for (j, &(r, k)) in junctions.iter().enumerate() {
        // |d_k − d_{k−1}| ≤ u_j with d_k = t_{2k+2} − t_{2k+1}, d_{k−1} = t_{2k} − t_{2k−1}
        let u = Some(times + j);
        let diff =
            [(var(r, 2 * k + 2), 1.0), (var(r, 2 * k + 1), -1.0), (var(r, 2 * k), -1.0), (var(r, 2 * k - 1), 1.0)];
        le(diff.iter().copied().chain([(u, -1.0)]).collect(), 0.0);
        le(diff.iter().map(|&(v, c)| (v, -c)).chain([(u, -1.0)]).collect(), 0.0);
    }
    let mut q = vec![0.0; n];
    for (r, route) in routes.iter().enumerate() {
        if let Some(v) = var(r, route.nodes() - 1) {
            q[v] += 1.0;
        }
        for k in 1..route.moves() {
            if !rest[r][k] {
                // a stop at a visit that was not going to rest: t_{2k+1} − t_{2k}
                if let Some(v) = var(r, 2 * k + 1) {
                    q[v] += STOP_WEIGHT;
                }
                if let Some(v) = var(r, 2 * k) {
                    q[v] -= STOP_WEIGHT;
                }
            }
        }
    }
    for j in 0..junctions.len() {
        q[times + j] = SMOOTH_WEIGHT;
    }
    q[makespan] = MAKESPAN_WEIGHT * routes.len().max(1) as f64;
    let x = solve_lp(n, &rows, &rhs, &q, stop)?;
    let mut out: Vec<Vec<f64>> = routes
        .iter()
        .enumerate()
        .map(|(r, route)| (0..route.nodes()).map(|b| var(r, b).map_or(0.0, |v| x[v].max(0.0))).collect())
        .collect();
    repair(&mut out, routes, min_move, edges)?;
    Ok(Timing { times: out })
}

fn solve_lp(n: usize, rows: &[Vec<(usize, f64)>], rhs: &[f64], q: &[f64], stop: &Stop) -> Result<Vec<f64>> {
    let (mut ri, mut ci, mut vi) = (Vec::new(), Vec::new(), Vec::new());
    for (i, row) in rows.iter().enumerate() {
        for &(c, v) in row {
            ri.push(i);
            ci.push(c);
            vi.push(v);
        }
    }
    let a = CscMatrix::new_from_triplets(rows.len(), n, ri, ci, vi);
    let p = CscMatrix::<f64>::zeros((n, n));
    let cones: Vec<SupportedConeT<f64>> = vec![NonnegativeConeT(rows.len())];
    let mut settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        .build()
        .map_err(|e| Error::InvalidInput(format!("{e:?}")))?;
    if let Some(left) = stop.remaining() {
        settings.time_limit = left.as_secs_f64().max(1e-3);
    }
    let mut solver = DefaultSolver::new(&p, q, &a, rhs, &cones, settings)
        .map_err(|e| Error::InvalidInput(format!("the timing program could not be set up: {e:?}")))?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(solver.solution.x.clone()),
        SolverStatus::MaxTime => Err(Error::LimitReached("the timing of the flight reached the time limit".into())),
        other => Err(Error::NoSolution(format!("the flight's timing program has no solution ({other:?})"))),
    }
}

/// Makes the program's times satisfy every constraint exactly (an interior-point solution
/// holds them to about 1e-8): boundaries are pushed later, never earlier, until each chain
/// keeps its least durations and every ordered pair its order (a few passes in practice).
fn repair(times: &mut [Vec<f64>], routes: &[Route], min_move: &[Vec<f64>], edges: &[(NodeId, NodeId)]) -> Result<()> {
    let mut by_after: Vec<Vec<(usize, usize, usize)>> = routes.iter().map(|r| Vec::with_capacity(r.nodes())).collect();
    for &((a, na), (b, nb)) in edges {
        by_after[b].push((nb, a, na));
    }
    for _ in 0..=times.iter().map(Vec::len).sum::<usize>() {
        let mut changed = false;
        for r in 0..routes.len() {
            for node in 0..routes[r].nodes() {
                let mut t = times[r][node];
                if node > 0 {
                    let least = if (node - 1) % 2 == 1 { min_move[r][(node - 1) / 2] } else { 0.0 };
                    t = t.max(times[r][node - 1] + least);
                }
                for &(nb, a, na) in &by_after[r] {
                    if nb == node {
                        t = t.max(times[a][na + 1]);
                    }
                }
                if t > times[r][node] {
                    times[r][node] = t;
                    changed = true;
                }
            }
        }
        if !changed {
            return Ok(());
        }
    }
    Err(Error::NoSolution("the order of the flight's regions has a cycle".into()))
}
