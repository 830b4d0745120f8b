//! Certificates of any flight given as piecewise polynomials (the `poly4d` form): the least
//! clearance between any two robots at any instant, the speed, acceleration and jerk
//! bounds, and containment in free space. Bounds, not samples: each comes from Bernstein
//! control points (the curve lies in their convex hull), tightened by subdivision until the
//! certified lower bound is within a tolerance of a value the flight attains.
//!
//! The clearance of two robots a, b at time t is |D(t)| with D = ((x_a − x_b)/r_xy,
//! (y_a − y_b)/r_xy, (z_a − z_b)/r_z) — the envelope of `execution/safety.py`, with the
//! radii already grown by the margin: below 1 the envelopes intersect. Over a window where
//! both robots fly one polynomial each, D is one polynomial of degree 7 whose Bernstein
//! coefficients are the differences of theirs; the distance from the origin to their
//! bounding box is a lower bound of |D| on the window (the convex hull property), |D| at
//! the window's ends an upper one. Branch and bound on windows (halving by de Casteljau)
//! closes the gap. Floating-point rounding of the conversions (about 1e-15 relative) is
//! covered by subtracting [`ROUNDING`] from every lower bound.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use super::bezier::{bounds, monomial_to_bernstein, restrict_monomial, split_half, COEFFS};
use crate::error::{invalid, Result};
use crate::stop::{Poll, Stop};

/// Slack for floating-point rounding taken off every certified lower bound (envelope
/// units) and added to every upper bound of a derivative (relative).
pub const ROUNDING: f64 = 1e-9;

/// One polynomial piece: `duration` seconds, monomial coefficients per axis (x, y, z) in
/// the piece's own time from 0, lowest degree first (metres, seconds).
#[derive(Debug, Clone, PartialEq)]
pub struct Piece {
    pub duration: f64,
    pub coeffs: [[f64; COEFFS]; 3],
}

impl Piece {
    /// A piece resting at `p` for `duration` seconds.
    pub fn hold(p: [f64; 3], duration: f64) -> Piece {
        let mut coeffs = [[0.0; COEFFS]; 3];
        for a in 0..3 {
            coeffs[a][0] = p[a];
        }
        Piece { duration, coeffs }
    }

    /// Position at local time t ∈ [0, duration].
    pub fn at(&self, t: f64) -> [f64; 3] {
        std::array::from_fn(|a| super::bezier::eval_monomial(&self.coeffs[a], t))
    }

    /// Bernstein control points per axis.
    pub fn bernstein(&self) -> [[f64; COEFFS]; 3] {
        std::array::from_fn(|a| monomial_to_bernstein(&self.coeffs[a], self.duration))
    }
}

/// One robot's flight: pieces flown back to back from `start` (seconds); the robot rests
/// at its first position before and at its last position after.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    pub start: f64,
    pub pieces: Vec<Piece>,
}

impl Trajectory {
    /// Time the last piece ends.
    pub fn end(&self) -> f64 {
        self.start + self.pieces.iter().map(|p| p.duration).sum::<f64>()
    }

    /// Position at absolute time t (held before the start and after the end).
    pub fn at(&self, t: f64) -> [f64; 3] {
        let mut t0 = self.start;
        for (k, p) in self.pieces.iter().enumerate() {
            if t <= t0 + p.duration || k + 1 == self.pieces.len() {
                return p.at((t - t0).clamp(0.0, p.duration));
            }
            t0 += p.duration;
        }
        [0.0; 3]
    }

    fn check(&self, r: usize) -> Result<()> {
        if self.pieces.is_empty() {
            return invalid(format!("robot {r}: a trajectory needs at least one piece"));
        }
        if !self.start.is_finite() {
            return invalid(format!("robot {r}: the start time must be finite"));
        }
        for (k, p) in self.pieces.iter().enumerate() {
            if !(p.duration.is_finite() && p.duration >= 0.0) {
                return invalid(format!("robot {r} piece {k}: the duration must be a finite number ≥ 0"));
            }
            if p.coeffs.iter().flatten().any(|c| !c.is_finite()) {
                return invalid(format!("robot {r} piece {k}: the coefficients must be finite"));
            }
        }
        Ok(())
    }

    /// Windows [t0, t1] (absolute seconds) with Bernstein control points, including the
    /// rest before `from` and after `until` when the flight starts later or ends earlier.
    fn windows(&self, from: f64, until: f64) -> Vec<Window> {
        let mut out = Vec::with_capacity(self.pieces.len() + 2);
        let first = self.pieces[0].at(0.0);
        if from < self.start {
            out.push(Window::rest(first, from, self.start));
        }
        let mut t0 = self.start;
        for p in &self.pieces {
            if p.duration > 0.0 {
                out.push(Window { t0, t1: t0 + p.duration, piece: Some(p.clone()), points: p.bernstein() });
            }
            t0 += p.duration;
        }
        let last = self.pieces.last().map(|p| p.at(p.duration)).unwrap_or(first);
        if until > t0 || out.is_empty() {
            out.push(Window::rest(last, t0, until.max(t0)));
        }
        out
    }
}

#[derive(Debug, Clone)]
struct Window {
    t0: f64,
    t1: f64,
    piece: Option<Piece>,
    points: [[f64; COEFFS]; 3],
}

impl Window {
    fn rest(p: [f64; 3], t0: f64, t1: f64) -> Window {
        Window { t0, t1, piece: None, points: std::array::from_fn(|a| [p[a]; COEFFS]) }
    }

    fn aabb(&self) -> [(f64, f64); 3] {
        std::array::from_fn(|a| bounds(&self.points[a]))
    }

    /// Control points over [s0, s1] ⊂ [t0, t1].
    fn restricted(&self, s0: f64, s1: f64) -> [[f64; COEFFS]; 3] {
        match &self.piece {
            None => self.points,
            Some(p) => std::array::from_fn(|a| {
                let q = restrict_monomial(&p.coeffs[a], s0 - self.t0, s1 - self.t0);
                monomial_to_bernstein(&q, 1.0)
            }),
        }
    }
}

/// The least clearance of a flight: a certified lower bound and a value attained (the pair
/// and instant), in envelope units.
#[derive(Debug, Clone, PartialEq)]
pub struct Clearance {
    /// No two robots come closer than this (certified).
    pub lower: f64,
    /// Robots `pair` are this close at `time` (attained: an upper bound of the least).
    pub upper: f64,
    pub pair: (usize, usize),
    pub time: f64,
    /// Windows examined by the branch and bound.
    pub windows: u64,
    /// True when the bound was closed to the tolerance; false when the stop came first (the
    /// lower bound is then still certified, only less tight).
    pub converged: bool,
}

/// Scaled per-axis gap between two boxes: the least |D| over points of the two.
fn box_gap(a: &[(f64, f64); 3], b: &[(f64, f64); 3], radii: [f64; 3]) -> f64 {
    (0..3)
        .map(|k| {
            let gap = (a[k].0 - b[k].1).max(b[k].0 - a[k].1).max(0.0) / radii[k];
            gap * gap
        })
        .sum::<f64>()
        .sqrt()
}

fn origin_gap(d: &[[f64; COEFFS]; 3]) -> f64 {
    d.iter()
        .map(|axis| {
            let (lo, hi) = bounds(axis);
            let gap = lo.max(-hi).max(0.0);
            gap * gap
        })
        .sum::<f64>()
        .sqrt()
}

fn norm_at_ends(d: &[[f64; COEFFS]; 3]) -> (f64, f64) {
    let n = |i: usize| (0..3).map(|a| d[a][i] * d[a][i]).sum::<f64>().sqrt();
    (n(0), n(COEFFS - 1))
}

struct Node {
    lower: f64,
    pair: (usize, usize),
    t0: f64,
    t1: f64,
    d: [[f64; COEFFS]; 3],
}

impl PartialEq for Node {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Node {}
impl PartialOrd for Node {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Node {
    // A min-heap on the lower bound, ties by pair and time (deterministic).
    fn cmp(&self, o: &Self) -> Ordering {
        o.lower.total_cmp(&self.lower).then_with(|| o.pair.cmp(&self.pair)).then_with(|| o.t0.total_cmp(&self.t0))
    }
}

/// The least clearance between any two of `flights` at any instant from the earliest start
/// to the latest end, for envelope `radii` (x/y, z; metres, grown by the margin), to within
/// `tolerance` envelope units. Pairs that never come within `cap` envelope units are not
/// examined (the result is then `cap` for both bounds when no pair does).
pub fn clearance(flights: &[Trajectory], radii: [f64; 2], tolerance: f64, cap: f64, stop: &Stop) -> Result<Clearance> {
    if !(radii[0] > 0.0 && radii[1] > 0.0 && radii.iter().all(|r| r.is_finite())) {
        return invalid(format!("envelope radii must be positive, got {radii:?}"));
    }
    for (r, f) in flights.iter().enumerate() {
        f.check(r)?;
    }
    let radii3 = [radii[0], radii[0], radii[1]];
    let from = flights.iter().map(|f| f.start).fold(f64::INFINITY, f64::min);
    let until = flights.iter().map(Trajectory::end).fold(f64::NEG_INFINITY, f64::max);
    let windows: Vec<Vec<Window>> = flights.iter().map(|f| f.windows(from, until)).collect();
    let boxes: Vec<Vec<[(f64, f64); 3]>> = windows.iter().map(|w| w.iter().map(Window::aabb).collect()).collect();
    let whole: Vec<[(f64, f64); 3]> = boxes
        .iter()
        .map(|b| {
            std::array::from_fn(|a| {
                b.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x[a].0), hi.max(x[a].1)))
            })
        })
        .collect();
    let mut best = Clearance { lower: cap, upper: cap, pair: (0, 0), time: from, windows: 0, converged: true };
    let mut heap = BinaryHeap::new();
    let mut poll = Poll::new(stop, 64);
    for a in 0..flights.len() {
        for b in a + 1..flights.len() {
            if box_gap(&whole[a], &whole[b], radii3) >= cap {
                continue;
            }
            // Two pointers over both robots' windows in time order.
            let (wa, wb) = (&windows[a], &windows[b]);
            let (mut i, mut j) = (0, 0);
            while i < wa.len() && j < wb.len() {
                let (s0, s1) = (wa[i].t0.max(wb[j].t0), wa[i].t1.min(wb[j].t1));
                if s1 >= s0 && box_gap(&boxes[a][i], &boxes[b][j], radii3) < cap {
                    let (pa, pb) = (wa[i].restricted(s0, s1), wb[j].restricted(s0, s1));
                    let d: [[f64; COEFFS]; 3] =
                        std::array::from_fn(|k| std::array::from_fn(|m| (pa[k][m] - pb[k][m]) / radii3[k]));
                    let lower = origin_gap(&d) - ROUNDING;
                    let (e0, e1) = norm_at_ends(&d);
                    let (value, time) = if e0 <= e1 { (e0, s0) } else { (e1, s1) };
                    if value < best.upper {
                        best.upper = value;
                        best.pair = (a, b);
                        best.time = time;
                    }
                    heap.push(Node { lower, pair: (a, b), t0: s0, t1: s1, d });
                }
                if wa[i].t1 < wb[j].t1 {
                    i += 1;
                } else {
                    j += 1;
                }
            }
        }
    }
    // Every window of every pair within the cap is in the heap: only now may the search stop
    // early (the least lower bound in the heap is then still certified).
    best.lower = best.upper;
    while let Some(node) = heap.pop() {
        best.windows += 1;
        if node.lower >= best.upper - tolerance {
            best.lower = node.lower.min(best.upper);
            return Ok(best);
        }
        if poll.expired() || node.t1 - node.t0 < 1e-9 {
            best.lower = node.lower.min(best.upper);
            best.converged = node.t1 - node.t0 < 1e-9;
            return Ok(best);
        }
        let mid = 0.5 * (node.t0 + node.t1);
        let halves: [([f64; COEFFS], [f64; COEFFS]); 3] = std::array::from_fn(|k| split_half(&node.d[k]));
        for (side, (t0, t1)) in [(node.t0, mid), (mid, node.t1)].into_iter().enumerate() {
            let d: [[f64; COEFFS]; 3] = std::array::from_fn(|k| if side == 0 { halves[k].0 } else { halves[k].1 });
            let (e0, e1) = norm_at_ends(&d);
            if e0.min(e1) < best.upper {
                best.upper = e0.min(e1);
                best.pair = node.pair;
                best.time = if e0 <= e1 { t0 } else { t1 };
            }
            heap.push(Node { lower: (origin_gap(&d) - ROUNDING).max(node.lower), pair: node.pair, t0, t1, d });
        }
    }
    best.lower = best.upper.min(cap);
    Ok(best)
}

/// Certified upper bounds of a flight's speed, acceleration and jerk: per piece halved
/// [`HALVINGS`] times (de Casteljau), the largest norm of a derivative control point of any
/// part (each part's derivative curve lies in the hull of its points), with the robot and
/// piece attaining each.
#[derive(Debug, Clone, PartialEq)]
pub struct DerivativeBounds {
    /// Per derivative order 1, 2, 3: (bound, robot, piece).
    pub max: [(f64, usize, usize); 3],
}

/// Halvings of each piece for [`derivative_bounds`]: 2^6 parts, a refinement of the
/// smoothing's parts, where the bound is within about 0.1 % of the true peak.
pub const HALVINGS: u32 = 6;

/// The derivative bounds of `flights` (see [`DerivativeBounds`]). Rest windows add nothing.
pub fn derivative_bounds(flights: &[Trajectory]) -> Result<DerivativeBounds> {
    let mut max = [(0.0, 0, 0); 3];
    for (r, f) in flights.iter().enumerate() {
        f.check(r)?;
        for (k, p) in f.pieces.iter().enumerate() {
            if p.duration <= 0.0 {
                continue;
            }
            for order in 1..=3 {
                // The derivative differentiated as a polynomial first, then bounded by its own
                // control points: differencing the position's control points and dividing by
                // the duration cubed would turn their rounding into noise on short pieces.
                let mut parts = vec![std::array::from_fn::<_, 3, _>(|a| {
                    monomial_to_bernstein(&differentiate(&p.coeffs[a], order), p.duration)
                })];
                for _ in 0..HALVINGS {
                    parts = parts
                        .iter()
                        .flat_map(|b: &[[f64; COEFFS]; 3]| {
                            let h: [([f64; COEFFS], [f64; COEFFS]); 3] = std::array::from_fn(|a| split_half(&b[a]));
                            [std::array::from_fn(|a| h[a].0), std::array::from_fn(|a| h[a].1)]
                        })
                        .collect();
                }
                for b in &parts {
                    for i in 0..COEFFS {
                        let norm = (0..3).map(|a| b[a][i] * b[a][i]).sum::<f64>().sqrt() * (1.0 + ROUNDING);
                        if norm > max[order - 1].0 {
                            max[order - 1] = (norm, r, k);
                        }
                    }
                }
            }
        }
    }
    Ok(DerivativeBounds { max })
}

/// Monomial coefficients of the `order`-th derivative (the top ones 0).
fn differentiate(c: &[f64; COEFFS], order: usize) -> [f64; COEFFS] {
    let mut out = *c;
    for _ in 0..order {
        out = std::array::from_fn(|k| if k + 1 < COEFFS { (k + 1) as f64 * out[k + 1] } else { 0.0 });
    }
    out
}

/// An axis-aligned box in metres, `lo` ≤ `hi` per axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    pub lo: [f64; 3],
    pub hi: [f64; 3],
}

impl Aabb {
    /// True when every control point of `points` lies inside (within `slack` metres).
    pub fn holds(&self, points: &[[f64; COEFFS]; 3], slack: f64) -> bool {
        (0..3).all(|a| points[a].iter().all(|&v| v >= self.lo[a] - slack && v <= self.hi[a] + slack))
    }
}

/// Where a flight may touch an obstacle: for every piece, the box of its control points
/// (grown by `clearance` metres) must cover free cells only — cells are the boxes of side
/// `cell` around the centres `origin + index · cell`; off the grid counts as blocked. A
/// piece whose box touches a blocked cell is halved (de Casteljau) up to `depth` times;
/// returns (robot, piece, absolute time) of the first that still does, or None (certified
/// free).
pub fn obstacle_contact(
    flights: &[Trajectory],
    blocked: &dyn Fn([i64; 3]) -> bool,
    cell: [f64; 3],
    origin: [f64; 3],
    clearance: f64,
    depth: u32,
) -> Result<Option<(usize, usize, f64)>> {
    for (r, f) in flights.iter().enumerate() {
        f.check(r)?;
        let mut t0 = f.start;
        for (k, p) in f.pieces.iter().enumerate() {
            if let Some(t) = first_contact(&p.bernstein(), t0, t0 + p.duration, blocked, cell, origin, clearance, depth)
            {
                return Ok(Some((r, k, t)));
            }
            t0 += p.duration;
        }
    }
    Ok(None)
}

#[allow(clippy::too_many_arguments)]
fn first_contact(
    b: &[[f64; COEFFS]; 3],
    t0: f64,
    t1: f64,
    blocked: &dyn Fn([i64; 3]) -> bool,
    cell: [f64; 3],
    origin: [f64; 3],
    clearance: f64,
    depth: u32,
) -> Option<f64> {
    let aabb: [(f64, f64); 3] = std::array::from_fn(|a| bounds(&b[a]));
    let range: [(i64, i64); 3] = std::array::from_fn(|a| {
        let lo = ((aabb[a].0 - clearance - origin[a]) / cell[a] + 0.5).floor() as i64;
        let hi = ((aabb[a].1 + clearance - origin[a]) / cell[a] + 0.5).floor() as i64;
        (lo, hi.max(lo))
    });
    let mut touches = false;
    'cells: for x in range[0].0..=range[0].1 {
        for y in range[1].0..=range[1].1 {
            for z in range[2].0..=range[2].1 {
                if blocked([x, y, z]) {
                    touches = true;
                    break 'cells;
                }
            }
        }
    }
    if !touches {
        return None;
    }
    if depth == 0 {
        return Some(t0);
    }
    let halves: [([f64; COEFFS], [f64; COEFFS]); 3] = std::array::from_fn(|a| split_half(&b[a]));
    let mid = 0.5 * (t0 + t1);
    let left = std::array::from_fn(|a| halves[a].0);
    let right = std::array::from_fn(|a| halves[a].1);
    first_contact(&left, t0, mid, blocked, cell, origin, clearance, depth - 1)
        .or_else(|| first_contact(&right, mid, t1, blocked, cell, origin, clearance, depth - 1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn traj() -> impl Strategy<Value = Trajectory> {
        (
            0.0f64..1.0,
            prop::collection::vec((0.2f64..1.5, prop::array::uniform3(prop::array::uniform8(-0.6f64..0.6))), 1..4),
        )
            .prop_map(|(start, pieces)| {
                let mut out = Vec::new();
                let mut at = [0.0; 3];
                for (d, mut c) in pieces {
                    for a in 0..3 {
                        // Chain the pieces (continuous position) and keep them small.
                        for (j, cj) in c[a].iter_mut().enumerate() {
                            *cj /= d.powi(j as i32);
                        }
                        c[a][0] = at[a];
                    }
                    let p = Piece { duration: d, coeffs: c };
                    at = p.at(d);
                    out.push(p);
                }
                Trajectory { start, pieces: out }
            })
    }

    fn sampled(flights: &[Trajectory], radii: [f64; 2]) -> f64 {
        let until = flights.iter().map(Trajectory::end).fold(0.0, f64::max);
        let mut best = f64::INFINITY;
        for k in 0..=4000 {
            let t = until * k as f64 / 4000.0;
            for a in 0..flights.len() {
                for b in a + 1..flights.len() {
                    let (p, q) = (flights[a].at(t), flights[b].at(t));
                    let r = [radii[0], radii[0], radii[1]];
                    let d = (0..3).map(|i| ((p[i] - q[i]) / r[i]).powi(2)).sum::<f64>().sqrt();
                    best = best.min(d);
                }
            }
        }
        best
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn the_certificate_is_never_above_dense_sampling(mut flights in prop::collection::vec(traj(), 2..4), shift in prop::array::uniform3(-0.4f64..0.4)) {
            for (r, f) in flights.iter_mut().enumerate() {
                for p in &mut f.pieces {
                    for a in 0..3 {
                        p.coeffs[a][0] += shift[a] * r as f64;
                    }
                }
            }
            let radii = [0.15, 0.3];
            let c = clearance(&flights, radii, 1e-4, 50.0, &Stop::never()).unwrap();
            let s = sampled(&flights, radii);
            prop_assert!(c.lower <= s + 1e-9, "certified {} above sampled {}", c.lower, s);
            prop_assert!(c.upper >= c.lower);
            // the attained value is attained
            let (p, q) = (flights[c.pair.0].at(c.time), flights[c.pair.1].at(c.time));
            let d = ((p[0]-q[0])/0.15).hypot((p[1]-q[1])/0.15).hypot((p[2]-q[2])/0.3);
            prop_assert!((d - c.upper).abs() < 1e-6, "{d} {}", c.upper);
            // and the gap is closed: sampling cannot find much less than the upper bound
            prop_assert!(c.upper <= s + 1e-4 + 1e-9 || c.upper - c.lower <= 1e-4 + 1e-9);
        }

        #[test]
        fn derivative_bounds_hold_against_sampling(flights in prop::collection::vec(traj(), 1..3)) {
            let b = derivative_bounds(&flights).unwrap();
            for f in &flights {
                for p in &f.pieces {
                    for k in 0..=200 {
                        let t = p.duration * k as f64 / 200.0;
                        let v: f64 = (0..3).map(|a| {
                            let d: f64 = (1..COEFFS).map(|j| j as f64 * p.coeffs[a][j] * t.powi(j as i32 - 1)).sum();
                            d * d
                        }).sum::<f64>().sqrt();
                        prop_assert!(v <= b.max[0].0 * (1.0 + 1e-9) + 1e-9);
                    }
                }
            }
        }
    }

    #[test]
    fn two_robots_crossing_meet_where_they_cross() {
        // a flies +x through the origin, b flies +y through it, half a second later.
        let line = |p0: [f64; 3], v: [f64; 3], d: f64| {
            let mut c = [[0.0; COEFFS]; 3];
            for a in 0..3 {
                c[a][0] = p0[a];
                c[a][1] = v[a];
            }
            Piece { duration: d, coeffs: c }
        };
        let a = Trajectory { start: 0.0, pieces: vec![line([-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 2.0)] };
        let b = Trajectory { start: 0.5, pieces: vec![line([0.0, -1.0, 0.0], [0.0, 1.0, 0.0], 2.0)] };
        let c = clearance(&[a, b], [0.15, 0.3], 1e-6, 100.0, &Stop::never()).unwrap();
        // |(t − 1, −(t − 1.5))| / 0.15 is least at t = 1.25: √(2·0.25²)/0.15.
        let want = (2.0f64 * 0.0625).sqrt() / 0.15;
        assert!((c.lower - want).abs() < 1e-5 && (c.time - 1.25).abs() < 1e-3, "{c:?}");
        assert!(c.converged);
    }

    #[test]
    fn obstacles_are_found_and_free_flight_is_certified() {
        let mut c = [[0.0; COEFFS]; 3];
        c[0][1] = 1.0; // x = t over 3 s: cells 0..3 along x
        let f = vec![Trajectory { start: 0.0, pieces: vec![Piece { duration: 3.0, coeffs: c }] }];
        let free = |_c: [i64; 3]| false;
        assert_eq!(obstacle_contact(&f, &free, [1.0; 3], [0.0; 3], 0.1, 8).unwrap(), None);
        let wall = |c: [i64; 3]| c[0] == 2;
        let hit = obstacle_contact(&f, &wall, [1.0; 3], [0.0; 3], 0.1, 8).unwrap().unwrap();
        assert!(hit.2 > 1.3 && hit.2 < 1.5, "{hit:?}");
    }
}
