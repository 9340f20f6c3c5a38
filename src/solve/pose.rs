//! Solving one pose block: deterministic starts, selection, the report, and
//! the search for a minimal set of contradictory hard constraints.

use super::lm::{Limits, Role, Solution, Solver, Term};
use super::motion::PivotMotion;
use super::report::{all_met, constraint_reports, ConstraintReport};
use crate::check::hir::Strength;
use crate::ir::{LossGraph, Value};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::f64::consts::{FRAC_PI_2, PI};

/// The start motions, in order: the current pose, turns about the approach
/// axis through the TCP (180°, ±90°), and flips (180° about the TCP x and y
/// axes). Always the same list, so the same input gives the same answer.
pub fn starts(loss: &LossGraph) -> Vec<PivotMotion> {
    let tcp = &loss.start.tcp;
    let turns = [
        (Vector3::z_axis(), 0.0),
        (Vector3::z_axis(), PI),
        (Vector3::z_axis(), FRAC_PI_2),
        (Vector3::z_axis(), -FRAC_PI_2),
        (Vector3::x_axis(), PI),
        (Vector3::y_axis(), PI),
    ];
    turns
        .iter()
        .map(|(axis, angle)| {
            let local = Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(axis, *angle),
            );
            PivotMotion::from_world(loss.pivot, &(tcp * local * tcp.inverse()))
        })
        .collect()
}

/// The terms of the constraints in `active` (indices into
/// `loss.constraints`); with `hard_only`, soft constraints are dropped.
fn terms(loss: &LossGraph, active: &[usize], hard_only: bool) -> Vec<Term> {
    let mut out = Vec::new();
    for (ci, c) in loss.constraints.iter().enumerate() {
        let role = match c.strength {
            _ if !active.contains(&ci) => Role::Ignored,
            Strength::Hard => Role::Hard,
            Strength::Soft { .. } if hard_only => Role::Ignored,
            Strength::Soft { weight } => Role::Soft {
                sqrt_weight: weight.max(0.0).sqrt(),
            },
        };
        for row in c.rows.clone() {
            out.push(Term {
                row,
                inv_tolerance: 1.0 / c.quantity.tolerance(),
                kind: loss.rows[row].kind,
                role,
            });
        }
    }
    out
}

/// The outcome of one pose block, before it is turned into a result.
#[derive(Clone, Debug)]
pub struct PoseSolve {
    pub solution: Solution,
    /// Which start won (index into [`starts`]).
    pub start: usize,
    /// LM iterations over all starts tried.
    pub iterations: usize,
    pub constraints: Vec<ConstraintReport>,
    /// Indices into `loss.constraints` of a minimal contradictory hard set,
    /// when the hard constraints cannot all be met.
    pub conflict: Option<Vec<usize>>,
}

/// Ranks solutions: hard constraints within tolerance first, then the
/// smaller soft cost plus motion, then the smaller hard violation.
fn better(a: &Solution, b: &Solution) -> bool {
    let (fa, fb) = (a.hard_violation <= 1.0, b.hard_violation <= 1.0);
    match (fa, fb) {
        (true, false) => true,
        (false, true) => false,
        (true, true) => a.cost < b.cost - 1e-12 * (1.0 + b.cost.abs()),
        (false, false) => a.hard_violation < b.hard_violation,
    }
}

/// Runs the starts on `terms`. Without `exhaustive`, stops at the first start
/// whose solution meets every active constraint.
fn multi_start(
    loss: &LossGraph,
    terms: Vec<Term>,
    limits: &Limits,
    exhaustive: bool,
    all_met: &mut dyn FnMut(&Solution) -> bool,
) -> (Solution, usize, usize) {
    let mut solver = Solver::new(loss, terms);
    let mut best: Option<(Solution, usize)> = None;
    let mut iterations = 0;
    for (i, start) in starts(loss).into_iter().enumerate() {
        let s = solver.solve(start, limits);
        iterations += s.iterations;
        let done = !exhaustive && all_met(&s);
        if best.as_ref().is_none_or(|(b, _)| better(&s, b)) {
            best = Some((s, i));
        }
        if done {
            break;
        }
    }
    let (s, i) = best.unwrap_or_else(|| {
        let identity = PivotMotion::identity(loss.pivot);
        (solver.solve(identity, limits), 0)
    });
    (s, i, iterations)
}

fn reports_at(loss: &LossGraph, motion: &PivotMotion) -> Vec<ConstraintReport> {
    let mut values: Vec<Value<f64>> = Vec::new();
    loss.graph.eval(&motion.leaf_pose(), &mut values);
    constraint_reports(loss, &values)
}

/// Whether the constraints `active` (all if `None`) are met at `motion`;
/// `values` is a reusable buffer.
fn met_at(
    loss: &LossGraph,
    motion: &PivotMotion,
    active: Option<&[usize]>,
    values: &mut Vec<Value<f64>>,
) -> bool {
    loss.graph.eval(&motion.leaf_pose(), values);
    all_met(loss, values, active)
}

/// Whether the hard constraints `subset` can all be met together.
fn feasible(loss: &LossGraph, subset: &[usize], limits: &Limits) -> bool {
    let terms = terms(loss, subset, true);
    let mut values = Vec::new();
    let mut met = |s: &Solution| met_at(loss, &s.motion, Some(subset), &mut values);
    let (s, _, _) = multi_start(loss, terms, limits, false, &mut met);
    met(&s)
}

/// Deletion filter: drop each hard constraint in turn; keep it out if the
/// rest is still infeasible. What remains is a minimal conflicting set.
fn minimal_conflict(loss: &LossGraph, limits: &Limits) -> Option<Vec<usize>> {
    let hard: Vec<usize> = (0..loss.constraints.len())
        .filter(|&i| loss.constraints[i].strength == Strength::Hard)
        .collect();
    if feasible(loss, &hard, limits) {
        return None;
    }
    let mut set = hard.clone();
    for c in hard {
        let without: Vec<usize> = set.iter().copied().filter(|&x| x != c).collect();
        if !feasible(loss, &without, limits) {
            set = without;
        }
    }
    Some(set)
}

/// Solves one pose block.
pub fn solve_pose(loss: &LossGraph, limits: &Limits, exhaustive: bool) -> PoseSolve {
    let all: Vec<usize> = (0..loss.constraints.len()).collect();
    let mut values = Vec::new();
    let mut met = |s: &Solution| met_at(loss, &s.motion, None, &mut values);
    let (solution, start, iterations) =
        multi_start(loss, terms(loss, &all, false), limits, exhaustive, &mut met);
    let constraints = reports_at(loss, &solution.motion);
    let hard_unmet = constraints.iter().any(|r| r.hard && !r.met);
    let conflict = if hard_unmet {
        minimal_conflict(loss, limits)
    } else {
        None
    };
    PoseSolve {
        solution,
        start,
        iterations,
        constraints,
        conflict,
    }
}
