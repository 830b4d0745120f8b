//! Lower bounds of combinations of candidate paths (seed §3.5), for the branch and bound
//! of [`crate::coordination::combinations`].
//!
//! The bound of a (partial) choice of one path per robot is the largest of (a) every chosen
//! path's length, (b) the exact two-robot makespan of every pair of chosen paths that
//! share a cell — the value at the start of the pair's [`PairDistance`] table, computed
//! once per pair of candidates that meet (n(n−1)/2·m² small searches at most) and reused as
//! the A* heuristic of every combination containing the pair — and (c) the queue at every
//! cell that three or more chosen paths pass ([`crate::coordination::bottleneck`]). The seed's
//! "Euclidean" bound int(√Σ|P_r|²) is not a lower bound and pruned better combinations
//! away; (a), (b) and (c) are.

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::sync::Arc;
use std::time::Instant;

use rayon::prelude::*;
use rustc_hash::{FxHashMap, FxHashSet};

use crate::collision::CollisionModel;
use crate::coordination::bottleneck::schedule_bound;
use crate::coordination::pair_distance::pair_distances;
use crate::coordination::pair_distance::PairDistance;
use crate::coordination::projection::Projections;
use crate::error::{Error, Result};
use crate::search::astar::Path;

/// (robot a, candidate of a, robot b, candidate of b), a < b.
pub type PairKey = (usize, usize, usize, usize);

/// The two-robot table of every pair of candidates that meet.
pub type PairTables = FxHashMap<PairKey, Arc<PairDistance>>;

/// Pairs of candidates (of different robots) that have cells in conflict under the
/// collision model (for the cell models: that share a cell).
fn meeting_candidates(candidates: &[Vec<Path>], collision: &CollisionModel) -> Vec<PairKey> {
    let mut visits: FxHashMap<u32, Vec<(usize, usize)>> = FxHashMap::default();
    for (r, cands) in candidates.iter().enumerate() {
        for (c, path) in cands.iter().enumerate() {
            let mut seen = FxHashSet::default();
            for &cell in path {
                if seen.insert(cell) {
                    visits.entry(cell).or_default().push((r, c));
                }
            }
        }
    }
    let mut keys = FxHashSet::default();
    let mut add = |(ra, ca): (usize, usize), (rb, cb): (usize, usize)| {
        match ra.cmp(&rb) {
            Ordering::Less => keys.insert((ra, ca, rb, cb)),
            Ordering::Greater => keys.insert((rb, cb, ra, ca)),
            Ordering::Equal => false,
        };
    };
    for (&cell, list) in &visits {
        for near in collision.conflicting_cells(cell) {
            if !collision.cells_conflict(cell, near) {
                continue;
            }
            for (k, &x) in list.iter().enumerate() {
                if near == cell {
                    list[k + 1..].iter().for_each(|&y| add(x, y));
                } else {
                    visits.get(&near).into_iter().flatten().for_each(|&y| add(x, y));
                }
            }
        }
    }
    let mut keys: Vec<_> = keys.into_iter().collect();
    keys.sort_unstable();
    keys
}

/// The two-robot cost-to-go table of every meeting candidate pair, computed in parallel.
/// Its value at the start is the pair's exact makespan (`None`: they cannot be
/// coordinated), a lower bound of every combination that contains the pair.
/// `LimitReached` when `deadline` passes first.
pub fn pair_tables(
    candidates: &[Vec<Path>],
    collision: &CollisionModel,
    deadline: Option<Instant>,
) -> Result<PairTables> {
    meeting_candidates(candidates, collision)
        .into_par_iter()
        .map(|(a, ca, b, cb)| {
            if deadline.is_some_and(|d| Instant::now() >= d) {
                return Err(Error::LimitReached("the time limit passed while the pair tables were computed".into()));
            }
            let proj = Projections::build(&[candidates[a][ca].clone(), candidates[b][cb].clone()], collision);
            let table = match pair_distances(&proj).pop() {
                Some(table) => table,
                None => Arc::new(PairDistance::new(&Default::default(), None)),
            };
            Ok(((a, ca, b, cb), table))
        })
        .collect()
}

/// Lower bounds of partial choices: path lengths, the pair tables' exact two-robot
/// makespans, and the bottleneck queues of cells that three or more chosen paths pass.
pub struct ChoiceBounds<'a> {
    pub candidates: &'a [Vec<Path>],
    tables: &'a PairTables,
    /// `rest[k]`: bound contributed by robots k.. whatever they choose.
    pub rest: Vec<usize>,
    /// Per cell that candidates of three or more robots pass: (robot, candidate, last index).
    visits: FxHashMap<u32, Vec<(usize, usize, u32)>>,
    /// Per robot and candidate: (cell, last index) of its cells in `visits`.
    shared: Vec<Vec<Vec<(u32, u32)>>>,
}

impl<'a> ChoiceBounds<'a> {
    pub fn new(candidates: &'a [Vec<Path>], tables: &'a PairTables) -> ChoiceBounds<'a> {
        let n = candidates.len();
        let mut rest = vec![0usize; n + 1];
        for r in (0..n).rev() {
            rest[r] = rest[r + 1].max(candidates[r].iter().map(|p| p.len() - 1).min().unwrap_or(0));
        }
        let mut visits: FxHashMap<u32, Vec<(usize, usize, u32)>> = FxHashMap::default();
        for (r, cands) in candidates.iter().enumerate() {
            for (c, path) in cands.iter().enumerate() {
                let mut last: FxHashMap<u32, u32> = FxHashMap::default();
                for (i, &cell) in path.iter().enumerate() {
                    last.insert(cell, i as u32);
                }
                for (cell, i) in last {
                    visits.entry(cell).or_default().push((r, c, i));
                }
            }
        }
        visits.retain(|_, v| {
            v.sort_unstable();
            let mut robots: Vec<usize> = v.iter().map(|x| x.0).collect();
            robots.dedup();
            robots.len() >= 3
        });
        let mut shared: Vec<Vec<Vec<(u32, u32)>>> = candidates.iter().map(|c| vec![Vec::new(); c.len()]).collect();
        for (&cell, list) in &visits {
            for &(r, c, i) in list {
                shared[r][c].push((cell, i));
            }
        }
        for lists in &mut shared {
            for list in lists {
                list.sort_unstable();
            }
        }
        ChoiceBounds { candidates, tables, rest, visits, shared }
    }

    /// The bound of `choice` (robots 0..r) extended by candidate `c` of robot r, `None` when
    /// some pair of the extended choice cannot be coordinated.
    pub fn extend(&self, choice: &[u8], bound: usize, c: usize, scratch: &mut BinaryHeap<u32>) -> Option<usize> {
        let r = choice.len();
        let path = &self.candidates[r][c];
        let mut bound = bound.max(path.len() - 1).max(self.rest[r + 1]);
        for (s, &cs) in choice.iter().enumerate() {
            if let Some(table) = self.tables.get(&(s, cs as usize, r, c)) {
                bound = bound.max(table.makespan()? as usize);
            }
        }
        let mut jobs = Vec::new();
        for &(cell, i) in &self.shared[r][c] {
            jobs.clear();
            jobs.push((i, path.len() as u32 - 1 - i));
            for &(s, cs, j) in &self.visits[&cell] {
                if s < r && choice[s] as usize == cs {
                    jobs.push((j, self.candidates[s][cs].len() as u32 - 1 - j));
                }
            }
            if jobs.len() >= 3 {
                bound = bound.max(schedule_bound(&mut jobs, scratch) as usize);
            }
        }
        Some(bound)
    }
}
