//! A dry run of [`super::plan_targets`]: every goal and straight line of a
//! waypoint sequence judged exactly as the planner judges them, without
//! the free-motion search and the timing.
//!
//! The same IK choice for free goals (nearest the configuration before,
//! else seeded restarts), the same contact rules (what a line may touch,
//! objects picked up and put down as the holding changes) and the same
//! exact fallback. Free motions are taken as found when their goal is
//! free, so a dry run that passes can still end in `no path`; one that
//! fails names the waypoint and the reason the planner would give. It
//! costs a few IK calls and line checks, so a caller can afford it per
//! grasp or per solver start, to choose one the planner can carry out.

use super::cartesian::line_path;
use super::targets::{describe, free_goal, line_error, ContactRules, PlanError, PlanOptions};
use crate::robot::collision::{Checker, World};
use crate::robot::Robot;
use crate::solve::targets::{Motion, Waypoint};

/// The planner's state part-way through a sequence; [`DryRun::run`]
/// continues it, and a clone tries a continuation without losing it.
#[derive(Clone)]
pub struct DryRun<'r> {
    robot: &'r Robot,
    world: World,
    contacts: ContactRules,
    q: Vec<f64>,
    /// Index of the next waypoint in the whole sequence (for messages and
    /// the planner's per-waypoint IK seeds).
    next: usize,
    options: PlanOptions,
}

impl<'r> DryRun<'r> {
    /// At `start` in `world`, before the first waypoint.
    pub fn new(robot: &'r Robot, world: &World, start: &[f64], options: &PlanOptions) -> Self {
        DryRun {
            robot,
            world: world.clone(),
            contacts: ContactRules::new(world),
            q: start.to_vec(),
            next: 0,
            options: *options,
        }
    }

    /// The configuration after the waypoints run so far.
    pub fn configuration(&self) -> &[f64] {
        &self.q
    }

    /// Goes through `waypoints` (the next ones of the sequence); the first
    /// that the planner would fail on is the error.
    pub fn run(&mut self, waypoints: &[Waypoint]) -> Result<(), PlanError> {
        for (k, wp) in waypoints.iter().enumerate() {
            let i = self.next;
            let origin = describe(&wp.origin);
            let seg_world =
                self.contacts
                    .segment_world(self.robot, &mut self.world, &self.q, waypoints, k);
            let mut checker = Checker::new(self.robot, &seg_world).with_exact_fallback();
            match wp.motion {
                Motion::InPlace => {}
                Motion::Free => {
                    let (robot, options) = (self.robot, &self.options);
                    self.q = free_goal(
                        robot,
                        &mut checker,
                        &seg_world,
                        wp,
                        &self.q,
                        options,
                        i,
                        &origin,
                    )?;
                }
                Motion::Linear => {
                    let path = line_path(
                        &mut checker,
                        &self.q,
                        &wp.tcp,
                        &self.options.cartesian,
                        self.options.rrt.resolution,
                    )
                    .map_err(|f| line_error(f, i, &origin, self.robot, &seg_world))?;
                    if let Some(last) = path.last() {
                        self.q.clone_from(last);
                    }
                }
            }
            self.next += 1;
        }
        Ok(())
    }
}
