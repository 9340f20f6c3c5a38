//! The numerical core: an augmented-Lagrangian method whose inner problems
//! are solved by Levenberg–Marquardt on the twist manifold.
//!
//! All residual rows are measured in units of their tolerance (1 mm, 0.5°),
//! which makes lengths and angles commensurate. The inner objective is
//!
//! ```text
//! ½ Σ_soft w·r² + ½ Σ_hard,eq ρ(h + λ/ρ)² + ½ Σ_hard,≤ ρ·max(0, g + λ/ρ)² + ½ μ²·(|Δt|/1mm)² + ½ μ²·(|Δθ|/0.5°)²
//! ```
//!
//! The last two terms are the smallest-motion regulariser: a weighted twist
//! norm of the whole motion from the start, with the characteristic length
//! ℓ = 1 mm / 0.5° ≈ 11.5 cm (a turn that moves a point ℓ away by 1 mm costs
//! as much as a 1 mm shift). With μ = 10⁻² it only decides what the
//! constraints leave free: hard constraints are enforced exactly by the
//! multipliers, and a soft constraint is biased by about μ²·|Δt| (3 µm for a
//! 30 cm motion).
//!
//! Inner loop: Gauss–Newton steps `(JᵀJ + μ_lm·D)δ = −Jᵀz` with `D` the
//! diagonal of `JᵀJ`, accepted by the ratio of actual to predicted decrease;
//! the damping (an implicit trust radius) shrinks by `max(1/3, 1 − (2ρ−1)³)`
//! after a good step and doubles with growing factor after a rejected one
//! (Nielsen's update). A trial step the model mispredicts gets a
//! second-order correction that puts the active hard rows back on their
//! linear prediction, so steps can
//! slide along curved constraints. The inner loop stops when a nearly
//! undamped step promises less than 10⁻⁴ (tolerance units²). Outer loop:
//! first-order multiplier updates, penalty ×10 when the violation did not
//! drop by a factor 4; done when every hard row is within 10⁻³ of its
//! tolerance.

use super::motion::{inverse_left_jacobian, PivotMotion};
use crate::ir::num::Dual;
use crate::ir::{LossGraph, RowKind, Value};
use nalgebra::{Matrix6, Vector6};

/// Weight of the smallest-motion regulariser (see the module docs).
pub const MOTION_WEIGHT: f64 = 1e-2;

/// How one row enters the objective.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Role {
    Soft {
        sqrt_weight: f64,
    },
    Hard,
    /// Not part of this solve (used by conflict search).
    Ignored,
}

/// One residual row, scaled to tolerance units.
#[derive(Clone, Copy, Debug)]
pub struct Term {
    pub row: usize,
    pub inv_tolerance: f64,
    pub kind: RowKind,
    pub role: Role,
}

/// Limits of one solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    pub max_inner: usize,
    pub max_outer: usize,
    /// Hard rows count as satisfied below this violation, in tolerance units.
    pub feasibility: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_inner: 60,
            max_outer: 25,
            feasibility: 1e-3,
        }
    }
}

/// What one solve returned.
#[derive(Clone, Copy, Debug)]
pub struct Solution {
    pub motion: PivotMotion,
    /// Accepted plus rejected LM iterations, over all outer iterations.
    pub iterations: usize,
    /// Largest hard-row violation, in tolerance units.
    pub hard_violation: f64,
    /// Soft cost plus regulariser at the solution.
    pub cost: f64,
}

/// Reusable buffers and the problem definition.
pub struct Solver<'a> {
    loss: &'a LossGraph,
    terms: Vec<Term>,
    multipliers: Vec<f64>,
    penalty: f64,
    duals: Vec<Value<Dual>>,
    values: Vec<Value<f64>>,
    /// Active hard rows at the last linearisation: row, value and gradient
    /// (tolerance units), for the second-order correction.
    hard_rows: Vec<(usize, f64, Vector6<f64>)>,
    /// Where the regulariser measures motion from: `None` is the identity
    /// (the pose block's start); see [`Solver::solve_anchored`].
    anchor: Option<PivotMotion>,
}

impl<'a> Solver<'a> {
    pub fn new(loss: &'a LossGraph, terms: Vec<Term>) -> Self {
        let n = terms.len();
        Solver {
            loss,
            terms,
            multipliers: vec![0.0; n],
            penalty: 10.0,
            duals: Vec::with_capacity(loss.graph.len()),
            values: Vec::with_capacity(loss.graph.len()),
            hard_rows: Vec::new(),
            anchor: None,
        }
    }

    fn has_hard(&self) -> bool {
        self.terms.iter().any(|t| t.role == Role::Hard)
    }

    /// `(a, b)` so that the row's residual is `a·s + b` where active.
    fn affine(&self, i: usize, s: f64) -> Option<(f64, f64)> {
        let term = &self.terms[i];
        let (a, b) = match term.role {
            Role::Ignored => return None,
            Role::Soft { sqrt_weight } => (sqrt_weight, 0.0),
            Role::Hard => {
                let rho = self.penalty.sqrt();
                (rho, self.multipliers[i] / rho)
            }
        };
        match term.kind {
            RowKind::Eq => Some((a, b)),
            RowKind::Le if a * s + b > 0.0 => Some((a, b)),
            RowKind::Le => None,
        }
    }

    /// The motion the regulariser penalises: `motion` itself, or its
    /// difference from the anchor (`R·R_a⁻¹`, `t − t_a`), whose derivative
    /// under a left twist has the same form.
    fn relative(&self, motion: &PivotMotion) -> PivotMotion {
        match &self.anchor {
            None => *motion,
            Some(a) => PivotMotion {
                pivot: motion.pivot,
                rotation: motion.rotation * a.rotation.inverse(),
                translation: motion.translation - a.translation,
            },
        }
    }

    fn regulariser(&self, motion: &PivotMotion) -> Vector6<f64> {
        let motion = self.relative(motion);
        let theta = motion.rotation_vector() / crate::ir::lower::ANGLE_TOLERANCE;
        let t = motion.translation / crate::ir::lower::LENGTH_TOLERANCE;
        MOTION_WEIGHT * Vector6::new(theta.x, theta.y, theta.z, t.x, t.y, t.z)
    }

    /// The inner objective at `motion`.
    pub fn cost(&mut self, motion: &PivotMotion) -> f64 {
        self.loss.graph.eval(&motion.leaf_pose(), &mut self.values);
        let mut cost = 0.5 * self.regulariser(motion).norm_squared();
        for i in 0..self.terms.len() {
            let term = self.terms[i];
            let s =
                self.values[self.loss.rows[term.row].node.index()].scalar() * term.inv_tolerance;
            if let Some((a, b)) = self.affine(i, s) {
                let z = a * s + b;
                cost += 0.5 * z * z;
            }
        }
        cost
    }

    /// Objective, gradient `Jᵀz` and Gauss–Newton matrix `JᵀJ` at `motion`.
    fn linearise(&mut self, motion: &PivotMotion) -> (f64, Vector6<f64>, Matrix6<f64>) {
        self.loss.graph.eval(&motion.leaf_pose(), &mut self.duals);
        let mut jtj = Matrix6::zeros();
        let mut jtz = Vector6::zeros();
        let reg = self.regulariser(motion);
        let mut cost = 0.5 * reg.norm_squared();
        // Regulariser Jacobian: ∂θ/∂ω = J_l⁻¹(θ), ∂t/∂v = I.
        let jl = inverse_left_jacobian(&self.relative(motion).rotation_vector());
        let mut jreg = Matrix6::zeros();
        let rot_scale = MOTION_WEIGHT / crate::ir::lower::ANGLE_TOLERANCE;
        let len_scale = MOTION_WEIGHT / crate::ir::lower::LENGTH_TOLERANCE;
        jreg.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(jl * rot_scale));
        jreg.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(nalgebra::Matrix3::identity() * len_scale));
        jtj += jreg.transpose() * jreg;
        jtz += jreg.transpose() * reg;
        self.hard_rows.clear();
        for i in 0..self.terms.len() {
            let term = self.terms[i];
            let d = self.duals[self.loss.rows[term.row].node.index()].scalar();
            let s = d.v * term.inv_tolerance;
            if let Some((a, b)) = self.affine(i, s) {
                let z = a * s + b;
                cost += 0.5 * z * z;
                let unscaled = Vector6::from(d.d) * term.inv_tolerance;
                let g = unscaled * a;
                jtj += g * g.transpose();
                jtz += g * z;
                if term.role == Role::Hard {
                    self.hard_rows.push((i, s, unscaled));
                }
            }
        }
        (cost, jtz, jtj)
    }

    /// The second-order correction of a step: the smallest twist that puts
    /// the active hard rows back on their linear prediction `s + g·δ`, so a
    /// step along the curved constraint manifold is not rejected for its
    /// second-order violation (the Maratos effect). Without it, steps that
    /// slide along the constraints to reduce the motion stay tiny.
    fn second_order_correction(
        &mut self,
        trial: &PivotMotion,
        step: &Vector6<f64>,
    ) -> Option<PivotMotion> {
        if self.hard_rows.is_empty() {
            return None;
        }
        self.loss.graph.eval(&trial.leaf_pose(), &mut self.duals);
        let mut a = Matrix6::zeros();
        let mut b = Vector6::zeros();
        for &(i, s, g) in &self.hard_rows {
            let term = self.terms[i];
            let d = self.duals[self.loss.rows[term.row].node.index()].scalar();
            let now = d.v * term.inv_tolerance;
            let gt = Vector6::from(d.d) * term.inv_tolerance;
            let predicted = s + g.dot(step);
            a += gt * gt.transpose();
            b += gt * (predicted - now);
        }
        let scale = (0..6).map(|k| a[(k, k)]).fold(0.0, f64::max);
        if scale <= 0.0 {
            return None;
        }
        for k in 0..6 {
            a[(k, k)] += 1e-9 * scale;
        }
        let dc = a.cholesky()?.solve(&b);
        Some(trial.step(&[dc[0], dc[1], dc[2], dc[3], dc[4], dc[5]]))
    }

    /// Levenberg–Marquardt on the current inner objective.
    fn inner(
        &mut self,
        mut motion: PivotMotion,
        limits: &Limits,
        iterations: &mut usize,
    ) -> PivotMotion {
        let (mut cost, mut grad, mut jtj) = self.linearise(&motion);
        let mut damping = 1e-3;
        let mut growth = 2.0;
        for _ in 0..limits.max_inner {
            if grad.amax() < 1e-10 * (1.0 + cost) {
                break;
            }
            *iterations += 1;
            let mut a = jtj;
            for i in 0..6 {
                a[(i, i)] += damping * jtj[(i, i)].max(1e-9);
            }
            let Some(chol) = a.cholesky() else {
                damping *= growth;
                growth *= 2.0;
                continue;
            };
            let step = chol.solve(&-grad);
            let predicted = -(step.dot(&grad) + 0.5 * step.dot(&(jtj * step)));
            // Converged: a nearly undamped Gauss–Newton step, the minimiser
            // of the model, promises less than 10⁻⁴ in tolerance units², so
            // no residual can still change by more than ~1% of its tolerance.
            // This also ends the drift along flat valleys of the motion
            // regulariser, where the smallest motion is not unique.
            if predicted <= 1e-4 && damping <= 1e-2 || predicted <= 1e-12 * cost {
                break;
            }
            let mut trial = motion.step(&[step[0], step[1], step[2], step[3], step[4], step[5]]);
            let mut trial_cost = self.cost(&trial);
            // Correct only steps the model mispredicts (ratio below ½).
            if cost - trial_cost < 0.5 * predicted {
                if let Some(corrected) = self.second_order_correction(&trial, &step) {
                    let corrected_cost = self.cost(&corrected);
                    if corrected_cost < trial_cost {
                        (trial, trial_cost) = (corrected, corrected_cost);
                    }
                }
            }
            let actual = cost - trial_cost;
            let ratio = if predicted > 0.0 {
                actual / predicted
            } else {
                -1.0
            };
            if ratio > 0.0 {
                motion = trial;
                damping *= (1.0 - (2.0 * ratio - 1.0).powi(3)).max(1.0 / 3.0);
                growth = 2.0;
                let converged = actual <= 1e-7 * cost || step.amax() < 1e-9;
                (cost, grad, jtj) = self.linearise(&motion);
                if converged {
                    break;
                }
            } else {
                damping *= growth;
                growth *= 2.0;
                if step.amax() < 1e-12 {
                    break;
                }
            }
        }
        motion
    }

    /// Largest hard violation (tolerance units) at the last evaluated point.
    fn hard_violation(&mut self, motion: &PivotMotion) -> f64 {
        self.loss.graph.eval(&motion.leaf_pose(), &mut self.values);
        let mut worst: f64 = 0.0;
        for term in &self.terms {
            if term.role != Role::Hard {
                continue;
            }
            let s =
                self.values[self.loss.rows[term.row].node.index()].scalar() * term.inv_tolerance;
            let v = match term.kind {
                RowKind::Eq => s.abs(),
                RowKind::Le => s.max(0.0),
            };
            worst = worst.max(v);
        }
        worst
    }

    /// Solves from `start`, with the smallest-motion regulariser measured
    /// from the pose block's start (the identity motion).
    pub fn solve(&mut self, start: PivotMotion, limits: &Limits) -> Solution {
        self.anchor = None;
        self.solve_from(start, limits)
    }

    /// Solves from `start`, with the regulariser measuring the motion from
    /// `anchor` instead: "the smallest change of the anchored pose". Used
    /// for starts that deliberately turn the gripper, which the plain
    /// regulariser would turn back where the constraints leave it free.
    /// The reported `cost` is then measured from `anchor` too.
    pub fn solve_anchored(
        &mut self,
        start: PivotMotion,
        anchor: PivotMotion,
        limits: &Limits,
    ) -> Solution {
        self.anchor = Some(anchor);
        let solution = self.solve_from(start, limits);
        self.anchor = None;
        solution
    }

    fn solve_from(&mut self, start: PivotMotion, limits: &Limits) -> Solution {
        self.multipliers.iter_mut().for_each(|m| *m = 0.0);
        self.penalty = 10.0;
        let mut iterations = 0;
        let mut motion = start;
        let mut violation = f64::INFINITY;
        let outer = if self.has_hard() { limits.max_outer } else { 1 };
        for _ in 0..outer {
            motion = self.inner(motion, limits, &mut iterations);
            let now = self.hard_violation(&motion);
            if now <= limits.feasibility {
                break;
            }
            // λ ← λ + ρ·h (equalities), λ ← max(0, λ + ρ·g) (inequalities).
            for i in 0..self.terms.len() {
                let term = self.terms[i];
                if term.role != Role::Hard {
                    continue;
                }
                let s = self.values[self.loss.rows[term.row].node.index()].scalar()
                    * term.inv_tolerance;
                let m = self.multipliers[i] + self.penalty * s;
                self.multipliers[i] = match term.kind {
                    RowKind::Eq => m,
                    RowKind::Le => m.max(0.0),
                };
            }
            if now > 0.25 * violation {
                self.penalty = (self.penalty * 10.0).min(1e10);
            }
            violation = now;
        }
        let hard_violation = self.hard_violation(&motion);
        // Report the cost without the multiplier terms: soft rows + regulariser.
        let mut cost = 0.5 * self.regulariser(&motion).norm_squared();
        for term in &self.terms {
            if let Role::Soft { sqrt_weight } = term.role {
                let s = self.values[self.loss.rows[term.row].node.index()].scalar()
                    * term.inv_tolerance;
                let r = match term.kind {
                    RowKind::Eq => s,
                    RowKind::Le => s.max(0.0),
                };
                cost += 0.5 * (sqrt_weight * r).powi(2);
            }
        }
        Solution {
            motion,
            iterations,
            hard_violation,
            cost,
        }
    }
}
