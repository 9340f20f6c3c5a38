//! Exact derivatives: the 6-wide dual Jacobian of every residual row equals
//! central finite differences of the plain evaluation, for every HIR
//! operator and leaf kind, at random poses.

mod common;

use common::Prog;
use copac::check::hir::*;
use copac::ir::num::Dual;
use copac::ir::{lower, StartState, Value};
use copac::solve::motion::PivotMotion;
use nalgebra::{Isometry3, Vector3};

/// Deterministic pseudo-random numbers in [-1, 1).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// One program whose constraints use every operator on moving and static
/// operands (hammer_nail scene: the hammer is held).
fn every_operator() -> Program {
    use BinaryOp as B;
    use UnaryOp as U;
    let mut b = Prog::new("every operator");
    let head = b.point("hammer", "handle", PointAnchor::Head);
    let tail = b.point("hammer", "handle", PointAnchor::Tail);
    let mid = b.point("hammer", "handle", PointAnchor::Center);
    let face = b.point("hammer", "face", PointAnchor::Center);
    let dir = b.dir("hammer", "handle", DirView::Dir);
    let normal = b.dir("hammer", "face", DirView::Normal);
    let nail = b.point("nail", "head", PointAnchor::Center);
    let nail_n = b.dir("nail", "head", DirView::Normal);
    let table_p = b.e(Expr::TablePoint, Ty::Point);
    let table_n = b.e(Expr::TableNormal, Ty::Direction);
    let wx = b.e(Expr::WorldAxis(WorldAxis::X), Ty::Direction);
    let approach = b.e(Expr::GripperAxis(GripperAxis::Approach), Ty::Direction);
    let closing = b.e(Expr::GripperAxis(GripperAxis::Closing), Ty::Direction);
    let gnormal = b.e(Expr::GripperAxis(GripperAxis::Normal), Ty::Direction);
    let tcp = b.e(Expr::GripperPoint, Ty::Point);
    let initial = b.e(Expr::Initial(face), Ty::Point);
    let zero_v = b.vec([0.0; 3], Ty::Vector);
    let zero_l = b.num(0.0, Ty::Length);
    let two = b.num(2.0, Ty::Scalar);

    let v1 = b.bin(B::Sub, face, nail, Ty::Vector);
    let v2 = b.bin(B::Sub, head, table_p, Ty::Vector);
    let v3 = b.bin(B::Sub, tcp, initial, Ty::Vector);
    let p1 = b.bin(B::Add, mid, v1, Ty::Point);
    let p2 = b.bin(B::Sub, p1, tail, Ty::Vector);
    b.require_eq(p2, zero_v, "add/sub");
    let n1 = b.un(U::Neg, v2, Ty::Vector);
    let m1 = b.bin(B::Mul, two, n1, Ty::Vector);
    let d1 = b.bin(B::Div, m1, two, Ty::Vector);
    b.require_eq(d1, zero_v, "neg/mul/div");
    let len = b.un(U::Norm, v1, Ty::Length);
    let len2 = b.bin(B::Mul, len, two, Ty::Length);
    let abs = b.un(U::Abs, len2, Ty::Length);
    b.require_eq(abs, zero_l, "norm/abs");
    let unit = b.un(U::Normalize, v3, Ty::Direction);
    let dot = b.bin(B::Dot, unit, nail_n, Ty::Scalar);
    let zero_s = b.num(0.0, Ty::Scalar);
    b.require_eq(dot, zero_s, "normalize/dot");
    let cross = b.bin(B::Cross, dir, normal, Ty::Vec3);
    let cross2 = b.bin(B::Cross, cross, approach, Ty::Vec3);
    let zero_3 = b.vec([0.0; 3], Ty::Vec3);
    b.require_eq(cross2, zero_3, "cross");
    let angle = b.bin(B::AngleBetween, closing, table_n, Ty::Angle);
    let angle2 = b.bin(B::AngleBetween, v2, wx, Ty::Angle);
    let lo = b.num(0.1, Ty::Angle);
    let mn = b.bin(B::Min, angle, angle2, Ty::Angle);
    let mx = b.bin(B::Max, angle, angle2, Ty::Angle);
    b.require_le(mn, lo, "angle/min");
    b.constrain(
        Strength::Soft { weight: 2.0 },
        Relation::Range {
            lo,
            expr: mx,
            hi: lo,
        },
        "angle/max range",
    );
    let proj = b.bin(B::Project, v1, gnormal, Ty::Vector);
    b.require_eq(proj, zero_v, "project");
    let along = b.bin(B::Dot, v3, dir, Ty::Length);
    b.require_eq(along, zero_l, "initial/dot length");
    b.pose("all", vec![]);
    b.grasp("hammer", "handle")
}

/// Checks every row's dual gradient against central differences at 20
/// random poses; returns how many partial derivatives were compared.
fn check_jacobians(loss: &copac::ir::LossGraph, seed: u64) -> usize {
    let mut rng = Lcg(seed);
    let mut checked = 0;
    for _ in 0..20 {
        let world = Isometry3::new(
            Vector3::new(rng.next(), rng.next(), rng.next()) * 0.3,
            Vector3::new(rng.next(), rng.next(), rng.next()) * 2.0,
        );
        let motion = PivotMotion::from_world(loss.pivot, &world);
        let mut duals: Vec<Value<Dual>> = Vec::new();
        loss.graph.eval(&motion.leaf_pose(), &mut duals);
        let plain = |m: &PivotMotion| {
            let mut v: Vec<Value<f64>> = Vec::new();
            loss.graph.eval(&m.leaf_pose(), &mut v);
            loss.rows
                .iter()
                .map(|r| v[r.node.index()].scalar())
                .collect::<Vec<f64>>()
        };
        let h = 1e-6;
        for i in 0..6 {
            let mut tw = [0.0; 6];
            tw[i] = h;
            let plus = plain(&motion.step(&tw));
            tw[i] = -h;
            let minus = plain(&motion.step(&tw));
            for (ri, row) in loss.rows.iter().enumerate() {
                let exact = duals[row.node.index()].scalar().d[i];
                let fd = (plus[ri] - minus[ri]) / (2.0 * h);
                let scale = 1.0 + exact.abs();
                assert!(
                    (exact - fd).abs() < 1e-5 * scale,
                    "pose {} row {ri} param {i}: dual {exact} vs fd {fd}",
                    loss.pose
                );
                checked += 1;
            }
        }
    }
    checked
}

#[test]
fn dual_jacobians_match_finite_differences_for_every_operator() {
    let scene = common::scene("hammer_nail");
    let program = every_operator();
    let start = StartState::after_grasp(&scene).expect("held");
    let loss = lower(&program, &scene, 0, 0, &start).expect("lowers");
    assert_eq!(loss.rows.len(), 3 + 3 + 1 + 1 + 3 + 1 + 2 + 3 + 1);
    assert_eq!(check_jacobians(&loss, 7), 20 * 6 * loss.rows.len());
}

#[test]
fn dual_jacobians_match_finite_differences_for_every_stdlib_constraint() {
    let dir = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/ir/every_stdlib_constraint"
    );
    let scene_text = std::fs::read_to_string(format!("{dir}/scene.yaml")).expect("scene");
    let scene = copac::scene::file::load_scene_yaml("scene.yaml", &scene_text).expect("valid");
    let text = std::fs::read_to_string(format!("{dir}/program.copa")).expect("program");
    let loaded = copac::check::load("program.copa", &text, Some(&scene));
    assert!(loaded.diagnostics.is_empty(), "{:?}", loaded.diagnostics);
    let program = loaded.program.expect("checks");
    // Every stdlib constraint is called by one pose.
    for (name, source) in copac::check::defs::STDLIB_FILES {
        for line in source.lines() {
            if let Some(rest) = line.strip_prefix("constraint ") {
                let def = rest.split('(').next().unwrap_or_default();
                assert!(
                    text.contains(&format!("{def}(")),
                    "{name}: `{def}` is not exercised"
                );
            }
        }
    }
    let start = StartState::after_grasp(&scene).expect("held");
    let mut checked = 0;
    for (pi, _) in program.steps[0].poses.iter().enumerate() {
        let loss = lower(&program, &scene, 0, pi, &start).expect("lowers");
        checked += check_jacobians(&loss, 11 + pi as u64);
    }
    assert!(checked > 20 * 6 * 40, "{checked}");
}
