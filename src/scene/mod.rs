//! Scenes: the shared in-memory model, cameras, sensor observations, and
//! scene I/O.

pub mod camera;
pub mod file;
pub mod model;
pub mod observation;
