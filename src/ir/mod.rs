//! The loss-graph IR: what a checked program means numerically.
//!
//! [`lower`] turns one pose block of a [`crate::check::hir::Program`] and a
//! [`crate::scene::model::Scene`] into a [`LossGraph`]: an arena of typed
//! nodes ([`graph`]), operands before users, whose moving leaves are rigid
//! with the unknown gripper pose, plus the residual rows of every
//! constraint. Constant subexpressions are folded and equal subexpressions
//! shared while building. [`Graph::eval`] evaluates it over `f64` or over
//! 6-wide forward-mode [`num::Dual`]s for exact Jacobians with respect to the
//! pose twist. [`dump`] prints it as stable text (`copac ir`).

pub mod dump;
pub mod graph;
pub mod lower;
pub mod num;

pub use dump::dump;
pub use graph::{Graph, LeafPose, Node, NodeId, Value};
pub use lower::{lower, LossGraph, LoweredConstraint, Quantity, Row, RowKind, StartState};
