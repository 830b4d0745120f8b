//! Single-robot search on the grid: A* (seed §3.1) and alternative paths under the reuse
//! penalty (seed §3.2).

pub mod alternatives;
pub mod astar;
