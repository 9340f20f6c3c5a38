//! CoPa-bench end to end on a small subset (the full sweep is
//! `copac bench tasks`): a reference case from the recording to a judged
//! simulated outcome, its determinism, and a rule-baseline failure that
//! names its stage.

use copac::bench::{run_case, Source, Stage};
use copac::robot::Robot;
use copac::synth::DepthNoise;
use std::path::PathBuf;

fn examples() -> Source {
    Source::Reference(PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples"
    )))
}

#[test]
fn spoon_into_cup_succeeds_in_simulation_and_is_deterministic() {
    let robot = Robot::panda();
    // Ideal depth until perception is reworked for realistic depth (issue 20).
    let a = run_case("spoon_cup", 1, &examples(), &robot, DepthNoise::Ideal);
    assert!(a.success, "{a:?}");
    assert_eq!(a.stage, Stage::Success);
    assert!(a.trajectory_s > 1.0, "{a:?}");
    let b = run_case("spoon_cup", 1, &examples(), &robot, DepthNoise::Ideal);
    assert_eq!((a.stage, &a.reason), (b.stage, &b.reason));
}

#[test]
fn the_stick_presses_the_spring_loaded_button() {
    let r = run_case(
        "press_button",
        1,
        &examples(),
        &Robot::panda(),
        DepthNoise::default(),
    );
    assert!(r.success, "{r:?}");
    assert!(
        r.reason.contains("mm of its 12.0 mm stroke"),
        "{}",
        r.reason
    );
}

#[test]
fn the_rule_baseline_has_no_rule_for_sweeping() {
    let r = run_case(
        "sweep_nuts",
        1,
        &Source::Rules,
        &Robot::panda(),
        DepthNoise::default(),
    );
    assert!(!r.success);
    assert_eq!(r.stage, Stage::Grounding);
    assert!(r.reason.contains("no rule"), "{}", r.reason);
}

#[test]
fn an_unknown_task_is_a_failed_case_not_a_panic() {
    let r = run_case(
        "make_tea",
        1,
        &examples(),
        &Robot::panda(),
        DepthNoise::default(),
    );
    assert!(!r.success);
    assert!(r.reason.contains("unknown task"), "{}", r.reason);
}

#[test]
fn the_drawer_is_pulled_open_along_its_rail_without_a_lift() {
    let r = run_case(
        "open_drawer",
        1,
        &examples(),
        &Robot::panda(),
        DepthNoise::default(),
    );
    assert!(r.success, "{r:?}");
    assert!(r.reason.contains("cm open"), "{}", r.reason);
}
