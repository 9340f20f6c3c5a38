//! The optional learned segmenter: masks from a user's ONNX models, run
//! by tract, a pure-Rust runtime (cargo feature `onnx`, off by default; no
//! weights in the build). Three formats, recognised by their tensors
//! (docs/recordings.md has the tables and the export commands):
//!
//! - **SAM family**, `sam:ENCODER.onnx,DECODER.onnx`: the image encoder
//!   and segment-anything's exported prompt decoder, with SAM's automatic
//!   mask generation around them ([`sam`]);
//! - **YOLOv8-seg layout** (Ultralytics' export; FastSAM), `onnx:MODEL`:
//!   boxes, scores and mask coefficients, per-class NMS, masks from the
//!   prototypes, the letterbox undone ([`yolo`]);
//! - **copac's mask contract**, `onnx:MODEL` otherwise: one input f32
//!   `[1, 3, H, W]` (RGB 0–1), outputs `masks` `[1, N, h, w]` (logits) and
//!   optionally `scores` `[1, N]`; masks under
//!   [`LearnedOptions::min_score`] are dropped.
//!
//! The model is loaded once per run and kept in the [`ModelHandle`] the
//! segmenter carries ([`handle`]).
//!
//! **From masks to objects** ([`tree`], [`fuse`]): the pixels of the arm,
//! the table and the background are dropped exactly as the geometric path
//! does ([`crate::perception::segment::foreground`]); a mask most of whose
//! measured pixels are not on the table (the table, the wall, the arm)
//! is dropped. In each camera the masks nested in no other are objects,
//! the masks nested in an object its parts, and what of an object no part
//! covers is one more part; the cameras' objects and parts are then fused
//! through the 3-D points, and numbered and painted by the geometric
//! path's own Set-of-Mark code ([`crate::perception::segment::masks`]):
//! `object1`, `object1.part2`, largest first; a depth hole inside a mask
//! takes its label. The output is a [`Segmented`], what a recorded
//! segmentation gives.

pub mod boxes;
pub mod fuse;
pub mod handle;
pub mod resample;
#[cfg(feature = "onnx")]
pub mod runtime;
pub mod sam;
pub mod tree;
pub mod yolo;

pub use handle::{ModelHandle, ModelSpec, RunInfo};

use crate::perception::segment::{foreground, SegmentOptions, Segmented};
use crate::perception::{arm::Capsule, PerceptionOptions};
use crate::scene::error::SceneError;
use crate::sensor::observation::Observation;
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
    /// SAM: the prompt grid is this many points a side.
    pub points_per_side: usize,
    /// SAM: a mask is kept when its predicted IoU is above this …
    pub pred_iou_thresh: f32,
    /// … and its stability score (IoU of the mask at logit ± the offset)
    /// reaches this.
    pub stability_score_thresh: f32,
    pub stability_score_offset: f32,
    /// SAM: box NMS threshold (IoU).
    pub box_nms_thresh: f32,
    /// SAM: holes and islands smaller than this are removed, px (0: off).
    pub min_region_px: usize,
    /// YOLO-seg: a detection's best class score must be above this.
    pub conf_thresh: f32,
    /// YOLO-seg: per-class box NMS threshold (IoU).
    pub iou_thresh: f32,
    /// YOLO-seg: at most this many detections per image.
    pub max_det: usize,
    /// The input side, px, of a model whose input size is symbolic
    /// (None: YOLO-seg 640, SAM 1024); a fixed-size model keeps its own.
    pub image_size: Option<usize>,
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
            points_per_side: 32,
            pred_iou_thresh: 0.88,
            stability_score_thresh: 0.95,
            stability_score_offset: 1.0,
            box_nms_thresh: 0.7,
            min_region_px: 0,
            conf_thresh: 0.25,
            iou_thresh: 0.7,
            max_det: 300,
            image_size: None,
        }
    }
}

/// The option names [`LearnedOptions::set`] knows.
pub const OPTION_NAMES: &[&str] = &[
    "min_score",
    "min_mask_pixels",
    "min_foreground_share",
    "nested_share",
    "duplicate_iou",
    "match_share",
    "min_match_points",
    "depth_tolerance_mm",
    "points_per_side",
    "pred_iou_thresh",
    "stability_score_thresh",
    "stability_score_offset",
    "box_nms_thresh",
    "min_region_px",
    "conf_thresh",
    "iou_thresh",
    "max_det",
    "image_size",
];

impl LearnedOptions {
    /// True when `name` is one of this segmenter's options.
    pub fn knows(name: &str) -> bool {
        OPTION_NAMES.contains(&name)
    }

    /// Sets one option from `NAME=VALUE` (units in the name: `_mm`, `_px`).
    pub fn set(&mut self, assignment: &str) -> Result<(), String> {
        let (name, value) = assignment
            .split_once('=')
            .ok_or_else(|| format!("`{assignment}`: expected NAME=VALUE"))?;
        let (name, value) = (name.trim(), value.trim());
        let bad = |what: &str| format!("`{name}={value}`: {name} must be {what}");
        let share = |v: &str| -> Result<f64, String> {
            v.parse::<f64>()
                .ok()
                .filter(|x| (0.0..=1.0).contains(x))
                .ok_or_else(|| bad("a number from 0 to 1"))
        };
        let count = |v: &str, min: usize| -> Result<usize, String> {
            v.parse::<usize>()
                .ok()
                .filter(|&n| n >= min)
                .ok_or_else(|| bad(&format!("a whole number ≥ {min}")))
        };
        match name {
            "min_score" => self.min_score = share(value)? as f32,
            "min_mask_pixels" => self.min_mask_pixels = count(value, 1)?,
            "min_foreground_share" => self.min_foreground_share = share(value)?,
            "nested_share" => self.nested_share = share(value)?,
            "duplicate_iou" => self.duplicate_iou = share(value)?,
            "match_share" => self.match_share = share(value)?,
            "min_match_points" => self.min_match_points = count(value, 1)?,
            "depth_tolerance_mm" => {
                self.depth_tolerance = value
                    .parse::<f64>()
                    .ok()
                    .filter(|v| *v >= 0.0 && v.is_finite())
                    .ok_or_else(|| bad("a length ≥ 0 in mm"))?
                    / 1000.0
            }
            "points_per_side" => self.points_per_side = count(value, 1)?,
            "pred_iou_thresh" => self.pred_iou_thresh = share(value)? as f32,
            "stability_score_thresh" => self.stability_score_thresh = share(value)? as f32,
            "stability_score_offset" => {
                self.stability_score_offset = value
                    .parse::<f32>()
                    .ok()
                    .filter(|v| *v >= 0.0 && v.is_finite())
                    .ok_or_else(|| bad("a logit offset ≥ 0"))?
            }
            "box_nms_thresh" => self.box_nms_thresh = share(value)? as f32,
            "min_region_px" => self.min_region_px = count(value, 0)?,
            "conf_thresh" => self.conf_thresh = share(value)? as f32,
            "iou_thresh" => self.iou_thresh = share(value)? as f32,
            "max_det" => self.max_det = count(value, 1)?,
            "image_size" => {
                let side = count(value, 32)?;
                if side % 32 != 0 {
                    return Err(bad("a multiple of 32 px"));
                }
                self.image_size = Some(side);
            }
            _ => {
                return Err(format!(
                    "unknown learned segmenter option `{name}` ({})",
                    OPTION_NAMES.join(", ")
                ))
            }
        }
        Ok(())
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

/// What a build without the `onnx` feature says to `onnx:MODEL` or
/// `sam:E,D`.
pub fn unavailable_text(spec: &ModelSpec) -> String {
    format!(
        "{spec}: this copac was built without the `onnx` feature; rebuild with `cargo build --release --features onnx`"
    )
}

/// The error of a build without the `onnx` feature.
pub fn unavailable(spec: &ModelSpec) -> SceneError {
    SceneError::Segmentation {
        detail: unavailable_text(spec),
    }
}

/// Segments `obs` with `model` (its label images, if any, are ignored),
/// loading it if this run has not yet. `geometric` gives the table and
/// height thresholds.
pub fn segment(
    obs: &Observation,
    capsules: &[Capsule],
    model: &ModelHandle,
    opts: &LearnedOptions,
    geometric: &SegmentOptions,
    perception: &PerceptionOptions,
) -> Result<(Segmented, RunInfo), SceneError> {
    let clock = Instant::now();
    crate::perception::check_views(obs)?;
    let (masks, info) = model.run(obs, opts)?;
    let inference = clock.elapsed().as_secs_f64();
    let mut seg = segment_masks(obs, capsules, &masks, opts, geometric, perception)?;
    seg.stages.insert(0, ("model", inference));
    Ok((seg, info))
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
    // A model's mask says where its object ends; dropping depth halos is
    // the geometric segmenter's guess at that, and it eats the border of an
    // object coloured like the table, so it is left out here.
    let trusted = SegmentOptions {
        halo_pixels: 0,
        ..geometric.clone()
    };
    let fg = foreground::foreground(obs, capsules, &trusted, perception)?;
    let arm = crate::perception::arm_masks(obs, capsules);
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
        let e = unavailable(&ModelSpec::Onnx("m.onnx".into())).to_string();
        assert!(
            e.contains("`onnx` feature") && e.contains("onnx:m.onnx"),
            "{e}"
        );
        assert!(!AVAILABLE);
    }
}

#[cfg(test)]
mod option_tests {
    use super::*;

    #[test]
    fn options_are_set_by_name_with_units_and_checked() {
        let mut o = LearnedOptions::default();
        o.set("points_per_side=16").unwrap();
        o.set("pred_iou_thresh = 0.8").unwrap();
        o.set("depth_tolerance_mm=5").unwrap();
        o.set("image_size=1024").unwrap();
        assert_eq!(o.points_per_side, 16);
        assert_eq!(o.pred_iou_thresh, 0.8);
        assert!((o.depth_tolerance - 0.005).abs() < 1e-12);
        assert_eq!(o.image_size, Some(1024));
        for bad in [
            "points_per_side=0",
            "pred_iou_thresh=1.5",
            "image_size=1000",
            "max_det=x",
            "points_per_side",
        ] {
            assert!(o.set(bad).is_err(), "{bad}");
        }
        let e = o.set("voxel_mm=5").unwrap_err();
        assert!(
            e.contains("unknown") && e.contains("points_per_side"),
            "{e}"
        );
        assert!(LearnedOptions::knows("conf_thresh") && !LearnedOptions::knows("voxel_mm"));
        // SAM's and Ultralytics' defaults.
        let d = LearnedOptions::default();
        assert_eq!(
            (
                d.points_per_side,
                d.pred_iou_thresh,
                d.stability_score_thresh
            ),
            (32, 0.88, 0.95)
        );
        assert_eq!(
            (d.stability_score_offset, d.box_nms_thresh, d.min_region_px),
            (1.0, 0.7, 0)
        );
        assert_eq!((d.conf_thresh, d.iou_thresh, d.max_det), (0.25, 0.7, 300));
    }
}
