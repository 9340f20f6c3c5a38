//! Forward kinematics and the geometric Jacobian of the TCP.
//!
//! Nothing here allocates: frames go into a caller-owned [`Frames`] buffer
//! and Jacobian columns into a caller-owned slice, so planners and IK can
//! call these in their inner loops.

use super::chain::{RtMotion, MAX_JOINTS};
use super::model::Robot;
use nalgebra::{Isometry3, Matrix3, Vector3, Vector6};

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
        let mut frames = [(Matrix3::identity(), Vector3::zeros()); MAX_JOINTS + 1];
        self.fk_rt_into(q, &mut frames);
        let (r, t) = frames[self.joints.len()];
        let rotation = nalgebra::UnitQuaternion::from_rotation_matrix(
            &nalgebra::Rotation3::from_matrix_unchecked(r),
        );
        let flange = Isometry3::from_parts(t.into(), rotation);
        flange * self.tip_offset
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
                super::chain::JointKind::Revolute => {
                    let lever = p_tcp - frame.translation.vector;
                    let v = axis.cross(&lever);
                    Vector6::new(v.x, v.y, v.z, axis.x, axis.y, axis.z)
                }
                super::chain::JointKind::Prismatic => {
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

impl Robot {
    /// Chain frames at `q` as (rotation, translation), root first, into
    /// `out` (at least dof + 1 entries). The fast checker's FK.
    pub(crate) fn fk_rt_into(&self, q: &[f64], out: &mut [(Matrix3<f64>, Vector3<f64>)]) {
        let mut r = Matrix3::identity();
        let mut t = Vector3::zeros();
        out[0] = (r, t);
        for (k, j) in self.joint_rt.iter().enumerate() {
            let v = q.get(k).copied().unwrap_or(0.0);
            t += r * j.t;
            let ro = match &j.permutation {
                Some([(i0, s0), (i1, s1), (i2, s2)]) => Matrix3::from_columns(&[
                    r.column(*i0) * *s0,
                    r.column(*i1) * *s1,
                    r.column(*i2) * *s2,
                ]),
                None => r * j.r,
            };
            r = match &j.motion {
                RtMotion::AboutZ(sign) => {
                    let (s, c) = (sign * v).sin_cos();
                    let (c0, c1) = (ro.column(0).into_owned(), ro.column(1).into_owned());
                    Matrix3::from_columns(&[
                        c0 * c + c1 * s,
                        c1 * c - c0 * s,
                        ro.column(2).into_owned(),
                    ])
                }
                RtMotion::Revolute(axis) => {
                    ro * *nalgebra::Rotation3::from_axis_angle(axis, v).matrix()
                }
                RtMotion::Prismatic(axis) => {
                    t += ro * (axis * v);
                    ro
                }
            };
            out[k + 1] = (r, t);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matrix_fk_matches_isometry_fk() {
        let robot = Robot::panda();
        let q = [0.3, -0.4, 0.5, -1.8, 0.2, 1.6, 0.7];
        let mut frames = Frames::default();
        robot.fk_frames_into(&q, &mut frames);
        let mut rt = [(Matrix3::identity(), Vector3::zeros()); 8];
        robot.fk_rt_into(&q, &mut rt);
        for (f, (r, t)) in frames.as_slice().iter().zip(&rt) {
            assert!((f.rotation.to_rotation_matrix().matrix() - r).norm() < 1e-12);
            assert!((f.translation.vector - t).norm() < 1e-12);
        }
    }
}
