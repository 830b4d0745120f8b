//! PIBT, the configuration generator of LaCAM (Okumura et al., "Priority inheritance with
//! backtracking for iterative multi-agent path finding", AIJ 2022): robots choose their next
//! cell in priority order, each preferring cells closer to its goal; a robot that wants a
//! cell in conflict with a robot that has not chosen yet lends it its priority, and takes
//! another cell if that robot finds no way out.
//!
//! Generalised to a robot that blocks several cells (the envelope model): a robot's step
//! is checked against every robot that has chosen, found through a table of next cells at
//! the model's conflict offsets ([`ConflictReach`]), and it lends its priority to every
//! robot whose resting would conflict with the step. With several such robots, one of
//! them may fail after others have moved; while such a robot is on the recursion stack,
//! the robots below it also avoid the resting cells of the stack, so that any robot of the
//! stack can fall back to waiting. Every configuration is then checked once more as a
//! whole; LaCAM stays complete whatever this generator returns, as long as no invalid
//! configuration passes (see lacam.rs).

use crate::collision::CollisionModel;
use crate::mapf::reach::ConflictReach;
use crate::mapf::rng::Rng;
use crate::search::dist_table::{DistTables, UNREACHABLE};
use crate::world::grid::{CellIndex, Grid};

pub(crate) const NONE: u32 = u32::MAX;

/// Per robot, the cell its guidance path goes to from each of its cells (from the cell's
/// first visit), sorted by cell: 8 bytes a cell, so that preferred paths for 10,000
/// robots fit in tens of megabytes.
pub(crate) struct Guidance {
    next: Vec<Box<[(CellIndex, CellIndex)]>>,
}

impl Guidance {
    pub(crate) fn new(paths: &[Vec<CellIndex>]) -> Guidance {
        let next = paths
            .iter()
            .map(|p| {
                let mut steps: Vec<(CellIndex, CellIndex)> = p.windows(2).map(|w| (w[0], w[1])).collect();
                // A stable sort keeps each cell's first visit first; dedup keeps it alone.
                steps.sort_by_key(|s| s.0);
                steps.dedup_by_key(|s| s.0);
                steps.into_boxed_slice()
            })
            .collect();
        Guidance { next }
    }

    /// Robot r's preferred next cell from `at`, when `at` lies on its path before its end.
    fn next(&self, r: usize, at: CellIndex) -> Option<CellIndex> {
        let steps = self.next.get(r)?;
        steps.binary_search_by_key(&at, |s| s.0).ok().map(|k| steps[k].1)
    }
}

/// Scratch state of the generator, sized once for a grid and a fleet.
pub(crate) struct Pibt<'a> {
    grid: &'a Grid,
    model: &'a CollisionModel,
    reach: &'a ConflictReach,
    guidance: Option<&'a Guidance>,
    goals: Vec<CellIndex>,
    occ_now: Vec<u32>,
    occ_next: Vec<u32>,
    from: Vec<CellIndex>,
    next: Vec<CellIndex>,
    on_stack: Vec<bool>,
    /// Robots on the stack lending their priority to more than one robot.
    forks: u32,
    /// A forced (constrained) step conflicts with a robot that had to wait.
    broken: bool,
    rng: Rng,
}

impl<'a> Pibt<'a> {
    pub(crate) fn new(
        grid: &'a Grid,
        model: &'a CollisionModel,
        reach: &'a ConflictReach,
        guidance: Option<&'a Guidance>,
        goals: &[CellIndex],
        seed: u64,
    ) -> Pibt<'a> {
        let robots = goals.len();
        Pibt {
            grid,
            model,
            reach,
            guidance,
            goals: goals.to_vec(),
            occ_now: vec![NONE; grid.len()],
            occ_next: vec![NONE; grid.len()],
            from: vec![0; robots],
            next: vec![NONE; robots],
            on_stack: vec![false; robots],
            forks: 0,
            broken: false,
            rng: Rng::new(seed),
        }
    }

    /// The next configuration after `from`: robots of `forced` take the given cells, the
    /// others are placed by PIBT in `order`. None when no valid one was found this way.
    pub(crate) fn generate(
        &mut self,
        dist: &mut DistTables,
        from: &[CellIndex],
        order: &[u32],
        forced: &[(u32, CellIndex)],
    ) -> Option<Vec<CellIndex>> {
        self.from.copy_from_slice(from);
        for (r, &c) in from.iter().enumerate() {
            self.occ_now[c as usize] = r as u32;
        }
        self.broken = false;
        let mut ok = true;
        for &(r, v) in forced {
            let r = r as usize;
            if self.next[r] != NONE || !self.step_ok(r, from[r], v) {
                ok = false;
                break;
            }
            self.reserve(r, v);
        }
        if ok {
            for &r in order {
                if self.next[r as usize] == NONE && !self.pibt(dist, r as usize) {
                    ok = false;
                    break;
                }
            }
        }
        ok = ok && !self.broken && self.all_steps_valid() && !self.has_ring();
        let result = ok.then(|| self.next.clone());
        self.clear();
        result
    }

    fn clear(&mut self) {
        for r in 0..self.from.len() {
            self.occ_now[self.from[r] as usize] = NONE;
            if self.next[r] != NONE {
                self.occ_next[self.next[r] as usize] = NONE;
            }
            self.next[r] = NONE;
        }
    }

    fn reserve(&mut self, r: usize, v: CellIndex) {
        self.next[r] = v;
        self.occ_next[v as usize] = r as u32;
    }

    fn unreserve(&mut self, r: usize) {
        let v = self.next[r];
        if self.occ_next[v as usize] == r as u32 {
            self.occ_next[v as usize] = NONE;
        }
        self.next[r] = NONE;
    }

    /// True when robot r stepping u -> v conflicts with no robot that has chosen (and,
    /// below a fork, with no robot of the stack resting).
    fn step_ok(&self, r: usize, u: CellIndex, v: CellIndex) -> bool {
        if self.occ_next[v as usize] != NONE && self.occ_next[v as usize] != r as u32 {
            return false;
        }
        self.reach.around_step(u, v, |w| {
            let j = self.occ_next[w as usize];
            if j != NONE && j as usize != r {
                let j = j as usize;
                if self.model.steps_conflict((u, v), (self.from[j], self.next[j])) {
                    return false;
                }
            }
            if self.forks > 0 {
                let k = self.occ_now[w as usize];
                if k != NONE
                    && k as usize != r
                    && self.on_stack[k as usize]
                    && self.model.steps_conflict((u, v), (w, w))
                {
                    return false;
                }
            }
            true
        })
    }

    /// True when robot r resting at u conflicts with no robot that has chosen, the stack's
    /// robots aside (each of them withdraws when a robot it lent its priority to waits).
    fn rest_ok(&self, r: usize, u: CellIndex) -> bool {
        self.reach.around_step(u, u, |w| {
            let j = self.occ_next[w as usize];
            j == NONE
                || j as usize == r
                || self.on_stack[j as usize]
                || !self.model.steps_conflict((u, u), (self.from[j as usize], self.next[j as usize]))
        })
    }

    /// Robots that have not chosen and whose resting at their cell conflicts with r's step.
    fn blocked_by(&self, r: usize, u: CellIndex, v: CellIndex) -> Vec<usize> {
        let mut out = Vec::new();
        self.reach.around_step(u, v, |w| {
            let k = self.occ_now[w as usize];
            if k != NONE
                && k as usize != r
                && self.next[k as usize] == NONE
                && self.model.steps_conflict((u, v), (w, w))
            {
                out.push(k as usize);
            }
            true
        });
        out
    }

    fn candidates(&mut self, dist: &mut DistTables, r: usize) -> ([CellIndex; 7], usize) {
        let u = self.from[r];
        let mut cells = [0; 7];
        let n = self.grid.free_neighbours(u, (&mut cells[..6]).try_into().unwrap());
        cells[n] = u;
        let n = n + 1;
        let preferred = self.guidance.and_then(|g| g.next(r, u));
        let mut keys = [0f32; 7];
        for k in 0..n {
            let d = dist.get(self.grid, r, cells[k]);
            keys[k] = if d == UNREACHABLE { f32::MAX } else { d as f32 + self.rng.unit() };
            if Some(cells[k]) == preferred && d != UNREACHABLE {
                keys[k] = -1.0;
            }
        }
        // Insertion sort of at most seven cells by key.
        for i in 1..n {
            let mut j = i;
            while j > 0 && keys[j - 1] > keys[j] {
                keys.swap(j - 1, j);
                cells.swap(j - 1, j);
                j -= 1;
            }
        }
        (cells, n)
    }

    fn pibt(&mut self, dist: &mut DistTables, r: usize) -> bool {
        let u = self.from[r];
        let (mut cells, n) = self.candidates(dist, r);
        let swapper = self.swap_partner(dist, r, cells[0]);
        if swapper.is_some() {
            cells[..n].reverse();
        }
        for (k, &v) in cells[..n].iter().enumerate() {
            if !self.step_ok(r, u, v) {
                continue;
            }
            self.reserve(r, v);
            let blocked = self.blocked_by(r, u, v);
            if blocked.is_empty() {
                if k == 0 {
                    self.pull(swapper, u);
                }
                return true;
            }
            let fork = blocked.len() > 1;
            self.forks += fork as u32;
            self.on_stack[r] = true;
            let mut ok = true;
            for k in blocked {
                let settled = if self.next[k] == NONE {
                    self.pibt(dist, k)
                } else {
                    // Chosen meanwhile, below an earlier one of these robots.
                    true
                };
                if !settled || self.model.steps_conflict((u, v), (self.from[k], self.next[k])) {
                    ok = false;
                    break;
                }
            }
            self.on_stack[r] = false;
            self.forks -= fork as u32;
            if ok {
                if k == 0 {
                    self.pull(swapper, u);
                }
                return true;
            }
            self.unreserve(r);
        }
        // No way out: wait. Robots that chose before respected this robot's resting
        // (they lent it their priority first), except a forced step.
        if !self.rest_ok(r, u) {
            self.broken = true;
        }
        self.reserve(r, u);
        false
    }

    /// The swap of LaCAM3 (Okumura, "Engineering LaCAM*", AAMAS-24): robot j is pulled
    /// into the cell r leaves, when that is a valid step that disturbs no waiting robot.
    fn pull(&mut self, swapper: Option<usize>, u: CellIndex) {
        let Some(j) = swapper else { return };
        if self.next[j] == NONE && self.step_ok(j, self.from[j], u) && self.blocked_by(j, self.from[j], u).is_empty() {
            self.reserve(j, u);
        }
    }

    fn degree(&self, c: CellIndex) -> usize {
        let mut out = [0; 6];
        self.grid.free_neighbours(c, &mut out)
    }

    /// A robot r should swap with, pushing it back along a corridor and pulling it past
    /// (LaCAM3's `is_swap_required_and_possible`): the robot in r's preferred cell when
    /// the two face each other in a corridor, or a neighbour that r's move would trap.
    /// The neighbour counts even when it has chosen its cell already: r then gives way
    /// (its preferences reversed) though it cannot pull it; in dense aisles this is what
    /// keeps robots from pushing each other into dead ends (LaCAM3 does the same).
    fn swap_partner(&mut self, dist: &mut DistTables, r: usize, best: CellIndex) -> Option<usize> {
        let u = self.from[r];
        let j = self.occ_now[best as usize];
        if j != NONE && j as usize != r && self.next[j as usize] == NONE {
            let j = j as usize;
            if self.swap_required(dist, r, j, u, self.from[j]) && self.swap_possible(self.from[j], u) {
                return Some(j);
            }
        }
        if best != u {
            let mut out = [0; 6];
            let n = self.grid.free_neighbours(u, &mut out);
            for &w in &out[..n] {
                let k = self.occ_now[w as usize];
                if k != NONE
                    && best != self.from[k as usize]
                    && self.swap_required(dist, k as usize, r, u, best)
                    && self.swap_possible(best, u)
                {
                    return Some(k as usize);
                }
            }
        }
        None
    }

    /// Cells next to `at` a robot could be pulled to, `from` and robots resting in a
    /// dead end at their goal aside; the last of them.
    fn exits(&self, at: CellIndex, from: CellIndex) -> (usize, CellIndex) {
        let mut out = [0; 6];
        let n = self.grid.free_neighbours(at, &mut out);
        let (mut count, mut last) = (0, at);
        for &w in &out[..n] {
            let k = self.occ_now[w as usize];
            let parked = k != NONE && self.degree(w) == 1 && self.goals_of(k as usize) == w;
            if w != from && !parked {
                count += 1;
                last = w;
            }
        }
        (count, last)
    }

    fn goals_of(&self, r: usize) -> CellIndex {
        self.goals[r]
    }

    fn swap_required(
        &mut self,
        dist: &mut DistTables,
        pusher: usize,
        puller: usize,
        pusher_at: CellIndex,
        puller_at: CellIndex,
    ) -> bool {
        let (mut v_pusher, mut v_puller) = (pusher_at, puller_at);
        let grid = self.grid;
        let mut guard = 0;
        while dist.get(grid, pusher, v_puller) < dist.get(grid, pusher, v_pusher) {
            let (n, next) = self.exits(v_puller, v_pusher);
            if n >= 2 {
                return false;
            }
            if n == 0 {
                break;
            }
            v_pusher = v_puller;
            v_puller = next;
            guard += 1;
            if guard > grid.len() {
                break;
            }
        }
        dist.get(grid, puller, v_pusher) < dist.get(grid, puller, v_puller)
            && (dist.get(grid, pusher, v_pusher) == 0
                || dist.get(grid, pusher, v_puller) < dist.get(grid, pusher, v_pusher))
    }

    fn swap_possible(&self, pusher_at: CellIndex, puller_at: CellIndex) -> bool {
        let (mut v_pusher, mut v_puller) = (pusher_at, puller_at);
        let mut guard = 0;
        while v_puller != pusher_at {
            let (n, next) = self.exits(v_puller, v_pusher);
            if n >= 2 {
                return true;
            }
            if n == 0 {
                return false;
            }
            v_pusher = v_puller;
            v_puller = next;
            guard += 1;
            if guard > self.grid.len() {
                return false;
            }
        }
        false
    }

    /// True when the configuration's moves close a ring of the model's links (robots that
    /// each must wait for the next one, round a ring: see `CollisionModel::ring_link`),
    /// which no execution keeping orders can fly. Depth-first over the links, found
    /// through the table of current cells.
    fn has_ring(&self) -> bool {
        if !self.model.links_rings() {
            return false;
        }
        let leads = |r: usize| -> Vec<usize> {
            let step = (self.from[r], self.next[r]);
            let mut out = Vec::new();
            self.reach.around_cell(step.1, |w| {
                let j = self.occ_now[w as usize];
                let other = j as usize;
                if j != NONE && other != r && self.model.ring_link(step, (self.from[other], self.next[other])) {
                    out.push(other);
                }
                true
            });
            out
        };
        // 0: not seen, 1: on the path being searched, 2: done (no ring through it).
        let mut state = vec![0u8; self.from.len()];
        for root in 0..self.from.len() {
            if state[root] != 0 || self.from[root] == self.next[root] {
                continue;
            }
            let mut path: Vec<(usize, Vec<usize>)> = vec![(root, leads(root))];
            state[root] = 1;
            while let Some((r, todo)) = path.last_mut() {
                match todo.pop() {
                    Some(j) if state[j] == 1 => return true,
                    Some(j) if state[j] == 0 => {
                        state[j] = 1;
                        let next = leads(j);
                        path.push((j, next));
                    }
                    Some(_) => {}
                    None => {
                        state[*r] = 2;
                        path.pop();
                    }
                }
            }
        }
        false
    }

    /// Every robot's step against every other's, through the table of next cells.
    fn all_steps_valid(&self) -> bool {
        (0..self.from.len()).all(|r| {
            let (u, v) = (self.from[r], self.next[r]);
            if self.occ_next[v as usize] != r as u32 {
                return false;
            }
            self.reach.around_step(u, v, |w| {
                let j = self.occ_next[w as usize];
                j == NONE
                    || j as usize == r
                    || !self.model.steps_conflict((u, v), (self.from[j as usize], self.next[j as usize]))
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_configuration_that_rotates_robots_round_a_ring_is_refused() {
        let (grid, model, moves) = crate::testutil::rotating_square();
        let reach = ConflictReach::new(&model, &grid);
        for robots in [4, 3] {
            let from: Vec<CellIndex> = moves[..robots].iter().map(|m| m.0).collect();
            let goals: Vec<CellIndex> = moves[..robots].iter().map(|m| m.1).collect();
            let forced: Vec<(u32, CellIndex)> = (0..robots).map(|r| (r as u32, goals[r])).collect();
            let mut dist = DistTables::new(&grid, &goals);
            let mut pibt = Pibt::new(&grid, &model, &reach, None, &goals, 1);
            let order: Vec<u32> = (0..robots as u32).collect();
            let next = pibt.generate(&mut dist, &from, &order, &forced);
            assert_eq!(next.is_none(), robots == 4, "{robots} robots: {next:?}");
        }
    }

    #[test]
    fn guidance_goes_on_from_a_cells_first_visit_and_ends_at_the_goal() {
        let g = Guidance::new(&[vec![5, 6, 7, 6, 9], vec![3]]);
        assert_eq!(g.next(0, 5), Some(6));
        assert_eq!(g.next(0, 6), Some(7), "the first visit of 6 goes on to 7");
        assert_eq!(g.next(0, 7), Some(6));
        assert_eq!(g.next(0, 9), None, "the goal has no next cell");
        assert_eq!(g.next(0, 4), None, "off the path");
        assert_eq!(g.next(1, 3), None);
        assert_eq!(g.next(2, 5), None, "no such robot");
    }
}
