//! Bounds of a passing-order node from the queues at shared cells: robots that pass one
//! cell are past it at distinct times (two robots past it in the same step would have
//! stood in it together the step before), each no earlier than the node's earliest
//! schedule says, and each needs its tail (the rest of its path) afterwards.
//!
//! - The sum of arrivals of every completion is at least Σ over the queue of tails plus the
//!   least sum of distinct times above the releases (serving in order of release is
//!   optimal for unit jobs), plus the earliest arrivals of the robots outside the queue.
//! - Its makespan is at least the unit queue's least maximum of time plus tail
//!   ([`crate::coordination::bottleneck::schedule_bound`]); under a makespan cap, the
//!   queues of three or more robots are asked whether their change-over times
//!   ([`crate::coordination::changeover`]: robots crossing a hole both ways need more than
//!   a step between them) let every robot finish by the cap.
//!
//! Both only rise as a node gains orders (its earliest times only rise), so they are valid
//! for every descendant; a leaf's own sum is never below them. Used by
//! [`super::passing_orders`] to order its queue and to prune under a makespan cap.

use std::collections::BinaryHeap;

use rustc_hash::FxHashMap;

use super::earliest::Layout;
use crate::collision::CollisionModel;
use crate::coordination::bottleneck::schedule_bound;
use crate::coordination::changeover::{queue_bound, queue_potential, Crossing, Job, QueueScratch, MAX_QUEUE, NEVER};
use crate::coordination::projection::Projections;
use crate::stop::Stop;
use crate::world::grid::CellIndex;

/// The cells two or more robots pass, each with its (robot, last index on the path), for
/// robots that go on past it.
#[derive(Debug, Clone, Default)]
pub struct Queues {
    cells: Vec<Vec<(usize, u32)>>,
    /// Per cell of three or more robots, the change-over times between them (row-major
    /// over the cell's robots), when a makespan cap is to be checked.
    gaps: Vec<Option<Vec<u32>>>,
}

impl Queues {
    /// The queues of `paths`; with `changeovers`, also the change-over times of the queues
    /// of three or more robots under `model` (a few thousand small searches). Once `stop`
    /// says stop, the queues left get none: [`Queues::exceeds`] then skips them, a weaker
    /// bound but still one.
    pub fn new(paths: &[Vec<CellIndex>], model: &CollisionModel, changeovers: bool, stop: &Stop) -> Queues {
        let mut queues = Queues::without_changeovers(paths);
        if changeovers {
            let mut spaces = FxHashMap::default();
            for (cell, slot) in queues.cells.iter().zip(&mut queues.gaps) {
                if stop.expired() {
                    break;
                }
                *slot = gaps(paths, model, cell, &mut spaces);
            }
        }
        queues
    }

    fn without_changeovers(paths: &[Vec<CellIndex>]) -> Queues {
        let mut visits: FxHashMap<CellIndex, Vec<(usize, u32)>> = FxHashMap::default();
        for (r, path) in paths.iter().enumerate() {
            let mut last: FxHashMap<CellIndex, u32> = FxHashMap::default();
            for (i, &cell) in path.iter().enumerate() {
                last.insert(cell, i as u32);
            }
            for (cell, i) in last {
                if (i as usize) + 1 < path.len() {
                    visits.entry(cell).or_default().push((r, i));
                }
            }
        }
        let mut cells: Vec<Vec<(usize, u32)>> = visits.into_values().filter(|v| v.len() >= 2).collect();
        cells.iter_mut().for_each(|v| v.sort_unstable());
        cells.sort_unstable();
        let gaps = vec![None; cells.len()];
        Queues { cells, gaps }
    }

    /// True when some queue's change-over times keep a robot from finishing by `cap`.
    pub fn exceeds(&self, layout: &Layout, times: &[u32], cap: usize, scratch: &mut Scratch) -> bool {
        for (cell, gaps) in self.cells.iter().zip(&self.gaps) {
            let Some(gaps) = gaps else { continue };
            let k = cell.len();
            scratch.pressing.clear();
            for (x, &(r, i)) in cell.iter().enumerate() {
                let past = layout.var(r, i + 1).expect("the robot goes on past the cell");
                scratch.pressing.push((x, Job { release: times[past as usize], tail: layout.lens[r] - 2 - i }));
            }
            // Of a longer queue the most pressing robots (any subset bounds from below).
            scratch.pressing.sort_by_key(|&(x, job)| (std::cmp::Reverse(job.release + job.tail), x));
            scratch.pressing.truncate(MAX_QUEUE);
            scratch.chosen.clear();
            scratch.chosen.extend(scratch.pressing.iter().map(|p| p.1));
            scratch.sub.clear();
            for &(x, _) in &scratch.pressing {
                scratch.sub.extend(scratch.pressing.iter().map(|&(y, _)| gaps[x * k + y]));
            }
            if queue_potential(&scratch.chosen, &scratch.sub, &mut scratch.dp) <= cap {
                continue; // cannot take a robot past the cap
            }
            let cap = cap as u32 + 1;
            if queue_bound(&scratch.chosen, &scratch.sub, cap, &mut scratch.dp) >= cap {
                return true;
            }
        }
        false
    }

    /// (least sum of arrivals, least makespan) of every completion of the node whose
    /// earliest times are `times` and arrivals `arrivals`.
    pub fn bounds(&self, layout: &Layout, times: &[u32], arrivals: &[usize], scratch: &mut Scratch) -> (usize, usize) {
        let total: usize = arrivals.iter().sum();
        let (mut sum, mut makespan) = (total, arrivals.iter().copied().max().unwrap_or(0));
        for cell in &self.cells {
            scratch.jobs.clear();
            let mut outside = total;
            for &(r, i) in cell {
                let past = layout.var(r, i + 1).expect("the robot goes on past the cell");
                let tail = layout.lens[r] - 2 - i;
                scratch.jobs.push((times[past as usize], tail));
                outside -= arrivals[r];
            }
            scratch.jobs.sort_unstable();
            let (mut t, mut queued) = (0u32, 0usize);
            for (k, &(release, tail)) in scratch.jobs.iter().enumerate() {
                t = if k == 0 { release } else { release.max(t + 1) };
                queued += (t + tail) as usize;
            }
            sum = sum.max(outside + queued);
            if scratch.jobs.len() >= 3 {
                makespan = makespan.max(schedule_bound(&mut scratch.jobs, &mut scratch.heap) as usize);
            }
        }
        (sum, makespan)
    }
}

/// The change-over times between the robots of one queue (`cell`: (robot, index)), row-major;
/// `None` for a queue of fewer than three. Pair spaces are built once in `spaces`.
fn gaps(
    paths: &[Vec<CellIndex>],
    model: &CollisionModel,
    cell: &[(usize, u32)],
    spaces: &mut FxHashMap<(usize, usize), Projections>,
) -> Option<Vec<u32>> {
    if cell.len() < 3 {
        return None;
    }
    let mut gaps = Vec::with_capacity(cell.len() * cell.len());
    for &(a, ia) in cell {
        for &(b, ib) in cell {
            if a == b {
                gaps.push(NEVER);
                continue;
            }
            let (lo, hi) = (a.min(b), a.max(b));
            let proj = spaces
                .entry((lo, hi))
                .or_insert_with(|| Projections::build(&[paths[lo].clone(), paths[hi].clone()], model));
            let gap = proj.pairs.first().and_then(|(_, space)| {
                let (pa, pb) = (&paths[a], &paths[b]);
                Crossing { space, a_rows: a < b, a: pa, b: pb, ia, ib, collision: model }.changeover()
            });
            gaps.push(gap.unwrap_or(1));
        }
    }
    Some(gaps)
}

/// Reusable buffers of [`Queues::bounds`] and [`Queues::exceeds`].
#[derive(Debug, Default)]
pub struct Scratch {
    jobs: Vec<(u32, u32)>,
    heap: BinaryHeap<u32>,
    pressing: Vec<(usize, Job)>,
    chosen: Vec<Job>,
    sub: Vec<u32>,
    dp: QueueScratch,
}
