//! What the grasp stage is told ([`GraspConfig`]) and the three TCP poses
//! it derives from a grasp ([`stage_poses`]). The filter checks those poses
//! and the stage chooses among the filtered grasps, so both read this file
//! and neither imports the other back.

use super::hand::PandaHand;
use super::sampler::SamplerConfig;
use nalgebra::{Isometry3, Translation3};
use serde::Serialize;

/// Everything the grasp stage can be told. SI units.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GraspConfig {
    /// Pre-grasp distance back along the approach, metres (paper: 0.115).
    pub pre_grasp_distance: f64,
    /// Lift along the table normal after closing, metres (paper: 0.10).
    pub lift_height: f64,
    /// Fewer mask survivors than this triggers the one dilation (paper: 5).
    pub min_in_mask: usize,
    /// Dilation kernel side, pixels (paper: 5).
    pub dilation_kernel: usize,
    /// Voxel edge of the fused cloud, metres.
    pub voxel_size: f64,
    /// Use every n-th pixel row and column when fusing depth.
    pub pixel_stride: usize,
    /// The fused cloud is cropped to the grasped object's box inflated by
    /// this, metres (covers the open hand and the pre-grasp standoff).
    pub crop_margin: f64,
    /// Without an observation: grasp points within this of the part model
    /// pass the mask step, metres.
    pub part_radius: f64,
    /// Part-model rule: the open hand's height above the table, metres.
    pub table_clearance: f64,
    pub sampler: SamplerConfig,
    pub hand: PandaHand,
}

impl Default for GraspConfig {
    fn default() -> Self {
        GraspConfig {
            pre_grasp_distance: 0.115,
            lift_height: 0.10,
            min_in_mask: 5,
            dilation_kernel: 5,
            voxel_size: 0.004,
            pixel_stride: 1,
            crop_margin: 0.25,
            part_radius: 0.03,
            table_clearance: 0.005,
            sampler: SamplerConfig::default(),
            hand: PandaHand::default(),
        }
    }
}

/// The three TCP poses of a grasp.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StagePoses {
    pub pre_grasp: Isometry3<f64>,
    pub grasp: Isometry3<f64>,
    pub lift: Isometry3<f64>,
}

/// Pre-grasp, grasp and lift for a grasp TCP. The lift is along base +z
/// (the table normal in copac scenes).
pub fn stage_poses(grasp: &Isometry3<f64>, config: &GraspConfig) -> StagePoses {
    let approach = grasp.rotation * nalgebra::Vector3::z();
    StagePoses {
        pre_grasp: Translation3::from(-approach * config.pre_grasp_distance) * grasp,
        grasp: *grasp,
        lift: Translation3::new(0.0, 0.0, config.lift_height) * grasp,
    }
}

/// [`stage_poses`] for a grasp on an anchored object (furniture, see
/// [`crate::scene::support::anchored`]): the same pre-grasp and grasp, and
/// no lift (the lift pose is the grasp pose), since the object cannot be
/// lifted off its rail or the floor.
pub fn anchored_stage_poses(grasp: &Isometry3<f64>, config: &GraspConfig) -> StagePoses {
    StagePoses {
        lift: *grasp,
        ..stage_poses(grasp, config)
    }
}

/// [`stage_poses`] or, when `anchored`, [`anchored_stage_poses`].
pub fn stage_poses_for(grasp: &Isometry3<f64>, config: &GraspConfig, anchored: bool) -> StagePoses {
    if anchored {
        anchored_stage_poses(grasp, config)
    } else {
        stage_poses(grasp, config)
    }
}
