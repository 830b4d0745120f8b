//! Prioritized planning by safe-interval search (Silver, "Cooperative pathfinding", 2005;
//! with SIPP as the initial solver of MAPF-LNS2, Li et al., AAAI-22): robots are planned
//! one after the other, each around the paths of the robots planned before it (resting
//! at their goals after their arrival). The robots not planned yet rest at their starts,
//! so that no earlier path runs through a formation that has not left yet.
//!
//! The order is repaired as it goes, not tried again from the start: a robot that finds
//! no path with the starts held, but one through the starts of robots not planned yet,
//! has those robots planned right before it (the robots planned so far keep their paths:
//! the order up to here is the same, so planning them again would give the same paths).
//! A robot found in the way while it waits for robots in its own way (a cycle, each in
//! the other's way, as when two drones swap places) is let go instead: its start is no
//! longer held, and it leaves it in time or finds no path.
//!
//! The search's fallback for a first plan where PIBT stalls: under a large envelope two
//! drones facing each other pass only by a detour that PIBT's greedy steps do not take,
//! and a formation of drones packed at the envelope's spacing leaves PIBT's pushes no
//! room; a safe-interval search finds such detours and waits. Incomplete: a robot may
//! find no path around the robots planned before it; it then goes to the front of the
//! order (the others keeping their relative order) and the new order is tried from the
//! start, as long as the stop allows and at most [`RESTARTS`] times; then once more
//! without the starts held.

use std::collections::VecDeque;

use crate::instance::Instance;
use crate::mapf::reach::ConflictReach;
use crate::mapf::reservations::{Overlay, Reservations, View};
use crate::mapf::sipp::{Outcome, Sipp, World};
use crate::search::dist_table::DistTables;
use crate::stop::{Poll, Stop};
use crate::world::grid::CellIndex;

/// Orders tried at most, with the starts held and again without.
const RESTARTS: usize = 32;
/// Safe-interval expansions of a search with the starts held: this many, plus
/// [`EXPANSIONS_PER_STEP`] per step of the robot's distance. A search boxed in by held
/// starts would otherwise visit every interval of the map before it gives up; past the
/// cap the robots in its way are looked for instead (a search around the planned robots
/// alone), which is cheap when they exist and finds the path when they do not.
const EXPANSIONS: usize = 2_000;
const EXPANSIONS_PER_STEP: usize = 40;
/// Repairs (robots moved before the one in whose way they are) per robot of the fleet
/// at most in one order; past them the order counts as failed at the robot.
const REPAIRS_PER_ROBOT: usize = 4;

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
    let mut tries = 0;
    while tries < RESTARTS {
        tries += 1;
        match Pass::new(instance, reach, starts_held, stop).run(dist, &order) {
            Ok(paths) => return Some(paths),
            Err(Failure::Stopped) => return None,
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
    /// The robot found no path, not even through the starts of the robots not planned.
    NoPath(usize),
}

/// One pass over an order, repaired as it goes.
struct Pass<'a> {
    instance: &'a Instance,
    reach: &'a ConflictReach,
    stop: &'a Stop,
    /// The planned paths, and the starts of the held robots not planned yet.
    table: Reservations,
    /// Robots not planned yet (ignored by the search through their starts).
    unplanned: Vec<bool>,
    /// Robots whose start is held while they are not planned.
    held: Vec<bool>,
    /// The robot being planned (its own held start ignored).
    planning: Vec<bool>,
    /// Robots waiting for the robots in their way to be planned.
    waiting: Vec<bool>,
    sipp: Sipp,
}

impl<'a> Pass<'a> {
    fn new(instance: &'a Instance, reach: &'a ConflictReach, starts_held: bool, stop: &'a Stop) -> Pass<'a> {
        let n = instance.robots();
        let rest = |r: usize| if starts_held { vec![instance.starts[r]] } else { Vec::new() };
        Pass {
            instance,
            reach,
            stop,
            table: Reservations::new(instance.grid.len(), (0..n).map(rest).collect()),
            unplanned: vec![true; n],
            held: vec![starts_held; n],
            planning: vec![false; n],
            waiting: vec![false; n],
            sipp: Sipp::default(),
        }
    }

    /// Plans every robot, in `order` as repaired on the way.
    fn run(mut self, dist: &mut DistTables, order: &[usize]) -> Result<Vec<Vec<CellIndex>>, Failure> {
        let stop = self.stop;
        let mut poll = Poll::new(stop, 256);
        let mut queue: VecDeque<usize> = order.iter().copied().collect();
        let mut repairs = REPAIRS_PER_ROBOT * self.instance.robots();
        while let Some(r) = queue.pop_front() {
            if !self.unplanned[r] {
                continue;
            }
            if stop.expired() {
                return Err(Failure::Stopped);
            }
            // A held start at the goal: no search needed to know it is in the way.
            let at_goal = self.blockers(r, &[self.instance.goals[r]]);
            if !at_goal.is_empty() && repairs > 0 {
                repairs -= 1;
                self.make_way(r, at_goal, &mut queue);
                continue;
            }
            let cap =
                EXPANSIONS + EXPANSIONS_PER_STEP * dist.get(&self.instance.grid, r, self.instance.starts[r]) as usize;
            let path = match self.search(dist, r, Seen::Held, cap, &mut poll) {
                Outcome::Found(path) => path,
                Outcome::Stopped => return Err(Failure::Stopped),
                Outcome::NotFound => match self.search(dist, r, Seen::Planned, usize::MAX, &mut poll) {
                    Outcome::Found(path) => {
                        let blockers = self.blockers(r, &path);
                        if blockers.is_empty() {
                            // Only the cap stopped the first search: this path meets no held start.
                            path
                        } else if repairs == 0 {
                            return Err(Failure::NoPath(r));
                        } else {
                            repairs -= 1;
                            self.make_way(r, blockers, &mut queue);
                            continue;
                        }
                    }
                    Outcome::NotFound => return Err(Failure::NoPath(r)),
                    Outcome::Stopped => return Err(Failure::Stopped),
                },
            };
            self.table.remove(r);
            self.table.insert(r, path);
            (self.unplanned[r], self.waiting[r]) = (false, false);
        }
        Ok(self.table.paths)
    }

    /// Robot r's earliest path around the planned robots, and the held starts too
    /// ([`Seen::Held`]) or not.
    fn search(&mut self, dist: &mut DistTables, r: usize, seen: Seen, cap: usize, poll: &mut Poll) -> Outcome {
        let instance = self.instance;
        let quiet = self.table.paths.iter().map(|p| p.len() as u32).max().unwrap_or(1);
        let mut own = dist.take(r);
        self.planning[r] = true;
        let outcome = {
            let world =
                World { grid: &instance.grid, model: &instance.collision, reach: self.reach, layout: dist.layout() };
            let ignored = match seen {
                Seen::Held => &self.planning,
                Seen::Planned => &self.unplanned,
            };
            let overlay = Overlay::default();
            let view = View { base: &self.table, in_group: ignored, overlay: &overlay };
            let ends = (instance.starts[r], instance.goals[r]);
            self.sipp.plan(&world, &view, &mut own, ends, u32::MAX / 2, quiet, cap, poll)
        };
        self.planning[r] = false;
        dist.put_back(r, own);
        outcome
    }

    /// The held robots other than r, not planned yet, whose starts `path` meets.
    fn blockers(&self, r: usize, path: &[CellIndex]) -> Vec<usize> {
        let (model, starts) = (&self.instance.collision, &self.instance.starts);
        let mut found: Vec<usize> = Vec::new();
        for &c in path {
            self.reach.around_step(c, c, |w| {
                for j in self.table.robots_in(w) {
                    if j != r && self.unplanned[j] && self.held[j] && model.cells_conflict(c, starts[j]) {
                        found.push(j);
                    }
                }
                true
            });
        }
        // In the order the path meets them, each once.
        let mut seen = vec![false; self.unplanned.len()];
        found.retain(|&j| !std::mem::replace(&mut seen[j], true));
        found
    }

    /// Robot r waits for `blockers` to be planned first; a blocker that is itself waiting
    /// (r is in its way, directly or not) is let go instead.
    fn make_way(&mut self, r: usize, blockers: Vec<usize>, queue: &mut VecDeque<usize>) {
        self.waiting[r] = true;
        queue.push_front(r);
        for &j in blockers.iter().rev() {
            if self.waiting[j] {
                self.held[j] = false;
                self.table.remove(j);
            } else {
                queue.push_front(j);
            }
        }
    }
}

/// What a search of [`Pass`] sees besides the planned robots.
#[derive(Clone, Copy)]
enum Seen {
    /// The starts of the held robots not planned yet.
    Held,
    /// Nothing else.
    Planned,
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

    /// Plans `order` in one pass (no order tried again), as `plan` would first.
    fn one_pass(instance: &Instance, order: &[usize]) -> Option<Vec<Vec<CellIndex>>> {
        let reach = ConflictReach::new(&instance.collision, &instance.grid);
        let mut dist = DistTables::new(&instance.grid, &instance.goals);
        let stop = Stop::never();
        Pass::new(instance, &reach, true, &stop).run(&mut dist, order).ok()
    }

    #[test]
    fn a_robot_whose_goal_is_held_has_the_holder_planned_first_in_the_same_pass() {
        // A row of three robots, each going to the start of the next one: planned in
        // the given order (the first one first), each waits for the robot at its goal.
        let grid = Grid::empty([8, 3, 1]).unwrap();
        let at = |x: u32| grid.index([x, 1, 0]);
        let (starts, goals) = (vec![at(0), at(2), at(4)], vec![at(2), at(4), at(6)]);
        let instance = Instance::new(grid, starts, goals, CollisionModel::Cell).unwrap();
        let paths = one_pass(&instance, &[0, 1, 2]).expect("one pass repairs the order");
        assert!(valid(&instance, &paths), "{paths:?}");
        assert_eq!(paths.iter().map(|p| p.len() - 1).sum::<usize>(), 6, "no robot waits: {paths:?}");
    }

    #[test]
    fn two_robots_at_each_others_goals_are_planned_in_one_pass() {
        // Each robot's goal is the other's start, in a room wide enough to pass: one of
        // them is let go (its start no longer held) and leaves before the other comes.
        let grid = Grid::empty([6, 3, 1]).unwrap();
        let (a, b) = (grid.index([0, 1, 0]), grid.index([5, 1, 0]));
        for model in [CollisionModel::Cell, CollisionModel::Strict] {
            let instance = Instance::new(grid.clone(), vec![a, b], vec![b, a], model).unwrap();
            let paths = one_pass(&instance, &[0, 1]).expect("a cycle is broken in the pass");
            assert!(valid(&instance, &paths), "{paths:?}");
        }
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
