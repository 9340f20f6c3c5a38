//! The grasp stage: candidates → filter → the chosen grasp, its waypoints,
//! and the post-lift scene the pose solver starts from (the paper's O1).
//!
//! Waypoints (all configurable in [`GraspConfig`]):
//! 1. **PreGrasp**: the grasp TCP moved `pre_grasp_distance` (0.115 m, the
//!    paper's 11.5 cm) back along the approach; free motion, gripper open.
//! 2. **Grasp**: the grasp TCP; straight-line approach, gripper closed once there.
//! 3. **Lift**: the grasp TCP moved `lift_height` (0.10 m) up the table
//!    normal; straight line, holding the object. An anchored object
//!    (furniture too big to carry, [`crate::scene::support::anchored`]: a
//!    drawer's cabinet) is not lifted: its Lift waypoint stays at the grasp
//!    TCP as an in-place hold, and [`GraspOutcome::anchored`] tells the
//!    pipeline to move it along straight lines only.
//!
//! Sampled candidates are filtered by the part's masks, reach and collision;
//! when none survives, the sampler runs once more with every seed on the
//! grasped part itself, and its survivors are used if there are any.
//!
//! The post-lift scene has `held` = (object, part, lift TCP), the robot TCP
//! at the lift pose with the gripper closed, and the grasped object's parts
//! and collision geometry moved by the lift, so they move rigidly with the
//! TCP from there.

use super::candidate::GraspCandidate;
use super::cloud::{fuse_around, view_origins, VoxelCloud};
use super::config::{stage_poses_for, GraspConfig, StagePoses};
use super::fallback::part_model_grasps;
use super::filter::{filter_candidates, FilterReport, Obstacles, PartRegion};
use super::mask::part_masks;
use super::reach::Reachability;
use super::sampler::{sample_grasps, SamplerConfig};
use super::GraspError;
use crate::scene::model::{CollisionGeometry, GripperState, Held, PartGeometry, Scene};
use crate::sensor::observation::Observation;
use crate::solve::targets::{Motion, Origin, TargetSequence, Waypoint};
use nalgebra::{Isometry3, Point3, Translation3};
use serde::Serialize;

/// The grasp stage's result.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GraspOutcome {
    pub grasp: GraspCandidate,
    pub report: FilterReport,
    /// PreGrasp, Grasp, Lift.
    pub targets: TargetSequence,
    /// The scene after the lift (paper's O1).
    pub scene: Scene,
    /// The other surviving candidates, best first: fallbacks for when the
    /// chosen grasp cannot carry out the task (see [`GraspOutcome::with_grasp`]).
    #[serde(skip)]
    pub alternatives: Vec<GraspCandidate>,
    /// The TCP right after the lift (= `scene.held.tcp`). The object-in-gripper
    /// transform of any post-lift part geometry X is `lift_tcp⁻¹ · X`; a
    /// solved TCP pose T·lift_tcp carries X to T·X.
    pub lift_tcp: Isometry3<f64>,
    /// The grasped object is anchored: no lift, and straight moves only.
    pub anchored: bool,
}

/// The part-focused second sampling pass draws from the sampler's seed
/// plus this (another random sequence than the first pass).
pub const FOCUSED_SEED_OFFSET: u64 = 0x9e37;

/// Alternatives are at least this far apart (and from the chosen grasp),
/// metres: the next-best grasps of a sampler cluster around the best one,
/// and a fallback only helps if it holds the part somewhere else.
pub const ALTERNATIVE_SPACING: f64 = 0.02;

/// The ranked candidates after the first, best first, skipping any whose
/// grasp point is within `spacing` of one already taken (or of the first).
fn distinct_alternatives(
    candidates: &[GraspCandidate],
    ranked: &[usize],
    spacing: f64,
) -> Vec<GraspCandidate> {
    let mut taken: Vec<&GraspCandidate> = Vec::new();
    for &i in ranked {
        let c = &candidates[i];
        if taken.iter().all(|t| (t.point - c.point).norm() >= spacing) {
            taken.push(c);
        }
    }
    taken.into_iter().skip(1).cloned().collect()
}

impl GraspOutcome {
    /// The same stage with another candidate (one of `alternatives`) as the
    /// grasp: its pre-grasp, grasp and lift, and its post-lift scene from
    /// the pre-grasp `scene`. The report and the alternatives are kept.
    pub fn with_grasp(
        &self,
        scene: &Scene,
        grasp: &GraspCandidate,
        config: &GraspConfig,
    ) -> GraspOutcome {
        let (object, part) = self
            .scene
            .held
            .as_ref()
            .map_or((String::new(), String::new()), |h| {
                (h.object.clone(), h.part.clone())
            });
        let poses = stage_poses_for(&grasp.tcp, config, self.anchored);
        GraspOutcome {
            grasp: grasp.clone(),
            report: self.report.clone(),
            targets: waypoints(&poses, &object, self.anchored),
            scene: lifted_scene(scene, &object, &part, &poses),
            alternatives: self.alternatives.clone(),
            lift_tcp: poses.lift,
            anchored: self.anchored,
        }
    }
}

/// Chooses and stages the grasp of `object.part`.
///
/// Candidates: `candidates` if given (imported), else the sampler over the
/// observation's fused cloud, else (no observation) the part-model rule.
/// Fails if the scene already holds something, the part is unknown, or no
/// candidate survives the filter (the error says at which step, with counts).
pub fn grasp_stage(
    scene: &Scene,
    observation: Option<&Observation>,
    object: &str,
    part: &str,
    candidates: Option<Vec<super::candidate::GraspCandidate>>,
    reach: &dyn Reachability,
    config: &GraspConfig,
) -> Result<GraspOutcome, GraspError> {
    if let Some(held) = &scene.held {
        return Err(GraspError::AlreadyHolding {
            object: held.object.clone(),
        });
    }
    let target_object = scene
        .object(object)
        .ok_or_else(|| GraspError::UnknownObject {
            object: object.to_string(),
            known: scene.objects.iter().map(|o| o.name.clone()).collect(),
        })?;
    let target_part = target_object
        .part(part)
        .ok_or_else(|| GraspError::UnknownPart {
            object: object.to_string(),
            part: part.to_string(),
            known: target_object.parts.iter().map(|p| p.name.clone()).collect(),
        })?;

    let object_ids: Vec<u16> = observation
        .map(|obs| obs.labels.ids_of_object(object).collect())
        .unwrap_or_default();
    let cloud = observation.map(|obs| {
        let floor = Some((&scene.table, config.sampler.table_band));
        let points = fuse_around(
            obs,
            config.pixel_stride,
            &object_ids,
            config.crop_margin,
            floor,
        );
        VoxelCloud::build(&points, &view_origins(obs), config.voxel_size)
    });
    let label = match observation {
        Some(obs) => Some(
            obs.labels
                .id_of(object, part)
                .ok_or_else(|| GraspError::NoLabel {
                    object: object.to_string(),
                    part: part.to_string(),
                })?,
        ),
        None => None,
    };

    let mut sampler_stats = None;
    let candidates = match (candidates, &cloud, observation) {
        (Some(c), _, _) => c,
        (None, Some(cloud), Some(_)) => {
            let (c, stats) = sample_grasps(
                cloud,
                &|v| object_ids.contains(&v.label),
                Some(&scene.table),
                &config.hand,
                &config.sampler,
            );
            sampler_stats = Some(stats);
            c
        }
        _ => part_model_grasps(
            &target_part.geometry,
            &scene.table,
            &config.hand,
            config.table_clearance,
        )
        .map_err(|why| GraspError::NoCandidates {
            object: object.to_string(),
            part: part.to_string(),
            why,
        })?,
    };
    if candidates.is_empty() {
        return Err(GraspError::NoCandidates {
            object: object.to_string(),
            part: part.to_string(),
            why: match sampler_stats {
                Some(s) => format!(
                    "the sampler found no antipodal, collision-free grasp on {object} ({} poses: {} empty, {} too wide, {} not antipodal, {} colliding)",
                    s.poses, s.empty, s.too_wide, s.not_antipodal, s.colliding
                ),
                None => "the candidate list is empty".to_string(),
            },
        });
    }

    let masks = match (observation, label) {
        (Some(obs), Some(id)) => part_masks(obs, id),
        _ => Vec::new(),
    };
    let region = match label {
        Some(id) if !masks.is_empty() => PartRegion::Masks(&masks, id),
        Some(_) => {
            return Err(GraspError::NoLabel {
                object: object.to_string(),
                part: part.to_string(),
            })
        }
        None => PartRegion::Model(&target_part.geometry),
    };
    let others = collision_balls(scene, object);
    let obstacles = Obstacles {
        cloud: cloud.as_ref(),
        table: &scene.table,
        hand: &config.hand,
        others: &others,
    };
    let part_axis = match target_part.geometry {
        PartGeometry::Vector { .. } => Some(target_part.geometry.direction().into_inner()),
        PartGeometry::Surface { .. } => None,
    };
    let mut report = filter_candidates(&candidates, &region, reach, &obstacles, config, part_axis);
    report.sampler = sampler_stats;
    let mut candidates = candidates;
    // Nothing survived: sample again with every seed on the grasped part
    // itself (a slender frame next to big lenses gets few seeds of its own).
    if let (None, Some(cloud), Some(id), Some(_)) = (report.chosen, &cloud, label, sampler_stats) {
        let focused = SamplerConfig {
            seed: config.sampler.seed.wrapping_add(FOCUSED_SEED_OFFSET),
            ..config.sampler.clone()
        };
        let (again, stats) = sample_grasps(
            cloud,
            &|v| v.label == id,
            Some(&scene.table),
            &config.hand,
            &focused,
        );
        let mut second = filter_candidates(&again, &region, reach, &obstacles, config, part_axis);
        if second.chosen.is_some() {
            second.sampler = Some(stats);
            candidates = again;
            report = second;
        }
    }
    let Some(chosen) = report.chosen else {
        return Err(GraspError::from_report(object, part, report));
    };
    let grasp = candidates[chosen].clone();
    let alternatives = distinct_alternatives(&candidates, &report.ranked, ALTERNATIVE_SPACING);
    let anchored = crate::scene::support::anchored(&target_object.collision);
    let poses = stage_poses_for(&grasp.tcp, config, anchored);
    let targets = waypoints(&poses, object, anchored);
    let post_lift = lifted_scene(scene, object, part, &poses);
    Ok(GraspOutcome {
        grasp,
        report,
        targets,
        scene: post_lift,
        alternatives,
        lift_tcp: poses.lift,
        anchored,
    })
}

/// The balls (center, radius) of every object's collision geometry but
/// `object`'s: the planner's obstacles on the approach to `object`. Points
/// and spheres (what perception builds); the boxes and cylinders of a
/// scene file are left to the planner.
fn collision_balls(scene: &Scene, object: &str) -> Vec<(Point3<f64>, f64)> {
    let mut balls = Vec::new();
    for o in scene.objects.iter().filter(|o| o.name != object) {
        for g in &o.collision {
            match g {
                CollisionGeometry::Points { points, radius } => {
                    balls.extend(points.iter().map(|p| (*p, *radius)));
                }
                CollisionGeometry::Sphere { center, radius } => balls.push((*center, *radius)),
                CollisionGeometry::Box { .. } | CollisionGeometry::Cylinder { .. } => {}
            }
        }
    }
    balls
}

/// PreGrasp (free, open), Grasp (linear, closed once there), Lift (linear,
/// holding; in place for an `anchored` object, which is not lifted).
pub fn waypoints(poses: &StagePoses, object: &str, anchored: bool) -> TargetSequence {
    TargetSequence {
        waypoints: vec![
            Waypoint {
                origin: Origin::PreGrasp,
                tcp: poses.pre_grasp,
                motion: Motion::Free,
                gripper: GripperState::Open,
                holding: None,
            },
            Waypoint {
                origin: Origin::Grasp,
                tcp: poses.grasp,
                motion: Motion::Linear,
                gripper: GripperState::Closed,
                holding: None,
            },
            Waypoint {
                origin: Origin::Lift,
                tcp: poses.lift,
                motion: if anchored {
                    Motion::InPlace
                } else {
                    Motion::Linear
                },
                gripper: GripperState::Closed,
                holding: Some(object.to_string()),
            },
        ],
    }
}

/// The scene after the lift: the object moved with the hand (by the lift,
/// grasp to lift pose), and held.
pub fn lifted_scene(scene: &Scene, object: &str, part: &str, poses: &StagePoses) -> Scene {
    let motion = Isometry3::from_parts(
        Translation3::from(poses.lift.translation.vector - poses.grasp.translation.vector),
        nalgebra::UnitQuaternion::identity(),
    );
    let mut out = scene.clone();
    // What rests on the object is lifted with it.
    out.move_with_load(object, &motion);
    out.robot.tcp = poses.lift;
    out.robot.gripper = GripperState::Closed;
    out.robot.joints = None;
    out.held = Some(Held {
        object: object.to_string(),
        part: part.to_string(),
        tcp: poses.lift,
    });
    out
}
