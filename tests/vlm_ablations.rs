//! `copac run --no-foundation` (the paper's "w/o foundation" ablation: no
//! model, objects matched by name against the segmentation labels, poses
//! from the rule table) on all ten tasks, poses only (`--no-motion`). The
//! outcome of each task (exit code, status, grasp, rule) is an insta
//! snapshot: the baseline is expected to fail on some tasks (the paper
//! reports 11%), and it must fail clearly, never panic, and leave a
//! complete `run.json`.

#[path = "support/vlm_harness.rs"]
mod harness;

use harness::*;
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(600);

fn instruction(task: &str) -> String {
    let text = std::fs::read_to_string(format!(
        "{}/examples/{task}.copa",
        env!("CARGO_MANIFEST_DIR")
    ))
    .expect("example");
    let line = text
        .lines()
        .find(|l| l.starts_with("task \""))
        .expect("task line");
    line.trim_start_matches("task \"")
        .trim_end_matches('"')
        .to_string()
}

fn no_foundation(task: &str) {
    let rec = recording(task);
    let out = fresh_dir(&format!("no_foundation_{task}"));
    let instruction = instruction(task);
    let ran = run(
        &[
            "run",
            &instruction,
            "--scene",
            rec.to_str().unwrap(),
            "--no-foundation",
            "--no-motion",
            "-o",
            out.to_str().unwrap(),
        ],
        LIMIT,
    );
    assert!(!ran.stderr.contains("panicked"), "{task}: {}", ran.stderr);
    assert!(
        [0, 3, 5, 6].contains(&ran.code),
        "{task}: exit {}: {}",
        ran.code,
        ran.stderr
    );
    let summary = read_json(&out.join("run.json"));
    assert_eq!(summary["mode"], "no-foundation");
    assert_eq!(
        summary["model"],
        serde_json::Value::Null,
        "no model in this mode"
    );
    assert_eq!(
        summary["exchanges"].as_array().map(Vec::len),
        Some(0),
        "no request is made"
    );
    assert_no_partial(&out);
    let program = std::fs::read_to_string(out.join("program.copa")).unwrap_or_default();
    let rule = program
        .lines()
        .find_map(|l| l.strip_prefix("// Rule \""))
        .and_then(|l| l.split('"').next())
        .unwrap_or("-");
    let line = format!(
        "exit {}, status {}, grasp {}, rule {}{}",
        ran.code,
        summary["status"].as_str().unwrap_or("?"),
        summary["grounded"]["grasp"]["object"]
            .as_str()
            .map_or("-".to_string(), |o| format!(
                "{o}.{}",
                summary["grounded"]["grasp"]["part"].as_str().unwrap_or("?")
            )),
        rule,
        summary["error"]
            .as_str()
            .map(|e| format!("\n{e}"))
            .unwrap_or_default()
    );
    insta::assert_snapshot!(format!("no_foundation_{task}"), line);
}

macro_rules! tests {
    ($($task:ident),*) => { $( #[test] fn $task() { no_foundation(stringify!($task)); } )* };
}

tests!(
    hammer_nail,
    find_scissors,
    press_button,
    open_drawer,
    pour_water,
    eraser_drawer,
    flower_vase,
    glasses_shelf,
    spoon_cup,
    sweep_nuts
);
