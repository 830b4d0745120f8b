//! Distances to one goal, computed lazily: a breadth-first search from the goal that is
//! resumed only as far as a query needs (as LaCAM3's distance table does, Okumura AAMAS-24).
//!
//! Memory is the point. A 3D map of 1.46 M cells with 1,000 robots would need 5.8 GB as one
//! u32 table per robot; here each robot stores only the bricks (8 x 8 x 8 cells, 8 x 8 on a
//! plane) its search has reached, as u16. The rare distance of 65,535 or more goes to a
//! side table. A query costs O(1) once its cell is reached; the search behind it costs each
//! cell once over the table's life.

use std::collections::VecDeque;

use rustc_hash::FxHashMap;

use crate::world::grid::{CellIndex, Grid};

/// The distance of a cell the goal cannot reach.
pub const UNREACHABLE: u32 = u32::MAX;

/// Stored for a cell not reached yet.
const UNSET: u16 = u16::MAX;
/// Stored for a distance that lives in the side table.
const WIDE: u16 = u16::MAX - 1;
/// No brick allocated.
const NO_BRICK: u32 = u32::MAX;

/// How the grid is cut into bricks; shared by every table of one grid.
#[derive(Debug, Clone)]
pub struct Bricks {
    dims: [u32; 3],
    side: [u32; 3],
    count: [u32; 3],
    /// One brick: the whole grid, when every robot's full table fits the budget.
    whole: bool,
}

/// Bytes that full tables of every robot may take before bricks are used instead.
const DENSE_BUDGET: u64 = 512 << 20;

impl Bricks {
    /// Bricks of 8 cells a side (one cell deep on a single plane), or one brick for the
    /// whole grid when `robots` full u16 tables take at most [`DENSE_BUDGET`] bytes.
    pub fn new(dims: [u32; 3], robots: usize) -> Bricks {
        let cells = dims.iter().map(|&d| d as u64).product::<u64>();
        if cells * 2 * robots as u64 <= DENSE_BUDGET {
            return Bricks { dims, side: dims, count: [1, 1, 1], whole: true };
        }
        let side = [8, 8, if dims[2] > 1 { 8 } else { 1 }];
        let count = [0, 1, 2].map(|k| dims[k].div_ceil(side[k]));
        Bricks { dims, side, count, whole: false }
    }

    fn cells_per_brick(&self) -> usize {
        (self.side[0] * self.side[1] * self.side[2]) as usize
    }

    fn bricks(&self) -> usize {
        (self.count[0] * self.count[1] * self.count[2]) as usize
    }

    /// (brick, offset inside the brick) of a flat cell index.
    #[inline]
    fn locate(&self, c: CellIndex) -> (usize, usize) {
        if self.whole {
            return (0, c as usize);
        }
        let [nx, ny, _] = self.dims;
        self.locate_xyz([c % nx, (c / nx) % ny, c / (nx * ny)])
    }

    /// (brick, offset inside the brick) of cell coordinates: shifts and products only,
    /// bricks being 8 (or 1) cells a side.
    #[inline]
    fn locate_xyz(&self, [x, y, z]: [u32; 3]) -> (usize, usize) {
        if self.whole {
            return (0, (x + self.dims[0] * (y + self.dims[1] * z)) as usize);
        }
        let zs = if self.side[2] == 8 { 3 } else { 0 };
        let brick = (x >> 3) + self.count[0] * ((y >> 3) + self.count[1] * (z >> zs));
        let offset = (x & 7) + 8 * ((y & 7) + 8 * (z & ((1 << zs) - 1)));
        (brick as usize, offset as usize)
    }
}

/// Lazily computed distances from every cell to one goal.
#[derive(Debug, Clone)]
pub struct DistTable {
    goal: CellIndex,
    directory: Vec<u32>,
    storage: Vec<u16>,
    wide: FxHashMap<CellIndex, u32>,
    /// The search's frontier, as cell coordinates (no division per expansion).
    queue: VecDeque<[u32; 3]>,
}

impl DistTable {
    /// A table for `goal`, nothing searched yet but the goal itself.
    pub fn new(bricks: &Bricks, goal: CellIndex) -> DistTable {
        let mut table = DistTable {
            goal,
            directory: vec![NO_BRICK; bricks.bricks()],
            storage: Vec::new(),
            wide: FxHashMap::default(),
            queue: VecDeque::new(),
        };
        table.set(bricks, goal, 0);
        let [nx, ny, _] = bricks.dims;
        table.queue.push_back([goal % nx, (goal / nx) % ny, goal / (nx * ny)]);
        table
    }

    /// The goal this table measures to.
    pub fn goal(&self) -> CellIndex {
        self.goal
    }

    fn stored(&self, bricks: &Bricks, c: CellIndex) -> u32 {
        self.stored_at(bricks.locate(c), c)
    }

    #[inline]
    fn stored_at(&self, (b, o): (usize, usize), c: CellIndex) -> u32 {
        let start = self.directory[b];
        if start == NO_BRICK {
            return UNREACHABLE;
        }
        match self.storage[start as usize + o] {
            UNSET => UNREACHABLE,
            WIDE => self.wide[&c],
            d => d as u32,
        }
    }

    fn set(&mut self, bricks: &Bricks, c: CellIndex, d: u32) {
        self.set_at(bricks, bricks.locate(c), c, d)
    }

    fn set_at(&mut self, bricks: &Bricks, (b, o): (usize, usize), c: CellIndex, d: u32) {
        if self.directory[b] == NO_BRICK {
            self.directory[b] = self.storage.len() as u32;
            self.storage.resize(self.storage.len() + bricks.cells_per_brick(), UNSET);
        }
        let slot = self.directory[b] as usize + o;
        if d >= WIDE as u32 {
            self.storage[slot] = WIDE;
            self.wide.insert(c, d);
        } else {
            self.storage[slot] = d as u16;
        }
    }

    /// Shortest number of steps from `c` to the goal, or [`UNREACHABLE`]; resumes the
    /// search until `c` is reached or the goal's component is exhausted.
    pub fn get(&mut self, grid: &Grid, bricks: &Bricks, c: CellIndex) -> u32 {
        let known = self.stored(bricks, c);
        if known != UNREACHABLE || grid.is_blocked(c) {
            return known;
        }
        let [nx, ny, nz] = bricks.dims;
        let blocked = grid.blocked_flags();
        let target = bricks.locate(c);
        while let Some(p) = self.queue.pop_front() {
            let [x, y, z] = p;
            let u = x + nx * (y + ny * z);
            let du = self.stored_at(bricks.locate_xyz(p), u);
            let steps: [(bool, [u32; 3]); 6] = [
                (x + 1 < nx, [x.wrapping_add(1), y, z]),
                (x > 0, [x.wrapping_sub(1), y, z]),
                (y + 1 < ny, [x, y.wrapping_add(1), z]),
                (y > 0, [x, y.wrapping_sub(1), z]),
                (z + 1 < nz, [x, y, z.wrapping_add(1)]),
                (z > 0, [x, y, z.wrapping_sub(1)]),
            ];
            for (inside, q) in steps {
                if !inside {
                    continue;
                }
                let v = q[0] + nx * (q[1] + ny * q[2]);
                if blocked[v as usize] {
                    continue;
                }
                let at = bricks.locate_xyz(q);
                if self.stored_at(at, v) == UNREACHABLE {
                    self.set_at(bricks, at, v, du + 1);
                    self.queue.push_back(q);
                }
            }
            if self.stored_at(target, c) != UNREACHABLE {
                break;
            }
        }
        self.stored_at(target, c)
    }

    /// Bytes held by this table.
    pub fn bytes(&self) -> usize {
        self.directory.len() * 4 + self.storage.capacity() * 2 + self.queue.capacity() * 12 + self.wide.len() * 16
    }
}

/// One lazy table per robot, over one grid.
#[derive(Debug, Clone)]
pub struct DistTables {
    bricks: Bricks,
    tables: Vec<DistTable>,
}

impl DistTables {
    /// A table for each goal of `goals`.
    pub fn new(grid: &Grid, goals: &[CellIndex]) -> DistTables {
        let bricks = Bricks::new(grid.dims(), goals.len());
        let tables = goals.iter().map(|&g| DistTable::new(&bricks, g)).collect();
        DistTables { bricks, tables }
    }

    /// Steps from `c` to robot r's goal, or [`UNREACHABLE`].
    pub fn get(&mut self, grid: &Grid, r: usize, c: CellIndex) -> u32 {
        self.tables[r].get(grid, &self.bricks, c)
    }

    /// Steps from each robot's `cells[r]` to its goal, the searches run in parallel (each
    /// table is its own, so the result does not depend on the threads).
    /// `stop` is asked between chunks of robots; None when it said stop.
    pub fn get_all(&mut self, grid: &Grid, cells: &[CellIndex], mut stop: impl FnMut() -> bool) -> Option<Vec<u32>> {
        use rayon::prelude::*;
        let bricks = &self.bricks;
        let mut out = Vec::with_capacity(cells.len());
        for (tables, cells) in self.tables.chunks_mut(32).zip(cells.chunks(32)) {
            if stop() {
                return None;
            }
            let part: Vec<u32> =
                tables.par_iter_mut().zip(cells.par_iter()).map(|(t, &c)| t.get(grid, bricks, c)).collect();
            out.extend(part);
        }
        Some(out)
    }

    /// How the grid is cut into bricks, for a table taken out with [`Self::take`].
    pub fn bricks(&self) -> &Bricks {
        &self.bricks
    }

    /// Robot r's table, taken out so that a task of its own can extend it (an empty
    /// placeholder stays, which must not be asked); give it back with [`Self::put_back`].
    pub fn take(&mut self, r: usize) -> DistTable {
        let goal = self.tables[r].goal;
        let placeholder = DistTable {
            goal,
            directory: Vec::new(),
            storage: Vec::new(),
            wide: FxHashMap::default(),
            queue: VecDeque::new(),
        };
        std::mem::replace(&mut self.tables[r], placeholder)
    }

    /// Puts back robot r's table taken by [`Self::take`].
    pub fn put_back(&mut self, r: usize, table: DistTable) {
        debug_assert_eq!(table.goal, self.tables[r].goal);
        self.tables[r] = table;
    }

    /// Number of robots.
    pub fn len(&self) -> usize {
        self.tables.len()
    }

    /// True without robots.
    pub fn is_empty(&self) -> bool {
        self.tables.is_empty()
    }

    /// Bytes held by all tables.
    pub fn bytes(&self) -> usize {
        self.tables.iter().map(DistTable::bytes).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::XorShift;

    /// Plain breadth-first distances from `goal` over the whole grid, the reference.
    fn full_bfs(grid: &Grid, goal: CellIndex) -> Vec<u32> {
        let mut d = vec![UNREACHABLE; grid.len()];
        let mut q = VecDeque::from([goal]);
        d[goal as usize] = 0;
        let mut out = [0; 6];
        while let Some(u) = q.pop_front() {
            let n = grid.free_neighbours(u, &mut out);
            for &v in &out[..n] {
                if d[v as usize] == UNREACHABLE {
                    d[v as usize] = d[u as usize] + 1;
                    q.push_back(v);
                }
            }
        }
        d
    }

    #[test]
    fn lazy_distances_equal_a_full_search_in_any_query_order() {
        let mut rng = XorShift(7);
        for dims in [[9, 7, 1], [5, 6, 4], [20, 3, 1]] {
            let cells = (dims[0] * dims[1] * dims[2]) as usize;
            let blocked: Vec<bool> = (0..cells).map(|_| rng.below(4) == 0).collect();
            let grid = Grid::new(dims, blocked).unwrap();
            for bricks in [Bricks::new(dims, 1), Bricks::new(dims, usize::MAX)] {
                for goal in (0..cells as u32).filter(|&c| !grid.is_blocked(c)).take(6) {
                    let reference = full_bfs(&grid, goal);
                    let mut table = DistTable::new(&bricks, goal);
                    for _ in 0..3 * cells {
                        let c = rng.below(cells as u64);
                        let expected = if grid.is_blocked(c) { UNREACHABLE } else { reference[c as usize] };
                        assert_eq!(table.get(&grid, &bricks, c), expected, "goal {goal} cell {c}");
                    }
                }
            }
        }
    }

    #[test]
    fn a_short_query_on_a_big_grid_touches_few_bricks() {
        let grid = Grid::empty([105, 132, 105]).unwrap();
        let mut tables = DistTables { bricks: Bricks::new(grid.dims(), 1000), tables: Vec::new() };
        tables.tables.push(DistTable::new(&tables.bricks, grid.index([50, 50, 50])));
        assert_eq!(tables.get(&grid, 0, grid.index([55, 52, 47])), 10);
        assert!(tables.bytes() < 200_000, "{} bytes for a distance of 10", tables.bytes());
    }

    #[test]
    fn far_distances_go_to_the_side_table() {
        let bricks = Bricks::new([4, 4, 1], usize::MAX);
        let mut t = DistTable::new(&bricks, 0);
        t.set(&bricks, 5, 70_000);
        assert_eq!(t.stored(&bricks, 5), 70_000);
        assert_eq!(t.stored(&bricks, 6), UNREACHABLE);
    }
}
