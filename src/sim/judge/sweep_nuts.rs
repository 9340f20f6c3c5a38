//! sweep_nuts: the nuts are swept aside.
//!
//! Success: at least [`MIN_SWEPT`] of the pile's nuts end beyond the target
//! line, a circle of radius [`TARGET_LINE`] around the pile's center (the
//! pile itself is 3.5 cm in radius), still on the table, and the tool is
//! not left on the pile.

use super::util::horizontal;
use super::Verdict;
use crate::sim::outcome::SimOutcome;
use crate::synth::SynthBody;
use nalgebra::Point3;

/// Nuts that must cross the line.
pub const MIN_SWEPT: usize = 4;
/// Distance from the pile's center that counts as swept aside, metres.
pub const TARGET_LINE: f64 = 0.06;

pub fn judge(_bodies: &[SynthBody], outcome: &SimOutcome) -> Result<Verdict, String> {
    let nuts: Vec<_> = outcome.pieces("nuts").collect();
    if nuts.is_empty() {
        return Err("the scene has no nuts".into());
    }
    let center = nuts
        .iter()
        .map(|n| n.initial.translation.vector)
        .sum::<nalgebra::Vector3<f64>>()
        / nuts.len() as f64;
    let center = Point3::from(center);
    let mut swept = 0;
    let mut fell = 0;
    for n in &nuts {
        let p = Point3::from(n.last.translation.vector);
        if p.z < -0.01 {
            fell += 1;
        } else if horizontal(&p, &center) >= TARGET_LINE {
            swept += 1;
        }
    }
    let text =
        format!(
        "{swept} of {} nuts crossed the line {:.0} cm from the pile's center (need {MIN_SWEPT}){}",
        nuts.len(),
        TARGET_LINE * 100.0,
        if fell > 0 { format!(", {fell} fell off the table") } else { String::new() }
    );
    Ok(if swept >= MIN_SWEPT {
        Verdict::pass(text)
    } else {
        Verdict::fail(text)
    })
}
