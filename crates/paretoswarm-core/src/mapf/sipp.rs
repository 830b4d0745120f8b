//! Safe-interval path planning (Phillips & Likhachev, "SIPP: Safe interval path planning
//! for dynamic environments", ICRA 2011) for one robot among robots whose paths are fixed:
//! the refinement's single-robot replanner (as in the anytime large-neighbourhood search of
//! Li et al., IJCAI-21, and LaCAM3's refiner, Okumura AAMAS-24).
//!
//! A cell's time line splits into safe intervals, maximal runs of steps at which the robot
//! may be there and wait: no other robot's step conflicts with a wait in the cell. A search
//! state is a cell and one of its safe intervals, reached at the earliest step possible;
//! arriving later in the same interval is never better, since the robot can wait. So the
//! search needs one state per interval, not one per step, and long waits cost nothing.
//!
//! Which steps of the other robots conflict is the collision model's answer, never a
//! special case here: the unsafe steps of cell c are those at which some robot's step
//! conflicts with a wait at c, found through [`ConflictReach`] (the cells at which another
//! robot's step can conflict with a given one); a move is checked against every robot
//! found there, at the step it would take. A robot may arrive in a cell only at a safe
//! step, which loses no path as long as a step that conflicts with a wait in c conflicts
//! with every move into c too: `a_step_against_a_wait_is_against_every_arrival` checks
//! that every model has this property, and the search is checked against a plain
//! breadth-first search over (cell, step) under every model.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use rustc_hash::FxHashMap;

use crate::collision::CollisionModel;
use crate::mapf::reach::ConflictReach;
use crate::mapf::reservations::{Occupancy, FOREVER};
use crate::search::dist_table::{DistTable, Layout, UNREACHABLE};
use crate::stop::Poll;
use crate::world::grid::{CellIndex, Grid};

/// What the planner of one robot needs of the world.
pub(crate) struct World<'a> {
    pub(crate) grid: &'a Grid,
    pub(crate) model: &'a CollisionModel,
    pub(crate) reach: &'a ConflictReach,
    pub(crate) layout: &'a Layout,
}

/// The result of one search.
#[derive(Debug, PartialEq, Eq)]
pub(crate) enum Outcome {
    /// The robot's cell at every step from 0 to its arrival at its goal, where it can
    /// then rest for ever.
    Found(Vec<CellIndex>),
    /// No path arrives by the bound (or the search met its expansion cap).
    NotFound,
    /// The stop said stop.
    Stopped,
}

/// A safe interval of a cell: steps `start..=end`, `end == FOREVER` for the last.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Interval {
    cell: CellIndex,
    start: u32,
    end: u32,
}

/// The order of the open list: least bound on the arrival at the goal first, then the
/// least distance left (the deepest state when the bound is arrival plus distance), then
/// the last queued (depth first among equals: where a robot must wait for its goal, every
/// state up to the goal's settling step has the same bound and distance ties abound).
type Key = (u32, u32, u32);

/// Scratch state, reused from search to search.
#[derive(Default)]
pub(crate) struct Sipp {
    /// Per cell reached, its intervals: `intervals[first..first + count]`.
    of_cell: FxHashMap<CellIndex, (u32, u32)>,
    intervals: Vec<Interval>,
    /// Per interval (a state): earliest arrival, parent state.
    arrival: Vec<u32>,
    parent: Vec<u32>,
    /// (key, state, arrival in the state).
    open: BinaryHeap<(Reverse<Key>, u32, u32)>,
    unsafe_steps: Vec<(u32, u32)>,
    /// Expansions of the last search.
    pub(crate) expansions: usize,
    /// The search's bound on the step from which the robot rests at its goal: the last
    /// search's earliest possible one (see [`Sipp::plan`]).
    pub(crate) settle: u32,
    /// The last search of [`Sipp::plan`], to resume where it met its cap.
    search: Option<Searched>,
    /// The last search stopped at its cap ([`Sipp::resume`] can go on with it).
    capped: bool,
    /// The caller's floor on that step (0: none). Above the earliest possible step it
    /// makes the bound inadmissible: the path found may arrive later than the earliest
    /// one (and sooner than the floor), never conflict; where the earliest step cannot be
    /// met, it spares the search the plateau of states bounded by it.
    pub(crate) settle_floor: u32,
}

const NO_STATE: u32 = u32::MAX;

/// What a search of [`Sipp::plan`] needs to go on after its cap: its goal, bound on the
/// arrival, quiet step, settling step and the count of states queued.
#[derive(Clone, Copy)]
struct Searched {
    goal: CellIndex,
    max_arrival: u32,
    quiet_from: u32,
    settle: u32,
    seq: u32,
}

/// True when robot a stepping `a` conflicts with no robot at the cells the model reaches
/// and closes no ring with them ([`closes_ring`]).
pub(crate) fn step_free(world: &World, occ: &impl Occupancy, (u, v): (CellIndex, CellIndex), t: u32) -> bool {
    world.reach.around_step(u, v, |w| match occ.occupant(t + 1, w) {
        Some(s) => {
            let from = s.before(t + 1, w);
            !world.model.steps_conflict((u, v), (from, w))
        }
        None => true,
    }) && !closes_ring(world, occ, (u, v), t)
}

/// True when the step `step` from t to t + 1 would close a ring of the model's links
/// ([`CollisionModel::ring_link`]) with the robots of `occ`: a robot that this step follows
/// is reached backwards from it, through robots that each follow the next. The robots of
/// `occ` close no ring among themselves (each was planned so), so a ring would pass
/// through this step. Followers are found among the robots arriving at t + 1 near where
/// a step starts, so in open space (no one following) it costs one look around.
pub(crate) fn closes_ring(world: &World, occ: &impl Occupancy, step: (CellIndex, CellIndex), t: u32) -> bool {
    let model = world.model;
    if step.0 == step.1 || !model.links_rings() {
        return false;
    }
    let mut chain: Vec<(CellIndex, CellIndex)> = vec![step];
    let mut seen: Vec<u32> = Vec::new();
    let mut k = 0;
    while k < chain.len() {
        let led = chain[k];
        k += 1;
        let mut ring = false;
        world.reach.around_cell(led.0, |w| {
            let Some(s) = occ.occupant(t + 1, w) else { return true };
            let follower = (s.before(t + 1, w), w);
            if !model.ring_link(follower, led) || seen.contains(&s.robot) {
                return true;
            }
            seen.push(s.robot);
            ring = model.ring_link(step, follower);
            chain.push(follower);
            !ring
        });
        if ring {
            return true;
        }
    }
    false
}

/// The first departure d of `lo..=hi` (the step from d to d + 1) at which the step (u, v)
/// conflicts with no robot of `occ`: the first that [`step_free`] accepts. Tried in turn,
/// but a robot that blocks a departure by waiting near v rules out every departure of its
/// wait at once, so a search looks at the stays that block it, not at every stay of the
/// window (a busy corridor cell holds hundreds).
fn first_free_departure(
    world: &World,
    occ: &impl Occupancy,
    (u, v): (CellIndex, CellIndex),
    (lo, hi): (u32, u32),
) -> Option<u32> {
    let model = world.model;
    let mut d = lo;
    while d <= hi {
        let mut next = None;
        world.reach.around_step(u, v, |w| {
            let Some(s) = occ.occupant(d + 1, w) else { return true };
            if !model.steps_conflict((u, v), (s.before(d + 1, w), w)) {
                return true;
            }
            // Blocked at d; at d + 1 too when the robot is still there, waiting, then.
            let waits_on = s.to > d + 1 && model.steps_conflict((u, v), (w, w));
            next = Some(if waits_on { s.to } else { d + 1 });
            false
        });
        d = match next {
            None if !closes_ring(world, occ, (u, v), d) => return Some(d),
            None => d + 1,
            Some(n) => n,
        };
    }
    None
}

impl Sipp {
    /// Safe intervals of cell c, computed once per search.
    fn intervals_of(&mut self, world: &World, occ: &impl Occupancy, c: CellIndex) -> (u32, u32) {
        if let Some(&range) = self.of_cell.get(&c) {
            return range;
        }
        let unsafe_steps = &mut self.unsafe_steps;
        unsafe_steps.clear();
        world.reach.around_step(c, c, |w| {
            occ.for_each_stay(w, |s| {
                // The robot's step into w (a wait at step 0), then its waits in w.
                let from = s.came;
                if world.model.steps_conflict((c, c), (from, w)) {
                    unsafe_steps.push((s.from, s.from));
                }
                if s.to > s.from && world.model.steps_conflict((c, c), (w, w)) {
                    unsafe_steps.push((s.from + 1, s.to));
                }
            });
            true
        });
        unsafe_steps.sort_unstable();
        let first = self.intervals.len() as u32;
        let mut start = 0u32;
        let mut open_ended = true;
        for &(a, b) in unsafe_steps.iter() {
            if a > start {
                self.intervals.push(Interval { cell: c, start, end: a - 1 });
            }
            if b == FOREVER {
                open_ended = false;
                break;
            }
            start = start.max(b + 1);
        }
        if open_ended {
            self.intervals.push(Interval { cell: c, start, end: FOREVER });
        }
        let count = self.intervals.len() as u32 - first;
        self.arrival.resize(self.intervals.len(), u32::MAX);
        self.parent.resize(self.intervals.len(), NO_STATE);
        self.of_cell.insert(c, (first, count));
        (first, count)
    }

    fn clear(&mut self) {
        self.search = None;
        self.capped = false;
        self.of_cell.clear();
        self.intervals.clear();
        self.arrival.clear();
        self.parent.clear();
        self.open.clear();
        self.expansions = 0;
    }

    /// The earliest arrival at `goal` from `start` at step 0, by step `max_arrival` at the
    /// latest, among the robots of `occ`; `dist` measures to `goal`. `quiet_from` is a
    /// step from which no robot of `occ` moves any more. At most `cap` expansions.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn plan(
        &mut self,
        world: &World,
        occ: &impl Occupancy,
        dist: &mut DistTable,
        (start, goal): (CellIndex, CellIndex),
        max_arrival: u32,
        quiet_from: u32,
        cap: usize,
        poll: &mut Poll,
    ) -> Outcome {
        self.clear();
        let h0 = dist.get(world.grid, world.layout, start);
        if h0 == UNREACHABLE || h0 > max_arrival {
            return Outcome::NotFound;
        }
        // The robot stays at its goal from the start of the goal's last safe interval on,
        // if it has one without end: no arrival is earlier, and waiting for it near the
        // goal costs nothing more (the bound of a state is the later of arrival plus
        // distance and that step, an admissible and consistent bound).
        let (goal_first, goal_count) = self.intervals_of(world, occ, goal);
        let last = (goal_count > 0).then(|| self.intervals[(goal_first + goal_count - 1) as usize]);
        let Some(settle) = last.filter(|i| i.end == FOREVER).map(|i| i.start) else {
            return Outcome::NotFound;
        };
        let settle = self.first_entry(world, occ, goal, settle, quiet_from);
        self.settle = settle;
        let settle = settle.max(self.settle_floor);
        if settle > max_arrival {
            return Outcome::NotFound;
        }
        let (first, count) = self.intervals_of(world, occ, start);
        if count == 0 || self.intervals[first as usize].start > 0 {
            return Outcome::NotFound;
        }
        self.arrival[first as usize] = 0;
        self.search = Some(Searched { goal, max_arrival, quiet_from, settle, seq: 0 });
        self.open.push((Reverse((settle.max(h0), h0, u32::MAX)), first, 0));
        self.expand(world, occ, dist, cap, poll)
    }

    /// Goes on with the last search of [`Sipp::plan`], which met its cap, for at most
    /// `cap` expansions in all: the outcome of that search with this cap, without its
    /// first expansions done again. NotFound when the last search did not meet its cap.
    pub(crate) fn resume(
        &mut self,
        world: &World,
        occ: &impl Occupancy,
        dist: &mut DistTable,
        cap: usize,
        poll: &mut Poll,
    ) -> Outcome {
        if !self.capped {
            return Outcome::NotFound;
        }
        self.expansions -= 1;
        self.expand(world, occ, dist, cap, poll)
    }

    /// The A* loop of [`Sipp::plan`], from the open list as it is.
    fn expand(
        &mut self,
        world: &World,
        occ: &impl Occupancy,
        dist: &mut DistTable,
        cap: usize,
        poll: &mut Poll,
    ) -> Outcome {
        self.capped = false;
        let Some(Searched { goal, max_arrival, quiet_from, settle, mut seq }) = self.search else {
            return Outcome::NotFound;
        };
        let bound = |t: u32, h: u32| (t + h).max(settle);
        let mut out = [0; 6];
        while let Some(entry) = self.open.pop() {
            let (_, s, t) = entry;
            if t > self.arrival[s as usize] {
                continue;
            }
            if poll.expired() {
                return Outcome::Stopped;
            }
            let here = self.intervals[s as usize];
            if here.cell == goal && here.end == FOREVER {
                return Outcome::Found(self.path_to(s));
            }
            self.expansions += 1;
            if self.expansions > cap {
                // Put back: the state is the first one a resumed search expands.
                self.open.push(entry);
                self.capped = true;
                if let Some(search) = self.search.as_mut() {
                    search.seq = seq;
                }
                return Outcome::NotFound;
            }
            let n = world.grid.free_neighbours(here.cell, &mut out);
            for &v in &out[..n] {
                let h = dist.get(world.grid, world.layout, v);
                if h == UNREACHABLE {
                    continue;
                }
                let (first, count) = self.intervals_of(world, occ, v);
                for k in first..first + count {
                    let there = self.intervals[k as usize];
                    if there.start > here.end.saturating_add(1) {
                        break;
                    }
                    if there.end != FOREVER && there.end < t + 1 {
                        continue;
                    }
                    // Leave at the first step, from the earliest possible, at which the
                    // move conflicts with no one; after `quiet_from` nothing changes.
                    let lo = t.max(there.start.saturating_sub(1));
                    let hi = here.end.min(there.end.saturating_sub(1)).min(quiet_from.max(lo));
                    let leave = first_free_departure(world, occ, (here.cell, v), (lo, hi));
                    debug_assert_eq!(leave, (lo..=hi).find(|&d| step_free(world, occ, (here.cell, v), d)));
                    let Some(leave) = leave else {
                        continue;
                    };
                    let arrive = leave + 1;
                    if arrive + h > max_arrival || arrive >= self.arrival[k as usize] {
                        continue;
                    }
                    self.arrival[k as usize] = arrive;
                    self.parent[k as usize] = s;
                    seq += 1;
                    self.open.push((Reverse((bound(arrive, h), h, u32::MAX - seq)), k, arrive));
                }
            }
        }
        Outcome::NotFound
    }

    /// The first step, `settle` or later, at which a robot can enter `goal` in its last safe
    /// interval (which starts at `settle`) by a step from a neighbour at which it may be
    /// (a safe interval of the neighbour), or `u32::MAX` when there is none. A robot
    /// cannot wait into that interval from an earlier one of the goal (intervals are
    /// maximal), so every path that rests at the goal for ever ends with such a step:
    /// this is a lower bound on its arrival, tighter than `settle` where the robots that
    /// leave the goal's surroundings at `settle` still block the steps into it.
    fn first_entry(
        &mut self,
        world: &World,
        occ: &impl Occupancy,
        goal: CellIndex,
        settle: u32,
        quiet_from: u32,
    ) -> u32 {
        if settle == 0 {
            return 0;
        }
        let mut out = [0; 6];
        let n = world.grid.free_neighbours(goal, &mut out);
        let mut entry = u32::MAX;
        for &v in &out[..n] {
            let (first, count) = self.intervals_of(world, occ, v);
            for k in first..first + count {
                let there = self.intervals[k as usize];
                if there.end != FOREVER && there.end.saturating_add(1) < settle {
                    continue;
                }
                let lo = there.start.max(settle - 1);
                if lo.saturating_add(1) >= entry {
                    break;
                }
                let hi = there.end.min(quiet_from.max(lo));
                if let Some(leave) = first_free_departure(world, occ, (v, goal), (lo, hi)) {
                    entry = entry.min(leave + 1);
                }
            }
        }
        entry
    }

    /// True when `path` (from step 0) conflicts with no robot of `occ`, its resting at its
    /// last cell for ever included.
    pub(crate) fn path_free(&mut self, world: &World, occ: &impl Occupancy, path: &[CellIndex]) -> bool {
        self.clear();
        if !path.windows(2).enumerate().all(|(t, w)| step_free(world, occ, (w[0], w[1]), t as u32)) {
            return false;
        }
        let (first, count) = self.intervals_of(world, occ, path[path.len() - 1]);
        let last = (count > 0).then(|| self.intervals[(first + count - 1) as usize]);
        last.is_some_and(|i| i.end == FOREVER && (i.start as usize) < path.len())
    }

    /// Cells from step 0 to the arrival in state s: each state entered at its arrival,
    /// waited in until the next state's arrival less one.
    fn path_to(&self, s: u32) -> Vec<CellIndex> {
        let mut chain = vec![s];
        while self.parent[*chain.last().unwrap() as usize] != NO_STATE {
            chain.push(self.parent[*chain.last().unwrap() as usize]);
        }
        chain.reverse();
        let last = self.arrival[s as usize] as usize;
        let mut path = Vec::with_capacity(last + 1);
        for pair in chain.windows(2) {
            let cell = self.intervals[pair[0] as usize].cell;
            path.resize(self.arrival[pair[1] as usize] as usize, cell);
        }
        path.push(self.intervals[s as usize].cell);
        debug_assert_eq!(path.len(), last + 1);
        path
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::envelope::Envelope;
    use crate::mapf::reservations::{Overlay, Reservations, View};
    use crate::stop::Stop;
    use crate::testutil::XorShift;
    use std::collections::{HashMap, VecDeque};

    fn models(dims: [u32; 3]) -> Vec<CollisionModel> {
        let drone = Envelope::new(dims, [0.2; 3], [0.15, 0.15, 0.3]).unwrap();
        let wide = Envelope::new(dims, [0.2; 3], [0.25, 0.25, 0.3]).unwrap();
        vec![
            CollisionModel::Cell,
            CollisionModel::Strict,
            CollisionModel::Envelope(drone),
            CollisionModel::Envelope(wide),
        ]
    }

    /// True when the step (u, v) at t conflicts with a step of the fixed paths or closes a
    /// ring with them, the reference check: every pair of robots, no reach.
    fn conflicts(model: &CollisionModel, paths: &[Vec<CellIndex>], step: (CellIndex, CellIndex), t: usize) -> bool {
        collides(model, paths, step, t) || ring_through(model, paths, step, t)
    }

    fn collides(model: &CollisionModel, paths: &[Vec<CellIndex>], (u, v): (CellIndex, CellIndex), t: usize) -> bool {
        paths.iter().any(|p| model.steps_conflict((u, v), step_of(p, t)))
    }

    fn step_of(p: &[CellIndex], t: usize) -> (CellIndex, CellIndex) {
        (p[t.min(p.len() - 1)], p[(t + 1).min(p.len() - 1)])
    }

    /// True when following ring links forwards from `step` (to the robots it follows, then
    /// the ones they follow...) comes back to it.
    fn ring_through(model: &CollisionModel, paths: &[Vec<CellIndex>], step: (CellIndex, CellIndex), t: usize) -> bool {
        let steps: Vec<_> = paths.iter().map(|p| step_of(p, t)).collect();
        let mut seen = vec![false; steps.len()];
        let mut todo = vec![step];
        while let Some(x) = todo.pop() {
            for (k, &y) in steps.iter().enumerate() {
                if !seen[k] && model.ring_link(x, y) {
                    if model.ring_link(y, step) {
                        return true;
                    }
                    seen[k] = true;
                    todo.push(y);
                }
            }
        }
        false
    }

    /// Earliest arrival by breadth-first search over (cell, step) up to a horizon, the
    /// reference: every step checked against every fixed path.
    fn brute_force(
        grid: &Grid,
        model: &CollisionModel,
        paths: &[Vec<CellIndex>],
        s: CellIndex,
        g: CellIndex,
        rings: bool,
    ) -> Option<usize> {
        let conflicts = |model: &CollisionModel, paths: &[Vec<CellIndex>], step, t| {
            collides(model, paths, step, t) || (rings && ring_through(model, paths, step, t))
        };
        let horizon = paths.iter().map(Vec::len).max().unwrap_or(1) + grid.len() + 2;
        let quiet = paths.iter().map(Vec::len).max().unwrap_or(1);
        let mut seen: HashMap<(CellIndex, usize), ()> = HashMap::new();
        let mut queue = VecDeque::from([(s, 0usize)]);
        seen.insert((s, 0), ());
        let mut out = [0; 6];
        while let Some((c, t)) = queue.pop_front() {
            // Arrived when resting at g conflicts with no one from now on.
            if c == g && (t..quiet.max(t) + 1).all(|k| !conflicts(model, paths, (g, g), k)) {
                return Some(t);
            }
            if t >= horizon {
                continue;
            }
            let n = grid.free_neighbours(c, &mut out);
            for &v in out[..n].iter().chain(std::iter::once(&c)) {
                if !conflicts(model, paths, (c, v), t) && seen.insert((v, t + 1), ()).is_none() {
                    queue.push_back((v, t + 1));
                }
            }
        }
        None
    }

    /// Random fixed paths that conflict with nobody: each robot walks at random, a step
    /// kept only when it conflicts with no robot placed before it.
    fn random_fleet(rng: &mut XorShift, grid: &Grid, model: &CollisionModel, robots: usize) -> Vec<Vec<CellIndex>> {
        let free: Vec<CellIndex> = (0..grid.len() as u32).filter(|&c| !grid.is_blocked(c)).collect();
        let mut paths: Vec<Vec<CellIndex>> = Vec::new();
        let steps = 3 + rng.below(8) as usize;
        for _ in 0..robots {
            let Some(&s) = (0..20).map(|_| &free[rng.below(free.len() as u64) as usize]).find(|&&s| {
                paths.iter().all(|p| !model.cells_conflict(s, p[0])) && !conflicts(model, &paths, (s, s), 0)
            }) else {
                continue;
            };
            let mut p = vec![s];
            let mut out = [0; 6];
            for t in 0..steps {
                let c = *p.last().unwrap();
                let n = grid.free_neighbours(c, &mut out);
                let options: Vec<CellIndex> = out[..n].iter().copied().chain(std::iter::once(c)).collect();
                let v = options[rng.below(options.len() as u64) as usize];
                let v = if conflicts(model, &paths, (c, v), t) { c } else { v };
                if conflicts(model, &paths, (c, v), t) {
                    break;
                }
                p.push(v);
            }
            // Keep it only if it can rest at its end for ever.
            let quiet = paths.iter().map(Vec::len).max().unwrap_or(1) + p.len();
            let end = *p.last().unwrap();
            if (p.len() - 1..quiet).all(|k| !conflicts(model, &paths, (end, end), k)) {
                paths.push(p);
            }
        }
        paths
    }

    #[test]
    fn safe_intervals_agree_with_a_space_time_search_under_every_model() {
        let mut rng = XorShift(17);
        let (mut found, mut delayed, mut none, mut resumed) = (0, 0, 0, 0);
        for dims in [[5, 4, 1], [4, 4, 2], [6, 3, 1], [3, 3, 3]] {
            for model in models(dims) {
                let reach = ConflictReach::new(&model, &Grid::empty(dims).unwrap());
                for _ in 0..60 {
                    let cells = (dims[0] * dims[1] * dims[2]) as usize;
                    let blocked: Vec<bool> = (0..cells).map(|_| rng.below(100) < 15).collect();
                    let grid = Grid::new(dims, blocked).unwrap();
                    let robots = 1 + rng.below(4) as usize;
                    let fleet = random_fleet(&mut rng, &grid, &model, robots);
                    let free: Vec<CellIndex> = (0..cells as u32).filter(|&c| !grid.is_blocked(c)).collect();
                    let s = free[rng.below(free.len() as u64) as usize];
                    let g = free[rng.below(free.len() as u64) as usize];
                    if fleet.iter().any(|p| model.cells_conflict(s, p[0])) {
                        continue;
                    }
                    let truth = brute_force(&grid, &model, &fleet, s, g, true);
                    let layout = Layout::new(&grid, 1);
                    let mut dist = DistTable::new(&layout, g);
                    let table = Reservations::new(cells, fleet.clone());
                    let in_group = vec![false; fleet.len()];
                    let overlay = Overlay::default();
                    let view = View { base: &table, in_group: &in_group, overlay: &overlay };
                    let world = World { grid: &grid, model: &model, reach: &reach, layout: &layout };
                    let quiet = fleet.iter().map(Vec::len).max().unwrap_or(1) as u32;
                    let stop = Stop::never();
                    let mut poll = Poll::new(&stop, 64);
                    let got = Sipp::default().plan(&world, &view, &mut dist, (s, g), 10_000, quiet, 1 << 20, &mut poll);
                    // A search cut at a small cap and gone on with finds what the whole search finds.
                    let mut cut = Sipp::default();
                    let cap = 1 + rng.below(4) as usize;
                    if cut.plan(&world, &view, &mut dist, (s, g), 10_000, quiet, cap, &mut poll) == Outcome::NotFound
                        && cut.expansions > cap
                    {
                        resumed += 1;
                        assert_eq!(cut.resume(&world, &view, &mut dist, 1 << 20, &mut poll), got, "resumed {s}->{g}");
                    }
                    match (got, truth) {
                        (Outcome::Found(path), Some(t)) => {
                            assert_eq!(
                                path.len() - 1,
                                t,
                                "{} model: earliest arrival {s}->{g} among {fleet:?}",
                                model.name()
                            );
                            assert_eq!((path[0], path[path.len() - 1]), (s, g));
                            for k in 0..path.len() - 1 {
                                assert!(
                                    path[k] == path[k + 1] || {
                                        let mut out = [0; 6];
                                        let n = grid.free_neighbours(path[k], &mut out);
                                        out[..n].contains(&path[k + 1])
                                    }
                                );
                                assert!(!conflicts(&model, &fleet, (path[k], path[k + 1]), k), "{path:?} at {k}");
                            }
                            found += 1;
                            delayed += (t > dist.get(&grid, &layout, s) as usize) as usize;
                            // A floor on the settling step may delay the arrival, never lose the path.
                            let mut floored = Sipp { settle_floor: t as u32 + 3, ..Sipp::default() };
                            let later =
                                floored.plan(&world, &view, &mut dist, (s, g), 10_000, quiet, 1 << 20, &mut poll);
                            let Outcome::Found(later) = later else { panic!("{later:?} with a floor") };
                            assert!(later.len() >= path.len() && later[later.len() - 1] == g);
                            for k in 0..later.len() - 1 {
                                assert!(!conflicts(&model, &fleet, (later[k], later[k + 1]), k), "{later:?} at {k}");
                            }
                        }
                        (Outcome::NotFound, None) => none += 1,
                        (got, truth) => {
                            panic!("{} model, {s}->{g} among {fleet:?}: {got:?} vs {truth:?}", model.name())
                        }
                    }
                }
            }
        }
        // Enough of each: paths, paths that must wait or detour, and no path at all.
        assert!(found > 400 && delayed > 60 && none > 20, "{found} found, {delayed} delayed, {none} none");
        assert!(resumed > 200, "{resumed} searches resumed");
    }

    #[test]
    fn a_robot_may_not_close_a_ring_of_robots_rotating_round_a_square() {
        // Three of the square's four rotating drones move at step 0; the fourth one moving
        // the same way would close the ring: it may not, and it may not stay either (the
        // last one ends beside it).
        let (grid, model, moves) = crate::testutil::rotating_square();
        let reach = ConflictReach::new(&model, &grid);
        let layout = Layout::new(&grid, 1);
        let world = World { grid: &grid, model: &model, reach: &reach, layout: &layout };
        let (step, rotating) = (moves[3], |robots: usize| -> Vec<Vec<CellIndex>> {
            moves[..robots].iter().map(|&(a, b)| vec![a, b]).collect()
        });
        let stop = Stop::never();
        let mut poll = Poll::new(&stop, 64);
        for (robots, ring) in [(3, true), (2, false)] {
            let fleet = rotating(robots);
            assert_eq!(ring_through(&model, &fleet, step, 0), ring);
            let table = Reservations::new(grid.len(), fleet.clone());
            let in_group = vec![false; fleet.len()];
            let overlay = Overlay::default();
            let view = View { base: &table, in_group: &in_group, overlay: &overlay };
            assert_eq!(closes_ring(&world, &view, step, 0), ring, "{robots} robots");
            assert!(!closes_ring(&world, &view, step, 1), "they rest from step 1");
            assert!(!closes_ring(&world, &view, (step.0, step.0), 0), "a wait links nothing");
            let mut dist = DistTable::new(&layout, step.1);
            let got = Sipp::default().plan(&world, &view, &mut dist, step, 100, 2, 1 << 20, &mut poll);
            let want = if ring { Outcome::NotFound } else { Outcome::Found(vec![step.0, step.1]) };
            assert_eq!(got, want, "{robots} robots");
        }
    }

    #[test]
    fn closing_a_ring_is_found_as_the_forward_search_finds_it() {
        // Dense random fleets of wide drones: every step of every cell at every step,
        // the backward search through the table against the forward one over the paths.
        let mut rng = XorShift(5);
        let (mut rings, mut tried) = (0, 0);
        for dims in [[4, 4, 1], [5, 3, 1], [3, 3, 2]] {
            let grid = Grid::empty(dims).unwrap();
            let model = CollisionModel::Envelope(Envelope::new(dims, [0.2; 3], [0.25, 0.25, 0.3]).unwrap());
            let reach = ConflictReach::new(&model, &grid);
            let layout = Layout::new(&grid, 1);
            let world = World { grid: &grid, model: &model, reach: &reach, layout: &layout };
            for _ in 0..300 {
                let fleet = rotations(&mut rng, &grid, &model);
                let table = Reservations::new(grid.len(), fleet.clone());
                let in_group = vec![false; fleet.len()];
                let overlay = Overlay::default();
                let view = View { base: &table, in_group: &in_group, overlay: &overlay };
                let steps = fleet.iter().map(Vec::len).max().unwrap_or(1);
                for t in 0..steps {
                    for u in 0..grid.len() as u32 {
                        let mut out = [0; 6];
                        let n = grid.free_neighbours(u, &mut out);
                        for &v in &out[..n] {
                            let want = ring_through(&model, &fleet, (u, v), t);
                            assert_eq!(
                                closes_ring(&world, &view, (u, v), t as u32),
                                want,
                                "{u}->{v} at {t} in {fleet:?}"
                            );
                            rings += want as usize;
                            tried += 1;
                        }
                    }
                }
            }
        }
        assert!(rings > 50 && tried - rings > 50, "{rings} rings closed of {tried} steps");
    }

    /// Robots on random cells of a small grid, moving one step each at step 0 where they
    /// collide with none placed before and close no ring with them (rotations are what
    /// rings are made of), resting from step 1.
    fn rotations(rng: &mut XorShift, grid: &Grid, model: &CollisionModel) -> Vec<Vec<CellIndex>> {
        let mut paths: Vec<Vec<CellIndex>> = Vec::new();
        for _ in 0..12 {
            let u = rng.below(grid.len() as u64) as CellIndex;
            let mut out = [0; 6];
            let n = grid.free_neighbours(u, &mut out);
            let v = out[rng.below(n as u64) as usize];
            let fits = paths.iter().all(|p| !model.cells_conflict(u, p[0]) && !model.cells_conflict(v, p[1]))
                && !conflicts(model, &paths, (u, v), 0);
            if fits {
                paths.push(vec![u, v]);
            }
        }
        paths
    }

    #[test]
    fn the_first_free_departure_is_the_first_free_step_tried_in_turn() {
        let mut rng = XorShift(29);
        let (mut free_found, mut none) = (0, 0);
        for dims in [[5, 4, 1], [4, 4, 2], [3, 3, 3]] {
            for model in models(dims) {
                let grid = Grid::empty(dims).unwrap();
                let reach = ConflictReach::new(&model, &grid);
                let layout = Layout::new(&grid, 1);
                let world = World { grid: &grid, model: &model, reach: &reach, layout: &layout };
                for _ in 0..40 {
                    let robots = 2 + rng.below(4) as usize;
                    let fleet = random_fleet(&mut rng, &grid, &model, robots);
                    let table = Reservations::new(grid.len(), fleet.clone());
                    let (in_group, overlay) = (vec![false; fleet.len()], Overlay::default());
                    let view = View { base: &table, in_group: &in_group, overlay: &overlay };
                    for _ in 0..20 {
                        let u = rng.below(grid.len() as u64) as CellIndex;
                        let mut out = [0; 6];
                        let n = grid.free_neighbours(u, &mut out);
                        let v = if rng.below(4) == 0 { u } else { out[rng.below(n as u64) as usize] };
                        let lo = rng.below(8);
                        let hi = lo + rng.below(10);
                        let scanned = (lo..=hi).find(|&d| step_free(&world, &view, (u, v), d));
                        assert_eq!(first_free_departure(&world, &view, (u, v), (lo, hi)), scanned, "{u}->{v}");
                        free_found += scanned.is_some() as usize;
                        none += scanned.is_none() as usize;
                    }
                }
            }
        }
        assert!(free_found > 500 && none > 20, "{free_found} free, {none} blocked throughout");
    }

    #[test]
    fn a_step_against_a_wait_is_against_every_arrival() {
        for dims in [[4, 4, 1], [3, 3, 3]] {
            let cells = dims[0] * dims[1] * dims[2];
            let grid = Grid::empty(dims).unwrap();
            let moves = |c: CellIndex| {
                let mut out = [0; 6];
                let n = grid.free_neighbours(c, &mut out);
                out[..n].iter().copied().chain(std::iter::once(c)).collect::<Vec<_>>()
            };
            for model in models(dims) {
                let mut waits_in_conflict = 0;
                for c in 0..cells {
                    for a in 0..cells {
                        for b in moves(a).into_iter().filter(|&b| model.steps_conflict((c, c), (a, b))) {
                            waits_in_conflict += 1;
                            for u in moves(c) {
                                assert!(
                                    model.steps_conflict((u, c), (a, b)),
                                    "{}: {u}->{c} against {a}->{b}",
                                    model.name()
                                );
                            }
                        }
                    }
                }
                assert!(waits_in_conflict > cells as usize, "{}", model.name());
            }
        }
    }

    #[test]
    fn the_bound_and_the_stop_end_a_search() {
        let grid = Grid::empty([8, 1, 1]).unwrap();
        let model = CollisionModel::Cell;
        let reach = ConflictReach::new(&model, &grid);
        let layout = Layout::new(&grid, 1);
        let table = Reservations::new(8, vec![]);
        let overlay = Overlay::default();
        let view = View { base: &table, in_group: &[], overlay: &overlay };
        let world = World { grid: &grid, model: &model, reach: &reach, layout: &layout };
        let mut dist = DistTable::new(&layout, 7);
        let never = Stop::never();
        let mut sipp = Sipp::default();
        let mut poll = Poll::new(&never, 1);
        assert_eq!(sipp.plan(&world, &view, &mut dist, (0, 7), 6, 0, 100, &mut poll), Outcome::NotFound);
        assert_eq!(sipp.plan(&world, &view, &mut dist, (0, 7), 7, 0, 100, &mut poll), Outcome::Found((0..8).collect()));
        let stopped = Stop::never();
        stopped.cancel();
        let mut poll = Poll::new(&stopped, 1);
        assert_eq!(sipp.plan(&world, &view, &mut dist, (0, 7), 7, 0, 100, &mut poll), Outcome::Stopped);
    }
}
