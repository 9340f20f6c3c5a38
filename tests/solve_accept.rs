//! The acceptance hook of `solve_program_with`: a rejected solution makes
//! the solver try the next start, an always-rejecting test gives
//! `unreachable` with the reasons, and the answer is deterministic.

mod common;

use copac::solve::targets::{Origin, Waypoint};
use copac::solve::{output, solve_program, solve_program_with, PoseStatus, SolveOptions};
use nalgebra::Vector3;

fn load(stem: &str) -> (copac::check::hir::Program, copac::scene::model::Scene) {
    let (program, scene, _) = common::example(stem);
    (program, scene)
}

/// How much a waypoint's approach axis (TCP z) points back at the robot
/// base (the origin), in the horizontal plane: the cosine with −position_xy.
fn towards_base(w: &Waypoint) -> f64 {
    let approach = w.tcp.rotation * Vector3::z();
    let p = w.tcp.translation.vector;
    let inward = Vector3::new(-p.x, -p.y, 0.0);
    inward
        .try_normalize(1e-9)
        .map_or(0.0, |inward| approach.dot(&inward))
}

/// Rejects a block whose pose waypoint faces the robot.
fn not_facing_the_robot(waypoints: &[Waypoint]) -> Result<(), String> {
    for w in waypoints {
        if matches!(w.origin, Origin::Pose { .. }) && towards_base(w) > 0.5 {
            return Err(format!(
                "approach axis points back at the base (cos {:.3})",
                towards_base(w)
            ));
        }
    }
    Ok(())
}

/// The outcome without wall times, so two runs compare equal.
fn timeless(mut out: copac::solve::SolveOutcome) -> copac::solve::SolveOutcome {
    for p in &mut out.poses {
        p.time_us = 0.0;
    }
    out
}

fn pose_waypoints(out: &copac::solve::SolveOutcome) -> Vec<&Waypoint> {
    out.targets
        .waypoints
        .iter()
        .filter(|w| matches!(w.origin, Origin::Pose { .. }))
        .collect()
}

#[test]
fn a_rejected_first_start_gives_a_different_accepted_solution() {
    let options = SolveOptions::default();
    for stem in ["flower_vase", "spoon_cup", "press_button", "hammer_nail"] {
        let (program, scene) = load(stem);
        let plain = solve_program(&program, &scene, &options).expect("solves");
        // Without the test, the first start wins and faces the robot.
        assert_eq!(plain.poses[0].start, 0, "{stem}");
        let facing = towards_base(pose_waypoints(&plain)[0]);
        assert!(
            facing > 0.5,
            "{stem}: the plain solution is not rejected ({facing})"
        );

        let out =
            solve_program_with(&program, &scene, &options, &not_facing_the_robot).expect("solves");
        assert!(out.all_solved(), "{stem}: {:#?}", out.poses);
        let pose = &out.poses[0];
        assert_ne!(pose.start, 0, "{stem}");
        assert!(
            pose.rejections
                .first()
                .is_some_and(|r| r.starts_with("start 0: approach axis")),
            "{stem}: {:?}",
            pose.rejections
        );
        assert!(pose.constraints.iter().all(|c| c.met), "{stem}");
        // What is emitted is what was accepted, and it still means the task.
        not_facing_the_robot(&out.targets.waypoints).unwrap_or_else(|e| panic!("{stem}: {e}"));
        common::meaning::check(stem, &scene, &out).unwrap_or_else(|e| panic!("{stem}: {e}"));
        let moved = pose.tcp.rotation.angle_to(&plain.poses[0].tcp.rotation);
        assert!(moved > 0.5, "{stem}: the accepted pose is the rejected one");
        assert_eq!(pose.tcp, pose_waypoints(&out)[0].tcp, "{stem}");
    }
}

#[test]
fn exhaustive_starts_keep_an_accepted_solution() {
    let options = SolveOptions {
        exhaustive_starts: true,
        ..SolveOptions::default()
    };
    let (program, scene) = load("flower_vase");
    let out =
        solve_program_with(&program, &scene, &options, &not_facing_the_robot).expect("solves");
    assert!(out.all_solved(), "{:#?}", out.poses);
    not_facing_the_robot(&out.targets.waypoints).expect("accepted");
}

#[test]
fn always_rejecting_gives_unreachable_with_reasons() {
    let reject = |w: &[Waypoint]| -> Result<(), String> {
        Err(format!("{} waypoints out of reach", w.len()))
    };
    for stem in common::tasks::STEMS {
        let (program, scene) = load(stem);
        let out = solve_program_with(&program, &scene, &SolveOptions::default(), &reject)
            .expect("solves");
        assert!(!out.all_solved(), "{stem}");
        for p in &out.poses {
            assert_eq!(p.status, PoseStatus::Unreachable, "{stem} {}", p.name);
            // One reason per start that met the hard constraints, in start
            // order, start 0 (the current pose) first for these tasks.
            let starts: Vec<usize> = p
                .rejections
                .iter()
                .map(|r| {
                    assert!(r.ends_with(" waypoints out of reach"), "{stem}: {r}");
                    r.strip_prefix("start ")
                        .and_then(|r| r.split(':').next())
                        .and_then(|i| i.parse().ok())
                        .unwrap_or_else(|| panic!("{stem}: {r}"))
                })
                .collect();
            assert_eq!(starts.first(), Some(&0), "{stem}: {:?}", p.rejections);
            assert!(starts.windows(2).all(|w| w[0] < w[1]), "{stem}: {starts:?}");
            // Six base starts, each again after seven turns about z.
            assert!(starts.iter().all(|&i| i < 48), "{stem}: {starts:?}");
            assert!(starts.len() > 6, "{stem}: the extra starts were tried too");
            // The best constraint-satisfying pose is still shown.
            assert!(
                p.constraints.iter().filter(|c| c.hard).all(|c| c.met),
                "{stem}"
            );
        }
        assert_eq!(output::overall_status(&out), PoseStatus::Unreachable);
        let text = output::to_text(&out);
        assert!(text.contains("unreachable"), "{text}");
        assert!(text.contains("rejected start 0: "), "{text}");
        let json = output::to_json(&out, serde_json::json!([]));
        assert_eq!(json["status"], "unreachable");
        assert_eq!(json["poses"][0]["status"], "unreachable");
        assert_eq!(
            json["poses"][0]["rejections"].as_array().map(Vec::len),
            Some(out.poses[0].rejections.len())
        );
    }
}

#[test]
fn the_test_sees_the_pose_and_its_actions_and_never_infeasible_poses() {
    // spoon_cup: the pose, 7 cm down, open.
    let (program, scene) = load("spoon_cup");
    let seen = std::cell::RefCell::new(Vec::new());
    let record = |w: &[Waypoint]| -> Result<(), String> {
        seen.borrow_mut().push(w.to_vec());
        Ok(())
    };
    let out =
        solve_program_with(&program, &scene, &SolveOptions::default(), &record).expect("solves");
    let seen = seen.into_inner();
    assert_eq!(seen.len(), 1, "the first start is accepted");
    assert_eq!(seen[0], out.targets.waypoints, "exactly what is emitted");

    let scene = common::scene("spoon_cup");
    let mut b = common::Prog::new("contradiction");
    let head = b.point("spoon", "handle", copac::check::hir::PointAnchor::Head);
    let rim = b.point("cup", "rim", copac::check::hir::PointAnchor::Center);
    let up5 = b.vec([0.0, 0.0, 0.05], copac::check::hir::Ty::Vector);
    let up9 = b.vec([0.0, 0.0, 0.09], copac::check::hir::Ty::Vector);
    let a = b.bin(
        copac::check::hir::BinaryOp::Add,
        rim,
        up5,
        copac::check::hir::Ty::Point,
    );
    let c = b.bin(
        copac::check::hir::BinaryOp::Add,
        rim,
        up9,
        copac::check::hir::Ty::Point,
    );
    b.require_eq(head, a, "head 5 cm above rim");
    b.require_eq(head, c, "head 9 cm above rim");
    b.pose("impossible", vec![]);
    let program = b.grasp("spoon", "handle");
    let asked = std::cell::Cell::new(0);
    let count = |_: &[Waypoint]| -> Result<(), String> {
        asked.set(asked.get() + 1);
        Err("never".into())
    };
    let out = solve_program_with(&program, &scene, &SolveOptions::default(), &count).expect("runs");
    assert_eq!(out.poses[0].status, PoseStatus::Infeasible);
    assert_eq!(asked.get(), 0);
    assert!(out.poses[0].rejections.is_empty());
}

#[test]
fn same_input_same_answer_and_always_accept_is_solve_program() {
    let options = SolveOptions::default();
    for stem in ["flower_vase", "eraser_drawer", "spoon_cup"] {
        let (program, scene) = load(stem);
        let a =
            solve_program_with(&program, &scene, &options, &not_facing_the_robot).expect("solves");
        let b =
            solve_program_with(&program, &scene, &options, &not_facing_the_robot).expect("solves");
        assert_eq!(timeless(a), timeless(b), "{stem}");
        let plain = solve_program(&program, &scene, &options).expect("solves");
        let accept_all =
            solve_program_with(&program, &scene, &options, &|_| Ok(())).expect("solves");
        assert_eq!(timeless(plain), timeless(accept_all), "{stem}");
    }
}
