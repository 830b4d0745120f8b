//! The envelope collision model: robots conflict when their centres come closer
//! than an axis-aligned ellipsoid, not only when they share a cell.
//!
//! A state conflicts when two robots' cells are within the envelope; a step in which both
//! robots move conflicts when their displacement comes within it at some point of the
//! step. Robots are assumed to follow the same rest-to-rest profile within a step (as the
//! trajectories of the Python package do), so the displacement is D₀ + s·(D₁ − D₀) for s in
//! [0, 1] and the test is a closed-form quadratic. A step in which only one robot moves
//! needs no test: the moving robot runs along an axis between two cells, and the point of
//! that segment closest to another cell centre is one of its ends.

use crate::error::{invalid, Result};
use crate::world::grid::CellIndex;

/// The envelope and the grid it is measured on.
#[derive(Debug, Clone, PartialEq)]
pub struct Envelope {
    /// Grid size in cells, to turn cell indices into coordinates.
    pub dims: [u32; 3],
    /// Metres between neighbouring cell centres, per axis.
    pub cell: [f64; 3],
    /// Radii of the displacement ellipsoid, per axis (x, y, z), metres.
    pub radii: [f64; 3],
}

/// Tolerance of "inside": touching the envelope is allowed.
const INSIDE: f64 = 1.0 - 1e-9;

/// Cells of the box around a robot that an envelope may reach at most: every collision test
/// walks its offsets, and a box of a million cells (radii of 50 cells) is far past any
/// drone's downwash on any map.
pub const MAX_BOX_CELLS: f64 = 1_048_576.0;

impl Envelope {
    /// A checked envelope.
    pub fn new(dims: [u32; 3], cell: [f64; 3], radii: [f64; 3]) -> Result<Envelope> {
        if cell.iter().chain(&radii).any(|v| !(v.is_finite() && *v > 0.0)) {
            return invalid(format!("cell sizes and envelope radii must be positive, got {cell:?} and {radii:?}"));
        }
        let box_cells: f64 = (0..3).map(|k| 2.0 * (radii[k] / cell[k]).ceil() + 1.0).product();
        if box_cells > MAX_BOX_CELLS {
            return invalid(format!(
                "an envelope of radii {radii:?} m reaches over {box_cells:.0} cells of {cell:?} m around a robot \
                 (at most {MAX_BOX_CELLS}): are the sizes in metres?"
            ));
        }
        Ok(Envelope { dims, cell, radii })
    }

    /// The (x, y, z) coordinates of a flat cell index.
    pub fn coords(&self, cell: CellIndex) -> [i32; 3] {
        let [nx, ny, _] = self.dims;
        [(cell % nx) as i32, ((cell / nx) % ny) as i32, (cell / (nx * ny)) as i32]
    }

    /// Flat index of coordinates inside the grid, if they are.
    pub fn index(&self, c: [i32; 3]) -> Option<CellIndex> {
        let [nx, ny, nz] = self.dims;
        let inside = c[0] >= 0 && c[1] >= 0 && c[2] >= 0 && c[0] < nx as i32 && c[1] < ny as i32 && c[2] < nz as i32;
        inside.then(|| c[0] as u32 + nx * (c[1] as u32 + ny * c[2] as u32))
    }

    /// Squared scaled length of a displacement given in cells.
    fn scaled2(&self, d: [f64; 3]) -> f64 {
        (0..3).map(|k| (d[k] * self.cell[k] / self.radii[k]).powi(2)).sum()
    }

    /// Every cell offset whose centre is inside the envelope, the zero offset included.
    pub fn offsets(&self) -> Vec<[i32; 3]> {
        let reach: Vec<i32> = (0..3).map(|k| (self.radii[k] / self.cell[k]).ceil() as i32).collect();
        let mut out = Vec::new();
        for dz in -reach[2]..=reach[2] {
            for dy in -reach[1]..=reach[1] {
                for dx in -reach[0]..=reach[0] {
                    if self.scaled2([dx as f64, dy as f64, dz as f64]) < INSIDE {
                        out.push([dx, dy, dz]);
                    }
                }
            }
        }
        out
    }

    /// True when two robots at cells `a` and `b` are inside each other's envelope.
    pub fn cells_conflict(&self, a: [i32; 3], b: [i32; 3]) -> bool {
        self.scaled2(sub(a, b)) < INSIDE
    }

    /// True when robot a moving from `a0` to `a1` and robot b from `b0` to `b1` in the same
    /// step come inside the envelope at some point of it.
    pub fn moves_conflict(&self, a0: [i32; 3], a1: [i32; 3], b0: [i32; 3], b1: [i32; 3]) -> bool {
        let d0 = sub(a0, b0);
        let dd: [f64; 3] = {
            let d1 = sub(a1, b1);
            [d1[0] - d0[0], d1[1] - d0[1], d1[2] - d0[2]]
        };
        let scale = |k: usize| self.cell[k] / self.radii[k];
        let (mut dot, mut len2) = (0.0, 0.0);
        for k in 0..3 {
            dot += d0[k] * dd[k] * scale(k) * scale(k);
            len2 += dd[k] * dd[k] * scale(k) * scale(k);
        }
        let s = if len2 > 0.0 { (-dot / len2).clamp(0.0, 1.0) } else { 0.0 };
        self.scaled2([d0[0] + s * dd[0], d0[1] + s * dd[1], d0[2] + s * dd[2]]) < INSIDE
    }
}

fn sub(a: [i32; 3], b: [i32; 3]) -> [f64; 3] {
    [(a[0] - b[0]) as f64, (a[1] - b[1]) as f64, (a[2] - b[2]) as f64]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn crazyflie(cell: f64) -> Envelope {
        Envelope::new([10, 10, 10], [cell; 3], [0.15, 0.15, 0.30]).unwrap()
    }

    #[test]
    fn offsets_follow_the_ellipsoid() {
        let e = crazyflie(0.2);
        let offsets = e.offsets();
        assert!(offsets.contains(&[0, 0, 0]) && offsets.contains(&[0, 0, 1]) && !offsets.contains(&[1, 0, 0]));
        assert!(!offsets.contains(&[0, 0, 2]), "0.4 m above is outside 0.3 m");
        assert_eq!(offsets.len(), 3);
        assert_eq!(crazyflie(0.3).offsets(), vec![[0, 0, 0]]);
    }

    #[test]
    fn an_envelope_reaching_over_a_million_cells_is_refused() {
        // 51 cells a side: 103^3 cells, just over the limit; 50: 101^3, just under.
        assert!(Envelope::new([10, 10, 10], [1.0; 3], [51.0; 3]).is_err());
        assert!(Envelope::new([10, 10, 10], [1.0; 3], [50.0; 3]).is_ok());
        assert!(Envelope::new([10, 10, 10], [1e-300, 1.0, 1.0], [1e300, 1.0, 1.0]).is_err(), "an infinite ratio");
    }

    #[test]
    fn a_right_angle_follow_comes_close_at_mid_step() {
        let e = crazyflie(0.2); // half a cell on two axes: 0.141 m < 0.15 m
        assert!(e.moves_conflict([0, 0, 0], [1, 0, 0], [1, 0, 0], [1, 1, 0]));
        assert!(
            !e.moves_conflict([0, 0, 0], [1, 0, 0], [1, 0, 0], [2, 0, 0]),
            "following in line stays one cell apart"
        );
        assert!(e.moves_conflict([0, 0, 0], [1, 0, 0], [1, 0, 0], [0, 0, 0]), "a swap passes through zero");
        assert!(!crazyflie(0.25).moves_conflict([0, 0, 0], [1, 0, 0], [1, 0, 0], [1, 1, 0]));
    }

    #[test]
    fn coordinates_round_trip() {
        let e = Envelope::new([4, 3, 2], [1.0; 3], [0.5; 3]).unwrap();
        for i in 0..24 {
            assert_eq!(e.index(e.coords(i)), Some(i));
        }
        assert_eq!(e.index([4, 0, 0]), None);
        assert!(Envelope::new([1, 1, 1], [0.0, 1.0, 1.0], [1.0; 3]).is_err());
    }
}
