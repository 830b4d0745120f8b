//! Which robots large-neighbourhood search replans together: the three destroy heuristics
//! of MAPF-LNS (Li et al., "Anytime multi-agent path finding via large neighborhood
//! search", IJCAI-21), chosen by adaptive weights as there.
//!
//! - Random walk: the most delayed robot (one not drawn since the last time every robot
//!   was), the robots that pass its goal after it could have arrived, and the robots whose
//!   steps conflict with random walks that could bring it to its goal sooner: the robots
//!   in its way.
//! - Intersection: the robots that pass a random junction, then junctions nearby (breadth
//!   first) until the group is full: robots that compete for the same crossings.
//! - Random: robots drawn at random.
//!
//! A kind's weight follows the improvement per robot its groups bring (reaction factor
//! 0.01) and decays when they bring none, as in MAPF-LNS. Groups of one round must not
//! share robots (they are replanned in parallel, see refine.rs): a draw skips the robots
//! `taken` by the round's earlier groups.

use crate::mapf::reach::ConflictReach;
use crate::mapf::reservations::{position, Reservations};
use crate::mapf::rng::Rng;
use crate::search::dist_table::DistTables;
use crate::world::grid::{CellIndex, Grid};

/// The kinds of groups.
pub(crate) const KINDS: usize = 3;
const RANDOM_WALK: usize = 0;
const INTERSECTION: usize = 1;

/// MAPF-LNS's reaction and decay factor of the adaptive weights.
const REACTION: f64 = 0.01;
/// Random walks tried from the delayed robot's path (MAPF-LNS: 10 after the first).
const WALKS: usize = 11;

/// The weights of the kinds and the random-walk kind's memory of robots drawn.
pub(crate) struct Destroy {
    pub(crate) weights: [f64; KINDS],
    junctions: Vec<CellIndex>,
    tabu: Vec<bool>,
    tabu_count: usize,
}

/// Everything a draw reads.
pub(crate) struct Plan<'a> {
    pub(crate) grid: &'a Grid,
    pub(crate) model: &'a crate::collision::CollisionModel,
    pub(crate) reach: &'a ConflictReach,
    pub(crate) table: &'a Reservations,
    /// Per robot its shortest distance, start to goal.
    pub(crate) shortest: &'a [u32],
}

impl Destroy {
    pub(crate) fn new(grid: &Grid, robots: usize) -> Destroy {
        let mut out = [0; 6];
        let junctions =
            (0..grid.len() as u32).filter(|&c| !grid.is_blocked(c) && grid.free_neighbours(c, &mut out) >= 3).collect();
        Destroy { weights: [1.0; KINDS], junctions, tabu: vec![false; robots], tabu_count: 0 }
    }

    /// A kind, drawn in proportion to the weights.
    pub(crate) fn pick_kind(&self, rng: &mut Rng) -> usize {
        let total: f64 = self.weights.iter().sum();
        let mut x = rng.unit() as f64 * total;
        for (k, w) in self.weights.iter().enumerate() {
            if x < *w {
                return k;
            }
            x -= w;
        }
        KINDS - 1
    }

    /// Updates the weight of `kind` after a group of `size` robots improved the cost by
    /// `gain` (zero: no improvement).
    pub(crate) fn learn(&mut self, kind: usize, gain: usize, size: usize) {
        let w = &mut self.weights[kind];
        *w = if gain > 0 {
            REACTION * gain as f64 / size.max(1) as f64 + (1.0 - REACTION) * *w
        } else {
            (1.0 - REACTION) * *w
        };
        // Never starve a kind for good: the plan changes under it.
        *w = w.max(1e-3);
    }

    /// A group of at most `size` robots of `kind`, none of them `taken`.
    pub(crate) fn draw(
        &mut self,
        kind: usize,
        plan: &Plan,
        dist: &mut DistTables,
        rng: &mut Rng,
        size: usize,
        taken: &[bool],
    ) -> Vec<usize> {
        let n = plan.table.paths.len();
        let mut group = Vec::new();
        match kind {
            RANDOM_WALK => self.random_walks(plan, dist, rng, size, taken, &mut group),
            INTERSECTION => self.intersection(plan, rng, size, taken, &mut group),
            _ => {}
        }
        // Filled up at random (the random kind is only this).
        let free = taken.iter().filter(|&&t| !t).count();
        let mut tries = 0;
        while group.len() < size.min(free) && tries < 4 * size + 16 {
            tries += 1;
            let r = rng.below(n);
            if !taken[r] && !group.contains(&r) {
                group.push(r);
            }
        }
        group
    }

    /// The most delayed robot not drawn since the tabu list was last cleared, none taken.
    fn most_delayed(&mut self, plan: &Plan, taken: &[bool]) -> Option<usize> {
        let delay = |r: usize| plan.table.paths[r].len() - 1 - plan.shortest[r] as usize;
        let best = (0..plan.table.paths.len())
            .filter(|&r| !self.tabu[r] && !taken[r])
            .max_by_key(|&r| (delay(r), std::cmp::Reverse(r)))?;
        if delay(best) == 0 {
            self.tabu.iter_mut().for_each(|t| *t = false);
            self.tabu_count = 0;
            return None;
        }
        self.tabu[best] = true;
        self.tabu_count += 1;
        if self.tabu_count == self.tabu.len() {
            self.tabu.iter_mut().for_each(|t| *t = false);
            self.tabu_count = 0;
        }
        Some(best)
    }

    fn random_walks(
        &mut self,
        plan: &Plan,
        dist: &mut DistTables,
        rng: &mut Rng,
        size: usize,
        taken: &[bool],
        group: &mut Vec<usize>,
    ) {
        let Some(a) = self.most_delayed(plan, taken) else { return };
        group.push(a);
        let path = &plan.table.paths[a];
        let arrival = (path.len() - 1) as u32;
        self.goal_blockers(plan, a, size, taken, group);
        for walk in 0..WALKS {
            if group.len() >= size {
                break;
            }
            let t0 = if walk == 0 { 0 } else { rng.below(path.len()) as u32 };
            self.walk(plan, dist, rng, a, (position(path, t0), t0), arrival, size, taken, group);
        }
    }

    /// The robots in robot a's goal, or close enough to conflict with its resting there,
    /// after a could have arrived: replanned first, a arrives sooner, and the robots that
    /// passed through its goal go around it (under the sum of arrivals a robot that leaves
    /// its goal to let another pass pays for all the steps in between).
    fn goal_blockers(&self, plan: &Plan, a: usize, size: usize, taken: &[bool], group: &mut Vec<usize>) {
        let path = &plan.table.paths[a];
        let goal = path[path.len() - 1];
        let (earliest, arrival) = (plan.shortest[a], (path.len() - 1) as u32);
        plan.reach.around_step(goal, goal, |w| {
            for s in plan.table.stays(w) {
                let j = s.robot as usize;
                let overlaps = s.from < arrival && s.to >= earliest;
                if overlaps && j != a && !taken[j] && !group.contains(&j) && plan.model.cells_conflict(goal, w) {
                    group.push(j);
                }
            }
            group.len() < size
        });
        group.truncate(size);
    }

    /// A random walk of robot a from `at` that could still arrive before `arrival`; adds
    /// the robots whose steps conflict with its steps.
    #[allow(clippy::too_many_arguments)]
    fn walk(
        &self,
        plan: &Plan,
        dist: &mut DistTables,
        rng: &mut Rng,
        a: usize,
        (mut at, t0): (CellIndex, u32),
        arrival: u32,
        size: usize,
        taken: &[bool],
        group: &mut Vec<usize>,
    ) {
        let mut out = [0; 6];
        for t in t0..arrival {
            let n = plan.grid.free_neighbours(at, &mut out);
            let mut options: Vec<CellIndex> = out[..n].to_vec();
            options.push(at);
            let next = loop {
                if options.is_empty() {
                    return;
                }
                let v = options.swap_remove(rng.below(options.len()));
                if t + 1 + dist.get(plan.grid, a, v) < arrival {
                    break v;
                }
            };
            plan.reach.around_step(at, next, |w| {
                if let Some(s) = plan.table.stay_at(t + 1, w) {
                    let j = s.robot as usize;
                    let from = position(&plan.table.paths[j], t);
                    if j != a && !taken[j] && !group.contains(&j) && plan.model.steps_conflict((at, next), (from, w)) {
                        group.push(j);
                    }
                }
                group.len() < size
            });
            if group.len() >= size {
                return;
            }
            at = next;
        }
    }

    fn intersection(&self, plan: &Plan, rng: &mut Rng, size: usize, taken: &[bool], group: &mut Vec<usize>) {
        if self.junctions.is_empty() {
            return;
        }
        let first = self.junctions[rng.below(self.junctions.len())];
        let add = |c: CellIndex, group: &mut Vec<usize>| {
            for j in plan.table.robots_in(c) {
                if group.len() >= size {
                    return;
                }
                if !taken[j] && !group.contains(&j) {
                    group.push(j);
                }
            }
        };
        add(first, group);
        let mut seen = rustc_hash::FxHashSet::default();
        seen.insert(first);
        let mut queue = std::collections::VecDeque::from([first]);
        let mut out = [0; 6];
        while let Some(c) = queue.pop_front() {
            if group.len() >= size {
                break;
            }
            let n = plan.grid.free_neighbours(c, &mut out);
            for &v in &out[..n] {
                if seen.insert(v) {
                    queue.push_back(v);
                    let mut around = [0; 6];
                    if plan.grid.free_neighbours(v, &mut around) >= 3 {
                        add(v, group);
                    }
                }
            }
            // A junction's neighbourhood is enough: do not sweep the whole map.
            if seen.len() > 64 * size {
                break;
            }
        }
    }
}
