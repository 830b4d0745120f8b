//! Every long-running entry point of the core obeys a [`Stop`]: a cancelled one stops it at
//! once (`LimitReached`, or a result flagged as cut short), and a short deadline on an
//! instance that takes far longer ends it promptly. The time bounds are loose on purpose
//! (three seconds for a 50 ms deadline, on a shared machine): these are hang detectors, not benchmarks. Each big
//! instance was checked by hand to run for many seconds without a stop.

use std::time::{Duration, Instant};

use paretoswarm_core::coordination::combinations::{plan_combinations, PlanOptions, ProgressSink, SolverKind};
use paretoswarm_core::coordination::projection::Projections;
use paretoswarm_core::coordination::solvers::exact::solve_exact;
use paretoswarm_core::coordination::solvers::left_greedy::solve_left_greedy;
use paretoswarm_core::coordination::solvers::pocket_greedy::solve_greedy;
use paretoswarm_core::coordination::solvers::prioritized::solve_prioritized;
use paretoswarm_core::coordination::solvers::SolveOptions;
use paretoswarm_core::mapf::{solve, MapfOptions};
use paretoswarm_core::pareto::{
    min_sum_at_makespan, pareto_front, pareto_front_combinations, Approximation, FrontOptions,
};
use paretoswarm_core::search::dist_table::DistTables;
use paretoswarm_core::{candidate_paths, CollisionModel, Error, Grid, Instance, PathOptions, Stop};

/// A deadline far shorter than each big instance takes...
const DEADLINE: Duration = Duration::from_millis(50);
/// ... and how long after it the call may return at most.
const GRACE: Duration = Duration::from_secs(3);

fn cancelled() -> Stop {
    let stop = Stop::never();
    stop.cancel();
    stop
}

/// Runs `f` with a stop at [`DEADLINE`] and asserts that it returned within [`GRACE`].
fn promptly<T>(what: &str, f: impl FnOnce(&Stop) -> T) -> T {
    let stop = Stop::after(DEADLINE);
    let started = Instant::now();
    let out = f(&stop);
    let took = started.elapsed();
    assert!(took < DEADLINE + GRACE, "{what} returned {took:?} after a {DEADLINE:?} deadline");
    out
}

fn is_limit<T>(r: &Result<T, Error>) -> bool {
    matches!(r, Err(Error::LimitReached(_)))
}

/// `n` robots each way through the cells 0, 1, 2 (left, hole, right), each on its own
/// corridors of `d` cells before and after: crossing both ways, they need three steps
/// between them, which the exact search's unit queue bound does not see (4 each way: more
/// than ten seconds without a stop).
fn two_way(n: u32, d: u32) -> Vec<Vec<u32>> {
    (0..2 * n)
        .map(|r| {
            let own = |k: u32| 3 + r * 2 * d + k;
            let middle = if r < n { [0, 1, 2] } else { [2, 1, 0] };
            (0..d).map(own).chain(middle).chain((d..2 * d).map(own)).collect()
        })
        .collect()
}

/// As [`two_way`], the first `n` robots (right to left) with short tails, the others with
/// tails of `tail` cells: the greedy lets the short ones through first, and the exact phase
/// of the combination search cannot prove better or worse quickly (4 each way, tails of 4:
/// more than ten seconds).
fn lopsided(n: u32, tail: u32) -> Vec<Vec<u32>> {
    (0..2 * n)
        .map(|r| {
            let base = 3 + r * 100;
            let (middle, after) = if r < n { ([2, 1, 0], 1) } else { ([0, 1, 2], tail) };
            (0..2).map(|k| base + k).chain(middle).chain((0..after).map(|k| base + 50 + k)).collect()
        })
        .collect()
}

/// Robots through one hole (cell 0), each on its own corridor of `d` cells before and
/// after it: the front without backing up has n! points.
fn funnel(n: u32, d: u32) -> Vec<Vec<u32>> {
    (0..n)
        .map(|r| {
            let own = |k: u32| 1 + r * 2 * d + k;
            (0..d).map(own).chain([0]).chain((d..2 * d).map(own)).collect()
        })
        .collect()
}

#[test]
fn every_solver_stops_when_cancelled_and_exact_at_its_deadline() {
    let paths = two_way(4, 3);
    let model = CollisionModel::Cell;
    let proj = Projections::build(&paths, &model);
    let stopped = SolveOptions { stop: cancelled(), ..SolveOptions::default() };
    assert!(is_limit(&solve_exact(&paths, &model, &stopped)), "exact");
    assert!(is_limit(&solve_left_greedy(&proj, &stopped)), "lg");
    assert!(is_limit(&solve_greedy(&proj, &stopped)), "lg2");
    assert!(is_limit(&solve_prioritized(&proj, &stopped)), "pp");
    let result = promptly("exact", |stop| {
        solve_exact(&paths, &model, &SolveOptions { stop: stop.clone(), ..SolveOptions::default() })
    });
    assert!(is_limit(&result), "8 robots crossing both ways are not coordinated exactly in 50 ms");
}

/// One candidate per robot of [`lopsided`].
fn lopsided_candidates() -> Vec<Vec<Vec<u32>>> {
    lopsided(4, 4).into_iter().map(|p| vec![p]).collect()
}

fn plan_options(solver: SolverKind, stop: &Stop) -> PlanOptions {
    PlanOptions {
        solver,
        solve: SolveOptions { stop: stop.clone(), ..SolveOptions::default() },
        ..PlanOptions::default()
    }
}

#[test]
fn the_combination_search_stops_when_cancelled_and_at_its_deadline() {
    let candidates = lopsided_candidates();
    for solver in [SolverKind::Auto, SolverKind::Exact, SolverKind::Lg, SolverKind::Lg2, SolverKind::Pp] {
        match plan_combinations(&candidates, &plan_options(solver, &cancelled())) {
            Err(Error::LimitReached(m)) => assert!(m.contains("stopped"), "{m}"),
            other => panic!("{solver:?}: a cancelled search has no plan, got {:?}", other.map(|r| r.stats)),
        }
    }
    let result =
        promptly("plan_combinations", |stop| plan_combinations(&candidates, &plan_options(SolverKind::Exact, stop)));
    let stats = result.expect("the greedy phase's plan").stats;
    assert!(!stats.proven_optimal, "{stats:?}");
}

#[test]
fn a_progress_sink_that_asks_to_stop_cancels_the_stop() {
    let stop = Stop::never();
    let options = PlanOptions {
        progress: Some(ProgressSink(std::sync::Arc::new(|_| true))),
        ..plan_options(SolverKind::Exact, &stop)
    };
    let started = Instant::now();
    let result = plan_combinations(&lopsided_candidates(), &options);
    assert!(stop.is_cancelled(), "the sink's answer reaches the caller's stop");
    assert!(started.elapsed() < GRACE, "stopped at the first report, with the first plan");
    assert!(result.is_ok_and(|r| !r.stats.proven_optimal));
}

#[test]
fn fronts_stop_when_cancelled_and_at_their_deadline_with_what_they_found() {
    // 9! points: not all found in ten seconds.
    let paths = funnel(9, 3);
    let model = CollisionModel::Cell;
    let options = |stop: &Stop| FrontOptions {
        stop: stop.clone(),
        backing_up: false,
        max_points: 1 << 30,
        ..FrontOptions::default()
    };
    let front = pareto_front(&paths, &model, &options(&cancelled())).unwrap();
    assert_eq!(front.approximations, vec![Approximation::Cancelled]);
    let front = promptly("pareto_front", |stop| pareto_front(&paths, &model, &options(stop))).unwrap();
    assert!(front.approximations.contains(&Approximation::Deadline), "{:?}", front.approximations);

    let candidates: Vec<Vec<Vec<u32>>> = paths.iter().map(|p| vec![p.clone()]).collect();
    let front = pareto_front_combinations(&candidates, &model, &options(&cancelled())).unwrap();
    assert!(front.approximations.contains(&Approximation::Cancelled), "{:?}", front.approximations);
    let front =
        promptly("pareto_front_combinations", |stop| pareto_front_combinations(&candidates, &model, &options(stop)))
            .unwrap();
    assert!(front.approximations.contains(&Approximation::Deadline), "{:?}", front.approximations);
}

#[test]
fn the_least_sum_at_a_makespan_stops_unproven() {
    // 7 robots each way: about eight seconds without a stop.
    let paths = two_way(7, 3);
    let model = CollisionModel::Cell;
    let options = |stop: &Stop| FrontOptions { stop: stop.clone(), backing_up: false, ..FrontOptions::default() };
    let found = min_sum_at_makespan(&paths, &model, 40, &options(&cancelled())).unwrap();
    assert!(!found.proven && found.front.approximations.contains(&Approximation::Cancelled));
    let found =
        promptly("min_sum_at_makespan", |stop| min_sum_at_makespan(&paths, &model, 40, &options(stop))).unwrap();
    assert!(!found.proven && found.front.approximations.contains(&Approximation::Deadline));
}

/// A free w x w x h box.
fn open_box(w: u32, h: u32) -> Grid {
    Grid::empty([w, w, h]).unwrap()
}

#[test]
fn distance_tables_stop_when_cancelled_and_at_their_deadline() {
    // 4 searches over 16 million cells each: about ten seconds without a stop.
    let grid = open_box(400, 100);
    let goals: Vec<u32> = (0..4).map(|k| grid.index([k, k, k])).collect();
    let starts: Vec<u32> = (0..4).map(|k| grid.index([399 - k, 399 - k, 99 - k])).collect();
    let mut tables = DistTables::new(&grid, &goals);
    assert!(is_limit(&tables.get_all(&grid, &starts, &cancelled(), || {})));
    let result = promptly("get_all", |stop| tables.get_all(&grid, &starts, stop, || {}));
    assert!(is_limit(&result), "4 whole-grid searches do not end in 50 ms");
}

#[test]
fn a_stopped_distance_search_resumes_to_the_same_distances() {
    let grid = open_box(200, 50);
    let goals = [grid.index([0, 0, 0])];
    let far = grid.index([199, 199, 49]);
    let mut tables = DistTables::new(&grid, &goals);
    // Stopped part of the way (the deadline passes while it searches), then resumed.
    let part = tables.get_all(&grid, &[far], &Stop::after(Duration::from_millis(5)), || {});
    assert!(is_limit(&part), "two million cells are not searched in 5 ms");
    assert_eq!(tables.get_all(&grid, &[far], &Stop::never(), || {}).unwrap(), vec![199 + 199 + 49]);
    assert_eq!(tables.get(&grid, 0, grid.index([10, 20, 30])), 60);
}

#[test]
fn the_mapf_planner_stops_in_its_distance_tables() {
    let grid = open_box(400, 100);
    let starts: Vec<u32> = (0..4).map(|k| grid.index([k, 0, 0])).collect();
    let goals: Vec<u32> = (0..4).map(|k| grid.index([399 - k, 399, 99])).collect();
    let instance = Instance::new(grid, starts, goals, CollisionModel::Cell).unwrap();
    let options = |stop: &Stop| MapfOptions { stop: stop.clone(), ..MapfOptions::default() };
    assert!(is_limit(&solve(&instance, &options(&cancelled()))));
    let result = promptly("mapf::solve", |stop| solve(&instance, &options(stop)));
    assert!(is_limit(&result), "the tables alone take seconds");
}

#[test]
fn candidate_paths_stop_for_the_whole_call() {
    let grid = open_box(300, 60);
    let queries: Vec<(u32, u32)> = (0..16).map(|k| (grid.index([k, 0, 0]), grid.index([299 - k, 299, 59]))).collect();
    let options = PathOptions { k: 8, ..PathOptions::default() };
    assert!(is_limit(&candidate_paths(&grid, &queries, &options, None, &cancelled())));
    let result = promptly("candidate_paths", |stop| candidate_paths(&grid, &queries, &options, None, stop));
    assert!(is_limit(&result), "128 searches over five million cells do not end in 50 ms (11 s without a stop)");
    let small = open_box(6, 1);
    let found = candidate_paths(&small, &[(0, 35)], &options, None, &Stop::never()).unwrap();
    assert!(found[0].as_ref().is_ok_and(|p| p.len() == 8), "a stop that never says stop changes nothing");
}

#[test]
fn a_refinement_that_finds_nothing_better_ends_long_before_its_deadline() {
    // Four robots on a 5 x 4 floor, two swapping past each other's goals: the first plan
    // cannot be improved to its lower bound, so only the refinement's patience ends it.
    // Row x of `rows` is the cells (x, 0..4).
    let rows = ["..#.", "....", ".#..", ".#..", "#..."];
    let mut blocked = vec![false; 20];
    for (x, row) in rows.iter().enumerate() {
        for (y, c) in row.chars().enumerate() {
            blocked[x + 5 * y] = c == '#';
        }
    }
    let grid = Grid::new([5, 4, 1], blocked).unwrap();
    let cell = |x: u32, y: u32| grid.index([x, y, 0]);
    let starts = vec![cell(0, 0), cell(4, 3), cell(1, 3), cell(0, 3)];
    let goals = vec![cell(0, 1), cell(1, 3), cell(1, 1), cell(3, 3)];
    let instance = Instance::new(grid, starts, goals, CollisionModel::Cell).unwrap();
    let options = MapfOptions { stop: Stop::after(Duration::from_secs(60)), ..MapfOptions::default() };
    let result = solve(&instance, &options).unwrap();
    let stats = &result.stats;
    assert!(stats.refinements_tried >= 2_000 && stats.refinements_tried < 2_100, "{}", stats.refinements_tried);
    assert!(stats.elapsed_s < 30.0, "the refinement ran to its deadline: {} s", stats.elapsed_s);
}
