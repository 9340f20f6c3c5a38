//! The pose solver: loss graph + scene → target TCP poses, with a report.

pub mod targets;
