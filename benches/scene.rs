//! Scene benchmarks: part modeling of a 640×480 frame, MCAP reading, and
//! synthetic rendering per camera.
//!
//! `cargo bench --bench scene`

use copac::perception::recording::{load_mcap, read_observation};
use copac::perception::{model_scene, PerceptionOptions};
use copac::sensor::mcap::reader::Recording;
use copac::sensor::observation::Observation;
use copac::synth::{generate, render, DepthNoise};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn modeling(c: &mut Criterion) {
    // spoon, cup, rasp, brush, eraser, vase: ten parts, plus distractors.
    let synth = generate("clutter", 1).unwrap();
    let parts: usize = synth
        .ground_truth
        .objects
        .iter()
        .map(|o| o.parts.len())
        .sum();
    let one_view = Observation {
        views: synth.observation.views[..1].to_vec(),
        ..synth.observation.clone()
    };
    let opts = PerceptionOptions::default();
    c.bench_function(&format!("model_scene 1 view 640x480, {parts} parts"), |b| {
        b.iter(|| black_box(model_scene(&one_view, &opts).unwrap()))
    });
    c.bench_function(
        &format!("model_scene 2 views 640x480, {parts} parts"),
        |b| b.iter(|| black_box(model_scene(&synth.observation, &opts).unwrap())),
    );
}

fn reading(c: &mut Criterion) {
    let synth = generate("hammer_nail", 1).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.mcap");
    std::fs::write(&path, synth.to_ros2_bag().unwrap()).unwrap();
    let opts = copac::robot::panda_sensor_options();
    c.bench_function("read+decode ROS 2 bag (2 RGB-D cameras)", |b| {
        b.iter(|| {
            let rec = Recording::read(&path).unwrap();
            black_box(read_observation(&rec, &opts).unwrap())
        })
    });
    c.bench_function("load_mcap (read, decode, perceive)", |b| {
        b.iter(|| black_box(load_mcap(&path, &opts).unwrap()))
    });
}

fn rendering(c: &mut Criterion) {
    let mut g = c.benchmark_group("synth");
    g.sample_size(10);
    let synth = generate("pour_water", 1).unwrap();
    let cam = synth.observation.views[0].camera.clone();
    for noise in [DepthNoise::Realistic, DepthNoise::Ideal] {
        let name = format!("render one 640x480 camera (pour_water, {})", noise.name());
        g.bench_function(&name, |b| {
            b.iter(|| black_box(render::render(&cam, &synth.primitives, 3, noise)))
        });
    }
    g.bench_function("generate pour_water (2 cameras)", |b| {
        b.iter(|| black_box(generate("pour_water", 1).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, modeling, reading, rendering);
criterion_main!(benches);
