//! All ten tasks solve from hand-built programs, and each result means what
//! the task says (checked by `common::meaning`, independently of the loss).

mod common;

use copac::solve::{solve_program, PoseStatus, SolveOptions};

#[test]
fn ten_hand_built_tasks_solve_and_mean_what_they_say() {
    let mut failures = Vec::new();
    for stem in common::tasks::STEMS {
        let scene = common::scene(stem);
        let program = common::tasks::program(stem);
        let out = match solve_program(&program, &scene, &SolveOptions::default()) {
            Ok(out) => out,
            Err(e) => {
                failures.push(format!("{stem}: {e:?}"));
                continue;
            }
        };
        for p in &out.poses {
            if p.status != PoseStatus::Solved {
                failures.push(format!(
                    "{stem}: pose {} is {:?}: {:?}",
                    p.name, p.status, p.constraints
                ));
            }
        }
        if let Err(e) = common::meaning::check(stem, &scene, &out) {
            failures.push(format!("{stem}: {e}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
