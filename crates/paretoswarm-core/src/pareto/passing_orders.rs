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

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use super::conflicts::{first_conflict, passing_orders, Conflict};
use super::earliest::{add_constraint, Edge, Layout};
use super::{weakly_dominates, Approximation, Front, FrontOptions, Point};
use crate::collision::CollisionModel;
use crate::world::grid::CellIndex;

struct Node {
    times: Vec<u32>,
    edges: Vec<Edge>,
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
    let lens: Vec<u32> = paths.iter().map(|p| p.len() as u32).collect();
    let layout = Layout::new(&lens);
    let follow_gap = u32::from(*model == CollisionModel::Strict);
    let mut nodes: Vec<Option<Node>> = Vec::new();
    let mut heap: BinaryHeap<Reverse<(usize, usize, usize)>> = BinaryHeap::new();
    let push = |nodes: &mut Vec<Option<Node>>, heap: &mut BinaryHeap<_>, node: Node| {
        let a = layout.arrivals(&node.times);
        let key = (a.iter().sum::<usize>(), a.iter().copied().max().unwrap_or(0), nodes.len());
        nodes.push(Some(node));
        heap.push(Reverse(key));
    };
    let root = Node { times: layout.straight(), edges: Vec::new() };
    if options.makespan_cap.is_some_and(|c| layout.arrivals(&root.times).into_iter().any(|a| a > c)) {
        return;
    }
    push(&mut nodes, &mut heap, root);
    let mut found = front.points.len();
    while let Some(Reverse((_, _, id))) = heap.pop() {
        let node = nodes[id].take().expect("each node is popped once");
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
        let horizon = arrivals.iter().copied().max().unwrap_or(0);
        let schedules: Vec<Vec<u32>> = (0..paths.len()).map(|r| layout.schedule(&node.times, r, horizon)).collect();
        let Some(conflict) = first_conflict(paths, model, &schedules) else {
            let orders = passing_orders(paths, model, &schedules);
            known.push(arrivals.clone());
            front.points.push(Point { arrivals, schedules, orders, choice: Vec::new() });
            found += 1;
            continue;
        };
        for edge in branches(&layout, conflict, follow_gap).into_iter().flatten() {
            let mut times = node.times.clone();
            let mut edges = node.edges.clone();
            edges.push(edge);
            if !add_constraint(&layout, &mut times, &edges, edge, options.makespan_cap) {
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
            push(&mut nodes, &mut heap, Node { times, edges });
        }
    }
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
