//! Pairwise coordination spaces, "projections" (seed §3.4).
//!
//! The coordination space of n robots on fixed paths is the product of their index ranges;
//! a state is blocked when two robots share a cell. Obstacles of a pair are cylinders over
//! the other axes, so the n(n−1)/2 two-dimensional projections describe the whole space.
//! Each projection is stored sparsely — per row i (robot a's index) a sorted list of
//! disjoint blocked intervals of j (robot b's index) — and only pairs that conflict at all
//! are stored: memory is O(n·path + conflict intervals), never a dense n-dimensional array.

use std::sync::Arc;

use rustc_hash::FxHashMap;

use crate::collision::CollisionModel;
use crate::search::astar::Path;

/// Blocked set of one pair (a, b), a < b: row i lists the blocked j as disjoint intervals.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct PairSpace {
    /// `row_start[i]..row_start[i + 1]` indexes `intervals` for row i; length `len_a + 1`.
    row_start: Vec<u32>,
    /// Half-open `[lo, hi)` intervals of j, sorted and disjoint within a row.
    intervals: Vec<(u32, u32)>,
    len_b: u32,
}

impl PairSpace {
    /// A pair space from blocked points `(i, j)` (any order, duplicates allowed).
    pub fn from_points(len_a: u32, len_b: u32, mut points: Vec<(u32, u32)>) -> PairSpace {
        points.sort_unstable();
        points.dedup();
        let rows = (0..len_a).map(|i| {
            let lo = points.partition_point(|p| p.0 < i);
            let hi = points.partition_point(|p| p.0 <= i);
            merge_runs(points[lo..hi].iter().map(|p| p.1))
        });
        PairSpace::from_rows(len_b, rows)
    }

    /// A pair space from one list of sorted disjoint intervals per row.
    pub fn from_rows(len_b: u32, rows: impl IntoIterator<Item = Vec<(u32, u32)>>) -> PairSpace {
        let mut row_start = vec![0];
        let mut intervals = Vec::new();
        for row in rows {
            intervals.extend(row);
            row_start.push(intervals.len() as u32);
        }
        PairSpace { row_start, intervals, len_b }
    }

    /// Length of robot a's path (rows).
    pub fn len_a(&self) -> u32 {
        self.row_start.len() as u32 - 1
    }

    /// Length of robot b's path (columns).
    pub fn len_b(&self) -> u32 {
        self.len_b
    }

    /// The blocked intervals of row `i`.
    pub fn row(&self, i: u32) -> &[(u32, u32)] {
        let i = i as usize;
        &self.intervals[self.row_start[i] as usize..self.row_start[i + 1] as usize]
    }

    /// True when robot a at index `i` and robot b at index `j` collide.
    pub fn blocked(&self, i: u32, j: u32) -> bool {
        let row = self.row(i);
        let k = row.partition_point(|iv| iv.1 <= j);
        k < row.len() && row[k].0 <= j
    }

    /// True when nothing is blocked.
    pub fn is_empty(&self) -> bool {
        self.intervals.is_empty()
    }

    /// Number of blocked points.
    pub fn blocked_count(&self) -> u64 {
        self.intervals.iter().map(|iv| (iv.1 - iv.0) as u64).sum()
    }

    /// Every blocked point, row by row.
    pub fn points(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        (0..self.len_a()).flat_map(move |i| self.row(i).iter().flat_map(move |iv| (iv.0..iv.1).map(move |j| (i, j))))
    }
}

/// Sorted values to disjoint half-open runs.
pub(crate) fn merge_runs(values: impl IntoIterator<Item = u32>) -> Vec<(u32, u32)> {
    let mut runs: Vec<(u32, u32)> = Vec::new();
    for v in values {
        match runs.last_mut() {
            Some(last) if last.1 == v => last.1 = v + 1,
            Some(last) if last.1 > v => {}
            _ => runs.push((v, v + 1)),
        }
    }
    runs
}

/// Two robots `(a, b)`, a < b.
pub type RobotPair = (usize, usize);

/// The paths behind the projections and the collision model that decides whether two
/// simultaneous moves conflict.
#[derive(Debug, Clone, PartialEq)]
pub struct Geometry {
    pub collision: CollisionModel,
    pub paths: Vec<Path>,
}

impl Geometry {
    /// True when robot r moving `xr -> yr` and robot s moving `xs -> ys` (path indices)
    /// conflict during the step.
    pub fn moves_conflict(&self, r: usize, (xr, yr): (u32, u32), s: usize, (xs, ys): (u32, u32)) -> bool {
        let (pr, ps) = (&self.paths[r], &self.paths[s]);
        self.collision.moves_conflict((pr[xr as usize], pr[yr as usize]), (ps[xs as usize], ps[ys as usize]))
    }
}

/// [`CollisionModel::conflicting_cells`] with the model's reach computed once: building the
/// projections asks it for every cell of every path, and the envelope's reach is a few
/// hundred offsets made and sorted anew at each call.
pub(crate) struct Near {
    /// The envelope's grid, or `None` for the cell models (a robot blocks its own cell).
    dims: Option<[u32; 3]>,
    reach: Vec<[i32; 3]>,
}

impl Near {
    pub(crate) fn new(collision: &CollisionModel) -> Near {
        Near { dims: collision.envelope().map(|e| e.dims), reach: collision.reach() }
    }

    /// The cells in conflict with a robot resting at `c`, `c` first, into `out`.
    pub(crate) fn cells(&self, c: u32, out: &mut Vec<u32>) {
        out.clear();
        let Some([nx, ny, nz]) = self.dims else {
            out.push(c);
            return;
        };
        let at = [(c % nx) as i32, ((c / nx) % ny) as i32, (c / (nx * ny)) as i32];
        for o in &self.reach {
            let p = [at[0] + o[0], at[1] + o[1], at[2] + o[2]];
            if (0..3).all(|k| p[k] >= 0 && p[k] < [nx, ny, nz][k] as i32) {
                out.push(p[0] as u32 + nx * (p[1] as u32 + ny * p[2] as u32));
            }
        }
    }
}

/// All projections of an instance: one [`PairSpace`] per conflicting pair.
#[derive(Debug, Clone, PartialEq)]
pub struct Projections {
    /// Number of states along each robot's axis (path cells).
    pub lens: Vec<u32>,
    /// Conflicting pairs `(a, b)` with a < b, sorted, and their spaces.
    pub pairs: Vec<((usize, usize), PairSpace)>,
    /// For each robot, `(other robot, index into pairs)`, sorted by other robot.
    pub partners: Vec<Vec<(usize, usize)>>,
    /// The paths and collision model; `None` for abstract spaces made from pair spaces
    /// alone, whose moves follow the cell model read in index space.
    pub geometry: Option<Arc<Geometry>>,
}

impl Projections {
    /// Projections of `paths` under `collision`: (i, j) is blocked in pair (a, b) when robots
    /// resting at `paths[a][i]` and `paths[b][j]` conflict. Built from a cell -> visits map
    /// and the model's reach in O(n·path·reach + conflicts).
    pub fn build(paths: &[Path], collision: &CollisionModel) -> Projections {
        let mut visits: FxHashMap<u32, Vec<(u32, u32)>> = FxHashMap::default();
        for (r, path) in paths.iter().enumerate() {
            for (i, &cell) in path.iter().enumerate() {
                visits.entry(cell).or_default().push((r as u32, i as u32));
            }
        }
        let mut conflicts: Vec<(u32, u32, u32, u32)> = Vec::new();
        let near = Near::new(collision);
        let mut cells = Vec::new();
        for (a, path) in paths.iter().enumerate() {
            for (i, &cell) in path.iter().enumerate() {
                near.cells(cell, &mut cells);
                for &c in &cells {
                    for &(b, j) in visits.get(&c).into_iter().flatten() {
                        if (a as u32) < b && collision.cells_conflict(cell, c) {
                            conflicts.push((a as u32, b, i as u32, j));
                        }
                    }
                }
            }
        }
        let mut proj = Projections::from_conflicts(paths, conflicts);
        proj.geometry = Some(Arc::new(Geometry { collision: collision.clone(), paths: paths.to_vec() }));
        proj
    }

    /// Projections from (a, b, i, j) conflicts with a < b, in any order.
    fn from_conflicts(paths: &[Path], mut conflicts: Vec<(u32, u32, u32, u32)>) -> Projections {
        conflicts.sort_unstable();
        let lens: Vec<u32> = paths.iter().map(|p| p.len() as u32).collect();
        let mut grouped: Vec<(RobotPair, Vec<(u32, u32)>)> = Vec::new();
        for (a, b, i, j) in conflicts {
            let key = (a as usize, b as usize);
            match grouped.last_mut() {
                Some((k, pts)) if *k == key => pts.push((i, j)),
                _ => grouped.push((key, vec![(i, j)])),
            }
        }
        let pairs =
            grouped.into_iter().map(|((a, b), pts)| ((a, b), PairSpace::from_points(lens[a], lens[b], pts))).collect();
        Projections::from_pairs(lens, pairs)
    }

    /// Projections from explicit pair spaces (sorted by pair).
    pub fn from_pairs(lens: Vec<u32>, pairs: Vec<((usize, usize), PairSpace)>) -> Projections {
        let mut partners = vec![Vec::new(); lens.len()];
        for (k, &((a, b), _)) in pairs.iter().enumerate() {
            partners[a].push((b, k));
            partners[b].push((a, k));
        }
        for p in &mut partners {
            p.sort_unstable();
        }
        Projections { lens, pairs, partners, geometry: None }
    }

    /// Number of robots.
    pub fn robots(&self) -> usize {
        self.lens.len()
    }

    /// True when robots `r` at `xr` and `s` at `xs` collide (any order of r, s).
    pub fn pair_blocked(&self, pair: usize, r: usize, xr: u32, xs: u32) -> bool {
        let ((a, _), space) = &self.pairs[pair];
        if *a == r {
            space.blocked(xr, xs)
        } else {
            space.blocked(xs, xr)
        }
    }

    /// The seed's `checkWall`: true when the n-dimensional state `x` is blocked in any
    /// projection.
    pub fn is_blocked(&self, x: &[u32]) -> bool {
        self.pairs.iter().any(|((a, b), s)| s.blocked(x[*a], x[*b]))
    }

    /// Groups of robots that interact, directly or through others (connected components of
    /// the conflict graph), each sorted, in order of their lowest robot. Robots in different
    /// groups never collide whatever their timing, so each group is solved on its own.
    pub fn independent_groups(&self) -> Vec<Vec<usize>> {
        let n = self.robots();
        let mut group = vec![usize::MAX; n];
        let mut groups = Vec::new();
        for seed in 0..n {
            if group[seed] != usize::MAX {
                continue;
            }
            let id = groups.len();
            let mut members = vec![seed];
            group[seed] = id;
            let mut head = 0;
            while head < members.len() {
                let r = members[head];
                head += 1;
                for &(s, _) in &self.partners[r] {
                    if group[s] == usize::MAX {
                        group[s] = id;
                        members.push(s);
                    }
                }
            }
            members.sort_unstable();
            groups.push(members);
        }
        groups
    }

    /// The projections of the robots in `robots` (sorted), renumbered 0.. in that order.
    pub fn subset(&self, robots: &[usize]) -> Projections {
        let mut position = vec![usize::MAX; self.robots()];
        for (k, &r) in robots.iter().enumerate() {
            position[r] = k;
        }
        let pairs = self
            .pairs
            .iter()
            .filter(|((a, b), _)| position[*a] != usize::MAX && position[*b] != usize::MAX)
            .map(|((a, b), s)| ((position[*a], position[*b]), s.clone()))
            .collect();
        let mut sub = Projections::from_pairs(robots.iter().map(|&r| self.lens[r]).collect(), pairs);
        sub.geometry = self.geometry.as_ref().map(|g| {
            let paths = robots.iter().map(|&r| g.paths[r].clone()).collect();
            Arc::new(Geometry { collision: g.collision.clone(), paths })
        });
        sub
    }

    /// Positions in `pairs` of the pairs with both robots in `robots` (sorted), in the
    /// order [`Projections::subset`] keeps them.
    pub fn pair_indices_within(&self, robots: &[usize]) -> Vec<usize> {
        let mut inside = vec![false; self.robots()];
        for &r in robots {
            inside[r] = true;
        }
        (0..self.pairs.len()).filter(|&k| inside[self.pairs[k].0 .0] && inside[self.pairs[k].0 .1]).collect()
    }

    /// The same projections with every pair space replaced by `f(space)`.
    pub fn map_pairs(&self, f: impl Fn(&PairSpace) -> PairSpace) -> Projections {
        let pairs = self.pairs.iter().map(|(k, s)| (*k, f(s))).collect();
        Projections { lens: self.lens.clone(), pairs, partners: self.partners.clone(), geometry: self.geometry.clone() }
    }

    /// The last state: every robot at the end of its path.
    pub fn goal(&self) -> Vec<u32> {
        self.lens.iter().map(|&l| l - 1).collect()
    }

    /// Dense blocked flags of the whole space, for n ≤ 3 only (debugging, figures, tests):
    /// flat in row-major order of the robots' indices.
    pub fn dense(&self) -> Option<Vec<bool>> {
        if self.robots() > 3 {
            return None;
        }
        let total: usize = self.lens.iter().map(|&l| l as usize).product();
        let mut x = vec![0u32; self.robots()];
        let mut out = Vec::with_capacity(total);
        for flat in 0..total {
            let mut rest = flat;
            for r in (0..self.robots()).rev() {
                x[r] = (rest % self.lens[r] as usize) as u32;
                rest /= self.lens[r] as usize;
            }
            out.push(self.is_blocked(&x));
        }
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn near_cells_are_the_models_conflicting_cells() {
        use crate::collision::envelope::Envelope;
        let dims = [6, 5, 7];
        let models = [
            CollisionModel::Cell,
            CollisionModel::Strict,
            CollisionModel::Envelope(Envelope::new(dims, [0.2, 0.23, 0.17], [0.31, 0.31, 0.46]).unwrap()),
        ];
        let mut out = Vec::new();
        for model in &models {
            let near = Near::new(model);
            for c in 0..dims.iter().product::<u32>() {
                near.cells(c, &mut out);
                assert_eq!(out, model.conflicting_cells(c), "cell {c} under {}", model.name());
            }
        }
    }

    #[test]
    fn intervals_answer_point_queries() {
        let s = PairSpace::from_points(3, 10, vec![(0, 2), (0, 3), (0, 4), (0, 8), (2, 0)]);
        assert_eq!(s.row(0), &[(2, 5), (8, 9)]);
        assert!(s.blocked(0, 3) && s.blocked(0, 8) && !s.blocked(0, 5) && !s.blocked(1, 2) && s.blocked(2, 0));
        assert_eq!(s.blocked_count(), 5);
        assert_eq!(s.points().collect::<Vec<_>>(), vec![(0, 2), (0, 3), (0, 4), (0, 8), (2, 0)]);
    }

    /// Dense builder straight from the definition, independent of the sparse one.
    fn dense_from_definition(paths: &[Path]) -> Vec<bool> {
        let lens: Vec<usize> = paths.iter().map(|p| p.len()).collect();
        let total: usize = lens.iter().product();
        (0..total)
            .map(|flat| {
                let mut rest = flat;
                let mut x = vec![0; paths.len()];
                for r in (0..paths.len()).rev() {
                    x[r] = rest % lens[r];
                    rest /= lens[r];
                }
                (0..paths.len()).any(|a| (a + 1..paths.len()).any(|b| paths[a][x[a]] == paths[b][x[b]]))
            })
            .collect()
    }

    #[test]
    fn dense_and_projected_spaces_agree_on_random_paths() {
        let mut rng = crate::testutil::XorShift(0x9E3779B97F4A7C15u64);
        let mut next = move |m: u64| rng.below(m);
        for _ in 0..300 {
            let n = 2 + next(2) as usize;
            let paths: Vec<Path> = (0..n).map(|_| (0..2 + next(7)).map(|_| next(9)).collect()).collect();
            let proj = Projections::build(&paths, &CollisionModel::Cell);
            assert_eq!(proj.dense().unwrap(), dense_from_definition(&paths), "{paths:?}");
        }
    }

    #[test]
    fn groups_split_non_interacting_robots() {
        let paths: Vec<Path> = vec![vec![0, 1, 2], vec![5, 6], vec![2, 3], vec![7, 6]];
        let proj = Projections::build(&paths, &CollisionModel::Cell);
        assert_eq!(proj.independent_groups(), vec![vec![0, 2], vec![1, 3]]);
        assert!(proj.is_blocked(&[2, 0, 0, 0]));
        assert!(!proj.is_blocked(&[1, 0, 0, 0]));
    }
}
