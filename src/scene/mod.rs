//! Scenes: the shared in-memory model, cameras, and scene I/O.

pub mod camera;
pub mod model;
