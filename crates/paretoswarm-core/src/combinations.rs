//! m candidate paths per robot (seed §3.5): choose one path per robot so that the
//! coordination's makespan is minimal, by branch and bound over the combinations.
//!
//! Lower bound of a combination: the largest of (a) every chosen path's length and (b) the
//! exact two-robot makespan of every pair of chosen paths that share a cell — computed once
//! per pair of candidates (n(n−1)/2·m² small searches at most, only for candidates that
//! meet). The seed's "Euclidean" bound int(√Σ|P_r|²) is not a lower bound and pruned better
//! combinations away; (a) and (b) are. Combinations are visited best bound first (a best-
//! first search over partial choices, robots in order), evaluated in parallel batches, and
//! the search stops when no remaining combination's bound is below the best makespan found.

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::time::Instant;

use rayon::prelude::*;
use rustc_hash::{FxHashMap, FxHashSet};

use crate::astar::Path;
use crate::error::{invalid, Error, Result};
use crate::projection::Projections;
use crate::schedule::costs;
use crate::solver::exact::solve_exact;
use crate::solver::greedy::solve_greedy;
use crate::solver::{Coordination, SolveOptions};

/// Which coordination solver evaluates a combination.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SolverKind {
    /// A* over the coordination space: minimal makespan.
    Exact,
    /// Greedy with backtracking out of pockets: fast, monotone, not always minimal.
    Lg2,
    /// `exact` within `auto_budget` expansions, else `lg2`, else `exact` without the budget.
    #[default]
    Auto,
}

/// Options of [`plan_combinations`].
#[derive(Debug, Clone)]
pub struct PlanOptions {
    pub solver: SolverKind,
    pub solve: SolveOptions,
    /// Expansions `auto` allows `exact` before it switches to `lg2`.
    pub auto_budget: u64,
    /// Robot names, for error messages.
    pub names: Vec<String>,
}

impl Default for PlanOptions {
    fn default() -> Self {
        PlanOptions {
            solver: SolverKind::Auto,
            solve: SolveOptions::default(),
            auto_budget: 200_000,
            names: Vec::new(),
        }
    }
}

/// What the combination search did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CombinationStats {
    /// Π_r (candidates of r).
    pub total: f64,
    /// Combinations whose coordination was searched.
    pub evaluated: u64,
    /// Combinations never searched: bound too high, or a pair that cannot be coordinated.
    pub pruned: f64,
    /// Pairs of candidate paths whose two-robot makespan was computed.
    pub pair_searches: u64,
    /// Lower bound of the best combination's makespan over all combinations.
    pub lower_bound: usize,
    /// True when the makespan is proven minimal over all combinations.
    pub proven_optimal: bool,
    /// Solvers that produced the evaluated coordinations ("exact", "lg2", ...).
    pub solvers_used: Vec<&'static str>,
}

/// The chosen path of every robot, its coordination and the search statistics.
#[derive(Debug, Clone)]
pub struct CombinationResult {
    pub choice: Vec<usize>,
    pub coordination: Coordination,
    pub stats: CombinationStats,
}

/// Coordinate one combination of paths with `options.solver`.
pub fn solve_paths(paths: &[Path], options: &PlanOptions) -> Result<Coordination> {
    let proj = Projections::build(paths);
    match options.solver {
        SolverKind::Exact => solve_exact(&proj, &options.solve),
        SolverKind::Lg2 => solve_greedy(&proj, &options.solve),
        SolverKind::Auto => {
            let budget = SolveOptions { max_expansions: options.auto_budget, ..options.solve };
            match solve_exact(&proj, &budget) {
                Err(Error::LimitReached(_)) => match solve_greedy(&proj, &options.solve) {
                    Ok(c) => Ok(c),
                    Err(Error::LimitReached(m)) => Err(Error::LimitReached(m)),
                    Err(_) => solve_exact(&proj, &options.solve).map(|mut c| {
                        c.stats.solver = "exact (after lg2 failed)";
                        c
                    }),
                },
                other => other,
            }
        }
    }
}

type PairKey = (usize, usize, usize, usize); // (robot a, candidate of a, robot b, candidate of b), a < b

/// Pairs of candidates (of different robots) that share at least one cell.
fn meeting_candidates(candidates: &[Vec<Path>]) -> Vec<PairKey> {
    let mut visits: FxHashMap<u32, Vec<(usize, usize)>> = FxHashMap::default();
    for (r, cands) in candidates.iter().enumerate() {
        for (c, path) in cands.iter().enumerate() {
            let mut seen = FxHashSet::default();
            for &cell in path {
                if seen.insert(cell) {
                    visits.entry(cell).or_default().push((r, c));
                }
            }
        }
    }
    let mut keys = FxHashSet::default();
    for list in visits.values() {
        for (k, &(ra, ca)) in list.iter().enumerate() {
            for &(rb, cb) in &list[k + 1..] {
                match ra.cmp(&rb) {
                    Ordering::Less => keys.insert((ra, ca, rb, cb)),
                    Ordering::Greater => keys.insert((rb, cb, ra, ca)),
                    Ordering::Equal => false,
                };
            }
        }
    }
    let mut keys: Vec<_> = keys.into_iter().collect();
    keys.sort_unstable();
    keys
}

/// Exact two-robot makespans of meeting candidate pairs (`None`: they cannot be
/// coordinated). A pair whose search exceeds the budget gets no entry (no bound).
fn pair_bounds(candidates: &[Vec<Path>], options: &PlanOptions) -> FxHashMap<PairKey, Option<usize>> {
    let keys = meeting_candidates(candidates);
    let budget = SolveOptions { max_expansions: options.auto_budget, ..options.solve };
    let results: Vec<(PairKey, Option<Option<usize>>)> = keys
        .par_iter()
        .map(|&(a, ca, b, cb)| {
            let paths = [candidates[a][ca].clone(), candidates[b][cb].clone()];
            let bound = match solve_exact(&Projections::build(&paths), &budget) {
                Ok(c) => Some(Some(c.makespan())),
                Err(Error::NoSolution(_)) => Some(None),
                Err(_) => None,
            };
            ((a, ca, b, cb), bound)
        })
        .collect();
    results.into_iter().filter_map(|(k, b)| b.map(|b| (k, b))).collect()
}

#[derive(Debug, Clone, PartialEq, Eq)]
struct Partial {
    bound: usize,
    choice: Vec<u8>,
}

impl Ord for Partial {
    /// Max-heap: lowest bound first, then the most robots chosen, then lexicographic choice.
    fn cmp(&self, o: &Self) -> Ordering {
        o.bound.cmp(&self.bound).then(self.choice.len().cmp(&o.choice.len())).then(o.choice.cmp(&self.choice))
    }
}
impl PartialOrd for Partial {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// The best combination of candidate paths (one list per robot, each non-empty).
pub fn plan_combinations(candidates: &[Vec<Path>], options: &PlanOptions) -> Result<CombinationResult> {
    if candidates.is_empty() || candidates.iter().any(|c| c.is_empty() || c.len() > 255) {
        return invalid("every robot needs between 1 and 255 candidate paths");
    }
    let n = candidates.len();
    let steps = |r: usize, c: usize| candidates[r][c].len() - 1;
    let pairs = pair_bounds(candidates, options);
    let mut stats = CombinationStats {
        total: candidates.iter().map(|c| c.len() as f64).product(),
        pair_searches: pairs.len() as u64,
        ..CombinationStats::default()
    };
    // rest[k]: bound contributed by robots k.. whatever they choose.
    let mut rest = vec![0usize; n + 1];
    for r in (0..n).rev() {
        rest[r] = rest[r + 1].max((0..candidates[r].len()).map(|c| steps(r, c)).min().unwrap_or(0));
    }
    let mut heap = BinaryHeap::from([Partial { bound: rest[0], choice: Vec::new() }]);
    let mut best: Option<(usize, usize, Vec<u8>, Coordination)> = None;
    let batch_size = 2 * rayon::current_num_threads().max(1);
    let mut first_error: Option<Error> = None;
    let mut finished = false;
    let mut lower_bound = None;
    while !finished {
        let mut batch: Vec<Partial> = Vec::new();
        while batch.len() < batch_size {
            let Some(top) = heap.pop() else {
                finished = true;
                break;
            };
            lower_bound.get_or_insert(top.bound);
            if best.as_ref().is_some_and(|b| top.bound >= b.0) {
                finished = true;
                break;
            }
            if top.choice.len() == n {
                batch.push(top);
                continue;
            }
            let r = top.choice.len();
            for c in 0..candidates[r].len() {
                let mut bound = top.bound.max(steps(r, c)).max(rest[r + 1]);
                let mut feasible = true;
                for (s, &cs) in top.choice.iter().enumerate() {
                    match pairs.get(&(s, cs as usize, r, c)) {
                        Some(Some(t)) => bound = bound.max(*t),
                        Some(None) => feasible = false,
                        None => {}
                    }
                }
                if feasible {
                    let mut choice = top.choice.clone();
                    choice.push(c as u8);
                    heap.push(Partial { bound, choice });
                }
            }
        }
        if batch.is_empty() {
            break;
        }
        if let Some(deadline) = options.solve.deadline {
            if Instant::now() >= deadline && best.is_some() {
                break;
            }
        }
        let results: Vec<Result<Coordination>> = batch
            .par_iter()
            .map(|p| {
                let paths: Vec<Path> =
                    p.choice.iter().enumerate().map(|(r, &c)| candidates[r][c as usize].clone()).collect();
                solve_paths(&paths, options)
            })
            .collect();
        for (p, result) in batch.into_iter().zip(results) {
            stats.evaluated += 1;
            match result {
                Ok(c) => {
                    let lens: Vec<u32> =
                        p.choice.iter().enumerate().map(|(r, &k)| candidates[r][k as usize].len() as u32).collect();
                    let k = costs(&c, &lens);
                    if !stats.solvers_used.contains(&c.stats.solver) {
                        stats.solvers_used.push(c.stats.solver);
                    }
                    let better = best.as_ref().is_none_or(|b| (k.makespan, k.sum_of_costs) < (b.0, b.1));
                    if better {
                        best = Some((k.makespan, k.sum_of_costs, p.choice, c));
                    }
                }
                Err(e @ Error::LimitReached(_)) => {
                    first_error.get_or_insert(e);
                    finished = true;
                }
                Err(e) => {
                    first_error.get_or_insert(e);
                }
            }
        }
    }
    let exhausted = heap.is_empty() || best.as_ref().is_some_and(|b| heap.peek().is_some_and(|t| t.bound >= b.0));
    match best {
        Some((makespan, _, choice, coordination)) => {
            let all_exact = stats.solvers_used.iter().all(|s| s.starts_with("exact"));
            let global_bound = lower_bound.unwrap_or(0);
            stats.proven_optimal = makespan <= global_bound || (all_exact && exhausted && first_error.is_none());
            stats.lower_bound = if stats.proven_optimal { makespan } else { global_bound.min(makespan) };
            stats.pruned = (stats.total - stats.evaluated as f64).max(0.0);
            Ok(CombinationResult { choice: choice.into_iter().map(usize::from).collect(), coordination, stats })
        }
        None => Err(first_error.unwrap_or_else(|| explain_infeasible(candidates, &pairs, &options.names))),
    }
}

fn robot_name(names: &[String], r: usize) -> String {
    names.get(r).cloned().unwrap_or_else(|| format!("#{r}"))
}

/// Why no combination can be coordinated: a pair of robots that fails on every pair of
/// their candidates, with the facts that hold for all of those candidates.
fn explain_infeasible(candidates: &[Vec<Path>], pairs: &FxHashMap<PairKey, Option<usize>>, names: &[String]) -> Error {
    let n = candidates.len();
    for a in 0..n {
        for b in a + 1..n {
            let all_fail = (0..candidates[a].len())
                .all(|ca| (0..candidates[b].len()).all(|cb| matches!(pairs.get(&(a, ca, b, cb)), Some(None))));
            if !all_fail {
                continue;
            }
            let (na, nb) = (robot_name(names, a), robot_name(names, b));
            let mut facts = Vec::new();
            for (x, y, nx, ny) in [(a, b, &na, &nb), (b, a, &nb, &na)] {
                for (what, cell) in [("goal", *candidates[y][0].last().unwrap()), ("start", candidates[y][0][0])] {
                    if candidates[x].iter().all(|p| p.contains(&cell)) {
                        facts.push(format!("the path of {nx} passes through the {what} of {ny} in every candidate"));
                    }
                }
            }
            let why = if facts.is_empty() { String::new() } else { format!(": {}", facts.join("; ")) };
            return Error::NoSolution(format!(
                "{na} and {nb} cannot be coordinated on any of their candidate paths{why}"
            ));
        }
    }
    Error::NoSolution("no combination of candidate paths can be coordinated".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_detour_beats_a_head_on_corridor() {
        // Corridor 0-1-2-3-4 plus a bypass 1-5-6-7-3 for robot 0; robot 1 goes 4 -> 0.
        let r0 = vec![vec![0, 1, 2, 3, 4], vec![0, 1, 5, 6, 7, 3, 4]];
        let r1 = vec![vec![4, 3, 2, 1, 0]];
        let options =
            PlanOptions { solver: SolverKind::Exact, names: vec!["a".into(), "b".into()], ..PlanOptions::default() };
        let err = plan_combinations(&[r0[..1].to_vec(), r1.clone()], &options).unwrap_err();
        assert!(err.to_string().starts_with("a and b cannot be coordinated"), "{err}");
        let result = plan_combinations(&[r0, r1], &options).unwrap();
        assert_eq!(result.choice, vec![1, 0]);
        assert!(result.stats.proven_optimal);
        assert_eq!(result.stats.total, 2.0);
    }
}
