//! The front over all combinations of candidate paths: the union of the combinations'
//! fronts, then its nondominated points. Combinations go in order of their independent
//! lower bound (the sum of path lengths); one whose vector of path lengths a found point
//! weakly dominates cannot add a point and is skipped, and every search prunes by the
//! points found in the others.

use super::fixed_paths::{check_paths, front_into};
use super::{weakly_dominates, Front, FrontOptions};
use crate::collision::CollisionModel;
use crate::error::{invalid, Result};
use crate::world::grid::CellIndex;

/// Combinations beyond this are refused (the count is the product of candidate counts).
pub const MAX_COMBINATIONS: usize = 1 << 20;

/// The Pareto front over every choice of one candidate path per robot; each point's
/// `choice` says which.
pub fn pareto_front_combinations(
    candidates: &[Vec<Vec<CellIndex>>],
    model: &CollisionModel,
    options: &FrontOptions,
) -> Result<Front> {
    let combos = combinations(candidates)?;
    let mut front = Front::default();
    let mut known: Vec<Vec<usize>> = Vec::new();
    for choice in combos {
        let paths: Vec<Vec<CellIndex>> = choice.iter().enumerate().map(|(r, &k)| candidates[r][k].clone()).collect();
        let bound: Vec<usize> = paths.iter().map(|p| p.len() - 1).collect();
        if known.iter().any(|k| weakly_dominates(k, &bound)) {
            front.combinations_skipped += 1;
            continue;
        }
        if let Some(a) = options.stopped() {
            front.note(a);
            break;
        }
        check_paths(&paths, model)?;
        let before = front.points.len();
        front_into(&paths, model, options, &mut known, &mut front);
        front.combinations_searched += 1;
        for p in &mut front.points[before..] {
            p.choice = choice.clone();
        }
    }
    front.finish(options.max_points);
    Ok(front)
}

/// Every choice, ordered by the sum of the chosen path lengths, then lexicographically.
fn combinations(candidates: &[Vec<Vec<CellIndex>>]) -> Result<Vec<Vec<usize>>> {
    let mut count = 1usize;
    for (r, c) in candidates.iter().enumerate() {
        if c.is_empty() {
            return invalid(format!("robot #{r} has no candidate path"));
        }
        count = count.saturating_mul(c.len());
    }
    if count > MAX_COMBINATIONS {
        return invalid(format!("{count} combinations of candidate paths (at most {MAX_COMBINATIONS})"));
    }
    let mut all: Vec<Vec<usize>> = vec![Vec::new()];
    for c in candidates {
        all = all.into_iter().flat_map(|p| (0..c.len()).map(move |k| [p.clone(), vec![k]].concat())).collect();
    }
    let length =
        |choice: &Vec<usize>| -> usize { choice.iter().enumerate().map(|(r, &k)| candidates[r][k].len()).sum() };
    all.sort_by_key(|c| (length(c), c.clone()));
    Ok(all)
}
