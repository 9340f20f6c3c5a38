//! Time parameterisation: from joint paths to a jerk-limited trajectory
//! sampled at 1 kHz.
//!
//! - Free-space paths are blended through their corners ([`super::smooth`]),
//!   each rest-to-rest piece gets the time-optimal law under the joint
//!   velocity and acceleration limits ([`super::topp`], reachability), and that
//!   law is box-filtered ([`super::profile::BoxFiltered`]) so acceleration is
//!   continuous and jerk bounded. The filter width grows until the sampled
//!   jerk is within the limits; whatever the discretisation leaves over is
//!   removed by a uniform slowdown, which scales velocity, acceleration and
//!   jerk exactly.
//! - Linear moves follow the straight TCP line with a ruckig rest-to-rest
//!   law under Cartesian limits ([`super::line`]).
//! - Gripper actions are rests.
//!
//! The arm stops only at the ends of each segment (so at every gripper
//! action, before and after each linear move, at each target and at the
//! goal) and where a blend would collide. Every piece is sampled at
//! [`CONTROL_PERIOD`] and must pass [`super::sample::violations`]; segment
//! durations are whole periods, so the samples form one 1 kHz grid.

use super::line::{densify, CartesianLimits};
use super::profile::{BoxFiltered, Law, Piecewise, Stretched};
use super::sample::{peaks, sample, violations, CONTROL_PERIOD};
use super::smooth::{smooth, SmoothOptions};
use super::spline::BSpline;
use super::trajectory::{JointTrajectory, TrajectoryPoint};
use super::validate::{check_path, VALIDATION_RESOLUTION};
use crate::robot::collision::ExactChecker;
use crate::robot::{JointLimits, Robot};
use crate::solve::targets::Motion;

/// How the trajectory is timed and sampled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimingOptions {
    /// Fraction of each joint velocity limit used (0, 1].
    pub velocity_scale: f64,
    /// Fraction of each joint acceleration limit used (0, 1].
    pub acceleration_scale: f64,
    /// Fraction of each joint jerk limit used (0, 1].
    pub jerk_scale: f64,
    /// Longest time between two waypoints in [`JointTrajectory::points`], s
    /// (the 1 kHz samples are in [`JointTrajectory::samples`]).
    pub sample_period: f64,
    /// Corner blending of free-space paths.
    pub smooth: SmoothOptions,
    /// Limits of linear moves.
    pub cartesian: CartesianLimits,
    /// Initial box-filter width, s.
    pub filter_width: f64,
    /// Fraction of the (scaled) limits the TOPP targets, leaving room for
    /// the filter and the discretisation.
    pub topp_margin: f64,
}

impl Default for TimingOptions {
    fn default() -> Self {
        TimingOptions {
            velocity_scale: 1.0,
            acceleration_scale: 1.0,
            jerk_scale: 1.0,
            sample_period: 0.02,
            smooth: SmoothOptions::default(),
            cartesian: CartesianLimits::default(),
            filter_width: 0.005,
            topp_margin: 0.985,
        }
    }
}

/// What timing one segment did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SegmentTiming {
    /// Trajectory time at the segment's end, s.
    pub end_time: f64,
    /// Seconds the TOPP solves took, and how many there were.
    pub topp_time: f64,
    pub topp_solves: usize,
    /// Seconds spent on timing, sampling and checking the limits (not the
    /// collision checks of blends and lines).
    pub timing_time: f64,
    /// Rest-to-rest pieces, corners blended and corners stopped at.
    pub pieces: usize,
    pub blended: usize,
    pub stops: usize,
}

/// The limits a trajectory must respect under `options`.
pub fn scaled_limits(limits: &[JointLimits], options: &TimingOptions) -> Vec<JointLimits> {
    limits
        .iter()
        .map(|l| JointLimits {
            velocity: l.velocity * options.velocity_scale,
            acceleration: l.acceleration * options.acceleration_scale,
            jerk: l.jerk * options.jerk_scale,
            ..*l
        })
        .collect()
}

/// Times one planned segment and appends it to `out`: `Free` paths are
/// blended and time-optimal, `Linear` ones follow the TCP line, `InPlace`
/// ones add nothing (the caller adds the gripper's [`dwell`]).
pub fn time_motion(
    robot: &Robot,
    exact: &ExactChecker,
    motion: Motion,
    path: &[Vec<f64>],
    options: &TimingOptions,
    out: &mut JointTrajectory,
) -> Result<SegmentTiming, String> {
    start(out, path.first());
    match motion {
        Motion::Free => time_free(robot, exact, path, options, out),
        Motion::Linear => time_line(robot, exact, path, options, out),
        Motion::InPlace => Ok(SegmentTiming {
            end_time: end_time(out),
            ..SegmentTiming::default()
        }),
    }
}

/// A free-space path: blended, TOPP-timed, filtered; see the module docs.
pub fn time_free(
    robot: &Robot,
    exact: &ExactChecker,
    path: &[Vec<f64>],
    options: &TimingOptions,
    out: &mut JointTrajectory,
) -> Result<SegmentTiming, String> {
    let smoothed = smooth(robot, exact, path, &options.smooth);
    let limits = scaled_limits(robot.limits(), options);
    let mut stats = SegmentTiming {
        pieces: smoothed.pieces.len(),
        blended: smoothed.blended,
        stops: smoothed.stops,
        ..SegmentTiming::default()
    };
    start(out, path.first());
    for piece in &smoothed.pieces {
        let clock = std::time::Instant::now();
        let samples = time_piece(piece, &limits, options, &mut stats)?;
        stats.timing_time += clock.elapsed().as_secs_f64();
        append(out, &samples, options);
    }
    stats.end_time = end_time(out);
    Ok(stats)
}

/// The TOPP law of one piece, filtered and slowed until its 1 kHz samples
/// are within `limits`.
fn time_piece(
    path: &BSpline,
    limits: &[JointLimits],
    options: &TimingOptions,
    stats: &mut SegmentTiming,
) -> Result<Vec<TrajectoryPoint>, String> {
    let dt = CONTROL_PERIOD;
    let grid = super::topp::default_grid(path);
    let (mut v_margin, mut a_margin) = (options.topp_margin, options.topp_margin);
    let mut law = None;
    for _ in 0..3 {
        let vel: Vec<f64> = limits.iter().map(|l| l.velocity * v_margin).collect();
        let acc: Vec<f64> = limits.iter().map(|l| l.acceleration * a_margin).collect();
        let sol = super::topp::solve(path, &vel, &acc, grid)?;
        stats.topp_time += sol.solve_time;
        stats.topp_solves += 1;
        let mut filtered = BoxFiltered {
            inner: Piecewise::from_topp(&sol),
            width: options.filter_width.max(2.0 * dt),
        };
        let mut p = peaks(&sample(path, &filtered, dt), limits, dt);
        for _ in 0..4 {
            if p.jerk <= 1.0 {
                break;
            }
            // The filter's share of the jerk falls as 1/W.
            filtered.width *= (p.jerk * 1.1).min(4.0);
            p = peaks(&sample(path, &filtered, dt), limits, dt);
        }
        // A small overshoot costs less as a uniform slow-down than as
        // another solve.
        let done = p.velocity <= 1.02 && p.acceleration <= 1.02;
        if p.velocity > 1.0 {
            v_margin /= p.velocity * 1.01;
        }
        if p.acceleration > 1.0 {
            a_margin /= p.acceleration * 1.01;
        }
        law = Some(filtered);
        if done {
            break;
        }
    }
    let law = law.ok_or("no time law")?;
    slowed_until_within(path, &law, limits)
}

/// Samples `law` on `path`, slowing it down uniformly (and to a whole
/// number of control periods) until every sample is within `limits`.
fn slowed_until_within(
    path: &BSpline,
    law: &dyn Law,
    limits: &[JointLimits],
) -> Result<Vec<TrajectoryPoint>, String> {
    let dt = CONTROL_PERIOD;
    let duration = law.duration();
    if !(duration.is_finite() && duration > 0.0) {
        return Err(format!("the time law has no valid duration ({duration} s)"));
    }
    let mut k = 1.0f64;
    for _ in 0..8 {
        let factor = (duration * k / dt - 1e-9).ceil() * dt / duration;
        let slowed = Stretched {
            inner: law,
            factor: factor.max(1.0),
        };
        let samples = sample(path, &slowed, dt);
        let p = peaks(&samples, limits, dt);
        if p.within() {
            return Ok(samples);
        }
        k *= p.stretch() * 1.001;
    }
    Err("the trajectory could not be brought within the joint limits".into())
}

/// A linear move: dense IK, the Cartesian ruckig law, checked for the line
/// tolerance, collisions and the joint limits; see [`super::line`].
pub fn time_line(
    robot: &Robot,
    exact: &ExactChecker,
    path: &[Vec<f64>],
    options: &TimingOptions,
    out: &mut JointTrajectory,
) -> Result<SegmentTiming, String> {
    start(out, path.first());
    let moves = path
        .windows(2)
        .any(|w| super::edge::distance(&w[0], &w[1]) > 1e-9);
    if !moves {
        return Ok(SegmentTiming {
            end_time: end_time(out),
            ..SegmentTiming::default()
        });
    }
    // Knots twice and four times as dense when clamping the spline to a
    // joint limit bent it off the line ([`super::line`]); a denser line
    // that cannot be solved leaves the last one to the final check.
    let mut refine = 1;
    let tolerance = options.cartesian.tolerance;
    let mut line = densify(robot, path, refine, tolerance)?;
    let curve = loop {
        let curve = half_steps(&line);
        if refine >= 4 || line.deviation(robot, curve.iter().cloned()) <= tolerance {
            break curve;
        }
        refine *= 2;
        match densify(robot, path, refine, tolerance) {
            Ok(denser) => line = denser,
            Err(_) => break curve,
        }
    };
    check_path(robot, exact, &curve, VALIDATION_RESOLUTION)
        .map_err(|e| format!("the timed line would collide: {e}"))?;
    let clock = std::time::Instant::now();
    let limits = scaled_limits(robot.limits(), options);
    let law = line.law(&options.cartesian)?;
    let samples = slowed_until_within(&line.spline, &law, &limits)?;
    let deviation = line.deviation(robot, samples.iter().map(|s| s.positions.clone()));
    if deviation > options.cartesian.tolerance {
        return Err(format!(
            "the TCP leaves the straight line by {:.2} mm (tolerance {:.2} mm)",
            deviation * 1e3,
            options.cartesian.tolerance * 1e3
        ));
    }
    let timing_time = clock.elapsed().as_secs_f64();
    append(out, &samples, options);
    Ok(SegmentTiming {
        end_time: end_time(out),
        timing_time,
        pieces: 1,
        ..SegmentTiming::default()
    })
}

/// The line's curve between knots at half steps (≤ 1 mm apart), for
/// collisions and the deviation from the line.
fn half_steps(line: &super::line::Line) -> Vec<Vec<f64>> {
    let n = line.knots.len() - 1;
    let mut q = Vec::new();
    (0..=2 * n)
        .map(|h| {
            line.spline.position_into(h as f64 / 2.0, &mut q);
            q.clone()
        })
        .collect()
}

/// A rest of `seconds` (rounded to whole control periods) at the current
/// end of `out`; returns the new end time.
pub fn dwell(out: &mut JointTrajectory, seconds: f64, options: &TimingOptions) -> f64 {
    let Some(last) = out.samples.last().map(|s| s.positions.clone()) else {
        return end_time(out);
    };
    let count = (seconds.max(0.0) / CONTROL_PERIOD).round() as usize;
    let samples: Vec<TrajectoryPoint> = (0..=count)
        .map(|k| rest(k as f64 * CONTROL_PERIOD, &last))
        .collect();
    append(out, &samples, options);
    end_time(out)
}

/// End time of the sampled trajectory, s.
fn end_time(out: &JointTrajectory) -> f64 {
    out.samples.len().saturating_sub(1) as f64 * CONTROL_PERIOD
}

/// Starts the sample grid at rest at `q` if it is empty.
fn start(out: &mut JointTrajectory, q: Option<&Vec<f64>>) {
    out.control_period = CONTROL_PERIOD;
    if out.samples.is_empty() {
        if let Some(q) = q {
            out.samples.push(rest(0.0, q));
            if out.points.is_empty() {
                out.points.push(rest(0.0, q));
            }
        }
    }
}

/// Appends a segment's samples (times relative to its start, the first at
/// rest where `out` ends) on the global grid, and its waypoints: the end and
/// every `sample_period`.
fn append(out: &mut JointTrajectory, samples: &[TrajectoryPoint], options: &TimingOptions) {
    start(out, samples.first().map(|s| &s.positions));
    let stride = ((options.sample_period / CONTROL_PERIOD).round() as usize).max(1);
    for (k, s) in samples.iter().enumerate().skip(1) {
        let index = out.samples.len();
        let mut p = s.clone();
        p.time = index as f64 * CONTROL_PERIOD;
        if index % stride == 0 || k + 1 == samples.len() {
            if out.points.last().is_none_or(|l| p.time > l.time + 1e-12) {
                out.points.push(p.clone());
            }
        }
        out.samples.push(p);
    }
}

/// A resting point at `q`.
pub fn rest(time: f64, q: &[f64]) -> TrajectoryPoint {
    TrajectoryPoint {
        time,
        positions: q.to_vec(),
        velocities: vec![0.0; q.len()],
        accelerations: vec![0.0; q.len()],
    }
}

/// Every limit violation of a trajectory (at most 20 messages): its 1 kHz
/// samples against position, velocity, acceleration and jerk limits (see
/// [`violations`]), and its waypoints against position, velocity and
/// acceleration limits with increasing times.
pub fn limit_violations(traj: &JointTrajectory, limits: &[JointLimits]) -> Vec<String> {
    const MAX: usize = 20;
    let mut out = Vec::new();
    if !traj.samples.is_empty() {
        out = violations(&traj.samples, limits, CONTROL_PERIOD, MAX);
        if (traj.control_period - CONTROL_PERIOD).abs() > 1e-12 {
            out.push(format!(
                "control period {} s, not {} s",
                traj.control_period, CONTROL_PERIOD
            ));
        }
    }
    let tol = 1.0 + 1e-6;
    for (i, p) in traj.points.iter().enumerate() {
        if out.len() >= MAX {
            break;
        }
        if p.positions.len() != limits.len()
            || p.velocities.len() != limits.len()
            || p.accelerations.len() != limits.len()
        {
            out.push(format!("point {i}: wrong number of joint values"));
            continue;
        }
        for (k, l) in limits.iter().enumerate() {
            if !l.contains(p.positions[k], 1e-9) {
                out.push(format!(
                    "point {i} (t = {:.3} s): joint {} at {:.4} rad outside [{}, {}] rad",
                    p.time,
                    k + 1,
                    p.positions[k],
                    l.lower,
                    l.upper
                ));
            }
            if p.velocities[k].abs() > l.velocity * tol {
                out.push(format!(
                    "point {i}: joint {} velocity {:.4} rad/s > {} rad/s",
                    k + 1,
                    p.velocities[k],
                    l.velocity
                ));
            }
            if p.accelerations[k].abs() > l.acceleration * tol {
                out.push(format!(
                    "point {i}: joint {} acceleration {:.4} rad/s² > {} rad/s²",
                    k + 1,
                    p.accelerations[k],
                    l.acceleration
                ));
            }
        }
        if i > 0 && !(p.time > traj.points[i - 1].time) {
            out.push(format!("point {i}: time does not increase"));
        }
    }
    out
}
