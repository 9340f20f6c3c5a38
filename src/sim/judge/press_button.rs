//! press_button: the button goes down at least half its stroke.
//!
//! Success: the cap's largest downward travel on its spring-loaded joint
//! reaches [`MIN_TRAVEL_FRACTION`] of the stroke
//! ([`crate::sim::build::BUTTON_STROKE`]).

use super::util::record;
use super::Verdict;
use crate::sim::build::BUTTON_STROKE;
use crate::sim::outcome::SimOutcome;
use crate::synth::SynthBody;

/// Fraction of the stroke the cap must travel.
pub const MIN_TRAVEL_FRACTION: f64 = 0.5;

pub fn judge(_bodies: &[SynthBody], outcome: &SimOutcome) -> Result<Verdict, String> {
    let button = record(outcome, "button")?;
    let travel = button.link_travel_max;
    let need = MIN_TRAVEL_FRACTION * BUTTON_STROKE;
    let text = format!(
        "the button went down {:.1} mm of its {:.1} mm stroke (need {:.1} mm)",
        travel * 1e3,
        BUTTON_STROKE * 1e3,
        need * 1e3
    );
    Ok(if travel >= need {
        Verdict::pass(text)
    } else {
        Verdict::fail(text)
    })
}
