//! Imported GraspNet candidates through the filter, candidate files as
//! test data (insta snapshots), and parts with no feasible grasp.

use super::fixtures::{self, Fixture};
use copac::grasp::filter::{DropReason, MaskMethod};
use copac::grasp::npy::write_npy_f64;
use copac::grasp::stage::grasp_stage;
use copac::grasp::{
    GraspConfig, GraspError, GraspOutcome, GraspSource, Reachability, WorkspaceReach,
};
use nalgebra::{Isometry3, Matrix3, Point3, Vector3};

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
pub fn hammer_rows(frame_from_base: &Isometry3<f64>) -> Vec<f64> {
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
