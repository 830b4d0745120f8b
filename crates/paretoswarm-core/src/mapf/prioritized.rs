//! Prioritized planning by safe-interval search (Silver, "Cooperative pathfinding", 2005;
//! with SIPP as the initial solver of MAPF-LNS2, Li et al., AAAI-22): robots are planned
//! one after the other, each around the paths of the robots planned before it (resting
//! at their goals after their arrival). The robots not planned yet rest at their starts,
//! so that no earlier path runs through a formation that has not left yet.
//!
//! The order first tried is that of least crowding ([`least_crowding_first`]): robots
//! whose starts lie on many others' ways early, those whose goals do late, so that in a
//! formation swap the front of the leaving formation goes first and the back of the
//! arriving one fills first.
//!
//! The order is repaired as it goes, not tried again from the start: a robot that finds
//! no path with the starts held, but one through the starts of robots not planned yet,
//! has those robots planned right before it (the robots planned so far keep their paths:
//! the order up to here is the same, so planning them again would give the same paths).
//! A robot found in the way while it waits for robots in its own way (a cycle, each in
//! the other's way, as when two drones swap places) is let go instead: its start is no
//! longer held, and it leaves it in time or finds no path. A robot that finds no path
//! even around the planned robots alone goes before the planned robots in its way
//! ([`Pass::in_the_way`]: those near its start before it could leave, those resting on
//! its shortest way), which are planned again right after it, at most [`GOES_FIRST`]
//! times; past them, or where no planned robot is found in its way, it is planned around
//! the held starts alone and the planned robots its path meets are planned again after
//! it ([`Pass::force`], the collision repair of MAPF-LNS2 for one robot). A robot taken
//! out of the plan rests at its start again until it is planned.
//!
//! A robot that must wait for its goal (robots planned before it pass there late) has
//! every state up to the goal's settling step at one bound; where that step cannot be
//! met, A* would visit most of the map's safe intervals before a later one: a search
//! that meets its cap settles a few steps later instead ([`Pass::around_planned`]).
//!
//! Where it runs: first, where robots block more than their cell (see mapf/mod.rs):
//! under a large envelope two drones facing each other pass only by a detour that PIBT's
//! greedy steps do not take, and a formation of drones packed at the envelope's spacing
//! leaves PIBT's pushes no room; a safe-interval search finds such detours and waits.
//! Elsewhere, the search's fallback where LaCAM* has no first plan. Incomplete: a robot
//! may find no path around the robots planned before it; it then goes to the front of
//! the order (the others keeping their relative order) and the new order is tried from
//! the start, as long as the stop allows and at most [`RESTARTS`] times; then once more
//! without the starts held.

use std::collections::VecDeque;

use crate::instance::Instance;
use crate::mapf::reach::ConflictReach;
use crate::mapf::reservations::{Overlay, Reservations, View};
use crate::mapf::sipp::{closes_ring, Outcome, Sipp, World};
use crate::search::dist_table::{DistTables, Layout};
use crate::stop::{Poll, Stop};
use crate::world::grid::CellIndex;

/// Orders tried at most, with the starts held and again without.
const RESTARTS: usize = 32;
/// Safe-interval expansions of a search with the starts held: this many, plus
/// [`EXPANSIONS_PER_STEP`] per step of the robot's distance. A search boxed in by held
/// starts would otherwise visit every interval of the map before it gives up; past the
/// cap the robots in its way are looked for instead (a search around the planned robots
/// alone), which is cheap when they exist and finds the path when they do not. A robot
/// that does not wait needs about one expansion per step; measured on generated rooms of
/// 500 drones, a quarter of the former 2,000 + 40 per step planned a fleet in 11 s where
/// the former took 17 s (the capped searches that fail cost the most).
const EXPANSIONS: usize = 500;
const EXPANSIONS_PER_STEP: usize = 10;
/// Repairs (robots moved before the one in whose way they are) per robot of the fleet
/// at most in one order; past them the order counts as failed at the robot.
const REPAIRS_PER_ROBOT: usize = 4;
/// Times one robot may go before the planned robots in its way in one order; past them
/// the order counts as failed at the robot. Two robots let go (their starts not held)
/// that each pass the other's start before it could leave would otherwise take turns
/// going first until the repairs run out (a generated room of 500 drones: 776 of its
/// 1,133 such repairs, 40 s).
const GOES_FIRST: u32 = 2;
/// Steps after the earliest step a goal allows at which a search that met its cap tries
/// to settle there instead ([`Pass::around_planned`]).
const SETTLE_DELAYS: [u32; 6] = [1, 2, 4, 8, 16, 32];

/// The order of least crowding (the order of Silver's cooperative A* matters most where
/// robots rest on each other's ways, as in a formation swap): a robot whose start lies on
/// many other robots' ways goes early (it must leave before they pass), one whose goal
/// lies on many goes late (resting there, it would close their way); ties longest first.
///
/// A robot's way is approximated by the box its start and goal span (every shortest path
/// on an open grid lies in it), widened by the model's resting reach, and weighted by how
/// much of the box one path fills: cheap for thousands of robots (no search), and blind to
/// walls, which only makes it an ordering heuristic.
pub(crate) fn least_crowding_first(dist: &mut DistTables, instance: &Instance, reach: &ConflictReach) -> Vec<usize> {
    let grid = &instance.grid;
    let n = instance.robots();
    let extent = reach.resting_extent();
    let coords = |c: CellIndex| grid.cell(c).map(|x| x as i64);
    let boxes: Vec<([i64; 3], [i64; 3], f64)> = (0..n)
        .map(|r| {
            let (s, g) = (coords(instance.starts[r]), coords(instance.goals[r]));
            let lo: [i64; 3] = std::array::from_fn(|k| s[k].min(g[k]) - extent[k] as i64);
            let hi: [i64; 3] = std::array::from_fn(|k| s[k].max(g[k]) + extent[k] as i64);
            let cells: i64 = (0..3).map(|k| hi[k] - lo[k] + 1).product();
            let steps: i64 = (0..3).map(|k| (s[k] - g[k]).abs()).sum();
            (lo, hi, (steps + 1) as f64 / cells as f64)
        })
        .collect();
    let crowding = |r: usize, c: CellIndex| -> f64 {
        let p = coords(c);
        boxes
            .iter()
            .enumerate()
            .filter(|&(j, (lo, hi, _))| j != r && (0..3).all(|k| lo[k] <= p[k] && p[k] <= hi[k]))
            .map(|(_, b)| b.2)
            .sum()
    };
    let key: Vec<f64> = (0..n).map(|r| crowding(r, instance.goals[r]) - crowding(r, instance.starts[r])).collect();
    let far: Vec<u32> = (0..n).map(|r| dist.get(grid, r, instance.starts[r])).collect();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| key[a].total_cmp(&key[b]).then(far[b].cmp(&far[a])).then(a.cmp(&b)));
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

/// One of robot r's shortest ways from its start to its goal, down its distance table
/// (ties to the first neighbour of least distance: deterministic).
fn shortest_way(dist: &mut DistTables, instance: &Instance, r: usize) -> Vec<CellIndex> {
    let grid = &instance.grid;
    let mut way = vec![instance.starts[r]];
    let mut out = [0; 6];
    let mut at = instance.starts[r];
    while at != instance.goals[r] {
        let n = grid.free_neighbours(at, &mut out);
        let Some(next) = out[..n].iter().copied().min_by_key(|&v| dist.get(grid, r, v)) else { break };
        if dist.get(grid, r, next) >= dist.get(grid, r, at) {
            break;
        }
        at = next;
        way.push(at);
    }
    way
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
    /// The pass holds the starts of the robots not planned (else it never does).
    starts_held: bool,
    /// The robot being planned (its own held start ignored).
    planning: Vec<bool>,
    /// Robots waiting for the robots in their way to be planned.
    waiting: Vec<bool>,
    /// Per robot, the times it went before planned robots ([`Pass::go_first`]).
    went_first: Vec<u32>,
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
            starts_held,
            planning: vec![false; n],
            waiting: vec![false; n],
            went_first: vec![0; n],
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
            let path = match self.search(dist, r, Seen::Held, cap, 0, &mut poll) {
                Outcome::Found(path) => path,
                Outcome::Stopped => return Err(Failure::Stopped),
                Outcome::NotFound => match self.around_planned(dist, r, cap, &mut poll) {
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
                    Outcome::NotFound => {
                        let early = if repairs == 0 || self.went_first[r] >= GOES_FIRST {
                            Vec::new()
                        } else {
                            self.in_the_way(dist, r)
                        };
                        if early.is_empty() {
                            if repairs == 0 {
                                return Err(Failure::NoPath(r));
                            }
                            repairs -= 1;
                            match self.force(dist, r, cap, &mut poll, &mut queue) {
                                Outcome::Stopped => return Err(Failure::Stopped),
                                _ => continue,
                            }
                        }
                        repairs -= 1;
                        self.go_first(r, early, &mut queue);
                        continue;
                    }
                    Outcome::Stopped => return Err(Failure::Stopped),
                },
            };
            self.table.remove(r);
            self.table.insert(r, path);
            (self.unplanned[r], self.waiting[r]) = (false, false);
        }
        Ok(self.table.paths)
    }

    /// Robot r, which found no path around the planned robots, is planned around the held
    /// starts alone (else along a shortest way of its own), and the planned robots its
    /// path conflicts with are planned again after it: the repair of MAPF-LNS2 (Li et al.,
    /// AAAI-22, section 4) for the one robot, where planning every robot again in a new
    /// order would cost a whole pass. The planned paths stay conflict-free among
    /// themselves: the robots in the way of the new path leave the table.
    fn force(
        &mut self,
        dist: &mut DistTables,
        r: usize,
        cap: usize,
        poll: &mut Poll,
        queue: &mut VecDeque<usize>,
    ) -> Outcome {
        let path = match self.search(dist, r, Seen::Starts, cap, 0, poll) {
            Outcome::Found(path) => path,
            Outcome::Stopped => return Outcome::Stopped,
            Outcome::NotFound => shortest_way(dist, self.instance, r),
        };
        let mut victims = self.in_conflict_with(r, &path);
        victims.extend(self.in_ring_with(dist.layout(), r, &path));
        victims.sort_unstable();
        victims.dedup();
        for &j in victims.iter().rev() {
            self.table.remove(j);
            self.hold(j);
            queue.push_front(j);
        }
        self.table.remove(r);
        self.table.insert(r, path.clone());
        (self.unplanned[r], self.waiting[r]) = (false, false);
        Outcome::Found(path)
    }

    /// The planned robots other than r whose paths conflict with `path` (resting at
    /// either's goal for ever included), in the order of their robot numbers.
    fn in_conflict_with(&self, r: usize, path: &[CellIndex]) -> Vec<usize> {
        let model = &self.instance.collision;
        let at = |p: &[CellIndex], t: usize| p[t.min(p.len() - 1)];
        (0..self.unplanned.len())
            .filter(|&j| j != r && !self.unplanned[j])
            .filter(|&j| {
                let other = &self.table.paths[j];
                let horizon = path.len().max(other.len());
                (0..horizon)
                    .any(|t| model.steps_conflict((at(path, t), at(path, t + 1)), (at(other, t), at(other, t + 1))))
            })
            .collect()
    }

    /// The planned robots that robot r's step must wait for (it ends near where they
    /// start) at each step where `path` closes a ring of such links with the planned
    /// robots ([`crate::mapf::sipp::closes_ring`]): every ring through r passes one of
    /// them, so planning them again after r, as the robots it conflicts with, leaves none.
    fn in_ring_with(&self, layout: &Layout, r: usize, path: &[CellIndex]) -> Vec<usize> {
        let model = &self.instance.collision;
        let world = World { grid: &self.instance.grid, model, reach: self.reach, layout };
        // The planned robots only: r, being planned, is among the unplanned.
        debug_assert!(self.unplanned[r]);
        let overlay = Overlay::default();
        let view = View { base: &self.table, in_group: &self.unplanned, overlay: &overlay };
        let mut out = Vec::new();
        for (t, w) in path.windows(2).enumerate() {
            let step = (w[0], w[1]);
            if step.0 == step.1 || !closes_ring(&world, &view, step, t as u32) {
                continue;
            }
            self.reach.around_cell(step.1, |c| {
                let leaving =
                    self.table.stay_at(t as u32, c).filter(|s| s.to == t as u32 && !self.unplanned[s.robot as usize]);
                out.extend(leaving.map(|s| s.robot as usize));
                true
            });
        }
        out
    }

    /// Robot r's path around the planned robots alone: the earliest, or, where the search
    /// for it meets its cap of `cap` expansions, one that settles at the goal a few steps
    /// after the earliest step the goal allows ([`SETTLE_DELAYS`]), then the earliest with
    /// no cap. Where the earliest settling step cannot be met (the robots leaving the
    /// goal's surroundings then still block every way in), A* must exhaust every state
    /// whose bound is that step, most of the map's safe intervals up to it, before it
    /// tries a later one; with a later floor the first state of its plateau to reach the
    /// goal ends the search.
    fn around_planned(&mut self, dist: &mut DistTables, r: usize, cap: usize, poll: &mut Poll) -> Outcome {
        let outcome = self.search(dist, r, Seen::Planned, cap, 0, poll);
        if !matches!(outcome, Outcome::NotFound) || self.sipp.expansions <= cap {
            return outcome;
        }
        // Every state's bound is at least the distance from the start (the heuristic is
        // consistent): a floor up to it changes no bound, and the search would be the
        // one that just met its cap again (the earliest settling step is far below the
        // distance for most robots that meet it: they detour or wait on the way).
        let (earliest, far) = (self.sipp.settle, dist.get(&self.instance.grid, r, self.instance.starts[r]));
        let floors = SETTLE_DELAYS.map(|delay| earliest.saturating_add(delay)).into_iter().filter(|&f| f > far);
        let mut resumable = true;
        for floor in floors {
            resumable = false;
            let outcome = self.search(dist, r, Seen::Planned, cap, floor, poll);
            if !matches!(outcome, Outcome::NotFound) || self.sipp.expansions <= cap {
                return outcome;
            }
        }
        if resumable {
            // The search without a cap is the first one gone on with.
            return self.search_on(dist, r, Seen::Planned, poll);
        }
        self.search(dist, r, Seen::Planned, usize::MAX, 0, poll)
    }

    /// Robot r's earliest path around the planned robots, and the held starts too
    /// ([`Seen::Held`]) or not, settling at its goal at step `floor` or later.
    fn search(
        &mut self,
        dist: &mut DistTables,
        r: usize,
        seen: Seen,
        cap: usize,
        floor: u32,
        poll: &mut Poll,
    ) -> Outcome {
        self.sipp.settle_floor = floor;
        self.search_with(dist, r, seen, poll, |sipp, world, view, own, ends, quiet, poll| {
            sipp.plan(world, view, own, ends, u32::MAX / 2, quiet, cap, poll)
        })
    }

    /// The last search of robot r, which met its cap, gone on with and no cap: the
    /// search of [`Pass::search`] without a cap, its first expansions not done again.
    fn search_on(&mut self, dist: &mut DistTables, r: usize, seen: Seen, poll: &mut Poll) -> Outcome {
        self.search_with(dist, r, seen, poll, |sipp, world, view, own, _, _, poll| {
            sipp.resume(world, view, own, usize::MAX, poll)
        })
    }

    /// Runs `run` on robot r's search state and the table as `seen` shows it.
    fn search_with(
        &mut self,
        dist: &mut DistTables,
        r: usize,
        seen: Seen,
        poll: &mut Poll,
        run: impl FnOnce(
            &mut Sipp,
            &World,
            &View,
            &mut crate::search::dist_table::DistTable,
            (CellIndex, CellIndex),
            u32,
            &mut Poll,
        ) -> Outcome,
    ) -> Outcome {
        let instance = self.instance;
        let quiet = self.table.paths.iter().map(|p| p.len() as u32).max().unwrap_or(1);
        let mut own = dist.take(r);
        self.planning[r] = true;
        let outcome = {
            let world =
                World { grid: &instance.grid, model: &instance.collision, reach: self.reach, layout: dist.layout() };
            let starts_only: Vec<bool>;
            let ignored = match seen {
                Seen::Held => &self.planning,
                Seen::Planned => &self.unplanned,
                Seen::Starts => {
                    starts_only = (0..self.unplanned.len()).map(|j| self.planning[j] || !self.unplanned[j]).collect();
                    &starts_only
                }
            };
            let overlay = Overlay::default();
            let view = View { base: &self.table, in_group: ignored, overlay: &overlay };
            let ends = (instance.starts[r], instance.goals[r]);
            run(&mut self.sipp, &world, &view, &mut own, ends, quiet, poll)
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

    /// The planned robots to plan again after robot r, which found no path around them:
    /// those near its start before it could leave ([`Pass::early_at_start`]) and those
    /// resting for ever on a shortest way of r's (their goals in reach of it).
    fn in_the_way(&self, dist: &mut DistTables, r: usize) -> Vec<usize> {
        let mut found = self.early_at_start(r);
        let way = shortest_way(dist, self.instance, r);
        let (model, goals) = (&self.instance.collision, &self.instance.goals);
        for (j, &goal) in goals.iter().enumerate() {
            if j != r && !self.unplanned[j] && way.iter().any(|&c| model.cells_conflict(c, goal)) {
                found.push(j);
            }
        }
        found.sort_unstable();
        found.dedup();
        found
    }

    /// The planned robots that come near robot r's start (within reach of a step from it)
    /// before r could have left: up to the first step at which another robot's step
    /// conflicts with r resting there, one step more.
    fn early_at_start(&self, r: usize) -> Vec<usize> {
        let (grid, start) = (&self.instance.grid, self.instance.starts[r]);
        let mut out = [0; 6];
        let n = grid.free_neighbours(start, &mut out);
        let model = &self.instance.collision;
        let mut first = u32::MAX;
        self.reach.around_step(start, start, |w| {
            for s in self.table.stays(w) {
                if s.robot as usize != r && model.steps_conflict((start, start), (s.came, w)) {
                    first = first.min(s.from);
                }
            }
            true
        });
        let mut found: Vec<usize> = Vec::new();
        for &v in out[..n].iter().chain(std::iter::once(&start)) {
            self.reach.around_step(start, v, |w| {
                for s in self.table.stays(w) {
                    let j = s.robot as usize;
                    if j != r && !self.unplanned[j] && s.from <= first.saturating_add(1) {
                        found.push(j);
                    }
                }
                true
            });
        }
        found.sort_unstable();
        found.dedup();
        found
    }

    /// Robot r is planned before the planned robots `early` (their paths taken out: they
    /// are planned again right after it).
    fn go_first(&mut self, r: usize, early: Vec<usize>, queue: &mut VecDeque<usize>) {
        self.went_first[r] += 1;
        for &j in early.iter().rev() {
            self.table.remove(j);
            self.hold(j);
            queue.push_front(j);
        }
        queue.push_front(r);
    }

    /// Robot j, its path taken out, is not planned any more and rests at its start until
    /// it is planned again, held as at the start of the pass, even where it had been let
    /// go ([`Pass::make_way`]): two robots let go, each passing by the other's start
    /// before that one could leave, would otherwise take turns going first.
    fn hold(&mut self, j: usize) {
        self.unplanned[j] = true;
        if self.starts_held {
            self.held[j] = true;
            self.table.insert(j, vec![self.instance.starts[j]]);
        }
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
    /// The held starts alone, not the planned robots.
    Starts,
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
        let order = least_crowding_first(&mut dist, instance, &reach);
        plan(instance, &mut dist, &reach, order, &Stop::never())
    }

    /// True when no two robots' steps conflict at any step, resting at goals included,
    /// and no robots' steps close a ring of the model's links.
    fn valid(instance: &Instance, paths: &[Vec<CellIndex>]) -> bool {
        let solution = Solution::from_cells(paths.to_vec());
        let horizon = solution.costs.makespan;
        let at = |r: usize, t: usize| solution.cells[r][t.min(solution.cells[r].len() - 1)];
        (0..horizon).all(|t| {
            (0..paths.len()).all(|a| {
                (a + 1..paths.len())
                    .all(|b| !instance.collision.steps_conflict((at(a, t), at(a, t + 1)), (at(b, t), at(b, t + 1))))
            })
        }) && (0..horizon).all(|t| {
            let steps: Vec<_> = (0..paths.len()).map(|r| (at(r, t), at(r, t + 1))).collect();
            !has_ring(&instance.collision, &steps)
        }) && paths.iter().enumerate().all(|(r, p)| p[0] == instance.starts[r] && p[p.len() - 1] == instance.goals[r])
    }

    /// True when the links between `steps` (of one plan step) have a cycle: depth-first
    /// search, every pair asked.
    fn has_ring(model: &CollisionModel, steps: &[(CellIndex, CellIndex)]) -> bool {
        fn visit(model: &CollisionModel, steps: &[(CellIndex, CellIndex)], x: usize, state: &mut [u8]) -> bool {
            state[x] = 1;
            for y in 0..steps.len() {
                let linked = y != x && model.ring_link(steps[x], steps[y]);
                if linked && (state[y] == 1 || (state[y] == 0 && visit(model, steps, y, state))) {
                    return true;
                }
            }
            state[x] = 2;
            false
        }
        let mut state = vec![0u8; steps.len()];
        (0..steps.len()).any(|x| state[x] == 0 && visit(model, steps, x, &mut state))
    }

    #[test]
    fn a_forced_robot_takes_a_robot_of_the_ring_it_would_close_out_of_the_plan() {
        // Three of the square's four rotating drones planned; robot 3, forced from the
        // fourth corner the same way, would close the ring.
        let (grid, model, moves) = crate::testutil::rotating_square();
        let paths: Vec<Vec<CellIndex>> = moves.iter().map(|&(a, b)| vec![a, b]).collect();
        let starts = paths.iter().map(|p| p[0]).collect();
        let goals = paths.iter().map(|p| p[1]).collect();
        let instance = Instance::new(grid.clone(), starts, goals, model).unwrap();
        let reach = ConflictReach::new(&instance.collision, &instance.grid);
        let stop = Stop::never();
        let mut pass = Pass::new(&instance, &reach, false, &stop);
        for (r, path) in paths[..3].iter().enumerate() {
            pass.table.remove(r);
            pass.table.insert(r, path.clone());
            pass.unplanned[r] = false;
        }
        assert!(pass.in_conflict_with(3, &paths[3]).is_empty(), "no conflict: all four move at once");
        let dist = DistTables::new(&instance.grid, &instance.goals);
        assert_eq!(pass.in_ring_with(dist.layout(), 3, &paths[3]), vec![0], "robot 3 follows robot 0 round the ring");
        let two_steps_later = vec![moves[3].0, moves[3].0, moves[3].1];
        assert!(pass.in_ring_with(dist.layout(), 3, &two_steps_later).is_empty(), "the others rest by then");
        assert!(has_ring(&instance.collision, &paths.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>()));
        assert!(!has_ring(&instance.collision, &paths[..3].iter().map(|p| (p[0], p[1])).collect::<Vec<_>>()));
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
    fn a_robot_on_anothers_way_leaves_first_and_one_parking_on_it_arrives_last() {
        let grid = Grid::empty([11, 6, 1]).unwrap();
        let at = |x, y| grid.index([x, y, 0]);
        let order_of = |starts: Vec<CellIndex>, goals: Vec<CellIndex>| {
            let instance = Instance::new(grid.clone(), starts, goals, CollisionModel::Cell).unwrap();
            let reach = ConflictReach::new(&instance.collision, &instance.grid);
            let mut dist = DistTables::new(&instance.grid, &instance.goals);
            least_crowding_first(&mut dist, &instance, &reach)
        };
        // Robot 1 starts on robot 0's row: it goes first though robot 0 goes farther.
        assert_eq!(order_of(vec![at(0, 0), at(1, 0)], vec![at(10, 0), at(1, 5)]), vec![1, 0]);
        // Robot 0 parks on robot 1's row: it goes last though it goes farther.
        assert_eq!(order_of(vec![at(5, 5), at(0, 0)], vec![at(5, 0), at(10, 0)]), vec![1, 0]);
    }

    #[test]
    fn two_formations_of_drones_swap_sides_under_the_envelope() {
        // Two slabs of eight drones each, at the envelope's spacing (2 x 2 x 3 cells for
        // 0.31 m x 0.46 m at 0.2 m), two layers deep, at either end of a 12 x 5 x 5 room:
        // each formation goes to the other's places, the back of one to the front of the
        // other, so that robots resting early would close the way of the later ones.
        let dims = [12, 5, 5];
        let grid = Grid::empty(dims).unwrap();
        let envelope = Envelope::new(dims, [0.2; 3], [0.31, 0.31, 0.46]).unwrap();
        let slab = |xs: [u32; 2]| -> Vec<CellIndex> {
            let mut cells = Vec::new();
            for x in xs {
                for y in [0, 2] {
                    for z in [0, 3] {
                        cells.push(grid.index([x, y, z]));
                    }
                }
            }
            cells
        };
        let (left, right) = (slab([0, 2]), slab([11, 9]));
        let starts: Vec<CellIndex> = left.iter().chain(&right).copied().collect();
        let goals: Vec<CellIndex> = right.iter().rev().chain(left.iter().rev()).copied().collect();
        let instance = Instance::new(grid, starts, goals, CollisionModel::Envelope(envelope)).unwrap();
        let paths = solve(&instance).expect("the formations swap");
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
            let order = least_crowding_first(&mut dist, &instance, &reach);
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
    fn a_forced_robot_takes_the_planned_robots_in_its_way_out_of_the_plan() {
        // A 9 x 3 room: robot 0 (planned) rests at the middle of the middle row, on robot
        // 1's only shortest way; robot 2 (planned) keeps to the top row and stays out of it.
        let grid = Grid::empty([9, 3, 1]).unwrap();
        let at = |x: u32, y: u32| grid.index([x, y, 0]);
        let starts = vec![at(4, 0), at(0, 1), at(8, 2)];
        let goals = vec![at(4, 1), at(8, 1), at(0, 2)];
        let instance = Instance::new(grid.clone(), starts, goals, CollisionModel::Cell).unwrap();
        let reach = ConflictReach::new(&instance.collision, &instance.grid);
        let mut dist = DistTables::new(&instance.grid, &instance.goals);
        let stop = Stop::never();
        let mut pass = Pass::new(&instance, &reach, true, &stop);
        for (r, path) in [(0, vec![at(4, 0), at(4, 1)]), (2, (0..9).rev().map(|x| at(x, 2)).collect())] {
            pass.table.remove(r);
            pass.table.insert(r, path);
            pass.unplanned[r] = false;
        }
        let (mut queue, mut poll) = (VecDeque::new(), Poll::new(&stop, 1));
        let Outcome::Found(path) = pass.force(&mut dist, 1, 1_000, &mut poll, &mut queue) else { panic!("no path") };
        assert_eq!(path, (0..9).map(|x| at(x, 1)).collect::<Vec<_>>(), "the shortest way, through robot 0's goal");
        assert_eq!(Vec::from(queue), vec![0], "robot 0 is planned again next");
        assert!(pass.unplanned[0] && !pass.unplanned[1] && !pass.unplanned[2]);
        assert_eq!(pass.table.stay_at(50, at(4, 0)).map(|s| s.robot), Some(0), "robot 0 rests at its start again");
        assert!(pass.in_conflict_with(1, &path).is_empty(), "the planned paths are free of each other");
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
