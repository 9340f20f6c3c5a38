//! copac: a compiler and solver from a small typed constraint language
//! (the CoPa method, with a program in place of free text) to robot motion.
//!
//! Data flows through the phases in this order; each has its own module:
//! [`syntax`] (pest grammar → tree + diagnostics) → [`check`] (names, types,
//! units, rigidity → [`check::hir`]) → [`ir`] (loss graph) → [`solve`]
//! (trust-region SE(3) solve → [`solve::targets`]) → [`plan`] (IK, collision-free
//! time-parameterised trajectory). Beside them: [`scene`] (scene model, file
//! and sensor I/O, perception), [`robot`] (URDF, kinematics, collision) and
//! [`grasp`] (task-oriented grasp selection); [`output`] writes results
//! (results MCAP, trajectory JSON/CSV, ROS 2 messages) above [`plan`]. [`diag`] holds diagnostics as data;
//! [`cli`] is the only place that prints.

pub mod bench;
pub mod check;
pub mod cli;
pub mod diag;
pub mod grasp;
pub mod ir;
pub mod output;
pub mod perception;
pub mod pipeline;
pub mod plan;
pub mod robot;
pub mod scene;
pub mod sensor;
pub mod sim;
pub mod solve;
pub mod syntax;
pub mod synth;
pub mod vlm;
