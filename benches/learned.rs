//! The learned segmenter (feature `onnx`) on one 640×480 camera of a
//! synthetic `press_button` recording: the model's time per image for
//! each format, with the tiny test models of `tests/support/tiny_models.rs`
//! (model loading not included; tree and fusion not included), and
//! tract's own speed on a convolution and a matrix product of known size,
//! from which real models' times are estimated (docs/recordings.md).
//!
//!     cargo bench --features onnx --bench learned
//!
//! The models are written to `$TMPDIR/copac-learned-bench/` and left
//! there, for measuring memory with the `copac` binary.

#[path = "../tests/support/onnx_proto.rs"]
mod onnx_proto;
#[path = "../tests/support/tiny_models.rs"]
mod tiny_models;

use copac::perception::learned::{LearnedOptions, ModelHandle, ModelSpec};
use copac::sensor::observation::Observation;
use criterion::{criterion_group, criterion_main, Criterion};
use onnx_proto::{model, node, tensor, value, Attr, Dim};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Camera 0 of `press_button` seed 1, alone.
fn one_camera() -> Observation {
    let mut obs = copac::synth::generate("press_button", 1)
        .expect("synth")
        .observation;
    obs.views.truncate(1);
    for v in &mut obs.views {
        v.labels = None;
    }
    obs
}

/// Four 3×3 convolutions 64 → 64 on 160×160: 4 · 160² · 64² · 9 MACs.
fn conv_probe(dir: &Path) -> (PathBuf, f64) {
    let mut nodes = Vec::new();
    let mut weights = Vec::new();
    let mut last = "x".to_string();
    for l in 0..4 {
        let (w, out) = (format!("w{l}"), format!("y{l}"));
        nodes.push(node(
            "Conv",
            &[&last, &w],
            &[&out],
            vec![Attr::Ints("pads", &[1, 1, 1, 1])],
        ));
        let k: Vec<f32> = (0..64 * 64 * 9)
            .map(|i| ((i % 7) as f32 - 3.0) * 0.01)
            .collect();
        weights.push(tensor(&w, &[64, 64, 3, 3], &k));
        last = out;
    }
    nodes.push(node("Identity", &[&last], &["y"], vec![]));
    let shape = [
        Dim::Value(1),
        Dim::Value(64),
        Dim::Value(160),
        Dim::Value(160),
    ];
    let bytes = model(
        nodes,
        weights,
        vec![value("x", Some(&shape))],
        vec![value("y", None)],
    );
    let path = dir.join("conv_probe.onnx");
    std::fs::write(&path, bytes).expect("write");
    (path, 4.0 * 160.0 * 160.0 * 64.0 * 64.0 * 9.0)
}

/// [1024, 768] · [768, 3072] · [3072, 768]: a ViT-B MLP on 1024 tokens.
fn matmul_probe(dir: &Path) -> (PathBuf, f64) {
    let a: Vec<f32> = (0..768 * 3072)
        .map(|i| ((i % 5) as f32 - 2.0) * 0.01)
        .collect();
    let nodes = vec![
        node("MatMul", &["x", "a"], &["h"], vec![]),
        node("MatMul", &["h", "b"], &["y"], vec![]),
    ];
    let weights = vec![tensor("a", &[768, 3072], &a), tensor("b", &[3072, 768], &a)];
    let shape = [Dim::Value(1), Dim::Value(1024), Dim::Value(768)];
    let bytes = model(
        nodes,
        weights,
        vec![value("x", Some(&shape))],
        vec![value("y", None)],
    );
    let path = dir.join("matmul_probe.onnx");
    std::fs::write(&path, bytes).expect("write");
    (path, 2.0 * 1024.0 * 768.0 * 3072.0)
}

fn bench(c: &mut Criterion) {
    let dir = std::env::temp_dir().join("copac-learned-bench");
    std::fs::create_dir_all(&dir).expect("bench dir");
    let obs = one_camera();
    let opts = LearnedOptions::default();
    let mask = tiny_models::write_mask_model(&dir, "mask_model.onnx", tiny_models::MASK_DYNAMIC);
    let yolo = tiny_models::write_yolo(&dir, "yolov8-seg.onnx", tiny_models::YOLO_STANDARD);
    let sam = ModelSpec::Sam {
        encoder: tiny_models::write_sam_encoder(&dir),
        decoder: tiny_models::write_sam_decoder(&dir, "sam_decoder.onnx", true),
    };
    let mut group = c.benchmark_group("learned_per_640x480_image");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(8));
    for (name, spec) in [
        ("mask_model", ModelSpec::Onnx(mask)),
        ("yolov8_seg", ModelSpec::Onnx(yolo)),
        ("sam_32x32_prompts", sam),
    ] {
        let handle = ModelHandle::new(spec);
        handle.run(&obs, &opts).expect("first run loads");
        group.bench_function(name, |b| b.iter(|| handle.run(&obs, &opts).expect("run")));
    }
    group.finish();

    let mut group = c.benchmark_group("tract_throughput");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(6));
    for (name, (path, macs)) in [
        ("conv3x3_64ch_160px_x4", conv_probe(&dir)),
        ("matmul_1024x768x3072_x2", matmul_probe(&dir)),
    ] {
        let plan = tract_probe(&path);
        eprintln!("{name}: {:.2} GMAC per run", macs / 1e9);
        group.bench_function(name, |b| b.iter(|| plan()));
    }
    group.finish();
    eprintln!("models in {}", dir.display());
}

/// A probe model, optimised, as a closure that runs it once on zeros.
fn tract_probe(path: &Path) -> impl Fn() {
    use tract_onnx::prelude::*;
    let plan = tract_onnx::onnx()
        .model_for_path(path)
        .and_then(|m| m.into_optimized())
        .and_then(|m| m.into_runnable())
        .expect("probe");
    let shape: Vec<usize> = plan
        .model()
        .input_fact(0)
        .ok()
        .and_then(|f| f.shape.as_concrete().map(|s| s.to_vec()))
        .expect("probe shape");
    let input = Tensor::zero::<f32>(&shape).expect("zeros");
    move || {
        plan.run(tvec!(input.clone().into_tvalue()))
            .expect("probe run");
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
