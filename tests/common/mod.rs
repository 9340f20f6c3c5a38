//! Helpers shared by the ir and solve integration tests: a tiny builder for
//! hand-made checked programs and scene loading.
#![allow(dead_code)]

pub mod meaning;
pub mod tasks;

use copac::check::hir::*;
use copac::scene::model::Scene;

/// Builds a one-step program expression by expression.
pub struct Prog {
    pub p: Program,
    pose_constraints: Vec<usize>,
}

impl Prog {
    pub fn new(task: &str) -> Self {
        Prog {
            p: Program {
                version: 1,
                task: task.into(),
                ..Program::default()
            },
            pose_constraints: Vec::new(),
        }
    }
    pub fn e(&mut self, expr: Expr, ty: Ty) -> ExprId {
        let n = self.p.exprs.len();
        self.p.push(expr, ty, n..n + 1)
    }
    pub fn num(&mut self, v: f64, ty: Ty) -> ExprId {
        self.e(Expr::Number(v), ty)
    }
    pub fn vec(&mut self, v: [f64; 3], ty: Ty) -> ExprId {
        self.e(Expr::Vec3(v), ty)
    }
    pub fn point(&mut self, object: &str, part: &str, anchor: PointAnchor) -> ExprId {
        let part = PartRef::Named {
            object: object.into(),
            part: part.into(),
        };
        self.e(Expr::PartPoint { part, anchor }, Ty::Point)
    }
    pub fn dir(&mut self, object: &str, part: &str, view: DirView) -> ExprId {
        let part = PartRef::Named {
            object: object.into(),
            part: part.into(),
        };
        self.e(Expr::PartDirection { part, view }, Ty::Direction)
    }
    pub fn bin(&mut self, op: BinaryOp, lhs: ExprId, rhs: ExprId, ty: Ty) -> ExprId {
        self.e(Expr::Binary { op, lhs, rhs }, ty)
    }
    pub fn un(&mut self, op: UnaryOp, arg: ExprId, ty: Ty) -> ExprId {
        self.e(Expr::Unary { op, arg }, ty)
    }
    pub fn constrain(&mut self, strength: Strength, relation: Relation, label: &str) -> usize {
        let i = self.p.constraints.len();
        let n = 1000 + i;
        self.p.constraints.push(Constraint {
            strength,
            relation,
            label: label.into(),
            span: n..n + 1,
        });
        self.pose_constraints.push(i);
        i
    }
    pub fn require_eq(&mut self, lhs: ExprId, rhs: ExprId, label: &str) -> usize {
        self.constrain(Strength::Hard, Relation::Eq { lhs, rhs }, label)
    }
    pub fn require_le(&mut self, lhs: ExprId, rhs: ExprId, label: &str) -> usize {
        self.constrain(Strength::Hard, Relation::Le { lhs, rhs }, label)
    }
    /// Closes the current pose block.
    pub fn pose(&mut self, name: &str, then: Vec<Action>) {
        if self.p.steps.is_empty() {
            self.p.steps.push(Step {
                grasp: PartRef::Mark(0),
                grasp_span: 0..0,
                poses: Vec::new(),
            });
        }
        let constraints = std::mem::take(&mut self.pose_constraints);
        if let Some(step) = self.p.steps.last_mut() {
            step.poses.push(Pose {
                name: name.into(),
                constraints,
                then,
                span: 0..0,
            });
        }
    }
    pub fn grasp(mut self, object: &str, part: &str) -> Program {
        if let Some(step) = self.p.steps.first_mut() {
            step.grasp = PartRef::Named {
                object: object.into(),
                part: part.into(),
            };
        }
        self.p
    }
}

/// Loads `examples/<stem>.yaml`.
pub fn scene(stem: &str) -> Scene {
    let path = format!("{}/examples/{stem}.yaml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    copac::scene::file::load_scene_yaml(&path, &text)
        .unwrap_or_else(|d| panic!("{path}: {}", d.message))
}

/// `examples/<stem>.copa` checked against `examples/<stem>.yaml`: the
/// program, the scene and the program's source.
pub fn example(stem: &str) -> (Program, Scene, String) {
    let scene = scene(stem);
    let path = format!("{}/examples/{stem}.copa", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let loaded = copac::check::load(&path, &text, Some(&scene));
    let program = loaded.program.unwrap_or_else(|| {
        panic!(
            "{stem}: {}",
            copac::diag::render_text(&path, &loaded.source, &loaded.diagnostics)
        )
    });
    (program, scene, loaded.source)
}

/// The spoon task by hand: handle within 3° of down, head 5 cm above the rim.
pub fn spoon_program() -> Program {
    let mut b = Prog::new("Put spoon into the cup.");
    let dir = b.dir("spoon", "handle", DirView::Dir);
    let down = b.vec([0.0, 0.0, -1.0], Ty::Direction);
    let angle = b.bin(BinaryOp::AngleBetween, dir, down, Ty::Angle);
    let limit = b.num(3f64.to_radians(), Ty::Angle);
    b.require_le(angle, limit, "angle(spoon.handle.dir, down) <= 3 deg");
    let head = b.point("spoon", "handle", PointAnchor::Head);
    let rim = b.point("cup", "rim", PointAnchor::Center);
    let up = b.vec([0.0, 0.0, 0.05], Ty::Vector);
    let target = b.bin(BinaryOp::Add, rim, up, Ty::Point);
    b.require_eq(
        head,
        target,
        "spoon.handle.head == cup.rim.center + 5 cm up",
    );
    b.pose(
        "above_cup",
        vec![
            Action::MoveWorld {
                direction: [0.0, 0.0, -1.0],
                distance: 0.07,
            },
            Action::Open,
        ],
    );
    b.grasp("spoon", "handle")
}
