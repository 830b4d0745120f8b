//! Lower convexification of a pairwise coordination space (seed §3.3, after Fajstrup,
//! Goubault & Raussen, "Detecting deadlocks in concurrent systems", 1998).
//!
//! A free point (i, j) whose two forward neighbours (i+1, j) and (i, j+1) are blocked is a
//! deadlock for robots that only move forward: it is blocked too, repeated to a fixed point,
//! with artificial walls at i = len_a and j = len_b (the goal corner itself is never
//! blocked). Because the rule at (i, j) reads only points with a larger i or j, one sweep
//! from the top row down, right to left, reaches the fixed point — the seed's code applied
//! the rule once per cell in the other order and missed deadlocks. Afterwards every free
//! point has a free forward neighbour, so a monotone path to the goal exists from it, and
//! no diagonal step can squeeze between two obstacles (the swap of two robots).

use crate::coordination::projection::PairSpace;

/// The lower-convexified copy of `space`.
pub fn lower_convexify(space: &PairSpace) -> PairSpace {
    let (len_a, len_b) = (space.len_a(), space.len_b());
    let mut rows: Vec<Vec<(u32, u32)>> = vec![Vec::new(); len_a as usize];
    let wall_row = vec![(0, len_b)];
    for i in (0..len_a).rev() {
        let up: &[(u32, u32)] = if i + 1 == len_a { &wall_row } else { &rows[i as usize + 1] };
        let row = convexify_row(space.row(i), up, len_b, i + 1 == len_a);
        rows[i as usize] = row;
    }
    PairSpace::from_rows(len_b, rows)
}

/// Row i of the fixed point, from row i's own obstacles and row i+1 of the fixed point.
fn convexify_row(own: &[(u32, u32)], up: &[(u32, u32)], len_b: u32, last_row: bool) -> Vec<(u32, u32)> {
    // Seeds from the right: the artificial wall at j = len_b (not in the last row, where it
    // would reach the goal corner), then the row's obstacles.
    let mut seeds: Vec<(u32, u32)> = own.iter().rev().copied().collect();
    if !last_row {
        seeds.insert(0, (len_b, len_b + 1));
    }
    let mut out: Vec<(u32, u32)> = Vec::new();
    let mut current: Option<(u32, u32)> = None;
    for (lo, hi) in seeds {
        current = match current {
            Some((clo, chi)) if hi >= clo => Some((lo.min(clo), chi)),
            Some(run) => {
                out.push(run);
                Some((lo, hi))
            }
            None => Some((lo, hi)),
        };
        if let Some((clo, chi)) = current {
            current = Some((extend_down(clo, up), chi));
        }
    }
    out.extend(current);
    out.reverse();
    out.into_iter()
        .filter_map(|(lo, hi)| {
            let hi = hi.min(len_b);
            (lo < hi).then_some((lo, hi))
        })
        .collect()
}

/// Lowest j such that every point of [j, lo) has its upper neighbour blocked.
fn extend_down(mut lo: u32, up: &[(u32, u32)]) -> u32 {
    while lo > 0 {
        let k = up.partition_point(|iv| iv.1 < lo);
        match up.get(k) {
            Some(&(ulo, uhi)) if ulo < lo && uhi >= lo => lo = ulo,
            _ => break,
        }
    }
    lo
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::CollisionModel;
    use crate::coordination::projection::Projections;

    /// The fixed point straight from the definition, cell by cell, until nothing changes.
    fn convexify_by_definition(space: &PairSpace) -> Vec<Vec<bool>> {
        let (la, lb) = (space.len_a() as usize, space.len_b() as usize);
        let mut b: Vec<Vec<bool>> =
            (0..la).map(|i| (0..lb).map(|j| space.blocked(i as u32, j as u32)).collect()).collect();
        let at = |b: &Vec<Vec<bool>>, i: usize, j: usize| i >= la || j >= lb || b[i][j];
        loop {
            let mut changed = false;
            for i in 0..la {
                for j in 0..lb {
                    if !b[i][j] && (i, j) != (la - 1, lb - 1) && at(&b, i + 1, j) && at(&b, i, j + 1) {
                        b[i][j] = true;
                        changed = true;
                    }
                }
            }
            if !changed {
                return b;
            }
        }
    }

    #[test]
    fn seed_figure_5_gets_its_green_square() {
        // Seed §3.3, Figure 5: map 4 x 3, (x, y) with (0, 0) top left.
        let cell = |x: u32, y: u32| x + 4 * y;
        let p1 = vec![cell(0, 0), cell(0, 1), cell(1, 1), cell(2, 1), cell(3, 1)];
        let p2 = vec![cell(3, 0), cell(2, 0), cell(2, 1), cell(1, 1), cell(1, 2), cell(0, 2)];
        let proj = Projections::build(&[p1, p2], &CollisionModel::Cell);
        let raw = &proj.pairs[0].1;
        assert_eq!(raw.points().collect::<Vec<_>>(), vec![(2, 3), (3, 2)]);
        let conv = lower_convexify(raw);
        assert_eq!(conv.points().collect::<Vec<_>>(), vec![(2, 2), (2, 3), (3, 2)]);
    }

    #[test]
    fn last_row_and_column_fill_below_obstacles_but_spare_the_goal() {
        let space = PairSpace::from_points(4, 5, vec![(3, 2), (1, 4)]);
        let conv = lower_convexify(&space);
        assert!(conv.blocked(3, 0) && conv.blocked(3, 1) && !conv.blocked(3, 3) && !conv.blocked(3, 4));
        assert!(conv.blocked(0, 4) && conv.blocked(1, 4) && !conv.blocked(2, 4));
    }

    #[test]
    fn sweep_equals_the_definition_on_random_spaces() {
        let mut rng = crate::testutil::XorShift(0x2545F4914F6CDD1Du64);
        for _ in 0..2000 {
            let space = rng.pair_space(12, 3);
            let (la, lb) = (space.len_a(), space.len_b());
            let conv = lower_convexify(&space);
            let want = convexify_by_definition(&space);
            for i in 0..la {
                for j in 0..lb {
                    assert_eq!(conv.blocked(i, j), want[i as usize][j as usize], "({i},{j}) in {space:?}");
                }
            }
        }
    }
}
