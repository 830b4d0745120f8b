//! Large-neighbourhood search after the first plan (Li et al., "Anytime multi-agent path
//! finding via large neighborhood search", IJCAI-21): remove a group of robots, replan them
//! one at a time by space-time A* against the others' fixed paths, keep the new paths when
//! the objective improves.
//!
//! Groups are drawn three ways, chosen by adaptive weights as in the paper: a delayed
//! robot with the robots standing on its shortest path when it would pass, the robots
//! passing near a junction, and robots at random.
//!
//! The fixed paths are held in a space-time table (time, cell) -> robot; a robot that has
//! arrived stays at its goal forever, held in a table of parked robots. A step is checked
//! by asking the collision model about every robot found at the model's conflict offsets
//! ([`ConflictReach`]), so this search, too, works for every model.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use rustc_hash::FxHashMap;

use crate::instance::Instance;
use crate::mapf::reach::ConflictReach;
use crate::mapf::rng::Rng;
use crate::mapf::{progress, Clock, MapfOptions, MapfStats, Objective};
use crate::search::dist_table::{DistTables, UNREACHABLE};
use crate::solution::{LowerBounds, Solution};
use crate::world::grid::CellIndex;

/// A* expansions allowed per replanned robot.
const EXPANSIONS: usize = 50_000;

/// Entries a dense space-time table may have before a hash table is used instead.
const DENSE_ENTRIES: usize = 32 << 20;

/// (time, cell) -> robot: a flat array while it is small enough, a hash table beyond.
struct SpaceTime {
    cells: usize,
    dense: Option<Vec<u32>>,
    sparse: FxHashMap<u64, u32>,
}

impl SpaceTime {
    fn new(cells: usize, horizon: usize) -> SpaceTime {
        let dense = (cells * horizon * 2 <= DENSE_ENTRIES).then(|| vec![u32::MAX; cells * horizon * 2]);
        SpaceTime { cells, dense, sparse: FxHashMap::default() }
    }

    #[inline]
    fn get(&self, t: usize, c: CellIndex) -> Option<u32> {
        match &self.dense {
            Some(d) => d.get(t * self.cells + c as usize).copied().filter(|&r| r != u32::MAX),
            None => self.sparse.get(&key(t, c)).copied(),
        }
    }

    fn set(&mut self, t: usize, c: CellIndex, r: u32) {
        if let Some(d) = &mut self.dense {
            let i = t * self.cells + c as usize;
            if i >= d.len() {
                if (t + 1) * self.cells * 2 > DENSE_ENTRIES {
                    // Grown beyond the budget: move to the hash table.
                    for (k, &v) in d.iter().enumerate().filter(|(_, &v)| v != u32::MAX) {
                        self.sparse.insert(key(k / self.cells, (k % self.cells) as u32), v);
                    }
                    self.dense = None;
                    self.sparse.insert(key(t, c), r);
                    return;
                }
                d.resize((t + 1) * self.cells * 2, u32::MAX);
            }
            d[i] = r;
        } else {
            self.sparse.insert(key(t, c), r);
        }
    }

    fn clear(&mut self, t: usize, c: CellIndex) {
        match &mut self.dense {
            Some(d) => {
                if let Some(x) = d.get_mut(t * self.cells + c as usize) {
                    *x = u32::MAX;
                }
            }
            None => {
                self.sparse.remove(&key(t, c));
            }
        }
    }
}

/// The states one A* has reached, with the cell each was reached from: flat arrays
/// stamped per search while (time, cell) fits the dense budget, a hash table beyond.
struct Visited {
    cells: usize,
    stamp: Vec<u32>,
    came: Vec<CellIndex>,
    search: u32,
    sparse: FxHashMap<u64, CellIndex>,
}

impl Visited {
    fn new(cells: usize) -> Visited {
        Visited { cells, stamp: Vec::new(), came: Vec::new(), search: 0, sparse: FxHashMap::default() }
    }

    fn start(&mut self) {
        self.search += 1;
        self.sparse.clear();
    }

    fn dense(&self, t: usize) -> bool {
        (t + 1) * self.cells <= DENSE_ENTRIES / 2
    }

    #[inline]
    fn get(&self, t: usize, c: CellIndex) -> Option<CellIndex> {
        if self.dense(t) {
            let i = t * self.cells + c as usize;
            (self.stamp.get(i) == Some(&self.search)).then(|| self.came[i])
        } else {
            self.sparse.get(&key(t, c)).copied()
        }
    }

    fn insert(&mut self, t: usize, c: CellIndex, from: CellIndex) {
        if self.dense(t) {
            let i = t * self.cells + c as usize;
            if i >= self.stamp.len() {
                self.stamp.resize((t + 1) * self.cells, 0);
                self.came.resize((t + 1) * self.cells, 0);
            }
            self.stamp[i] = self.search;
            self.came[i] = from;
        } else {
            self.sparse.insert(key(t, c), from);
        }
    }
}

/// Paths of every robot (each ends at its arrival), and the tables over them.
struct Fleet<'a> {
    instance: &'a Instance,
    reach: &'a ConflictReach,
    paths: Vec<Vec<CellIndex>>,
    at: SpaceTime,
    /// Per cell, the robot whose goal it is and its arrival, or (u32::MAX, _).
    parked: Vec<(u32, u32)>,
    visited: Visited,
}

fn key(t: usize, c: CellIndex) -> u64 {
    ((t as u64) << 32) | c as u64
}

impl<'a> Fleet<'a> {
    fn new(instance: &'a Instance, reach: &'a ConflictReach, solution: &Solution) -> Fleet<'a> {
        let paths: Vec<Vec<CellIndex>> =
            solution.cells.iter().zip(&solution.costs.arrivals).map(|(cells, &a)| cells[..=a].to_vec()).collect();
        let horizon = paths.iter().map(Vec::len).max().unwrap_or(1);
        let at = SpaceTime::new(instance.grid.len(), horizon);
        let cells = instance.grid.len();
        let parked = vec![(u32::MAX, 0); cells];
        let mut fleet = Fleet { instance, reach, paths: Vec::new(), at, parked, visited: Visited::new(cells) };
        fleet.paths = vec![Vec::new(); paths.len()];
        for (r, p) in paths.into_iter().enumerate() {
            fleet.insert(r, p);
        }
        fleet
    }

    fn insert(&mut self, r: usize, path: Vec<CellIndex>) {
        for (t, &c) in path.iter().enumerate() {
            self.at.set(t, c, r as u32);
        }
        let last = path.len() - 1;
        self.parked[path[last] as usize] = (r as u32, last as u32);
        self.paths[r] = path;
    }

    fn remove(&mut self, r: usize) -> Vec<CellIndex> {
        let path = std::mem::take(&mut self.paths[r]);
        for (t, &c) in path.iter().enumerate() {
            self.at.clear(t, c);
        }
        self.parked[path[path.len() - 1] as usize] = (u32::MAX, 0);
        path
    }

    /// The robot at cell c at time t, if any.
    fn occupant(&self, t: usize, c: CellIndex) -> Option<usize> {
        if let Some(r) = self.at.get(t, c) {
            return Some(r as usize);
        }
        match self.parked[c as usize] {
            (r, from) if r != u32::MAX && t >= from as usize => Some(r as usize),
            _ => None,
        }
    }

    fn cell_at(&self, r: usize, t: usize) -> CellIndex {
        let p = &self.paths[r];
        p[t.min(p.len() - 1)]
    }

    fn horizon(&self) -> usize {
        self.paths.iter().map(|p| p.len()).max().unwrap_or(1)
    }

    /// True when a step u -> v from time t to t + 1 conflicts with no fixed robot.
    fn step_free(&self, u: CellIndex, v: CellIndex, t: usize) -> bool {
        let model = &self.instance.collision;
        self.reach.around_step(u, v, |w| match self.occupant(t + 1, w) {
            Some(j) => !model.steps_conflict((u, v), (self.cell_at(j, t), w)),
            None => true,
        })
    }

    /// The first time from which a robot may rest at g forever: after the last step of a
    /// fixed robot that conflicts with resting there.
    fn free_from(&self, g: CellIndex) -> usize {
        let model = &self.instance.collision;
        let mut last = 0;
        for t in 1..self.horizon() {
            self.reach.around_step(g, g, |w| {
                if let Some(j) = self.at.get(t, w) {
                    if model.steps_conflict((g, g), (self.cell_at(j as usize, t - 1), w)) {
                        last = t;
                    }
                }
                true
            });
        }
        last
    }

    /// True when `path` conflicts with no fixed robot, resting at its end included.
    fn path_free(&self, path: &[CellIndex]) -> bool {
        path.windows(2).enumerate().all(|(t, w)| self.step_free(w[0], w[1], t))
            && self.free_from(path[path.len() - 1]) < path.len()
    }

    /// Space-time A* for robot r from its start to its goal, around the fixed robots,
    /// arriving at `max_t` at the latest.
    fn plan(&mut self, dist: &mut DistTables, r: usize, max_t: usize) -> Option<Vec<CellIndex>> {
        let grid = &self.instance.grid;
        let (start, goal) = (self.instance.starts[r], self.instance.goals[r]);
        let rest = self.free_from(goal);
        let mut open = BinaryHeap::new();
        let mut visited = std::mem::replace(&mut self.visited, Visited::new(0));
        visited.start();
        let h0 = (dist.get(grid, r, start) as usize).max(rest);
        open.push((Reverse(h0), 0usize, start));
        visited.insert(0, start, start);
        let mut out = [0; 6];
        let mut expansions = 0;
        while let Some((Reverse(f), t, u)) = open.pop() {
            if f > max_t {
                break;
            }
            if u == goal && t >= rest {
                let mut path = vec![u];
                let mut c = u;
                for k in (1..=t).rev() {
                    c = visited.get(k, c).expect("a reached state has a parent");
                    path.push(c);
                }
                path.reverse();
                self.visited = visited;
                return Some(path);
            }
            expansions += 1;
            if expansions > EXPANSIONS {
                break;
            }
            let n = grid.free_neighbours(u, &mut out);
            let mut next = out;
            next[..n].sort_unstable();
            for &v in next[..n].iter().chain(std::iter::once(&u)) {
                // Each state is queued once, when first reached: unit steps make that its
                // shortest time, so no state needs reopening.
                if visited.get(t + 1, v).is_some() || !self.step_free(u, v, t) {
                    continue;
                }
                let h = dist.get(grid, r, v);
                if h == UNREACHABLE {
                    continue;
                }
                visited.insert(t + 1, v, u);
                // The robot cannot rest at its goal before `rest`: still admissible.
                let h = (h as usize).max(rest.saturating_sub(t + 1));
                open.push((Reverse(t + 1 + h), t + 1, v));
            }
        }
        self.visited = visited;
        None
    }
}

/// Draws groups of robots to replan.
struct Groups {
    weights: [f64; 3],
    junctions: Vec<CellIndex>,
}

impl Groups {
    fn new(instance: &Instance) -> Groups {
        let grid = &instance.grid;
        let mut out = [0; 6];
        let junctions =
            (0..grid.len() as u32).filter(|&c| !grid.is_blocked(c) && grid.free_neighbours(c, &mut out) >= 3).collect();
        Groups { weights: [1.0; 3], junctions }
    }

    fn pick_kind(&self, rng: &mut Rng) -> usize {
        let total: f64 = self.weights.iter().sum();
        let mut x = rng.unit() as f64 * total;
        for (k, w) in self.weights.iter().enumerate() {
            if x < *w {
                return k;
            }
            x -= w;
        }
        2
    }

    fn draw(&self, kind: usize, fleet: &Fleet, dist: &mut DistTables, rng: &mut Rng, size: usize) -> Vec<usize> {
        let n = fleet.paths.len();
        let mut group: Vec<usize> = Vec::new();
        let add = |r: usize, group: &mut Vec<usize>| {
            if group.len() < size && !group.contains(&r) {
                group.push(r);
            }
        };
        match kind {
            0 => {
                // A delayed robot, drawn by delay, and the robots on its shortest path.
                let grid = &fleet.instance.grid;
                let delays: Vec<usize> = (0..n)
                    .map(|r| fleet.paths[r].len() - 1 - dist.get(grid, r, fleet.instance.starts[r]) as usize)
                    .collect();
                let total: usize = delays.iter().sum();
                if total == 0 {
                    return group;
                }
                let mut x = rng.below(total);
                let a = delays.iter().position(|&d| {
                    if x < d {
                        true
                    } else {
                        x -= d;
                        false
                    }
                });
                let a = a.unwrap_or(0);
                add(a, &mut group);
                let mut c = fleet.instance.starts[a];
                let mut out = [0; 6];
                for t in 0.. {
                    for dt in 0..=delays[a].min(8) {
                        fleet.reach.around(c, |w| {
                            if let Some(j) = fleet.occupant(t + dt, w) {
                                add(j, &mut group);
                            }
                            true
                        });
                    }
                    let d = dist.get(grid, a, c);
                    if d == 0 || group.len() >= size {
                        break;
                    }
                    let k = grid.free_neighbours(c, &mut out);
                    c = *out[..k].iter().find(|&&v| dist.get(grid, a, v) + 1 == d).expect("a step towards the goal");
                }
            }
            1 => {
                // Robots passing near a junction.
                let v = self.junctions[rng.below(self.junctions.len())];
                let horizon = fleet.horizon();
                let (mut around, mut out) = (vec![v], [0; 6]);
                let k = fleet.instance.grid.free_neighbours(v, &mut out);
                around.extend_from_slice(&out[..k]);
                for t in 0..horizon {
                    for &c in &around {
                        if let Some(j) = fleet.occupant(t, c) {
                            add(j, &mut group);
                        }
                    }
                }
            }
            _ => {}
        }
        while group.len() < size.min(n) {
            add(rng.below(n), &mut group);
        }
        group
    }
}

fn cost(objective: Objective, paths: &[Vec<CellIndex>]) -> (usize, usize) {
    let soc: usize = paths.iter().map(|p| p.len() - 1).sum();
    let makespan = paths.iter().map(|p| p.len() - 1).max().unwrap_or(0);
    match objective {
        Objective::Makespan => (makespan, soc),
        Objective::SumOfCosts => (soc, makespan),
    }
}

/// Replans in a row without an improvement after which a search without a deadline ends.
const UNLIMITED_PATIENCE: usize = 2_000;

/// Improves `solution` until the clock stops it (or, without a deadline, until
/// `UNLIMITED_PATIENCE` replans in a row found nothing better).
#[allow(clippy::too_many_arguments)]
pub(crate) fn improve(
    instance: &Instance,
    dist: &mut DistTables,
    reach: &ConflictReach,
    options: &MapfOptions,
    lower_bounds: &LowerBounds,
    solution: &mut Solution,
    stats: &mut MapfStats,
    clock: &mut Clock,
) {
    let n = instance.robots();
    if n < 2 {
        return;
    }
    let mut fleet = Fleet::new(instance, reach, solution);
    let mut groups = Groups::new(instance);
    let mut rng = Rng::new(options.seed.wrapping_add(2));
    let mut best = cost(options.objective, &fleet.paths);
    // Group size adapts: it grows after an improvement, shrinks after a failed replan.
    let mut size = 16.0f64.min(n as f64);
    // Without a deadline the search ends once this many replans in a row found nothing
    // better: a search with no time limit must still end.
    let mut fruitless = 0usize;
    loop {
        if options.stop.deadline().is_none() && fruitless >= UNLIMITED_PATIENCE {
            break;
        }
        let (makespan, soc) = {
            let c = cost(Objective::Makespan, &fleet.paths);
            (c.0, c.1)
        };
        if clock.expired(|t| progress("improve", t, 0, stats.refinements_tried, Some((makespan, soc)))) {
            break;
        }
        if soc == lower_bounds.sum_of_costs && makespan == lower_bounds.makespan {
            break;
        }
        let kind = groups.pick_kind(&mut rng);
        let mut group = groups.draw(kind, &fleet, dist, &mut rng, (size as usize).max(2));
        if options.objective == Objective::Makespan && rng.below(2) == 0 {
            let last = (0..n).max_by_key(|&r| (fleet.paths[r].len(), Reverse(r))).unwrap();
            if !group.contains(&last) {
                group[0] = last;
            }
        }
        rng.shuffle(&mut group);
        stats.refinements_tried += 1;
        fruitless += 1;
        let old: Vec<(usize, Vec<CellIndex>)> = group.iter().map(|&r| (r, fleet.remove(r))).collect();
        let loose = fleet.horizon().max(old.iter().map(|(_, p)| p.len()).max().unwrap_or(0)) + 64;
        // Under sum of costs, the group's new arrivals must sum to less than the old ones:
        // each robot gets what is left once the others' shortest distances are set aside.
        let grid = &instance.grid;
        let mut budget = old.iter().map(|(_, p)| p.len() - 1).sum::<usize>().saturating_sub(1);
        let mut rest_lb: usize = group.iter().map(|&r| dist.get(grid, r, instance.starts[r]) as usize).sum();
        let mut planned: Vec<usize> = Vec::new();
        let mut ok = true;
        for &r in &group {
            let own = dist.get(grid, r, instance.starts[r]) as usize;
            rest_lb -= own;
            let max_t = match options.objective {
                Objective::SumOfCosts => match budget.checked_sub(rest_lb) {
                    Some(b) => b.min(loose),
                    None => {
                        ok = false;
                        break;
                    }
                },
                Objective::Makespan => loose,
            };
            let mut pl = fleet.plan(dist, r, max_t);
            if pl.is_none() {
                // The old path, when the robots replanned before left it free.
                let old_path = &old.iter().find(|(k, _)| *k == r).expect("a group member").1;
                if old_path.len() <= max_t + 1 && fleet.path_free(old_path) {
                    pl = Some(old_path.clone());
                }
            }
            if let Some(p) = &pl {
                budget = budget.saturating_sub(p.len() - 1);
            }
            match pl {
                Some(p) => {
                    fleet.insert(r, p);
                    planned.push(r);
                }
                None => {
                    ok = false;
                    break;
                }
            }
            if clock.expired(|t| progress("improve", t, 0, stats.refinements_tried, Some((makespan, soc)))) {
                ok = false;
                break;
            }
        }
        let new = cost(options.objective, &fleet.paths);
        let better = ok && planned.len() == group.len() && new < best;
        if better {
            best = new;
            stats.refinements_accepted += 1;
            fruitless = 0;
            size = (size * 1.1).min(32.0).min(n as f64);
            groups.weights[kind] = 0.9 * groups.weights[kind] + 0.1 * 2.0;
        } else {
            for &r in &planned {
                fleet.remove(r);
            }
            for (r, p) in old {
                fleet.insert(r, p);
            }
            groups.weights[kind] = (0.9 * groups.weights[kind] + 0.1 * 0.2).max(0.05);
            if !ok {
                size = (size * 0.9).max(4.0).min(n as f64);
            }
        }
    }
    *solution = Solution::from_cells(fleet.paths);
}
