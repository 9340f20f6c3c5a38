//! All ten tasks solve from hand-built programs, and each result means what
//! the task says (checked by `common::meaning`, independently of the loss).

mod common;

#[test]
fn ten_hand_built_tasks_solve_and_mean_what_they_say() {
    let mut failures = Vec::new();
    for stem in common::tasks::STEMS {
        let scene = common::scene(stem);
        let program = common::tasks::program(stem);
        common::meaning::solve_and_check(stem, &program, &scene, &mut failures);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
