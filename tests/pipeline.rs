//! The whole job on every shipped example, end to end, twice:
//! - `yaml::*`: the hand-written post-grasp scene `examples/<task>.yaml`;
//! - `recorded::*`: a synthetic ROS 2 bag of the task, read back and perceived,
//!   then grasped (on the intended part; the next-ranked distinct grasps are
//!   tried when the best cannot carry the task out), solved and planned.
//!
//! `first_written::*` plans examples as they were first written, before the
//! sphere model's bulge made them move the hand away from the shelf and the
//! table (tests/pipeline/first_written/README.md).
//!
//! The checks do not trust the solver or the planner: the grasp is judged
//! against the generator's ground truth, every pose must be reported solved,
//! and the trajectory is re-checked here against the joint limits.

use copac::perception::recording::from_recording;
use copac::pipeline::{run_job, JobOptions};
use copac::robot::Robot;
use copac::scene::model::Scene;
use copac::sensor::mcap::reader::Recording;
use copac::synth;
use std::path::Path;

/// Distance from a point to a part's ground-truth geometry (segment or center).
fn distance_to_part(scene: &Scene, object: &str, part: &str, p: &nalgebra::Point3<f64>) -> f64 {
    use copac::scene::model::PartGeometry;
    let Some(found) = scene.part(object, part) else {
        return f64::INFINITY;
    };
    match &found.part.geometry {
        PartGeometry::Vector { tail, head } => {
            let d = head - tail;
            let t = ((p - tail).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
            (p - (tail + d * t)).norm()
        }
        PartGeometry::Surface { center, .. } => (p - center).norm(),
    }
}

/// Every 1 kHz sample within the position, velocity, acceleration and jerk
/// limits (jerk by differences at 1 kHz, so acceleration is continuous), and
/// the arm at rest only where it must be: at the end of a segment (a target,
/// a gripper action, either end of a linear move) or at a corner reported
/// as a stop because its blend would collide.
fn assert_within_limits(task: &str, robot: &Robot, out: &copac::plan::PlanOutput) {
    let traj = &out.trajectory;
    assert!(
        traj.points.len() > 2 && traj.duration() > 0.0,
        "{task}: empty trajectory"
    );
    let dt = copac::plan::sample::CONTROL_PERIOD;
    assert_eq!(traj.control_period, dt, "{task}");
    assert!(
        (traj.samples.len() - 1) as f64 * dt >= traj.duration() - 1e-9,
        "{task}: samples do not cover the trajectory"
    );
    let v = copac::plan::timing::limit_violations(traj, robot.limits());
    assert!(v.is_empty(), "{task}: {v:?}");
    let v = copac::plan::sample::violations(&traj.samples, robot.limits(), dt, 5);
    assert!(v.is_empty(), "{task}: {v:?}");
    // Moving → rest transitions, the final one included.
    let mut stops = 0;
    let mut moving = false;
    for s in &traj.samples {
        let speed = s.velocities.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if speed > 1e-9 {
            moving = true;
        } else if moving {
            stops += 1;
            moving = false;
        }
    }
    let allowed: usize = out
        .segments
        .iter()
        .filter(|s| s.end_time > s.start_time && s.motion != copac::solve::targets::Motion::InPlace)
        .map(|s| 1 + s.stops)
        .sum();
    assert!(stops <= allowed, "{task}: {stops} stops, {allowed} allowed");
    assert!(stops >= 1, "{task}: never comes to rest");
}

fn assert_solved_and_planned(task: &str, robot: &Robot, result: &copac::pipeline::JobResult) {
    for step in &result.steps {
        for pose in &step.solve.poses {
            assert_eq!(
                pose.status,
                copac::solve::PoseStatus::Solved,
                "{task}: pose {} not solved: {:?}",
                pose.name,
                pose.constraints
            );
        }
    }
    let motion = result
        .motion
        .as_ref()
        .expect("motion planned")
        .as_ref()
        .unwrap_or_else(|e| panic!("{task}: planning failed: {e}"));
    assert_within_limits(task, robot, motion);
}

fn run_yaml(task: &str) {
    run_yaml_program(task, &format!("examples/{task}.copa"));
}

/// `path` on the scene `examples/<task>.yaml`.
fn run_yaml_program(task: &str, path: &str) {
    let scene_path = format!("examples/{task}.yaml");
    let scene_text = std::fs::read_to_string(&scene_path).expect("scene");
    let scene =
        copac::scene::file::load_scene_yaml(&scene_path, &scene_text).expect("scene parses");
    let text = std::fs::read_to_string(path).expect("example");
    let loaded = copac::check::load(path, &text, Some(&scene));
    let program = loaded
        .program
        .unwrap_or_else(|| panic!("{task}: program does not check: {:?}", loaded.diagnostics));
    let robot = Robot::panda();
    let result = run_job(&program, &scene, None, None, &robot, &JobOptions::default())
        .unwrap_or_else(|e| panic!("{task}: job failed: {e:?}"));
    assert!(
        result.steps[0].grasp.is_none(),
        "{task}: the scene holds the object already"
    );
    assert_solved_and_planned(task, &robot, &result);
}

fn run_synth(task: &str) {
    // Ideal depth until perception is reworked for realistic depth (issue 20).
    let synth = synth::generate_with(task, 1, synth::DepthNoise::Ideal).expect("synthetic scene");
    let bytes = synth.to_ros2_bag().expect("bag");
    let recording = Recording::from_bytes(&bytes, Path::new("synth.mcap")).expect("read bag");
    let sensed =
        from_recording(&recording, &copac::robot::panda_sensor_options()).expect("perceive");
    let path = format!("examples/{task}.copa");
    let text = std::fs::read_to_string(&path).expect("example");
    let loaded = copac::check::load(&path, &text, Some(&sensed.scene));
    let program = loaded
        .program
        .unwrap_or_else(|| panic!("{task}: program does not check: {:?}", loaded.diagnostics));
    let robot = Robot::panda();
    let result = run_job(
        &program,
        &sensed.scene,
        Some(&sensed.observation),
        None,
        &robot,
        &JobOptions::default(),
    )
    .unwrap_or_else(|e| panic!("{task}: job failed: {e:?}"));

    // The grasp lands on the intended part (judged on ground truth).
    let grasp = result.steps[0].grasp.as_ref().expect("a grasp stage ran");
    let copac::check::hir::PartRef::Named { object, part } = &program.steps[0].grasp else {
        panic!("named grasp")
    };
    let point = grasp.grasp.point;
    let on_target = distance_to_part(&synth.ground_truth, object, part, &point);
    let nearest_other = synth
        .ground_truth
        .objects
        .iter()
        .flat_map(|o| {
            o.parts
                .iter()
                .map(move |p| (o.name.clone(), p.name.clone()))
        })
        .filter(|(o, p)| !(o == object && p == part))
        .map(|(o, p)| distance_to_part(&synth.ground_truth, &o, &p, &point))
        .fold(f64::INFINITY, f64::min);
    assert!(
        on_target < nearest_other,
        "{task}: grasp point {point:?} is nearer another part ({on_target} m vs {nearest_other} m)"
    );
    if let Some(labels) = grasp.grasp.contact_labels {
        let want = sensed.observation.labels.id_of(object, part);
        assert!(
            labels.iter().all(|l| Some(*l) == want),
            "{task}: finger contacts on labels {labels:?}, not {object}.{part} ({want:?})"
        );
    }

    assert_solved_and_planned(task, &robot, &result);
}

/// One `yaml::<task>` and one `recorded::<task>` test per shipped example.
macro_rules! task_tests {
    ($($task:ident),*) => {
        mod yaml { $( #[test] fn $task() { super::run_yaml(stringify!($task)); } )* }
        mod recorded { $( #[test] fn $task() { super::run_synth(stringify!($task)); } )* }
    };
}

task_tests!(
    hammer_nail,
    find_scissors,
    press_button,
    open_drawer,
    pour_water,
    eraser_drawer,
    flower_vase,
    glasses_shelf,
    spoon_cup,
    sweep_nuts
);

/// The first-written programs of `tests/pipeline/first_written/`.
mod first_written {
    #[test]
    fn glasses_shelf() {
        super::run_yaml_program(
            "glasses_shelf",
            "tests/pipeline/first_written/glasses_shelf.copa",
        );
    }

    #[test]
    fn sweep_nuts() {
        super::run_yaml_program("sweep_nuts", "tests/pipeline/first_written/sweep_nuts.copa");
    }
}
