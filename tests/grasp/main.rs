//! Grasp-stage tests on ray-cast synthetic fixtures: the chosen grasp's
//! fingers close on the task's grasping part, imported GraspNet candidates
//! go through the filter correctly, and infeasible parts fail for the right
//! reason.

mod fixtures;

use copac::grasp::filter::{DropReason, MaskMethod};
use copac::grasp::npy::write_npy_f64;
use copac::grasp::stage::grasp_stage;
use copac::grasp::{
    GraspConfig, GraspError, GraspOutcome, GraspSource, Reachability, WorkspaceReach,
};
use copac::solve::targets::{Motion, Origin};
use fixtures::Fixture;
use nalgebra::{Isometry3, Matrix3, Point3, Vector3};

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

/// A GraspNet row (score, width, height, depth, R row-major, t, id) for a
/// grasp expressed in the frame `frame_from_base` maps the base frame to.
fn graspnet_row(
    score: f64,
    width: f64,
    depth: f64,
    approach: Vector3<f64>,
    closing: Vector3<f64>,
    point: Point3<f64>,
    frame_from_base: &Isometry3<f64>,
) -> Vec<f64> {
    let a = frame_from_base * approach;
    let c = frame_from_base * closing;
    let m = Matrix3::from_columns(&[a, c, a.cross(&c)]);
    let t = frame_from_base * point;
    let mut row = vec![score, width, 0.02, depth];
    for r in 0..3 {
        for k in 0..3 {
            row.push(m[(r, k)]);
        }
    }
    row.extend_from_slice(&[t.x, t.y, t.z, 0.0]);
    row
}

/// Five candidates: 0 head (best score), 1 handle good, 2 handle better
/// but approaching from below (unreachable), 3 handle with fingers in the
/// table, 4 handle lower score.
fn hammer_rows(frame_from_base: &Isometry3<f64>) -> Vec<f64> {
    let down = Vector3::new(0.0, 0.0, -1.0);
    let across = Vector3::y();
    let mut rows = Vec::new();
    rows.extend(graspnet_row(
        0.95,
        0.045,
        0.02,
        down,
        Vector3::x(),
        Point3::new(0.64, 0.0, 0.032),
        frame_from_base,
    ));
    rows.extend(graspnet_row(
        0.80,
        0.04,
        0.015,
        down,
        across,
        Point3::new(0.50, 0.0, 0.028),
        frame_from_base,
    ));
    rows.extend(graspnet_row(
        0.90,
        0.04,
        0.015,
        -down,
        across,
        Point3::new(0.52, 0.0, 0.0),
        frame_from_base,
    ));
    rows.extend(graspnet_row(
        0.85,
        0.04,
        0.06,
        down,
        across,
        Point3::new(0.46, 0.0, 0.028),
        frame_from_base,
    ));
    rows.extend(graspnet_row(
        0.60,
        0.04,
        0.015,
        down,
        across,
        Point3::new(0.44, 0.0, 0.028),
        frame_from_base,
    ));
    rows
}

/// Imports `path` and runs the stage on the hammer handle.
fn stage_file(f: &Fixture, path: &std::path::Path) -> GraspOutcome {
    let candidates =
        copac::grasp::import::load_candidates(path, None, Some(&f.observation)).unwrap();
    grasp_stage(
        &f.scene,
        Some(&f.observation),
        "hammer",
        "handle",
        Some(candidates),
        &WorkspaceReach::default(),
        &GraspConfig::default(),
    )
    .unwrap()
}

fn check_imported(outcome: &GraspOutcome) {
    let r = &outcome.report;
    assert_eq!(r.candidates, 5);
    assert_eq!(r.mask_method, MaskMethod::LabelMask { views: 2, label: 1 });
    assert_eq!(r.in_mask, 4, "{:?}", r.drops);
    assert_eq!(r.in_dilated_mask, Some(4), "fewer than 5: dilated once");
    assert_eq!(r.reachable, 3);
    assert_eq!(r.collision_free, 2);
    assert_eq!(r.chosen, Some(1));
    let reasons: Vec<(usize, &DropReason)> = r.drops.iter().map(|d| (d.index, &d.reason)).collect();
    assert_eq!(reasons[0], (0, &DropReason::OutsideMask));
    assert!(
        matches!(reasons[1], (2, DropReason::Unreachable { .. })),
        "{reasons:?}"
    );
    assert!(
        matches!(
            reasons[2],
            (
                3,
                DropReason::HitsTable { .. } | DropReason::HitsCloud { .. }
            )
        ),
        "{reasons:?}"
    );
    assert_eq!(outcome.grasp.source, GraspSource::Imported);
    let expected_tcp = Vector3::new(0.50, 0.0, 0.028 - 0.015);
    assert!((outcome.grasp.tcp.translation.vector - expected_tcp).norm() < 1e-9);
}

#[test]
fn imported_npy_in_camera_frame_is_filtered() {
    let f = fixtures::hammer();
    let camera = &f.observation.views[0].camera;
    let data = hammer_rows(&camera.base_from_camera.inverse());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("grasps.npy");
    std::fs::write(&path, write_npy_f64(5, 17, &data)).unwrap();
    check_imported(&stage_file(&f, &path));
}

#[test]
fn imported_json_in_base_frame_is_filtered() {
    let f = fixtures::hammer();
    let data = hammer_rows(&Isometry3::identity());
    let grasps: Vec<serde_json::Value> = data
        .chunks(17)
        .map(|r| {
            serde_json::json!({
                "score": r[0], "width": r[1], "height": r[2], "depth": r[3],
                "rotation_matrix": [[r[4], r[5], r[6]], [r[7], r[8], r[9]], [r[10], r[11], r[12]]],
                "translation": [r[13], r[14], r[15]], "object_id": r[16] as i64
            })
        })
        .collect();
    let text = serde_json::json!({ "frame": "base", "grasps": grasps }).to_string();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("grasps.json");
    std::fs::write(&path, text).unwrap();
    check_imported(&stage_file(&f, &path));
}

fn imported(f: &Fixture, rows: &[f64]) -> Vec<copac::grasp::GraspCandidate> {
    let grasps =
        copac::grasp::import::parse_npy(&write_npy_f64(rows.len() / 17, 17, rows)).unwrap();
    copac::grasp::import::to_candidates(&grasps, &Isometry3::identity())
        .unwrap_or_else(|e| panic!("{e} {:?}", f.scene.frame))
}

struct Nowhere;
impl Reachability for Nowhere {
    fn check(&self, _: &Isometry3<f64>) -> Result<(), String> {
        Err("no IK solution".into())
    }
}

#[test]
fn infeasible_parts_say_why() {
    let f = fixtures::hammer();
    let config = GraspConfig::default();
    let reach = WorkspaceReach::default();
    let run = |cands, reach: &dyn Reachability| {
        grasp_stage(
            &f.scene,
            Some(&f.observation),
            "hammer",
            "handle",
            Some(cands),
            reach,
            &config,
        )
        .unwrap_err()
    };
    let e = run(Vec::new(), &reach);
    assert!(matches!(e, GraspError::NoCandidates { .. }), "{e}");
    assert!(
        e.to_string()
            .contains("no grasp candidates for `hammer.handle`"),
        "{e}"
    );

    let head_only: Vec<f64> = hammer_rows(&Isometry3::identity())[..17].to_vec();
    let e = run(imported(&f, &head_only), &reach);
    assert!(matches!(e, GraspError::OutsideMask { .. }), "{e}");
    assert_eq!(e.report().unwrap().in_dilated_mask, Some(0));
    assert!(e.to_string().contains("outside the part's mask"), "{e}");

    let all = hammer_rows(&Isometry3::identity());
    let e = run(imported(&f, &all), &Nowhere);
    assert!(matches!(e, GraspError::Unreachable { .. }), "{e}");
    assert!(
        e.to_string().contains("4 of 5") && e.to_string().contains("no IK solution"),
        "{e}"
    );

    let in_table: Vec<f64> = all[3 * 17..4 * 17].to_vec();
    let e = run(imported(&f, &in_table), &reach);
    assert!(matches!(e, GraspError::Colliding { .. }), "{e}");
    assert!(
        e.to_string().contains("below the table") || e.to_string().contains("collides"),
        "{e}"
    );

    // Unknown names are errors too, and a scene already holding something.
    let e = grasp_stage(
        &f.scene,
        Some(&f.observation),
        "hammer",
        "claw",
        None,
        &reach,
        &config,
    )
    .unwrap_err();
    assert!(e.to_string().contains("parts: handle, face"), "{e}");
    let mut held = f.scene.clone();
    held.held = Some(copac::scene::model::Held {
        object: "hammer".into(),
        part: "handle".into(),
        tcp: Isometry3::identity(),
    });
    let e = grasp_stage(
        &held,
        Some(&f.observation),
        "hammer",
        "handle",
        None,
        &reach,
        &config,
    )
    .unwrap_err();
    assert!(matches!(e, GraspError::AlreadyHolding { .. }), "{e}");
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

/// Runs the `copac` binary, returning (exit code, stdout, stderr).
fn copac(args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_copac"))
        .args(args)
        .output()
        .expect("run copac");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).to_string(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

#[test]
fn cli_prints_counts_and_the_chosen_grasp() {
    let f = fixtures::hammer();
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.json");
    let obs = dir.path().join("obs.json");
    std::fs::write(&scene, serde_json::to_string(&f.scene).unwrap()).unwrap();
    let mut observation = f.observation.clone();
    for v in &mut observation.views {
        for d in &mut v.depth.as_mut().unwrap().data {
            if !d.is_finite() {
                *d = 0.0;
            }
        }
    }
    std::fs::write(&obs, serde_json::to_string(&observation).unwrap()).unwrap();
    let (s, o) = (scene.to_str().unwrap(), obs.to_str().unwrap());

    let (code, stdout, stderr) = copac(&[
        "grasp",
        "--scene",
        s,
        "--observation",
        o,
        "--part",
        "hammer.handle",
        "--json",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let position: Vec<f64> = serde_json::from_value(v["chosen"]["position_m"].clone()).unwrap();
    assert_eq!(
        f.nearest_part(&Point3::new(position[0], position[1], 0.014)),
        "hammer.handle"
    );
    assert!(v["counts"]["candidates"].as_u64().unwrap() > v["counts"]["in_mask"].as_u64().unwrap());
    let reasons: Vec<&str> = v["drops"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["reason"].as_str().unwrap())
        .collect();
    assert!(
        reasons
            .iter()
            .any(|r| r.contains("outside the part mask")
                || r.contains("fingers not both on the part")),
        "{reasons:?}"
    );

    let (code, stdout, _) = copac(&[
        "grasp",
        "--scene",
        s,
        "--observation",
        o,
        "--part",
        "hammer.handle",
    ]);
    assert_eq!(code, 0);
    for needle in [
        "in part mask:",
        "reachable:",
        "collision-free:",
        "TCP position:",
        "width:",
        " mm",
        "score",
    ] {
        assert!(stdout.contains(needle), "{needle} missing in\n{stdout}");
    }

    let npy = dir.path().join("head.npy");
    std::fs::write(
        &npy,
        write_npy_f64(1, 17, &hammer_rows(&Isometry3::identity())[..17]),
    )
    .unwrap();
    let (code, _, stderr) = copac(&[
        "grasp",
        "--scene",
        s,
        "--observation",
        o,
        "--part",
        "hammer.handle",
        "--candidates",
        npy.to_str().unwrap(),
        "--candidates-frame",
        "base",
    ]);
    assert_eq!(code, 5, "{stderr}");
    assert!(
        stderr.contains("outside the part's mask") && stderr.contains("candidates:     1"),
        "{stderr}"
    );

    let (code, _, stderr) = copac(&["grasp", "--scene", s, "--part", "hammer.claw"]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("no part `claw`"), "{stderr}");
    let (code, _, stderr) = copac(&[
        "grasp",
        "--scene",
        "missing.mcap",
        "--part",
        "hammer.handle",
    ]);
    assert_eq!(code, 4, "{stderr}");
}

/// Every candidate file under tests/grasp/candidates/ goes through import
/// and the filter on the hammer fixture (handle requested); the snapshot
/// holds the counts, each drop's reason and the choice, or the error.
/// (Workspace reachability keeps the snapshots independent of IK internals.)
#[test]
fn candidate_files() {
    let f = fixtures::hammer();
    let reach = WorkspaceReach::default();
    insta::glob!("candidates/*.json", |path| {
        let result = copac::grasp::import::load_candidates(path, None, Some(&f.observation))
            .and_then(|c| {
                grasp_stage(
                    &f.scene,
                    Some(&f.observation),
                    "hammer",
                    "handle",
                    Some(c),
                    &reach,
                    &GraspConfig::default(),
                )
                .map_err(|e| e.to_string())
            });
        let summary = match result {
            Ok(o) => {
                let p = o.grasp.tcp.translation.vector;
                let r = &o.report;
                let mut s = format!(
                    "candidates {} | in mask {} | dilated {:?} | reachable {} | collision-free {}\nchosen #{} score {:.2} tcp [{:.4}, {:.4}, {:.4}] m width {:.1} mm\n",
                    r.candidates, r.in_mask, r.in_dilated_mask, r.reachable, r.collision_free,
                    r.chosen.unwrap_or(usize::MAX), o.grasp.score, p.x, p.y, p.z, o.grasp.width * 1e3
                );
                for d in &r.drops {
                    s.push_str(&format!("drop #{}: {}\n", d.index, d.reason));
                }
                s
            }
            Err(e) => format!("error: {e}\n"),
        };
        insta::assert_snapshot!(summary);
    });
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
