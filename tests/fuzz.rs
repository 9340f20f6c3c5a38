//! Property tests: parse, check, load and import never panic on arbitrary
//! text or on random edits of the examples, and whenever an edited program
//! parses cleanly, `fmt` is idempotent and round-trips to the same tree.

use copac::check::{check, load};
use copac::syntax::{ast, fmt, parse};
use proptest::prelude::*;

const EXAMPLES: &[&str] = &[
    include_str!("../examples/hammer_nail.copa"),
    include_str!("../examples/find_scissors.copa"),
    include_str!("../examples/press_button.copa"),
    include_str!("../examples/open_drawer.copa"),
    include_str!("../examples/pour_water.copa"),
    include_str!("../examples/eraser_drawer.copa"),
    include_str!("../examples/flower_vase.copa"),
    include_str!("../examples/glasses_shelf.copa"),
    include_str!("../examples/spoon_cup.copa"),
    include_str!("../examples/sweep_nuts.copa"),
    include_str!("check/ok/user_definitions.copa"),
    include_str!("check/ok/marks_and_operators.copa"),
    include_str!("import/sloppy_numbering_units.txt"),
];

/// Characters an edit inserts: copa's punctuation, letters, digits, and some
/// multi-byte characters so spans must respect char boundaries.
const ALPHABET: &[char] = &[
    '{', '}', '(', ')', '[', ']', '#', '.', ',', ':', ';', '"', '\\', '=', '<', '>', '-', '+', '*',
    '/', ' ', '\n', 'a', 'e', 'z', '_', '0', '5', '9', 'm', 'c', 'ä', '≤', '°', '−', '☕', '`',
    '\t',
];

#[derive(Clone, Debug)]
enum Edit {
    Insert(usize, char),
    Delete(usize),
    Truncate(usize),
    DuplicateLine(usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), prop::sample::select(ALPHABET)).prop_map(|(i, c)| Edit::Insert(i, c)),
        any::<usize>().prop_map(Edit::Delete),
        any::<usize>().prop_map(Edit::Truncate),
        any::<usize>().prop_map(Edit::DuplicateLine),
    ]
}

/// The char boundary at or before `i % (len + 1)`.
fn boundary(s: &str, i: usize) -> usize {
    let mut i = i % (s.len() + 1);
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn apply(mut s: String, edits: &[Edit]) -> String {
    for e in edits {
        match *e {
            Edit::Insert(i, c) => {
                let at = boundary(&s, i);
                s.insert(at, c);
            }
            Edit::Delete(i) => {
                let at = boundary(&s, i);
                if at < s.len() {
                    s.remove(at);
                }
            }
            Edit::Truncate(i) => {
                let at = boundary(&s, i);
                s.truncate(at);
            }
            Edit::DuplicateLine(i) => {
                let lines: Vec<&str> = s.lines().collect();
                if !lines.is_empty() {
                    let k = i % lines.len();
                    let mut v: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
                    v.insert(k, lines[k].to_string());
                    s = v.join("\n");
                }
            }
        }
    }
    s
}

fn never_panics(s: &str) {
    let (_, diags) = parse(s);
    for d in &diags {
        let span = &d.labels[0].span;
        assert!(
            span.start <= span.end && span.end <= s.len(),
            "span {span:?} outside the text"
        );
    }
    let checked = check(s, None);
    assert_eq!(
        checked.program.is_some(),
        !copac::diag::has_errors(&checked.diagnostics)
    );
    let loaded = load("fuzz", s, None);
    for d in &loaded.diagnostics {
        let span = &d.labels[0].span;
        assert!(
            span.end <= loaded.source.len(),
            "load span {span:?} outside the text"
        );
    }
    let _ = copac::diag::render_text("fuzz", s, &checked.diagnostics);
}

fn round_trips(s: &str) {
    let (file, diags) = parse(s);
    if !diags.is_empty() {
        return;
    }
    let Some(mut tree) = file else { return };
    let once = fmt::format_file(&tree);
    let (again, diags2) = parse(&once);
    assert!(
        diags2.is_empty(),
        "formatted text has errors: {diags2:#?}\n{once}"
    );
    let mut again = again.unwrap_or_default();
    assert_eq!(fmt::format_file(&again), once, "fmt not idempotent");
    ast::clear_spans(&mut tree);
    ast::clear_spans(&mut again);
    assert!(
        tree == again,
        "round trip changed the tree:\n{s}\n---\n{once}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 384, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_never_panics(s in "\\PC{0,300}") {
        never_panics(&s);
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let s = String::from_utf8_lossy(&bytes).to_string();
        never_panics(&s);
    }

    #[test]
    fn edited_examples_never_panic_and_round_trip(
        which in 0..EXAMPLES.len(),
        edits in prop::collection::vec(edit(), 1..6),
    ) {
        let s = apply(EXAMPLES[which].to_string(), &edits);
        never_panics(&s);
        round_trips(&s);
    }
}

/// Statements at the size limits parse, check and format without exhausting
/// a test thread's stack; beyond them they are one clear error.
#[test]
fn size_limits_keep_recursion_shallow() {
    let wrap =
        |body: &str| format!("copa 1\ntask \"t\"\ngrasp a.b\npose p {{\n  require {body}\n}}\n");
    let nested = format!("{}a.b.head{} == a.b.tail", "(".repeat(32), ")".repeat(32));
    let negations = format!("{}1 cm == a.b.head - a.b.tail", "-".repeat(254));
    let sum = format!(
        "norm({}) <= 1 cm",
        vec!["a.b.head - a.b.tail"; 128].join(" + ")
    );
    let calls = format!(
        "{}a.b.dir{} == a.b.dir",
        "normalize(".repeat(31),
        ")".repeat(31)
    );
    for body in [nested, negations, sum, calls] {
        let source = wrap(&body);
        never_panics(&source);
        round_trips(&source);
    }
    let too_deep = wrap(&format!("{}1{} == 1", "(".repeat(33), ")".repeat(33)));
    let checked = check(&too_deep, None);
    assert!(checked
        .diagnostics
        .iter()
        .any(|d| d.code == "copa::too-complex"));
}
