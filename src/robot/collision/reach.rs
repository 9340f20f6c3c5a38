//! How far the robot's geometry moves per unit of joint motion: the bound
//! behind [`super::Checker::displacement_bound`] (edge resolution) and
//! [`super::ExactChecker`]'s swept-motion certificates.

use super::world::World;
use crate::robot::Robot;

/// Rⱼ of [`super::Checker::displacement_bound`]: the largest of
/// [`reach_by_frame`]'s row j.
pub(crate) fn reach(robot: &Robot, world: &World) -> Vec<f64> {
    reach_by_frame(robot, world)
        .iter()
        .map(|row| row.iter().copied().fold(0.0, f64::max))
        .collect()
}

/// `R[j][f]`: a bound on how far a unit of joint j's motion moves any
/// sphere point on chain frame f (0 for frames it does not move): the chain
/// offsets from joint j's frame to frame f plus the farthest sphere point in
/// frame f (the attached object's on the last frame); 1 for a prismatic
/// joint.
pub(crate) fn reach_by_frame(robot: &Robot, world: &World) -> Vec<Vec<f64>> {
    let n = robot.dof();
    let offsets: Vec<f64> = robot
        .joints
        .iter()
        .map(|j| j.origin.translation.vector.norm())
        .collect();
    let mut far_in_frame = vec![0.0f64; n + 1];
    for set in &robot.spheres.links {
        for s in &set.spheres {
            far_in_frame[set.frame] =
                far_in_frame[set.frame].max(s.center.coords.norm() + s.radius);
        }
    }
    if let Some(att) = &world.attached {
        let tip = &robot.tip_offset;
        for s in &att.spheres {
            let c = tip * s.center;
            far_in_frame[n] = far_in_frame[n].max(c.coords.norm() + s.radius);
        }
    }
    (0..n)
        .map(|j| {
            (0..=n)
                .map(|f| match robot.joints[j].kind {
                    _ if f <= j => 0.0,
                    crate::robot::JointKind::Prismatic => 1.0,
                    crate::robot::JointKind::Revolute => {
                        offsets[j + 1..f].iter().sum::<f64>() + far_in_frame[f]
                    }
                })
                .collect()
        })
        .collect()
}
