//! What the seed's Figures 6–7 show for a pair of robots: their coordination space's
//! obstacles, the points lower convexification adds, the monotone reference coordination
//! and the critical events it induces (seed §3.3). Pure data for the plotting code.

use crate::collision::CollisionModel;
use crate::coordination::convexify::lower_convexify;
use crate::coordination::pair_distance::pair_distances;
use crate::coordination::projection::{PairSpace, Projections};
use crate::coordination::solvers::critical_events::add_critical_events;
use crate::coordination::solvers::exact::{solve_exact_below, Bounded, Bounds};
use crate::coordination::solvers::SolveOptions;
use crate::error::{Error, Result};
use crate::search::astar::Path;

/// The layers of one pair's coordination space, as (i, j) points: i indexes robot a's
/// path, j robot b's.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PairFigure {
    pub len_a: u32,
    pub len_b: u32,
    /// Where the two robots collide.
    pub obstacles: Vec<(u32, u32)>,
    /// Added by lower convexification (deadlocks for forward-only robots).
    pub convexified: Vec<(u32, u32)>,
    /// The minimal-makespan monotone coordination of the pair, if one exists.
    pub reference: Vec<(u32, u32)>,
    /// Added by the reference's critical events (then convexified again).
    pub critical: Vec<(u32, u32)>,
}

/// The figure of robots with paths `a` and `b`.
pub fn pair_figure(a: &Path, b: &Path, collision: &CollisionModel) -> Result<PairFigure> {
    let paths = [a.clone(), b.clone()];
    let proj = Projections::build(&paths, collision);
    let space = proj
        .pairs
        .first()
        .map(|(_, s)| s.clone())
        .unwrap_or_else(|| PairSpace::from_rows(b.len() as u32, (0..a.len()).map(|_| Vec::new())));
    let convex = lower_convexify(&space);
    let options = SolveOptions { monotone: true, max_work: 2_000_000, ..SolveOptions::default() };
    let bounds = Bounds { pairs: pair_distances(&proj), cells: Default::default() };
    let reference: Vec<(u32, u32)> = match solve_exact_below(&proj, &bounds, &options, None) {
        Ok(Bounded::Found(c)) => c.states.iter().map(|x| (x[0], x[1])).collect(),
        Ok(Bounded::NotBelow { .. }) | Err(Error::NoSolution(_)) => Vec::new(),
        Err(e) => return Err(e),
    };
    let critical = if reference.is_empty() {
        Vec::new()
    } else {
        let walled = lower_convexify(&add_critical_events(&space, &reference));
        walled.points().filter(|&(i, j)| !convex.blocked(i, j)).collect()
    };
    Ok(PairFigure {
        len_a: space.len_a(),
        len_b: space.len_b(),
        obstacles: space.points().collect(),
        convexified: convex.points().filter(|&(i, j)| !space.blocked(i, j)).collect(),
        reference,
        critical,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_figure_5_has_one_green_square_and_a_reference() {
        let cell = |x: u32, y: u32| x + 4 * y;
        let p1 = vec![cell(0, 0), cell(0, 1), cell(1, 1), cell(2, 1), cell(3, 1)];
        let p2 = vec![cell(3, 0), cell(2, 0), cell(2, 1), cell(1, 1), cell(1, 2), cell(0, 2)];
        let fig = pair_figure(&p1, &p2, &CollisionModel::Cell).unwrap();
        assert_eq!(fig.obstacles, vec![(2, 3), (3, 2)]);
        assert_eq!(fig.convexified, vec![(2, 2)]);
        assert_eq!(fig.reference.first(), Some(&(0, 0)));
        assert_eq!(fig.reference.last(), Some(&(4, 5)));
        assert!(fig.reference.iter().all(|p| !fig.obstacles.contains(p) && !fig.critical.contains(p)));
    }
}
