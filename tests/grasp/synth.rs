//! The grasp stage on the scene phase's synthetic task scenes
//! (`copac::synth`: two noisy 640×480 D435-like views, exact labels).

use copac::grasp::filter::distance_to_part;
use copac::grasp::{grasp_stage, GraspConfig, GraspOutcome, RobotReach};
use copac::scene::model::{PartGeometry, Scene};
use copac::sensor::observation::Observation;
use copac::synth;

/// The grasping part of each task (examples/TASKS.md).
pub const GRASPS: [(&str, &str, &str); 10] = [
    ("hammer_nail", "hammer", "handle"),
    ("find_scissors", "scissors", "handle"),
    ("press_button", "stick", "shaft"),
    ("open_drawer", "drawer", "handle"),
    ("pour_water", "kettle", "handle"),
    ("eraser_drawer", "eraser", "cover"),
    ("flower_vase", "flower", "stem"),
    ("glasses_shelf", "glasses", "frame"),
    ("spoon_cup", "spoon", "handle"),
    ("sweep_nuts", "rasp", "handle"),
];

fn grasp(scene: &Scene, obs: &Observation, object: &str, part: &str) -> GraspOutcome {
    let robot = copac::robot::Robot::panda();
    let reach = RobotReach::new(&robot, None);
    grasp_stage(
        scene,
        Some(obs),
        object,
        part,
        None,
        &reach,
        &GraspConfig::default(),
    )
    .unwrap_or_else(|e| panic!("{object}.{part}: {e}"))
}

/// Both fingers on the part's label (exact synthetic labels); for a vector
/// part, both contacts within 3 cm of its axis and the fingers closing
/// across it (closing axis within 45° of perpendicular to the part).
fn assert_on_part(
    scene: &Scene,
    obs: &Observation,
    outcome: &GraspOutcome,
    object: &str,
    part: &str,
) {
    let id = obs.labels.id_of(object, part).expect("part label");
    let g = &outcome.grasp;
    assert_eq!(
        g.contact_labels,
        Some([id, id]),
        "{object}.{part}: fingers on other labels"
    );
    let geometry = &scene.part(object, part).expect("part").part.geometry;
    if let PartGeometry::Vector { .. } = geometry {
        for c in g.contacts.expect("contacts") {
            let d = distance_to_part(geometry, &c);
            assert!(d < 0.03, "{object}.{part}: contact {d} m from the axis");
        }
        let across = g.closing().dot(&geometry.direction()).abs();
        assert!(
            across < std::f64::consts::FRAC_1_SQRT_2,
            "{object}.{part}: closing along the part (|cos| = {across})"
        );
    }
}

/// Every grasp chosen on a synthetic task scene is on the intended part
/// (never a wrong part), and a part without a feasible grasp fails with an
/// error rather than a grasp elsewhere. The sampler is not complete: on
/// seeds 1–8 it found a grasp for 77 of 80 task scenes (the misses: the
/// glasses frame, a 1 cm rod 1 mm from the lenses); this requires at least
/// 8 of the 10 tasks per seed, so a change of the synthetic objects does not
/// turn into a false failure while a regression still does.
#[test]
fn all_ten_tasks_grasp_the_intended_part() {
    let robot = copac::robot::Robot::panda();
    let reach = RobotReach::new(&robot, None);
    for seed in [1, 2] {
        let mut found = 0;
        for (task, object, part) in GRASPS {
            let out = synth::generate(task, seed).unwrap();
            let result = grasp_stage(
                &out.ground_truth,
                Some(&out.observation),
                object,
                part,
                None,
                &reach,
                &GraspConfig::default(),
            );
            match result {
                Ok(outcome) => {
                    assert_on_part(&out.ground_truth, &out.observation, &outcome, object, part);
                    found += 1;
                }
                Err(e) => {
                    let text = e.to_string();
                    assert!(
                        text.contains(&format!("`{object}.{part}`")),
                        "{task}: {text}"
                    );
                }
            }
        }
        assert!(
            found >= 8,
            "seed {seed}: grasps found for only {found} of 10 tasks"
        );
    }
}

/// Through a real ROS 2 bag: write it, read it back with the scene phase's
/// loader and perception, and grasp on the perceived scene.
#[test]
fn from_a_recorded_bag() {
    let out = synth::generate("hammer_nail", 4).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("hammer.mcap");
    std::fs::write(&path, out.to_ros2_bag().unwrap()).unwrap();
    let loaded =
        copac::perception::recording::load_mcap(&path, &copac::robot::panda_sensor_options())
            .unwrap();
    let outcome = grasp(&loaded.scene, &loaded.observation, "hammer", "handle");
    assert_on_part(
        &loaded.scene,
        &loaded.observation,
        &outcome,
        "hammer",
        "handle",
    );
    let held = outcome.scene.held.as_ref().unwrap();
    assert_eq!(
        (held.object.as_str(), held.part.as_str()),
        ("hammer", "handle")
    );
}

/// The glasses frame (a 1 cm rod 1 mm from the lenses) of glasses_shelf
/// seed 4: the first sampling pass puts none of its grasps on the frame;
/// the part-focused second pass, every seed on the frame, finds one.
#[test]
fn a_part_focused_second_pass_grasps_the_glasses_frame() {
    // Ideal depth until perception is reworked for realistic depth (issue 20).
    let out = synth::generate_with("glasses_shelf", 4, synth::DepthNoise::Ideal).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("glasses.mcap");
    std::fs::write(&path, out.to_ros2_bag().unwrap()).unwrap();
    let loaded =
        copac::perception::recording::load_mcap(&path, &copac::robot::panda_sensor_options())
            .unwrap();
    let outcome = grasp(&loaded.scene, &loaded.observation, "glasses", "frame");
    assert_on_part(
        &loaded.scene,
        &loaded.observation,
        &outcome,
        "glasses",
        "frame",
    );
    assert!(outcome.report.in_mask >= 1, "{:?}", outcome.report);
}

/// `copac grasp --scene bag.mcap --part …` end to end.
#[test]
fn cli_on_a_recorded_bag() {
    let out = synth::generate("spoon_cup", 1).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("spoon.mcap");
    std::fs::write(&path, out.to_ros2_bag().unwrap()).unwrap();
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_copac"))
        .args([
            "grasp",
            "--scene",
            path.to_str().unwrap(),
            "--part",
            "spoon.handle",
            "--json",
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(0), "{stderr}");
    let v: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(v["part"], "spoon.handle");
    assert!(v["counts"]["collision_free"].as_u64().unwrap() >= 1);
    let width = v["chosen"]["width_m"].as_f64().unwrap();
    assert!(width > 0.01 && width <= 0.08, "{width} m");
    let bad = dir.path().join("bad.mcap");
    std::fs::write(&bad, b"not an mcap").unwrap();
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_copac"))
        .args([
            "grasp",
            "--scene",
            bad.to_str().unwrap(),
            "--part",
            "spoon.handle",
        ])
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(4));
    assert!(String::from_utf8_lossy(&run.stderr).contains("bad.mcap"));
}

/// Cropped fusion (only the pixels that can see the box, no table samples)
/// keeps exactly the points of a full fusion that lie in the box and are
/// not unlabelled samples within the band above the table.
#[test]
fn cropped_fusion_is_the_full_fusion_filtered() {
    use copac::grasp::cloud::{fuse_around, fuse_views, labelled_box};
    let out = synth::generate("spoon_cup", 2).unwrap();
    let (obs, table) = (&out.observation, &out.ground_truth.table);
    let ids: Vec<u16> = obs.labels.ids_of_object("spoon").collect();
    let (margin, band) = (0.1, 0.008);
    for stride in [1, 3] {
        let (lo, hi) = labelled_box(obs, stride, &ids, margin).expect("spoon pixels");
        let kept = |p: &&copac::sensor::observation::CloudPoint| {
            let inside = (0..3).all(|k| p.position[k] >= lo[k] && p.position[k] <= hi[k]);
            let on_table = p.label == 0 && (p.position - table.point).dot(&table.normal) < band;
            inside && !on_table
        };
        let expected: Vec<_> = fuse_views(obs, stride)
            .iter()
            .filter(kept)
            .cloned()
            .collect();
        let cropped = fuse_around(obs, stride, &ids, margin, Some((table, band)));
        assert!(
            expected.len() > 100,
            "stride {stride}: {} points",
            expected.len()
        );
        assert_eq!(cropped, expected, "stride {stride}");
    }
}
