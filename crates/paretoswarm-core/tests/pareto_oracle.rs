//! Pareto fronts against a brute-force oracle: a label-setting search over (joint state,
//! time) layers that keeps, at each state and time, the nondominated partial arrival
//! vectors. The oracle and the checker read cells directly and share no code with the
//! core's fronts: they implement the cell and strict rules on their own.

use std::collections::{BTreeSet, HashMap};

use paretoswarm_core::collision::envelope::Envelope;
use paretoswarm_core::pareto::{
    dominates, min_sum_at_makespan, pareto_front, pareto_front_combinations, Approximation, FrontOptions, Point,
};
use paretoswarm_core::{CollisionModel, Stop};
mod common;
use common::{envelope_steps_collide, hole_instance, random_instance, Paths, Rng};

/// The oracle's own reading of the collision rules.
#[derive(Debug, Clone, Copy)]
enum Rule {
    Cell,
    Strict,
    /// Cells x + w·y of `cell` metres, the ellipse of `radii` (see `common`).
    Envelope {
        w: u32,
        cell: [f64; 2],
        radii: [f64; 2],
    },
}

impl Rule {
    fn of(strict: bool) -> Rule {
        if strict {
            Rule::Strict
        } else {
            Rule::Cell
        }
    }

    /// Robots a and b stepping (a0 → a1), (b0 → b1) collide.
    fn collide(self, (a0, a1): (u32, u32), (b0, b1): (u32, u32)) -> bool {
        let vertex = a1 == b1;
        let swap = a0 == b1 && a1 == b0 && a0 != a1;
        let follow = (a1 == b0 && b0 != b1) || (b1 == a0 && a0 != a1);
        match self {
            Rule::Cell => vertex || swap,
            Rule::Strict => vertex || swap || follow,
            Rule::Envelope { w, cell, radii } => envelope_steps_collide(w, cell, radii, (a0, a1), (b0, b1)),
        }
    }

    /// The core's model of the same rule.
    fn model(self) -> CollisionModel {
        match self {
            Rule::Cell => CollisionModel::Cell,
            Rule::Strict => CollisionModel::Strict,
            Rule::Envelope { w, cell, radii } => CollisionModel::Envelope(
                Envelope::new([w, w, 1], [cell[0], cell[1], 1.0], [radii[0], radii[1], 0.5]).unwrap(),
            ),
        }
    }
}

/// Every nondominated arrival vector, by layers t = 0..horizon over joint states.
fn oracle(paths: &Paths, rule: Rule, backing: bool) -> BTreeSet<Vec<usize>> {
    let n = paths.len();
    let horizon = 4 * paths.iter().map(Vec::len).sum::<usize>() + 8;
    let goal = |s: &[usize], r: usize| s[r] == paths[r].len() - 1;
    let start = vec![0usize; n];
    let first: Vec<Option<usize>> = (0..n).map(|r| goal(&start, r).then_some(0)).collect();
    let mut layer: HashMap<Vec<usize>, Vec<Vec<Option<usize>>>> = HashMap::from([(start, vec![first])]);
    let mut finals: Vec<Vec<usize>> = Vec::new();
    for t in 0..horizon {
        let mut next: HashMap<Vec<usize>, Vec<Vec<Option<usize>>>> = HashMap::new();
        for (state, labels) in &layer {
            if (0..n).all(|r| goal(state, r)) {
                finals.extend(labels.iter().map(|l| l.iter().map(|a| a.unwrap()).collect::<Vec<_>>()));
                continue;
            }
            let mut combos: Vec<Vec<usize>> = vec![Vec::new()];
            for r in 0..n {
                let deltas: &[i64] = if backing { &[-1, 0, 1] } else { &[0, 1] };
                combos = combos
                    .into_iter()
                    .flat_map(|c| {
                        deltas.iter().filter_map(move |&d| {
                            let y = state[r] as i64 + d;
                            (y >= 0 && (y as usize) < paths[r].len()).then(|| [c.clone(), vec![y as usize]].concat())
                        })
                    })
                    .collect();
            }
            for to in combos {
                let free = (0..n).all(|a| {
                    (a + 1..n).all(|b| {
                        let sa = (paths[a][state[a]], paths[a][to[a]]);
                        let sb = (paths[b][state[b]], paths[b][to[b]]);
                        !rule.collide(sa, sb)
                    })
                });
                if !free {
                    continue;
                }
                for l in labels {
                    let label: Vec<Option<usize>> = (0..n)
                        .map(|r| match (goal(&to, r), l[r]) {
                            (true, Some(a)) if to[r] == state[r] => Some(a),
                            (true, _) => Some(t + 1),
                            (false, _) => None,
                        })
                        .collect();
                    let here = next.entry(to.clone()).or_default();
                    let le = |x: &Vec<Option<usize>>, y: &Vec<Option<usize>>| {
                        x.iter().zip(y).all(|(p, q)| match (p, q) {
                            (Some(p), Some(q)) => p <= q,
                            _ => true,
                        })
                    };
                    if here.iter().any(|h| le(h, &label)) {
                        continue;
                    }
                    here.retain(|h| !le(&label, h));
                    here.push(label);
                }
            }
        }
        layer = next;
    }
    finals.iter().filter(|a| !finals.iter().any(|b| dominates(b, a))).cloned().collect()
}

/// Independent check of one point: schedules walk the paths from start to goal, by at
/// most one index a step (never back without backing up), the arrivals are right, and no
/// two robots collide.
fn check_point(paths: &Paths, rule: Rule, backing: bool, p: &Point) {
    let n = paths.len();
    assert_eq!((p.schedules.len(), p.arrivals.len()), (n, n), "one schedule and arrival per robot");
    let steps = p.schedules.iter().map(Vec::len).max().unwrap();
    let at = |r: usize, t: usize| p.schedules[r][t.min(p.schedules[r].len() - 1)] as usize;
    for (r, (s, path)) in p.schedules.iter().zip(paths).enumerate() {
        assert_eq!(s[0], 0, "robot {r} starts at its start");
        assert_eq!(*s.last().unwrap() as usize, path.len() - 1, "robot {r} ends at its goal");
        for w in s.windows(2) {
            let d = w[1] as i64 - w[0] as i64;
            assert!(d.abs() <= 1 && (backing || d >= 0), "robot {r} jumps or backs up: {s:?}");
        }
        let away = (0..steps).rev().find(|&t| at(r, t) != path.len() - 1).map_or(0, |t| t + 1);
        assert_eq!(p.arrivals[r], away, "robot {r}'s arrival");
    }
    for t in 0..steps {
        for a in 0..n {
            for b in a + 1..n {
                let sa = (paths[a][at(a, t)], paths[a][at(a, t + 1)]);
                let sb = (paths[b][at(b, t)], paths[b][at(b, t + 1)]);
                assert!(!rule.collide(sa, sb), "robots {a} and {b} collide at t = {t}");
                if t == 0 {
                    assert!(!rule.collide((sa.0, sa.0), (sb.0, sb.0)), "robots {a} and {b} start together");
                }
            }
        }
    }
}

fn vectors(points: &[Point]) -> BTreeSet<Vec<usize>> {
    points.iter().map(|p| p.arrivals.clone()).collect()
}

fn no_point_dominates_another(points: &[Point]) {
    for a in points {
        for b in points {
            assert!(!dominates(&a.arrivals, &b.arrivals), "{:?} dominates {:?}", a.arrivals, b.arrivals);
        }
    }
}

fn instances(seed: u64, count: usize) -> Vec<(Paths, bool)> {
    let mut rng = Rng(seed);
    (0..count)
        .map(|k| {
            let n = 2 + k % 3;
            let (w, len) = if n == 4 { (3, 4) } else { (4, 6) };
            (random_instance(&mut rng, n, w, len), k % 2 == 1)
        })
        .collect()
}

#[test]
fn pareto_fronts_without_backing_up_equal_the_oracle() {
    let options = FrontOptions { backing_up: false, ..FrontOptions::default() };
    for (k, (paths, strict)) in instances(0x9E37_79B9_7F4A_7C15, 300).into_iter().enumerate() {
        let front = pareto_front(&paths, &Rule::of(strict).model(), &options).unwrap();
        assert!(front.exact(), "instance {k}: {:?}", front.approximations);
        for p in &front.points {
            check_point(&paths, Rule::of(strict), false, p);
        }
        no_point_dominates_another(&front.points);
        assert_eq!(
            vectors(&front.points),
            oracle(&paths, Rule::of(strict), false),
            "instance {k}: {paths:?} strict={strict}"
        );
    }
}

#[test]
fn pareto_fronts_with_backing_up_equal_the_oracle() {
    let options = FrontOptions::default();
    let mut changed = 0;
    let cases = instances(0xD1B5_4A32_D192_ED03, 300);
    for (k, (paths, strict)) in cases.iter().enumerate() {
        let front = pareto_front(paths, &Rule::of(*strict).model(), &options).unwrap();
        assert!(front.exact(), "instance {k}: {:?}", front.approximations);
        for p in &front.points {
            check_point(paths, Rule::of(*strict), true, p);
        }
        no_point_dominates_another(&front.points);
        let expected = oracle(paths, Rule::of(*strict), true);
        assert_eq!(vectors(&front.points), expected, "instance {k}: {paths:?} strict={strict}");
        changed += usize::from(expected != oracle(paths, Rule::of(*strict), false));
    }
    // Backing up must matter somewhere, or this test would not exercise it.
    assert!(changed > 0, "backing up changed no front");
    eprintln!("backing up changed the front of {changed} of {} instances", cases.len());
}

#[test]
fn pareto_front_of_a_joint_space_too_large_is_the_forward_one_and_says_so() {
    let options = FrontOptions { joint_states: 0, ..FrontOptions::default() };
    let mut settled = 0;
    for (paths, strict) in instances(7, 60) {
        let front = pareto_front(&paths, &Rule::of(strict).model(), &options).unwrap();
        assert_eq!(vectors(&front.points), oracle(&paths, Rule::of(strict), false));
        // Unless every robot arrives at its path's length: then nothing can be earlier.
        let ideal: Vec<usize> = paths.iter().map(|p| p.len() - 1).collect();
        if front.points.len() == 1 && front.points[0].arrivals == ideal {
            assert!(front.exact(), "{:?}", front.approximations);
            assert_eq!(vectors(&front.points), oracle(&paths, Rule::of(strict), true));
            settled += 1;
        } else {
            assert_eq!(front.approximations, vec![Approximation::BackingUpNotSearched]);
        }
    }
    assert!(settled > 0 && settled < 60, "{settled} fronts at the ideal point");
}

#[test]
fn pareto_min_sum_at_the_minimal_makespan_is_on_the_oracle_front() {
    for backing in [false, true] {
        let options = FrontOptions { backing_up: backing, ..FrontOptions::default() };
        for (k, (paths, strict)) in instances(0xABCD_EF01, 200).into_iter().enumerate() {
            let front = oracle(&paths, Rule::of(strict), backing);
            let Some(m) = front.iter().map(|a| *a.iter().max().unwrap()).min() else {
                let none = min_sum_at_makespan(&paths, &Rule::of(strict).model(), 100, &options).unwrap();
                assert!(none.point.is_none(), "instance {k}: the oracle found no coordination");
                continue;
            };
            let best = min_sum_at_makespan(&paths, &Rule::of(strict).model(), m, &options).unwrap();
            assert!(best.proven, "instance {k}");
            let p = best.point.expect("a coordination of minimal makespan");
            check_point(&paths, Rule::of(strict), backing, &p);
            assert_eq!(p.makespan(), m);
            assert!(
                front.contains(&p.arrivals),
                "instance {k}: {:?} is not on the oracle's front {front:?}",
                p.arrivals
            );
            if m > 0 {
                let below = min_sum_at_makespan(&paths, &Rule::of(strict).model(), m - 1, &options).unwrap();
                assert!(below.point.is_none(), "instance {k}: nothing has a makespan below the minimum");
            }
        }
    }
}

#[test]
fn pareto_min_sum_at_the_minimal_makespan_through_one_hole_is_on_the_oracle_front() {
    // Robots crossing one hole both ways: the queues with change-over times prune there.
    let mut rng = Rng(0x401E_5EED_1234_9876);
    let mut checked = 0;
    for k in 0..150 {
        let (n, strict) = (3 + k % 2, k % 3 == 2);
        let paths = hole_instance(&mut rng, n);
        let options = FrontOptions { backing_up: false, ..FrontOptions::default() };
        let front = oracle(&paths, Rule::of(strict), false);
        let Some(m) = front.iter().map(|a| *a.iter().max().unwrap()).min() else { continue };
        let best = min_sum_at_makespan(&paths, &Rule::of(strict).model(), m, &options).unwrap();
        let p = best.point.expect("a coordination of minimal makespan");
        check_point(&paths, Rule::of(strict), false, &p);
        assert!(best.proven && p.makespan() == m && front.contains(&p.arrivals), "instance {k}: {paths:?}");
        let below = min_sum_at_makespan(&paths, &Rule::of(strict).model(), m - 1, &options).unwrap();
        assert!(below.point.is_none(), "instance {k}: nothing has a makespan below the minimum");
        checked += 1;
    }
    assert!(checked > 40, "too few solvable instances: {checked}");
}

#[test]
fn pareto_front_over_combinations_is_the_nondominated_union() {
    let mut rng = Rng(0x5151_7777);
    for k in 0..60 {
        let n = 2 + k % 2;
        let strict = k % 3 == 0;
        // two candidate paths per robot with the same start and goal
        let base = random_instance(&mut rng, n, 4, 5);
        let candidates: Vec<Paths> = base.iter().map(|p| vec![p.clone(), other_walk(&mut rng, p, 4)]).collect();
        let backing = k % 2 == 0;
        // every other instance starts from a seed combination (as the planner's would be)
        let seed_choice = (k % 4 < 2).then(|| vec![1; n]);
        let options = FrontOptions { backing_up: backing, seed_choice, ..FrontOptions::default() };
        let front = pareto_front_combinations(&candidates, &Rule::of(strict).model(), &options).unwrap();
        assert!(front.exact() && front.combinations_searched + front.combinations_skipped == 1 << n);
        let mut union: Vec<Vec<usize>> = Vec::new();
        for a in 0..2 {
            for b in 0..2 {
                for c in 0..if n == 3 { 2 } else { 1 } {
                    let choice = [a, b, c];
                    let paths: Paths = (0..n).map(|r| candidates[r][choice[r]].clone()).collect();
                    union.extend(oracle(&paths, Rule::of(strict), backing));
                }
            }
        }
        let expected: BTreeSet<Vec<usize>> =
            union.iter().filter(|a| !union.iter().any(|b| dominates(b, a))).cloned().collect();
        assert_eq!(vectors(&front.points), expected);
        for p in &front.points {
            let paths: Paths = (0..n).map(|r| candidates[r][p.choice[r]].clone()).collect();
            check_point(&paths, Rule::of(strict), backing, p);
        }
    }
}

/// Another simple walk from `p`'s start to its end on the w x w grid (found by random
/// tries), or `p` itself when none turns up.
fn other_walk(rng: &mut Rng, p: &[u32], w: u32) -> Vec<u32> {
    let (start, end) = (p[0], *p.last().unwrap());
    for _ in 0..500 {
        let mut walk = vec![start];
        while walk.len() < 10 && *walk.last().unwrap() != end {
            let cell = *walk.last().unwrap();
            let (x, y) = ((cell % w) as i32, (cell / w) as i32);
            let next: Vec<u32> = [(1, 0), (-1, 0), (0, 1), (0, -1)]
                .iter()
                .map(|&(dx, dy)| (x + dx, y + dy))
                .filter(|&(a, b)| a >= 0 && b >= 0 && a < w as i32 && b < w as i32)
                .map(|(a, b)| a as u32 + w * b as u32)
                .filter(|c| !walk.contains(c))
                .collect();
            if next.is_empty() {
                break;
            }
            walk.push(next[rng.below(next.len() as u64) as usize]);
        }
        if *walk.last().unwrap() == end && walk != p {
            return walk;
        }
    }
    p.to_vec()
}

/// n robots at distance d before one hole, their goals at distance d beyond it, each on
/// cells of its own otherwise.
fn funnel(n: usize, d: u32) -> Paths {
    let hole = 0;
    (0..n as u32)
        .map(|r| {
            let own = |k: u32| 1 + r * 2 * d + k;
            (0..d).map(own).chain([hole]).chain((d..2 * d).map(own)).collect()
        })
        .collect()
}

#[test]
fn pareto_front_of_a_symmetric_funnel_has_n_factorial_points() {
    for strict in [false, true] {
        for n in 1..=5usize {
            let paths = funnel(n, 3);
            let options = FrontOptions { backing_up: n <= 3, ..FrontOptions::default() };
            let front = pareto_front(&paths, &Rule::of(strict).model(), &options).unwrap();
            assert!(front.exact(), "{:?}", front.approximations);
            assert_eq!(front.points.len(), (1..=n).product::<usize>(), "n = {n}, strict = {strict}");
            no_point_dominates_another(&front.points);
            for p in &front.points {
                check_point(&paths, Rule::of(strict), n <= 3, p);
                // the k-th through the hole arrives k (strict: 2k) steps after the first
                let mut a = p.arrivals.clone();
                a.sort();
                let gap = if strict { 2 } else { 1 };
                assert_eq!(a, (0..n).map(|k| 6 + gap * k).collect::<Vec<_>>());
            }
        }
    }
}

#[test]
fn pareto_cap_on_points_says_when_it_is_reached() {
    let paths = funnel(4, 2);
    let options = FrontOptions { backing_up: false, max_points: 5, ..FrontOptions::default() };
    let front = pareto_front(&paths, &CollisionModel::Cell, &options).unwrap();
    assert_eq!(front.points.len(), 5);
    assert_eq!(front.approximations, vec![Approximation::CapReached]);
    let all = pareto_front(&paths, &CollisionModel::Cell, &FrontOptions { max_points: 24, ..options }).unwrap();
    assert!(all.exact() && all.points.len() == 24, "a cap equal to the front's size is not reached");
    let stop = Stop::never();
    stop.cancel();
    let stopped =
        pareto_front(&paths, &CollisionModel::Cell, &FrontOptions { stop, ..FrontOptions::default() }).unwrap();
    assert!(stopped.approximations.contains(&Approximation::Cancelled));
}

/// Random envelopes on a w x w plane: cells of 0.1–0.3 m, radii of 0.1–0.3 m, so that
/// robots in neighbouring and diagonal cells sometimes collide and sometimes do not.
fn envelope_rule(rng: &mut Rng, w: u32) -> Rule {
    let size = |rng: &mut Rng| 0.1 + rng.below(21) as f64 * 0.01;
    Rule::Envelope { w, cell: [size(rng), size(rng)], radii: [size(rng), size(rng)] }
}

#[test]
fn pareto_fronts_under_the_envelope_model_equal_the_oracle() {
    let mut rng = Rng(0xE4E1_0BE5_F20A_7001);
    let (mut checked, mut far_conflicts) = (0, 0);
    for k in 0..240 {
        let n = 2 + k % 2;
        let w = 4;
        let paths = random_instance(&mut rng, n, w, 5);
        let rule = envelope_rule(&mut rng, w);
        let backing = k % 3 == 0;
        let Ok(front) =
            pareto_front(&paths, &rule.model(), &FrontOptions { backing_up: backing, ..Default::default() })
        else {
            // The core refuses paths that collide at their start or goal; so must the rule.
            let ends = |r: usize| (paths[r][0], *paths[r].last().unwrap());
            let clash = (0..n).any(|a| {
                (a + 1..n).any(|b| {
                    let (sa, ga, sb, gb) = (ends(a).0, ends(a).1, ends(b).0, ends(b).1);
                    rule.collide((sa, sa), (sb, sb)) || rule.collide((ga, ga), (gb, gb))
                })
            });
            assert!(clash, "instance {k}: refused without a clash at the ends: {paths:?} {rule:?}");
            continue;
        };
        assert!(front.exact(), "instance {k}: {:?}", front.approximations);
        for p in &front.points {
            check_point(&paths, rule, backing, p);
        }
        no_point_dominates_another(&front.points);
        assert_eq!(vectors(&front.points), oracle(&paths, rule, backing), "instance {k}: {paths:?} {rule:?}");
        checked += 1;
        // Conflicts between different cells are what the envelope adds to the cell rule.
        far_conflicts += usize::from(oracle(&paths, Rule::Cell, backing) != vectors(&front.points));
    }
    assert!(checked > 100, "too few instances checked: {checked}");
    assert!(far_conflicts > 10, "the envelope changed only {far_conflicts} fronts");
}
