//! Checking against a scene: names resolve to the scene's objects, parts and
//! marks (with did-you-mean), views must fit the part kind, marks get their
//! rigidity from the scene, and every example checks clean against a scene
//! with the TASKS.md names.

use copac::check::hir::{Expr, PointAnchor};
use copac::check::{check, load};
use copac::diag::{render_text, Severity};
use copac::scene::model::*;
use nalgebra::{Isometry3, Point3, Unit, Vector3};

#[derive(Clone, Copy)]
enum K {
    V,
    S,
}

fn part(name: &str, kind: K, mark: Option<u32>, at: [f64; 3]) -> Part {
    let p = Point3::new(at[0], at[1], at[2]);
    Part {
        name: name.into(),
        mark,
        geometry: match kind {
            K::V => PartGeometry::Vector {
                tail: p,
                head: p + Vector3::new(0.1, 0.0, 0.0),
            },
            K::S => PartGeometry::Surface {
                center: p,
                normal: Unit::new_normalize(Vector3::z()),
            },
        },
    }
}

/// A scene with the given `object.part` kinds, holding `held`.
fn scene(parts: &[(&str, &str, K)], held: Option<(&str, &str)>) -> Scene {
    let mut objects: Vec<Object> = Vec::new();
    for (i, (o, p, k)) in parts.iter().enumerate() {
        let part = part(
            p,
            *k,
            Some(i as u32 + 1),
            [0.4 + 0.01 * i as f64, 0.0, 0.05],
        );
        match objects.iter_mut().find(|x| x.name == *o) {
            Some(obj) => obj.parts.push(part),
            None => objects.push(Object {
                name: o.to_string(),
                mark: None,
                parts: vec![part],
                collision: vec![],
            }),
        }
    }
    Scene {
        frame: "panda_link0".into(),
        table: Plane {
            point: Point3::origin(),
            normal: Unit::new_normalize(Vector3::z()),
        },
        objects,
        robot: RobotState {
            tcp: Isometry3::identity(),
            gripper: GripperState::Closed,
            joints: None,
        },
        held: held.map(|(o, p)| Held {
            object: o.into(),
            part: p.into(),
            tcp: Isometry3::identity(),
        }),
    }
}

/// The TASKS.md scene of each example.
fn task_scene(stem: &str) -> Scene {
    use K::*;
    let (parts, held): (&[(&str, &str, K)], (&str, &str)) = match stem {
        "hammer_nail" => (
            &[
                ("hammer", "handle", V),
                ("hammer", "face", S),
                ("nail", "head", S),
            ],
            ("hammer", "handle"),
        ),
        "find_scissors" => (
            &[
                ("scissors", "handle", S),
                ("scissors", "blades", V),
                ("book", "cover", S),
            ],
            ("scissors", "handle"),
        ),
        "press_button" => (
            &[("stick", "shaft", V), ("button", "top", S)],
            ("stick", "shaft"),
        ),
        "open_drawer" => (
            &[("drawer", "handle", V), ("drawer", "front", S)],
            ("drawer", "handle"),
        ),
        "pour_water" => (
            &[
                ("kettle", "handle", V),
                ("kettle", "spout", V),
                ("funnel", "mouth", S),
            ],
            ("kettle", "handle"),
        ),
        "eraser_drawer" => (
            &[
                ("eraser", "cover", S),
                ("eraser", "body", S),
                ("drawer", "interior", S),
            ],
            ("eraser", "cover"),
        ),
        "flower_vase" => (
            &[
                ("flower", "stem", V),
                ("flower", "petals", S),
                ("vase", "mouth", S),
            ],
            ("flower", "stem"),
        ),
        "glasses_shelf" => (
            &[
                ("glasses", "frame", V),
                ("glasses", "lenses", S),
                ("shelf", "top", S),
            ],
            ("glasses", "frame"),
        ),
        "spoon_cup" => (
            &[
                ("spoon", "handle", V),
                ("spoon", "bowl", S),
                ("cup", "rim", S),
            ],
            ("spoon", "handle"),
        ),
        "sweep_nuts" => (
            &[
                ("rasp", "handle", V),
                ("rasp", "blade", V),
                ("nuts", "pile", S),
                ("brush", "handle", V),
            ],
            ("rasp", "handle"),
        ),
        other => panic!("no scene for {other}"),
    };
    scene(parts, Some(held))
}

/// The ten TASKS.md stems.
const STEMS: &[&str] = copac::synth::TASKS;

#[test]
fn examples_check_clean_against_their_scenes() {
    for stem in STEMS {
        let path = format!("{}/examples/{stem}.copa", env!("CARGO_MANIFEST_DIR"));
        let source = std::fs::read_to_string(&path).expect("example");
        let s = task_scene(stem);
        let checked = check(&source, Some(&s));
        assert!(
            checked.diagnostics.is_empty(),
            "{stem}:\n{}",
            render_text(stem, &source, &checked.diagnostics)
        );
        let program = checked.program.expect("program");
        // With a scene, the generic views resolve to concrete ones.
        assert!(!program.exprs.iter().any(|e| matches!(
            e,
            Expr::PartPoint {
                anchor: PointAnchor::Point,
                ..
            }
        )));
    }
}

fn spoon_scene() -> Scene {
    scene(
        &[
            ("spoon", "handle", K::V),
            ("spoon", "bowl", K::S),
            ("cup", "rim", K::S),
        ],
        Some(("spoon", "handle")),
    )
}

fn diagnostics(source: &str) -> String {
    let s = spoon_scene();
    let checked = check(source, Some(&s));
    render_text("scene.copa", source, &checked.diagnostics)
}

const HEAD: &str = "copa 1\ntask \"t\"\ngrasp spoon.handle\npose p {\n";

#[test]
fn scene_names_are_checked_with_did_you_mean() {
    let out = diagnostics(&format!("{HEAD}  require directly_above(spoon.handle.head, cupp.rim.center, 5 cm)\n  require directly_above(spoon.handle.head, cup.rimm.center, 5 cm)\n  require points_down(spoon.handle.normal)\n}}\n"));
    insta::assert_snapshot!(out);
}

#[test]
fn marks_resolve_through_the_scene() {
    let s = spoon_scene();
    // Marks are numbered in scene order: #1 spoon.handle, #2 spoon.bowl, #3 cup.rim.
    let ok = "copa 1\ntask \"t\"\ngrasp #1\npose p {\n  require directly_above(#1.point, #3.point, 5 cm)\n  require collinear_opposite(#1, #3)\n}\n";
    let checked = check(ok, Some(&s));
    assert!(checked.diagnostics.is_empty(), "{:#?}", checked.diagnostics);
    let program = checked.program.expect("program");
    assert!(program.exprs.iter().any(|e| matches!(
        e,
        Expr::PartPoint {
            anchor: PointAnchor::Head,
            ..
        }
    )));
    let bad = "copa 1\ntask \"t\"\ngrasp #1\npose p {\n  require above_table(#3.point, 5 cm)\n  require above_table(#9.point, 5 cm)\n  require points_down(#1.normal)\n}\n";
    let checked = check(bad, Some(&s));
    insta::assert_snapshot!(render_text("marks.copa", bad, &checked.diagnostics));
    // Without a scene, the same marks are shape-checked only.
    let unchecked = check(
        bad.replace("#9", "#3")
            .replace("#1.normal", "#1.axis")
            .as_str(),
        None,
    );
    assert!(unchecked.program.is_some(), "{:#?}", unchecked.diagnostics);
}

#[test]
fn a_grasp_other_than_the_scenes_is_a_warning() {
    let s = spoon_scene();
    let src = "copa 1\ntask \"t\"\ngrasp cup.rim\npose p {\n  require above_table(cup.rim.center, 5 cm)\n}\n";
    let checked = check(src, Some(&s));
    let sev: Vec<Severity> = checked.diagnostics.iter().map(|d| d.severity).collect();
    assert_eq!(sev, [Severity::Warning], "{:#?}", checked.diagnostics);
    assert!(checked.program.is_some());
}

#[test]
fn a_copa_response_takes_the_grasp_from_the_scene() {
    let s = spoon_scene();
    let text = "<Start Constraint>\n1. Vector 1 is pointing downward.\n2. The target position of Point 1 is 5 cm along Vector 3 from Point 3's current position.\n<End Constraint>\n<Start Subsequent Actions>\n1. Move vertically down 7 cm.\n2. Open the gripper.\n<End Subsequent Actions>\n";
    let loaded = load("r.txt", text, Some(&s));
    assert!(loaded.diagnostics.is_empty(), "{:#?}", loaded.diagnostics);
    assert!(loaded.copa.contains("grasp spoon.handle"));
    let program = loaded.program.expect("program");
    assert_eq!(program.steps[0].poses[0].then.len(), 2);
    // Spans of the program point into the response.
    for c in &program.constraints {
        assert!(
            text[c.span.clone()].starts_with("Vector 1")
                || text[c.span.clone()].starts_with("The target")
        );
    }
}
