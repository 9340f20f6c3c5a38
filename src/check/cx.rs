//! The checker's working state and the values it computes with.
//!
//! Checking elaborates the syntax tree directly into the HIR arena: every
//! expression that type-checks becomes a node, and calls to stdlib or user
//! definitions are inlined at the call site. [`Val`] is what an expression
//! evaluates to while checking: a typed HIR node, or a part or plane that is
//! only meaningful as a call argument or through a view (`.head`). Beside
//! the arena the checker tracks each node's [`Motion`] (does it move with the
//! gripper?) for the rigidity rule.

use super::hir::{self, Expr, ExprId, PartRef, Ty};
use super::signatures::Defs;
use crate::diag::{Diagnostic, Span};
use crate::scene::model::{PartGeometry, Scene};
use std::collections::HashMap;

/// Does a value move with the gripper?
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Motion {
    /// It is on the grasped object or the gripper.
    Moving,
    /// It is fixed in the world (table, world axes, other objects, `initial(...)`).
    Static,
    /// Cannot tell without a scene (a mark, or a grasp by mark).
    Unknown,
}

impl Motion {
    pub fn join(self, other: Motion) -> Motion {
        match (self, other) {
            (Motion::Moving, _) | (_, Motion::Moving) => Motion::Moving,
            (Motion::Unknown, _) | (_, Motion::Unknown) => Motion::Unknown,
            _ => Motion::Static,
        }
    }
}

/// The two kinds of modeled part (paper appendix, Part Modeling).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Vector,
    Surface,
}

impl Kind {
    pub fn name(self) -> &'static str {
        match self {
            Kind::Vector => "vector part",
            Kind::Surface => "surface part",
        }
    }
    pub fn of(geometry: &PartGeometry) -> Kind {
        match geometry {
            PartGeometry::Vector { .. } => Kind::Vector,
            PartGeometry::Surface { .. } => Kind::Surface,
        }
    }
}

/// A scene part as a value.
#[derive(Clone, Debug, PartialEq)]
pub struct PartVal {
    pub part: PartRef,
    /// Known from the scene; None without one.
    pub kind: Option<Kind>,
    pub motion: Motion,
}

/// A plane as a value: the table or a surface part.
#[derive(Clone, Debug, PartialEq)]
pub enum PlaneVal {
    Table,
    Surface(PartVal),
}

/// What an expression evaluates to while checking.
#[derive(Clone, Debug, PartialEq)]
pub enum Val {
    /// A typed HIR node.
    Expr(ExprId),
    Part(PartVal),
    Plane(PlaneVal),
    /// Already reported; suppresses follow-on errors.
    Error,
}

/// What the current step holds.
#[derive(Clone, Debug, PartialEq)]
pub enum Held {
    /// No grasp statement yet (reported once).
    Nothing,
    /// The grasped object's name.
    Object(String),
    /// A mark without a scene: the object is unknown.
    Unknown,
}

/// Where an inlined definition was called from.
#[derive(Clone, Debug)]
pub struct Site {
    pub span: Span,
    pub name: String,
}

/// The checker's state for one source text.
pub struct Cx<'a> {
    pub source: &'a str,
    pub scene: Option<&'a Scene>,
    pub defs: &'a Defs,
    pub prog: hir::Program,
    pub motion: Vec<Motion>,
    pub diags: Vec<Diagnostic>,
    pub held: Held,
    pub site: Option<Site>,
    /// Kinds inferred from views without a scene, to catch `x.head` + `x.normal`.
    pub kinds: HashMap<PartRef, (Kind, &'static str)>,
    /// Inlining depth, bounded because definitions can only call earlier ones.
    pub depth: usize,
    /// How many of `defs` this code may call (a definition sees only earlier ones).
    pub visible: usize,
    /// The parser dropped statements: skip "missing/empty" errors they may cause.
    pub parse_failed: bool,
}

impl<'a> Cx<'a> {
    pub fn new(source: &'a str, scene: Option<&'a Scene>, defs: &'a Defs) -> Self {
        Cx {
            source,
            scene,
            defs,
            prog: hir::Program {
                exprs: Vec::with_capacity(48),
                types: Vec::with_capacity(48),
                expr_spans: Vec::with_capacity(48),
                ..hir::Program::default()
            },
            motion: Vec::with_capacity(48),
            diags: Vec::new(),
            held: Held::Nothing,
            site: None,
            kinds: HashMap::new(),
            depth: 0,
            visible: defs.list.len(),
            parse_failed: false,
        }
    }

    /// The span recorded for a node written at `span`: the call site when inlining.
    pub fn at(&self, span: &Span) -> Span {
        match &self.site {
            Some(s) => s.span.clone(),
            None => span.clone(),
        }
    }

    /// Records a diagnostic; inside an inlined body it moves to the call site.
    pub fn report(&mut self, mut d: Diagnostic) {
        if let Some(site) = &self.site {
            d.message = format!("in `{}`: {}", site.name, d.message);
            for l in &mut d.labels {
                l.span = site.span.clone();
            }
            d.labels.truncate(1);
        }
        self.diags.push(d);
    }

    pub fn error(
        &mut self,
        code: &str,
        msg: impl Into<String>,
        span: &Span,
        label: impl Into<String>,
        help: Option<String>,
    ) {
        let mut d = Diagnostic::error(code, msg, span.clone(), label);
        d.help = help;
        self.report(d);
    }

    pub fn ty(&self, id: ExprId) -> Ty {
        self.prog.ty(id)
    }

    pub fn motion_of(&self, id: ExprId) -> Motion {
        self.motion
            .get(id.index())
            .copied()
            .unwrap_or(Motion::Unknown)
    }

    /// Appends a node, folding arithmetic on constants.
    pub fn push(&mut self, expr: Expr, ty: Ty, motion: Motion, span: &Span) -> ExprId {
        let expr = self.fold(expr);
        let span = self.at(span);
        self.motion.push(motion);
        self.prog.push(expr, ty, span)
    }

    fn number_at(&self, id: ExprId) -> Option<f64> {
        match self.prog.exprs.get(id.index()) {
            Some(Expr::Number(v)) => Some(*v),
            _ => None,
        }
    }

    fn fold(&self, expr: Expr) -> Expr {
        use hir::{BinaryOp as B, UnaryOp as U};
        match &expr {
            Expr::Unary { op: U::Neg, arg } => {
                if let Some(v) = self.number_at(*arg) {
                    return Expr::Number(-v);
                }
                if let Some(Expr::Vec3(c)) = self.prog.exprs.get(arg.index()) {
                    return Expr::Vec3(c.map(|x| -x));
                }
                expr
            }
            Expr::Binary { op, lhs, rhs } => match (self.number_at(*lhs), self.number_at(*rhs)) {
                (Some(a), Some(b)) => match op {
                    B::Add => Expr::Number(a + b),
                    B::Sub => Expr::Number(a - b),
                    B::Mul => Expr::Number(a * b),
                    B::Div if b != 0.0 => Expr::Number(a / b),
                    _ => expr,
                },
                _ => expr,
            },
            _ => expr,
        }
    }

    /// The constant value of a node, if it is one number.
    pub fn constant(&self, id: ExprId) -> Option<f64> {
        self.number_at(id)
    }

    /// The source text at a span (empty if the span is not in this source).
    pub fn text(&self, span: &Span) -> &str {
        self.source.get(span.clone()).unwrap_or("")
    }

    /// The motion of a part under the current grasp.
    pub fn part_motion(&self, object: Option<&str>) -> Motion {
        match (&self.held, object) {
            (Held::Object(held), Some(o)) => {
                if held == o {
                    Motion::Moving
                } else {
                    Motion::Static
                }
            }
            _ => Motion::Unknown,
        }
    }
}
