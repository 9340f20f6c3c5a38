//! The syntax tree of a copa program: what was written, with byte spans.
//!
//! The tree keeps everything [`crate::syntax::fmt`] needs to print the
//! program back (comments, blank lines, named arguments) and nothing about
//! meaning: names are unresolved, units are unchecked words and types are
//! unknown. The checker gives it meaning. Spans are byte ranges into the text
//! that was parsed.

use crate::diag::Span;

/// An identifier with where it was written.
#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

/// A whole file: its top-level items in source order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct File {
    pub items: Vec<Item>,
}

/// A top-level item.
#[derive(Clone, Debug, PartialEq)]
pub struct Item {
    pub kind: ItemKind,
    pub span: Span,
    /// A blank line separated this item from the previous one.
    pub blank_before: bool,
    /// A `// comment` at the end of the item's (last) line.
    pub trailing_comment: Option<String>,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ItemKind {
    /// `copa 1`
    Version(u32),
    /// `task "..."`
    Task(String),
    /// `grasp spoon.handle` / `grasp #3`
    Grasp(PartRef),
    /// `pose name { ... }`
    Pose(PoseBlock),
    /// `then move down 7 cm`
    Then(Action),
    /// `constraint name(params) { ... }` or `fn name(params) -> ty = expr`
    Def(Definition),
    /// A comment on its own line (text after `//`, or after `///` if `doc`).
    Comment { text: String, doc: bool },
}

/// What `grasp` names.
#[derive(Clone, Debug, PartialEq)]
pub enum PartRef {
    /// `spoon.handle` (the checker insists on exactly two words).
    Path(Vec<Ident>),
    /// `#3`
    Mark { number: u32, span: Span },
}

/// A target pose block.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseBlock {
    /// None when written `pose {`: the checker names it `pose_N`.
    pub name: Option<Ident>,
    pub body: Vec<BodyItem>,
    /// Span of the whole block, header to `}`.
    pub span: Span,
}

/// A line inside a block.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyItem {
    pub kind: BodyKind,
    pub span: Span,
    pub blank_before: bool,
    pub trailing_comment: Option<String>,
}

#[derive(Clone, Debug, PartialEq)]
pub enum BodyKind {
    Constraint(ConstraintStmt),
    Comment(String),
}

/// `require ...` or `prefer ... [weight w]`.
#[derive(Clone, Debug, PartialEq)]
pub struct ConstraintStmt {
    pub strength: StrengthKw,
    /// `first op1 e1 op2 e2 ...`; with no comparison it must be a constraint call.
    pub first: Expr,
    pub rest: Vec<(CmpOp, Expr)>,
    pub weight: Option<Expr>,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StrengthKw {
    Require,
    Prefer,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CmpOp {
    Eq,
    Le,
    Ge,
    /// `<`: treated as `<=` (a solver cannot tell them apart).
    Lt,
    /// `>`: treated as `>=`.
    Gt,
}

impl CmpOp {
    pub fn text(self) -> &'static str {
        match self {
            CmpOp::Eq => "==",
            CmpOp::Le => "<=",
            CmpOp::Ge => ">=",
            CmpOp::Lt => "<",
            CmpOp::Gt => ">",
        }
    }
}

/// An action after a pose.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// `move down 7 cm`: a direction word and a distance.
    MoveWord {
        word: Ident,
        distance: Expr,
    },
    /// `move 5 cm along world.x`
    MoveAlong {
        distance: Expr,
        axis: Expr,
    },
    /// `rotate 180 deg`
    Rotate {
        angle: Expr,
    },
    Open,
    Close,
}

/// A reusable constraint or expression.
#[derive(Clone, Debug, PartialEq)]
pub struct Definition {
    /// The `///` lines just before it, joined with spaces.
    pub doc: Vec<String>,
    pub name: Ident,
    pub params: Vec<Param>,
    pub body: DefBody,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum DefBody {
    /// `constraint name(...) { require ... }`
    Constraint(Vec<BodyItem>),
    /// `fn name(...) -> ty = expr`
    Function { ret: Ident, value: Expr },
}

/// `name: type` or `name: type = default`.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    pub name: Ident,
    pub ty: Ident,
    pub default: Option<Expr>,
}

/// An expression.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
}

impl BinOp {
    pub fn text(self) -> &'static str {
        match self {
            BinOp::Add => "+",
            BinOp::Sub => "-",
            BinOp::Mul => "*",
            BinOp::Div => "/",
        }
    }
    /// Binding strength: higher binds tighter.
    pub fn precedence(self) -> u8 {
        match self {
            BinOp::Add | BinOp::Sub => 1,
            BinOp::Mul | BinOp::Div => 2,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    /// `5 cm`, `3 deg`, `0.5`: the unit word is checked later.
    Number {
        value: f64,
        unit: Option<Ident>,
    },
    /// `[0, 0, 1]` or `[0, 0, 5] cm`.
    Vector {
        components: [f64; 3],
        unit: Option<Ident>,
    },
    /// `spoon.handle.head`, `table`, `world.z`, a parameter name.
    Path(Vec<Ident>),
    /// `#3` or `#3.head`.
    Mark {
        number: u32,
        view: Option<Ident>,
    },
    /// `angle(a, b)`, `parallel(a, b)`, `initial(p)`.
    Call {
        name: Ident,
        args: Vec<Arg>,
    },
    Neg(Box<Expr>),
    Binary {
        op: BinOp,
        lhs: Box<Expr>,
        rhs: Box<Expr>,
    },
}

/// A call argument, positional or `name: value`.
#[derive(Clone, Debug, PartialEq)]
pub struct Arg {
    pub name: Option<Ident>,
    pub value: Expr,
}

/// Sets every span in the tree to `0..0`, so two trees can be compared for
/// shape alone (used by the formatter round-trip tests).
pub fn clear_spans(file: &mut File) {
    for item in &mut file.items {
        item.span = 0..0;
        match &mut item.kind {
            ItemKind::Grasp(r) => clear_part_ref(r),
            ItemKind::Pose(p) => {
                p.span = 0..0;
                if let Some(n) = &mut p.name {
                    n.span = 0..0;
                }
                p.body.iter_mut().for_each(clear_body);
            }
            ItemKind::Then(a) => match a {
                Action::MoveWord { word, distance } => {
                    word.span = 0..0;
                    clear_expr(distance);
                }
                Action::MoveAlong { distance, axis } => {
                    clear_expr(distance);
                    clear_expr(axis);
                }
                Action::Rotate { angle } => clear_expr(angle),
                Action::Open | Action::Close => {}
            },
            ItemKind::Def(d) => {
                d.span = 0..0;
                d.name.span = 0..0;
                for p in &mut d.params {
                    p.name.span = 0..0;
                    p.ty.span = 0..0;
                    if let Some(e) = &mut p.default {
                        clear_expr(e);
                    }
                }
                match &mut d.body {
                    DefBody::Constraint(body) => body.iter_mut().for_each(clear_body),
                    DefBody::Function { ret, value } => {
                        ret.span = 0..0;
                        clear_expr(value);
                    }
                }
            }
            ItemKind::Version(_) | ItemKind::Task(_) | ItemKind::Comment { .. } => {}
        }
    }
}

fn clear_part_ref(r: &mut PartRef) {
    match r {
        PartRef::Path(ids) => ids.iter_mut().for_each(|i| i.span = 0..0),
        PartRef::Mark { span, .. } => *span = 0..0,
    }
}

fn clear_body(b: &mut BodyItem) {
    b.span = 0..0;
    if let BodyKind::Constraint(c) = &mut b.kind {
        c.span = 0..0;
        clear_expr(&mut c.first);
        for (_, e) in &mut c.rest {
            clear_expr(e);
        }
        if let Some(w) = &mut c.weight {
            clear_expr(w);
        }
    }
}

fn clear_expr(e: &mut Expr) {
    e.span = 0..0;
    match &mut e.kind {
        ExprKind::Number { unit, .. } | ExprKind::Vector { unit, .. } => {
            if let Some(u) = unit {
                u.span = 0..0;
            }
        }
        ExprKind::Path(ids) => ids.iter_mut().for_each(|i| i.span = 0..0),
        ExprKind::Mark { view, .. } => {
            if let Some(v) = view {
                v.span = 0..0;
            }
        }
        ExprKind::Call { name, args } => {
            name.span = 0..0;
            for a in args {
                if let Some(n) = &mut a.name {
                    n.span = 0..0;
                }
                clear_expr(&mut a.value);
            }
        }
        ExprKind::Neg(inner) => clear_expr(inner),
        ExprKind::Binary { lhs, rhs, .. } => {
            clear_expr(lhs);
            clear_expr(rhs);
        }
    }
}
