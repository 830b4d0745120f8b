//! What every planner returns: one cell per robot per time step, with costs.

use crate::world::grid::{CellIndex, Grid};

/// Per-robot costs of a solution, in time steps.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Costs {
    /// First time from which every robot stays at its goal.
    pub makespan: usize,
    /// Σ_r arrival_r.
    pub sum_of_costs: usize,
    /// First time from which robot r stays at its goal.
    pub arrivals: Vec<usize>,
}

/// A solution: `cells[r][t]` is robot r's cell at time t = 0..=makespan (every robot's
/// list has the same length; robots that arrived early wait at their goals).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Solution {
    pub cells: Vec<Vec<CellIndex>>,
    pub costs: Costs,
}

impl Solution {
    /// A solution of `cells`, padded to a common length with each robot's last cell, its
    /// costs measured against the goals (each robot's last cell).
    pub fn from_cells(mut cells: Vec<Vec<CellIndex>>) -> Solution {
        let steps = cells.iter().map(Vec::len).max().unwrap_or(1).max(1);
        for c in &mut cells {
            let last = *c.last().expect("a robot's cells start with its start");
            c.resize(steps, last);
        }
        let arrivals: Vec<usize> = cells
            .iter()
            .map(|c| {
                let goal = c[c.len() - 1];
                c.iter().rposition(|&x| x != goal).map_or(0, |t| t + 1)
            })
            .collect();
        let makespan = arrivals.iter().copied().max().unwrap_or(0);
        for c in &mut cells {
            c.truncate(makespan + 1);
        }
        Solution { costs: Costs { makespan, sum_of_costs: arrivals.iter().sum(), arrivals }, cells }
    }

    /// Number of robots.
    pub fn robots(&self) -> usize {
        self.cells.len()
    }

    /// Robot r's cells as grid coordinates.
    pub fn coordinates(&self, grid: &Grid, r: usize) -> Vec<[u32; 3]> {
        self.cells[r].iter().map(|&c| grid.cell(c)).collect()
    }
}

/// Lower bounds of an instance's costs from single-robot shortest distances (steps).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LowerBounds {
    /// Σ_r dist(start_r, goal_r): no plan's sum of costs is lower.
    pub sum_of_costs: usize,
    /// max_r dist(start_r, goal_r): no plan's makespan is lower.
    pub makespan: usize,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrival_is_the_last_arrival_and_lists_are_padded() {
        let s = Solution::from_cells(vec![vec![0, 1, 2], vec![5, 6, 5, 6, 7, 7, 7]]);
        assert_eq!(s.costs.arrivals, vec![2, 4]);
        assert_eq!((s.costs.makespan, s.costs.sum_of_costs), (4, 6));
        assert_eq!(s.cells[0], vec![0, 1, 2, 2, 2]);
        assert_eq!(s.cells[1].len(), 5);
    }
}
