//! Branch and bound over passing orders (CBS-style, Sharon et al. 2015, with the temporal
//! constraints of the coordination space, Ghrist, O'Kane & LaValle 2005): a node is a set
//! of orders and its earliest schedule (see [`super::earliest`]). At the schedule's first
//! conflict the node splits in two — which robot goes first — and every conflict-free
//! forward-only schedule meeting the node's orders meets one child's. A conflict-free
//! earliest schedule is a point. Nodes come out by their sum of arrivals (a lower bound of
//! every descendant's), so a point found is never dominated by one found later; a node is
//! pruned when a found point weakly dominates its arrival vector.
//!
//! Exact over coordinations in which no robot backs up.

use std::collections::BinaryHeap;

use super::conflicts::{first_conflict, passing_orders, Conflict};
use super::earliest::{add_constraint, Edge, Layout};
use super::queue_bounds::{Queues, Scratch};
use super::{weakly_dominates, Approximation, Front, FrontOptions, Point};
use crate::collision::CollisionModel;
use crate::world::grid::CellIndex;

struct Node {
    times: Vec<u32>,
    edges: Vec<Edge>,
    /// No state before this time and no step starting before it is in conflict.
    clean_until: usize,
    /// Which of the searched combinations of paths.
    combo: u32,
}

/// A node in the queue, ordered by (bound of the sum of arrivals, makespan, newest)
/// smallest first.
struct Queued {
    key: (usize, usize, u64),
    node: Node,
}

impl PartialEq for Queued {
    fn eq(&self, other: &Self) -> bool {
        self.key == other.key
    }
}
impl Eq for Queued {}
impl PartialOrd for Queued {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Queued {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        other.key.cmp(&self.key)
    }
}

/// The forward-only front of `paths`. `known` holds arrival vectors found elsewhere (other
/// combinations): nodes they weakly dominate are pruned; the points found are added.
pub fn front_forward(
    paths: &[Vec<CellIndex>],
    model: &CollisionModel,
    options: &FrontOptions,
    known: &mut Vec<Vec<usize>>,
    front: &mut Front,
) {
    front_forward_many(&[paths.to_vec()], model, options, known, front);
}

/// The forward-only front of the union of several combinations of paths, searched in one
/// queue: points come out by their sum over all combinations, so each one found is on the
/// union's front, and a combination whose nodes the points dominate costs nothing more.
/// A point's `choice` is the index of its combination in `combos`; the front's
/// `combinations_searched` counts the combinations whose root was expanded.
pub fn front_forward_many(
    combos: &[Vec<Vec<CellIndex>>],
    model: &CollisionModel,
    options: &FrontOptions,
    known: &mut Vec<Vec<usize>>,
    front: &mut Front,
) {
    let layouts: Vec<Layout> =
        combos.iter().map(|paths| Layout::new(&paths.iter().map(|p| p.len() as u32).collect::<Vec<_>>())).collect();
    let capped = options.makespan_cap.is_some();
    let mut queues: Vec<Queues> = Vec::with_capacity(combos.len());
    for paths in combos {
        // Up to 65,536 combinations, each with its queues (and change-overs under a cap).
        if let Some(a) = options.stopped() {
            front.note(a);
            return;
        }
        queues.push(Queues::new(paths, model, capped, &options.stop));
    }
    let follow_gap = u32::from(*model == CollisionModel::Strict);
    let mut heap: BinaryHeap<Queued> = BinaryHeap::new();
    let mut created = 0u64;
    let mut scratch = Scratch::default();
    // Queue the node under its bounds, or drop it when its makespan bound exceeds the cap.
    let mut push = |heap: &mut BinaryHeap<Queued>, node: Node| {
        let c = node.combo as usize;
        let a = layouts[c].arrivals(&node.times);
        let (sum, makespan) = queues[c].bounds(&layouts[c], &node.times, &a, &mut scratch);
        if let Some(cap) = options.makespan_cap {
            if makespan > cap || queues[c].exceeds(&layouts[c], &node.times, cap, &mut scratch) {
                return;
            }
        }
        // Among equal keys the newest first: depth first, to leaves sooner.
        let key = (sum, makespan, u64::MAX - created);
        created += 1;
        heap.push(Queued { key, node });
    };
    for (c, layout) in layouts.iter().enumerate() {
        let root = Node { times: layout.straight(), edges: Vec::new(), clean_until: 0, combo: c as u32 };
        if !options.makespan_cap.is_some_and(|cap| layout.arrivals(&root.times).into_iter().any(|a| a > cap)) {
            push(&mut heap, root);
        }
    }
    let mut found = front.points.len();
    let mut touched = vec![false; combos.len()];
    while let Some(Queued { node, .. }) = heap.pop() {
        let (layout, paths) = (&layouts[node.combo as usize], &combos[node.combo as usize]);
        let arrivals = layout.arrivals(&node.times);
        if known.iter().any(|k| weakly_dominates(k, &arrivals)) {
            continue;
        }
        if let Some(a) = options.stopped() {
            front.note(a);
            return;
        }
        if found >= options.max_points {
            front.note(Approximation::CapReached);
            return;
        }
        front.work += 1;
        if !touched[node.combo as usize] {
            touched[node.combo as usize] = true;
            front.combinations_searched += 1;
        }
        let horizon = arrivals.iter().copied().max().unwrap_or(0);
        let schedules: Vec<Vec<u32>> = (0..paths.len()).map(|r| layout.schedule(&node.times, r, horizon)).collect();
        let Some(conflict) = first_conflict(paths, model, &schedules, node.clean_until) else {
            let orders = passing_orders(paths, model, &schedules);
            known.push(arrivals.clone());
            let choice = vec![node.combo as usize];
            front.points.push(Point { arrivals, schedules, orders, choice });
            found += 1;
            continue;
        };
        for edge in branches(layout, conflict, follow_gap).into_iter().flatten() {
            let mut times = node.times.clone();
            let mut edges = node.edges.clone();
            edges.push(edge);
            if !add_constraint(layout, &mut times, &edges, edge, options.makespan_cap) {
                continue;
            }
            let a = layout.arrivals(&times);
            if known.iter().any(|k| weakly_dominates(k, &a)) {
                continue;
            }
            if heap.len() >= options.max_open {
                front.note(Approximation::NodeLimit);
                continue;
            }
            let clean_until = still_clean(&node.times, &times, conflict);
            push(&mut heap, Node { times, edges, clean_until, combo: node.combo });
        }
    }
}

/// How far the child's schedules (earliest `times`, raised from the parent's `before`) are
/// known free of conflict: the parent's were before its `conflict`, and a raised time
/// changes a robot's schedule only from its old value on, so the two agree on every state
/// before the earliest raised old time — and on every step that ends before it.
fn still_clean(before: &[u32], times: &[u32], conflict: Conflict) -> usize {
    let changed = before.iter().zip(times).filter(|(b, t)| b != t).map(|(&b, _)| b as usize).min();
    let t0 = match conflict {
        Conflict::Vertex { t, .. } | Conflict::Move { t, .. } => t,
    };
    changed.map_or(t0, |m| t0.min(m.saturating_sub(1)))
}

/// The two orders that resolve `conflict`: r first, s first (None where impossible: a
/// robot never leaves its goal).
fn branches(layout: &Layout, conflict: Conflict, follow_gap: u32) -> [Option<Edge>; 2] {
    match conflict {
        // r leaves index i before s reaches j, or s leaves j before r reaches i; under
        // the strict model one step later, as entering a cell being left is following.
        Conflict::Vertex { r, i, s, j, .. } => {
            let first = |a: usize, x: u32, b: usize, y: u32| {
                let leave = layout.var(a, x + 1)?;
                Some(Edge { from: leave, to: layout.var(b, y).expect("on the path"), weight: follow_gap })
            };
            [first(r, i, s, j), first(s, j, r, i)]
        }
        // The two moves never happen in the same step: one of them comes strictly first.
        Conflict::Move { r, i, s, j, .. } => {
            let (a, b) = (layout.var(r, i + 1).expect("r moves"), layout.var(s, j + 1).expect("s moves"));
            [Some(Edge { from: a, to: b, weight: 1 }), Some(Edge { from: b, to: a, weight: 1 })]
        }
    }
}
