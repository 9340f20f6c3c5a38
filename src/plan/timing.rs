//! Time parameterisation: synchronised trapezoidal profiles, rest to rest
//! on every straight segment of a joint-space path.
//!
//! On a segment Δ every joint follows q(t) = q₀ + Δ·s(t) with one scalar
//! profile s: 0 → 1. Its speed and acceleration limits are the tightest over
//! joints, ṡ ≤ min vᵢ/|Δᵢ| and s̈ ≤ min aᵢ/|Δᵢ|, so every joint respects its
//! velocity and acceleration limit exactly and all joints start and stop
//! together (time-optimal for the straight segment). The arm stops at each
//! vertex, which keeps the path exact; simplification keeps vertices few.
//! Jerk is not limited (the profile's acceleration steps).

use super::trajectory::{JointTrajectory, TrajectoryPoint};
use crate::robot::JointLimits;

/// How the trajectory is timed and sampled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimingOptions {
    /// Fraction of each velocity limit used (0, 1].
    pub velocity_scale: f64,
    /// Fraction of each acceleration limit used (0, 1].
    pub acceleration_scale: f64,
    /// Longest time between two output samples, seconds.
    pub sample_period: f64,
}

impl Default for TimingOptions {
    fn default() -> Self {
        TimingOptions {
            velocity_scale: 1.0,
            acceleration_scale: 1.0,
            sample_period: 0.02,
        }
    }
}

/// The scalar profile of one segment.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Profile {
    /// Duration of the acceleration (and deceleration) phase, s.
    ta: f64,
    /// Cruise duration, s.
    tc: f64,
    /// Peak ṡ (1/s) and s̈ (1/s²).
    peak: f64,
    accel: f64,
}

impl Profile {
    fn new(delta: &[f64], limits: &[JointLimits], options: &TimingOptions) -> Option<Profile> {
        let mut vmax = f64::INFINITY;
        let mut amax = f64::INFINITY;
        for (d, l) in delta.iter().zip(limits) {
            if d.abs() > 1e-12 {
                vmax = vmax.min(l.velocity * options.velocity_scale / d.abs());
                amax = amax.min(l.acceleration * options.acceleration_scale / d.abs());
            }
        }
        if !vmax.is_finite() {
            return None; // no motion
        }
        let ta = vmax / amax;
        if vmax * ta >= 1.0 {
            let ta = (1.0 / amax).sqrt();
            Some(Profile {
                ta,
                tc: 0.0,
                peak: amax * ta,
                accel: amax,
            })
        } else {
            Some(Profile {
                ta,
                tc: (1.0 - vmax * ta) / vmax,
                peak: vmax,
                accel: amax,
            })
        }
    }

    fn duration(&self) -> f64 {
        2.0 * self.ta + self.tc
    }

    /// (s, ṡ, s̈) at time t.
    fn at(&self, t: f64) -> (f64, f64, f64) {
        let t = t.clamp(0.0, self.duration());
        if t < self.ta {
            (0.5 * self.accel * t * t, self.accel * t, self.accel)
        } else if t < self.ta + self.tc {
            let s1 = 0.5 * self.accel * self.ta * self.ta;
            (s1 + self.peak * (t - self.ta), self.peak, 0.0)
        } else if t < self.duration() {
            let r = self.duration() - t;
            (1.0 - 0.5 * self.accel * r * r, self.accel * r, -self.accel)
        } else {
            (1.0, 0.0, 0.0)
        }
    }
}

/// Times a path (vertices, rest at each) into a trajectory starting at
/// `start_time`; appends its points to `out` (skipping a duplicate first
/// point when `out` already ends there). Returns the end time.
pub fn time_path(
    path: &[Vec<f64>],
    limits: &[JointLimits],
    options: &TimingOptions,
    start_time: f64,
    out: &mut JointTrajectory,
) -> f64 {
    let dof = limits.len();
    let mut time = start_time;
    let push = |out: &mut JointTrajectory, point: TrajectoryPoint| {
        if let Some(last) = out.points.last() {
            if (last.time - point.time).abs() < 1e-12 {
                return;
            }
        }
        out.points.push(point);
    };
    if let Some(first) = path.first() {
        push(out, rest(time, first));
    }
    for w in path.windows(2) {
        let delta: Vec<f64> = w[0].iter().zip(&w[1]).map(|(a, b)| b - a).collect();
        let Some(profile) = Profile::new(&delta, limits, options) else {
            continue;
        };
        let duration = profile.duration();
        // Samples: phase boundaries plus a grid no coarser than the period.
        let mut times = vec![profile.ta, profile.ta + profile.tc, duration];
        let n = (duration / options.sample_period).ceil() as usize;
        times.extend((1..n).map(|k| duration * k as f64 / n as f64));
        times.sort_by(f64::total_cmp);
        times.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        for t in times {
            let (s, sd, sdd) = profile.at(t);
            let mut p = TrajectoryPoint {
                time: time + t,
                positions: vec![0.0; dof],
                velocities: vec![0.0; dof],
                accelerations: vec![0.0; dof],
            };
            for k in 0..dof {
                p.positions[k] = w[0][k] + delta[k] * s;
                p.velocities[k] = delta[k] * sd;
                p.accelerations[k] = delta[k] * sdd;
            }
            if (t - duration).abs() < 1e-12 {
                p.positions.clone_from(&w[1]);
                p.velocities.iter_mut().for_each(|v| *v = 0.0);
                p.accelerations.iter_mut().for_each(|v| *v = 0.0);
            }
            push(out, p);
        }
        time += duration;
    }
    time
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

/// Every limit violation of a trajectory: positions within [lower, upper],
/// |velocity| and |acceleration| within their limits (relative tolerance
/// 1e-6), times increasing, and velocities consistent with the positions
/// (the mean velocity between samples never exceeds the limit).
pub fn limit_violations(traj: &JointTrajectory, limits: &[JointLimits]) -> Vec<String> {
    let mut out = Vec::new();
    let tol = 1e-6;
    for (i, p) in traj.points.iter().enumerate() {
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
                    "point {i} (t = {:.3} s): joint {k} at {:.4} rad outside [{}, {}]",
                    p.time, p.positions[k], l.lower, l.upper
                ));
            }
            if p.velocities[k].abs() > l.velocity * (1.0 + tol) {
                out.push(format!(
                    "point {i}: joint {k} velocity {:.4} > {}",
                    p.velocities[k], l.velocity
                ));
            }
            if p.accelerations[k].abs() > l.acceleration * (1.0 + tol) {
                out.push(format!(
                    "point {i}: joint {k} acceleration {:.4} > {}",
                    p.accelerations[k], l.acceleration
                ));
            }
        }
        if i > 0 {
            let prev = &traj.points[i - 1];
            let dt = p.time - prev.time;
            if !(dt > 0.0) {
                if p.positions != prev.positions {
                    out.push(format!("point {i}: time does not increase"));
                }
                continue;
            }
            for (k, l) in limits.iter().enumerate() {
                let mean_v = (p.positions[k] - prev.positions[k]) / dt;
                if mean_v.abs() > l.velocity * (1.0 + tol) {
                    out.push(format!(
                        "points {}–{i}: joint {k} moves at {:.4} rad/s on average > {}",
                        i - 1,
                        mean_v,
                        l.velocity
                    ));
                }
                let mean_a = (p.velocities[k] - prev.velocities[k]) / dt;
                if mean_a.abs() > l.acceleration * (1.0 + tol) {
                    out.push(format!(
                        "points {}–{i}: joint {k} accelerates at {:.4} rad/s² > {}",
                        i - 1,
                        mean_a,
                        l.acceleration
                    ));
                }
            }
        }
    }
    out
}
