//! paretoswarm-core: the pure computational core of paretoswarm.
//!
//! No I/O, no Python, no global state: every function takes plain data and returns a
//! [`Result`]. See the seed thesis "Pareto Optimal Pathfinding" (Roger, 2020) for the
//! method; each module links the section it implements.
//!
//! The data flow: an [`Instance`] (a [`Grid`], robots' starts and goals, a
//! [`CollisionModel`]) goes into a planner, a [`Solution`] (a cell per robot per step, with
//! costs) comes out.
//! - [`world`]: the grid, its components, cells to metres.
//! - [`search`]: single-robot A* and candidate paths under the reuse penalty (seed §3.1–3.2).
//! - [`collision`]: the collision model every planner asks.
//! - [`coordination`]: the seed's method — fixed candidate paths, timing searched in the
//!   coordination space (projections, convexification, pair tables, solvers, branch and bound
//!   over combinations; seed §3.3–3.5).
//! - [`mapf`]: the MAPF planner (LaCAM* with PIBT) on the full grid graph.
//! - [`pareto`]: Pareto fronts of arrival vectors on fixed paths and over combinations.
//! - [`planner`]: the list of planner names.
//! - [`flight`]: smooth certified trajectories from a plan (corridors, timing, smoothing,
//!   certificates; docs/flight.md).
//! - [`stop`]: the one budget type (a deadline and a cancel flag) every long loop polls.

pub mod collision;
pub mod coordination;
pub mod error;
pub mod flight;
pub mod instance;
pub mod mapf;
pub mod pareto;
pub mod planner;
pub mod search;
pub mod solution;
pub mod stop;
#[cfg(test)]
mod testutil;
pub mod world;

pub use collision::CollisionModel;
pub use error::{Error, Result};
pub use instance::Instance;
pub use search::alternatives::{alternative_paths, candidate_paths, PathOptions};
pub use search::astar::{shortest_path, Heuristic, Path, SearchBuffer};
pub use solution::{Costs, LowerBounds, Solution};
pub use stop::{Poll, Stop, StopReason};
pub use world::components::{connected_components, Components};
pub use world::grid::{Cell, CellIndex, Grid};
pub use world::transform::WorldTransform;
