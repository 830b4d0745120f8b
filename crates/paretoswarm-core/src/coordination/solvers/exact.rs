//! `exact`: A* over the coordination space (seed §3.3, "we can first start by reusing
//! \[A*\]") with unit step cost, so the coordination it returns has the minimal makespan for
//! the given paths. Robots may also back up along their path (index −1), so it is optimal
//! over all coordinations of the model, not only monotone ones. Ties are broken towards a
//! lower sum of arrival times: among states of equal f the deepest is expanded first (the
//! search dives to a goal instead of widening a plateau of equal makespan), then the one
//! with the lowest bound of Σ arrival times; the plan is then [`compact`]ed, which pulls
//! every robot's moves as early as the others allow. The SOC is low, not proven minimal.
//!
//! The heuristic is the largest exact two-robot cost-to-go over the conflicting pairs
//! ([`PairDistance`]), never below max_r remaining_r: admissible and consistent, exact for
//! two robots, and it cuts every state from which some pair is already deadlocked.
//! Successors are enumerated robot by robot; a partial move that collides with a robot
//! already moved, or whose heuristic already exceeds the cutoff, prunes all its
//! completions, so the 3^n successors of a state are rarely all generated. States live in
//! one flat arena with a hash table of indices into it.
//!
//! Robots that never meet, directly or through others, are solved as separate groups.

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::hash::{BuildHasher, Hash};

use hashbrown::HashTable;
use rustc_hash::FxBuildHasher;

use super::compact::compact;
use super::limits::{check_endpoints, check_work};
use super::{merge_groups, step_free, straight, Coordination, SolveOptions, SolveStats};
use crate::collision::CollisionModel;
use crate::coordination::bottleneck::{Bottlenecks, Scratch};
use crate::coordination::pair_distance::{pair_distances, PairDistances, UNREACHABLE};
use crate::coordination::projection::Projections;
use crate::error::{Error, Result};
use crate::search::astar::Path;

/// What the heuristic reads: the pair tables (aligned with the projections' pairs) and
/// the cells three or more robots must pass.
#[derive(Debug, Clone)]
pub struct Bounds {
    pub pairs: PairDistances,
    pub cells: Bottlenecks,
}

impl Bounds {
    /// Pair tables and bottlenecks of `paths`, whose projections are `proj`.
    pub fn new(paths: &[Path], proj: &Projections) -> Bounds {
        Bounds { pairs: pair_distances(proj), cells: Bottlenecks::new(paths) }
    }
}

/// Minimal-makespan coordination of `paths` under `collision`.
pub fn solve_exact(paths: &[Path], collision: &CollisionModel, options: &SolveOptions) -> Result<Coordination> {
    let proj = Projections::build(paths, collision);
    let bounds = Bounds::new(paths, &proj);
    match solve_exact_below(&proj, &bounds, options, None)? {
        Bounded::Found(c) => Ok(c),
        Bounded::NotBelow { .. } => Err(Error::NoSolution("no coordination exists for these paths".into())),
    }
}

/// The outcome of a search with a cutoff.
#[derive(Debug, Clone, PartialEq)]
pub enum Bounded {
    /// A minimal-makespan coordination, below the cutoff.
    Found(Coordination),
    /// Proof that no coordination has a makespan below the cutoff, after this much work
    /// (expanded plus generated states).
    NotBelow { work: u64 },
}

/// Minimal-makespan coordination with the given bounds; with a `cutoff`,
/// [`Bounded::NotBelow`] when no coordination has a makespan below it (the search then
/// stops early).
pub fn solve_exact_below(
    proj: &Projections,
    bounds: &Bounds,
    options: &SolveOptions,
    cutoff: Option<u32>,
) -> Result<Bounded> {
    check_endpoints(proj)?;
    check_pairs(proj, &bounds.pairs)?;
    let mut parts = Vec::new();
    let mut work = 0;
    for group in proj.independent_groups() {
        let sub = proj.subset(&group);
        let c = if group.len() == 1 {
            Coordination { states: straight(&sub.lens), stats: SolveStats::default() }
        } else {
            let sub_bounds = Bounds {
                pairs: proj.pair_indices_within(&group).into_iter().map(|k| bounds.pairs[k].clone()).collect(),
                cells: bounds.cells.subset(&group),
            };
            match astar(&sub, &sub_bounds, options, cutoff)? {
                Bounded::Found(c) => c,
                Bounded::NotBelow { work: w } => return Ok(Bounded::NotBelow { work: work + w }),
            }
        };
        work += c.stats.expanded + c.stats.generated;
        if cutoff.is_some_and(|cut| c.makespan() >= cut as usize) {
            return Ok(Bounded::NotBelow { work });
        }
        parts.push((group, c));
    }
    let mut c = merge_groups(proj.robots(), parts, "exact");
    compact(proj, &mut c.states, &options.stop);
    Ok(Bounded::Found(c))
}

/// Error when some pair cannot be coordinated even on its own.
fn check_pairs(proj: &Projections, dist: &PairDistances) -> Result<()> {
    match proj.pairs.iter().zip(dist).find(|(_, d)| d.makespan().is_none()) {
        Some((((a, b), _), _)) => Err(Error::NoSolution(format!(
            "robots #{a} and #{b} cannot pass each other on these paths, whatever their timing"
        ))),
        None => Ok(()),
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Open {
    f: u32,
    f2: u32,
    g: u32,
    id: u32,
}

impl Ord for Open {
    /// Max-heap order: lowest makespan bound, then deepest, then lowest arrival-sum bound,
    /// then first generated.
    fn cmp(&self, o: &Self) -> Ordering {
        o.f.cmp(&self.f).then(self.g.cmp(&o.g)).then(o.f2.cmp(&self.f2)).then(o.id.cmp(&self.id))
    }
}
impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// Every state met so far, `n` indices each, with its costs and parent, and a hash table
/// from state to its position.
struct Arena {
    n: usize,
    states: Vec<u32>,
    g: Vec<u32>,
    g2: Vec<u32>,
    parent: Vec<u32>,
    closed: Vec<bool>,
    index: HashTable<u32>,
    hasher: FxBuildHasher,
}

impl Arena {
    fn new(n: usize) -> Arena {
        Arena {
            n,
            states: Vec::new(),
            g: Vec::new(),
            g2: Vec::new(),
            parent: Vec::new(),
            closed: Vec::new(),
            index: HashTable::new(),
            hasher: FxBuildHasher,
        }
    }

    fn state(&self, id: u32) -> &[u32] {
        let at = id as usize * self.n;
        &self.states[at..at + self.n]
    }

    fn hash(&self, state: &[u32]) -> u64 {
        let mut h = self.hasher.build_hasher();
        state.hash(&mut h);
        std::hash::Hasher::finish(&h)
    }

    fn find(&self, state: &[u32]) -> Option<u32> {
        let hash = self.hash(state);
        self.index.find(hash, |&id| self.state(id) == state).copied()
    }

    fn insert(&mut self, state: &[u32], g: u32, g2: u32, parent: u32) -> u32 {
        let id = self.g.len() as u32;
        self.states.extend_from_slice(state);
        self.g.push(g);
        self.g2.push(g2);
        self.parent.push(parent);
        self.closed.push(false);
        let hash = self.hash(state);
        let n = self.n;
        let states = &self.states;
        let hasher = &self.hasher;
        self.index.insert_unique(hash, id, |&k| {
            let at = k as usize * n;
            let mut h = hasher.build_hasher();
            states[at..at + n].hash(&mut h);
            std::hash::Hasher::finish(&h)
        });
        id
    }

    fn trace(&self, mut id: u32) -> Vec<Vec<u32>> {
        let mut out = vec![self.state(id).to_vec()];
        while self.parent[id as usize] != u32::MAX {
            id = self.parent[id as usize];
            out.push(self.state(id).to_vec());
        }
        out.reverse();
        out
    }
}

/// Successor enumeration of one search, with its reusable buffers.
struct Expansion<'a> {
    proj: &'a Projections,
    dist: &'a PairDistances,
    cells: &'a Bottlenecks,
    goal: Vec<u32>,
    monotone: bool,
    scratch: Scratch,
    next: Vec<u32>,
    /// Successors found, `n` indices each, and their heuristic values.
    found: Vec<u32>,
    found_h: Vec<u32>,
    /// Least heuristic value of the successors left out for exceeding the target.
    above: u32,
    /// Leaf codes: robot r's move (+1, 0, −1 in that order) is digit r, `weights[r]` its
    /// place value; enumeration starts at `cursor` and, when cut short, resumes at `stop_at`.
    weights: Vec<u128>,
    cursor: u128,
    stop_at: Option<u128>,
    /// Expanded states plus successors enumerated, and the error that stopped the search.
    work: u64,
    /// Calls of `descend`, leaves or not (for the clock).
    visits: u64,
    stopped: Option<Error>,
    options: &'a SolveOptions,
}

impl Expansion<'_> {
    /// Heuristic of a full state: the largest of remaining_r, the pair tables and the
    /// bottleneck queues.
    fn h(&mut self, x: &[u32]) -> u32 {
        let own = x.iter().zip(&self.goal).map(|(&x, &e)| e - x).max().unwrap_or(0);
        let pairs = self.proj.pairs.iter().zip(self.dist).fold(own, |h, (((a, b), _), d)| h.max(d.get(x[*a], x[*b])));
        self.cells.bound(x, pairs, &mut self.scratch)
    }

    /// The next free successors of `state` (other than itself) whose heuristic is
    /// exactly `target`, into `found`, in a fixed order starting at leaf code `cursor` and
    /// at most [`CHUNK`] of them; `stop_at` is then the code to resume from, if any.
    /// `above` becomes a lower bound of the heuristic of the successors met above the
    /// target. This is partial expansion (Yoshizumi et al. 2000: a state is expanded once
    /// per f-value of its successors, and only those successors are generated), made lazy:
    /// with many robots that have slack, a state has thousands of successors of equal f,
    /// and the search dives through the first ones before it needs the rest.
    fn successors(&mut self, state: &[u32], target: u32, cursor: u128) {
        self.found.clear();
        self.found_h.clear();
        self.above = UNREACHABLE;
        self.cursor = cursor;
        self.stop_at = None;
        self.descend(state, 0, 0, 0, target);
    }

    fn descend(&mut self, state: &[u32], r: usize, code: u128, h: u32, target: u32) {
        if self.stopped.is_some() {
            return;
        }
        // Partial assignments pruned before a leaf count no work, yet with many robots they
        // can be most of the enumeration: the clock is read every 4096 of them too.
        self.visits += 1;
        if self.visits % 4096 == 0 {
            if let Err(e) = check_work("exact", self.work, self.options) {
                self.stopped = Some(e);
                return;
            }
        }
        if r == state.len() {
            self.work += 1;
            if let Err(e) = check_work("exact", self.work, self.options) {
                self.stopped = Some(e);
                return;
            }
            if self.found_h.len() == CHUNK {
                self.stop_at = Some(code);
                return;
            }
            if self.next != state {
                let h = self.cells.bound(&self.next, h, &mut self.scratch);
                if h == target {
                    self.found.extend_from_slice(&self.next);
                    self.found_h.push(h);
                } else if h > target {
                    self.above = self.above.min(h);
                }
            }
            return;
        }
        let x = state[r];
        let moves = if self.monotone { &[x + 1, x][..] } else { &[x + 1, x, x.wrapping_sub(1)][..] };
        let weight = self.weights[r];
        for (digit, &y) in moves.iter().enumerate() {
            let sub = code + digit as u128 * weight;
            if sub + weight <= self.cursor || y >= self.proj.lens[r] {
                continue;
            }
            if self.stop_at.is_some() {
                return;
            }
            let mut hr = h.max(self.goal[r] - y);
            self.next[r] = y;
            let mut free = hr <= target;
            for &(s, pair) in self.proj.partners[r].iter().take_while(|(s, _)| *s < r) {
                if !free {
                    break;
                }
                if !step_free(self.proj, pair, r, (x, y), (state[s], self.next[s])) {
                    hr = UNREACHABLE;
                    break;
                }
                hr = hr.max(self.dist[pair].get(self.next[s], y));
                free = hr <= target;
            }
            if free {
                self.descend(state, r + 1, sub, hr, target);
            } else if hr != UNREACHABLE {
                self.above = self.above.min(hr);
            }
        }
    }
}

/// Successors generated per expansion at most (see [`Expansion::successors`]).
const CHUNK: usize = 64;

/// Robots of one interacting group `exact` handles: leaf codes are base-3 numbers in a
/// u128.
pub const MAX_GROUP: usize = 80;

fn place_values(n: usize, base: u128) -> Vec<u128> {
    let mut w = vec![1u128; n];
    for r in (0..n.saturating_sub(1)).rev() {
        w[r] = w[r + 1] * base;
    }
    w
}

fn astar(proj: &Projections, bounds: &Bounds, options: &SolveOptions, cutoff: Option<u32>) -> Result<Bounded> {
    let n = proj.robots();
    if n > MAX_GROUP {
        return Err(Error::LimitReached(format!("exact handles at most {MAX_GROUP} interacting robots, not {n}")));
    }
    let mut ex = Expansion {
        proj,
        dist: &bounds.pairs,
        cells: &bounds.cells,
        goal: proj.goal(),
        monotone: options.monotone,
        scratch: Scratch::default(),
        next: vec![0; n],
        found: Vec::new(),
        found_h: Vec::new(),
        above: UNREACHABLE,
        weights: place_values(n, if options.monotone { 2 } else { 3 }),
        cursor: 0,
        stop_at: None,
        work: 0,
        visits: 0,
        stopped: None,
        options,
    };
    let goal = ex.goal.clone();
    let remaining_sum = |x: &[u32]| x.iter().zip(&goal).map(|(&x, &e)| e - x).sum::<u32>();
    let cutoff = cutoff.unwrap_or(UNREACHABLE);
    let mut arena = Arena::new(n);
    let start = vec![0u32; n];
    let h0 = ex.h(&start);
    arena.insert(&start, 0, 0, u32::MAX);
    let mut open = BinaryHeap::from([Open { f: h0, f2: remaining_sum(&start), g: 0, id: 0 }]);
    // The f-value each state is queued with (partial expansion re-queues it higher).
    let mut queued_f = vec![h0];
    // Per state: where its enumeration at the current f resumes, and the least heuristic
    // above that f met so far.
    let mut cursor: Vec<u128> = vec![0];
    let mut above: Vec<u32> = vec![UNREACHABLE];
    let mut stats = SolveStats { solver: "exact", groups: 1, ..SolveStats::default() };
    let mut state = vec![0u32; n];
    while let Some(top) = open.pop() {
        let id = top.id as usize;
        if top.f != queued_f[id] || top.g != arena.g[id] {
            continue;
        }
        if top.f >= cutoff {
            return Ok(Bounded::NotBelow { work: ex.work });
        }
        arena.closed[id] = true;
        stats.expanded += 1;
        state.copy_from_slice(arena.state(top.id));
        if state == goal {
            stats.generated = ex.work - stats.expanded;
            return Ok(Bounded::Found(Coordination { states: arena.trace(top.id), stats }));
        }
        check_work("exact", ex.work, options)?;
        let g = arena.g[id] + 1;
        let g2 = arena.g2[id] + state.iter().zip(&goal).filter(|(x, e)| x != e).count() as u32;
        ex.work += 1;
        ex.successors(&state, top.f - g, cursor[id]);
        if let Some(e) = ex.stopped.take() {
            return Err(e);
        }
        above[id] = above[id].min(ex.above);
        if let Some(resume) = ex.stop_at {
            cursor[id] = resume;
            open.push(top);
        } else if above[id] != UNREACHABLE {
            queued_f[id] = g + above[id];
            open.push(Open { f: g + above[id], ..top });
            (cursor[id], above[id]) = (0, UNREACHABLE);
        } else {
            queued_f[id] = UNREACHABLE;
        }
        for (succ, &h) in ex.found.chunks_exact(n).zip(&ex.found_h) {
            let f2 = g2 + remaining_sum(succ);
            let k = match arena.find(succ) {
                Some(k) => {
                    let k_ = k as usize;
                    if arena.closed[k_] || (arena.g[k_], arena.g2[k_]) <= (g, g2) {
                        continue;
                    }
                    arena.g[k_] = g;
                    arena.g2[k_] = g2;
                    arena.parent[k_] = top.id;
                    queued_f[k_] = g + h;
                    k
                }
                None => {
                    queued_f.push(g + h);
                    cursor.push(0);
                    above.push(UNREACHABLE);
                    arena.insert(succ, g, g2, top.id)
                }
            };
            open.push(Open { f: g + h, f2, g, id: k });
        }
    }
    if cutoff != UNREACHABLE {
        return Ok(Bounded::NotBelow { work: ex.work });
    }
    Err(Error::NoSolution("no coordination exists for these paths: the robots block each other".into()))
}
