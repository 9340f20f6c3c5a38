//! Sampling a path under a time law at the control rate, and the checker
//! every sampled trajectory must pass.
//!
//! A sample at time t is q(u(t)) with q̇ = q′u̇ and q̈ = q″u̇² + q′ü (exact,
//! from the spline and the law). Jerk is what a 1 kHz controller sees: the
//! change of acceleration between consecutive samples over the period. A
//! jump in acceleration therefore shows up as a jerk violation, so the jerk
//! check is also the continuity check.

use super::profile::Law;
use super::spline::BSpline;
use super::trajectory::TrajectoryPoint;
use crate::robot::JointLimits;

pub use super::trajectory::CONTROL_PERIOD;

/// Relative tolerance of the limit checks (floating-point slack only).
const TOLERANCE: f64 = 1e-6;

/// Samples at t = 0, dt, …, ⌈duration / dt⌉·dt (times relative to the law's
/// start; past its end the law is at rest at its end).
pub fn sample(path: &BSpline, law: &dyn Law, dt: f64) -> Vec<TrajectoryPoint> {
    let count = (law.duration() / dt - 1e-9).ceil().max(0.0) as usize;
    (0..=count)
        .map(|k| {
            let t = k as f64 * dt;
            let (u, ud, udd) = law.at(t);
            let p = path.eval(u);
            TrajectoryPoint {
                time: t,
                velocities: p.dq.iter().map(|d| d * ud).collect(),
                accelerations: p
                    .dq
                    .iter()
                    .zip(&p.ddq)
                    .map(|(d, dd)| dd * ud * ud + d * udd)
                    .collect(),
                positions: p.q,
            }
        })
        .collect()
}

/// The largest ratio of |velocity|, |acceleration| and |jerk| to its limit
/// over evenly spaced samples (jerk by differences over `dt`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Peaks {
    pub velocity: f64,
    pub acceleration: f64,
    pub jerk: f64,
}

impl Peaks {
    /// Whether every ratio is within 1 (with floating-point slack).
    pub fn within(&self) -> bool {
        self.velocity <= 1.0 + TOLERANCE
            && self.acceleration <= 1.0 + TOLERANCE
            && self.jerk <= 1.0 + TOLERANCE
    }

    /// The slowdown k ≥ 1 that brings every ratio within 1 when the law is
    /// stretched by it (velocity ÷ k, acceleration ÷ k², jerk ÷ k³).
    pub fn stretch(&self) -> f64 {
        self.velocity
            .max(self.acceleration.sqrt())
            .max(self.jerk.cbrt())
            .max(1.0)
    }
}

/// [`Peaks`] of `samples` against `limits`.
pub fn peaks(samples: &[TrajectoryPoint], limits: &[JointLimits], dt: f64) -> Peaks {
    let mut p = Peaks::default();
    for (i, s) in samples.iter().enumerate() {
        for (k, l) in limits.iter().enumerate() {
            p.velocity = p.velocity.max(s.velocities[k].abs() / l.velocity);
            p.acceleration = p
                .acceleration
                .max(s.accelerations[k].abs() / l.acceleration);
            if i > 0 {
                let jerk = (s.accelerations[k] - samples[i - 1].accelerations[k]) / dt;
                p.jerk = p.jerk.max(jerk.abs() / l.jerk);
            }
        }
    }
    p
}

/// Every violation in a trajectory sampled every `dt`: positions within
/// limits, velocity, acceleration and jerk (by differences, so also any
/// acceleration jump) within limits, evenly spaced times, and positions
/// consistent with the velocities (the mean velocity over a period within
/// the limit). At most `max` messages.
pub fn violations(
    samples: &[TrajectoryPoint],
    limits: &[JointLimits],
    dt: f64,
    max: usize,
) -> Vec<String> {
    let mut out = Vec::new();
    let report = |out: &mut Vec<String>, m: String| {
        if out.len() < max {
            out.push(m);
        }
    };
    for (i, s) in samples.iter().enumerate() {
        if s.positions.len() != limits.len()
            || s.velocities.len() != limits.len()
            || s.accelerations.len() != limits.len()
        {
            report(
                &mut out,
                format!("sample {i}: wrong number of joint values"),
            );
            continue;
        }
        if (s.time - i as f64 * dt).abs() > 1e-9 {
            report(
                &mut out,
                format!(
                    "sample {i}: at {:.6} s, not {:.3} s (1 kHz grid)",
                    s.time,
                    i as f64 * dt
                ),
            );
        }
        let prev = i
            .checked_sub(1)
            .map(|j| &samples[j])
            .filter(|p| p.positions.len() == limits.len());
        for (k, l) in limits.iter().enumerate() {
            let tol = 1.0 + TOLERANCE;
            if !l.contains(s.positions[k], 1e-9) {
                report(
                    &mut out,
                    format!(
                        "sample {i} (t = {:.3} s): joint {} at {:.4} rad outside [{}, {}] rad",
                        s.time,
                        k + 1,
                        s.positions[k],
                        l.lower,
                        l.upper
                    ),
                );
            }
            if s.velocities[k].abs() > l.velocity * tol {
                report(
                    &mut out,
                    format!(
                        "sample {i} (t = {:.3} s): joint {} velocity {:.4} rad/s > {} rad/s",
                        s.time,
                        k + 1,
                        s.velocities[k],
                        l.velocity
                    ),
                );
            }
            if s.accelerations[k].abs() > l.acceleration * tol {
                report(
                    &mut out,
                    format!(
                        "sample {i} (t = {:.3} s): joint {} acceleration {:.4} rad/s² > {} rad/s²",
                        s.time,
                        k + 1,
                        s.accelerations[k],
                        l.acceleration
                    ),
                );
            }
            if let Some(p) = prev {
                let jerk = (s.accelerations[k] - p.accelerations[k]) / dt;
                if jerk.abs() > l.jerk * tol {
                    report(
                        &mut out,
                        format!(
                            "samples {}–{i} (t = {:.3} s): joint {} jerk {:.0} rad/s³ > {} rad/s³",
                            i - 1,
                            s.time,
                            k + 1,
                            jerk,
                            l.jerk
                        ),
                    );
                }
                let mean_v = (s.positions[k] - p.positions[k]) / dt;
                if mean_v.abs() > l.velocity * tol {
                    report(&mut out, format!("samples {}–{i} (t = {:.3} s): joint {} moves at {:.4} rad/s on average > {} rad/s", i - 1, s.time, k + 1, mean_v, l.velocity));
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::jerk::{rest_to_rest, Limits1};

    fn limits() -> Vec<JointLimits> {
        vec![
            JointLimits {
                lower: -3.0,
                upper: 3.0,
                velocity: 2.0,
                acceleration: 10.0,
                jerk: 5000.0,
            };
            2
        ]
    }

    fn samples() -> Vec<TrajectoryPoint> {
        let path = BSpline::through(&[vec![0.0, 0.0], vec![0.5, 0.2], vec![1.0, 0.0]]).unwrap();
        let law = rest_to_rest(
            path.end(),
            &Limits1 {
                velocity: 1.0,
                acceleration: 5.0,
                jerk: 200.0,
            },
        )
        .unwrap();
        sample(&path, &law, CONTROL_PERIOD)
    }

    #[test]
    fn a_jerk_limited_sampling_passes_and_ends_at_rest() {
        let s = samples();
        assert!(
            violations(&s, &limits(), CONTROL_PERIOD, 5).is_empty(),
            "{:?}",
            violations(&s, &limits(), CONTROL_PERIOD, 5)
        );
        let last = s.last().unwrap();
        assert!((last.positions[0] - 1.0).abs() < 1e-9);
        assert!(last
            .velocities
            .iter()
            .chain(&last.accelerations)
            .all(|v| v.abs() < 1e-9));
        assert!(peaks(&s, &limits(), CONTROL_PERIOD).within());
    }

    #[test]
    fn the_checker_catches_each_kind_of_violation() {
        let base = samples();
        let mid = base.len() / 2;
        let cases: [(&str, fn(&mut TrajectoryPoint)); 4] = [
            ("outside", |p| p.positions[0] = 3.5),
            ("velocity", |p| p.velocities[1] = 2.5),
            ("acceleration", |p| p.accelerations[0] = 11.0),
            // A 6 rad/s² step within one period is a 6000 rad/s³ jerk.
            ("jerk", |p| p.accelerations[1] += 6.0),
        ];
        for (what, break_it) in cases {
            let mut s = base.clone();
            break_it(&mut s[mid]);
            let v = violations(&s, &limits(), CONTROL_PERIOD, 10);
            assert!(v.iter().any(|m| m.contains(what)), "{what}: {v:?}");
        }
        let mut s = base.clone();
        s[mid].time += 0.0005;
        assert!(!violations(&s, &limits(), CONTROL_PERIOD, 10).is_empty());
    }
}
