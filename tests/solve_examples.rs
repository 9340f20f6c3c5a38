//! The shipped examples end to end: `examples/<stem>.copa` is checked against
//! `examples/<stem>.yaml`, solved, and its result checked for what the task
//! means (independently of the solver's loss); the rounded JSON result is
//! snapshotted.

mod common;

use copac::solve::{output, solve_program, SolveOptions};
use serde_json::Value;

fn load(
    stem: &str,
) -> (
    copac::check::hir::Program,
    copac::scene::model::Scene,
    String,
) {
    common::example(stem)
}

/// Rounds every float to 4 decimals (and -0 to 0) and drops wall times.
fn rounded(v: Value) -> Value {
    match v {
        Value::Number(n) => match n.as_f64() {
            Some(f) if n.is_f64() => {
                let r = (f * 1e4).round() / 1e4;
                serde_json::json!(if r == 0.0 { 0.0 } else { r })
            }
            _ => Value::Number(n),
        },
        Value::Array(a) => Value::Array(a.into_iter().map(rounded).collect()),
        Value::Object(o) => Value::Object(
            o.into_iter()
                .filter(|(k, _)| k != "time_us")
                .map(|(k, v)| (k, rounded(v)))
                .collect(),
        ),
        other => other,
    }
}

#[test]
fn all_ten_examples_solve_and_mean_what_they_say() {
    let mut failures = Vec::new();
    for stem in common::tasks::STEMS {
        let (program, scene, source) = load(stem);
        let Some(out) = common::meaning::solve_and_check(stem, &program, &scene, &mut failures)
        else {
            continue;
        };
        let diags = copac::diag::to_json(stem, &source, &out.diagnostics);
        let json = rounded(output::to_json(&out, diags));
        insta::assert_json_snapshot!(format!("result_{stem}"), json);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_same_input_gives_the_same_answer() {
    let (program, scene, _) = load("hammer_nail");
    let a = solve_program(&program, &scene, &SolveOptions::default()).expect("solves");
    let b = solve_program(&program, &scene, &SolveOptions::default()).expect("solves");
    assert_eq!(a.targets, b.targets);
}

/// For load-independent profiling: `COPAC_REPEAT=10000 perf stat -e
/// instructions:u cargo test --release --test solve_examples -- --ignored`.
#[test]
#[ignore]
fn repeat_for_profiling() {
    let n: usize = std::env::var("COPAC_REPEAT")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1000);
    let only = std::env::var("COPAC_STEM").ok();
    let loaded: Vec<_> = common::tasks::STEMS
        .iter()
        .filter(|s| only.as_deref().is_none_or(|o| o == **s))
        .map(|s| load(s))
        .collect();
    for _ in 0..n {
        for (program, scene, _) in &loaded {
            std::hint::black_box(solve_program(program, scene, &SolveOptions::default()).is_ok());
        }
    }
}

#[test]
fn every_start_mode_also_solves_all_ten() {
    let options = SolveOptions {
        exhaustive_starts: true,
        ..SolveOptions::default()
    };
    for stem in common::tasks::STEMS {
        let (program, scene, _) = load(stem);
        let out = solve_program(&program, &scene, &options).expect("solves");
        assert!(out.all_solved(), "{stem}");
        common::meaning::check(stem, &scene, &out).unwrap_or_else(|e| panic!("{stem}: {e}"));
    }
}
