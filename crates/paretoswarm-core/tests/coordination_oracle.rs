//! The coordination solvers against a brute-force BFS over joint states, on thousands of
//! small random instances. The oracle reads cells directly, not the projections.

use std::collections::{HashMap, VecDeque};

use paretoswarm_core::collision::envelope::Envelope;
use paretoswarm_core::coordination::bottleneck::Bottlenecks;
use paretoswarm_core::coordination::pair_distance::pair_distances;
use paretoswarm_core::coordination::projection::Projections;
use paretoswarm_core::coordination::solvers::exact::{solve_exact, solve_exact_below, Bounded, Bounds};
use paretoswarm_core::coordination::solvers::left_greedy::solve_left_greedy;
use paretoswarm_core::coordination::solvers::pocket_greedy::solve_greedy;
use paretoswarm_core::coordination::solvers::prioritized::solve_prioritized;
use paretoswarm_core::coordination::solvers::SolveOptions;
use paretoswarm_core::CollisionModel;

/// The oracle's own reading of the two cell rules (the planner's is `CollisionModel`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum StepRule {
    Cell,
    Strict,
}

impl StepRule {
    fn model(self) -> CollisionModel {
        match self {
            StepRule::Cell => CollisionModel::Cell,
            StepRule::Strict => CollisionModel::Strict,
        }
    }
}
use paretoswarm_core::Error;
mod common;
use common::{random_instance, Paths, Rng};

fn step_ok(paths: &Paths, x: &[u32], y: &[u32], rule: StepRule) -> bool {
    let n = paths.len();
    for a in 0..n {
        for b in a + 1..n {
            let (ca0, ca1) = (paths[a][x[a] as usize], paths[a][y[a] as usize]);
            let (cb0, cb1) = (paths[b][x[b] as usize], paths[b][y[b] as usize]);
            if ca1 == cb1 {
                return false;
            }
            let (ma, mb) = (ca0 != ca1, cb0 != cb1);
            if ma && mb && ca1 == cb0 && cb1 == ca0 {
                return false;
            }
            if rule == StepRule::Strict && ma && mb && (ca1 == cb0 || cb1 == ca0) {
                return false;
            }
        }
    }
    true
}

/// The envelope model by its definition: cells of a w x w plane at `cell` metres, a
/// conflict when two robots' centres, moving in straight lines with the same timing, come
/// closer than the ellipse of radii `radii` at any moment of the step.
fn step_ok_envelope(paths: &Paths, x: &[u32], y: &[u32], w: u32, cell: [f64; 2], radii: [f64; 2]) -> bool {
    let at = |c: u32| [(c % w) as f64 * cell[0] / radii[0], (c / w) as f64 * cell[1] / radii[1]];
    let n = paths.len();
    for a in 0..n {
        for b in a + 1..n {
            let (a0, a1) = (at(paths[a][x[a] as usize]), at(paths[a][y[a] as usize]));
            let (b0, b1) = (at(paths[b][x[b] as usize]), at(paths[b][y[b] as usize]));
            let p = [a0[0] - b0[0], a0[1] - b0[1]];
            let q = [(a1[0] - b1[0]) - p[0], (a1[1] - b1[1]) - p[1]];
            let qq = q[0] * q[0] + q[1] * q[1];
            let s = if qq == 0.0 { 0.0 } else { (-(p[0] * q[0] + p[1] * q[1]) / qq).clamp(0.0, 1.0) };
            let closest = (p[0] + s * q[0]).powi(2) + (p[1] + s * q[1]).powi(2);
            let end = (p[0] + q[0]).powi(2) + (p[1] + q[1]).powi(2);
            if closest.min(end) < 1.0 - 1e-9 {
                return false;
            }
        }
    }
    true
}

/// Minimal makespan by BFS over all joint states, moves in {-1, 0, +1}^n.
fn bfs_makespan(paths: &Paths, rule: StepRule) -> Option<usize> {
    bfs_makespan_with(paths, &|x, y| step_ok(paths, x, y, rule))
}

fn bfs_makespan_with(paths: &Paths, step_ok: &dyn Fn(&[u32], &[u32]) -> bool) -> Option<usize> {
    let n = paths.len();
    let start = vec![0u32; n];
    let goal: Vec<u32> = paths.iter().map(|p| p.len() as u32 - 1).collect();
    if !step_ok(&start, &start) || !step_ok(&goal, &goal) {
        return None;
    }
    let mut dist = HashMap::from([(start.clone(), 0usize)]);
    let mut queue = VecDeque::from([start]);
    while let Some(x) = queue.pop_front() {
        let d = dist[&x];
        if x == goal {
            return Some(d);
        }
        for code in 0..3usize.pow(n as u32) {
            let mut y = x.clone();
            let mut c = code;
            let mut ok = true;
            for r in 0..n {
                let v = x[r] as i64 + (c % 3) as i64 - 1;
                c /= 3;
                if v < 0 || v > goal[r] as i64 {
                    ok = false;
                    break;
                }
                y[r] = v as u32;
            }
            if ok && !dist.contains_key(&y) && step_ok(&x, &y) {
                dist.insert(y.clone(), d + 1);
                queue.push_back(y);
            }
        }
    }
    None
}

fn check_coordination(paths: &Paths, states: &[Vec<u32>], rule: StepRule) {
    let goal: Vec<u32> = paths.iter().map(|p| p.len() as u32 - 1).collect();
    assert!(states[0].iter().all(|&v| v == 0));
    assert_eq!(states.last().unwrap(), &goal);
    for w in states.windows(2) {
        assert!(w[0].iter().zip(&w[1]).all(|(a, b)| a.abs_diff(*b) <= 1), "jump {w:?}");
        assert!(step_ok(paths, &w[0], &w[1], rule), "conflict in step {w:?} of {paths:?}");
    }
}

#[test]
fn exact_is_optimal_and_greedy_is_valid_on_random_instances() {
    let mut rng = Rng(0x1234_5678_9abc_def1);
    let mut solved = 0;
    let mut greedy_solved = 0;
    let mut pp_solved = 0;
    for case in 0..3000 {
        let n = if case % 20 == 19 { 5 + (case / 20) % 2 } else { 2 + (case % 3) };
        let rule = if case % 4 == 3 { StepRule::Strict } else { StepRule::Cell };
        let paths = random_instance(&mut rng, n, 4, 6);
        let proj = Projections::build(&paths, &rule.model());
        let options = SolveOptions::default();
        let want = bfs_makespan(&paths, rule);
        match (solve_exact(&paths, &rule.model(), &options), want) {
            (Ok(c), Some(t)) => {
                check_coordination(&paths, &c.states, rule);
                assert_eq!(c.makespan(), t, "exact is not optimal on {paths:?}");
                let bounds = Bounds::new(&paths, &proj);
                let at = solve_exact_below(&proj, &bounds, &options, Some(t as u32)).unwrap();
                assert!(matches!(at, Bounded::NotBelow { .. }), "a makespan below the optimum {t} on {paths:?}");
                match solve_exact_below(&proj, &bounds, &options, Some(t as u32 + 1)).unwrap() {
                    Bounded::Found(c) => assert_eq!(c.makespan(), t, "the cutoff changed the optimum on {paths:?}"),
                    other => panic!("the cutoff lost the optimum {t}: {other:?} on {paths:?}"),
                }
                solved += 1;
            }
            (Err(Error::NoSolution(_)), None) => {}
            (got, want) => panic!("exact {got:?} but BFS {want:?} on {paths:?}"),
        }
        let pp = solve_prioritized(&proj, &options);
        if let Ok(c) = &pp {
            check_coordination(&paths, &c.states, rule);
            assert!(want.is_some_and(|t| c.makespan() >= t), "pp beat the optimum on {paths:?}");
            pp_solved += 1;
        }
        for (name, result) in [("lg2", solve_greedy(&proj, &options)), ("lg", solve_left_greedy(&proj, &options))] {
            if let Ok(c) = result {
                check_coordination(&paths, &c.states, rule);
                assert!(want.is_some_and(|t| c.makespan() >= t), "{name} beat the optimum on {paths:?}");
                let monotone = c.states.windows(2).all(|w| w[0].iter().zip(&w[1]).all(|(a, b)| b >= a));
                assert!(monotone, "{name} backed a robot up on {paths:?}");
                // Ghrist et al.: in two dimensions the guided left greedy always arrives.
                assert!(n > 2 || !c.stats.solver.contains("stuck"), "lg got stuck on {paths:?}");
                greedy_solved += 1;
            }
        }
    }
    assert!(solved > 1500, "too few solvable instances: {solved}");
    assert!(greedy_solved > 2 * 1200, "too few greedy plans: {greedy_solved}");
    assert!(pp_solved > 1000, "too few prioritized plans: {pp_solved}");
}

#[test]
fn exact_is_optimal_under_the_envelope_model() {
    let mut rng = Rng(0x0DDB_1A5E_5BAD_5EED);
    let mut solved = 0;
    for case in 0..1500 {
        let n = 2 + (case % 2);
        let paths = random_instance(&mut rng, n, 4, 6);
        let cell = [0.1 + rng.below(20) as f64 * 0.01, 0.1 + rng.below(20) as f64 * 0.01];
        let radii = [0.1 + rng.below(20) as f64 * 0.01, 0.1 + rng.below(20) as f64 * 0.01];
        let envelope = Envelope::new([4, 4, 1], [cell[0], cell[1], 1.0], [radii[0], radii[1], 0.5]).unwrap();
        let proj = Projections::build(&paths, &CollisionModel::Envelope(envelope));
        let want = bfs_makespan_with(&paths, &|x, y| step_ok_envelope(&paths, x, y, 4, cell, radii));
        let options = SolveOptions::default();
        let bounds = Bounds { pairs: pair_distances(&proj), cells: Bottlenecks::new(&paths) };
        let got = solve_exact_below(&proj, &bounds, &options, None);
        match (got, want) {
            (Ok(Bounded::Found(c)), Some(t)) => {
                assert_eq!(c.makespan(), t, "exact is not optimal on {paths:?} {cell:?} {radii:?}");
                for w in c.states.windows(2) {
                    assert!(step_ok_envelope(&paths, &w[0], &w[1], 4, cell, radii), "conflict in {w:?}");
                }
                solved += 1;
            }
            (Err(Error::NoSolution(_)), None) => {}
            (got, want) => panic!("exact {got:?} but BFS {want:?} on {paths:?} {cell:?} {radii:?}"),
        }
        let all =
            [solve_greedy(&proj, &options), solve_left_greedy(&proj, &options), solve_prioritized(&proj, &options)];
        for c in all.into_iter().flatten() {
            for w in c.states.windows(2) {
                assert!(step_ok_envelope(&paths, &w[0], &w[1], 4, cell, radii), "greedy conflict in {w:?}");
            }
        }
    }
    assert!(solved > 300, "too few solvable instances: {solved}");
}
