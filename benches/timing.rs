//! Timing of planned paths on the MotionBenchMaker problems shipped with the
//! tests: the reachability TOPP of one blended piece beside the same problem
//! as a clarabel cone program, and the whole free-path timing (blending with
//! its collision checks, TOPP, filter, 1 kHz sampling and limit checks).

#[path = "../tests/support/topp_socp.rs"]
mod topp_socp;

use copac::plan::moveit::{request_problem, scene_world};
use copac::plan::plan_motion;
use copac::plan::rrt::RrtOptions;
use copac::plan::simplify::SimplifyOptions;
use copac::plan::smooth::{smooth, SmoothOptions};
use copac::plan::timing::{time_free, TimingOptions};
use copac::plan::trajectory::JointTrajectory;
use copac::robot::collision::{Checker, ExactChecker};
use copac::robot::Robot;
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn timing(c: &mut Criterion) {
    let robot = Robot::panda_mbm();
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/plan/mbm");
    let vel: Vec<f64> = robot.limits().iter().map(|l| l.velocity).collect();
    let acc: Vec<f64> = robot.limits().iter().map(|l| l.acceleration).collect();
    for folder in ["table_pick_panda", "box_panda", "bookshelf_small_panda"] {
        for id in ["0003", "0042"] {
            let read = |kind: &str| {
                std::fs::read_to_string(format!("{dir}/{folder}_{kind}{id}.yaml"))
                    .expect("test data")
            };
            let world = scene_world(&read("scene"), 0.0).expect("valid scene");
            let problem = request_problem(&read("request"), &robot).expect("valid request");
            let mut checker = Checker::new(&robot, &world);
            let Ok(plan) = plan_motion(
                &mut checker,
                &problem.start,
                &problem.goal,
                &RrtOptions::default(),
                &SimplifyOptions::default(),
            ) else {
                continue;
            };
            let exact = ExactChecker::new(&robot, &world);
            let pieces = smooth(&robot, &exact, &plan.path, &SmoothOptions::default()).pieces;
            let piece = pieces[0].clone();
            let grid = copac::plan::topp::default_grid(&piece);
            c.bench_function(&format!("topp_{folder}_{id}"), |b| {
                b.iter(|| black_box(copac::plan::topp::solve(&piece, &vel, &acc, grid).is_ok()))
            });
            // Seconds per solve: ten samples are enough.
            let mut oracle = c.benchmark_group("topp_socp_clarabel");
            oracle.sample_size(10);
            oracle.bench_function(format!("{folder}_{id}"), |b| {
                b.iter(|| black_box(topp_socp::optimal_duration(&piece, &vel, &acc, grid).is_ok()))
            });
            oracle.finish();
            c.bench_function(&format!("time_free_{folder}_{id}"), |b| {
                b.iter(|| {
                    let mut out = JointTrajectory::new(robot.joint_names());
                    black_box(
                        time_free(
                            &robot,
                            &exact,
                            &plan.path,
                            &TimingOptions::default(),
                            &mut out,
                        )
                        .is_ok(),
                    )
                })
            });
        }
    }
}

criterion_group!(benches, timing);
criterion_main!(benches);
