//! One robot's smooth flight for given move durations: a second-order cone program over
//! the Bézier control points of its degree-7 pieces (solved by Clarabel), as Hönig et al.
//! ("Trajectory Planning for Quadrotor Swarms", IEEE T-RO 2018, §V) refine a discrete plan
//! per robot in safe corridors — here with the corridor as an axis-aligned box per move,
//! and speed, acceleration and jerk bounded by norm balls around the derivative control
//! points, so that every constraint holds for the whole curve (convex hull property), not
//! at samples.
//!
//! Pieces join with continuous position, velocity, acceleration and jerk; the flight
//! starts and ends at rest, and rests (all derivatives zero) at the cell centre of every
//! visit marked as a rest. The objective is the integral of the squared jerk.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SecondOrderConeT, SolverStatus, SupportedConeT,
    ZeroConeT,
};

use super::bezier::{binomial, COEFFS, DEGREE};
use super::certify::Aabb;
use super::Limits;
use crate::error::{Error, Result};
use crate::stop::Stop;

/// The norm balls are imposed this fraction inside the limits, so that the solver's
/// tolerance cannot carry a derivative past them; the result is checked afterwards.
const INSET: f64 = 1e-6;

/// Equal parts of a piece on which the limits are imposed (a power of two, so that the
/// certificate's halvings refine them). The cones are most of the program; 2 parts solve in
/// less than half the time, but oval20's flight was 12 % slower with them (25.3 s, not 22.6).
pub const SUBDIVISIONS: usize = 4;

/// Per part j of [0, 1] split in `SUBDIVISIONS`, the matrix taking a degree-7 curve's
/// control points to those of the part (re-parametrised to [0, 1]).
fn restriction_matrices() -> Vec<[[f64; COEFFS]; COEFFS]> {
    use super::bezier::{bernstein_to_monomial, monomial_to_bernstein, restrict_monomial};
    (0..SUBDIVISIONS)
        .map(|j| {
            let (u0, u1) = (j as f64 / SUBDIVISIONS as f64, (j + 1) as f64 / SUBDIVISIONS as f64);
            let mut m = [[0.0; COEFFS]; COEFFS];
            for col in 0..COEFFS {
                let mut unit = [0.0; COEFFS];
                unit[col] = 1.0;
                let part = monomial_to_bernstein(&restrict_monomial(&bernstein_to_monomial(&unit, 1.0), u0, u1), 1.0);
                for (row, v) in part.iter().enumerate() {
                    m[row][col] = *v;
                }
            }
            m
        })
        .collect()
}

/// A norm-ball constraint: its radius and, per axis, the sparse row of the vector inside.
type ConeRows = (f64, [Vec<(usize, f64)>; 3]);

/// One robot's smoothing problem. `points[k]` is visit k's cell centre (metres);
/// `durations[k]` and `boxes[k]` belong to move k (visit k to k + 1); `rest[k]` marks
/// visits where the flight rests (the first and the last always do).
pub struct SmoothInput<'a> {
    pub points: &'a [[f64; 3]],
    pub durations: &'a [f64],
    pub boxes: &'a [Aabb],
    pub rest: &'a [bool],
    pub limits: &'a Limits,
}

/// Per move the Bézier control points (3 axes × 8) of the smooth flight, and the
/// refinement that solved its program (`refinement`, or `Full` where a loose one stalled);
/// or why there are none.
pub fn smooth(
    input: &SmoothInput,
    stop: &Stop,
    refinement: Refinement,
) -> Result<(Vec<[[f64; COEFFS]; 3]>, Refinement)> {
    let m = input.durations.len();
    let var = |k: usize, i: usize, a: usize| (k * COEFFS + i) * 3 + a;
    let n = m * COEFFS * 3;
    let mut eq: Vec<(Vec<(usize, f64)>, f64)> = Vec::new();
    let mut ineq: Vec<(Vec<(usize, f64)>, f64)> = Vec::new();
    // Rest: the first four (last four) control points of a piece at the point.
    for (k, &resting) in input.rest.iter().enumerate() {
        if !resting {
            continue;
        }
        let p = input.points[k];
        for a in 0..3 {
            if k < m {
                for i in 0..4 {
                    eq.push((vec![(var(k, i, a), 1.0)], p[a]));
                }
            }
            if k > 0 {
                for i in COEFFS - 4..COEFFS {
                    eq.push((vec![(var(k - 1, i, a), 1.0)], p[a]));
                }
            }
        }
    }
    // Continuity of the r-th derivative at free junctions: Δ^r at the end of piece k over
    // d_k^r equals Δ^r at the start of piece k + 1 over d_{k+1}^r (scaled by d_k^r d_{k+1}^r).
    for k in 0..m.saturating_sub(1) {
        if input.rest[k + 1] {
            continue;
        }
        let (d0, d1) = (input.durations[k], input.durations[k + 1]);
        for a in 0..3 {
            for r in 0..4 {
                let mut row = Vec::new();
                for j in 0..=r {
                    let c = binomial(r, j) * if (r - j) % 2 == 0 { 1.0 } else { -1.0 };
                    // end of piece k: Σ_j (−1)^{r−j} C(r, j) P_{7−r+j}
                    row.push((var(k, DEGREE - r + j, a), c * d1.powi(r as i32)));
                    // start of piece k + 1: Σ_j (−1)^{r−j} C(r, j) P_j
                    row.push((var(k + 1, j, a), -c * d0.powi(r as i32)));
                }
                eq.push((row, 0.0));
            }
        }
    }
    // Corridors: every control point inside its move's box (an equality where the box is
    // flat along an axis). Boxes are not inset: a corner of two segments must be reachable
    // exactly; the caller clamps the solution into the boxes.
    for (k, b) in input.boxes.iter().enumerate() {
        for a in 0..3 {
            let (lo, hi) = (b.lo[a], b.hi[a]);
            for i in 0..COEFFS {
                if input.rest[k] && i < 4 || input.rest[k + 1] && i >= COEFFS - 4 {
                    continue; // fixed at a centre, inside the box
                }
                if hi - lo <= 1e-12 {
                    eq.push((vec![(var(k, i, a), 1.0)], 0.5 * (lo + hi)));
                } else {
                    ineq.push((vec![(var(k, i, a), 1.0)], hi));
                    ineq.push((vec![(var(k, i, a), -1.0)], -lo));
                }
            }
        }
    }
    // Limits: on each of SUBDIVISIONS equal parts of a piece, ‖n!/(n−r)!/(d h)^r Δ^r Q_i‖ ≤
    // limit for the part's own control points Q = R P (de Casteljau is linear in P), as
    // second-order cones — tighter than the whole piece's points, and what the certificate
    // checks (it halves further).
    let parts = restriction_matrices();
    let h = 1.0 / SUBDIVISIONS as f64;
    let mut cones_rows: Vec<ConeRows> = Vec::new();
    let bounds = [input.limits.v_max, input.limits.a_max, input.limits.j_max];
    for (k, &d) in input.durations.iter().enumerate() {
        for (order, &limit) in bounds.iter().enumerate() {
            let r = order + 1;
            let factor: f64 = (0..r).map(|l| (DEGREE - l) as f64 / (d * h)).product();
            for part in &parts {
                // The first point of a part is the derivative where it starts: the one
                // before's last point (or the piece before's, the derivatives being
                // continuous there), or zero at a rest, so its cone would be a duplicate.
                for i in 1..COEFFS - r {
                    // Σ_j (−1)^{r−j} C(r, j) Q_{i+j}, Q_m = Σ_c part[m][c] P_c
                    let mut coeff = [0.0; COEFFS];
                    for j in 0..=r {
                        let c = binomial(r, j) * if (r - j) % 2 == 0 { 1.0 } else { -1.0 };
                        for (col, v) in coeff.iter_mut().enumerate() {
                            *v += c * part[i + j][col];
                        }
                    }
                    let axes = std::array::from_fn(|a| {
                        coeff
                            .iter()
                            .enumerate()
                            .filter(|(_, v)| v.abs() > 1e-14)
                            .map(|(col, v)| (var(k, col, a), v * factor))
                            .collect()
                    });
                    cones_rows.push((limit * (1.0 - INSET), axes));
                }
            }
        }
    }
    let (p, q) = jerk_objective(input.durations, n, var);
    // Assemble A x + s = b with cones: zero (equalities), nonnegative, then the SOCs.
    let (mut ri, mut ci, mut vi, mut b) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut row = 0;
    for (terms, rhs) in eq.iter().chain(ineq.iter()) {
        for &(c, v) in terms {
            ri.push(row);
            ci.push(c);
            vi.push(v);
        }
        b.push(*rhs);
        row += 1;
    }
    for (limit, axes) in &cones_rows {
        b.push(*limit);
        row += 1;
        for axis in axes {
            for &(c, v) in axis {
                ri.push(row);
                ci.push(c);
                vi.push(-v);
            }
            b.push(0.0);
            row += 1;
        }
    }
    let a = CscMatrix::new_from_triplets(row, n, ri, ci, vi);
    let mut cones: Vec<SupportedConeT<f64>> = vec![ZeroConeT(eq.len()), NonnegativeConeT(ineq.len())];
    cones.extend(std::iter::repeat_n(SecondOrderConeT(4), cones_rows.len()));
    // A loose program that stalls is solved again with full refinement.
    let (mut status, mut x, mut used) = (SolverStatus::Unsolved, Vec::new(), refinement);
    let tries: &[Refinement] = match refinement {
        Refinement::Loose => &[Refinement::Loose, Refinement::Full],
        Refinement::Full => &[Refinement::Full],
    };
    for &refinement in tries {
        let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings(refinement, stop)?)
            .map_err(|e| Error::InvalidInput(format!("the smoothing program could not be set up: {e:?}")))?;
        solver.solve();
        (status, used) = (solver.solution.status, refinement);
        x = std::mem::take(&mut solver.solution.x);
        if !matches!(status, SolverStatus::NumericalError | SolverStatus::InsufficientProgress) {
            break;
        }
    }
    match status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {}
        SolverStatus::MaxTime => return Err(Error::LimitReached("smoothing reached the time limit".into())),
        other => return Err(Error::NoSolution(format!("no smooth flight for these durations ({other:?})"))),
    }
    Ok(((0..m).map(|k| std::array::from_fn(|a| std::array::from_fn(|i| x[var(k, i, a)]))).collect(), used))
}

/// How far each of the solver's KKT solves is refined (iterative refinement). On room 50
/// a third of the solver's time went to refining solves to 1e-13; one step refines the
/// generated rooms 8-18 % sooner to flights within 0.2 % (which drones end up smoothed
/// moves with the last digits: docs/flight.md). A loose program that stalls, or whose
/// result fails its corridor and limit checks, is solved again in full.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refinement {
    /// One step.
    Loose,
    /// Clarabel's default: up to ten steps, to 1e-13 relative.
    Full,
}

/// The solver's settings for `refinement`, with the time `stop` leaves.
fn settings(refinement: Refinement, stop: &Stop) -> Result<clarabel::solver::DefaultSettings<f64>> {
    let steps = match refinement {
        Refinement::Loose => 1,
        Refinement::Full => 10,
    };
    let mut settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(100)
        // faer's supernodal LDLᵀ, not QDLDL: these programs mix metres with third
        // differences of 1e-5 m, and with QDLDL a room of 50 drones ended 25 of 339
        // programs in a numerical error and only one fully solved (faer: none, 57), so
        // fewer robots were smoothed; rooms refined 7–13 % sooner and 0.3–2 % quicker
        // flights (docs/flight.md). One thread: the robots are solved in parallel already,
        // and a sequential factorisation keeps the result the same on every machine.
        .direct_solve_method("faer".to_string())
        .max_threads(1)
        .iterative_refinement_max_iter(steps)
        .build()
        .map_err(|e| Error::InvalidInput(format!("{e:?}")))?;
    if let Some(left) = stop.remaining() {
        settings.time_limit = left.as_secs_f64().max(1e-3);
    }
    Ok(settings)
}

/// Per piece, the least factor its duration could be scaled by and keep the limits as the
/// program imposes them (the control points of its `SUBDIVISIONS` parts): the largest of
/// `(bound_r / limit_r)^(1/r)` over speed, acceleration and jerk (scaling a piece's time by
/// s scales its r-th derivative by s^−r). Below 1 the piece has time to spare.
pub fn usage(points: &[[[f64; COEFFS]; 3]], durations: &[f64], limits: &Limits) -> Vec<f64> {
    let parts = restriction_matrices();
    let bounds = [limits.v_max, limits.a_max, limits.j_max];
    let h = 1.0 / SUBDIVISIONS as f64;
    points
        .iter()
        .zip(durations)
        .map(|(p, &d)| {
            let mut worst = 0.0f64;
            for part in &parts {
                // The part's own control points, per axis.
                let q: [[f64; COEFFS]; 3] = std::array::from_fn(|a| {
                    std::array::from_fn(|row| (0..COEFFS).map(|c| part[row][c] * p[a][c]).sum())
                });
                for (order, &limit) in bounds.iter().enumerate() {
                    let r = order + 1;
                    let factor: f64 = (0..r).map(|l| (DEGREE - l) as f64 / (d * h)).product();
                    for i in 0..COEFFS - r {
                        let norm = (0..3)
                            .map(|a| {
                                let diff: f64 = (0..=r)
                                    .map(|j| {
                                        let sign = if (r - j) % 2 == 0 { 1.0 } else { -1.0 };
                                        sign * binomial(r, j) * q[a][i + j]
                                    })
                                    .sum();
                                (diff * factor).powi(2)
                            })
                            .sum::<f64>()
                            .sqrt();
                        worst = worst.max((norm / limit).powf(1.0 / r as f64));
                    }
                }
            }
            worst
        })
        .collect()
}

/// ∫ ‖x'''(t)‖² dt over every piece, as an upper-triangular P (and zero q), scaled so its
/// largest entry is about 1. Per piece of d seconds: d^{−5} (n!/(n−3)!)² Σ Δ³P_i·Δ³P_j G_ij
/// with G the Gram matrix of the degree-4 Bernstein basis, C(4,i)C(4,j)/(9 C(8,i+j)).
fn jerk_objective(
    durations: &[f64],
    n: usize,
    var: impl Fn(usize, usize, usize) -> usize,
) -> (CscMatrix<f64>, Vec<f64>) {
    let deg = DEGREE - 3;
    let gram =
        |i: usize, j: usize| binomial(deg, i) * binomial(deg, j) / ((2 * deg + 1) as f64 * binomial(2 * deg, i + j));
    let diff3 = [-1.0, 3.0, -3.0, 1.0];
    let mut entries: std::collections::BTreeMap<(usize, usize), f64> = std::collections::BTreeMap::new();
    let scale_ref = durations.iter().cloned().fold(f64::INFINITY, f64::min).max(1e-3);
    for (k, &d) in durations.iter().enumerate() {
        let w = 210.0f64.powi(2) * (scale_ref / d).powi(5);
        for i in 0..=deg {
            for j in 0..=deg {
                let g = w * gram(i, j);
                for (u, cu) in diff3.iter().enumerate() {
                    for (v, cv) in diff3.iter().enumerate() {
                        for a in 0..3 {
                            let (r, c) = (var(k, i + u, a), var(k, j + v, a));
                            if r <= c {
                                *entries.entry((r, c)).or_insert(0.0) += g * cu * cv;
                            }
                        }
                    }
                }
            }
        }
    }
    let largest = entries.values().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
    let (mut ri, mut ci, mut vi) = (Vec::new(), Vec::new(), Vec::new());
    for ((r, c), v) in entries {
        ri.push(r);
        ci.push(c);
        vi.push(v / largest);
    }
    (CscMatrix::new_from_triplets(n, n, ri, ci, vi), vec![0.0; n])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn straight(n: usize, d: f64) -> (Vec<[f64; 3]>, Vec<f64>, Vec<Aabb>, Vec<bool>) {
        let points: Vec<[f64; 3]> = (0..=n).map(|k| [0.5 * k as f64, 0.0, 1.0]).collect();
        let boxes = (0..n)
            .map(|k| Aabb { lo: [0.5 * k as f64 - 0.1, -0.1, 0.9], hi: [0.5 * (k + 1) as f64 + 0.1, 0.1, 1.1] })
            .collect();
        let rest = (0..=n).map(|k| k == 0 || k == n).collect();
        (points, vec![d; n], boxes, rest)
    }

    #[test]
    fn a_straight_run_with_time_to_spare_is_smoothed_within_its_limits() {
        let (points, durations, boxes, rest) = straight(5, 1.0);
        let limits = Limits { v_max: 1.0, a_max: 2.0, j_max: 10.0 };
        let input = SmoothInput { points: &points, durations: &durations, boxes: &boxes, rest: &rest, limits: &limits };
        let out = smooth(&input, &Stop::never(), Refinement::Full).unwrap().0;
        assert_eq!(out.len(), 5);
        for (p, b) in out.iter().zip(&boxes) {
            assert!(b.holds(p, 1e-9));
        }
        assert!((out[4][0][7] - 2.5).abs() < 1e-9);
    }

    #[test]
    fn usage_is_one_at_the_limits_and_scales_with_time() {
        let (points, durations, boxes, rest) = straight(5, 1.0);
        let limits = Limits { v_max: 1.0, a_max: 2.0, j_max: 10.0 };
        let input = SmoothInput { points: &points, durations: &durations, boxes: &boxes, rest: &rest, limits: &limits };
        let out = smooth(&input, &Stop::never(), Refinement::Full).unwrap().0;
        let used = usage(&out, &durations, &limits);
        // within the limits the program imposed (less its inset), some time to spare
        assert!(used.iter().all(|&u| u <= 1.0 + 1e-6 && u > 0.0), "{used:?}");
        // the same control points over twice the time use half the speed: usage halves at
        // least (the acceleration's and jerk's roots shrink as 1/2 too)
        let slower: Vec<f64> = durations.iter().map(|d| 2.0 * d).collect();
        for (a, b) in usage(&out, &slower, &limits).iter().zip(&used) {
            assert!((a - 0.5 * b).abs() < 1e-9, "{a} {b}");
        }
    }

    #[test]
    fn at_the_least_time_it_has_a_solution_for_the_flight_keeps_its_limits_at_every_point() {
        // The cones of the parts' first points are left out as duplicates: at the least
        // time a run is feasible in, the limits bind, and every point — those included —
        // keeps them.
        let limits = Limits { v_max: 1.0, a_max: 2.0, j_max: 10.0 };
        let (points, _, _, rest) = straight(4, 1.0);
        let boxes: Vec<Aabb> = (0..4)
            .map(|k| Aabb { lo: [0.5 * k as f64 - 0.3, -0.3, 0.7], hi: [0.5 * (k + 1) as f64 + 0.3, 0.3, 1.3] })
            .collect();
        let solve = |d: f64| {
            let durations = vec![d; 4];
            let input =
                SmoothInput { points: &points, durations: &durations, boxes: &boxes, rest: &rest, limits: &limits };
            smooth(&input, &Stop::never(), Refinement::Full).ok().map(|(p, _)| usage(&p, &durations, &limits))
        };
        let (mut lo, mut hi) = (0.1, 2.0);
        assert!(solve(lo).is_none() && solve(hi).is_some());
        for _ in 0..14 {
            let mid = 0.5 * (lo + hi);
            if solve(mid).is_some() {
                hi = mid
            } else {
                lo = mid
            }
        }
        let used = solve(hi).unwrap();
        let worst = used.iter().cloned().fold(0.0, f64::max);
        assert!(worst <= 1.0 + 1e-6 && worst > 0.98, "{used:?}");
    }

    #[test]
    fn too_little_time_has_no_smooth_flight() {
        let (points, durations, boxes, rest) = straight(2, 0.1);
        let limits = Limits { v_max: 1.0, a_max: 2.0, j_max: 10.0 };
        let input = SmoothInput { points: &points, durations: &durations, boxes: &boxes, rest: &rest, limits: &limits };
        for refinement in [Refinement::Loose, Refinement::Full] {
            assert!(matches!(smooth(&input, &Stop::never(), refinement), Err(Error::NoSolution(_))));
        }
    }
}

#[cfg(test)]
mod corner_tests {
    use super::*;

    #[test]
    fn a_corner_is_cut_inside_the_two_corridors() {
        // (0,0) → (0.5,0) → (0.5,0.5): boxes of the two cells each, ±0.2 across.
        let points = vec![[0.0, 0.0, 1.0], [0.5, 0.0, 1.0], [0.5, 0.5, 1.0]];
        let boxes = vec![
            Aabb { lo: [-0.2, -0.2, 0.8], hi: [0.7, 0.2, 1.2] },
            Aabb { lo: [0.3, -0.2, 0.8], hi: [0.7, 0.7, 1.2] },
        ];
        let rest = vec![true, false, true];
        let limits = Limits { v_max: 1.0, a_max: 2.0, j_max: 10.0 };
        for d in [3.0, 2.0, 1.5, 1.2] {
            let durations = vec![d, d];
            let input =
                SmoothInput { points: &points, durations: &durations, boxes: &boxes, rest: &rest, limits: &limits };
            for refinement in [Refinement::Loose, Refinement::Full] {
                let out = smooth(&input, &Stop::never(), refinement);
                assert!(out.is_ok(), "{d} {refinement:?}: {out:?}");
            }
        }
    }
}

#[cfg(test)]
mod scale_tests {
    use super::*;

    /// A staircase of `moves` 0.2 m cells from `at`, in corridors half a cell wider.
    fn staircase(at: [f64; 3], moves: usize) -> (Vec<[f64; 3]>, Vec<Aabb>) {
        let mut points = vec![at];
        for k in 0..moves {
            let mut p = points[k];
            p[k % 2] += 0.2;
            points.push(p);
        }
        let boxes = points
            .windows(2)
            .map(|w| Aabb {
                lo: std::array::from_fn(|a| w[0][a].min(w[1][a]) - 0.1),
                hi: std::array::from_fn(|a| w[0][a].max(w[1][a]) + 0.1),
            })
            .collect();
        (points, boxes)
    }

    /// In a room's own coordinates the jerk's third differences (1e-5 m) sit beside metres:
    /// a factorisation that loses them ends such a block in a numerical error (QDLDL did
    /// here) although it is solved at the origin.
    #[test]
    fn a_long_block_is_smoothed_alike_at_the_origin_and_across_a_room() {
        let limits = Limits { v_max: 1.0, a_max: 2.0, j_max: 10.0 };
        let moves = 40;
        let durations = vec![0.5; moves];
        let rest: Vec<bool> = (0..=moves).map(|k| k == 0 || k == moves).collect();
        let solve = |at: [f64; 3], refinement: Refinement| {
            let (points, boxes) = staircase(at, moves);
            let input =
                SmoothInput { points: &points, durations: &durations, boxes: &boxes, rest: &rest, limits: &limits };
            let out = smooth(&input, &Stop::never(), refinement).expect("a smooth flight").0;
            assert!(out.iter().zip(&boxes).all(|(p, b)| b.holds(p, 1e-9)));
            assert!(usage(&out, &durations, &limits).iter().all(|&u| u <= 1.0 + 1e-6));
            out
        };
        let near = solve([0.1, 0.1, 1.0], Refinement::Full);
        let far = solve([7.1, 3.1, 2.5], Refinement::Full);
        let loose = solve([7.1, 3.1, 2.5], Refinement::Loose);
        // as smooth (the objective is flat enough that the curves themselves differ by
        // the solver's tolerance)
        let var = |k: usize, i: usize, a: usize| (k * COEFFS + i) * 3 + a;
        let (p, _) = jerk_objective(&durations, moves * COEFFS * 3, var);
        let jerk = |x: &[[[f64; COEFFS]; 3]]| {
            let flat: Vec<f64> = (0..moves * COEFFS * 3).map(|v| x[v / 24][v % 3][(v / 3) % COEFFS]).collect();
            let mut total = 0.0;
            for c in 0..p.n {
                for idx in p.colptr[c]..p.colptr[c + 1] {
                    let r = p.rowval[idx];
                    total += p.nzval[idx] * flat[r] * flat[c] * if r == c { 1.0 } else { 2.0 };
                }
            }
            total
        };
        let (a, b, c) = (jerk(&near), jerk(&far), jerk(&loose));
        assert!((a - b).abs() <= 1e-2 * a, "{a} {b}");
        assert!((a - c).abs() <= 1e-2 * a, "loosely refined: {a} {c}");
    }
}
