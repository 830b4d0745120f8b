//! `lg`: the monotone left-greedy of Ghrist, O'Kane & LaValle (2005) as the seed uses it
//! (§3.3): a monotone reference coordination (here the minimal-makespan monotone one, by
//! `exact` restricted to forward moves, or the `lg2` plan when that exceeds its budget)
//! fixes on which side of every obstacle the robots pass; its [`critical
//! events`](super::critical_events) wall off the other side in every projection, which is
//! then lower-convexified; the left greedy then advances as many robots as it can at every
//! step, in robot order. In two dimensions this yields the Pareto-optimal coordination of
//! the reference's class (Ghrist et al.); in n dimensions the projections' walls need not
//! make the whole space convex and the greedy can still get stuck (seed §3.4), in which
//! case the reference itself is returned. Either way the result is monotone and valid and
//! is the better of the two by (makespan, sum of arrivals).

use rustc_hash::FxHashSet;

use super::compact::compact;
use super::critical_events::add_critical_events;
use super::exact::{solve_exact_below, Bounded, Bounds};
use super::limits::{check_endpoints, check_limits};
use super::pocket_greedy::{advance, solve_greedy};
use super::{Coordination, SolveOptions, SolveStats};
use crate::coordination::bottleneck::Bottlenecks;
use crate::coordination::convexify::lower_convexify;
use crate::coordination::pair_distance::pair_distances;
use crate::coordination::projection::Projections;
use crate::coordination::schedule::costs;
use crate::error::{Error, Result};

/// The left-greedy coordination guided by a monotone reference.
pub fn solve_left_greedy(proj: &Projections, options: &SolveOptions) -> Result<Coordination> {
    check_endpoints(proj)?;
    let reference = monotone_reference(proj, options)?;
    let guided = proj.pairs.iter().map(|((a, b), space)| {
        let path: Vec<(u32, u32)> = reference.states.iter().map(|x| (x[*a], x[*b])).collect();
        ((*a, *b), lower_convexify(&add_critical_events(space, &path)))
    });
    let guided = Projections::from_pairs(proj.lens.clone(), guided.collect());
    let mut stats = SolveStats { solver: "lg", groups: 1, ..SolveStats::default() };
    stats.expanded = reference.stats.expanded;
    let goal = proj.goal();
    let no_pockets = FxHashSet::default();
    let mut states = vec![vec![0u32; proj.robots()]];
    let mut stuck = false;
    while states.last() != Some(&goal) {
        stats.expanded += 1;
        check_limits(&stats, options)?;
        match advance(proj, &guided, states.last().expect("not empty"), &no_pockets) {
            Some(next) => states.push(next),
            None => {
                stuck = true;
                break;
            }
        }
    }
    if stuck {
        return Ok(Coordination {
            states: reference.states,
            stats: SolveStats { solver: "lg (stuck: reference)", ..stats },
        });
    }
    compact(proj, &mut states, &options.stop);
    let greedy = Coordination { states, stats };
    let key = |c: &Coordination| {
        let k = costs(c, &proj.lens);
        (k.makespan, k.sum_of_costs)
    };
    if key(&reference) < key(&greedy) {
        return Ok(Coordination {
            states: reference.states,
            stats: SolveStats { solver: "lg (reference)", ..greedy.stats },
        });
    }
    Ok(greedy)
}

/// Work the monotone `exact` reference may take before `lg2`'s plan replaces it.
pub const REFERENCE_BUDGET: u64 = 100_000;

/// A monotone coordination: minimal-makespan by `exact` with forward moves only, or `lg2`'s
/// when that search exceeds [`REFERENCE_BUDGET`].
fn monotone_reference(proj: &Projections, options: &SolveOptions) -> Result<Coordination> {
    let bounds = Bounds { pairs: pair_distances(proj), cells: Bottlenecks::default() };
    let monotone = SolveOptions { monotone: true, max_work: options.max_work.min(REFERENCE_BUDGET), ..options.clone() };
    match solve_exact_below(proj, &bounds, &monotone, None) {
        Ok(Bounded::Found(c)) => Ok(c),
        Ok(Bounded::NotBelow { .. }) => Err(Error::NoSolution("no monotone coordination exists".into())),
        // Out of its work budget, not stopped: the greedy's plan is the reference.
        Err(Error::LimitReached(_)) if !options.stop.expired() => solve_greedy(proj, options),
        Err(e) => Err(e),
    }
}
