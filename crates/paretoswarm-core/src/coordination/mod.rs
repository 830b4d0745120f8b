//! The seed's method: robots keep to fixed paths and vary their speed; their timing is
//! searched in the coordination space (seed §3.3–3.5). Pairwise projections and their lower
//! convexification, exact two-robot tables and queue bounds, the solvers, and branch and
//! bound over the combinations of candidate paths.

pub mod bottleneck;
pub mod changeover;
pub mod combination_bounds;
pub mod combinations;
pub mod convexify;
pub mod pair_distance;
pub mod pair_figure;
pub mod projection;
pub mod schedule;
pub mod solvers;
