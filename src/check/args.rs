//! Call arguments: binding them to parameters and checking their types.
//!
//! Arguments are positional, then named (`along: table.normal`); missing
//! ones take the parameter's default. Each must fit its parameter's type; a
//! surface part is accepted where a `plane` is expected. Every mismatch says
//! what was expected, what was found, and how to write it (`write 5 cm`).

use super::cx::{Cx, PlaneVal, Val};
use super::elab::Env;
use super::hir::Ty;
use super::signatures::{Def, ParamSig, ParamTy};
use super::types::{a, ty_name};
use crate::diag::Span;
use crate::syntax::ast::{self, Arg};
use crate::syntax::suggest;

impl Cx<'_> {
    /// Binds call arguments to a definition's parameters and checks their types.
    pub fn bind_args<'d>(
        &mut self,
        def: &'d Def,
        args: &[Arg],
        span: &Span,
        env: &Env<'_>,
    ) -> Option<Vec<(&'d str, Val)>> {
        let mut slots: Vec<Option<Val>> = vec![None; def.params.len()];
        let mut ok = true;
        let mut named_seen = false;
        for (i, arg) in args.iter().enumerate() {
            let index = match &arg.name {
                None if named_seen => {
                    self.error(
                        "copa::arity",
                        "a positional argument after a named one",
                        &arg.value.span,
                        "positional",
                        Some(format!("expected `{}`", def.signature())),
                    );
                    ok = false;
                    continue;
                }
                None if i >= def.params.len() => {
                    self.error(
                        "copa::arity",
                        format!(
                            "`{}` takes {} argument{}, found {}",
                            def.name,
                            def.params.len(),
                            if def.params.len() == 1 { "" } else { "s" },
                            args.len()
                        ),
                        &arg.value.span,
                        "extra argument",
                        Some(format!("expected `{}`", def.signature())),
                    );
                    ok = false;
                    continue;
                }
                None => i,
                Some(n) => {
                    named_seen = true;
                    match def.params.iter().position(|p| p.name == n.name) {
                        Some(k) => k,
                        None => {
                            let help = match suggest(
                                &n.name,
                                def.params.iter().map(|p| p.name.as_str()),
                            ) {
                                Some(s) => {
                                    format!("did you mean `{s}:`? expected `{}`", def.signature())
                                }
                                None => format!("expected `{}`", def.signature()),
                            };
                            self.error(
                                "copa::arity",
                                format!("`{}` has no parameter `{}`", def.name, n.name),
                                &n.span,
                                "unknown parameter",
                                Some(help),
                            );
                            ok = false;
                            continue;
                        }
                    }
                }
            };
            let v = self.expr(&arg.value, env);
            let p = &def.params[index];
            if slots[index].is_some() {
                self.error(
                    "copa::arity",
                    format!("argument `{}` is given twice", p.name),
                    &arg.value.span,
                    "again here",
                    Some(format!("expected `{}`", def.signature())),
                );
                ok = false;
                continue;
            }
            match self.expect_param(&v, p, &def.name, &arg.value) {
                Some(v) => slots[index] = Some(v),
                None => ok = false,
            }
        }
        let mut bound = Vec::with_capacity(slots.len());
        for (p, slot) in def.params.iter().zip(slots) {
            match slot {
                Some(v) => bound.push((p.name.as_str(), v)),
                None if !ok => {}
                None => match &p.default {
                    Some(d) => {
                        let v = self.inlined(&def.name, span, |cx| cx.expr(d, &[]));
                        bound.push((p.name.as_str(), v));
                    }
                    None => {
                        self.error(
                            "copa::arity",
                            format!(
                                "`{}` is missing argument `{}: {}`",
                                def.name,
                                p.name,
                                p.ty.name()
                            ),
                            span,
                            "missing argument",
                            Some(format!("expected `{}`", def.signature())),
                        );
                        ok = false;
                    }
                },
            }
        }
        ok.then_some(bound)
    }

    /// Checks that `v` fits parameter `p`, converting a surface part to a plane.
    pub fn expect_param(
        &mut self,
        v: &Val,
        p: &ParamSig,
        fname: &str,
        arg: &ast::Expr,
    ) -> Option<Val> {
        let want = p.ty.name();
        let mismatch = |cx: &mut Self, found: String, help: Option<String>| {
            cx.error(
                "copa::type",
                format!(
                    "argument `{}` of `{fname}` must be {}, found {found}",
                    p.name,
                    a(want)
                ),
                &arg.span,
                format!("expected {}", a(want)),
                help,
            );
            None
        };
        match (p.ty, v) {
            (_, Val::Error) => None,
            (ParamTy::Value(t), Val::Expr(id)) => {
                let have = self.ty(*id);
                if have == t {
                    return Some(v.clone());
                }
                let help = super::units::unitless_help(arg, have, t).or_else(|| match (have, t) {
                    (Ty::Length, Ty::Angle) => Some("an angle is written in deg or rad, e.g. `5 deg`".into()),
                    (Ty::Angle, Ty::Length) => Some("a length is written in mm, cm or m, e.g. `5 cm`".into()),
                    (Ty::Vector, Ty::Point) => Some("a vector is a displacement; a point is `q + v` or a part's `.head`/`.center`".into()),
                    (Ty::Vec3 | Ty::Vector, Ty::Direction) => Some("make it a unit direction with `normalize(...)`".into()),
                    (Ty::Point, Ty::Direction) => Some("a point is not a direction: use `.dir`, `.normal` or `.axis` of a part, or `normalize(p - q)`".into()),
                    (Ty::Direction, Ty::Point) => Some("a direction is not a point: use `.head`, `.tail`, `.center` or `.point`".into()),
                    _ => None,
                });
                mismatch(self, a(ty_name(have)), help)
            }
            (ParamTy::Value(t), Val::Part(pv)) => {
                let views = match t {
                    Ty::Point => ".head, .tail, .center or .point",
                    Ty::Direction => ".dir, .normal or .axis",
                    _ => "a view",
                };
                mismatch(
                    self,
                    format!("the part `{}`", pv.part),
                    Some(format!("pass one of its views: {views}")),
                )
            }
            (ParamTy::Value(_), Val::Plane(_)) => mismatch(
                self,
                "a plane".into(),
                Some("use `table.normal` or `table.point`".into()),
            ),
            (ParamTy::Part, Val::Part(_)) | (ParamTy::Plane, Val::Plane(_)) => Some(v.clone()),
            (ParamTy::Plane, Val::Part(pv)) => {
                if self.require_kind(pv, super::cx::Kind::Surface, "normal", &arg.span) {
                    Some(Val::Plane(PlaneVal::Surface(pv.clone())))
                } else {
                    None
                }
            }
            (ParamTy::Part, Val::Expr(id)) => {
                let have = self.ty(*id);
                mismatch(
                    self,
                    a(ty_name(have)),
                    Some(
                        "pass the part itself, like `spoon.handle` or `#3`, without a view".into(),
                    ),
                )
            }
            (ParamTy::Part, Val::Plane(_)) => mismatch(
                self,
                "a plane".into(),
                Some("pass a part like `cup.rim` or `#3`".into()),
            ),
            (ParamTy::Plane, Val::Expr(id)) => {
                let have = self.ty(*id);
                mismatch(
                    self,
                    a(ty_name(have)),
                    Some("pass `table` or a surface part like `cup.rim`, without a view".into()),
                )
            }
        }
    }
}
