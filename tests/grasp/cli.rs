//! The `copac grasp` command line on a fixture written to JSON.

use super::fixtures;
use super::imported::hammer_rows;
use copac::grasp::npy::write_npy_f64;
use nalgebra::{Isometry3, Point3};

#[path = "../support/run_copac.rs"]
mod run_copac;
use run_copac::copac;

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
