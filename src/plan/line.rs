//! Timing of a linear move: a straight TCP line with Cartesian speed,
//! acceleration and jerk limits, jerk-limited by ruckig.
//!
//! The planner's line path is thinned (few vertices, each straight joint
//! piece within tolerance of the line). Here the line is re-solved densely:
//! IK at poses λ = k/n along it (at most 2 mm and 1° apart), each seeded
//! from the thinned path at the same λ and continuous with the previous
//! solution. A natural cubic spline through these configurations is the
//! joint path; its TCP stays on the line to within microns (a knot that
//! IK leaves pressed against a joint limit, within half the tolerance),
//! and every sample is checked against the tolerance. Where the line runs
//! along a joint limit, the spline's control points are clamped to it,
//! which bends the curve off the knots by the knots' second difference;
//! the knots are then halved in spacing (up to twice), which quarters the
//! bend each time. Progress along the line is one
//! coordinate moving from rest to rest, so a ruckig state-to-state profile
//! fits exactly: its limits are the Cartesian ones divided by the line's
//! length (or angle). If a joint limit binds (near a singularity), the
//! profile is slowed down uniformly, which keeps the TCP on the line.

use super::jerk::{rest_to_rest, Limits1};
use super::spline::BSpline;
use crate::robot::{pose_error, Robot};
use nalgebra::Isometry3;

/// Cartesian limits of linear moves (translation of the TCP and rotation
/// about it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartesianLimits {
    /// m/s, m/s², m/s³.
    pub velocity: f64,
    pub acceleration: f64,
    pub jerk: f64,
    /// rad/s, rad/s², rad/s³.
    pub angular_velocity: f64,
    pub angular_acceleration: f64,
    pub angular_jerk: f64,
    /// Largest TCP distance from the straight line, metres.
    pub tolerance: f64,
}

impl Default for CartesianLimits {
    /// Approach speeds well inside Franka's Cartesian limits (1.7 m/s,
    /// 13 m/s², 6500 m/s³; 2.5 rad/s, 25 rad/s², 12500 rad/s³).
    fn default() -> Self {
        CartesianLimits {
            velocity: 0.25,
            acceleration: 2.0,
            jerk: 100.0,
            angular_velocity: 1.0,
            angular_acceleration: 5.0,
            angular_jerk: 250.0,
            tolerance: 0.001,
        }
    }
}

/// A line ready to be timed: the joint path over u ∈ [0, n] (λ = u / n)
/// and the end poses.
pub struct Line {
    pub spline: BSpline,
    pub from: Isometry3<f64>,
    pub to: Isometry3<f64>,
    /// Configurations at u = 0, 1, …, n (on the line exactly).
    pub knots: Vec<Vec<f64>>,
}

/// Largest joint change between a dense IK solution and its seed, radians.
const MAX_STEP: f64 = 0.1;

/// Largest orientation error, rad (0.5°), of a knot that IK did not bring
/// within its own 0.1 mrad.
const KNOT_ANGLE: f64 = 0.0087;

/// Re-solves the thinned line `path` densely, knots at most 2 mm and 1°
/// apart divided by `refine`; see the module docs. A knot IK cannot bring
/// within its own tolerance (a line pressed against a joint limit) serves
/// when it is within half of `tolerance` (m) and [`KNOT_ANGLE`] of the line.
pub fn densify(
    robot: &Robot,
    path: &[Vec<f64>],
    refine: u32,
    tolerance: f64,
) -> Result<Line, String> {
    let (first, last) = match (path.first(), path.last()) {
        (Some(f), Some(l)) if path.len() >= 2 => (f, l),
        _ => return Err("a line needs at least two configurations".into()),
    };
    let from = robot.fk_tcp(first);
    let to = robot.fk_tcp(last);
    let (dp, dr) = pose_error(&to, &from);
    let refine = refine.max(1) as f64;
    let n = ((refine * dp / 0.002)
        .max(refine * dr / 1f64.to_radians())
        .ceil() as usize)
        .max(2);
    // λ of each thinned vertex, by the TCP's progress along the line.
    let axis = to.translation.vector - from.translation.vector;
    let lambda: Vec<f64> = path
        .iter()
        .map(|q| {
            let pose = robot.fk_tcp(q);
            let l = if dp > 1e-4 {
                (pose.translation.vector - from.translation.vector).dot(&axis) / (dp * dp)
            } else if dr > 1e-6 {
                from.rotation.angle_to(&pose.rotation) / dr
            } else {
                0.0
            };
            l.clamp(0.0, 1.0)
        })
        .collect();
    let mut knots = vec![first.clone()];
    for k in 1..n {
        let l = k as f64 / n as f64;
        let seed = polyline_at(path, &lambda, l);
        let pose = super::cartesian::interpolate(&from, &to, l);
        let prev = knots.last().cloned().unwrap_or_default();
        // Every sample is checked against the tolerance after timing.
        let q = match robot.ik_tcp_local(&pose, &seed) {
            Ok(q) => q,
            Err(e) if e.position_error <= tolerance / 2.0 && e.orientation_error <= KNOT_ANGLE => {
                e.closest
            }
            Err(e) => {
                return Err(format!(
                    "the line cannot be re-solved at {:.0}%: {e}",
                    100.0 * l
                ))
            }
        };
        let step = |a: &[f64], b: &[f64]| {
            a.iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max)
        };
        if step(&q, &seed) > MAX_STEP || step(&q, &prev) > MAX_STEP {
            return Err(format!(
                "the line's IK jumps at {:.0}% (a singularity or a branch change)",
                100.0 * l
            ));
        }
        knots.push(q);
    }
    knots.push(last.clone());
    let mut spline = BSpline::through(&knots).ok_or("a line needs at least two configurations")?;
    // Knots on a joint limit must not make the fit overshoot it.
    let bounds: Vec<(f64, f64)> = robot.limits().iter().map(|l| (l.lower, l.upper)).collect();
    spline.clamp_controls(&bounds);
    Ok(Line {
        spline,
        from,
        to,
        knots,
    })
}

/// The thinned path's straight interpolation at progress `l`.
fn polyline_at(path: &[Vec<f64>], lambda: &[f64], l: f64) -> Vec<f64> {
    for i in 1..path.len() {
        if l <= lambda[i] || i + 1 == path.len() {
            let span = lambda[i] - lambda[i - 1];
            let t = if span > 1e-12 {
                ((l - lambda[i - 1]) / span).clamp(0.0, 1.0)
            } else {
                1.0
            };
            return path[i - 1]
                .iter()
                .zip(&path[i])
                .map(|(a, b)| a + (b - a) * t)
                .collect();
        }
    }
    path[0].clone()
}

impl Line {
    /// The rest-to-rest ruckig law of u ∈ [0, n] under the Cartesian limits.
    pub fn law(&self, limits: &CartesianLimits) -> Result<super::profile::Ruckig, String> {
        let (dp, dr) = pose_error(&self.to, &self.from);
        let n = self.spline.end();
        // A coordinate u = n·λ: the TCP moves dp·u̇/n m/s and turns dr·u̇/n rad/s.
        let per = |lin: f64, ang: f64| -> f64 {
            let a = if dp > 1e-9 { lin / dp } else { f64::INFINITY };
            let b = if dr > 1e-9 { ang / dr } else { f64::INFINITY };
            n * a.min(b)
        };
        let l = Limits1 {
            velocity: per(limits.velocity, limits.angular_velocity),
            acceleration: per(limits.acceleration, limits.angular_acceleration),
            jerk: per(limits.jerk, limits.angular_jerk),
        };
        if !l.velocity.is_finite() {
            return Err("the line has no length".into());
        }
        rest_to_rest(n, &l)
    }

    /// Largest TCP distance from the straight segment over `configs`, metres.
    pub fn deviation(&self, robot: &Robot, configs: impl Iterator<Item = Vec<f64>>) -> f64 {
        let a = self.from.translation.vector;
        let ab = self.to.translation.vector - a;
        let len2 = ab.norm_squared();
        configs
            .map(|q| {
                let p = robot.fk_tcp(&q).translation.vector;
                let t = if len2 > 1e-18 {
                    ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                (p - (a + ab * t)).norm()
            })
            .fold(0.0, f64::max)
    }
}
