//! m candidate paths per robot (seed §3.5): choose one path per robot so that the
//! coordination's makespan is minimal, by branch and bound over the combinations.
//!
//! Combinations are visited best bound first ([`crate::coordination::combination_bounds`]: a best-first
//! search over partial choices, robots in order, each choice's bound sharpened by queues
//! with change-over times when it is first popped), evaluated in parallel batches, and a
//! phase ends when no remaining combination's bound is below the best makespan found, or
//! when the bound of all combinations at once (the queues every candidate passes) reaches
//! it.
//! Before the pair tables (a second for 16 drones under the envelope), every robot's first
//! candidate, its shortest path, is coordinated by the greedy solver: the quick plan, the
//! first answer within milliseconds, kept should the search stop before it finds better.
//! `exact` evaluates each combination with a cutoff at the best makespan so far, so a
//! combination that cannot beat it costs only the proof. `auto` runs a greedy phase first,
//! bounded in time once it has a plan, then an exact phase that tries to beat or prove it.
//! The lower bound reported is the least makespan any combination may still have: the
//! open heap's best bound, and for evaluated combinations their exact makespan, the
//! cutoff they were proven not to beat, or only their bound when a greedy solved them.

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use rayon::prelude::*;

use crate::collision::CollisionModel;
use crate::coordination::bottleneck::Bottlenecks;
use crate::coordination::combination_bounds::{pair_tables, ChoiceBounds, PairTables, TightScratch};
use crate::coordination::projection::Projections;
use crate::coordination::schedule::costs;
use crate::coordination::solvers::exact::{solve_exact_below, Bounded, Bounds};
use crate::coordination::solvers::left_greedy::solve_left_greedy;
use crate::coordination::solvers::pocket_greedy::solve_greedy;
use crate::coordination::solvers::prioritized::solve_prioritized;
use crate::coordination::solvers::{Coordination, SolveOptions};
use crate::error::{invalid, Error, Result};
use crate::search::astar::Path;
use crate::stop::{Stop, StopReason};

/// Which coordination solver evaluates the combinations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SolverKind {
    /// A* over the coordination space: minimal makespan, proven over all combinations
    /// (an `lg2` phase first gives the cutoff and a plan should the time run out; the plan
    /// it finds is kept when `exact` proves nothing beats it).
    Exact,
    /// Left greedy guided by the critical events of a monotone reference: monotone,
    /// Pareto-optimal in two dimensions, not always of minimal makespan.
    Lg,
    /// Greedy with backtracking out of pockets: fast, monotone, not always minimal.
    Lg2,
    /// Prioritized velocity tuning: one robot at a time, for hundreds of robots.
    Pp,
    /// An `lg2` phase (with `pp` where `lg2` fails), then an `exact` phase within `auto_budget` units of work per
    /// combination (and five times that in all); `exact` without the budgets when neither
    /// found a plan.
    #[default]
    Auto,
}

/// A snapshot of a running combination search, for progress displays.
#[derive(Debug, Clone, PartialEq)]
pub struct Progress {
    /// "lg2", "lg", "exact" or "exact (budget)".
    pub phase: &'static str,
    pub evaluated: u64,
    /// Makespan of the best plan so far.
    pub best: Option<usize>,
    pub elapsed_s: f64,
}

/// Called with a [`Progress`] when the first plan is found and about every 0.1 s; returning
/// true cancels the search's stop (the search then ends as at its deadline, with its best
/// plan).
#[derive(Clone)]
pub struct ProgressSink(pub Arc<dyn Fn(&Progress) -> bool + Send + Sync>);

impl std::fmt::Debug for ProgressSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("ProgressSink")
    }
}

/// Options of [`plan_combinations`].
#[derive(Debug, Clone)]
pub struct PlanOptions {
    pub solver: SolverKind,
    /// The solvers' work budget and rules, and the stop of the whole search (pair tables,
    /// bounds, every phase).
    pub solve: SolveOptions,
    /// Work the exact phase of `auto` allows per combination (five times as much over all
    /// its combinations), and a tenth of it the greedy steps of a greedy phase.
    pub auto_budget: u64,
    /// A greedy phase ends after this many evaluated combinations without a better plan.
    pub greedy_patience: u64,
    /// Robot names, for error messages.
    pub names: Vec<String>,
    pub progress: Option<ProgressSink>,
    /// `auto`: the largest share of the time left after the greedy phase that its proof
    /// attempt may take.
    pub proof_share: f64,
    /// When two robots collide.
    pub collision: CollisionModel,
}

impl Default for PlanOptions {
    fn default() -> Self {
        PlanOptions {
            solver: SolverKind::Auto,
            solve: SolveOptions::default(),
            auto_budget: 1_000_000,
            greedy_patience: 256,
            names: Vec::new(),
            progress: None,
            proof_share: 0.1,
            collision: CollisionModel::Cell,
        }
    }
}

/// What the combination search did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CombinationStats {
    /// Π_r (candidates of r).
    pub total: f64,
    /// Combinations whose coordination was searched (over all phases).
    pub evaluated: u64,
    /// Combinations never searched: bound too high, or a pair that cannot be coordinated.
    pub pruned: f64,
    /// Pairs of candidate paths whose two-robot table was computed.
    pub pair_searches: u64,
    /// Lower bound of the best combination's makespan over all combinations.
    pub lower_bound: usize,
    /// True when the makespan is proven minimal over all combinations.
    pub proven_optimal: bool,
    /// Solvers that produced the evaluated coordinations ("exact", "lg2", ...).
    pub solvers_used: Vec<&'static str>,
    /// Seconds from the start to the first plan found.
    pub first_plan_s: f64,
}

/// The chosen path of every robot, its coordination and the search statistics.
#[derive(Debug, Clone)]
pub struct CombinationResult {
    pub choice: Vec<usize>,
    pub coordination: Coordination,
    pub stats: CombinationStats,
}

#[derive(Debug, Clone, PartialEq, Eq)]
struct Partial {
    /// Heap order, lowest first: (bound, robots left) for a best-first phase, (robots
    /// left, bound) for a depth-first one.
    key: (usize, usize),
    bound: usize,
    choice: Vec<u8>,
    /// The bound is [`ChoiceBounds::tighten`]ed already.
    tight: bool,
    /// The parent's bound was: tightening needs to look only at the last robot.
    parent_tight: bool,
}

impl Partial {
    fn new(bound: usize, choice: Vec<u8>, robots: usize, depth_first: bool) -> Partial {
        let left = robots - choice.len();
        let key = if depth_first { (left, bound) } else { (bound, left) };
        Partial { key, bound, choice, tight: false, parent_tight: false }
    }

    /// This choice keyed for the order asked.
    fn rekeyed(self, robots: usize, depth_first: bool) -> Partial {
        let (tight, parent_tight) = (self.tight, self.parent_tight);
        Partial { tight, parent_tight, ..Partial::new(self.bound, self.choice, robots, depth_first) }
    }
}

impl Ord for Partial {
    /// Max-heap: lowest key first, then lexicographic choice.
    fn cmp(&self, o: &Self) -> Ordering {
        o.key.cmp(&self.key).then(o.choice.cmp(&self.choice))
    }
}
impl PartialOrd for Partial {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// One pass of the branch and bound with one solver.
#[derive(Debug, Clone)]
struct Phase {
    solver: PhaseSolver,
    /// Work allowed per combination (see [`SolveOptions::max_work`]).
    budget: u64,
    /// End after this many evaluations without a better plan.
    patience: Option<u64>,
    /// End after this much work over all combinations (once a plan is known).
    total_budget: Option<u64>,
    /// The phase's share of the search's stop: the solvers of the phase stop at it, and the
    /// phase ends at it once a plan is known.
    stop: Stop,
    /// `auto`'s greedy phase: once a plan is known, its stop becomes
    /// [`Search::improve_stop`].
    improve: bool,
}

/// `auto`'s proof attempt gets this many times the time to the first plan...
const PROOF_FACTOR: u32 = 20;
/// ... and at least this long, at most that (see [`Search::proof_stop`]).
const PROOF_FLOOR: Duration = Duration::from_millis(100);
const PROOF_CEILING: Duration = Duration::from_millis(500);

/// `auto`'s greedy phase, when it starts with a plan, gets this many times the time to it...
const IMPROVE_FACTOR: u32 = 20;
/// ... and at least this long, at most that (see [`Search::improve_stop`]).
const IMPROVE_FLOOR: Duration = Duration::from_millis(300);
const IMPROVE_CEILING: Duration = Duration::from_millis(600);

/// Combinations the quick plan tries (each a few milliseconds, failures fewer): the first
/// candidates, then pseudo-random ones (a fixed mix of robot and try, the same on every
/// run), for the fleets whose shortest paths deadlock (two drones on one path in opposite
/// directions, as in the seed's benchmark).
const QUICK_TRIES: usize = 16;

/// A greedy phase goes depth first until it has a plan (the fastest way to one), then
/// best bound first, for fleets up to this size; larger ones stay depth first, whose open
/// list stays short (a best-first list of partial choices can grow by m per choice).
const BEST_FIRST_MAX_ROBOTS: usize = 32;

/// Work `lg2` may take per cell of a combination's paths in a `Greedy` phase, before `pp`
/// takes over. Advancing without backtracking takes at most one step per cell (Σ len_r
/// steps, fewer when robots move together); measured on drones swapping through oval20's
/// hole under the envelope, the greedy solves a combination in about its makespan in steps
/// or backtracks through its pockets until any budget is spent (a second at 100,000 steps),
/// and the rare late successes are long plans.
const GREEDY_WORK_PER_CELL: u64 = 4;

/// Combinations evaluated together, in parallel: a constant, so that the plan does not
/// depend on the machine's core count.
const BATCH: usize = 16;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PhaseSolver {
    Exact,
    Lg,
    Lg2,
    Pp,
    /// `lg2`, and `pp` where it fails.
    Greedy,
}

/// What evaluating one combination established.
enum Outcome {
    /// A coordination, and whether its makespan is minimal for these paths.
    Solved(Coordination, bool),
    /// `exact` proved that no coordination beats the cutoff.
    NoBetter,
    /// The solver gave up or found that these paths cannot be coordinated.
    Failed(Error),
}

struct Best {
    makespan: usize,
    soc: usize,
    choice: Vec<u8>,
    coordination: Coordination,
}

/// The search over combinations, shared by its phases.
struct Search<'a> {
    candidates: &'a [Vec<Path>],
    tables: &'a PairTables,
    bounds: ChoiceBounds<'a>,
    /// Bound of every combination: the longest shortest path, raised by
    /// [`ChoiceBounds::unavoidable_queues`] once there is a plan to prove (`proves`).
    root_bound: usize,
    proves: bool,
    root_raised: bool,
    options: &'a PlanOptions,
    /// When the search began (for progress reports and the time to the first plan).
    started: Instant,
    best: Option<Best>,
    stats: CombinationStats,
    first_error: Option<Error>,
    last_report: Mutex<Instant>,
}

/// The best combination of candidate paths (one list per robot, each non-empty).
pub fn plan_combinations(candidates: &[Vec<Path>], options: &PlanOptions) -> Result<CombinationResult> {
    if candidates.is_empty() || candidates.iter().any(|c| c.is_empty() || c.len() > 255) {
        return invalid("every robot needs between 1 and 255 candidate paths");
    }
    if let Some(r) = candidates.iter().position(|c| c.iter().any(|p| p.is_empty())) {
        return invalid(format!("robot {}: an empty candidate path", robot_name(&options.names, r)));
    }
    let started = Instant::now();
    let stop = &options.solve.stop;
    let greedy = |solver| Phase {
        solver,
        budget: options.solve.max_work.min(options.auto_budget / 10),
        patience: Some(options.greedy_patience),
        total_budget: None,
        stop: stop.clone(),
        improve: false,
    };
    let first_phase = greedy(match options.solver {
        SolverKind::Lg => PhaseSolver::Lg,
        SolverKind::Lg2 => PhaseSolver::Lg2,
        SolverKind::Pp => PhaseSolver::Pp,
        SolverKind::Exact | SolverKind::Auto => PhaseSolver::Greedy,
    });
    let quick = quick_plan(candidates, &first_phase, options).map(|(choice, c)| (choice, c, started.elapsed()));
    if let Some((_, c, at)) = &quick {
        report_first(options, &first_phase, c.makespan(), *at);
    }
    let tables = match pair_tables(candidates, &options.collision, stop) {
        Ok(tables) => tables,
        // Stopped (the deadline, a cancel): the quick plan is the best so far.
        Err(e) => return quick.map(|(choice, c, at)| quick_result(candidates, choice, c, at)).ok_or(e),
    };
    if quick.is_none() {
        if let Some(e) = hopeless_pair(candidates, &tables, &options.names) {
            return Err(e);
        }
    }
    let bounds = ChoiceBounds::new(candidates, &tables, &options.collision);
    let mut search = Search {
        candidates,
        tables: &tables,
        root_bound: bounds.rest[0],
        proves: matches!(options.solver, SolverKind::Exact | SolverKind::Auto),
        root_raised: false,
        bounds,
        options,
        started,
        best: None,
        stats: CombinationStats {
            total: candidates.iter().map(|c| c.len() as f64).product(),
            pair_searches: tables.len() as u64,
            ..CombinationStats::default()
        },
        first_error: None,
        last_report: Mutex::new(started),
    };
    if let Some((choice, c, at)) = quick {
        search.stats.evaluated += 1;
        search.offer(choice, c);
        search.stats.first_plan_s = at.as_secs_f64();
    }
    let exact = || Phase {
        solver: PhaseSolver::Exact,
        budget: options.solve.max_work,
        patience: None,
        total_budget: None,
        stop: stop.clone(),
        improve: false,
    };
    let floor = match options.solver {
        SolverKind::Exact => {
            // A greedy plan first: its makespan is the cutoff, so the exact phase only
            // searches for better plans, and the time limit still leaves a plan.
            let floor = search.run(greedy(PhaseSolver::Greedy));
            if search.best.as_ref().is_some_and(|b| floor >= b.makespan) || search.out_of_time() {
                floor
            } else {
                search.run(exact())
            }
        }
        SolverKind::Lg => search.run(greedy(PhaseSolver::Lg)),
        SolverKind::Lg2 => search.run(greedy(PhaseSolver::Lg2)),
        SolverKind::Pp => search.run(greedy(PhaseSolver::Pp)),
        SolverKind::Auto => {
            let floor = search.run(Phase { improve: true, ..greedy(PhaseSolver::Greedy) });
            let proven = search.best.as_ref().is_some_and(|b| floor >= b.makespan);
            if proven || search.out_of_time() {
                floor
            } else {
                let bounded = Phase {
                    budget: options.auto_budget,
                    total_budget: Some(5 * options.auto_budget),
                    stop: search.proof_stop(),
                    ..exact()
                };
                let floor = search.run(bounded);
                if search.best.is_none() && !search.out_of_time() {
                    search.run(exact())
                } else {
                    floor
                }
            }
        }
    };
    search.finish(floor)
}

/// Frees `value` on a thread of its own, so that the search returns without waiting for it:
/// after seconds of best-first search the heap of partial choices holds millions of them,
/// each with its own vector, and freeing them took 0.4 to 0.85 s past the deadline (20
/// robots of random-32-32-20 with 4 candidate paths each, `lg2` or `pp`, 6 and 10 s
/// limits). Where no thread can be started, it is freed here.
fn free_in_background<T: Send + 'static>(value: T) {
    let _ = std::thread::Builder::new().name("free".into()).spawn(move || drop(value));
}

impl Search<'_> {
    /// The search's stop says stop (its deadline, or a cancel: the caller's or the
    /// progress sink's).
    fn out_of_time(&self) -> bool {
        self.options.solve.stop.expired()
    }

    /// When `auto`'s proof attempt ends, once a greedy plan is known: a proof that has not
    /// come within `proof_share` of the time left, nor within `PROOF_FACTOR` times the time
    /// the first plan took (between `PROOF_FLOOR` and `PROOF_CEILING`), is not converging
    /// and stops, the plan then reporting its bound as not proven. Proofs that close do so
    /// far sooner on the seed's rooms (README, "auto, measured").
    fn proof_stop(&self) -> Stop {
        let first = Duration::from_secs_f64(self.stats.first_plan_s.max(0.0));
        let budget = (first * PROOF_FACTOR).clamp(PROOF_FLOOR, PROOF_CEILING);
        self.options.solve.stop.share(self.options.proof_share).until(Instant::now() + budget)
    }

    /// When `auto`'s greedy phase ends once it has a plan: `IMPROVE_FACTOR` times the time
    /// that plan took (between `IMPROVE_FLOOR` and `IMPROVE_CEILING`) from now, and at most
    /// `proof_share` of the time left. Its patience (evaluations without a better plan) is
    /// work and the same on every machine, but each evaluation of a large fleet's
    /// combination costs tens of milliseconds and best-first choices can multiply where the
    /// bounds are flat (16 drones swapping through oval20's hole): the time is what a user
    /// waits for.
    fn improve_stop(&self) -> Stop {
        let first = Duration::from_secs_f64(self.stats.first_plan_s.max(0.0));
        let budget = (first * IMPROVE_FACTOR).clamp(IMPROVE_FLOOR, IMPROVE_CEILING);
        self.options.solve.stop.share(self.options.proof_share).until(Instant::now() + budget)
    }

    /// Tell the progress sink, at most every 0.1 s unless `now`.
    fn report(&self, phase: &Phase, now: bool) {
        let Some(sink) = &self.options.progress else { return };
        let Ok(mut last) = self.last_report.lock() else { return };
        if !now && last.elapsed().as_secs_f64() < 0.1 {
            return;
        }
        *last = Instant::now();
        let progress = Progress {
            phase: phase_name(phase),
            evaluated: self.stats.evaluated,
            best: self.best.as_ref().map(|b| b.makespan),
            elapsed_s: self.started.elapsed().as_secs_f64(),
        };
        if (sink.0)(&progress) {
            self.options.solve.stop.cancel();
        }
    }

    /// Run one phase; returns the least makespan any combination may still have.
    fn run(&mut self, mut phase: Phase) -> usize {
        let options = self.options;
        let stop = &options.solve.stop;
        let n = self.candidates.len();
        let mut depth_first = phase.solver != PhaseSolver::Exact;
        let mut heap = BinaryHeap::from([Partial::new(self.bounds.rest[0], Vec::new(), n, depth_first)]);
        let mut floor = usize::MAX;
        let mut since_better = 0u64;
        let mut spent = 0u64;
        loop {
            if self.best.as_ref().is_some_and(|b| self.root_bound >= b.makespan) {
                break; // proven: no combination is below the bound of them all
            }
            if phase.improve && self.best.is_some() {
                phase.stop = self.improve_stop();
                phase.improve = false;
            }
            let cutoff = self.best.as_ref().map(|b| b.makespan);
            // With a plan in hand the phase's own stop ends the choosing too: where the bounds
            // are flat, best-first choosing alone can take longer than the phase may.
            let choosing = if self.best.is_some() { &phase.stop } else { stop };
            let (batch, popped) = next_batch(&mut heap, &self.bounds, cutoff, depth_first, choosing, &mut floor);
            spent += popped;
            if batch.is_empty() || (self.best.is_some() && phase.stop.expired()) {
                heap.extend(batch);
                break;
            }
            let first_plan = self.best.is_none();
            let outcomes = self.evaluate_batch(&batch, &phase, cutoff);
            let mut phase_stopped = false;
            for (p, (expanded, outcome)) in batch.into_iter().zip(outcomes) {
                self.stats.evaluated += 1;
                spent += expanded;
                since_better += 1;
                match outcome {
                    Outcome::Solved(c, exact) => {
                        let greedy_bound = (!exact).then(|| self.settled(&p, c.makespan()));
                        let makespan = self.offer(p.choice, c);
                        if makespan.1 {
                            since_better = 0;
                        }
                        floor = floor.min(greedy_bound.unwrap_or(makespan.0));
                    }
                    Outcome::NoBetter => floor = floor.min(cutoff.unwrap_or(usize::MAX)),
                    Outcome::Failed(e @ Error::LimitReached(_)) => {
                        floor = floor.min(p.bound);
                        if phase.stop.expired() {
                            if self.out_of_time() {
                                self.first_error.get_or_insert(e);
                            }
                            phase_stopped = true;
                        }
                    }
                    Outcome::Failed(e) => {
                        self.first_error.get_or_insert(e);
                    }
                }
            }
            // The first plan is news at once (a display shows it; a caller may stop there).
            self.report(&phase, first_plan && self.best.is_some());
            if self.best.is_some() && depth_first && n <= BEST_FIRST_MAX_ROBOTS {
                // A plan to beat: the combinations of least bound are the likeliest to.
                depth_first = false;
                heap = heap.drain().map(|p| p.rekeyed(n, depth_first)).collect();
            }
            let cheap_proof = !depth_first
                && self
                    .best
                    .as_ref()
                    .is_some_and(|b| floor >= b.makespan && heap.peek().is_none_or(|p| p.bound >= b.makespan));
            if self.best.is_some() && !self.root_raised && self.proves && !cheap_proof {
                // A plan to prove: the bound of all combinations is worth its cost now. It
                // stays out of the choices' own bounds, which keep ordering the search.
                self.root_raised = true;
                self.root_bound = self.root_bound.max(self.bounds.unavoidable_queues(stop));
            }
            let patience_over = phase.patience.is_some_and(|p| self.best.is_some() && since_better >= p);
            let budget_over = phase.total_budget.is_some_and(|b| self.best.is_some() && spent >= b);
            if phase_stopped || patience_over || budget_over {
                break;
            }
        }
        let left = heap.iter().map(|t| t.bound).min().unwrap_or(usize::MAX);
        free_in_background(heap);
        floor.min(left).max(self.root_bound)
    }

    /// The bound a greedy plan of makespan `makespan` leaves for its combination `p`: no
    /// proof of its own, so its bound, tightened (up to the best makespan) if it was not yet.
    fn settled(&self, p: &Partial, makespan: usize) -> usize {
        let cap = self.best.as_ref().map_or(makespan, |b| b.makespan.min(makespan));
        let choice = &p.choice;
        let scratch = &mut TightScratch::default();
        match (p.tight, p.parent_tight) {
            (true, _) => p.bound,
            (false, true) => self.bounds.tighten(choice, p.bound, cap, scratch),
            (false, false) => self.bounds.tighten_all(choice, p.bound, cap, scratch),
        }
    }

    /// Evaluate `batch` in parallel. With a progress sink, the calling thread reports
    /// while a helper thread waits for the pool.
    fn evaluate_batch(&self, batch: &[Partial], phase: &Phase, cutoff: Option<usize>) -> Vec<(u64, Outcome)> {
        let all = || batch.par_iter().map(|p| self.evaluate(&p.choice, phase, cutoff)).collect::<Vec<_>>();
        if self.options.progress.is_none() {
            return all();
        }
        let caller = std::thread::current();
        std::thread::scope(|scope| {
            let worker = scope.spawn(|| {
                let outcomes = all();
                caller.unpark();
                outcomes
            });
            while !worker.is_finished() {
                std::thread::park_timeout(Duration::from_millis(100));
                self.report(phase, false);
            }
            worker.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic))
        })
    }

    /// Keep `c` when it beats the best plan; returns its makespan and whether it did.
    fn offer(&mut self, choice: Vec<u8>, c: Coordination) -> (usize, bool) {
        let lens: Vec<u32> =
            choice.iter().enumerate().map(|(r, &k)| self.candidates[r][k as usize].len() as u32).collect();
        let k = costs(&c, &lens);
        if !self.stats.solvers_used.contains(&c.stats.solver) {
            self.stats.solvers_used.push(c.stats.solver);
        }
        let better = self.best.as_ref().is_none_or(|b| (k.makespan, k.sum_of_costs) < (b.makespan, b.soc));
        if better {
            if self.best.is_none() {
                self.stats.first_plan_s = self.started.elapsed().as_secs_f64();
            }
            self.best = Some(Best { makespan: k.makespan, soc: k.sum_of_costs, choice, coordination: c });
        }
        (k.makespan, better)
    }

    /// Coordinate one combination; also returns the work it took.
    fn evaluate(&self, choice: &[u8], phase: &Phase, cutoff: Option<usize>) -> (u64, Outcome) {
        let paths: Vec<Path> =
            choice.iter().enumerate().map(|(r, &c)| self.candidates[r][c as usize].clone()).collect();
        let proj = Projections::build(&paths, &self.options.collision);
        let solve = SolveOptions { max_work: phase.budget, stop: phase.stop.clone(), ..self.options.solve.clone() };
        let result = if phase.solver == PhaseSolver::Exact {
            let tables = self.tables;
            let bounds = Bounds {
                pairs: proj
                    .pairs
                    .iter()
                    .map(|&((a, b), _)| tables[&(a, choice[a] as usize, b, choice[b] as usize)].distance.clone())
                    .collect(),
                cells: Bottlenecks::new(&paths),
            };
            solve_exact_below(&proj, &bounds, &solve, cutoff.map(|c| c as u32))
        } else {
            solve_greedily(phase.solver, &proj, &solve, self.options.solve.max_work).map(Bounded::Found)
        };
        match result {
            Ok(Bounded::Found(c)) => {
                let exact = c.stats.solver.starts_with("exact");
                (c.stats.expanded + c.stats.generated, Outcome::Solved(c, exact))
            }
            Ok(Bounded::NotBelow { work }) => (work, Outcome::NoBetter),
            Err(e @ Error::LimitReached(_)) => (phase.budget, Outcome::Failed(e)),
            Err(e) => (0, Outcome::Failed(e)),
        }
    }

    fn finish(self, floor: usize) -> Result<CombinationResult> {
        let out_of_time = self.out_of_time();
        let mut stats = self.stats;
        match self.best {
            Some(best) => {
                stats.proven_optimal = floor >= best.makespan;
                stats.lower_bound = floor.min(best.makespan);
                stats.pruned = (stats.total - stats.evaluated as f64).max(0.0);
                let choice = best.choice.into_iter().map(usize::from).collect();
                Ok(CombinationResult { choice, coordination: best.coordination, stats })
            }
            None if out_of_time || matches!(self.first_error, Some(Error::LimitReached(_))) => {
                let why = match self.options.solve.stop.reason() {
                    Some(StopReason::Cancelled) => "stopped before a plan was found",
                    Some(StopReason::Deadline) => "no plan found within the time limit",
                    None => "no plan found within the work budget",
                };
                let last = self.first_error.map(|e| format!(" (last: {e})")).unwrap_or_default();
                Err(Error::LimitReached(format!("{why}{last}")))
            }
            None => Err(self
                .first_error
                .unwrap_or_else(|| explain_infeasible(self.candidates, self.tables, &self.options.names))),
        }
    }
}

/// Up to [`BATCH`] full combinations, each with a bound below `cutoff`, expanding partial
/// choices on the way: best bound first, or (`depth_first`, for a greedy phase that wants
/// a plan soon among hundreds of robots) the most robots chosen first. Partial choices
/// at or above the cutoff stay in the heap: they are the proof's open floor. A choice is
/// tightened when it is first popped (lazily: most never are) and goes back into the heap
/// when that raised its bound; a greedy phase tightens only once it has a plan to beat,
/// and drops the choices that cannot beat it, lowering `dropped` to their least bound.
/// Also returns the partial choices popped (work), and stops early when `stop` says so.
fn next_batch(
    heap: &mut BinaryHeap<Partial>,
    bounds: &ChoiceBounds,
    cutoff: Option<usize>,
    depth_first: bool,
    stop: &Stop,
    dropped: &mut usize,
) -> (Vec<Partial>, u64) {
    let n = bounds.candidates.len();
    let mut batch = Vec::new();
    let mut scratch = BinaryHeap::new();
    let mut tight = TightScratch::default();
    let mut popped = 0u64;
    while batch.len() < BATCH {
        let Some(mut top) = heap.pop() else { break };
        if cutoff.is_some_and(|c| top.bound >= c) {
            if depth_first {
                *dropped = (*dropped).min(top.bound); // cannot beat the best plan
                continue;
            }
            heap.push(top);
            break;
        }
        popped += 1;
        // Every pop: tightening can make one cost a millisecond, and the clock is cheap.
        if stop.expired() {
            heap.push(top);
            break;
        }
        if !top.tight && top.choice.len() >= 3 && (!depth_first || cutoff.is_some()) {
            let cap = cutoff.unwrap_or(usize::MAX);
            let bound = if top.parent_tight {
                bounds.tighten(&top.choice, top.bound, cap, &mut tight)
            } else {
                bounds.tighten_all(&top.choice, top.bound, cap, &mut tight)
            };
            let raised = bound > top.bound;
            top = Partial { tight: true, ..Partial::new(bound, top.choice, n, depth_first) };
            if raised {
                heap.push(top);
                continue;
            }
        }
        if top.choice.len() == n {
            batch.push(top);
            continue;
        }
        let r = top.choice.len();
        for c in 0..bounds.candidates[r].len() {
            if let Some(bound) = bounds.extend(&top.choice, top.bound, c, &mut scratch) {
                let mut choice = top.choice.clone();
                choice.push(c as u8);
                let parent_tight = top.tight || top.choice.len() < 3;
                heap.push(Partial { parent_tight, ..Partial::new(bound, choice, n, depth_first) });
            }
        }
    }
    (batch, popped)
}

/// The quick plan as the search's result, when the search stopped before its pair tables:
/// its bound only the longest shortest path.
fn quick_result(
    candidates: &[Vec<Path>],
    choice: Vec<u8>,
    coordination: Coordination,
    at: Duration,
) -> CombinationResult {
    let longest = candidates.iter().map(|c| c.iter().map(|p| p.len() - 1).min().unwrap_or(0)).max().unwrap_or(0);
    let total: f64 = candidates.iter().map(|c| c.len() as f64).product();
    let makespan = coordination.makespan();
    let stats = CombinationStats {
        total,
        evaluated: 1,
        pruned: total - 1.0,
        lower_bound: longest.min(makespan),
        proven_optimal: longest >= makespan,
        solvers_used: vec![coordination.stats.solver],
        first_plan_s: at.as_secs_f64(),
        ..CombinationStats::default()
    };
    let choice = choice.into_iter().map(usize::from).collect();
    CombinationResult { choice, coordination, stats }
}

/// Tell the progress sink of the first plan, found `at` after the start.
fn report_first(options: &PlanOptions, phase: &Phase, makespan: usize, at: Duration) {
    let Some(sink) = &options.progress else { return };
    let progress =
        Progress { phase: phase_name(phase), evaluated: 1, best: Some(makespan), elapsed_s: at.as_secs_f64() };
    if (sink.0)(&progress) {
        options.solve.stop.cancel();
    }
}

/// The phase's name in progress reports.
fn phase_name(phase: &Phase) -> &'static str {
    match phase.solver {
        PhaseSolver::Lg => "lg",
        PhaseSolver::Lg2 => "lg2",
        PhaseSolver::Pp => "pp",
        PhaseSolver::Greedy => "lg2/pp",
        PhaseSolver::Exact if phase.total_budget.is_some() => "exact (budget)",
        PhaseSolver::Exact => "exact",
    }
}

/// Coordinate `proj` with a greedy phase's `solver` under `solve`; `pp`, one robot at a
/// time, whose work grows with the fleet and not exponentially, gets `unbudgeted` work (the
/// stop still holds). `Greedy` gives `lg2` at most [`GREEDY_WORK_PER_CELL`] per cell of
/// the paths before it turns to `pp`. (The exact phase does not come here; it would be
/// served as `Greedy`.)
fn solve_greedily(
    solver: PhaseSolver,
    proj: &Projections,
    solve: &SolveOptions,
    unbudgeted: u64,
) -> Result<Coordination> {
    let pp = SolveOptions { max_work: unbudgeted, ..solve.clone() };
    match solver {
        PhaseSolver::Lg2 => solve_greedy(proj, solve),
        PhaseSolver::Lg => solve_left_greedy(proj, solve),
        PhaseSolver::Pp => solve_prioritized(proj, &pp),
        PhaseSolver::Greedy | PhaseSolver::Exact => {
            let cells: u64 = proj.lens.iter().map(|&l| u64::from(l)).sum();
            let lg2 = SolveOptions { max_work: solve.max_work.min(GREEDY_WORK_PER_CELL * cells), ..solve.clone() };
            solve_greedy(proj, &lg2).or_else(|_| solve_prioritized(proj, &pp))
        }
    }
}

/// A plan by the greedy of `phase`, made before the pair tables: the first plan within
/// milliseconds, where the tables of a large fleet take a second (the 1,920 meeting pairs
/// of 16 drones' candidates swapping through oval20's hole under the envelope). It tries
/// every robot's first candidate (its shortest path), then up to [`QUICK_TRIES`] in all of
/// [`quick_choice`]; the first that the greedy coordinates, or `None`.
fn quick_plan(candidates: &[Vec<Path>], phase: &Phase, options: &PlanOptions) -> Option<(Vec<u8>, Coordination)> {
    let solve = SolveOptions { max_work: phase.budget, stop: phase.stop.clone(), ..options.solve.clone() };
    let mut tried: Vec<Vec<u8>> = Vec::new();
    for k in 0..QUICK_TRIES {
        let choice = quick_choice(candidates, k);
        if tried.contains(&choice) {
            continue;
        }
        let paths: Vec<Path> = choice.iter().enumerate().map(|(r, &c)| candidates[r][c as usize].clone()).collect();
        let proj = Projections::build(&paths, &options.collision);
        if let Ok(c) = solve_greedily(phase.solver, &proj, &solve, options.solve.max_work) {
            return Some((choice, c));
        }
        if solve.stop.expired() {
            return None;
        }
        tried.push(choice);
    }
    None
}

/// The `k`-th combination the quick plan tries: the first candidates for k = 0, else for
/// each robot a candidate picked by a fixed mix of (robot, k) (SplitMix64's finaliser).
fn quick_choice(candidates: &[Vec<Path>], k: usize) -> Vec<u8> {
    let mix = |r: usize| {
        let mut z = ((r as u64) << 32 | k as u64).wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    };
    let pick = |(r, c): (usize, &Vec<Path>)| if k == 0 { 0 } else { (mix(r) % c.len() as u64) as u8 };
    candidates.iter().enumerate().map(pick).collect()
}

fn robot_name(names: &[String], r: usize) -> String {
    names.get(r).cloned().unwrap_or_else(|| format!("#{r}"))
}

/// Why no combination can be coordinated: a pair of robots that fails on every pair of
/// their candidates ([`hopeless_pair`]), or no more than that.
fn explain_infeasible(candidates: &[Vec<Path>], tables: &PairTables, names: &[String]) -> Error {
    hopeless_pair(candidates, tables, names)
        .unwrap_or_else(|| Error::NoSolution("no combination of candidate paths can be coordinated".into()))
}

/// A pair of robots that fails on every pair of their candidates, as an error with the facts
/// that hold for all of those candidates; `None` when there is none. Found before the
/// search, it saves it: the branch and bound would learn it only at the later robot's
/// depth, after m^depth partial choices (two of the seed's 16 benchmark drones start too
/// close for the envelope, and the search ran out its time limit).
fn hopeless_pair(candidates: &[Vec<Path>], tables: &PairTables, names: &[String]) -> Option<Error> {
    let n = candidates.len();
    for a in 0..n {
        for b in a + 1..n {
            let all_fail = (0..candidates[a].len()).all(|ca| {
                (0..candidates[b].len())
                    .all(|cb| tables.get(&(a, ca, b, cb)).is_some_and(|t| t.distance.makespan().is_none()))
            });
            if !all_fail {
                continue;
            }
            let (na, nb) = (robot_name(names, a), robot_name(names, b));
            let mut facts = Vec::new();
            for (x, y, nx, ny) in [(a, b, &na, &nb), (b, a, &nb, &na)] {
                for (what, cell) in [("goal", *candidates[y][0].last().unwrap()), ("start", candidates[y][0][0])] {
                    if candidates[x].iter().all(|p| p.contains(&cell)) {
                        facts.push(format!("the path of {nx} passes through the {what} of {ny} in every candidate"));
                    }
                }
            }
            let why = if facts.is_empty() { String::new() } else { format!(": {}", facts.join("; ")) };
            return Some(Error::NoSolution(format!(
                "{na} and {nb} cannot be coordinated on any of their candidate paths{why}"
            )));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_plan_is_of_the_first_candidates_and_comes_before_the_pair_tables() {
        // The first candidates cross at cell 2; robot 0's second detours round it.
        let r0 = vec![vec![0, 1, 2, 3, 4], vec![0, 1, 5, 6, 7, 3, 4]];
        let r1 = vec![vec![10, 11, 2, 12, 13]];
        let reports = Arc::new(Mutex::new(Vec::new()));
        let seen = reports.clone();
        let sink = ProgressSink(Arc::new(move |p: &Progress| {
            seen.lock().unwrap().push((p.evaluated, p.best));
            true // stop at the first report
        }));
        for solver in [SolverKind::Auto, SolverKind::Exact, SolverKind::Lg2, SolverKind::Pp] {
            reports.lock().unwrap().clear();
            let stop = Stop::never();
            let solve = SolveOptions { stop: stop.clone(), ..SolveOptions::default() };
            let options = PlanOptions { solver, solve, progress: Some(sink.clone()), ..PlanOptions::default() };
            let result = plan_combinations(&[r0.clone(), r1.clone()], &options).unwrap();
            assert!(stop.is_cancelled());
            assert_eq!(result.choice, vec![0, 0], "{solver:?}");
            assert_eq!(result.stats.pair_searches, 0, "{solver:?}: stopped before the pair tables");
            assert_eq!(result.stats.evaluated, 1);
            assert_eq!(*reports.lock().unwrap(), vec![(1, Some(result.coordination.makespan()))]);
            assert!(result.stats.lower_bound <= result.coordination.makespan());
            // Without a stop the search goes on from it and never ends worse.
            let options = PlanOptions { solver, ..PlanOptions::default() };
            let full = plan_combinations(&[r0.clone(), r1.clone()], &options).unwrap();
            assert!(full.coordination.makespan() <= result.coordination.makespan(), "{solver:?}");
            assert!(full.stats.pair_searches > 0);
        }
    }

    #[test]
    fn quick_choices_start_at_the_first_candidates_and_then_vary() {
        let candidates: Vec<Vec<Path>> = (0..16).map(|r| vec![vec![r]; 1 + r as usize % 4]).collect();
        assert_eq!(quick_choice(&candidates, 0), vec![0; 16]);
        let tries: Vec<Vec<u8>> = (1..QUICK_TRIES).map(|k| quick_choice(&candidates, k)).collect();
        for choice in &tries {
            assert!(choice.iter().zip(&candidates).all(|(&c, cands)| (c as usize) < cands.len()));
        }
        // Every pair of robots with four candidates each gets different ones in some try
        // (two drones on one path in opposite directions need that).
        for a in (3..16).step_by(4) {
            for b in (a + 4..16).step_by(4) {
                assert!(tries.iter().any(|t| t[a] != t[b]), "robots {a} and {b} always share a choice");
            }
        }
        assert_eq!(tries, (1..QUICK_TRIES).map(|k| quick_choice(&candidates, k)).collect::<Vec<_>>());
    }

    #[test]
    fn a_pair_hopeless_on_every_candidate_is_named_before_the_search() {
        // Robots 1..=8 have four candidates each on their own cells; robots 0 and 9 meet
        // head on in one corridor on both of theirs. The first candidates fail, and the
        // search would meet the pair only at depth 9, after 4^8 partial choices.
        let corridor: Path = vec![0, 1, 2, 3, 4];
        let mut candidates = vec![vec![corridor.clone(), corridor.clone()]];
        for r in 1..=8u32 {
            candidates.push((0..4).map(|c| vec![100 * r + 10 * c, 100 * r + 10 * c + 1]).collect());
        }
        candidates.push(vec![corridor.iter().rev().copied().collect(); 2]);
        let names: Vec<String> = (0..10).map(|r| format!("r{r}")).collect();
        let options = PlanOptions { solver: SolverKind::Auto, names, ..PlanOptions::default() };
        let err = plan_combinations(&candidates, &options).unwrap_err();
        assert!(err.to_string().starts_with("r0 and r9 cannot be coordinated"), "{err}");
    }

    #[test]
    fn a_detour_beats_a_head_on_corridor() {
        // Corridor 0-1-2-3-4 plus a bypass 1-5-6-7-3 for robot 0; robot 1 goes 4 -> 0.
        let r0 = vec![vec![0, 1, 2, 3, 4], vec![0, 1, 5, 6, 7, 3, 4]];
        let r1 = vec![vec![4, 3, 2, 1, 0]];
        let options =
            PlanOptions { solver: SolverKind::Exact, names: vec!["a".into(), "b".into()], ..PlanOptions::default() };
        let err = plan_combinations(&[r0[..1].to_vec(), r1.clone()], &options).unwrap_err();
        assert!(err.to_string().starts_with("a and b cannot be coordinated"), "{err}");
        let result = plan_combinations(&[r0, r1], &options).unwrap();
        assert_eq!(result.choice, vec![1, 0]);
        assert!(result.stats.proven_optimal);
        assert_eq!(result.stats.total, 2.0);
    }
}
