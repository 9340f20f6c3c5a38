//! MoveIt planning-scene and motion-plan-request YAML (the MotionBenchMaker
//! format, see `mbm/README.md`).
//!
//! Scene: `world.collision_objects[]`, each with `primitives[]` (`box`
//! dimensions x y z, `cylinder` height radius, `sphere` radius) and
//! `primitive_poses[]` (position, orientation xyzw), optionally under an
//! object `pose`. Request: `start_state.joint_state` (names, positions) and
//! `goal_constraints[0].joint_constraints[]`.

use crate::robot::collision::World;
use crate::robot::Robot;
use crate::scene::model::CollisionGeometry;
use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use serde_yaml_ng::Value;

/// A joint-space problem.
#[derive(Clone, Debug, PartialEq)]
pub struct JointProblem {
    pub start: Vec<f64>,
    pub goal: Vec<f64>,
}

fn field<'a>(v: &'a Value, key: &str, at: &str) -> Result<&'a Value, String> {
    v.get(key).ok_or_else(|| format!("{at}: missing `{key}`"))
}

fn numbers(v: &Value, at: &str) -> Result<Vec<f64>, String> {
    v.as_sequence()
        .ok_or_else(|| format!("{at}: expected a list of numbers"))?
        .iter()
        .map(|x| {
            x.as_f64()
                .ok_or_else(|| format!("{at}: `{x:?}` is not a number"))
        })
        .collect()
}

fn pose(v: &Value, at: &str) -> Result<Isometry3<f64>, String> {
    let p = numbers(field(v, "position", at)?, &format!("{at}.position"))?;
    let o = numbers(field(v, "orientation", at)?, &format!("{at}.orientation"))?;
    let (&[x, y, z], &[qx, qy, qz, qw]) = (p.as_slice(), o.as_slice()) else {
        return Err(format!(
            "{at}: position needs 3 numbers and orientation 4 (x y z w)"
        ));
    };
    let q = Quaternion::new(qw, qx, qy, qz);
    if q.norm() < 1e-9 {
        return Err(format!("{at}: zero quaternion"));
    }
    Ok(Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_quaternion(q),
    ))
}

/// The obstacles of a planning scene, with `margin` (metres).
pub fn scene_world(text: &str, margin: f64) -> Result<World, String> {
    let doc: Value = serde_yaml_ng::from_str(text).map_err(|e| format!("not YAML: {e}"))?;
    let mut world = World::new(margin);
    let objects = doc
        .get("world")
        .and_then(|w| w.get("collision_objects"))
        .and_then(|o| o.as_sequence());
    for (i, object) in objects.into_iter().flatten().enumerate() {
        let name = object
            .get("id")
            .and_then(|s| s.as_str())
            .unwrap_or("object")
            .to_string();
        let at = format!("world.collision_objects[{i}] ({name})");
        let base = match object.get("pose") {
            Some(p) => pose(p, &format!("{at}.pose"))?,
            None => Isometry3::identity(),
        };
        let prims = object
            .get("primitives")
            .and_then(|p| p.as_sequence())
            .cloned()
            .unwrap_or_default();
        let poses = object
            .get("primitive_poses")
            .and_then(|p| p.as_sequence())
            .cloned()
            .unwrap_or_default();
        if prims.len() != poses.len() {
            return Err(format!(
                "{at}: {} primitives but {} primitive_poses",
                prims.len(),
                poses.len()
            ));
        }
        for (k, (prim, p)) in prims.iter().zip(&poses).enumerate() {
            let pat = format!("{at}.primitives[{k}]");
            let placed = base * pose(p, &format!("{at}.primitive_poses[{k}]"))?;
            let kind = prim
                .get("type")
                .and_then(|t| t.as_str())
                .ok_or_else(|| format!("{pat}: missing `type`"))?;
            let dims = numbers(
                field(prim, "dimensions", &pat)?,
                &format!("{pat}.dimensions"),
            )?;
            let geometry = match (kind, dims.as_slice()) {
                ("box", &[x, y, z]) => CollisionGeometry::Box { pose: placed, half_extents: Vector3::new(x, y, z) * 0.5 },
                ("cylinder", &[height, radius]) => CollisionGeometry::Cylinder { pose: placed, radius, half_height: height * 0.5 },
                ("sphere", &[radius, ..]) => CollisionGeometry::Sphere { center: Point3::from(placed.translation.vector), radius },
                (other, d) => return Err(format!("{pat}: unsupported primitive `{other}` with {} dimensions (box: 3, cylinder: 2, sphere: 1)", d.len())),
            };
            if dims.iter().any(|d| !(d.is_finite() && *d > 0.0)) {
                return Err(format!("{pat}: dimensions must be positive"));
            }
            world.add(&name, &geometry);
        }
    }
    Ok(world)
}

/// Start and goal of a motion-plan request, ordered as the robot's joints.
pub fn request_problem(text: &str, robot: &Robot) -> Result<JointProblem, String> {
    let doc: Value = serde_yaml_ng::from_str(text).map_err(|e| format!("not YAML: {e}"))?;
    let js = field(
        field(&doc, "start_state", "request")?,
        "joint_state",
        "start_state",
    )?;
    let names: Vec<String> = field(js, "name", "start_state.joint_state")?
        .as_sequence()
        .ok_or("start_state.joint_state.name: expected a list")?
        .iter()
        .map(|n| {
            n.as_str()
                .map(str::to_string)
                .ok_or("start_state.joint_state.name: expected strings".to_string())
        })
        .collect::<Result<_, _>>()?;
    let positions = numbers(
        field(js, "position", "start_state.joint_state")?,
        "start_state.joint_state.position",
    )?;
    let lookup = |joint: &str| {
        names
            .iter()
            .position(|n| n == joint)
            .and_then(|i| positions.get(i).copied())
    };
    let start = robot
        .joint_names()
        .iter()
        .map(|j| lookup(j).ok_or_else(|| format!("start_state lacks joint {j}")))
        .collect::<Result<Vec<_>, _>>()?;
    let constraints = field(&doc, "goal_constraints", "request")?
        .as_sequence()
        .and_then(|g| g.first())
        .and_then(|g| g.get("joint_constraints"))
        .and_then(|c| c.as_sequence())
        .ok_or("goal_constraints[0].joint_constraints: missing")?;
    let goal = robot
        .joint_names()
        .iter()
        .map(|j| {
            constraints
                .iter()
                .find(|c| c.get("joint_name").and_then(|n| n.as_str()) == Some(j))
                .and_then(|c| c.get("position"))
                .and_then(|p| p.as_f64())
                .ok_or_else(|| format!("goal_constraints[0] lacks joint {j}"))
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(JointProblem { start, goal })
}
