//! Exact two-robot cost-to-go of a projection: for every state (i, j) of a pair's
//! coordination space, the fewest steps that bring both robots to the ends of their paths
//! (moves −1, 0, +1 each, vertex and swap conflicts as in [`crate::solver`]).
//!
//! It is the tightest pairwise lower bound of the n-robot makespan-to-go: any joint
//! coordination, seen through one pair, is a two-robot coordination of that pair. So
//! max over pairs of it is an admissible and consistent A* heuristic (each pair's value
//! changes by at most one per step), and its value at (0, 0) is the pair's exact
//! makespan, the bound the combination search prunes with.
//!
//! Memory stays pairwise and small: past the last conflict of either robot the two never
//! meet again, so the value there is simply max(remaining_a, remaining_b); only the box
//! from (0, 0) to the last conflict is stored, filled by a bucketed breadth-first search
//! from its border and the goal (the step graph is undirected: a free step read backwards
//! is a free step).

use crate::projection::PairSpace;
use crate::solver::StepRule;

/// Unreachable: no two-robot coordination leads from this state to the goal.
pub const UNREACHABLE: u32 = u32::MAX;

/// Cost-to-go of every state of one pair space.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PairDistance {
    len_a: u32,
    len_b: u32,
    /// Rows 0..box_a and columns 0..box_b are stored; outside them the trivial value holds.
    box_a: u32,
    box_b: u32,
    table: Vec<u32>,
}

const MOVES: [(i64, i64); 8] = [(1, 1), (1, 0), (0, 1), (1, -1), (-1, 1), (0, -1), (-1, 0), (-1, -1)];

impl PairDistance {
    /// Cost-to-go of `space` under `rule`.
    pub fn new(space: &PairSpace, rule: StepRule) -> PairDistance {
        let (len_a, len_b) = (space.len_a(), space.len_b());
        let (box_a, box_b) = conflict_box(space);
        let mut d = PairDistance { len_a, len_b, box_a, box_b, table: vec![UNREACHABLE; (box_a * box_b) as usize] };
        if d.table.is_empty() {
            return d;
        }
        let blocked = dense_box(space, box_a, box_b);
        let is_blocked = |i: u32, j: u32| i < box_a && j < box_b && blocked[(i * box_b + j) as usize];
        let step_free = |(i, j): (u32, u32), (i2, j2): (u32, u32)| {
            if i == i2 || j == j2 {
                return true;
            }
            let (a_enters, b_enters) = (is_blocked(i2, j), is_blocked(i, j2));
            match rule {
                StepRule::Cell => !(a_enters && b_enters),
                StepRule::Strict => !(a_enters || b_enters),
            }
        };
        let mut buckets: Vec<Vec<u32>> = Vec::new();
        let push = |buckets: &mut Vec<Vec<u32>>, dist: u32, at: u32| {
            if buckets.len() <= dist as usize {
                buckets.resize_with(dist as usize + 1, Vec::new);
            }
            buckets[dist as usize].push(at);
        };
        // Seeds: the goal when it lies in the box, and box states next to the trivial region.
        for i in 0..box_a {
            for j in 0..box_b {
                if is_blocked(i, j) {
                    continue;
                }
                let mut best = if (i, j) == (len_a - 1, len_b - 1) { 0 } else { UNREACHABLE };
                if i + 1 == box_a || j + 1 == box_b {
                    for v in neighbours(len_a, len_b, i, j) {
                        if (v.0 >= box_a || v.1 >= box_b) && step_free((i, j), v) {
                            best = best.min(1 + d.trivial(v.0, v.1));
                        }
                    }
                }
                if best != UNREACHABLE {
                    d.table[(i * box_b + j) as usize] = best;
                    push(&mut buckets, best, i * box_b + j);
                }
            }
        }
        let mut dist = 0;
        while (dist as usize) < buckets.len() {
            let frontier = std::mem::take(&mut buckets[dist as usize]);
            for at in frontier {
                if d.table[at as usize] != dist {
                    continue;
                }
                let (i, j) = (at / box_b, at % box_b);
                for v in neighbours(len_a, len_b, i, j) {
                    if v.0 >= box_a || v.1 >= box_b || is_blocked(v.0, v.1) || !step_free((i, j), v) {
                        continue;
                    }
                    let k = (v.0 * box_b + v.1) as usize;
                    if d.table[k] > dist + 1 {
                        d.table[k] = dist + 1;
                        push(&mut buckets, dist + 1, k as u32);
                    }
                }
            }
            dist += 1;
        }
        d
    }

    /// Steps from (i, j) to the goal, or [`UNREACHABLE`].
    #[inline]
    pub fn get(&self, i: u32, j: u32) -> u32 {
        if i < self.box_a && j < self.box_b {
            self.table[(i * self.box_b + j) as usize]
        } else {
            self.trivial(i, j)
        }
    }

    /// The exact two-robot makespan (from the start state), `None` when they cannot be
    /// coordinated.
    pub fn makespan(&self) -> Option<u32> {
        Some(self.get(0, 0)).filter(|&d| d != UNREACHABLE)
    }

    /// Number of stored states (memory is 4 bytes each).
    pub fn stored(&self) -> usize {
        self.table.len()
    }

    fn trivial(&self, i: u32, j: u32) -> u32 {
        (self.len_a - 1 - i).max(self.len_b - 1 - j)
    }
}

/// The states one step from (i, j) inside a `len_a` x `len_b` space.
fn neighbours(len_a: u32, len_b: u32, i: u32, j: u32) -> impl Iterator<Item = (u32, u32)> {
    MOVES.iter().filter_map(move |&(di, dj)| {
        let (i2, j2) = (i as i64 + di, j as i64 + dj);
        (i2 >= 0 && j2 >= 0 && i2 < len_a as i64 && j2 < len_b as i64).then_some((i2 as u32, j2 as u32))
    })
}

/// Rows and columns up to the last blocked point (0 x 0 when nothing is blocked).
fn conflict_box(space: &PairSpace) -> (u32, u32) {
    let mut box_a = 0;
    let mut box_b = 0;
    for i in 0..space.len_a() {
        if let Some(last) = space.row(i).last() {
            box_a = i + 1;
            box_b = box_b.max(last.1);
        }
    }
    (box_a, box_b)
}

fn dense_box(space: &PairSpace, box_a: u32, box_b: u32) -> Vec<bool> {
    let mut blocked = vec![false; (box_a * box_b) as usize];
    for i in 0..box_a {
        for &(lo, hi) in space.row(i) {
            for j in lo..hi {
                blocked[(i * box_b + j) as usize] = true;
            }
        }
    }
    blocked
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::projection::Projections;

    /// Plain BFS from the goal over the whole space, by the definition of a free step.
    fn by_definition(space: &PairSpace, rule: StepRule) -> Vec<Vec<u32>> {
        let (la, lb) = (space.len_a(), space.len_b());
        let mut d = vec![vec![UNREACHABLE; lb as usize]; la as usize];
        if space.blocked(la - 1, lb - 1) {
            return d;
        }
        d[la as usize - 1][lb as usize - 1] = 0;
        let mut queue = std::collections::VecDeque::from([(la - 1, lb - 1)]);
        while let Some((i, j)) = queue.pop_front() {
            for di in -1i64..=1 {
                for dj in -1i64..=1 {
                    let (i2, j2) = (i as i64 + di, j as i64 + dj);
                    if i2 < 0 || j2 < 0 || i2 >= la as i64 || j2 >= lb as i64 {
                        continue;
                    }
                    let (i2, j2) = (i2 as u32, j2 as u32);
                    if space.blocked(i2, j2) || d[i2 as usize][j2 as usize] != UNREACHABLE {
                        continue;
                    }
                    let swap = di != 0 && dj != 0 && {
                        let (x, y) = (space.blocked(i2, j), space.blocked(i, j2));
                        match rule {
                            StepRule::Cell => x && y,
                            StepRule::Strict => x || y,
                        }
                    };
                    if !swap {
                        d[i2 as usize][j2 as usize] = d[i as usize][j as usize] + 1;
                        queue.push_back((i2, j2));
                    }
                }
            }
        }
        d
    }

    #[test]
    fn boxed_search_equals_full_bfs_on_random_spaces() {
        let mut rng = crate::testutil::XorShift(0x51_7C_C1_B7_27_22_0A_95);
        let mut next = move |m: u64| rng.below(m);
        for case in 0..3000 {
            let (la, lb) = (1 + next(14), 1 + next(14));
            let count = next((la * lb) as u64 / 4 + 1);
            let pts = (0..count).map(|_| (next(la as u64), next(lb as u64))).collect();
            let space = PairSpace::from_points(la, lb, pts);
            let rule = if case % 2 == 0 { StepRule::Cell } else { StepRule::Strict };
            let got = PairDistance::new(&space, rule);
            let want = by_definition(&space, rule);
            for i in 0..la {
                for j in 0..lb {
                    let w = if space.blocked(i, j) { UNREACHABLE } else { want[i as usize][j as usize] };
                    let g = if space.blocked(i, j) { UNREACHABLE } else { got.get(i, j) };
                    assert_eq!(g, w, "({i},{j}) {rule:?} in {space:?}");
                }
            }
        }
    }

    #[test]
    fn head_on_robots_in_a_corridor_with_a_side_pocket() {
        // Corridor 0-1-2-3-4 with a side cell 5 next to 2: b steps aside into 5 and waits
        // there while a passes. Following a robot closely is allowed by the cell rule (no
        // waiting at all), not by the strict rule.
        let a = vec![0, 1, 2, 3, 4];
        let b = vec![3, 2, 5, 2, 1, 0];
        let proj = Projections::build(&[a, b]);
        assert_eq!(PairDistance::new(&proj.pairs[0].1, StepRule::Cell).makespan(), Some(5));
        assert_eq!(PairDistance::new(&proj.pairs[0].1, StepRule::Strict).makespan(), Some(7));
        let swap = Projections::build(&[vec![0, 1], vec![1, 0]]);
        assert_eq!(PairDistance::new(&swap.pairs[0].1, StepRule::Cell).makespan(), None);
    }
}
