//! Panda forward kinematics (modified DH, REFERENCE §2) for the synthetic
//! scenes: link frames to publish on /tf and to draw the arm. The robot
//! phase owns the real model; this is only the recorder's side.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// (a, d, α) per joint, then the flange.
const DH: [(f64, f64, f64); 8] = [
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -std::f64::consts::FRAC_PI_2),
    (0.0, 0.316, std::f64::consts::FRAC_PI_2),
    (0.0825, 0.0, std::f64::consts::FRAC_PI_2),
    (-0.0825, 0.384, -std::f64::consts::FRAC_PI_2),
    (0.0, 0.0, std::f64::consts::FRAC_PI_2),
    (0.088, 0.0, std::f64::consts::FRAC_PI_2),
    (0.0, 0.107, 0.0),
];

/// The ready pose, radians.
pub const READY: [f64; 7] = [
    0.0,
    -std::f64::consts::FRAC_PI_4,
    0.0,
    -3.0 * std::f64::consts::FRAC_PI_4,
    0.0,
    std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_4,
];

/// Base-frame poses of panda_link1..7, panda_link8 (flange), panda_hand
/// and panda_hand_tcp, with their names.
pub fn link_frames(q: &[f64; 7]) -> Vec<(String, Isometry3<f64>)> {
    let mut pose = Isometry3::identity();
    let mut out = Vec::new();
    for (i, &(a, d, alpha)) in DH.iter().enumerate() {
        let theta = q.get(i).copied().unwrap_or(0.0);
        pose = pose
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), alpha)
            * Translation3::new(a, 0.0, 0.0)
            * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta)
            * Translation3::new(0.0, 0.0, d);
        out.push((format!("panda_link{}", i + 1), pose));
    }
    let hand =
        pose * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -std::f64::consts::FRAC_PI_4);
    out.push(("panda_hand".into(), hand));
    out.push((
        "panda_hand_tcp".into(),
        hand * Translation3::new(0.0, 0.0, 0.1034),
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ready_pose_tcp() {
        let frames = link_frames(&READY);
        let tcp = frames.last().unwrap().1;
        let p = tcp.translation.vector;
        assert!(
            (p.x - 0.307).abs() < 2e-3 && p.y.abs() < 1e-9 && (p.z - 0.487).abs() < 2e-3,
            "{p}"
        );
        assert!((tcp.rotation * Vector3::z()).z < -0.999, "TCP points down");
    }
}
