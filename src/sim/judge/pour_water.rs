//! pour_water: the kettle tilts to pour with its spout over the funnel.
//!
//! Success: at some instant of the trace the kettle is tilted at least
//! [`MIN_TILT`] from upright while its spout tip is above the funnel's
//! mouth and within [`MOUTH_RADIUS`] of the mouth's axis (water leaving the
//! spout then falls into the funnel).

use super::util::{angle_deg, horizontal, part_initial_point, record};
use super::Verdict;
use crate::sim::outcome::SimOutcome;
use crate::synth::SynthBody;
use nalgebra::Vector3;

/// Degrees the kettle must tilt from upright.
pub const MIN_TILT: f64 = 45.0;
/// The funnel's inner radius at the mouth, metres (the generator's funnel).
pub const MOUTH_RADIUS: f64 = 0.062;

pub fn judge(bodies: &[SynthBody], outcome: &SimOutcome) -> Result<Verdict, String> {
    let kettle = record(outcome, "kettle")?;
    let funnel = record(outcome, "funnel")?;
    let (ki, fi) = (
        outcome.index("kettle").ok_or("no kettle")?,
        outcome.index("funnel").ok_or("no funnel")?,
    );
    let spout0 = part_initial_point(bodies, "kettle", "spout")?;
    let mouth0 = part_initial_point(bodies, "funnel", "mouth")?;
    let mut most_tilt_over = None::<f64>;
    let mut most_tilt = 0.0f64;
    for f in &outcome.trace {
        let (Some(kp), Some(fp)) = (f.poses.get(ki), f.poses.get(fi)) else {
            continue;
        };
        let km = kp * kettle.initial.inverse();
        let tip = km * spout0;
        let mouth = fp * funnel.initial.inverse() * mouth0;
        let tilt = angle_deg(&(km.rotation * Vector3::z()), &Vector3::z());
        most_tilt = most_tilt.max(tilt);
        if tip.z >= mouth.z && horizontal(&tip, &mouth) <= MOUTH_RADIUS {
            most_tilt_over = Some(most_tilt_over.map_or(tilt, |m| m.max(tilt)));
        }
    }
    Ok(match most_tilt_over {
        Some(t) if t >= MIN_TILT => Verdict::pass(format!(
            "the kettle tilted {t:.0}° with its spout over the funnel (need {MIN_TILT:.0}°)"
        )),
        Some(t) => Verdict::fail(format!(
            "over the funnel the kettle tilted only {t:.0}° (need {MIN_TILT:.0}°)"
        )),
        None => Verdict::fail(format!(
            "the spout was never over the funnel's mouth (the kettle tilted up to {most_tilt:.0}°)"
        )),
    })
}
