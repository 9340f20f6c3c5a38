//! Expressions: from syntax to typed HIR nodes.
//!
//! Names resolve in this order: a parameter of the enclosing definition,
//! then `table`, `world` and `gripper`, then scene objects. Calls resolve to
//! a primitive (`dot`, `cross`, `norm`, `normalize`, `abs`, `angle`,
//! `project`, `min`, `max`, `initial`) or to a `fn` definition, which is
//! inlined. Every error is reported where it was written, with did-you-mean
//! for names and the expected signature for calls.

use super::cx::{Cx, Motion, PlaneVal, Site, Val};
use super::hir::{BinaryOp, Expr, ExprId, Ty, UnaryOp};
use super::scope::{GRIPPER_VIEWS, TABLE_VIEWS, WORLD_VIEWS};
use super::signatures::{Def, DefKind};
use super::types::{self, ty_name};
use super::units;
use super::units::unitless_help;
use crate::diag::Span;
use crate::syntax::ast::{self, Arg, ExprKind, Ident};
use crate::syntax::suggest;

/// Parameter bindings of the definition being inlined.
pub type Env<'n> = [(&'n str, Val)];

/// Primitive functions: name, arity, signature for help.
pub const PRIMITIVES: &[(&str, usize, &str, &str)] = &[
    ("dot", 2, "dot(a, b)", "Dot product. vector·direction is a length, direction·direction a scalar."),
    ("cross", 2, "cross(a, b)", "Cross product. direction×direction is a vec3, vector×direction a vector."),
    ("norm", 1, "norm(v)", "Length of a vector (a length), or of a direction/vec3 (a scalar)."),
    ("normalize", 1, "normalize(v)", "The unit direction of a vector or vec3."),
    ("abs", 1, "abs(x)", "Absolute value of a scalar, length or angle."),
    ("angle", 2, "angle(a, b)", "Unsigned angle in [0, 180] deg between two directions or vectors."),
    ("project", 2, "project(v, d)", "The component of vector v along direction d (a vector)."),
    ("min", 2, "min(a, b)", "The smaller of two numbers of one unit."),
    ("max", 2, "max(a, b)", "The larger of two numbers of one unit."),
    ("initial", 1, "initial(x)", "The value of x before this pose's motion: static. `initial(drawer.handle.center)` is the paper's \"Point C's current position\"."),
];

pub use super::types::a;

impl<'a> Cx<'a> {
    /// Elaborates an expression.
    pub fn expr(&mut self, e: &ast::Expr, env: &Env<'_>) -> Val {
        match &e.kind {
            ExprKind::Number { value, unit } => self.number(*value, unit.as_ref(), &e.span),
            ExprKind::Vector { components, unit } => {
                let (ty, factor) = match unit {
                    None => (Ty::Vec3, 1.0),
                    Some(u) => {
                        match units::unit(&u.name) {
                            Some((Ty::Length, f)) => (Ty::Vector, f),
                            Some(_) => {
                                self.error("copa::unit", "a vector's unit must be a length", &u.span, "not a length unit", Some("write `[0, 0, 5] cm`, or no unit for a direction-like vec3".into()));
                                return Val::Error;
                            }
                            None => return self.bad_unit(u),
                        }
                    }
                };
                let c = components.map(|x| x * factor);
                Val::Expr(self.push(Expr::Vec3(c), ty, Motion::Static, &e.span))
            }
            ExprKind::Path(ids) => self.path(ids, &e.span, env),
            ExprKind::Mark { number, view } => match self.mark_part(*number, &e.span) {
                None => Val::Error,
                Some(pv) => match view {
                    None => Val::Part(pv),
                    Some(v) => self.part_view(&pv, v, &e.span),
                },
            },
            ExprKind::Call { name, args } => self.call(name, args, &e.span, env),
            ExprKind::Neg(inner) => {
                let Some(id) = self.value(inner, env) else {
                    return Val::Error;
                };
                match types::neg(self.ty(id)) {
                    Ok(ty) => {
                        let m = self.motion_of(id);
                        Val::Expr(self.push(
                            Expr::Unary {
                                op: UnaryOp::Neg,
                                arg: id,
                            },
                            ty,
                            m,
                            &e.span,
                        ))
                    }
                    Err(msg) => {
                        self.error("copa::type", msg, &e.span, "cannot be negated", None);
                        Val::Error
                    }
                }
            }
            ExprKind::Binary { op, lhs, rhs } => {
                let l = self.value(lhs, env);
                let r = self.value(rhs, env);
                let (Some(l), Some(r)) = (l, r) else {
                    return Val::Error;
                };
                let (lt, rt) = (self.ty(l), self.ty(r));
                let (hop, result) = match op {
                    ast::BinOp::Add => (BinaryOp::Add, types::add_sub(BinaryOp::Add, lt, rt)),
                    ast::BinOp::Sub => (BinaryOp::Sub, types::add_sub(BinaryOp::Sub, lt, rt)),
                    ast::BinOp::Mul => (BinaryOp::Mul, types::mul(lt, rt)),
                    ast::BinOp::Div => (BinaryOp::Div, types::div(lt, rt)),
                };
                match result {
                    Ok(ty) => self.binary(hop, l, r, ty, &e.span),
                    Err(msg) => {
                        let help =
                            unitless_help(lhs, lt, rt).or_else(|| unitless_help(rhs, rt, lt));
                        let mut d = crate::diag::Diagnostic::error(
                            "copa::type",
                            msg,
                            self.at(&e.span),
                            format!("{} {} {}", a(ty_name(lt)), op.text(), a(ty_name(rt))),
                        );
                        if self.site.is_none() {
                            d = d
                                .with_label(lhs.span.clone(), a(ty_name(lt)))
                                .with_label(rhs.span.clone(), a(ty_name(rt)));
                        }
                        d.help = help;
                        self.report(d);
                        Val::Error
                    }
                }
            }
        }
    }

    fn binary(&mut self, op: BinaryOp, l: ExprId, r: ExprId, ty: Ty, span: &Span) -> Val {
        let m = self.motion_of(l).join(self.motion_of(r));
        Val::Expr(self.push(Expr::Binary { op, lhs: l, rhs: r }, ty, m, span))
    }

    /// Elaborates an expression that must be a typed value (not a part or plane).
    pub fn value(&mut self, e: &ast::Expr, env: &Env<'_>) -> Option<ExprId> {
        match self.expr(e, env) {
            Val::Expr(id) => Some(id),
            Val::Error => None,
            Val::Part(pv) => {
                self.error("copa::type", format!("`{}` is a part, not a value", pv.part), &e.span, "a part", Some(format!("use one of its views: `{0}.head`, `{0}.tail`, `{0}.dir` (vector parts), `{0}.center`, `{0}.normal` (surfaces), `{0}.point`, `{0}.axis`", pv.part)));
                None
            }
            Val::Plane(_) => {
                self.error(
                    "copa::type",
                    "a plane is not a value",
                    &e.span,
                    "a plane",
                    Some("use `table.normal` or `table.point`".into()),
                );
                None
            }
        }
    }

    fn number(&mut self, value: f64, unit: Option<&Ident>, span: &Span) -> Val {
        let (ty, factor) = match unit {
            None => (Ty::Scalar, 1.0),
            Some(u) => match units::unit(&u.name) {
                Some(x) => x,
                None => return self.bad_unit(u),
            },
        };
        Val::Expr(self.push(Expr::Number(value * factor), ty, Motion::Static, span))
    }

    fn bad_unit(&mut self, u: &Ident) -> Val {
        self.error(
            "copa::unit",
            format!("unknown unit `{}`", u.name),
            &u.span,
            "not a unit",
            Some(units::unknown_unit_help(&u.name)),
        );
        Val::Error
    }

    fn path(&mut self, ids: &[Ident], span: &Span, env: &Env<'_>) -> Val {
        let Some(first) = ids.first() else {
            return Val::Error;
        };
        let bound = env
            .iter()
            .find(|(n, _)| *n == first.name)
            .map(|(_, v)| v.clone());
        if let Some(v) = bound {
            return match (ids.get(1), ids.len()) {
                (None, _) => v,
                (Some(view), 2) => match v {
                    Val::Part(pv) => self.part_view(&pv, view, span),
                    Val::Plane(pl) => self.plane_view(&pl, view, span),
                    Val::Error => Val::Error,
                    Val::Expr(id) => {
                        self.error(
                            "copa::wrong-view",
                            format!(
                                "`{}` is a {} and has no views",
                                first.name,
                                ty_name(self.ty(id))
                            ),
                            &view.span,
                            "not a part or plane",
                            None,
                        );
                        Val::Error
                    }
                },
                _ => self.too_long(ids, span),
            };
        }
        match (first.name.as_str(), ids.len()) {
            ("table", 1) => Val::Plane(PlaneVal::Table),
            ("table", 2) => self.plane_view(&PlaneVal::Table, &ids[1], span),
            ("world", 2) => self.world_view(&ids[1], span),
            ("gripper", 2) => self.gripper_view(&ids[1], span),
            ("world" | "gripper", 1) => {
                let views = if first.name == "world" {
                    WORLD_VIEWS
                } else {
                    GRIPPER_VIEWS
                };
                self.error(
                    "copa::type",
                    format!("`{}` needs a view", first.name),
                    span,
                    "not a value",
                    Some(format!(
                        "write one of: {}",
                        views
                            .iter()
                            .map(|v| format!("`{}.{v}`", first.name))
                            .collect::<Vec<_>>()
                            .join(", ")
                    )),
                );
                Val::Error
            }
            ("table" | "world" | "gripper", _) => self.too_long(ids, span),
            (_, 1) => self.lone_name(first, env),
            (_, n) if n <= 3 => {
                if self.scene.is_none() && self.namespace_typo(first, &ids[1]) {
                    return Val::Error;
                }
                let Some(pv) = self.named_part(first, &ids[1]) else {
                    return Val::Error;
                };
                match ids.get(2) {
                    None => Val::Part(pv),
                    Some(view) => self.part_view(&pv, view, span),
                }
            }
            _ => self.too_long(ids, span),
        }
    }

    /// `tabel.normal` without a scene: a typo of a built-in name, not an object.
    fn namespace_typo(&mut self, first: &Ident, second: &Ident) -> bool {
        for (ns, views) in [
            ("table", TABLE_VIEWS),
            ("world", WORLD_VIEWS),
            ("gripper", GRIPPER_VIEWS),
        ] {
            if views.contains(&second.name.as_str()) && suggest(&first.name, [ns]).is_some() {
                self.error(
                    "copa::unknown-name",
                    format!("unknown name `{}`", first.name),
                    &first.span,
                    "unknown name",
                    Some(format!("did you mean `{ns}.{}`?", second.name)),
                );
                return true;
            }
        }
        false
    }

    fn too_long(&mut self, ids: &[Ident], span: &Span) -> Val {
        let text: Vec<&str> = ids.iter().map(|i| i.name.as_str()).collect();
        if let Some(axis) = text.last().filter(|l| matches!(**l, "x" | "y" | "z")) {
            let point = text[..text.len() - 1].join(".");
            self.error(
                "copa::unknown-name",
                format!("`{}` has no coordinate views", point),
                span,
                "not a value",
                Some(format!(
                    "measure along an axis instead: `offset({point}, world.origin, world.{axis})`, \
                     or compare two points: `offset({point}, q, world.{axis}) >= 5 cm`; heights: \
                     `height_above_table({point})`"
                )),
            );
            return Val::Error;
        }
        self.error("copa::unknown-name", format!("`{}` has too many parts", text.join(".")), span, "expected object.part.view", Some("names are `object.part`, `object.part.view`, `table.normal`, `world.z`, `gripper.approach`".into()));
        Val::Error
    }

    fn lone_name(&mut self, name: &Ident, env: &Env<'_>) -> Val {
        if let Some(scene) = self.scene {
            if let Some(obj) = scene.object(&name.name) {
                let parts: Vec<String> = obj
                    .parts
                    .iter()
                    .map(|p| format!("`{}.{}`", obj.name, p.name))
                    .collect();
                self.error(
                    "copa::type",
                    format!("`{}` is an object; name one of its parts", name.name),
                    &name.span,
                    "an object",
                    Some(format!("parts: {}", parts.join(", "))),
                );
                return Val::Error;
            }
        }
        if self.defs.find(&name.name, self.visible).is_some()
            || PRIMITIVES.iter().any(|p| p.0 == name.name)
        {
            self.error(
                "copa::type",
                format!("`{}` is a function; call it", name.name),
                &name.span,
                "missing arguments",
                Some(format!("write `{}(...)`", name.name)),
            );
            return Val::Error;
        }
        let mut candidates: Vec<&str> = env.iter().map(|(n, _)| *n).collect();
        candidates.push("table");
        if let Some(scene) = self.scene {
            candidates.extend(scene.objects.iter().map(|o| o.name.as_str()));
        }
        let help = match suggest(&name.name, candidates.iter().copied()) {
            Some(s) => format!("did you mean `{s}`?"),
            None => "scene elements are written `object.part.view` (e.g. `spoon.handle.head`), `table.normal`, `world.z`, `gripper.approach` or `#3.head`".into(),
        };
        self.error(
            "copa::unknown-name",
            format!("unknown name `{}`", name.name),
            &name.span,
            "not defined",
            Some(help),
        );
        Val::Error
    }

    fn call(&mut self, name: &Ident, args: &[Arg], span: &Span, env: &Env<'_>) -> Val {
        if let Some(&(_, arity, sig, _)) = PRIMITIVES.iter().find(|p| p.0 == name.name) {
            if let Some(named) = args.iter().find_map(|a| a.name.as_ref()) {
                self.error(
                    "copa::arity",
                    format!("`{}` takes no named arguments", name.name),
                    &named.span,
                    "named argument",
                    Some(format!("expected `{sig}`")),
                );
                return Val::Error;
            }
            if args.len() != arity {
                self.error(
                    "copa::arity",
                    format!(
                        "`{}` takes {arity} argument{}, found {}",
                        name.name,
                        if arity == 1 { "" } else { "s" },
                        args.len()
                    ),
                    span,
                    "wrong number of arguments",
                    Some(format!("expected `{sig}`")),
                );
                return Val::Error;
            }
            let ids: Vec<Option<ExprId>> = args.iter().map(|a| self.value(&a.value, env)).collect();
            let ids: Option<Vec<ExprId>> = ids.into_iter().collect();
            let Some(ids) = ids else { return Val::Error };
            return self.primitive(&name.name, &ids, span, sig);
        }
        let defs: &'a super::signatures::Defs = self.defs;
        let Some(def) = defs.find(&name.name, self.visible) else {
            let mut all: Vec<&str> = self.defs.names(self.visible);
            all.extend(PRIMITIVES.iter().map(|p| p.0));
            let help = match suggest(&name.name, all.iter().copied()) {
                Some(s) => format!("did you mean `{}`?", self.signature_of(s)),
                None => "see `copac doc stdlib` for the available functions and constraints".into(),
            };
            self.error(
                "copa::unknown-name",
                format!("unknown function `{}`", name.name),
                &name.span,
                "not defined",
                Some(help),
            );
            return Val::Error;
        };
        match &def.kind {
            DefKind::Constraint(_) => {
                self.error(
                    "copa::type",
                    format!("`{}` is a constraint, not a value", def.name),
                    span,
                    "a constraint",
                    Some(format!(
                        "use it as a statement: `require {}`",
                        def.signature()
                    )),
                );
                Val::Error
            }
            DefKind::Function { value, .. } => {
                let Some(bound) = self.bind_args(def, args, span, env) else {
                    return Val::Error;
                };
                if !def.ok {
                    return Val::Error;
                }
                self.inlined(&def.name, span, |cx| cx.expr(value, &bound))
            }
        }
    }

    /// Runs `f` as the body of `name` inlined at `span`.
    pub fn inlined<T>(&mut self, name: &str, span: &Span, f: impl FnOnce(&mut Self) -> T) -> T {
        let outer = self.site.clone();
        if outer.is_none() {
            self.site = Some(Site {
                span: span.clone(),
                name: name.to_string(),
            });
        }
        self.depth += 1;
        let out = f(self);
        self.depth -= 1;
        self.site = outer;
        out
    }

    /// `name(sig)` for help text.
    pub fn signature_of(&self, name: &str) -> String {
        if let Some(p) = PRIMITIVES.iter().find(|p| p.0 == name) {
            return p.2.to_string();
        }
        self.defs
            .find(name, self.visible)
            .map_or(name.to_string(), Def::signature)
    }

    fn primitive(&mut self, name: &str, ids: &[ExprId], span: &Span, sig: &str) -> Val {
        let t = |i: usize| self.ty(ids[i]);
        if name == "initial" {
            let ty = t(0);
            return Val::Expr(self.push(Expr::Initial(ids[0]), ty, Motion::Static, span));
        }
        let unary = |op| (Some(op), None);
        let (un, bin): (Option<UnaryOp>, Option<BinaryOp>) = match name {
            "norm" => unary(UnaryOp::Norm),
            "normalize" => unary(UnaryOp::Normalize),
            "abs" => unary(UnaryOp::Abs),
            "dot" => (None, Some(BinaryOp::Dot)),
            "cross" => (None, Some(BinaryOp::Cross)),
            "angle" => (None, Some(BinaryOp::AngleBetween)),
            "project" => (None, Some(BinaryOp::Project)),
            "min" => (None, Some(BinaryOp::Min)),
            _ => (None, Some(BinaryOp::Max)),
        };
        let result = match (un, bin) {
            (Some(UnaryOp::Norm), _) => types::norm(t(0)),
            (Some(UnaryOp::Normalize), _) => types::normalize(t(0)),
            (Some(_), _) => types::abs(t(0)),
            (_, Some(BinaryOp::Dot)) => types::dot(t(0), t(1)),
            (_, Some(BinaryOp::Cross)) => types::cross(t(0), t(1)),
            (_, Some(BinaryOp::AngleBetween)) => types::angle(t(0), t(1)),
            (_, Some(BinaryOp::Project)) => types::project(t(0), t(1)),
            _ => types::min_max(t(0), t(1)),
        };
        let ty = match result {
            Ok(ty) => ty,
            Err(msg) => {
                let found: Vec<&str> = ids.iter().map(|&i| ty_name(self.ty(i))).collect();
                self.error(
                    "copa::type",
                    msg,
                    span,
                    format!("{name}({})", found.join(", ")),
                    Some(format!("expected `{sig}`")),
                );
                return Val::Error;
            }
        };
        match (un, bin) {
            (Some(op), _) => {
                let m = self.motion_of(ids[0]);
                Val::Expr(self.push(Expr::Unary { op, arg: ids[0] }, ty, m, span))
            }
            (_, Some(op)) => self.binary(op, ids[0], ids[1], ty, span),
            _ => Val::Error,
        }
    }
}
