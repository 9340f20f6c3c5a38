//! SAM's automatic mask generation (segment-anything's
//! `automatic_mask_generator.py`, one crop layer) around the two-file
//! ONNX export: the image to the encoder's input, a grid of point prompts
//! for the decoder, and the filters on what it returns.
//!
//! Per point, the decoder's multimask outputs (tokens 1–3 of 4, as
//! `multimask_output=True`; a single-mask export's one) are kept when the
//! predicted IoU is above `pred_iou_thresh`, upsampled to the camera as
//! SAM's `postprocess_masks` does (low-res → encoder size, crop to the
//! resized image, → camera), kept when the stability score reaches
//! `stability_score_thresh`, and thresholded at 0. Then box NMS at
//! `box_nms_thresh` by predicted IoU, and, with `min_region_px` > 0,
//! small holes and islands removed and NMS once more (unchanged masks
//! first), as SAM's `postprocess_small_regions`.

use super::boxes::{self, Box4};
use super::resample::{self, Taps};
use super::LearnedOptions;
use crate::sensor::observation::RgbImage;

/// SAM's pixel mean and std (0–255 RGB).
pub const PIXEL_MEAN: [f32; 3] = [123.675, 116.28, 103.53];
pub const PIXEL_STD: [f32; 3] = [58.395, 57.12, 57.375];

/// The image size after SAM's `ResizeLongestSide` to `long`: (h, w).
pub fn preprocess_shape(h: usize, w: usize, long: usize) -> (usize, usize) {
    let scale = long as f64 / h.max(w).max(1) as f64;
    let r = |v: usize| ((v as f64 * scale + 0.5).floor() as usize).max(1);
    (r(h), r(w))
}

/// The encoder input, `[3, size, size]`: the image resized bilinearly
/// with its longest side to `size`, normalised by SAM's mean and std,
/// zero-padded at the bottom and right.
pub fn encoder_input(rgb: &RgbImage, size: usize) -> Vec<f32> {
    let (sw, sh) = (rgb.width as usize, rgb.height as usize);
    let (nh, nw) = preprocess_shape(sh, sw, size);
    let mut out = vec![0.0; 3 * size * size];
    for c in 0..3 {
        let plane: Vec<f32> = rgb.data.chunks_exact(3).map(|px| px[c] as f32).collect();
        let resized = resample::bilinear(&plane, sw, sh, nw, nh);
        let dst = &mut out[c * size * size..(c + 1) * size * size];
        for y in 0..nh.min(size) {
            for x in 0..nw.min(size) {
                dst[y * size + x] = (resized[y * nw + x] - PIXEL_MEAN[c]) / PIXEL_STD[c];
            }
        }
    }
    out
}

/// SAM's `build_point_grid(n)` in 0–1: n×n cell centres, x fastest.
pub fn point_grid(n: usize) -> Vec<[f32; 2]> {
    let side: Vec<f32> = (0..n)
        .map(|i| (2 * i + 1) as f32 / (2 * n) as f32)
        .collect();
    side.iter()
        .flat_map(|&y| side.iter().map(move |&x| [x, y]))
        .collect()
}

/// Grid point `p` (0–1) of a `w`×`h` image, in the encoder's frame
/// (`apply_coords`): x·w·nw/w, y·h·nh/h.
pub fn prompt(p: [f32; 2], w: usize, h: usize, size: usize) -> [f32; 2] {
    let (nh, nw) = preprocess_shape(h, w, size);
    let (px, py) = (p[0] * w as f32, p[1] * h as f32);
    [px * nw as f32 / w as f32, py * nh as f32 / h as f32]
}

/// SAM's `calculate_stability_score`: the IoU of the mask at logit
/// `threshold + offset` and at `threshold - offset` (0 for an empty one).
pub fn stability(logits: &[f32], threshold: f32, offset: f32) -> f32 {
    let inter = logits.iter().filter(|&&l| l > threshold + offset).count();
    let union = logits.iter().filter(|&&l| l > threshold - offset).count();
    if union == 0 {
        0.0
    } else {
        inter as f32 / union as f32
    }
}

/// Resampling of the decoder's low-res masks to the camera, SAM's
/// `postprocess_masks`: low-res → `size`², cropped to the resized image,
/// → camera, each bilinear; composed into one set of taps per axis.
pub struct Upsampler {
    xs: Vec<Taps>,
    ys: Vec<Taps>,
    low_w: usize,
}

impl Upsampler {
    pub fn new(low_w: usize, low_h: usize, size: usize, cam_w: usize, cam_h: usize) -> Self {
        let (nh, nw) = preprocess_shape(cam_h, cam_w, size);
        let xs = resample::compose(
            &resample::axis(low_w, size)[..nw.min(size)],
            &resample::axis(nw.min(size), cam_w),
        );
        let ys = resample::compose(
            &resample::axis(low_h, size)[..nh.min(size)],
            &resample::axis(nh.min(size), cam_h),
        );
        Upsampler { xs, ys, low_w }
    }

    /// One low-res mask's logits at the camera's resolution.
    pub fn logits(&self, low: &[f32]) -> Vec<f32> {
        resample::separable(low, self.low_w, &self.xs, &self.ys)
    }
}

/// A mask that passed the filters, packed one bit a pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct Candidate {
    pub bits: Vec<u64>,
    pub bbox: Box4,
    pub predicted_iou: f32,
    pub stability: f32,
}

fn pack(mask: &[bool]) -> Vec<u64> {
    let mut bits = vec![0u64; mask.len().div_ceil(64)];
    for (i, _) in mask.iter().enumerate().filter(|(_, m)| **m) {
        bits[i / 64] |= 1 << (i % 64);
    }
    bits
}

fn unpack(bits: &[u64], n: usize) -> Vec<bool> {
    (0..n).map(|i| bits[i / 64] >> (i % 64) & 1 == 1).collect()
}

/// Which of a decoder's `m` outputs are SAM's multimask outputs.
pub fn multimask_tokens(m: usize) -> std::ops::Range<usize> {
    if m == 4 {
        1..4
    } else {
        0..m
    }
}

/// The candidates among one prompt's `low`-res masks (`m` planes) with
/// their predicted IoUs, at the camera's resolution (`cam_w` wide).
pub fn candidates(
    low: &[f32],
    ious: &[f32],
    up: &Upsampler,
    cam_w: usize,
    opts: &LearnedOptions,
) -> Vec<Candidate> {
    let m = ious.len();
    let plane = low.len() / m.max(1);
    let mut out = Vec::new();
    for k in multimask_tokens(m) {
        let predicted_iou = ious[k];
        if opts.pred_iou_thresh > 0.0 && !(predicted_iou > opts.pred_iou_thresh) {
            continue;
        }
        let logits = up.logits(&low[k * plane..(k + 1) * plane]);
        let s = stability(&logits, 0.0, opts.stability_score_offset);
        if opts.stability_score_thresh > 0.0 && !(s >= opts.stability_score_thresh) {
            continue;
        }
        let mask: Vec<bool> = logits.iter().map(|&l| l > 0.0).collect();
        out.push(Candidate {
            bbox: boxes::mask_box(&mask, cam_w),
            bits: pack(&mask),
            predicted_iou,
            stability: s,
        });
    }
    out
}

/// Box NMS over every prompt's candidates, then small-region removal:
/// the image's masks, best predicted IoU first.
pub fn finish(cands: Vec<Candidate>, w: usize, h: usize, opts: &LearnedOptions) -> Vec<Vec<bool>> {
    let bxs: Vec<Box4> = cands.iter().map(|c| c.bbox).collect();
    let scores: Vec<f32> = cands.iter().map(|c| c.predicted_iou).collect();
    let one_class = vec![0; cands.len()];
    let kept = boxes::nms(&bxs, &scores, &one_class, opts.box_nms_thresh);
    let masks: Vec<Vec<bool>> = kept
        .iter()
        .map(|&i| unpack(&cands[i].bits, w * h))
        .collect();
    if opts.min_region_px == 0 || masks.is_empty() {
        return masks;
    }
    let mut cleaned = Vec::with_capacity(masks.len());
    let mut unchanged = Vec::with_capacity(masks.len());
    for m in masks {
        let (m, holes) = remove_small_regions(&m, w, h, opts.min_region_px, true);
        let (m, islands) = remove_small_regions(&m, w, h, opts.min_region_px, false);
        unchanged.push(if holes || islands { 0.0 } else { 1.0 });
        cleaned.push(m);
    }
    let bxs: Vec<Box4> = cleaned.iter().map(|m| boxes::mask_box(m, w)).collect();
    let keep = boxes::nms(&bxs, &unchanged, &vec![0; bxs.len()], opts.box_nms_thresh);
    keep.into_iter().map(|i| cleaned[i].clone()).collect()
}

/// SAM's `remove_small_regions`: holes (`holes`) or islands under `area`
/// pixels removed, 8-connected; with every island small the largest stays.
/// Returns the mask and whether it changed.
pub fn remove_small_regions(
    mask: &[bool],
    w: usize,
    h: usize,
    area: usize,
    holes: bool,
) -> (Vec<bool>, bool) {
    let working: Vec<bool> = mask.iter().map(|&m| m != holes).collect();
    let (label, sizes) = components(&working, w, h);
    let small: Vec<bool> = sizes.iter().map(|&s| s < area).collect();
    if !small.iter().any(|&s| s) {
        return (mask.to_vec(), false);
    }
    let out: Vec<bool> = if holes {
        // Mask pixels stay; small holes are filled.
        label
            .iter()
            .map(|&l| l == 0 || small[l as usize - 1])
            .collect()
    } else {
        let mut keep: Vec<bool> = small.iter().map(|&s| !s).collect();
        if !keep.iter().any(|&k| k) {
            let largest = (0..sizes.len()).max_by_key(|&i| (sizes[i], std::cmp::Reverse(i)));
            if let Some(i) = largest {
                keep[i] = true;
            }
        }
        label
            .iter()
            .map(|&l| l != 0 && keep[l as usize - 1])
            .collect()
    };
    (out, true)
}

/// 8-connected components of the set pixels: per pixel its component
/// (1-based; 0 = unset), and each component's size.
fn components(set: &[bool], w: usize, h: usize) -> (Vec<u32>, Vec<usize>) {
    let mut label = vec![0u32; set.len()];
    let mut sizes = Vec::new();
    let mut stack = Vec::new();
    for start in 0..set.len() {
        if !set[start] || label[start] != 0 {
            continue;
        }
        let l = sizes.len() as u32 + 1;
        let mut size = 0;
        label[start] = l;
        stack.push(start);
        while let Some(i) = stack.pop() {
            size += 1;
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                        continue;
                    }
                    let j = ny as usize * w + nx as usize;
                    if set[j] && label[j] == 0 {
                        label[j] = l;
                        stack.push(j);
                    }
                }
            }
        }
        sizes.push(size);
    }
    (label, sizes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_and_the_prompts_are_sams() {
        // n = 2: centres at 1/4 and 3/4, x fastest.
        assert_eq!(
            point_grid(2),
            vec![[0.25, 0.25], [0.75, 0.25], [0.25, 0.75], [0.75, 0.75]]
        );
        assert_eq!(point_grid(32).len(), 1024);
        assert_eq!(point_grid(32)[0], [1.0 / 64.0, 1.0 / 64.0]);
        // 640×480 → 1024×768: (0.25, 0.75) is pixel (160, 360) → (256, 576).
        assert_eq!(preprocess_shape(480, 640, 1024), (768, 1024));
        assert_eq!(prompt([0.25, 0.75], 640, 480, 1024), [256.0, 576.0]);
        // 480×640 portrait and an odd size: floor(x·scale + 0.5).
        assert_eq!(preprocess_shape(640, 480, 1024), (1024, 768));
        assert_eq!(preprocess_shape(333, 500, 1024), (682, 1024));
    }

    #[test]
    fn the_encoder_input_is_normalised_and_padded() {
        // 2×1 image → 4×2 of an 4×4 input; the rest is 0 (padding).
        let rgb = RgbImage {
            width: 2,
            height: 1,
            data: vec![255, 0, 0, 255, 0, 0],
        };
        let x = encoder_input(&rgb, 4);
        assert_eq!(x.len(), 48);
        let r = (255.0 - PIXEL_MEAN[0]) / PIXEL_STD[0];
        let g = (0.0 - PIXEL_MEAN[1]) / PIXEL_STD[1];
        for y in 0..2 {
            for i in 0..4 {
                assert!((x[y * 4 + i] - r).abs() < 1e-5);
                assert!((x[16 + y * 4 + i] - g).abs() < 1e-5);
            }
        }
        assert!(x[8..16].iter().all(|v| *v == 0.0));
    }

    #[test]
    fn stability_is_the_iou_of_the_shifted_cutoffs() {
        // > 1: 2 pixels; > -1: 4 pixels.
        assert_eq!(stability(&[3.0, 1.5, 0.5, -0.5, -2.0], 0.0, 1.0), 0.5);
        assert_eq!(stability(&[-3.0, -2.0], 0.0, 1.0), 0.0);
        assert_eq!(multimask_tokens(4), 1..4);
        assert_eq!(multimask_tokens(1), 0..1);
    }

    fn opts() -> LearnedOptions {
        LearnedOptions::default()
    }

    #[test]
    fn candidates_keep_the_multimask_outputs_that_pass_both_filters() {
        // Four 2×2 low-res masks onto a 2×2 camera (encoder size 2: no
        // resampling). Token 0 is not a multimask output; token 1 has a low
        // IoU; token 2 is unstable (logits 0.5 between the cutoffs); token
        // 3 passes: its left column.
        let low = [
            9.0, 9.0, 9.0, 9.0, // token 0
            9.0, 9.0, 9.0, 9.0, // token 1
            5.0, 0.5, 5.0, 0.5, // token 2
            5.0, -5.0, 5.0, -5.0, // token 3
        ];
        let up = Upsampler::new(2, 2, 2, 2, 2);
        let c = candidates(&low, &[0.99, 0.5, 0.99, 0.9], &up, 2, &opts());
        assert_eq!(c.len(), 1);
        assert_eq!(c[0].predicted_iou, 0.9);
        assert_eq!(c[0].stability, 1.0);
        assert_eq!(c[0].bbox, [0.0, 0.0, 0.0, 1.0]);
        assert_eq!(unpack(&c[0].bits, 4), vec![true, false, true, false]);
    }

    #[test]
    fn nms_keeps_the_best_of_overlapping_masks() {
        let cand = |m: &[bool], iou: f32| Candidate {
            bits: pack(m),
            bbox: boxes::mask_box(m, 4),
            predicted_iou: iou,
            stability: 1.0,
        };
        let a = [true, true, true, false];
        let b = [true, true, true, true];
        let c = [false, false, false, true];
        // Two rows each (a one-row box has no area).
        let two = |m: &[bool; 4]| -> Vec<bool> { m.iter().chain(m.iter()).copied().collect() };
        let cands = vec![
            cand(&two(&a), 0.9),
            cand(&two(&b), 0.95),
            cand(&two(&c), 0.89),
        ];
        // Boxes [0,0,2,1] (area 2), [0,0,3,1] (3), [3,0,3,1] (0):
        // IoU(a, b) = 2/3 < 0.7, so all three stay, best first.
        let out = finish(cands.clone(), 4, 2, &opts());
        assert_eq!(out, vec![two(&b), two(&a), two(&c)]);
        let tight = LearnedOptions {
            box_nms_thresh: 0.6,
            ..opts()
        };
        assert_eq!(finish(cands, 4, 2, &tight), vec![two(&b), two(&c)]);
    }

    #[test]
    fn small_holes_and_islands_go() {
        // 5×3: a 3×3 block with a one-pixel hole, and an island at (4, 0).
        let mut m = vec![false; 15];
        for y in 0..3 {
            for x in 0..3 {
                m[y * 5 + x] = !(x == 1 && y == 1);
            }
        }
        m[4] = true;
        let (filled, changed) = remove_small_regions(&m, 5, 3, 2, true);
        assert!(changed && filled[6]);
        // The background (5 pixels, one component) stays.
        assert!(!filled[3] && !filled[8]);
        let (clean, changed) = remove_small_regions(&filled, 5, 3, 2, false);
        assert!(changed && !clean[4] && clean[0]);
        assert_eq!(clean.iter().filter(|&&p| p).count(), 9);
        // Every island small: the largest stays.
        let (largest, _) = remove_small_regions(&filled, 5, 3, 100, false);
        assert_eq!(largest.iter().filter(|&&p| p).count(), 9);
        let (same, changed) = remove_small_regions(&clean, 5, 3, 2, false);
        assert!(!changed && same == clean);
    }
}
