//! The collision model: one value that every planner, the coordination spaces and the
//! pictures ask whether two robots conflict — the role of libMultiRobotPlanning's
//! Environment. Cells are flat grid indices; a step is a pair (from, to) per robot, with
//! `from == to` for a wait.

use crate::collision::envelope::Envelope;
use crate::error::{invalid, Result};
use crate::world::grid::CellIndex;

/// When two robots collide.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum CollisionModel {
    /// Two robots in one cell (vertex conflict), or two robots exchanging cells in one
    /// step (swap conflict): the classic MAPF model.
    #[default]
    Cell,
    /// Also a robot entering the cell another robot leaves in the same step (following
    /// conflict): robots keep a free cell between them when they move in line.
    Strict,
    /// Robots collide when their centres come inside the downwash ellipsoid, at the end of
    /// a step or during it (seed §4: the Crazyflie's downwash reaches further below and
    /// above than sideways).
    Envelope(Envelope),
}

impl CollisionModel {
    /// The model named `name` ("cell", "strict" or "envelope"); `envelope` gives the
    /// ellipsoid and is required exactly for "envelope".
    pub fn named(name: &str, envelope: Option<Envelope>) -> Result<CollisionModel> {
        match (name, envelope) {
            ("cell", None) => Ok(CollisionModel::Cell),
            ("strict", None) => Ok(CollisionModel::Strict),
            ("envelope", Some(e)) => Ok(CollisionModel::Envelope(e)),
            ("envelope", None) => invalid("the envelope collision model needs cell sizes and radii"),
            ("cell" | "strict", Some(_)) => invalid(format!("the {name} collision model takes no envelope")),
            _ => invalid(format!("unknown collision model {name:?} (expected cell, strict or envelope)")),
        }
    }

    /// "cell", "strict" or "envelope".
    pub fn name(&self) -> &'static str {
        match self {
            CollisionModel::Cell => "cell",
            CollisionModel::Strict => "strict",
            CollisionModel::Envelope(_) => "envelope",
        }
    }

    /// The envelope, for the envelope model.
    pub fn envelope(&self) -> Option<&Envelope> {
        match self {
            CollisionModel::Envelope(e) => Some(e),
            _ => None,
        }
    }

    /// True when robots resting at cells `a` and `b` conflict.
    pub fn cells_conflict(&self, a: CellIndex, b: CellIndex) -> bool {
        match self {
            CollisionModel::Cell | CollisionModel::Strict => a == b,
            CollisionModel::Envelope(e) => e.cells_conflict(e.coords(a), e.coords(b)),
        }
    }

    /// True when robot a stepping `a0 → a1` and robot b stepping `b0 → b1` at the same
    /// time conflict during the step, their end cells aside (ask [`Self::cells_conflict`]
    /// for those). Waits are steps with equal ends.
    pub fn moves_conflict(&self, (a0, a1): (CellIndex, CellIndex), (b0, b1): (CellIndex, CellIndex)) -> bool {
        match self {
            CollisionModel::Cell => a0 == b1 && a1 == b0 && a0 != a1,
            CollisionModel::Strict => (a1 == b0 && b0 != b1) || (b1 == a0 && a0 != a1),
            // With one robot waiting, the closest approach is at an end of the mover's
            // axis-aligned segment, and the ends are checked as cells.
            CollisionModel::Envelope(e) => {
                a0 != a1 && b0 != b1 && e.moves_conflict(e.coords(a0), e.coords(a1), e.coords(b0), e.coords(b1))
            }
        }
    }

    /// True when the two simultaneous steps conflict at their end or during them.
    pub fn steps_conflict(&self, a: (CellIndex, CellIndex), b: (CellIndex, CellIndex)) -> bool {
        self.cells_conflict(a.1, b.1) || self.moves_conflict(a, b)
    }

    /// True when robot a's step `a0 → a1`, in a plan flown with its orders kept (the
    /// dependency graph, a refined flight), must wait for robot b's step `b0 → b1` of the
    /// same plan step: both move and a ends near where b starts. Planners keep such links
    /// from closing a ring — robots rotating, each onto where the next leaves, keep clear
    /// only when they all move at once, and no order of them does. The cell model is
    /// classic MAPF's, which allows rotations (executors that keep orders refuse them);
    /// the strict model forbids following outright.
    pub fn ring_link(&self, (a0, a1): (CellIndex, CellIndex), (b0, b1): (CellIndex, CellIndex)) -> bool {
        match self {
            CollisionModel::Cell | CollisionModel::Strict => false,
            CollisionModel::Envelope(e) => a0 != a1 && b0 != b1 && e.cells_conflict(e.coords(a1), e.coords(b0)),
        }
    }

    /// True when some steps can be ring links ([`Self::ring_link`]).
    pub fn links_rings(&self) -> bool {
        matches!(self, CollisionModel::Envelope(_))
    }

    /// Offsets (dx, dy, dz) in cells at which a resting robot conflicts with one at the
    /// origin, the zero offset first: one cell for the cell models, the ellipsoid's cells
    /// for the envelope.
    pub fn reach(&self) -> Vec<[i32; 3]> {
        match self {
            CollisionModel::Cell | CollisionModel::Strict => vec![[0, 0, 0]],
            CollisionModel::Envelope(e) => {
                let mut offsets = e.offsets();
                offsets.sort_by_key(|o| (o != &[0, 0, 0], o[2], o[1], o[0]));
                offsets
            }
        }
    }

    /// Every cell of a grid of `dims` in which a resting robot conflicts with one at `c`,
    /// `c` first. Cells outside the grid are left out.
    pub fn cells_near(&self, dims: [u32; 3], c: CellIndex) -> Vec<CellIndex> {
        let [nx, ny, nz] = dims;
        let at = [(c % nx) as i32, ((c / nx) % ny) as i32, (c / (nx * ny)) as i32];
        self.reach()
            .into_iter()
            .filter_map(|o| {
                let p = [at[0] + o[0], at[1] + o[1], at[2] + o[2]];
                let inside = (0..3).all(|k| p[k] >= 0 && p[k] < [nx, ny, nz][k] as i32);
                inside.then(|| p[0] as u32 + nx * (p[1] as u32 + ny * p[2] as u32))
            })
            .collect()
    }

    /// Every cell in which a resting robot conflicts with one at `c`, `c` first: the cell
    /// itself for the cell models, the ellipsoid's cells on the envelope's own grid.
    pub fn conflicting_cells(&self, c: CellIndex) -> Vec<CellIndex> {
        match self {
            CollisionModel::Cell | CollisionModel::Strict => vec![c],
            CollisionModel::Envelope(e) => self.cells_near(e.dims, c),
        }
    }

    /// True when the model is one cell wide: a robot blocks only its own cell.
    pub fn is_single_cell(&self) -> bool {
        self.reach().len() == 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn drone() -> CollisionModel {
        CollisionModel::Envelope(Envelope::new([5, 5, 5], [0.2; 3], [0.15, 0.15, 0.30]).unwrap())
    }

    #[test]
    fn the_cell_models_differ_only_in_following() {
        let (cell, strict) = (CollisionModel::Cell, CollisionModel::Strict);
        let swap = ((0, 1), (1, 0));
        let follow = ((0, 1), (1, 2));
        assert!(cell.moves_conflict(swap.0, swap.1) && strict.moves_conflict(swap.0, swap.1));
        assert!(!cell.moves_conflict(follow.0, follow.1) && strict.moves_conflict(follow.0, follow.1));
        assert!(strict.moves_conflict(follow.1, follow.0), "the rule is symmetric");
        assert!(!strict.moves_conflict((0, 0), (1, 1)), "two waits never conflict in motion");
        assert!(cell.cells_conflict(3, 3) && !cell.cells_conflict(3, 4));
    }

    #[test]
    fn the_envelope_reaches_the_cell_above() {
        let m = drone();
        let above = 25; // (0, 0, 1) on a 5 x 5 plane
        assert!(m.cells_conflict(0, above) && !m.cells_conflict(0, 1));
        assert_eq!(m.cells_near([5, 5, 5], 0), vec![0, above]);
        assert_eq!(m.reach()[0], [0, 0, 0]);
        assert!(!m.is_single_cell() && CollisionModel::Strict.is_single_cell());
    }

    #[test]
    fn names_round_trip_and_bad_names_are_refused() {
        for name in ["cell", "strict"] {
            assert_eq!(CollisionModel::named(name, None).unwrap().name(), name);
        }
        assert_eq!(drone().name(), "envelope");
        assert!(CollisionModel::named("envelope", None).is_err());
        assert!(CollisionModel::named("cylinder", None).is_err());
    }
}
