//! Success predicates: did the simulated outcome do the task?
//!
//! One file per task, each with its thresholds as documented constants,
//! written before anything was tuned. Every task first passes the common
//! checks ([`common`]): the gripper closed on what it meant to hold, no
//! drawer slipped out of the hand, and no arm link went into anything it
//! may not touch (the planner's contact rules). Joint limits are checked on
//! the trajectory itself by the caller. A verdict is plain data: success,
//! and the reason with the measured numbers and their units.

mod eraser_drawer;
mod find_scissors;
mod flower_vase;
mod glasses_shelf;
mod hammer_nail;
mod long_horizon;
mod open_drawer;
mod pour_water;
mod press_button;
mod spoon_cup;
mod sweep_nuts;
mod util;

use super::outcome::SimOutcome;
use crate::synth::SynthBody;
use serde::Serialize;

/// What a predicate found.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Verdict {
    pub success: bool,
    /// What was measured, with units; on failure, why it failed.
    pub reason: String,
}

impl Verdict {
    pub fn pass(reason: impl Into<String>) -> Verdict {
        Verdict {
            success: true,
            reason: reason.into(),
        }
    }

    pub fn fail(reason: impl Into<String>) -> Verdict {
        Verdict {
            success: false,
            reason: reason.into(),
        }
    }
}

/// The paper's long-horizon demos, judged here beside the ten tasks of
/// [`crate::synth::TASKS`].
pub const LONG_HORIZON: &[&str] = &["pour_over_coffee", "romantic_table"];

/// Whether a task has a predicate.
pub fn judged(task: &str) -> bool {
    crate::synth::TASKS.contains(&task) || LONG_HORIZON.contains(&task)
}

/// The task's predicate on a simulated outcome, after the common checks.
pub fn judge(task: &str, bodies: &[SynthBody], outcome: &SimOutcome) -> Verdict {
    if let Some(failed) = common(outcome) {
        return failed;
    }
    task_predicate(task, bodies, outcome)
}

/// The task's own predicate alone.
pub fn task_predicate(task: &str, bodies: &[SynthBody], outcome: &SimOutcome) -> Verdict {
    let result = match task {
        "hammer_nail" => hammer_nail::judge(bodies, outcome),
        "find_scissors" => find_scissors::judge(bodies, outcome),
        "press_button" => press_button::judge(bodies, outcome),
        "open_drawer" => open_drawer::judge(bodies, outcome),
        "pour_water" => pour_water::judge(bodies, outcome),
        "eraser_drawer" => eraser_drawer::judge(bodies, outcome),
        "flower_vase" => flower_vase::judge(bodies, outcome),
        "glasses_shelf" => glasses_shelf::judge(bodies, outcome),
        "spoon_cup" => spoon_cup::judge(bodies, outcome),
        "sweep_nuts" => sweep_nuts::judge(bodies, outcome),
        "pour_over_coffee" => long_horizon::pour_over_coffee(bodies, outcome),
        "romantic_table" => long_horizon::romantic_table(bodies, outcome),
        other => Err(format!("no success predicate for task `{other}`")),
    };
    result.unwrap_or_else(Verdict::fail)
}

/// The checks every task shares; `Some` is a failure.
pub fn common(outcome: &SimOutcome) -> Option<Verdict> {
    if let Some(c) = outcome.arm_collisions.first() {
        return Some(Verdict::fail(format!(
            "the arm hit the scene: {} in {} by {:.1} mm at {:.2} s",
            c.link,
            c.other,
            c.depth * 1e3,
            c.time
        )));
    }
    if let Some(g) = outcome.grasps.iter().find(|g| !g.attached) {
        return Some(Verdict::fail(format!(
            "the gripper closed {:.1} mm from `{}` at {:.2} s and missed it",
            g.gap * 1e3,
            g.object,
            g.time
        )));
    }
    if let Some(s) = outcome.slips.first() {
        return Some(Verdict::fail(format!(
            "`{}` slipped out of the hand at {:.2} s ({:.1} mm off its rail)",
            s.object,
            s.time,
            s.off_axis * 1e3
        )));
    }
    None
}

#[cfg(test)]
mod tests;
