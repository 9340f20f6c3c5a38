//! Definitions: the stdlib (written in copa, embedded) and user definitions.
//!
//! A definition is a `constraint name(params) { require ... }` or a
//! `fn name(params) -> type = expr`. Bodies are type-checked once, with each
//! parameter bound to a placeholder of its type; calls are then inlined, so
//! the HIR never contains a call. A definition may only call definitions
//! before it, so inlining always terminates.

use super::cx::{Cx, Motion, PartVal, PlaneVal, Val};
use super::hir::{Expr, PartRef, Ty};
use super::types::ty_name;
use crate::diag::Diagnostic;
use crate::syntax::ast;
use std::collections::HashMap;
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

/// The type of a parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParamTy {
    Value(Ty),
    /// A scene part (`spoon.handle`, `#3`).
    Part,
    /// The table or a surface part.
    Plane,
}

impl ParamTy {
    pub fn parse(word: &str) -> Option<ParamTy> {
        Some(match word {
            "point" => ParamTy::Value(Ty::Point),
            "direction" => ParamTy::Value(Ty::Direction),
            "vector" => ParamTy::Value(Ty::Vector),
            "length" => ParamTy::Value(Ty::Length),
            "angle" => ParamTy::Value(Ty::Angle),
            "scalar" => ParamTy::Value(Ty::Scalar),
            "vec3" => ParamTy::Value(Ty::Vec3),
            "part" => ParamTy::Part,
            "plane" => ParamTy::Plane,
            _ => return None,
        })
    }
    pub fn name(self) -> &'static str {
        match self {
            ParamTy::Value(t) => ty_name(t),
            ParamTy::Part => "part",
            ParamTy::Plane => "plane",
        }
    }
}

pub const TYPE_NAMES: &[&str] = &[
    "point",
    "direction",
    "vector",
    "length",
    "angle",
    "scalar",
    "vec3",
    "part",
    "plane",
];

#[derive(Clone, Debug)]
pub struct ParamSig {
    pub name: String,
    pub ty: ParamTy,
    pub default: Option<ast::Expr>,
}

#[derive(Clone, Debug)]
pub enum DefKind {
    Constraint(Vec<ast::ConstraintStmt>),
    Function { ret: Ty, value: ast::Expr },
}

/// One definition.
#[derive(Clone, Debug)]
pub struct Def {
    pub name: String,
    pub doc: String,
    pub params: Vec<ParamSig>,
    pub kind: DefKind,
    pub stdlib: bool,
    /// False if its body had errors (calls to it are not inlined).
    pub ok: bool,
}

impl Def {
    /// `name(a: point, b: direction, within: angle = 3 deg)` (`-> length` for functions).
    pub fn signature(&self) -> String {
        let params: Vec<String> = self
            .params
            .iter()
            .map(|p| match &p.default {
                Some(d) => format!(
                    "{}: {} = {}",
                    p.name,
                    p.ty.name(),
                    crate::syntax::fmt::expr(d)
                ),
                None => format!("{}: {}", p.name, p.ty.name()),
            })
            .collect();
        match &self.kind {
            DefKind::Constraint(_) => format!("{}({})", self.name, params.join(", ")),
            DefKind::Function { ret, .. } => {
                format!("{}({}) -> {}", self.name, params.join(", "), ty_name(*ret))
            }
        }
    }
    pub fn is_constraint(&self) -> bool {
        matches!(self.kind, DefKind::Constraint(_))
    }
}

/// Definitions visible to a program: its own, then (through `parent`) the
/// stdlib's, which are never copied.
#[derive(Clone, Debug, Default)]
pub struct Defs {
    pub list: Vec<Def>,
    index: HashMap<String, usize>,
    pub parent: Option<&'static Defs>,
}

impl Defs {
    /// An empty set of user definitions on top of the stdlib.
    pub fn with_parent(parent: &'static Defs) -> Self {
        Defs {
            parent: Some(parent),
            ..Defs::default()
        }
    }

    /// Looks `name` up among the first `visible` own definitions, then the parent's.
    pub fn find(&self, name: &str, visible: usize) -> Option<&Def> {
        self.index
            .get(name)
            .filter(|&&i| i < visible)
            .and_then(|&i| self.list.get(i))
            .or_else(|| self.parent.and_then(|p| p.find(name, p.list.len())))
    }

    /// Every visible definition name.
    pub fn names(&self, visible: usize) -> Vec<&str> {
        let mut out: Vec<&str> = self
            .list
            .iter()
            .take(visible)
            .map(|d| d.name.as_str())
            .collect();
        if let Some(p) = self.parent {
            out.extend(p.list.iter().map(|d| d.name.as_str()));
        }
        out
    }
    fn push(&mut self, def: Def) {
        self.index.insert(def.name.clone(), self.list.len());
        self.list.push(def);
    }
}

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
