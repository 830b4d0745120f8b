//! Connected components of the free cells (6-connected), used to tell "unreachable goal"
//! apart from "no path found" before any search runs.

use crate::world::grid::{CellIndex, Grid};

/// Label of a blocked cell.
pub const NO_COMPONENT: u32 = u32::MAX;

/// One label per cell (components numbered 0.. in order of their lowest cell index)
/// and the size of each component in cells.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Components {
    pub labels: Vec<u32>,
    pub sizes: Vec<u32>,
}

impl Components {
    /// True when both cells are free and in the same component.
    pub fn connected(&self, a: CellIndex, b: CellIndex) -> bool {
        let la = self.labels[a as usize];
        la != NO_COMPONENT && la == self.labels[b as usize]
    }
}

/// Label the free cells of `grid` by breadth-first flood fill.
pub fn connected_components(grid: &Grid) -> Components {
    let mut labels = vec![NO_COMPONENT; grid.len()];
    let mut sizes = Vec::new();
    let mut queue = Vec::new();
    let mut neighbours = [0; 6];
    for seed in 0..grid.len() as CellIndex {
        if grid.is_blocked(seed) || labels[seed as usize] != NO_COMPONENT {
            continue;
        }
        let label = sizes.len() as u32;
        labels[seed as usize] = label;
        queue.clear();
        queue.push(seed);
        let mut head = 0;
        while head < queue.len() {
            let cell = queue[head];
            head += 1;
            let count = grid.free_neighbours(cell, &mut neighbours);
            for &n in &neighbours[..count] {
                if labels[n as usize] == NO_COMPONENT {
                    labels[n as usize] = label;
                    queue.push(n);
                }
            }
        }
        sizes.push(queue.len() as u32);
    }
    Components { labels, sizes }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wall_splits_a_plane_in_two() {
        // 5 x 3 plane with a full wall at x = 2.
        let blocked = (0..15).map(|i| i % 5 == 2).collect();
        let g = Grid::new([5, 3, 1], blocked).unwrap();
        let c = connected_components(&g);
        assert_eq!(c.sizes, vec![6, 6]);
        assert!(c.connected(g.index([0, 0, 0]), g.index([1, 2, 0])));
        assert!(!c.connected(g.index([0, 0, 0]), g.index([4, 0, 0])));
        assert_eq!(c.labels[g.index([2, 1, 0]) as usize], NO_COMPONENT);
    }
}
