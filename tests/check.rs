//! Checker: the shipped examples check clean; every malformed program in
//! tests/check/errors gives line:col diagnostics (snapshots of the rendered
//! text a model would get back); well-formed programs in tests/check/ok give
//! the HIR in the snapshots.

use copac::check::{check, load};
use copac::diag::{has_errors, render_text, Severity};
use std::path::Path;

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default()
}

#[test]
fn examples_check_clean() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    let mut stems = Vec::new();
    for entry in std::fs::read_dir(&dir).expect("examples/") {
        let path = entry.expect("entry").path();
        if path.extension().is_none_or(|e| e != "copa") {
            continue;
        }
        let source = read(&path);
        let checked = check(&source, None);
        assert!(
            checked.diagnostics.is_empty(),
            "{}:\n{}",
            path.display(),
            render_text(&name(&path), &source, &checked.diagnostics)
        );
        let program = checked.program.expect("a program");
        assert!(!program.constraints.is_empty());
        assert!(!program.task.is_empty());
        stems.push(name(&path));
    }
    stems.sort();
    assert_eq!(
        stems,
        [
            "eraser_drawer.copa",
            "find_scissors.copa",
            "flower_vase.copa",
            "glasses_shelf.copa",
            "hammer_nail.copa",
            "open_drawer.copa",
            "pour_water.copa",
            "press_button.copa",
            "spoon_cup.copa",
            "sweep_nuts.copa"
        ]
    );
}

#[test]
fn malformed_programs_give_diagnostics() {
    let mut count = 0;
    insta::glob!("check/errors/*.copa", |path| {
        count += 1;
        let source = read(path);
        let loaded = load(&name(path), &source, None);
        assert!(
            !loaded.diagnostics.is_empty(),
            "{}: no diagnostic",
            path.display()
        );
        // Fenced or chatty answers with a valid program only warn; the rest are errors.
        let only_warns = loaded
            .diagnostics
            .iter()
            .all(|d| d.severity == Severity::Warning);
        assert_eq!(
            loaded.program.is_some(),
            only_warns,
            "{}: a program must exist exactly when there are no errors",
            path.display()
        );
        for d in &loaded.diagnostics {
            assert!(
                !d.labels.is_empty(),
                "{}: a diagnostic without a span",
                path.display()
            );
            assert!(d.labels[0].span.end <= loaded.source.len());
        }
        let json = copac::diag::to_json(&name(path), &loaded.source, &loaded.diagnostics);
        assert!(json
            .as_array()
            .is_some_and(|a| a.iter().all(|d| d["line"].as_u64() > Some(0))));
        insta::assert_snapshot!(render_text(
            &name(path),
            &loaded.source,
            &loaded.diagnostics
        ));
    });
    assert!(count >= 40, "only {count} malformed programs");
}

#[test]
fn well_formed_programs_lower_to_hir() {
    insta::glob!("check/ok/*.copa", |path| {
        let source = read(path);
        let checked = check(&source, None);
        assert!(
            !has_errors(&checked.diagnostics),
            "{}",
            render_text(&name(path), &source, &checked.diagnostics)
        );
        let program = checked.program.expect("a program");
        // Operands come before their users.
        for (i, e) in program.exprs.iter().enumerate() {
            let ops: Vec<usize> = match e {
                copac::check::hir::Expr::Initial(a)
                | copac::check::hir::Expr::Unary { arg: a, .. } => vec![a.index()],
                copac::check::hir::Expr::Binary { lhs, rhs, .. } => vec![lhs.index(), rhs.index()],
                _ => vec![],
            };
            assert!(ops.iter().all(|&o| o < i));
        }
        assert_eq!(program.exprs.len(), program.types.len());
        assert_eq!(program.exprs.len(), program.expr_spans.len());
        insta::assert_json_snapshot!(program);
    });
}
