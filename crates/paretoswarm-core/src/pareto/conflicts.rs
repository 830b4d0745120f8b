//! Conflicts of a schedule under the collision model, and the passing orders it keeps.

use super::Order;
use crate::collision::CollisionModel;
use crate::world::grid::CellIndex;

/// The first conflict of a schedule, at time `t` (a state) or in the step t → t+1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Conflict {
    /// Robot r at index i and robot s at index j are in conflict at time t.
    Vertex { t: usize, r: usize, i: u32, s: usize, j: u32 },
    /// Robot r moving i → i+1 and s moving j → j+1 in the step t → t+1 conflict (swap,
    /// following under the strict model, or the envelope while both move).
    Move { t: usize, r: usize, i: u32, s: usize, j: u32 },
}

fn at(schedule: &[u32], t: usize) -> u32 {
    schedule[t.min(schedule.len() - 1)]
}

/// The earliest conflict of forward-only `schedules` (robot r's index per step) on `paths`,
/// at time `from` or later (the caller knows there is none before: no state before it and
/// no step that starts before it is in conflict).
pub fn first_conflict(
    paths: &[Vec<CellIndex>],
    model: &CollisionModel,
    schedules: &[Vec<u32>],
    from: usize,
) -> Option<Conflict> {
    let n = paths.len();
    let horizon = schedules.iter().map(Vec::len).max().unwrap_or(1);
    for t in from..horizon {
        for r in 0..n {
            let i = at(&schedules[r], t);
            for s in r + 1..n {
                let j = at(&schedules[s], t);
                if model.cells_conflict(paths[r][i as usize], paths[s][j as usize]) {
                    return Some(Conflict::Vertex { t, r, i, s, j });
                }
            }
        }
        for r in 0..n {
            let (i, i1) = (at(&schedules[r], t), at(&schedules[r], t + 1));
            if i == i1 {
                continue;
            }
            for s in r + 1..n {
                let (j, j1) = (at(&schedules[s], t), at(&schedules[s], t + 1));
                // With one robot waiting, a conflict is a vertex conflict at t or t + 1.
                if j != j1
                    && model.moves_conflict(
                        (paths[r][i as usize], paths[r][i1 as usize]),
                        (paths[s][j as usize], paths[s][j1 as usize]),
                    )
                {
                    return Some(Conflict::Move { t, r, i, s, j });
                }
            }
        }
    }
    None
}

/// Which robot was first at each cell two robots' paths share (under the envelope: at each
/// cell of one path in conflict with a cell of the other), by first visits in `schedules`.
pub fn passing_orders(paths: &[Vec<CellIndex>], model: &CollisionModel, schedules: &[Vec<u32>]) -> Vec<Order> {
    let first_visit = |r: usize| -> Vec<usize> {
        let mut seen = vec![usize::MAX; paths[r].len()];
        for (t, &i) in schedules[r].iter().enumerate() {
            if seen[i as usize] == usize::MAX {
                seen[i as usize] = t;
            }
        }
        seen
    };
    let visits: Vec<Vec<usize>> = (0..paths.len()).map(first_visit).collect();
    let mut orders = Vec::new();
    for r in 0..paths.len() {
        for s in r + 1..paths.len() {
            for (i, &a) in paths[r].iter().enumerate() {
                for (j, &b) in paths[s].iter().enumerate() {
                    if model.cells_conflict(a, b) {
                        let (first, second) = if visits[r][i] <= visits[s][j] { (r, s) } else { (s, r) };
                        orders.push(Order { cell: if first == r { a } else { b }, first, second });
                    }
                }
            }
        }
    }
    orders.sort();
    orders.dedup();
    orders
}
