//! The main job from unlabelled recordings: a synthetic recording of a
//! task segmented geometrically (its label topic ignored), the example
//! program rewritten by mark as `copac bench recordings --geometric` does,
//! then grasp, solve and plan. Each case failed before a fix and plans
//! after it (the fix named at the case).

use copac::cli::bench_marks::with_marks;
use copac::perception::recording::{from_recording, Segmenter, SensorOptions};
use copac::pipeline::{run_job, JobOptions};
use copac::robot::Robot;
use copac::sensor::mcap::reader::Recording;
use copac::synth;
use std::path::Path;

/// Runs the job of `task` on its geometric recording `seed`; the error says
/// at which stage and why it did not plan.
fn plan_geometric(task: &str, seed: u64) -> Result<(), String> {
    // Ideal depth until the segmenter is reworked for realistic depth (issue 20).
    let synth =
        synth::generate_with(task, seed, synth::DepthNoise::Ideal).map_err(|e| e.to_string())?;
    let bytes = synth.to_ros2_bag().map_err(|e| e.to_string())?;
    let recording =
        Recording::from_bytes(&bytes, Path::new("synth.mcap")).map_err(|e| e.to_string())?;
    let sensors = SensorOptions {
        segmenter: Segmenter::Geometric,
        ..copac::robot::panda_sensor_options()
    };
    let sensed = from_recording(&recording, &sensors).map_err(|e| e.to_string())?;
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("examples/{task}.copa"));
    let text = std::fs::read_to_string(&path).map_err(|e| e.to_string())?;
    let text = with_marks(
        &text,
        &synth.observation,
        &sensed.observation,
        &sensed.scene,
        sensors.perception.min_mask_pixels,
    )?;
    let program = copac::bench::case::checked_program(task, &text, &sensed.scene)?;
    let robot = Robot::panda();
    let result = run_job(
        &program,
        &sensed.scene,
        Some(&sensed.observation),
        None,
        &robot,
        &JobOptions::default(),
    )
    .map_err(|e| format!("{e:?}"))?;
    if !result.all_solved() {
        let why: Vec<String> = result
            .steps
            .iter()
            .flat_map(|s| s.solve.poses.iter())
            .map(|p| format!("{} {:?}: {:?}", p.name, p.status, p.rejections.first()))
            .collect();
        return Err(format!("not solved: {}", why.join("; ")));
    }
    match result.motion {
        Some(Ok(_)) => Ok(()),
        Some(Err(e)) => Err(format!("no motion: {e}")),
        None => Err("no motion planned".into()),
    }
}

/// The glasses' frame proposal took in the root of a temple, so its
/// rectangle as a whole was wide (a surface, and `.dir` failed); most of
/// its points lie along the bridge, which perception now models as a vector.
#[test]
fn glasses_frame_with_a_piece_of_temple_is_a_vector() {
    plan_geometric("glasses_shelf", 1).expect("glasses_shelf seed 1 plans");
}

/// The best grasps of the eraser closed a 47 mm opening clear of the
/// drawer beside it, but the hand comes down fully open and a finger met
/// the drawer on the approach; the filter now checks the planner's open hand.
/// Since issue 20's flat-part growth its grasp's line runs along joint 2's
/// lower limit, where the spline clamped to the limit left the line by
/// 1.4 mm; the knots are now refined there.
#[test]
fn eraser_grasp_approach_clears_the_drawer_with_the_hand_open() {
    plan_geometric("eraser_drawer", 10).expect("eraser_drawer seed 10 plans");
}

/// A tilted grasp of the rasp lying flat cleared the table at its own
/// opening, but the fully open hand dipped a finger into it.
#[test]
fn rasp_grasp_keeps_the_open_hand_above_the_table() {
    plan_geometric("sweep_nuts", 9).expect("sweep_nuts seed 9 plans");
}
