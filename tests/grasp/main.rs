//! Grasp-stage tests on ray-cast synthetic fixtures: the chosen grasp's
//! fingers close on the task's grasping part, imported GraspNet candidates
//! go through the filter correctly, and infeasible parts fail for the right
//! reason.

mod cli;
mod fixtures;
mod imported;

use copac::grasp::filter::MaskMethod;
use copac::grasp::stage::grasp_stage;
use copac::grasp::{GraspConfig, GraspOutcome, GraspSource, WorkspaceReach};
use copac::solve::targets::{Motion, Origin};
use fixtures::Fixture;
use nalgebra::{Point3, Vector3};

/// The sampler + filter with reachability by Panda IK.
fn sampled(fixture: &Fixture, object: &str, part: &str) -> GraspOutcome {
    let robot = copac::robot::Robot::panda();
    grasp_stage(
        &fixture.scene,
        Some(&fixture.observation),
        object,
        part,
        None,
        &copac::grasp::RobotReach::new(&robot, None),
        &GraspConfig::default(),
    )
    .unwrap_or_else(|e| panic!("{object}.{part}: {e}"))
}

/// Both contacts lie on the surface of `object.part` (within 6 mm) and the
/// nearest primitive to each contact is that part. `mask_matters`: the
/// sampler also found grasps elsewhere on the object, which the mask removed.
fn assert_closes_on(
    fixture: &Fixture,
    outcome: &GraspOutcome,
    object: &str,
    part: &str,
    mask_matters: bool,
) {
    let g = &outcome.grasp;
    assert_eq!(g.source, GraspSource::Sampler);
    let contacts = g.contacts.expect("sampled grasps carry contacts");
    for c in contacts {
        assert_eq!(
            fixture.nearest_part(&c),
            format!("{object}.{part}"),
            "contact {c:?}"
        );
        let d = fixture.distance_to(object, part, &c);
        assert!(d < 0.006, "contact {c:?} is {d} m from {object}.{part}");
    }
    assert_eq!(fixture.nearest_part(&g.point), format!("{object}.{part}"));
    // The fingers close across the part: the contacts straddle the grasp point.
    let span = (contacts[1] - contacts[0]).dot(&g.closing());
    assert!(span > 0.003 && span < 0.08, "contact span {span} m");
    let report = &outcome.report;
    if mask_matters {
        assert!(
            report.candidates > report.after_mask(),
            "the mask removed some candidates"
        );
    }
    assert!(report.after_mask() >= report.reachable && report.reachable >= report.collision_free);
    assert!(report.collision_free >= 1);
}

#[test]
fn hammer_is_grasped_by_the_handle_not_the_head() {
    let f = fixtures::hammer();
    let outcome = sampled(&f, "hammer", "handle");
    assert_closes_on(&f, &outcome, "hammer", "handle", true);
    // The head is graspable too: asking for it gives a grasp there.
    let head = sampled(&f, "hammer", "face");
    assert_closes_on(&f, &head, "hammer", "face", true);
}

#[test]
fn flower_is_grasped_by_the_stem() {
    let f = fixtures::flower();
    assert_closes_on(&f, &sampled(&f, "flower", "stem"), "flower", "stem", true);
}

#[test]
fn glasses_are_grasped_by_the_frame() {
    let f = fixtures::glasses();
    assert_closes_on(
        &f,
        &sampled(&f, "glasses", "frame"),
        "glasses",
        "frame",
        false,
    );
}

#[test]
fn eraser_is_grasped_by_the_cover() {
    let f = fixtures::eraser();
    assert_closes_on(&f, &sampled(&f, "eraser", "cover"), "eraser", "cover", true);
}

#[test]
fn spoon_is_grasped_by_the_handle() {
    let f = fixtures::spoon();
    assert_closes_on(&f, &sampled(&f, "spoon", "handle"), "spoon", "handle", true);
}

#[test]
fn waypoints_and_post_lift_scene() {
    let f = fixtures::hammer();
    let config = GraspConfig::default();
    let outcome = sampled(&f, "hammer", "handle");
    let w = &outcome.targets.waypoints;
    assert_eq!(w.len(), 3);
    assert_eq!(
        (&w[0].origin, w[0].motion),
        (&Origin::PreGrasp, Motion::Free)
    );
    assert_eq!(
        (&w[1].origin, w[1].motion),
        (&Origin::Grasp, Motion::Linear)
    );
    assert_eq!((&w[2].origin, w[2].motion), (&Origin::Lift, Motion::Linear));
    assert_eq!(w[2].holding.as_deref(), Some("hammer"));
    assert_eq!(w[1].tcp, outcome.grasp.tcp);
    let back = w[1].tcp.translation.vector - w[0].tcp.translation.vector;
    assert!((back - outcome.grasp.approach() * config.pre_grasp_distance).norm() < 1e-12);
    let up = w[2].tcp.translation.vector - w[1].tcp.translation.vector;
    assert!((up - Vector3::new(0.0, 0.0, config.lift_height)).norm() < 1e-12);

    let held = outcome.scene.held.as_ref().expect("held after the lift");
    assert_eq!(
        (held.object.as_str(), held.part.as_str()),
        ("hammer", "handle")
    );
    assert_eq!(held.tcp, w[2].tcp);
    assert_eq!(outcome.scene.robot.tcp, w[2].tcp);
    let before = f
        .scene
        .part("hammer", "handle")
        .unwrap()
        .part
        .geometry
        .center();
    let after = outcome
        .scene
        .part("hammer", "handle")
        .unwrap()
        .part
        .geometry
        .center();
    assert!((after - before - Vector3::new(0.0, 0.0, config.lift_height)).norm() < 1e-12);
    // The hand stays where it grasped relative to the part.
    let rel_before = outcome.grasp.tcp.inverse() * before;
    let rel_after = held.tcp.inverse() * after;
    assert!((rel_before - rel_after).norm() < 1e-12);
}

#[test]
fn sampler_is_deterministic_per_seed() {
    let f = fixtures::hammer();
    let a = sampled(&f, "hammer", "handle");
    let b = sampled(&f, "hammer", "handle");
    assert_eq!(a.grasp, b.grasp);
    let mut config = GraspConfig::default();
    config.sampler.seed = 99;
    let c = grasp_stage(
        &f.scene,
        Some(&f.observation),
        "hammer",
        "handle",
        None,
        &WorkspaceReach::default(),
        &config,
    )
    .unwrap();
    assert_ne!(a.report.sampler, c.report.sampler);
}

#[test]
fn part_model_rule_without_observation() {
    let f = fixtures::hammer();
    let outcome = grasp_stage(
        &f.scene,
        None,
        "hammer",
        "handle",
        None,
        &WorkspaceReach::default(),
        &GraspConfig::default(),
    )
    .unwrap();
    let g = &outcome.grasp;
    assert_eq!(g.source, GraspSource::PartModel);
    assert_eq!(outcome.report.mask_method, MaskMethod::PartModel);
    assert!(
        (g.approach() - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-9,
        "top-down"
    );
    assert!(
        g.closing().x.abs() < 1e-9,
        "closing across the handle (along y)"
    );
    let c = f
        .scene
        .part("hammer", "handle")
        .unwrap()
        .part
        .geometry
        .center();
    assert!((g.tcp.translation.vector.xy() - c.coords.xy()).norm() < 1e-9);
    assert!(outcome.scene.held.is_some());
}

/// The same five parts seen by one camera only: each of the two oblique
/// views alone, and a camera straight overhead.
#[test]
fn one_camera_is_enough() {
    let cases = [
        (
            fixtures::hammer(),
            "hammer",
            "handle",
            Point3::new(0.54, 0.0, 0.0),
        ),
        (
            fixtures::flower(),
            "flower",
            "stem",
            Point3::new(0.52, 0.05, 0.0),
        ),
        (
            fixtures::glasses(),
            "glasses",
            "frame",
            Point3::new(0.56, -0.05, 0.0),
        ),
        (
            fixtures::eraser(),
            "eraser",
            "cover",
            Point3::new(0.5, 0.1, 0.0),
        ),
        (
            fixtures::spoon(),
            "spoon",
            "handle",
            Point3::new(0.5, -0.1, 0.0),
        ),
    ];
    for (f, object, part, look) in cases {
        for keep in 0..2 {
            let mut single = Fixture {
                scene: f.scene.clone(),
                observation: f.observation.clone(),
                prims: f.prims.clone(),
            };
            single.observation.views = vec![f.observation.views[keep].clone()];
            let outcome = sampled(&single, object, part);
            assert_closes_on(&single, &outcome, object, part, false);
        }
        let above = fixtures::overhead(&f, look, 0.6);
        let outcome = sampled(&above, object, part);
        assert_closes_on(&above, &outcome, object, part, false);
    }
}
mod synth;
