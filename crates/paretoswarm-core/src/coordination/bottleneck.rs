//! Bottleneck bound: robots that must all pass through one cell take turns in it.
//!
//! If robots r₁..r_k each have to be in cell c at some time (robot r at its path index
//! i_r, its last visit of c), they are there at k distinct times t_r ≥ release_r, and each
//! needs tail_r = |P_r| − 1 − i_r more steps afterwards. The least possible
//! max_r(t_r + tail_r) is a lower bound of the makespan. It is the single-machine problem
//! 1 | r_j, p_j = 1 | L_max (tails as due dates), which "serve the released robot with the
//! longest tail first" solves exactly (Jackson's rule; Horn 1974 for unit jobs).
//!
//! Pairwise tables already give the exact bound for two robots; this bound matters when
//! three or more robots queue for a door, as all six to eight drones do at the single hole
//! of the seed's `oval20` map, where the pairwise bound is several steps short. It is
//! consistent as an A* heuristic: a step lowers every release by at most one.

use std::collections::BinaryHeap;

use rustc_hash::FxHashMap;

use crate::search::astar::Path;

/// Reusable buffers of [`schedule_bound`].
#[derive(Debug, Default)]
pub struct Scratch {
    jobs: Vec<(u32, u32)>,
    released: BinaryHeap<u32>,
}

/// min over distinct integer times t_j ≥ release_j of max_j (t_j + tail_j), for `jobs` given
/// as (release, tail) pairs; 0 when there are none. Reorders `jobs`.
pub fn schedule_bound(jobs: &mut [(u32, u32)], released: &mut BinaryHeap<u32>) -> u32 {
    jobs.sort_unstable_by_key(|j| j.0);
    released.clear();
    let (mut time, mut next, mut worst) = (0u32, 0usize, 0u32);
    while next < jobs.len() || !released.is_empty() {
        if released.is_empty() {
            time = time.max(jobs[next].0);
        }
        while next < jobs.len() && jobs[next].0 <= time {
            released.push(jobs[next].1);
            next += 1;
        }
        let tail = released.pop().expect("a job is released");
        worst = worst.max(time + tail);
        time += 1;
    }
    worst
}

/// The cells that three or more robots of a combination must pass, with each robot's last
/// visit index, renumbered robots 0..n as in the paths given.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Bottlenecks {
    /// Per cell, (robot, last index of the cell on its path).
    cells: Vec<Vec<(u32, u32)>>,
    lens: Vec<u32>,
}

impl Bottlenecks {
    /// Cells shared by at least three of `paths`.
    pub fn new(paths: &[Path]) -> Bottlenecks {
        let mut visits: FxHashMap<u32, Vec<(u32, u32)>> = FxHashMap::default();
        for (r, path) in paths.iter().enumerate() {
            for (i, &cell) in path.iter().enumerate() {
                let list = visits.entry(cell).or_default();
                match list.last_mut() {
                    Some(last) if last.0 == r as u32 => last.1 = i as u32,
                    _ => list.push((r as u32, i as u32)),
                }
            }
        }
        let mut cells: Vec<Vec<(u32, u32)>> = visits.into_values().filter(|v| v.len() >= 3).collect();
        cells.sort_unstable();
        Bottlenecks { cells, lens: paths.iter().map(|p| p.len() as u32).collect() }
    }

    /// Number of bottleneck cells.
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    /// True when no cell is shared by three robots.
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    /// The bottlenecks of the robots in `robots` (sorted), renumbered 0.. in that order;
    /// only cells whose robots all belong to `robots` are kept (a cell shared by robots of
    /// two groups cannot exist: sharing a cell puts them in one group).
    pub fn subset(&self, robots: &[usize]) -> Bottlenecks {
        if self.cells.is_empty() {
            return Bottlenecks::default();
        }
        let position = |r: u32| robots.binary_search(&(r as usize)).ok();
        let cells = self
            .cells
            .iter()
            .filter(|c| c.iter().all(|&(r, _)| position(r).is_some()))
            .map(|c| c.iter().map(|&(r, i)| (position(r).expect("kept") as u32, i)).collect())
            .collect();
        Bottlenecks { cells, lens: robots.iter().map(|&r| self.lens[r]).collect() }
    }

    /// Steps still needed from state `x` by the queue at the tightest bottleneck, or
    /// anything not above `floor` when no queue needs more than `floor`.
    pub fn bound(&self, x: &[u32], floor: u32, scratch: &mut Scratch) -> u32 {
        let mut best = floor;
        for cell in &self.cells {
            scratch.jobs.clear();
            let (mut last_release, mut longest_tail) = (0, 0);
            for &(r, i) in cell {
                let at = x[r as usize];
                if at <= i {
                    let job = (i - at, self.lens[r as usize] - 1 - i);
                    last_release = last_release.max(job.0);
                    longest_tail = longest_tail.max(job.1);
                    scratch.jobs.push(job);
                }
            }
            // Serving everyone back to back after the last release is a schedule, so
            // its value bounds the optimum from above: skip queues that cannot matter.
            let k = scratch.jobs.len() as u32;
            if k >= 2 && last_release + k - 1 + longest_tail > best {
                best = best.max(schedule_bound(&mut scratch.jobs, &mut scratch.released));
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every assignment of distinct times in a small window, by brute force.
    fn brute(jobs: &[(u32, u32)]) -> u32 {
        let horizon = jobs.iter().map(|j| j.0).max().unwrap_or(0) + jobs.len() as u32;
        fn go(jobs: &[(u32, u32)], used: &mut Vec<u32>, horizon: u32) -> u32 {
            let k = used.len();
            if k == jobs.len() {
                return used.iter().zip(jobs).map(|(t, j)| t + j.1).max().unwrap_or(0);
            }
            let mut best = u32::MAX;
            for t in jobs[k].0..=horizon {
                if !used.contains(&t) {
                    used.push(t);
                    best = best.min(go(jobs, used, horizon));
                    used.pop();
                }
            }
            best
        }
        go(jobs, &mut Vec::new(), horizon)
    }

    #[test]
    fn longest_tail_first_is_optimal_on_random_jobs() {
        let mut rng = crate::testutil::XorShift(0xA076_1D64_78BD_642F);
        let mut heap = BinaryHeap::new();
        for _ in 0..3000 {
            let k = rng.below(6) as usize;
            let jobs: Vec<(u32, u32)> = (0..k).map(|_| (rng.below(6), rng.below(8))).collect();
            let mut sorted = jobs.clone();
            assert_eq!(schedule_bound(&mut sorted, &mut heap), brute(&jobs), "{jobs:?}");
        }
    }

    #[test]
    fn three_robots_through_one_door_queue() {
        // Cell 9 is the door at index 2 of every path of 5 cells: the third waits 2 steps.
        let paths: Vec<Path> = vec![vec![0, 1, 9, 2, 3], vec![4, 5, 9, 6, 7], vec![10, 11, 9, 12, 13]];
        let b = Bottlenecks::new(&paths);
        assert_eq!(b.len(), 1);
        let mut scratch = Scratch::default();
        assert_eq!(b.bound(&[0, 0, 0], 0, &mut scratch), 6);
        assert_eq!(b.bound(&[3, 0, 0], 0, &mut scratch), 5);
        assert_eq!(b.subset(&[0, 1]).len(), 0);
    }
}
