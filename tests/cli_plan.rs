//! `copac plan` / `copac FILE --scene S` / `copac ir` as a user runs them:
//! exit codes, output files, and error paths.

use std::path::PathBuf;
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn copac(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_copac"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn the_main_command_solves_an_example() {
    let out = copac(&[
        "examples/spoon_cup.copa",
        "--scene",
        "examples/spoon_cup.yaml",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    assert!(stdout.contains("qw"), "{stdout}");
    assert!(stdout.contains("roll°"));
    assert!(stdout.contains("pose above_cup: solved"));
    assert!(stdout.contains("status: solved"));
}

#[test]
fn json_goes_to_the_output_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("result.json");
    let p = path.to_string_lossy().to_string();
    let out = copac(&[
        "plan",
        "examples/hammer_nail.copa",
        "--scene",
        "examples/hammer_nail.yaml",
        "--json",
        "-o",
        &p,
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(out.stdout.is_empty());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).expect("written")).expect("json");
    assert_eq!(json["format"], "copac-result/1");
    assert_eq!(json["status"], "solved");
    assert_eq!(
        json["poses"][0]["tcp"]["quaternion_xyzw"]
            .as_array()
            .map(Vec::len),
        Some(4)
    );
    assert_eq!(json["waypoints"][1]["motion"], "linear");
}

#[test]
fn an_infeasible_program_exits_3_with_diagnostics() {
    let case = "tests/solve/infeasible_orientation";
    let out = copac(&[
        &format!("{case}/program.copa"),
        "--scene",
        &format!("{case}/scene.yaml"),
    ]);
    assert_eq!(out.status.code(), Some(3));
    assert!(text(&out.stdout).contains("status: infeasible"));
    let stderr = text(&out.stderr);
    assert!(stderr.contains("copac::infeasible"), "{stderr}");
    assert!(stderr.contains("perpendicular_to_table"), "{stderr}");
}

#[test]
fn a_bad_scene_exits_4_and_writes_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scene = dir.path().join("bad.yaml");
    let good = std::fs::read_to_string(root().join("examples/spoon_cup.yaml")).expect("scene");
    std::fs::write(&scene, good.replace("gripper: closed", "gripper: ajar")).expect("write");
    let result = dir.path().join("out.json");
    let out = copac(&[
        "examples/spoon_cup.copa",
        "--scene",
        &scene.to_string_lossy(),
        "--json",
        "-o",
        &result.to_string_lossy(),
    ]);
    assert_eq!(out.status.code(), Some(4));
    let stderr = text(&out.stderr);
    assert!(stderr.contains("robot.gripper"), "{stderr}");
    assert!(stderr.contains("line "), "{stderr}");
    assert!(!result.exists());
    assert!(
        std::fs::read_dir(dir.path()).expect("dir").count() == 1,
        "no temporary files left"
    );
}

#[test]
fn a_program_error_exits_1() {
    let dir = tempfile::tempdir().expect("tempdir");
    let program = dir.path().join("typo.copa");
    let good = std::fs::read_to_string(root().join("examples/spoon_cup.copa")).expect("program");
    std::fs::write(&program, good.replace("cup.rim.center", "cup.lid.center")).expect("write");
    let out = copac(&[
        &program.to_string_lossy(),
        "--scene",
        "examples/spoon_cup.yaml",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stdout.is_empty());
    assert!(text(&out.stderr).contains("lid"));
}

#[test]
fn ir_dumps_the_graph() {
    let out = copac(&[
        "ir",
        "examples/spoon_cup.copa",
        "--scene",
        "examples/spoon_cup.yaml",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    assert!(stdout.starts_with("pose above_cup:"), "{stdout}");
    assert!(stdout.contains("moving dir spoon.handle.dir"));
}

#[test]
fn timings_report_every_stage_in_text_and_json() {
    let args = [
        "examples/find_scissors.copa",
        "--scene",
        "examples/find_scissors.yaml",
        "--timings",
    ];
    let out = copac(&args);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    let line = stdout
        .lines()
        .find(|l| l.starts_with("timings: "))
        .unwrap_or_else(|| panic!("no timings line in {stdout}"));
    for stage in [
        "decode",
        "perception",
        "check",
        "grasp",
        "solve",
        "plan",
        "recheck",
        "total",
    ] {
        assert!(
            line.contains(&format!("{stage} ")),
            "{stage} missing: {line}"
        );
    }
    assert_eq!(line.matches(" ms").count(), 8, "{line}");

    let mut json_args = args.to_vec();
    json_args.push("--json");
    let out = copac(&json_args);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    let timings = json["timings"].as_object().expect("timings object");
    assert_eq!(timings.len(), 8, "{timings:?}");
    let total = timings["total_ms"].as_f64().expect("total");
    let parts: f64 = timings
        .iter()
        .filter(|(k, _)| *k != "total_ms")
        .map(|(_, v)| v.as_f64().expect("a number"))
        .sum();
    assert!(
        parts > 0.0 && parts <= total + 1e-6,
        "stages {parts} ms > total {total} ms"
    );

    // Without the flag the result carries no timings (it stays reproducible).
    let out = copac(
        &args[..3]
            .iter()
            .copied()
            .chain(["--json"])
            .collect::<Vec<_>>(),
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert!(json.get("timings").is_none());
}

#[test]
fn bench_recordings_times_the_main_job() {
    let out = copac(&[
        "bench",
        "recordings",
        "--task",
        "find_scissors",
        "--seeds",
        "1",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    let row = stdout
        .lines()
        .find(|l| l.starts_with("find_scissors"))
        .unwrap_or_else(|| panic!("no task row in {stdout}"));
    assert!(row.contains("1/1") && row.contains(" ms"), "{row}");
    assert!(stdout.contains("all: 1/1 planned; wall time"), "{stdout}");
    assert!(stdout.contains("stage medians: decode "), "{stdout}");
}

#[test]
fn a_preference_that_gives_way_leaves_the_pose_solved_with_a_warning() {
    let case = "tests/solve/preference_gives_way";
    let program = format!("{case}/program.copa");
    let scene = format!("{case}/scene.yaml");
    let out = copac(&[&program, "--scene", &scene, "--no-motion", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert_eq!(json["status"], "solved");
    let pose = &json["poses"][0];
    assert_eq!(pose["status"], "solved");
    assert_eq!(pose["unmet"], serde_json::json!([]));
    let label = "above_table(spoon.handle.head, 19 cm)";
    assert_eq!(pose["far_preferences"], serde_json::json!([label]));
    let preference = pose["constraints"]
        .as_array()
        .and_then(|cs| cs.iter().find(|c| c["label"] == label))
        .expect("the preference is reported");
    assert_eq!(preference["hard"], false);
    assert_eq!(preference["weight"], 2.0);
    assert_eq!(preference["met"], false);
    let residual = preference["residual"].as_f64().expect("residual");
    assert!((residual - 40.0).abs() < 1.0, "{residual} mm");
    let warning = json["diagnostics"]
        .as_array()
        .and_then(|ds| ds.iter().find(|d| d["code"] == "copac::preference-far"))
        .expect("a warning names the preference");
    assert_eq!(warning["severity"], "warning");
    assert!(warning["message"]
        .as_str()
        .is_some_and(|m| m.contains(label)));
    assert!(text(&out.stderr).contains("copac::preference-far"));

    let out = copac(&[&program, "--scene", &scene, "--no-motion"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    assert!(stdout.contains("pose upright: solved"), "{stdout}");
    assert!(stdout.contains("off   prefer w=2"), "{stdout}");
    assert!(
        stdout.contains(&format!(
            "warning: the preference `{label}` is left 40.0 mm"
        )),
        "{stdout}"
    );
}

#[test]
fn a_reader_that_stops_early_gets_no_panic() {
    use std::io::Read;
    use std::process::Stdio;
    // 147 kB of JSON: more than a pipe holds, so copac is still printing
    // when the reader goes away, as with `copac … --json | head`.
    let mut child = Command::new(env!("CARGO_BIN_EXE_copac"))
        .args([
            "examples/spoon_cup.copa",
            "--scene",
            "examples/spoon_cup.yaml",
            "--json",
        ])
        .current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("runs");
    let mut first = [0u8; 16];
    child
        .stdout
        .take()
        .expect("stdout")
        .read_exact(&mut first)
        .expect("some output");
    let out = child.wait_with_output().expect("exits");
    let stderr = text(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(out.status.code(), Some(141), "{stderr}");
}
