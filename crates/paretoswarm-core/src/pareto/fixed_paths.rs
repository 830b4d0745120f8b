//! The front of one combination of paths: the branch and bound over passing orders, and
//! with backing up the joint label search too where the joint space allows it.

use super::joint_labels::front_joint;
use super::passing_orders::front_forward;
use super::{nondominated, Approximation, Front, FrontOptions};
use crate::collision::CollisionModel;
use crate::error::{invalid, Result};
use crate::world::grid::CellIndex;

/// The Pareto front of arrival vectors of robots on `paths` (cell lists, start first).
pub fn pareto_front(paths: &[Vec<CellIndex>], model: &CollisionModel, options: &FrontOptions) -> Result<Front> {
    options.check()?;
    check_paths(paths, model)?;
    let mut front = Front::default();
    front_into(paths, model, options, &mut Vec::new(), &mut front);
    front.finish(options.max_points);
    Ok(front)
}

/// Add the points of `paths` to `front`, pruning by (and adding to) `known`.
///
/// With backing up, the forward-only front comes first: its points are coordinations with
/// backing up too, so the joint search may prune by them from its start. A front point v
/// is then still found: a label on the way to it has a lower bound ≤ v, and a known point
/// weakly dominating that bound is v itself (nothing dominates v).
pub(crate) fn front_into(
    paths: &[Vec<CellIndex>],
    model: &CollisionModel,
    options: &FrontOptions,
    known: &mut Vec<Vec<usize>>,
    front: &mut Front,
) {
    let mut forward = Front::default();
    let mut seen = known.clone();
    front_forward(paths, model, options, &mut seen, &mut forward);
    forward.points.iter_mut().for_each(|p| p.choice.clear());
    front.combinations_searched += forward.combinations_searched;
    front.work += forward.work;
    // Every robot at its path's length: nothing, backing up or not, can be earlier.
    let ideal: Vec<usize> = paths.iter().map(|p| p.len() - 1).collect();
    let settled = forward.points.iter().any(|p| p.arrivals == ideal);
    let joint = if options.backing_up && !settled { front_joint(paths, model, options, &seen) } else { None };
    if options.backing_up && !settled && joint.is_none() {
        front.note(Approximation::BackingUpNotSearched);
    }
    forward.approximations.iter().for_each(|&a| front.note(a));
    let mut points = forward.points;
    if let Some(found) = joint {
        found.approximations.iter().for_each(|&a| front.note(a));
        front.work += found.work;
        points.extend(found.points);
    }
    let points = nondominated(points);
    known.extend(points.iter().map(|p| p.arrivals.clone()));
    front.points.extend(points);
}

/// Paths must be non-empty chains of distinct consecutive cells whose starts, and whose
/// goals, are pairwise free of conflict.
pub(crate) fn check_paths(paths: &[Vec<CellIndex>], model: &CollisionModel) -> Result<()> {
    for (r, p) in paths.iter().enumerate() {
        if p.is_empty() {
            return invalid(format!("robot #{r}: an empty path"));
        }
        if p.windows(2).any(|w| w[0] == w[1]) {
            return invalid(format!("robot #{r}: its path repeats a cell in consecutive steps"));
        }
    }
    for r in 0..paths.len() {
        for s in r + 1..paths.len() {
            for (what, a, b) in [
                ("start", paths[r][0], paths[s][0]),
                ("goal", paths[r][paths[r].len() - 1], paths[s][paths[s].len() - 1]),
            ] {
                if model.cells_conflict(a, b) {
                    return invalid(format!("robots #{r} and #{s} conflict at their {what}s"));
                }
            }
        }
    }
    Ok(())
}
