//! The one place where nalgebra values become parry (glam) values.
//!
//! parry3d-f64 0.31 is built on glam (`DVec3`, `DQuat`, `DPose3`); the rest
//! of copac uses nalgebra. parry's cylinder runs along its local y axis,
//! copac's along z: [`cylinder_pose`] turns one into the other.

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::math::{Pose3, Rot3, Vec3};

pub fn vec3(v: &Vector3<f64>) -> Vec3 {
    Vec3::new(v.x, v.y, v.z)
}

pub fn point3(p: &Point3<f64>) -> Vec3 {
    Vec3::new(p.x, p.y, p.z)
}

pub fn pose(iso: &Isometry3<f64>) -> Pose3 {
    let q = iso.rotation.coords;
    Pose3::from_parts(
        vec3(&iso.translation.vector),
        Rot3::from_xyzw(q.x, q.y, q.z, q.w),
    )
}

/// The parry pose of a copac cylinder (axis z) placed at `iso`.
pub fn cylinder_pose(iso: &Isometry3<f64>) -> Pose3 {
    let z_to_y =
        nalgebra::UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
    pose(&(iso * z_to_y))
}
