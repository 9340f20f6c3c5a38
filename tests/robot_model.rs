//! Robot model tests: FK against hand-computed poses, IK round trips, the
//! collision checkers, and clear errors for bad URDFs and unreachable poses.

use copac::robot::collision::{Checker, ExactChecker, World};
use copac::robot::rng::Rng;
use copac::robot::{pose_error, IkFailure, Robot, RobotError};
use copac::scene::model::CollisionGeometry;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

fn close(a: &Isometry3<f64>, b: &Isometry3<f64>) -> bool {
    let (dp, dr) = pose_error(a, b);
    dp < 1e-9 && dr < 1e-9
}

/// The TCP rotation at q = 0: flange pointing down (Rx(π)), hand −π/4 about z.
fn zero_rotation() -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI)
        * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -FRAC_PI_4)
}

#[test]
fn fk_matches_hand_computed_poses() {
    let robot = Robot::panda();
    // q = 0: x = a4 − a5 + a7 = 0.088, z = d1 + d3 + d5 − 0.107 − 0.1034.
    let zero = Isometry3::from_parts(Translation3::new(0.088, 0.0, 0.8226), zero_rotation());
    assert!(
        close(&robot.fk_tcp(&[0.0; 7]), &zero),
        "{}",
        robot.fk_tcp(&[0.0; 7])
    );
    // q1 = π/2 turns the whole arm about the base z axis.
    let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), FRAC_PI_2);
    let q1 = Isometry3::from_parts(
        Translation3::new(0.0, 0.088, 0.8226),
        turn * zero_rotation(),
    );
    assert!(close(
        &robot.fk_tcp(&[FRAC_PI_2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        &q1
    ));
    // q4 = −π/2: the forearm turns +π/2 about +y around the elbow at
    // (0.0825, 0, 0.649); elbow→TCP was (0.0055, 0, 0.1736), becomes (0.1736, 0, −0.0055).
    let bend = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), FRAC_PI_2);
    let q4 = Isometry3::from_parts(
        Translation3::new(0.0825 + 0.1736, 0.0, 0.649 - 0.0055),
        bend * zero_rotation(),
    );
    let got = robot.fk_tcp(&[0.0, 0.0, 0.0, -FRAC_PI_2, 0.0, 0.0, 0.0]);
    assert!(close(&got, &q4), "{got}");
    assert_eq!(robot.joint_names()[0], "panda_joint1");
    assert!(robot.has_analytic_ik());
}

#[test]
fn jacobian_matches_finite_differences() {
    let robot = Robot::panda();
    let q = [0.3, -0.4, 0.5, -1.8, 0.2, 1.6, 0.7];
    let mut frames = copac::robot::Frames::default();
    let mut cols = [nalgebra::Vector6::zeros(); 7];
    let tcp = robot.jacobian_tcp_into(&q, &mut frames, &mut cols);
    for k in 0..7 {
        let mut qh = q;
        qh[k] += 1e-7;
        let moved = robot.fk_tcp(&qh);
        let v = (moved.translation.vector - tcp.translation.vector) / 1e-7;
        let w = (moved.rotation * tcp.rotation.inverse()).scaled_axis() / 1e-7;
        assert!((v - cols[k].fixed_rows::<3>(0)).norm() < 1e-5, "joint {k}");
        assert!((w - cols[k].fixed_rows::<3>(3)).norm() < 1e-5, "joint {k}");
    }
}

fn round_trips(robot: &Robot, count: usize) -> usize {
    let mut rng = Rng::new(7);
    let seed = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
    let mut ok = 0;
    for _ in 0..count {
        let q = robot.random_configuration(&mut rng);
        let target = robot.fk_tcp(&q);
        if let Ok(sol) = robot.ik_tcp(&target, &seed) {
            let (dp, dr) = pose_error(&target, &robot.fk_tcp(&sol));
            assert!(
                dp < 1e-5 && dr < 1e-4,
                "reported success with error {dp} m, {dr} rad"
            );
            robot
                .check_configuration(&sol, 1e-12)
                .expect("IK solution within limits");
            ok += 1;
        }
    }
    ok
}

#[test]
fn ik_round_trips_on_random_configurations() {
    for robot in [Robot::panda(), Robot::panda_mbm()] {
        let ok = round_trips(&robot, 1000);
        assert!(ok >= 995, "{ok}/1000 round trips succeeded");
    }
}

#[test]
fn ik_is_nearest_to_the_seed_for_small_moves() {
    let robot = Robot::panda();
    let q = [0.2, -0.3, 0.1, -2.0, 0.1, 1.8, 0.5];
    let mut target = robot.fk_tcp(&q);
    target.translation.vector.z -= 0.01;
    let sol = robot.ik_tcp(&target, &q).expect("1 cm away is reachable");
    let jump = sol
        .iter()
        .zip(&q)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(jump < 0.1, "a 1 cm move changed a joint by {jump} rad");
}

#[test]
fn unreachable_target_reports_position_error() {
    let robot = Robot::panda();
    let far = Isometry3::from_parts(Translation3::new(2.0, 0.0, 0.5), zero_rotation());
    let err = robot.ik_tcp(&far, &[0.0; 7]).unwrap_err();
    assert_eq!(err.failure, IkFailure::Position);
    // The Panda reaches ~0.86 m from the shoulder: at least 0.9 m short.
    assert!(err.position_error > 0.9, "{}", err.position_error);
    let text = err.to_string();
    assert!(
        text.contains("mm") && text.contains("unreachable"),
        "{text}"
    );
}

/// Malformed URDFs are data in tests/robot/bad/ (see robot_files.rs); a
/// missing file is an I/O error naming the path.
#[test]
fn missing_urdf_is_a_read_error() {
    let dir = tempfile::tempdir().unwrap();
    let missing = Robot::from_urdf_file(dir.path().join("none.urdf")).unwrap_err();
    assert!(matches!(missing, RobotError::Read { .. }));
    assert!(missing.to_string().contains("none.urdf"));
}

#[test]
fn shipped_urdf_loads_with_sidecars() {
    let root = env!("CARGO_MANIFEST_DIR");
    let robot = Robot::from_urdf_file(format!("{root}/robots/panda.urdf")).unwrap();
    let embedded = Robot::panda();
    assert_eq!(robot.limits(), embedded.limits());
    assert_eq!(robot.limits()[1].acceleration, 7.5);
    assert_eq!(robot.allowed_pairs(), {
        let mut e = embedded.clone();
        e.set_passive_joint("panda_finger_joint1", 0.0).unwrap();
        e.allowed_pairs()
    });
    let mbm = Robot::from_urdf_file(format!("{root}/robots/panda_mbm.urdf")).unwrap();
    assert_eq!(mbm.limits()[3].upper, 0.0873);
    assert_eq!(mbm.limits()[3].acceleration, 12.5);
}

#[test]
fn collision_checkers_agree_on_simple_cases() {
    let robot = Robot::panda();
    let ready = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
    let empty = World::new(0.0);
    assert!(Checker::new(&robot, &empty).is_free(&ready));
    assert!(ExactChecker::new(&robot, &empty).is_free(&ready));
    // Elbow folded fully with the wrist turned into the shoulder: self-collision.
    let folded = [0.0, 0.0, 0.0, -3.0, 0.0, 0.0, 0.0];
    let contacts = ExactChecker::new(&robot, &empty).contacts(&folded, 10);
    assert!(!contacts.is_empty());
    assert!(!Checker::new(&robot, &empty).is_free(&folded));
    // A box around the TCP.
    let tcp = robot.fk_tcp(&ready);
    let mut world = World::new(0.01);
    world.add(
        "block",
        &CollisionGeometry::Box {
            pose: tcp,
            half_extents: Vector3::repeat(0.02),
        },
    );
    assert!(!Checker::new(&robot, &world).is_free(&ready));
    let c = ExactChecker::new(&robot, &world).contacts(&ready, 10);
    assert!(c.iter().any(|c| c.b == "block"), "{c:?}");
    world.set_enabled("block", false);
    assert!(Checker::new(&robot, &world).is_free(&ready));
}

/// The fast checker never accepts what the exact checker rejects.
#[test]
fn sphere_model_is_conservative() {
    let robot = Robot::panda();
    let mut world = World::new(0.0);
    world.add(
        "box",
        &CollisionGeometry::Box {
            pose: Isometry3::translation(0.45, 0.1, 0.3),
            half_extents: Vector3::new(0.1, 0.15, 0.2),
        },
    );
    world.add(
        "ball",
        &CollisionGeometry::Sphere {
            center: nalgebra::Point3::new(0.3, -0.4, 0.5),
            radius: 0.1,
        },
    );
    let mut fast = Checker::new(&robot, &world);
    let exact = ExactChecker::new(&robot, &world);
    let mut rng = Rng::new(3);
    let (mut free_fast, mut free_exact) = (0, 0);
    for _ in 0..2000 {
        let q = robot.random_configuration(&mut rng);
        let f = fast.is_free(&q);
        let e = exact.is_free(&q);
        assert!(
            !f || e,
            "spheres accepted a configuration in contact: {q:?} {:?}",
            exact.contacts(&q, 3)
        );
        free_fast += f as usize;
        free_exact += e as usize;
    }
    assert!(
        free_fast > 100 && free_fast <= free_exact,
        "{free_fast} vs {free_exact}"
    );
}
