//! The tiny ONNX models of the learned segmenter's tests and benchmark,
//! written with [`crate::onnx_proto`]: fixed weights, no file shipped.
//!
//! **Colour masks**: a 1×1 convolution computes half-planes of the
//! colour cube through the origin (a·r + g·b + c·b > 0 keeps its sign under
//! any shading, and one brightness bound for the dark button base); the
//! minimum of a few is one colour class, the maximum of two (base, red
//! cap) one object. Masks: stick, button, button cap (a part), and the
//! three distractors' colours of `press_button`; then two masks the
//! segmenter must drop: all objects (low score), and the whole image.
//!
//! **YOLOv8-seg** (Ultralytics' `export format=onnx` signature: input
//! `images` `[1, 3, 640, 640]`, `output0` `[1, 4 + 8 + 32, 8400]`,
//! `output1` `[1, 32, 160, 160]`): the prototypes are the colour masks
//! pooled 4×4 (channels 0–7; 8–31 zero). The head is fixed: anchor k
//! (k < 8) is class k with a box over the letterboxed image, its score
//! that of colour mask k, its coefficients one-hot on prototype k. Anchor
//! 8 is a class-0 duplicate of anchor 0 (score 0.85) whose mask would be
//! all objects together: per-class NMS must drop it. The rest score 0.
//!
//! **SAM** (segment-anything's two-file export signatures): the encoder
//! `image` `[1, 3, 1024, 1024]` (normalised by SAM's pixel mean and std)
//! → `image_embeddings` `[1, 256, 64, 64]`: the colour masks, the
//! normalisation folded into their convolution, pooled 16×16 into
//! channels 0–7 (8–255 zero). The decoder (inputs `image_embeddings`,
//! `point_coords` `[1, N, 2]`, `point_labels` `[1, N]`, `mask_input`
//! `[1, 1, 256, 256]`, `has_mask_input` `[1]`, `orig_im_size` `[2]`;
//! outputs `masks`, `iou_predictions` `[1, 4]`, `low_res_masks`
//! `[1, 4, 256, 256]`): each point with label 1 weighs the embedding
//! cells around it (a one-cell tent); the sign of each colour channel
//! there gates it (sigmoid), and the four outputs are the gated channels
//! of one level each, × 2000: token 0 (SAM's single-mask output, which the
//! generator skips) everything, token 1 the button cap (a part), token 2
//! the objects, token 3 the whole image and all objects together. A
//! token's predicted IoU is the gated score of its channels: 0.95, but
//! 0.5 for all objects together, so that the IoU filter drops that mask
//! (the tree drops the whole image's).
#![allow(dead_code)]

use crate::onnx_proto::{model, node, tensor, tensor_i64, value, Attr, Dim, Pb};
use copac::perception::learned::sam::{PIXEL_MEAN, PIXEL_STD};
use std::path::{Path, PathBuf};

/// Half-planes (r, g, b weights, bias) on RGB in 0–1.
pub const HALF_PLANES: [[f32; 4]; 12] = [
    [-0.12, -0.12, 0.88, 0.0], // 0: b > 0.12 S (S = r + g + b)
    [0.22, 0.22, -0.78, 0.0],  // 1: b < 0.22 S
    [-0.25, 0.75, -0.25, 0.0], // 2: g > 0.25 S
    [-1.0, -1.0, -1.0, 0.7],   // 3: dark, S < 0.7
    [-0.25, -0.25, 0.75, 0.0], // 4: b > 0.25 S
    [0.75, -0.25, -0.25, 0.0], // 5: r > 0.25 S
    [0.14, 0.14, -0.86, 0.0],  // 6: b < 0.14 S
    [0.2, -0.8, 0.2, 0.0],     // 7: g < 0.2 S
    [-0.14, -0.14, 0.86, 0.0], // 8: b > 0.14 S
    [0.11, 0.11, -0.89, 0.0],  // 9: b < 0.11 S
    [-0.42, -0.42, 0.58, 0.0], // 10: b > 0.42 S
    [1.0, 1.0, 1.0, 0.0],      // 11: anything
];

/// Mask names in output order, with their scores.
pub const MASKS: [(&str, f32); 8] = [
    ("stick", 0.9),
    ("button", 0.9),
    ("cap", 0.8),
    ("can", 0.9),
    ("block", 0.9),
    ("box", 0.9),
    ("all_objects", 0.1),
    ("whole_image", 0.9),
];

/// Nodes and weights computing the colour masks `[1, 8, H, W]` (in
/// [`MASKS`] order, logits × `gain`) as `out` from `input`, an RGB image
/// whose channel c is `(v / 255 - mean[c]) / std[c]` for 8-bit value v
/// (`mean` 0 and `std` 1: plain 0–1). The normalisation is folded into
/// the 1×1 convolution: a·v/255 + b = a·std·x + (a·mean + b).
pub fn colour_masks(
    input: &str,
    out: &str,
    mean: [f32; 3],
    std: [f32; 3],
    gain: f32,
) -> (Vec<Pb>, Vec<Pb>) {
    let channels = HALF_PLANES.len();
    let weights: Vec<f32> = HALF_PLANES
        .iter()
        .flat_map(|h| (0..3).map(move |c| gain * h[c] * std[c]))
        .collect();
    let bias: Vec<f32> = HALF_PLANES
        .iter()
        .map(|h| gain * (h[3] + (0..3).map(|c| h[c] * mean[c]).sum::<f32>()))
        .collect();
    let h: Vec<String> = (0..channels).map(|i| format!("h{i}")).collect();
    let hs: Vec<&str> = h.iter().map(String::as_str).collect();
    let names: Vec<&str> = MASKS.iter().map(|m| m.0).collect();
    let nodes = vec![
        node("Conv", &[input, "w", "b"], &["h"], vec![]),
        node("Split", &["h"], &hs, vec![Attr::Int("axis", 1)]),
        node("Min", &["h0", "h1", "h2"], &["stick"], vec![]),
        node("Min", &["h3", "h2", "h4", "h5"], &["base"], vec![]),
        node("Min", &["h6", "h7"], &["cap"], vec![]),
        node("Min", &["h8", "h7"], &["can"], vec![]),
        node("Min", &["h9", "h2"], &["block"], vec![]),
        node("Max", &["h10", "h10"], &["box"], vec![]),
        node("Max", &["base", "cap"], &["button"], vec![]),
        node("Max", &["stick", "button"], &["all_objects"], vec![]),
        node("Max", &["h11", "h11"], &["whole_image"], vec![]),
        node("Concat", &names, &[out], vec![Attr::Int("axis", 1)]),
    ];
    let weights = vec![
        tensor("w", &[channels as i64, 3, 1, 1], &weights),
        tensor("b", &[channels as i64], &bias),
    ];
    (nodes, weights)
}

/// Plain 0–1 RGB.
pub const PLAIN: ([f32; 3], [f32; 3]) = ([0.0; 3], [1.0; 3]);

/// How a mask model (copac's contract) deviates from the plain one.
#[derive(Clone, Copy)]
pub struct MaskVariant {
    /// Input shape; H and W symbolic unless given.
    pub input: [Dim; 4],
    /// Masks pooled 2×2 (low-resolution logits, as SAM's decoder gives).
    pub pool: bool,
    /// Length of the scores output (None: no scores).
    pub scores: Option<usize>,
    /// Masks reduced to [1, N] (a broken export).
    pub flat_masks: bool,
    /// A second, unused input.
    pub two_inputs: bool,
}

pub const MASK_DYNAMIC: MaskVariant = MaskVariant {
    input: [
        Dim::Value(1),
        Dim::Value(3),
        Dim::Param("H"),
        Dim::Param("W"),
    ],
    pool: false,
    scores: Some(MASKS.len()),
    flat_masks: false,
    two_inputs: false,
};

pub fn write_mask_model(dir: &Path, name: &str, v: MaskVariant) -> PathBuf {
    let channels = HALF_PLANES.len();
    let in_channels = match v.input[1] {
        Dim::Value(c) => c,
        Dim::Param(_) => 3,
    };
    let masks_out = if v.pool || v.flat_masks {
        "masks_full"
    } else {
        "masks"
    };
    let (mut nodes, mut weights) = colour_masks("image", masks_out, PLAIN.0, PLAIN.1, 1.0);
    if in_channels != 3 {
        weights[0] = tensor(
            "w",
            &[channels as i64, in_channels, 1, 1],
            &vec![0.5; channels * in_channels as usize],
        );
    }
    if v.pool {
        nodes.push(node(
            "AveragePool",
            &["masks_full"],
            &["masks"],
            vec![
                Attr::Ints("kernel_shape", &[2, 2]),
                Attr::Ints("strides", &[2, 2]),
            ],
        ));
    }
    if v.flat_masks {
        nodes.push(node(
            "ReduceMean",
            &["masks_full"],
            &["masks"],
            vec![Attr::Ints("axes", &[2, 3]), Attr::Int("keepdims", 0)],
        ));
    }
    let mut outputs = vec![value("masks", None)];
    if let Some(n) = v.scores {
        let s: Vec<f32> = (0..n).map(|k| MASKS.get(k).map_or(0.9, |m| m.1)).collect();
        nodes.push(node(
            "Constant",
            &[],
            &["scores"],
            vec![Attr::Tensor(
                "value",
                tensor("scores_value", &[1, n as i64], &s),
            )],
        ));
        outputs.push(value("scores", None));
    }
    let mut inputs = vec![value("image", Some(&v.input))];
    if v.two_inputs {
        inputs.push(value("prompt", Some(&[Dim::Value(1), Dim::Value(2)])));
    }
    let bytes = model(nodes, weights, inputs, outputs);
    let path = dir.join(name);
    std::fs::write(&path, bytes).expect("write model");
    path
}

const CLASSES: usize = 8;
const COEFFICIENTS: usize = 32;
const ANCHORS: usize = 8400;

/// How a tiny YOLOv8-seg export deviates from the standard one.
#[derive(Clone, Copy)]
pub struct YoloExport {
    /// Anchor 8 (the duplicate) in class 0 (true) or a class of its own.
    pub duplicate_same_class: bool,
    /// Prototype channels (32 in every real export).
    pub coefficients: usize,
}

pub const YOLO_STANDARD: YoloExport = YoloExport {
    duplicate_same_class: true,
    coefficients: COEFFICIENTS,
};

/// The head `[4 + CLASSES + k, ANCHORS]`, channel-major as exported.
fn yolo_head(e: YoloExport) -> Vec<f32> {
    let channels = 4 + CLASSES + e.coefficients;
    let mut h = vec![0.0; channels * ANCHORS];
    let mut set = |c: usize, a: usize, v: f32| h[c * ANCHORS + a] = v;
    // The letterboxed 640×480 image: x 0–640, y 80–560.
    let anchor = |set: &mut dyn FnMut(usize, usize, f32),
                  a: usize,
                  class: usize,
                  score: f32,
                  proto: usize| {
        for (c, v) in [320.0, 320.0, 640.0, 480.0].into_iter().enumerate() {
            set(c, a, v);
        }
        set(4 + class, a, score);
        set(4 + CLASSES + proto, a, 1.0);
    };
    for (k, (_, score)) in MASKS.iter().enumerate() {
        anchor(&mut set, k, k, *score, k);
    }
    // Class 6's own anchor (all objects, 0.1) is under the score filter.
    let class = if e.duplicate_same_class { 0 } else { 6 };
    anchor(&mut set, 8, class, 0.85, 6);
    h
}

pub fn write_yolo(dir: &Path, name: &str, e: YoloExport) -> PathBuf {
    let (mut nodes, mut weights) = colour_masks("images", "colours", PLAIN.0, PLAIN.1, 1.0);
    let extra = e.coefficients - CLASSES;
    nodes.push(node(
        "AveragePool",
        &["colours"],
        &["pooled"],
        vec![
            Attr::Ints("kernel_shape", &[4, 4]),
            Attr::Ints("strides", &[4, 4]),
        ],
    ));
    if extra == 0 {
        nodes.push(node("Identity", &["pooled"], &["output1"], vec![]));
    } else {
        nodes.push(node(
            "Concat",
            &["pooled", "zeros"],
            &["output1"],
            vec![Attr::Int("axis", 1)],
        ));
        weights.push(tensor(
            "zeros",
            &[1, extra as i64, 160, 160],
            &vec![0.0; extra * 160 * 160],
        ));
    }
    nodes.push(node("Identity", &["head"], &["output0"], vec![]));
    let channels = 4 + CLASSES + e.coefficients;
    weights.push(tensor(
        "head",
        &[1, channels as i64, ANCHORS as i64],
        &yolo_head(e),
    ));
    let input = [
        Dim::Value(1),
        Dim::Value(3),
        Dim::Value(640),
        Dim::Value(640),
    ];
    let bytes = model(
        nodes,
        weights,
        vec![value("images", Some(&input))],
        vec![value("output0", None), value("output1", None)],
    );
    let path = dir.join(name);
    std::fs::write(&path, bytes).expect("write model");
    path
}

/// Which decoder output (token) each colour channel belongs to.
fn token_of(name: &str) -> usize {
    match name {
        "cap" => 1,
        "all_objects" | "whole_image" => 3,
        _ => 2,
    }
}

pub fn write_sam_encoder(dir: &Path) -> PathBuf {
    let mean = PIXEL_MEAN.map(|m| m / 255.0);
    let std = PIXEL_STD.map(|s| s / 255.0);
    let (mut nodes, mut weights) = colour_masks("image", "colours", mean, std, 1.0);
    nodes.push(node(
        "AveragePool",
        &["colours"],
        &["pooled"],
        vec![
            Attr::Ints("kernel_shape", &[16, 16]),
            Attr::Ints("strides", &[16, 16]),
        ],
    ));
    nodes.push(node(
        "Concat",
        &["pooled", "zeros"],
        &["image_embeddings"],
        vec![Attr::Int("axis", 1)],
    ));
    weights.push(tensor(
        "zeros",
        &[1, 248, 64, 64],
        &vec![0.0; 248 * 64 * 64],
    ));
    let input = [
        Dim::Value(1),
        Dim::Value(3),
        Dim::Value(1024),
        Dim::Value(1024),
    ];
    let bytes = model(
        nodes,
        weights,
        vec![value("image", Some(&input))],
        vec![value("image_embeddings", None)],
    );
    let path = dir.join("encoder.onnx");
    std::fs::write(&path, bytes).expect("write encoder");
    path
}

/// The decoder (without `low_res_masks`: a broken export).
pub fn write_sam_decoder(dir: &Path, name: &str, with_low_res: bool) -> PathBuf {
    let k = MASKS.len();
    // Channels 0–7 of the 256: a 1×1 convolution picking them.
    let mut pick = vec![0.0; k * 256];
    for c in 0..k {
        pick[c * 256 + c] = 1.0;
    }
    // Cell centres in the encoder's 1024 frame.
    let centres: Vec<f32> = (0..64).map(|j| (j as f32 + 0.5) * 16.0).collect();
    // Gated channels → the 4 tokens, × 2000 (sharp edges: stable masks);
    // token 0 takes all of them.
    let mut level = vec![0.0; 4 * k];
    let mut quality = vec![0.0; k * 4];
    for (c, (name, _)) in MASKS.iter().enumerate() {
        let t = token_of(name);
        level[t * k + c] = 2000.0;
        level[c] = 2000.0;
        quality[c * 4 + t] = if *name == "all_objects" { 0.5 } else { 0.95 };
    }
    let nodes = vec![
        node("Conv", &["image_embeddings", "pick"], &["e"], vec![]),
        node(
            "Split",
            &["point_coords"],
            &["px", "py"],
            vec![Attr::Int("axis", 2)],
        ),
        node("Unsqueeze", &["px", "axis3"], &["px4"], vec![]),
        node("Unsqueeze", &["py", "axis3"], &["py4"], vec![]),
        node("Sub", &["gx", "px4"], &["dx"], vec![]),
        node("Sub", &["gy", "py4"], &["dy"], vec![]),
        node("Abs", &["dx"], &["adx"], vec![]),
        node("Abs", &["dy"], &["ady"], vec![]),
        node("Sub", &["cell", "adx"], &["tx"], vec![]),
        node("Sub", &["cell", "ady"], &["ty"], vec![]),
        node("Relu", &["tx"], &["kx"], vec![]),
        node("Relu", &["ty"], &["ky"], vec![]),
        node("Mul", &["kx", "ky"], &["tent"], vec![]),
        node("Relu", &["point_labels"], &["positive"], vec![]),
        node("Unsqueeze", &["positive", "axes23"], &["positive4"], vec![]),
        node("Mul", &["tent", "positive4"], &["weighed"], vec![]),
        node("ReduceSum", &["weighed", "axis1"], &["weight"], vec![]),
        node("Mul", &["e", "weight"], &["sampled"], vec![]),
        node(
            "ReduceSum",
            &["sampled", "axes23"],
            &["at_point"],
            vec![Attr::Int("keepdims", 0)],
        ),
        node("Mul", &["at_point", "sharp"], &["sharpened"], vec![]),
        node("Sigmoid", &["sharpened"], &["gate"], vec![]),
        node("Unsqueeze", &["gate", "axes23"], &["gate4"], vec![]),
        node("Mul", &["e", "gate4"], &["gated"], vec![]),
        node("Conv", &["gated", "level"], &["tokens"], vec![]),
        node(
            "Resize",
            &["tokens", "", "scales"],
            &["low_res_masks"],
            vec![Attr::Str("mode", "linear")],
        ),
        node("MatMul", &["gate", "quality"], &["iou_predictions"], vec![]),
        node("Identity", &["low_res_masks"], &["masks"], vec![]),
    ];
    let weights = vec![
        tensor("pick", &[k as i64, 256, 1, 1], &pick),
        tensor("gx", &[1, 1, 1, 64], &centres),
        tensor("gy", &[1, 1, 64, 1], &centres),
        tensor("cell", &[1], &[16.0]),
        tensor("sharp", &[1], &[1000.0]),
        tensor("level", &[4, k as i64, 1, 1], &level),
        tensor("quality", &[k as i64, 4], &quality),
        tensor("scales", &[4], &[1.0, 1.0, 4.0, 4.0]),
        tensor_i64("axis3", &[1], &[3]),
        tensor_i64("axis1", &[1], &[1]),
        tensor_i64("axes23", &[2], &[2, 3]),
    ];
    let n = Dim::Param("num_points");
    let inputs = vec![
        value(
            "image_embeddings",
            Some(&[
                Dim::Value(1),
                Dim::Value(256),
                Dim::Value(64),
                Dim::Value(64),
            ]),
        ),
        value("point_coords", Some(&[Dim::Value(1), n, Dim::Value(2)])),
        value("point_labels", Some(&[Dim::Value(1), n])),
        value(
            "mask_input",
            Some(&[
                Dim::Value(1),
                Dim::Value(1),
                Dim::Value(256),
                Dim::Value(256),
            ]),
        ),
        value("has_mask_input", Some(&[Dim::Value(1)])),
        value("orig_im_size", Some(&[Dim::Value(2)])),
    ];
    let mut outputs = vec![value("masks", None), value("iou_predictions", None)];
    if with_low_res {
        outputs.push(value("low_res_masks", None));
    }
    let bytes = model(nodes, weights, inputs, outputs);
    let path = dir.join(name);
    std::fs::write(&path, bytes).expect("write decoder");
    path
}
