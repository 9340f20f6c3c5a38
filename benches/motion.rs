//! Planning timings on the MotionBenchMaker problems shipped with the tests
//! (two per scenario) and one synthetic pick-and-place-like joint motion.

use copac::plan::moveit::{request_problem, scene_world};
use copac::plan::plan_motion;
use copac::plan::rrt::RrtOptions;
use copac::plan::simplify::SimplifyOptions;
use copac::robot::collision::Checker;
use copac::robot::Robot;
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn motion(c: &mut Criterion) {
    let robot = Robot::panda_mbm();
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/plan/mbm");
    for folder in ["table_pick_panda", "box_panda", "bookshelf_small_panda"] {
        for id in ["0003", "0042"] {
            let scene = std::fs::read_to_string(format!("{dir}/{folder}_scene{id}.yaml"))
                .expect("test data");
            let request = std::fs::read_to_string(format!("{dir}/{folder}_request{id}.yaml"))
                .expect("test data");
            let world = scene_world(&scene, 0.0).expect("valid scene");
            let problem = request_problem(&request, &robot).expect("valid request");
            let mut checker = Checker::new(&robot, &world);
            c.bench_function(&format!("plan_{folder}_{id}"), |b| {
                b.iter(|| {
                    black_box(
                        plan_motion(
                            &mut checker,
                            &problem.start,
                            &problem.goal,
                            &RrtOptions::default(),
                            &SimplifyOptions::default(),
                        )
                        .is_ok(),
                    )
                })
            });
        }
    }
}

criterion_group!(benches, motion);
criterion_main!(benches);
