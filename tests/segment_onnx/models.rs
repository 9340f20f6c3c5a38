//! Tiny mask models of copac's own contract through tract (feature
//! `onnx`): the colour masks of [`super::tiny_models`] as `masks`, with
//! fixed scores, in variants (symbolic or fixed input, pooled masks, no
//! scores) and broken ones; and the end-to-end checks the other formats'
//! tests share.

use super::onnx_proto::Dim;
use super::tiny_models::{write_mask_model, MaskVariant, MASK_DYNAMIC};
use super::{dominant, score_of};
use copac::perception::learned::{self, LearnedOptions};
use copac::perception::recording::{from_recording, Segmenter, SensorOptions};
use copac::perception::segment::SegmentOptions;
use copac::sensor::mcap::reader::Recording;
use copac::synth;
use std::path::Path;

/// The scene of `press_button` `seed` segmented by `model`, end to end.
pub fn run(
    model: &Path,
    seed: u64,
) -> (
    synth::SynthOutput,
    copac::perception::recording::SensorScene,
) {
    run_with(Segmenter::onnx(model), seed)
}

/// [`run`] with any segmenter.
pub fn run_with(
    segmenter: Segmenter,
    seed: u64,
) -> (
    synth::SynthOutput,
    copac::perception::recording::SensorScene,
) {
    run_with_options(segmenter, LearnedOptions::default(), seed)
}

/// [`run_with`] with these learned options.
pub fn run_with_options(
    segmenter: Segmenter,
    learned: LearnedOptions,
    seed: u64,
) -> (
    synth::SynthOutput,
    copac::perception::recording::SensorScene,
) {
    let synth = synth::generate("press_button", seed).expect("synth");
    let bytes = synth.to_ros2_bag().expect("bag");
    let rec = Recording::from_bytes(&bytes, Path::new("synth.mcap")).expect("read");
    let sensors = SensorOptions {
        segmenter,
        learned,
        ..copac::robot::panda_sensor_options()
    };
    let sensed = from_recording(&rec, &sensors).expect("perceive");
    (synth, sensed)
}

/// Checks the two task objects and the button's top on one scene.
pub fn check(model: &Path, seed: u64, object_floor: f64, part_floor: f64) {
    check_with(Segmenter::onnx(model), seed, object_floor, part_floor);
}

/// [`check`] with any segmenter; the perceived scene, for more checks.
pub fn check_with(
    segmenter: Segmenter,
    seed: u64,
    object_floor: f64,
    part_floor: f64,
) -> copac::perception::recording::SensorScene {
    check_with_options(
        segmenter,
        LearnedOptions::default(),
        seed,
        object_floor,
        part_floor,
    )
}

/// [`check_with`] with these learned options.
pub fn check_with_options(
    segmenter: Segmenter,
    learned: LearnedOptions,
    seed: u64,
    object_floor: f64,
    part_floor: f64,
) -> copac::perception::recording::SensorScene {
    let (synth, sensed) = run_with_options(segmenter, learned, seed);
    assert!(sensed.auto_segmented);
    assert!(
        sensed
            .warnings
            .iter()
            .any(|w| w.contains("segmented by the ") && w.contains("s per image")),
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
    let seg = copac::perception::segment::Segmented {
        images,
        table: copac::sensor::segmentation::SegmentationTable::from_label_map(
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
    sensed
}

#[test]
fn a_colour_model_finds_the_objects_and_the_button_top() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = write_mask_model(dir.path(), "colour.onnx", MASK_DYNAMIC);
    for seed in [1, 2, 3] {
        check(&path, seed, 0.8, 0.5);
    }
}

#[test]
fn a_fixed_size_model_with_low_resolution_masks_is_resampled() {
    let dir = tempfile::tempdir().expect("tempdir");
    let fixed = MaskVariant {
        input: [
            Dim::Value(1),
            Dim::Value(3),
            Dim::Value(240),
            Dim::Value(320),
        ],
        pool: true,
        ..MASK_DYNAMIC
    };
    let path = write_mask_model(dir.path(), "fixed.onnx", fixed);
    check(&path, 1, 0.7, 0.4);
}

#[test]
fn a_model_without_scores_keeps_every_mask() {
    // Without scores the all-objects mask is kept: an object that holds
    // both, so the stick and the button are no longer objects of their own.
    let dir = tempfile::tempdir().expect("tempdir");
    let no_scores = MaskVariant {
        scores: None,
        ..MASK_DYNAMIC
    };
    let path = write_mask_model(dir.path(), "no_scores.onnx", no_scores);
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

/// The error of segmenting `press_button` with `spec`.
pub fn error_with(spec: learned::ModelSpec) -> String {
    let synth = synth::generate("press_button", 1).expect("synth");
    let obs = &synth.observation;
    learned::segment(
        obs,
        &[],
        &learned::ModelHandle::new(spec),
        &LearnedOptions::default(),
        &SegmentOptions::default(),
        &SensorOptions::default().perception,
    )
    .map(|_| ())
    .expect_err("a bad model must fail")
    .to_string()
}

fn error_of(model: &Path) -> String {
    error_with(learned::ModelSpec::Onnx(model.to_path_buf()))
}

#[test]
fn models_that_do_not_fit_the_contract_are_refused_with_what_and_where() {
    let dir = tempfile::tempdir().expect("tempdir");
    let grey = MaskVariant {
        input: [
            Dim::Value(1),
            Dim::Value(1),
            Dim::Param("H"),
            Dim::Param("W"),
        ],
        ..MASK_DYNAMIC
    };
    let e = error_of(&write_mask_model(dir.path(), "grey.onnx", grey));
    assert!(
        e.contains("grey.onnx") && e.contains("`image`") && e.contains("3 channels"),
        "{e}"
    );
    let flat = MaskVariant {
        flat_masks: true,
        ..MASK_DYNAMIC
    };
    let e = error_of(&write_mask_model(dir.path(), "flat.onnx", flat));
    assert!(
        e.contains("flat.onnx") && e.contains("`masks` has rank 2"),
        "{e}"
    );
    let scores = MaskVariant {
        scores: Some(5),
        ..MASK_DYNAMIC
    };
    let e = error_of(&write_mask_model(dir.path(), "scores.onnx", scores));
    assert!(e.contains("`scores` is [1, 5] for 8 masks"), "{e}");
    let two = MaskVariant {
        two_inputs: true,
        ..MASK_DYNAMIC
    };
    let e = error_of(&write_mask_model(dir.path(), "two.onnx", two));
    assert!(
        e.contains("has 2 inputs") && e.contains("`prompt` [1, 2]"),
        "{e}"
    );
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
