//! glasses_shelf: the glasses end at rest on the shelf.
//!
//! Success: released and at rest, the lenses' center lies over the shelf
//! top (within [`HALF_TOP`] of its center in the shelf's frame: the
//! generator's shelf is 22 × 22 cm) and between the top and
//! [`MAX_HEIGHT`] above it.

use super::util::{at_rest, part_last, point_of, record, released};
use super::Verdict;
use crate::sim::outcome::SimOutcome;
use crate::synth::SynthBody;

/// Half the shelf top's side, metres.
pub const HALF_TOP: f64 = 0.11;
/// Lenses above the shelf top at most, metres (resting on the temples: 3 cm).
pub const MAX_HEIGHT: f64 = 0.06;

pub fn judge(bodies: &[SynthBody], outcome: &SimOutcome) -> Result<Verdict, String> {
    released(outcome, "glasses")?;
    let lenses = point_of(&part_last(bodies, outcome, "glasses", "lenses")?);
    let top = point_of(&part_last(bodies, outcome, "shelf", "top")?);
    let shelf = record(outcome, "shelf")?;
    let local = shelf.last.rotation.inverse() * (lenses - top);
    if local.x.abs() > HALF_TOP || local.y.abs() > HALF_TOP {
        return Ok(Verdict::fail(format!(
            "the glasses are not over the shelf ({:.1} cm, {:.1} cm from its center; the top is ±{:.1} cm)",
            local.x * 100.0,
            local.y * 100.0,
            HALF_TOP * 100.0
        )));
    }
    if local.z < -0.005 || local.z > MAX_HEIGHT {
        return Ok(Verdict::fail(format!(
            "the lenses are {:.1} cm above the shelf top (0 to {:.1} cm)",
            local.z * 100.0,
            MAX_HEIGHT * 100.0
        )));
    }
    at_rest(record(outcome, "glasses")?)?;
    Ok(Verdict::pass(format!(
        "the glasses rest on the shelf, lenses {:.1} cm above its top",
        local.z * 100.0
    )))
}
