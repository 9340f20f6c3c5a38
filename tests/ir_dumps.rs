//! Stable text dumps of the loss graph, snapshotted: every shipped example
//! (`copac ir` output) and every `tests/ir/<case>/` program, each pose
//! lowered at the post-grasp state.

use copac::ir::{dump, lower, StartState};
use copac::solve::{dump_ir, SolveOptions};
use std::path::Path;

fn load(program: &Path, scene: &Path) -> (copac::check::hir::Program, copac::scene::model::Scene) {
    let scene_text = std::fs::read_to_string(scene).expect("scene");
    let scene =
        copac::scene::file::load_scene_yaml("scene.yaml", &scene_text).expect("valid scene");
    let text = std::fs::read_to_string(program).expect("program");
    let loaded = copac::check::load("program.copa", &text, Some(&scene));
    let program = loaded.program.expect("the program checks");
    (program, scene)
}

#[test]
fn example_dumps() {
    insta::glob!("../examples", "*.copa", |path| {
        let (program, scene) = load(path, &path.with_extension("yaml"));
        insta::assert_snapshot!(
            dump_ir(&program, &scene, &SolveOptions::default()).expect("solves")
        );
    });
}

#[test]
fn case_dumps() {
    insta::glob!("ir/*/program.copa", |path| {
        let (program, scene) = load(path, &path.with_file_name("scene.yaml"));
        let start = StartState::after_grasp(&scene).expect("held");
        let mut text = String::new();
        for (si, step) in program.steps.iter().enumerate() {
            for pi in 0..step.poses.len() {
                text.push_str(&dump(
                    &lower(&program, &scene, si, pi, &start).expect("lowers"),
                ));
            }
        }
        insta::assert_snapshot!(text);
    });
}
