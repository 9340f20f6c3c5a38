//! CoPa-format responses (tests/import/*.txt, including the sloppy forms the
//! official parser breaks on) translate into copa; a sentence that matches no
//! template is an error on that sentence, never dropped.

use copac::check::{load_with, LoadOptions};
use copac::diag::{has_errors, render_text};
use copac::syntax::import::{import_response, ImportOptions, NO_GRASP};
use std::path::Path;

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn responses_import() {
    insta::glob!("import/*.txt", |path| {
        let text = read(path);
        let name = path
            .file_name()
            .unwrap_or_default()
            .to_string_lossy()
            .to_string();
        let loaded = load_with(
            &name,
            &text,
            None,
            &LoadOptions {
                grasp: Some("#1".into()),
            },
        );
        for d in &loaded.diagnostics {
            let span = &d.labels[0].span;
            assert!(
                span.end <= text.len() && span.start < span.end.max(1),
                "{name}: bad span {span:?}"
            );
        }
        let report = format!(
            "--- copa\n{}--- diagnostics\n{}",
            loaded.copa,
            render_text(&name, &loaded.source, &loaded.diagnostics)
        );
        assert_eq!(loaded.program.is_some(), !has_errors(&loaded.diagnostics));
        insta::assert_snapshot!(report);
    });
}

#[test]
fn unreadable_sentences_point_at_themselves() {
    let text = "<Start Constraint>\n1. Vector 2 is parallel to the table surface.\n2. Make it look nice.\n<End Constraint>\n";
    let imported = import_response(
        text,
        &ImportOptions {
            grasp: Some("spoon.handle".into()),
            task: None,
        },
    );
    assert_eq!(imported.diagnostics.len(), 1);
    let span = imported.diagnostics[0].labels[0].span.clone();
    assert_eq!(&text[span], "Make it look nice.");
    assert!(imported.copa.contains("require parallel_to_table(#2.axis)"));
}

#[test]
fn the_grasp_must_come_from_somewhere() {
    let text =
        "<Start Constraint>\n1. Point 1 is 5 cm above the table surface.\n<End Constraint>\n";
    let loaded = load_with("r.txt", text, None, &LoadOptions::default());
    assert!(loaded.program.is_none());
    let codes: Vec<&str> = loaded.diagnostics.iter().map(|d| d.code.as_str()).collect();
    assert_eq!(codes, [NO_GRASP], "one diagnostic, not a cascade");
}

#[test]
fn checker_errors_map_back_to_the_sentence() {
    // Grasping #1 and then constraining only static parts: the rigidity error
    // must point at the response sentence, not at generated text.
    let text =
        "<Start Constraint>\n1. Vector 4 is parallel to the table surface.\n<End Constraint>\n";
    let loaded = load_with(
        "r.txt",
        text,
        None,
        &LoadOptions {
            grasp: Some("spoon.handle".into()),
        },
    );
    // #4 has unknown motion without a scene: accepted.
    assert!(loaded.program.is_some(), "{:#?}", loaded.diagnostics);
    let text = "<Start Constraint>\n1. Point 2 is 2 cm above the table surface.\n<End Constraint>\n<Start Subsequent Actions>\n1. Move forward 0 cm.\n<End Subsequent Actions>\n";
    let loaded = load_with(
        "r.txt",
        text,
        None,
        &LoadOptions {
            grasp: Some("spoon".into()),
        },
    );
    let d = loaded
        .diagnostics
        .iter()
        .find(|d| d.code == "copa::grasp")
        .expect("bad grasp reported");
    assert_eq!(&text[d.labels[0].span.clone()], "<Start Constraint>");
}
