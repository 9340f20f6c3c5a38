//! find_scissors: the scissors are lifted and presented.
//!
//! Success: at the end the scissors are still in the hand and their body
//! has risen at least [`MIN_LIFT`] above where they lay (clear of the
//! table and of the book beside or over them).

use super::util::record;
use super::Verdict;
use crate::sim::outcome::SimOutcome;
use crate::synth::SynthBody;

/// Metres the scissors must end above their start.
pub const MIN_LIFT: f64 = 0.10;

pub fn judge(_bodies: &[SynthBody], outcome: &SimOutcome) -> Result<Verdict, String> {
    let s = record(outcome, "scissors")?;
    if outcome.held_at_end.as_deref() != Some("scissors") {
        return Ok(Verdict::fail("the scissors are not in the hand at the end"));
    }
    let lift = s.last.translation.vector.z - s.initial.translation.vector.z;
    let text = format!(
        "the scissors end {:.1} cm above where they lay (need {:.1} cm)",
        lift * 100.0,
        MIN_LIFT * 100.0
    );
    Ok(if lift >= MIN_LIFT {
        Verdict::pass(text)
    } else {
        Verdict::fail(text)
    })
}
