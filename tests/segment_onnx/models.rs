//! Tiny ONNX models through tract (feature `onnx`).
//!
//! The colour model: a 1×1 convolution computes half-planes of the
//! colour cube through the origin (a·r + g·b + c·b > 0 keeps its sign under
//! any shading, and one brightness bound for the dark button base); the
//! minimum of a few is one colour class, the maximum of two (base, red
//! cap) one object. Masks: stick, button, button cap (a part), and the
//! three distractors' colours; then two masks the segmenter must drop: all
//! objects at score 0.1, and the whole image (the table's mask).

use super::onnx_proto::{model, node, tensor, value, Attr, Dim};
use super::{dominant, score_of};
use copac::scene::learned::{self, LearnedOptions};
use copac::scene::mcap::reader::Recording;
use copac::scene::segment::SegmentOptions;
use copac::scene::sensors::{from_recording, Segmenter, SensorOptions};
use copac::scene::synth;
use std::path::{Path, PathBuf};

/// Half-planes (r, g, b weights, bias) on RGB in 0–1.
const HALF_PLANES: [[f32; 4]; 12] = [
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
const MASKS: [(&str, f32); 8] = [
    ("stick", 0.9),
    ("button", 0.9),
    ("cap", 0.8),
    ("can", 0.9),
    ("block", 0.9),
    ("box", 0.9),
    ("all_objects", 0.1),
    ("whole_image", 0.9),
];

/// How a test model deviates from the colour model.
#[derive(Clone, Copy)]
struct Variant {
    /// Input shape; H and W symbolic unless given.
    input: [Dim; 4],
    /// Masks pooled 2×2 (low-resolution logits, as SAM's decoder gives).
    pool: bool,
    /// Length of the scores output (None: no scores).
    scores: Option<usize>,
    /// Masks reduced to [1, N] (a broken export).
    flat_masks: bool,
    /// A second, unused input.
    two_inputs: bool,
}

const DYNAMIC: Variant = Variant {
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

fn write_model(dir: &Path, name: &str, v: Variant) -> PathBuf {
    let channels = HALF_PLANES.len();
    let weights: Vec<f32> = HALF_PLANES.iter().flat_map(|h| h[..3].to_vec()).collect();
    let bias: Vec<f32> = HALF_PLANES.iter().map(|h| h[3]).collect();
    let h: Vec<String> = (0..channels).map(|i| format!("h{i}")).collect();
    let hs: Vec<&str> = h.iter().map(String::as_str).collect();
    let in_channels = match v.input[1] {
        Dim::Value(c) => c,
        Dim::Param(_) => 3,
    };
    let weights = if in_channels == 3 {
        weights
    } else {
        vec![0.5; channels * in_channels as usize]
    };
    let masks_out = if v.pool || v.flat_masks {
        "masks_full"
    } else {
        "masks"
    };
    let names: Vec<&str> = MASKS.iter().map(|m| m.0).collect();
    let mut nodes = vec![
        node("Conv", &["image", "w", "b"], &["h"], vec![]),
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
        node("Concat", &names, &[masks_out], vec![Attr::Int("axis", 1)]),
    ];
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
    let bytes = model(
        nodes,
        vec![
            tensor("w", &[channels as i64, in_channels, 1, 1], &weights),
            tensor("b", &[channels as i64], &bias),
        ],
        inputs,
        outputs,
    );
    let path = dir.join(name);
    std::fs::write(&path, bytes).expect("write model");
    path
}

/// The scene of `press_button` `seed` segmented by `model`, end to end.
fn run(model: &Path, seed: u64) -> (synth::SynthOutput, copac::scene::sensors::SensorScene) {
    let synth = synth::generate("press_button", seed).expect("synth");
    let bytes = synth.to_ros2_bag().expect("bag");
    let rec = Recording::from_bytes(&bytes, Path::new("synth.mcap")).expect("read");
    let sensors = SensorOptions {
        segmenter: Segmenter::Onnx(model.to_path_buf()),
        ..copac::robot::panda_sensor_options()
    };
    let sensed = from_recording(&rec, &sensors).expect("perceive");
    (synth, sensed)
}

/// Checks the two task objects and the button's top on one scene.
fn check(model: &Path, seed: u64, object_floor: f64, part_floor: f64) {
    let (synth, sensed) = run(model, seed);
    assert!(sensed.auto_segmented);
    assert!(
        sensed
            .warnings
            .iter()
            .any(|w| w.contains("segmented by the model")),
        "{:?}",
        sensed.warnings
    );
    let images: Vec<_> = sensed
        .observation
        .views
        .iter()
        .map(|v| v.labels.clone().expect("painted labels"))
        .collect();
    let s = score_of(&synth, &images, &sensed.observation.labels);
    eprintln!("seed {seed}: {:?}", s.objects);
    for name in ["stick", "button"] {
        let m = s.objects.iter().find(|m| m.name == name).expect(name);
        assert!(
            m.iou >= object_floor,
            "seed {seed}: {name} IoU {:.3}",
            m.iou
        );
    }
    let top = s
        .parts
        .iter()
        .find(|m| m.name == "button.top")
        .expect("top");
    eprintln!("seed {seed}: button.top {:.3}", top.iou);
    assert!(
        top.iou >= part_floor,
        "seed {seed}: button.top IoU {:.3}",
        top.iou
    );
    // Each object keeps one name across both cameras, and the perceived
    // scene is named the Set-of-Mark way.
    let seg = copac::scene::segment::Segmented {
        images,
        table: copac::scene::segmentation::SegmentationTable::from_label_map(
            &sensed.observation.labels,
        ),
        stages: Vec::new(),
    };
    for name in ["stick", "button"] {
        let a = dominant(&synth, &seg, name, 0);
        assert!(
            a.is_some() && a == dominant(&synth, &seg, name, 1),
            "{name}"
        );
    }
    assert!(sensed
        .scene
        .objects
        .iter()
        .all(|o| o.name.starts_with("object")));
    assert!(!sensed.parts.is_empty());
}

#[test]
fn a_colour_model_finds_the_objects_and_the_button_top() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = write_model(dir.path(), "colour.onnx", DYNAMIC);
    for seed in [1, 2, 3] {
        check(&path, seed, 0.8, 0.5);
    }
}

#[test]
fn a_fixed_size_model_with_low_resolution_masks_is_resampled() {
    let dir = tempfile::tempdir().expect("tempdir");
    let fixed = Variant {
        input: [
            Dim::Value(1),
            Dim::Value(3),
            Dim::Value(240),
            Dim::Value(320),
        ],
        pool: true,
        ..DYNAMIC
    };
    let path = write_model(dir.path(), "fixed.onnx", fixed);
    check(&path, 1, 0.7, 0.4);
}

#[test]
fn a_model_without_scores_keeps_every_mask() {
    // Without scores the all-objects mask is kept: an object that holds
    // both, so the stick and the button are no longer objects of their own.
    let dir = tempfile::tempdir().expect("tempdir");
    let no_scores = Variant {
        scores: None,
        ..DYNAMIC
    };
    let path = write_model(dir.path(), "no_scores.onnx", no_scores);
    let (synth, sensed) = run(&path, 1);
    let images: Vec<_> = sensed
        .observation
        .views
        .iter()
        .map(|v| v.labels.clone().expect("labels"))
        .collect();
    let s = score_of(&synth, &images, &sensed.observation.labels);
    let stick = s.objects.iter().find(|m| m.name == "stick").expect("stick");
    assert!(stick.iou < 0.8, "{stick:?}");
}

/// The error of segmenting `press_button` with `model`.
fn error_of(model: &Path) -> String {
    let synth = synth::generate("press_button", 1).expect("synth");
    let obs = &synth.observation;
    learned::segment(
        obs,
        &[],
        model,
        &LearnedOptions::default(),
        &SegmentOptions::default(),
        &SensorOptions::default().perception,
    )
    .expect_err("a bad model must fail")
    .to_string()
}

#[test]
fn models_that_do_not_fit_the_contract_are_refused_with_what_and_where() {
    let dir = tempfile::tempdir().expect("tempdir");
    let grey = Variant {
        input: [
            Dim::Value(1),
            Dim::Value(1),
            Dim::Param("H"),
            Dim::Param("W"),
        ],
        ..DYNAMIC
    };
    let e = error_of(&write_model(dir.path(), "grey.onnx", grey));
    assert!(
        e.contains("grey.onnx") && e.contains("`image`") && e.contains("3 channels"),
        "{e}"
    );
    let flat = Variant {
        flat_masks: true,
        ..DYNAMIC
    };
    let e = error_of(&write_model(dir.path(), "flat.onnx", flat));
    assert!(
        e.contains("flat.onnx") && e.contains("`masks` has rank 2"),
        "{e}"
    );
    let scores = Variant {
        scores: Some(5),
        ..DYNAMIC
    };
    let e = error_of(&write_model(dir.path(), "scores.onnx", scores));
    assert!(e.contains("`scores` is [1, 5] for 8 masks"), "{e}");
    let two = Variant {
        two_inputs: true,
        ..DYNAMIC
    };
    let e = error_of(&write_model(dir.path(), "two.onnx", two));
    assert!(e.contains("has 2 inputs (image, prompt)"), "{e}");
    let junk = dir.path().join("junk.onnx");
    std::fs::write(&junk, b"this is not a protobuf").expect("write");
    let e = error_of(&junk);
    assert!(
        e.contains("junk.onnx") && e.contains("not a model tract can read"),
        "{e}"
    );
    let e = error_of(&dir.path().join("missing.onnx"));
    assert!(e.contains("missing.onnx"), "{e}");
    // The CLI's parser accepts the segmenter in this build.
    assert!(Segmenter::parse("onnx:m.onnx").is_ok());
}
