//! The scene model: the bottom floor every phase above shares.
//!
//! - [`model`]: objects, parts, the robot's state, as perception or a hand
//!   written file gives them.
//! - [`file`]: the hand-written YAML scene format.
//! - [`support`]: which objects rest on which (by bounds).
//! - [`error`]: scene input errors as data.
//!
//! What the sensors record is [`crate::sensor`], turning it into a scene is
//! [`crate::perception`]; both sit above this floor.

pub mod error;
pub mod file;
pub mod model;
pub mod support;

pub use error::SceneError;
