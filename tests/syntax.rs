//! Syntax phase: the formatter's canonical form (snapshots), its round trip
//! and idempotence over every program we ship, and parse diagnostics.

use copac::syntax::{ast, fmt, parse};
use std::path::Path;

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn files(dir: &str, ext: &str) -> Vec<std::path::PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
    let mut out: Vec<_> = std::fs::read_dir(&root)
        .unwrap_or_else(|e| panic!("{}: {e}", root.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == ext))
        .collect();
    out.sort();
    out
}

/// Formats `source`, asserting it parses cleanly.
fn format(source: &str, name: &str) -> (String, ast::File) {
    let (file, diags) = parse(source);
    assert!(
        diags.is_empty(),
        "{name}: unexpected diagnostics {diags:#?}"
    );
    let file = file.expect("a tree");
    (fmt::format_file(&file), file)
}

/// fmt is idempotent and the formatted text parses to the same tree.
fn assert_round_trip(source: &str, name: &str) {
    let (once, mut tree) = format(source, name);
    let (twice, mut again) = format(&once, name);
    assert_eq!(once, twice, "{name}: fmt is not idempotent");
    ast::clear_spans(&mut tree);
    ast::clear_spans(&mut again);
    assert_eq!(
        tree, again,
        "{name}: formatted text parses to a different tree"
    );
}

#[test]
fn canonical_form_snapshots() {
    insta::glob!("syntax/*.copa", |path| {
        let source = read(path);
        let (formatted, _) = format(&source, &path.display().to_string());
        insta::assert_snapshot!(formatted);
    });
}

#[test]
fn fmt_round_trips_every_shipped_program() {
    let mut n = 0;
    for dir in ["examples", "tests/syntax", "tests/check/ok", "stdlib"] {
        for path in files(dir, "copa") {
            assert_round_trip(&read(&path), &path.display().to_string());
            n += 1;
        }
    }
    assert!(n >= 20, "only {n} programs found");
}

#[test]
fn examples_are_already_canonical() {
    for path in files("examples", "copa") {
        let source = read(&path);
        let (formatted, _) = format(&source, &path.display().to_string());
        assert_eq!(
            formatted,
            source,
            "{}: run `copac fmt --write`",
            path.display()
        );
    }
}

#[test]
fn every_bad_line_is_reported_in_one_pass() {
    let source = "copa 1\ntask \"t\"\ngasp a.b\npose p {\n  requre x == y\n  require f(a,\n  require 1 cm <= 2 cm\n}\nthen jump\n";
    let (file, diags) = parse(source);
    let lines: Vec<usize> = diags
        .iter()
        .map(|d| copac::diag::line_col(source, d.labels[0].span.start).0)
        .collect();
    assert_eq!(lines, [3, 5, 6, 9], "{diags:#?}");
    // The good statements survive.
    let file = file.expect("a tree");
    let pose = file.items.iter().find_map(|i| match &i.kind {
        ast::ItemKind::Pose(p) => Some(p),
        _ => None,
    });
    assert_eq!(pose.map(|p| p.body.len()), Some(1));
}

#[test]
fn empty_text_has_no_tree() {
    assert_eq!(parse("  \n\n").0, None);
    assert!(parse("// only a comment\n").0.is_some());
}
