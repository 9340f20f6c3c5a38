//! The solver on hand-built checked programs: results checked by recomputing
//! their geometric meaning, contradictions flagged.

mod common;

use copac::check::hir::*;
use copac::scene::model::PartGeometry;
use copac::solve::{solve_program, PoseStatus, SolveOptions};
use nalgebra::Vector3;

#[test]
fn spoon_goes_upright_above_the_cup() {
    let scene = common::scene("spoon_cup");
    let program = common::spoon_program();
    let out = solve_program(&program, &scene, &SolveOptions::default()).expect("solves");
    let pose = &out.poses[0];
    assert_eq!(pose.status, PoseStatus::Solved, "{:#?}", pose.constraints);
    // Recompute the spoon's geometry from the solved motion.
    let handle = scene
        .part("spoon", "handle")
        .expect("part")
        .part
        .geometry
        .transformed(&pose.motion);
    let PartGeometry::Vector { tail, head } = handle else {
        panic!("vector")
    };
    let axis = (head - tail).normalize();
    assert!(axis.angle(&-Vector3::z()).to_degrees() <= 3.0 + 1e-3);
    let rim = scene
        .part("cup", "rim")
        .expect("rim")
        .part
        .geometry
        .center();
    assert!((head - (rim + Vector3::new(0.0, 0.0, 0.05))).norm() <= 1e-3);
    // The TCP moved rigidly with the spoon.
    let tcp = pose.motion * scene.held.as_ref().expect("held").tcp;
    assert!((tcp.translation.vector - pose.tcp.translation.vector).norm() < 1e-9);
    // Then 7 cm down, then open: three waypoints.
    let w = &out.targets.waypoints;
    assert_eq!(w.len(), 3);
    let drop = w[0].tcp.translation.vector - w[1].tcp.translation.vector;
    assert!((drop - Vector3::new(0.0, 0.0, 0.07)).norm() < 1e-12);
    assert_eq!(w[2].gripper, copac::scene::model::GripperState::Open);
}

#[test]
fn contradictory_hard_constraints_are_infeasible_and_named() {
    let scene = common::scene("spoon_cup");
    let mut b = common::Prog::new("contradiction");
    let head = b.point("spoon", "handle", PointAnchor::Head);
    let rim = b.point("cup", "rim", PointAnchor::Center);
    let up5 = b.vec([0.0, 0.0, 0.05], Ty::Vector);
    let up9 = b.vec([0.0, 0.0, 0.09], Ty::Vector);
    let a = b.bin(BinaryOp::Add, rim, up5, Ty::Point);
    let c = b.bin(BinaryOp::Add, rim, up9, Ty::Point);
    let dir = b.dir("spoon", "handle", DirView::Dir);
    let z = b.vec([0.0, 0.0, 1.0], Ty::Direction);
    let d = b.bin(BinaryOp::Dot, dir, z, Ty::Scalar);
    let zero = b.num(0.0, Ty::Scalar);
    b.require_eq(d, zero, "horizontal handle");
    b.require_eq(head, a, "head 5 cm above rim");
    b.require_eq(head, c, "head 9 cm above rim");
    b.pose("impossible", vec![]);
    let program = b.grasp("spoon", "handle");
    let out = solve_program(&program, &scene, &SolveOptions::default()).expect("runs");
    let pose = &out.poses[0];
    assert_eq!(pose.status, PoseStatus::Infeasible);
    assert_eq!(
        pose.conflict,
        vec![1, 2],
        "the horizontal handle is not part of the conflict"
    );
    assert_eq!(out.diagnostics.len(), 1);
    assert_eq!(out.diagnostics[0].labels.len(), 2);
}
