//! The ten TASKS.md intents as hand-built checked programs, so the solver is
//! tested independently of the checker.

use super::Prog;
use copac::check::hir::*;

const DOWN: Action = Action::MoveWorld {
    direction: [0.0, 0.0, -1.0],
    distance: 0.0,
};

fn down(distance: f64) -> Action {
    match DOWN {
        Action::MoveWorld { direction, .. } => Action::MoveWorld {
            direction,
            distance,
        },
        other => other,
    }
}

/// `a.center − b.center` as a Vector.
fn offset(b: &mut Prog, a: (&str, &str), c: (&str, &str), anchor: PointAnchor) -> ExprId {
    let pa = b.point(a.0, a.1, anchor);
    let pc = b.point(c.0, c.1, PointAnchor::Center);
    b.bin(BinaryOp::Sub, pa, pc, Ty::Vector)
}

/// `dot(v, n) == h` and `cross(v, n) == 0`: on the line through the target
/// along `n`, `h` above it.
fn on_axis_above(b: &mut Prog, v: ExprId, n: ExprId, h: f64, what: &str) {
    let along = b.bin(BinaryOp::Dot, v, n, Ty::Length);
    let height = b.num(h, Ty::Length);
    b.require_eq(
        along,
        height,
        &format!("{what}: {} cm along the normal", h * 100.0),
    );
    let off = b.bin(BinaryOp::Cross, v, n, Ty::Vector);
    let zero = b.vec([0.0; 3], Ty::Vector);
    b.require_eq(off, zero, &format!("{what}: on the axis"));
}

fn above(b: &mut Prog, moving: (&str, &str), anchor: PointAnchor, target: (&str, &str), h: f64) {
    let p = b.point(moving.0, moving.1, anchor);
    let t = b.point(target.0, target.1, PointAnchor::Center);
    let up = b.vec([0.0, 0.0, h], Ty::Vector);
    let goal = b.bin(BinaryOp::Add, t, up, Ty::Point);
    let label = format!(
        "{}.{} {} cm above {}.{}",
        moving.0,
        moving.1,
        h * 100.0,
        target.0,
        target.1
    );
    b.require_eq(p, goal, &label);
}

fn parallel_to_table(b: &mut Prog, object: &str, part: &str) {
    let d = b.dir(object, part, DirView::Dir);
    let n = b.e(Expr::TableNormal, Ty::Direction);
    let dot = b.bin(BinaryOp::Dot, d, n, Ty::Scalar);
    let zero = b.num(0.0, Ty::Scalar);
    b.require_eq(
        dot,
        zero,
        &format!("parallel({object}.{part}.dir, table.normal)"),
    );
}

fn height_above_table(b: &mut Prog, object: &str, part: &str, h: f64) {
    let p = b.point(object, part, PointAnchor::Center);
    let t = b.e(Expr::TablePoint, Ty::Point);
    let n = b.e(Expr::TableNormal, Ty::Direction);
    let v = b.bin(BinaryOp::Sub, p, t, Ty::Vector);
    let d = b.bin(BinaryOp::Dot, v, n, Ty::Length);
    let hh = b.num(h, Ty::Length);
    b.require_eq(
        d,
        hh,
        &format!("{object}.{part} {} cm above the table", h * 100.0),
    );
}

/// The hand-built program for a TASKS.md stem.
pub fn program(stem: &str) -> Program {
    let mut b = Prog::new(stem);
    match stem {
        "hammer_nail" => {
            let f = b.dir("hammer", "face", DirView::Normal);
            let n = b.dir("nail", "head", DirView::Normal);
            let opposite = b.un(UnaryOp::Neg, n, Ty::Direction);
            b.require_eq(f, opposite, "hammer.face.normal opposite nail.head.normal");
            let v = offset(
                &mut b,
                ("hammer", "face"),
                ("nail", "head"),
                PointAnchor::Center,
            );
            on_axis_above(&mut b, v, n, 0.05, "hammer.face over nail.head");
            b.pose("strike", vec![down(0.06)]);
            b.grasp("hammer", "handle")
        }
        "find_scissors" => {
            parallel_to_table(&mut b, "scissors", "blades");
            height_above_table(&mut b, "scissors", "handle", 0.20);
            b.pose("present", vec![]);
            b.grasp("scissors", "handle")
        }
        "press_button" => {
            let s = b.dir("stick", "shaft", DirView::Dir);
            let n = b.dir("button", "top", DirView::Normal);
            let opposite = b.un(UnaryOp::Neg, n, Ty::Direction);
            b.require_eq(s, opposite, "stick.shaft.dir opposite button.top.normal");
            let v = offset(
                &mut b,
                ("stick", "shaft"),
                ("button", "top"),
                PointAnchor::Head,
            );
            on_axis_above(&mut b, v, n, 0.05, "stick.shaft.head over button.top");
            b.pose("above_button", vec![down(0.06)]);
            b.grasp("stick", "shaft")
        }
        "open_drawer" => {
            let c = b.point("drawer", "handle", PointAnchor::Center);
            let c0 = b.e(Expr::Initial(c), Ty::Point);
            let n = b.dir("drawer", "front", DirView::Normal);
            let n0 = b.e(Expr::Initial(n), Ty::Direction);
            let ten = b.num(0.10, Ty::Scalar);
            let pull = b.bin(BinaryOp::Mul, ten, n0, Ty::Vector);
            let goal = b.bin(BinaryOp::Add, c0, pull, Ty::Point);
            b.require_eq(
                c,
                goal,
                "drawer.handle.center 10 cm along drawer.front.normal",
            );
            b.require_eq(n, n0, "drawer.front.normal kept");
            let d = b.dir("drawer", "handle", DirView::Dir);
            let d0 = b.e(Expr::Initial(d), Ty::Direction);
            b.require_eq(d, d0, "drawer.handle.dir kept");
            b.pose("pulled", vec![]);
            b.grasp("drawer", "handle")
        }
        "pour_water" => {
            above(
                &mut b,
                ("kettle", "spout"),
                PointAnchor::Head,
                ("funnel", "mouth"),
                0.05,
            );
            b.pose(
                "over_funnel",
                vec![Action::Rotate {
                    angle: 90f64.to_radians(),
                }],
            );
            b.grasp("kettle", "handle")
        }
        "eraser_drawer" => {
            above(
                &mut b,
                ("eraser", "body"),
                PointAnchor::Center,
                ("drawer", "interior"),
                0.05,
            );
            b.pose("over_drawer", vec![Action::Open]);
            b.grasp("eraser", "cover")
        }
        "flower_vase" => {
            let d = b.dir("flower", "stem", DirView::Dir);
            let down_dir = b.vec([0.0, 0.0, -1.0], Ty::Direction);
            b.require_eq(d, down_dir, "flower.stem.dir straight down");
            above(
                &mut b,
                ("flower", "stem"),
                PointAnchor::Head,
                ("vase", "mouth"),
                0.05,
            );
            b.pose("over_vase", vec![down(0.07), Action::Open]);
            b.grasp("flower", "stem")
        }
        "glasses_shelf" => {
            above(
                &mut b,
                ("glasses", "lenses"),
                PointAnchor::Center,
                ("shelf", "top"),
                0.05,
            );
            parallel_to_table(&mut b, "glasses", "frame");
            b.pose("over_shelf", vec![Action::Open]);
            b.grasp("glasses", "frame")
        }
        "spoon_cup" => super::spoon_program(),
        "sweep_nuts" => {
            parallel_to_table(&mut b, "rasp", "blade");
            height_above_table(&mut b, "rasp", "blade", 0.02);
            let v = offset(
                &mut b,
                ("rasp", "blade"),
                ("nuts", "pile"),
                PointAnchor::Center,
            );
            let y = b.e(Expr::WorldAxis(WorldAxis::Y), Ty::Direction);
            let side = b.bin(BinaryOp::Dot, v, y, Ty::Length);
            let gap = b.num(-0.06, Ty::Length);
            b.require_eq(side, gap, "rasp.blade 6 cm to the right of nuts.pile");
            let x = b.e(Expr::WorldAxis(WorldAxis::X), Ty::Direction);
            let ahead = b.bin(BinaryOp::Dot, v, x, Ty::Length);
            let zero = b.num(0.0, Ty::Length);
            b.constrain(
                Strength::Soft { weight: 1.0 },
                Relation::Eq {
                    lhs: ahead,
                    rhs: zero,
                },
                "prefer rasp.blade level with nuts.pile",
            );
            b.pose(
                "beside_pile",
                vec![Action::MoveWorld {
                    direction: [0.0, 1.0, 0.0],
                    distance: 0.15,
                }],
            );
            b.grasp("rasp", "handle")
        }
        other => panic!("unknown task {other}"),
    }
}

/// Every TASKS.md stem.
pub const STEMS: &[&str] = copac::synth::TASKS;
