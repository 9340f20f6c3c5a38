//! Cost of one collision check: the scalar f64 sphere check per
//! configuration against the batched f32 check of eight (AVX2 and
//! portable kernels), on the same random configurations of the Panda in
//! MotionBenchMaker scenes (mostly blocked: uniform samples) and on the
//! subset the scalar check calls free (every level visited: the cost an
//! edge pays). Throughput is configurations per second.

use copac::plan::moveit::scene_world;
use copac::robot::collision::{Checker, World, LANES};
use copac::robot::rng::Rng;
use copac::robot::Robot;
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;

fn configurations(robot: &Robot, n: usize) -> Vec<Vec<f64>> {
    let mut rng = Rng::new(3);
    (0..n)
        .map(|_| robot.random_configuration(&mut rng))
        .collect()
}

fn bench_set(c: &mut Criterion, name: &str, robot: &Robot, world: &World, qs: &[Vec<f64>]) {
    let mut group = c.benchmark_group(name);
    group.throughput(Throughput::Elements(qs.len() as u64));
    let mut checker = Checker::new(robot, world);
    group.bench_function("scalar", |b| {
        b.iter(|| qs.iter().filter(|q| checker.spheres_free(q)).count())
    });
    let batches: Vec<Vec<f64>> = qs.chunks(LANES).map(|c| c.concat()).collect();
    for avx2 in [true, false] {
        if checker.set_avx2(avx2) != avx2 {
            continue;
        }
        let label = if avx2 { "batch_avx2" } else { "batch_portable" };
        group.bench_function(label, |b| {
            b.iter(|| {
                batches
                    .iter()
                    .filter(|q| checker.first_blocked(black_box(q)).is_none())
                    .count()
            })
        });
    }
    group.finish();
}

fn checks(c: &mut Criterion) {
    let robot = Robot::panda_mbm();
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/plan/mbm");
    for scene in ["box_panda_scene0003", "bookshelf_small_panda_scene0003"] {
        let text = std::fs::read_to_string(format!("{dir}/{scene}.yaml")).expect("test data");
        let world = scene_world(&text, 0.0).expect("valid scene");
        let qs = configurations(&robot, 4096);
        let mut checker = Checker::new(&robot, &world);
        let free: Vec<Vec<f64>> = qs
            .iter()
            .filter(|q| checker.spheres_free(q))
            .take(1024)
            .cloned()
            .collect();
        bench_set(c, &format!("{scene}_random"), &robot, &world, &qs[..1024]);
        bench_set(c, &format!("{scene}_free"), &robot, &world, &free);
        // As `copac bench motion --as-cloud 0.01`: samples 1 cm apart, 4 mm radius.
        let cloud = world.as_point_clouds(0.01, 0.004);
        bench_set(c, &format!("{scene}_cloud_free"), &robot, &cloud, &free);
    }
}

criterion_group!(benches, checks);
criterion_main!(benches);
