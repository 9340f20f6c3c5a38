//! The language commands as a user runs them: exit codes, output streams,
//! and that nothing is written when a command fails.

#[path = "support/run_copac.rs"]
mod run_copac;
use run_copac::copac;

#[test]
fn check_accepts_every_example() {
    let examples: Vec<String> = std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/examples"))
        .expect("examples")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "copa"))
        .map(|p| p.display().to_string())
        .collect();
    let mut args = vec!["check"];
    args.extend(examples.iter().map(String::as_str));
    let (code, stdout, stderr) = copac(&args);
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(
        stdout.lines().filter(|l| l.starts_with("ok: ")).count(),
        10,
        "{stdout}"
    );
}

#[test]
fn check_reports_errors_with_line_and_column() {
    let (code, _, stderr) = copac(&["check", "tests/check/errors/many_errors_one_pass.copa"]);
    assert_eq!(code, 1);
    assert!(
        stderr.contains("many_errors_one_pass.copa:5:11"),
        "{stderr}"
    );
    assert!(stderr.contains("did you mean `collinear"), "{stderr}");
    let (code, stdout, _) = copac(&[
        "check",
        "--json",
        "tests/check/errors/many_errors_one_pass.copa",
    ]);
    assert_eq!(code, 1);
    let json: serde_json::Value = serde_json::from_str(&stdout).expect("JSON on stdout");
    let first = &json[0];
    assert_eq!(
        (first["line"].as_u64(), first["column"].as_u64()),
        (Some(5), Some(11))
    );
    assert_eq!(first["code"], "copa::type");
}

#[test]
fn unreadable_files_exit_4() {
    let (code, _, stderr) = copac(&["check", "no/such/file.copa"]);
    assert_eq!(code, 4);
    assert!(stderr.contains("cannot read"), "{stderr}");
}

#[test]
fn fmt_check_write() {
    let (code, _, _) = copac(&["fmt", "--check", "examples/spoon_cup.copa"]);
    assert_eq!(code, 0);
    let dir = tempfile::tempdir().expect("tempdir");
    let messy = dir.path().join("messy.copa");
    std::fs::copy(
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/syntax/messy_spacing.copa"
        ),
        &messy,
    )
    .expect("copy");
    let path = messy.display().to_string();
    let (code, _, stderr) = copac(&["fmt", "--check", &path]);
    assert_eq!(code, 1, "{stderr}");
    let (code, _, _) = copac(&["fmt", "--write", &path]);
    assert_eq!(code, 0);
    let (code, _, _) = copac(&["fmt", "--check", &path]);
    assert_eq!(code, 0);
    // A file with syntax errors is left alone.
    let broken = dir.path().join("broken.copa");
    std::fs::write(&broken, "copa 1\npose {\n  require f(\n").expect("write");
    let (code, stdout, stderr) = copac(&["fmt", "--write", &broken.display().to_string()]);
    assert_eq!(code, 1);
    assert!(
        stdout.is_empty() && stderr.contains("not formatted"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read_to_string(&broken).expect("read"),
        "copa 1\npose {\n  require f(\n"
    );
}

#[test]
fn import_prints_a_program_or_fails_cleanly() {
    let (code, stdout, stderr) = copac(&[
        "import",
        "--grasp",
        "spoon.handle",
        "tests/import/paper_example.txt",
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stdout.contains("require collinear_opposite(#1, #3)"),
        "{stdout}"
    );
    let (code, stdout, stderr) = copac(&["import", "tests/import/paper_example.txt"]);
    assert_eq!(code, 1);
    assert!(stdout.is_empty());
    assert!(stderr.contains("does not say what is grasped"), "{stderr}");
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("out.copa");
    let (code, _, _) = copac(&[
        "import",
        "tests/import/unreadable_sentence.txt",
        "--grasp",
        "#1",
        "-o",
        &out.display().to_string(),
    ]);
    assert_eq!(code, 1);
    assert!(!out.exists(), "no partial output on failure");
    let (code, _, _) = copac(&["import", "examples/spoon_cup.copa"]);
    assert_eq!(code, 1, "a copa program is not a CoPa response");
}

#[test]
fn check_reads_copa_responses_and_chatty_answers() {
    let (code, stdout, stderr) = copac(&[
        "check",
        "--grasp",
        "#1",
        "tests/import/sloppy_numbering_units.txt",
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.starts_with("ok: "));
    let (code, _, stderr) = copac(&["check", "tests/check/errors/chat_prose_unfenced.copa"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stderr.contains("text before the `copa` line is ignored"),
        "{stderr}"
    );
}

#[test]
fn doc_prints_the_reference() {
    let (code, stdout, _) = copac(&["doc", "stdlib"]);
    assert_eq!(code, 0);
    assert_eq!(stdout, copac::check::stdlib_reference());
    let (code, stdout, _) = copac(&["doc"]);
    assert_eq!(code, 0);
    assert!(stdout.starts_with("# The copa language"));
    let (code, _, stderr) = copac(&["doc", "nonsense"]);
    assert_eq!(code, 2, "{stderr}");
}
