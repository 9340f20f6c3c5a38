//! Planner tests: MotionBenchMaker problems, synthetic pick-and-place
//! sequences end to end (independently re-checked for limits and
//! collisions), and clear errors.

use copac::plan::bench::run_problem;
use copac::plan::timing::limit_violations;
use copac::plan::validate::check_path;
use copac::plan::{plan_targets, trajectory_json, PlanError, PlanOptions};
use copac::robot::collision::{ExactChecker, World};
use copac::robot::Robot;
use copac::scene::model::{CollisionGeometry, GripperState, Object, Plane, RobotState, Scene};
use copac::solve::targets::{Motion, Origin, TargetSequence, Waypoint};
use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use std::path::PathBuf;

const READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];

#[test]
fn solves_shipped_motionbenchmaker_problems() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/plan/mbm");
    let robot = Robot::panda_mbm();
    let options = PlanOptions::default();
    for folder in ["table_pick_panda", "box_panda", "bookshelf_small_panda"] {
        for id in ["0003", "0042"] {
            let scene = dir.join(format!("{folder}_scene{id}.yaml"));
            let request = dir.join(format!("{folder}_request{id}.yaml"));
            let r = run_problem(&robot, &scene, &request, &options);
            assert!(r.solved, "{folder} {id}: {:?}", r.error);
            assert!(r.vertices >= 2 && r.duration > 0.0);
        }
    }
}

/// Tool pointing down (TCP z = −z world) at `p`.
/// The generated narrow passages (a cage with a window, a shelf slot): the
/// first problems of each set, written, read back and solved, each path
/// certified on the exact shapes. `copac bench narrow` + `bench motion`
/// measure the full sets.
#[test]
fn solves_narrow_passage_problems() {
    use copac::plan::narrow::{generate, write_problem, NarrowKind};
    let robot = Robot::panda_mbm();
    let dir = tempfile::tempdir().unwrap();
    for kind in [NarrowKind::Cage, NarrowKind::Slot] {
        for index in 1..=4 {
            let problem = generate(&robot, kind, index).expect("a feasible draw");
            let (scene, request) = write_problem(&problem, &robot, "narrow");
            let scene_path = dir.path().join(format!("scene{index}.yaml"));
            let request_path = dir.path().join(format!("request{index}.yaml"));
            std::fs::write(&scene_path, scene).unwrap();
            std::fs::write(&request_path, request).unwrap();
            let r = run_problem(&robot, &scene_path, &request_path, &PlanOptions::default());
            assert!(r.solved, "{kind:?} {index}: {:?}", r.error);
        }
    }
}

fn down(p: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    )
}

fn block_scene() -> Scene {
    let block = |name: &str, at: [f64; 3], half: [f64; 3]| Object {
        name: name.into(),
        mark: None,
        parts: vec![],
        collision: vec![CollisionGeometry::Box {
            pose: Isometry3::translation(at[0], at[1], at[2]),
            half_extents: Vector3::new(half[0], half[1], half[2]),
        }],
    };
    Scene {
        frame: "panda_link0".into(),
        table: Plane {
            point: Point3::origin(),
            normal: Unit::new_normalize(Vector3::z()),
        },
        objects: vec![
            block("block", [0.5, 0.0, 0.03], [0.02, 0.02, 0.03]),
            // A wall between the pick and the place spot: free motions must go around or over it.
            block("wall", [0.45, 0.17, 0.12], [0.12, 0.01, 0.12]),
            CollisionGeometry::Sphere {
                center: Point3::new(0.3, -0.3, 0.1),
                radius: 0.05,
            }
            .into_object("ball"),
        ],
        robot: RobotState {
            tcp: down([0.307, 0.0, 0.487]),
            gripper: GripperState::Open,
            joints: Some(READY.to_vec()),
        },
        held: None,
    }
}

trait IntoObject {
    fn into_object(self, name: &str) -> Object;
}
impl IntoObject for CollisionGeometry {
    fn into_object(self, name: &str) -> Object {
        Object {
            name: name.into(),
            mark: None,
            parts: vec![],
            collision: vec![self],
        }
    }
}

fn wp(
    origin: Origin,
    tcp: Isometry3<f64>,
    motion: Motion,
    gripper: GripperState,
    holding: Option<&str>,
) -> Waypoint {
    Waypoint {
        origin,
        tcp,
        motion,
        gripper,
        holding: holding.map(str::to_string),
    }
}

fn pick_and_place() -> TargetSequence {
    use GripperState::*;
    use Motion::*;
    let action = |index: usize, text: &str| Origin::Action {
        pose: "place".into(),
        index,
        text: text.into(),
    };
    TargetSequence {
        waypoints: vec![
            wp(Origin::PreGrasp, down([0.5, 0.0, 0.15]), Free, Open, None),
            wp(Origin::Grasp, down([0.5, 0.0, 0.045]), Linear, Closed, None),
            wp(
                Origin::Lift,
                down([0.5, 0.0, 0.15]),
                Linear,
                Closed,
                Some("block"),
            ),
            wp(
                Origin::Pose {
                    name: "place".into(),
                },
                down([0.45, 0.35, 0.15]),
                Free,
                Closed,
                Some("block"),
            ),
            wp(
                action(0, "move down 6 cm"),
                down([0.45, 0.35, 0.09]),
                Linear,
                Closed,
                Some("block"),
            ),
            wp(
                action(1, "open gripper"),
                down([0.45, 0.35, 0.09]),
                InPlace,
                Open,
                None,
            ),
            wp(
                action(2, "retreat"),
                down([0.45, 0.35, 0.2]),
                Linear,
                Open,
                None,
            ),
        ],
    }
}

#[test]
fn pick_and_place_sequence_is_collision_free_and_within_limits() {
    let robot = Robot::panda();
    let scene = block_scene();
    let world = World::from_scene(&scene, 0.01);
    let targets = pick_and_place();
    let out = plan_targets(&robot, &world, &READY, &targets, &PlanOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(out.segments.len(), targets.waypoints.len());
    let traj = &out.trajectory;
    assert_eq!(traj.joint_names, robot.joint_names());
    assert!(
        limit_violations(traj, robot.limits()).is_empty(),
        "{:?}",
        limit_violations(traj, robot.limits())
    );
    assert!(traj.points.windows(2).all(|w| w[1].time >= w[0].time));
    // Every waypoint is reached: the TCP at the end of each segment.
    for (seg, w) in out.segments.iter().zip(&targets.waypoints) {
        let (dp, dr) = copac::robot::pose_error(&w.tcp, &robot.fk_tcp(&seg.configuration));
        assert!(dp < 1e-4 && dr < 1e-3, "{:?}: {dp} m {dr} rad", seg.origin);
    }
    // Linear segments keep the TCP on the line within 1 mm: check the lift
    // at every 1 kHz sample.
    let lift = &out.segments[2];
    for p in traj
        .samples
        .iter()
        .filter(|p| p.time >= lift.start_time && p.time <= lift.end_time)
    {
        let t = robot.fk_tcp(&p.positions).translation.vector;
        assert!((t.x - 0.5).hypot(t.y) < 1e-3, "lift leaves the line: {t:?}");
    }
    // Independent dense re-check of the free motion to the place pose (block in hand)
    // against the scene with the exact model.
    let place = &out.segments[3];
    let mut carry = World::from_scene(&scene, 0.01);
    carry.pick_up("block", &robot.fk_tcp(&out.segments[1].configuration));
    let exact = ExactChecker::new(&robot, &carry);
    // Every 1 kHz sample of the blended, timed motion, not just its waypoints.
    let path: Vec<Vec<f64>> = traj
        .samples
        .iter()
        .filter(|p| p.time >= place.start_time && p.time <= place.end_time)
        .map(|p| p.positions.clone())
        .collect();
    assert!(path.len() >= 2);
    check_path(&robot, &exact, &path, 0.002).unwrap();
    let json = trajectory_json(traj);
    assert!(json.contains("\"joint_names\"") && json.contains("\"velocities\""));
}

#[test]
fn plans_are_deterministic() {
    let robot = Robot::panda();
    let world = World::from_scene(&block_scene(), 0.01);
    let plan = || {
        plan_targets(
            &robot,
            &world,
            &READY,
            &pick_and_place(),
            &PlanOptions::default(),
        )
        .unwrap()
    };
    let (a, b) = (plan(), plan());
    assert_eq!(a.trajectory, b.trajectory);
}

#[test]
fn unreachable_waypoint_is_reported_with_its_error() {
    let robot = Robot::panda();
    let world = World::from_scene(&block_scene(), 0.0);
    let targets = TargetSequence {
        waypoints: vec![wp(
            Origin::Pose { name: "far".into() },
            down([1.5, 0.0, 0.3]),
            Motion::Free,
            GripperState::Open,
            None,
        )],
    };
    let err = plan_targets(&robot, &world, &READY, &targets, &PlanOptions::default()).unwrap_err();
    assert!(
        matches!(err, PlanError::Unreachable { waypoint: 0, .. }),
        "{err:?}"
    );
    let text = err.to_string();
    assert!(text.contains("pose far") && text.contains("mm"), "{text}");
}

#[test]
fn goal_inside_an_obstacle_is_reported() {
    let robot = Robot::panda();
    let world = World::from_scene(&block_scene(), 0.0);
    let targets = TargetSequence {
        waypoints: vec![wp(
            Origin::Pose {
                name: "in_wall".into(),
            },
            down([0.45, 0.17, 0.12]),
            Motion::Free,
            GripperState::Open,
            None,
        )],
    };
    let err = plan_targets(&robot, &world, &READY, &targets, &PlanOptions::default()).unwrap_err();
    assert!(matches!(err, PlanError::GoalInCollision { .. }), "{err:?}");
    assert!(err.to_string().contains("wall"), "{err}");
}

#[test]
fn bad_start_is_rejected() {
    let robot = Robot::panda();
    let world = World::new(0.0);
    let err = plan_targets(
        &robot,
        &world,
        &[0.0; 6],
        &TargetSequence::default(),
        &PlanOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(err, PlanError::InvalidStart(_)));
    let err = plan_targets(
        &robot,
        &world,
        &[0.0; 7],
        &TargetSequence::default(),
        &PlanOptions::default(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("panda_joint4"), "{err}");
}

#[test]
fn trajectory_round_trips_through_a_ros2_mcap() {
    let robot = Robot::panda();
    let world = World::from_scene(&block_scene(), 0.01);
    let out = plan_targets(
        &robot,
        &world,
        &READY,
        &pick_and_place(),
        &PlanOptions::default(),
    )
    .unwrap();
    let bytes = copac::output::ros2::trajectory_mcap(&out.trajectory, "panda_link0").unwrap();
    let messages: Vec<_> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap();
    // The waypoints, then every 1 kHz sample as a second message.
    assert_eq!(messages.len(), 2);
    assert_eq!(
        messages[1].channel.topic,
        copac::output::ros2::SAMPLES_TOPIC
    );
    assert!(messages[1].data.len() > messages[0].data.len());
    assert!(!out.trajectory.samples.is_empty());
    let m = &messages[0];
    assert_eq!(m.channel.topic, copac::output::ros2::TOPIC);
    assert_eq!(m.channel.message_encoding, "cdr");
    let schema = m.channel.schema.as_ref().unwrap();
    assert_eq!(schema.name, "trajectory_msgs/msg/JointTrajectory");
    // Decode the CDR: header, joint names, then every point.
    let d = &m.data[..];
    assert_eq!(&d[..4], &[0, 1, 0, 0]);
    let mut at = 4usize;
    let align = |at: &mut usize, n: usize| *at += (n - (*at - 4) % n) % n;
    let u32_at = |at: &mut usize| {
        align(at, 4);
        let v = u32::from_le_bytes(d[*at..*at + 4].try_into().unwrap());
        *at += 4;
        v
    };
    let string_at = |at: &mut usize| {
        let n = u32_at(at) as usize;
        let s = std::str::from_utf8(&d[*at..*at + n - 1])
            .unwrap()
            .to_string();
        *at += n;
        s
    };
    let f64s_at = |at: &mut usize| {
        let n = u32_at(at) as usize;
        if n > 0 {
            align(at, 8);
        }
        let v: Vec<f64> = (0..n)
            .map(|k| f64::from_le_bytes(d[*at + 8 * k..*at + 8 * k + 8].try_into().unwrap()))
            .collect();
        *at += 8 * n;
        v
    };
    assert_eq!((u32_at(&mut at), u32_at(&mut at)), (0, 0));
    assert_eq!(string_at(&mut at), "panda_link0");
    let names: Vec<String> = (0..u32_at(&mut at)).map(|_| string_at(&mut at)).collect();
    assert_eq!(names, robot.joint_names());
    let count = u32_at(&mut at) as usize;
    assert_eq!(count, out.trajectory.points.len());
    for p in &out.trajectory.points {
        assert_eq!(f64s_at(&mut at), p.positions);
        assert_eq!(f64s_at(&mut at), p.velocities);
        assert_eq!(f64s_at(&mut at), p.accelerations);
        assert!(f64s_at(&mut at).is_empty());
        let (sec, nsec) = (u32_at(&mut at), u32_at(&mut at));
        assert!((sec as f64 + nsec as f64 * 1e-9 - p.time).abs() < 1e-9);
    }
    assert_eq!(at, d.len());
}
