//! FK, Jacobian, IK and collision-check timings for the embedded Panda.

use copac::robot::collision::{Checker, World};
use copac::robot::rng::Rng;
use copac::robot::{Frames, Robot};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn random_configs(robot: &Robot, n: usize) -> Vec<Vec<f64>> {
    let mut rng = Rng::new(11);
    (0..n)
        .map(|_| robot.random_configuration(&mut rng))
        .collect()
}

/// Success rate of IK on poses of random in-limit configurations (so every
/// pose is reachable), from a fixed seed; printed with the timings.
fn ik_success_rate(robot: &Robot, n: usize) -> f64 {
    let seed = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
    let ok = random_configs(robot, n)
        .iter()
        .filter(|q| robot.ik_tcp(&robot.fk_tcp(q), &seed).is_ok())
        .count();
    ok as f64 / n as f64
}

fn kinematics(c: &mut Criterion) {
    let robot = Robot::panda();
    let rate = ik_success_rate(&robot, 10_000);
    println!(
        "ik_tcp success on 10000 reachable poses (panda): {:.2}%",
        100.0 * rate
    );
    println!(
        "ik_tcp success on 10000 reachable poses (panda_mbm): {:.2}%",
        100.0 * ik_success_rate(&Robot::panda_mbm(), 10_000)
    );
    let qs = random_configs(&robot, 1000);
    let mut i = 0;
    c.bench_function("fk_tcp", |b| {
        b.iter(|| {
            i = (i + 1) % qs.len();
            black_box(robot.fk_tcp(&qs[i]))
        })
    });
    let mut frames = Frames::default();
    let mut cols = [nalgebra::Vector6::zeros(); 7];
    c.bench_function("jacobian_tcp", |b| {
        b.iter(|| {
            i = (i + 1) % qs.len();
            black_box(robot.jacobian_tcp_into(&qs[i], &mut frames, &mut cols))
        })
    });
    // IK from a fixed seed to poses of random in-limit configurations.
    let targets: Vec<_> = qs.iter().map(|q| robot.fk_tcp(q)).collect();
    let seed = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
    c.bench_function("ik_tcp_random_reachable", |b| {
        b.iter(|| {
            i = (i + 1) % targets.len();
            black_box(robot.ik_tcp(&targets[i], &seed).is_ok())
        })
    });
    // IK seeded near the answer (tracking a path).
    c.bench_function("ik_tcp_near_seed", |b| {
        b.iter(|| {
            i = (i + 1) % targets.len();
            let mut s = qs[i].clone();
            s[6] += 0.05;
            black_box(robot.ik_tcp(&targets[i], &s).is_ok())
        })
    });
    let world = World::new(0.0);
    let mut checker = Checker::new(&robot, &world);
    c.bench_function("self_collision_check", |b| {
        b.iter(|| {
            i = (i + 1) % qs.len();
            black_box(checker.is_free(&qs[i]))
        })
    });
}

criterion_group!(benches, kinematics);
criterion_main!(benches);
