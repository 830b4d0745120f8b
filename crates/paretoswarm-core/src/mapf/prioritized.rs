//! Prioritized planning by safe-interval search (Silver, "Cooperative pathfinding", 2005;
//! with SIPP as the initial solver of MAPF-LNS2, Li et al., AAAI-22): robots are planned
//! one after the other, each around the paths of the robots planned before it (resting
//! at their goals after their arrival). The robots not planned yet rest at their starts,
//! so that no earlier path runs through a formation that has not left yet; where that
//! finds no plan (a robot's goal is another's start), the orders are tried again without
//! them, and a robot planned later must leave its start before an earlier one comes.
//! A robot that finds no path with the starts held, but one through the starts of robots
//! not planned yet, has those robots planned before it in the next order; a robot found
//! in the way a second time (two robots each in the other's way) is let go instead: its
//! start is no longer held, and it leaves it in time or finds no path.
//!
//! The search's fallback for a first plan where PIBT stalls: under a large envelope two
//! drones facing each other pass only by a detour that PIBT's greedy steps do not take,
//! and a formation of drones packed at the envelope's spacing leaves PIBT's pushes no
//! room; a safe-interval search finds such detours and waits. Incomplete: a robot may
//! find no path around the others; it then goes to the front of the order (the others
//! keeping their relative order) and the new order is tried, as long as the stop allows
//! and at most [`RESTARTS`] times.

use crate::instance::Instance;
use crate::mapf::reach::ConflictReach;
use crate::mapf::reservations::{Overlay, Reservations, View};
use crate::mapf::sipp::{Outcome, Sipp, World};
use crate::search::dist_table::DistTables;
use crate::stop::{Poll, Stop};
use crate::world::grid::CellIndex;

/// Orders tried at most, with the starts held and again without.
const RESTARTS: usize = 32;

/// The order first tried: the robots farthest from their goals first (their paths are
/// the hardest to fit in later), ties by index.
pub(crate) fn longest_first(dist: &mut DistTables, instance: &Instance) -> Vec<usize> {
    let grid = &instance.grid;
    let mut order: Vec<usize> = (0..instance.robots()).collect();
    let far: Vec<u32> = order.iter().map(|&r| dist.get(grid, r, instance.starts[r])).collect();
    order.sort_by_key(|&r| (std::cmp::Reverse(far[r]), r));
    order
}

/// Every robot's path from its start to its goal, valid together, or None when the
/// stop said stop or no order tried found one.
pub(crate) fn plan(
    instance: &Instance,
    dist: &mut DistTables,
    reach: &ConflictReach,
    mut order: Vec<usize>,
    stop: &Stop,
) -> Option<Vec<Vec<CellIndex>>> {
    let first = order.clone();
    let mut starts_held = true;
    // Per robot: how often its start was in another's way, and whether it is let go
    // (not held: a robot in the way twice is one of a cycle, each in the other's way).
    let mut in_way = vec![0u32; instance.robots()];
    let mut released = vec![false; instance.robots()];
    let mut tries = 0;
    while tries < RESTARTS {
        tries += 1;
        let held = |r: usize| starts_held && !released[r];
        match one_order(instance, dist, reach, &order, held, stop) {
            Ok(paths) => return Some(paths),
            Err(Failure::Stopped) => return None,
            Err(Failure::Blocked(failed, blockers)) => {
                // The robots resting at their starts in its way go first.
                for &j in &blockers {
                    in_way[j] += 1;
                    released[j] |= in_way[j] >= 2;
                }
                let blockers: Vec<usize> = blockers.into_iter().filter(|&j| !released[j]).collect();
                let k = order.iter().position(|&r| r == failed).expect("the robot is in the order");
                let rest = order[k..].iter().copied().filter(|j| !blockers.contains(j));
                order = order[..k].iter().copied().chain(blockers.iter().copied()).chain(rest).collect();
                if tries == RESTARTS {
                    (starts_held, tries, order) = (false, 0, first.clone());
                }
            }
            Err(Failure::NoPath(failed)) => {
                let changed = reorder(&mut order, failed);
                if starts_held && (!changed || tries == RESTARTS) {
                    // Without the starts held from here on.
                    (starts_held, tries, order) = (false, 0, first.clone());
                } else if !changed {
                    return None;
                }
            }
        }
    }
    None
}

/// The order after robot `failed` found no path (see the module's doc); at the front
/// already (no robot was in its way: it could not get out of the way of none), the order
/// is not changed and the search ends.
fn reorder(order: &mut [usize], failed: usize) -> bool {
    let k = order.iter().position(|&r| r == failed).expect("the robot is in the order");
    order[..=k].rotate_right(1);
    k > 0
}

/// Why an order gave no plan.
enum Failure {
    Stopped,
    /// The robot found no path.
    NoPath(usize),
    /// The robot found a path only through the starts of these robots not planned yet.
    Blocked(usize, Vec<usize>),
}

/// The paths of one order, or why there are none.
fn one_order(
    instance: &Instance,
    dist: &mut DistTables,
    reach: &ConflictReach,
    order: &[usize],
    held: impl Fn(usize) -> bool,
    stop: &Stop,
) -> Result<Vec<Vec<CellIndex>>, Failure> {
    let grid = &instance.grid;
    let n = instance.robots();
    // The robots not planned yet rest at their starts, or are not in the table at all.
    let unplanned = |r: usize| if held(r) { vec![instance.starts[r]] } else { Vec::new() };
    let mut table = Reservations::new(grid.len(), (0..n).map(unplanned).collect());
    let mut in_group = vec![false; n];
    let overlay = Overlay::default();
    let mut sipp = Sipp::default();
    let mut poll = Poll::new(stop, 256);
    let mut quiet = 1u32;
    for (k, &r) in order.iter().enumerate() {
        if stop.expired() {
            return Err(Failure::Stopped);
        }
        in_group[r] = true;
        let mut own = dist.take(r);
        let outcome = {
            let world = World { grid, model: &instance.collision, reach, layout: dist.layout() };
            let view = View { base: &table, in_group: &in_group, overlay: &overlay };
            let ends = (instance.starts[r], instance.goals[r]);
            sipp.plan(&world, &view, &mut own, ends, u32::MAX / 2, quiet, usize::MAX, &mut poll)
        };
        dist.put_back(r, own);
        in_group[r] = false;
        match outcome {
            Outcome::Found(path) => {
                quiet = quiet.max(path.len() as u32);
                table.remove(r);
                table.insert(r, path);
            }
            Outcome::NotFound if order[k..].iter().any(|&j| held(j)) => {
                return Err(blocked(instance, dist, reach, &table, &order[k..], &mut sipp, &mut poll));
            }
            Outcome::NotFound => return Err(Failure::NoPath(r)),
            Outcome::Stopped => return Err(Failure::Stopped),
        }
    }
    Ok(table.paths)
}

/// Robot `left[0]`'s failure with the starts held: the robots of `left` (not planned yet)
/// whose starts its path around the planned robots alone meets, or no path at all.
fn blocked(
    instance: &Instance,
    dist: &mut DistTables,
    reach: &ConflictReach,
    table: &Reservations,
    left: &[usize],
    sipp: &mut Sipp,
    poll: &mut Poll,
) -> Failure {
    let r = left[0];
    let mut ignored = vec![false; instance.robots()];
    for &j in left {
        ignored[j] = true;
    }
    let overlay = Overlay::default();
    let mut own = dist.take(r);
    let outcome = {
        let world = World { grid: &instance.grid, model: &instance.collision, reach, layout: dist.layout() };
        let view = View { base: table, in_group: &ignored, overlay: &overlay };
        let ends = (instance.starts[r], instance.goals[r]);
        let quiet = table.paths.iter().map(|p| p.len() as u32).max().unwrap_or(1);
        sipp.plan(&world, &view, &mut own, ends, u32::MAX / 2, quiet, usize::MAX, poll)
    };
    dist.put_back(r, own);
    match outcome {
        Outcome::Found(path) => {
            let model = &instance.collision;
            let meets = |j: usize| path.iter().any(|&c| model.cells_conflict(c, instance.starts[j]));
            let blockers: Vec<usize> = left[1..].iter().copied().filter(|&j| meets(j)).collect();
            if blockers.is_empty() {
                Failure::NoPath(r)
            } else {
                Failure::Blocked(r, blockers)
            }
        }
        Outcome::NotFound => Failure::NoPath(r),
        Outcome::Stopped => Failure::Stopped,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::envelope::Envelope;
    use crate::collision::CollisionModel;
    use crate::solution::Solution;
    use crate::world::grid::Grid;

    fn solve(instance: &Instance) -> Option<Vec<Vec<CellIndex>>> {
        let reach = ConflictReach::new(&instance.collision, &instance.grid);
        let mut dist = DistTables::new(&instance.grid, &instance.goals);
        let order = longest_first(&mut dist, instance);
        plan(instance, &mut dist, &reach, order, &Stop::never())
    }

    /// True when no two robots' steps conflict at any step, resting at goals included.
    fn valid(instance: &Instance, paths: &[Vec<CellIndex>]) -> bool {
        let solution = Solution::from_cells(paths.to_vec());
        let horizon = solution.costs.makespan;
        let at = |r: usize, t: usize| solution.cells[r][t.min(solution.cells[r].len() - 1)];
        (0..horizon).all(|t| {
            (0..paths.len()).all(|a| {
                (a + 1..paths.len())
                    .all(|b| !instance.collision.steps_conflict((at(a, t), at(a, t + 1)), (at(b, t), at(b, t + 1))))
            })
        }) && paths.iter().enumerate().all(|(r, p)| p[0] == instance.starts[r] && p[p.len() - 1] == instance.goals[r])
    }

    #[test]
    fn drones_facing_each_other_in_a_wide_corridor_pass_by_a_detour() {
        // A 9 x 5 x 5 corridor: two drones on its axis swap ends; under the envelope a
        // drone blocks its neighbours (diagonal ones in the plane too), so they pass only
        // by one stepping two cells aside, which PIBT's greedy steps do not take.
        let dims = [9, 5, 5];
        let grid = Grid::empty(dims).unwrap();
        let envelope = Envelope::new(dims, [0.2; 3], [0.31, 0.31, 0.46]).unwrap();
        let model = CollisionModel::Envelope(envelope);
        let (a, b) = (grid.index([0, 2, 2]), grid.index([8, 2, 2]));
        let instance = Instance::new(grid, vec![a, b], vec![b, a], model).unwrap();
        let paths = solve(&instance).expect("a detour exists");
        assert!(valid(&instance, &paths), "{paths:?}");
    }

    #[test]
    fn random_instances_get_valid_plans_or_none_under_every_model() {
        let mut rng = crate::testutil::XorShift(11);
        let mut planned = 0;
        for trial in 0..40 {
            let dims = [8, 6, if trial % 2 == 0 { 1 } else { 3 }];
            let cells = (dims[0] * dims[1] * dims[2]) as usize;
            let blocked: Vec<bool> = (0..cells).map(|_| rng.below(100) < 10).collect();
            let grid = Grid::new(dims, blocked).unwrap();
            let mut free: Vec<CellIndex> = (0..cells as u32).filter(|&c| !grid.is_blocked(c)).collect();
            let models = [
                CollisionModel::Cell,
                CollisionModel::Strict,
                CollisionModel::Envelope(Envelope::new(dims, [0.2; 3], [0.21, 0.21, 0.3]).unwrap()),
            ];
            let model = models[trial % 3].clone();
            let robots = 2 + rng.below(5) as usize;
            let mut pick = || free.swap_remove(rng.below(free.len() as u64) as usize);
            let starts: Vec<CellIndex> = (0..robots).map(|_| pick()).collect();
            let goals: Vec<CellIndex> = (0..robots).map(|_| pick()).collect();
            let Ok(instance) = Instance::new(grid, starts, goals, model) else { continue };
            let reach = ConflictReach::new(&instance.collision, &instance.grid);
            let mut dist = DistTables::new(&instance.grid, &instance.goals);
            if (0..robots).any(|r| dist.get(&instance.grid, r, instance.starts[r]) == u32::MAX) {
                continue;
            }
            let order = longest_first(&mut dist, &instance);
            if let Some(paths) = plan(&instance, &mut dist, &reach, order, &Stop::never()) {
                assert!(valid(&instance, &paths), "trial {trial}: {paths:?}");
                planned += 1;
            }
        }
        assert!(planned > 10, "{planned} instances planned");
    }

    #[test]
    fn a_stopped_search_gives_no_plan() {
        let grid = Grid::empty([10, 10, 1]).unwrap();
        let instance = Instance::new(grid, vec![0, 9], vec![99, 90], CollisionModel::Cell).unwrap();
        let reach = ConflictReach::new(&instance.collision, &instance.grid);
        let mut dist = DistTables::new(&instance.grid, &instance.goals);
        let stop = Stop::never();
        stop.cancel();
        assert_eq!(plan(&instance, &mut dist, &reach, vec![0, 1], &stop), None);
    }
}
