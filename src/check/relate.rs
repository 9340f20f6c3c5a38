//! Constraint statements: relations, strengths and inlined constraint calls.
//!
//! `require a <= b`, `require a == b`, `require lo <= x <= hi` are primitive
//! relations; `require parallel(a, b)` inlines the body of `parallel`, each
//! of its relations taking the call site's strength (a `prefer` inside a body
//! stays soft, its weight multiplied by the call site's). `>=` is stored as a
//! flipped `<=`; `<` and `>` mean `<=` and `>=` (a solver cannot tell them
//! apart).

use super::cx::{Cx, Motion};
use super::elab::{a, Env, PRIMITIVES};
use super::hir::{ExprId, Relation, Strength, Ty};
use super::signatures::DefKind;
use super::types::{eq_compatible, is_number, ty_name};
use super::units::unitless_help;
use crate::diag::Span;
use crate::syntax::ast::{self, CmpOp, ExprKind, StrengthKw};
use crate::syntax::suggest;

/// One primitive relation produced by a statement.
#[derive(Clone, Debug)]
pub struct Rel {
    pub strength: Strength,
    pub relation: Relation,
    pub motion: Motion,
}

/// Help for comparing two types that cannot be compared.
fn compare_hint(a: Ty, b: Ty) -> Option<String> {
    use Ty::*;
    Some(match (a, b) {
        (Point, Length | Scalar) | (Length | Scalar, Point) => "a point is a position, not a number: compare a distance, e.g. `distance(p, q) == 5 cm` or `offset(p, q, table.normal) == 5 cm`".into(),
        (Direction | Vec3, Angle | Scalar) | (Angle | Scalar, Direction | Vec3) => "a direction is not a number: bound an angle, e.g. `angle(d, world.down) <= 5 deg`".into(),
        (Direction | Vec3, Vector) | (Vector, Direction | Vec3) => "a vector has a length unit and a direction has none: drop the unit (`[0, 0, -1]`) or scale the direction (`5 cm * d`)".into(),
        (Length, Angle) | (Angle, Length) => "lengths (mm, cm, m) and angles (deg, rad) cannot be compared".into(),
        (Point, Vector) | (Vector, Point) => "a point is a position and a vector a displacement: compare `p - q` with the vector".into(),
        _ => return None,
    })
}

fn combine(outer: Strength, inner: Strength) -> Strength {
    match (outer, inner) {
        (Strength::Hard, s) | (s, Strength::Hard) => s,
        (Strength::Soft { weight: a }, Strength::Soft { weight: b }) => {
            Strength::Soft { weight: a * b }
        }
    }
}

impl<'a> Cx<'a> {
    /// The relations of one statement, or an empty list after reporting errors.
    pub fn relations(
        &mut self,
        c: &ast::ConstraintStmt,
        env: &Env<'_>,
        outer: Strength,
    ) -> Vec<Rel> {
        let Some(own) = self.strength(c, env) else {
            return Vec::new();
        };
        let strength = combine(outer, own);
        if c.rest.is_empty() {
            return self.constraint_call(&c.first, env, strength);
        }
        if let ExprKind::Call { name, .. } = &c.first.kind {
            if self
                .defs
                .find(&name.name, self.visible)
                .is_some_and(|d| d.is_constraint())
            {
                self.error(
                    "copa::type",
                    format!("`{}` is a constraint and cannot be compared", name.name),
                    &c.first.span,
                    "a constraint",
                    Some(format!(
                        "write `require {}` on its own",
                        self.signature_of(&name.name)
                    )),
                );
                return Vec::new();
            }
        }
        let mut ids = Vec::with_capacity(c.rest.len() + 1);
        let mut ok = true;
        for e in std::iter::once(&c.first).chain(c.rest.iter().map(|(_, e)| e)) {
            match self.value(e, env) {
                Some(id) => ids.push(id),
                None => ok = false,
            }
        }
        if !ok {
            return Vec::new();
        }
        let exprs: Vec<&ast::Expr> = std::iter::once(&c.first)
            .chain(c.rest.iter().map(|(_, e)| e))
            .collect();
        let ops: Vec<CmpOp> = c.rest.iter().map(|(op, _)| *op).collect();
        let relation = match ops.as_slice() {
            [CmpOp::Eq] => {
                if !self.comparable(ids[0], ids[1], exprs[0], exprs[1], true) {
                    return Vec::new();
                }
                Relation::Eq {
                    lhs: ids[0],
                    rhs: ids[1],
                }
            }
            [op] => {
                if !self.comparable(ids[0], ids[1], exprs[0], exprs[1], false) {
                    return Vec::new();
                }
                if matches!(op, CmpOp::Le | CmpOp::Lt) {
                    Relation::Le {
                        lhs: ids[0],
                        rhs: ids[1],
                    }
                } else {
                    Relation::Le {
                        lhs: ids[1],
                        rhs: ids[0],
                    }
                }
            }
            [o1, o2] => {
                let up = |o: &CmpOp| matches!(o, CmpOp::Le | CmpOp::Lt);
                let down = |o: &CmpOp| matches!(o, CmpOp::Ge | CmpOp::Gt);
                if !((up(o1) && up(o2)) || (down(o1) && down(o2))) {
                    self.error("copa::relation", "a chained comparison must be a range", &c.span, "not `lo <= x <= hi`", Some("write `require lo <= x <= hi` (or `hi >= x >= lo`); use two statements otherwise".into()));
                    return Vec::new();
                }
                if !self.comparable(ids[0], ids[1], exprs[0], exprs[1], false)
                    || !self.comparable(ids[1], ids[2], exprs[1], exprs[2], false)
                {
                    return Vec::new();
                }
                if up(o1) {
                    Relation::Range {
                        lo: ids[0],
                        expr: ids[1],
                        hi: ids[2],
                    }
                } else {
                    Relation::Range {
                        lo: ids[2],
                        expr: ids[1],
                        hi: ids[0],
                    }
                }
            }
            _ => {
                self.error(
                    "copa::relation",
                    "too many comparisons in one constraint",
                    &c.span,
                    "at most `lo <= x <= hi`",
                    Some("split it into several `require` lines".into()),
                );
                return Vec::new();
            }
        };
        let motion = ids
            .iter()
            .fold(Motion::Static, |m, &id| m.join(self.motion_of(id)));
        vec![Rel {
            strength,
            relation,
            motion,
        }]
    }

    fn strength(&mut self, c: &ast::ConstraintStmt, env: &Env<'_>) -> Option<Strength> {
        match (c.strength, &c.weight) {
            (StrengthKw::Require, None) => Some(Strength::Hard),
            (StrengthKw::Require, Some(w)) => {
                self.error(
                    "copa::weight",
                    "a `require` constraint has no weight",
                    &w.span,
                    "weight on a hard constraint",
                    Some(
                        "use `prefer ... weight W` for a soft constraint, or drop the weight"
                            .into(),
                    ),
                );
                None
            }
            (StrengthKw::Prefer, None) => Some(Strength::Soft { weight: 1.0 }),
            (StrengthKw::Prefer, Some(w)) => {
                let id = self.value(w, env)?;
                match (self.ty(id), self.constant(id)) {
                    (Ty::Scalar, Some(v)) if v > 0.0 && v.is_finite() => {
                        Some(Strength::Soft { weight: v })
                    }
                    _ => {
                        self.error(
                            "copa::weight",
                            "a weight must be a positive number without unit",
                            &w.span,
                            "not a positive scalar",
                            Some("write `weight 2`".into()),
                        );
                        None
                    }
                }
            }
        }
    }

    fn comparable(
        &mut self,
        l: ExprId,
        r: ExprId,
        le: &ast::Expr,
        re: &ast::Expr,
        eq: bool,
    ) -> bool {
        let (lt, rt) = (self.ty(l), self.ty(r));
        let fits = if eq {
            eq_compatible(lt, rt)
        } else {
            lt == rt && is_number(lt)
        };
        if fits {
            return true;
        }
        if !eq && lt == rt {
            self.error("copa::type", format!("{} cannot be ordered with `<=`/`>=`", a(ty_name(lt))), &le.span, format!("{} here", a(ty_name(lt))), Some("bound a number instead: `norm(v)`, `dot(v, d)`, `distance(p, q)`, `angle(a, b)`".into()));
            return false;
        }
        let help = unitless_help(re, rt, lt)
            .or_else(|| unitless_help(le, lt, rt))
            .or_else(|| compare_hint(lt, rt));
        let mut d = crate::diag::Diagnostic::error(
            "copa::type",
            format!("cannot compare {} with {}", a(ty_name(lt)), a(ty_name(rt))),
            self.at(&le.span),
            a(ty_name(lt)),
        );
        if self.site.is_none() {
            d = d.with_label(re.span.clone(), a(ty_name(rt)));
        }
        d.help = help;
        self.report(d);
        false
    }

    /// `require name(args)` with no comparison: a constraint definition.
    fn constraint_call(&mut self, e: &ast::Expr, env: &Env<'_>, strength: Strength) -> Vec<Rel> {
        let ExprKind::Call { name, args } = &e.kind else {
            self.error("copa::relation", "a constraint needs a comparison or a constraint call", &e.span, "this is a value", Some("compare it (`==`, `<=`, `>=`), e.g. `require angle(a, b) <= 5 deg`, or call a constraint like `require parallel(a, b)`".into()));
            return Vec::new();
        };
        if self.depth > 64 {
            self.error(
                "copa::internal",
                "definitions nest too deeply",
                &e.span,
                "here",
                None,
            );
            return Vec::new();
        }
        let defs: &'a super::signatures::Defs = self.defs;
        let def = match defs.find(&name.name, self.visible) {
            Some(d) if d.is_constraint() => d,
            Some(d) => {
                let sig = d.signature();
                self.error(
                    "copa::relation",
                    format!("`{}` is a value, not a constraint", name.name),
                    &e.span,
                    "needs a comparison",
                    Some(format!("compare it: `require {sig} <= ...`")),
                );
                return Vec::new();
            }
            None if PRIMITIVES.iter().any(|p| p.0 == name.name) => {
                self.error(
                    "copa::relation",
                    format!("`{}` is a value, not a constraint", name.name),
                    &e.span,
                    "needs a comparison",
                    Some(format!(
                        "compare it, e.g. `require {}(...) <= ...`",
                        name.name
                    )),
                );
                return Vec::new();
            }
            None => {
                let names = self.defs.names(self.visible);
                let constraints: Vec<&str> = names
                    .into_iter()
                    .filter(|n| {
                        self.defs
                            .find(n, self.visible)
                            .is_some_and(|d| d.is_constraint())
                    })
                    .collect();
                let help = match suggest(&name.name, constraints.iter().copied()) {
                    Some(s) => format!("did you mean `{}`?", self.signature_of(s)),
                    None => "see `copac doc stdlib` for the constraints".into(),
                };
                self.error(
                    "copa::unknown-name",
                    format!("unknown constraint `{}`", name.name),
                    &name.span,
                    "not defined",
                    Some(help),
                );
                return Vec::new();
            }
        };
        if !def.ok {
            return Vec::new();
        }
        let Some(bound) = self.bind_args(def, args, &e.span, env) else {
            return Vec::new();
        };
        let DefKind::Constraint(body) = &def.kind else {
            return Vec::new();
        };
        self.inlined(&def.name, &e.span, |cx| {
            let mut out = Vec::new();
            for stmt in body {
                out.extend(cx.relations(stmt, &bound, strength));
            }
            out
        })
    }

    /// The span and text of a statement's relation, for labels.
    pub fn relation_text(&self, c: &ast::ConstraintStmt) -> (Span, String) {
        let end = c.rest.last().map_or(c.first.span.end, |(_, e)| e.span.end);
        let span = c.first.span.start..end;
        let raw = self.text(&span);
        let text = if raw.contains(['\n', '\t', '\r']) || raw.contains("  ") {
            raw.split_whitespace().collect::<Vec<_>>().join(" ")
        } else {
            raw.to_string()
        };
        (span, text)
    }
}
