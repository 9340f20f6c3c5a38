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
const LIMIT: Duration = Duration::from_secs(1800);
const BLESS_LIMIT: Duration = Duration::from_secs(3000);

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The instruction of a task: the `task "..."` line of its example.
fn instruction(task: &str) -> String {
    let text =
        std::fs::read_to_string(root().join(format!("examples/{task}.copa"))).expect("example");
    let line = text
        .lines()
        .find(|l| l.starts_with("task \""))
        .expect("task line");
    line.trim_start_matches("task \"")
        .trim_end_matches('"')
        .to_string()
}

/// A kind of cassette: the main loop or an ablation.
#[derive(Clone, Copy)]
struct Variant {
    /// Sub-folder of `cassettes/<task>/` ("" for the main loop).
    dir: &'static str,
    /// `copac run` flags of the mode.
    flags: &'static [&'static str],
    /// Replays plan the trajectory (else `--no-motion`: poses only).
    motion: bool,
}

const MAIN: Variant = Variant {
    dir: "",
    flags: &[],
    motion: true,
};
const NO_COARSE_TO_FINE: Variant = Variant {
    dir: "no-coarse-to-fine",
    flags: &["--no-coarse-to-fine"],
    motion: false,
};
const NO_CONSTRAINT: Variant = Variant {
    dir: "no-constraint",
    flags: &["--no-constraint"],
    motion: false,
};

fn cassette_dir(task: &str, v: Variant) -> PathBuf {
    root().join("cassettes").join(task).join(v.dir)
}

/// `(stage, answer)` in order, from the cassette's `script.md`.
fn script(task: &str, v: Variant) -> Vec<(String, String)> {
    let text = std::fs::read_to_string(cassette_dir(task, v).join("script.md")).expect("script");
    let mut out: Vec<(String, String)> = Vec::new();
    for line in text.lines() {
        if let Some(stage) = line.strip_prefix("=== ") {
            out.push((stage.trim().to_string(), String::new()));
        } else if let Some((_, answer)) = out.last_mut() {
            answer.push_str(line);
            answer.push('\n');
        }
    }
    out.into_iter()
        .map(|(s, a)| (s, a.trim().to_string() + "\n"))
        .collect()
}

/// Answers that go through the checker (rounds).
fn expected_rounds(task: &str, v: Variant) -> usize {
    script(task, v)
        .iter()
        .filter(|(s, _)| {
            s == "generate" || s == "poses" || s.starts_with("repair-") || s == "solver-report"
        })
        .count()
}

fn replay(task: &str, v: Variant) {
    let rec = recording(task);
    let out = fresh_dir(&format!("replay_{task}_{}", v.dir));
    let cassette = cassette_dir(task, v);
    let instruction = instruction(task);
    let mut args = vec![
        "run",
        &instruction,
        "--scene",
        rec.to_str().unwrap(),
        "--replay",
        cassette.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(v.flags);
    if !v.motion {
        args.push("--no-motion");
    }
    let ran = run(&args, LIMIT);
    assert_eq!(ran.code, 0, "{task}: {}\n{}", ran.stdout, ran.stderr);
    assert!(
        ran.stderr
            .contains("hand-written answers, not recorded from a model"),
        "{}",
        ran.stderr
    );
    let summary = read_json(&out.join("run.json"));
    assert_eq!(
        summary["status"],
        if v.motion { "planned" } else { "solved" },
        "{task}: {summary:#}"
    );
    assert_eq!(summary["hand_written_cassette"], true);
    assert_eq!(
        summary["rounds_needed"],
        expected_rounds(task, v),
        "{task}: {summary:#}"
    );
    if v.motion {
        assert!(summary["trajectory"]["points"].as_u64().unwrap_or(0) > 2);
        for f in ["trajectory.json", "results.mcap", "images/objects.png"] {
            assert!(out.join(f).is_file(), "{task}: missing {f}");
        }
    }
    for f in ["images/annotated.png", "report.txt", "program.copa"] {
        assert!(out.join(f).is_file(), "{task}: missing {f}");
    }
    let n = script(task, v).len();
    assert_eq!(
        summary["exchanges"].as_array().map(Vec::len),
        Some(n),
        "{task}: one exchange per scripted answer"
    );
    assert_no_partial(&out);
    let program = std::fs::read_to_string(out.join("program.copa")).expect("program");
    let name = if v.dir.is_empty() {
        format!("cassette_{task}")
    } else {
        format!("cassette_{task}_{}", v.dir.replace('-', "_"))
    };
    insta::assert_snapshot!(name, program);
}

macro_rules! replay_tests {
    ($variant:expr; $($task:ident),*) => { $( #[test] fn $task() { super::replay(stringify!($task), $variant); } )* };
}

/// The main loop, to a planned trajectory.
mod replay {
    replay_tests!(super::MAIN; hammer_nail, find_scissors, press_button, open_drawer, pour_water, eraser_drawer,
                  flower_vase, glasses_shelf, spoon_cup, sweep_nuts);
}

/// `--no-coarse-to-fine`, poses solved (`--no-motion`).
mod no_coarse_to_fine {
    replay_tests!(super::NO_COARSE_TO_FINE; hammer_nail, find_scissors, press_button, open_drawer, pour_water,
                  eraser_drawer, flower_vase, glasses_shelf, spoon_cup, sweep_nuts);
}

/// The ten tasks, from the synthetic generator (examples/TASKS.md).
const TASKS: &[&str] = copac::synth::TASKS;

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
}

#[test]
#[ignore = "rebuilds cassettes/ from cassettes/*/script.md; run after changing a prompt"]
fn bless() {
    // `COPAC_BLESS_TASKS=pour_water,spoon_cup` limits the rebuild;
    // `COPAC_BLESS_VARIANT=no-coarse-to-fine` picks an ablation's cassettes.
    let only = std::env::var("COPAC_BLESS_TASKS").unwrap_or_default();
    let variant = match std::env::var("COPAC_BLESS_VARIANT")
        .unwrap_or_default()
        .as_str()
    {
        "no-coarse-to-fine" => NO_COARSE_TO_FINE,
        "no-constraint" => NO_CONSTRAINT,
        _ => MAIN,
    };
    for task in TASKS
        .iter()
        .copied()
        .filter(|t| only.is_empty() || only.split(',').any(|o| o == *t))
    {
        let answers = script(task, variant);
        let server = fake_openai::FakeServer::start(
            answers
                .iter()
                .map(|(_, a)| fake_openai::Step::Answer(a.clone()))
                .collect(),
        );
        let rec = recording(task);
        let out = fresh_dir(&format!("bless_out_{task}_{}", variant.dir));
        let tape = fresh_dir(&format!("bless_tape_{task}_{}", variant.dir));
        let instruction = instruction(task);
        let mut args = vec![
            "run",
            &instruction,
            "--scene",
            rec.to_str().unwrap(),
            "--model",
            "hand-written",
            "--base-url",
            &server.base_url,
            "--api-key-env",
            KEY_VAR,
            "-o",
            out.to_str().unwrap(),
            "--record",
            tape.to_str().unwrap(),
        ];
        // The requests never depend on the motion plan: poses are enough.
        args.extend_from_slice(variant.flags);
        args.push("--no-motion");
        let ran = run(&args, BLESS_LIMIT);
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
        assert_eq!(
            stages, want,
            "{task}: the script's stages do not match the requests"
        );
        assert_no_key(&[&out, &tape], &ran);
        let dest = cassette_dir(task, variant);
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
        std::fs::write(
            dest.join("cassette.json"),
            serde_json::to_string_pretty(&meta).unwrap() + "\n",
        )
        .unwrap();
    }
}

/// `--no-constraint`, poses solved (`--no-motion`).
mod no_constraint {
    replay_tests!(super::NO_CONSTRAINT; hammer_nail, find_scissors, press_button, open_drawer, pour_water,
                  eraser_drawer, flower_vase, glasses_shelf, spoon_cup, sweep_nuts);
}
