//! The canonical form of a program (`copac fmt`).
//!
//! One statement per line, two-space indentation inside blocks, single spaces
//! around operators, the fewest parentheses that keep the tree, `==` for
//! equality and `5 cm` for quantities. Comments and single blank lines are
//! kept. Formatting is idempotent and the output parses to the same tree
//! (compared with [`crate::syntax::ast::clear_spans`]); both are tested.

use super::ast::*;
use std::fmt::Write;

/// Formats a parsed file.
pub fn format_file(file: &File) -> String {
    let mut out = String::new();
    for (i, item) in file.items.iter().enumerate() {
        if item.blank_before && i > 0 {
            out.push('\n');
        }
        match &item.kind {
            ItemKind::Version(v) => {
                let _ = write!(out, "copa {v}");
            }
            ItemKind::Task(t) => {
                let _ = write!(out, "task {}", quote(t));
            }
            ItemKind::Grasp(r) => {
                out.push_str("grasp ");
                out.push_str(&part_ref(r));
            }
            ItemKind::Pose(p) => {
                out.push_str("pose ");
                if let Some(n) = &p.name {
                    out.push_str(&n.name);
                    out.push(' ');
                }
                out.push_str("{\n");
                body(&mut out, &p.body);
                out.push('}');
            }
            ItemKind::Then(a) => {
                out.push_str("then ");
                out.push_str(&action(a));
            }
            ItemKind::Def(d) => definition(&mut out, d),
            ItemKind::Comment { text, doc } => out.push_str(&comment(text, *doc)),
        }
        if let Some(c) = &item.trailing_comment {
            out.push_str("  ");
            out.push_str(&comment(c, false));
        }
        out.push('\n');
    }
    out
}

fn comment(text: &str, doc: bool) -> String {
    let mark = if doc { "///" } else { "//" };
    if text.is_empty() {
        mark.to_string()
    } else {
        format!("{mark} {text}")
    }
}

fn quote(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// `spoon.handle` or `#3`.
pub fn part_ref(r: &PartRef) -> String {
    match r {
        PartRef::Path(ids) => path(ids),
        PartRef::Mark { number, .. } => format!("#{number}"),
    }
}

fn path(ids: &[Ident]) -> String {
    let names: Vec<&str> = ids.iter().map(|i| i.name.as_str()).collect();
    names.join(".")
}

fn body(out: &mut String, items: &[BodyItem]) {
    for (i, b) in items.iter().enumerate() {
        if b.blank_before && i > 0 {
            out.push('\n');
        }
        out.push_str("  ");
        match &b.kind {
            BodyKind::Constraint(c) => out.push_str(&constraint(c)),
            BodyKind::Comment(t) => out.push_str(&comment(t, false)),
        }
        if let Some(c) = &b.trailing_comment {
            out.push_str("  ");
            out.push_str(&comment(c, false));
        }
        out.push('\n');
    }
}

/// One `require`/`prefer` statement.
pub fn constraint(c: &ConstraintStmt) -> String {
    let mut s = String::from(match c.strength {
        StrengthKw::Require => "require ",
        StrengthKw::Prefer => "prefer ",
    });
    s.push_str(&expr(&c.first));
    for (op, e) in &c.rest {
        let _ = write!(s, " {} {}", op.text(), expr(e));
    }
    if let Some(w) = &c.weight {
        let _ = write!(s, " weight {}", expr(w));
    }
    s
}

/// The text of an action after `then `.
pub fn action(a: &Action) -> String {
    match a {
        Action::MoveWord { word, distance } => format!("move {} {}", word.name, expr(distance)),
        Action::MoveAlong { distance, axis } => {
            format!("move {} along {}", expr(distance), expr(axis))
        }
        Action::Rotate { angle } => format!("rotate {}", expr(angle)),
        Action::Open => "open gripper".into(),
        Action::Close => "close gripper".into(),
    }
}

fn definition(out: &mut String, d: &Definition) {
    let params: Vec<String> = d
        .params
        .iter()
        .map(|p| match &p.default {
            Some(e) => format!("{}: {} = {}", p.name.name, p.ty.name, expr(e)),
            None => format!("{}: {}", p.name.name, p.ty.name),
        })
        .collect();
    match &d.body {
        DefBody::Constraint(items) => {
            let _ = writeln!(out, "constraint {}({}) {{", d.name.name, params.join(", "));
            body(out, items);
            out.push('}');
        }
        DefBody::Function { ret, value } => {
            let _ = write!(
                out,
                "fn {}({}) -> {} = {}",
                d.name.name,
                params.join(", "),
                ret.name,
                expr(value)
            );
        }
    }
}

fn number(v: f64) -> String {
    format!("{v}")
}

fn with_unit(text: String, unit: &Option<Ident>) -> String {
    match unit {
        Some(u) if u.name == "°" => format!("{text}°"),
        Some(u) => format!("{text} {}", u.name),
        None => text,
    }
}

/// An expression with the fewest parentheses that keep its tree.
pub fn expr(e: &Expr) -> String {
    match &e.kind {
        ExprKind::Number { value, unit } => with_unit(number(*value), unit),
        ExprKind::Vector { components, unit } => {
            let [x, y, z] = components.map(number);
            with_unit(format!("[{x}, {y}, {z}]"), unit)
        }
        ExprKind::Path(ids) => path(ids),
        ExprKind::Mark { number, view } => match view {
            Some(v) => format!("#{number}.{}", v.name),
            None => format!("#{number}"),
        },
        ExprKind::Call { name, args } => {
            let args: Vec<String> = args
                .iter()
                .map(|a| match &a.name {
                    Some(n) => format!("{}: {}", n.name, expr(&a.value)),
                    None => expr(&a.value),
                })
                .collect();
            format!("{}({})", name.name, args.join(", "))
        }
        ExprKind::Neg(inner) => match inner.kind {
            ExprKind::Binary { .. } => format!("-({})", expr(inner)),
            // A space keeps `- -x` from reading as one token, without the
            // extra bracket level `-(-x)` would add.
            ExprKind::Neg(_) => format!("- {}", expr(inner)),
            _ => format!("-{}", expr(inner)),
        },
        ExprKind::Binary { op, lhs, rhs } => {
            let l = operand(lhs, *op, false);
            let r = operand(rhs, *op, true);
            format!("{l} {} {r}", op.text())
        }
    }
}

fn operand(e: &Expr, parent: BinOp, right: bool) -> String {
    let text = expr(e);
    match &e.kind {
        ExprKind::Binary { op, .. } => {
            let needs = op.precedence() < parent.precedence()
                || (right && op.precedence() == parent.precedence());
            if needs {
                format!("({text})")
            } else {
                text
            }
        }
        _ => text,
    }
}
