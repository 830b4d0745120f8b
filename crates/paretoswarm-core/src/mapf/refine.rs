//! Large-neighbourhood search after the first plan (Li et al., "Anytime multi-agent path
//! finding via large neighborhood search", IJCAI-21): take a group of robots out, replan
//! them one after the other by safe-interval search ([`crate::mapf::sipp`]) around the
//! others' fixed paths, keep the new paths when the group's cost does not go up.
//!
//! Groups are drawn by MAPF-LNS's destroy heuristics ([`crate::mapf::neighbourhood`]).
//! Ties are kept (LaCAM3's refiner does the same, Okumura AAMAS-24): a move along a plateau
//! changes the paths later groups are drawn from.
//!
//! Both cores work. A round draws a fixed number of groups that share no robot, replans
//! them in parallel, each against the plan as it was when the round began, and then
//! merges them in the order they were drawn: a group is applied when its new paths conflict
//! with none of the paths applied before it in the round (only those changed since it was
//! planned), and dropped otherwise. The draws depend only on the seed and the plan, the
//! replanning of a group only on the group and the plan, and the merge order is fixed, so
//! a seed gives the same rounds whatever the threads do; the round's size depends on the
//! thread count only on machines with more than [`MIN_BATCH`] / 2 threads. A deadline stops
//! the rounds where it falls: the plan then depends on how many rounds fit.

use rayon::prelude::*;

use crate::instance::Instance;
use crate::mapf::neighbourhood::{Destroy, Plan};
use crate::mapf::reach::ConflictReach;
use crate::mapf::reservations::{Overlay, Reservations, View};
use crate::mapf::rng::Rng;
use crate::mapf::sipp::{Outcome, Sipp, World};
use crate::mapf::{progress, Clock, MapfOptions, MapfStats, Objective};
use crate::search::dist_table::{DistTable, DistTables};
use crate::solution::{LowerBounds, Solution};
use crate::stop::{Poll, Stop};
use crate::world::grid::CellIndex;

/// Groups per round at least (more on machines with many threads: two per thread).
const MIN_BATCH: usize = 8;
/// Robots per group. MAPF-LNS's default is 8; measured here (10 s, maze-32-32-2 with 200
/// robots, random-32-32-20 with 400, den520d and warehouse-10-20-10-2-1 with 1,000),
/// 3 or 4 do best on every map, 16 or more replan dense maps in vain (a group rarely
/// fits in its old cost when each robot is planned around the others).
const GROUP: usize = 4;
/// Safe-interval expansions allowed per replanned robot: this many, plus
/// [`EXPANSIONS_PER_STEP`] per step of its distance. A robot delayed by a hundred steps in
/// a crowd can need a million; past the cap it keeps its old path, and the robots around
/// it are replanned instead, which is cheaper for the same gain.
const EXPANSIONS: usize = 4_000;
const EXPANSIONS_PER_STEP: usize = 40;

/// One group of a round, with what its replanning needs and what it found.
struct Task {
    kind: usize,
    robots: Vec<usize>,
    tables: Vec<DistTable>,
    /// The new paths, in the order of `robots`, when the group's cost did not go up.
    result: Option<Vec<Vec<CellIndex>>>,
    old_cost: (usize, usize),
    new_cost: (usize, usize),
}

/// Scratch of one task: the search, the group's membership flags, its new paths.
struct Scratch {
    sipp: Sipp,
    in_group: Vec<bool>,
    overlay: Overlay,
}

/// The group's cost for the objective: (sum, max) of arrivals under sum of costs,
/// (max, sum) under makespan; compared lexicographically.
fn cost_of(objective: Objective, arrivals: impl Iterator<Item = usize>) -> (usize, usize) {
    let (mut sum, mut max) = (0, 0);
    for a in arrivals {
        sum += a;
        max = max.max(a);
    }
    match objective {
        Objective::SumOfCosts => (sum, max),
        Objective::Makespan => (max, sum),
    }
}

/// What every task reads.
struct Shared<'a> {
    instance: &'a Instance,
    world: World<'a>,
    table: &'a Reservations,
    shortest: &'a [u32],
    objective: Objective,
    /// The plan's makespan: under the makespan objective no robot may arrive later.
    makespan: u32,
    /// No robot of the plan moves from this step on.
    quiet_from: u32,
    stop: &'a Stop,
}

impl Task {
    /// Replans the group one robot after the other; sets `result` when its cost did not
    /// go up.
    fn run(&mut self, shared: &Shared, scratch: &mut Scratch) {
        let table = shared.table;
        for &r in &self.robots {
            scratch.in_group[r] = true;
        }
        scratch.overlay.clear();
        let arrivals = |r: &usize| table.paths[*r].len() - 1;
        self.old_cost = cost_of(shared.objective, self.robots.iter().map(arrivals));
        let mut poll = Poll::new(shared.stop, 256);
        // Under sum of costs the new arrivals may sum to the old sum at most: a robot gets
        // what is left once the later robots' shortest distances are set aside.
        let mut left = self.old_cost.0;
        let mut later: usize = self.robots.iter().map(|&r| shared.shortest[r] as usize).sum();
        let mut ok = true;
        for (k, &r) in self.robots.iter().enumerate() {
            later -= shared.shortest[r] as usize;
            let max_arrival = match shared.objective {
                Objective::SumOfCosts => match left.checked_sub(later) {
                    Some(b) => b as u32,
                    None => {
                        ok = false;
                        break;
                    }
                },
                Objective::Makespan => shared.makespan,
            };
            let view = View { base: table, in_group: &scratch.in_group, overlay: &scratch.overlay };
            let longest = scratch.overlay.paths.iter().map(|(_, p)| p.len()).max().unwrap_or(0) as u32;
            let quiet = shared.quiet_from.max(longest);
            let ends = (shared.instance.starts[r], shared.instance.goals[r]);
            let outcome = scratch.sipp.plan(
                &shared.world,
                &view,
                &mut self.tables[k],
                ends,
                max_arrival,
                quiet,
                EXPANSIONS + EXPANSIONS_PER_STEP * shared.shortest[r] as usize,
                &mut poll,
            );
            let path = match outcome {
                Outcome::Found(p) => p,
                Outcome::Stopped => {
                    ok = false;
                    break;
                }
                // The old path, when the robots replanned before left it free.
                Outcome::NotFound => {
                    let old = &table.paths[r];
                    if old.len() - 1 <= max_arrival as usize && scratch.sipp.path_free(&shared.world, &view, old) {
                        old.clone()
                    } else {
                        ok = false;
                        break;
                    }
                }
            };
            left = left.saturating_sub(path.len() - 1);
            scratch.overlay.insert(r, path);
        }
        for &r in &self.robots {
            scratch.in_group[r] = false;
        }
        if ok {
            let paths: Vec<Vec<CellIndex>> =
                std::mem::take(&mut scratch.overlay.paths).into_iter().map(|(_, p)| p).collect();
            self.new_cost = cost_of(shared.objective, paths.iter().map(|p| p.len() - 1));
            if self.new_cost <= self.old_cost {
                self.result = Some(paths);
            }
        }
    }
}

/// Replans in a row without an improvement after which the search ends, at least, and per
/// robot (`patience`).
const PATIENCE_MIN: u64 = 2_000;
const PATIENCE_PER_ROBOT: u64 = 100;

/// Replans in a row that found nothing better after which the refinement of `n` robots ends,
/// deadline or not: a search with no time limit must still end, and a small instance (four
/// robots on twenty cells make about 50,000 replans a second) must not spend the whole limit
/// replanning a plan it cannot improve. Large fleets make far fewer replans a second, so
/// there the deadline ends the search first.
fn patience(n: usize) -> u64 {
    PATIENCE_MIN.max(PATIENCE_PER_ROBOT * n as u64)
}

/// Improves `solution` until the clock stops it, the plan meets its lower bound, or
/// [`patience`] replans in a row found nothing better.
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
    let grid = &instance.grid;
    let shortest: Vec<u32> = (0..n).map(|r| dist.get(grid, r, instance.starts[r])).collect();
    let paths: Vec<Vec<CellIndex>> =
        solution.cells.iter().zip(&solution.costs.arrivals).map(|(cells, &a)| cells[..=a].to_vec()).collect();
    let mut table = Reservations::new(grid.len(), paths);
    let mut destroy = Destroy::new(grid, n);
    let mut rng = Rng::new(options.seed.wrapping_add(2));
    let batch = MIN_BATCH.max(2 * rayon::current_num_threads());
    let mut scratch: Vec<Scratch> = (0..batch)
        .map(|_| Scratch { sipp: Sipp::default(), in_group: vec![false; n], overlay: Overlay::default() })
        .collect();
    let mut taken = vec![false; n];
    let patience = patience(n);
    let mut best = makespan_and_sum(&table);
    let mut fruitless = 0u64;
    for _round in 0..options.refine_rounds.unwrap_or(u64::MAX) {
        let (makespan, soc) = makespan_and_sum(&table);
        if (makespan, soc) != best {
            best = (makespan, soc);
            fruitless = 0;
        }
        if options.refine_rounds.is_none() && fruitless >= patience {
            break;
        }
        if clock.expired(|t| progress("improve", t, 0, stats.refinements_tried, Some((makespan, soc)))) {
            break;
        }
        let optimal = match options.objective {
            Objective::SumOfCosts => soc == lower_bounds.sum_of_costs,
            Objective::Makespan => makespan == lower_bounds.makespan && soc == lower_bounds.sum_of_costs,
        };
        if optimal {
            break;
        }
        let mut tasks = draw_round(instance, reach, &table, &shortest, &mut destroy, dist, &mut rng, batch, &mut taken);
        if options.objective == Objective::Makespan {
            add_the_latest(&table, &mut tasks, &mut taken, &mut rng);
        }
        for task in &mut tasks {
            task.tables = task.robots.iter().map(|&r| dist.take(r)).collect();
        }
        let shared = Shared {
            instance,
            world: World { grid, model: &instance.collision, reach, layout: dist.layout() },
            table: &table,
            shortest: &shortest,
            objective: options.objective,
            makespan: makespan as u32,
            quiet_from: table.paths.iter().map(Vec::len).max().unwrap_or(1) as u32,
            stop: &options.stop,
        };
        tasks.par_iter_mut().zip(scratch.par_iter_mut()).for_each(|(task, s)| task.run(&shared, s));
        for task in &mut tasks {
            for (&r, t) in task.robots.iter().zip(std::mem::take(&mut task.tables)) {
                dist.put_back(r, t);
            }
            for &r in &task.robots {
                taken[r] = false;
            }
        }
        stats.refinements_tried += tasks.len() as u64;
        fruitless += tasks.len() as u64;
        merge(instance, reach, dist, &mut table, &mut destroy, &mut scratch[0], tasks, options.objective, stats);
    }
    *solution = Solution::from_cells(table.paths);
}

fn makespan_and_sum(table: &Reservations) -> (usize, usize) {
    let arrivals = table.paths.iter().map(|p| p.len() - 1);
    let (soc, makespan) = cost_of(Objective::SumOfCosts, arrivals);
    (makespan, soc)
}

/// The round's groups, none sharing a robot (`taken` marks them).
#[allow(clippy::too_many_arguments)]
fn draw_round(
    instance: &Instance,
    reach: &ConflictReach,
    table: &Reservations,
    shortest: &[u32],
    destroy: &mut Destroy,
    dist: &mut DistTables,
    rng: &mut Rng,
    batch: usize,
    taken: &mut [bool],
) -> Vec<Task> {
    let plan = Plan { grid: &instance.grid, model: &instance.collision, reach, table, shortest };
    let mut tasks = Vec::with_capacity(batch);
    for _ in 0..batch {
        let kind = destroy.pick_kind(rng);
        let mut robots = destroy.draw(kind, &plan, dist, rng, GROUP, taken);
        if robots.is_empty() {
            continue;
        }
        rng.shuffle(&mut robots);
        for &r in &robots {
            taken[r] = true;
        }
        tasks.push(Task { kind, robots, tables: Vec::new(), result: None, old_cost: (0, 0), new_cost: (0, 0) });
    }
    tasks
}

/// Under the makespan objective, half of the rounds replan the robot that arrives last in
/// their first group (when no group holds it yet).
fn add_the_latest(table: &Reservations, tasks: &mut [Task], taken: &mut [bool], rng: &mut Rng) {
    let last = (0..table.paths.len()).max_by_key(|&r| (table.paths[r].len(), std::cmp::Reverse(r)));
    if let (Some(last), Some(first)) = (last, tasks.first_mut()) {
        if rng.below(2) == 0 && !taken[last] {
            taken[first.robots[0]] = false;
            taken[last] = true;
            first.robots[0] = last;
        }
    }
}

/// Applies the round's groups in their order, each when its new paths are still free.
#[allow(clippy::too_many_arguments)]
fn merge(
    instance: &Instance,
    reach: &ConflictReach,
    dist: &DistTables,
    table: &mut Reservations,
    destroy: &mut Destroy,
    scratch: &mut Scratch,
    tasks: Vec<Task>,
    objective: Objective,
    stats: &mut MapfStats,
) {
    let world = World { grid: &instance.grid, model: &instance.collision, reach, layout: dist.layout() };
    for task in tasks {
        let gain = match objective {
            Objective::SumOfCosts => task.old_cost.0.saturating_sub(task.new_cost.0),
            Objective::Makespan => task.old_cost.1.saturating_sub(task.new_cost.1),
        };
        let Some(paths) = task.result else {
            destroy.learn(task.kind, 0, task.robots.len());
            continue;
        };
        for &r in &task.robots {
            scratch.in_group[r] = true;
        }
        // Each path against the table and the group's paths before it, as it was planned:
        // a ring may pass through two of the group and a group accepted before in the round.
        let mut seen = Overlay::default();
        let mut free = true;
        for (&r, p) in task.robots.iter().zip(&paths) {
            let view = View { base: table, in_group: &scratch.in_group, overlay: &seen };
            free = scratch.sipp.path_free(&world, &view, p);
            if !free {
                break;
            }
            seen.insert(r, p.clone());
        }
        for &r in &task.robots {
            scratch.in_group[r] = false;
        }
        if !free {
            destroy.learn(task.kind, 0, task.robots.len());
            continue;
        }
        for (&r, p) in task.robots.iter().zip(paths) {
            table.remove(r);
            table.insert(r, p);
        }
        stats.refinements_accepted += 1;
        destroy.learn(task.kind, gain, task.robots.len());
    }
}
