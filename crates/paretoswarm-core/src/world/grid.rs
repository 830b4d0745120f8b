//! The world as a 3D occupancy grid (a 2D map is a grid with one z-plane).
//!
//! Cells are addressed by their file indices `(x, y, z)`, 0-based, and stored flat with
//! `index = x + nx * (y + ny * z)` (x fastest). Moves are 6-connected in 3D, which is
//! 4-connected on a single plane (seed §3.2: no diagonals, a drone would clip an obstacle).

use crate::error::{invalid, Result};

/// A cell's grid coordinates `(x, y, z)`.
pub type Cell = [u32; 3];

/// Flat index of a cell, `x + nx * (y + ny * z)`.
pub type CellIndex = u32;

/// An occupancy grid: dimensions and one `blocked` flag per cell.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Grid {
    dims: [u32; 3],
    blocked: Vec<bool>,
}

impl Grid {
    /// A grid of `dims = [nx, ny, nz]` cells with `blocked` flags in flat order (x fastest).
    pub fn new(dims: [u32; 3], blocked: Vec<bool>) -> Result<Grid> {
        if dims.contains(&0) {
            return invalid(format!("grid dimensions must be positive, got {dims:?}"));
        }
        let cells = dims.iter().map(|&d| d as u64).product::<u64>();
        if cells > u32::MAX as u64 {
            return invalid(format!("grid of {cells} cells is too large (at most {})", u32::MAX));
        }
        if blocked.len() as u64 != cells {
            return invalid(format!("grid {dims:?} needs {cells} occupancy flags, got {}", blocked.len()));
        }
        Ok(Grid { dims, blocked })
    }

    /// A grid with every cell free.
    pub fn empty(dims: [u32; 3]) -> Result<Grid> {
        let cells = dims.iter().map(|&d| d as usize).product();
        Grid::new(dims, vec![false; cells])
    }

    /// `[nx, ny, nz]`, in cells.
    pub fn dims(&self) -> [u32; 3] {
        self.dims
    }

    /// Number of cells, blocked or free.
    pub fn len(&self) -> usize {
        self.blocked.len()
    }

    /// True for a grid without cells (never: `new` refuses zero dimensions).
    pub fn is_empty(&self) -> bool {
        self.blocked.is_empty()
    }

    /// Occupancy flags in flat order.
    pub fn blocked_flags(&self) -> &[bool] {
        &self.blocked
    }

    /// Number of free cells.
    pub fn free_count(&self) -> usize {
        self.blocked.iter().filter(|&&b| !b).count()
    }

    /// True when `cell` lies inside the grid.
    pub fn contains(&self, cell: [i64; 3]) -> bool {
        (0..3).all(|a| cell[a] >= 0 && cell[a] < self.dims[a] as i64)
    }

    /// Flat index of an in-bounds cell.
    pub fn index(&self, cell: Cell) -> CellIndex {
        let [nx, ny, _] = self.dims;
        cell[0] + nx * (cell[1] + ny * cell[2])
    }

    /// Flat index of `cell`, or an error naming it when it is out of bounds.
    pub fn checked_index(&self, cell: Cell) -> Result<CellIndex> {
        if self.contains(cell.map(i64::from)) {
            Ok(self.index(cell))
        } else {
            invalid(format!("cell {cell:?} is outside the grid {:?}", self.dims))
        }
    }

    /// Grid coordinates of a flat index.
    pub fn cell(&self, index: CellIndex) -> Cell {
        let [nx, ny, _] = self.dims;
        [index % nx, (index / nx) % ny, index / (nx * ny)]
    }

    /// True when the cell at `index` is an obstacle.
    pub fn is_blocked(&self, index: CellIndex) -> bool {
        self.blocked[index as usize]
    }

    /// True when `cell` (signed coordinates) is an obstacle or off the grid: what a flight's
    /// corridors and certificates treat as not free.
    pub fn blocked_at(&self, cell: [i64; 3]) -> bool {
        !self.contains(cell) || self.is_blocked(self.index(cell.map(|c| c as u32)))
    }

    /// The free 6-connected neighbours of `index`, written into `out`; returns how many.
    /// Order is fixed (+x, -x, +y, -y, +z, -z) so that searches break ties the same way every run.
    pub fn free_neighbours(&self, index: CellIndex, out: &mut [CellIndex; 6]) -> usize {
        let [nx, ny, nz] = self.dims;
        let [x, y, z] = self.cell(index);
        let plane = nx * ny;
        let mut count = 0;
        let mut push = |ok: bool, n: CellIndex| {
            if ok && !self.blocked[n as usize] {
                out[count] = n;
                count += 1;
            }
        };
        push(x + 1 < nx, index.wrapping_add(1));
        push(x > 0, index.wrapping_sub(1));
        push(y + 1 < ny, index.wrapping_add(nx));
        push(y > 0, index.wrapping_sub(nx));
        push(z + 1 < nz, index.wrapping_add(plane));
        push(z > 0, index.wrapping_sub(plane));
        count
    }

    /// True when `a` and `b` are 6-connected neighbours (one unit step along one axis).
    pub fn adjacent(a: Cell, b: Cell) -> bool {
        let d: u32 = (0..3).map(|k| a[k].abs_diff(b[k])).sum();
        d == 1
    }

    /// An error unless `path` (in-bounds flat indices) is a walk a robot can follow: at
    /// least one cell, every cell free, every step to a 6-neighbour.
    pub fn check_walk(&self, path: &[CellIndex]) -> Result<()> {
        if path.is_empty() {
            return invalid("an empty path");
        }
        if let Some(&c) = path.iter().find(|&&c| self.is_blocked(c)) {
            return invalid(format!("the path enters the obstacle at {:?}", self.cell(c)));
        }
        match path.windows(2).find(|w| !Grid::adjacent(self.cell(w[0]), self.cell(w[1]))) {
            Some(w) => invalid(format!(
                "the path steps from {:?} to {:?}, which are not neighbours",
                self.cell(w[0]),
                self.cell(w[1])
            )),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_and_cell_round_trip() {
        let g = Grid::empty([4, 3, 2]).unwrap();
        for i in 0..g.len() as u32 {
            assert_eq!(g.index(g.cell(i)), i);
        }
        assert_eq!(g.cell(g.index([3, 2, 1])), [3, 2, 1]);
        assert_eq!(g.index([1, 0, 0]), 1);
        assert_eq!(g.index([0, 1, 0]), 4);
        assert_eq!(g.index([0, 0, 1]), 12);
    }

    #[test]
    fn neighbours_respect_bounds_and_obstacles() {
        let mut blocked = vec![false; 27];
        blocked[Grid::empty([3, 3, 3]).unwrap().index([1, 1, 2]) as usize] = true;
        let g = Grid::new([3, 3, 3], blocked).unwrap();
        let mut out = [0; 6];
        let centre = g.index([1, 1, 1]);
        assert_eq!(g.free_neighbours(centre, &mut out), 5);
        assert_eq!(g.free_neighbours(g.index([0, 0, 0]), &mut out), 3);
        let flat = Grid::empty([3, 3, 1]).unwrap();
        assert_eq!(flat.free_neighbours(flat.index([1, 1, 0]), &mut out), 4);
    }

    #[test]
    fn a_walk_is_free_and_steps_to_neighbours() {
        let mut blocked = vec![false; 9];
        blocked[4] = true;
        let g = Grid::new([3, 3, 1], blocked).unwrap();
        assert!(g.check_walk(&[0, 1, 2, 5]).is_ok() && g.check_walk(&[3]).is_ok());
        for bad in [&[][..], &[0, 1, 4], &[0, 2], &[0, 0, 1], &[0, 3, 6, 8]] {
            assert!(g.check_walk(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn bad_dimensions_are_rejected() {
        assert!(Grid::new([0, 1, 1], vec![]).is_err());
        assert!(Grid::new([2, 2, 1], vec![false; 3]).is_err());
        assert!(Grid::empty([2, 2, 1]).unwrap().checked_index([2, 0, 0]).is_err());
    }
}
