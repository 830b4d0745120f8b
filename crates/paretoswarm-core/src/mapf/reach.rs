//! Where a robot's step can conflict with another's, derived from the collision model.
//!
//! The planner never looks at which model it runs: it asks the model once, here, at which
//! cell offsets another robot's next cell can be for the two steps to conflict, and then
//! asks the model itself about the robots found there. The offsets are found by trying
//! every pair of unit moves (waits included) at every offset of a box: the resting reach
//! of the model widened by two cells per axis, because during one step each robot moves by
//! at most one cell, so their displacement changes by at most two (see collision/model.rs).

use crate::collision::CollisionModel;
use crate::world::grid::{CellIndex, Grid};

/// Offsets from a robot's next cell at which another robot's next (or resting) cell may
/// be in conflict with it.
#[derive(Debug, Clone)]
pub(crate) struct ConflictReach {
    dims: [u32; 3],
    /// For a step of each direction: by move (wait, +x, -x, +y, -y, +z, -z).
    by_move: Vec<Vec<[i32; 3]>>,
    /// The same offsets as steps of the flat cell index, valid in the interior.
    by_move_flat: Vec<Vec<i64>>,
    /// Per cell: every offset stays inside the grid (no coordinates needed then).
    interior: Vec<bool>,
    /// The same for the resting offsets: they may reach where no step's do (along an axis
    /// the grid is one cell thick, which no step's offsets cross).
    resting_interior: Vec<bool>,
    /// Two robots resting in different cells can conflict.
    wide: bool,
    /// Per axis the farthest offset at which two robots resting conflict.
    resting: [u32; 3],
    /// The offsets at which two robots resting conflict, and as flat steps.
    resting_offsets: Vec<[i32; 3]>,
    resting_flat: Vec<i64>,
}

impl ConflictReach {
    pub(crate) fn new(model: &CollisionModel, grid: &Grid) -> ConflictReach {
        let dims = grid.dims();
        let mut widest = [0i32; 3];
        for o in model.reach() {
            for k in 0..3 {
                widest[k] = widest[k].max(o[k].abs());
            }
        }
        let half: Vec<i32> = (0..3).map(|k| (widest[k] + 2).min(dims[k] as i32 - 1)).collect();
        let centre = dims.map(|d| (d / 2) as i32);
        let mut moves = vec![[0, 0, 0]];
        for k in 0..3 {
            if dims[k] > 1 {
                let mut m = [0; 3];
                m[k] = 1;
                moves.push(m);
                m[k] = -1;
                moves.push(m);
            }
        }
        let at = |p: [i32; 3]| -> Option<CellIndex> {
            let inside = (0..3).all(|k| p[k] >= 0 && p[k] < dims[k] as i32);
            inside.then(|| p[0] as u32 + dims[0] * (p[1] as u32 + dims[1] * p[2] as u32))
        };
        let sub = |a: [i32; 3], b: [i32; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let add = |a: [i32; 3], b: [i32; 3]| [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
        let mut by_move = vec![Vec::new(); 7];
        let all_moves: [[i32; 3]; 7] = [[0, 0, 0], [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]];
        for dz in -half[2]..=half[2] {
            for dy in -half[1]..=half[1] {
                for dx in -half[0]..=half[0] {
                    let w = [dx, dy, dz];
                    let conflicts_after = |mi: [i32; 3]| {
                        moves.iter().any(|&mj| {
                            let vj = add(centre, w);
                            let cells = (at(sub(centre, mi)), at(centre), at(sub(vj, mj)), at(vj));
                            match cells {
                                (Some(ui), Some(vi), Some(uj), Some(vj)) => {
                                    model.steps_conflict((ui, vi), (uj, vj)) || model.steps_conflict((uj, vj), (ui, vi))
                                }
                                // Cannot be tried on so small a grid: kept, to be safe.
                                _ => true,
                            }
                        })
                    };
                    for (k, &mi) in all_moves.iter().enumerate() {
                        if (0..3).all(|a| mi[a] == 0 || dims[a] > 1) && conflicts_after(mi) {
                            by_move[k].push(w);
                        }
                    }
                }
            }
        }
        for list in &mut by_move {
            list.sort_by_key(|o| (o != &[0, 0, 0], o[2], o[1], o[0]));
        }
        let flat = |o: &[i32; 3]| o[0] as i64 + dims[0] as i64 * (o[1] as i64 + dims[1] as i64 * o[2] as i64);
        let by_move_flat = by_move.iter().map(|list| list.iter().map(flat).collect()).collect();
        let mut reach = [0u32; 3];
        for o in by_move.iter().flatten() {
            for k in 0..3 {
                reach[k] = reach[k].max(o[k].unsigned_abs());
            }
        }
        let within = |reach: [u32; 3]| -> Vec<bool> {
            let inside = |x: u32, k: usize| x >= reach[k] && x + reach[k] < dims[k];
            (0..grid.len() as u32)
                .map(|c| {
                    let [x, y, z] = grid.cell(c);
                    inside(x, 0) && inside(y, 1) && inside(z, 2)
                })
                .collect()
        };
        let interior = within(reach);
        let resting_offsets = model.reach();
        let wide = resting_offsets.iter().any(|o| o != &[0, 0, 0]);
        let mut resting = [0u32; 3];
        for o in &resting_offsets {
            for k in 0..3 {
                resting[k] = resting[k].max(o[k].unsigned_abs());
            }
        }
        let resting_interior = within(resting);
        let resting_flat = resting_offsets.iter().map(flat).collect();
        ConflictReach {
            dims,
            by_move,
            by_move_flat,
            interior,
            resting_interior,
            wide,
            resting,
            resting_offsets,
            resting_flat,
        }
    }

    /// True when a robot resting conflicts with another resting in a cell other than its
    /// own: its body blocks more than its cell, as a drone's downwash does.
    pub(crate) fn blocks_neighbours(&self) -> bool {
        self.wide
    }

    /// Per axis the farthest offset, in cells, at which two robots resting conflict.
    pub(crate) fn resting_extent(&self) -> [u32; 3] {
        self.resting
    }

    /// Calls `f` with every in-grid cell at which another robot's next cell can conflict
    /// with the step u -> v (u and v equal or neighbours), `v` first, until `f` returns
    /// false; returns false then.
    #[inline]
    pub(crate) fn around_step(&self, u: CellIndex, v: CellIndex, mut f: impl FnMut(CellIndex) -> bool) -> bool {
        let k = self.direction(u, v);
        if self.interior[v as usize] {
            return self.by_move_flat[k].iter().all(|&d| f((v as i64 + d) as CellIndex));
        }
        self.visit(&self.by_move[k], v, f)
    }

    /// Calls `f` with every in-grid cell in which a robot resting conflicts with one
    /// resting at `c` (the model's reach, `c` first), until `f` returns false; returns
    /// false then.
    #[inline]
    pub(crate) fn around_cell(&self, c: CellIndex, mut f: impl FnMut(CellIndex) -> bool) -> bool {
        if self.resting_interior[c as usize] {
            return self.resting_flat.iter().all(|&d| f((c as i64 + d) as CellIndex));
        }
        self.visit(&self.resting_offsets, c, f)
    }

    /// The move's index in `by_move`: wait, +x, -x, +y, -y, +z, -z.
    #[inline]
    fn direction(&self, u: CellIndex, v: CellIndex) -> usize {
        let [nx, ny, _] = self.dims;
        if u == v {
            0
        } else if v == u + 1 {
            1
        } else if v + 1 == u {
            2
        } else if v == u + nx {
            3
        } else if v + nx == u {
            4
        } else if v == u + nx * ny {
            5
        } else {
            6
        }
    }

    /// The cells at `offsets` from v inside the grid, found through coordinates.
    fn visit(&self, offsets: &[[i32; 3]], v: CellIndex, mut f: impl FnMut(CellIndex) -> bool) -> bool {
        let [nx, ny, nz] = self.dims;
        let p = [(v % nx) as i32, ((v / nx) % ny) as i32, (v / (nx * ny)) as i32];
        for o in offsets {
            let q = [p[0] + o[0], p[1] + o[1], p[2] + o[2]];
            if q[0] < 0 || q[1] < 0 || q[2] < 0 || q[0] >= nx as i32 || q[1] >= ny as i32 || q[2] >= nz as i32 {
                continue;
            }
            if !f(q[0] as u32 + nx * (q[1] as u32 + ny * q[2] as u32)) {
                return false;
            }
        }
        true
    }

    /// Every offset, of any step.
    #[cfg(test)]
    fn offsets(&self) -> Vec<[i32; 3]> {
        let mut all: Vec<[i32; 3]> = self.by_move.iter().flatten().copied().collect();
        all.sort();
        all.dedup();
        all
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::envelope::Envelope;

    #[test]
    fn the_cell_models_reach_the_cell_and_its_neighbours() {
        let grid = Grid::empty([9, 9, 1]).unwrap();
        let cell = ConflictReach::new(&CollisionModel::Cell, &grid);
        assert_eq!(cell.offsets().len(), 5);
        assert_eq!(ConflictReach::new(&CollisionModel::Strict, &grid).offsets().len(), 5);
        assert_eq!(cell.by_move[0], vec![[0, 0, 0]], "a wait conflicts only in its cell");
        assert_eq!(cell.by_move[1], vec![[0, 0, 0], [-1, 0, 0]], "a move: its cell, and a swap");
        let mut seen = Vec::new();
        cell.around_step(40, 41, |w| {
            seen.push(w);
            true
        });
        assert_eq!(seen, vec![41, 40]);
    }

    #[test]
    fn the_interior_shortcut_visits_what_the_coordinates_visit() {
        let grid = Grid::empty([9, 8, 9]).unwrap();
        let e = Envelope::new([9, 8, 9], [0.2; 3], [0.25, 0.25, 0.3]).unwrap();
        for model in [CollisionModel::Cell, CollisionModel::Strict, CollisionModel::Envelope(e)] {
            let reach = ConflictReach::new(&model, &grid);
            assert!(reach.interior.iter().any(|&i| i) && reach.interior.iter().any(|&i| !i));
            for v in 0..grid.len() as u32 {
                let mut out = [0; 6];
                let n = grid.free_neighbours(v, &mut out);
                for &u in out[..n].iter().chain(std::iter::once(&v)) {
                    let (mut fast, mut slow) = (Vec::new(), Vec::new());
                    reach.around_step(u, v, |w| {
                        fast.push(w);
                        true
                    });
                    reach.visit(&reach.by_move[reach.direction(u, v)], v, |w| {
                        slow.push(w);
                        true
                    });
                    assert_eq!(fast, slow, "{} step {u}->{v}", model.name());
                }
            }
        }
    }

    #[test]
    fn around_a_cell_are_the_cells_a_resting_robot_conflicts_with() {
        // In a room, and on a floor one cell thick under an envelope taller than a cell
        // (whose resting offsets reach across z, where no step's do).
        let rooms = [([7, 6, 7], [0.2; 3], [0.31, 0.31, 0.46]), ([6, 5, 1], [0.5; 3], [0.31, 0.31, 0.7])];
        for (dims, cell, radii) in rooms {
            let grid = Grid::empty(dims).unwrap();
            let e = Envelope::new(dims, cell, radii).unwrap();
            check_around_cell(&grid, &[CollisionModel::Cell, CollisionModel::Envelope(e)]);
        }
    }

    fn check_around_cell(grid: &Grid, models: &[CollisionModel]) {
        for model in models {
            let reach = ConflictReach::new(model, grid);
            for c in 0..grid.len() as u32 {
                let mut seen = Vec::new();
                reach.around_cell(c, |w| {
                    seen.push(w);
                    true
                });
                let want: Vec<u32> = (0..grid.len() as u32).filter(|&w| model.cells_conflict(c, w)).collect();
                assert_eq!(seen[0], c);
                seen.sort_unstable();
                assert_eq!(seen, want, "{} around {c}", model.name());
            }
        }
    }

    #[test]
    fn the_envelope_reaches_further_than_its_resting_cells() {
        let grid = Grid::empty([9, 9, 9]).unwrap();
        let e = Envelope::new([9, 9, 9], [0.2; 3], [0.15, 0.15, 0.3]).unwrap();
        let reach = ConflictReach::new(&CollisionModel::Envelope(e), &grid);
        assert!(reach.offsets().contains(&[1, 1, 0]), "a right-angle follow comes close at mid-step");
        assert!(reach.offsets().contains(&[0, 0, 2]), "two robots closing in vertically");
        assert!(!reach.offsets().contains(&[3, 0, 0]));
        assert!(reach.blocks_neighbours());
    }

    #[test]
    fn only_a_body_wider_than_its_cell_blocks_its_neighbours() {
        let grid = Grid::empty([9, 9, 9]).unwrap();
        assert!(!ConflictReach::new(&CollisionModel::Cell, &grid).blocks_neighbours());
        assert!(!ConflictReach::new(&CollisionModel::Strict, &grid).blocks_neighbours());
        let small = Envelope::new([9, 9, 9], [0.2; 3], [0.1, 0.1, 0.1]).unwrap();
        assert!(!ConflictReach::new(&CollisionModel::Envelope(small), &grid).blocks_neighbours());
        let drone = Envelope::new([9, 9, 9], [0.2; 3], [0.31, 0.31, 0.46]).unwrap();
        let reach = ConflictReach::new(&CollisionModel::Envelope(drone), &grid);
        assert!(reach.blocks_neighbours());
        assert_eq!(reach.resting_extent(), [1, 1, 2], "(1, 1, 0) and (0, 0, 2) are inside 1.55 x 2.3 cells");
    }
}
