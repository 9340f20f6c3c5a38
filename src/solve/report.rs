//! The per-constraint report: residuals in mm or degrees and met/unmet.
//!
//! Residuals are recomputed from the final pose in SI and converted for
//! people: lengths to millimetres; angles to degrees; a difference of unit
//! vectors `|Δ|` to the angle `2·asin(|Δ|/2)` between them; a dimensionless
//! value of unit vectors (a dot or cross product, a sine) to `asin(|r|)`.
//! A constraint is met when its residual is within the tolerance of its
//! quantity (1 mm, 0.5°; see [`crate::ir::Quantity`]). Only hard constraints
//! decide whether a pose is solved; a preference gives way, and one left
//! more than [`FAR_FROM_TARGET`] tolerances from its target is warned about.

use crate::check::hir::Strength;
use crate::ir::{LossGraph, Quantity, RowKind, Value};
use serde::Serialize;

/// A preference whose residual exceeds this many tolerances (10 mm, 5°) is
/// "far from its target" and named in a warning.
pub const FAR_FROM_TARGET: f64 = 10.0;

/// The unit a residual is reported in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ReportUnit {
    Mm,
    Deg,
}

/// One constraint after solving.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ConstraintReport {
    /// Index into `hir::Program::constraints`.
    pub index: usize,
    pub label: String,
    pub hard: bool,
    /// The weight of a soft constraint.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub weight: Option<f64>,
    /// How far from satisfied, in `unit` (0 when exactly met).
    pub residual: f64,
    /// The tolerance for "met", in `unit`.
    pub tolerance: f64,
    pub unit: ReportUnit,
    pub met: bool,
}

impl ConstraintReport {
    /// A preference left more than [`FAR_FROM_TARGET`] tolerances away.
    pub fn far_from_target(&self) -> bool {
        !self.hard && !(self.residual <= FAR_FROM_TARGET * self.tolerance)
    }

    /// "the preference `label` is left 40.0 mm from its target (weight 2)".
    pub fn far_from_target_text(&self) -> String {
        format!(
            "the preference `{}` is left {:.1} {} from its target (weight {})",
            self.label,
            self.residual,
            self.unit_text(),
            self.weight.unwrap_or(1.0)
        )
    }

    /// The unit as printed.
    pub fn unit_text(&self) -> &'static str {
        match self.unit {
            ReportUnit::Mm => "mm",
            ReportUnit::Deg => "°",
        }
    }
}

/// The violation of one constraint in SI: the norm of its equality rows and
/// of the positive parts of its inequality rows.
pub fn violation(loss: &LossGraph, values: &[Value<f64>], rows: std::ops::Range<usize>) -> f64 {
    let mut sum = 0.0;
    for row in &loss.rows[rows] {
        let v = values[row.node.index()].scalar();
        let v = match row.kind {
            RowKind::Eq => v,
            RowKind::Le => v.max(0.0),
        };
        sum += v * v;
    }
    sum.sqrt()
}

/// Converts an SI violation of `quantity` to the reported unit.
pub fn to_report_unit(quantity: Quantity, si: f64) -> (f64, ReportUnit) {
    match quantity {
        Quantity::Length => (si * 1e3, ReportUnit::Mm),
        Quantity::Angle => (si.to_degrees(), ReportUnit::Deg),
        Quantity::Direction => (
            (2.0 * (si / 2.0).min(1.0).asin()).to_degrees(),
            ReportUnit::Deg,
        ),
        Quantity::Ratio => (si.min(1.0).asin().to_degrees(), ReportUnit::Deg),
    }
}

/// Whether every constraint in `active` (indices into `loss.constraints`;
/// `None` for all) is met at the evaluated `values`. No allocation.
pub fn all_met(loss: &LossGraph, values: &[Value<f64>], active: Option<&[usize]>) -> bool {
    loss.constraints.iter().enumerate().all(|(i, c)| {
        active.is_some_and(|a| !a.contains(&i))
            || violation(loss, values, c.rows.clone()) <= c.quantity.tolerance() * (1.0 + 1e-9)
    })
}

/// Reports every constraint of `loss` at the evaluated `values`.
pub fn constraint_reports(loss: &LossGraph, values: &[Value<f64>]) -> Vec<ConstraintReport> {
    loss.constraints
        .iter()
        .map(|c| {
            let si = violation(loss, values, c.rows.clone());
            let (residual, unit) = to_report_unit(c.quantity, si);
            let (tolerance, _) = to_report_unit(c.quantity, c.quantity.tolerance());
            ConstraintReport {
                index: c.index,
                label: c.label.clone(),
                hard: c.strength == Strength::Hard,
                weight: match c.strength {
                    Strength::Soft { weight } => Some(weight),
                    Strength::Hard => None,
                },
                residual,
                tolerance,
                unit,
                // NaN residuals are never met.
                met: si <= c.quantity.tolerance() * (1.0 + 1e-9),
            }
        })
        .collect()
}
