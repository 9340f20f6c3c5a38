//! Definitions: the stdlib (written in copa, embedded) and user definitions.
//!
//! A definition is a `constraint name(params) { require ... }` or a
//! `fn name(params) -> type = expr`. Bodies are type-checked once, with each
//! parameter bound to a placeholder of its type; calls are then inlined, so
//! the HIR never contains a call. A definition may only call definitions
//! before it, so inlining always terminates.

use super::cx::{Cx, Motion, PartVal, PlaneVal, Val};
use super::hir::{Expr, PartRef};
use super::signatures::{Def, DefKind, Defs, ParamSig, ParamTy, TYPE_NAMES};
use super::types::ty_name;
use crate::diag::Diagnostic;
use crate::syntax::ast;
use std::sync::OnceLock;

/// The stdlib sources, in load order.
pub const STDLIB_FILES: &[(&str, &str)] = &[
    (
        "stdlib/measure.copa",
        include_str!("../../stdlib/measure.copa"),
    ),
    ("stdlib/paper.copa", include_str!("../../stdlib/paper.copa")),
    (
        "stdlib/geometry.copa",
        include_str!("../../stdlib/geometry.copa"),
    ),
];

/// The parsed and checked stdlib.
pub struct Stdlib {
    pub defs: Defs,
    /// Problems in the stdlib itself, with the file text they refer to; a test
    /// keeps this empty.
    pub diagnostics: Vec<(String, String, Vec<Diagnostic>)>,
}

/// The stdlib, parsed and checked on first use.
pub fn stdlib() -> &'static Stdlib {
    static STDLIB: OnceLock<Stdlib> = OnceLock::new();
    STDLIB.get_or_init(|| {
        let mut defs = Defs::default();
        let mut diagnostics = Vec::new();
        for (name, text) in STDLIB_FILES {
            let (file, mut diags) = crate::syntax::parse(text);
            if let Some(file) = file {
                for item in &file.items {
                    if let ast::ItemKind::Def(d) = &item.kind {
                        add_definition(&mut defs, d, text, None, true, &mut diags);
                    }
                }
            }
            if !diags.is_empty() {
                diagnostics.push((name.to_string(), text.to_string(), diags));
            }
        }
        Stdlib { defs, diagnostics }
    })
}

/// Checks a definition and adds it to `defs`. Problems go to `diags`.
pub fn add_definition(
    defs: &mut Defs,
    d: &ast::Definition,
    source: &str,
    scene: Option<&crate::scene::model::Scene>,
    stdlib: bool,
    diags: &mut Vec<Diagnostic>,
) {
    if let Some(prev) = defs.find(&d.name.name, defs.list.len()) {
        let what = if prev.stdlib {
            "the stdlib"
        } else {
            "this program"
        };
        diags.push(
            Diagnostic::error(
                "copa::duplicate",
                format!("`{}` is already defined in {what}", d.name.name),
                d.name.span.clone(),
                "defined again here",
            )
            .with_help("choose another name"),
        );
        return;
    }
    let mut ok = true;
    let mut params = Vec::new();
    for p in &d.params {
        let Some(ty) = ParamTy::parse(&p.ty.name) else {
            let help = match crate::syntax::suggest(&p.ty.name, TYPE_NAMES.iter().copied()) {
                Some(s) => format!("did you mean `{s}`? types: {}", TYPE_NAMES.join(", ")),
                None => format!("types: {}", TYPE_NAMES.join(", ")),
            };
            diags.push(
                Diagnostic::error(
                    "copa::unknown-type",
                    format!("unknown type `{}`", p.ty.name),
                    p.ty.span.clone(),
                    "not a type",
                )
                .with_help(help),
            );
            ok = false;
            continue;
        };
        if params.iter().any(|q: &ParamSig| q.name == p.name.name) {
            diags.push(Diagnostic::error(
                "copa::duplicate",
                format!("parameter `{}` appears twice", p.name.name),
                p.name.span.clone(),
                "repeated",
            ));
            ok = false;
        }
        params.push(ParamSig {
            name: p.name.name.clone(),
            ty,
            default: p.default.clone(),
        });
    }
    let kind = match &d.body {
        ast::DefBody::Constraint(items) => DefKind::Constraint(
            items
                .iter()
                .filter_map(|b| match &b.kind {
                    ast::BodyKind::Constraint(c) => Some(c.clone()),
                    ast::BodyKind::Comment(_) => None,
                })
                .collect(),
        ),
        ast::DefBody::Function { ret, value } => match ParamTy::parse(&ret.name) {
            Some(ParamTy::Value(t)) => DefKind::Function {
                ret: t,
                value: value.clone(),
            },
            _ => {
                diags.push(
                    Diagnostic::error("copa::unknown-type", format!("`{}` cannot be returned", ret.name), ret.span.clone(), "not a value type")
                        .with_help("a function returns point, direction, vector, vec3, length, angle or scalar"),
                );
                return;
            }
        },
    };
    let def = Def {
        name: d.name.name.clone(),
        doc: d.doc.join(" "),
        params,
        kind,
        stdlib,
        ok,
    };
    if ok {
        let before = diags.len();
        check_body(defs, &def, d, source, scene, diags);
        ok = diags[before..].iter().all(|x| !x.is_error());
    }
    defs.push(Def { ok, ..def });
}

/// Type-checks a body with each parameter bound to a placeholder.
fn check_body(
    defs: &Defs,
    def: &Def,
    d: &ast::Definition,
    source: &str,
    scene: Option<&crate::scene::model::Scene>,
    diags: &mut Vec<Diagnostic>,
) {
    let mut cx = Cx::new(source, scene, defs);
    cx.visible = defs.list.len();
    cx.held = super::cx::Held::Unknown;
    let mut env = Vec::new();
    for (p, ast_p) in def.params.iter().zip(&d.params) {
        let val = placeholder(&mut cx, p, &ast_p.name.span);
        if let Some(default) = &p.default {
            let dv = cx.expr(default, &[]);
            cx.expect_param(&dv, p, &def.name, default);
        }
        env.push((p.name.as_str(), val));
    }
    match &def.kind {
        DefKind::Constraint(stmts) => {
            if stmts.is_empty() {
                cx.error(
                    "copa::empty",
                    format!("constraint `{}` has no body", def.name),
                    &d.name.span,
                    "empty",
                    Some("add `require ...` lines".into()),
                );
            }
            for s in stmts {
                let _ = cx.relations(s, &env, super::hir::Strength::Hard);
            }
        }
        DefKind::Function { ret, value } => {
            let v = cx.expr(value, &env);
            if let Val::Expr(id) = v {
                if cx.ty(id) != *ret {
                    cx.error(
                        "copa::type",
                        format!(
                            "`{}` is declared to return a {} but its value is a {}",
                            def.name,
                            ty_name(*ret),
                            ty_name(cx.ty(id))
                        ),
                        &value.span,
                        format!("this is a {}", ty_name(cx.ty(id))),
                        None,
                    );
                }
            }
        }
    }
    diags.extend(cx.diags);
}

fn placeholder(cx: &mut Cx<'_>, p: &ParamSig, span: &crate::diag::Span) -> Val {
    let part = || PartVal {
        part: PartRef::Named {
            object: "<param>".into(),
            part: p.name.clone(),
        },
        kind: None,
        motion: Motion::Unknown,
    };
    match p.ty {
        ParamTy::Value(t) => Val::Expr(cx.push(Expr::Number(0.0), t, Motion::Unknown, span)),
        ParamTy::Part => Val::Part(part()),
        ParamTy::Plane => Val::Plane(PlaneVal::Surface(part())),
    }
}
