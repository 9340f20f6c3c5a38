//! The mesh judge: a Panda whose collision meshes are written here, in
//! STL, OBJ and COLLADA, as closed tessellations of its capsules shrunk by
//! 3 mm (the real meshes may not be shipped; like them, these lie inside
//! the capsules in places). A goal whose finger is clear of the meshes but
//! inside the capsules is refused by the capsule judge and accepted, planned
//! and certified by the mesh judge; a goal where the meshes really touch,
//! and an obstacle wholly inside a link's mesh, are refused.

use copac::plan::bench::run_problem;
use copac::plan::PlanOptions;
use copac::robot::collision::{ExactChecker, World};
use copac::robot::geometry::Shape;
use copac::robot::{Judge, Robot};
use copac::scene::model::CollisionGeometry;
use nalgebra::{Point3, Vector3};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// How much smaller than the capsules the meshes are, metres.
const SHRINK: f64 = 0.003;

/// A closed, outward tessellation of a capsule from `a` to `b`.
fn capsule_triangles(a: Point3<f64>, b: Point3<f64>, r: f64) -> Vec<[Point3<f64>; 3]> {
    let (around, rings) = (32usize, 8usize);
    let axis = if (b - a).norm() > 1e-12 {
        (b - a).normalize()
    } else {
        Vector3::z()
    };
    let u = axis
        .cross(&if axis.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        })
        .normalize();
    let v = axis.cross(&u);
    // Latitude rows from the bottom pole to the top pole.
    let mut rows: Vec<(Point3<f64>, f64, f64)> = Vec::new(); // (centre, axial offset, radius)
    for k in 0..=rings {
        let phi =
            -std::f64::consts::FRAC_PI_2 + std::f64::consts::FRAC_PI_2 * k as f64 / rings as f64;
        let rho = if k == 0 { 0.0 } else { r * phi.cos() }; // one point at the pole
        rows.push((a, r * phi.sin(), rho));
    }
    for k in 0..=rings {
        let phi = std::f64::consts::FRAC_PI_2 * k as f64 / rings as f64;
        let rho = if k == rings { 0.0 } else { r * phi.cos() };
        rows.push((b, r * phi.sin(), rho));
    }
    let point = |row: usize, j: usize| {
        let (c, h, rho) = rows[row];
        let t = std::f64::consts::TAU * j as f64 / around as f64;
        c + axis * h + (u * t.cos() + v * t.sin()) * rho
    };
    let mut out = Vec::new();
    for row in 0..rows.len() - 1 {
        for j in 0..around {
            let (p00, p01) = (point(row, j), point(row, (j + 1) % around));
            let (p10, p11) = (point(row + 1, j), point(row + 1, (j + 1) % around));
            // Rows of radius 0 (the poles) give degenerate triangles, dropped on reading.
            out.push([p00, p01, p11]);
            out.push([p00, p11, p10]);
        }
    }
    out
}

fn stl(triangles: &[[Point3<f64>; 3]]) -> Vec<u8> {
    let mut bytes = vec![0u8; 80];
    bytes.extend((triangles.len() as u32).to_le_bytes());
    for t in triangles {
        bytes.extend([0u8; 12]);
        for p in t {
            for c in [p.x, p.y, p.z] {
                bytes.extend((c as f32).to_le_bytes());
            }
        }
        bytes.extend([0u8; 2]);
    }
    bytes
}

fn obj(triangles: &[[Point3<f64>; 3]]) -> String {
    let mut s = String::new();
    for (k, t) in triangles.iter().enumerate() {
        for p in t {
            writeln!(s, "v {:.9} {:.9} {:.9}", p.x, p.y, p.z).unwrap();
        }
        writeln!(s, "f {} {} {}", 3 * k + 1, 3 * k + 2, 3 * k + 3).unwrap();
    }
    s
}

/// COLLADA in millimetres, one polylist, placed by an identity node.
fn dae(triangles: &[[Point3<f64>; 3]]) -> String {
    let coords: Vec<String> = triangles
        .iter()
        .flatten()
        .map(|p| format!("{:.6} {:.6} {:.6}", p.x * 1e3, p.y * 1e3, p.z * 1e3))
        .collect();
    let n = coords.len();
    let idx: Vec<String> = (0..n).map(|i| i.to_string()).collect();
    format!(
        r##"<?xml version="1.0"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
<asset><unit meter="0.001"/><up_axis>Z_UP</up_axis></asset>
<library_geometries><geometry id="g"><mesh>
<source id="p"><float_array id="pa" count="{}">{}</float_array>
<technique_common><accessor source="#pa" count="{n}" stride="3"/></technique_common></source>
<vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
<polylist count="{}"><input semantic="VERTEX" source="#v" offset="0"/><vcount>{}</vcount><p>{}</p></polylist>
</mesh></geometry></library_geometries>
<library_visual_scenes><visual_scene id="s"><node id="n"><matrix>1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1</matrix><instance_geometry url="#g"/></node></visual_scene></library_visual_scenes>
<scene><instance_visual_scene url="#s"/></scene>
</COLLADA>"##,
        3 * n,
        coords.join(" "),
        triangles.len(),
        vec!["3"; triangles.len()].join(" "),
        idx.join(" ")
    )
}

/// Writes the mesh Panda into `dir`; returns the URDF's path.
fn write_mesh_panda(dir: &Path) -> PathBuf {
    let capsules = Robot::panda_mbm();
    let mut urdf = include_str!("../robots/panda_mbm.urdf").to_string();
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    for (k, link) in capsules.links().iter().enumerate() {
        let triangles: Vec<[Point3<f64>; 3]> = link
            .shapes
            .iter()
            .flat_map(|s| match s.shape {
                Shape::Capsule { a, b, radius } => {
                    capsule_triangles(s.pose * a, s.pose * b, radius - SHRINK)
                }
                ref other => panic!("{}: expected capsules, got {other:?}", link.name),
            })
            .collect();
        if triangles.is_empty() {
            continue;
        }
        let (file, bytes) = match k % 3 {
            0 => (format!("meshes/{}.stl", link.name), stl(&triangles)),
            1 => (
                format!("meshes/{}.obj", link.name),
                obj(&triangles).into_bytes(),
            ),
            _ => (
                format!("meshes/{}.dae", link.name),
                dae(&triangles).into_bytes(),
            ),
        };
        std::fs::write(dir.join(&file), bytes).unwrap();
        // This link's <collision> elements become the one mesh.
        let open = format!("<link name=\"{}\">", link.name);
        let start = urdf.find(&open).unwrap() + open.len();
        let end = start + urdf[start..].find("</link>").unwrap();
        urdf.replace_range(
            start..end,
            &format!("\n    <collision><geometry><mesh filename=\"package://panda/{file}\"/></geometry></collision>\n  "),
        );
    }
    let path = dir.join("panda_mesh.urdf");
    std::fs::write(&path, urdf).unwrap();
    std::fs::write(
        dir.join("panda_mesh.srdf"),
        include_str!("../robots/panda.srdf"),
    )
    .unwrap();
    path
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("copac-mesh-judge-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The goal: a hand pose above the table with the left finger's capsule.
const GOAL: [f64; 7] = [0.3, 0.4, -0.2, -2.0, 0.1, 2.4, 0.5];

/// The left finger's capsule at `q`: segment middle, axis direction, radius.
fn finger(robot: &Robot, q: &[f64]) -> (Point3<f64>, Vector3<f64>, f64) {
    let caps = robot.collision_capsules(q);
    let (a, b, r) = caps
        .iter()
        .copied()
        .filter(|c| (c.2 - 0.011).abs() < 1e-9)
        .next()
        .expect("a finger capsule");
    (nalgebra::center(&a, &b), (b - a).normalize(), r)
}

/// A 5 mm ball beside the finger, `inside` metres into its capsule, on the
/// side away from the other finger.
fn ball_beside_finger(robot: &Robot, inside: f64) -> CollisionGeometry {
    let (mid, axis, r) = finger(robot, &GOAL);
    let hand = robot.fk_tcp(&GOAL);
    let between = hand.rotation * Vector3::y(); // from the right finger to the left one
    let out = (between - axis * axis.dot(&between)).normalize();
    let radius = 0.005;
    CollisionGeometry::Sphere {
        center: mid + out * (r + radius - inside),
        radius,
    }
}

fn world_with(geometry: &CollisionGeometry) -> World {
    let mut world = World::new(0.0);
    world.add("ball", geometry);
    world
}

#[test]
fn meshes_judge_where_capsules_would_refuse() {
    let dir = temp_dir("exact");
    let urdf = write_mesh_panda(&dir);
    let capsules = Robot::panda_mbm();
    assert_eq!(capsules.judge(), Judge::Shapes);
    let mut judged = Robot::panda_mbm();
    let fits = judged
        .attach_judge_meshes(&Robot::from_urdf_file(&urdf).expect("mesh Panda loads"))
        .expect("same robot");
    assert_eq!(judged.judge(), Judge::Meshes);
    assert_eq!(fits.len(), 11, "{fits:?}");
    assert!(fits.iter().all(|f| f.protrusion < 1e-6), "{fits:?}");
    // A URDF with meshes is judged by them, planning on their hulls.
    let mut own = Robot::from_urdf_file(&urdf).unwrap();
    own.set_passive_joint("panda_finger_joint1", copac::robot::PANDA_FINGER_OPENING)
        .unwrap();
    assert_eq!(own.judge(), Judge::Meshes);
    assert!(
        ExactChecker::new(&own, &World::new(0.0)).is_free(&GOAL),
        "{:?}",
        ExactChecker::new(&own, &World::new(0.0)).contacts(&GOAL, 4)
    );

    // 1.5 mm into the capsule, so about 1.5 mm clear of the mesh.
    let grazing = world_with(&ball_beside_finger(&capsules, 0.0015));
    assert!(!ExactChecker::new(&capsules, &grazing).is_free(&GOAL));
    assert!(ExactChecker::new(&judged, &grazing).is_free(&GOAL));
    assert!(ExactChecker::new(&own, &grazing).is_free(&GOAL));
    // 4.5 mm in: 1.5 mm into the mesh.
    let touching = world_with(&ball_beside_finger(&capsules, 0.0045));
    let contacts = ExactChecker::new(&judged, &touching).contacts(&GOAL, 4);
    assert!(
        contacts
            .iter()
            .any(|c| c.a == "panda_leftfinger" || c.b == "panda_leftfinger"),
        "{contacts:?}"
    );
    assert!(!ExactChecker::new(&own, &touching).is_free(&GOAL));
    // A ball wholly inside the finger's mesh touches no triangle but collides.
    let (mid, _, _) = finger(&capsules, &GOAL);
    let nested = world_with(&CollisionGeometry::Sphere {
        center: mid,
        radius: 0.002,
    });
    assert!(!ExactChecker::new(&judged, &nested).is_free(&GOAL));
    assert!(!ExactChecker::new(&own, &nested).is_free(&GOAL));
    // Back to the shapes on request.
    judged.set_judge(Judge::Shapes).unwrap();
    assert!(!ExactChecker::new(&judged, &grazing).is_free(&GOAL));
    assert!(Robot::panda()
        .set_judge(Judge::Meshes)
        .unwrap_err()
        .contains("no collision meshes"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The ball as a MotionBenchMaker scene, and a request from a free start.
fn write_problem(dir: &Path, ball: &CollisionGeometry) -> (PathBuf, PathBuf) {
    let CollisionGeometry::Sphere { center: c, radius } = ball else {
        unreachable!()
    };
    let scene = format!(
        "world:\n  collision_objects:\n    - id: ball\n      primitive_poses:\n        - position: [{}, {}, {}]\n          orientation: [0, 0, 0, 1]\n      primitives:\n        - type: sphere\n          dimensions: [{radius}]\n",
        c.x, c.y, c.z
    );
    let joints: String = GOAL
        .iter()
        .enumerate()
        .map(|(i, v)| {
            format!(
                "      - joint_name: panda_joint{}\n        position: {v}\n",
                i + 1
            )
        })
        .collect();
    let request = format!(
        "start_state:\n  joint_state:\n    name: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7]\n    position: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]\ngoal_constraints:\n  - joint_constraints:\n{joints}"
    );
    let (s, r) = (dir.join("scene0001.yaml"), dir.join("request0001.yaml"));
    std::fs::write(&s, scene).unwrap();
    std::fs::write(&r, request).unwrap();
    (s, r)
}

#[test]
fn a_goal_clear_by_the_meshes_is_planned_and_certified() {
    let dir = temp_dir("plan");
    let urdf = write_mesh_panda(&dir);
    let capsules = Robot::panda_mbm();
    let mut judged = Robot::panda_mbm();
    judged
        .attach_judge_meshes(&Robot::from_urdf_file(&urdf).unwrap())
        .unwrap();
    let options = PlanOptions::default();

    let (scene, request) = write_problem(&dir, &ball_beside_finger(&capsules, 0.0015));
    let refused = run_problem(&capsules, &scene, &request, &options);
    assert!(!refused.solved);
    assert!(
        refused.error.as_deref().unwrap_or("").contains("Goal"),
        "{refused:?}"
    );
    let accepted = run_problem(&judged, &scene, &request, &options);
    assert!(accepted.solved, "{accepted:?}");

    let (scene, request) = write_problem(&dir, &ball_beside_finger(&capsules, 0.0045));
    let touching = run_problem(&judged, &scene, &request, &options);
    assert!(!touching.solved, "{touching:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
