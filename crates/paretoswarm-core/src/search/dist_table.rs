//! Distances to one goal, computed lazily: a breadth-first search from the goal that is
//! resumed only as far as a query needs (as LaCAM3's distance table does, Okumura AAMAS-24).
//!
//! Two layouts, chosen by the memory every robot's full table would take:
//! - dense: one u16 per free cell, the search running over the free cells' adjacency
//!   listed once for all tables of the grid (a flat array per table, no arithmetic per
//!   step). warehouse-20-40-10-2-2 (38,756 free cells) with 10,000 robots takes 775 MB.
//! - bricks, for grids where that is too much: a 3D map of 1.46 M cells with 1,000 robots
//!   would need 2.9 GB, so each table stores only the bricks (8 x 8 x 8 cells, 8 x 8 on a
//!   plane) its search has reached.
//!
//! The rare distance of 65,534 or more goes to a side table. A query costs O(1) once its
//! cell is reached; the search behind it costs each cell once over the table's life.
//!
//! The layout carries the command's [`Stop`]; a search polls it every few thousand cells,
//! and once it has said stop a query of a cell not reached yet answers at once with a
//! lower bound (the search frontier's distance) instead of searching on: every caller is
//! then on its way out, and none may hold the command past its deadline.

use std::collections::VecDeque;

use rustc_hash::FxHashMap;

use crate::error::Result;
use crate::stop::Stop;
use crate::world::grid::{CellIndex, Grid};

/// The distance of a cell the goal cannot reach.
pub const UNREACHABLE: u32 = u32::MAX;

/// Stored for a cell not reached yet. A distance d is stored as d + 1, so that a table
/// starts as zeroed memory: the allocator hands out untouched pages, and a table of
/// 38,756 cells for each of 10,000 robots costs only the pages its search reaches, and no
/// time before (filling 775 MB with a marker took a second, before any deadline check).
const UNSET: u16 = 0;
/// Stored for a distance that lives in the side table (d + 1 >= WIDE).
const WIDE: u16 = u16::MAX;

/// The stored form of distance d, or None when it goes to the side table.
#[inline]
fn stored(d: u32) -> Option<u16> {
    (d + 1 < WIDE as u32).then_some((d + 1) as u16)
}
/// No brick allocated.
const NO_BRICK: u32 = u32::MAX;
/// No free cell (a blocked one).
const BLOCKED: u32 = u32::MAX;

/// Bytes that full dense tables of every robot may take before bricks are used instead.
const DENSE_BUDGET: u64 = 1 << 30;
/// Cells a search expands between two looks at the stop.
const POLL_CELLS: u32 = 4096;

/// How the tables of one grid are stored; shared by every table of the grid.
#[derive(Debug, Clone)]
pub struct Layout {
    dims: [u32; 3],
    kind: Kind,
    stop: Stop,
}

#[derive(Debug, Clone)]
enum Kind {
    /// Free cells numbered 0.. (`id` per cell, BLOCKED for obstacles), and their free
    /// neighbours as `next[first[k]..first[k + 1]]`.
    Dense { id: Vec<u32>, cell: Vec<CellIndex>, first: Vec<u32>, next: Vec<u32> },
    /// Bricks of `side` cells, `count` of them along each axis.
    Bricks { side: [u32; 3], count: [u32; 3] },
}

impl Layout {
    /// Dense when `robots` full tables take at most [`DENSE_BUDGET`] bytes, else bricks of
    /// 8 cells a side (one cell deep on a single plane). No stop.
    pub fn new(grid: &Grid, robots: usize) -> Layout {
        Layout::polled(grid, robots, Stop::never()).expect("an unpolled layout is always built")
    }

    /// [`Layout::new`] polling `stop`, while the dense adjacency is listed (seconds on a
    /// grid of millions of cells) and in every search after: `LimitReached` when it said
    /// stop before the layout was built.
    pub fn polled(grid: &Grid, robots: usize, stop: Stop) -> Result<Layout> {
        let dims = grid.dims();
        let free = grid.free_count() as u64;
        let kind =
            if free * 2 * robots as u64 <= DENSE_BUDGET { Layout::dense(grid, &stop)? } else { Layout::bricks(dims) };
        Ok(Layout { dims, kind, stop })
    }

    /// The same layout polling `stop` (see the module's doc).
    pub fn with_stop(mut self, stop: Stop) -> Layout {
        self.stop = stop;
        self
    }

    fn dense(grid: &Grid, stop: &Stop) -> Result<Kind> {
        // Every pass over the cells polls: a grid of millions of cells takes seconds here.
        let mut id = vec![BLOCKED; grid.len()];
        let mut cell: Vec<CellIndex> = Vec::with_capacity(grid.free_count());
        for c in 0..grid.len() as u32 {
            if c % (16 * POLL_CELLS) == 0 {
                stop.check("the distance tables' layout")?;
            }
            if !grid.is_blocked(c) {
                id[c as usize] = cell.len() as u32;
                cell.push(c);
            }
        }
        let (mut first, mut next) = (Vec::with_capacity(cell.len() + 1), Vec::new());
        let mut out = [0; 6];
        for (k, &c) in cell.iter().enumerate() {
            if k % (16 * POLL_CELLS as usize) == 0 {
                stop.check("the distance tables' layout")?;
            }
            first.push(next.len() as u32);
            let n = grid.free_neighbours(c, &mut out);
            next.extend(out[..n].iter().map(|&v| id[v as usize]));
        }
        first.push(next.len() as u32);
        Ok(Kind::Dense { id, cell, first, next })
    }

    fn bricks(dims: [u32; 3]) -> Kind {
        let side = [8, 8, if dims[2] > 1 { 8 } else { 1 }];
        let count = [0, 1, 2].map(|k| dims[k].div_ceil(side[k]));
        Kind::Bricks { side, count }
    }

    /// True for the dense layout.
    pub fn is_dense(&self) -> bool {
        matches!(self.kind, Kind::Dense { .. })
    }

    fn bricks_count(&self) -> usize {
        match &self.kind {
            Kind::Bricks { count, .. } => (count[0] * count[1] * count[2]) as usize,
            Kind::Dense { .. } => 0,
        }
    }

    fn cells_per_brick(&self) -> usize {
        match &self.kind {
            Kind::Bricks { side, .. } => (side[0] * side[1] * side[2]) as usize,
            Kind::Dense { .. } => 0,
        }
    }

    /// (brick, offset inside the brick) of cell coordinates: shifts and products only,
    /// bricks being 8 (or 1) cells a side.
    #[inline]
    fn locate_xyz(&self, [x, y, z]: [u32; 3]) -> (usize, usize) {
        let Kind::Bricks { side, count } = &self.kind else { unreachable!("bricks only") };
        let zs = if side[2] == 8 { 3 } else { 0 };
        let brick = (x >> 3) + count[0] * ((y >> 3) + count[1] * (z >> zs));
        let offset = (x & 7) + 8 * ((y & 7) + 8 * (z & ((1 << zs) - 1)));
        (brick as usize, offset as usize)
    }

    fn xyz(&self, c: CellIndex) -> [u32; 3] {
        let [nx, ny, _] = self.dims;
        [c % nx, (c / nx) % ny, c / (nx * ny)]
    }
}

/// Lazily computed distances from every cell to one goal.
#[derive(Debug, Clone)]
pub struct DistTable {
    goal: CellIndex,
    body: Body,
    wide: FxHashMap<CellIndex, u32>,
    /// Cells expanded since the stop was last looked at.
    unpolled: u32,
}

#[derive(Debug, Clone)]
enum Body {
    /// Per free cell (by its number); the frontier as free-cell numbers.
    Dense { dist: Vec<u16>, queue: VecDeque<u32> },
    /// Per brick its start in `storage`; the frontier as coordinates (no division per
    /// expansion).
    Bricks { directory: Vec<u32>, storage: Vec<u16>, queue: VecDeque<[u32; 3]> },
    /// A table lent out (see [`DistTables::take`]): must not be asked.
    Lent,
}

impl DistTable {
    /// A table for `goal` (a free cell), nothing searched yet but the goal itself.
    pub fn new(layout: &Layout, goal: CellIndex) -> DistTable {
        let body = match &layout.kind {
            Kind::Dense { id, cell, .. } => {
                let mut dist = vec![UNSET; cell.len()];
                let g = id[goal as usize];
                dist[g as usize] = 1;
                Body::Dense { dist, queue: VecDeque::from([g]) }
            }
            Kind::Bricks { .. } => Body::Bricks {
                directory: vec![NO_BRICK; layout.bricks_count()],
                storage: Vec::new(),
                queue: VecDeque::from([layout.xyz(goal)]),
            },
        };
        let mut table = DistTable { goal, body, wide: FxHashMap::default(), unpolled: 0 };
        if let Body::Bricks { .. } = table.body {
            table.set_brick(layout, layout.xyz(goal), goal, 0);
        }
        table
    }

    /// The goal this table measures to.
    pub fn goal(&self) -> CellIndex {
        self.goal
    }

    /// Shortest number of steps from `c` to the goal, or [`UNREACHABLE`]; resumes the
    /// search until `c` is reached or the goal's component is exhausted. Once the
    /// layout's stop has said stop, a lower bound for a cell not reached yet.
    pub fn get(&mut self, grid: &Grid, layout: &Layout, c: CellIndex) -> u32 {
        if grid.is_blocked(c) {
            return UNREACHABLE;
        }
        match &layout.kind {
            Kind::Dense { id, first, next, cell } => self.get_dense(layout, id[c as usize], (first, next, cell)),
            Kind::Bricks { .. } => self.get_bricks(grid, layout, c),
        }
    }

    /// True when the search should stop (polled every [`POLL_CELLS`] expansions).
    #[inline]
    fn stopped(&mut self, layout: &Layout) -> bool {
        self.unpolled += 1;
        if self.unpolled < POLL_CELLS {
            return false;
        }
        self.unpolled = 0;
        layout.stop.expired()
    }

    fn get_dense(&mut self, layout: &Layout, k: u32, (first, next, cell): (&[u32], &[u32], &[CellIndex])) -> u32 {
        let mut stopped = false;
        let wide = &mut self.wide;
        let unpolled = &mut self.unpolled;
        let Body::Dense { dist, queue } = &mut self.body else { panic!("a lent distance table was asked") };
        let read = |dist: &[u16], wide: &FxHashMap<CellIndex, u32>, k: u32| match dist[k as usize] {
            UNSET => UNREACHABLE,
            WIDE => wide[&cell[k as usize]],
            d => d as u32 - 1,
        };
        while dist[k as usize] == UNSET {
            let Some(&u) = queue.front() else { break };
            *unpolled += 1;
            if *unpolled >= POLL_CELLS {
                *unpolled = 0;
                if layout.stop.expired() {
                    stopped = true;
                    break;
                }
            }
            queue.pop_front();
            let du = read(dist, wide, u) + 1;
            for &v in &next[first[u as usize] as usize..first[u as usize + 1] as usize] {
                if dist[v as usize] == UNSET {
                    match stored(du) {
                        Some(d) => dist[v as usize] = d,
                        None => {
                            dist[v as usize] = WIDE;
                            wide.insert(cell[v as usize], du);
                        }
                    }
                    queue.push_back(v);
                }
            }
        }
        if stopped && dist[k as usize] == UNSET {
            // Every cell not reached yet is at least as far as the frontier.
            return queue.front().map_or(UNREACHABLE, |&u| read(dist, wide, u));
        }
        if queue.is_empty() {
            queue.shrink_to_fit();
        }
        read(dist, wide, k)
    }

    #[inline]
    fn stored_brick(&self, (b, o): (usize, usize), c: CellIndex) -> u32 {
        let Body::Bricks { directory, storage, .. } = &self.body else { panic!("a lent distance table was asked") };
        let start = directory[b];
        if start == NO_BRICK {
            return UNREACHABLE;
        }
        match storage[start as usize + o] {
            UNSET => UNREACHABLE,
            WIDE => self.wide[&c],
            d => d as u32 - 1,
        }
    }

    fn set_brick(&mut self, layout: &Layout, p: [u32; 3], c: CellIndex, d: u32) {
        let (b, o) = layout.locate_xyz(p);
        let per_brick = layout.cells_per_brick();
        let Body::Bricks { directory, storage, .. } = &mut self.body else { panic!("a lent distance table was asked") };
        if directory[b] == NO_BRICK {
            directory[b] = storage.len() as u32;
            storage.resize(storage.len() + per_brick, UNSET);
        }
        let slot = directory[b] as usize + o;
        match stored(d) {
            Some(v) => storage[slot] = v,
            None => {
                storage[slot] = WIDE;
                self.wide.insert(c, d);
            }
        }
    }

    fn get_bricks(&mut self, grid: &Grid, layout: &Layout, c: CellIndex) -> u32 {
        let target = layout.locate_xyz(layout.xyz(c));
        let known = self.stored_brick(target, c);
        if known != UNREACHABLE {
            return known;
        }
        let [nx, ny, nz] = layout.dims;
        let blocked = grid.blocked_flags();
        loop {
            let Body::Bricks { queue, .. } = &mut self.body else { unreachable!() };
            let Some(&p) = queue.front() else { break };
            if self.stopped(layout) {
                let u = p[0] + nx * (p[1] + ny * p[2]);
                return self.stored_brick(layout.locate_xyz(p), u);
            }
            let Body::Bricks { queue, .. } = &mut self.body else { unreachable!() };
            queue.pop_front();
            let [x, y, z] = p;
            let u = x + nx * (y + ny * z);
            let du = self.stored_brick(layout.locate_xyz(p), u);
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
                if blocked[v as usize] || self.stored_brick(layout.locate_xyz(q), v) != UNREACHABLE {
                    continue;
                }
                self.set_brick(layout, q, v, du + 1);
                let Body::Bricks { queue, .. } = &mut self.body else { unreachable!() };
                queue.push_back(q);
            }
            if self.stored_brick(target, c) != UNREACHABLE {
                break;
            }
        }
        self.stored_brick(target, c)
    }

    /// Bytes held by this table.
    pub fn bytes(&self) -> usize {
        let body = match &self.body {
            Body::Dense { dist, queue } => dist.capacity() * 2 + queue.capacity() * 4,
            Body::Bricks { directory, storage, queue } => {
                directory.len() * 4 + storage.capacity() * 2 + queue.capacity() * 12
            }
            Body::Lent => 0,
        };
        body + self.wide.len() * 16
    }
}

/// One lazy table per robot, over one grid.
#[derive(Debug, Clone)]
pub struct DistTables {
    layout: Layout,
    tables: Vec<DistTable>,
}

impl DistTables {
    /// A table for each goal of `goals`, in the layout [`Layout::new`] picks.
    pub fn new(grid: &Grid, goals: &[CellIndex]) -> DistTables {
        DistTables::with_layout(Layout::new(grid, goals.len()), goals)
    }

    /// A table for each goal of `goals` in `layout`.
    pub fn with_layout(layout: Layout, goals: &[CellIndex]) -> DistTables {
        let tables = goals.iter().map(|&g| DistTable::new(&layout, g)).collect();
        DistTables { layout, tables }
    }

    /// Steps from `c` to robot r's goal, or [`UNREACHABLE`] (see [`DistTable::get`]).
    pub fn get(&mut self, grid: &Grid, r: usize, c: CellIndex) -> u32 {
        self.tables[r].get(grid, &self.layout, c)
    }

    /// Steps from each robot's `cells[r]` to its goal, the searches run in parallel (each
    /// table is its own, so the result does not depend on the threads). The searches poll
    /// `stop` during this call, ended at the layout's deadline too; the layout's own stop
    /// is asked between chunks of robots, where `between` is called (progress reports).
    /// `LimitReached` when either said stop; the tables keep what they searched, and
    /// resume from there.
    pub fn get_all(
        &mut self,
        grid: &Grid,
        cells: &[CellIndex],
        stop: &Stop,
        between: impl FnMut(),
    ) -> Result<Vec<u32>> {
        let call = match self.layout.stop.deadline() {
            Some(deadline) => stop.until(deadline),
            None => stop.clone(),
        };
        let own = std::mem::replace(&mut self.layout.stop, call);
        let out = self.get_all_polled(grid, cells, &own, between);
        self.layout.stop = own;
        out
    }

    fn get_all_polled(
        &mut self,
        grid: &Grid,
        cells: &[CellIndex],
        own: &Stop,
        mut between: impl FnMut(),
    ) -> Result<Vec<u32>> {
        use rayon::prelude::*;
        let layout = &self.layout;
        let chunk = 4 * rayon::current_num_threads();
        let mut out = Vec::with_capacity(cells.len());
        for (tables, cells) in self.tables.chunks_mut(chunk).zip(cells.chunks(chunk)) {
            between();
            own.check("the distance search")?;
            layout.stop.check("the distance search")?;
            let part: Vec<u32> =
                tables.par_iter_mut().zip(cells.par_iter()).map(|(t, &c)| t.get(grid, layout, c)).collect();
            out.extend(part);
        }
        // A search the stop cut short answered a bound only.
        layout.stop.check("the distance search")?;
        Ok(out)
    }

    /// How the tables are stored, for a table taken out with [`Self::take`].
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Robot r's table, taken out so that a task of its own can extend it (a placeholder
    /// stays, which must not be asked); give it back with [`Self::put_back`].
    pub fn take(&mut self, r: usize) -> DistTable {
        let goal = self.tables[r].goal;
        let placeholder = DistTable { goal, body: Body::Lent, wide: FxHashMap::default(), unpolled: 0 };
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

    /// Bytes held by all tables and the layout.
    pub fn bytes(&self) -> usize {
        let layout = match &self.layout.kind {
            Kind::Dense { id, cell, first, next } => 4 * (id.len() + cell.len() + first.len() + next.len()),
            Kind::Bricks { .. } => 0,
        };
        layout + self.tables.iter().map(DistTable::bytes).sum::<usize>()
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

    fn both_layouts(grid: &Grid) -> [Layout; 2] {
        let dims = grid.dims();
        [
            Layout { dims, kind: Layout::dense(grid, &Stop::never()).unwrap(), stop: Stop::never() },
            Layout { dims, kind: Layout::bricks(dims), stop: Stop::never() },
        ]
    }

    #[test]
    fn lazy_distances_equal_a_full_search_in_any_query_order() {
        let mut rng = XorShift(7);
        for dims in [[9, 7, 1], [5, 6, 4], [20, 3, 1], [17, 9, 10]] {
            let cells = (dims[0] * dims[1] * dims[2]) as usize;
            let blocked: Vec<bool> = (0..cells).map(|_| rng.below(4) == 0).collect();
            let grid = Grid::new(dims, blocked).unwrap();
            for layout in both_layouts(&grid) {
                for goal in (0..cells as u32).filter(|&c| !grid.is_blocked(c)).take(6) {
                    let reference = full_bfs(&grid, goal);
                    let mut table = DistTable::new(&layout, goal);
                    for _ in 0..3 * cells {
                        let c = rng.below(cells as u64);
                        let expected = if grid.is_blocked(c) { UNREACHABLE } else { reference[c as usize] };
                        assert_eq!(table.get(&grid, &layout, c), expected, "goal {goal} cell {c}");
                    }
                }
            }
        }
    }

    #[test]
    fn the_layout_is_dense_while_full_tables_fit_the_budget() {
        let grid = Grid::empty([100, 100, 1]).unwrap();
        assert!(Layout::new(&grid, 1000).is_dense());
        assert!(!Layout::new(&grid, 100_000).is_dense());
    }

    #[test]
    fn a_short_query_on_a_big_grid_touches_few_bricks() {
        let grid = Grid::empty([105, 132, 105]).unwrap();
        let layout = Layout::new(&grid, 1000);
        assert!(!layout.is_dense());
        let mut tables = DistTables::with_layout(layout, &[grid.index([50, 50, 50])]);
        assert_eq!(tables.get(&grid, 0, grid.index([55, 52, 47])), 10);
        assert!(tables.bytes() < 200_000, "{} bytes for a distance of 10", tables.bytes());
    }

    #[test]
    fn far_distances_go_to_the_side_table() {
        // A snake 70,000 cells long: the far end is 69,999 steps away.
        let (w, h) = (350u32, 400u32);
        let blocked: Vec<bool> =
            (0..w * h).map(|c| (c / w) % 2 == 1 && (c % w != if (c / w) % 4 == 1 { w - 1 } else { 0 })).collect();
        let grid = Grid::new([w, h, 1], blocked).unwrap();
        let reference = full_bfs(&grid, 0);
        let far = (0..grid.len() as u32)
            .filter(|&c| reference[c as usize] != UNREACHABLE)
            .max_by_key(|&c| reference[c as usize])
            .unwrap();
        assert!(reference[far as usize] > WIDE as u32);
        for layout in both_layouts(&grid) {
            let mut t = DistTable::new(&layout, 0);
            assert_eq!(t.get(&grid, &layout, far), reference[far as usize]);
            assert_eq!(t.get(&grid, &layout, 1), 1);
            assert!(!t.wide.is_empty());
        }
    }

    #[test]
    fn a_stopped_search_answers_a_lower_bound_at_once() {
        let grid = Grid::empty([300, 300, 1]).unwrap();
        let reference = full_bfs(&grid, 0);
        for layout in both_layouts(&grid) {
            let stop = Stop::never();
            stop.cancel();
            let layout = layout.with_stop(stop);
            let mut t = DistTable::new(&layout, 0);
            let far = grid.index([299, 299, 0]);
            let bound = t.get(&grid, &layout, far);
            assert!(bound < reference[far as usize] / 4, "{bound}: the search stopped near the goal");
            let mut tables = DistTables::with_layout(layout, &[0]);
            assert!(tables.get_all(&grid, &[far], &Stop::never(), || {}).is_err());
        }
    }
}
