//! Compile + solve per shipped example; medians per pose.
//!
//! For every `examples/<stem>.copa` (with its `.yaml` scene) three figures:
//! `check+solve` (parse, check, lower and solve: the whole compile), `solve`
//! (lower and solve every pose block of the checked program) and
//! `solve_pose` (the numerical solve of the first pose alone). The LM
//! iteration counts are printed once per example. `solve_not_facing` is
//! `solve` with an acceptance test rejecting a pose whose approach axis
//! points back at the robot base (cos > 0.5 with −position_xy): it measures
//! the rejected starts and the extra world-z starts. Run:
//! `cargo bench --bench solve`.

use copac::solve::targets::{Origin, Waypoint};
use copac::solve::{solve_program, solve_program_with, SolveOptions};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

/// Rejects a block whose pose waypoint's approach axis faces the base.
fn not_facing_the_base(waypoints: &[Waypoint]) -> Result<(), String> {
    for w in waypoints {
        let approach = w.tcp.rotation * nalgebra::Vector3::z();
        let p = w.tcp.translation.vector;
        let inward = nalgebra::Vector3::new(-p.x, -p.y, 0.0).try_normalize(1e-9);
        let facing = inward.map_or(0.0, |i| approach.dot(&i));
        if matches!(w.origin, Origin::Pose { .. }) && facing > 0.5 {
            return Err(format!("approach faces the base (cos {facing:.3})"));
        }
    }
    Ok(())
}

fn bench(c: &mut Criterion) {
    let options = SolveOptions::default();
    let root = env!("CARGO_MANIFEST_DIR");
    let mut stems: Vec<String> = std::fs::read_dir(format!("{root}/examples"))
        .map(|d| {
            d.filter_map(|e| e.ok())
                .filter_map(|e| {
                    e.file_name()
                        .to_str()
                        .and_then(|n| n.strip_suffix(".copa"))
                        .map(String::from)
                })
                .collect()
        })
        .unwrap_or_default();
    stems.sort();
    for stem in stems {
        let (Ok(source), Ok(scene_text)) = (
            std::fs::read_to_string(format!("{root}/examples/{stem}.copa")),
            std::fs::read_to_string(format!("{root}/examples/{stem}.yaml")),
        ) else {
            continue;
        };
        let Ok(scene) = copac::scene::file::load_scene_yaml(&stem, &scene_text) else {
            eprintln!("{stem}: bad scene; skipped");
            continue;
        };
        let Some(program) = copac::check::load(&stem, &source, Some(&scene)).program else {
            eprintln!("{stem}: does not check; skipped");
            continue;
        };
        let Ok(out) = solve_program(&program, &scene, &options) else {
            eprintln!("{stem}: does not solve; skipped");
            continue;
        };
        let iterations: Vec<usize> = out.poses.iter().map(|p| p.iterations).collect();
        eprintln!(
            "{stem}: {} pose(s), LM iterations {iterations:?}, all solved: {}",
            out.poses.len(),
            out.all_solved()
        );
        c.bench_function(&format!("check+solve/{stem}"), |b| {
            b.iter(|| {
                let loaded = copac::check::load(&stem, black_box(&source), Some(&scene));
                loaded.program.map(|p| solve_program(&p, &scene, &options))
            })
        });
        c.bench_function(&format!("solve/{stem}"), |b| {
            b.iter(|| {
                black_box(solve_program(
                    black_box(&program),
                    black_box(&scene),
                    &options,
                ))
            })
        });
        c.bench_function(&format!("solve_not_facing/{stem}"), |b| {
            b.iter(|| {
                black_box(solve_program_with(
                    black_box(&program),
                    black_box(&scene),
                    &options,
                    &not_facing_the_base,
                ))
            })
        });
        if let Some(start) = copac::ir::StartState::after_grasp(&scene) {
            if let Ok(loss) = copac::ir::lower(&program, &scene, 0, 0, &start) {
                let limits = options.limits;
                c.bench_function(&format!("solve_pose/{stem}"), |b| {
                    b.iter(|| {
                        black_box(copac::solve::pose::solve_pose(
                            black_box(&loss),
                            &limits,
                            false,
                        ))
                    })
                });
            }
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
