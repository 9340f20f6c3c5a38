//! `copac bench motion --compare-vamp`: without a Python that imports vamp
//! it prints the command to get one and still succeeds; with one (here a
//! stand-in speaking the driver's protocol: every problem "solved" by the
//! straight line from start to goal, at made-up times) it prints both rows
//! and cross-checks the paths on copac's exact shapes.

use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::Command;

fn problems(dir: &Path) -> PathBuf {
    let set = dir.join("box_panda");
    std::fs::create_dir_all(&set).unwrap();
    for id in ["0003", "0042"] {
        for kind in ["scene", "request"] {
            let from = format!("tests/plan/mbm/box_panda_{kind}{id}.yaml");
            std::fs::copy(&from, set.join(format!("{kind}{id}.yaml"))).unwrap();
        }
    }
    set
}

/// A "python" that imports anything and answers each problem line with a
/// straight-line path, VAMP's first line first.
const STAND_IN: &str = r#"#!/bin/sh
if [ "$2" = "import vamp" ]; then exit 0; fi
echo '{"vamp_version": "0.0.0-stand-in"}'
while IFS= read -r line; do
  name=$(printf '%s' "$line" | sed 's/.*"name":"\([^"]*\)".*/\1/')
  start=$(printf '%s' "$line" | sed 's/.*"start":\(\[[^]]*\]\).*/\1/')
  goal=$(printf '%s' "$line" | sed 's/.*"goal":\(\[[^]]*\]\).*/\1/')
  echo "{\"name\": \"$name\", \"solved\": true, \"planning_ns\": 50000, \"simplify_ns\": 150000, \"path\": [$start, $goal]}"
done
"#;

#[test]
fn compare_vamp_rows_and_cross_check() {
    let dir = std::env::temp_dir().join(format!("copac-bench-vamp-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let set = problems(&dir);
    let set_arg = set.to_str().unwrap();

    let missing = Command::new(env!("CARGO_BIN_EXE_copac"))
        .args(["bench", "motion", set_arg, "--compare-vamp", "--python"])
        .arg(dir.join("no-such-python"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&missing.stderr);
    assert!(missing.status.success(), "{err}");
    assert!(err.contains("pip install vamp-planner"), "{err}");
    assert!(
        err.contains(&format!(
            "copac bench motion {set_arg} --compare-vamp --python"
        )),
        "{err}"
    );

    let python = dir.join("python");
    std::fs::write(&python, STAND_IN).unwrap();
    std::fs::set_permissions(&python, std::fs::Permissions::from_mode(0o755)).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_copac"))
        .args(["bench", "motion", set_arg, "--compare-vamp", "--python"])
        .arg(&python)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{text}\n{err}");
    assert!(text.contains("same 2 problems"), "{text}");
    let vamp = text
        .lines()
        .find(|l| l.trim_start().starts_with("VAMP 0.0.0-stand-in"))
        .unwrap_or_else(|| panic!("{text}"));
    // 2/2 "solved"; planning 50 µs, simplification 150 µs, total 200 µs.
    assert!(
        vamp.contains("2/2")
            && vamp.contains("50.0 µs")
            && vamp.contains("150.0 µs")
            && vamp.contains("200.0 µs"),
        "{vamp}"
    );
    // The straight line from the start into the box goes through its walls.
    let checked = vamp.split("cross-check: ").nth(1).unwrap_or("");
    let free: usize = checked
        .split(' ')
        .next()
        .unwrap_or("x")
        .parse()
        .unwrap_or_else(|_| panic!("{vamp}"));
    assert!(free < 2, "{vamp}");
    assert!(
        err.contains("VAMP path rejected by copac's cross-check"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
