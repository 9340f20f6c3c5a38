//! A tiny SAM two-file export ([`super::tiny_models`]) through tract
//! (feature `onnx`): automatic masks end to end, the grid option, and
//! errors.

use super::models::{error_with, run_with_options};
use super::score_of;
use super::tiny_models::{write_sam_decoder, write_sam_encoder};
use copac::perception::learned::{self, LearnedOptions, ModelSpec};
use copac::perception::recording::Segmenter;
use std::path::{Path, PathBuf};

fn sam(dir: &Path) -> (PathBuf, PathBuf) {
    (
        write_sam_encoder(dir),
        write_sam_decoder(dir, "decoder.onnx", true),
    )
}

fn spec(encoder: &Path, decoder: &Path) -> String {
    format!("sam:{},{}", encoder.display(), decoder.display())
}

#[test]
fn sam_s_automatic_masks_find_the_objects_and_the_button_top() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (e, d) = sam(dir.path());
    // A 16×16 grid (256 prompts per camera) keeps the test short; the
    // default 32×32 runs in the benchmark.
    let Ok(Segmenter::Learned(h)) = Segmenter::parse(&spec(&e, &d)) else {
        panic!("parse")
    };
    let mut opts = LearnedOptions::default();
    opts.set("points_per_side=16").expect("option");
    let (synth, sensed) = run_with_options(Segmenter::Learned(h), opts, 1);
    assert!(
        sensed
            .warnings
            .iter()
            .any(|w| w.contains("SAM") && w.contains("s per image")),
        "{:?}",
        sensed.warnings
    );
    // The tiny encoder's 16-px cells are coarse: the thin stick pools
    // away, the button is found in part (IoU measured 0.31).
    let images: Vec<_> = sensed
        .observation
        .views
        .iter()
        .map(|v| v.labels.clone().expect("painted labels"))
        .collect();
    let s = score_of(&synth, &images, &sensed.observation.labels);
    eprintln!("{:?}", s.objects);
    let button = s
        .objects
        .iter()
        .find(|m| m.name == "button")
        .expect("button");
    assert!(button.iou >= 0.25, "{button:?}");
    assert!(!sensed.scene.objects.is_empty());
    assert!(sensed
        .scene
        .objects
        .iter()
        .all(|o| o.name.starts_with("object")));
}

#[test]
fn fewer_prompts_give_fewer_masks() {
    // A 2×2 grid: 4 prompts per camera, fewer masks than 8×8 finds.
    let dir = tempfile::tempdir().expect("tempdir");
    let (e, d) = sam(dir.path());
    let synth = copac::synth::generate("press_button", 1).expect("synth");
    let obs = &synth.observation;
    let count = |opts: &LearnedOptions| {
        let h = learned::ModelHandle::new(ModelSpec::Sam {
            encoder: e.clone(),
            decoder: d.clone(),
        });
        let (masks, _) = h.run(obs, opts).expect("run");
        masks.iter().map(|m| m.masks.len()).sum::<usize>()
    };
    let mut dense = LearnedOptions::default();
    dense.set("points_per_side=8").expect("option");
    let full = count(&dense);
    let mut few = LearnedOptions::default();
    few.set("points_per_side=2").expect("option");
    let sparse = count(&few);
    eprintln!("masks: 8×8 grid {full}, 2×2 grid {sparse}");
    assert!(sparse >= 1 && sparse < full, "{sparse} vs {full}");
    // No IoU or stability filter and no NMS: more masks.
    let mut open = few.clone();
    open.pred_iou_thresh = 0.0;
    open.stability_score_thresh = 0.0;
    open.box_nms_thresh = 1.0;
    assert!(count(&open) > sparse);
}

#[test]
fn sam_files_that_do_not_fit_are_refused_with_what_and_where() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (e, d) = sam(dir.path());
    // Swapped.
    let err = error_with(ModelSpec::Sam {
        encoder: d.clone(),
        decoder: e.clone(),
    });
    assert!(
        err.contains("decoder.onnx") && err.contains("sam:ENCODER.onnx,DECODER.onnx"),
        "{err}"
    );
    // A decoder without low_res_masks.
    let no_low = write_sam_decoder(dir.path(), "no_low.onnx", false);
    let err = error_with(ModelSpec::Sam {
        encoder: e.clone(),
        decoder: no_low,
    });
    assert!(
        err.contains("no_low.onnx") && err.contains("missing `low_res_masks`"),
        "{err}"
    );
    // The decoder as a one-file model.
    let err = error_with(ModelSpec::Onnx(d.clone()));
    assert!(
        err.contains("is a SAM prompt decoder") && err.contains("--segmenter sam:"),
        "{err}"
    );
    // A missing encoder.
    let err = error_with(ModelSpec::Sam {
        encoder: dir.path().join("missing.onnx"),
        decoder: d,
    });
    assert!(err.contains("missing.onnx"), "{err}");
}
