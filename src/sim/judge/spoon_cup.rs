//! spoon_cup: the spoon ends at rest in the cup, bowl down.
//!
//! Success: released and at rest, the bowl's center is inside the cup
//! (within its inner radius [`CUP_INNER`] of the rim's axis, below the
//! rim), the bowl is at least [`MIN_DROP`] lower than the handle's other
//! end (bowl down), and the cup still stands within [`MAX_CUP_LEAN`].

use super::util::{angle_deg, at_rest, inside_tube, part_last, point_of, record, released};
use super::Verdict;
use crate::scene::model::PartGeometry;
use crate::sim::outcome::SimOutcome;
use crate::synth::SynthBody;
use nalgebra::Vector3;

/// The cup's inner radius, metres (the generator's cup).
pub const CUP_INNER: f64 = 0.034;
/// The cup's depth, metres.
pub const CUP_DEPTH: f64 = 0.1;
/// The bowl below the handle's tail by at least, metres.
pub const MIN_DROP: f64 = 0.05;
/// Degrees from upright the cup may lean.
pub const MAX_CUP_LEAN: f64 = 20.0;

pub fn judge(bodies: &[SynthBody], outcome: &SimOutcome) -> Result<Verdict, String> {
    released(outcome, "spoon")?;
    let bowl = point_of(&part_last(bodies, outcome, "spoon", "bowl")?);
    let PartGeometry::Vector { tail, .. } = part_last(bodies, outcome, "spoon", "handle")? else {
        return Err("the spoon's handle is not a vector".into());
    };
    let rim = point_of(&part_last(bodies, outcome, "cup", "rim")?);
    let cup = record(outcome, "cup")?;
    let cup_lean = angle_deg(&(cup.motion().rotation * Vector3::z()), &Vector3::z());
    if cup_lean > MAX_CUP_LEAN {
        return Ok(Verdict::fail(format!(
            "the cup tipped over ({cup_lean:.0}° from upright)"
        )));
    }
    if let Err(why) = inside_tube(&bowl, &rim, CUP_INNER, CUP_DEPTH) {
        return Ok(Verdict::fail(format!("the bowl is not in the cup: {why}")));
    }
    let drop = tail.z - bowl.z;
    if drop < MIN_DROP {
        return Ok(Verdict::fail(format!(
            "the bowl is only {:.1} cm below the handle's end (need {:.1} cm: bowl down)",
            drop * 100.0,
            MIN_DROP * 100.0
        )));
    }
    at_rest(record(outcome, "spoon")?)?;
    Ok(Verdict::pass(format!(
        "the spoon rests in the cup, bowl {:.1} cm below the rim",
        (rim.z - bowl.z) * 100.0
    )))
}
