//! Motion planning: target TCP poses → collision-free, time-parameterised
//! joint trajectory.

pub mod trajectory;
