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
        let table_from_camera = table_from_base * v.camera.base_from_camera;
        let keep = kept_pixels(&v.camera, &table_from_camera, &depth.data, &valid[vi], opts);
        // Without colour every pixel is mid grey: only geometry splits.
        let colour = |i: usize| match &v.rgb {
            Some(rgb) => {
                let c = &rgb.data[3 * i..3 * i + 3];
                [c[0], c[1], c[2]].map(|b| b as f32 / 255.0)
            }
            None => [0.5; 3],
        };
        let w = v.camera.width as usize;
        let eye = Point3::from(table_from_camera.translation.vector);
        for (i, _) in keep.iter().enumerate().filter(|(_, k)| **k) {
            let z = depth.data[i] as f64;
            let (x, y) = ((i % w) as f64 + 0.5, (i / w) as f64 + 0.5);
            let p = table_from_camera
                * Point3::new(
                    (x - v.camera.cx) / v.camera.fx * z,
                    (y - v.camera.cy) / v.camera.fy * z,
                    z,
                );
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

/// Height classes of a pixel for [`kept_pixels`].
const BELOW: u8 = 0;
const VOTE: u8 = 1;
const ABOVE: u8 = 2;

/// Which valid pixels of one view stand on the table. A pixel is kept when
/// it is higher than `max(min_height, noise_sigmas·σ)`, or when most valid
/// pixels of its 3×3 neighbourhood are higher than `max(vote_height,
/// vote_sigmas·σ)`: a majority vote is a median, whose noise is far lower
/// than one pixel's, so thin objects lying flat (blades, piles) are not
/// lost in the depth noise. Nothing above `max_height` is kept.
fn kept_pixels(
    camera: &crate::scene::camera::PinholeCamera,
    table_from_camera: &Isometry3<f64>,
    depth: &[f32],
    valid: &[bool],
    opts: &SegmentOptions,
) -> Vec<bool> {
    let (w, h) = (camera.width as usize, camera.height as usize);
    // Height is linear in the camera-frame point: z·(a·u + b·v + c) + d.
    let rotation = table_from_camera.rotation.to_rotation_matrix();
    let row = rotation.matrix().row(2).transpose();
    let d = table_from_camera.translation.vector.z;
    let across: Vec<f64> = (0..w)
        .map(|x| row.x * (x as f64 + 0.5 - camera.cx) / camera.fx)
        .collect();
    let mut class = vec![BELOW; w * h];
    for y in 0..h {
        let down = row.y * (y as f64 + 0.5 - camera.cy) / camera.fy + row.z;
        for x in 0..w {
            let i = y * w + x;
            if !valid[i] {
                continue;
            }
            let z = depth[i] as f64;
            let height = z * (across[x] + down) + d;
            let sigma = depth_sigma(z);
            class[i] = if height > opts.max_height {
                BELOW
            } else if height > opts.min_height.max(opts.noise_sigmas * sigma) {
                ABOVE
            } else if height > opts.vote_height.max(opts.vote_sigmas * sigma) {
                VOTE
            } else {
                BELOW
            };
        }
    }
    let mut keep: Vec<bool> = class.iter().map(|&c| c == ABOVE).collect();
    if opts.vote_sigmas <= 0.0 && opts.vote_height <= 0.0 {
        return keep;
    }
    for y in 1..h.saturating_sub(1) {
        for x in 1..w - 1 {
            let i = y * w + x;
            if !valid[i] || keep[i] {
                continue;
            }
            let (mut high, mut measured) = (0, 0);
            for j in [
                i - w - 1,
                i - w,
                i - w + 1,
                i - 1,
                i,
                i + 1,
                i + w - 1,
                i + w,
                i + w + 1,
            ] {
                measured += valid[j] as u32;
                high += (class[j] != BELOW) as u32;
            }
            keep[i] = 2 * high > measured;
        }
    }
    keep
}
