//! Synthetic RGB-D scenes of the ten paper tasks (examples/TASKS.md).
//!
//! [`generate`] builds the task's procedural objects ([`objects`]), places
//! them at random per seed on the table (x ∈ [0.36, 0.7] m, |y| ≤ 0.26 m,
//! no overlaps, vector heads pointing away from the robot), adds the Panda
//! at its ready pose, and renders two calibrated virtual D435 colour
//! cameras (640×480, fx = fy = 615 px) with a depth model of
//! [`depth_noise`] (realistic by default, [`generate_with`] chooses).
//! The result is an [`Observation`] (noisy depth, exact label images),
//! the ground-truth [`Scene`], and [`bag::write_observation`] turns it into
//! a real ROS 2 bag.

pub mod bag;
pub mod builder;
pub mod depth_noise;
pub mod depth_stats;
pub mod fields;
pub mod objects;
pub mod panda;
pub mod render;
pub mod shapes;

use crate::perception::arm::panda_capsules_from_frames;
use crate::perception::rng::Rng;
use crate::scene::error::SceneError;
use crate::scene::model::{
    CollisionGeometry, GripperState, Object, Part, PartGeometry, Plane, RobotState, Scene,
};
use crate::sensor::camera::PinholeCamera;
use crate::sensor::observation::{CameraView, LabelEntry, LabelMap, Observation};
pub use depth_noise::DepthNoise;
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use objects::{Labels, ObjectSpec};
use shapes::{Primitive, Solid};

/// The ten task stems of examples/TASKS.md.
pub const TASKS: &[&str] = &[
    "hammer_nail",
    "find_scissors",
    "press_button",
    "open_drawer",
    "pour_water",
    "eraser_drawer",
    "flower_vase",
    "glasses_shelf",
    "spoon_cup",
    "sweep_nuts",
];

/// A generated scene.
#[derive(Clone, Debug)]
pub struct SynthOutput {
    pub task: String,
    pub seed: u64,
    pub observation: Observation,
    /// True geometry (parts, table z = 0, robot at the ready pose).
    pub ground_truth: Scene,
    /// Ground-truth robot pixels per view.
    pub arm_masks: Vec<Vec<bool>>,
    /// Robot link poses in the base frame (published on /tf).
    pub links: Vec<(String, Isometry3<f64>)>,
    /// Everything rendered (objects and the arm), base frame.
    pub primitives: Vec<Primitive>,
    /// The objects one by one, for the simulator.
    pub bodies: Vec<SynthBody>,
}

/// One object as a physics simulation needs it: where it was placed, its
/// primitives and its parts, in the base frame.
#[derive(Clone, Debug)]
pub struct SynthBody {
    pub name: String,
    pub pose: Isometry3<f64>,
    pub primitives: Vec<Primitive>,
    pub parts: Vec<BodyPart>,
}

/// A named part of a [`SynthBody`].
#[derive(Clone, Debug)]
pub struct BodyPart {
    pub name: String,
    /// True when the part rides on the object's moving primitives.
    pub moving: bool,
    pub geometry: PartGeometry,
}

impl SynthOutput {
    /// The scene as a ROS 2 bag (with ground truth on /copac/ground_truth).
    pub fn to_ros2_bag(&self) -> Result<Vec<u8>, SceneError> {
        self.to_mcap(bag::Flavor::Ros2)
    }

    pub fn to_mcap(&self, flavor: bag::Flavor) -> Result<Vec<u8>, SceneError> {
        let extras = bag::Extras {
            links: self.links.clone(),
            ground_truth: serde_json::to_string(&self.ground_truth).ok(),
        };
        bag::write_observation(&self.observation, &extras, flavor)
    }
}

/// A camera at `eye` looking at `target` (optical frame: z forward, y down).
pub fn look_at(name: &str, eye: Point3<f64>, target: Point3<f64>) -> PinholeCamera {
    let f = (target - eye).normalize();
    let r = f.cross(&Vector3::z()).normalize();
    let d = f.cross(&r);
    let rot = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[r, d, f]));
    PinholeCamera {
        name: name.into(),
        width: 640,
        height: 480,
        fx: 615.0,
        fy: 615.0,
        cx: 319.5,
        cy: 239.5,
        base_from_camera: Isometry3::from_parts(
            Translation3::from(eye.coords),
            UnitQuaternion::from_rotation_matrix(&rot),
        ),
    }
}

/// The two D435s: left and right of the workspace, looking down at it.
pub fn cameras(rng: &mut Rng) -> Vec<PinholeCamera> {
    let mut j = || {
        Vector3::new(
            rng.range(-0.02, 0.02),
            rng.range(-0.02, 0.02),
            rng.range(-0.02, 0.02),
        )
    };
    let target = Point3::new(0.53, 0.0, 0.0);
    vec![
        look_at(
            "/camera/camera/color/image_raw",
            Point3::new(0.08, -0.48, 0.66) + j(),
            target,
        ),
        look_at(
            "/camera2/camera2/color/image_raw",
            Point3::new(0.08, 0.48, 0.66) + j(),
            target,
        ),
    ]
}

fn task_objects(task: &str, l: &mut Labels) -> Result<Vec<ObjectSpec>, SceneError> {
    use objects::*;
    Ok(match task {
        "hammer_nail" => [vec![hammer(l, 1.0)], nail(l)].concat(),
        "find_scissors" => vec![scissors(l), book(l)],
        "press_button" => vec![stick(l), button(l)],
        "open_drawer" => vec![drawer(l, false)],
        "pour_water" => vec![kettle(l), funnel(l)],
        "eraser_drawer" => vec![drawer(l, true), eraser(l)],
        "flower_vase" => vec![flower(l), vase(l)],
        "glasses_shelf" => vec![shelf(l), glasses(l)],
        "spoon_cup" => vec![spoon(l), cup(l)],
        "sweep_nuts" => vec![rasp(l), nuts(l), brush(l)],
        // The paper's long-horizon demos: several grasp steps on one table.
        "pour_over_coffee" => vec![kettle(l), funnel(l), cup(l)],
        "romantic_table" => vec![flower(l), vase(l), spoon(l), cup(l)],
        // Not a paper task: ten parts on one table, for benchmarks.
        "clutter" => vec![spoon(l), cup(l), rasp(l), brush(l), eraser(l), vase(l)],
        other => {
            let close = TASKS
                .iter()
                .min_by_key(|t| strsim::levenshtein(t, other))
                .copied()
                .unwrap_or("");
            return Err(SceneError::invalid(format!(
                "unknown task `{other}` (did you mean `{close}`?); tasks: {}",
                TASKS.join(", ")
            )));
        }
    })
}

/// Random table poses for the specs; restarts when a layout jams.
fn place(specs: &[ObjectSpec], rng: &mut Rng) -> Result<Vec<Isometry3<f64>>, SceneError> {
    let mut last = None;
    for _ in 0..100 {
        match place_once(specs, rng) {
            Ok(p) => return Ok(p),
            Err(e) => last = Some(e),
        }
    }
    Err(last.unwrap_or_else(|| SceneError::invalid("cannot place the objects")))
}

/// One attempt: yaw about z, then translation, object by object.
fn place_once(specs: &[ObjectSpec], rng: &mut Rng) -> Result<Vec<Isometry3<f64>>, SceneError> {
    let mut poses: Vec<Isometry3<f64>> = Vec::new();
    for (k, s) in specs.iter().enumerate() {
        if s.footprint == 0.0 {
            // Stacked on the previous object (the nail on its block).
            poses.push(poses.last().copied().unwrap_or_else(Isometry3::identity));
            continue;
        }
        let mut placed = None;
        for _ in 0..300 {
            let (x, y) = (rng.range(0.36, 0.7), rng.range(-0.26, 0.26));
            if y.abs() < s.min_abs_y || x < s.min_x {
                continue;
            }
            let clear = poses.iter().zip(specs).all(|(p, o)| {
                let d = (p.translation.vector.xy() - Vector3::new(x, y, 0.0).xy()).norm();
                o.footprint == 0.0 || d > o.footprint + s.footprint + 0.03
            });
            if !clear {
                continue;
            }
            let yaw = match (s.fixed_yaw, s.head_yaw) {
                (Some(yaw), _) => yaw + rng.range(-0.05, 0.05),
                (None, Some((min, max))) => {
                    let side = if rng.f64() < 0.5 { -1.0 } else { 1.0 };
                    y.atan2(x) + side * rng.range(min, max)
                }
                (None, None) => rng.range(-std::f64::consts::PI, std::f64::consts::PI),
            };
            placed = Some(Isometry3::from_parts(
                Translation3::new(x, y, 0.0),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
            ));
            break;
        }
        poses.push(placed.ok_or_else(|| {
            SceneError::invalid(format!("cannot place object {k} without overlap"))
        })?);
    }
    Ok(poses)
}

fn collision_of(p: &Primitive) -> Option<CollisionGeometry> {
    match &p.solid {
        Solid::Box { half } => Some(CollisionGeometry::Box {
            pose: p.pose,
            half_extents: *half,
        }),
        Solid::Cylinder {
            radius,
            half_height,
        } => Some(CollisionGeometry::Cylinder {
            pose: p.pose,
            radius: *radius,
            half_height: *half_height,
        }),
        Solid::Tube {
            outer, half_height, ..
        } => Some(CollisionGeometry::Cylinder {
            pose: p.pose,
            radius: *outer,
            half_height: *half_height,
        }),
        Solid::Capsule { .. } => None,
    }
}

fn transformed(p: &Primitive, pose: &Isometry3<f64>) -> Primitive {
    let mut q = p.clone();
    q.pose = pose * p.pose;
    q
}

/// Generates the scene of `task` for `seed` with the default (realistic)
/// depth model.
pub fn generate(task: &str, seed: u64) -> Result<SynthOutput, SceneError> {
    generate_with(task, seed, DepthNoise::default())
}

/// Generates the scene of `task` for `seed`, its depth rendered with
/// `noise`. Everything but the depth images is the same for every model.
pub fn generate_with(task: &str, seed: u64, noise: DepthNoise) -> Result<SynthOutput, SceneError> {
    let mut rng = Rng::new(seed.wrapping_mul(0x2545_F491_4F6C_DD1D) ^ task.len() as u64);
    let cams = cameras(&mut rng);
    let mut labels = Labels(0);
    let mut specs = task_objects(task, &mut labels)?;
    let n_distractors = 1 + rng.below(2);
    for k in 0..n_distractors {
        specs.push(objects::distractor(&mut labels, rng.below(3) + k));
    }
    // Distractor names must stay unique.
    for i in 0..specs.len() {
        let dup = specs[..i]
            .iter()
            .filter(|s| s.name == specs[i].name)
            .count();
        if dup > 0 {
            specs[i].name = format!("{}_{}", specs[i].name, dup + 1);
        }
    }
    let poses = place(&specs, &mut rng)?;
    // The hammer's striking face goes on the side the cameras see best.
    if let Some(hi) = specs.iter().position(|s| s.name == "hammer") {
        let side = best_face_side(&poses[hi], &cams);
        if side < 0.0 {
            let first = specs[hi].body_label - 1;
            specs[hi] = objects::hammer(&mut Labels(first), side);
        }
    }
    let mut prims = Vec::new();
    let mut gt_objects = Vec::new();
    let mut entries = Vec::new();
    let mut bodies = Vec::new();
    for (s, pose) in specs.iter().zip(&poses) {
        entries.push(LabelEntry {
            id: s.body_label,
            object: s.name.clone(),
            part: None,
        });
        for (name, id, _) in &s.parts {
            entries.push(LabelEntry {
                id: *id,
                object: s.name.clone(),
                part: Some(name.clone()),
            });
        }
        let placed: Vec<Primitive> = s.prims.iter().map(|p| transformed(p, pose)).collect();
        gt_objects.push(Object {
            name: s.name.clone(),
            mark: None,
            parts: s
                .parts
                .iter()
                .map(|(name, _, g)| Part {
                    name: name.clone(),
                    mark: None,
                    geometry: head_away(g.transformed(pose)),
                })
                .collect(),
            collision: placed.iter().filter_map(collision_of).collect(),
        });
        bodies.push(SynthBody {
            name: s.name.clone(),
            pose: *pose,
            parts: s
                .parts
                .iter()
                .map(|(name, id, g)| BodyPart {
                    name: name.clone(),
                    moving: placed.iter().any(|p| {
                        p.moving && (p.label == *id || p.face_labels.iter().any(|(_, l)| l == id))
                    }),
                    geometry: head_away(g.transformed(pose)),
                })
                .collect(),
            primitives: placed.clone(),
        });
        prims.extend(placed);
    }
    let q = panda::READY;
    let links = panda::link_frames(&q);
    let tcp = links
        .iter()
        .find(|(n, _)| n == "panda_hand_tcp")
        .map(|(_, p)| *p)
        .unwrap_or_else(Isometry3::identity);
    let frames = links.clone();
    let capsules = panda_capsules_from_frames(|name| {
        if name == "panda_link0" {
            return Some(Isometry3::identity());
        }
        frames.iter().find(|(n, _)| n == name).map(|(_, p)| *p)
    });
    for (a, b, radius) in capsules {
        let mut p = Primitive::new(
            Isometry3::identity(),
            Solid::Capsule { a, b, radius },
            [0.92, 0.92, 0.94],
            0,
        );
        p.arm = true;
        prims.push(p);
    }
    let mut views = Vec::new();
    let mut arm_masks = Vec::new();
    for (i, cam) in cams.iter().enumerate() {
        let r = render::render(cam, &prims, seed.wrapping_add(i as u64 * 7919), noise);
        arm_masks.push(r.arm);
        views.push(CameraView {
            camera: cam.clone(),
            rgb: Some(r.rgb),
            depth: Some(r.depth),
            labels: Some(r.labels),
        });
    }
    // A label no camera sees (a fully hidden body) is not in the table.
    entries.retain(|e| {
        views
            .iter()
            .any(|v| v.labels.as_ref().is_some_and(|l| l.data.contains(&e.id)))
    });
    let ground_truth = Scene {
        frame: "panda_link0".into(),
        table: Plane {
            point: Point3::new(0.5, 0.0, 0.0),
            normal: Vector3::z_axis(),
        },
        objects: gt_objects,
        robot: RobotState {
            tcp,
            gripper: GripperState::Open,
            joints: Some(q.to_vec()),
        },
        held: None,
    };
    let observation = Observation {
        frame: "panda_link0".into(),
        views,
        labels: LabelMap { entries },
        joints: Some(q.to_vec()),
        tcp: Some(tcp),
    };
    Ok(SynthOutput {
        task: task.into(),
        seed,
        observation,
        ground_truth,
        arm_masks,
        links,
        primitives: prims,
        bodies,
    })
}

/// A vector's head is the end farther from the robot (TASKS.md), as
/// perception decides it.
fn head_away(g: PartGeometry) -> PartGeometry {
    match g {
        PartGeometry::Vector { tail, head }
            if tail.coords.xy().norm() > head.coords.xy().norm() =>
        {
            PartGeometry::Vector {
                tail: head,
                head: tail,
            }
        }
        g => g,
    }
}

/// +1 or −1: which end of the hammer head faces the cameras better.
fn best_face_side(pose: &Isometry3<f64>, cams: &[PinholeCamera]) -> f64 {
    let n = pose.rotation * Vector3::y();
    let p = Point3::from(pose.translation.vector);
    let score = |s: f64| {
        cams.iter()
            .map(|c| {
                (s * n).dot(&(Point3::from(c.base_from_camera.translation.vector) - p).normalize())
            })
            .fold(f64::MIN, f64::max)
    };
    if score(1.0) >= score(-1.0) {
        1.0
    } else {
        -1.0
    }
}
