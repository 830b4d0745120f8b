//! The front over all combinations of candidate paths: the nondominated points of the
//! union of the combinations' fronts. The branch and bound searches every combination in
//! one queue ordered by the sum of arrivals (see [`front_forward_many`]), so a combination
//! whose root a found point weakly dominates is never expanded. With backing up, the joint
//! search then runs on each combination small enough, pruned by every point found so far.
//! A seed combination (the planner's) may go first, alone: its points then prune the rest.

use super::fixed_paths::{check_paths, front_into};
use super::joint_labels::front_joint;
use super::passing_orders::front_forward_many;
use super::{Approximation, Front, FrontOptions};
use crate::collision::CollisionModel;
use crate::error::{invalid, Result};
use crate::world::grid::CellIndex;

/// Combinations beyond this are refused (the count is the product of candidate counts; the
/// queue holds a root per combination, one time per path cell each).
pub const MAX_COMBINATIONS: usize = 1 << 16;

/// The Pareto front over every choice of one candidate path per robot; each point's
/// `choice` says which.
pub fn pareto_front_combinations(
    candidates: &[Vec<Vec<CellIndex>>],
    model: &CollisionModel,
    options: &FrontOptions,
) -> Result<Front> {
    options.check()?;
    let choices = combinations(candidates)?;
    let combos: Vec<Vec<Vec<CellIndex>>> = choices
        .iter()
        .map(|choice| choice.iter().enumerate().map(|(r, &k)| candidates[r][k].clone()).collect())
        .collect();
    for paths in &combos {
        check_paths(paths, model)?;
    }
    let mut front = Front::default();
    let mut known: Vec<Vec<usize>> = Vec::new();
    if let Some(seed) = &options.seed_choice {
        let Some(at) = choices.iter().position(|c| c == seed) else {
            return invalid(format!("the seed choice {seed:?} is not a combination of the candidates"));
        };
        front_into(&combos[at], model, options, &mut known, &mut front);
        front.points.iter_mut().for_each(|p| p.choice = vec![at]);
    }
    // The seed is searched again in the queue, where its own points prune its root.
    let seeded = std::mem::take(&mut front.combinations_searched);
    front_forward_many(&combos, model, options, &mut known, &mut front);
    front.combinations_searched = (front.combinations_searched + seeded).min(combos.len());
    for p in &mut front.points {
        p.choice = choices[p.choice[0]].clone();
    }
    // Every robot at its shortest candidate's length: nothing can be earlier.
    let ideal: Vec<usize> = candidates.iter().map(|c| c.iter().map(|p| p.len() - 1).min().unwrap_or(0)).collect();
    let settled = front.points.iter().any(|p| p.arrivals == ideal);
    if options.backing_up && !settled {
        for (choice, paths) in choices.iter().zip(&combos) {
            if let Some(a) = options.stopped() {
                front.note(a);
                break;
            }
            match front_joint(paths, model, options, &known) {
                Some(found) => {
                    known.extend(found.points.iter().map(|p| p.arrivals.clone()));
                    found.approximations.iter().for_each(|&a| front.note(a));
                    front.work += found.work;
                    front.points.extend(found.points.into_iter().map(|mut p| {
                        p.choice = choice.clone();
                        p
                    }));
                }
                None => front.note(Approximation::BackingUpNotSearched),
            }
        }
    }
    front.combinations_skipped = combos.len() - front.combinations_searched;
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
