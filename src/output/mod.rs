//! Results output: what a finished job hands to the world, above the planner.
//!
//! - [`results_mcap`]: the results MCAP for Foxglove (cloud, parts, solved
//!   poses, the robot moving, the trajectory).
//! - [`trajectory_files`]: the trajectory as JSON and as libfranka CSV
//!   (docs/trajectory-format.md).
//! - [`ros2`]: the trajectory as ROS 2 `JointTrajectory` messages, in any
//!   MCAP or in a file of its own.
//!
//! It reads `plan::trajectory` and the scene model and uses the scene's
//! MCAP writer and codecs; nothing below it imports it.

pub mod results_mcap;
pub mod ros2;
pub mod trajectory_files;
