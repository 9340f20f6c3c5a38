//! Physics simulation of planned motion (rapier3d-f64), and the success
//! predicates of the paper's tasks.
//!
//! [`build`] turns a synthetic scene's objects ([`crate::synth`])
//! into rapier bodies; [`schedule`] reads what the robot does over time
//! from a planned trajectory; [`run::simulate`] steps the physics along the
//! trajectory's 1 kHz samples with the arm kinematic and the held object
//! attached, and records an [`outcome::SimOutcome`]; [`judge`] decides from
//! it whether the task was done. It sits above `plan`, `robot` and `scene`
//! and below the bench and the CLI. Deterministic: rapier runs
//! single-threaded and nothing here draws random numbers.

pub mod bridge;
pub mod build;
pub mod judge;
pub mod outcome;
pub mod run;
pub mod schedule;

pub use judge::{judge, Verdict};
pub use outcome::SimOutcome;
pub use run::{simulate, SimOptions};
pub use schedule::Schedule;
