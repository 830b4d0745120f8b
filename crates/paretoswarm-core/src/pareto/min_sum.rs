//! Among the coordinations of fixed paths with makespan at most M, one of minimal sum of
//! arrival times. With M the minimal makespan, nothing dominates it: a coordination that
//! did would have makespan ≤ M and a smaller sum. So every fixed-path plan retimed to it
//! is Pareto-optimal for its paths.

use super::{Approximation, Front, FrontOptions, Point};
use crate::collision::CollisionModel;
use crate::error::Result;
use crate::world::grid::CellIndex;

/// The result of [`min_sum_at_makespan`].
#[derive(Debug, Clone, PartialEq)]
pub struct MinSum {
    /// The coordination found, if any (none when M is below every coordination's makespan,
    /// or when a limit came first).
    pub point: Option<Point>,
    /// True when the point is proven of minimal sum (so Pareto-optimal): the search was
    /// exact, backing up included when the options allow it.
    pub proven: bool,
    pub front: Front,
}

/// A coordination of `paths` with makespan ≤ `makespan` and minimal sum of arrivals.
pub fn min_sum_at_makespan(
    paths: &[Vec<CellIndex>],
    model: &CollisionModel,
    makespan: usize,
    options: &FrontOptions,
) -> Result<MinSum> {
    // The branch and bound finds points in order of their sum: the first one is the answer.
    let capped = FrontOptions { makespan_cap: Some(makespan), max_points: 1, ..options.clone() };
    let front = super::pareto_front(paths, model, &capped)?;
    let point = front.points.first().cloned();
    let proven = point.is_some() && front.approximations.iter().all(|&a| a == Approximation::CapReached);
    Ok(MinSum { proven, point, front })
}
