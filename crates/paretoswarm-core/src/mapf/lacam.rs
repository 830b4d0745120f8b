//! LaCAM* (Okumura, "LaCAM: search-based algorithm for quick multi-agent pathfinding",
//! AAAI-23; "Improving LaCAM for scalable eventually optimal multi-agent pathfinding",
//! IJCAI-23; "Engineering LaCAM*", AAMAS-24): a depth-first search over configurations
//! (one cell per robot) whose successors are generated lazily.
//!
//! Each high-level node keeps a queue of low-level nodes, each a set of constraints "robot
//! i takes cell v" on the next configuration; a low-level node at depth d branches on the
//! d-th robot of the node's order over every cell it can take. Each visit of a node pops
//! one constraint set and lets PIBT place the unconstrained robots.
//!
//! Completeness (the argument of the AAAI-23 paper, which needs nothing of PIBT): a node
//! is only dropped when its constraint queue is empty, and the queue eventually holds
//! constraint sets fixing every robot's next cell in every combination, so every valid
//! successor configuration is eventually generated, whatever the generator returns for
//! the partial ones — provided no invalid configuration is accepted, which pibt.rs checks
//! against the collision model. The configuration space is finite, so the search either
//! reaches the goal configuration or empties its open list: then no plan exists.
//!
//! Eventual optimality (LaCAM*, IJCAI-23): known configurations reached again add an edge,
//! and costs are propagated Dijkstra-like along edges (parent pointers rewritten); after the
//! first plan, nodes whose cost-plus-heuristic cannot beat it are dropped, and the search
//! goes on until the open list is empty — then the plan is optimal for the edge cost.

use std::collections::VecDeque;
use std::hash::{Hash, Hasher};

use hashbrown::HashTable;
use rustc_hash::FxHasher;

use crate::instance::Instance;
use crate::mapf::pibt::{Pibt, NONE};
use crate::mapf::rng::Rng;
use crate::mapf::Objective;
use crate::search::dist_table::DistTables;
use crate::world::grid::CellIndex;

/// Probability of restarting from the initial configuration when a known one is reached
/// (Engineering LaCAM*, §"random restarts").
const RESTART_RATE: f32 = 0.001;

struct Low {
    who: Vec<u32>,
    cell: Vec<CellIndex>,
}

struct Node {
    config: Box<[CellIndex]>,
    parent: u32,
    g: u64,
    h: u64,
    edges: Vec<(u32, u32)>,
    priorities: Box<[f32]>,
    order: Box<[u32]>,
    low: VecDeque<Low>,
}

/// What one step of the search did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Step {
    Continue,
    /// The open list is empty.
    Exhausted,
    /// The node store is full.
    OutOfMemory,
}

/// The search state; [`Search::step`] advances it one low-level expansion.
pub(crate) struct Search<'a> {
    instance: &'a Instance,
    pibt: Pibt<'a>,
    rng: Rng,
    objective: Objective,
    nodes: Vec<Node>,
    explored: HashTable<u32>,
    open: Vec<u32>,
    goal: Option<u32>,
    bytes: usize,
    memory_limit: usize,
    /// Set when the best plan's cost went down; cleared by the caller.
    pub(crate) improved: bool,
    pub(crate) iterations: u64,
}

fn hash_of(config: &[CellIndex]) -> u64 {
    let mut h = FxHasher::default();
    config.hash(&mut h);
    h.finish()
}

impl<'a> Search<'a> {
    pub(crate) fn new(
        instance: &'a Instance,
        pibt: Pibt<'a>,
        dist: &mut DistTables,
        objective: Objective,
        seed: u64,
        memory_limit: usize,
    ) -> Search<'a> {
        let mut s = Search {
            instance,
            pibt,
            rng: Rng::new(seed.wrapping_add(1)),
            objective,
            nodes: Vec::new(),
            explored: HashTable::new(),
            open: Vec::new(),
            goal: None,
            bytes: 0,
            memory_limit,
            improved: false,
            iterations: 0,
        };
        let root = s.add_node(dist, instance.starts.clone(), NONE, 0);
        s.open.push(root);
        s
    }

    /// Number of high-level nodes.
    pub(crate) fn nodes(&self) -> usize {
        self.nodes.len()
    }

    /// Bytes held by the node store, estimated.
    pub(crate) fn bytes(&self) -> usize {
        self.bytes
    }

    fn edge_cost(&self, a: &[CellIndex], b: &[CellIndex]) -> u32 {
        match self.objective {
            Objective::Makespan => 1,
            // "Sum of loss": a robot costs a step unless it stays on its goal.
            Objective::SumOfCosts => {
                let goals = &self.instance.goals;
                (0..a.len()).filter(|&i| !(a[i] == goals[i] && b[i] == goals[i])).count() as u32
            }
        }
    }

    fn add_node(&mut self, dist: &mut DistTables, config: Vec<CellIndex>, parent: u32, g: u64) -> u32 {
        let n = config.len();
        let grid = &self.instance.grid;
        let d: Vec<u32> = (0..n).map(|i| dist.get(grid, i, config[i])).collect();
        let h = match self.objective {
            Objective::Makespan => d.iter().copied().max().unwrap_or(0) as u64,
            Objective::SumOfCosts => d.iter().map(|&x| x as u64).sum(),
        };
        // Dynamic priorities as in PIBT: robots away from their goal gain one per step,
        // robots at their goal keep only the fraction; it starts as the distance scaled
        // below one (LaCAM3's initialisation), so that it only breaks ties.
        let priorities: Box<[f32]> = if parent == NONE {
            let scale = d.iter().copied().max().unwrap_or(0) as f32 + 1.0;
            d.iter().map(|&x| x as f32 / scale).collect()
        } else {
            let p = &self.nodes[parent as usize].priorities;
            (0..n).map(|i| if d[i] != 0 { p[i] + 1.0 } else { p[i] - p[i].floor() }).collect()
        };
        let mut order: Vec<u32> = (0..n as u32).collect();
        order.sort_by(|&a, &b| priorities[b as usize].total_cmp(&priorities[a as usize]));
        let id = self.nodes.len() as u32;
        let hash = hash_of(&config);
        let node = Node {
            config: config.into_boxed_slice(),
            parent,
            g,
            h,
            edges: Vec::new(),
            priorities,
            order: order.into_boxed_slice(),
            low: VecDeque::from([Low { who: Vec::new(), cell: Vec::new() }]),
        };
        self.nodes.push(node);
        let nodes = &self.nodes;
        self.explored.insert_unique(hash, id, |&k| hash_of(&nodes[k as usize].config));
        self.bytes += n * 12 + 160;
        if parent != NONE {
            let cost = (g - self.nodes[parent as usize].g) as u32;
            self.nodes[parent as usize].edges.push((id, cost));
        }
        id
    }

    /// The next constraint set of node h, its children queued.
    fn next_low(&mut self, h: u32) -> Option<Low> {
        let node = &mut self.nodes[h as usize];
        let low = node.low.pop_front()?;
        let depth = low.who.len();
        if depth < node.config.len() {
            let i = node.order[depth];
            let at = node.config[i as usize];
            let mut cells = [0; 7];
            let k = self.instance.grid.free_neighbours(at, (&mut cells[..6]).try_into().unwrap());
            cells[k] = at;
            let cells = &mut cells[..k + 1];
            self.rng.shuffle(cells);
            for &v in cells.iter() {
                let mut who = low.who.clone();
                let mut cell = low.cell.clone();
                who.push(i);
                cell.push(v);
                node.low.push_back(Low { who, cell });
            }
            self.bytes += cells.len() * (depth + 1) * 8 + 64;
        }
        Some(low)
    }

    fn is_goal(&self, h: u32) -> bool {
        *self.nodes[h as usize].config == *self.instance.goals
    }

    fn f(&self, h: u32) -> u64 {
        let n = &self.nodes[h as usize];
        n.g + n.h
    }

    /// One expansion of the node on top of the open list.
    pub(crate) fn step(&mut self, dist: &mut DistTables) -> Step {
        self.iterations += 1;
        let Some(&h) = self.open.last() else { return Step::Exhausted };
        if let Some(goal) = self.goal {
            if self.f(h) >= self.nodes[goal as usize].g {
                self.open.pop();
                return Step::Continue;
            }
        }
        if self.goal.is_none() && self.is_goal(h) {
            self.goal = Some(h);
            self.improved = true;
            return Step::Continue;
        }
        let Some(low) = self.next_low(h) else {
            self.open.pop();
            return Step::Continue;
        };
        let forced: Vec<(u32, CellIndex)> = low.who.iter().copied().zip(low.cell.iter().copied()).collect();
        let node = &self.nodes[h as usize];
        let Some(q) = self.pibt.generate(dist, &node.config, &node.order, &forced) else {
            return Step::Continue;
        };
        let hash = hash_of(&q);
        let nodes = &self.nodes;
        let known = self.explored.find(hash, |&k| *nodes[k as usize].config == *q).copied();
        match known {
            Some(k) => {
                self.rewrite(h, k);
                let next = if self.rng.unit() >= RESTART_RATE { k } else { 0 };
                self.open.push(next);
            }
            None => {
                if self.bytes > self.memory_limit {
                    return Step::OutOfMemory;
                }
                let g = self.nodes[h as usize].g + self.edge_cost(&self.nodes[h as usize].config, &q) as u64;
                let id = self.add_node(dist, q, h, g);
                if self.is_goal(id) && self.goal.is_some_and(|goal| g < self.nodes[goal as usize].g) {
                    self.goal = Some(id);
                    self.improved = true;
                }
                if self.goal.is_none_or(|goal| self.f(id) < self.nodes[goal as usize].g) {
                    self.open.push(id);
                }
            }
        }
        Step::Continue
    }

    /// Adds the edge from -> to and propagates the lower cost it may bring.
    fn rewrite(&mut self, from: u32, to: u32) {
        if !self.nodes[from as usize].edges.iter().any(|&(k, _)| k == to) {
            let cost = self.edge_cost(&self.nodes[from as usize].config, &self.nodes[to as usize].config);
            self.nodes[from as usize].edges.push((to, cost));
        }
        let mut queue = VecDeque::from([from]);
        while let Some(a) = queue.pop_front() {
            for e in 0..self.nodes[a as usize].edges.len() {
                let (b, c) = self.nodes[a as usize].edges[e];
                let g = self.nodes[a as usize].g + c as u64;
                if g < self.nodes[b as usize].g {
                    let node = &mut self.nodes[b as usize];
                    node.g = g;
                    node.parent = a;
                    queue.push_back(b);
                    if self.goal == Some(b) {
                        self.improved = true;
                    }
                    if let Some(goal) = self.goal {
                        if self.f(b) < self.nodes[goal as usize].g {
                            self.open.push(b);
                        }
                    }
                }
            }
        }
    }

    /// Frees the node store on a thread of its own: hundreds of thousands of nodes take
    /// a tenth of a second to free, which must not hold the caller past its deadline.
    pub(crate) fn release(self) {
        let nodes = self.nodes;
        let explored = self.explored;
        if nodes.len() < 10_000 {
            return;
        }
        std::thread::spawn(move || drop((nodes, explored)));
    }

    /// The best plan found, as cells per robot per step, and its edge cost.
    pub(crate) fn best(&self) -> Option<(Vec<Vec<CellIndex>>, u64)> {
        let goal = self.goal?;
        let mut chain = vec![goal];
        while self.nodes[*chain.last().unwrap() as usize].parent != NONE {
            chain.push(self.nodes[*chain.last().unwrap() as usize].parent);
        }
        chain.reverse();
        let n = self.instance.robots();
        let cells = (0..n).map(|r| chain.iter().map(|&k| self.nodes[k as usize].config[r]).collect()).collect();
        Some((cells, self.nodes[goal as usize].g))
    }
}
