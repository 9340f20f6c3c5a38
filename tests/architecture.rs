//! The house's floor order, kept by a test: ARCHITECTURE.md lists copac's
//! top-level modules from the bottom floor up, and a module may import only
//! from its own floor or below. A second test finds import cycles between
//! the files of the crate, which a split into a shared file would remove.
//!
//! Both read `crate::` and `super::` paths in the sources (comment lines
//! skipped), so an arrow pointing up fails here instead of rotting silently.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The floors, bottom first, as ARCHITECTURE.md states them.
const FLOORS: &[&str] = &[
    "diag",
    "scene",
    "sensor",
    "perception",
    "synth",
    "robot",
    "syntax",
    "check",
    "ir",
    "solve",
    "grasp",
    "plan",
    "output",
    "sim",
    "pipeline",
    "vlm",
    "bench",
    "cli",
];

/// Every `.rs` file under `src/` but the crate roots, by module path
/// (`sensor::mcap::ros2`; a `mod.rs` is its folder's module).
fn modules() -> BTreeMap<String, PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).expect("read src") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    walk(&src, &mut files);
    let mut out = BTreeMap::new();
    for path in files {
        let rel = path
            .strip_prefix(&src)
            .expect("under src")
            .with_extension("");
        let mut parts: Vec<String> = rel
            .components()
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .collect();
        if parts.last().is_some_and(|p| p == "mod") {
            parts.pop();
        }
        let name = parts.join("::");
        if name != "lib" && name != "main" {
            out.insert(name, path);
        }
    }
    out
}

/// The module paths a file names: each `crate::a::b…` or `super::…::a::b…`,
/// resolved against the file's own module, outside comment lines.
fn named_paths(module: &str, text: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    for line in text.lines() {
        if line.trim_start().starts_with("//") {
            continue;
        }
        let mut rest = line;
        while let Some(at) = rest.find(|c: char| c == 'c' || c == 's') {
            let tail = &rest[at..];
            let boundary = rest[..at]
                .chars()
                .next_back()
                .is_none_or(|c| !(c.is_alphanumeric() || c == '_'));
            let (base, after) = if boundary && tail.starts_with("crate::") {
                (Vec::new(), &tail["crate::".len()..])
            } else if boundary && tail.starts_with("super::") {
                let mut base: Vec<String> = module.split("::").map(str::to_string).collect();
                let mut after = tail;
                while let Some(next) = after.strip_prefix("super::") {
                    base.pop();
                    after = next;
                }
                (base, after)
            } else {
                rest = &rest[at + 1..];
                continue;
            };
            let mut path = base;
            path.extend(
                after
                    .split("::")
                    .map(|s| {
                        s.chars()
                            .take_while(|c| c.is_alphanumeric() || *c == '_')
                            .collect::<String>()
                    })
                    .take_while(|s| !s.is_empty()),
            );
            out.push(path);
            rest = &rest[at + 1..];
        }
    }
    out
}

#[test]
fn no_module_imports_a_floor_above_it() {
    let floor = |m: &str| FLOORS.iter().position(|f| *f == m);
    let mut arrows_up = Vec::new();
    for (module, path) in modules() {
        let top = module.split("::").next().unwrap_or_default().to_string();
        let own = floor(&top).unwrap_or_else(|| {
            panic!("module `{top}` is not on a floor: add it to FLOORS and ARCHITECTURE.md")
        });
        let text = std::fs::read_to_string(&path).expect("source");
        for named in named_paths(&module, &text) {
            if let Some(target) = named.first().and_then(|t| floor(t)) {
                if target > own {
                    arrows_up.push(format!("{module} imports {}", named.join("::")));
                }
            }
        }
    }
    assert!(
        arrows_up.is_empty(),
        "imports that point up a floor:\n{}",
        arrows_up.join("\n")
    );
}

#[test]
fn the_floor_order_is_the_documented_one() {
    let doc =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("ARCHITECTURE.md"))
            .expect("ARCHITECTURE.md");
    let stated = format!("`{}`", FLOORS.join("` < `"));
    assert!(
        doc.contains(&stated),
        "ARCHITECTURE.md must state the floor order as {stated}"
    );
}

/// Import edges between files; a file naming its own folder's module (its
/// `mod.rs`, which only re-exports) or one of its own children is no edge.
fn file_edges() -> BTreeMap<String, BTreeSet<String>> {
    let modules = modules();
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (module, path) in &modules {
        let text = std::fs::read_to_string(path).expect("source");
        let targets = edges.entry(module.clone()).or_default();
        for named in named_paths(module, &text) {
            let target = (1..=named.len())
                .rev()
                .map(|k| named[..k].join("::"))
                .find(|cand| modules.contains_key(cand));
            if let Some(t) = target {
                let nested =
                    module.starts_with(&format!("{t}::")) || t.starts_with(&format!("{module}::"));
                if t != *module && !nested {
                    targets.insert(t);
                }
            }
        }
    }
    edges
}

#[test]
fn no_two_files_import_each_other() {
    let edges = file_edges();
    let reaches = |from: &str, to: &str| {
        let mut seen = BTreeSet::new();
        let mut stack = vec![from.to_string()];
        while let Some(m) = stack.pop() {
            if m == to {
                return true;
            }
            if seen.insert(m.clone()) {
                stack.extend(edges.get(&m).into_iter().flatten().cloned());
            }
        }
        false
    };
    let mut cycles = Vec::new();
    for (from, targets) in &edges {
        for to in targets {
            if reaches(to, from) {
                cycles.push(format!("{from} → {to} → … → {from}"));
            }
        }
    }
    assert!(
        cycles.is_empty(),
        "import cycles (move the shared types into a file of their own):\n{}",
        cycles.join("\n")
    );
}

#[test]
fn the_scanner_sees_imports() {
    let named = named_paths(
        "sensor::mcap::ros2",
        "use super::cdr::CdrWriter;\n// use crate::plan::x;\nlet v = crate::plan::trajectory::CONTROL_PERIOD;",
    );
    assert_eq!(
        named,
        [
            vec!["sensor", "mcap", "cdr", "CdrWriter"],
            vec!["plan", "trajectory", "CONTROL_PERIOD"]
        ]
    );
    assert!(!file_edges().is_empty());
}
