//! Exact two-robot cost-to-go of a projection: for every state (i, j) of a pair's
//! coordination space, the fewest steps that bring both robots to the ends of their paths
//! (moves −1, 0, +1 each, vertex and swap conflicts as in [`crate::coordination::solvers`]).
//!
//! It is the tightest pairwise lower bound of the n-robot makespan-to-go: any joint
//! coordination, seen through one pair, is a two-robot coordination of that pair. So
//! max over pairs of it is an admissible and consistent A* heuristic (each pair's value
//! changes by at most one per step), and its value at (0, 0) is the pair's exact
//! makespan, the bound the combination search prunes with.
//!
//! Memory stays pairwise and small: past the last conflict of either robot the two never
//! meet again, so the value there is simply max(remaining_a, remaining_b); only the box
//! from (0, 0) to the last conflict is stored, its border holding those trivial values.
//! It is filled by Gauss–Seidel sweeps of the Bellman equation in alternating orders
//! (sequential passes; the first already exact where the fastest way is monotone), with a
//! breadth-first search as the fallback when the sweeps do not settle (the step graph is
//! undirected: a free step read backwards is a free step).

use crate::collision::CollisionModel;
use std::sync::Arc;

use crate::coordination::projection::{PairSpace, Projections};
use crate::search::astar::Path;

/// The cost-to-go table of every pair of a [`Projections`], in the order of its `pairs`.
pub type PairDistances = Vec<Arc<PairDistance>>;

/// The cost-to-go tables of every pair of `proj`.
pub fn pair_distances(proj: &Projections) -> PairDistances {
    proj.pairs
        .iter()
        .map(|((a, b), space)| {
            let moves =
                proj.geometry.as_ref().map(|g| PairMoves { a: &g.paths[*a], b: &g.paths[*b], collision: &g.collision });
            Arc::new(PairDistance::new(space, moves))
        })
        .collect()
}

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
    /// The box with a border of two states on each side: state (i, j) is at
    /// (i + 2) * (box_b + 4) + j + 2. Inner border states inside the space hold their
    /// trivial value; the others are blocked.
    table: Vec<u32>,
}

impl PairDistance {
    /// Cost-to-go of `space`; `moves` (the two robots' paths and the collision model)
    /// decides whether simultaneous moves conflict, and without it (an abstract space) a
    /// step conflicts when each robot enters the other's blocked state, a swap.
    pub fn new(space: &PairSpace, moves: Option<PairMoves<'_>>) -> PairDistance {
        PairDistance::with_sweeps(space, moves, MAX_SWEEPS)
    }

    /// As [`PairDistance::new`], with at most `max_sweeps` sweeps before the breadth-first
    /// search takes over (both are exact; the tests run each on its own).
    fn with_sweeps(space: &PairSpace, moves: Option<PairMoves<'_>>, max_sweeps: usize) -> PairDistance {
        let (len_a, len_b) = (space.len_a(), space.len_b());
        let (box_a, box_b) = conflict_box(space);
        if box_a == 0 {
            return PairDistance { len_a, len_b, box_a, box_b, table: Vec::new() };
        }
        let (rows, stride) = (box_a as usize + 4, box_b as usize + 4);
        let at = |i: i64, j: i64| ((i + 2) as usize) * stride + (j + 2) as usize;
        let in_space = |i: i64, j: i64| i >= 0 && j >= 0 && i < len_a as i64 && j < len_b as i64;
        let trivial = |i: i64, j: i64| (len_a as i64 - 1 - i).max(len_b as i64 - 1 - j) as u32;
        let mut blocked = vec![true; rows * stride];
        let mut table = vec![UNREACHABLE; rows * stride];
        let goal = (len_a as i64 - 1, len_b as i64 - 1);
        for i in 0..box_a as i64 {
            blocked[at(i, 0)..at(i, box_b as i64)].fill(false);
            for &(lo, hi) in space.row(i as u32) {
                blocked[at(i, lo as i64)..at(i, hi as i64)].fill(true);
            }
        }
        let ring = (-1..=box_a as i64).flat_map(|i| [(i, -1), (i, box_b as i64)]);
        let ring = ring.chain((0..box_b as i64).flat_map(|j| [(-1, j), (box_a as i64, j)]));
        for (i, j) in ring {
            if in_space(i, j) {
                blocked[at(i, j)] = false;
                table[at(i, j)] = trivial(i, j);
            }
        }
        if goal.0 < box_a as i64 && goal.1 < box_b as i64 && !blocked[at(goal.0, goal.1)] {
            table[at(goal.0, goal.1)] = 0;
        }
        let grid = Padded { stride: stride as isize, blocked: &blocked, moves };
        let goal_at = (goal.0 < box_a as i64 && goal.1 < box_b as i64).then(|| at(goal.0, goal.1));
        if !grid.sweep_to_fixed_point(&mut table, box_a as usize, box_b as usize, goal_at, max_sweeps) {
            grid.breadth_first(&mut table);
        }
        PairDistance { len_a, len_b, box_a, box_b, table }
    }

    /// Steps from (i, j) to the goal, or [`UNREACHABLE`].
    #[inline]
    pub fn get(&self, i: u32, j: u32) -> u32 {
        if i < self.box_a && j < self.box_b {
            self.table[(i as usize + 2) * (self.box_b as usize + 4) + j as usize + 2]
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

/// The two robots' paths and the collision model, for [`PairDistance::new`].
#[derive(Debug, Clone, Copy)]
pub struct PairMoves<'a> {
    pub a: &'a Path,
    pub b: &'a Path,
    pub collision: &'a CollisionModel,
}

/// The padded box of [`PairDistance::new`]: blocked flags and the moves' collision test.
struct Padded<'a> {
    stride: isize,
    blocked: &'a [bool],
    moves: Option<PairMoves<'a>>,
}

/// Sweeps before [`Padded::sweep_to_fixed_point`] hands over to the breadth-first search.
const MAX_SWEEPS: usize = 12;

impl Padded<'_> {
    /// The eight moves as (di, dj, flat offset).
    fn moves(&self) -> [(isize, isize, isize); 8] {
        let s = self.stride;
        [
            (1, 1, s + 1),
            (1, 0, s),
            (0, 1, 1),
            (1, -1, s - 1),
            (-1, 1, 1 - s),
            (0, -1, -1),
            (-1, 0, -s),
            (-1, -1, -s - 1),
        ]
    }

    /// True when the step between `cell` and its neighbour `cell + (di, dj)` is free (both
    /// states free) and the collision model finds no conflict in the moves.
    #[inline]
    fn step_free(&self, cell: usize, di: isize, dj: isize) -> bool {
        if di == 0 || dj == 0 {
            return true;
        }
        if let Some(m) = &self.moves {
            // cell = (i, j) in the padded layout; the step goes from (i + di, j + dj) to it.
            let (row, col) = (cell as isize / self.stride - 2, cell as isize % self.stride - 2);
            let (i, j, i2, j2) = (row as usize, col as usize, (row + di) as usize, (col + dj) as usize);
            return !m.collision.moves_conflict((m.a[i2], m.a[i]), (m.b[j2], m.b[j]));
        }
        let a_enters = self.blocked[(cell as isize + dj) as usize];
        let b_enters = self.blocked[(cell as isize + di * self.stride) as usize];
        !(a_enters && b_enters)
    }

    /// Bellman relaxation of one state from its eight neighbours; true when it dropped.
    #[inline]
    fn relax(&self, table: &mut [u32], cell: usize, moves: &[(isize, isize, isize); 8]) -> bool {
        let mut best = table[cell];
        for &(di, dj, off) in moves {
            let nb = (cell as isize + off) as usize;
            let via = table[nb].saturating_add(1);
            if via < best && !self.blocked[nb] && self.step_free(cell, di, dj) {
                best = via;
            }
        }
        let dropped = best < table[cell];
        table[cell] = best;
        dropped
    }

    /// Gauss–Seidel sweeps over the box in alternating orders until no value drops. The
    /// first sweep (from the goal corner backwards) already gives the exact values where
    /// the fastest way is monotone; later sweeps only fix states where backing up helps, so
    /// two or three sweeps, each a sequential pass, usually reach the fixed point. False
    /// when `max_sweeps` were not enough.
    fn sweep_to_fixed_point(
        &self,
        table: &mut [u32],
        box_a: usize,
        box_b: usize,
        goal: Option<usize>,
        max_sweeps: usize,
    ) -> bool {
        let moves = self.moves();
        let s = self.stride as usize;
        let at = |i: usize, j: usize| (i + 2) * s + j + 2;
        for sweep in 0..max_sweeps {
            let mut dropped = false;
            let rows_down = sweep % 2 == 0;
            let cols_down = sweep % 4 < 2;
            for ii in 0..box_a {
                let i = if rows_down { box_a - 1 - ii } else { ii };
                for jj in 0..box_b {
                    let j = if cols_down { box_b - 1 - jj } else { jj };
                    let cell = at(i, j);
                    if !self.blocked[cell] && Some(cell) != goal {
                        dropped |= self.relax(table, cell, &moves);
                    }
                }
            }
            if !dropped && sweep > 0 {
                return true;
            }
        }
        false
    }

    /// Breadth-first search from every state with a finite value (the border, the goal and
    /// whatever the sweeps found, all upper bounds reached by real coordinations): the
    /// sorted sources are merged into the FIFO queue, whose values never decrease.
    fn breadth_first(&self, table: &mut [u32]) {
        let moves = self.moves();
        let mut queue: std::collections::VecDeque<usize> = std::collections::VecDeque::new();
        let mut next_source = 0;
        let mut sources: Vec<(u32, usize)> =
            (0..table.len()).filter(|&c| !self.blocked[c] && table[c] != UNREACHABLE).map(|c| (table[c], c)).collect();
        sources.sort_unstable();
        loop {
            let take_source = match (sources.get(next_source), queue.front()) {
                (Some(&(v, _)), Some(&c)) => v <= table[c],
                (Some(_), None) => true,
                (None, Some(_)) => false,
                (None, None) => break,
            };
            let (dist, cell) = if take_source {
                next_source += 1;
                sources[next_source - 1]
            } else {
                let c = queue.pop_front().expect("checked");
                (table[c], c)
            };
            if table[cell] != dist {
                continue;
            }
            for &(di, dj, off) in &moves {
                let nb = (cell as isize + off) as usize;
                if self.blocked[nb] || table[nb] <= dist + 1 || !self.step_free(nb, -di, -dj) {
                    continue;
                }
                table[nb] = dist + 1;
                queue.push_back(nb);
            }
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coordination::projection::Projections;

    /// Plain BFS from the goal over the whole abstract space, by the definition of a free
    /// step (no swap: each robot entering the other's blocked state).
    fn by_definition(space: &PairSpace) -> Vec<Vec<u32>> {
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
                    let swap = di != 0 && dj != 0 && space.blocked(i2, j) && space.blocked(i, j2);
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
        for _ in 0..3000 {
            let space = rng.pair_space(14, 4);
            let (la, lb) = (space.len_a(), space.len_b());
            let want = by_definition(&space);
            for sweeps in [MAX_SWEEPS, 1, 0] {
                let got = PairDistance::with_sweeps(&space, None, sweeps);
                for i in 0..la {
                    for j in 0..lb {
                        let w = if space.blocked(i, j) { UNREACHABLE } else { want[i as usize][j as usize] };
                        let g = if space.blocked(i, j) { UNREACHABLE } else { got.get(i, j) };
                        assert_eq!(g, w, "({i},{j}), {sweeps} sweeps, in {space:?}");
                    }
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
        let paths = [a, b];
        let table = |collision: &CollisionModel| {
            let proj = Projections::build(&paths, collision);
            let moves = PairMoves { a: &paths[0], b: &paths[1], collision };
            PairDistance::new(&proj.pairs[0].1, Some(moves)).makespan()
        };
        assert_eq!(table(&CollisionModel::Cell), Some(5));
        assert_eq!(table(&CollisionModel::Strict), Some(7));
        let swap = Projections::build(&[vec![0, 1], vec![1, 0]], &CollisionModel::Cell);
        assert_eq!(PairDistance::new(&swap.pairs[0].1, None).makespan(), None);
    }
}
