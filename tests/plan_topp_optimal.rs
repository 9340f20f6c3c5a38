//! The reachability TOPP (`plan::topp`) against an independent optimum: the
//! same discretisation posed as a convex cone program and solved by
//! clarabel. Random smooth 7-joint paths under the Panda's limits, plus the
//! blended pieces of planned MotionBenchMaker paths, on the product's grid:
//! never faster than the optimum, and at most 0.5% slower.

#[path = "support/topp_socp.rs"]
mod topp_socp;

use copac::plan::moveit::{request_problem, scene_world};
use copac::plan::plan_motion;
use copac::plan::rrt::RrtOptions;
use copac::plan::simplify::SimplifyOptions;
use copac::plan::smooth::{smooth, SmoothOptions};
use copac::plan::spline::BSpline;
use copac::plan::topp::default_grid;
use copac::robot::collision::{Checker, ExactChecker};
use copac::robot::Robot;

fn limits(robot: &Robot) -> (Vec<f64>, Vec<f64>) {
    (
        robot.limits().iter().map(|l| l.velocity).collect(),
        robot.limits().iter().map(|l| l.acceleration).collect(),
    )
}

/// Compares both solvers on `path` and returns the relative gap.
fn gap(path: &BSpline, vel: &[f64], acc: &[f64], grid: usize) -> f64 {
    let ours = copac::plan::topp::solve(path, vel, acc, grid).expect("reachability solves");
    let best = topp_socp::optimal_duration(path, vel, acc, grid).expect("clarabel solves");
    // Never faster than the optimum (beyond the cone solver's tolerance).
    assert!(
        ours.duration() >= best * (1.0 - 1e-5),
        "{} s < optimum {best} s",
        ours.duration()
    );
    (ours.duration() - best) / best
}

#[test]
fn random_paths_are_timed_optimally() {
    let robot = Robot::panda();
    let (vel, acc) = limits(&robot);
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut worst: f64 = 0.0;
    for case in 0..40 {
        let controls = 3 + case % 8;
        let mut q: Vec<f64> = (0..7).map(|_| next() - 0.5).collect();
        let pts: Vec<Vec<f64>> = (0..controls)
            .map(|_| {
                q.iter_mut().for_each(|x| *x += 0.6 * (next() - 0.5));
                q.clone()
            })
            .collect();
        let path = BSpline::from_controls(&pts).unwrap();
        worst = worst.max(gap(&path, &vel, &acc, default_grid(&path)));
    }
    assert!(
        worst < 5e-3,
        "worst gap to the optimum {:.4}%",
        worst * 100.0
    );
}

#[test]
fn planned_pieces_are_timed_optimally() {
    let robot = Robot::panda_mbm();
    let (vel, acc) = limits(&robot);
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/plan/mbm");
    let mut pieces = 0;
    for folder in ["table_pick_panda", "box_panda", "bookshelf_small_panda"] {
        let read = |kind: &str| {
            std::fs::read_to_string(format!("{dir}/{folder}_{kind}0003.yaml")).expect("test data")
        };
        let world = scene_world(&read("scene"), 0.0).expect("valid scene");
        let problem = request_problem(&read("request"), &robot).expect("valid request");
        let mut checker = Checker::new(&robot, &world);
        let plan = plan_motion(
            &mut checker,
            &problem.start,
            &problem.goal,
            &RrtOptions::default(),
            &SimplifyOptions::default(),
        )
        .expect("a path");
        let exact = ExactChecker::new(&robot, &world);
        for piece in smooth(&robot, &exact, &plan.path, &SmoothOptions::default()).pieces {
            let g = gap(&piece, &vel, &acc, default_grid(&piece));
            assert!(
                g < 5e-3,
                "{folder}: {:.4}% slower than the optimum",
                g * 100.0
            );
            pieces += 1;
        }
    }
    assert!(pieces >= 3);
}
