//! Every predicate with a passing and a failing outcome, built by hand on
//! the generator's seed-1 scenes (no physics runs here).

use super::*;
use crate::scene::model::PartGeometry;
use crate::sim::outcome::{part_initial, ArmCollision, ObjectRecord, Touch, TraceFrame};
use crate::synth::{self, SynthBody};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

fn bodies(task: &str) -> Vec<SynthBody> {
    synth::generate(task, 1).expect("scene").bodies
}

/// Everything where it started, at rest.
fn still(bodies: &[SynthBody]) -> SimOutcome {
    let mut out = SimOutcome::default();
    for b in bodies {
        if b.name == "nuts" {
            for (k, p) in b.primitives.iter().enumerate() {
                out.objects.push(record(&b.name, Some(k), p.pose, false));
            }
        } else {
            let link = b.primitives.iter().any(|p| p.moving);
            out.objects.push(record(&b.name, None, b.pose, link));
        }
    }
    out.trace.push(frame(&out));
    out
}

fn record(name: &str, piece: Option<usize>, at: Isometry3<f64>, link: bool) -> ObjectRecord {
    ObjectRecord {
        name: name.into(),
        piece,
        initial: at,
        last: at,
        link_last: link.then_some(at),
        link_travel_max: 0.0,
        link_travel_last: 0.0,
        speed: 0.0,
    }
}

fn frame(out: &SimOutcome) -> TraceFrame {
    TraceFrame {
        time: 0.0,
        poses: out.objects.iter().map(|o| o.last).collect(),
        links: out.objects.iter().map(|o| o.link_last).collect(),
        held: None,
    }
}

/// Moves an object by a rigid motion (body and link).
fn move_by(out: &mut SimOutcome, name: &str, m: Isometry3<f64>) {
    let r = out.objects.iter_mut().find(|o| o.name == name).expect(name);
    r.last = m * r.initial;
    r.link_last = r.link_last.map(|l| m * l);
}

fn point(bodies: &[SynthBody], object: &str, part: &str) -> Point3<f64> {
    match part_initial(bodies, object, part).expect(part) {
        PartGeometry::Vector { head, .. } => head,
        PartGeometry::Surface { center, .. } => center,
    }
}

fn direction(bodies: &[SynthBody], object: &str, part: &str) -> Vector3<f64> {
    match part_initial(bodies, object, part).expect(part) {
        PartGeometry::Vector { tail, head } => head - tail,
        PartGeometry::Surface { normal, .. } => normal.into_inner(),
    }
}

/// The motion that turns `dir` to `to` and then puts `p` at `target`.
fn motion(
    dir: Vector3<f64>,
    to: Vector3<f64>,
    p: Point3<f64>,
    target: Point3<f64>,
) -> Isometry3<f64> {
    let r = UnitQuaternion::rotation_between(&dir, &to).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    });
    Isometry3::from_parts(Translation3::from(target - r * p), r)
}

fn passes(task: &str, b: &[SynthBody], out: &SimOutcome) -> bool {
    let v = judge(task, b, out);
    eprintln!("{task}: {v:?}");
    v.success
}

#[test]
fn hammer_face_down_on_the_nail_passes_and_a_rising_or_sideways_one_fails() {
    let b = bodies("hammer_nail");
    let mut out = still(&b);
    let hammer = out.object("hammer").unwrap().initial;
    let face_n = direction(&b, "hammer", "face");
    let m = motion(
        face_n,
        -Vector3::z(),
        point(&b, "hammer", "face"),
        point(&b, "nail", "head"),
    );
    out.touches.push(Touch {
        time: 2.0,
        held: "hammer".into(),
        other: "nail".into(),
        velocity: Vector3::new(0.0, 0.0, -0.05),
        held_pose: m * hammer,
    });
    assert!(passes("hammer_nail", &b, &out));
    out.touches[0].velocity.z = 0.05;
    assert!(!passes("hammer_nail", &b, &out));
    out.touches[0].velocity.z = -0.05;
    out.touches[0].held_pose = hammer;
    assert!(!passes("hammer_nail", &b, &out));
    out.touches.clear();
    assert!(!passes("hammer_nail", &b, &out));
}

#[test]
fn press_needs_half_the_stroke() {
    let b = bodies("press_button");
    let mut out = still(&b);
    let i = out.index("button").unwrap();
    out.objects[i].link_travel_max = 0.008;
    assert!(passes("press_button", &b, &out));
    out.objects[i].link_travel_max = 0.003;
    assert!(!passes("press_button", &b, &out));
}

#[test]
fn drawer_needs_eight_centimetres_open_at_the_end() {
    let b = bodies("open_drawer");
    let mut out = still(&b);
    let i = out.index("drawer").unwrap();
    out.objects[i].link_travel_last = 0.1;
    assert!(passes("open_drawer", &b, &out));
    out.objects[i].link_travel_last = 0.05;
    assert!(!passes("open_drawer", &b, &out));
}

#[test]
fn scissors_must_be_held_up_at_the_end() {
    let b = bodies("find_scissors");
    let mut out = still(&b);
    move_by(&mut out, "scissors", Isometry3::translation(0.0, 0.0, 0.15));
    out.held_at_end = Some("scissors".into());
    assert!(passes("find_scissors", &b, &out));
    out.held_at_end = None;
    assert!(!passes("find_scissors", &b, &out));
}

/// The kettle tilted by `tilt` about a horizontal axis, its spout tip
/// `offset` from 5 cm above the funnel mouth.
fn pour_frame(b: &[SynthBody], out: &mut SimOutcome, tilt: f64, offset: Vector3<f64>) {
    let mouth = point(b, "funnel", "mouth");
    let tip = point(b, "kettle", "spout");
    let r = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), tilt.to_radians());
    let target = mouth + Vector3::new(0.0, 0.0, 0.05) + offset;
    let m = Isometry3::from_parts(Translation3::from(target - r * tip), r);
    let k = out.index("kettle").unwrap();
    let mut f = frame(out);
    f.poses[k] = m * out.objects[k].initial;
    out.trace.push(f);
}

#[test]
fn pour_needs_the_tilt_over_the_mouth() {
    let b = bodies("pour_water");
    let mut out = still(&b);
    pour_frame(&b, &mut out, 60.0, Vector3::zeros());
    assert!(passes("pour_water", &b, &out));
    let mut out = still(&b);
    pour_frame(&b, &mut out, 60.0, Vector3::new(0.2, 0.0, 0.0));
    pour_frame(&b, &mut out, 20.0, Vector3::zeros());
    assert!(!passes("pour_water", &b, &out));
}

#[test]
fn eraser_must_rest_in_the_tray() {
    let b = bodies("eraser_drawer");
    let mut out = still(&b);
    assert!(!passes("eraser_drawer", &b, &out));
    let floor = point(&b, "drawer", "interior");
    let e = out.object("eraser").unwrap().initial;
    move_by(
        &mut out,
        "eraser",
        Isometry3::translation(
            floor.x - e.translation.x,
            floor.y - e.translation.y,
            floor.z,
        ),
    );
    assert!(passes("eraser_drawer", &b, &out));
    out.objects
        .iter_mut()
        .find(|o| o.name == "eraser")
        .unwrap()
        .speed = 0.2;
    assert!(!passes("eraser_drawer", &b, &out));
}

#[test]
fn flower_must_stand_in_the_vase() {
    let b = bodies("flower_vase");
    let mut out = still(&b);
    assert!(!passes("flower_vase", &b, &out));
    let m = motion(
        direction(&b, "flower", "stem"),
        -Vector3::z(),
        point(&b, "flower", "stem"),
        point(&b, "vase", "mouth") - Vector3::new(0.0, 0.0, 0.1),
    );
    move_by(&mut out, "flower", m);
    assert!(passes("flower_vase", &b, &out));
    move_by(
        &mut out,
        "vase",
        Isometry3::rotation(Vector3::new(1.2, 0.0, 0.0)),
    );
    assert!(!passes("flower_vase", &b, &out));
}

#[test]
fn glasses_must_rest_on_the_shelf() {
    let b = bodies("glasses_shelf");
    let mut out = still(&b);
    assert!(!passes("glasses_shelf", &b, &out));
    let lift =
        point(&b, "shelf", "top") + Vector3::new(0.0, 0.0, 0.03) - point(&b, "glasses", "lenses");
    move_by(
        &mut out,
        "glasses",
        Isometry3::from_parts(Translation3::from(lift), UnitQuaternion::identity()),
    );
    assert!(passes("glasses_shelf", &b, &out));
    out.held_at_end = Some("glasses".into());
    assert!(!passes("glasses_shelf", &b, &out));
}

fn spoon_in_cup(b: &[SynthBody], out: &mut SimOutcome, bowl_down: bool) {
    let to = if bowl_down {
        -Vector3::z()
    } else {
        Vector3::z()
    };
    let m = motion(
        direction(b, "spoon", "handle"),
        to,
        point(b, "spoon", "bowl"),
        point(b, "cup", "rim") - Vector3::new(0.0, 0.0, 0.07),
    );
    move_by(out, "spoon", m);
}

#[test]
fn spoon_must_rest_in_the_cup_bowl_down() {
    let b = bodies("spoon_cup");
    let mut out = still(&b);
    assert!(!passes("spoon_cup", &b, &out));
    spoon_in_cup(&b, &mut out, true);
    assert!(passes("spoon_cup", &b, &out));
    let mut out = still(&b);
    spoon_in_cup(&b, &mut out, false);
    assert!(!passes("spoon_cup", &b, &out));
}

#[test]
fn nuts_must_cross_the_line() {
    let b = bodies("sweep_nuts");
    let mut out = still(&b);
    assert!(!passes("sweep_nuts", &b, &out));
    for n in out.objects.iter_mut().filter(|o| o.piece.is_some()).take(5) {
        n.last = Isometry3::translation(0.0, 0.12, 0.0) * n.initial;
    }
    assert!(passes("sweep_nuts", &b, &out));
}

#[test]
fn coffee_needs_the_dripper_on_the_cup_and_the_pour() {
    let b = bodies("pour_over_coffee");
    let mut out = still(&b);
    let rim = point(&b, "cup", "rim");
    let foot = out.object("funnel").unwrap().initial.translation.vector;
    let on_cup = Isometry3::translation(rim.x - foot.x, rim.y - foot.y, rim.z - 0.08 - foot.z);
    move_by(&mut out, "funnel", on_cup);
    let mut shifted = b.clone();
    for p in shifted
        .iter_mut()
        .filter(|p| p.name == "funnel")
        .flat_map(|f| f.parts.iter_mut())
    {
        p.geometry = p.geometry.transformed(&on_cup);
    }
    // The pour happens over the moved funnel: trace poses say where it is.
    pour_frame(&shifted, &mut out, 60.0, Vector3::zeros());
    assert!(passes("pour_over_coffee", &b, &out));
    let mut out = still(&b);
    pour_frame(&b, &mut out, 60.0, Vector3::zeros());
    assert!(!passes("pour_over_coffee", &b, &out));
}

#[test]
fn romantic_table_needs_both_steps() {
    let b = bodies("romantic_table");
    let mut out = still(&b);
    let m = motion(
        direction(&b, "flower", "stem"),
        -Vector3::z(),
        point(&b, "flower", "stem"),
        point(&b, "vase", "mouth") - Vector3::new(0.0, 0.0, 0.1),
    );
    move_by(&mut out, "flower", m);
    assert!(!passes("romantic_table", &b, &out));
    spoon_in_cup(&b, &mut out, true);
    assert!(passes("romantic_table", &b, &out));
}

#[test]
fn an_arm_collision_fails_any_task() {
    let b = bodies("press_button");
    let mut out = still(&b);
    let i = out.index("button").unwrap();
    out.objects[i].link_travel_max = 0.01;
    assert!(passes("press_button", &b, &out));
    out.arm_collisions.push(ArmCollision {
        time: 1.0,
        link: "panda_link7".into(),
        other: "button".into(),
        depth: 0.004,
    });
    let v = judge("press_button", &b, &out);
    assert!(!v.success && v.reason.contains("panda_link7"), "{v:?}");
}
