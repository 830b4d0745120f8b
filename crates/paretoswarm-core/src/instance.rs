//! The problem every planner takes: a world, robots' starts and goals, and the collision
//! model. Plain data; [`Instance::new`] checks it once so planners need not.

use crate::collision::CollisionModel;
use crate::error::{invalid, Error, Result};
use crate::world::grid::{CellIndex, Grid};

/// A multi-robot pathfinding instance. Robot r starts at `starts[r]` and must reach
/// `goals[r]`; cells are flat grid indices; time is in steps of one cell.
#[derive(Debug, Clone)]
pub struct Instance {
    pub grid: Grid,
    pub starts: Vec<CellIndex>,
    pub goals: Vec<CellIndex>,
    pub collision: CollisionModel,
}

impl Instance {
    /// A checked instance: starts and goals inside the grid and free (else `InvalidInput`),
    /// and pairwise free of conflict under `collision` (else `NoSolution`: robots that start
    /// or end in conflict have no plan).
    pub fn new(
        grid: Grid,
        starts: Vec<CellIndex>,
        goals: Vec<CellIndex>,
        collision: CollisionModel,
    ) -> Result<Instance> {
        if starts.len() != goals.len() {
            return invalid(format!("{} starts but {} goals", starts.len(), goals.len()));
        }
        if let Some(e) = collision.envelope() {
            if e.dims != grid.dims() {
                return invalid(format!(
                    "the envelope is measured on a {:?} grid, the map is {:?}",
                    e.dims,
                    grid.dims()
                ));
            }
        }
        for (what, cells) in [("start", &starts), ("goal", &goals)] {
            for (r, &c) in cells.iter().enumerate() {
                if c as usize >= grid.len() {
                    return invalid(format!("robot {r}: {what} cell {c} is outside the grid"));
                }
                if grid.is_blocked(c) {
                    return invalid(format!("robot {r}: {what} {:?} is an obstacle", grid.cell(c)));
                }
            }
            if let Some((a, b)) = first_conflict(cells, &collision, grid.dims()) {
                // A valid question without an answer: no plan can start (or end) there.
                return Err(Error::NoSolution(format!(
                    "robots {a} and {b} conflict at their {what}s {:?} and {:?} under the {} model",
                    grid.cell(cells[a]),
                    grid.cell(cells[b]),
                    collision.name()
                )));
            }
        }
        Ok(Instance { grid, starts, goals, collision })
    }

    /// Number of robots.
    pub fn robots(&self) -> usize {
        self.starts.len()
    }
}

/// The first pair (a < b) of `cells` in conflict, found through a cell table so that
/// thousands of robots cost a pass, not a square.
fn first_conflict(cells: &[CellIndex], collision: &CollisionModel, dims: [u32; 3]) -> Option<(usize, usize)> {
    let mut owner: rustc_hash::FxHashMap<CellIndex, usize> = Default::default();
    for (r, &c) in cells.iter().enumerate() {
        if let Some(&a) = owner.get(&c) {
            return Some((a, r));
        }
        owner.insert(c, r);
    }
    for (b, &c) in cells.iter().enumerate() {
        for near in collision.cells_near(dims, c).into_iter().skip(1) {
            if let Some(&a) = owner.get(&near) {
                if collision.cells_conflict(c, near) {
                    return Some((a.min(b), a.max(b)));
                }
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::envelope::Envelope;

    #[test]
    fn robots_that_start_together_are_refused() {
        let grid = Grid::empty([3, 3, 2]).unwrap();
        assert!(Instance::new(grid.clone(), vec![0, 0], vec![1, 2], CollisionModel::Cell).is_err());
        assert!(Instance::new(grid.clone(), vec![0, 1], vec![1, 2], CollisionModel::Cell).is_ok());
        let drone = Envelope::new([3, 3, 2], [0.2; 3], [0.15, 0.15, 0.3]).unwrap();
        let stacked = Instance::new(grid, vec![0, 9], vec![1, 2], CollisionModel::Envelope(drone));
        assert!(stacked.unwrap_err().to_string().contains("conflict at their starts"));
    }
}
