//! Grasps on anchored objects (furniture too big to carry, such as a drawer's
//! cabinet): no lift after closing, and straight moves only while holding
//! one; and the twin of a grasp (the hand turned 180° about the approach).

use copac::grasp::reach::RobotReach;
use copac::grasp::{grasp_stage, GraspCandidate, GraspConfig, GraspSource};
use copac::pipeline::straighten;
use copac::robot::Robot;
use copac::scene::model::{
    CollisionGeometry, GripperState, Object, Part, PartGeometry, Plane, RobotState, Scene,
};
use copac::scene::support::{anchored, bounds_volume, MAX_CARRIED_VOLUME};
use copac::solve::targets::{Motion, Origin, Waypoint};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

fn cuboid(x: f64, y: f64, z: f64, size: [f64; 3]) -> CollisionGeometry {
    CollisionGeometry::Box {
        pose: Isometry3::translation(x, y, z),
        half_extents: Vector3::new(size[0], size[1], size[2]) / 2.0,
    }
}

/// A cabinet (24 × 30 × 22 cm, 16 L) with a bar handle along y on its
/// front, or (`cabinet: false`) the handle's bar alone as a small object.
fn scene(cabinet: bool) -> Scene {
    let handle = PartGeometry::Vector {
        tail: Point3::new(0.60, -0.06, 0.12),
        head: Point3::new(0.60, 0.06, 0.12),
    };
    let mut collision = vec![cuboid(0.60, 0.0, 0.12, [0.016, 0.12, 0.016])];
    if cabinet {
        collision.push(cuboid(0.74, 0.0, 0.11, [0.24, 0.30, 0.22]));
    }
    Scene {
        frame: "panda_link0".into(),
        table: Plane {
            point: Point3::new(0.5, 0.0, 0.0),
            normal: Vector3::z_axis(),
        },
        objects: vec![Object {
            name: "drawer".into(),
            mark: None,
            parts: vec![Part {
                name: "handle".into(),
                mark: None,
                geometry: handle,
            }],
            collision,
        }],
        robot: RobotState {
            tcp: Isometry3::from_parts(
                Translation3::new(0.3, 0.0, 0.5),
                UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0),
            ),
            gripper: GripperState::Open,
            joints: None,
        },
        held: None,
    }
}

#[test]
fn only_objects_bigger_than_the_carried_volume_are_anchored() {
    let cabinet = [cuboid(0.7, 0.0, 0.11, [0.24, 0.30, 0.22])];
    let kettle = [cuboid(0.5, 0.0, 0.11, [0.16, 0.22, 0.23])];
    assert!(bounds_volume(&cabinet) > MAX_CARRIED_VOLUME);
    assert!((bounds_volume(&kettle) - 0.16 * 0.22 * 0.23).abs() < 1e-9);
    assert!(anchored(&cabinet));
    assert!(!anchored(&kettle), "an 8 L kettle is carried");
    assert!(!anchored(&[]), "nothing is not furniture");
    assert!(scene(true).is_anchored("drawer"));
    assert!(!scene(false).is_anchored("drawer"));
    assert!(!scene(true).is_anchored("no_such_object"));
}

fn stage(cabinet: bool) -> copac::grasp::GraspOutcome {
    let robot = Robot::panda();
    let reach = RobotReach::new(&robot, None);
    let s = scene(cabinet);
    grasp_stage(
        &s,
        None,
        "drawer",
        "handle",
        None,
        &reach,
        &GraspConfig::default(),
    )
    .expect("the handle has a grasp")
}

#[test]
fn a_grasp_on_an_anchored_object_holds_in_place_instead_of_lifting() {
    let out = stage(true);
    assert!(out.anchored);
    let wps = &out.targets.waypoints;
    assert_eq!(wps.len(), 3);
    assert_eq!(wps[2].origin, Origin::Lift);
    assert_eq!(wps[2].motion, Motion::InPlace);
    assert_eq!(wps[2].holding.as_deref(), Some("drawer"));
    assert_eq!(wps[2].tcp, wps[1].tcp, "no lift");
    assert_eq!(out.lift_tcp, out.grasp.tcp);
    // The post-grasp scene leaves the cabinet where it stands.
    let before = scene(true);
    assert_eq!(out.scene.objects[0].collision, before.objects[0].collision);
    assert_eq!(out.scene.held.as_ref().map(|h| h.tcp), Some(out.grasp.tcp));
    // A fallback grasp of the same stage is staged the same way.
    let other = out.with_grasp(&before, &out.grasp.twin(), &GraspConfig::default());
    assert!(other.anchored);
    assert_eq!(other.targets.waypoints[2].motion, Motion::InPlace);
}

#[test]
fn a_grasp_on_a_small_object_lifts_it_ten_centimetres() {
    let out = stage(false);
    assert!(!out.anchored);
    let wps = &out.targets.waypoints;
    assert_eq!(wps[2].motion, Motion::Linear);
    let rise = wps[2].tcp.translation.vector - wps[1].tcp.translation.vector;
    assert!(
        (rise - Vector3::new(0.0, 0.0, 0.10)).norm() < 1e-12,
        "{rise}"
    );
    let moved = match (
        &out.scene.objects[0].collision[0],
        &scene(false).objects[0].collision[0],
    ) {
        (CollisionGeometry::Box { pose: a, .. }, CollisionGeometry::Box { pose: b, .. }) => {
            a.translation.vector - b.translation.vector
        }
        _ => unreachable!("boxes stay boxes"),
    };
    assert!(
        (moved.z - 0.10).abs() < 1e-12,
        "the bar is lifted with the hand"
    );
}

fn waypoint(motion: Motion, holding: Option<&str>) -> Waypoint {
    Waypoint {
        origin: Origin::Pose {
            name: "pulled_open".into(),
        },
        tcp: Isometry3::identity(),
        motion,
        gripper: GripperState::Closed,
        holding: holding.map(str::to_string),
    }
}

#[test]
fn straighten_makes_only_the_anchored_objects_free_moves_linear() {
    let mut wps = vec![
        waypoint(Motion::Free, Some("drawer")),
        waypoint(Motion::InPlace, Some("drawer")),
        waypoint(Motion::Free, Some("cup")),
        waypoint(Motion::Free, None),
    ];
    let untouched = wps.clone();
    straighten(&mut wps, None);
    assert_eq!(wps, untouched, "nothing anchored: nothing changes");
    straighten(&mut wps, Some("drawer"));
    let motions: Vec<Motion> = wps.iter().map(|w| w.motion).collect();
    assert_eq!(
        motions,
        [Motion::Linear, Motion::InPlace, Motion::Free, Motion::Free]
    );
}

#[test]
fn the_twin_grasp_turns_the_hand_half_round_about_the_approach() {
    let c = GraspCandidate {
        tcp: Isometry3::from_parts(
            Translation3::new(0.5, 0.1, 0.02),
            UnitQuaternion::from_euler_angles(3.0, 0.2, -1.0),
        ),
        point: Point3::new(0.5, 0.1, 0.02),
        score: 0.7,
        width: 0.03,
        height: 0.02,
        depth: 0.02,
        contacts: Some([Point3::new(0.5, 0.085, 0.02), Point3::new(0.5, 0.115, 0.02)]),
        contact_labels: Some([3, 4]),
        source: GraspSource::Sampler,
    };
    let t = c.twin();
    assert_eq!(t.tcp.translation, c.tcp.translation);
    assert!((t.approach() - c.approach()).norm() < 1e-12);
    assert!((t.closing() + c.closing()).norm() < 1e-12);
    assert_eq!(t.contacts.map(|[a, _]| a), c.contacts.map(|[_, b]| b));
    assert_eq!(t.contact_labels, Some([4, 3]));
    assert_eq!((t.score, t.width, t.point), (c.score, c.width, c.point));
    let back = t.twin();
    assert!(back.tcp.rotation.angle_to(&c.tcp.rotation) < 1e-12);
}
