//! Label setting over joint states, with backing up: the exact front where the joint
//! space (the product of the path lengths) is small. A label at a joint state is the time
//! t and the arrival times of the robots at their goals there. All robots may wait
//! together, so (t, a) dominates (t', a') at the same state when t ≤ t' and a ≤ a'; by
//! Dickson's lemma a state has finitely many nondominated labels, so the search ends.
//! Labels are set in order of t (every step takes one); those whose lower bound (the
//! arrivals so far, t plus the remaining distance for the others) a found point weakly
//! dominates are dropped.

use std::collections::VecDeque;

use rustc_hash::FxHashMap;

use super::conflicts::passing_orders;
use super::{nondominated, weakly_dominates, Front, FrontOptions, Point};
use crate::collision::CollisionModel;
use crate::world::grid::CellIndex;

const AWAY: u32 = u32::MAX;

struct Label {
    state: Vec<u32>,
    t: u32,
    arrivals: Vec<u32>,
    parent: u32,
    alive: bool,
}

/// The front of `paths` with backing up, or None when the joint space or the labels
/// exceed the options' limits. `known` holds arrival vectors found elsewhere: labels they
/// weakly dominate are dropped. Stops at the deadline with the points so far (and says
/// so in the returned front's approximations).
pub fn front_joint(
    paths: &[Vec<CellIndex>],
    model: &CollisionModel,
    options: &FrontOptions,
    known: &[Vec<usize>],
) -> Option<Front> {
    let mut front = Front::default();
    let mut found: Vec<Vec<usize>> = Vec::new();
    let n = paths.len();
    let lens: Vec<u32> = paths.iter().map(|p| p.len() as u32).collect();
    let space = lens.iter().try_fold(1u64, |acc, &l| acc.checked_mul(l as u64))?;
    if space > options.joint_states {
        return None;
    }
    let lower = |l: &Label| -> Vec<usize> {
        (0..n)
            .map(|r| if l.arrivals[r] != AWAY { l.arrivals[r] } else { l.t + lens[r] - 1 - l.state[r] } as usize)
            .collect()
    };
    let capped = |v: &[usize]| options.makespan_cap.is_some_and(|c| v.iter().any(|&a| a > c));
    let start = vec![0u32; n];
    let at_goal = |state: &[u32], r: usize| state[r] + 1 == lens[r];
    let arrivals0 = (0..n).map(|r| if at_goal(&start, r) { 0 } else { AWAY }).collect();
    let mut labels = vec![Label { state: start.clone(), t: 0, arrivals: arrivals0, parent: u32::MAX, alive: true }];
    let mut at: FxHashMap<Vec<u32>, Vec<u32>> = FxHashMap::default();
    at.insert(start, vec![0]);
    let mut queue: VecDeque<u32> = VecDeque::from([0]);
    let mut finals: Vec<u32> = Vec::new();
    let mut moves = Vec::new();
    while let Some(id) = queue.pop_front() {
        let l = &labels[id as usize];
        if !l.alive {
            continue;
        }
        let bound = lower(l);
        if known.iter().chain(&found).any(|k| weakly_dominates(k, &bound)) || capped(&bound) {
            continue;
        }
        if (0..n).all(|r| at_goal(&l.state, r)) {
            found.push(bound);
            finals.push(id);
            continue;
        }
        if let Some(a) = options.stopped() {
            front.note(a);
            break;
        }
        if labels.len() >= options.max_labels {
            return None;
        }
        moves.clear();
        successors(paths, model, &l.state, &mut vec![0; n], 0, &mut moves);
        let (t, state, arrivals) = (l.t + 1, l.state.clone(), l.arrivals.clone());
        for next in moves.drain(..) {
            let arr: Vec<u32> = (0..n)
                .map(|r| match (at_goal(&next, r), arrivals[r] != AWAY && next[r] == state[r]) {
                    (true, true) => arrivals[r],
                    (true, false) => t,
                    (false, _) => AWAY,
                })
                .collect();
            let here = at.entry(next.clone()).or_default();
            let dominated_by = |o: &Label| o.t <= t && (0..n).all(|r| arr[r] == AWAY || o.arrivals[r] <= arr[r]);
            if here.iter().any(|&o| labels[o as usize].alive && dominated_by(&labels[o as usize])) {
                continue;
            }
            for &o in here.iter() {
                let other = &mut labels[o as usize];
                if other.t >= t && (0..n).all(|r| arr[r] == AWAY || arr[r] <= other.arrivals[r]) {
                    other.alive = false;
                }
            }
            here.retain(|&o| labels[o as usize].alive);
            here.push(labels.len() as u32);
            queue.push_back(labels.len() as u32);
            labels.push(Label { state: next, t, arrivals: arr, parent: id, alive: true });
            front.work += 1;
        }
    }
    let points = finals.into_iter().map(|id| point_of(paths, model, &labels, id)).collect();
    front.points = nondominated(points);
    Some(front)
}

/// Every joint state one step from `state` with no conflict, robots chosen in order (each
/// robot's move checked against the robots before it).
fn successors(
    paths: &[Vec<CellIndex>],
    model: &CollisionModel,
    state: &[u32],
    next: &mut Vec<u32>,
    r: usize,
    out: &mut Vec<Vec<u32>>,
) {
    if r == state.len() {
        out.push(next.clone());
        return;
    }
    let len = paths[r].len() as u32;
    for y in [state[r] + 1, state[r], state[r].wrapping_sub(1)] {
        if y >= len {
            continue;
        }
        let step = (paths[r][state[r] as usize], paths[r][y as usize]);
        let free = (0..r).all(|s| {
            let other = (paths[s][state[s] as usize], paths[s][next[s] as usize]);
            let both_move = step.0 != step.1 && other.0 != other.1;
            !(model.cells_conflict(step.1, other.1) || both_move && model.moves_conflict(step, other))
        });
        if free {
            next[r] = y;
            successors(paths, model, state, next, r + 1, out);
        }
    }
}

fn point_of(paths: &[Vec<CellIndex>], model: &CollisionModel, labels: &[Label], id: u32) -> Point {
    let mut states = Vec::new();
    let mut at = id;
    while at != u32::MAX {
        states.push(labels[at as usize].state.clone());
        at = labels[at as usize].parent;
    }
    states.reverse();
    let schedules: Vec<Vec<u32>> = (0..paths.len()).map(|r| states.iter().map(|s| s[r]).collect()).collect();
    let arrivals = labels[id as usize].arrivals.iter().map(|&a| a as usize).collect();
    let orders = passing_orders(paths, model, &schedules);
    Point { arrivals, schedules, orders, choice: Vec::new() }
}
