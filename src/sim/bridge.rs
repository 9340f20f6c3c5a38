//! The one place in the simulator where nalgebra values become rapier's
//! (glam) values and back.
//!
//! rapier3d-f64 0.36 speaks parry3d-f64's glam types (`DVec3`, `DQuat`,
//! `Pose3`); the rest of copac speaks nalgebra. The forward direction is
//! shared with the collision checker (`robot::collision::bridge`).

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::math::{Pose, Vector};

pub use crate::robot::collision::bridge::{cylinder_pose, point3, pose, vec3};

/// A rapier pose as a nalgebra isometry.
pub fn isometry(p: &Pose) -> Isometry3<f64> {
    let t = p.translation;
    let q = p.rotation;
    Isometry3::from_parts(
        Translation3::new(t.x, t.y, t.z),
        UnitQuaternion::new_normalize(Quaternion::new(q.w, q.x, q.y, q.z)),
    )
}

/// A rapier vector as a nalgebra vector.
pub fn vector(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poses_round_trip() {
        let iso = Isometry3::new(Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.4, 0.5, -0.6));
        let back = isometry(&pose(&iso));
        assert!((back.translation.vector - iso.translation.vector).norm() < 1e-12);
        assert!(back.rotation.angle_to(&iso.rotation) < 1e-12);
        assert!(
            (vector(vec3(&Vector3::new(1.0, 2.0, 3.0))) - Vector3::new(1.0, 2.0, 3.0)).norm()
                < 1e-12
        );
    }
}
