//! Preferred paths spread over the map before the search: space utilisation optimisation
//! (Han & Yu, "Optimizing space utilization for more effective multi-robot path planning",
//! ICRA 2022), as LaCAM3 uses it to guide PIBT (Okumura, "Engineering LaCAM*", AAMAS-24).
//!
//! Each robot in turn, in a random order (in batches planned in parallel), takes the path
//! from its start to its goal that meets the fewest other robots' paths (then the
//! shortest), among the simple paths at most [`MARGIN`] steps longer than its distance;
//! rounds go on, replanning the robots that still meet others, while the number of
//! meetings goes down. PIBT then prefers, in a cell of a robot's path, the path's next cell: robots
//! spread over parallel corridors instead of all taking the same shortest one, and on
//! large maps the first plan is then close to the sum of the distances.
//!
//! A meeting is what the collision model calls a conflict: a step of one path against the
//! step of another at the same time (found through [`ConflictReach`]), or a step against a
//! robot resting at its goal after its arrival. The search per robot is over cells, not
//! (cell, step) pairs: a cell is entered once, at the step the path reaches it.

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::sync::Mutex;

use rayon::prelude::*;

use crate::instance::Instance;
use crate::mapf::reach::ConflictReach;
use crate::mapf::reservations::position;
use crate::mapf::rng::Rng;
use crate::search::dist_table::{DistTable, DistTables, Layout, UNREACHABLE};
use crate::stop::{Poll, Stop};
use crate::world::grid::CellIndex;

/// Steps a spread path may be longer than the robot's distance (LaCAM3's default).
pub(crate) const MARGIN: u32 = 10;
/// Robots replanned in parallel against the same paths.
const BATCH: usize = 32;
/// Rounds at least, and at most.
const MIN_ROUNDS: usize = 2;
const MAX_ROUNDS: usize = 16;

/// Where every robot's path is at every step, several robots per cell and step allowed.
struct Crowd {
    paths: Vec<Vec<CellIndex>>,
    /// Per cell, (step, robot) of every path's visit, sorted.
    visits: Vec<Vec<(u32, u32)>>,
    /// Per cell, the robots resting there after their arrival, with the arrival.
    resting: Vec<Vec<(u32, u32)>>,
}

impl Crowd {
    fn new(cells: usize, robots: usize) -> Crowd {
        Crowd { paths: vec![Vec::new(); robots], visits: vec![Vec::new(); cells], resting: vec![Vec::new(); cells] }
    }

    /// Enters robot r's path.
    fn insert(&mut self, r: usize, path: Vec<CellIndex>) {
        for (t, &c) in path.iter().enumerate() {
            let list = &mut self.visits[c as usize];
            let at = list.partition_point(|&(s, _)| s < t as u32);
            list.insert(at, (t as u32, r as u32));
        }
        if let Some(&goal) = path.last() {
            self.resting[goal as usize].push(((path.len() - 1) as u32, r as u32));
        }
        self.paths[r] = path;
    }

    /// Takes robot r's path out (a path of one cell was never entered: it meets no one).
    fn remove(&mut self, r: usize) {
        let path = std::mem::take(&mut self.paths[r]);
        for (t, &c) in path.iter().enumerate() {
            self.visits[c as usize].retain(|&v| v != (t as u32, r as u32));
        }
        if let Some(&goal) = path.last() {
            self.resting[goal as usize].retain(|&(_, j)| j != r as u32);
        }
    }

    /// Robots other than r whose step into the next step t + 1 conflicts with (u, v).
    fn meetings(
        &self,
        instance: &Instance,
        reach: &ConflictReach,
        r: usize,
        (u, v): (CellIndex, CellIndex),
        t: u32,
    ) -> u32 {
        let model = &instance.collision;
        let mut count = 0;
        reach.around_step(u, v, |w| {
            let list = &self.visits[w as usize];
            let first = list.partition_point(|&(s, _)| s < t + 1);
            for &(_, j) in list[first..].iter().take_while(|&&(s, _)| s == t + 1) {
                let from = position(&self.paths[j as usize], t);
                count += (j as usize != r && model.steps_conflict((u, v), (from, w))) as u32;
            }
            for &(arrival, j) in &self.resting[w as usize] {
                // Resting from its arrival on (its visit at the arrival counted above).
                if arrival < t + 1 && j as usize != r {
                    count += model.steps_conflict((u, v), (w, w)) as u32;
                }
            }
            true
        });
        count
    }

    /// Meetings of robot r's steps with the other robots' (resting ones included).
    fn meetings_of(&self, instance: &Instance, reach: &ConflictReach, r: usize) -> u64 {
        self.path_meetings(instance, reach, r, &self.paths[r])
    }

    /// Meetings of `path`'s steps, as robot r's, with the other robots'.
    fn path_meetings(&self, instance: &Instance, reach: &ConflictReach, r: usize, path: &[CellIndex]) -> u64 {
        path.windows(2).enumerate().map(|(t, s)| self.meetings(instance, reach, r, (s[0], s[1]), t as u32) as u64).sum()
    }
}

/// A frontier entry: (meetings, steps + distance, cell) least first, then the most steps
/// (on a plateau of equal length the search heads for the goal instead of widening),
/// with its steps and the cell it is reached from.
type Entry = (Reverse<(u32, u32, Reverse<u32>, CellIndex)>, CellIndex);

/// Scratch of [`least_crowded`]: per cell the cell it was first reached from.
struct Parents {
    of: Vec<CellIndex>,
    touched: Vec<CellIndex>,
}

const NO_PARENT: CellIndex = CellIndex::MAX;

/// Robot r's path of fewest meetings (then shortest) among simple paths of at most
/// `longest` steps, with its meetings; `None` when the stop said stop or no such path
/// exists.
fn least_crowded(
    instance: &Instance,
    reach: &ConflictReach,
    crowd: &Crowd,
    (dist, layout): (&mut DistTable, &Layout),
    (r, longest): (usize, u32),
    parents: &mut Parents,
    poll: &mut Poll,
) -> Option<(Vec<CellIndex>, u32)> {
    let grid = &instance.grid;
    let (start, goal) = (instance.starts[r], instance.goals[r]);
    let mut open: BinaryHeap<Entry> = BinaryHeap::new();
    open.push((Reverse((0, dist.get(grid, layout, start), Reverse(0), start)), start));
    let mut found = None;
    let mut out = [0; 6];
    while let Some((Reverse((meetings, _, Reverse(steps), c)), from)) = open.pop() {
        if poll.expired() {
            break;
        }
        if parents.of[c as usize] != NO_PARENT {
            continue;
        }
        parents.of[c as usize] = from;
        parents.touched.push(c);
        if c == goal {
            found = Some(meetings);
            break;
        }
        let n = grid.free_neighbours(c, &mut out);
        for &v in &out[..n] {
            let d = dist.get(grid, layout, v);
            if parents.of[v as usize] != NO_PARENT || d == UNREACHABLE || steps + 1 + d > longest {
                continue;
            }
            let m = meetings + crowd.meetings(instance, reach, r, (c, v), steps);
            open.push((Reverse((m, steps + 1 + d, Reverse(steps + 1), v)), c));
        }
    }
    let path = found.map(|meetings| {
        let mut path = vec![goal];
        while *path.last().unwrap() != start {
            path.push(parents.of[*path.last().unwrap() as usize]);
        }
        path.reverse();
        (path, meetings)
    });
    for c in parents.touched.drain(..) {
        parents.of[c as usize] = NO_PARENT;
    }
    path
}

/// A robot of a batch, its table, its new path and the meetings it was planned with.
type Task = (usize, DistTable, Option<(Vec<CellIndex>, u32)>);

/// Robot r's least crowded path; `None` when the stop cut the search short, or detours
/// closed every way within the margin (the robot then keeps what it has).
fn plan_one(
    instance: &Instance,
    reach: &ConflictReach,
    crowd: &Crowd,
    (table, layout): (&mut DistTable, &Layout),
    r: usize,
    parents: &mut Parents,
    stop: &Stop,
) -> Option<(Vec<CellIndex>, u32)> {
    let mut poll = Poll::new(stop, 64);
    let longest = table.get(&instance.grid, layout, instance.starts[r]).saturating_add(MARGIN);
    let found = least_crowded(instance, reach, crowd, (table, layout), (r, longest), parents, &mut poll);
    found.filter(|_| !poll.expired())
}

/// Per robot its latest path, or its start alone (no preference) if it has none yet.
fn finished(mut paths: Vec<Vec<CellIndex>>, instance: &Instance) -> Vec<Vec<CellIndex>> {
    for (r, path) in paths.iter_mut().enumerate() {
        if path.is_empty() {
            path.push(instance.starts[r]);
        }
    }
    paths
}

/// Per robot a path from its start to its goal, spread as the module says; when `stop`
/// says stop, what the rounds had so far (a robot without a path yet has its start
/// alone, which PIBT ignores).
///
/// Robots are replanned in batches of [`BATCH`], in parallel, each against the paths as
/// they were before the batch; the new paths are then entered in the batch's order, and
/// a robot whose path meets more than planned (robots of its batch moved into its way)
/// is replanned then against the paths as they are, as in a sequential round. The
/// batches, not the threads, decide the paths.
pub(crate) fn spread(
    instance: &Instance,
    reach: &ConflictReach,
    dist: &mut DistTables,
    seed: u64,
    stop: &Stop,
) -> Vec<Vec<CellIndex>> {
    let n = instance.robots();
    let grid = &instance.grid;
    let mut crowd = Crowd::new(grid.len(), n);
    let mut rng = Rng::new(seed.wrapping_add(3));
    let scratch = Mutex::new(Vec::new());
    let parents_of = || {
        let reused = scratch.lock().expect("no panic while held").pop();
        reused.unwrap_or_else(|| Parents { of: vec![NO_PARENT; grid.len()], touched: Vec::new() })
    };
    let give_back = |parents: Parents| scratch.lock().expect("no panic while held").push(parents);
    let mut order: Vec<usize> = (0..n).collect();
    let mut last = u64::MAX;
    let mut kept: Option<Vec<Vec<CellIndex>>> = None;
    for round in 0..MAX_ROUNDS {
        rng.shuffle(&mut order);
        for batch in order.chunks(BATCH) {
            let mut tasks: Vec<Task> = batch.iter().map(|&r| (r, dist.take(r), None)).collect();
            let layout = dist.layout();
            tasks.par_iter_mut().for_each(|(r, table, out)| {
                let mut parents = parents_of();
                *out = plan_one(instance, reach, &crowd, (table, layout), *r, &mut parents, stop);
                give_back(parents);
            });
            for (r, mut table, out) in tasks {
                let mut path = out;
                if path
                    .as_ref()
                    .is_some_and(|(p, planned)| crowd.path_meetings(instance, reach, r, p) > *planned as u64)
                {
                    let mut parents = parents_of();
                    path = plan_one(instance, reach, &crowd, (&mut table, dist.layout()), r, &mut parents, stop);
                    give_back(parents);
                }
                dist.put_back(r, table);
                if let Some((path, _)) = path {
                    crowd.remove(r);
                    crowd.insert(r, path);
                }
            }
            if stop.expired() {
                return finished(crowd.paths, instance);
            }
        }
        let per_robot: Vec<u64> = (0..n).map(|r| crowd.meetings_of(instance, reach, r)).collect();
        let meetings: u64 = per_robot.iter().sum();
        if round + 1 >= MIN_ROUNDS && meetings >= last {
            break;
        }
        kept = Some(crowd.paths.clone());
        last = meetings;
        if meetings == 0 {
            break;
        }
        // A robot that meets no one keeps its path: its search would put meetings first
        // and find none to remove (LaCAM3 replans every robot every round).
        order = (0..n).filter(|&r| per_robot[r] > 0).collect();
    }
    finished(kept.unwrap_or(crowd.paths), instance)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::CollisionModel;
    use crate::testutil::XorShift;
    use crate::world::grid::Grid;

    fn instance(grid: Grid, starts: Vec<CellIndex>, goals: Vec<CellIndex>, model: CollisionModel) -> Instance {
        Instance::new(grid, starts, goals, model).unwrap()
    }

    fn spread_of(instance: &Instance, seed: u64, stop: &Stop) -> Vec<Vec<CellIndex>> {
        let reach = ConflictReach::new(&instance.collision, &instance.grid);
        let mut dist = DistTables::new(&instance.grid, &instance.goals);
        spread(instance, &reach, &mut dist, seed, stop)
    }

    #[test]
    fn spread_paths_are_walks_to_the_goal_within_the_margin_and_repeat_for_a_seed() {
        let mut rng = XorShift(3);
        for model in [CollisionModel::Cell, CollisionModel::Strict] {
            for _ in 0..20 {
                let dims = [12, 9, 1];
                let blocked: Vec<bool> = (0..108).map(|_| rng.below(100) < 20).collect();
                let grid = Grid::new(dims, blocked).unwrap();
                let components = crate::world::components::connected_components(&grid);
                let free: Vec<CellIndex> = (0..108).filter(|&c| !grid.is_blocked(c)).collect();
                let size = |c: CellIndex| components.sizes[components.labels[c as usize] as usize];
                let biggest = free.iter().copied().max_by_key(|&c| size(c)).unwrap();
                let mut pool: Vec<CellIndex> = free.into_iter().filter(|&c| components.connected(c, biggest)).collect();
                let robots = 2 + rng.below(10) as usize;
                if pool.len() < 2 * robots {
                    continue;
                }
                let mut draw = || pool.swap_remove(rng.below(pool.len() as u64) as usize);
                let starts: Vec<CellIndex> = (0..robots).map(|_| draw()).collect();
                let goals: Vec<CellIndex> = (0..robots).map(|_| draw()).collect();
                let inst = instance(grid.clone(), starts.clone(), goals.clone(), model.clone());
                let paths = spread_of(&inst, 7, &Stop::never());
                let mut dist = DistTables::new(&grid, &goals);
                for (r, p) in paths.iter().enumerate() {
                    assert_eq!((p[0], p[p.len() - 1]), (starts[r], goals[r]));
                    assert!(p.len() - 1 <= (dist.get(&grid, r, starts[r]) + MARGIN) as usize);
                    let mut out = [0; 6];
                    for w in p.windows(2) {
                        let n = grid.free_neighbours(w[0], &mut out);
                        assert!(out[..n].contains(&w[1]), "{p:?}");
                    }
                }
                let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
                assert_eq!(
                    one.install(|| spread_of(&inst, 7, &Stop::never())),
                    paths,
                    "the batches decide, not the threads"
                );
            }
        }
    }

    #[test]
    fn robots_meeting_head_on_take_parallel_corridors() {
        // Two corridors (rows 0 and 2) between the end columns, a wall between them: two
        // robots crossing each other take one each instead of both the shortest.
        let (w, h) = (9u32, 3u32);
        let blocked: Vec<bool> = (0..w * h).map(|c| c / w == 1 && c % w != 0 && c % w != w - 1).collect();
        let grid = Grid::new([w, h, 1], blocked).unwrap();
        let (left, right) = (0, w - 1);
        let inst = instance(grid, vec![left, right], vec![right, left], CollisionModel::Cell);
        let paths = spread_of(&inst, 1, &Stop::never());
        let rows = |p: &Vec<CellIndex>| p.iter().map(|c| c / w).max().unwrap();
        assert_ne!(rows(&paths[0]), rows(&paths[1]), "{paths:?}");
        let crowd_free = paths[0].iter().zip(&paths[1]).all(|(a, b)| a != b);
        assert!(crowd_free, "{paths:?}");
    }

    #[test]
    fn a_stopped_spread_returns_after_one_batch() {
        // 100 robots from the left column to the right one of a 40 x 40 grid; the stop has
        // said stop already, so only the first batch is planned.
        let grid = Grid::empty([40, 40, 1]).unwrap();
        let starts: Vec<CellIndex> = (0..40).chain(40 * 10..40 * 10 + 40).chain(40 * 20..40 * 20 + 20).collect();
        let goals: Vec<CellIndex> = starts.iter().map(|&c| 1599 - c).collect();
        let inst = instance(grid, starts.clone(), goals.clone(), CollisionModel::Cell);
        let stop = Stop::never();
        stop.cancel();
        let paths = spread_of(&inst, 1, &stop);
        let planned = paths.iter().filter(|p| p.len() > 1).count();
        assert!(planned > 0 && planned <= BATCH, "{planned} robots planned");
        for (r, p) in paths.iter().enumerate() {
            assert!(p == &vec![starts[r]] || (p[0] == starts[r] && p[p.len() - 1] == goals[r]));
        }
    }
}
