//! Single-robot A* on the grid (seed §3.2): unit step cost, 6-connected moves, L1 (default,
//! exact on an empty grid) or L2 heuristic, deterministic tie-breaking.
//!
//! The search keeps flat per-cell arrays in a reusable [`SearchBuffer`]; a generation stamp
//! makes "clearing" them O(1), so a query costs only the cells it touches.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::error::{invalid, Error, Result};
use crate::stop::{Poll, Stop};
use crate::world::grid::{CellIndex, Grid};

/// A path as the flat indices of its cells, start first, goal last.
pub type Path = Vec<CellIndex>;

/// Distance estimate to the goal, in cells. Both are admissible for 6-connected unit moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Heuristic {
    /// Manhattan distance: exact in free space, the seed's choice.
    #[default]
    L1,
    /// Euclidean distance: weaker, so A* expands more, and its paths zig-zag (seed §4.1).
    L2,
}

impl Heuristic {
    fn estimate(self, a: [u32; 3], b: [u32; 3]) -> f64 {
        let d = [0, 1, 2].map(|k| a[k].abs_diff(b[k]) as f64);
        match self {
            Heuristic::L1 => d[0] + d[1] + d[2],
            Heuristic::L2 => (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt(),
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct OpenNode {
    f: f64,
    g: f64,
    cell: CellIndex,
}

impl PartialEq for OpenNode {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for OpenNode {}
impl PartialOrd for OpenNode {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for OpenNode {
    /// Max-heap order: lowest f first, then the deepest node (largest g, which walks
    /// straight through the many f-ties of a grid), then the lowest cell index.
    fn cmp(&self, other: &Self) -> Ordering {
        other.f.total_cmp(&self.f).then(self.g.total_cmp(&other.g)).then(other.cell.cmp(&self.cell))
    }
}

/// Per-cell scratch arrays for repeated searches on grids of one size.
#[derive(Debug, Clone)]
pub struct SearchBuffer {
    g: Vec<f64>,
    parent: Vec<CellIndex>,
    seen: Vec<u32>,
    closed: Vec<u32>,
    generation: u32,
    heap: BinaryHeap<OpenNode>,
    /// Number of earlier alternative paths through each cell (the seed's b(n)); all zero
    /// between calls of [`crate::search::alternatives::alternative_paths`].
    pub(crate) uses: Vec<u16>,
    /// Cells expanded by the last search.
    pub expanded: u64,
}

impl SearchBuffer {
    /// Scratch space for a grid of `cells` cells.
    pub fn new(cells: usize) -> SearchBuffer {
        SearchBuffer {
            g: vec![0.0; cells],
            parent: vec![0; cells],
            seen: vec![0; cells],
            closed: vec![0; cells],
            generation: 0,
            heap: BinaryHeap::new(),
            uses: vec![0; cells],
            expanded: 0,
        }
    }

    fn begin(&mut self, cells: usize) {
        if self.g.len() != cells {
            *self = SearchBuffer::new(cells);
        }
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            self.seen.fill(0);
            self.closed.fill(0);
            self.generation = 1;
        }
        self.heap.clear();
        self.expanded = 0;
    }
}

/// Check that `start` and `goal` are in bounds and free.
pub fn check_endpoints(grid: &Grid, start: CellIndex, goal: CellIndex) -> Result<()> {
    for (what, c) in [("start", start), ("goal", goal)] {
        if c as usize >= grid.len() {
            return invalid(format!("{what} index {c} is outside the grid"));
        }
        if grid.is_blocked(c) {
            return invalid(format!("{what} {:?} is inside an obstacle", grid.cell(c)));
        }
    }
    Ok(())
}

/// A shortest 6-connected path from `start` to `goal` (length = cells − 1 steps).
pub fn shortest_path(
    grid: &Grid,
    start: CellIndex,
    goal: CellIndex,
    heuristic: Heuristic,
    buffer: &mut SearchBuffer,
) -> Result<Path> {
    check_endpoints(grid, start, goal)?;
    search(grid, start, goal, heuristic, 0.0, buffer, &mut Poll::new(&Stop::never(), u32::MAX))?
        .ok_or_else(|| unreachable_goal(grid, start, goal))
}

pub(crate) fn unreachable_goal(grid: &Grid, start: CellIndex, goal: CellIndex) -> Error {
    Error::NoSolution(format!("goal {:?} is not reachable from start {:?}", grid.cell(goal), grid.cell(start)))
}

/// A* where entering cell `n` costs `1 + penalty * buffer.uses[n]` (the seed's
/// `f = g + h + b(n)·p`, with the reuse term accumulated along the path so that it is a
/// real path cost and A* stays exact for it). Endpoints must already be checked.
/// `LimitReached` when `poll` says stop (a search on a large map expands millions of cells).
pub(crate) fn search(
    grid: &Grid,
    start: CellIndex,
    goal: CellIndex,
    heuristic: Heuristic,
    penalty: f64,
    buffer: &mut SearchBuffer,
    poll: &mut Poll,
) -> Result<Option<Path>> {
    buffer.begin(grid.len());
    let generation = buffer.generation;
    let goal_cell = grid.cell(goal);
    let mut neighbours = [0; 6];
    buffer.g[start as usize] = 0.0;
    buffer.seen[start as usize] = generation;
    let h0 = heuristic.estimate(grid.cell(start), goal_cell);
    buffer.heap.push(OpenNode { f: h0, g: 0.0, cell: start });
    while let Some(node) = buffer.heap.pop() {
        let current = node.cell as usize;
        if buffer.closed[current] == generation {
            continue;
        }
        poll.check("the path search")?;
        buffer.closed[current] = generation;
        buffer.expanded += 1;
        if node.cell == goal {
            return Ok(Some(trace_back(&buffer.parent, start, goal)));
        }
        let count = grid.free_neighbours(node.cell, &mut neighbours);
        for &next in &neighbours[..count] {
            let n = next as usize;
            if buffer.closed[n] == generation {
                continue;
            }
            let g = node.g + 1.0 + penalty * f64::from(buffer.uses[n]);
            if buffer.seen[n] == generation && buffer.g[n] <= g {
                continue;
            }
            buffer.seen[n] = generation;
            buffer.g[n] = g;
            buffer.parent[n] = node.cell;
            let f = g + heuristic.estimate(grid.cell(next), goal_cell);
            buffer.heap.push(OpenNode { f, g, cell: next });
        }
    }
    Ok(None)
}

fn trace_back(parent: &[CellIndex], start: CellIndex, goal: CellIndex) -> Path {
    let mut path = vec![goal];
    let mut cell = goal;
    while cell != start {
        cell = parent[cell as usize];
        path.push(cell);
    }
    path.reverse();
    path
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::collections::VecDeque;

    /// Independent breadth-first distance, the oracle for A*'s path length.
    fn bfs_distance(grid: &Grid, start: CellIndex, goal: CellIndex) -> Option<usize> {
        let mut dist = vec![usize::MAX; grid.len()];
        let mut queue = VecDeque::from([start]);
        dist[start as usize] = 0;
        while let Some(c) = queue.pop_front() {
            let [x, y, z] = grid.cell(c).map(i64::from);
            for d in [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]] {
                let n = [x + d[0], y + d[1], z + d[2]];
                if !grid.contains(n) {
                    continue;
                }
                let ni = grid.index(n.map(|v| v as u32));
                if !grid.is_blocked(ni) && dist[ni as usize] == usize::MAX {
                    dist[ni as usize] = dist[c as usize] + 1;
                    queue.push_back(ni);
                }
            }
        }
        (dist[goal as usize] != usize::MAX).then_some(dist[goal as usize])
    }

    fn assert_valid_path(grid: &Grid, path: &Path, start: CellIndex, goal: CellIndex) {
        assert_eq!(path.first(), Some(&start));
        assert_eq!(path.last(), Some(&goal));
        for w in path.windows(2) {
            assert!(Grid::adjacent(grid.cell(w[0]), grid.cell(w[1])));
            assert!(!grid.is_blocked(w[1]));
        }
    }

    #[test]
    fn goes_around_a_wall() {
        // 5 x 5 plane, wall at y = 2 from x = 0 to 3.
        let blocked = (0..25).map(|i| i / 5 == 2 && i % 5 < 4).collect();
        let g = Grid::new([5, 5, 1], blocked).unwrap();
        let mut buf = SearchBuffer::new(g.len());
        let (s, t) = (g.index([0, 0, 0]), g.index([0, 4, 0]));
        let p = shortest_path(&g, s, t, Heuristic::L1, &mut buf).unwrap();
        assert_valid_path(&g, &p, s, t);
        assert_eq!(p.len() - 1, 12);
    }

    #[test]
    fn start_equal_to_goal_is_a_one_cell_path() {
        let g = Grid::empty([3, 3, 3]).unwrap();
        let mut buf = SearchBuffer::new(g.len());
        assert_eq!(shortest_path(&g, 4, 4, Heuristic::L1, &mut buf).unwrap(), vec![4]);
    }

    #[test]
    fn blocked_and_unreachable_endpoints_are_errors() {
        let blocked = (0..9).map(|i| i % 3 == 1).collect();
        let g = Grid::new([3, 3, 1], blocked).unwrap();
        let mut buf = SearchBuffer::new(g.len());
        let err = shortest_path(&g, 0, 2, Heuristic::L1, &mut buf).unwrap_err();
        assert!(matches!(err, Error::NoSolution(_)), "{err}");
        let err = shortest_path(&g, 1, 2, Heuristic::L1, &mut buf).unwrap_err();
        assert!(err.to_string().contains("inside an obstacle"), "{err}");
    }

    fn random_grid() -> impl Strategy<Value = Grid> {
        (1u32..9, 1u32..9, 1u32..4, 0.0f64..0.45, any::<u64>()).prop_map(|(nx, ny, nz, density, seed)| {
            let mut state = seed | 1;
            let blocked = (0..nx * ny * nz)
                .map(|_| {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    (state % 1000) as f64 / 1000.0 < density
                })
                .collect();
            Grid::new([nx, ny, nz], blocked).unwrap()
        })
    }

    proptest! {
        #[test]
        fn astar_length_equals_bfs_distance(grid in random_grid(), a in any::<u32>(), b in any::<u32>(), l2 in any::<bool>()) {
            let n = grid.len() as u32;
            let (s, t) = (a % n, b % n);
            prop_assume!(!grid.is_blocked(s) && !grid.is_blocked(t));
            let heuristic = if l2 { Heuristic::L2 } else { Heuristic::L1 };
            let mut buf = SearchBuffer::new(grid.len());
            match (shortest_path(&grid, s, t, heuristic, &mut buf), bfs_distance(&grid, s, t)) {
                (Ok(p), Some(d)) => { assert_valid_path(&grid, &p, s, t); prop_assert_eq!(p.len() - 1, d); }
                (Err(Error::NoSolution(_)), None) => {}
                (got, want) => prop_assert!(false, "A* {:?} but BFS {:?}", got, want),
            }
        }
    }
}
