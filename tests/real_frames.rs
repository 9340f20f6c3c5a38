//! The real camera frames of `../shared/real-rgbd/ucn-demo` (issue 20):
//! `bench real` over all nine, and the three programs of `examples/real/`
//! planned on their frames. The frames are never part of the repository;
//! where they are absent, each test says so and checks nothing else.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn copac(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_copac"))
        .args(args)
        .output()
        .unwrap()
}

fn frames() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/real-rgbd/ucn-demo");
    if dir.join("boxes.json").is_file() {
        Some(dir)
    } else {
        eprintln!(
            "SKIPPED: the real frames are absent ({} does not exist); this test needs them and checks nothing without them",
            dir.display()
        );
        None
    }
}

/// Found, merges and spurious objects on the nine frames, as of this
/// commit: a floor under today's figures, so a change that loses objects
/// fails here.
#[test]
fn bench_real_finds_at_least_todays_objects() {
    let Some(dir) = frames() else { return };
    let images = tempfile::tempdir().unwrap();
    let d = dir.to_string_lossy().to_string();
    let i = images.path().to_string_lossy().to_string();
    let out = copac(&["bench", "real", &d, "--images", &i]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    let total = text
        .lines()
        .find(|l| l.starts_with("total:"))
        .expect("a total line");
    let found: usize = total["total: ".len()..]
        .split('/')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(found >= 69, "{text}");
    let merges: usize = total
        .split(", ")
        .find_map(|part| part.strip_suffix(" merge(s)"))
        .and_then(|n| n.trim().parse().ok())
        .expect("a merge count");
    assert!(merges <= 1, "{text}");
    for f in [
        "000000-objects.png",
        "000000-parts.png",
        "000000-foreground.png",
    ] {
        assert!(images.path().join(f).is_file(), "{f} not written");
    }
}

#[test]
fn the_three_real_frame_programs_plan() {
    let Some(dir) = frames() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // The part each program's grasp mark names today, checked by eye on
    // the grasp picture, and the part every mark of the program names: a
    // segmenter change that renumbers the marks must fail here, not plan
    // a grasp on another object or a place over it.
    for (program, frame, grasped, marks) in [
        (
            "marker_into_mug",
            "000007",
            "object4.part1",
            &[("#2", "object4.part1"), ("#10", "object2.part3")][..],
        ),
        (
            "mug_into_bowl",
            "000000",
            "object8.part3",
            &[
                ("#36", "object8.part3"),
                ("#10", "object8.part1"),
                ("#7", "object2.part2"),
            ],
        ),
        (
            "cup_onto_can",
            "000004",
            "object2.part1",
            &[("#2", "object2.part1"), ("#4", "object4.part1")],
        ),
    ] {
        let p = |s: &str| {
            dir.join(format!("{frame}-{s}.png"))
                .to_string_lossy()
                .to_string()
        };
        let rec = tmp
            .path()
            .join(format!("{frame}.mcap"))
            .to_string_lossy()
            .to_string();
        let k = dir.join("camera_params.json").to_string_lossy().to_string();
        let made = copac(&[
            "scene",
            "from-rgbd",
            "--color",
            &p("color"),
            "--depth",
            &p("depth"),
            "--intrinsics",
            &k,
            "-o",
            &rec,
        ]);
        assert!(
            made.status.success(),
            "{}",
            String::from_utf8_lossy(&made.stderr)
        );
        let inspected = copac(&["scene", "inspect", &rec]);
        let listing = String::from_utf8_lossy(&inspected.stdout).to_string();
        for (mark, part) in marks {
            assert!(
                listing
                    .lines()
                    .any(|l| l.starts_with(&format!("  {mark} {part} "))),
                "{program} on {frame}: {mark} should name {part}: {listing}"
            );
        }
        let source = root
            .join(format!("examples/real/{program}.copa"))
            .to_string_lossy()
            .to_string();
        let picture = tmp.path().join(format!("{program}.png"));
        let picture = picture.to_string_lossy().to_string();
        let out = copac(&[&source, "--scene", &rec, "--grasp-image", &picture]);
        let text = String::from_utf8_lossy(&out.stdout).to_string();
        assert!(
            out.status.success()
                && text.contains("status: solved")
                && text.contains("collision-free"),
            "{program} on {frame}: {text}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            text.contains(&format!("grasp {grasped}\n")),
            "{program} on {frame} should grasp {grasped}: {text}"
        );
        let drawn = image::open(&picture).expect("the grasp picture");
        assert_eq!((drawn.width(), drawn.height()), (640, 480));
    }
}
