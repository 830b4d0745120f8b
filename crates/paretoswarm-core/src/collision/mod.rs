//! When two robots collide: the one collision model every planner, the coordination
//! spaces and the pictures ask.

pub mod envelope;
pub mod model;

pub use model::CollisionModel;
