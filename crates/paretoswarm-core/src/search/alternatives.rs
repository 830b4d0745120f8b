//! Candidate paths per robot: k distinct paths from repeated A* with the seed's reuse
//! penalty (§3.2, Figure 4), for every robot in parallel.
//!
//! Round i searches with the cost of entering a cell raised by `penalty` for each earlier
//! round's path through it. A round that repeats an earlier path is dropped (duplicate
//! removal, §3.5) and the search goes on, for at most `2k` rounds, so a caller asking for k
//! paths gets k distinct ones whenever the penalty can make them.

use rayon::prelude::*;

use crate::error::{invalid, Error, Result};
use crate::search::astar::{check_endpoints, search, unreachable_goal, Heuristic, Path, SearchBuffer};
use crate::stop::{Poll, Stop};
use crate::world::grid::{CellIndex, Grid};

/// How candidate paths are searched.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathOptions {
    /// Distinct paths wanted per robot (≥ 1).
    pub k: usize,
    /// Extra cost per earlier path through a cell (≥ 0); 0 gives one shortest path.
    pub penalty: f64,
    pub heuristic: Heuristic,
}

impl Default for PathOptions {
    fn default() -> Self {
        PathOptions { k: 1, penalty: 2.0, heuristic: Heuristic::L1 }
    }
}

/// Candidate paths per robot at most: what the combination search takes
/// ([`crate::coordination::combinations::plan_combinations`] keys a choice by a byte).
pub const MAX_PATHS: usize = 255;

impl PathOptions {
    fn check(&self) -> Result<()> {
        if !(1..=MAX_PATHS).contains(&self.k) {
            return invalid(format!("paths per robot must be between 1 and {MAX_PATHS}, got {}", self.k));
        }
        if !(self.penalty.is_finite() && self.penalty >= 0.0) {
            return invalid(format!("penalty must be a finite number ≥ 0, got {}", self.penalty));
        }
        Ok(())
    }
}

/// Up to `options.k` distinct paths from `start` to `goal`, the first one a shortest path.
/// `LimitReached` when `stop` says stop first (no partial result: which paths a query gets
/// must not depend on the clock).
pub fn alternative_paths(
    grid: &Grid,
    start: CellIndex,
    goal: CellIndex,
    options: &PathOptions,
    buffer: &mut SearchBuffer,
    stop: &Stop,
) -> Result<Vec<Path>> {
    options.check()?;
    check_endpoints(grid, start, goal)?;
    let mut paths: Vec<Path> = Vec::new();
    let searched = penalised_rounds(grid, start, goal, options, buffer, stop, &mut paths);
    // Every cell counted is on a path kept (a repeated path is a kept one): reset them all
    // for the buffer's next query, whether or not the rounds were stopped.
    for path in &paths {
        for &cell in path {
            buffer.uses[cell as usize] = 0;
        }
    }
    searched?;
    if paths.is_empty() {
        return Err(unreachable_goal(grid, start, goal));
    }
    Ok(paths)
}

/// The rounds of [`alternative_paths`], adding the distinct paths found to `paths` and
/// counting their interior cells in `buffer.uses`.
fn penalised_rounds(
    grid: &Grid,
    start: CellIndex,
    goal: CellIndex,
    options: &PathOptions,
    buffer: &mut SearchBuffer,
    stop: &Stop,
    paths: &mut Vec<Path>,
) -> Result<()> {
    // An expansion costs a few tens of nanoseconds: the clock is read every 1,024.
    let mut poll = Poll::new(stop, 1024);
    let mut rounds = 0;
    while paths.len() < options.k && rounds < options.k.saturating_mul(2) {
        if options.penalty == 0.0 && !paths.is_empty() {
            break; // without a penalty every round repeats the first path
        }
        rounds += 1;
        let Some(path) = search(grid, start, goal, options.heuristic, options.penalty, buffer, &mut poll)? else {
            break;
        };
        let interior = path.len().saturating_sub(2);
        for &cell in path.iter().skip(1).take(interior) {
            let uses = &mut buffer.uses[cell as usize];
            *uses = uses.saturating_add(1);
        }
        if !paths.contains(&path) {
            paths.push(path);
        }
    }
    Ok(())
}

/// Candidate paths for many `(start, goal)` queries, in parallel on `threads` threads
/// (`None` = rayon's global pool, all cores). Results keep the order of `queries`: per
/// query its paths or why it has none. `InvalidInput` for the whole call for bad options,
/// `LimitReached` when `stop` said stop before every query was answered.
pub fn candidate_paths(
    grid: &Grid,
    queries: &[(CellIndex, CellIndex)],
    options: &PathOptions,
    threads: Option<usize>,
    stop: &Stop,
) -> Result<Vec<Result<Vec<Path>>>> {
    options.check()?;
    // A buffer is 22 bytes a cell (a hundred megabytes on a large map): made only for a
    // query that is to run, not for those a stop cancels.
    let run = || -> Vec<Result<Vec<Path>>> {
        queries
            .par_iter()
            .map_init(
                || None,
                |buf: &mut Option<SearchBuffer>, &(s, g)| {
                    stop.check("the path search")?;
                    let buf = buf.get_or_insert_with(|| SearchBuffer::new(grid.len()));
                    alternative_paths(grid, s, g, options, buf, stop)
                },
            )
            .collect()
    };
    let results = match threads {
        None => run(),
        Some(n) => match rayon::ThreadPoolBuilder::new().num_threads(n.max(1)).build() {
            Ok(pool) => pool.install(run),
            Err(_) => run(),
        },
    };
    // Only a stop makes a query end in LimitReached.
    if let Some(Err(e)) = results.iter().find(|r| matches!(r, Err(Error::LimitReached(_)))) {
        return Err(e.clone());
    }
    Ok(results)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn open_plane() -> Grid {
        Grid::empty([6, 6, 1]).unwrap()
    }

    #[test]
    fn penalty_gives_distinct_paths_the_first_one_shortest() {
        let g = open_plane();
        let mut buf = SearchBuffer::new(g.len());
        let opts = PathOptions { k: 4, penalty: 2.0, heuristic: Heuristic::L1 };
        let paths =
            alternative_paths(&g, g.index([0, 0, 0]), g.index([5, 5, 0]), &opts, &mut buf, &Stop::never()).unwrap();
        assert_eq!(paths.len(), 4);
        assert_eq!(paths[0].len(), 11);
        for (i, p) in paths.iter().enumerate() {
            assert!(paths[..i].iter().all(|q| q != p));
        }
        assert!(buf.uses.iter().all(|&u| u == 0), "reuse counts must be reset");
    }

    #[test]
    fn start_equal_to_goal_gives_the_one_cell_path() {
        let g = open_plane();
        let mut buf = SearchBuffer::new(g.len());
        let opts = PathOptions { k: 3, ..PathOptions::default() };
        assert_eq!(alternative_paths(&g, 7, 7, &opts, &mut buf, &Stop::never()).unwrap(), vec![vec![7]]);
    }

    #[test]
    fn zero_penalty_gives_one_path() {
        let g = open_plane();
        let mut buf = SearchBuffer::new(g.len());
        let opts = PathOptions { k: 4, penalty: 0.0, heuristic: Heuristic::L1 };
        assert_eq!(alternative_paths(&g, 0, 35, &opts, &mut buf, &Stop::never()).unwrap().len(), 1);
    }

    #[test]
    fn a_corridor_has_a_single_path() {
        let g = Grid::empty([7, 1, 1]).unwrap();
        let mut buf = SearchBuffer::new(g.len());
        let opts = PathOptions { k: 3, penalty: 5.0, heuristic: Heuristic::L1 };
        assert_eq!(alternative_paths(&g, 0, 6, &opts, &mut buf, &Stop::never()).unwrap().len(), 1);
    }

    #[test]
    fn batch_keeps_query_order_and_is_deterministic() {
        let g = open_plane();
        let queries: Vec<_> = (0..20).map(|i| (i as CellIndex, 35 - i as CellIndex)).collect();
        let opts = PathOptions { k: 3, ..PathOptions::default() };
        let a = candidate_paths(&g, &queries, &opts, None, &Stop::never()).unwrap();
        let b = candidate_paths(&g, &queries, &opts, Some(1), &Stop::never()).unwrap();
        assert_eq!(a, b);
        for (r, &(s, t)) in a.iter().zip(&queries) {
            let p = &r.as_ref().unwrap()[0];
            assert_eq!((p[0], *p.last().unwrap()), (s, t));
        }
    }

    #[test]
    fn bad_options_are_rejected() {
        let g = open_plane();
        let mut buf = SearchBuffer::new(g.len());
        let opts = PathOptions { k: 0, ..PathOptions::default() };
        assert!(alternative_paths(&g, 0, 1, &opts, &mut buf, &Stop::never()).is_err());
        let opts = PathOptions { penalty: f64::NAN, ..PathOptions::default() };
        assert!(alternative_paths(&g, 0, 1, &opts, &mut buf, &Stop::never()).is_err());
    }
}
