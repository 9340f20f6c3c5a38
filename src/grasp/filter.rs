//! The task-oriented filter: part mask (paper), then reachability and
//! collision (beyond the paper), then the best score.
//!
//! 1. **Mask.** Keep candidates whose grasp point projects inside the
//!    grasping part's mask in at least one view. If fewer than
//!    `min_in_mask` (5) survive, dilate every mask once (5×5) and rerun on
//!    all candidates. Beyond the paper, a candidate that knows the labels
//!    under its finger contacts (the sampler's) must have both on the part,
//!    so the fingers close on it rather than merely around it. Without an
//!    observation there is no mask; the part model
//!    stands in: keep grasp points within `part_radius` of the part (its
//!    segment for a vector, its center for a surface).
//! 2. **Reach.** Pre-grasp, grasp and lift poses must all pass the
//!    [`Reachability`] check.
//! 3. **Collision.** The open hand at the pre-grasp and grasp poses must
//!    not penetrate the cloud (when there is one) or the table, and the
//!    opening must fit the hand. (A sampled grasp pose was checked against
//!    the same cloud by the sampler and is not checked twice.)
//! 4. The highest score wins (ties: the earlier candidate). On a vector
//!    part (a handle, a stem: a thin rod), candidates whose fingers close
//!    across its axis (within 45° of perpendicular) rank before those that
//!    pinch it end to end, which hold it by two small faces.
//!
//! Every drop is recorded with its reason.

use super::candidate::{GraspCandidate, GraspSource};
use super::cloud::VoxelCloud;
use super::config::{stage_poses, GraspConfig};
use super::hand::{HandPart, PandaHand};
use super::mask::PartMask;
use super::reach::Reachability;
use super::sampler::SamplerStats;
use crate::scene::model::{PartGeometry, Plane};
use nalgebra::{Point3, Vector3};
use serde::Serialize;

/// Which stage pose a drop refers to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StagePose {
    PreGrasp,
    /// The straight approach from the pre-grasp to the grasp.
    Approach,
    Grasp,
    Lift,
}

impl std::fmt::Display for StagePose {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            StagePose::PreGrasp => "pre-grasp",
            StagePose::Approach => "approach",
            StagePose::Grasp => "grasp",
            StagePose::Lift => "lift",
        })
    }
}

/// Why a candidate was dropped.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "reason")]
pub enum DropReason {
    /// The grasp point is outside the part mask in every view (after dilation if any).
    OutsideMask,
    /// A finger contact lies on another label (`labels`: left, right).
    ContactsOffPart {
        labels: [u16; 2],
    },
    /// Without an observation: the grasp point is too far from the part model.
    AwayFromPart {
        distance: f64,
    },
    Unreachable {
        pose: StagePose,
        why: String,
    },
    /// The open hand penetrates the cloud.
    HitsCloud {
        pose: StagePose,
        hand: HandPart,
    },
    /// The open hand reaches below the table surface (by `depth` metres).
    HitsTable {
        pose: StagePose,
        depth: f64,
    },
    /// The fully open hand reaches another object's collision geometry.
    HitsObject {
        pose: StagePose,
        hand: HandPart,
    },
    /// The opening exceeds the hand's maximum.
    TooWide {
        width: f64,
    },
}

impl std::fmt::Display for DropReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DropReason::OutsideMask => write!(f, "grasp point outside the part mask"),
            DropReason::ContactsOffPart { labels } => write!(
                f,
                "finger contacts on labels {} and {}, not both on the part",
                labels[0], labels[1]
            ),
            DropReason::AwayFromPart { distance } => {
                write!(f, "grasp point {:.1} cm from the part", distance * 100.0)
            }
            DropReason::Unreachable { pose, why } => write!(f, "{pose} unreachable: {why}"),
            DropReason::HitsCloud { pose, hand } => {
                write!(f, "{pose}: {hand:?} collides with the point cloud")
            }
            DropReason::HitsObject { pose, hand } => {
                write!(f, "{pose}: the open {hand:?} reaches another object")
            }
            DropReason::HitsTable { pose, depth } => {
                write!(f, "{pose}: hand {:.1} mm below the table", depth * 1000.0)
            }
            DropReason::TooWide { width } => write!(
                f,
                "needs {:.1} mm opening, the hand opens 80 mm",
                width * 1000.0
            ),
        }
    }
}

/// One dropped candidate.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Drop {
    pub index: usize,
    pub reason: DropReason,
}

/// How the mask step was done.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MaskMethod {
    /// Label-image masks of the part in `views` views.
    LabelMask { views: usize, label: u16 },
    /// No observation: distance to the part model.
    PartModel,
}

/// Counts after each step, the choice, and every drop.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FilterReport {
    pub candidates: usize,
    pub mask_method: MaskMethod,
    /// Survivors of the undilated mask.
    pub in_mask: usize,
    /// Survivors after the one dilation, if the mask was dilated.
    pub in_dilated_mask: Option<usize>,
    pub reachable: usize,
    pub collision_free: usize,
    /// Index of the chosen candidate.
    pub chosen: Option<usize>,
    /// Every surviving candidate, best score first (ties: lower index); the
    /// first is `chosen`. The rest are the fallbacks a caller may try when
    /// the chosen grasp cannot carry out the task.
    #[serde(skip)]
    pub ranked: Vec<usize>,
    pub drops: Vec<Drop>,
    /// The sampler's own counts, when it produced the candidates.
    pub sampler: Option<SamplerStats>,
}

impl FilterReport {
    /// Candidates that survived the mask step (dilated if it was).
    pub fn after_mask(&self) -> usize {
        self.in_dilated_mask.unwrap_or(self.in_mask)
    }

    /// The first drop reason of a kind, for error messages.
    pub fn first_drop(&self, pick: impl Fn(&DropReason) -> bool) -> Option<&Drop> {
        self.drops.iter().find(|d| pick(&d.reason))
    }
}

/// What the mask step looks at.
pub enum PartRegion<'a> {
    Masks(&'a [PartMask], u16),
    Model(&'a PartGeometry),
}

/// What the collision step checks against.
pub struct Obstacles<'a> {
    pub cloud: Option<&'a VoxelCloud>,
    pub table: &'a Plane,
    pub hand: &'a PandaHand,
    /// The other objects' collision balls (center, radius), the planner's
    /// obstacles on the approach (the grasped object is none there).
    pub others: &'a [(Point3<f64>, f64)],
}

/// Runs the filter on `candidates`; `part_axis` is the grasped part's
/// direction when it is a vector part.
pub fn filter_candidates(
    candidates: &[GraspCandidate],
    region: &PartRegion,
    reach: &dyn Reachability,
    obstacles: &Obstacles,
    config: &GraspConfig,
    part_axis: Option<Vector3<f64>>,
) -> FilterReport {
    let mut drops = Vec::new();
    let (mask_method, in_mask, in_dilated, mut alive) =
        mask_step(candidates, region, config, &mut drops);

    alive.retain(|&i| {
        let poses = stage_poses(&candidates[i].tcp, config);
        for (pose, tcp) in [
            (StagePose::PreGrasp, poses.pre_grasp),
            (StagePose::Grasp, poses.grasp),
            (StagePose::Lift, poses.lift),
        ] {
            if let Err(why) = reach.check(&tcp) {
                drops.push(Drop {
                    index: i,
                    reason: DropReason::Unreachable { pose, why },
                });
                return false;
            }
        }
        true
    });
    let reachable = alive.len();

    alive.retain(|&i| match collision(&candidates[i], obstacles, config) {
        Some(reason) => {
            drops.push(Drop { index: i, reason });
            false
        }
        None => true,
    });
    let collision_free = alive.len();

    let along = |i: usize| {
        part_axis.is_some_and(|axis| {
            candidates[i].closing().dot(&axis).abs() > std::f64::consts::FRAC_1_SQRT_2 * axis.norm()
        })
    };
    let mut ranked = alive;
    ranked.sort_by(|&a, &b| {
        along(a)
            .cmp(&along(b))
            .then(candidates[b].score.total_cmp(&candidates[a].score))
            .then(a.cmp(&b))
    });
    let chosen = ranked.first().copied();
    drops.sort_by_key(|d| d.index);
    FilterReport {
        candidates: candidates.len(),
        mask_method,
        in_mask,
        in_dilated_mask: in_dilated,
        reachable,
        collision_free,
        chosen,
        ranked,
        drops,
        sampler: None,
    }
}

/// Step 1; returns (method, survivors, dilated survivors, surviving indices).
fn mask_step(
    candidates: &[GraspCandidate],
    region: &PartRegion,
    config: &GraspConfig,
    drops: &mut Vec<Drop>,
) -> (MaskMethod, usize, Option<usize>, Vec<usize>) {
    match region {
        PartRegion::Masks(masks, label) => {
            let method = MaskMethod::LabelMask {
                views: masks.len(),
                label: *label,
            };
            let on_part = |c: &GraspCandidate| c.contact_labels.is_none_or(|l| l == [*label; 2]);
            let inside = |masks: &[PartMask], c: &GraspCandidate| {
                on_part(c) && masks.iter().any(|m| m.contains(&c.point))
            };
            let mut alive: Vec<usize> = (0..candidates.len())
                .filter(|&i| inside(masks, &candidates[i]))
                .collect();
            let first = alive.len();
            let mut dilated_count = None;
            let mut dilated: Vec<PartMask> = Vec::new();
            if first < config.min_in_mask {
                dilated = masks
                    .iter()
                    .map(|m| m.dilated(config.dilation_kernel))
                    .collect();
                alive = (0..candidates.len())
                    .filter(|&i| inside(&dilated, &candidates[i]))
                    .collect();
                dilated_count = Some(alive.len());
            }
            let applied: &[PartMask] = if dilated_count.is_some() {
                &dilated
            } else {
                masks
            };
            let mut keep = vec![false; candidates.len()];
            for &i in &alive {
                keep[i] = true;
            }
            for (i, k) in keep.iter().enumerate() {
                if !k {
                    let c = &candidates[i];
                    let point_inside = applied.iter().any(|m| m.contains(&c.point));
                    let reason = match c.contact_labels {
                        Some(labels) if point_inside => DropReason::ContactsOffPart { labels },
                        _ => DropReason::OutsideMask,
                    };
                    drops.push(Drop { index: i, reason });
                }
            }
            (method, first, dilated_count, alive)
        }
        PartRegion::Model(geometry) => {
            let mut alive = Vec::new();
            for (i, c) in candidates.iter().enumerate() {
                let distance = distance_to_part(geometry, &c.point);
                if distance <= config.part_radius {
                    alive.push(i);
                } else {
                    drops.push(Drop {
                        index: i,
                        reason: DropReason::AwayFromPart { distance },
                    });
                }
            }
            (MaskMethod::PartModel, alive.len(), None, alive)
        }
    }
}

/// Distance from `p` to a vector part's segment or a surface part's center.
pub fn distance_to_part(geometry: &PartGeometry, p: &Point3<f64>) -> f64 {
    match geometry {
        PartGeometry::Vector { tail, head } => {
            let d = head - tail;
            let t = if d.norm_squared() > 0.0 {
                ((p - tail).dot(&d) / d.norm_squared()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (p - (tail + d * t)).norm()
        }
        PartGeometry::Surface { center, .. } => (p - center).norm(),
    }
}

/// Step 3 for one candidate: None if collision-free.
fn collision(
    candidate: &GraspCandidate,
    obstacles: &Obstacles,
    config: &GraspConfig,
) -> Option<DropReason> {
    let hand = obstacles.hand;
    if candidate.width > hand.max_opening + 1e-9 {
        return Some(DropReason::TooWide {
            width: candidate.width,
        });
    }
    let poses = stage_poses(&candidate.tcp, config);
    for (pose, tcp) in [
        (StagePose::PreGrasp, poses.pre_grasp),
        (StagePose::Grasp, poses.grasp),
    ] {
        let height = hand.height_above(obstacles.table, &tcp, candidate.width);
        // The planner's table is exact, so its open hand gets no tolerance.
        let open = hand.open_height_above(obstacles.table, &tcp);
        if height < -config.sampler.collision_tolerance || open < 0.0 {
            return Some(DropReason::HitsTable {
                pose,
                depth: -height.min(open),
            });
        }
        // The sampler checked its grasp poses against this cloud already.
        let sampled_here = pose == StagePose::Grasp && candidate.source == GraspSource::Sampler;
        if let (Some(cloud), false) = (obstacles.cloud, sampled_here) {
            let check = hand.check_cloud(
                cloud,
                &tcp,
                candidate.width,
                config.sampler.collision_tolerance,
                0.0,
                Some((obstacles.table, config.sampler.table_band)),
            );
            if let Some((part, _)) = check.collision {
                return Some(DropReason::HitsCloud { pose, hand: part });
            }
        }
    }
    let travel = config.pre_grasp_distance;
    if let Some(part) = hand.check_approach(&poses.grasp, travel, obstacles.others) {
        return Some(DropReason::HitsObject {
            pose: StagePose::Approach,
            hand: part,
        });
    }
    None
}
