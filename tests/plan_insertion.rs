//! Insertions with 5 mm of clearance: a peg into a square hole, a spoon
//! into a cup, a flower stem into a vase's neck.
//!
//! Each is planned two ways: as a program does it (a free motion to a
//! pose above the opening, then a straight line down), and as one free
//! motion straight to the inserted pose, where the planner checks the
//! held object against the receptacle as well. Every trajectory sample is
//! then checked with the exact shapes, held object included (the straight
//! insertion at a 4 mm margin), and the final configuration must really be
//! tight (less than 6 mm of clearance), so the test cannot pass on loose
//! geometry.

use copac::plan::{plan_targets, PlanOptions, PlanOutput};
use copac::robot::collision::{Checker, ExactChecker, World};
use copac::robot::Robot;
use copac::scene::model::{CollisionGeometry, GripperState, Plane};
use copac::solve::targets::{Motion, Origin, TargetSequence, Waypoint};
use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use std::f64::consts::PI;

const READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
const CLEARANCE: f64 = 0.005;
/// Where the receptacles stand (x, y), metres.
const SITE: [f64; 2] = [0.5, 0.0];

/// Tool pointing down (TCP z = −z world) at `p`.
fn down(p: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI),
    )
}

fn boxed(center: [f64; 3], half: [f64; 3]) -> CollisionGeometry {
    CollisionGeometry::Box {
        pose: Isometry3::translation(center[0], center[1], center[2]),
        half_extents: Vector3::new(half[0], half[1], half[2]),
    }
}

/// A tube of `n` wall boxes whose inner faces are `apothem` from the axis
/// at (x, y), from `z0` to `z1`, with a floor: every point inside a circle
/// of radius `apothem` is at least that far from the wall.
fn tube(apothem: f64, wall: f64, z0: f64, z1: f64, n: usize) -> Vec<CollisionGeometry> {
    let half_side = (apothem + wall) * (PI / n as f64).tan() + 1e-3;
    let zc = 0.5 * (z0 + z1);
    let mut parts: Vec<_> = (0..n)
        .map(|k| {
            let a = 2.0 * PI * k as f64 / n as f64;
            let r = apothem + 0.5 * wall;
            CollisionGeometry::Box {
                pose: Isometry3::from_parts(
                    Translation3::new(SITE[0] + r * a.cos(), SITE[1] + r * a.sin(), zc),
                    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a),
                ),
                half_extents: Vector3::new(0.5 * wall, half_side, 0.5 * (z1 - z0)),
            }
        })
        .collect();
    parts.push(CollisionGeometry::Cylinder {
        pose: Isometry3::translation(SITE[0], SITE[1], z0 - 0.005),
        radius: apothem + wall,
        half_height: 0.005,
    });
    parts
}

/// A task: the receptacle, the held object (in the TCP frame) and the
/// inserted TCP pose.
struct Insertion {
    receptacle: Vec<CollisionGeometry>,
    held: Vec<CollisionGeometry>,
    inserted: Isometry3<f64>,
    /// How far the held object reaches below the opening, metres.
    depth: f64,
}

/// A 2 × 2 cm peg, 5 cm of it below the TCP, into a 3 × 3 cm hole 6 cm
/// deep; the fingertips end 5 mm above the block.
fn peg(fingertip: f64) -> Insertion {
    let top = 0.08;
    let hole = 0.01 + CLEARANCE;
    let outer = 0.05;
    let (x, y) = (SITE[0], SITE[1]);
    let z = 0.5 * top;
    let h = 0.5 * top;
    let side = 0.5 * (outer - hole);
    let receptacle = vec![
        boxed([x + hole + side, y, z], [side, outer, h]),
        boxed([x - hole - side, y, z], [side, outer, h]),
        boxed([x, y + hole + side, z], [hole, side, h]),
        boxed([x, y - hole - side, z], [hole, side, h]),
        boxed([x, y, 0.01], [hole, hole, 0.01]),
    ];
    Insertion {
        receptacle,
        held: vec![boxed([0.0, 0.0, 0.0], [0.01, 0.01, 0.05])],
        inserted: down([x, y, top + CLEARANCE + fingertip]),
        depth: 0.05 - CLEARANCE - fingertip,
    }
}

/// A spoon held 18 cm above its tip, bowl (5 × 1.2 × 4 cm) first, into a
/// cup 9 cm deep whose wall is 5 mm from the bowl's corners.
fn spoon() -> Insertion {
    let bowl: [f64; 3] = [0.025, 0.006, 0.02];
    let apothem = (bowl[0] * bowl[0] + bowl[1] * bowl[1]).sqrt() + CLEARANCE;
    let (floor, rim) = (0.01, 0.10);
    let tip_below_tcp = 0.18;
    Insertion {
        receptacle: tube(apothem, 0.004, floor, rim, 32),
        held: vec![
            boxed([0.0, 0.0, 0.08], [0.006, 0.003, 0.06]),
            boxed([0.0, 0.0, tip_below_tcp - bowl[2]], bowl),
        ],
        // The bowl's tip stops 1 cm above the cup's floor.
        inserted: down([SITE[0], SITE[1], floor + 0.01 + tip_below_tcp]),
        depth: rim - floor - 0.01,
    }
}

/// A flower stem (6 mm thick, held 3 cm below its top, 20 cm of it below
/// the TCP) into a vase neck of 8 mm inner radius, 10 cm tall; 8 cm of
/// the stem go in.
fn flower() -> Insertion {
    let stem = 0.003;
    let (floor, rim) = (0.02, 0.12);
    let below = 0.20;
    Insertion {
        receptacle: tube(stem + CLEARANCE, 0.004, floor, rim, 24),
        held: vec![CollisionGeometry::Cylinder {
            pose: Isometry3::translation(0.0, 0.0, 0.5 * (below - 0.03)),
            radius: stem,
            half_height: 0.5 * (below + 0.03),
        }],
        inserted: down([SITE[0], SITE[1], rim - 0.08 + below]),
        depth: 0.08,
    }
}

/// The table, the receptacle, and the held object, at `margin`.
fn world(task: &Insertion, margin: f64) -> World {
    let mut world = World::new(margin);
    world.add_plane(
        "table",
        &Plane {
            point: Point3::origin(),
            normal: Unit::new_normalize(Vector3::z()),
        },
    );
    for g in &task.receptacle {
        world.add("receptacle", g);
    }
    world.attach("held", task.held.clone());
    world
}

/// How far the fingertips reach below the TCP, metres: the lowest free
/// TCP height above a plane, found by bisection with the exact shapes.
fn fingertip(robot: &Robot) -> f64 {
    let mut w = World::new(0.0);
    w.add_plane(
        "table",
        &Plane {
            point: Point3::origin(),
            normal: Unit::new_normalize(Vector3::z()),
        },
    );
    let exact = ExactChecker::new(robot, &w);
    let (mut lo, mut hi) = (-0.05, 0.05);
    for _ in 0..30 {
        let mid = 0.5 * (lo + hi);
        let q = robot.ik_tcp(&down([0.5, 0.0, mid]), &READY).expect("ik");
        if exact.is_free(&q) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

fn waypoint(tcp: Isometry3<f64>, motion: Motion) -> Waypoint {
    Waypoint {
        origin: Origin::Pose {
            name: "insert".into(),
        },
        tcp,
        motion,
        gripper: GripperState::Closed,
        holding: Some("held".into()),
    }
}

fn plan(robot: &Robot, task: &Insertion, waypoints: Vec<Waypoint>) -> PlanOutput {
    let start = robot
        .ik_tcp(&down([0.35, 0.25, 0.45]), &READY)
        .expect("start pose is reachable");
    let targets = TargetSequence { waypoints };
    plan_targets(
        robot,
        &world(task, 0.0),
        &start,
        &targets,
        &PlanOptions::default(),
    )
    .unwrap_or_else(|e| panic!("insertion not planned: {e}"))
}

/// The samples from `from` seconds on keep `margin` metres from
/// everything, the held object included.
fn assert_clear(robot: &Robot, task: &Insertion, out: &PlanOutput, from: f64, margin: f64) {
    let w = world(task, margin);
    let exact = ExactChecker::new(robot, &w);
    for p in out.trajectory.points.iter().filter(|p| p.time >= from) {
        let contacts = exact.contacts(&p.positions, 3);
        assert!(
            contacts.is_empty(),
            "at {:.3} s less than {} mm of clearance: {}",
            p.time,
            margin * 1e3,
            contacts
                .iter()
                .map(|c| format!("{} – {}", c.a, c.b))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
}

/// The plan ends at the inserted pose, no sample touches anything (the
/// held object included), and the end is tight.
fn assert_inserted(robot: &Robot, task: &Insertion, out: &PlanOutput) {
    let last = &out.trajectory.points.last().expect("samples").positions;
    let (dp, dr) = copac::robot::pose_error(&task.inserted, &robot.fk_tcp(last));
    assert!(dp < 1e-4 && dr < 1e-3, "misses by {dp} m, {dr} rad");
    assert_clear(robot, task, out, 0.0, 0.0);
    let snug = world(task, 0.006);
    assert!(
        !ExactChecker::new(robot, &snug).is_free(last),
        "the inserted pose has more than 6 mm of clearance: the test geometry is loose"
    );
}

/// Free to 3 cm above the opening, then straight in; the straight part
/// keeps 4 mm from everything.
fn as_a_program(robot: &Robot, task: &Insertion) {
    let above = Isometry3::translation(0.0, 0.0, task.depth + 0.03) * task.inserted;
    let out = plan(
        robot,
        task,
        vec![
            waypoint(above, Motion::Free),
            waypoint(task.inserted, Motion::Linear),
        ],
    );
    assert_inserted(robot, task, &out);
    assert_clear(robot, task, &out, out.segments[1].start_time, 0.004);
}

/// One free motion into the inserted pose, the held object checked.
fn in_one_motion(robot: &Robot, task: &Insertion) {
    let out = plan(robot, task, vec![waypoint(task.inserted, Motion::Free)]);
    assert_inserted(robot, task, &out);
}

#[test]
fn the_sphere_model_alone_rejects_a_hand_5_mm_from_the_block() {
    let robot = Robot::panda();
    let task = peg(fingertip(&robot));
    let w = world(&task, 0.0);
    let q = robot.ik_tcp(&task.inserted, &READY).expect("ik");
    assert!(ExactChecker::new(&robot, &w).is_free(&q));
    let mut checker = Checker::new(&robot, &w);
    assert!(
        !checker.spheres_free(&q),
        "the spheres fit: this test no longer shows the exact fallback"
    );
    assert!(checker.with_exact_fallback().is_free(&q));
}

#[test]
fn peg_into_a_hole_as_a_program() {
    let robot = Robot::panda();
    as_a_program(&robot, &peg(fingertip(&robot)));
}

#[test]
fn peg_into_a_hole_in_one_motion() {
    let robot = Robot::panda();
    in_one_motion(&robot, &peg(fingertip(&robot)));
}

#[test]
fn spoon_into_a_cup_as_a_program() {
    as_a_program(&Robot::panda(), &spoon());
}

#[test]
fn spoon_into_a_cup_in_one_motion() {
    in_one_motion(&Robot::panda(), &spoon());
}

#[test]
fn flower_stem_into_a_vase_as_a_program() {
    as_a_program(&Robot::panda(), &flower());
}

#[test]
fn flower_stem_into_a_vase_in_one_motion() {
    in_one_motion(&Robot::panda(), &flower());
}
