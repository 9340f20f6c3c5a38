//! The YOLOv8-seg output layout (Ultralytics' ONNX export; FastSAM uses
//! it too): the letterboxed input, and the decoding of `output0`
//! `[1, 4 + classes + coefficients, anchors]` and the prototypes `output1`
//! `[1, coefficients, h, w]` into instance masks at the camera's size.
//!
//! As Ultralytics' `LetterBox` (centred, `scaleup`, pad 114) and
//! `non_max_suppression` (a row is kept when its best class score is above
//! `conf_thresh`; NMS per class at `iou_thresh`; at most `max_det`). A
//! mask is the coefficients times the prototypes (logits), resampled
//! bilinearly to the letterboxed input and from there to the camera (the
//! letterbox undone), cropped to its box in the input frame, > 0.

use super::boxes::{self, Box4};
use super::resample::{self, Taps};
use super::LearnedOptions;
use crate::sensor::observation::RgbImage;

/// Ultralytics' letterbox pad value (0–255).
pub const PAD: f32 = 114.0;

/// Where a camera image lies in the model's input.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Letterbox {
    /// The input's size.
    pub input_w: usize,
    pub input_h: usize,
    /// The resized image's size and its top-left corner in the input.
    pub new_w: usize,
    pub new_h: usize,
    pub left: usize,
    pub top: usize,
}

impl Letterbox {
    /// A `w`×`h` image in an `input_w`×`input_h` input.
    pub fn new(w: usize, h: usize, input_w: usize, input_h: usize) -> Letterbox {
        let r = (input_h as f64 / h.max(1) as f64).min(input_w as f64 / w.max(1) as f64);
        let new_w = ((w as f64 * r).round_ties_even() as usize).clamp(1, input_w);
        let new_h = ((h as f64 * r).round_ties_even() as usize).clamp(1, input_h);
        let dw = (input_w - new_w) as f64 / 2.0;
        let dh = (input_h - new_h) as f64 / 2.0;
        Letterbox {
            input_w,
            input_h,
            new_w,
            new_h,
            left: (dw - 0.1).round_ties_even().max(0.0) as usize,
            top: (dh - 0.1).round_ties_even().max(0.0) as usize,
        }
    }

    /// The model input `[3, input_h, input_w]` in 0–1: the image resized
    /// bilinearly into its place, the rest 114 / 255.
    pub fn input(&self, rgb: &RgbImage) -> Vec<f32> {
        let (sw, sh) = (rgb.width as usize, rgb.height as usize);
        let (iw, ih) = (self.input_w, self.input_h);
        let mut out = vec![PAD / 255.0; 3 * iw * ih];
        for c in 0..3 {
            let plane: Vec<f32> = rgb.data.chunks_exact(3).map(|px| px[c] as f32).collect();
            let resized = resample::bilinear(&plane, sw, sh, self.new_w, self.new_h);
            let dst = &mut out[c * iw * ih..(c + 1) * iw * ih];
            for y in 0..self.new_h {
                for x in 0..self.new_w {
                    dst[(y + self.top) * iw + x + self.left] = resized[y * self.new_w + x] / 255.0;
                }
            }
        }
        out
    }

    /// Taps from `proto` samples along one axis to the camera's `cam`:
    /// proto → input, then the image's part of the input → camera.
    fn taps(proto: usize, input: usize, offset: usize, new: usize, cam: usize) -> Vec<Taps> {
        let to_input = resample::axis(proto, input);
        resample::compose(&to_input[offset..offset + new], &resample::axis(new, cam))
    }

    /// Input-frame coordinate (pixel index) of camera pixel `i` along an
    /// axis: the letterbox undone.
    fn input_index(i: usize, offset: usize, new: usize, cam: usize) -> f32 {
        offset as f32 + ((i as f32 + 0.5) * new as f32 / cam as f32 - 0.5).max(0.0)
    }
}

/// One detection: its box in the input frame, class, score and mask
/// coefficients.
#[derive(Clone, Debug, PartialEq)]
pub struct Detection {
    pub bbox: Box4,
    pub class: usize,
    pub score: f32,
    pub coefficients: Vec<f32>,
}

/// The detections of `output0` (`channels` × `anchors`, row-major as
/// exported) with `coefficients` mask coefficients per row, after the
/// score filter, per-class NMS and `max_det`.
pub fn detections(
    output0: &[f32],
    channels: usize,
    anchors: usize,
    coefficients: usize,
    opts: &LearnedOptions,
) -> Vec<Detection> {
    let classes = channels.saturating_sub(4 + coefficients);
    let at = |c: usize, a: usize| output0[c * anchors + a];
    let mut found = Vec::new();
    for a in 0..anchors {
        let (mut class, mut score) = (0, f32::NEG_INFINITY);
        for k in 0..classes {
            let s = at(4 + k, a);
            if s > score {
                (class, score) = (k, s);
            }
        }
        if !(score > opts.conf_thresh) {
            continue;
        }
        let (cx, cy, w, h) = (at(0, a), at(1, a), at(2, a), at(3, a));
        found.push(Detection {
            bbox: [cx - w / 2.0, cy - h / 2.0, cx + w / 2.0, cy + h / 2.0],
            class,
            score,
            coefficients: (0..coefficients).map(|k| at(4 + classes + k, a)).collect(),
        });
    }
    let bxs: Vec<Box4> = found.iter().map(|d| d.bbox).collect();
    let scores: Vec<f32> = found.iter().map(|d| d.score).collect();
    let classes: Vec<usize> = found.iter().map(|d| d.class).collect();
    let mut keep = boxes::nms(&bxs, &scores, &classes, opts.iou_thresh);
    keep.truncate(opts.max_det);
    keep.into_iter().map(|i| found[i].clone()).collect()
}

/// The camera-sized mask of every detection, from the prototypes
/// (`coefficients` planes of `pw`×`ph`).
pub fn masks(
    dets: &[Detection],
    protos: &[f32],
    pw: usize,
    ph: usize,
    lb: &Letterbox,
    cam_w: usize,
    cam_h: usize,
) -> Vec<Vec<bool>> {
    let xs = Letterbox::taps(pw, lb.input_w, lb.left, lb.new_w, cam_w);
    let ys = Letterbox::taps(ph, lb.input_h, lb.top, lb.new_h, cam_h);
    let in_x: Vec<f32> = (0..cam_w)
        .map(|u| Letterbox::input_index(u, lb.left, lb.new_w, cam_w))
        .collect();
    let in_y: Vec<f32> = (0..cam_h)
        .map(|v| Letterbox::input_index(v, lb.top, lb.new_h, cam_h))
        .collect();
    let plane = pw * ph;
    dets.iter()
        .map(|d| {
            let mut logits = vec![0.0f32; plane];
            for (k, &c) in d.coefficients.iter().enumerate() {
                if c == 0.0 {
                    continue;
                }
                for (l, p) in logits.iter_mut().zip(&protos[k * plane..(k + 1) * plane]) {
                    *l += c * p;
                }
            }
            let cam = resample::separable(&logits, pw, &xs, &ys);
            let [x0, y0, x1, y1] = d.bbox;
            cam.iter()
                .enumerate()
                .map(|(i, &l)| {
                    let (x, y) = (in_x[i % cam_w], in_y[i / cam_w]);
                    l > 0.0 && x >= x0 && x < x1 && y >= y0 && y < y1
                })
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_letterbox_is_centred_and_padded_with_114() {
        // 640×480 in 640×640: scale 1, 80 rows above and below.
        let lb = Letterbox::new(640, 480, 640, 640);
        assert_eq!((lb.new_w, lb.new_h, lb.left, lb.top), (640, 480, 0, 80));
        // 1280×720 in 640×640: scale 0.5, 640×360, (640 - 360) / 2 = 140.
        let lb = Letterbox::new(1280, 720, 640, 640);
        assert_eq!((lb.new_w, lb.new_h, lb.left, lb.top), (640, 360, 0, 140));
        // An odd pad: 3×1 in 4×4 → 4×1 (scale 4/3), dh = 1.5 → top 1.
        let lb = Letterbox::new(3, 1, 4, 4);
        assert_eq!((lb.new_w, lb.new_h, lb.left, lb.top), (4, 1, 0, 1));
        let rgb = RgbImage {
            width: 2,
            height: 1,
            data: vec![255, 0, 0, 255, 0, 0],
        };
        let lb = Letterbox::new(2, 1, 2, 2);
        // 2×1 in 2×2: dh = 0.5 → top round(0.4) = 0, the last row is pad.
        assert_eq!(lb.top, 0);
        let x = lb.input(&rgb);
        assert_eq!(&x[0..4], &[1.0, 1.0, PAD / 255.0, PAD / 255.0]);
        assert_eq!(&x[4..6], &[0.0, 0.0]);
    }

    fn opts() -> LearnedOptions {
        LearnedOptions::default()
    }

    /// `output0` of 2 classes, 2 coefficients and 4 anchors, column by column.
    fn output0(rows: &[[f32; 8]]) -> Vec<f32> {
        let mut out = vec![0.0; 8 * rows.len()];
        for (a, r) in rows.iter().enumerate() {
            for (c, v) in r.iter().enumerate() {
                out[c * rows.len() + a] = *v;
            }
        }
        out
    }

    #[test]
    fn rows_are_filtered_by_score_and_suppressed_per_class() {
        let o = output0(&[
            // cx, cy, w, h, class 0, class 1, coef 0, coef 1
            [10.0, 10.0, 10.0, 10.0, 0.9, 0.1, 1.0, 0.0],
            [11.0, 10.0, 10.0, 10.0, 0.8, 0.0, 0.0, 1.0], // IoU 0.818 with row 0
            [11.0, 10.0, 10.0, 10.0, 0.0, 0.7, 2.0, 0.0], // class 1: kept
            [30.0, 30.0, 4.0, 4.0, 0.2, 0.25, 1.0, 1.0],  // 0.25: not above
        ]);
        let d = detections(&o, 8, 4, 2, &opts());
        assert_eq!(d.len(), 2);
        assert_eq!(d[0].bbox, [5.0, 5.0, 15.0, 15.0]);
        assert_eq!((d[0].class, d[0].score), (0, 0.9));
        assert_eq!(d[0].coefficients, vec![1.0, 0.0]);
        assert_eq!((d[1].class, d[1].score), (1, 0.7));
        assert_eq!(d[1].coefficients, vec![2.0, 0.0]);
        let agnostic_max = LearnedOptions {
            max_det: 1,
            ..opts()
        };
        assert_eq!(detections(&o, 8, 4, 2, &agnostic_max).len(), 1);
    }

    #[test]
    fn a_mask_is_the_prototypes_cropped_to_its_box_with_the_letterbox_undone() {
        // A 4×2 camera in an 8×8 input: scale 2, 8×4 at top = 2. Prototypes
        // at the input's resolution (8×8): proto 0 = +1 on the left half,
        // proto 1 = +1 everywhere.
        let lb = Letterbox::new(4, 2, 8, 8);
        assert_eq!((lb.new_w, lb.new_h, lb.left, lb.top), (8, 4, 0, 2));
        let mut protos = vec![0.0; 2 * 64];
        for y in 0..8 {
            for x in 0..8 {
                protos[y * 8 + x] = if x < 4 { 1.0 } else { -1.0 };
                protos[64 + y * 8 + x] = 1.0;
            }
        }
        let det = |coefficients: Vec<f32>, bbox: Box4| Detection {
            bbox,
            class: 0,
            score: 0.9,
            coefficients,
        };
        let whole = [0.0, 0.0, 8.0, 8.0];
        let m = masks(
            &[
                det(vec![1.0, 0.0], whole),
                det(vec![0.0, 1.0], [4.0, 2.0, 8.0, 4.0]),
            ],
            &protos,
            8,
            8,
            &lb,
            4,
            2,
        );
        // Left half of the camera.
        assert_eq!(
            m[0],
            vec![true, true, false, false, true, true, false, false]
        );
        // The box covers input x 4–8 and rows 2–4, camera row 0 (input
        // rows 2.5 → index 2.5 ≥ 2) and its right half.
        assert_eq!(
            m[1],
            vec![false, false, true, true, false, false, false, false]
        );
    }
}
