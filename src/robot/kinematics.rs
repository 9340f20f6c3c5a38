//! Forward kinematics and the geometric Jacobian of the TCP.
//!
//! Nothing here allocates: frames go into a caller-owned [`Frames`] buffer
//! and Jacobian columns into a caller-owned slice, so planners and IK can
//! call these in their inner loops.

use super::model::{Robot, MAX_JOINTS};
use nalgebra::{Isometry3, Vector6};

/// World poses of the chain frames: index 0 is the root, index k the child
/// link of the k-th movable joint. Reuse one buffer across calls.
#[derive(Clone, Debug)]
pub struct Frames {
    poses: [Isometry3<f64>; MAX_JOINTS + 1],
    len: usize,
}

impl Default for Frames {
    fn default() -> Self {
        Frames {
            poses: [Isometry3::identity(); MAX_JOINTS + 1],
            len: 1,
        }
    }
}

impl Frames {
    /// The computed frames (root first).
    pub fn as_slice(&self) -> &[Isometry3<f64>] {
        &self.poses[..self.len]
    }
}

impl Robot {
    /// Number of movable joints on the arm chain.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Computes all chain frames at `q` into `frames`.
    ///
    /// `q` must have [`Robot::dof`] entries; extra entries are ignored and
    /// missing ones are taken as 0 (callers validate user input first).
    pub fn fk_frames_into(&self, q: &[f64], frames: &mut Frames) {
        let mut pose = Isometry3::identity();
        frames.poses[0] = pose;
        for (k, joint) in self.joints.iter().enumerate() {
            let value = q.get(k).copied().unwrap_or(0.0);
            pose = pose * joint.origin * joint.motion(value);
            frames.poses[k + 1] = pose;
        }
        frames.len = self.joints.len() + 1;
    }

    /// The TCP pose in the base frame at `q` (see [`Robot::fk_frames_into`]
    /// for the length of `q`).
    pub fn fk_tcp(&self, q: &[f64]) -> Isometry3<f64> {
        let mut pose = Isometry3::identity();
        for (k, joint) in self.joints.iter().enumerate() {
            pose = pose * joint.origin * joint.motion(q.get(k).copied().unwrap_or(0.0));
        }
        pose * self.tip_offset
    }

    /// The TCP pose and the geometric Jacobian of the TCP at `q`: column k
    /// (linear velocity; angular velocity) per unit speed of joint k, in the
    /// base frame. `columns` must hold [`Robot::dof`] entries.
    pub fn jacobian_tcp_into(
        &self,
        q: &[f64],
        frames: &mut Frames,
        columns: &mut [Vector6<f64>],
    ) -> Isometry3<f64> {
        self.fk_frames_into(q, frames);
        let tcp = frames.poses[self.joints.len()] * self.tip_offset;
        let p_tcp = tcp.translation.vector;
        for (k, (joint, column)) in self.joints.iter().zip(columns.iter_mut()).enumerate() {
            let frame = &frames.poses[k + 1];
            let axis = frame.rotation * joint.axis.into_inner();
            *column = match joint.kind {
                super::model::JointKind::Revolute => {
                    let lever = p_tcp - frame.translation.vector;
                    let v = axis.cross(&lever);
                    Vector6::new(v.x, v.y, v.z, axis.x, axis.y, axis.z)
                }
                super::model::JointKind::Prismatic => {
                    Vector6::new(axis.x, axis.y, axis.z, 0.0, 0.0, 0.0)
                }
            };
        }
        tcp
    }
}

/// Position error (m) and orientation error (rad) of `actual` against `target`.
pub fn pose_error(target: &Isometry3<f64>, actual: &Isometry3<f64>) -> (f64, f64) {
    let dp = (target.translation.vector - actual.translation.vector).norm();
    let dr = target.rotation.angle_to(&actual.rotation);
    (dp, dr)
}
