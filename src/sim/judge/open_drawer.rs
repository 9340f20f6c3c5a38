//! open_drawer: the drawer ends open by at least 8 cm.
//!
//! Success: the tray's travel along its rail at the end is at least
//! [`MIN_OPENING`].

use super::util::record;
use super::Verdict;
use crate::sim::outcome::SimOutcome;
use crate::synth::SynthBody;

/// Metres the tray must end out of the cabinet.
pub const MIN_OPENING: f64 = 0.08;

pub fn judge(_bodies: &[SynthBody], outcome: &SimOutcome) -> Result<Verdict, String> {
    let drawer = record(outcome, "drawer")?;
    let open = drawer.link_travel_last;
    let text = format!(
        "the drawer ends {:.1} cm open (need {:.1} cm)",
        open * 100.0,
        MIN_OPENING * 100.0
    );
    Ok(if open >= MIN_OPENING {
        Verdict::pass(text)
    } else {
        Verdict::fail(text)
    })
}
