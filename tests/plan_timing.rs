//! Free-path timing on hand-made joint paths: blending removes the stops at
//! corners and saves time, every 1 kHz sample is within the Panda's limits
//! (jerk included), and the executed duration stays close to the pure
//! time-optimal one.

use copac::plan::sample::{violations, CONTROL_PERIOD};
use copac::plan::smooth::SmoothOptions;
use copac::plan::timing::{time_free, TimingOptions};
use copac::plan::trajectory::JointTrajectory;
use copac::robot::collision::{ExactChecker, World};
use copac::robot::Robot;

const READY: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];

/// A zig-zag through free space in front of the robot.
fn zigzag() -> Vec<Vec<f64>> {
    let mut a = READY.to_vec();
    let mut path = vec![a.clone()];
    for (j, d) in [(0, 0.8), (1, 0.4), (0, -0.6), (3, 0.5), (5, -0.4)] {
        a[j] += d;
        path.push(a.clone());
    }
    path
}

/// Moving → rest transitions, the final one included.
fn stops(t: &JointTrajectory) -> usize {
    let mut n = 0;
    let mut moving = false;
    for s in &t.samples {
        if s.velocities.iter().any(|v| v.abs() > 1e-9) {
            moving = true;
        } else if moving {
            n += 1;
            moving = false;
        }
    }
    n
}

fn timed(blend: f64) -> (JointTrajectory, copac::plan::timing::SegmentTiming) {
    let robot = Robot::panda();
    let world = World::new(0.0);
    let exact = ExactChecker::new(&robot, &world);
    let options = TimingOptions {
        smooth: SmoothOptions {
            blend_radius: blend,
        },
        ..TimingOptions::default()
    };
    let mut t = JointTrajectory::new(robot.joint_names());
    let info = time_free(&robot, &exact, &zigzag(), &options, &mut t).expect("timed");
    let v = violations(&t.samples, robot.limits(), CONTROL_PERIOD, 5);
    assert!(v.is_empty(), "blend {blend}: {v:?}");
    (t, info)
}

#[test]
fn blending_removes_the_corner_stops_and_saves_time() {
    let (blended, info) = timed(0.15);
    let (stopping, stop_info) = timed(0.0);
    assert_eq!((info.blended, info.stops, info.pieces), (4, 0, 1));
    assert_eq!(
        (stop_info.blended, stop_info.stops, stop_info.pieces),
        (0, 4, 5)
    );
    assert_eq!(stops(&blended), 1, "only at the goal");
    assert_eq!(stops(&stopping), 5, "at every corner and the goal");
    assert!(
        blended.duration() < 0.9 * stopping.duration(),
        "{} s vs {} s",
        blended.duration(),
        stopping.duration()
    );
    // Ends exactly at the goal, at rest.
    let last = blended.samples.last().unwrap();
    for (a, b) in last.positions.iter().zip(zigzag().last().unwrap()) {
        assert!((a - b).abs() < 1e-9);
    }
}

#[test]
fn the_executed_duration_is_close_to_the_time_optimal_one() {
    // One straight edge: the TOPP at full limits is the optimum for this path.
    let robot = Robot::panda();
    let path = vec![READY.to_vec(), {
        let mut q = READY.to_vec();
        q[0] += 1.5;
        q[2] -= 0.5;
        q
    }];
    let spline = copac::plan::spline::BSpline::from_controls(&path).unwrap();
    let vel: Vec<f64> = robot.limits().iter().map(|l| l.velocity).collect();
    let acc: Vec<f64> = robot.limits().iter().map(|l| l.acceleration).collect();
    let optimum = copac::plan::topp::solve(&spline, &vel, &acc, 200)
        .unwrap()
        .duration();
    // Bang–coast–bang of joint 1 over 1.5 rad at 2.175 rad/s and 15 rad/s².
    let analytic = 1.5 / 2.175 + 2.175 / 15.0;
    assert!((optimum - analytic).abs() < 0.01, "{optimum} vs {analytic}");
    let world = World::new(0.0);
    let exact = ExactChecker::new(&robot, &world);
    let mut t = JointTrajectory::new(robot.joint_names());
    time_free(&robot, &exact, &path, &TimingOptions::default(), &mut t).unwrap();
    let ratio = t.duration() / optimum;
    assert!(
        (1.0..1.05).contains(&ratio),
        "{} s vs {optimum} s",
        t.duration()
    );
}
