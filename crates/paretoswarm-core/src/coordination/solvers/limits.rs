//! What every solver checks: that the start and goal states are free, its work budget and
//! its stop.

use super::{SolveOptions, SolveStats};
use crate::coordination::projection::Projections;
use crate::error::{Error, Result};

/// Error when the start or the goal state itself is blocked.
pub(crate) fn check_endpoints(proj: &Projections) -> Result<()> {
    for ((a, b), s) in &proj.pairs {
        if s.blocked(0, 0) {
            return Err(Error::NoSolution(format!("robots #{a} and #{b} start in conflict")));
        }
        if s.blocked(s.len_a() - 1, s.len_b() - 1) {
            return Err(Error::NoSolution(format!("robots #{a} and #{b} end in conflict")));
        }
    }
    Ok(())
}

/// [`check_work`] with a solver's statistics as its work.
pub(crate) fn check_limits(stats: &SolveStats, options: &SolveOptions) -> Result<()> {
    check_work(stats.solver, stats.expanded + stats.generated, options)
}

/// `LimitReached` once `work` exceeds the budget, or when the stop says stop. Called once
/// per expansion or step, each of which costs far more than reading the clock; work grows
/// by uneven amounts, so a test every k units of work could miss the deadline for good.
pub(crate) fn check_work(solver: &str, work: u64, options: &SolveOptions) -> Result<()> {
    if work >= options.max_work {
        return Err(Error::LimitReached(format!("{solver} stopped after {work} units of work (its budget)")));
    }
    options.stop.check(solver)
}
