//! Lowering: one pose block of a checked [`hir::Program`] plus a [`Scene`]
//! becomes a [`LossGraph`].
//!
//! Parts are looked up in the scene and become constant leaves, except the
//! parts of the object in the hand (while it is held) and the gripper's own
//! point and axes: those become moving leaves, rigid with the unknown pose.
//! `initial(e)` is evaluated at the pose block's start state and becomes a
//! constant. Each relation becomes residual rows: an equality of scalar-like
//! values one row, of points/vectors/directions three rows; `<=` one
//! inequality row `lhs − rhs ≤ 0`; a range two.

use super::graph::{Graph, GraphBuilder, LeafPose, NodeId, Op1, Op2, Shape, Value};
use crate::check::hir::{
    self, BinaryOp, DirView, Expr, ExprId, GripperAxis, PartRef, PointAnchor, Relation, Strength,
    Ty, UnaryOp, WorldAxis,
};
use crate::diag::{Diagnostic, Span};
use crate::scene::model::{PartGeometry, PartLookup, Scene};
use nalgebra::{Isometry3, Point3, Vector3};
use std::ops::Range;

/// Where the gripper and the held object are when a pose block starts.
#[derive(Clone, Debug, PartialEq)]
pub struct StartState {
    /// The TCP pose in the base frame.
    pub tcp: Isometry3<f64>,
    /// Rigid motion of the held object since the scene was observed.
    pub object_motion: Isometry3<f64>,
    /// Whether the object is still in the hand (false after `open`).
    pub holding: bool,
}

impl StartState {
    /// The state right after the grasp: the scene's `held` TCP.
    pub fn after_grasp(scene: &Scene) -> Option<StartState> {
        let held = scene.held.as_ref()?;
        Some(StartState {
            tcp: held.tcp,
            object_motion: Isometry3::identity(),
            holding: true,
        })
    }
}

/// Equality or one-sided inequality (`value ≤ 0`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RowKind {
    Eq,
    Le,
}

/// What a constraint's residual measures; decides its tolerance and unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// Metres (lengths, points, displacements); tolerance 1 mm.
    Length,
    /// Radians; tolerance 0.5°.
    Angle,
    /// Difference of unit vectors: `|Δ| = 2·sin(θ/2)`; tolerance θ = 0.5°.
    Direction,
    /// Dimensionless values of unit vectors (dot and cross products are
    /// sines and cosines): tolerance sin 0.5°.
    Ratio,
}

/// Angle tolerance for "met": 0.5°.
pub const ANGLE_TOLERANCE: f64 = 0.5 * std::f64::consts::PI / 180.0;
/// Length tolerance for "met": 1 mm.
pub const LENGTH_TOLERANCE: f64 = 1e-3;

impl Quantity {
    /// The residual magnitude at which a constraint counts as met, in SI.
    pub fn tolerance(self) -> f64 {
        match self {
            Quantity::Length => LENGTH_TOLERANCE,
            Quantity::Angle => ANGLE_TOLERANCE,
            Quantity::Direction => 2.0 * (ANGLE_TOLERANCE / 2.0).sin(),
            Quantity::Ratio => ANGLE_TOLERANCE.sin(),
        }
    }

    fn of(ty: Ty) -> Quantity {
        match ty {
            Ty::Length | Ty::Point | Ty::Vector => Quantity::Length,
            Ty::Angle => Quantity::Angle,
            Ty::Direction => Quantity::Direction,
            Ty::Scalar | Ty::Vec3 => Quantity::Ratio,
        }
    }
}

/// One scalar residual.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    pub node: NodeId,
    pub kind: RowKind,
}

/// One program constraint as residual rows.
#[derive(Clone, Debug, PartialEq)]
pub struct LoweredConstraint {
    /// Index into [`hir::Program::constraints`].
    pub index: usize,
    pub label: String,
    pub strength: Strength,
    pub span: Span,
    pub quantity: Quantity,
    /// Indices into [`LossGraph::rows`].
    pub rows: Range<usize>,
}

/// The loss graph of one pose block.
#[derive(Clone, Debug, PartialEq)]
pub struct LossGraph {
    pub pose: String,
    pub graph: Graph,
    pub rows: Vec<Row>,
    pub constraints: Vec<LoweredConstraint>,
    /// The rotation pivot at the start: the held object's centroid (the mean
    /// of its parts' centers), or the TCP when nothing is held.
    pub pivot: [f64; 3],
    /// The start state the graph was built for.
    pub start: StartState,
}

impl LossGraph {
    /// The leaf pose of "no motion yet".
    pub fn rest_pose(&self) -> LeafPose {
        LeafPose {
            rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            pivot: self.pivot,
        }
    }
}

/// Lowers pose `pose` of step `step` at `start`.
pub fn lower(
    program: &hir::Program,
    scene: &Scene,
    step: usize,
    pose: usize,
    start: &StartState,
) -> Result<LossGraph, Diagnostic> {
    let block = program
        .steps
        .get(step)
        .and_then(|s| s.poses.get(pose))
        .ok_or_else(|| internal(format!("no pose {pose} in step {step}"), 0..0))?;
    let mut lowering = Lowering::new(program, scene, start);
    let mut rows = Vec::new();
    let mut constraints = Vec::new();
    for &index in &block.constraints {
        let c = program.constraints.get(index).ok_or_else(|| {
            internal(
                format!("pose `{}` names constraint {index}", block.name),
                block.span.clone(),
            )
        })?;
        let first = rows.len();
        let quantity = lowering.relation(&c.relation, &mut rows)?;
        constraints.push(LoweredConstraint {
            index,
            label: c.label.clone(),
            strength: c.strength,
            span: c.span.clone(),
            quantity,
            rows: first..rows.len(),
        });
    }
    let mut graph = lowering.builder.finish();
    let mut roots: Vec<NodeId> = rows.iter().map(|r| r.node).collect();
    graph.retain_reachable(&mut roots);
    for (row, root) in rows.iter_mut().zip(roots) {
        row.node = root;
    }
    Ok(LossGraph {
        pose: block.name.clone(),
        graph,
        rows,
        constraints,
        pivot: lowering.pivot,
        start: start.clone(),
    })
}

fn internal(message: String, span: Span) -> Diagnostic {
    Diagnostic::error("copac::lower", message, span, "here")
}

struct Lowering<'a> {
    program: &'a hir::Program,
    scene: &'a Scene,
    start: &'a StartState,
    builder: GraphBuilder,
    memo: Vec<Option<NodeId>>,
    pivot: [f64; 3],
    held: Option<&'a str>,
}

fn arr(p: Point3<f64>) -> [f64; 3] {
    [p.x, p.y, p.z]
}

fn varr(v: Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

impl<'a> Lowering<'a> {
    fn new(program: &'a hir::Program, scene: &'a Scene, start: &'a StartState) -> Self {
        let held = scene.held.as_ref().map(|h| h.object.as_str());
        let centers: Vec<Point3<f64>> = held
            .filter(|_| start.holding)
            .and_then(|name| scene.object(name))
            .map(|o| {
                o.parts
                    .iter()
                    .map(|p| start.object_motion * p.geometry.center())
                    .collect()
            })
            .unwrap_or_default();
        let pivot = if centers.is_empty() {
            start.tcp.translation.vector
        } else {
            centers.iter().map(|c| c.coords).sum::<Vector3<f64>>() / centers.len() as f64
        };
        Lowering {
            program,
            scene,
            start,
            builder: GraphBuilder::new(),
            memo: vec![None; program.exprs.len()],
            pivot: varr(pivot),
            held,
        }
    }

    fn span(&self, id: ExprId) -> Span {
        self.program
            .expr_spans
            .get(id.index())
            .cloned()
            .unwrap_or_default()
    }

    fn relation(
        &mut self,
        relation: &Relation,
        rows: &mut Vec<Row>,
    ) -> Result<Quantity, Diagnostic> {
        match *relation {
            Relation::Eq { lhs, rhs } => {
                let ty = self.ty(lhs)?;
                let (a, b) = (self.expr(lhs)?, self.expr(rhs)?);
                let d = self.builder.binary(Op2::Sub, a, b);
                if self.builder.shape(d) == Shape::Vec3 {
                    for k in 0..3 {
                        let node = self.builder.unary(Op1::Component(k), d);
                        rows.push(Row {
                            node,
                            kind: RowKind::Eq,
                        });
                    }
                } else {
                    rows.push(Row {
                        node: d,
                        kind: RowKind::Eq,
                    });
                }
                Ok(Quantity::of(ty))
            }
            Relation::Le { lhs, rhs } => {
                let ty = self.ty(lhs)?;
                let (a, b) = (self.expr(lhs)?, self.expr(rhs)?);
                let node = self.builder.binary(Op2::Sub, a, b);
                rows.push(Row {
                    node,
                    kind: RowKind::Le,
                });
                Ok(Quantity::of(ty))
            }
            Relation::Range { lo, expr, hi } => {
                let ty = self.ty(expr)?;
                let (l, e, h) = (self.expr(lo)?, self.expr(expr)?, self.expr(hi)?);
                let below = self.builder.binary(Op2::Sub, l, e);
                let above = self.builder.binary(Op2::Sub, e, h);
                rows.push(Row {
                    node: below,
                    kind: RowKind::Le,
                });
                rows.push(Row {
                    node: above,
                    kind: RowKind::Le,
                });
                Ok(Quantity::of(ty))
            }
        }
    }

    fn ty(&self, id: ExprId) -> Result<Ty, Diagnostic> {
        self.program
            .types
            .get(id.index())
            .copied()
            .ok_or_else(|| internal(format!("expression {} has no type", id.0), 0..0))
    }

    fn expr(&mut self, id: ExprId) -> Result<NodeId, Diagnostic> {
        if let Some(Some(node)) = self.memo.get(id.index()) {
            return Ok(*node);
        }
        let expr = self
            .program
            .exprs
            .get(id.index())
            .ok_or_else(|| internal(format!("expression {} is out of range", id.0), 0..0))?;
        let node = match expr {
            Expr::Number(v) => self.builder.scalar(*v),
            Expr::Vec3(v) => self.builder.vec3(*v),
            Expr::PartPoint { part, anchor } => self.part_point(id, part, *anchor)?,
            Expr::PartDirection { part, view } => self.part_direction(id, part, *view)?,
            Expr::TablePoint => self.builder.vec3(arr(self.scene.table.point)),
            Expr::TableNormal => self
                .builder
                .vec3(varr(self.scene.table.normal.into_inner())),
            Expr::WorldAxis(axis) => self.builder.vec3(match axis {
                WorldAxis::X => [1.0, 0.0, 0.0],
                WorldAxis::Y => [0.0, 1.0, 0.0],
                WorldAxis::Z => [0.0, 0.0, 1.0],
            }),
            Expr::GripperAxis(axis) => {
                let (local, name) = match axis {
                    GripperAxis::Normal => (Vector3::x(), "gripper.normal"),
                    GripperAxis::Closing => (Vector3::y(), "gripper.closing"),
                    GripperAxis::Approach => (Vector3::z(), "gripper.approach"),
                };
                let dir = varr(self.start.tcp.rotation * local);
                self.builder.moving_dir(dir, name.into())
            }
            Expr::GripperPoint => {
                let p = self.start.tcp.translation.vector;
                self.moving_point(varr(p), "gripper.tcp".into())
            }
            Expr::Initial(inner) => {
                if inner.index() >= id.index() {
                    return Err(internal("operand after its user".into(), self.span(id)));
                }
                let node = self.expr(*inner)?;
                self.initial_value(node)
            }
            Expr::Unary { op, arg } => {
                let a = self.operand(id, *arg)?;
                let op = match op {
                    UnaryOp::Neg => Op1::Neg,
                    UnaryOp::Norm => Op1::Norm,
                    UnaryOp::Normalize => Op1::Normalize,
                    UnaryOp::Abs => Op1::Abs,
                };
                self.builder.unary(op, a)
            }
            Expr::Binary { op, lhs, rhs } => {
                let (a, b) = (self.operand(id, *lhs)?, self.operand(id, *rhs)?);
                let op = match op {
                    BinaryOp::Add => Op2::Add,
                    BinaryOp::Sub => Op2::Sub,
                    BinaryOp::Mul => Op2::Mul,
                    BinaryOp::Div => Op2::Div,
                    BinaryOp::Dot => Op2::Dot,
                    BinaryOp::Cross => Op2::Cross,
                    BinaryOp::AngleBetween => Op2::Angle,
                    BinaryOp::Project => Op2::Project,
                    BinaryOp::Min => Op2::Min,
                    BinaryOp::Max => Op2::Max,
                };
                self.builder.binary(op, a, b)
            }
        };
        if let Some(slot) = self.memo.get_mut(id.index()) {
            *slot = Some(node);
        }
        Ok(node)
    }

    /// Operands must come before their users (the HIR's arena invariant);
    /// checking it also rules out cycles.
    fn operand(&mut self, user: ExprId, operand: ExprId) -> Result<NodeId, Diagnostic> {
        if operand.index() >= user.index() {
            return Err(internal("operand after its user".into(), self.span(user)));
        }
        self.expr(operand)
    }

    /// The value of `node` before any motion, as a constant.
    fn initial_value(&mut self, node: NodeId) -> NodeId {
        if self.builder.constant(node).is_some() {
            return node;
        }
        let rest = LeafPose {
            rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            pivot: self.pivot,
        };
        let mut values: Vec<Value<f64>> = Vec::new();
        self.builder.graph().eval(&rest, &mut values);
        match values.get(node.index()) {
            Some(Value::S(v)) => self.builder.scalar(*v),
            Some(Value::V(v)) => self.builder.vec3(*v),
            None => node,
        }
    }

    fn moving_point(&mut self, p: [f64; 3], name: String) -> NodeId {
        let offset = [0, 1, 2].map(|k| p[k] - self.pivot[k]);
        self.builder.moving_point(offset, name)
    }

    /// The part's geometry where it is now, and whether it moves with the pose.
    fn geometry(
        &self,
        id: ExprId,
        part: &PartRef,
    ) -> Result<(PartGeometry, bool, PartLookup<'a>), Diagnostic> {
        let found = match part {
            PartRef::Named { object, part } => self.scene.part(object, part),
            PartRef::Mark(n) => self.scene.part_by_mark(*n),
        }
        .ok_or_else(|| {
            Diagnostic::error(
                "copac::unknown-part",
                format!("the scene has no part `{part}`"),
                self.span(id),
                "not in the scene",
            )
        })?;
        if Some(found.object.name.as_str()) == self.held {
            let moved = found.part.geometry.transformed(&self.start.object_motion);
            Ok((moved, self.start.holding, found))
        } else {
            Ok((found.part.geometry.clone(), false, found))
        }
    }

    fn part_point(
        &mut self,
        id: ExprId,
        part: &PartRef,
        anchor: PointAnchor,
    ) -> Result<NodeId, Diagnostic> {
        let (geometry, moving, name) = self.geometry(id, part)?;
        let (p, what) = match (&geometry, anchor) {
            (PartGeometry::Vector { head, .. }, PointAnchor::Head) => (*head, "head"),
            (PartGeometry::Vector { tail, .. }, PointAnchor::Tail) => (*tail, "tail"),
            (PartGeometry::Vector { head, .. }, PointAnchor::Point) => (*head, "head"),
            (g, PointAnchor::Center) => (g.center(), "center"),
            (PartGeometry::Surface { .. }, _) => {
                return Err(Diagnostic::error(
                    "copac::part-kind",
                    format!(
                        "`{part}` is a surface in this scene; it has a center, not a head or tail"
                    ),
                    self.span(id),
                    "surface part",
                ))
            }
        };
        Ok(if moving {
            let name = format!("{}.{}.{what}", name.object.name, name.part.name);
            self.moving_point(arr(p), name)
        } else {
            self.builder.vec3(arr(p))
        })
    }

    fn part_direction(
        &mut self,
        id: ExprId,
        part: &PartRef,
        view: DirView,
    ) -> Result<NodeId, Diagnostic> {
        let (geometry, moving, name) = self.geometry(id, part)?;
        let (d, what) = match (&geometry, view) {
            (PartGeometry::Vector { .. }, DirView::Dir) => (geometry.direction(), "dir"),
            (PartGeometry::Surface { normal, .. }, DirView::Normal | DirView::Axis) => {
                (*normal, "normal")
            }
            (PartGeometry::Vector { .. }, DirView::Axis) => (geometry.direction(), "dir"),
            (PartGeometry::Vector { .. }, DirView::Normal)
            | (PartGeometry::Surface { .. }, DirView::Dir) => {
                let kind = if matches!(geometry, PartGeometry::Vector { .. }) {
                    "vector"
                } else {
                    "surface"
                };
                return Err(Diagnostic::error(
                    "copac::part-kind",
                    format!(
                        "`{part}` is a {kind} in this scene; `.{}` does not apply",
                        if view == DirView::Dir {
                            "dir"
                        } else {
                            "normal"
                        }
                    ),
                    self.span(id),
                    format!("{kind} part"),
                ));
            }
        };
        let dir = varr(d.into_inner());
        Ok(if moving {
            let name = format!("{}.{}.{what}", name.object.name, name.part.name);
            self.builder.moving_dir(dir, name)
        } else {
            self.builder.vec3(dir)
        })
    }
}
