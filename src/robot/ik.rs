//! Inverse kinematics of the TCP: the solution nearest a seed, within the
//! joint limits.
//!
//! For a model with the Panda's geometry the analytic solver
//! ([`super::panda_ik`]) runs first, sweeping the free angle q7 outward from
//! the seed's q7 in steps of [`IkOptions::q7_step`]; the first q7 with a
//! solution gives the one nearest the seed. Otherwise (any URDF), or if that
//! fails, damped least squares with clamping to the limits runs from the seed
//! and then from deterministic random restarts. A failure reports the
//! position and orientation error of the closest configuration found.

use super::chain::MAX_JOINTS;
use super::error::{IkError, IkFailure};
use super::kinematics::{pose_error, Frames};
use super::model::Robot;
use super::panda_ik;
use super::rng::Rng;
use nalgebra::{Isometry3, Matrix6, Vector6};

/// Tolerances and effort of an IK query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkOptions {
    /// Accepted position error, metres.
    pub position_tolerance: f64,
    /// Accepted orientation error, radians.
    pub orientation_tolerance: f64,
    /// Random restarts of the numerical solver after the seed.
    pub restarts: usize,
    /// Iterations per numerical attempt.
    pub iterations: usize,
    /// Step of the q7 sweep of the analytic Panda solver, radians.
    pub q7_step: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            position_tolerance: 1e-5,
            orientation_tolerance: 1e-4,
            restarts: 24,
            iterations: 60,
            q7_step: 0.02,
        }
    }
}

impl Robot {
    /// The joint configuration nearest `seed` whose TCP is at `target`,
    /// within the joint limits, with [`IkOptions::default`].
    ///
    /// `seed` must have [`Robot::dof`] entries (missing ones count as 0).
    pub fn ik_tcp(&self, target: &Isometry3<f64>, seed: &[f64]) -> Result<Vec<f64>, IkError> {
        self.ik_tcp_with(target, seed, &IkOptions::default())
    }

    /// [`Robot::ik_tcp`] with explicit options.
    pub fn ik_tcp_with(
        &self,
        target: &Isometry3<f64>,
        seed: &[f64],
        options: &IkOptions,
    ) -> Result<Vec<f64>, IkError> {
        let finite = target
            .translation
            .vector
            .iter()
            .chain(target.rotation.coords.iter())
            .all(|v| v.is_finite());
        if !finite {
            return Err(IkError {
                failure: IkFailure::Position,
                position_error: f64::INFINITY,
                orientation_error: f64::INFINITY,
                closest: seed.to_vec(),
            });
        }
        let seed = self.clamped_seed(seed);
        if self.has_analytic_ik() {
            if let Some(q) = self.ik_panda(target, &seed, options) {
                return Ok(q);
            }
        }
        self.ik_numeric(target, &seed, options)
    }

    /// Damped least squares from `seed` only (no analytic solver, no
    /// restarts): the solution continuous with `seed` when the target is
    /// close to `seed`'s TCP, as a Cartesian line needs.
    pub fn ik_tcp_local(&self, target: &Isometry3<f64>, seed: &[f64]) -> Result<Vec<f64>, IkError> {
        let options = IkOptions {
            restarts: 0,
            ..IkOptions::default()
        };
        self.ik_numeric(target, &self.clamped_seed(seed), &options)
    }

    /// `seed` with [`Robot::dof`] entries (missing ones 0), within the limits.
    fn clamped_seed(&self, seed: &[f64]) -> Vec<f64> {
        (0..self.dof())
            .map(|i| self.limits[i].clamp(seed.get(i).copied().unwrap_or(0.0)))
            .collect()
    }

    /// Analytic Panda IK: q7 swept outward from the seed's q7.
    fn ik_panda(
        &self,
        target: &Isometry3<f64>,
        seed: &[f64],
        options: &IkOptions,
    ) -> Option<Vec<f64>> {
        let bounds = panda_ik::bounds_of(self)?;
        let (lo, hi) = (bounds.lower[6], bounds.upper[6]);
        let start = seed[6].clamp(lo, hi);
        let steps = ((hi - lo) / options.q7_step).ceil() as i64 + 1;
        for k in 0..=steps {
            for q7 in [
                start + k as f64 * options.q7_step,
                start - k as f64 * options.q7_step,
            ] {
                if !(lo..=hi).contains(&q7) || (k == 0 && q7 != start) {
                    continue;
                }
                let mut best: Option<(f64, [f64; 7])> = None;
                for s in panda_ik::solve(target, q7, &bounds, seed[0])
                    .into_iter()
                    .flatten()
                {
                    let (dp, dr) = pose_error(target, &self.fk_tcp(&s));
                    if dp > options.position_tolerance || dr > options.orientation_tolerance {
                        continue; // numerically degenerate branch
                    }
                    let d: f64 = s.iter().zip(seed).map(|(a, b)| (a - b) * (a - b)).sum();
                    if best.is_none_or(|(bd, _)| d < bd) {
                        best = Some((d, s));
                    }
                }
                if let Some((_, s)) = best {
                    return Some(s.to_vec());
                }
            }
        }
        None
    }

    /// Damped least squares from the seed, then from random restarts.
    fn ik_numeric(
        &self,
        target: &Isometry3<f64>,
        seed: &[f64],
        options: &IkOptions,
    ) -> Result<Vec<f64>, IkError> {
        let n = self.dof();
        let mut frames = Frames::default();
        let mut columns = [Vector6::zeros(); MAX_JOINTS];
        let mut rng = Rng::new(hash_pose(target));
        let mut best: Option<(f64, f64, Vec<f64>)> = None;
        let mut q = seed.to_vec();
        for attempt in 0..=options.restarts {
            if attempt > 0 {
                for (i, v) in q.iter_mut().enumerate() {
                    *v = rng.range(self.limits[i].lower, self.limits[i].upper);
                }
            }
            let (dp, dr) = self.dls(target, &mut q, options, &mut frames, &mut columns[..n]);
            if dp <= options.position_tolerance && dr <= options.orientation_tolerance {
                return Ok(q);
            }
            // Rank attempts by position first (1 mm ≙ 1°·~0.06).
            let score = dp + 0.05 * dr;
            if best
                .as_ref()
                .is_none_or(|(bp, br, _)| score < bp + 0.05 * br)
            {
                best = Some((dp, dr, q.clone()));
            }
        }
        let (position_error, orientation_error, closest) =
            best.unwrap_or((f64::INFINITY, f64::INFINITY, seed.to_vec()));
        Err(IkError {
            failure: if position_error > options.position_tolerance {
                IkFailure::Position
            } else {
                IkFailure::Orientation
            },
            position_error,
            orientation_error,
            closest,
        })
    }

    /// Runs damped least squares on `q` in place; returns the final errors.
    fn dls(
        &self,
        target: &Isometry3<f64>,
        q: &mut [f64],
        options: &IkOptions,
        frames: &mut Frames,
        columns: &mut [Vector6<f64>],
    ) -> (f64, f64) {
        let mut errors = (f64::INFINITY, f64::INFINITY);
        for _ in 0..options.iterations {
            let tcp = self.jacobian_tcp_into(q, frames, columns);
            let ep = target.translation.vector - tcp.translation.vector;
            let er = (target.rotation * tcp.rotation.inverse()).scaled_axis();
            errors = (ep.norm(), er.norm());
            if errors.0 <= options.position_tolerance && errors.1 <= options.orientation_tolerance {
                return errors;
            }
            let e = Vector6::new(ep.x, ep.y, ep.z, er.x, er.y, er.z);
            let mut jjt = Matrix6::zeros();
            for c in columns.iter() {
                jjt += c * c.transpose();
            }
            let damping = 1e-4 + 1e-2 * e.norm_squared();
            for i in 0..6 {
                jjt[(i, i)] += damping;
            }
            let Some(chol) = jjt.cholesky() else { break };
            let y = chol.solve(&e);
            let mut step_norm = 0.0f64;
            for c in columns.iter() {
                step_norm = step_norm.max(c.dot(&y).abs());
            }
            // Trust region: at most 0.4 rad (or m) per joint per iteration.
            let scale = if step_norm > 0.4 {
                0.4 / step_norm
            } else {
                1.0
            };
            for (k, c) in columns.iter().enumerate() {
                q[k] = self.limits[k].clamp(q[k] + scale * c.dot(&y));
            }
        }
        let _ = errors;
        pose_error(target, &self.fk_tcp(q))
    }
}

/// A seed for restarts derived from the target, so a query is reproducible.
fn hash_pose(pose: &Isometry3<f64>) -> u64 {
    let v = pose.translation.vector;
    let r = pose.rotation.coords;
    [v.x, v.y, v.z, r.x, r.y, r.z, r.w]
        .iter()
        .fold(0xcbf2_9ce4_8422_2325u64, |h, x| {
            (h ^ x.to_bits()).wrapping_mul(0x0100_0000_01b3)
        })
}
