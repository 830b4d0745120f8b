//! Pareto fronts of arrival vectors for robots on fixed paths (Ghrist, O'Kane & LaValle,
//! "Computing Pareto Optimal Coordinations on Roadmaps", IJRR 2005; seed §3.3 for the
//! coordination space). Each robot keeps to its path, its index moves by −1, 0 or +1 per
//! step; its cost is its arrival time (from then on it stays at its goal). A coordination
//! dominates another when no robot arrives later and one arrives earlier; the front is the
//! set of arrival vectors nothing dominates, each with one coordination reaching it.
//!
//! - [`passing_orders`]: branch and bound over passing orders, CBS-style — exact over the
//!   coordinations in which no robot backs up; [`queue_bounds`] orders and prunes it.
//! - [`joint_labels`]: label setting over joint states — exact with backing up, for joint
//!   spaces up to [`FrontOptions::joint_states`].
//! - [`fixed_paths`]: the front of one combination of paths (chooses between the two).
//! - [`union`]: the front over all combinations of candidate paths.
//! - [`min_sum`]: among coordinations of makespan ≤ M, one of minimal sum of arrivals.

pub mod conflicts;
pub mod earliest;
pub mod fixed_paths;
pub mod joint_labels;
pub mod min_sum;
pub mod passing_orders;
pub mod queue_bounds;
pub mod union;

use crate::stop::{Stop, StopReason};
use crate::world::grid::CellIndex;

pub use fixed_paths::pareto_front;
pub use min_sum::{min_sum_at_makespan, MinSum};
pub use union::pareto_front_combinations;

/// Limits and rules of a front computation.
#[derive(Debug, Clone)]
pub struct FrontOptions {
    /// Robots may back up along their paths (as the planners allow).
    pub backing_up: bool,
    /// Stop once the front has this many points (it then says so).
    pub max_points: usize,
    /// At its deadline, or once it is cancelled, the search stops with the points found so
    /// far (the front then says which of the two stopped it).
    pub stop: Stop,
    /// Open nodes the branch and bound keeps at most; beyond, it drops nodes and the front
    /// says it is approximate. Memory: each holds 4 bytes per path cell and 12 per order
    /// (6 robots on 50-cell paths: about 1.5 kB, so 150 MB at the default).
    pub max_open: usize,
    /// With backing up, the joint label search runs when the product of the path lengths
    /// is at most this; beyond, the front is the one without backing up, flagged.
    pub joint_states: u64,
    /// Labels the joint search keeps at most (memory); beyond it gives up as above.
    pub max_labels: usize,
    /// Only coordinations whose makespan is at most this (used by [`min_sum`]).
    pub makespan_cap: Option<usize>,
    /// Over combinations: search this choice of paths (one index per robot) alone first,
    /// e.g. the planner's, so that its points prune the rest and a stopped search still
    /// has them.
    pub seed_choice: Option<Vec<usize>>,
}

impl Default for FrontOptions {
    fn default() -> Self {
        FrontOptions {
            backing_up: true,
            max_points: 10_000,
            stop: Stop::never(),
            max_open: 100_000,
            joint_states: 200_000,
            max_labels: 2_000_000,
            makespan_cap: None,
            seed_choice: None,
        }
    }
}

impl FrontOptions {
    /// An error for options no search can meet.
    pub(crate) fn check(&self) -> crate::error::Result<()> {
        if self.max_points == 0 {
            return crate::error::invalid("max_points must be at least 1");
        }
        Ok(())
    }

    /// The limit that stops the search now, if any.
    pub(crate) fn stopped(&self) -> Option<Approximation> {
        self.stop.reason().map(Approximation::from)
    }
}

/// Why a front may miss points (it is exact when there is none).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Approximation {
    /// The cap on the number of points was reached with nodes left to explore.
    CapReached,
    /// The deadline came first.
    Deadline,
    /// The search was cancelled.
    Cancelled,
    /// The branch and bound dropped open nodes at its memory limit.
    NodeLimit,
    /// Backing up is allowed but the joint space was too large to search: the points are
    /// those of coordinations without backing up, which a backing-up one may dominate.
    BackingUpNotSearched,
}

impl From<StopReason> for Approximation {
    fn from(reason: StopReason) -> Approximation {
        match reason {
            StopReason::Deadline => Approximation::Deadline,
            StopReason::Cancelled => Approximation::Cancelled,
        }
    }
}

impl Approximation {
    /// A short name for files and messages.
    pub fn name(self) -> &'static str {
        match self {
            Approximation::CapReached => "max_points",
            Approximation::Deadline => "time_limit",
            Approximation::Cancelled => "cancelled",
            Approximation::NodeLimit => "node_limit",
            Approximation::BackingUpNotSearched => "backing_up_not_searched",
        }
    }
}

/// Which robot passed a cell first: `first` was in `cell` before `second` came to a cell in
/// conflict with it (the same cell under the cell models).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Order {
    pub cell: CellIndex,
    pub first: usize,
    pub second: usize,
}

/// One point of a front: its arrival vector and a coordination reaching it.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// Steps until robot r stays at its goal.
    pub arrivals: Vec<usize>,
    /// `schedules[r][t]`: robot r's path index at t = 0..=makespan.
    pub schedules: Vec<Vec<u32>>,
    /// The passing orders of the coordination.
    pub orders: Vec<Order>,
    /// Which candidate path of each robot (all zeros for one combination).
    pub choice: Vec<usize>,
}

impl Point {
    pub fn makespan(&self) -> usize {
        self.arrivals.iter().copied().max().unwrap_or(0)
    }
    pub fn sum(&self) -> usize {
        self.arrivals.iter().sum()
    }
}

/// A front: points sorted by sum of arrivals then lexicographically, none dominating another.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Front {
    pub points: Vec<Point>,
    /// Why points may be missing; empty when the front is exact.
    pub approximations: Vec<Approximation>,
    /// Branch-and-bound nodes expanded plus joint labels created.
    pub work: u64,
    /// Combinations of paths searched (1 for fixed paths) and skipped by their bound.
    pub combinations_searched: usize,
    pub combinations_skipped: usize,
}

impl Front {
    /// True when no point can be missing.
    pub fn exact(&self) -> bool {
        self.approximations.is_empty()
    }
    /// Sort and filter the points, and keep at most `max` (noting the cap when it cuts).
    pub(crate) fn finish(&mut self, max: usize) {
        self.points = nondominated(std::mem::take(&mut self.points));
        if self.points.len() > max {
            self.points.truncate(max);
            self.note(Approximation::CapReached);
        }
    }

    pub(crate) fn note(&mut self, a: Approximation) {
        if !self.approximations.contains(&a) {
            self.approximations.push(a);
            self.approximations.sort();
        }
    }
}

/// True when `a` is componentwise ≤ `b` (weak dominance).
pub fn weakly_dominates(a: &[usize], b: &[usize]) -> bool {
    a.iter().zip(b).all(|(x, y)| x <= y)
}

/// True when `a` dominates `b`: nowhere later, somewhere earlier.
pub fn dominates(a: &[usize], b: &[usize]) -> bool {
    weakly_dominates(a, b) && a != b
}

/// Keep the points nothing dominates (the first of equal vectors), sorted by sum then
/// lexicographically.
pub fn nondominated(mut points: Vec<Point>) -> Vec<Point> {
    points.sort_by(|a, b| (a.sum(), &a.arrivals).cmp(&(b.sum(), &b.arrivals)));
    let mut kept: Vec<Point> = Vec::new();
    for p in points {
        if !kept.iter().any(|k| weakly_dominates(&k.arrivals, &p.arrivals)) {
            kept.push(p);
        }
    }
    kept
}
