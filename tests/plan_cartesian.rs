//! Cartesian (`Linear`) motions: turns about the TCP's own z axis move the
//! flange joint only, limits of that joint are reported by name and amount,
//! combined moves stay on the line, and a blocked insertion names what
//! collides.

use copac::plan::{plan_targets, PlanError, PlanOptions, PlanOutput};
use copac::robot::collision::World;
use copac::robot::Robot;
use copac::scene::model::{CollisionGeometry, GripperState};
use copac::solve::targets::{Motion, Origin, TargetSequence, Waypoint};
use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use std::f64::consts::{FRAC_PI_2, PI};

const READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];

/// Tool pointing down (TCP z = −z world) at `p`.
fn down(p: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI),
    )
}

/// `pose` turned by `angle` about its own z axis.
fn turned(pose: &Isometry3<f64>, angle: f64) -> Isometry3<f64> {
    pose * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle)
}

fn linear(text: &str, tcp: Isometry3<f64>, holding: Option<&str>) -> Waypoint {
    Waypoint {
        origin: Origin::Action {
            pose: "p".into(),
            index: 0,
            text: text.into(),
        },
        tcp,
        motion: Motion::Linear,
        gripper: GripperState::Closed,
        holding: holding.map(str::to_string),
    }
}

/// A world with only the table plane (z = 0).
fn table() -> World {
    let mut world = World::new(0.0);
    world.add_plane(
        "table",
        &copac::scene::model::Plane {
            point: Point3::origin(),
            normal: Unit::new_normalize(Vector3::z()),
        },
    );
    world
}

fn start_at(robot: &Robot, tcp: &Isometry3<f64>) -> Vec<f64> {
    robot.ik_tcp(tcp, &READY).expect("start pose is reachable")
}

fn plan(
    robot: &Robot,
    world: &World,
    start: &[f64],
    wps: Vec<Waypoint>,
) -> Result<PlanOutput, PlanError> {
    let targets = TargetSequence { waypoints: wps };
    plan_targets(robot, world, start, &targets, &PlanOptions::default())
}

/// Largest change of joints 1–6 over the whole trajectory, and q7's net change.
fn joint_changes(out: &PlanOutput, start: &[f64]) -> (f64, f64) {
    let mut arm = 0.0f64;
    for p in &out.trajectory.points {
        for (now, then) in p.positions.iter().zip(start).take(6) {
            arm = arm.max((now - then).abs());
        }
    }
    let last = &out.trajectory.points.last().expect("points").positions;
    (arm, last[6] - start[6])
}

fn assert_reaches(robot: &Robot, out: &PlanOutput, tcp: &Isometry3<f64>) {
    let last = &out.trajectory.points.last().expect("points").positions;
    let (dp, dr) = copac::robot::pose_error(tcp, &robot.fk_tcp(last));
    assert!(
        dp < 1e-4 && dr < 1e-3,
        "misses the target by {dp} m, {dr} rad"
    );
}

/// The plan `out` from `start` reaches `to` moving joint 7 by `angle` and
/// joints 1–6 by less than 0.5°.
fn assert_flange_turn(
    robot: &Robot,
    out: &PlanOutput,
    start: &[f64],
    to: &Isometry3<f64>,
    angle: f64,
) {
    let (arm, q7) = joint_changes(out, start);
    assert!(
        arm.to_degrees() < 0.5,
        "joints 1–6 moved {}°",
        arm.to_degrees()
    );
    assert!(
        (q7 - angle).abs().to_degrees() < 0.5,
        "q7 moved {}°",
        q7.to_degrees()
    );
    assert_reaches(robot, out, to);
}

#[test]
fn turn_about_the_tcp_axis_moves_joint_7_only() {
    let robot = Robot::panda();
    let from = down([0.5, 0.0, 0.3]);
    let start = start_at(&robot, &from);
    for angle in [FRAC_PI_2, -FRAC_PI_2] {
        let to = turned(&from, angle);
        let out = plan(&robot, &table(), &start, vec![linear("rotate", to, None)])
            .unwrap_or_else(|e| panic!("{angle} rad: {e}"));
        assert_flange_turn(&robot, &out, &start, &to, angle);
    }
}

#[test]
fn turn_of_a_horizontal_approach_moves_joint_7_only() {
    let robot = Robot::panda();
    // TCP z along +x (the tool points away from the base). The IK finds no
    // such pose at z = 0.3 m (x = 0.5–0.7 m, 8 rolls; tried while writing
    // this test), so the start is built by FK: q6 = π/2 + q2 − q4 levels
    // the tool, TCP at about (0.77, 0, 0.66) m.
    let start = vec![0.0, 0.3, 0.0, -1.6, 0.0, FRAC_PI_2 + 1.9, 0.0];
    let from = robot.fk_tcp(&start);
    let approach = from.rotation.transform_vector(&Vector3::z());
    assert!(approach.x > 0.999, "approach {approach:?}");
    let angle = FRAC_PI_2;
    let to = turned(&from, angle);
    let out = plan(&robot, &table(), &start, vec![linear("rotate", to, None)]).expect("turn");
    assert_flange_turn(&robot, &out, &start, &to, angle);
}

#[test]
fn turn_past_the_joint_7_limit_is_reported_in_degrees() {
    let robot = Robot::panda();
    let from = down([0.5, 0.0, 0.3]);
    let start = start_at(&robot, &from);
    let once = turned(&from, FRAC_PI_2);
    let twice = turned(&once, FRAC_PI_2);
    let err = plan(
        &robot,
        &table(),
        &start,
        vec![
            linear("rotate", once, None),
            linear("rotate more", twice, None),
        ],
    )
    .unwrap_err();
    let PlanError::Line { waypoint, .. } = &err else {
        panic!("{err:?}")
    };
    assert_eq!(*waypoint, 1);
    let upper = robot.limits()[6].upper;
    let excess = (start[6] + PI - upper).to_degrees();
    let text = err.to_string();
    let expected = format!(
        "joint 7 would pass its upper limit {:.1}° by {:.1}°",
        upper.to_degrees(),
        excess
    );
    assert!(text.contains(&expected), "{text}\nwanted: {expected}");
    assert!(text.contains("rotate more"), "{text}");
    insta::assert_snapshot!("joint_7_limit", text);
}

#[test]
fn move_down_while_turning_stays_on_the_line() {
    let robot = Robot::panda();
    let from = down([0.5, 0.0, 0.3]);
    let start = start_at(&robot, &from);
    let to = turned(&down([0.5, 0.0, 0.25]), 30f64.to_radians());
    let out = plan(
        &robot,
        &table(),
        &start,
        vec![linear("down and turn", to, None)],
    )
    .expect("down and turn");
    assert_reaches(&robot, &out, &to);
    let (_, q7) = joint_changes(&out, &start);
    assert!(
        (q7.to_degrees() - 30.0).abs() < 3.0,
        "q7 moved {}°",
        q7.to_degrees()
    );
    // Every trajectory point lies on the segment (within 2 mm).
    let (a, b) = (from.translation.vector, to.translation.vector);
    for p in &out.trajectory.points {
        let x = robot.fk_tcp(&p.positions).translation.vector;
        let t = ((x - a).dot(&(b - a)) / (b - a).norm_squared()).clamp(0.0, 1.0);
        let off = (a + (b - a) * t - x).norm();
        assert!(off < 2e-3, "TCP {off} m off the line at t = {}", p.time);
    }
}

#[test]
fn blocked_insertion_names_what_collides() {
    let robot = Robot::panda();
    let from = down([0.5, 0.0, 0.2]);
    let start = start_at(&robot, &from);
    let mut world = table();
    // The peg reaches 2 cm below the TCP; the fixture's top is 4 cm below
    // it and stops the fingers (a held object may touch the environment
    // during an insertion, the hand may not).
    world.attach(
        "peg",
        vec![CollisionGeometry::Box {
            pose: Isometry3::translation(0.0, 0.0, 0.01),
            half_extents: Vector3::new(0.01, 0.01, 0.01),
        }],
    );
    world.add(
        "fixture",
        &CollisionGeometry::Box {
            pose: Isometry3::translation(0.5, 0.0, 0.13),
            half_extents: Vector3::new(0.1, 0.1, 0.03),
        },
    );
    let to = down([0.5, 0.0, 0.13]);
    let err = plan(
        &robot,
        &world,
        &start,
        vec![linear("insert 7 cm", to, Some("peg"))],
    )
    .unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, PlanError::Line { .. }), "{err:?}");
    assert!(
        text.contains("the arm would collide") && text.contains("touches fixture"),
        "{text}"
    );
    assert!(text.contains("panda_"), "{text}");
    insta::assert_snapshot!("blocked_insertion", text);
}

#[test]
fn free_insertion_succeeds_with_the_object_held() {
    let robot = Robot::panda();
    let from = down([0.5, 0.0, 0.2]);
    let start = start_at(&robot, &from);
    let mut world = table();
    world.attach(
        "peg",
        vec![CollisionGeometry::Box {
            pose: Isometry3::translation(0.0, 0.0, 0.03),
            half_extents: Vector3::new(0.01, 0.01, 0.03),
        }],
    );
    let to = down([0.5, 0.0, 0.13]);
    let out = plan(
        &robot,
        &world,
        &start,
        vec![linear("insert 7 cm", to, Some("peg"))],
    )
    .expect("insertion");
    assert_reaches(&robot, &out, &to);
}
