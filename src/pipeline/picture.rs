//! The grasp picture of a finished job: what
//! [`crate::perception::annotate::grasp::grasp_image`] draws for the job's
//! first grasp stage, with the hand's outline from the grasp config.

use super::{resolve_grasp, JobResult};
use crate::check::hir;
use crate::grasp::GraspConfig;
use crate::perception::annotate::grasp::GraspDrawing;
use crate::scene::model::Scene;

/// The drawing of the first step that ran the grasp stage, or None when no
/// step did (the object was already held, or the stage found no grasp).
/// Part marks resolve in `scene`, the scene the job started from.
pub fn first_grasp_drawing(
    program: &hir::Program,
    scene: &Scene,
    result: &JobResult,
    config: &GraspConfig,
) -> Option<GraspDrawing> {
    let (index, outcome) = result
        .steps
        .iter()
        .enumerate()
        .find_map(|(i, s)| s.grasp.as_ref().map(|g| (i, g)))?;
    let (object, part) = resolve_grasp(scene, &program.steps.get(index)?.grasp)?;
    let grasp = &outcome.grasp;
    let pre = outcome
        .targets
        .waypoints
        .first()
        .map_or(grasp.tcp, |w| w.tcp);
    let report = &outcome.report;
    let caption = vec![
        format!("step {}: grasp {object}.{part}", index + 1),
        format!(
            "score {:.2}, opening {:.1} cm, {}/{} in mask",
            grasp.score,
            grasp.width * 100.0,
            report.in_dilated_mask.unwrap_or(report.in_mask),
            report.candidates,
        ),
    ];
    Some(GraspDrawing {
        object,
        part,
        hand: config.hand.outline(&grasp.tcp, grasp.width),
        approach: (
            pre.translation.vector.into(),
            grasp.tcp.translation.vector.into(),
        ),
        contacts: grasp.contacts,
        caption,
    })
}
