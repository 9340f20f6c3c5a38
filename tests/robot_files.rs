//! URDF files as test data: every file in tests/robot/bad/ must fail to load
//! with a clear message (snapshotted), and tests/robot/good/ must load and
//! behave (FK, numerical IK, mesh hull collision).

use copac::robot::collision::{Checker, ExactChecker, World};
use copac::robot::{pose_error, Robot};
use copac::scene::model::CollisionGeometry;
use nalgebra::Vector3;

#[test]
fn bad_urdfs_give_clear_errors() {
    insta::glob!("robot/bad/*.urdf", |path| {
        let err = Robot::from_urdf_file(path)
            .expect_err("bad URDF must not load")
            .to_string();
        let dir = path.parent().unwrap().display().to_string();
        insta::assert_snapshot!(err.replace(&dir, "tests/robot/bad"));
    });
}

#[test]
fn generic_urdf_loads_and_solves() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/robot/good/two_link.urdf"
    );
    let robot = Robot::from_urdf_file(path).unwrap();
    assert_eq!(robot.joint_names(), ["shoulder", "elbow"]);
    assert!(!robot.has_analytic_ik());
    // Acceleration from the URDF attribute, else the documented default (5 × velocity).
    assert_eq!(robot.limits()[1].acceleration, 4.0);
    assert_eq!(robot.limits()[0].acceleration, 10.0);
    // FK: both links along x at q = 0, TCP at 0.9 m.
    let tcp = robot.fk_tcp(&[0.0, 0.0]);
    assert!((tcp.translation.vector - Vector3::new(0.9, 0.0, 0.0)).norm() < 1e-12);
    // q = (π/2, −π/2): upper along +y, lower along +x → (0.4, 0.5, 0).
    let tcp = robot.fk_tcp(&[std::f64::consts::FRAC_PI_2, -std::f64::consts::FRAC_PI_2]);
    assert!((tcp.translation.vector - Vector3::new(0.4, 0.5, 0.0)).norm() < 1e-12);
    // Numerical IK back to that pose from a distant seed.
    let q = robot.ik_tcp(&tcp, &[-1.0, 1.0]).unwrap();
    let (dp, dr) = pose_error(&tcp, &robot.fk_tcp(&q));
    assert!(dp < 1e-5 && dr < 1e-4);
    // The mesh link (a tetrahedron hull reaching 0.4 m along x) hits a ball there.
    let mut world = World::new(0.0);
    world.add(
        "ball",
        &CollisionGeometry::Sphere {
            center: nalgebra::Point3::new(0.85, 0.0, 0.0),
            radius: 0.03,
        },
    );
    assert!(!ExactChecker::new(&robot, &world).is_free(&[0.0, 0.0]));
    assert!(!Checker::new(&robot, &world).is_free(&[0.0, 0.0]));
    assert!(ExactChecker::new(&robot, &world).is_free(&[1.0, 0.0]));
}
