//! The kinematic chain's joints as data: kind, origin and axis of each
//! movable joint ([`ChainJoint`]), and the same in matrix form for the fast
//! checker ([`JointRt`]). The model holds them and the kinematics reads
//! them, so they live apart from both.

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};

/// The most movable joints on the root→TCP chain.
pub const MAX_JOINTS: usize = 16;

/// Kind of a movable joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    Revolute,
    Prismatic,
}

/// A movable joint of the chain: `origin` (from the previous frame, fixed
/// joints folded in) then a motion about/along `axis`.
#[derive(Clone, Debug)]
pub struct ChainJoint {
    pub name: String,
    pub origin: Isometry3<f64>,
    pub axis: Unit<Vector3<f64>>,
    pub kind: JointKind,
}

impl ChainJoint {
    /// The joint's own motion at `value`.
    pub fn motion(&self, value: f64) -> Isometry3<f64> {
        motion(self.kind, &self.axis, value)
    }
}

pub(super) fn motion(kind: JointKind, axis: &Unit<Vector3<f64>>, value: f64) -> Isometry3<f64> {
    match kind {
        JointKind::Revolute => Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(axis, value),
        ),
        JointKind::Prismatic => {
            Isometry3::translation(axis.x * value, axis.y * value, axis.z * value)
        }
    }
}

/// A chain joint as rotation matrix + translation, with the motion's form.
#[derive(Clone, Debug)]
pub(crate) struct JointRt {
    pub(super) r: Matrix3<f64>,
    /// `r` as a signed permutation when it is one (URDF origins turn by
    /// multiples of 90° as a rule): column k of `r` is `sign · e_index`, so
    /// a product with it only reorders columns.
    pub(super) permutation: Option<[(usize, f64); 3]>,
    pub(super) t: Vector3<f64>,
    pub(super) motion: RtMotion,
}

#[derive(Clone, Debug)]
pub(super) enum RtMotion {
    /// Revolute about ±z: the common case, done without a general rotation.
    AboutZ(f64),
    Revolute(nalgebra::Unit<Vector3<f64>>),
    Prismatic(Vector3<f64>),
}

impl JointRt {
    pub(crate) fn new(j: &ChainJoint) -> JointRt {
        let a = j.axis.into_inner();
        let motion = match j.kind {
            JointKind::Revolute if a.x.abs() < 1e-12 && a.y.abs() < 1e-12 => {
                RtMotion::AboutZ(a.z.signum())
            }
            JointKind::Revolute => RtMotion::Revolute(j.axis),
            JointKind::Prismatic => RtMotion::Prismatic(a),
        };
        let r = *j.origin.rotation.to_rotation_matrix().matrix();
        JointRt {
            r,
            permutation: signed_permutation(&r),
            t: j.origin.translation.vector,
            motion,
        }
    }
}

/// Each column of `r` as (index, sign) of the unit vector it is within
/// 1e-12, or `None` if some column is not one.
fn signed_permutation(r: &Matrix3<f64>) -> Option<[(usize, f64); 3]> {
    let mut out = [(0, 1.0); 3];
    for (k, slot) in out.iter_mut().enumerate() {
        let column = r.column(k);
        let index = column.iamax();
        let unit = (0..3).all(|i| match i == index {
            true => (column[i].abs() - 1.0).abs() < 1e-12,
            false => column[i].abs() < 1e-12,
        });
        if !unit {
            return None;
        }
        *slot = (index, column[index].signum());
    }
    Some(out)
}
