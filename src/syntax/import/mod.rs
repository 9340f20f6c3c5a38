//! CoPa's own response format, translated into copa text.
//!
//! The paper's model answers in sentence templates inside
//! `<Start Constraint> … <End Constraint>` and
//! `<Start Subsequent Actions> … <End Subsequent Actions>` blocks (or "No
//! Subsequent Actions."). Each block becomes a `pose target_N { … }` and the
//! `then` actions after it. Unlike the official parser this one reads `8cm`
//! and `8 cm`, `1,` `1.` `1)` numbering, `degree(s)`, the same/opposite and
//! upward/downward variants, prose around the blocks, and a missing end
//! marker. A sentence it cannot read becomes an error on that sentence; it is
//! never dropped.
//!
//! Marks stay marks: "Vector 3" is `#3.axis`, "Point 3" is `#3.point` (the
//! paper's representative point and direction of a part, resolved by the
//! checker against the scene). What is grasped is not in the response, so
//! the caller supplies it ([`ImportOptions::grasp`]).

pub mod sentence;

use crate::diag::{Diagnostic, Span};
use sentence::{matches, tokens, Slot, Token};
use std::fmt::Write;

/// What the response does not say.
#[derive(Clone, Debug, Default)]
pub struct ImportOptions {
    /// copa text of the grasped part: `spoon.handle` or `#3`.
    pub grasp: Option<String>,
    /// The task instruction; else a `Task:` line of the response, else a placeholder.
    pub task: Option<String>,
}

/// The translated program and where each of its lines came from.
#[derive(Clone, Debug, PartialEq)]
pub struct Imported {
    pub copa: String,
    /// (span in `copa`, span in the response) for every generated line.
    pub origins: Vec<(Span, Span)>,
    pub diagnostics: Vec<Diagnostic>,
}

impl Imported {
    /// Maps a span of the generated copa text to the response text.
    pub fn origin_of(&self, span: &Span) -> Span {
        self.origins
            .iter()
            .find(|(c, _)| c.start <= span.start && span.start <= c.end)
            .map_or(0..0, |(_, r)| r.clone())
    }
}

/// The diagnostic code of "nothing says what is grasped".
pub const NO_GRASP: &str = "copa::import-no-grasp";

/// True if `text` looks like a CoPa-format response.
pub fn is_copa_response(text: &str) -> bool {
    let lower = text.to_ascii_lowercase();
    lower.contains("<start constraint") || lower.contains("<start subsequent action")
}

#[derive(Clone, Copy, PartialEq, Debug)]
enum BlockKind {
    Constraints,
    Actions,
}

struct Block {
    kind: BlockKind,
    /// Span of the start marker.
    marker: Span,
    body: Span,
}

/// Finds `<start …>` markers (case- and space-insensitive).
fn markers(text: &str) -> Vec<(usize, usize, String)> {
    let mut out = Vec::new();
    let mut i = 0;
    while let Some(rel) = text[i..].find('<') {
        let start = i + rel;
        let Some(close_rel) = text[start..].find('>') else {
            break;
        };
        let end = start + close_rel + 1;
        let inner: String = text[start + 1..end - 1]
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ")
            .to_ascii_lowercase();
        if inner.len() < 60 {
            out.push((start, end, inner));
        }
        i = end;
    }
    out
}

fn blocks(text: &str, diags: &mut Vec<Diagnostic>) -> Vec<Block> {
    let marks = markers(text);
    let mut out = Vec::new();
    for (k, (start, end, inner)) in marks.iter().enumerate() {
        let kind = if inner.starts_with("start constraint") {
            BlockKind::Constraints
        } else if inner.starts_with("start subsequent action") {
            BlockKind::Actions
        } else {
            continue;
        };
        let want = match kind {
            BlockKind::Constraints => "end constraint",
            BlockKind::Actions => "end subsequent action",
        };
        let next = marks.get(k + 1);
        let body_end = match next {
            Some((s, _, n)) if n.starts_with(want) => *s,
            Some((s, _, _)) => {
                diags.push(missing_end(*start..*end, want));
                *s
            }
            None => {
                diags.push(missing_end(*start..*end, want));
                text.len()
            }
        };
        out.push(Block {
            kind,
            marker: *start..*end,
            body: *end..body_end,
        });
    }
    out
}

fn missing_end(marker: Span, want: &str) -> Diagnostic {
    Diagnostic::warning(
        "copa::import",
        format!("this block has no `<{}>` marker", title(want)),
        marker,
        "block starts here",
    )
    .with_help("the block was read up to the next marker or the end of the text")
}

fn title(s: &str) -> String {
    s.split(' ')
        .map(|w| {
            let mut c = w.chars();
            c.next()
                .map(|f| f.to_ascii_uppercase().to_string() + c.as_str())
                .unwrap_or_default()
        })
        .collect::<Vec<_>>()
        .join(" ")
        + if s.ends_with("action") { "s" } else { "" }
}

/// The sentences of a block: one per line, numbering and bullets removed.
fn sentences(text: &str, body: &Span) -> Vec<Span> {
    let mut out = Vec::new();
    let mut pos = body.start;
    for line in text[body.clone()].split('\n') {
        let line_start = pos;
        pos += line.len() + 1;
        let lead = line.len() - line.trim_start().len();
        let mut s = line.trim();
        // Numbering: `1.` `1,` `1)` `(1)` `1:` and bullets.
        let after_number = s
            .trim_start_matches('(')
            .trim_start_matches(|c: char| c.is_ascii_digit());
        if after_number.len() < s.trim_start_matches('(').len() {
            if let Some(r) = after_number.strip_prefix(['.', ',', ')', ':']) {
                s = r;
            }
        }
        s = s.trim_start_matches(['-', '*', '•']).trim();
        if s.is_empty() {
            continue;
        }
        let start = line_start + lead + (line.trim().len() - s.len());
        out.push(start..start + s.len());
    }
    out
}

const CONSTRAINTS: &[(&str, &str)] = &[
    (
        "vector N and vector N are on same line with|in|and|but opposite direction",
        "collinear_opposite(#{0}, #{1})",
    ),
    (
        "vector N and vector N are on same line with|in|and|but same direction",
        "collinear(#{0}, #{1})",
    ),
    (
        "target position point N is L along vector N from point N current? position",
        "at_offset(#{0}.point, from: initial(#{3}.point), along: #{2}.axis, by: {1})",
    ),
    (
        "target position point N is L along vector N from current position point N",
        "at_offset(#{0}.point, from: initial(#{3}.point), along: #{2}.axis, by: {1})",
    ),
    (
        "vector N is parallel to table surface|plane|top?",
        "parallel_to_table(#{0}.axis)",
    ),
    (
        "vector N is perpendicular to table surface|plane|top?",
        "perpendicular_to_table(#{0}.axis)",
    ),
    (
        "point N is L above table surface|plane|top?",
        "above_table(#{0}.point, {1})",
    ),
    (
        "vector N is? pointing|points|point|faces|facing downward|down",
        "points_down(#{0}.axis)",
    ),
    (
        "vector N is? pointing|points|point|faces|facing upward|up",
        "points_up(#{0}.axis)",
    ),
];

const ACTIONS: &[(&str, &str)] = &[
    ("move vertically? down|downward L", "move down {0}"),
    ("move vertically? up|upward L", "move up {0}"),
    ("move left L", "move left {0}"),
    ("move right L", "move right {0}"),
    ("move forward L", "move forward {0}"),
    ("move backward|back L", "move backward {0}"),
    ("open gripper", "open gripper"),
    ("close gripper", "close gripper"),
    (
        "end effector rotates|rotate|turns A clockwise",
        "rotate -{0}",
    ),
    (
        "end effector rotates|rotate|turns A counterclockwise|anticlockwise?",
        "rotate {0}",
    ),
    (
        "rotate|turn end effector|gripper? A clockwise",
        "rotate -{0}",
    ),
    (
        "rotate|turn end effector|gripper? A counterclockwise|anticlockwise?",
        "rotate {0}",
    ),
];

fn fill(template: &str, slots: &[Slot]) -> String {
    let mut out = template.to_string();
    for (i, s) in slots.iter().enumerate() {
        let v = match s {
            Slot::Mark(n) => n.to_string(),
            Slot::Length(t) | Slot::Angle(t) => t.clone(),
        };
        out = out.replace(&format!("{{{i}}}"), &v);
    }
    out.replace("--", "")
}

/// Reads one sentence against a template table.
fn read(toks: &[Token], table: &[(&str, &str)]) -> Option<String> {
    table
        .iter()
        .find_map(|(pat, tpl)| matches(pat, toks).map(|slots| fill(tpl, &slots)))
}

fn unreadable(text: &str, span: Span, table: &[(&str, &str)], kind: BlockKind) -> Diagnostic {
    let normalized: String = tokens(&text[span.clone()], 0)
        .iter()
        .map(|t| t.text.as_str())
        .collect::<Vec<_>>()
        .join(" ");
    let nearest = table
        .iter()
        .map(|(p, _)| (strsim::normalized_levenshtein(&normalized, p), *p))
        .fold(None, |best: Option<(f64, &str)>, x| match best {
            Some(b) if b.0 >= x.0 => Some(b),
            _ => Some(x),
        });
    let forms = match kind {
        BlockKind::Constraints => {
            "CoPa constraint forms: `Vector A and Vector B are on the same line, with the \
             opposite direction.`, `The target position of Point A is x cm along Vector B from \
             Point C's current position.`, `Vector A is parallel to the table surface.`, \
             `Vector A is perpendicular to the table surface.`, `Point A is x cm above the \
             table surface.`"
        }
        BlockKind::Actions => {
            "CoPa action forms: `Move vertically down x cm.`, `Move forward x cm.`, `Open the \
             gripper.`, `End-effector rotates 180 degrees.`"
        }
    };
    let toks = tokens(&text[span.clone()], 0);
    let bare_number = toks.windows(2).any(|w| {
        w[0].text.parse::<f64>().is_ok()
            && !matches!(w[1].text.as_str(), "cm" | "mm" | "m" | "degree" | "rad")
    }) || toks.last().is_some_and(|t| t.text.parse::<f64>().is_ok());
    let unit_note = if bare_number && kind == BlockKind::Constraints {
        "A length needs its unit: `8 cm`, not `8`. "
    } else if bare_number {
        "A distance needs its unit: `7 cm`, not `7`. "
    } else {
        ""
    };
    let help = match nearest {
        Some((score, p)) if score > 0.5 => {
            format!("{unit_note}closest form: `{p}` (N = mark, L = length with unit, A = angle). {forms}")
        }
        _ => format!("{unit_note}{forms}"),
    };
    Diagnostic::error(
        "copa::import-sentence",
        "this sentence matches no CoPa template",
        span,
        "not understood",
    )
    .with_help(help)
}

/// Translates a CoPa-format response into copa text.
pub fn import_response(text: &str, options: &ImportOptions) -> Imported {
    let mut diags = Vec::new();
    let blocks = blocks(text, &mut diags);
    let mut copa = String::new();
    let mut origins: Vec<(Span, Span)> = Vec::new();
    let whole = 0..text.len().min(1);
    let first_marker = blocks.first().map_or(whole, |b| b.marker.clone());

    let task = options
        .task
        .clone()
        .or_else(|| task_line(text))
        .unwrap_or_else(|| "imported CoPa response".to_string());
    let _ = writeln!(copa, "copa 1");
    let line = |copa: &mut String, origins: &mut Vec<(Span, Span)>, s: &str, from: Span| {
        let start = copa.len();
        copa.push_str(s);
        origins.push((start..copa.len(), from));
        copa.push('\n');
    };
    line(
        &mut copa,
        &mut origins,
        &format!("task {}", quote(&task)),
        first_marker.clone(),
    );
    match &options.grasp {
        Some(g) => line(
            &mut copa,
            &mut origins,
            &format!("grasp {g}"),
            first_marker.clone(),
        ),
        None => diags.push(
            Diagnostic::error(
                NO_GRASP,
                "the response does not say what is grasped",
                first_marker.clone(),
                "these constraints move the grasped part",
            )
            .with_help(
                "pass `--grasp spoon.handle` (or `--grasp #3`), or a scene whose `held` is set",
            ),
        ),
    }
    if blocks.is_empty() {
        diags.push(Diagnostic::error(
            "copa::import",
            "no `<Start Constraint>` block found",
            0..text.len(),
            "expected CoPa blocks in this text",
        ));
    }
    let mut pose = 0;
    let mut in_pose = false;
    for block in &blocks {
        let table = match block.kind {
            BlockKind::Constraints => CONSTRAINTS,
            BlockKind::Actions => ACTIONS,
        };
        if block.kind == BlockKind::Constraints {
            if in_pose {
                copa.push_str("}\n");
            }
            pose += 1;
            copa.push('\n');
            line(
                &mut copa,
                &mut origins,
                &format!("pose target_{pose} {{"),
                block.marker.clone(),
            );
            in_pose = true;
        } else if in_pose {
            copa.push_str("}\n");
            in_pose = false;
        } else if pose == 0 {
            diags.push(Diagnostic::error(
                "copa::import",
                "actions come before any constraint block",
                block.marker.clone(),
                "no pose to act after",
            ));
        }
        for s in sentences(text, &block.body) {
            let toks = tokens(&text[s.clone()], s.start);
            let folded: Vec<&str> = toks.iter().map(|t| t.text.as_str()).collect();
            if folded == ["no", "subsequent", "actions"]
                || folded == ["no", "subsequent", "action"]
                || folded == ["none"]
            {
                continue;
            }
            match read(&toks, table) {
                Some(stmt) => {
                    let stmt = match block.kind {
                        BlockKind::Constraints => format!("  require {stmt}"),
                        BlockKind::Actions => format!("then {stmt}"),
                    };
                    line(&mut copa, &mut origins, &stmt, s.clone());
                }
                None => diags.push(unreadable(text, s, table, block.kind)),
            }
        }
    }
    if in_pose {
        copa.push_str("}\n");
    }
    Imported {
        copa,
        origins,
        diagnostics: diags,
    }
}

fn task_line(text: &str) -> Option<String> {
    text.lines().find_map(|l| {
        let t = l.trim();
        let lower = t.to_ascii_lowercase();
        ["task:", "instruction:"]
            .iter()
            .find(|p| lower.starts_with(*p))
            .map(|p| t[p.len()..].trim().to_string())
            .filter(|s| !s.is_empty())
    })
}

fn quote(s: &str) -> String {
    let escaped: String = s
        .chars()
        .flat_map(|c| match c {
            '"' => vec!['\\', '"'],
            '\\' => vec!['\\', '\\'],
            '\n' => vec![' '],
            c => vec![c],
        })
        .collect();
    format!("\"{escaped}\"")
}
