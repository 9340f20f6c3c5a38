//! A stable text form of a [`LossGraph`], for `copac ir` and snapshots.
//!
//! One line per node (`%N = op operands`), then the residual rows and the
//! constraints they belong to. Numbers are printed with 6 decimals and
//! negative zero as zero, so the text does not change between platforms.

use super::graph::{Node, Op1, Op2};
use super::lower::{LossGraph, Quantity, RowKind};
use crate::check::hir::Strength;
use std::fmt::Write;

fn num(v: f64) -> String {
    let s = format!("{v:.6}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

fn vec3(v: &[f64; 3]) -> String {
    format!("[{}, {}, {}]", num(v[0]), num(v[1]), num(v[2]))
}

fn op1(op: Op1) -> String {
    match op {
        Op1::Neg => "neg".into(),
        Op1::Abs => "abs".into(),
        Op1::Norm => "norm".into(),
        Op1::Normalize => "normalize".into(),
        Op1::Component(k) => format!("component.{}", ["x", "y", "z"][usize::from(k.min(2))]),
    }
}

fn op2(op: Op2) -> &'static str {
    match op {
        Op2::Add => "add",
        Op2::Sub => "sub",
        Op2::Mul => "mul",
        Op2::Div => "div",
        Op2::Dot => "dot",
        Op2::Cross => "cross",
        Op2::Angle => "angle",
        Op2::Project => "project",
        Op2::Min => "min",
        Op2::Max => "max",
    }
}

/// Renders the graph as text.
pub fn dump(loss: &LossGraph) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "pose {}: {} nodes, {} rows, pivot {} m",
        loss.pose,
        loss.graph.len(),
        loss.rows.len(),
        vec3(&loss.pivot)
    );
    for (i, node) in loss.graph.nodes.iter().enumerate() {
        let text = match node {
            Node::Scalar(v) => format!("scalar {}", num(*v)),
            Node::Vec3(v) => format!("vec3 {}", vec3(v)),
            Node::MovingPoint { offset, name } => {
                format!("moving point {name} offset {}", vec3(offset))
            }
            Node::MovingDir { dir, name } => format!("moving dir {name} {}", vec3(dir)),
            Node::Unary(op, a) => format!("{} %{}", op1(*op), a.0),
            Node::Binary(op, a, b) => format!("{} %{} %{}", op2(*op), a.0, b.0),
        };
        let _ = writeln!(out, "  %{i} = {text}");
    }
    for (i, row) in loss.rows.iter().enumerate() {
        let kind = match row.kind {
            RowKind::Eq => "= 0",
            RowKind::Le => "<= 0",
        };
        let _ = writeln!(out, "  row {i}: %{} {kind}", row.node.0);
    }
    for c in &loss.constraints {
        let strength = match c.strength {
            Strength::Hard => "hard".to_string(),
            Strength::Soft { weight } => format!("soft weight {}", num(weight)),
        };
        let quantity = match c.quantity {
            Quantity::Length => "length",
            Quantity::Angle => "angle",
            Quantity::Direction => "direction",
            Quantity::Ratio => "ratio",
        };
        let _ = writeln!(
            out,
            "  constraint {} {strength} {quantity} rows {}..{}: {}",
            c.index, c.rows.start, c.rows.end, c.label
        );
    }
    out
}
