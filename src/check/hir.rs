//! The checked program: a typed, span-free form of a copa program.
//!
//! This is the contract between the checker (which produces it) and the
//! lowering to the loss graph (which consumes it). Stdlib calls are already
//! inlined, so only primitive relations over typed expressions remain.
//! Expressions live in an arena ([`Program::exprs`]) and are referred to by
//! [`ExprId`]; operands always have smaller ids than their users. Spans are
//! kept in side tables ([`Program::expr_spans`], [`Constraint::span`]) so the
//! lowering never has to look at syntax.
//!
//! All numbers are SI: lengths in metres, angles in radians.

use crate::diag::Span;
use serde::Serialize;

/// Handle of an expression in [`Program::exprs`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct ExprId(pub u32);

impl ExprId {
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// The type of a value. Checked before the HIR is built; repeated here so the
/// lowering can dispatch without re-inferring.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Ty {
    /// Dimensionless number.
    Scalar,
    /// Metres.
    Length,
    /// Radians.
    Angle,
    /// A position in the base frame.
    Point,
    /// A displacement (difference of points), in metres.
    Vector,
    /// A unit vector, dimensionless.
    Direction,
    /// A dimensionless 3-vector that need not be unit: the cross product or
    /// the sum/difference of two directions, a direction times a scalar.
    Vec3,
}

/// How a part is named in the program.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PartRef {
    /// `spoon.handle`
    Named { object: String, part: String },
    /// `#3`: the mark number the model saw; the scene maps it to a part.
    Mark(u32),
}

impl std::fmt::Display for PartRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PartRef::Named { object, part } => write!(f, "{object}.{part}"),
            PartRef::Mark(n) => write!(f, "#{n}"),
        }
    }
}

/// Which point of a part.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PointAnchor {
    /// Vector part: the labelled end, farther from the robot.
    Head,
    /// Vector part: the other end.
    Tail,
    /// Surface part: the fitted center. Vector part: the midpoint.
    Center,
    /// The part's representative point, the paper's "Point A": a vector
    /// part's head, a surface part's center ([`crate::scene::model::PartGeometry::point`]).
    /// Only emitted when the part kind is unknown (no scene); with a scene
    /// the checker resolves it to `Head` or `Center`.
    Point,
}

/// Which direction of a part.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DirView {
    /// Vector part: unit vector from tail to head.
    Dir,
    /// Surface part: unit normal (faces the camera when modeled).
    Normal,
    /// The part's representative direction, the paper's "Vector A": a vector
    /// part's tail→head, a surface part's normal
    /// ([`crate::scene::model::PartGeometry::direction`]). Only emitted when
    /// the part kind is unknown (no scene); with a scene it becomes `Dir` or `Normal`.
    Axis,
}

/// A world (base-frame) axis, always static.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum WorldAxis {
    X,
    Y,
    Z,
}

/// An axis of the gripper's TCP frame; always moving.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GripperAxis {
    /// TCP +z: from the hand towards the fingertips (Panda convention).
    Approach,
    /// TCP +y: the direction the fingers close along.
    Closing,
    /// TCP +x: approach × closing completes the frame.
    Normal,
}

/// Unary operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum UnaryOp {
    /// Negation of a scalar-like value, a vector or a direction.
    Neg,
    /// Euclidean norm of a vector (Length) or direction (Scalar).
    Norm,
    /// Unit vector of a vector: Vector -> Direction.
    Normalize,
    /// Absolute value of a scalar-like value.
    Abs,
}

/// Binary operators. Result types follow the checker's rules, e.g.
/// Point − Point = Vector, Point + Vector = Point, Vector · Direction = Length,
/// Direction × Direction = Vec3. The node's entry in [`Program::types`] is
/// authoritative.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BinaryOp {
    Add,
    Sub,
    /// Scalar-like × scalar-like, or scalar × vector/direction.
    Mul,
    /// Divide by a scalar-like value.
    Div,
    Dot,
    Cross,
    /// Unsigned angle in [0, π] between two vectors/directions.
    AngleBetween,
    /// Projection of the lhs vector onto the rhs direction (a Vector).
    Project,
    Min,
    Max,
}

/// One expression node.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Expr {
    /// A number in SI units; its [`Ty`] says which (Scalar, Length, Angle).
    Number(f64),
    /// A constant 3-vector in the base frame (Point, Vector or Direction by type).
    Vec3([f64; 3]),
    /// A point of a scene part. Moving iff the part is on the grasped object.
    PartPoint {
        part: PartRef,
        anchor: PointAnchor,
    },
    /// A direction of a scene part. Moving iff the part is on the grasped object.
    PartDirection {
        part: PartRef,
        view: DirView,
    },
    /// A point on the table plane (static).
    TablePoint,
    /// The table's unit normal, pointing up (static).
    TableNormal,
    /// A base-frame unit axis (static).
    WorldAxis(WorldAxis),
    /// A unit axis of the gripper's TCP frame (moving).
    GripperAxis(GripperAxis),
    /// The TCP point between the fingertips (moving).
    GripperPoint,
    /// The value of the operand at the current, pre-solve pose: static.
    /// `initial(spoon.handle.head)` is "Point C's current position".
    Initial(ExprId),
    Unary {
        op: UnaryOp,
        arg: ExprId,
    },
    Binary {
        op: BinaryOp,
        lhs: ExprId,
        rhs: ExprId,
    },
}

/// Hard constraints are enforced; soft ones are least-squares terms.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Strength {
    /// `require`
    Hard,
    /// `prefer ... weight w` (default weight 1).
    Soft { weight: f64 },
}

/// A primitive relation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Relation {
    /// lhs == rhs; both of one type. For Point/Vector/Direction this is
    /// component-wise (three residuals).
    Eq { lhs: ExprId, rhs: ExprId },
    /// lhs <= rhs; scalar-like of one type. `a >= b` is stored as `b <= a`.
    Le { lhs: ExprId, rhs: ExprId },
    /// lo <= expr <= hi; scalar-like of one type.
    Range {
        lo: ExprId,
        expr: ExprId,
        hi: ExprId,
    },
}

/// One primitive constraint of a pose.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Constraint {
    pub strength: Strength,
    pub relation: Relation,
    /// Human-readable text of what it means, for the report:
    /// the source line, or `parallel(spoon.handle.dir, table.normal)` for a
    /// stdlib call with the inner relation's index, e.g. `collinear_opposite[2]`.
    pub label: String,
    /// Where in the user's program (the stdlib call site when inlined).
    #[serde(skip)]
    pub span: Span,
}

/// A subsequent action after reaching a pose (paper appendix, table IV).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Action {
    /// Translate the TCP by `distance` metres along a base-frame unit vector:
    /// `move down 7 cm` is `[0,0,-1]`, `move left` is `+y`, `move 5 cm along -world.x`
    /// is `-x` (`move forward`/`backward` are gripper moves, see [`Action::MoveGripper`]).
    MoveWorld { direction: [f64; 3], distance: f64 },
    /// Translate along a TCP axis (sign ±1): `move forward 2 cm` is
    /// `(Approach, +1)`, `move backward` (or `back`) is `(Approach, -1)`.
    MoveGripper {
        axis: GripperAxis,
        sign: f64,
        distance: f64,
    },
    /// Turn the end effector about its approach (flange z / joint 7) axis,
    /// through the TCP, by `angle` radians (positive = right-handed about +z).
    Rotate { angle: f64 },
    /// `open gripper`
    Open,
    /// `close gripper`
    Close,
}

/// A target pose block and the actions that follow it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Pose {
    pub name: String,
    /// Indices into [`Program::constraints`].
    pub constraints: Vec<usize>,
    /// Actions after reaching this pose, in order, before the next pose.
    pub then: Vec<Action>,
    #[serde(skip)]
    pub span: Span,
}

/// One grasp and the poses reached while holding it. A long-horizon program
/// has several steps.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Step {
    pub grasp: PartRef,
    #[serde(skip)]
    pub grasp_span: Span,
    pub poses: Vec<Pose>,
}

/// A checked program.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Program {
    /// The `copa N` version line.
    pub version: u32,
    /// The task instruction.
    pub task: String,
    pub steps: Vec<Step>,
    pub constraints: Vec<Constraint>,
    /// The expression arena; operands before users.
    pub exprs: Vec<Expr>,
    /// `types[i]` is the type of `exprs[i]`.
    pub types: Vec<Ty>,
    /// `expr_spans[i]` is where `exprs[i]` came from (call site if inlined).
    #[serde(skip)]
    pub expr_spans: Vec<Span>,
}

impl Program {
    pub fn expr(&self, id: ExprId) -> &Expr {
        &self.exprs[id.index()]
    }

    pub fn ty(&self, id: ExprId) -> Ty {
        self.types[id.index()]
    }

    /// Appends a node and returns its handle.
    pub fn push(&mut self, expr: Expr, ty: Ty, span: Span) -> ExprId {
        let id = ExprId(self.exprs.len() as u32);
        self.exprs.push(expr);
        self.types.push(ty);
        self.expr_spans.push(span);
        id
    }
}
