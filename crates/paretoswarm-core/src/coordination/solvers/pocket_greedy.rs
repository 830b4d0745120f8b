//! `lg2`: the seed's "left greedy 2.0" (§3.3 end, §3.4 end). On the lower-convexified
//! projections, every step advances a maximal set of robots, taken in robot order ("left"
//! first); where no robot can advance the state is a pocket: it is marked as a virtual
//! point obstacle of the n-dimensional space and the search steps back one state. The
//! seed stored pocket marks in every projection, which blocks more than the pocket for
//! n ≥ 3; here they are a set of n-dimensional states. The result is monotone and valid but
//! not always of minimal makespan, and the greedy can fail where only backing up robots
//! helps: `auto` falls back to `exact` then.

use rustc_hash::FxHashSet;

use super::compact::compact;
use super::limits::{check_endpoints, check_limits};
use super::{merge_groups, step_free, straight, Coordination, SolveOptions, SolveStats};
use crate::coordination::convexify::lower_convexify;
use crate::coordination::projection::Projections;
use crate::error::{Error, Result};

/// A monotone coordination by greedy advance with backtracking out of pockets.
pub fn solve_greedy(proj: &Projections, options: &SolveOptions) -> Result<Coordination> {
    check_endpoints(proj)?;
    let convex = proj.map_pairs(lower_convexify);
    if let Some(((a, b), _)) = convex.pairs.iter().find(|(_, s)| s.blocked(0, 0)) {
        return Err(Error::NoSolution(format!(
            "no monotone coordination: robots #{a} and #{b} deadlock whatever their order"
        )));
    }
    let mut parts = Vec::new();
    for group in proj.independent_groups() {
        let c = if group.len() == 1 {
            Coordination { states: straight(&[proj.lens[group[0]]]), stats: SolveStats::default() }
        } else {
            greedy(&proj.subset(&group), &convex.subset(&group), options)?
        };
        parts.push((group, c));
    }
    let mut c = merge_groups(proj.robots(), parts, "lg2");
    compact(proj, &mut c.states, &options.stop);
    Ok(c)
}

fn greedy(raw: &Projections, convex: &Projections, options: &SolveOptions) -> Result<Coordination> {
    let goal = raw.goal();
    let mut path = vec![vec![0u32; raw.robots()]];
    let mut pockets: FxHashSet<Vec<u32>> = FxHashSet::default();
    let mut stats = SolveStats { solver: "lg2", groups: 1, ..SolveStats::default() };
    while let Some(x) = path.last() {
        if *x == goal {
            return Ok(Coordination { states: path, stats });
        }
        stats.expanded += 1;
        check_limits(&stats, options)?;
        match advance(raw, convex, x, &pockets) {
            Some(y) => path.push(y),
            None => {
                let pocket = path.pop().expect("path is not empty");
                pockets.insert(pocket);
                stats.backtracks += 1;
            }
        }
    }
    Err(Error::NoSolution("no monotone coordination found: the greedy backtracked to the start".into()))
}

/// The greedy's next state from `x`: robots in order, each advanced when that keeps the
/// state free in every convexified projection (and the step free of conflicts). When the
/// result is a marked pocket, the last robot chosen is left out and the choice is redone.
pub(crate) fn advance(
    raw: &Projections,
    convex: &Projections,
    x: &[u32],
    pockets: &FxHashSet<Vec<u32>>,
) -> Option<Vec<u32>> {
    let n = x.len();
    let mut excluded = vec![false; n];
    loop {
        let mut y = x.to_vec();
        let mut last = None;
        for r in 0..n {
            if excluded[r] || x[r] + 1 >= raw.lens[r] {
                continue;
            }
            y[r] = x[r] + 1;
            let free = convex.partners[r].iter().all(|&(s, pair)| !convex.pair_blocked(pair, r, y[r], y[s]))
                && raw.partners[r].iter().all(|&(s, pair)| step_free(raw, pair, r, (x[r], y[r]), (x[s], y[s])));
            if free {
                last = Some(r);
            } else {
                y[r] = x[r];
            }
        }
        let r = last?;
        if !pockets.contains(&y) {
            return Some(y);
        }
        excluded[r] = true;
    }
}
