//! `exact`: A* over the coordination space (seed §3.3, "we can first start by reusing
//! [A*]"), with unit step cost and heuristic max_r(remaining_r), so the coordination it
//! returns has the minimal makespan for the given paths. Robots may also back up along
//! their path (index −1), so it is optimal over all coordinations of the model, not only
//! monotone ones. Ties are broken towards a lower sum of arrival times: the secondary cost
//! counts, per step, the robots not yet at their end, with Σ_r remaining_r as its heuristic.
//!
//! Robots that never meet, directly or through others, are solved as separate groups.
//! Successors are enumerated robot by robot, each move checked against the robots already
//! moved, so a blocked partial move prunes all its completions.

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::time::Instant;

use rustc_hash::FxHashMap;

use super::{merge_groups, step_free, straight, Coordination, SolveOptions, SolveStats, StepRule};
use crate::error::{Error, Result};
use crate::projection::Projections;

/// Minimal-makespan coordination of all robots of `proj`.
pub fn solve_exact(proj: &Projections, options: &SolveOptions) -> Result<Coordination> {
    check_endpoints(proj)?;
    let mut parts = Vec::new();
    for group in proj.independent_groups() {
        let sub = proj.subset(&group);
        let c = if group.len() == 1 {
            Coordination { states: straight(&sub.lens), stats: SolveStats::default() }
        } else {
            astar(&sub, options)?
        };
        parts.push((group, c));
    }
    Ok(merge_groups(proj.robots(), parts, "exact"))
}

/// Error when the start or the goal state itself is blocked.
pub(crate) fn check_endpoints(proj: &Projections) -> Result<()> {
    for ((a, b), s) in &proj.pairs {
        if s.blocked(0, 0) {
            return Err(Error::NoSolution(format!("robots #{a} and #{b} start in the same cell")));
        }
        if s.blocked(s.len_a() - 1, s.len_b() - 1) {
            return Err(Error::NoSolution(format!("robots #{a} and #{b} end in the same cell")));
        }
    }
    Ok(())
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Open {
    f: u32,
    f2: u32,
    g: u32,
    id: u32,
}

impl Ord for Open {
    /// Max-heap order: lowest makespan bound, then lowest arrival-sum bound, then deepest,
    /// then first generated.
    fn cmp(&self, o: &Self) -> Ordering {
        o.f.cmp(&self.f).then(o.f2.cmp(&self.f2)).then(self.g.cmp(&o.g)).then(o.id.cmp(&self.id))
    }
}
impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

struct Node {
    state: Box<[u32]>,
    g: u32,
    g2: u32,
    parent: u32,
    closed: bool,
}

fn heuristics(state: &[u32], goal: &[u32]) -> (u32, u32) {
    state.iter().zip(goal).fold((0, 0), |(m, s), (&x, &e)| (m.max(e - x), s + (e - x)))
}

fn astar(proj: &Projections, options: &SolveOptions) -> Result<Coordination> {
    let goal = proj.goal();
    let n = proj.robots();
    let start: Box<[u32]> = vec![0; n].into();
    let mut nodes: Vec<Node> = Vec::new();
    let mut index: FxHashMap<Box<[u32]>, u32> = FxHashMap::default();
    let mut open = BinaryHeap::new();
    let (h, h2) = heuristics(&start, &goal);
    index.insert(start.clone(), 0);
    nodes.push(Node { state: start, g: 0, g2: 0, parent: u32::MAX, closed: false });
    open.push(Open { f: h, f2: h2, g: 0, id: 0 });
    let mut stats = SolveStats { solver: "exact", groups: 1, ..SolveStats::default() };
    let mut successors = Vec::new();
    let mut scratch = vec![0u32; n];
    while let Some(top) = open.pop() {
        let id = top.id as usize;
        if nodes[id].closed || top.g != nodes[id].g {
            continue;
        }
        nodes[id].closed = true;
        stats.expanded += 1;
        if *nodes[id].state == *goal {
            return Ok(Coordination { states: trace(&nodes, id), stats });
        }
        check_limits(&stats, options)?;
        let state = nodes[id].state.clone();
        let (g, g2) = (nodes[id].g + 1, nodes[id].g2 + state.iter().zip(&goal).filter(|(x, e)| x != e).count() as u32);
        successors.clear();
        enumerate(proj, &state, options.rule, 0, &mut scratch, &mut successors);
        for next in successors.drain(..) {
            stats.generated += 1;
            let (h, h2) = heuristics(&next, &goal);
            match index.get(&next) {
                Some(&k) => {
                    let node = &mut nodes[k as usize];
                    if node.closed || (node.g, node.g2) <= (g, g2) {
                        continue;
                    }
                    node.g = g;
                    node.g2 = g2;
                    node.parent = id as u32;
                    open.push(Open { f: g + h, f2: g2 + h2, g, id: k });
                }
                None => {
                    let k = nodes.len() as u32;
                    index.insert(next.clone(), k);
                    nodes.push(Node { state: next, g, g2, parent: id as u32, closed: false });
                    open.push(Open { f: g + h, f2: g2 + h2, g, id: k });
                }
            }
        }
    }
    Err(Error::NoSolution("no coordination exists for these paths: the robots block each other".into()))
}

pub(crate) fn check_limits(stats: &SolveStats, options: &SolveOptions) -> Result<()> {
    if stats.expanded >= options.max_expansions {
        return Err(Error::LimitReached(format!("{} stopped after {} expanded states", stats.solver, stats.expanded)));
    }
    if stats.expanded % 1024 == 0 {
        if let Some(deadline) = options.deadline {
            if Instant::now() >= deadline {
                return Err(Error::LimitReached(format!("{} reached the time limit", stats.solver)));
            }
        }
    }
    Ok(())
}

/// All free successor states of `state` (robot by robot, moves +1, 0, −1), except `state`.
fn enumerate(proj: &Projections, state: &[u32], rule: StepRule, r: usize, next: &mut [u32], out: &mut Vec<Box<[u32]>>) {
    if r == state.len() {
        if next != state {
            out.push(next.into());
        }
        return;
    }
    let x = state[r];
    for y in [x + 1, x, x.wrapping_sub(1)] {
        if y >= proj.lens[r] {
            continue;
        }
        next[r] = y;
        let free = proj.partners[r]
            .iter()
            .take_while(|(s, _)| *s < r)
            .all(|&(s, pair)| step_free(proj, pair, r, (x, y), (state[s], next[s]), rule));
        if free {
            enumerate(proj, state, rule, r + 1, next, out);
        }
    }
}

fn trace(nodes: &[Node], mut id: usize) -> Vec<Vec<u32>> {
    let mut states = vec![nodes[id].state.to_vec()];
    while nodes[id].parent != u32::MAX {
        id = nodes[id].parent as usize;
        states.push(nodes[id].state.to_vec());
    }
    states.reverse();
    states
}
