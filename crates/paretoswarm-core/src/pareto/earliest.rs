//! The earliest schedule that meets a set of passing orders, for robots that never back
//! up. Robot r reaches path index i at time t(r, i); t(r, 0) = 0 and t(r, i+1) ≥ t(r, i) + 1.
//! An order is a difference constraint t(v) ≥ t(u) + w, so the earliest times are longest
//! paths from the origin in the constraint graph, and they are componentwise minimal among
//! all schedules meeting the orders: no schedule with the same orders arrives earlier.
//! Adding a constraint raises times along its out-going paths (label correcting); a
//! positive cycle — an impossible set of orders — shows as the constraint's own tail
//! being raised, since the graph had none before.

/// Index of t(r, i) among all the time variables: `offsets[r] + i`.
#[derive(Debug, Clone)]
pub struct Layout {
    pub offsets: Vec<usize>,
    pub lens: Vec<u32>,
}

impl Layout {
    pub fn new(lens: &[u32]) -> Layout {
        let mut offsets = Vec::with_capacity(lens.len());
        let mut total = 0;
        for &l in lens {
            offsets.push(total);
            total += l as usize;
        }
        Layout { offsets, lens: lens.to_vec() }
    }

    /// Number of time variables.
    pub fn len(&self) -> usize {
        self.offsets.last().map_or(0, |&o| o + *self.lens.last().unwrap() as usize)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The variable of t(r, i), or None past the goal (a robot never leaves its goal).
    pub fn var(&self, r: usize, i: u32) -> Option<u32> {
        (i < self.lens[r]).then(|| (self.offsets[r] + i as usize) as u32)
    }

    /// The robot and index of variable `v`.
    fn owner(&self, v: u32) -> (usize, u32) {
        let r = self.offsets.partition_point(|&o| o <= v as usize) - 1;
        (r, v - self.offsets[r] as u32)
    }

    /// Times of the schedule without orders: every robot walks straight on.
    pub fn straight(&self) -> Vec<u32> {
        self.lens.iter().flat_map(|&l| 0..l).collect()
    }

    /// Arrival times: t(r, len_r − 1).
    pub fn arrivals(&self, times: &[u32]) -> Vec<usize> {
        (0..self.lens.len()).map(|r| times[self.offsets[r] + self.lens[r] as usize - 1] as usize).collect()
    }

    /// Robot r's index at every time step 0..=horizon.
    pub fn schedule(&self, times: &[u32], r: usize, horizon: usize) -> Vec<u32> {
        let t = &times[self.offsets[r]..self.offsets[r] + self.lens[r] as usize];
        let mut out = Vec::with_capacity(horizon + 1);
        let mut i = 0usize;
        for step in 0..=horizon as u32 {
            while i + 1 < t.len() && t[i + 1] <= step {
                i += 1;
            }
            out.push(i as u32);
        }
        out
    }
}

/// A passing order as a difference constraint: t(to) ≥ t(from) + weight.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Edge {
    pub from: u32,
    pub to: u32,
    pub weight: u32,
}

/// Raise `times` (earliest times meeting `edges`) to meet `new` as well; `edges` must
/// already hold `new`. False when the orders are impossible, or some arrival would exceed
/// `cap`.
pub fn add_constraint(layout: &Layout, times: &mut [u32], edges: &[Edge], new: Edge, cap: Option<usize>) -> bool {
    if times[new.from as usize] + new.weight <= times[new.to as usize] {
        return true;
    }
    let mut out: Vec<(u32, u32, u32)> = edges.iter().map(|e| (e.from, e.to, e.weight)).collect();
    out.sort_unstable();
    let raise = |times: &mut [u32], v: u32, value: u32| -> Option<bool> {
        if value <= times[v as usize] {
            return None;
        }
        let (r, i) = layout.owner(v);
        let is_goal = i + 1 == layout.lens[r];
        let feasible =
            v != new.from && i != 0 && value < (1 << 24) && !(is_goal && cap.is_some_and(|c| value as usize > c));
        times[v as usize] = value;
        Some(feasible)
    };
    let mut stack = Vec::new();
    match raise(times, new.to, times[new.from as usize] + new.weight) {
        Some(false) => return false,
        Some(true) => stack.push(new.to),
        None => {}
    }
    while let Some(x) = stack.pop() {
        let tx = times[x as usize];
        let (r, i) = layout.owner(x);
        let chain = (i + 1 < layout.lens[r]).then_some((x, x + 1, 1));
        let start = out.partition_point(|e| e.0 < x);
        let fanout = out[start..].iter().take_while(|e| e.0 == x).copied();
        for (_, y, w) in chain.into_iter().chain(fanout) {
            match raise(times, y, tx + w) {
                Some(false) => return false,
                Some(true) => stack.push(y),
                None => {}
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_order_delays_the_second_robot_and_a_cycle_is_impossible() {
        let layout = Layout::new(&[3, 3]);
        let mut times = layout.straight();
        // robot 1 reaches index 1 only after robot 0 reached index 2
        let e = Edge { from: layout.var(0, 2).unwrap(), to: layout.var(1, 1).unwrap(), weight: 0 };
        assert!(add_constraint(&layout, &mut times, &[e], e, None));
        assert_eq!(layout.arrivals(&times), vec![2, 3]);
        assert_eq!(layout.schedule(&times, 1, 3), vec![0, 0, 1, 2]);
        // and robot 0 reaches index 2 only after robot 1 reached index 2: impossible
        let back = Edge { from: layout.var(1, 2).unwrap(), to: layout.var(0, 2).unwrap(), weight: 0 };
        assert!(!add_constraint(&layout, &mut times.clone(), &[e, back], back, None));
        // a makespan cap below the delayed arrival is impossible too
        let mut fresh = layout.straight();
        assert!(!add_constraint(&layout, &mut fresh, &[e], e, Some(2)));
    }
}
