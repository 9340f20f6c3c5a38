//! Data-driven solver cases: every `tests/solve/<case>/` holds a program
//! (`program.copa`, or a CoPa-format `program.txt`) and a `scene.yaml`. The
//! summary (status per pose, residuals rounded to 0.01 mm/°, conflicts, or
//! the rendered diagnostics when the program is rejected) is snapshotted,
//! and the report invariants are asserted for every case.

use copac::solve::{solve_program, PoseStatus, SolveOptions};
use std::fmt::Write;
use std::path::Path;

fn summary(dir: &Path) -> String {
    let scene_path = dir.join("scene.yaml");
    let scene_text = std::fs::read_to_string(&scene_path).expect("scene");
    let scene =
        copac::scene::file::load_scene_yaml("scene.yaml", &scene_text).expect("valid scene");
    let (name, text) = ["program.copa", "program.txt"]
        .iter()
        .find_map(|n| {
            std::fs::read_to_string(dir.join(n))
                .ok()
                .map(|t| (n.to_string(), t))
        })
        .expect("a program file");
    let loaded = copac::check::load(&name, &text, Some(&scene));
    let Some(program) = loaded
        .program
        .filter(|_| !copac::diag::has_errors(&loaded.diagnostics))
    else {
        return format!(
            "rejected:\n{}",
            copac::diag::render_text(&name, &loaded.source, &loaded.diagnostics)
        );
    };
    let out = match solve_program(&program, &scene, &SolveOptions::default()) {
        Ok(out) => out,
        Err(copac::solve::SolveError::Program(d)) => {
            return format!(
                "not solvable:\n{}",
                copac::diag::render_text(&name, &loaded.source, &d)
            );
        }
    };
    let mut s = String::new();
    for p in &out.poses {
        let hard_unmet = p.constraints.iter().any(|c| c.hard && !c.met);
        assert!(
            !(hard_unmet && p.status == PoseStatus::Solved),
            "solved with a hard constraint unmet"
        );
        // Only hard constraints decide: a preference gives way.
        if p.status == PoseStatus::Unmet {
            assert!(hard_unmet, "unmet with every hard constraint met");
        }
        if p.conflict.is_empty() && p.rejections.is_empty() {
            assert_eq!(p.status == PoseStatus::Solved, !hard_unmet);
        }
        let _ = writeln!(s, "pose {}: {:?}", p.name, p.status);
        for c in &p.constraints {
            let _ = writeln!(
                s,
                "  {} {} {:.2} {:?} {}",
                match (c.met, c.hard) {
                    (true, _) => "met  ",
                    (false, true) => "UNMET",
                    (false, false) => "off  ",
                },
                if c.hard { "hard" } else { "soft" },
                c.residual + 0.0,
                c.unit,
                c.label
            );
        }
        for i in &p.conflict {
            let _ = writeln!(s, "  conflict: {}", program.constraints[*i].label);
        }
    }
    for w in &out.targets.waypoints {
        let _ = writeln!(s, "waypoint {:?} {:?} {:?}", w.origin, w.motion, w.gripper);
    }
    if !out.diagnostics.is_empty() {
        s.push_str(&copac::diag::render_text(
            &name,
            &loaded.source,
            &out.diagnostics,
        ));
    }
    s
}

#[test]
fn solve_cases() {
    insta::glob!("solve/*/scene.yaml", |path| {
        let dir = path.parent().expect("case folder");
        insta::assert_snapshot!(summary(dir));
    });
}
