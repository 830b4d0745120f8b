//! The grid <-> world transform: where a cell is in metres.
//!
//! A cell's *centre* is at `origin + index * cell_size` per axis, so `origin` is the world
//! position of the centre of cell (0, 0, 0). The seed's code placed the maps in its room the
//! same way (helpers.py `setConstants`): the centres of the first and last cell of an axis,
//! boundary ring included, sit on the two walls of the room.

use crate::error::{invalid, Result};
use crate::world::grid::Cell;

/// Cell size per axis and the centre of cell (0, 0, 0), both in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldTransform {
    pub cell_size: [f64; 3],
    pub origin: [f64; 3],
}

impl WorldTransform {
    /// A transform from explicit cell sizes (metres, all positive) and origin (metres).
    pub fn new(cell_size: [f64; 3], origin: [f64; 3]) -> Result<WorldTransform> {
        if cell_size.iter().any(|&c| !(c.is_finite() && c > 0.0)) || origin.iter().any(|o| !o.is_finite()) {
            return invalid(format!("cell size must be positive and finite, got {cell_size:?} (origin {origin:?})"));
        }
        Ok(WorldTransform { cell_size, origin })
    }

    /// The seed's room convention: the x/y extent of the map spans `room_xy` metres centred on
    /// the world origin, and the z-planes span `z_range = [low, high]` metres. An axis with one
    /// cell gets the full extent as its cell size and sits at the low end.
    pub fn from_room(dims: [u32; 3], room_xy: [f64; 2], z_range: [f64; 2]) -> Result<WorldTransform> {
        let extents = [room_xy[0], room_xy[1], z_range[1] - z_range[0]];
        let lows = [-room_xy[0] / 2.0, -room_xy[1] / 2.0, z_range[0]];
        let mut cell_size = [0.0; 3];
        for axis in 0..3 {
            if !(extents[axis].is_finite() && extents[axis] > 0.0) {
                return invalid(format!("room extent along axis {axis} must be positive, got {}", extents[axis]));
            }
            let gaps = dims[axis].saturating_sub(1).max(1) as f64;
            cell_size[axis] = extents[axis] / gaps;
        }
        WorldTransform::new(cell_size, lows)
    }

    /// World position (metres) of the centre of `cell`.
    pub fn to_world(&self, cell: Cell) -> [f64; 3] {
        std::array::from_fn(|a| self.origin[a] + cell[a] as f64 * self.cell_size[a])
    }

    /// The cell whose centre is nearest to `point` (metres), as signed coordinates that the
    /// caller checks against the grid bounds.
    pub fn to_cell(&self, point: [f64; 3]) -> [i64; 3] {
        std::array::from_fn(|a| ((point[a] - self.origin[a]) / self.cell_size[a]).round() as i64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_room_places_the_ring_on_the_walls() {
        let t = WorldTransform::from_room([16, 27, 7], [3.0, 6.0], [1.0, 2.0]).unwrap();
        assert_eq!(t.to_world([0, 0, 0]), [-1.5, -3.0, 1.0]);
        let far = t.to_world([15, 26, 6]);
        assert!((far[0] - 1.5).abs() < 1e-12 && (far[1] - 3.0).abs() < 1e-12 && (far[2] - 2.0).abs() < 1e-12);
        assert_eq!(t.to_cell(t.to_world([7, 13, 3])), [7, 13, 3]);
    }

    #[test]
    fn non_positive_sizes_are_rejected() {
        assert!(WorldTransform::new([0.0, 1.0, 1.0], [0.0; 3]).is_err());
        assert!(WorldTransform::from_room([4, 4, 1], [3.0, -1.0], [1.0, 2.0]).is_err());
    }
}
