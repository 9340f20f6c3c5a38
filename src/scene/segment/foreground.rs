//! What stands on the table: every depth pixel of every camera, minus the
//! robot arm and the table plane.
//!
//! The table is the RANSAC plane of perception, fitted on a sparse grid of
//! all pixels (objects cover a small share of the view). A pixel is kept
//! when its point lies higher above that plane than depth noise explains:
//! `max(min_height, k·σ(z))` with the D435 noise model σ(z) = 0.5 mm +
//! 1.5 mm·z² (z = depth in m), and lower than `max_height`. Heights are
//! measured in the table frame (origin on the plane, z along its normal),
//! which is also the frame of the voxel grid.

use super::voxels::VoxelInput;
use super::SegmentOptions;
use crate::scene::error::SceneError;
use crate::scene::model::Plane;
use crate::scene::observation::Observation;
use crate::scene::perception::{self, arm::Capsule, PerceptionOptions};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

/// A kept pixel: where it is in which image, and what it contributes.
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    pub view: u16,
    /// Row-major pixel index in its view.
    pub pixel: u32,
    pub input: VoxelInput,
}

/// The table and the pixels above it.
#[derive(Clone, Debug)]
pub struct Foreground {
    pub table: Plane,
    /// Base frame ← table frame.
    pub base_from_table: Isometry3<f64>,
    pub samples: Vec<Sample>,
    /// Per view: pixels with no depth that are not the arm (edge dropout).
    pub holes: Vec<Vec<bool>>,
}

/// Depth noise of a D435 at `z` m, m (σ of a single pixel).
fn depth_sigma(z: f64) -> f64 {
    0.0005 + 0.0015 * z * z
}

/// Fits the table and keeps the pixels above it.
pub fn foreground(
    obs: &Observation,
    capsules: &[Capsule],
    opts: &SegmentOptions,
    perception: &PerceptionOptions,
) -> Result<Foreground, SceneError> {
    let arm = perception::arm_masks(obs, capsules);
    let mut valid: Vec<Vec<bool>> = Vec::with_capacity(obs.views.len());
    let mut holes: Vec<Vec<bool>> = Vec::with_capacity(obs.views.len());
    let mut sparse = Vec::new();
    for (vi, v) in obs.views.iter().enumerate() {
        let n = v.camera.width as usize * v.camera.height as usize;
        let Some(depth) = &v.depth else {
            valid.push(vec![false; n]);
            holes.push(vec![false; n]);
            continue;
        };
        let w = v.camera.width as usize;
        let on_arm = |i: usize| arm[vi].as_ref().is_some_and(|m| m[i]);
        let measured = |d: f32| d.is_finite() && d > 0.0;
        let ok: Vec<bool> = (0..n)
            .map(|i| measured(depth.data[i]) && !on_arm(i))
            .collect();
        holes.push(
            (0..n)
                .map(|i| !measured(depth.data[i]) && !on_arm(i))
                .collect(),
        );
        for (i, _) in ok.iter().enumerate().filter(|(_, k)| **k) {
            let (x, y) = (i % w, i / w);
            if x % 4 == 0 && y % 4 == 0 {
                sparse.push(v.camera.back_project(
                    x as f64 + 0.5,
                    y as f64 + 0.5,
                    depth.data[i] as f64,
                ));
            }
        }
        valid.push(ok);
    }
    if sparse.is_empty() {
        return Err(SceneError::invalid(
            "no camera has a valid depth pixel off the robot arm: nothing to segment",
        ));
    }
    let table = perception::fit_table(&sparse, perception)?;
    let rotation =
        UnitQuaternion::rotation_between(&Vector3::z(), &table.normal).unwrap_or_else(|| {
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        });
    let base_from_table = Isometry3::from_parts(Translation3::from(table.point.coords), rotation);
    let table_from_base = base_from_table.inverse();
    let mut samples = Vec::new();
    for (vi, v) in obs.views.iter().enumerate() {
        let Some(depth) = &v.depth else { continue };
        // Without colour every pixel is mid grey: only geometry splits.
        let colour = |i: usize| match &v.rgb {
            Some(rgb) => {
                let c = &rgb.data[3 * i..3 * i + 3];
                [c[0], c[1], c[2]].map(|b| b as f32 / 255.0)
            }
            None => [0.5; 3],
        };
        let w = v.camera.width as usize;
        let eye = table_from_base * Point3::from(v.camera.base_from_camera.translation.vector);
        for (i, _) in valid[vi].iter().enumerate().filter(|(_, k)| **k) {
            let z = depth.data[i] as f64;
            let p = table_from_base
                * v.camera
                    .back_project((i % w) as f64 + 0.5, (i / w) as f64 + 0.5, z);
            let floor = opts.min_height.max(opts.noise_sigmas * depth_sigma(z));
            if p.z <= floor || p.z > opts.max_height {
                continue;
            }
            samples.push(Sample {
                view: vi as u16,
                pixel: i as u32,
                input: VoxelInput {
                    position: p,
                    rgb: colour(i),
                    to_camera: (eye - p).normalize(),
                },
            });
        }
    }
    Ok(Foreground {
        table,
        base_from_table,
        samples,
        holes,
    })
}
