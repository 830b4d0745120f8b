//! A straight leg flown rest to rest in the least time within the speed, acceleration and
//! jerk limits: the classic seven-phase jerk-limited profile (jerk +j, 0, −j, cruise, −j, 0,
//! +j; e.g. Biagiotti and Melchiorri, "Trajectory Planning for Automatic Machines and
//! Robots", Springer 2008, §3.4), the profile ruckig computes for a rest-to-rest motion
//! along one axis. Each phase is a cubic in time, so a leg is at most seven polynomial
//! pieces of the Crazyflie's degree-7 form, and the position stays on the segment between
//! the leg's ends (its speed never changes sign). Along a line the norms of the
//! derivatives are the scalar ones, so the limits hold exactly.

use super::certify::Piece;
use super::Limits;

/// The profile of a leg: per phase (duration, jerk), and the state (distance, speed,
/// acceleration) at the start of each phase.
#[derive(Debug, Clone)]
pub struct Profile {
    phases: Vec<(f64, f64, [f64; 3])>,
    pub length: f64,
}

/// Seconds below which a phase is dropped (see `Profile::new`).
const MIN_PHASE: f64 = 1e-7;

/// Jerk time and constant-acceleration time of a ramp from rest to `peak`.
fn ramp_parts(peak: f64, limits: &Limits) -> (f64, f64) {
    let (a, j) = (limits.a_max, limits.j_max);
    if peak >= a * a / j {
        (a / j, peak / a - a / j)
    } else {
        ((peak / j).sqrt(), 0.0)
    }
}

/// Distance covered while speeding up from rest to `peak` (and the same slowing down):
/// `peak` times half the ramp's duration (its speed is point-symmetric about the middle).
fn ramp_distance(peak: f64, limits: &Limits) -> f64 {
    let (tj, ta) = ramp_parts(peak, limits);
    peak * (2.0 * tj + ta) / 2.0
}

impl Profile {
    /// The least-time rest-to-rest profile over `length` metres.
    pub fn new(length: f64, limits: &Limits) -> Profile {
        if length <= 0.0 {
            return Profile { phases: vec![], length: 0.0 };
        }
        let distance = |peak: f64| ramp_distance(peak, limits);
        let mut peak = limits.v_max;
        if 2.0 * distance(peak) > length {
            // The peak speed whose two ramps cover the leg exactly (distance grows with it).
            let (mut lo, mut hi) = (0.0, peak);
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if 2.0 * distance(mid) <= length {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            peak = lo;
        }
        let cruise = (length - 2.0 * distance(peak)) / peak.max(1e-12);
        let (tj, ta) = ramp_parts(peak, limits);
        let j = limits.j_max;
        let plan = [(tj, j), (ta, 0.0), (tj, -j), (cruise.max(0.0), 0.0), (tj, -j), (ta, 0.0), (tj, j)];
        let mut state = [0.0f64; 3];
        let mut phases = Vec::with_capacity(7);
        for (d, jerk) in plan {
            // A phase of well under a microsecond (a cruise or a constant acceleration the
            // ramps' rounding leaves) is dropped: its derivatives, bounded through control
            // points divided by its duration cubed, would be rounding noise; without it the
            // speed at the end is off by at most the acceleration limit times 1e-7 s.
            if d < MIN_PHASE {
                continue;
            }
            phases.push((d, jerk, state));
            state = advance(state, jerk, d);
        }
        // The ramps' rounding leaves the end a hair off the leg's length: the last phase
        // ends at rest, so the whole profile is scaled onto the length exactly.
        let scale = if state[0] > 0.0 { length / state[0] } else { 1.0 };
        for p in &mut phases {
            for x in &mut p.2 {
                *x *= scale;
            }
            p.1 *= scale;
        }
        Profile { phases, length }
    }

    /// Seconds the leg takes.
    pub fn duration(&self) -> f64 {
        self.phases.iter().map(|p| p.0).sum()
    }

    /// Distance covered at time `t` (clamped to the leg).
    pub fn at(&self, t: f64) -> f64 {
        let mut t0 = 0.0;
        for &(d, jerk, state) in &self.phases {
            if t <= t0 + d {
                return advance(state, jerk, (t - t0).max(0.0))[0];
            }
            t0 += d;
        }
        self.length
    }

    /// The time the leg has covered `distance` (bisection: the distance never decreases).
    pub fn time_at(&self, distance: f64) -> f64 {
        if distance <= 0.0 {
            return 0.0;
        }
        let total = self.duration();
        if distance >= self.length {
            return total;
        }
        let (mut lo, mut hi) = (0.0, total);
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            if self.at(mid) < distance {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// The leg from `from` to `to` as pieces (monomial coefficients in each piece's own
    /// time, lowest degree first).
    pub fn pieces(&self, from: [f64; 3], to: [f64; 3]) -> Vec<Piece> {
        let unit: [f64; 3] =
            std::array::from_fn(|a| if self.length > 0.0 { (to[a] - from[a]) / self.length } else { 0.0 });
        self.phases
            .iter()
            .map(|&(d, jerk, [s, v, acc])| {
                let along = [s, v, acc / 2.0, jerk / 6.0];
                let mut coeffs = [[0.0; 8]; 3];
                for a in 0..3 {
                    coeffs[a][0] = from[a] + unit[a] * along[0];
                    for k in 1..4 {
                        coeffs[a][k] = unit[a] * along[k];
                    }
                }
                Piece { duration: d, coeffs }
            })
            .collect()
    }
}

/// The state (distance, speed, acceleration) after `t` seconds at constant `jerk`.
fn advance([s, v, a]: [f64; 3], jerk: f64, t: f64) -> [f64; 3] {
    [s + v * t + a * t * t / 2.0 + jerk * t * t * t / 6.0, v + a * t + jerk * t * t / 2.0, a + jerk * t]
}

#[cfg(test)]
mod tests {
    use super::*;

    const CRAZYFLIE: Limits = Limits { v_max: 1.0, a_max: 2.0, j_max: 10.0 };

    fn sampled_peaks(p: &Profile) -> [f64; 3] {
        let total = p.duration();
        let mut peaks = [0.0f64; 3];
        let mut t0 = 0.0;
        for &(d, jerk, state) in &p.phases {
            for i in 0..=100 {
                let s = advance(state, jerk, d * i as f64 / 100.0);
                peaks[0] = peaks[0].max(s[1].abs());
                peaks[1] = peaks[1].max(s[2].abs());
            }
            peaks[2] = peaks[2].max(jerk.abs());
            t0 += d;
        }
        assert!((t0 - total).abs() < 1e-12);
        peaks
    }

    #[test]
    fn a_long_leg_cruises_at_the_speed_limit_and_ends_at_rest_on_its_length() {
        let p = Profile::new(3.0, &CRAZYFLIE);
        // ramps of 0.7 s (0.2 s jerk, 0.3 s at 2 m/s²) each cover 0.35 m; 2.3 m at 1 m/s
        assert!((p.duration() - (1.4 + 2.3)).abs() < 1e-9, "{}", p.duration());
        assert!((p.at(p.duration()) - 3.0).abs() < 1e-12);
        let peaks = sampled_peaks(&p);
        assert!(peaks[0] <= 1.0 + 1e-9 && peaks[1] <= 2.0 + 1e-9 && peaks[2] <= 10.0 + 1e-9);
        assert!((peaks[0] - 1.0).abs() < 1e-6, "reaches the limit");
    }

    #[test]
    fn short_legs_stay_within_the_limits_and_take_longer_when_longer() {
        let mut last = 0.0;
        for k in 1..60 {
            let length = 0.02 * k as f64;
            let p = Profile::new(length, &CRAZYFLIE);
            assert!(p.duration() > last);
            last = p.duration();
            let peaks = sampled_peaks(&p);
            assert!(peaks[0] <= 1.0 + 1e-9 && peaks[1] <= 2.0 + 1e-9 && peaks[2] <= 10.0 * (1.0 + 1e-9));
            assert!((p.at(p.duration()) - length).abs() < 1e-12);
            // the time at a distance inverts the distance at a time
            let t = 0.37 * p.duration();
            assert!((p.time_at(p.at(t)) - t).abs() < 1e-9);
        }
    }

    #[test]
    fn pieces_follow_the_segment_and_join_continuously() {
        let p = Profile::new(1.0, &CRAZYFLIE);
        let pieces = p.pieces([0.0, 1.0, 1.0], [0.0, 2.0, 1.0]);
        let mut at = [0.0, 1.0, 1.0];
        for piece in &pieces {
            let start = piece.at(0.0);
            assert!((0..3).all(|a| (start[a] - at[a]).abs() < 1e-12));
            at = piece.at(piece.duration);
            assert!(at[0] == 0.0 && at[2] == 1.0 && (1.0..=2.0 + 1e-12).contains(&at[1]));
        }
        assert!((at[1] - 2.0).abs() < 1e-12);
    }
}
