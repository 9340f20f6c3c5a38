//! eraser_drawer: the eraser ends at rest inside the open drawer.
//!
//! Success: released and at rest, the eraser's center lies over the tray's
//! floor (within [`HALF_DEPTH`] × [`HALF_WIDTH`] of the floor's center, in
//! the drawer's frame: the generator's tray is 14 × 28 cm) and no higher
//! than [`MAX_HEIGHT`] above the floor.

use super::util::{at_rest, part_last, point_of, record, released};
use super::Verdict;
use crate::sim::outcome::SimOutcome;
use crate::synth::SynthBody;
use nalgebra::Point3;

/// Half the tray's inside depth (along the drawer's x), metres.
pub const HALF_DEPTH: f64 = 0.07;
/// Half the tray's inside width (along the drawer's y), metres.
pub const HALF_WIDTH: f64 = 0.135;
/// Eraser center above the floor at most (lying: 0.9 cm), metres.
pub const MAX_HEIGHT: f64 = 0.04;

pub fn judge(bodies: &[SynthBody], outcome: &SimOutcome) -> Result<Verdict, String> {
    let eraser = record(outcome, "eraser")?;
    let drawer = record(outcome, "drawer")?;
    released(outcome, "eraser")?;
    let floor = point_of(&part_last(bodies, outcome, "drawer", "interior")?);
    // The eraser's center: 0.7 cm above its own origin on the table.
    let center = eraser.last * Point3::new(0.0, 0.0, 0.007);
    let frame = drawer.link_last.unwrap_or(drawer.last).rotation;
    let local = frame.inverse() * (center - floor);
    if local.x.abs() > HALF_DEPTH || local.y.abs() > HALF_WIDTH {
        return Ok(Verdict::fail(format!(
            "the eraser is not over the tray floor ({:.1} cm, {:.1} cm from its center; inside is ±{:.1} × ±{:.1} cm)",
            local.x * 100.0,
            local.y * 100.0,
            HALF_DEPTH * 100.0,
            HALF_WIDTH * 100.0
        )));
    }
    if local.z > MAX_HEIGHT || local.z < -0.01 {
        return Ok(Verdict::fail(format!(
            "the eraser is {:.1} cm above the tray floor (at most {:.1} cm)",
            local.z * 100.0,
            MAX_HEIGHT * 100.0
        )));
    }
    at_rest(eraser)?;
    Ok(Verdict::pass(format!(
        "the eraser rests in the drawer, {:.1} cm above its floor",
        local.z * 100.0
    )))
}
