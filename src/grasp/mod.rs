//! Task-oriented grasping: grasp candidates, the paper's part-mask filter
//! with reachability and collision on top, and the grasp stage the pose
//! solver builds on.
//!
//! Candidates come from GraspNet/AnyGrasp output ([`import`], [`npy`]), from
//! copac's antipodal sampler over the fused cloud ([`cloud`], [`sampler`],
//! [`hand`]), or, with no sensor data, from the part model ([`fallback`]).
//! [`filter`] keeps those on the grasping part ([`mask`]), reachable
//! ([`reach`]) and collision-free, and takes the best score. [`stage`] turns
//! the winner into pre-grasp, grasp and lift waypoints and the post-lift
//! scene with the object held. Conventions: [`candidate`].

pub mod candidate;
pub mod cloud;
pub mod config;
pub mod fallback;
pub mod filter;
pub mod hand;
pub mod import;
pub mod mask;
/// The `.npy` reader lives with the other file formats in `scene`.
pub use crate::sensor::npy;
pub mod reach;
pub mod sampler;
pub mod stage;
pub mod summary;

pub use candidate::{GraspCandidate, GraspSource};
pub use config::GraspConfig;
pub use filter::{DropReason, FilterReport};
pub use reach::{Reachability, RobotReach, WorkspaceReach};
pub use stage::{grasp_stage, GraspOutcome};

use filter::DropReason as Reason;

/// Why no grasp could be staged.
#[derive(Debug, thiserror::Error)]
pub enum GraspError {
    #[error("the scene already holds `{object}`: the grasp stage runs before anything is held")]
    AlreadyHolding { object: String },
    #[error("no object `{object}` in the scene (objects: {})", known.join(", "))]
    UnknownObject { object: String, known: Vec<String> },
    #[error("`{object}` has no part `{part}` (parts: {})", known.join(", "))]
    UnknownPart {
        object: String,
        part: String,
        known: Vec<String>,
    },
    #[error("the observation has no label mask for `{object}.{part}`")]
    NoLabel { object: String, part: String },
    #[error("no grasp candidates for `{object}.{part}`: {why}")]
    NoCandidates {
        object: String,
        part: String,
        why: String,
    },
    #[error("all {} candidates for `{object}.{part}` lie outside the part's mask (in mask: {}, after dilation: {})", report.candidates, report.in_mask, report.in_dilated_mask.map_or("not dilated".to_string(), |n| n.to_string()))]
    OutsideMask {
        object: String,
        part: String,
        report: Box<FilterReport>,
    },
    #[error("none of the {} candidates on `{object}.{part}` is reachable ({} of {} candidates on the part; e.g. {example})", report.after_mask(), report.after_mask(), report.candidates)]
    Unreachable {
        object: String,
        part: String,
        example: String,
        report: Box<FilterReport>,
    },
    #[error("all {} reachable candidates on `{object}.{part}` collide ({} candidates, {} on the part; e.g. {example})", report.reachable, report.candidates, report.after_mask())]
    Colliding {
        object: String,
        part: String,
        example: String,
        report: Box<FilterReport>,
    },
}

impl GraspError {
    /// The error for a report whose filter chose nothing: the first step
    /// that emptied the set.
    pub fn from_report(object: &str, part: &str, report: FilterReport) -> GraspError {
        let (object, part) = (object.to_string(), part.to_string());
        let example = |pick: &dyn Fn(&Reason) -> bool| {
            report.first_drop(pick).map_or(String::new(), |d| {
                format!("candidate {}: {}", d.index, d.reason)
            })
        };
        if report.after_mask() == 0 {
            GraspError::OutsideMask {
                object,
                part,
                report: Box::new(report),
            }
        } else if report.reachable == 0 {
            let example = example(&|r| matches!(r, Reason::Unreachable { .. }));
            GraspError::Unreachable {
                object,
                part,
                example,
                report: Box::new(report),
            }
        } else {
            let example = example(&|r| {
                matches!(
                    r,
                    Reason::HitsCloud { .. }
                        | Reason::HitsObject { .. }
                        | Reason::HitsTable { .. }
                        | Reason::TooWide { .. }
                )
            });
            GraspError::Colliding {
                object,
                part,
                example,
                report: Box::new(report),
            }
        }
    }

    /// The filter report, when the failure came from the filter.
    pub fn report(&self) -> Option<&FilterReport> {
        match self {
            GraspError::OutsideMask { report, .. }
            | GraspError::Unreachable { report, .. }
            | GraspError::Colliding { report, .. } => Some(report),
            _ => None,
        }
    }
}
