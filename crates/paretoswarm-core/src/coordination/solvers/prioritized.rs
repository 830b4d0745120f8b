//! `pp`: prioritized velocity tuning on fixed paths (Erdmann & Lozano-Pérez 1987; for
//! fixed paths, e.g. Kant & Zucker 1986): robots in a priority order (see
//! `priority_order`) each get the earliest timing along their own path that avoids the robots already timed,
//! which then stay at their goals. One robot's timing is a breadth-first search over
//! (path index, time) with moves −1, 0, +1, so it scales to hundreds of robots where the
//! joint searches cannot. It is neither optimal nor complete: a robot whose start a
//! higher-priority robot passes later, or whose goal lies on a later robot's way, can make
//! it fail, and `auto` then moves on.

use super::compact::compact;
use super::limits::{check_endpoints, check_limits};
use super::{step_free, Coordination, SolveOptions, SolveStats};
use crate::coordination::projection::Projections;
use crate::error::{Error, Result};

/// Timings for every robot of `proj`, by priority.
pub fn solve_prioritized(proj: &Projections, options: &SolveOptions) -> Result<Coordination> {
    check_endpoints(proj)?;
    let n = proj.robots();
    let order = priority_order(proj);
    let mut schedules: Vec<Option<Vec<u32>>> = vec![None; n];
    let mut stats = SolveStats { solver: "pp", groups: 1, ..SolveStats::default() };
    for &r in &order {
        let timing = time_one(proj, r, &schedules, options, &mut stats)?;
        schedules[r] = Some(timing);
    }
    let schedules: Vec<Vec<u32>> = schedules.into_iter().map(|s| s.expect("every robot timed")).collect();
    let steps = schedules.iter().map(Vec::len).max().unwrap_or(1);
    let states = (0..steps).map(|t| schedules.iter().map(|s| s[t.min(s.len() - 1)]).collect()).collect();
    let mut c = Coordination { states, stats };
    compact(proj, &mut c.states, &options.stop);
    Ok(c)
}

/// Robots in an order that avoids the commonest failures: a robot whose goal lies on
/// another's path goes after it (it would block it for good), a robot whose start lies on
/// another's path goes before it (it must get out of the way first). A topological order
/// of those constraints (Kahn), longest path first among the free; where they form a cycle,
/// the longest remaining path breaks it.
fn priority_order(proj: &Projections) -> Vec<usize> {
    let n = proj.robots();
    let mut before: Vec<Vec<usize>> = vec![Vec::new(); n]; // before[a]: robots that must precede a
    for ((a, b), space) in &proj.pairs {
        let (a, b) = (*a, *b);
        let (end_a, end_b) = (proj.lens[a] - 1, proj.lens[b] - 1);
        let a_goal_on_b = !space.row(end_a).is_empty();
        let a_start_on_b = !space.row(0).is_empty();
        let b_goal_on_a = (0..proj.lens[a]).any(|i| space.blocked(i, end_b));
        let b_start_on_a = (0..proj.lens[a]).any(|i| space.blocked(i, 0));
        if a_goal_on_b || b_start_on_a {
            before[a].push(b);
        }
        if b_goal_on_a || a_start_on_b {
            before[b].push(a);
        }
    }
    let mut indegree: Vec<usize> = before.iter().map(Vec::len).collect();
    let mut after: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (a, list) in before.iter().enumerate() {
        for &b in list {
            after[b].push(a);
        }
    }
    let mut placed = vec![false; n];
    let mut order = Vec::with_capacity(n);
    while order.len() < n {
        let pick = |only_free: bool| {
            (0..n)
                .filter(|&r| !placed[r] && (!only_free || indegree[r] == 0))
                .max_by_key(|&r| (proj.lens[r], std::cmp::Reverse(r)))
        };
        let r = pick(true).or_else(|| pick(false)).expect("a robot is left");
        placed[r] = true;
        order.push(r);
        for &a in &after[r] {
            indegree[a] = indegree[a].saturating_sub(1);
        }
    }
    order
}

/// Index of `schedule` at time `t` (the goal after its end).
fn at(schedule: &[u32], t: usize) -> u32 {
    schedule[t.min(schedule.len() - 1)]
}

/// The earliest timing of robot `r` along its path that avoids the robots already timed
/// and lets it stay at its goal from its arrival on.
fn time_one(
    proj: &Projections,
    r: usize,
    schedules: &[Option<Vec<u32>>],
    options: &SolveOptions,
    stats: &mut SolveStats,
) -> Result<Vec<u32>> {
    let len = proj.lens[r];
    let end = len - 1;
    let fixed: Vec<(usize, usize, &Vec<u32>)> =
        proj.partners[r].iter().filter_map(|&(s, pair)| schedules[s].as_ref().map(|sched| (s, pair, sched))).collect();
    // From `settle` on, staying at the goal meets none of the timed robots.
    let mut settle = 0;
    for &(_, pair, sched) in &fixed {
        if proj.pair_blocked(pair, r, end, at(sched, sched.len())) {
            return Err(no_timing(r, "its goal is taken by a robot timed before it"));
        }
        if let Some(last) = (0..sched.len()).rev().find(|&t| proj.pair_blocked(pair, r, end, sched[t])) {
            settle = settle.max(last + 1);
        }
    }
    let horizon = settle + fixed.iter().map(|f| f.2.len()).max().unwrap_or(0) + 4 * len as usize + 16;
    let free = |t: usize, x: u32, y: u32| {
        fixed.iter().all(|&(_, pair, sched)| step_free(proj, pair, r, (x, y), (at(sched, t), at(sched, t + 1))))
    };
    if !fixed.iter().all(|&(_, pair, sched)| !proj.pair_blocked(pair, r, 0, at(sched, 0))) {
        return Err(no_timing(r, "it starts where a robot timed before it is"));
    }
    // parent[t][x]: the index at t − 1 from which x was first reached at t.
    let mut parent: Vec<Vec<u32>> = vec![vec![u32::MAX; len as usize]];
    parent[0][0] = 0;
    let mut frontier = vec![0u32];
    for t in 0..horizon {
        if t >= settle && parent[t][end as usize] != u32::MAX && stays(proj, r, &fixed, t) {
            return Ok(trace(&parent, t, end));
        }
        let mut next = vec![u32::MAX; len as usize];
        let mut reached = Vec::new();
        for &x in &frontier {
            for y in [x + 1, x, x.wrapping_sub(1)] {
                if y >= len || next[y as usize] != u32::MAX {
                    continue;
                }
                stats.expanded += 1;
                if free(t, x, y) {
                    next[y as usize] = x;
                    reached.push(y);
                }
            }
        }
        check_limits(stats, options)?;
        if reached.is_empty() {
            return Err(no_timing(r, "the robots timed before it leave it no way forward"));
        }
        parent.push(next);
        frontier = reached;
    }
    Err(no_timing(r, "no timing within the horizon"))
}

/// True when robot r, at its goal at time `t`, can stay there for good.
fn stays(proj: &Projections, r: usize, fixed: &[(usize, usize, &Vec<u32>)], t: usize) -> bool {
    let end = proj.lens[r] - 1;
    fixed
        .iter()
        .all(|&(_, pair, sched)| (t..sched.len().max(t + 1)).all(|u| !proj.pair_blocked(pair, r, end, at(sched, u))))
}

fn trace(parent: &[Vec<u32>], t: usize, end: u32) -> Vec<u32> {
    let mut out = vec![end];
    let mut x = end;
    for layer in (1..=t).rev() {
        x = parent[layer][x as usize];
        out.push(x);
    }
    out.reverse();
    out
}

fn no_timing(r: usize, why: &str) -> Error {
    Error::NoSolution(format!("prioritized planning found no timing for robot #{r}: {why}"))
}
