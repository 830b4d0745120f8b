//! The plan being refined, as stays in cells: per cell, which robot is there from which
//! step to which. Large-neighbourhood search asks it, for the robots it does not replan,
//! who is at a cell at a time and where that robot came from; safe-interval search
//! ([`crate::mapf::sipp`]) asks it for every stay near a cell.
//!
//! A robot's path ends at its arrival; from then on it rests at its goal for ever, a stay
//! without end ([`FOREVER`]). In a valid plan no two stays of one cell overlap (two robots
//! in one cell conflict under every collision model), so a cell's stays are kept sorted by
//! their first step and looked up by binary search.
//!
//! While a group of robots is replanned, their old paths stay in the table but are
//! ignored (the group's membership flags), and their new paths live in a small
//! [`Overlay`] until the group is accepted: the table is only read while groups are
//! planned in parallel, and written once per accepted group.

use rustc_hash::FxHashMap;

use crate::world::grid::CellIndex;

/// The last step of a stay that never ends (a robot resting at its goal).
pub(crate) const FOREVER: u32 = u32::MAX;

/// Robot `robot` is in a cell from step `from` to step `to`, both included, having come
/// from cell `came` (the cell itself for a stay from step 0): the step into the cell is
/// known without a look at the robot's path, which would be a cache miss per stay.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Stay {
    pub(crate) from: u32,
    pub(crate) to: u32,
    pub(crate) robot: u32,
    pub(crate) came: CellIndex,
}

impl Stay {
    /// Where the robot of this stay is at step t - 1 when it is in the cell `at` at
    /// step t (t within the stay).
    #[inline]
    pub(crate) fn before(&self, t: u32, at: CellIndex) -> CellIndex {
        if t > self.from {
            at
        } else {
            self.came
        }
    }
}

/// The stays of a path, one per run of equal cells, the last without end.
pub(crate) fn stays_of(robot: usize, path: &[CellIndex]) -> impl Iterator<Item = (CellIndex, Stay)> + '_ {
    let mut t = 0;
    std::iter::from_fn(move || {
        if t >= path.len() {
            return None;
        }
        let (cell, from) = (path[t], t);
        let came = if t == 0 { cell } else { path[t - 1] };
        while t < path.len() && path[t] == cell {
            t += 1;
        }
        let to = if t == path.len() { FOREVER } else { (t - 1) as u32 };
        Some((cell, Stay { from: from as u32, to, robot: robot as u32, came }))
    })
}

/// Where robot's path puts it at step t (its goal after its arrival).
#[inline]
pub(crate) fn position(path: &[CellIndex], t: u32) -> CellIndex {
    path[(t as usize).min(path.len() - 1)]
}

/// Read access to stays, for the planner of one robot.
pub(crate) trait Occupancy {
    /// Calls `f` with every stay in cell `c` of a robot that counts (not replanned now).
    fn for_each_stay(&self, c: CellIndex, f: impl FnMut(Stay));
    /// The robot that counts in cell `c` at step t, with its stay.
    fn occupant(&self, t: u32, c: CellIndex) -> Option<Stay>;
}

/// Every robot's path and the stays in every cell.
pub(crate) struct Reservations {
    pub(crate) paths: Vec<Vec<CellIndex>>,
    cells: Vec<Vec<Stay>>,
    /// Per cell, whether it has a stay: a byte a cell, so that the many empty cells a
    /// search looks at around a step are told apart without a look at their lists.
    occupied: Vec<bool>,
}

impl Reservations {
    /// The table of `paths` (each from its start to its arrival) on a grid of `cells` cells.
    pub(crate) fn new(cells: usize, paths: Vec<Vec<CellIndex>>) -> Reservations {
        let mut table = Reservations {
            paths: vec![Vec::new(); paths.len()],
            cells: vec![Vec::new(); cells],
            occupied: vec![false; cells],
        };
        for (r, p) in paths.into_iter().enumerate() {
            table.insert(r, p);
        }
        table
    }

    /// Enters robot r's path (its old one removed first).
    pub(crate) fn insert(&mut self, r: usize, path: Vec<CellIndex>) {
        debug_assert!(self.paths[r].is_empty(), "remove the old path first");
        for (c, stay) in stays_of(r, &path) {
            let list = &mut self.cells[c as usize];
            let at = list.partition_point(|s| s.from < stay.from);
            list.insert(at, stay);
            self.occupied[c as usize] = true;
        }
        self.paths[r] = path;
    }

    /// Takes robot r's path out; returns it.
    pub(crate) fn remove(&mut self, r: usize) -> Vec<CellIndex> {
        let path = std::mem::take(&mut self.paths[r]);
        for (c, stay) in stays_of(r, &path) {
            let list = &mut self.cells[c as usize];
            if let Some(k) = list.iter().position(|s| *s == stay) {
                list.remove(k);
            }
            self.occupied[c as usize] = !list.is_empty();
        }
        path
    }

    /// Stays of cell c, sorted by their first step.
    #[inline]
    pub(crate) fn stays(&self, c: CellIndex) -> &[Stay] {
        if !self.occupied[c as usize] {
            return &[];
        }
        &self.cells[c as usize]
    }

    /// The stay of cell c that holds step t, of any robot.
    pub(crate) fn stay_at(&self, t: u32, c: CellIndex) -> Option<Stay> {
        let list = self.stays(c);
        let k = list.partition_point(|s| s.from <= t);
        (k > 0 && list[k - 1].to >= t).then(|| list[k - 1])
    }

    /// Robots with a stay in cell c, in the order of their stays.
    pub(crate) fn robots_in(&self, c: CellIndex) -> impl Iterator<Item = usize> + '_ {
        self.cells[c as usize].iter().map(|s| s.robot as usize)
    }
}

/// The table as one robot of a group sees it: the group's old paths ignored, the new
/// paths of the group's robots planned before it seen.
pub(crate) struct View<'a> {
    pub(crate) base: &'a Reservations,
    pub(crate) in_group: &'a [bool],
    pub(crate) overlay: &'a Overlay,
}

impl Occupancy for View<'_> {
    fn for_each_stay(&self, c: CellIndex, mut f: impl FnMut(Stay)) {
        for s in self.base.stays(c) {
            if !self.in_group[s.robot as usize] {
                f(*s);
            }
        }
        if let Some(list) = self.overlay.cells.get(&c) {
            list.iter().copied().for_each(f);
        }
    }

    fn occupant(&self, t: u32, c: CellIndex) -> Option<Stay> {
        if let Some(s) = self.base.stay_at(t, c).filter(|s| !self.in_group[s.robot as usize]) {
            return Some(s);
        }
        self.overlay.cells.get(&c)?.iter().find(|s| s.from <= t && t <= s.to).copied()
    }
}

/// The new paths of a group, planned one robot after the other.
#[derive(Default)]
pub(crate) struct Overlay {
    pub(crate) paths: Vec<(u32, Vec<CellIndex>)>,
    cells: FxHashMap<CellIndex, Vec<Stay>>,
}

impl Overlay {
    pub(crate) fn clear(&mut self) {
        self.paths.clear();
        self.cells.clear();
    }

    pub(crate) fn insert(&mut self, r: usize, path: Vec<CellIndex>) {
        for (c, stay) in stays_of(r, &path) {
            self.cells.entry(c).or_default().push(stay);
        }
        self.paths.push((r as u32, path));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_path_becomes_stays_and_comes_out_whole() {
        let path = vec![3, 3, 4, 5, 5, 4];
        let stays: Vec<_> = stays_of(7, &path).collect();
        let stay = |from, to, came| Stay { from, to, robot: 7, came };
        assert_eq!(stays, vec![(3, stay(0, 1, 3)), (4, stay(2, 2, 3)), (5, stay(3, 4, 4)), (4, stay(5, FOREVER, 5))]);
        let mut table = Reservations::new(8, vec![vec![0, 1], path.clone()]);
        assert_eq!(table.stay_at(2, 4).map(|s| s.robot), Some(1));
        assert_eq!(table.stay_at(3, 4), None);
        assert_eq!(table.stay_at(1_000, 4).map(|s| s.robot), Some(1), "resting at its goal for ever");
        assert_eq!(table.stay_at(9, 1).map(|s| s.robot), Some(0));
        assert_eq!(table.remove(1), path);
        assert!((0..8).all(|c| table.stays(c).iter().all(|s| s.robot == 0)));
    }

    #[test]
    fn a_view_ignores_the_group_and_sees_its_new_paths() {
        let table = Reservations::new(6, vec![vec![0, 1, 2], vec![5, 4]]);
        let in_group = [true, false];
        let mut overlay = Overlay::default();
        overlay.insert(0, vec![0, 0, 1]);
        let view = View { base: &table, in_group: &in_group, overlay: &overlay };
        assert_eq!(view.occupant(1, 1), None, "the old path is ignored");
        assert_eq!(view.occupant(1, 0).map(|s| s.robot), Some(0), "the new one is seen");
        assert_eq!(view.occupant(9, 4).map(|s| s.robot), Some(1));
        let mut seen = Vec::new();
        view.for_each_stay(1, |s| seen.push(s));
        assert_eq!(seen, vec![Stay { from: 2, to: FOREVER, robot: 0, came: 0 }]);
    }
}
