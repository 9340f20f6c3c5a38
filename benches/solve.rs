//! Compile (lower) + solve per shipped example, median per pose.
//!
//! Every `examples/<stem>.copa` with a matching `.yaml` scene is checked once,
//! then the bench measures `solve_program` (lowering and solving every pose
//! block, all starts it needs). The iteration counts are printed once per
//! example. Run: `CARGO_TARGET_DIR=/work/target-release cargo bench --bench solve`.

use copac::solve::{solve_program, SolveOptions};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

#[path = "../tests/common/mod.rs"]
mod hand;

fn examples() -> Vec<(
    String,
    copac::check::hir::Program,
    copac::scene::model::Scene,
)> {
    hand::tasks::STEMS
        .iter()
        .map(|stem| {
            (
                format!("{stem} (hand-built)"),
                hand::tasks::program(stem),
                hand::scene(stem),
            )
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let options = SolveOptions::default();
    for (name, program, scene) in examples() {
        let Ok(out) = solve_program(&program, &scene, &options) else {
            eprintln!("{name}: does not solve; skipped");
            continue;
        };
        let poses = out.poses.len().max(1);
        let iterations: Vec<usize> = out.poses.iter().map(|p| p.iterations).collect();
        eprintln!(
            "{name}: {poses} pose(s), LM iterations {iterations:?}, all solved: {}",
            out.all_solved()
        );
        if let Some(start) = copac::ir::StartState::after_grasp(&scene) {
            c.bench_function(&format!("lower/{name} (first pose)"), |b| {
                b.iter(|| {
                    black_box(copac::ir::lower(
                        black_box(&program),
                        black_box(&scene),
                        0,
                        0,
                        &start,
                    ))
                })
            });
            if let Ok(loss) = copac::ir::lower(&program, &scene, 0, 0, &start) {
                let limits = options.limits;
                c.bench_function(&format!("solve_pose/{name} (first pose)"), |b| {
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
        c.bench_function(&format!("solve/{name} ({poses} poses)"), |b| {
            b.iter(|| {
                black_box(solve_program(
                    black_box(&program),
                    black_box(&scene),
                    &options,
                ))
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
