//! Solving one pose block: deterministic starts, selection (with a caller's
//! acceptance test, e.g. arm reachability), the report, and the search for a
//! minimal set of contradictory hard constraints.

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

/// The extra starts tried only when every solution of the [`starts`] that
/// meets the hard constraints was rejected: a turn of 90°, 180° and 270°,
/// then of 45°, 135°, 225° and 315°, about the world z axis through the
/// pivot (the held object's centroid), each followed by the [`starts`] in
/// order, as `(start, anchor)` with the anchor the turn alone. Turning about the vertical keeps "points down" /
/// "upright" constraints but swings the gripper away from facing the robot,
/// the usual reason a pose is unreachable; the regulariser is anchored at
/// the turn ([`Solver::solve_anchored`]) so it does not turn back.
pub fn extra_starts(loss: &LossGraph, base: &[PivotMotion]) -> Vec<(PivotMotion, PivotMotion)> {
    let pivot = Vector3::from(loss.pivot);
    let mut out = Vec::with_capacity(7 * base.len());
    // Quarter turns first: the eighths only refine an azimuth they missed.
    for angle in [1.0, 2.0, 3.0, 0.5, 1.5, 2.5, 3.5].map(|k| k * FRAC_PI_2) {
        let turn = Translation3::from(pivot)
            * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle)
            * Translation3::from(-pivot);
        let anchor = PivotMotion::from_world(loss.pivot, &turn);
        for start in base {
            let turned = PivotMotion::from_world(loss.pivot, &(turn * start.to_world()));
            out.push((turned, anchor));
        }
    }
    out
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
    /// `start i: reason` for every start whose solution met the hard
    /// constraints but was rejected by the acceptance test, in order.
    pub rejections: Vec<String>,
    /// True when solutions met the hard constraints but every one was
    /// rejected; `solution` is then the best rejected one.
    pub unreachable: bool,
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

/// Solves one pose block, accepting every solution.
pub fn solve_pose(loss: &LossGraph, limits: &Limits, exhaustive: bool) -> PoseSolve {
    solve_pose_with(loss, limits, exhaustive, &mut |_| Ok(()))
}

/// The best solution seen so far in one class, with its start index.
type Best = Option<(Solution, usize)>;

fn keep_better(slot: &mut Best, solution: Solution, start: usize) {
    if slot.as_ref().is_none_or(|(b, _)| better(&solution, b)) {
        *slot = Some((solution, start));
    }
}

/// The solutions of the starts tried so far, by class.
struct Search<'a> {
    loss: &'a LossGraph,
    hard: Vec<usize>,
    /// Meet the hard constraints and were accepted.
    accepted: Best,
    /// Meet the hard constraints but were rejected.
    rejected: Best,
    /// Do not meet the hard constraints (never shown to `accept`).
    other: Best,
    rejections: Vec<String>,
    iterations: usize,
    values: Vec<Value<f64>>,
}

impl Search<'_> {
    /// Runs `starts` (numbered from `first`); true once an accepted solution
    /// meets every constraint and `exhaustive` is off.
    fn run(
        &mut self,
        solver: &mut Solver,
        starts: Vec<(PivotMotion, Option<PivotMotion>)>,
        first: usize,
        limits: &Limits,
        exhaustive: bool,
        accept: &mut dyn FnMut(&Solution) -> Result<(), String>,
    ) -> bool {
        for (offset, (start, anchor)) in starts.into_iter().enumerate() {
            let i = first + offset;
            let s = match anchor {
                None => solver.solve(start, limits),
                Some(anchor) => solver.solve_anchored(start, anchor, limits),
            };
            self.iterations += s.iterations;
            if !met_at(self.loss, &s.motion, Some(&self.hard), &mut self.values) {
                keep_better(&mut self.other, s, i);
                continue;
            }
            match accept(&s) {
                Ok(()) => {
                    let done = !exhaustive && met_at(self.loss, &s.motion, None, &mut self.values);
                    keep_better(&mut self.accepted, s, i);
                    if done {
                        return true;
                    }
                }
                Err(reason) => {
                    self.rejections.push(format!("start {i}: {reason}"));
                    keep_better(&mut self.rejected, s, i);
                }
            }
        }
        false
    }
}

/// Solves one pose block. `accept` is asked about every start's solution
/// that meets the hard constraints, in start order; rejected ones are kept
/// apart. The result is the best accepted solution (the first that meets
/// every constraint, unless `exhaustive`); when every hard-feasible
/// solution of the [`starts`] was rejected, the [`extra_starts`] are tried
/// too, and if all are rejected the best rejected one is returned with
/// `unreachable` set. Without any hard-feasible solution, the best
/// infeasible one is returned (and the conflict searched), as without
/// `accept`.
pub fn solve_pose_with(
    loss: &LossGraph,
    limits: &Limits,
    exhaustive: bool,
    accept: &mut dyn FnMut(&Solution) -> Result<(), String>,
) -> PoseSolve {
    let all: Vec<usize> = (0..loss.constraints.len()).collect();
    let hard: Vec<usize> = all
        .iter()
        .copied()
        .filter(|&i| loss.constraints[i].strength == Strength::Hard)
        .collect();
    let mut solver = Solver::new(loss, terms(loss, &all, false));
    let mut search = Search {
        loss,
        hard,
        accepted: None,
        rejected: None,
        other: None,
        rejections: Vec::new(),
        iterations: 0,
        values: Vec::new(),
    };
    let base = starts(loss);
    let first_extra = base.len();
    let plain = base.iter().map(|&m| (m, None)).collect();
    let done = search.run(&mut solver, plain, 0, limits, exhaustive, accept);
    if !done && search.accepted.is_none() && search.rejected.is_some() {
        let extra = extra_starts(loss, &base)
            .into_iter()
            .map(|(start, anchor)| (start, Some(anchor)))
            .collect();
        search.run(&mut solver, extra, first_extra, limits, exhaustive, accept);
    }
    let unreachable = search.accepted.is_none() && search.rejected.is_some();
    let best = search.accepted.or(search.rejected).or(search.other);
    let (solution, start) = best.unwrap_or_else(|| {
        let identity = PivotMotion::identity(loss.pivot);
        (solver.solve(identity, limits), 0)
    });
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
        iterations: search.iterations,
        constraints,
        conflict,
        rejections: search.rejections,
        unreachable,
    }
}
