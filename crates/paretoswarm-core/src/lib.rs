//! paretoswarm-core: the pure computational core of paretoswarm.
//!
//! No I/O, no Python, no global state: every function takes plain data and returns
//! a [`Result`]. See the seed thesis "Pareto Optimal Pathfinding" (Roger, 2020) for the
//! method; each module links the section it implements.
//!
//! The data flow: a [`Grid`] and robots' starts and goals → candidate paths
//! ([`astar`], [`alternatives`]) → pairwise coordination spaces ([`projection`],
//! [`convexify`], [`pair_distance`], [`bottleneck`], [`envelope`]) → solvers ([`solver`])
//! → the best combination of candidates ([`combination_bounds`], [`combinations`]) →
//! per-robot schedules and costs ([`schedule`]).

pub mod alternatives;
pub mod astar;
pub mod bottleneck;
pub mod combination_bounds;
pub mod combinations;
pub mod components;
pub mod convexify;
pub mod envelope;
pub mod error;
pub mod grid;
pub mod pair_distance;
pub mod pair_figure;
pub mod projection;
pub mod schedule;
pub mod solver;
#[cfg(test)]
mod testutil;
pub mod transform;

pub use alternatives::{alternative_paths, candidate_paths, PathOptions};
pub use astar::{shortest_path, Heuristic, Path, SearchBuffer};
pub use components::{connected_components, Components};
pub use error::{Error, Result};
pub use grid::{Cell, CellIndex, Grid};
pub use transform::WorldTransform;
