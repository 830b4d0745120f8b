//! From a coordination (joint index states over time) to per-robot schedules and costs.

use crate::coordination::solvers::Coordination;
pub use crate::solution::Costs;

/// Makespan, sum of arrival times and arrivals of `c` for paths of lengths `lens` (cells).
pub fn costs(c: &Coordination, lens: &[u32]) -> Costs {
    let arrivals: Vec<usize> = (0..lens.len())
        .map(|r| {
            let end = lens[r] - 1;
            c.states.iter().rposition(|s| s[r] != end).map_or(0, |t| t + 1)
        })
        .collect();
    Costs { makespan: arrivals.iter().copied().max().unwrap_or(0), sum_of_costs: arrivals.iter().sum(), arrivals }
}

/// Robot r's path index at each time step 0..=makespan.
pub fn robot_schedule(c: &Coordination, r: usize) -> Vec<u32> {
    c.states.iter().map(|s| s[r]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coordination::solvers::SolveStats;

    #[test]
    fn arrival_is_the_last_arrival_not_the_first() {
        let states = vec![vec![0, 0], vec![1, 1], vec![2, 0], vec![2, 1], vec![2, 2]];
        let c = Coordination { states, stats: SolveStats::default() };
        let k = costs(&c, &[3, 3]);
        assert_eq!(k.arrivals, vec![2, 4]);
        assert_eq!((k.makespan, k.sum_of_costs), (4, 6));
        assert_eq!(robot_schedule(&c, 1), vec![0, 1, 0, 1, 2]);
    }
}
