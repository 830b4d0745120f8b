//! Critical events (seed §3.3, after Ghrist, O'Kane & LaValle, "Computing Pareto optimal
//! coordinations on roadmaps", IJRR 2005): walls added to a pair's coordination space so
//! that a left-greedy path passes every obstacle on the same side as a monotone reference
//! path does.
//!
//! In row i (robot a at index i) the reference visits columns jlo(i)..=jhi(i). An obstacle
//! right of it (j > jhi(i): the reference lets a pass i before b reaches j) is extended down
//! to row 0, so b cannot reach j before a has left row i; an obstacle left of it
//! (j < jlo(i): b passed j first) is extended left to column 0, so a cannot reach row i
//! before b has passed j. The walls never touch the reference, which stays free.

use crate::coordination::projection::PairSpace;

/// `space` with the critical events of `reference`, the reference path's (i, j) states in
/// order: monotone, from (0, 0) to the far corner, each step changing i and j by at most 1.
pub fn add_critical_events(space: &PairSpace, reference: &[(u32, u32)]) -> PairSpace {
    let (len_a, len_b) = (space.len_a() as usize, space.len_b());
    let mut span = vec![(u32::MAX, 0u32); len_a];
    for &(i, j) in reference {
        let s = &mut span[i as usize];
        *s = (s.0.min(j), s.1.max(j));
    }
    let mut rows: Vec<Vec<(u32, u32)>> = vec![Vec::new(); len_a];
    let mut walls_down: Vec<(u32, u32)> = Vec::new();
    for i in (0..len_a).rev() {
        let (lo, hi) = span[i];
        let own = space.row(i as u32);
        let right: Vec<(u32, u32)> = own.iter().filter(|iv| iv.0 > hi).copied().collect();
        let left_end = own.iter().filter(|iv| iv.1 <= lo).map(|iv| iv.1).max();
        let mut row = union(own, &walls_down);
        if let Some(end) = left_end {
            row = union(&row, &[(0, end)]);
        }
        rows[i] = row;
        walls_down = union(&walls_down, &right);
    }
    PairSpace::from_rows(len_b, rows)
}

/// Union of two sorted lists of disjoint half-open intervals.
fn union(a: &[(u32, u32)], b: &[(u32, u32)]) -> Vec<(u32, u32)> {
    let mut all: Vec<(u32, u32)> = a.iter().chain(b).copied().collect();
    all.sort_unstable();
    let mut out: Vec<(u32, u32)> = Vec::with_capacity(all.len());
    for (lo, hi) in all {
        match out.last_mut() {
            Some(last) if lo <= last.1 => last.1 = last.1.max(hi),
            _ => out.push((lo, hi)),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn walls_follow_the_side_the_reference_takes() {
        // 5 x 5 space with obstacles at (2, 2) and (0, 4). The first reference lets b go
        // first: in row 2 it is at column 3, so (2, 2) lies left of it.
        let space = PairSpace::from_points(5, 5, vec![(2, 2), (0, 4)]);
        let reference: Vec<(u32, u32)> = vec![(0, 0), (0, 1), (0, 2), (1, 3), (2, 3), (3, 4), (4, 4)];
        let walled = add_critical_events(&space, &reference);
        // (2, 2) is left of the reference: extended left over row 2.
        assert!(walled.blocked(2, 0) && walled.blocked(2, 1) && walled.blocked(2, 2));
        // (0, 4) is right of the reference in row 0: nothing below row 0 to extend into.
        assert!(walled.blocked(0, 4));
        for &(i, j) in &reference {
            assert!(!walled.blocked(i, j), "the reference point ({i},{j}) was walled");
        }
        let other = vec![(0, 0), (1, 0), (2, 0), (3, 1), (3, 2), (3, 3), (4, 4)];
        let walled = add_critical_events(&space, &other);
        // Now (2, 2) is right of the reference in row 2: extended down to rows 1 and 0.
        assert!(walled.blocked(1, 2) && walled.blocked(0, 2));
        for &(i, j) in &other {
            assert!(!walled.blocked(i, j), "the reference point ({i},{j}) was walled");
        }
    }

    #[test]
    fn random_references_stay_free() {
        let mut rng = crate::testutil::XorShift(0xD1B5_4A32_D192_ED03);
        for _ in 0..2000 {
            let (la, lb) = (2 + rng.below(10), 2 + rng.below(10));
            // A random monotone staircase from (0, 0) to the corner.
            let mut reference = vec![(0, 0)];
            let (mut i, mut j) = (0, 0);
            while (i, j) != (la - 1, lb - 1) {
                match rng.below(3) {
                    0 if i + 1 < la => i += 1,
                    1 if j + 1 < lb => j += 1,
                    _ if i + 1 < la && j + 1 < lb => (i, j) = (i + 1, j + 1),
                    _ if i + 1 < la => i += 1,
                    _ => j += 1,
                }
                reference.push((i, j));
            }
            let on_path = |p: &(u32, u32)| reference.contains(p);
            let pts = (0..rng.below(12)).map(|_| (rng.below(la as u64), rng.below(lb as u64))).filter(|p| !on_path(p));
            let space = PairSpace::from_points(la, lb, pts.collect());
            let walled = add_critical_events(&space, &reference);
            assert!(reference.iter().all(|&(i, j)| !walled.blocked(i, j)), "{space:?} {reference:?}");
            assert!(space.points().all(|(i, j)| walled.blocked(i, j)), "an obstacle was lost");
        }
    }
}
