//! Pull every robot's moves as early as the others allow, without changing the makespan
//! or the paths: where a robot waits at time t and moves on at t + 1, it moves at t
//! instead when that state and step are free. Repeated until nothing changes. Robots then
//! arrive no later, so the sum of arrival times can only drop — the `exact` search orders
//! ties by depth to find a minimal makespan fast, and this pass gives its SOC back; a
//! greedy's plan may even get a shorter makespan.

use super::step_free;
use crate::coordination::projection::Projections;
use crate::stop::Stop;

/// Compact `states` (a valid coordination of `proj`) in place, then drop trailing repeats
/// of the final state. Every pass keeps the coordination valid, so when `stop` says stop
/// (a pass costs O(makespan · robots · partners), and hundreds of robots may need as many
/// passes) the passes end there with a valid, less compact plan.
pub fn compact(proj: &Projections, states: &mut Vec<Vec<u32>>, stop: &Stop) {
    let mut changed = true;
    while changed && !stop.expired() {
        changed = false;
        for t in 1..states.len().saturating_sub(1) {
            for r in 0..proj.robots() {
                let (prev, cur, next) = (states[t - 1][r], states[t][r], states[t + 1][r]);
                if cur == prev && next == cur + 1 && can_move_early(proj, states, t, r) {
                    states[t][r] = next;
                    changed = true;
                }
            }
        }
    }
    while states.len() >= 2 && states[states.len() - 1] == states[states.len() - 2] {
        states.pop();
    }
}

/// True when robot r may already be at `states[t + 1][r]` at time t.
fn can_move_early(proj: &Projections, states: &[Vec<u32>], t: usize, r: usize) -> bool {
    let (from, to) = (states[t - 1][r], states[t + 1][r]);
    proj.partners[r].iter().all(|&(s, pair)| {
        let (s_from, s_at) = (states[t - 1][s], states[t][s]);
        step_free(proj, pair, r, (from, to), (s_from, s_at))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::CollisionModel;

    #[test]
    fn a_needless_wait_moves_to_the_end() {
        // Robot 1 waits at the start although robot 0 is never in its way.
        let proj = Projections::build(&[vec![0, 1, 2], vec![5, 6, 7, 8]], &CollisionModel::Cell);
        let mut states = vec![vec![0, 0], vec![1, 0], vec![2, 1], vec![2, 2], vec![2, 3]];
        compact(&proj, &mut states, &Stop::never());
        assert_eq!(states, vec![vec![0, 0], vec![1, 1], vec![2, 2], vec![2, 3]]);
    }

    #[test]
    fn a_necessary_wait_stays() {
        // Robot 1 must wait for robot 0 to clear cell 1.
        let proj = Projections::build(&[vec![0, 1, 2], vec![3, 1, 4]], &CollisionModel::Cell);
        let mut states = vec![vec![0, 0], vec![1, 0], vec![2, 1], vec![2, 2]];
        compact(&proj, &mut states, &Stop::never());
        assert_eq!(states, vec![vec![0, 0], vec![1, 0], vec![2, 1], vec![2, 2]]);
    }
}
