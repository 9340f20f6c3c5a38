//! hammer_nail: the hammer's face strikes the nail head.
//!
//! Success: the hammer's first contact with the nail happens while the
//! hammer moves down at [`MIN_DOWN_SPEED`] or faster, with the striking
//! face's normal within [`MAX_FACE_ANGLE`] of straight down (the nail's
//! axis, reversed) and the face center within [`MAX_FACE_OFFSET`] of the
//! nail head's center (the face, not the handle or the head's side, hits).

use super::util::{angle_deg, part_last, record};
use super::Verdict;
use crate::scene::model::PartGeometry;
use crate::sim::outcome::{part_moved, ObjectRecord, SimOutcome};
use crate::synth::SynthBody;
use nalgebra::Vector3;

/// Degrees between the face normal and the nail axis (reversed).
pub const MAX_FACE_ANGLE: f64 = 15.0;
/// Downward speed at the first contact, m/s.
pub const MIN_DOWN_SPEED: f64 = 0.005;
/// Face center to nail head center at the contact, metres (face radius
/// 1.8 cm plus nail head radius 1.5 cm).
pub const MAX_FACE_OFFSET: f64 = 0.033;

pub fn judge(bodies: &[SynthBody], outcome: &SimOutcome) -> Result<Verdict, String> {
    let hammer = record(outcome, "hammer")?;
    let touch = outcome
        .touches
        .iter()
        .find(|t| t.held == "hammer" && t.other == "nail")
        .ok_or("the hammer never touched the nail")?;
    if touch.velocity.z > -MIN_DOWN_SPEED {
        return Ok(Verdict::fail(format!(
            "the hammer touched the nail moving at {:.1} cm/s vertically, not down",
            touch.velocity.z * 100.0
        )));
    }
    // The face where the hammer was at the contact.
    let at_contact = ObjectRecord {
        last: touch.held_pose,
        ..hammer.clone()
    };
    let Some(PartGeometry::Surface { center, normal }) =
        part_moved(bodies, "hammer", "face", &at_contact)
    else {
        return Err("the hammer has no surface `face`".into());
    };
    let Some(head) = part_last(bodies, outcome, "nail", "head")
        .ok()
        .map(|g| super::util::point_of(&g))
    else {
        return Err("the nail has no part `head`".into());
    };
    let angle = angle_deg(&normal, &-Vector3::z());
    if angle > MAX_FACE_ANGLE {
        return Ok(Verdict::fail(format!(
            "the face met the nail {angle:.1}° off the nail's axis (at most {MAX_FACE_ANGLE}°)"
        )));
    }
    let offset = (center - head).norm();
    if offset > MAX_FACE_OFFSET {
        return Ok(Verdict::fail(format!(
            "the hammer met the nail {:.1} cm from the face center (at most {:.1} cm)",
            offset * 100.0,
            MAX_FACE_OFFSET * 100.0
        )));
    }
    Ok(Verdict::pass(format!(
        "face struck the nail head at {:.1} cm/s down, {angle:.1}° off axis, {:.1} cm off center",
        -touch.velocity.z * 100.0,
        offset * 100.0
    )))
}
