//! Queues with change-over times: the bottleneck bound of
//! [`crate::coordination::bottleneck`], made to see which way robots cross.
//!
//! The unit queue lets robots pass a cell one step apart. Two robots that cross a one-cell
//! hole in opposite directions need more: the second may step into the hole only once the
//! first has cleared the cell in front of it (three steps apart under the cell model, where
//! they may not swap nor share a cell). At the one hole of the seed's `oval20` map, crossed
//! both ways, that is the gap between the unit queue's bound (47 for 8 drones) and the
//! optimum (49); the pairwise tables cannot see it either, as each pair alone has room.
//!
//! The event of robot r at cell c (its last visit, index i_r) is φ_r, the first time r is
//! past c (at index i_r + 1). It is well defined with backing up too: φ_r ≥ i_r + 1, and
//! from φ_r on r needs |P_r| − 2 − i_r more steps, its tail. Two robots are never past their
//! cells for the first time in one step unless their pair space allows it, and if
//! φ_a < φ_b then φ_b − φ_a ≥ s(a, b), the change-over time: the fewest steps, in the pair's
//! coordination space, from any state that a has just reached by stepping past c while b
//! is not past c, to one where b is past c. Every joint coordination seen through a pair
//! is a coordination of the pair, so for every joint coordination the events meet these
//! gaps: the least max_r (φ_r + tail_r) over orders with the gaps between consecutive
//! robots (a single machine with release times, due dates and sequence-dependent set-ups,
//! 1 | r_j, s_ij | L_max) bounds its makespan from below. It is solved exactly by dynamic
//! programming over subsets, explored depth first: for up to [`MAX_QUEUE`] robots where it
//! runs for every choice of a search, up to [`MAX_LONG_QUEUE`] where it runs once; of a
//! longer queue the most pressing are kept (any subset gives a lower bound).

use std::collections::BinaryHeap;

use crate::collision::CollisionModel;
use crate::coordination::bottleneck::schedule_bound;
use crate::coordination::projection::PairSpace;
use crate::search::astar::Path;

/// A change-over that no coordination of the pair allows (that order cannot happen).
pub const NEVER: u32 = u32::MAX / 4;

/// The longest queue solved exactly for every choice of a search (at most 2^k·k states per
/// makespan tried)...
pub const MAX_QUEUE: usize = 8;
/// ... and once per search, for the bound of all combinations (16 robots: a million
/// states, 4 MB, a few tenths of a second at most).
pub const MAX_LONG_QUEUE: usize = 16;

/// States (set served, last served) one [`queue_bound`] visits at most over all the
/// makespans it tries (about a tenth of a second; the queues that prove the seed's oval20
/// instances take a few thousand): past it, a makespan not yet decided
/// counts as met, which only lowers the bound. Work, not time, so that the bound, and the
/// search it steers, is the same on every machine.
pub const MAX_QUEUE_WORK: u64 = 1 << 20;

/// Breadth-first levels searched for a change-over before its level so far is returned (a
/// lower bound: every state nearer was searched).
const MAX_LEVELS: u32 = 64;

/// One robot of a queue: it is past the cell no earlier than `release` and needs `tail`
/// more steps from then on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Job {
    pub release: u32,
    pub tail: u32,
}

/// Robot a (rows of `space` when `a_rows`, else columns) and robot b, with their paths and
/// the indices of the shared cell on each.
pub struct Crossing<'a> {
    pub space: &'a PairSpace,
    pub a_rows: bool,
    pub a: &'a Path,
    pub b: &'a Path,
    pub ia: u32,
    pub ib: u32,
    pub collision: &'a CollisionModel,
}

impl Crossing<'_> {
    fn blocked(&self, i: u32, j: u32) -> bool {
        if self.a_rows {
            self.space.blocked(i, j)
        } else {
            self.space.blocked(j, i)
        }
    }

    /// The step (i, j) -> (i2, j2) (a's and b's indices) is free: end state free, and when
    /// both move, no conflict during the moves (as the solvers' `step_free`).
    fn step_free(&self, (i, j): (u32, u32), (i2, j2): (u32, u32)) -> bool {
        if self.blocked(i2, j2) {
            return false;
        }
        i == i2
            || j == j2
            || !self
                .collision
                .moves_conflict((self.a[i as usize], self.a[i2 as usize]), (self.b[j as usize], self.b[j2 as usize]))
    }

    fn neighbours(&self, (i, j): (u32, u32)) -> impl Iterator<Item = (u32, u32)> + '_ {
        let (la, lb) = (self.a.len() as i64, self.b.len() as i64);
        (-1i64..=1).flat_map(move |di| (-1i64..=1).map(move |dj| (i as i64 + di, j as i64 + dj))).filter_map(
            move |(i2, j2)| {
                let inside = i2 >= 0 && j2 >= 0 && i2 < la && j2 < lb && (i2, j2) != (i as i64, j as i64);
                let next = (i2 as u32, j2 as u32);
                (inside && self.step_free((i, j), next)).then_some(next)
            },
        )
    }

    /// s(a, b): the least time from a's first step past its cell (b not past its own) to
    /// b's first step past, [`NEVER`] when no coordination of the pair has a that way
    /// round; at least 1. `None` when a or b ends at the cell (no event).
    pub fn changeover(&self) -> Option<u32> {
        let (ia, ib) = (self.ia, self.ib);
        if ia + 1 >= self.a.len() as u32 || ib + 1 >= self.b.len() as u32 {
            return None;
        }
        // Paths to b's first step past its cell within MAX_LEVELS steps stay in this window
        // (b gains one index per step at most, a moves one per step either way).
        let j_lo = ib.saturating_sub(MAX_LEVELS);
        let i_lo = (ia + 1).saturating_sub(MAX_LEVELS);
        let i_hi = (ia + 1 + MAX_LEVELS).min(self.a.len() as u32 - 1);
        let whole = j_lo == 0 && ib < MAX_LEVELS && i_lo == 0 && i_hi + 1 == self.a.len() as u32;
        let width = (ib + 2 - j_lo) as usize;
        let mut best = vec![u32::MAX; (i_hi - i_lo + 1) as usize * width];
        let at = |(i, j): (u32, u32)| (i - i_lo) as usize * width + (j - j_lo) as usize;
        // A* by buckets of f = g + h, h = ib + 1 − j (b gains at most one index a step: a
        // consistent heuristic). The source (ia + 1, j) — a has just stepped past, from
        // (ia, j') with j' ≤ ib by a free step — joins at its own f, so far sources are
        // looked at only when nothing nearer reaches b's event sooner.
        let source = |j: u32| {
            let from = j.saturating_sub(1)..=(j + 1).min(ib);
            !self.blocked(ia + 1, j)
                && from.into_iter().any(|j0| !self.blocked(ia, j0) && self.step_free((ia, j0), (ia + 1, j)))
        };
        let mut buckets: Vec<Vec<(u32, u32)>> = vec![Vec::new(); MAX_LEVELS as usize + 1];
        let mut cut = !whole; // some path was not followed: NEVER cannot be concluded
        for f in 1..=MAX_LEVELS {
            if let Some(j) = (ib + 1).checked_sub(f).filter(|&j| j >= j_lo && source(j)) {
                if best[at((ia + 1, j))] > 0 {
                    best[at((ia + 1, j))] = 0;
                    buckets[f as usize].push((ia + 1, j));
                }
            }
            while let Some(state) = buckets[f as usize].pop() {
                let g = best[at(state)];
                if g + ib + 1 - state.1 != f {
                    continue; // reached more cheaply since
                }
                for nb in self.neighbours(state) {
                    if nb.1 == ib + 1 {
                        return Some(g + 1); // optimal: every open path costs at least f ≥ g + 1
                    }
                    if nb.0 < i_lo || nb.0 > i_hi || nb.1 < j_lo || best[at(nb)] <= g + 1 {
                        continue;
                    }
                    best[at(nb)] = g + 1;
                    match g + 1 + ib + 1 - nb.1 {
                        nf if nf <= MAX_LEVELS => buckets[nf as usize].push(nb),
                        _ => cut = true,
                    }
                }
            }
        }
        // Nothing left: no such coordination, or none within MAX_LEVELS steps.
        Some(if cut { MAX_LEVELS } else { NEVER })
    }
}

/// Reusable buffers of [`queue_bound`].
#[derive(Debug, Default)]
pub struct QueueScratch {
    reached: Vec<u32>,
    unit: Vec<(u32, u32)>,
    heap: BinaryHeap<u32>,
}

/// The most [`queue_bound`] can be for `jobs` and `gap` (row-major k×k): the unit queue's
/// value plus the widest extra gap for every robot but the first (serving the unit queue's
/// order with the gaps delays each robot by at most that much); unbounded when some order
/// is impossible. A queue whose potential is not above a bound cannot raise it.
pub fn queue_potential(jobs: &[Job], gap: &[u32], scratch: &mut QueueScratch) -> usize {
    let k = jobs.len();
    let widest = gap.iter().enumerate().filter(|(i, _)| i / k != i % k).map(|(_, &g)| g).max().unwrap_or(1);
    if widest >= NEVER {
        return usize::MAX;
    }
    scratch.unit.clear();
    scratch.unit.extend(jobs.iter().map(|j| (j.release, j.tail)));
    schedule_bound(&mut scratch.unit, &mut scratch.heap) as usize + (widest as usize - 1) * (k - 1)
}

/// The least max_j (t_j + tail_j) over orders of `jobs` with t_j ≥ release_j and
/// t_next ≥ t_prev + `gap[prev][next]` (row-major k×k). With a finite `cap`, only whether it
/// reaches `cap` is asked (one search, as a branch and bound needs no more): `cap` when it
/// does, otherwise the unit queue's value, a lower bound still. Only the first
/// [`MAX_LONG_QUEUE`] jobs count (callers that run it often keep [`MAX_QUEUE`]). After
/// [`MAX_QUEUE_WORK`] states the makespans left undecided count as met: a lower bound still.
pub fn queue_bound(jobs: &[Job], gap: &[u32], cap: u32, scratch: &mut QueueScratch) -> u32 {
    queue_bound_within(jobs, gap, cap, MAX_QUEUE_WORK, scratch)
}

/// [`queue_bound`] with `work` states at most.
fn queue_bound_within(jobs: &[Job], gap: &[u32], cap: u32, work: u64, scratch: &mut QueueScratch) -> u32 {
    let k = jobs.len().min(MAX_LONG_QUEUE);
    let stride = jobs.len();
    scratch.unit.clear();
    scratch.unit.extend(jobs[..k].iter().map(|j| (j.release, j.tail)));
    let lo = schedule_bound(&mut scratch.unit, &mut scratch.heap);
    if k < 2 || lo >= cap {
        return lo;
    }
    let left = std::cell::Cell::new(work);
    let mut feasible = |t: u32| meets_due_dates(&jobs[..k], gap, stride, t, &mut scratch.reached, &left);
    if cap != u32::MAX {
        return if feasible(cap - 1) { lo } else { cap };
    }
    let pairs = (0..k).flat_map(|a| (0..k).map(move |b| (a, b))).filter(|(a, b)| a != b);
    let gaps = pairs.map(|(a, b)| gap[a * stride + b]);
    let widest = gaps.clone().filter(|&g| g < NEVER).max().unwrap_or(1);
    let hi = if gaps.clone().all(|g| g < NEVER) {
        // Serving the unit queue's order with the gaps delays each robot but the first by
        // at most widest − 1 more: that value is reachable.
        lo + (widest - 1) * (k as u32 - 1)
    } else {
        // Any possible order is served by the last release plus the gaps plus the longest tail.
        let last = jobs[..k].iter().map(|j| j.release).max().unwrap_or(0);
        last + widest * (k as u32 - 1) + jobs[..k].iter().map(|j| j.tail).max().unwrap_or(0)
    };
    if !feasible(hi) {
        return hi + 1; // no order is possible
    }
    let (mut lo, mut hi) = (lo, hi);
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if feasible(mid) {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    lo
}

/// True when some order serves every job by its due date `makespan − tail`: a depth-first
/// search over orders, most urgent next first, that remembers the earliest time each (set
/// served, last served) was reached and drops a later arrival there (a later time never
/// helps, every constraint being a lower limit on the next time): the dynamic programme
/// over subsets, explored only where the due dates let it go. Each state visited takes one
/// of `left`; once none is left the answer is true (not decided: the caller's bound stays a
/// lower bound).
fn meets_due_dates(
    jobs: &[Job],
    gap: &[u32],
    stride: usize,
    makespan: u32,
    reached: &mut Vec<u32>,
    left: &std::cell::Cell<u64>,
) -> bool {
    let k = jobs.len();
    let mut due = [0u32; MAX_LONG_QUEUE];
    for (d, j) in due.iter_mut().zip(jobs) {
        match makespan.checked_sub(j.tail) {
            Some(t) if t >= j.release => *d = t,
            _ => return false,
        }
    }
    let mut urgent = [0usize; MAX_LONG_QUEUE];
    urgent.iter_mut().enumerate().for_each(|(j, u)| *u = j);
    urgent[..k].sort_by_key(|&j| (due[j], jobs[j].release));
    reached.clear();
    reached.resize((1 << k) * k, u32::MAX);
    let order = Order { jobs, gap, stride, due: &due[..k], urgent: &urgent[..k], full: (1 << k) - 1, left };
    urgent[..k].iter().any(|&j| order.extend(1 << j, j, jobs[j].release, reached))
}

/// The search of [`meets_due_dates`].
struct Order<'a> {
    jobs: &'a [Job],
    gap: &'a [u32],
    stride: usize,
    due: &'a [u32],
    /// Jobs by due date.
    urgent: &'a [usize],
    full: usize,
    /// States the search may still visit.
    left: &'a std::cell::Cell<u64>,
}

impl Order<'_> {
    /// Can the jobs outside `set` follow `last`, served at `t`?
    fn extend(&self, set: usize, last: usize, t: u32, reached: &mut [u32]) -> bool {
        if set == self.full || self.left.get() == 0 {
            return true;
        }
        self.left.set(self.left.get() - 1);
        let slot = &mut reached[set * self.jobs.len() + last];
        if *slot <= t {
            return false;
        }
        *slot = t;
        let open = || self.urgent.iter().copied().filter(|&j| set & (1 << j) == 0);
        // Every job still to come is served after t, at its own time: the m-th most urgent
        // no earlier than t + m.
        let late = open().enumerate().any(|(m, j)| self.jobs[j].release.max(t + 1 + m as u32) > self.due[j]);
        if late {
            return false;
        }
        let row = &self.gap[last * self.stride..];
        open().any(|next| {
            let at = self.jobs[next].release.max(t.saturating_add(row[next]));
            at <= self.due[next] && self.extend(set | 1 << next, next, at, reached)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coordination::projection::Projections;

    /// Every order of the jobs, each served as early as its release and gap allow.
    fn brute(jobs: &[Job], gap: &[u32]) -> u32 {
        fn go(jobs: &[Job], gap: &[u32], order: &mut Vec<usize>, best: &mut u32) {
            let k = jobs.len();
            if order.len() == k {
                let (mut t, mut worst) = (0u32, 0u32);
                for (n, &j) in order.iter().enumerate() {
                    t = if n == 0 { jobs[j].release } else { jobs[j].release.max(t + gap[order[n - 1] * k + j]) };
                    worst = worst.max(t + jobs[j].tail);
                }
                *best = (*best).min(worst);
                return;
            }
            for j in 0..k {
                if !order.contains(&j) && order.last().is_none_or(|&l| gap[l * k + j] < NEVER) {
                    order.push(j);
                    go(jobs, gap, order, best);
                    order.pop();
                }
            }
        }
        let mut best = u32::MAX;
        go(jobs, gap, &mut Vec::new(), &mut best);
        best
    }

    #[test]
    fn a_queue_cut_short_stays_a_lower_bound() {
        let mut rng = crate::testutil::XorShift(0x2545_F491_4F6C_DD1D);
        let mut scratch = QueueScratch::default();
        let mut cut_below = 0;
        for _ in 0..2000 {
            let k = 2 + rng.below(6) as usize;
            let jobs: Vec<Job> = (0..k).map(|_| Job { release: rng.below(6), tail: rng.below(8) }).collect();
            let gap: Vec<u32> = (0..k * k).map(|_| if rng.below(9) == 0 { NEVER } else { 1 + rng.below(4) }).collect();
            let want = brute(&jobs, &gap);
            if want == u32::MAX {
                continue;
            }
            let work = rng.below(40) as u64;
            let cut = queue_bound_within(&jobs, &gap, u32::MAX, work, &mut scratch);
            assert!(cut <= want, "{cut} above the value {want} with {work} states: {jobs:?} {gap:?}");
            cut_below += usize::from(cut < want);
        }
        assert!(cut_below > 0, "no queue was cut short: the test tests nothing");
    }

    #[test]
    fn dynamic_programme_equals_every_order_on_random_queues() {
        let mut rng = crate::testutil::XorShift(0x9E37_79B9_7F4A_7C15);
        let mut scratch = QueueScratch::default();
        for _ in 0..2000 {
            let k = 2 + rng.below(5) as usize;
            let jobs: Vec<Job> = (0..k).map(|_| Job { release: rng.below(6), tail: rng.below(8) }).collect();
            let gap: Vec<u32> = (0..k * k).map(|_| if rng.below(9) == 0 { NEVER } else { 1 + rng.below(4) }).collect();
            let want = brute(&jobs, &gap);
            if want == u32::MAX {
                continue; // no order possible
            }
            assert_eq!(queue_bound(&jobs, &gap, u32::MAX, &mut scratch), want, "{jobs:?} {gap:?}");
            assert_eq!(queue_bound(&jobs, &gap, want, &mut scratch).min(want), want, "capped at the value");
            let below = queue_bound(&jobs, &gap, want + 1, &mut scratch);
            assert!(below < want + 1, "capped above the value: {below} for {want}");
        }
    }

    /// s(a, b) by its definition: a plain breadth-first search over the whole pair space
    /// from every source, to the first state with b past its cell.
    fn by_definition(c: &Crossing) -> u32 {
        let (ia, ib) = (c.ia, c.ib);
        let mut level: Vec<(u32, u32)> = (0..=ib)
            .filter(|&j| {
                let from = j.saturating_sub(1)..=(j + 1).min(ib);
                !c.blocked(ia + 1, j)
                    && from.into_iter().any(|j0| !c.blocked(ia, j0) && c.step_free((ia, j0), (ia + 1, j)))
            })
            .map(|j| (ia + 1, j))
            .collect();
        let mut seen: std::collections::HashSet<(u32, u32)> = level.iter().copied().collect();
        for depth in 1.. {
            let mut next = Vec::new();
            for &x in &level {
                for nb in c.neighbours(x) {
                    if nb.1 == ib + 1 {
                        return depth;
                    }
                    if seen.insert(nb) {
                        next.push(nb);
                    }
                }
            }
            if next.is_empty() {
                return NEVER;
            }
            level = next;
        }
        unreachable!()
    }

    #[test]
    fn changeovers_equal_their_definition_on_random_walks() {
        // Random simple walks on a 4 x 4 grid (cells x + 4y); pairs that share a cell.
        let mut rng = crate::testutil::XorShift(0x0C4A_06E0_7E55_1234);
        let walk = |rng: &mut crate::testutil::XorShift| -> Path {
            let mut path = vec![rng.below(16)];
            for _ in 0..rng.below(9) {
                let c = *path.last().unwrap();
                let next: Vec<u32> = [(1i32, 0i32), (-1, 0), (0, 1), (0, -1)]
                    .iter()
                    .map(|&(dx, dy)| ((c % 4) as i32 + dx, (c / 4) as i32 + dy))
                    .filter(|&(x, y)| (0..4).contains(&x) && (0..4).contains(&y))
                    .map(|(x, y)| (x + 4 * y) as u32)
                    .filter(|n| !path.contains(n))
                    .collect();
                if next.is_empty() {
                    break;
                }
                path.push(next[rng.below(next.len() as u64) as usize]);
            }
            path
        };
        let mut compared = 0;
        for case in 0..3000 {
            let collision = if case % 2 == 0 { CollisionModel::Cell } else { CollisionModel::Strict };
            let (p, q) = (walk(&mut rng), walk(&mut rng));
            let proj = Projections::build(&[p.clone(), q.clone()], &collision);
            let Some((_, space)) = proj.pairs.first() else { continue };
            for (ia, &cell) in p.iter().enumerate() {
                let Some(ib) = q.iter().position(|&x| x == cell) else { continue };
                let (ia, ib) = (ia as u32, ib as u32);
                let x = Crossing { space, a_rows: true, a: &p, b: &q, ia, ib, collision: &collision };
                let y = Crossing { space, a_rows: false, a: &q, b: &p, ia: ib, ib: ia, collision: &collision };
                for c in [x, y] {
                    if let Some(got) = c.changeover() {
                        assert_eq!(got, by_definition(&c), "{p:?} {q:?} at {cell} ({collision:?})");
                        compared += 1;
                    }
                }
            }
        }
        assert!(compared > 2000, "too few change-overs compared: {compared}");
    }

    #[test]
    fn crossing_a_hole_both_ways_costs_three_steps_following_one() {
        // Hole 9 between cells 1 and 2: a crosses 1 -> 9 -> 2, b the other way, c the same
        // way as a; starts and goals apart.
        let a: Path = vec![20, 0, 1, 9, 2, 3, 24];
        let b: Path = vec![25, 3, 2, 9, 1, 0, 21];
        let c: Path = vec![22, 0, 1, 9, 2, 23];
        let crossing = |p: &Path, q: &Path, collision: &CollisionModel| {
            let proj = Projections::build(&[p.clone(), q.clone()], collision);
            let space = &proj.pairs[0].1;
            let at = |path: &Path| path.iter().position(|&x| x == 9).unwrap() as u32;
            let x = Crossing { space, a_rows: true, a: p, b: q, ia: at(p), ib: at(q), collision };
            let y = Crossing { space, a_rows: false, a: q, b: p, ia: at(q), ib: at(p), collision };
            (x.changeover().unwrap(), y.changeover().unwrap())
        };
        assert_eq!(crossing(&a, &b, &CollisionModel::Cell), (3, 3));
        assert_eq!(crossing(&a, &c, &CollisionModel::Cell), (1, 1));
        assert_eq!(crossing(&a, &c, &CollisionModel::Strict), (2, 2));
    }
}
