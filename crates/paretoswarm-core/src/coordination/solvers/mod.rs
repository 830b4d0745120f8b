//! Solvers of the coordination space: each takes the projections of one instance and
//! returns a coordination, the joint index state at every time step (seed §3.3–3.4).
//!
//! The model: robot r's index x_r ∈ [0, len_r − 1] moves by −1, 0 or +1 per step, all robots
//! at once. A state is free when no two robots conflict at rest, a step when their moves do
//! not conflict either — both as the [`crate::collision::CollisionModel`] decides.

pub mod compact;
pub mod critical_events;
pub mod exact;
pub mod left_greedy;
mod limits;
pub mod pocket_greedy;
pub mod prioritized;

use crate::coordination::projection::Projections;
use crate::stop::Stop;

/// Limits shared by the solvers (the collision model comes with the projections).
#[derive(Debug, Clone)]
pub struct SolveOptions {
    /// Give up (with `LimitReached`) after this much work: for `exact` expanded plus
    /// generated states (every successor enumerated counts), for the greedy solvers steps.
    pub max_work: u64,
    /// Give up (with `LimitReached`) at its deadline or once it is cancelled.
    pub stop: Stop,
    /// `exact` only: robots never back up (the reference path of `lg`).
    pub monotone: bool,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions { max_work: 1_000_000_000, stop: Stop::never(), monotone: false }
    }
}

/// What a solver did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SolveStats {
    pub solver: &'static str,
    pub expanded: u64,
    /// Successors enumerated (exact).
    pub generated: u64,
    /// Backtracks of the greedy solver (pockets marked).
    pub backtracks: u64,
    /// Number of independent robot groups solved separately.
    pub groups: usize,
}

/// A coordination: `states[t][r]` is robot r's path index at time t; `states[0]` is all
/// zeros and the last state is every path's end.
#[derive(Debug, Clone, PartialEq)]
pub struct Coordination {
    pub states: Vec<Vec<u32>>,
    pub stats: SolveStats,
}

impl Coordination {
    /// Number of steps (the makespan).
    pub fn makespan(&self) -> usize {
        self.states.len().saturating_sub(1)
    }
}

/// True when robots r (moving `(xr, yr)`: from index xr to yr) and s (moving `(xs, ys)`) may
/// make this step together: the end state is free and the collision model finds no conflict
/// in the two moves (abstract spaces without paths: no swap, read in index space).
pub(crate) fn step_free(proj: &Projections, pair: usize, r: usize, (xr, yr): (u32, u32), (xs, ys): (u32, u32)) -> bool {
    if proj.pair_blocked(pair, r, yr, ys) {
        return false;
    }
    if xr == yr || xs == ys {
        return true;
    }
    if let Some(geometry) = &proj.geometry {
        let ((a, b), _) = proj.pairs[pair];
        let s = if a == r { b } else { a };
        return !geometry.moves_conflict(r, (xr, yr), s, (xs, ys));
    }
    !(proj.pair_blocked(pair, r, yr, xs) && proj.pair_blocked(pair, r, xr, ys))
}

/// Merge coordinations of disjoint robot groups into one of `n` robots: each group's states
/// are padded with its final state up to the longest.
pub(crate) fn merge_groups(n: usize, parts: Vec<(Vec<usize>, Coordination)>, solver: &'static str) -> Coordination {
    let steps = parts.iter().map(|(_, c)| c.states.len()).max().unwrap_or(1);
    let mut states = vec![vec![0u32; n]; steps];
    let mut stats = SolveStats { solver, groups: parts.len(), ..SolveStats::default() };
    for (robots, c) in parts {
        for (t, state) in states.iter_mut().enumerate() {
            let src = &c.states[t.min(c.states.len() - 1)];
            for (k, &r) in robots.iter().enumerate() {
                state[r] = src[k];
            }
        }
        stats.expanded += c.stats.expanded;
        stats.generated += c.stats.generated;
        stats.backtracks += c.stats.backtracks;
    }
    Coordination { states, stats }
}

/// The coordination of robots that meet nobody: everyone walks straight to the end.
pub(crate) fn straight(lens: &[u32]) -> Vec<Vec<u32>> {
    let steps = lens.iter().map(|&l| l as usize).max().unwrap_or(1).max(1);
    (0..steps).map(|t| lens.iter().map(|&l| (t as u32).min(l - 1)).collect()).collect()
}
