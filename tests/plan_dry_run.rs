//! The planner's dry run judges goals and lines as `plan_targets` does: the
//! same failure, named the same way, for a blocked line, and no failure for
//! a sequence the planner carries out; and it continues a sequence where
//! it left off.

use copac::plan::{plan_targets, DryRun, PlanOptions};
use copac::robot::collision::World;
use copac::robot::Robot;
use copac::scene::model::{CollisionGeometry, GripperState, Plane};
use copac::solve::targets::{Motion, Origin, TargetSequence, Waypoint};
use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use std::f64::consts::PI;

const READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];

fn down(p: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI),
    )
}

fn wp(text: &str, tcp: Isometry3<f64>, motion: Motion) -> Waypoint {
    Waypoint {
        origin: Origin::Action {
            pose: "p".into(),
            index: 0,
            text: text.into(),
        },
        tcp,
        motion,
        gripper: GripperState::Open,
        holding: None,
    }
}

/// The table and a block whose top is 10 cm up, under x = 0.5 m.
fn world() -> World {
    let mut world = World::new(0.0);
    world.add_plane(
        "table",
        &Plane {
            point: Point3::origin(),
            normal: Unit::new_normalize(Vector3::z()),
        },
    );
    world.add(
        "block",
        &CollisionGeometry::Box {
            pose: Isometry3::translation(0.5, 0.0, 0.05),
            half_extents: Vector3::new(0.05, 0.05, 0.05),
        },
    );
    world
}

fn start(robot: &Robot) -> Vec<f64> {
    robot
        .ik_tcp(&down([0.4, 0.2, 0.3]), &READY)
        .expect("start pose is reachable")
}

#[test]
fn a_line_into_a_block_fails_the_dry_run_as_it_fails_the_planner() {
    let robot = Robot::panda();
    let (world, start) = (world(), start(&robot));
    let waypoints = vec![
        wp("over the block", down([0.5, 0.0, 0.25]), Motion::Free),
        wp("down 20 cm", down([0.5, 0.0, 0.05]), Motion::Linear),
    ];
    let options = PlanOptions::default();
    let planned = plan_targets(
        &robot,
        &world,
        &start,
        &TargetSequence {
            waypoints: waypoints.clone(),
        },
        &options,
    )
    .expect_err("the hand cannot go into the block");
    let dry = DryRun::new(&robot, &world, &start, &options)
        .run(&waypoints)
        .expect_err("the dry run sees the same collision");
    assert_eq!(dry, planned);
    assert!(dry.to_string().contains("touches block"), "{dry}");
}

#[test]
fn a_sequence_the_planner_carries_out_passes_and_continues() {
    let robot = Robot::panda();
    let (world, start) = (world(), start(&robot));
    let first = vec![wp("over the block", down([0.5, 0.0, 0.25]), Motion::Free)];
    let then = vec![wp("down 10 cm", down([0.5, 0.0, 0.15]), Motion::Linear)];
    let options = PlanOptions::default();
    let mut dry = DryRun::new(&robot, &world, &start, &options);
    dry.run(&first).expect("the goal above the block is free");
    let above = dry.configuration().to_vec();
    dry.clone()
        .run(&then)
        .expect("the line stops above the block");
    // A continuation that fails leaves the state it started from intact.
    let mut deeper = dry.clone();
    let too_far = vec![wp("down 20 cm", down([0.5, 0.0, 0.05]), Motion::Linear)];
    let err = deeper.run(&too_far).expect_err("into the block");
    assert!(err.to_string().starts_with("waypoint 1 "), "{err}");
    assert_eq!(dry.configuration(), above.as_slice());
    let all: Vec<Waypoint> = first.into_iter().chain(then).collect();
    plan_targets(
        &robot,
        &world,
        &start,
        &TargetSequence { waypoints: all },
        &options,
    )
    .expect("the planner carries it out");
}
