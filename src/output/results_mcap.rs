//! Results out: an MCAP a user opens in Foxglove (JSON channels, plus the
//! trajectory as a ROS 2 message).
//!
//! Channels:
//! - `/copac/cloud` — `foxglove.PointCloud` of the fused cloud (x, y, z
//!   float32 in m; label float32; red, green, blue, alpha uint8);
//! - `/copac/parts` — `foxglove.SceneUpdate`: each vector part an arrow
//!   tail→head, each surface a sphere at its center and a 5 cm arrow along
//!   its normal, each with a text label `object.part #mark`;
//! - `/copac/solved` — `foxglove.FrameTransforms`: one frame per solved
//!   pose, `solved/<name>` in the base frame;
//! - `/tf` — `foxglove.FrameTransforms`: every robot link per time sample
//!   (the robot moving, computed by the caller's forward kinematics);
//! - `/copac/trajectory` — `trajectory_msgs/msg/JointTrajectory` (CDR): the
//!   waypoints;
//! - `/copac/trajectory/samples` — the same type, every 1 kHz sample (for a
//!   controller that streams positions).

use super::ros2::write_trajectory;
use crate::plan::trajectory::JointTrajectory;
use crate::scene::error::SceneError;
use crate::scene::model::{PartGeometry, Scene};
use crate::sensor::mcap::foxglove::{encode_frame_transforms, frame_transform_value};
use crate::sensor::mcap::messages::FrameTransform;
use crate::sensor::mcap::writer::McapOut;
use crate::sensor::observation::{CloudPoint, Observation};
use base64::Engine;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use serde_json::{json, Value};

/// Everything a results file can show; empty parts are left out.
#[derive(Clone, Debug, Default)]
pub struct Results<'a> {
    pub scene: Option<&'a Scene>,
    /// Fused cloud points and, per point, an RGB colour.
    pub cloud: Vec<(CloudPoint, [u8; 3])>,
    /// Named solved poses in the base frame (e.g. each waypoint's TCP).
    pub solved: Vec<(String, Isometry3<f64>)>,
    /// Robot link poses in the base frame per time (s from the start).
    pub links: Vec<(f64, Vec<(String, Isometry3<f64>)>)>,
    pub trajectory: Option<&'a JointTrajectory>,
}

/// Start time of a results file, ns (any fixed epoch works in Foxglove).
const T0: u64 = 1_700_000_000_000_000_000;

fn pose_json(iso: &Isometry3<f64>) -> Value {
    let q = iso.rotation.quaternion();
    json!({"position": {"x": iso.translation.x, "y": iso.translation.y, "z": iso.translation.z},
           "orientation": {"x": q.i, "y": q.j, "z": q.k, "w": q.w}})
}

fn stamp(ns: u64) -> Value {
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

/// Pose at `from` whose +x axis points along `dir` (Foxglove arrows).
fn arrow_pose(from: &Point3<f64>, dir: &Vector3<f64>) -> Isometry3<f64> {
    let rot = UnitQuaternion::rotation_between(&Vector3::x(), dir).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
    });
    Isometry3::from_parts(Translation3::from(from.coords), rot)
}

fn color(c: [f64; 4]) -> Value {
    json!({"r": c[0], "g": c[1], "b": c[2], "a": c[3]})
}

/// The `foxglove.PointCloud` message of a cloud.
pub fn point_cloud_json(frame: &str, cloud: &[(CloudPoint, [u8; 3])]) -> Value {
    let mut data = Vec::with_capacity(cloud.len() * 20);
    for (p, rgb) in cloud {
        for v in [p.position.x, p.position.y, p.position.z, p.label as f64] {
            data.extend_from_slice(&(v as f32).to_le_bytes());
        }
        data.extend_from_slice(&[rgb[0], rgb[1], rgb[2], 255]);
    }
    let field =
        |name: &str, offset: u32, ty: u32| json!({"name": name, "offset": offset, "type": ty});
    json!({
        "timestamp": stamp(T0), "frame_id": frame, "pose": pose_json(&Isometry3::identity()), "point_stride": 20,
        "fields": [field("x", 0, 7), field("y", 4, 7), field("z", 8, 7), field("label", 12, 7),
                   field("red", 16, 1), field("green", 17, 1), field("blue", 18, 1), field("alpha", 19, 1)],
        "data": base64::engine::general_purpose::STANDARD.encode(&data),
    })
}

/// The `foxglove.SceneUpdate` drawing every modeled part.
pub fn parts_scene_update(scene: &Scene) -> Value {
    let mut entities = Vec::new();
    for o in &scene.objects {
        for p in &o.parts {
            let label = match p.mark {
                Some(m) => format!("{}.{} #{m}", o.name, p.name),
                None => format!("{}.{}", o.name, p.name),
            };
            let text = |at: &Point3<f64>| json!({"pose": pose_json(&Isometry3::from_parts(Translation3::from(at.coords + Vector3::new(0.0, 0.0, 0.02)), UnitQuaternion::identity())), "billboard": true, "font_size": 14.0, "scale_invariant": true, "color": color([1.0, 1.0, 1.0, 1.0]), "text": label});
            let (arrows, spheres, texts) = match &p.geometry {
                PartGeometry::Vector { tail, head } => {
                    let d = head - tail;
                    let len = d.norm();
                    let arrow = json!({"pose": pose_json(&arrow_pose(tail, &d)), "shaft_length": (len * 0.8).max(1e-4), "shaft_diameter": 0.008, "head_length": (len * 0.2).max(1e-4), "head_diameter": 0.02, "color": color([1.0, 0.8, 0.1, 1.0])});
                    (vec![arrow], vec![], vec![text(head)])
                }
                PartGeometry::Surface { center, normal } => {
                    let arrow = json!({"pose": pose_json(&arrow_pose(center, normal)), "shaft_length": 0.04, "shaft_diameter": 0.006, "head_length": 0.01, "head_diameter": 0.015, "color": color([0.2, 0.8, 1.0, 1.0])});
                    let sphere = json!({"pose": pose_json(&arrow_pose(center, normal)), "size": {"x": 0.012, "y": 0.012, "z": 0.012}, "color": color([0.2, 0.8, 1.0, 1.0])});
                    (vec![arrow], vec![sphere], vec![text(center)])
                }
            };
            entities.push(json!({
                "timestamp": stamp(T0), "frame_id": scene.frame, "id": format!("{}.{}", o.name, p.name),
                "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": false, "metadata": [],
                "arrows": arrows, "cubes": [], "spheres": spheres, "cylinders": [], "lines": [],
                "triangles": [], "texts": texts, "models": [],
            }));
        }
    }
    json!({"deletions": [], "entities": entities})
}

/// The fused cloud of an observation, coloured from its RGB images.
pub fn coloured_cloud(obs: &Observation, stride: usize) -> Vec<(CloudPoint, [u8; 3])> {
    let mut out = Vec::new();
    for (vi, v) in obs.views.iter().enumerate() {
        let (Some(depth), w) = (&v.depth, v.camera.width as usize) else {
            continue;
        };
        for (i, &d) in depth.data.iter().enumerate().step_by(stride.max(1)) {
            if !(d.is_finite() && d > 0.0) {
                continue;
            }
            let rgb = v
                .rgb
                .as_ref()
                .and_then(|c| c.data.get(i * 3..i * 3 + 3))
                .map_or([200, 200, 200], |p| [p[0], p[1], p[2]]);
            let label = v.label_at(i);
            let position =
                v.camera
                    .back_project((i % w) as f64 + 0.5, (i / w) as f64 + 0.5, d as f64);
            out.push((
                CloudPoint {
                    position,
                    normal: None,
                    label,
                    view: vi as u16,
                },
                rgb,
            ));
        }
    }
    out
}

/// The results file's bytes.
pub fn write_results(frame: &str, r: &Results) -> Result<Vec<u8>, SceneError> {
    let mut out = McapOut::new("")?;
    if !r.cloud.is_empty() {
        let ch = out.json_channel(
            "/copac/cloud",
            "foxglove.PointCloud",
            &[
                "timestamp",
                "frame_id",
                "pose",
                "point_stride",
                "fields",
                "data",
            ],
        )?;
        out.write(
            ch,
            T0,
            point_cloud_json(frame, &r.cloud).to_string().as_bytes(),
        )?;
    }
    if let Some(scene) = r.scene {
        let ch = out.json_channel(
            "/copac/parts",
            "foxglove.SceneUpdate",
            &["deletions", "entities"],
        )?;
        out.write(ch, T0, parts_scene_update(scene).to_string().as_bytes())?;
    }
    if !r.solved.is_empty() {
        let ch = out.json_channel("/copac/solved", "foxglove.FrameTransforms", &["transforms"])?;
        let tfs: Vec<FrameTransform> = r
            .solved
            .iter()
            .map(|(n, p)| FrameTransform::from_isometry(frame, &format!("solved/{n}"), p))
            .collect();
        out.write(ch, T0, &encode_frame_transforms(&tfs, T0))?;
    }
    if !r.links.is_empty() {
        let ch = out.json_channel("/tf", "foxglove.FrameTransforms", &["transforms"])?;
        for (t, links) in &r.links {
            if !t.is_finite() || *t < 0.0 {
                return Err(SceneError::invalid(format!(
                    "robot link sample at t = {t} s: times must be finite and ≥ 0"
                )));
            }
            let ns = T0 + (t * 1e9).round() as u64;
            let tfs: Vec<Value> = links
                .iter()
                .map(|(n, p)| {
                    frame_transform_value(&FrameTransform::from_isometry(frame, n, p), ns)
                })
                .collect();
            out.write(ch, ns, json!({"transforms": tfs}).to_string().as_bytes())?;
        }
    }
    if let Some(traj) = r.trajectory {
        let topics = ("/copac/trajectory", "/copac/trajectory/samples");
        write_trajectory(&mut out, topics, traj, frame, T0)?;
    }
    out.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::trajectory::TrajectoryPoint;
    use crate::scene::model::{GripperState, Object, Part, Plane, RobotState};
    use crate::sensor::mcap::reader::Recording;

    #[test]
    fn results_file_has_every_channel() {
        let scene = Scene {
            frame: "panda_link0".into(),
            table: Plane {
                point: Point3::origin(),
                normal: Vector3::z_axis(),
            },
            objects: vec![Object {
                name: "stick".into(),
                mark: Some(1),
                parts: vec![Part {
                    name: "shaft".into(),
                    mark: Some(2),
                    geometry: PartGeometry::Vector {
                        tail: Point3::new(0.4, 0.0, 0.01),
                        head: Point3::new(0.6, 0.0, 0.01),
                    },
                }],
                collision: vec![],
            }],
            robot: RobotState {
                tcp: Isometry3::identity(),
                gripper: GripperState::Open,
                joints: None,
            },
            held: None,
        };
        let point = |time: f64| TrajectoryPoint {
            time,
            positions: vec![0.1],
            velocities: vec![0.0],
            accelerations: vec![0.0],
        };
        let traj = JointTrajectory {
            joint_names: vec!["panda_joint1".into()],
            control_period: 0.001,
            points: vec![point(1.5)],
            samples: vec![point(0.0), point(0.001)],
        };
        let cp = CloudPoint {
            position: Point3::new(0.5, 0.0, 0.0),
            normal: None,
            label: 2,
            view: 0,
        };
        let bytes = write_results(
            "panda_link0",
            &Results {
                scene: Some(&scene),
                cloud: vec![(cp, [1, 2, 3])],
                solved: vec![("tcp_0".into(), Isometry3::identity())],
                links: vec![
                    (0.0, vec![("panda_link1".into(), Isometry3::identity())]),
                    (
                        0.5,
                        vec![("panda_link1".into(), Isometry3::translation(0.0, 0.0, 0.1))],
                    ),
                ],
                trajectory: Some(&traj),
            },
        )
        .unwrap();
        let rec = Recording::from_bytes(&bytes, std::path::Path::new("mem")).unwrap();
        let topics: Vec<&str> = rec.topics.keys().map(String::as_str).collect();
        assert_eq!(
            topics,
            [
                "/copac/cloud",
                "/copac/parts",
                "/copac/solved",
                "/copac/trajectory",
                "/copac/trajectory/samples",
                "/tf"
            ]
        );
        assert_eq!(rec.topics["/tf"].count, 2);
        assert_eq!(rec.transforms.len(), 3, "solved + two link samples");
        let parts: Value = serde_json::from_slice(&rec.topics["/copac/parts"].data).unwrap();
        assert!(
            (parts["entities"][0]["arrows"][0]["shaft_length"]
                .as_f64()
                .unwrap()
                - 0.16)
                .abs()
                < 1e-9
        );
        let cloud: Value = serde_json::from_slice(&rec.topics["/copac/cloud"].data).unwrap();
        let data = base64::engine::general_purpose::STANDARD
            .decode(cloud["data"].as_str().unwrap())
            .unwrap();
        assert_eq!(data.len(), 20);
        assert_eq!(
            f32::from_le_bytes([data[0], data[1], data[2], data[3]]),
            0.5
        );
    }
}
