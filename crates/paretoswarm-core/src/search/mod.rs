//! Single-robot search on the grid: A* (seed §3.1) and alternative paths under the reuse
//! penalty (seed §3.2), lazy distance-to-goal tables for the MAPF planner.

pub mod alternatives;
pub mod astar;
pub mod dist_table;
