//! Units of measure: the words after a number.
//!
//! copa knows `mm`, `cm`, `m` (lengths) and `deg`, `rad`, `°` (angles). The
//! HIR holds SI values (metres, radians). Any other word gets a did-you-mean
//! (`degrees` → `deg`, `centimeters` → `cm`); imperial units get a note that
//! copa is metric.

use super::hir::Ty;
use crate::syntax::ast::{self, ExprKind};

/// Accepted unit words, for suggestions and docs.
pub const UNITS: &[&str] = &["mm", "cm", "m", "deg", "rad"];

/// The type and SI factor of a unit word.
pub fn unit(word: &str) -> Option<(Ty, f64)> {
    Some(match word {
        "mm" => (Ty::Length, 1e-3),
        "cm" => (Ty::Length, 1e-2),
        "m" => (Ty::Length, 1.0),
        "deg" | "°" => (Ty::Angle, std::f64::consts::PI / 180.0),
        "rad" => (Ty::Angle, 1.0),
        _ => return None,
    })
}

/// Help for an unknown unit word.
pub fn unknown_unit_help(word: &str) -> String {
    let lower = word.to_ascii_lowercase();
    let spelled = match lower.as_str() {
        "degree" | "degrees" | "degs" => Some("deg"),
        "radian" | "radians" | "rads" => Some("rad"),
        "centimeter" | "centimeters" | "centimetre" | "centimetres" | "cms" => Some("cm"),
        "millimeter" | "millimeters" | "millimetre" | "millimetres" | "mms" => Some("mm"),
        "meter" | "meters" | "metre" | "metres" => Some("m"),
        _ => None,
    };
    if let Some(u) = spelled {
        return format!("write `{u}`; units are mm, cm, m, deg, rad");
    }
    if matches!(
        lower.as_str(),
        "in" | "inch" | "inches" | "ft" | "foot" | "feet"
    ) {
        return "copa is metric: 1 in = 2.54 cm; units are mm, cm, m, deg, rad".into();
    }
    match crate::syntax::suggest(&lower, UNITS.iter().copied()) {
        Some(u) => format!("did you mean `{u}`? units are mm, cm, m, deg, rad"),
        None => "units are mm, cm, m, deg, rad".into(),
    }
}

/// "write 5 cm" when a bare number stands where a length or angle is needed.
pub fn unitless_help(e: &ast::Expr, have: Ty, want: Ty) -> Option<String> {
    if have != Ty::Scalar || !matches!(want, Ty::Length | Ty::Angle) {
        return None;
    }
    let (value, neg) = match &e.kind {
        ExprKind::Number { value, unit: None } => (*value, ""),
        ExprKind::Neg(inner) => match &inner.kind {
            ExprKind::Number { value, unit: None } => (*value, "-"),
            _ => return None,
        },
        _ => return None,
    };
    let unit = if want == Ty::Length { "cm" } else { "deg" };
    Some(format!(
        "a bare number has no unit: write `{neg}{value} {unit}` (units: mm, cm, m, deg, rad)"
    ))
}
