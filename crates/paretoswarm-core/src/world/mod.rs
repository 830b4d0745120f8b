//! The world robots move in: the 3D occupancy grid, its connected components, and the map
//! between grid cells and metres.

pub mod components;
pub mod grid;
pub mod transform;
