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
//! away; (a), (b) and (c) are. [`ChoiceBounds::tighten`] sharpens (c) where the search is
//! about to spend work on a choice: the queues with change-over times of
//! [`crate::coordination::changeover`], which see that robots crossing a hole in opposite
//! directions need more than a step between them.

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::sync::{Arc, Mutex};

use rayon::prelude::*;
use rustc_hash::{FxHashMap, FxHashSet};

use crate::collision::CollisionModel;
use crate::coordination::bottleneck::schedule_bound;
use crate::coordination::changeover::{
    queue_bound, queue_potential, Crossing, Job, QueueScratch, MAX_LONG_QUEUE, MAX_QUEUE, NEVER,
};
use crate::coordination::pair_distance::pair_distances;
use crate::coordination::pair_distance::PairDistance;
use crate::coordination::projection::{Near, PairSpace, Projections};
use crate::error::Result;
use crate::search::astar::Path;
use crate::stop::Stop;

/// (robot a, candidate of a, robot b, candidate of b), a < b.
pub type PairKey = (usize, usize, usize, usize);

/// A pair of candidates that meet: its coordination space and its two-robot table.
#[derive(Debug, Clone)]
pub struct PairTable {
    pub space: Arc<PairSpace>,
    pub distance: Arc<PairDistance>,
}

/// The two-robot table of every pair of candidates that meet.
pub type PairTables = FxHashMap<PairKey, PairTable>;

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
    let reach = Near::new(collision);
    let mut cells = Vec::new();
    for (&cell, list) in &visits {
        reach.cells(cell, &mut cells);
        for &near in &cells {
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
/// `LimitReached` when `stop` says stop first.
pub fn pair_tables(candidates: &[Vec<Path>], collision: &CollisionModel, stop: &Stop) -> Result<PairTables> {
    meeting_candidates(candidates, collision)
        .into_par_iter()
        .map(|(a, ca, b, cb)| {
            stop.check("the search of the pair tables")?;
            let proj = Projections::build(&[candidates[a][ca].clone(), candidates[b][cb].clone()], collision);
            let distance = match pair_distances(&proj).pop() {
                Some(table) => table,
                None => Arc::new(PairDistance::new(&Default::default(), None)),
            };
            let space = Arc::new(proj.pairs.into_iter().next().map(|p| p.1).unwrap_or_default());
            Ok(((a, ca, b, cb), PairTable { space, distance }))
        })
        .collect()
}

/// Cells [`ChoiceBounds::unavoidable_queues`] solves at most (each a few thousand small
/// searches on the seed's rooms).
const ROOT_CELLS: usize = 4;

/// (cell, robot a, candidate of a, robot b, candidate of b): the change-over from a to b.
type ChangeoverKey = (u32, u32, u32, u32, u32);

/// Lower bounds of partial choices: path lengths, the pair tables' exact two-robot
/// makespans, and the bottleneck queues of cells that three or more chosen paths pass.
pub struct ChoiceBounds<'a> {
    pub candidates: &'a [Vec<Path>],
    tables: &'a PairTables,
    collision: CollisionModel,
    /// Change-over times computed so far (a few thousand on the seed's rooms).
    changeovers: Mutex<FxHashMap<ChangeoverKey, u32>>,
    /// Coordination spaces of candidate pairs, built for change-overs.
    spaces: Mutex<FxHashMap<PairKey, Arc<PairSpace>>>,
    /// `rest[k]`: bound contributed by robots k.. whatever they choose.
    pub rest: Vec<usize>,
    /// Per cell that candidates of three or more robots pass: (robot, candidate, last index).
    visits: FxHashMap<u32, Vec<(usize, usize, u32)>>,
    /// Per robot and candidate: (cell, last index) of its cells in `visits`.
    shared: Vec<Vec<Vec<(u32, u32)>>>,
}

impl<'a> ChoiceBounds<'a> {
    pub fn new(candidates: &'a [Vec<Path>], tables: &'a PairTables, collision: &CollisionModel) -> ChoiceBounds<'a> {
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
        let (collision, changeovers, spaces) = (collision.clone(), Mutex::default(), Mutex::default());
        ChoiceBounds { candidates, tables, collision, changeovers, spaces, rest, visits, shared }
    }

    /// The bound of `choice` (robots 0..r) extended by candidate `c` of robot r, `None` when
    /// some pair of the extended choice cannot be coordinated.
    pub fn extend(&self, choice: &[u8], bound: usize, c: usize, scratch: &mut BinaryHeap<u32>) -> Option<usize> {
        let r = choice.len();
        let path = &self.candidates[r][c];
        let mut bound = bound.max(path.len() - 1).max(self.rest[r + 1]);
        for (s, &cs) in choice.iter().enumerate() {
            if let Some(table) = self.tables.get(&(s, cs as usize, r, c)) {
                bound = bound.max(table.distance.makespan()? as usize);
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

    /// [`Self::tighten`] for every prefix of `choice` in turn: for a choice whose prefixes
    /// were never tightened.
    pub fn tighten_all(&self, choice: &[u8], bound: usize, cap: usize, scratch: &mut TightScratch) -> usize {
        (3..=choice.len()).fold(bound, |b, k| self.tighten(&choice[..k], b, cap, scratch))
    }

    /// A sharper bound of `choice`, whose bound is `bound`: the queues with change-over
    /// times at every cell the last chosen robot shares with two or more chosen others (the
    /// choice without it is taken as tightened already: adding a robot only adds a job to
    /// the queues it joins). Stops refining once the bound reaches `cap`. The queues are
    /// solved most promising first, and none whose value cannot exceed the bound so far.
    pub fn tighten(&self, choice: &[u8], bound: usize, cap: usize, scratch: &mut TightScratch) -> usize {
        let Some(r) = choice.len().checked_sub(1) else { return bound };
        scratch.queues.clear();
        scratch.jobs.clear();
        scratch.gaps.clear();
        for &(cell, _) in &self.shared[r][choice[r] as usize] {
            scratch.queue.clear();
            for &(s, cs, j) in &self.visits[&cell] {
                let len = self.candidates[s][cs].len() as u32;
                if s <= r && choice[s] as usize == cs && j + 1 < len {
                    scratch.queue.push((s, cs, j, Job { release: j + 1, tail: len - 2 - j }));
                }
            }
            if scratch.queue.len() < 3 {
                continue;
            }
            // Of a longer queue the most pressing robots (any subset bounds from below).
            scratch.queue.sort_by_key(|&(s, _, _, job)| (std::cmp::Reverse(job.release + job.tail), s));
            scratch.queue.truncate(MAX_QUEUE);
            let at = (scratch.jobs.len(), scratch.gaps.len());
            for (x, &qx) in scratch.queue.iter().enumerate() {
                for (y, &qy) in scratch.queue.iter().enumerate() {
                    scratch.gaps.push(if x == y {
                        NEVER
                    } else {
                        self.changeover(cell, (qx.0, qx.1, qx.2), (qy.0, qy.1, qy.2))
                    });
                }
            }
            scratch.jobs.extend(scratch.queue.iter().map(|q| q.3));
            let potential = queue_potential(&scratch.jobs[at.0..], &scratch.gaps[at.1..], &mut scratch.dp);
            scratch.queues.push((potential, at.0, at.1, scratch.queue.len()));
        }
        scratch.queues.sort_unstable_by_key(|q| std::cmp::Reverse(q.0));
        let mut best = bound;
        for &(potential, jobs, gaps, k) in &scratch.queues {
            if best >= cap || potential <= best {
                break;
            }
            let (jobs, gaps) = (&scratch.jobs[jobs..jobs + k], &scratch.gaps[gaps..gaps + k * k]);
            best = best.max(queue_bound(jobs, gaps, cap as u32, &mut scratch.dp) as usize);
        }
        best
    }

    /// The change-over from robot `a` to robot `b` at `cell`, each given as (robot,
    /// candidate, index of the cell on it); computed once, with its reverse.
    fn changeover(&self, cell: u32, (ra, ca, ia): (usize, usize, u32), (rb, cb, ib): (usize, usize, u32)) -> u32 {
        let key = (cell, ra as u32, ca as u32, rb as u32, cb as u32);
        if let Some(&g) = self.changeovers.lock().expect("not poisoned").get(&key) {
            return g;
        }
        let (pa, pb) = (&self.candidates[ra][ca], &self.candidates[rb][cb]);
        let space = self.pair_space((ra, ca), (rb, cb));
        let crossing =
            |a_rows, a, b, ia, ib| Crossing { space: &space, a_rows, a, b, ia, ib, collision: &self.collision };
        let there = crossing(ra < rb, pa, pb, ia, ib).changeover().unwrap_or(1);
        let back = crossing(rb < ra, pb, pa, ib, ia).changeover().unwrap_or(1);
        let mut known = self.changeovers.lock().expect("not poisoned");
        known.insert(key, there);
        known.insert((cell, rb as u32, cb as u32, ra as u32, ca as u32), back);
        there
    }

    /// The coordination space of two candidates (of different robots), the lower robot on
    /// its rows: the pair table's, or built once (pairs that meet under another model).
    fn pair_space(&self, (ra, ca): (usize, usize), (rb, cb): (usize, usize)) -> Arc<PairSpace> {
        let ((a, ca), (b, cb)) = if ra < rb { ((ra, ca), (rb, cb)) } else { ((rb, cb), (ra, ca)) };
        let key = (a, ca, b, cb);
        if let Some(table) = self.tables.get(&key) {
            return table.space.clone();
        }
        if let Some(space) = self.spaces.lock().expect("not poisoned").get(&key) {
            return space.clone();
        }
        let paths = [self.candidates[a][ca].clone(), self.candidates[b][cb].clone()];
        let proj = Projections::build(&paths, &self.collision);
        let space = Arc::new(proj.pairs.into_iter().next().map(|p| p.1).unwrap_or_default());
        self.spaces.lock().expect("not poisoned").insert(key, space.clone());
        space
    }

    /// A bound of every combination: the queues with change-over times at each cell that
    /// every candidate of three or more robots passes, each robot's job the least over its
    /// candidates and each gap the least over their pairs (whatever the robots choose, the
    /// queue there is at least as long). On the seed's `oval20`, whose one hole every path
    /// crosses, it is the optimum (49 for 6 to 12 drones): the proof is then immediate.
    /// Stops when `stop` says so, with what it has.
    pub fn unavoidable_queues(&self, stop: &Stop) -> usize {
        let mut on_every_candidate: FxHashMap<u32, Vec<usize>> = FxHashMap::default();
        for (r, cands) in self.candidates.iter().enumerate() {
            let mut common: FxHashSet<u32> = cands[0].iter().copied().collect();
            for path in &cands[1..] {
                let cells: FxHashSet<u32> = path.iter().copied().collect();
                common.retain(|c| cells.contains(c));
            }
            for cell in common {
                on_every_candidate.entry(cell).or_default().push(r);
            }
        }
        let cells = on_every_candidate.into_iter().filter(|(_, r)| r.len() >= 3);
        // The most pressing cells first, by their unit queues (no change-overs needed); a
        // cell whose robots a more pressing one has queued already (the cells beside a
        // hole repeat its queue) is skipped: any set of cells gives a bound.
        let mut cells: Vec<UnavoidableCell> = cells
            .map(|(cell, passing)| {
                let (jobs, unit) = self.unavoidable_jobs(cell);
                UnavoidableCell { unit, passing, cell, jobs }
            })
            .collect();
        cells.sort_unstable_by(|a, b| (b.unit, &a.passing, a.cell).cmp(&(a.unit, &b.passing, b.cell)));
        let mut queued: Vec<&Vec<usize>> = Vec::new();
        let mut best = self.rest[0];
        for c in &cells {
            if queued.len() >= ROOT_CELLS || stop.expired() {
                break;
            }
            if !queued.contains(&&c.passing) {
                queued.push(&c.passing);
                best = best.max(self.unavoidable_queue(c.cell, c.jobs.clone()));
            }
        }
        best
    }

    /// The robots that pass `cell` on every candidate and do not end there, each with its
    /// least job over its candidates, and the value of their unit queue.
    fn unavoidable_jobs(&self, cell: u32) -> (Vec<(usize, Job)>, usize) {
        let visits = &self.visits[&cell];
        let mut robots: Vec<(usize, Job)> = Vec::new();
        for (r, cands) in self.candidates.iter().enumerate() {
            let mine = visits.iter().filter(|v| v.0 == r);
            let jobs: Vec<Job> = mine
                .map(|&(_, c, i)| Job { release: i + 1, tail: (cands[c].len() as u32).saturating_sub(i + 2) })
                .collect();
            let ends_here = visits.iter().any(|&(s, c, i)| s == r && i as usize + 1 == cands[c].len());
            if jobs.len() == cands.len() && !ends_here {
                let least = |f: fn(&Job) -> u32| jobs.iter().map(f).min().unwrap_or(0);
                robots.push((r, Job { release: least(|j| j.release), tail: least(|j| j.tail) }));
            }
        }
        let mut unit: Vec<(u32, u32)> = robots.iter().map(|r| (r.1.release, r.1.tail)).collect();
        let value = schedule_bound(&mut unit, &mut BinaryHeap::new()) as usize;
        (robots, value)
    }

    /// [`Self::unavoidable_queues`] at one cell, whose robots and least jobs are `robots`.
    fn unavoidable_queue(&self, cell: u32, mut robots: Vec<(usize, Job)>) -> usize {
        let visits = &self.visits[&cell];
        if robots.len() < 3 {
            return 0;
        }
        robots.sort_by_key(|&(r, job)| (std::cmp::Reverse(job.release + job.tail), r));
        robots.truncate(MAX_LONG_QUEUE);
        let k = robots.len();
        // The least change-over over the candidate pairs; 1 is the least there is.
        let least_gap = |x: usize| {
            let (ra, rb) = (robots[x / k].0, robots[x % k].0);
            if ra == rb {
                return NEVER;
            }
            let mut least = NEVER;
            for &(_, ca, ia) in visits.iter().filter(|v| v.0 == ra) {
                for &(_, cb, ib) in visits.iter().filter(|v| v.0 == rb) {
                    least = least.min(self.changeover(cell, (ra, ca, ia), (rb, cb, ib)));
                    if least <= 1 {
                        return least;
                    }
                }
            }
            least
        };
        let gaps: Vec<u32> = (0..k * k).into_par_iter().map(least_gap).collect();
        let jobs: Vec<Job> = robots.iter().map(|r| r.1).collect();
        queue_bound(&jobs, &gaps, u32::MAX, &mut QueueScratch::default()) as usize
    }
}

/// A cell every candidate of `passing` (three or more robots) passes: the jobs of those that
/// go on past it, and the value of their unit queue.
struct UnavoidableCell {
    unit: usize,
    passing: Vec<usize>,
    cell: u32,
    jobs: Vec<(usize, Job)>,
}

/// Reusable buffers of [`ChoiceBounds::tighten`].
#[derive(Debug, Default)]
pub struct TightScratch {
    /// (robot, candidate, index of the cell on it, its job) of the queue being gathered.
    queue: Vec<(usize, usize, u32, Job)>,
    /// Per queue: (potential, start in `jobs`, start in `gaps`, robots).
    queues: Vec<(usize, usize, usize, usize)>,
    jobs: Vec<Job>,
    gaps: Vec<u32>,
    dp: QueueScratch,
}
