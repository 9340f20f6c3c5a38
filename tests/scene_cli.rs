//! The scene commands end to end: synth → inspect → annotate → export.

use std::path::Path;
use std::process::{Command, Output};

fn copac(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_copac"))
        .args(args)
        .output()
        .unwrap()
}

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).to_string()
}

fn data(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/scene/data")
        .join(name)
        .to_string_lossy()
        .to_string()
}

/// The hammer_nail recording of seed 4 at `path`.
fn synth_hammer(path: &str) {
    ok(&copac(&[
        "scene",
        "synth",
        "hammer_nail",
        "--seed",
        "4",
        "-o",
        path,
    ]));
}

#[test]
fn synth_annotate_export() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).to_string_lossy().to_string();
    synth_hammer(&p("s.mcap"));
    let inspect = ok(&copac(&["scene", "inspect", &p("s.mcap")]));
    assert!(
        inspect.contains("hammer.handle")
            && inspect.contains("vector")
            && inspect.contains("nail.head"),
        "{inspect}"
    );
    ok(&copac(&[
        "annotate",
        &p("s.mcap"),
        "--stage",
        "objects",
        "-o",
        &p("objects.png"),
    ]));
    let img = image::open(p("objects.png")).unwrap();
    assert_eq!((img.width(), img.height()), (640, 480));
    ok(&copac(&[
        "annotate",
        &p("s.mcap"),
        "--stage",
        "parts",
        "--object",
        "hammer",
        "--for",
        "task",
        "-o",
        &p("hammer.png"),
    ]));
    let crop = image::open(p("hammer.png")).unwrap();
    assert!(crop.width() < 640 && crop.height() < 480);
    let out = copac(&[
        "annotate",
        &p("s.mcap"),
        "--stage",
        "parts",
        "--object",
        "anvil",
        "-o",
        &p("anvil.png"),
    ]);
    assert_eq!(out.status.code(), Some(4));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no object `anvil`"));
    assert!(!Path::new(&p("anvil.png")).exists());
    let exported = ok(&copac(&[
        "scene",
        "export",
        &p("s.mcap"),
        "-o",
        &p("results.mcap"),
    ]));
    assert!(exported.contains("cloud points"), "{exported}");
    let rec = copac::sensor::mcap::reader::Recording::read(Path::new(&p("results.mcap"))).unwrap();
    assert!(rec.topics.contains_key("/copac/cloud") && rec.topics.contains_key("/copac/parts"));
}

#[test]
fn unknown_task_is_a_usage_error() {
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("x.mcap");
    let out = copac(&[
        "scene",
        "synth",
        "hammer_nails",
        "-o",
        out_path.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("did you mean `hammer_nail`"), "{err}");
    assert!(!out_path.exists());
}

#[test]
fn inspect_independent_bag() {
    let text =
        ok(&copac(&["scene", "inspect", &data("python_ros2.mcap")])).replace(&data(""), "<data>/");
    insta::with_settings!({snapshot_path => "scene/snapshots", prepend_module_to_snapshot => false}, {
        insta::assert_snapshot!("inspect_python_ros2", text);
    });
}

/// `copac scene label`: masks saved as PNGs by a user's script, plus a
/// label table, are added to a recording and read back.
#[test]
fn label_command_adds_segmentation() {
    use copac::perception::recording::load_mcap;
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).to_string_lossy().to_string();
    let original = load_mcap(
        Path::new(&data("python_ros2.mcap")),
        &copac::robot::panda_sensor_options(),
    )
    .unwrap();
    let mut args = vec![
        "scene".to_string(),
        "label".into(),
        data("python_ros2.mcap"),
    ];
    for (i, v) in original.observation.views.iter().enumerate() {
        let l = v.labels.as_ref().unwrap();
        let png = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_raw(
            l.width,
            l.height,
            l.data.clone(),
        )
        .unwrap();
        let file = p(&format!("mask{i}.png"));
        png.save(&file).unwrap();
        let prefix = v
            .camera
            .name
            .trim_end_matches("/color/image_raw")
            .to_string();
        args.extend(["--mask".into(), format!("{prefix}={file}")]);
    }
    std::fs::write(p("table.json"), r#"{"objects":[{"name":"crate","label":1,"parts":[{"name":"lid","label":2}]},{"name":"rod","parts":[{"name":"shaft","label":3}]}]}"#).unwrap();
    args.extend([
        "--table".into(),
        p("table.json"),
        "-o".into(),
        p("labelled.mcap"),
    ]);
    ok(&Command::new(env!("CARGO_BIN_EXE_copac"))
        .args(&args)
        .output()
        .unwrap());
    let relabelled = load_mcap(
        Path::new(&p("labelled.mcap")),
        &copac::robot::panda_sensor_options(),
    )
    .unwrap();
    let lid = relabelled
        .scene
        .part("crate", "lid")
        .unwrap()
        .part
        .geometry
        .clone();
    assert_eq!(
        lid,
        original.scene.part("box", "top").unwrap().part.geometry
    );
    assert!(relabelled.scene.part("rod", "shaft").is_some());
    // A mask label the table does not name is an error, with no output.
    std::fs::write(
        p("short.json"),
        r#"{"objects":[{"name":"crate","label":1}]}"#,
    )
    .unwrap();
    let n = args.len();
    args[n - 3] = p("short.json");
    args[n - 1] = p("bad.mcap");
    let out = Command::new(env!("CARGO_BIN_EXE_copac"))
        .args(&args)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(4));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("which the label table does not name"), "{err}");
    assert!(!Path::new(&p("bad.mcap")).exists());
}

/// The whole perceived scene of one synthetic task, as a person reads it.
#[test]
fn inspect_synthetic_hammer_nail() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir
        .path()
        .join("hammer_nail.mcap")
        .to_string_lossy()
        .to_string();
    ok(&copac(&[
        "scene",
        "synth",
        "hammer_nail",
        "--seed",
        "1",
        "-o",
        &path,
    ]));
    let text = ok(&copac(&["scene", "inspect", &path])).replace(&path, "<file>");
    insta::with_settings!({snapshot_path => "scene/snapshots", prepend_module_to_snapshot => false}, {
        insta::assert_snapshot!("inspect_synth_hammer_nail", text);
    });
}

/// A recording with no label topic is segmented geometrically: `scene
/// inspect` lists objects and parts by mark, `scene label --auto` writes the
/// masks into a copy that reads back as recorded labels.
#[test]
fn inspect_unlabelled_recording_lists_marks() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).to_string_lossy().to_string();
    ok(&copac(&[
        "scene",
        "synth",
        "press_button",
        "--seed",
        "2",
        "-o",
        &p("s.mcap"),
    ]));
    let text = ok(&copac(&[
        "scene",
        "inspect",
        &p("s.mcap"),
        "--segmenter",
        "geometric",
    ]));
    assert!(text.contains("labels geometric"), "{text}");
    assert!(text.contains("segmented geometrically"), "{text}");
    assert!(
        text.contains("#1 object1:") && text.contains("#2 object2:"),
        "{text}"
    );
    assert!(
        // Mark #1 is a part of some object (parts of near-equal area, a
        // box's faces, may be numbered in another order than marked).
        text.lines()
            .any(|l| l.trim_start().starts_with("#1 object") && l.contains(".part")),
        "{text}"
    );
    // No ground-truth name leaks into the geometric scene.
    assert!(
        !text.contains("stick.shaft") && !text.contains("button.top"),
        "{text}"
    );
    ok(&copac(&[
        "scene",
        "label",
        &p("s.mcap"),
        "--auto",
        "-o",
        &p("auto.mcap"),
    ]));
    let again = ok(&copac(&[
        "scene",
        "inspect",
        &p("auto.mcap"),
        "--segmenter",
        "recorded",
    ]));
    assert!(
        again.contains("labels yes") && again.contains("#1 object1:"),
        "{again}"
    );
    let parts = |t: &str| t.lines().filter(|l| l.contains(".part")).count();
    assert_eq!(parts(&again), parts(&text), "{again}");
}

/// `bench segmentation` scores the geometric segmenter against the
/// synthetic ground truth: per task, the share of objects with IoU ≥ 0.8
/// and of ground-truth parts matched by a proposal with IoU ≥ 0.6 must
/// stay above a floor (issue 14). Measured on these seeds: 100% for
/// scissors, spoon and cup (thin flat blades and a spoon's handle on its
/// bowl were the weak spots), 100% of the parts of open_drawer and
/// pour_water (67% and 89% before a bar's lengthwise strips were joined),
/// 89% of hammer_nail's (67% before curved growth stopped at the head's
/// end face; 78%, 7 of 9, since issue 20's table map and flying-pixel
/// holes) and of glasses_shelf's (78%; 89% until depth halos were dropped
/// by default, which on ideal depth merges the frame of seed 2's glasses
/// into their lenses, 7 of 9, while on realistic depth the same task goes
/// from 78% to 89%).
#[test]
fn geometric_segmentation_meets_per_task_iou_floors() {
    // Task, floor for objects, floor for parts (%).
    let floors = [
        ("find_scissors", 90.0, 90.0),
        ("spoon_cup", 90.0, 90.0),
        ("open_drawer", 90.0, 90.0),
        ("pour_water", 90.0, 90.0),
        ("hammer_nail", 90.0, 75.0),
        ("glasses_shelf", 85.0, 75.0),
    ];
    // Per task on ideal depth; the realistic totals are the next test.
    let mut args = vec![
        "bench",
        "segmentation",
        "--seeds",
        "3",
        "--depth-noise",
        "ideal",
    ];
    for (task, _, _) in &floors {
        args.extend(["--task", task]);
    }
    let text = ok(&copac(&args));
    for (task, objects, parts) in floors {
        assert_segmentation_row(&text, task, objects, parts);
    }
    assert!(
        text.contains("time (2 cameras of 640×480 px): median"),
        "{text}"
    );
}

/// On the realistic depth model, the default (issue 20), the totals over
/// the ten tasks meet the issue's goals: measured on these seeds, 96.3%
/// of the objects with IoU ≥ 0.8 and 91.4% of the parts matched (87.0%
/// and 81.7% before sparse voxels' points were labelled and flat parts
/// grown by colour, 88.2% parts before round rims were parts).
#[test]
fn geometric_segmentation_on_realistic_depth_meets_the_totals() {
    let text = ok(&copac(&["bench", "segmentation", "--seeds", "3"]));
    assert!(text.contains("depth model: realistic"), "{text}");
    assert_segmentation_row(&text, "all ", 95.0, 90.0);
}

/// The `bench segmentation` row starting with `label` has at least
/// `objects` % of its objects with IoU ≥ 0.8 and `parts` % of its parts
/// matched (its three shares: objects, parts, parts of the objects found).
fn assert_segmentation_row(text: &str, label: &str, objects: f64, parts: f64) {
    let row = text
        .lines()
        .find(|l| l.starts_with(label))
        .unwrap_or_else(|| panic!("no row for {label}: {text}"));
    let shares: Vec<f64> = row
        .split_whitespace()
        .filter_map(|w| w.strip_suffix('%'))
        .map(|w| w.parse().unwrap())
        .collect();
    assert_eq!(shares.len(), 3, "{row}");
    assert!(shares[0] >= objects, "objects with IoU ≥ 0.8: {row}");
    assert!(shares[1] >= parts, "parts matched with IoU ≥ 0.6: {row}");
}

/// `scene depth-stats` measures every camera of a recording; a missing
/// file is an input error naming it.
#[test]
fn depth_stats_measures_each_camera() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.mcap").to_string_lossy().to_string();
    ok(&copac(&[
        "scene",
        "synth",
        "spoon_cup",
        "--seed",
        "3",
        "-o",
        &path,
    ]));
    let text = ok(&copac(&["scene", "depth-stats", &path]));
    let lines: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with(path.as_str()))
        .collect();
    assert_eq!(lines.len(), 2, "{text}");
    assert!(
        lines
            .iter()
            .all(|l| l.contains(" mm") && l.contains("no depth")),
        "{text}"
    );
    let missing = copac(&["scene", "depth-stats", "/nonexistent/x.mcap"]);
    assert_eq!(missing.status.code(), Some(4));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("/nonexistent/x.mcap"));
}

/// `copac plan --grasp-image` draws the chosen grasp on its part over the
/// first camera; a scene without images is refused and nothing is written.
#[test]
fn plan_draws_the_grasp_on_its_part() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).to_string_lossy().to_string();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let example = |n: &str| root.join("examples").join(n).to_string_lossy().to_string();
    synth_hammer(&p("s.mcap"));
    ok(&copac(&[
        &example("hammer_nail.copa"),
        "--scene",
        &p("s.mcap"),
        "--no-motion",
        "--grasp-image",
        &p("grasp.png"),
    ]));
    let img = image::open(p("grasp.png")).unwrap().to_rgb8();
    assert_eq!((img.width(), img.height()), (640, 480));
    let hand = img.pixels().filter(|px| px.0 == [255, 140, 0]).count();
    assert!(hand > 100, "the hand's outline is drawn ({hand} px)");
    let refused = copac(&[
        &example("hammer_nail.copa"),
        "--scene",
        &example("hammer_nail.yaml"),
        "--grasp-image",
        &p("none.png"),
    ]);
    assert!(!refused.status.success());
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(err.contains("--grasp-image needs camera images"), "{err}");
    assert!(!Path::new(&p("none.png")).exists());
}
