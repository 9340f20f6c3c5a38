//! What the robot does over time, read from a planned trajectory.
//!
//! The arm follows the trajectory's 1 kHz samples exactly (it is
//! kinematic). The hand holds, at each instant, what the waypoint being
//! moved to says it holds (`Waypoint::holding`): the grasp waypoint closes
//! the gripper, so its object is held from the next segment on, and an
//! `open gripper` action (a waypoint with the gripper open) releases it at
//! the start of its dwell. Each segment also says which objects
//! the arm may touch, by the planner's own contact rules (plan/targets.rs):
//! the held object always; during a straight or in-place motion also the
//! object about to be grasped and the object last released.

use crate::plan::PlanOutput;
use crate::scene::model::GripperState;
use crate::solve::targets::{Motion, TargetSequence};

/// One segment of the trajectory.
#[derive(Clone, Debug, PartialEq)]
pub struct Phase {
    /// Seconds from the start.
    pub start: f64,
    pub end: f64,
    /// What the hand holds during the segment.
    pub holding: Option<String>,
    /// Objects the arm may touch during the segment.
    pub may_touch: Vec<String>,
}

/// The arm's 1 kHz joint positions and the hand's phases.
#[derive(Clone, Debug)]
pub struct Schedule {
    /// Seconds between samples.
    pub period: f64,
    /// Joint positions, radians, one row per sample.
    pub positions: Vec<Vec<f64>>,
    pub phases: Vec<Phase>,
}

impl Schedule {
    /// The schedule of a planned sequence.
    pub fn new(targets: &TargetSequence, plan: &PlanOutput) -> Schedule {
        let waypoints = &targets.waypoints;
        let mut phases: Vec<Phase> = Vec::new();
        let mut released: Option<String> = None;
        let mut previous_holding: Option<String> = None;
        for seg in &plan.segments {
            let Some(wp) = waypoints.get(seg.waypoint) else {
                continue;
            };
            // A waypoint that opens the gripper lets go of what it held:
            // the hand is empty from that segment on.
            let holding = wp
                .holding
                .clone()
                .filter(|_| wp.gripper == GripperState::Closed);
            if previous_holding.is_some() && holding != previous_holding {
                released = previous_holding.clone();
            }
            if seg.motion == Motion::Free {
                released = None;
            }
            let mut may_touch: Vec<String> = wp.holding.iter().cloned().collect();
            if seg.motion != Motion::Free {
                let next = waypoints
                    .get(seg.waypoint + 1)
                    .and_then(|n| n.holding.clone());
                may_touch.extend(next);
                may_touch.extend(released.clone());
            }
            may_touch.dedup();
            previous_holding = holding.clone();
            phases.push(Phase {
                start: seg.start_time,
                end: seg.end_time,
                holding,
                may_touch,
            });
        }
        Schedule {
            period: plan.trajectory.control_period,
            positions: plan
                .trajectory
                .samples
                .iter()
                .map(|s| s.positions.clone())
                .collect(),
            phases,
        }
    }

    /// The phase at time `t` (the last one after the end).
    pub fn phase_at(&self, t: f64) -> Option<&Phase> {
        self.phases
            .iter()
            .find(|p| t < p.end)
            .or(self.phases.last())
    }

    /// Seconds from the first sample to the last.
    pub fn duration(&self) -> f64 {
        self.positions.len().saturating_sub(1) as f64 * self.period
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn phase(start: f64, end: f64, holding: Option<&str>) -> Phase {
        Phase {
            start,
            end,
            holding: holding.map(str::to_string),
            may_touch: Vec::new(),
        }
    }

    #[test]
    fn the_phase_at_a_time_is_the_segment_under_way() {
        let s = Schedule {
            period: 0.001,
            positions: vec![vec![0.0; 7]; 3001],
            phases: vec![phase(0.0, 1.0, None), phase(1.0, 3.0, Some("cup"))],
        };
        assert_eq!(s.phase_at(0.5).unwrap().holding, None);
        assert_eq!(s.phase_at(1.5).unwrap().holding.as_deref(), Some("cup"));
        assert_eq!(s.phase_at(9.0).unwrap().holding.as_deref(), Some("cup"));
        assert!((s.duration() - 3.0).abs() < 1e-12);
    }
}
