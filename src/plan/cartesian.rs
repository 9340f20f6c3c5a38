//! Straight-line TCP motions: the line is sampled, IK solves each sample
//! seeded with the previous solution, and the joint path is then thinned to
//! the fewest vertices whose straight joint interpolation keeps the TCP on
//! the line within tolerance.
//!
//! Samples are at most [`CartesianOptions::step`] apart in position and
//! [`CartesianOptions::angle_step`] in orientation (slerp). A joint jump above
//! [`CartesianOptions::max_jump`] between samples means the line crosses a
//! singularity or a limit and is reported, never bridged.

use super::edge::{edge_free, lerp_into};
use crate::robot::collision::Checker;
use crate::robot::{pose_error, IkError};
use nalgebra::Isometry3;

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
    Collision {
        fraction: f64,
    },
}

/// The pose at fraction `t` of the line from `a` to `b`.
pub fn interpolate(a: &Isometry3<f64>, b: &Isometry3<f64>, t: f64) -> Isometry3<f64> {
    let translation = a.translation.vector.lerp(&b.translation.vector, t);
    let rotation = a.rotation.slerp(&b.rotation, t);
    Isometry3::from_parts(translation.into(), rotation)
}

/// A joint path from `start` (whose TCP is the line's start) to the target
/// TCP pose along a straight line.
pub fn line_path(
    checker: &mut Checker,
    start: &[f64],
    target: &Isometry3<f64>,
    options: &CartesianOptions,
    resolution: f64,
) -> Result<Vec<Vec<f64>>, LineFailure> {
    let robot = checker.robot();
    let from = robot.fk_tcp(start);
    let (dp, dr) = pose_error(target, &from);
    let n = ((dp / options.step).max(dr / options.angle_step))
        .ceil()
        .max(1.0) as usize;
    let mut poses = vec![from];
    let mut knots = vec![start.to_vec()];
    let mut scratch = Vec::new();
    for i in 1..=n {
        let t = i as f64 / n as f64;
        let pose = interpolate(&from, target, t);
        let prev = knots.last().cloned().unwrap_or_default();
        let q = robot
            .ik_tcp(&pose, &prev)
            .map_err(|error| LineFailure::Unreachable { fraction: t, error })?;
        if let Some((joint, jump)) = q
            .iter()
            .zip(&prev)
            .map(|(a, b)| (a - b).abs())
            .enumerate()
            .max_by(|x, y| x.1.total_cmp(&y.1))
        {
            if jump > options.max_jump {
                return Err(LineFailure::Jump {
                    fraction: t,
                    joint,
                    jump,
                });
            }
        }
        if !checker.is_free(&q) || !edge_free(checker, &prev, &q, resolution, &mut scratch) {
            return Err(LineFailure::Collision { fraction: t });
        }
        poses.push(pose);
        knots.push(q);
    }
    Ok(thin(checker, &knots, &poses, options, resolution))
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
