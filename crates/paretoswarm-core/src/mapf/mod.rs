//! The MAPF planner: paths and timing planned together on the full grid graph (moves to
//! the 4- or 6-neighbours and waits), for fleets of thousands.
//!
//! [`solve`] runs, under the one [`Stop`] of its options (every phase polls it):
//! 1. distance tables to every goal, as far as every start ([`crate::search::dist_table`]);
//!    where robots block more than their own cell (the envelope of a drone: see
//!    [`reach`]) and a deadline is set, prioritized planning by safe-interval search
//!    ([`prioritized`]) comes next, with at most [`PRIORITIZED_SHARE`] of the time left;
//!    its plan goes on to step 4, and steps 2 and 3 run only when it found none (without
//!    spreading);
//! 2. preferred paths spread over the map ([`spread`], LaCAM3's space utilisation
//!    optimisation), at most [`SPREAD_SHARE`] of the time left, unless the caller gives
//!    its own guidance;
//! 3. LaCAM* ([`lacam`], with PIBT as its configuration generator, [`pibt`]) to its first
//!    plan, and on for as many iterations again (with a deadline: for as long again at
//!    most, 0.05 to 0.2 s; on a small instance it empties its open list: the plan is then
//!    optimal for its edge cost); without `refine`, until the deadline or an empty open
//!    list. With a deadline, when it has no plan after a quarter of the time left and
//!    about twice the makespan's bound in iterations, prioritized planning by
//!    safe-interval search ([`prioritized`]) is tried once in its place (PIBT stalls where
//!    robots pass only by detours, as drones under a large envelope do);
//! 4. with `refine`, large-neighbourhood search ([`refine`]: groups from [`neighbourhood`]
//!    replanned by safe-interval search, [`sipp`], against the table of stays of the
//!    others, [`reservations`], on both cores) until the deadline, an optimal plan, or
//!    `refine::patience` replans in a row that found nothing better.
//!
//! Where two robots' steps can conflict comes from the collision model once ([`reach`]);
//! every phase then asks the model about the robots found there, never the model's kind.
//!
//! Determinism: a seed fixes every draw, and the parallel phases are cut into batches that
//! do not depend on the threads, so without a deadline (and with `refine_rounds`) the same
//! seed gives the same plan on one thread or many. A deadline stops each phase where it
//! falls: the plan then depends on how far the search got.
//!
//! Known limits (measured in bench/bench_mapf.py, bench/bench_lacam3.py and
//! bench/bench_deadline.py): the strict model (no following) hampers PIBT: priority
//! inheritance moves a robot out of a cell the next one may not enter in the same step,
//! so beyond a few dozen robots on a 32 x 32 map the first plan is long or missing. Under
//! the envelope model PIBT stalls where robots pass only by detours, hence prioritized
//! planning first there. Generated Crazyflie rooms (bench/bench_rooms.py, seeds 5 to 8,
//! not looked at while tuning on 0 to 3; a machine loaded 3.3 to 3.7 by other work): 200
//! drones planned by prioritized planning in 0.2 to 0.3 s and refined to 1.000 to 1.001
//! of the lower bound within the 10 s of the command; 500 drones planned in 4.5 to 9.5 s
//! and refined to 1.022 to 1.035 within the command's 30 s (load 3.3 to 3.8).
//! Prioritized planning takes 4 to 8 CPU seconds for 500 drones (18 other rooms), most of
//! it in searches that meet their cap (robots that must detour or wait).
//! 10,000 robots on warehouse-20-40-10-2-2: planned in 56 s of a 60 s limit (load 7 on 2
//! cores, 1.3 GB), far from the lower bound (2.2x: the spread gets through one round, and
//! the search's first plan comes at 23 s); the phases' CPU seconds are in docs/mapf.md
//! ("Very large fleets"). Below about a third of a core the first plan of 4,000 robots
//! does not come within 10 s at all.

pub(crate) mod lacam;
pub(crate) mod neighbourhood;
pub(crate) mod pibt;
pub(crate) mod prioritized;
pub(crate) mod reach;
pub(crate) mod refine;
pub(crate) mod reservations;
pub(crate) mod rng;
pub(crate) mod sipp;
pub(crate) mod spread;

use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::error::{invalid, Error, Result};
use crate::instance::Instance;
use crate::search::dist_table::{DistTables, Layout, UNREACHABLE};
use crate::solution::{LowerBounds, Solution};
use crate::stop::Stop;
use crate::world::grid::CellIndex;

/// Share of the time left that spreading the preferred paths may take (LaCAM3 gives its
/// space utilisation optimisation half).
const SPREAD_SHARE: f64 = 0.3;
/// Share of the time left when the configuration search starts after which, without a
/// first plan, prioritized planning is tried instead ([`prioritized`]).
const FALLBACK_AFTER: f64 = 0.25;
/// ... and once LaCAM* has run this many iterations per step of the makespan's lower bound
/// (plus [`FALLBACK_SLACK`]): where PIBT does not stall it reaches the goal in about one
/// iteration per step (warehouse-20-40-10-2-2, 4,000 robots: the first plan at iteration
/// 474 for a bound of 473), so a search short of this is slow — a machine loaded by other
/// work — not stalled, and prioritized planning (far more work per robot) would only take
/// the rest of the time from it.
const FALLBACK_ITERATIONS_PER_STEP: u64 = 2;
const FALLBACK_SLACK: u64 = 100;

/// True when prioritized planning is due in place of the configuration search: past `at`
/// (seconds of the clock) and past the iterations above.
fn fallback_due(elapsed: f64, at: Option<f64>, iterations: u64, bound_makespan: usize) -> bool {
    let descended = iterations >= FALLBACK_ITERATIONS_PER_STEP * bound_makespan as u64 + FALLBACK_SLACK;
    at.is_some_and(|t| elapsed >= t) && descended
}
/// Share of the time left that prioritized planning may take where it goes first (robots
/// that block their neighbours' cells); the configuration search then has the rest.
const PRIORITIZED_SHARE: f64 = 0.9;

/// What the improvement phase minimises (both costs are always reported).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Objective {
    /// The time at which the last robot arrives (the seed's objective).
    Makespan,
    /// The sum over robots of their arrival times.
    #[default]
    SumOfCosts,
}

impl Objective {
    /// "makespan" or "soc" / "sum_of_costs".
    pub fn named(name: &str) -> Result<Objective> {
        match name {
            "makespan" => Ok(Objective::Makespan),
            "soc" | "sum_of_costs" => Ok(Objective::SumOfCosts),
            _ => invalid(format!("unknown objective {name:?} (expected makespan or soc)")),
        }
    }

    /// The cost this objective measures.
    pub fn of(self, solution: &Solution) -> usize {
        match self {
            Objective::Makespan => solution.costs.makespan,
            Objective::SumOfCosts => solution.costs.sum_of_costs,
        }
    }
}

/// A progress report, about every 0.1 s.
#[derive(Debug, Clone)]
pub struct MapfProgress {
    /// "search" before the first plan, "improve" after.
    pub phase: &'static str,
    pub elapsed_s: f64,
    pub nodes: u64,
    pub iterations: u64,
    /// Costs of the best plan so far.
    pub makespan: Option<usize>,
    pub sum_of_costs: Option<usize>,
}

/// Called with each progress report on the calling thread; returning true cancels the
/// options' stop: the search ends as at its deadline.
pub type ProgressFn = Arc<dyn Fn(&MapfProgress) -> bool + Send + Sync>;

/// Options of [`solve`].
#[derive(Clone)]
pub struct MapfOptions {
    /// The command's budget: at its deadline, or once it is cancelled, the search stops
    /// with the best plan so far. Without a deadline the search runs until LaCAM* has
    /// exhausted its open list (proving optimality) — only for small instances.
    pub stop: Stop,
    pub seed: u64,
    pub objective: Objective,
    /// Per robot a preferred path, start to goal (e.g. the seed's candidate paths under the
    /// reuse penalty): a robot on its path prefers the path's next cell.
    pub guidance: Option<Vec<Vec<CellIndex>>>,
    pub progress: Option<ProgressFn>,
    /// Improve the first plan by large-neighbourhood search.
    pub refine: bool,
    /// Rounds of large-neighbourhood search at most (`None`: until the deadline or an
    /// optimal plan); a fixed amount of work, for plans that depend only on the seed.
    pub refine_rounds: Option<u64>,
    /// Bytes the configuration search may hold; beyond, it stops with what it has.
    pub memory_limit: usize,
}

impl Default for MapfOptions {
    fn default() -> Self {
        MapfOptions {
            stop: Stop::never(),
            seed: 0,
            objective: Objective::default(),
            guidance: None,
            progress: None,
            refine: true,
            refine_rounds: None,
            memory_limit: 1 << 30,
        }
    }
}

/// How the search went.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MapfStats {
    /// Seconds from the start of [`solve`] to the first plan.
    pub first_solution_s: f64,
    pub elapsed_s: f64,
    pub iterations: u64,
    pub nodes: u64,
    /// Large-neighbourhood replans tried and accepted.
    pub refinements_tried: u64,
    pub refinements_accepted: u64,
    /// LaCAM* emptied its open list: the search space is exhausted.
    pub exhausted: bool,
    /// The makespan is proven minimal (LaCAM* exhausted under the makespan objective, or
    /// the makespan equals its lower bound).
    pub makespan_optimal: bool,
    /// The sum of costs equals its lower bound.
    pub sum_of_costs_optimal: bool,
    /// Bytes of the distance tables and of the configuration search at the end.
    pub table_bytes: usize,
    pub search_bytes: usize,
    /// Seconds each phase took: distance tables to the starts, spreading the preferred
    /// paths, the configuration search, prioritized planning (when it ran), refinement.
    pub phases: PhaseSeconds,
}

/// Seconds spent per phase of [`solve`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PhaseSeconds {
    pub tables: f64,
    pub spread: f64,
    pub search: f64,
    pub prioritized: f64,
    pub refine: f64,
}

/// The plan, its lower bounds and how it was found.
#[derive(Debug, Clone)]
pub struct MapfResult {
    pub solution: Solution,
    pub lower_bounds: LowerBounds,
    pub stats: MapfStats,
}

/// Watches the deadline, the cancel flag and the progress callback.
pub(crate) struct Clock<'o> {
    start: Instant,
    options: &'o MapfOptions,
    next_report: Instant,
    stopped: bool,
}

impl<'o> Clock<'o> {
    fn new(options: &'o MapfOptions) -> Clock<'o> {
        let start = Instant::now();
        Clock { start, options, next_report: start + Duration::from_millis(100), stopped: false }
    }

    fn elapsed(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    /// True when the search must stop; reports progress when it is time to.
    fn expired(&mut self, report: impl FnOnce(f64) -> MapfProgress) -> bool {
        if self.stopped {
            return true;
        }
        let now = Instant::now();
        if self.options.stop.expired() {
            self.stopped = true;
        } else if now >= self.next_report {
            self.next_report = now + Duration::from_millis(100);
            if let Some(progress) = &self.options.progress {
                if progress(&report(self.elapsed())) {
                    // Every part polling the stop ends too.
                    self.options.stop.cancel();
                    self.stopped = true;
                }
            }
        }
        self.stopped
    }
}

/// Plans every robot of `instance` from its start to its goal.
///
/// Errors: [`Error::NoSolution`] when no plan exists (a goal out of reach, or LaCAM*'s
/// search space exhausted), [`Error::LimitReached`] when the deadline, the cancel flag,
/// the progress callback or the memory limit stopped the search before a first plan.
pub fn solve(instance: &Instance, options: &MapfOptions) -> Result<MapfResult> {
    let mut clock = Clock::new(options);
    let n = instance.robots();
    if let Some(g) = &options.guidance {
        if g.len() != n {
            return invalid(format!("{} guidance paths for {n} robots", g.len()));
        }
    }
    let grid = &instance.grid;
    let layout = Layout::polled(grid, n, options.stop.clone())?;
    let mut dist = DistTables::with_layout(layout, &instance.goals);
    let mut lower_bounds = LowerBounds::default();
    // Every robot's table up to its start: the lower bounds, and most of what PIBT asks.
    let to_start = dist.get_all(grid, &instance.starts, &options.stop, || {
        clock.expired(|t| progress("tables", t, 0, 0, None));
    })?;
    for (r, &d) in to_start.iter().enumerate() {
        if d == UNREACHABLE {
            return Err(Error::NoSolution(format!(
                "robot {r} cannot reach its goal {:?} from {:?}",
                grid.cell(instance.goals[r]),
                grid.cell(instance.starts[r])
            )));
        }
        lower_bounds.sum_of_costs += d as usize;
        lower_bounds.makespan = lower_bounds.makespan.max(d as usize);
    }
    let mut phases = PhaseSeconds { tables: clock.elapsed(), ..PhaseSeconds::default() };
    let reach = reach::ConflictReach::new(&instance.collision, grid);
    let mut stats = MapfStats::default();
    let mut best: Option<Solution> = None;
    // Robots whose bodies block their neighbours' cells pass each other only by detours
    // and waits that PIBT's greedy steps do not take: safe-interval search goes first.
    let safe_intervals_first = reach.blocks_neighbours() && options.stop.deadline().is_some();
    if safe_intervals_first {
        let started = clock.elapsed();
        let order = prioritized::least_crowding_first(&mut dist, instance, &reach);
        let planned = prioritized::plan(instance, &mut dist, &reach, order, &options.stop.share(PRIORITIZED_SHARE));
        phases.prioritized = clock.elapsed() - started;
        if let Some(paths) = planned {
            stats.first_solution_s = clock.elapsed();
            best = Some(Solution::from_cells(paths));
        }
    }
    // The caller's preferred paths, else paths spread over the map (at most a share of
    // the time left; without them PIBT follows the distances alone).
    let guidance = match &options.guidance {
        Some(g) => Some(pibt::Guidance::new(g)),
        None if safe_intervals_first => None,
        None => {
            let paths = spread::spread(instance, &reach, &mut dist, options.seed, &options.stop.share(SPREAD_SHARE));
            Some(pibt::Guidance::new(&paths))
        }
    };
    phases.spread = clock.elapsed() - phases.tables - phases.prioritized;
    let generator =
        pibt::Pibt::new(grid, &instance.collision, &reach, guidance.as_ref(), &instance.goals, options.seed);
    let mut search =
        lacam::Search::new(instance, generator, &mut dist, options.objective, options.seed, options.memory_limit);
    let (search_started, prioritized_before) = (clock.elapsed(), phases.prioritized);
    // After its first plan LaCAM* goes on for as many iterations again (1,000 at least),
    // and with a deadline for as long again at most (0.05 to 0.2 s).
    let mut lacam_until: Option<(u64, f64)> = None;
    let mut fallback_at = options.stop.remaining().map(|left| clock.elapsed() + FALLBACK_AFTER * left.as_secs_f64());
    if safe_intervals_first {
        fallback_at = None;
    }
    loop {
        if best.is_some() && safe_intervals_first {
            break;
        }
        let step = search.step(&mut dist);
        if search.improved {
            search.improved = false;
            let (cells, _) = search.best().expect("an improved search has a plan");
            let candidate = Solution::from_cells(cells);
            if best.is_none() {
                stats.first_solution_s = clock.elapsed();
            }
            if best.as_ref().is_none_or(|b| options.objective.of(&candidate) < options.objective.of(b)) {
                best = Some(candidate);
            }
            if lacam_until.is_none() {
                let (first, at) = (stats.first_solution_s, search.iterations);
                lacam_until = Some(((2 * at).max(at + 1_000), first + first.clamp(0.05, 0.2)));
            }
        }
        match step {
            lacam::Step::Continue => {}
            lacam::Step::Exhausted => {
                stats.exhausted = true;
                break;
            }
            lacam::Step::OutOfMemory => break,
        }
        let (nodes, iterations) = (search.nodes() as u64, search.iterations);
        let costs = best.as_ref().map(|b| (b.costs.makespan, b.costs.sum_of_costs));
        let phase = if best.is_some() { "improve" } else { "search" };
        if clock.expired(|t| progress(phase, t, nodes, iterations, costs)) {
            break;
        }
        if best.is_none() && fallback_due(clock.elapsed(), fallback_at, search.iterations, lower_bounds.makespan) {
            fallback_at = None;
            let started = clock.elapsed();
            let order = prioritized::least_crowding_first(&mut dist, instance, &reach);
            let planned = prioritized::plan(instance, &mut dist, &reach, order, &options.stop);
            phases.prioritized += clock.elapsed() - started;
            if let Some(paths) = planned {
                stats.first_solution_s = clock.elapsed();
                best = Some(Solution::from_cells(paths));
                break;
            }
        }
        let timed = options.stop.deadline().is_some();
        if options.refine && lacam_until.is_some_and(|(i, t)| search.iterations >= i || (timed && clock.elapsed() >= t))
        {
            break;
        }
    }
    phases.search = clock.elapsed() - search_started - (phases.prioritized - prioritized_before);
    stats.iterations = search.iterations;
    stats.nodes = search.nodes() as u64;
    stats.search_bytes = search.bytes();
    search.release();
    stats.phases = phases;
    let Some(mut solution) = best else {
        return Err(if stats.exhausted {
            Error::NoSolution("no plan exists: the configuration search is exhausted".into())
        } else if clock.stopped {
            Error::LimitReached("stopped before a first plan was found".into())
        } else {
            Error::LimitReached(format!(
                "the configuration search reached its memory limit of {} bytes",
                options.memory_limit
            ))
        });
    };
    let proven = stats.exhausted && options.objective == Objective::Makespan;
    if options.refine && !proven {
        let started = clock.elapsed();
        refine::improve(instance, &mut dist, &reach, options, &lower_bounds, &mut solution, &mut stats, &mut clock);
        stats.phases.refine = clock.elapsed() - started;
    }
    stats.makespan_optimal = solution.costs.makespan == lower_bounds.makespan
        || (stats.exhausted && options.objective == Objective::Makespan);
    stats.sum_of_costs_optimal = solution.costs.sum_of_costs == lower_bounds.sum_of_costs;
    stats.elapsed_s = clock.elapsed();
    stats.table_bytes = dist.bytes();
    Ok(MapfResult { solution, lower_bounds, stats })
}

pub(crate) fn progress(
    phase: &'static str,
    elapsed_s: f64,
    nodes: u64,
    iterations: u64,
    costs: Option<(usize, usize)>,
) -> MapfProgress {
    MapfProgress { phase, elapsed_s, nodes, iterations, makespan: costs.map(|c| c.0), sum_of_costs: costs.map(|c| c.1) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prioritized_planning_waits_for_the_time_and_for_a_search_that_has_descended() {
        let bound = 400;
        let enough = FALLBACK_ITERATIONS_PER_STEP * bound as u64 + FALLBACK_SLACK;
        assert!(fallback_due(3.0, Some(2.5), enough, bound));
        assert!(!fallback_due(2.0, Some(2.5), enough, bound), "before its time");
        assert!(!fallback_due(3.0, Some(2.5), enough - 1, bound), "a slow search, not a stalled one");
        assert!(!fallback_due(3.0, None, 10 * enough, bound), "tried once already, or no deadline");
    }
}
