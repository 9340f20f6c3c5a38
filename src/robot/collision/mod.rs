//! Collision checking: a world of obstacles built from a scene, a fast
//! sphere-model checker for planning, and an exact parry checker for
//! validation and reports.
//!
//! - [`World`]: obstacles (boxes, cylinders, spheres, point clouds, the
//!   table half-space), an attached object, a safety margin.
//! - [`Checker`]: the planner's check. Conservative spheres (containing the
//!   link shapes, bulging ≤ 3 mm for capsules), bounds first, no allocation;
//!   optionally handing what the spheres reject to the exact shapes.
//!   [`Checker::first_blocked`] checks up to [`LANES`] configurations at
//!   once in f32 lanes (the planner's edges), AVX2 where the CPU has it.
//! - [`ExactChecker`]: parry distance queries on the exact shapes, listing
//!   every contact by name.
//!
//! Self-collision skips the robot's allowed pairs (SRDF) and links rigidly
//! joined to each other.

mod batch;
pub mod bridge;
mod checker;
mod exact;
mod lane_fk;
mod lanes;
mod mesh_solid;
mod points;
mod reach;
mod robot_spheres;
mod solid;
mod surface;
mod sweep;
mod tally;
mod world;

pub use checker::Checker;
pub use exact::{Contact, ExactChecker};
pub use lanes::LANES;
pub use points::PointGrid;
pub use robot_spheres::{LinkSpheres, RobotSpheres};
pub use surface::surface_points;
pub use sweep::SweepContact;
pub use world::{Attached, Obstacle, World};
