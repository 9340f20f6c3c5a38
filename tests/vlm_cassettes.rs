//! The shipped cassettes (`cassettes/<task>/`) replayed offline, from the
//! synthetic recording (`copac scene synth TASK --seed 1`) to a planned
//! trajectory, for all ten tasks; the programs the pipeline accepts are
//! insta snapshots. The cassettes' answers are hand-written
//! (`cassettes/<task>/script.md`), chatty and sometimes wrong on the first
//! try, so grounding correction and repair (diagnostics and the solver
//! report) are exercised; each cassette says `"hand_written": true`.
//!
//! `cargo test --release --test vlm_cassettes -- --ignored bless` rebuilds
//! the cassettes from the scripts (through `--record` against the scripted
//! local server); needed after a prompt or an annotation image changes,
//! which makes the replay tests fail with "has no answer for …".

#[path = "support/fake_openai.rs"]
mod fake_openai;
#[path = "support/vlm_harness.rs"]
mod harness;

use harness::*;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Generous: the grasp fallbacks of some tasks plan several times, and CI
/// machines are shared.
const LIMIT: Duration = Duration::from_secs(900);

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The instruction of a task: the `task "..."` line of its example.
fn instruction(task: &str) -> String {
    let text = std::fs::read_to_string(root().join(format!("examples/{task}.copa"))).expect("example");
    let line = text.lines().find(|l| l.starts_with("task \"")).expect("task line");
    line.trim_start_matches("task \"").trim_end_matches('"').to_string()
}

/// `(stage, answer)` in order, from `cassettes/<task>/script.md`.
fn script(task: &str) -> Vec<(String, String)> {
    let text = std::fs::read_to_string(root().join(format!("cassettes/{task}/script.md"))).expect("script");
    let mut out: Vec<(String, String)> = Vec::new();
    for line in text.lines() {
        if let Some(stage) = line.strip_prefix("=== ") {
            out.push((stage.trim().to_string(), String::new()));
        } else if let Some((_, answer)) = out.last_mut() {
            answer.push_str(line);
            answer.push('\n');
        }
    }
    out.into_iter().map(|(s, a)| (s, a.trim().to_string() + "\n")).collect()
}

/// Answers that go through the checker (rounds).
fn expected_rounds(task: &str) -> usize {
    script(task)
        .iter()
        .filter(|(s, _)| s == "generate" || s.starts_with("repair-") || s == "solver-report")
        .count()
}

fn replay(task: &str) {
    let rec = recording(task);
    let out = fresh_dir(&format!("replay_{task}"));
    let cassette = root().join(format!("cassettes/{task}"));
    let ran = run(
        &["run", &instruction(task), "--scene", rec.to_str().unwrap(), "--replay", cassette.to_str().unwrap(),
          "-o", out.to_str().unwrap()],
        LIMIT,
    );
    assert_eq!(ran.code, 0, "{task}: {}\n{}", ran.stdout, ran.stderr);
    assert!(ran.stderr.contains("hand-written answers, not recorded from a model"), "{}", ran.stderr);
    let summary = read_json(&out.join("run.json"));
    assert_eq!(summary["status"], "planned", "{task}: {summary:#}");
    assert_eq!(summary["hand_written_cassette"], true);
    assert_eq!(summary["rounds_needed"], expected_rounds(task), "{task}: {summary:#}");
    assert!(summary["trajectory"]["points"].as_u64().unwrap_or(0) > 2);
    for f in ["trajectory.json", "results.mcap", "images/annotated.png", "images/objects.png", "report.txt"] {
        assert!(out.join(f).is_file(), "{task}: missing {f}");
    }
    let n = script(task).len();
    assert_eq!(summary["exchanges"].as_array().map(Vec::len), Some(n), "{task}: one exchange per scripted answer");
    assert_no_partial(&out);
    let program = std::fs::read_to_string(out.join("program.copa")).expect("program");
    insta::assert_snapshot!(format!("cassette_{task}"), program);
}

macro_rules! replay_tests {
    ($($task:ident),*) => { $( #[test] fn $task() { replay(stringify!($task)); } )* };
}

mod replay {
    use super::replay;
    replay_tests!(hammer_nail, find_scissors, press_button, open_drawer, pour_water, eraser_drawer, flower_vase,
                  glasses_shelf, spoon_cup, sweep_nuts);
}

const TASKS: [&str; 10] = [
    "hammer_nail", "find_scissors", "press_button", "open_drawer", "pour_water", "eraser_drawer", "flower_vase",
    "glasses_shelf", "spoon_cup", "sweep_nuts",
];

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
}

#[test]
#[ignore = "rebuilds cassettes/ from cassettes/*/script.md; run after changing a prompt"]
fn bless() {
    // `COPAC_BLESS_TASKS=pour_water,spoon_cup` limits the rebuild.
    let only = std::env::var("COPAC_BLESS_TASKS").unwrap_or_default();
    for task in TASKS.into_iter().filter(|t| only.is_empty() || only.split(',').any(|o| o == *t)) {
        let answers = script(task);
        let server = fake_openai::FakeServer::start(
            answers.iter().map(|(_, a)| fake_openai::Step::Answer(a.clone())).collect(),
        );
        let rec = recording(task);
        let out = fresh_dir(&format!("bless_out_{task}"));
        let tape = fresh_dir(&format!("bless_tape_{task}"));
        let ran = run(
            &["run", &instruction(task), "--scene", rec.to_str().unwrap(), "--model", "hand-written",
              "--base-url", &server.base_url, "--api-key-env", KEY_VAR, "-o", out.to_str().unwrap(),
              "--record", tape.to_str().unwrap()],
            LIMIT,
        );
        assert_eq!(ran.code, 0, "{task}: {}\n{}", ran.stdout, ran.stderr);
        // The scripted stages are the stages copac asked, in order.
        let summary = read_json(&out.join("run.json"));
        let stages: Vec<String> = summary["exchanges"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x["stage"].as_str().unwrap().to_string())
            .collect();
        let want: Vec<String> = answers.iter().map(|(s, _)| s.clone()).collect();
        assert_eq!(stages, want, "{task}: the script's stages do not match the requests");
        assert_no_key(&[&out, &tape], &ran);
        let dest = root().join(format!("cassettes/{task}"));
        let _ = std::fs::remove_dir_all(dest.join("exchanges"));
        copy_dir(&tape.join("exchanges"), &dest.join("exchanges"));
        let meta = serde_json::json!({
            "format": "copac.cassette/1",
            "model": "hand-written",
            "hand_written": true,
            "note": "Hand-written answers (script.md) in the form a model answers, NOT recorded from a model; \
                     keyed on the requests copac makes for `copac scene synth TASK --seed 1`. Images are not \
                     stored: `copac run` writes them to its output folder, and the requests name them by SHA-256.",
        });
        std::fs::write(dest.join("cassette.json"), serde_json::to_string_pretty(&meta).unwrap() + "\n").unwrap();
    }
}
