//! Straight-line TCP motions: the line is sampled, IK solves each sample
//! seeded with the previous solution, and the joint path is then thinned to
//! the fewest vertices whose straight joint interpolation keeps the TCP on
//! the line within tolerance.
//!
//! Samples are at most [`CartesianOptions::step`] apart in position and
//! [`CartesianOptions::angle_step`] in orientation (slerp). A joint jump above
//! [`CartesianOptions::max_jump`] between samples means the line crosses a
//! singularity or a limit and is reported, never bridged.

use super::edge::{edge_blocked, edge_free, lerp_into};
use crate::robot::collision::Checker;
use crate::robot::{pose_error, IkError, Robot};
use nalgebra::{Isometry3, UnitQuaternion};
use std::f64::consts::PI;

/// Cartesian path settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartesianOptions {
    /// Largest distance between samples, metres.
    pub step: f64,
    /// Largest rotation between samples, radians.
    pub angle_step: f64,
    /// Largest joint change between samples, radians.
    pub max_jump: f64,
    /// Largest TCP deviation from the line after thinning, metres.
    pub position_tolerance: f64,
    /// Largest TCP rotation deviation after thinning, radians.
    pub orientation_tolerance: f64,
}

impl Default for CartesianOptions {
    fn default() -> Self {
        CartesianOptions {
            step: 0.005,
            angle_step: 0.035,
            max_jump: 0.25,
            position_tolerance: 0.001,
            orientation_tolerance: 0.0175,
        }
    }
}

/// Why a straight line failed.
#[derive(Clone, Debug, PartialEq)]
pub enum LineFailure {
    Unreachable {
        fraction: f64,
        error: IkError,
    },
    Jump {
        fraction: f64,
        joint: usize,
        jump: f64,
    },
    /// The rotation about the flange axis needs the last joint beyond a
    /// limit: `needed` is where the line would take it, radians.
    JointLimit {
        fraction: f64,
        joint: usize,
        limit: f64,
        needed: f64,
    },
    /// `configuration` is the first blocked configuration found.
    Collision {
        fraction: f64,
        configuration: Vec<f64>,
    },
}

/// The pose at fraction `t` of the line from `a` to `b`.
pub fn interpolate(a: &Isometry3<f64>, b: &Isometry3<f64>, t: f64) -> Isometry3<f64> {
    let translation = a.translation.vector.lerp(&b.translation.vector, t);
    let rotation = a.rotation.slerp(&b.rotation, t);
    Isometry3::from_parts(translation.into(), rotation)
}

/// The rotation from `a` to `b` about `a`'s own z axis (the twist of the
/// swing–twist decomposition of a⁻¹·b), radians in (−π, π].
pub fn twist_about_z(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    let q = a.inverse() * b;
    let angle = 2.0 * q.k.atan2(q.w);
    (angle + PI).rem_euclid(2.0 * PI) - PI
}

/// +1 or −1 when the last joint turns the TCP about its own z axis without
/// moving it (the Panda's joint 7: TCP z is the flange axis), with the sign
/// of that turn; `None` for any other tool mounting.
fn flange_sign(robot: &Robot, q: &[f64]) -> Option<f64> {
    const DELTA: f64 = 1e-3;
    let last = robot.dof().checked_sub(1)?;
    let mut turned = q.to_vec();
    turned[last] += DELTA;
    let (a, b) = (robot.fk_tcp(q), robot.fk_tcp(&turned));
    let twist = twist_about_z(&a.rotation, &b.rotation);
    let swing = (a.rotation.angle_to(&b.rotation) - twist.abs()).abs();
    let moved = (a.translation.vector - b.translation.vector).norm();
    (moved < 1e-9 && swing < 1e-7 && (twist.abs() - DELTA).abs() < 1e-7).then(|| twist.signum())
}

/// A joint path from `start` (whose TCP is the line's start) to the target
/// TCP pose along a straight line.
///
/// Each sample is solved from a seed whose flange joint is predicted from
/// the previous solution plus the sample's rotation about the TCP z axis, so
/// a turn about the flange axis moves that joint only; if the analytic
/// solution still jumps, damped least squares from the previous solution is
/// tried. The requested direction of rotation is kept: when it would take
/// the flange joint past a limit the line fails with
/// [`LineFailure::JointLimit`], never turning the other way round.
pub fn line_path(
    checker: &mut Checker,
    start: &[f64],
    target: &Isometry3<f64>,
    options: &CartesianOptions,
    resolution: f64,
) -> Result<Vec<Vec<f64>>, LineFailure> {
    let robot = checker.robot();
    let from = robot.fk_tcp(start);
    // The slerp's angle, not the shortest twist alone: a turn is kept in its direction.
    let (dp, dr) = pose_error(target, &from);
    let n = ((dp / options.step).max(dr / options.angle_step))
        .ceil()
        .max(1.0) as usize;
    let flange = flange_sign(robot, start).map(|sign| (start.len() - 1, sign));
    let total_twist = twist_about_z(&from.rotation, &target.rotation);
    let mut poses = vec![from];
    let mut knots = vec![start.to_vec()];
    let mut scratch = Vec::new();
    for i in 1..=n {
        let t = i as f64 / n as f64;
        let pose = interpolate(&from, target, t);
        let prev = knots.last().cloned().unwrap_or_default();
        let mut seed = prev.clone();
        let mut beyond = None;
        if let Some((joint, sign)) = flange {
            let previous_pose = poses.last().unwrap_or(&from);
            seed[joint] += sign * twist_about_z(&previous_pose.rotation, &pose.rotation);
            let limits = &robot.limits()[joint];
            if !limits.contains(seed[joint], 1e-9) {
                let limit = if seed[joint] > limits.upper {
                    limits.upper
                } else {
                    limits.lower
                };
                let needed = start[joint] + sign * total_twist;
                beyond = Some((joint, limit, needed));
            }
        }
        let limit_failure = |beyond: Option<(usize, f64, f64)>| {
            beyond.map(|(joint, limit, needed)| LineFailure::JointLimit {
                fraction: t,
                joint,
                limit,
                needed,
            })
        };
        let q = match robot.ik_tcp(&pose, &seed) {
            Ok(q) if largest_jump(&q, &prev).1 <= options.max_jump => q,
            first => match robot.ik_tcp_local(&pose, &prev) {
                Ok(q) if largest_jump(&q, &prev).1 <= options.max_jump => q,
                _ => {
                    if let Some(failure) = limit_failure(beyond) {
                        return Err(failure);
                    }
                    return Err(match first {
                        Ok(q) => {
                            let (joint, jump) = largest_jump(&q, &prev);
                            LineFailure::Jump {
                                fraction: t,
                                joint,
                                jump,
                            }
                        }
                        Err(error) => LineFailure::Unreachable { fraction: t, error },
                    });
                }
            },
        };
        if !checker.is_free(&q) {
            return Err(LineFailure::Collision {
                fraction: t,
                configuration: q,
            });
        }
        if edge_blocked(checker, &prev, &q, resolution, &mut scratch) {
            return Err(LineFailure::Collision {
                fraction: t,
                configuration: scratch,
            });
        }
        poses.push(pose);
        knots.push(q);
    }
    Ok(thin(checker, &knots, &poses, options, resolution))
}

/// The joint (index) that changes most from `b` to `a`, and by how much.
fn largest_jump(a: &[f64], b: &[f64]) -> (usize, f64) {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .enumerate()
        .max_by(|x, y| x.1.total_cmp(&y.1))
        .unwrap_or((0, 0.0))
}

/// Keeps the fewest knots whose straight interpolation stays on the line.
fn thin(
    checker: &mut Checker,
    knots: &[Vec<f64>],
    poses: &[Isometry3<f64>],
    options: &CartesianOptions,
    resolution: f64,
) -> Vec<Vec<f64>> {
    let robot = checker.robot();
    let mut out = vec![knots[0].clone()];
    let mut scratch = Vec::new();
    let mut q = Vec::new();
    let mut i = 0;
    while i + 1 < knots.len() {
        let mut j = knots.len() - 1;
        while j > i + 1 {
            // Check the interpolated TCP at every skipped knot and halfway between.
            let ok = (2 * i + 1..2 * j).all(|h| {
                let t = (h - 2 * i) as f64 / (2 * (j - i)) as f64;
                lerp_into(&knots[i], &knots[j], t, &mut q);
                let want = if h % 2 == 0 {
                    poses[h / 2]
                } else {
                    interpolate(&poses[h / 2], &poses[h / 2 + 1], 0.5)
                };
                let (ep, er) = pose_error(&want, &robot.fk_tcp(&q));
                ep <= options.position_tolerance && er <= options.orientation_tolerance
            }) && edge_free(checker, &knots[i], &knots[j], resolution, &mut scratch);
            if ok {
                break;
            }
            j -= 1;
        }
        out.push(knots[j].clone());
        i = j;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn twist_is_the_turn_about_the_first_frames_z() {
        let a = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 2.0);
        for angle in [0.7, -0.7, 3.0, -3.0] {
            let b = a * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle);
            assert!((twist_about_z(&a, &b) - angle).abs() < 1e-12, "{angle}");
        }
        // A tilt of the z axis alone has no twist.
        let tilt = a * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.4);
        assert!(twist_about_z(&a, &tilt).abs() < 1e-12);
    }

    #[test]
    fn the_panda_flange_joint_turns_the_tcp_about_its_z() {
        let q = [0.1, -0.5, 0.2, -2.0, 0.3, 1.5, 0.4];
        assert_eq!(flange_sign(&Robot::panda(), &q), Some(1.0));
        assert_eq!(flange_sign(&Robot::panda_mbm(), &q), Some(1.0));
    }
}
