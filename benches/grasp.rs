//! Grasp stage timing on a fused cloud of ~300k points (two 480×320 views of
//! the synthetic hammer scene): voxelisation + sampler + filter, and the
//! whole `grasp_stage` (fusion included) with workspace and IK reachability,
//! also on the scene phase's synthetic hammer_nail scene.

#[path = "../tests/grasp/fixtures.rs"]
mod fixtures;

use copac::grasp::cloud::{fuse_around, fuse_views, view_origins, VoxelCloud};
use copac::grasp::filter::{filter_candidates, Obstacles, PartRegion};
use copac::grasp::mask::part_masks;
use copac::grasp::sampler::sample_grasps;
use copac::grasp::{grasp_stage, GraspConfig, RobotReach, WorkspaceReach};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let f = fixtures::hammer_at((480, 320));
    let obs = &f.observation;
    let config = GraspConfig::default();
    let points = fuse_views(obs, 1);
    let origins = view_origins(obs);
    let label = obs.labels.id_of("hammer", "handle").expect("handle label");
    let ids: Vec<u16> = obs.labels.ids_of_object("hammer").collect();
    let masks = part_masks(obs, label);
    let reach = WorkspaceReach::default();
    eprintln!("fused cloud: {} points", points.len());

    // The measured work: fuse around the object, voxelise, sample, filter.
    let pipeline = || {
        let cropped = fuse_around(
            obs,
            1,
            &ids,
            config.crop_margin,
            Some((&f.scene.table, config.sampler.table_band)),
        );
        let cloud = VoxelCloud::build(&cropped, &origins, config.voxel_size);
        let (candidates, _) = sample_grasps(
            &cloud,
            &|v| ids.contains(&v.label),
            Some(&f.scene.table),
            &config.hand,
            &config.sampler,
        );
        let obstacles = Obstacles {
            cloud: Some(&cloud),
            table: &f.scene.table,
            hand: &config.hand,
            others: &[],
        };
        filter_candidates(
            &candidates,
            &PartRegion::Masks(&masks, label),
            &reach,
            &obstacles,
            &config,
            None,
        )
        .chosen
    };

    // CPU time (not wall time) of the same work: the bench machine is shared,
    // so wall-clock medians include waiting for a core.
    if let Some(start) = cpu_seconds() {
        let runs = 20;
        for _ in 0..runs {
            black_box(pipeline());
        }
        if let Some(end) = cpu_seconds() {
            eprintln!(
                "fuse-around+voxelise+sample+filter: {:.1} ms CPU time per run (mean of {runs})",
                (end - start) * 1e3 / runs as f64
            );
        }
    }

    let mut group = c.benchmark_group("grasp");
    group.sample_size(20);
    group.bench_function("fuse-around+voxelise+sample+filter (300k points)", |b| {
        b.iter(|| black_box(pipeline()))
    });
    let cropped = fuse_around(
        obs,
        1,
        &ids,
        config.crop_margin,
        Some((&f.scene.table, config.sampler.table_band)),
    );
    eprintln!("cropped cloud: {} points", cropped.len());
    let cloud = VoxelCloud::build(&cropped, &origins, config.voxel_size);
    eprintln!("voxels: {}", cloud.voxels.len());
    group.bench_function("voxelise only", |b| {
        b.iter(|| {
            black_box(
                VoxelCloud::build(black_box(&cropped), &origins, config.voxel_size)
                    .voxels
                    .len(),
            )
        })
    });
    group.bench_function("sample only", |b| {
        b.iter(|| {
            black_box(
                sample_grasps(
                    &cloud,
                    &|v| ids.contains(&v.label),
                    Some(&f.scene.table),
                    &config.hand,
                    &config.sampler,
                )
                .0
                .len(),
            )
        })
    });
    group.bench_function("grasp_stage, workspace reach (incl. fusion)", |b| {
        b.iter(|| {
            black_box(
                grasp_stage(
                    &f.scene,
                    Some(obs),
                    "hammer",
                    "handle",
                    None,
                    &reach,
                    &config,
                )
                .map(|o| o.report.chosen)
                .ok(),
            )
        })
    });
    let robot = copac::robot::Robot::panda();
    let ik = RobotReach::new(&robot, None);
    group.bench_function("grasp_stage, IK reach (incl. fusion)", |b| {
        b.iter(|| {
            black_box(
                grasp_stage(&f.scene, Some(obs), "hammer", "handle", None, &ik, &config)
                    .map(|o| o.report.chosen)
                    .ok(),
            )
        })
    });
    let synth = copac::synth::generate("hammer_nail", 1).expect("synth scene");
    eprintln!(
        "synth hammer_nail: {} fused points",
        fuse_views(&synth.observation, 1).len()
    );
    group.bench_function(
        "grasp_stage, IK reach, synth hammer_nail (2x640x480)",
        |b| {
            b.iter(|| {
                black_box(
                    grasp_stage(
                        &synth.ground_truth,
                        Some(&synth.observation),
                        "hammer",
                        "handle",
                        None,
                        &ik,
                        &config,
                    )
                    .map(|o| o.report.chosen)
                    .ok(),
                )
            })
        },
    );
    group.finish();
}

/// User + system CPU seconds of this process (Linux /proc), if available.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let after = &stat[stat.rfind(')')? + 2..];
    let fields: Vec<&str> = after.split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

criterion_group!(benches, bench);
criterion_main!(benches);
