//! The paper's long-horizon demos, each several grasp steps.
//!
//! - pour_over_coffee: the dripper (the funnel) is set on the cup, then
//!   the kettle pours into it. Success: the funnel rests on the cup (its
//!   stem's foot inside the cup, upright within [`MAX_LEAN`]) and the
//!   pour predicate of pour_water holds on the moved funnel.
//! - romantic_table: the flower into the vase, then the spoon into the cup.
//!   Success: both single-task predicates hold at the end.

use super::util::{angle_deg, at_rest, inside_tube, part_last, point_of, record, released};
use super::{flower_vase, pour_water, spoon_cup, Verdict};
use crate::sim::outcome::SimOutcome;
use crate::synth::SynthBody;
use nalgebra::{Point3, Vector3};

/// Degrees from upright the funnel may lean on the cup.
pub const MAX_LEAN: f64 = 20.0;

pub fn pour_over_coffee(bodies: &[SynthBody], outcome: &SimOutcome) -> Result<Verdict, String> {
    released(outcome, "funnel")?;
    let funnel = record(outcome, "funnel")?;
    let rim = point_of(&part_last(bodies, outcome, "cup", "rim")?);
    // The funnel's origin is the foot of its stem.
    let foot = funnel.last * Point3::origin();
    let lean = angle_deg(&(funnel.motion().rotation * Vector3::z()), &Vector3::z());
    if lean > MAX_LEAN {
        return Ok(Verdict::fail(format!(
            "the funnel lies {lean:.0}° from upright"
        )));
    }
    if let Err(why) = inside_tube(&foot, &rim, spoon_cup::CUP_INNER, spoon_cup::CUP_DEPTH) {
        return Ok(Verdict::fail(format!(
            "the funnel is not on the cup: its stem is {why}"
        )));
    }
    at_rest(funnel)?;
    let pour = pour_water::judge(bodies, outcome)?;
    if !pour.success {
        return Ok(pour);
    }
    Ok(Verdict::pass(format!(
        "the funnel sits on the cup; {}",
        pour.reason
    )))
}

pub fn romantic_table(bodies: &[SynthBody], outcome: &SimOutcome) -> Result<Verdict, String> {
    let flower = flower_vase::judge(bodies, outcome)?;
    if !flower.success {
        return Ok(flower);
    }
    let spoon = spoon_cup::judge(bodies, outcome)?;
    if !spoon.success {
        return Ok(spoon);
    }
    Ok(Verdict::pass(format!(
        "{}; {}",
        flower.reason, spoon.reason
    )))
}
