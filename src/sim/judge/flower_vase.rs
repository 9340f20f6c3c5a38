//! flower_vase: the flower stands in the vase.
//!
//! Success: released and at rest, the stem's cut end is inside the vase
//! (within its inner radius [`VASE_INNER`] of the mouth's axis, below the
//! mouth), the stem points down within [`MAX_LEAN`] of vertical (petals
//! up), and the vase itself still stands within [`MAX_LEAN`].

use super::util::{angle_deg, at_rest, inside_tube, part_last, point_of, record, released};
use super::Verdict;
use crate::scene::model::PartGeometry;
use crate::sim::outcome::SimOutcome;
use crate::synth::SynthBody;
use nalgebra::Vector3;

/// The vase's inner radius, metres (the generator's vase).
pub const VASE_INNER: f64 = 0.032;
/// The vase's depth, metres.
pub const VASE_DEPTH: f64 = 0.2;
/// Degrees from vertical the stem (and the vase) may lean.
pub const MAX_LEAN: f64 = 30.0;

pub fn judge(bodies: &[SynthBody], outcome: &SimOutcome) -> Result<Verdict, String> {
    released(outcome, "flower")?;
    let PartGeometry::Vector { tail, head } = part_last(bodies, outcome, "flower", "stem")? else {
        return Err("the flower's stem is not a vector".into());
    };
    let mouth = point_of(&part_last(bodies, outcome, "vase", "mouth")?);
    let vase = record(outcome, "vase")?;
    let vase_lean = angle_deg(&(vase.motion().rotation * Vector3::z()), &Vector3::z());
    if vase_lean > MAX_LEAN {
        return Ok(Verdict::fail(format!(
            "the vase fell over ({vase_lean:.0}° from upright)"
        )));
    }
    if let Err(why) = inside_tube(&head, &mouth, VASE_INNER, VASE_DEPTH) {
        return Ok(Verdict::fail(format!(
            "the stem's end is not in the vase: {why}"
        )));
    }
    let lean = angle_deg(&(head - tail), &-Vector3::z());
    if lean > MAX_LEAN {
        return Ok(Verdict::fail(format!(
            "the flower leans {lean:.0}° from vertical (at most {MAX_LEAN:.0}°)"
        )));
    }
    at_rest(record(outcome, "flower")?)?;
    Ok(Verdict::pass(format!(
        "the flower stands in the vase, {lean:.0}° from vertical, its stem {:.1} cm below the mouth",
        (mouth.z - head.z) * 100.0
    )))
}
