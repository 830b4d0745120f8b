//! The MAPF planner against a brute force: on thousands of small random instances a
//! breadth-first search over joint states decides whether a plan exists and its minimal
//! makespan; the planner must agree (a plan exactly when one exists, "no solution" only
//! when there is none, the optimum where it claims one). Every plan is checked by a checker
//! written here from the definitions of the collision models, sharing no code with the
//! planner.

use std::collections::{HashMap, VecDeque};
use std::time::Duration;

use paretoswarm_core::collision::envelope::Envelope;
use paretoswarm_core::mapf::{solve, MapfOptions, Objective};
use paretoswarm_core::{CollisionModel, Error, Grid, Instance, Stop};
mod common;
use common::Rng;

/// The collision rules, written from their definitions.
#[derive(Clone, Copy)]
enum Rule {
    Cell,
    Strict,
    /// Cell size and radii in metres.
    Envelope([f64; 3], [f64; 3]),
}

fn xyz(dims: [u32; 3], c: u32) -> [f64; 3] {
    [(c % dims[0]) as f64, ((c / dims[0]) % dims[1]) as f64, (c / (dims[0] * dims[1])) as f64]
}

/// True when robot a stepping a0 -> a1 and robot b stepping b0 -> b1 collide.
fn collide(rule: Rule, dims: [u32; 3], (a0, a1): (u32, u32), (b0, b1): (u32, u32)) -> bool {
    match rule {
        Rule::Cell => a1 == b1 || (a0 == b1 && a1 == b0),
        Rule::Strict => a1 == b1 || (a1 == b0 && b0 != b1) || (b1 == a0 && a0 != a1),
        Rule::Envelope(cell, radii) => {
            let (p0, p1, q0, q1) = (xyz(dims, a0), xyz(dims, a1), xyz(dims, b0), xyz(dims, b1));
            // Far apart along one axis for the whole step: no need to look closer.
            let apart = (0..3).any(|i| {
                let (d0, d1) = ((p0[i] - q0[i]) * cell[i] / radii[i], (p1[i] - q1[i]) * cell[i] / radii[i]);
                d0 * d1 > 0.0 && d0.abs().min(d1.abs()) >= 1.0
            });
            !apart
                && (0..=200).any(|k| {
                    let s = k as f64 / 200.0;
                    let d: f64 = (0..3)
                        .map(|i| {
                            let delta =
                                (p0[i] + s * (p1[i] - p0[i]) - q0[i] - s * (q1[i] - q0[i])) * cell[i] / radii[i];
                            delta * delta
                        })
                        .sum();
                    d < 1.0 - 1e-9
                })
        }
    }
}

/// True when the robots' joint step (a step per robot) moves some of them round a ring,
/// each onto where the next one leaves (under the envelope, onto a cell within the
/// envelope of the next one's start): the planner's plans must have none. Found by
/// removing, again and again, the movers that follow no one left.
fn ring(rule: Rule, dims: [u32; 3], steps: &[(u32, u32)]) -> bool {
    let Rule::Envelope(cell, radii) = rule else { return false };
    let near = |a: u32, b: u32| {
        let (p, q) = (xyz(dims, a), xyz(dims, b));
        (0..3).map(|i| ((p[i] - q[i]) * cell[i] / radii[i]).powi(2)).sum::<f64>() < 1.0 - 1e-9
    };
    let follows = |a: (u32, u32), b: (u32, u32)| a.0 != a.1 && b.0 != b.1 && near(a.1, b.0);
    let mut left: Vec<usize> = (0..steps.len()).collect();
    loop {
        let before = left.len();
        let keep: Vec<usize> =
            left.iter().copied().filter(|&a| left.iter().any(|&b| b != a && follows(steps[a], steps[b]))).collect();
        left = keep;
        if left.len() == before {
            return !left.is_empty();
        }
    }
}

fn adjacent(dims: [u32; 3], a: u32, b: u32) -> bool {
    let (p, q) = (xyz(dims, a), xyz(dims, b));
    (0..3).map(|i| (p[i] - q[i]).abs()).sum::<f64>() == 1.0
}

/// Checks a plan: starts, goals, every step a wait or a move to a free neighbour, no
/// collision. Returns the makespan.
fn check(grid: &Grid, rule: Rule, starts: &[u32], goals: &[u32], cells: &[Vec<u32>]) -> usize {
    let dims = grid.dims();
    let steps = cells[0].len();
    for (r, path) in cells.iter().enumerate() {
        assert_eq!(path.len(), steps, "robot {r}: every robot has a cell at every step");
        assert_eq!(path[0], starts[r], "robot {r} starts at its start");
        assert_eq!(*path.last().unwrap(), goals[r], "robot {r} ends at its goal");
        for t in 1..steps {
            assert!(!grid.is_blocked(path[t]), "robot {r} in an obstacle at {t}");
            assert!(path[t] == path[t - 1] || adjacent(dims, path[t], path[t - 1]), "robot {r} jumps at {t}");
        }
    }
    for t in 1..steps {
        for a in 0..cells.len() {
            for b in a + 1..cells.len() {
                let (sa, sb) = ((cells[a][t - 1], cells[a][t]), (cells[b][t - 1], cells[b][t]));
                assert!(!collide(rule, dims, sa, sb), "robots {a} and {b} collide in step {t}: {sa:?} {sb:?}");
            }
        }
        let joint: Vec<(u32, u32)> = cells.iter().map(|p| (p[t - 1], p[t])).collect();
        assert!(!ring(rule, dims, &joint), "robots move in a ring in step {t}: {joint:?}");
    }
    steps - 1
}

/// Minimal makespan by breadth-first search over joint states, None when no plan exists.
fn brute_force(grid: &Grid, rule: Rule, starts: &[u32], goals: &[u32]) -> Option<usize> {
    let dims = grid.dims();
    let moves = |c: u32| -> Vec<u32> {
        let mut out = vec![c];
        out.extend((0..grid.len() as u32).filter(|&d| !grid.is_blocked(d) && adjacent(dims, c, d)));
        out
    };
    let mut seen: HashMap<Vec<u32>, usize> = HashMap::from([(starts.to_vec(), 0)]);
    let mut queue = VecDeque::from([starts.to_vec()]);
    while let Some(state) = queue.pop_front() {
        let depth = seen[&state];
        if state == goals {
            return Some(depth);
        }
        // Successors robot by robot, pruned as soon as a collision appears.
        let mut partial: Vec<Vec<u32>> = vec![vec![]];
        for r in 0..state.len() {
            let mut grown = Vec::new();
            for p in &partial {
                for v in moves(state[r]) {
                    if (0..r).all(|k| !collide(rule, dims, (state[k], p[k]), (state[r], v))) {
                        let mut q = p.clone();
                        q.push(v);
                        grown.push(q);
                    }
                }
            }
            partial = grown;
        }
        for next in partial {
            let joint: Vec<(u32, u32)> = state.iter().copied().zip(next.iter().copied()).collect();
            if !seen.contains_key(&next) && !ring(rule, dims, &joint) {
                seen.insert(next.clone(), depth + 1);
                queue.push_back(next);
            }
        }
    }
    None
}

fn model(rule: Rule, dims: [u32; 3]) -> CollisionModel {
    match rule {
        Rule::Cell => CollisionModel::Cell,
        Rule::Strict => CollisionModel::Strict,
        Rule::Envelope(cell, radii) => CollisionModel::Envelope(Envelope::new(dims, cell, radii).unwrap()),
    }
}

/// A random instance whose starts and goals are distinct free cells in no conflict.
fn random_instance(rng: &mut Rng, dims: [u32; 3], robots: usize, rule: Rule) -> Option<(Grid, Vec<u32>, Vec<u32>)> {
    let cells = (dims[0] * dims[1] * dims[2]) as usize;
    let blocked: Vec<bool> = (0..cells).map(|_| rng.below(100) < 20).collect();
    let grid = Grid::new(dims, blocked).unwrap();
    let free: Vec<u32> = (0..cells as u32).filter(|&c| !grid.is_blocked(c)).collect();
    let pick = |rng: &mut Rng| -> Option<Vec<u32>> {
        let mut chosen: Vec<u32> = Vec::new();
        for _ in 0..50 {
            if chosen.len() == robots {
                break;
            }
            let c = free[rng.below(free.len() as u64) as usize];
            if chosen.iter().all(|&d| !collide(rule, dims, (d, d), (c, c))) {
                chosen.push(c);
            }
        }
        (chosen.len() == robots).then_some(chosen)
    };
    if free.len() < robots {
        return None;
    }
    let starts = pick(rng)?;
    let goals = pick(rng)?;
    Some((grid, starts, goals))
}

/// Runs the planner to exhaustion and compares it with the brute force.
fn agree(grid: Grid, rule: Rule, starts: Vec<u32>, goals: Vec<u32>, objective: Objective, seed: u64) -> (bool, bool) {
    let truth = brute_force(&grid, rule, &starts, &goals);
    let dims = grid.dims();
    let instance = Instance::new(grid.clone(), starts.clone(), goals.clone(), model(rule, dims)).unwrap();
    let options = MapfOptions { seed, objective, refine: false, ..MapfOptions::default() };
    match solve(&instance, &options) {
        Ok(result) => {
            let optimum = truth.unwrap_or_else(|| panic!("a plan for an unsolvable instance {starts:?} -> {goals:?}"));
            let makespan = check(&grid, rule, &starts, &goals, &result.solution.cells);
            assert_eq!(makespan, result.solution.costs.makespan);
            assert!(makespan >= optimum);
            assert!(result.lower_bounds.makespan <= optimum);
            assert!(result.stats.exhausted, "no deadline: the search runs until its open list is empty");
            if result.stats.makespan_optimal {
                assert_eq!(makespan, optimum, "claimed optimal on {starts:?} -> {goals:?}");
            }
            (true, result.stats.makespan_optimal)
        }
        Err(Error::NoSolution(_)) => {
            assert!(
                truth.is_none(),
                "no plan reported, but the brute force found one of {truth:?}: {starts:?} -> {goals:?}"
            );
            (false, false)
        }
        Err(e) => panic!("unexpected error {e}"),
    }
}

fn sweep(rule: Rule, shapes: &[([u32; 3], usize)], per_shape: usize, seed: u64) -> (usize, usize, usize) {
    let mut rng = Rng(seed);
    let (mut solved, mut unsolvable, mut proven) = (0, 0, 0);
    for &(dims, max_robots) in shapes {
        for k in 0..per_shape {
            let robots = 2 + (k % (max_robots - 1));
            let Some((grid, starts, goals)) = random_instance(&mut rng, dims, robots, rule) else { continue };
            let objective = if k % 3 == 0 { Objective::SumOfCosts } else { Objective::Makespan };
            let (found, optimal) = agree(grid, rule, starts, goals, objective, k as u64);
            solved += found as usize;
            unsolvable += !found as usize;
            proven += optimal as usize;
        }
    }
    eprintln!("{solved} solved, {unsolvable} unsolvable, {proven} proven optimal");
    (solved, unsolvable, proven)
}

const PLANES: &[([u32; 3], usize)] =
    &[([2, 2, 1], 3), ([3, 2, 1], 4), ([3, 3, 1], 4), ([4, 3, 1], 4), ([4, 4, 1], 3), ([5, 5, 1], 3), ([5, 2, 1], 3)];

#[test]
fn the_cell_model_agrees_with_the_brute_force() {
    let (solved, unsolvable, proven) = sweep(Rule::Cell, PLANES, 220, 11);
    assert!(
        solved > 500 && unsolvable > 50 && proven > 300,
        "{solved} solved, {unsolvable} unsolvable, {proven} proven"
    );
}

#[test]
fn the_strict_model_agrees_with_the_brute_force() {
    let (solved, unsolvable, proven) = sweep(Rule::Strict, PLANES, 160, 23);
    assert!(
        solved > 300 && unsolvable > 50 && proven > 150,
        "{solved} solved, {unsolvable} unsolvable, {proven} proven"
    );
}

#[test]
fn the_envelope_model_agrees_with_the_brute_force() {
    // Crazyflie radii on 0.2 m cells: a robot blocks the cells above and below it, and
    // right-angle follows conflict at mid-step.
    let drone = Rule::Envelope([0.2; 3], [0.15, 0.15, 0.3]);
    let shapes = [([2, 2, 3], 3), ([3, 2, 2], 3), ([3, 3, 2], 3), ([4, 3, 1], 3)];
    let (solved, unsolvable, _) = sweep(drone, &shapes, 60, 37);
    assert!(solved > 100 && unsolvable > 10, "{solved} solved, {unsolvable} unsolvable");
    let wide = Rule::Envelope([0.2; 3], [0.25, 0.25, 0.3]);
    let (solved, _, _) = sweep(wide, &[([4, 4, 1], 3), ([3, 3, 2], 3)], 50, 41);
    assert!(solved > 30, "{solved} solved with a diagonal reach");
}

#[test]
fn refined_plans_stay_valid_under_every_model() {
    let mut rng = Rng(99);
    let drone = Rule::Envelope([0.2; 3], [0.15, 0.15, 0.3]);
    let mut refined = 0;
    for (k, (rule, dims)) in [(Rule::Cell, [6, 6, 1]), (Rule::Strict, [6, 6, 1]), (drone, [4, 4, 3])]
        .into_iter()
        .cycle()
        .take(45)
        .enumerate()
    {
        let Some((grid, starts, goals)) = random_instance(&mut rng, dims, 6 + k % 5, rule) else { continue };
        let instance = Instance::new(grid.clone(), starts.clone(), goals.clone(), model(rule, dims)).unwrap();
        let objective = if k % 2 == 0 { Objective::SumOfCosts } else { Objective::Makespan };
        let stop = Stop::after(Duration::from_millis(150));
        let options = MapfOptions { seed: k as u64, objective, stop, ..MapfOptions::default() };
        if let Ok(result) = solve(&instance, &options) {
            check(&grid, rule, &starts, &goals, &result.solution.cells);
            assert!(result.solution.costs.sum_of_costs >= result.lower_bounds.sum_of_costs);
            refined += (result.stats.refinements_tried > 0) as usize;
        }
    }
    assert!(refined > 10, "only {refined} plans went through refinement");
}

/// A 64 x 64 grid with every fourth row mostly blocked and 300 robots.
fn large_instance(robots: usize) -> (Grid, Vec<u32>, Vec<u32>) {
    let dims = [64, 64, 1];
    let mut rng = Rng(5);
    let blocked: Vec<bool> = (0..64 * 64).map(|c| (c / 64) % 4 == 3 && (c % 64) % 9 != 0).collect();
    let grid = Grid::new(dims, blocked).unwrap();
    let free: Vec<u32> = (0..64 * 64).filter(|&c| !grid.is_blocked(c)).collect();
    let draw = |rng: &mut Rng| {
        let mut pool = free.clone();
        (0..robots).map(|_| pool.swap_remove(rng.below(pool.len() as u64) as usize)).collect::<Vec<u32>>()
    };
    let starts = draw(&mut rng);
    let goals = draw(&mut rng);
    (grid, starts, goals)
}

#[test]
fn the_same_seed_gives_the_same_plan() {
    let (grid, starts, goals) = large_instance(120);
    let instance = Instance::new(grid.clone(), starts.clone(), goals.clone(), CollisionModel::Cell).unwrap();
    let run = |seed| {
        let stop = Stop::after(Duration::from_secs(30));
        let options = MapfOptions { seed, stop, refine: false, memory_limit: 1 << 26, ..MapfOptions::default() };
        solve(&instance, &options).map(|r| r.solution)
    };
    let (a, b) = (run(3).unwrap(), run(3).unwrap());
    assert_eq!(a, b);
    let one_thread = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    assert_eq!(one_thread.install(|| run(3).unwrap()), a, "the distance tables are computed in parallel");
    check(&grid, Rule::Cell, &starts, &goals, &a.cells);
}

#[test]
fn a_deadline_or_a_cancel_stops_the_search() {
    let (grid, starts, goals) = large_instance(900);
    let instance = Instance::new(grid.clone(), starts.clone(), goals.clone(), CollisionModel::Strict).unwrap();
    let options = MapfOptions { stop: Stop::after(Duration::from_millis(300)), ..MapfOptions::default() };
    match solve(&instance, &options) {
        Ok(result) => {
            check(&grid, Rule::Strict, &starts, &goals, &result.solution.cells);
        }
        Err(e) => assert!(matches!(e, Error::LimitReached(_)), "{e}"),
    }
    let stop = Stop::never();
    stop.cancel();
    let options = MapfOptions { stop, ..MapfOptions::default() };
    match solve(&instance, &options) {
        Err(Error::LimitReached(_)) => {}
        other => panic!("a cancelled search returns LimitReached, got {:?}", other.map(|r| r.stats)),
    }
}

#[test]
fn a_dense_warehouse_gets_a_plan_from_a_small_configuration_search() {
    // 500 robots on warehouse-10-20-10-2-1: robots meet head-on in the aisles, and PIBT
    // must let a robot give way when a neighbour would be trapped (LaCAM3's swap, also
    // when that neighbour has chosen its cell already); without it the search wanders
    // through ever new configurations.
    let (grid, starts, goals) =
        common::movingai("warehouse-10-20-10-2-1.map", "warehouse-10-20-10-2-1-random-1.scen", 500);
    let instance = Instance::new(grid.clone(), starts.clone(), goals.clone(), CollisionModel::Cell).unwrap();
    let options = MapfOptions { refine: false, memory_limit: 24 << 20, ..MapfOptions::default() };
    let result = solve(&instance, &options).expect("a plan before the configuration search holds 24 MB");
    check(&grid, Rule::Cell, &starts, &goals, &result.solution.cells);
}

#[test]
fn the_parallel_refinement_gives_a_seed_the_same_plan_whatever_the_threads() {
    // Rounds of groups replanned in parallel and merged in the order they were drawn:
    // with a fixed number of rounds the plan depends on the seed alone.
    let open = common::movingai("random-32-32-20.map", "random-32-32-20-random-1.scen", 20);
    for (model, rule, (grid, starts, goals)) in
        [(CollisionModel::Cell, Rule::Cell, large_instance(150)), (CollisionModel::Strict, Rule::Strict, open)]
    {
        let instance = Instance::new(grid.clone(), starts.clone(), goals.clone(), model).unwrap();
        let run = |threads: usize, refine: bool| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let options = MapfOptions {
                seed: 5,
                refine,
                refine_rounds: Some(40),
                objective: Objective::SumOfCosts,
                memory_limit: 1 << 26,
                ..MapfOptions::default()
            };
            pool.install(|| solve(&instance, &options).unwrap_or_else(|e| panic!("{}: {e}", instance.collision.name())))
        };
        let (a, b, one) = (run(2, true), run(2, true), run(1, true));
        assert_eq!(a.solution, b.solution);
        assert_eq!(a.solution, one.solution, "one thread or two: the same rounds");
        check(&grid, rule, &starts, &goals, &a.solution.cells);
        let unrefined = run(2, false);
        assert!(a.stats.refinements_accepted > 0);
        assert!(
            a.solution.costs.sum_of_costs < unrefined.solution.costs.sum_of_costs,
            "refined {} against {}",
            a.solution.costs.sum_of_costs,
            unrefined.solution.costs.sum_of_costs
        );
    }
}
