//! Definition signatures as data: parameter types, a definition's kind and
//! body, and the set of definitions a program sees. Building and checking
//! them is [`super::defs`]; the checking context holds a [`Defs`], so these
//! types live apart from both and neither file imports the other back.

use super::hir::Ty;
use super::types::ty_name;
use crate::syntax::ast;
use std::collections::HashMap;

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
    pub(super) fn push(&mut self, def: Def) {
        self.index.insert(def.name.clone(), self.list.len());
        self.list.push(def);
    }
}
