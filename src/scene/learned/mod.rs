//! The optional learned segmenter: masks from a user-supplied ONNX model
//! (`--segmenter onnx:MODEL.onnx`), run by tract, a pure-Rust runtime
//! (cargo feature `onnx`, off by default; no weights in the build).
//!
//! **The model's contract** (checked when it is loaded, with an error
//! naming the file and the tensor):
//!
//! - one input, f32 `[1, 3, H, W]`: the colour image, RGB, each channel the
//!   8-bit value / 255 (0–1), row 0 at the top. H and W are either
//!   symbolic (the model runs at each camera's resolution) or fixed (each
//!   image is resampled bilinearly to W×H, aspect not kept). Any further
//!   normalisation (SAM's mean and std) belongs inside the model;
//! - output `masks` (by name, else the first output): `[1, N, h, w]` or
//!   `[N, h, w]` mask logits, class-agnostic instances (objects and their
//!   parts, in any order, overlapping as they like); a pixel is in mask k
//!   when its logit is > 0 (bool and integer outputs: non-zero). Masks of
//!   another size than the input are resampled bilinearly to the camera;
//! - optional output `scores` (by name `scores` or `iou_predictions`, else
//!   the second output): `[1, N]` or `[N]`, a mask's quality; masks under
//!   [`LearnedOptions::min_score`] are dropped.
//!
//! SAM's own two-model layout (image encoder + prompt decoder) is not run
//! as it is: export it as one automatic-mask model, the encoder and the
//! decoder with a fixed grid of point prompts baked in, whose outputs are
//! reshaped to `[1, N, h, w]` and `[1, N]`.
//!
//! **From masks to objects** ([`tree`], [`fuse`]): the pixels of the arm,
//! the table and the background are dropped exactly as the geometric path
//! does ([`crate::scene::segment::foreground`]); a mask most of whose
//! measured pixels are not on the table (the table, the wall, the arm)
//! is dropped. In each camera the masks nested in no other are objects,
//! the masks nested in an object its parts, and what of an object no part
//! covers is one more part; the cameras' objects and parts are then fused
//! through the 3-D points, and numbered and painted by the geometric
//! path's own Set-of-Mark code ([`crate::scene::segment::masks`]):
//! `object1`, `object1.part2`, largest first. The output is a
//! [`Segmented`], what a recorded segmentation gives.

pub mod fuse;
pub mod resample;
#[cfg(feature = "onnx")]
pub mod runtime;
pub mod tree;

use crate::scene::error::SceneError;
use crate::scene::observation::Observation;
use crate::scene::perception::{arm::Capsule, PerceptionOptions};
use crate::scene::segment::{foreground, SegmentOptions, Segmented};
use std::path::Path;
use std::time::Instant;

/// Thresholds of the learned segmenter (SI: metres; shares are 0–1).
#[derive(Clone, Debug, PartialEq)]
pub struct LearnedOptions {
    /// Masks whose score is lower are dropped (models with scores only).
    pub min_score: f32,
    /// Masks with fewer pixels on the table in a camera are dropped.
    pub min_mask_pixels: usize,
    /// A mask is kept only when at least this share of its measured pixels
    /// (depth, not arm) stands on the table: the table's own mask is not.
    pub min_foreground_share: f64,
    /// Mask B is nested in A when this share of B lies inside A.
    pub nested_share: f64,
    /// Two masks with a higher IoU are one (the smaller is dropped).
    pub duplicate_iou: f64,
    /// Two cameras' masks are one object (or part) when this share of the
    /// points of one that the other camera sees fall into the other.
    pub match_share: f64,
    /// … counted only with at least this many such points.
    pub min_match_points: usize,
    /// A point counts as seen by another camera when the depth there
    /// agrees within this, m (or 3σ of depth noise, if larger).
    pub depth_tolerance: f64,
}

impl Default for LearnedOptions {
    fn default() -> Self {
        LearnedOptions {
            min_score: 0.5,
            min_mask_pixels: 50,
            min_foreground_share: 0.5,
            nested_share: 0.9,
            duplicate_iou: 0.9,
            match_share: 0.5,
            min_match_points: 20,
            depth_tolerance: 0.01,
        }
    }
}

/// One camera's masks at the camera's resolution, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewMasks {
    pub width: u32,
    pub height: u32,
    pub masks: Vec<Vec<bool>>,
    /// Per mask, if the model gives scores.
    pub scores: Option<Vec<f32>>,
}

/// True when this build can run ONNX models.
pub const AVAILABLE: bool = cfg!(feature = "onnx");

/// What a build without the `onnx` feature says to `onnx:MODEL`.
pub fn unavailable_text(model: &Path) -> String {
    format!(
        "onnx:{}: this copac was built without the `onnx` feature; rebuild with `cargo build --release --features onnx`",
        model.display()
    )
}

/// The error of a build without the `onnx` feature.
pub fn unavailable(model: &Path) -> SceneError {
    SceneError::Segmentation {
        detail: unavailable_text(model),
    }
}

/// Segments `obs` with the ONNX model at `model` (its label images, if
/// any, are ignored). `geometric` gives the table and height thresholds.
pub fn segment(
    obs: &Observation,
    capsules: &[Capsule],
    model: &Path,
    opts: &LearnedOptions,
    geometric: &SegmentOptions,
    perception: &PerceptionOptions,
) -> Result<Segmented, SceneError> {
    let clock = Instant::now();
    crate::scene::perception::check_views(obs)?;
    let masks = run_model(obs, model)?;
    let inference = clock.elapsed().as_secs_f64();
    segment_masks(obs, capsules, &masks, opts, geometric, perception).map(|mut s| {
        s.stages.insert(0, ("model", inference));
        s
    })
}

/// The model's masks for every view.
#[cfg(feature = "onnx")]
fn run_model(obs: &Observation, model: &Path) -> Result<Vec<ViewMasks>, SceneError> {
    let mut m = runtime::Model::load(model)?;
    obs.views.iter().map(|v| m.masks(v)).collect()
}

#[cfg(not(feature = "onnx"))]
fn run_model(_: &Observation, model: &Path) -> Result<Vec<ViewMasks>, SceneError> {
    Err(unavailable(model))
}

/// Objects and parts from given masks (one [`ViewMasks`] per view).
pub fn segment_masks(
    obs: &Observation,
    capsules: &[Capsule],
    masks: &[ViewMasks],
    opts: &LearnedOptions,
    geometric: &SegmentOptions,
    perception: &PerceptionOptions,
) -> Result<Segmented, SceneError> {
    if masks.len() != obs.views.len() {
        return Err(SceneError::Segmentation {
            detail: format!("{} mask sets for {} cameras", masks.len(), obs.views.len()),
        });
    }
    for (v, m) in obs.views.iter().zip(masks) {
        let n = v.camera.width as usize * v.camera.height as usize;
        if m.width != v.camera.width
            || m.height != v.camera.height
            || m.masks.iter().any(|k| k.len() != n)
        {
            return Err(SceneError::Segmentation {
                detail: format!(
                    "camera `{}`: masks are not {}×{}",
                    v.camera.name, v.camera.width, v.camera.height
                ),
            });
        }
    }
    let mut stages = Vec::new();
    let mut clock = Instant::now();
    let fg = foreground::foreground(obs, capsules, geometric, perception)?;
    let arm = crate::scene::perception::arm_masks(obs, capsules);
    stages.push(("foreground", clock.elapsed().as_secs_f64()));
    clock = Instant::now();
    let trees: Vec<tree::ViewTree> = (0..obs.views.len())
        .map(|vi| tree::build(obs, &fg, arm[vi].as_deref(), vi, &masks[vi], opts))
        .collect();
    stages.push(("tree", clock.elapsed().as_secs_f64()));
    clock = Instant::now();
    let (images, table) = fuse::fuse(
        obs,
        &fg,
        &trees,
        opts,
        geometric.min_part_pixels,
        geometric.fill_passes,
    );
    stages.push(("fuse", clock.elapsed().as_secs_f64()));
    Ok(Segmented {
        images,
        table,
        stages,
    })
}

#[cfg(all(test, not(feature = "onnx")))]
mod tests {
    use super::*;

    #[test]
    fn without_the_feature_the_error_names_it() {
        let e = unavailable(Path::new("m.onnx")).to_string();
        assert!(e.contains("`onnx` feature") && e.contains("m.onnx"), "{e}");
        assert!(!AVAILABLE);
    }
}
