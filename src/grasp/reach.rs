//! Reachability: can the arm put its TCP at a pose?
//!
//! The filter asks a [`Reachability`] about every stage pose of a candidate
//! (pre-grasp, grasp, lift). The real answer is inverse kinematics on the
//! robot model ([`RobotReach`]); [`WorkspaceReach`] is a documented
//! necessary condition from the Panda's link lengths, for when no robot
//! model is at hand.

use crate::robot::{IkOptions, Robot};
use nalgebra::{Isometry3, Point3, Vector3};

/// Decides whether a TCP pose (base frame) is reachable.
pub trait Reachability {
    /// `Ok(())` if reachable, otherwise why not (shown in reports).
    fn check(&self, tcp: &Isometry3<f64>) -> Result<(), String>;
}

/// The Panda's reachable shell, from its kinematics (REFERENCE §2):
/// the wrist point p7 = TCP − 0.2104 m · approach must lie between
/// `min_reach` and `max_reach` of the shoulder (0, 0, 0.333), and the
/// approach may not point up by more than `max_upward` (cosine with +z).
/// Necessary, not sufficient: a pose that passes may still fail IK.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorkspaceReach {
    pub shoulder: Point3<f64>,
    /// TCP to wrist point along −approach, metres.
    pub flange_to_tcp: f64,
    /// Upper bound on |p7 − shoulder|: 0.3266 + 0.3928 (the two arm links
    /// with their 0.0825 m offsets) + 0.088 (link 7 offset) = 0.807 m.
    pub max_reach: f64,
    /// Lower bound on |p7 − shoulder| (elbow fold limit), metres.
    pub min_reach: f64,
    /// Largest allowed cosine between the approach and +z.
    pub max_upward: f64,
}

impl Default for WorkspaceReach {
    fn default() -> Self {
        WorkspaceReach {
            shoulder: Point3::new(0.0, 0.0, 0.333),
            flange_to_tcp: 0.2104,
            max_reach: 0.807,
            min_reach: 0.15,
            max_upward: 0.5,
        }
    }
}

impl Reachability for WorkspaceReach {
    fn check(&self, tcp: &Isometry3<f64>) -> Result<(), String> {
        let approach = tcp.rotation * Vector3::z();
        let wrist = Point3::from(tcp.translation.vector) - approach * self.flange_to_tcp;
        let distance = (wrist - self.shoulder).norm();
        if distance > self.max_reach {
            return Err(format!(
                "wrist {distance:.3} m from the shoulder, beyond the {:.3} m reach",
                self.max_reach
            ));
        }
        if distance < self.min_reach {
            return Err(format!(
                "wrist {distance:.3} m from the shoulder, closer than {:.3} m",
                self.min_reach
            ));
        }
        if approach.z > self.max_upward {
            return Err(format!(
                "approach points up ({:.0}° above horizontal)",
                approach.z.asin().to_degrees()
            ));
        }
        Ok(())
    }
}

/// The Panda's "ready" configuration (radians), the default IK seed: the
/// pose the synthetic scenes put the arm in.
pub use crate::synth::panda::READY as PANDA_READY;

/// Reachability by inverse kinematics within the joint limits.
pub struct RobotReach<'a> {
    pub robot: &'a Robot,
    /// IK seed: the configuration the solution should stay near.
    pub seed: Vec<f64>,
    pub options: IkOptions,
}

impl<'a> RobotReach<'a> {
    /// IK from `seed` (the recorded joints, or [`PANDA_READY`]) with few
    /// numerical restarts: the analytic Panda solver answers almost every
    /// query, and a filter asks about many candidates.
    pub fn new(robot: &'a Robot, seed: Option<&[f64]>) -> Self {
        RobotReach {
            robot,
            seed: seed.map_or_else(|| PANDA_READY.to_vec(), <[f64]>::to_vec),
            options: IkOptions {
                restarts: 2,
                ..IkOptions::default()
            },
        }
    }
}

impl Reachability for RobotReach<'_> {
    fn check(&self, tcp: &Isometry3<f64>) -> Result<(), String> {
        self.robot
            .ik_tcp_with(tcp, &self.seed, &self.options)
            .map(|_| ())
            .map_err(|e| e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    #[test]
    fn table_top_down_is_reachable_far_away_is_not() {
        let down = UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0);
        let near = Isometry3::from_parts(Translation3::new(0.5, 0.0, 0.05), down);
        let far = Isometry3::from_parts(Translation3::new(1.2, 0.0, 0.05), down);
        let reach = WorkspaceReach::default();
        assert_eq!(reach.check(&near), Ok(()));
        assert!(reach.check(&far).unwrap_err().contains("beyond"));
        let up =
            Isometry3::from_parts(Translation3::new(0.5, 0.0, 0.3), UnitQuaternion::identity());
        assert!(reach.check(&up).unwrap_err().contains("up"));
    }

    #[test]
    fn ik_agrees_on_a_table_grasp_and_a_far_pose() {
        let robot = Robot::panda();
        let reach = RobotReach::new(&robot, None);
        let down = UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0);
        let near = Isometry3::from_parts(Translation3::new(0.5, 0.0, 0.05), down);
        assert_eq!(reach.check(&near), Ok(()));
        let far = Isometry3::from_parts(Translation3::new(1.2, 0.0, 0.05), down);
        assert!(reach.check(&far).unwrap_err().contains("unreachable"));
    }
}
