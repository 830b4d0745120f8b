//! The coordination solvers against a brute-force BFS over joint states, on thousands of
//! small random instances. The oracle reads cells directly, not the projections.

use std::collections::{HashMap, VecDeque};

use paretoswarm_core::collision::envelope::Envelope;
use paretoswarm_core::coordination::bottleneck::Bottlenecks;
use paretoswarm_core::coordination::combination_bounds::{pair_tables, ChoiceBounds, TightScratch};
use paretoswarm_core::coordination::combinations::{plan_combinations, PlanOptions, SolverKind};
use paretoswarm_core::coordination::pair_distance::pair_distances;
use paretoswarm_core::coordination::projection::Projections;
use paretoswarm_core::coordination::solvers::exact::{solve_exact, solve_exact_below, Bounded, Bounds};
use paretoswarm_core::coordination::solvers::left_greedy::solve_left_greedy;
use paretoswarm_core::coordination::solvers::pocket_greedy::solve_greedy;
use paretoswarm_core::coordination::solvers::prioritized::solve_prioritized;
use paretoswarm_core::coordination::solvers::SolveOptions;
use paretoswarm_core::{CollisionModel, Stop};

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
use common::{envelope_steps_collide, hole_instance, random_instance, Paths, Rng};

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

/// The envelope model by its definition (see `common::envelope_steps_collide`) for every
/// pair of robots stepping from joint state x to y.
fn step_ok_envelope(paths: &Paths, x: &[u32], y: &[u32], w: u32, cell: [f64; 2], radii: [f64; 2]) -> bool {
    let n = paths.len();
    let step = |r: usize| (paths[r][x[r] as usize], paths[r][y[r] as usize]);
    (0..n).all(|a| (a + 1..n).all(|b| !envelope_steps_collide(w, cell, radii, step(a), step(b))))
}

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

/// The combination search's bound of one path per robot: extended robot by robot, each
/// prefix of three or more robots tightened (as the search does).
fn choice_bound(paths: &Paths, model: &CollisionModel) -> Option<(usize, usize)> {
    let candidates: Vec<Vec<Vec<u32>>> = paths.iter().map(|p| vec![p.clone()]).collect();
    let tables = pair_tables(&candidates, model, &Stop::never()).unwrap();
    let bounds = ChoiceBounds::new(&candidates, &tables, model);
    let (mut plain, mut tight) = (bounds.rest[0], bounds.rest[0]);
    let mut scratch = std::collections::BinaryHeap::new();
    let mut tight_scratch = TightScratch::default();
    let choice = vec![0u8; paths.len()];
    for r in 0..paths.len() {
        plain = bounds.extend(&choice[..r], plain, 0, &mut scratch)?;
        tight = tight.max(plain);
        if r >= 2 {
            tight = bounds.tighten(&choice[..=r], tight, usize::MAX, &mut tight_scratch);
        }
    }
    Some((plain, tight))
}

#[test]
fn queues_with_changeovers_never_exceed_the_optimum() {
    let mut rng = Rng(0xC0FF_EE00_1234_5678);
    let (mut checked, mut sharper) = (0, 0);
    for case in 0..2400 {
        let n = 3 + case % 3;
        let rule = if case % 3 == 2 { StepRule::Strict } else { StepRule::Cell };
        let paths = if case % 2 == 0 { hole_instance(&mut rng, n) } else { random_instance(&mut rng, n.min(4), 4, 6) };
        let Some(optimum) = bfs_makespan(&paths, rule) else { continue };
        let (plain, tight) = choice_bound(&paths, &rule.model()).expect("coordinable pairs");
        assert!(tight >= plain, "tightening lowered the bound on {paths:?}");
        assert!(tight <= optimum, "bound {tight} above the optimum {optimum} ({rule:?}) on {paths:?}");
        checked += 1;
        sharper += usize::from(tight > plain);
    }
    assert!(checked > 900, "too few solvable instances: {checked}");
    assert!(sharper > 150, "the change-overs sharpened only {sharper} bounds");
}

#[test]
fn queues_with_changeovers_never_exceed_the_optimum_under_the_envelope_model() {
    let mut rng = Rng(0x5EED_00FE_E4E1_0BE5);
    let (mut checked, mut sharper) = (0, 0);
    for _ in 0..1000 {
        let paths = hole_instance(&mut rng, 3);
        let cell = [0.1 + rng.below(20) as f64 * 0.01, 0.1 + rng.below(20) as f64 * 0.01];
        let radii = [0.1 + rng.below(10) as f64 * 0.01, 0.1 + rng.below(10) as f64 * 0.01];
        let envelope = Envelope::new([5, 3, 1], [cell[0], cell[1], 1.0], [radii[0], radii[1], 0.5]).unwrap();
        let Some(optimum) = bfs_makespan_with(&paths, &|x, y| step_ok_envelope(&paths, x, y, 5, cell, radii)) else {
            continue;
        };
        let (plain, tight) = choice_bound(&paths, &CollisionModel::Envelope(envelope)).expect("coordinable pairs");
        assert!(tight <= optimum, "bound {tight} above the optimum {optimum} on {paths:?} {cell:?} {radii:?}");
        checked += 1;
        sharper += usize::from(tight > plain);
    }
    assert!(checked > 250, "too few solvable instances: {checked}");
    assert!(sharper > 80, "the change-overs sharpened only {sharper} bounds");
}

#[test]
fn the_combination_search_finds_and_proves_the_best_combination() {
    let mut rng = Rng(0xBADC_0FFE_E0DD_F00D);
    let (mut proven, mut raised) = (0, 0);
    for case in 0..300 {
        let rule = if case % 3 == 2 { StepRule::Strict } else { StepRule::Cell };
        let (a, b) = (hole_instance(&mut rng, 3), hole_instance(&mut rng, 3));
        let candidates: Vec<Vec<Vec<u32>>> = a.into_iter().zip(b).map(|(p, q)| vec![p, q]).collect();
        // The brute force: every combination's optimum (BFS), the least of them.
        let best = (0..8usize)
            .filter_map(|code| bfs_makespan(&(0..3).map(|r| candidates[r][(code >> r) & 1].clone()).collect(), rule))
            .min();
        if let Some(t) = best {
            let tables = pair_tables(&candidates, &rule.model(), &Stop::never()).unwrap();
            let root = ChoiceBounds::new(&candidates, &tables, &rule.model()).unavoidable_queues(&Stop::never());
            assert!(root <= t, "unavoidable queues bound {root} above the best {t} on {candidates:?}");
            raised += usize::from(
                root > candidates.iter().map(|c| c.iter().map(|p| p.len() - 1).min().unwrap()).max().unwrap(),
            );
        }
        for solver in [SolverKind::Exact, SolverKind::Auto] {
            let options = PlanOptions { solver, collision: rule.model(), ..PlanOptions::default() };
            match (plan_combinations(&candidates, &options), best) {
                (Ok(result), Some(t)) => {
                    let paths: Paths =
                        result.choice.iter().enumerate().map(|(r, &c)| candidates[r][c].clone()).collect();
                    check_coordination(&paths, &result.coordination.states, rule);
                    assert!(result.stats.proven_optimal, "not proven on {candidates:?}");
                    assert_eq!(
                        result.coordination.makespan(),
                        t,
                        "{solver:?} missed the best combination of {candidates:?}"
                    );
                    assert!(result.stats.lower_bound <= t);
                    proven += 1;
                }
                (Err(_), None) => {}
                (got, want) => panic!("{solver:?}: {got:?} but brute force {want:?} on {candidates:?}"),
            }
        }
    }
    assert!(proven > 300, "too few solved instances: {proven}");
    assert!(raised > 20, "the unavoidable queues raised only {raised} bounds");
}
