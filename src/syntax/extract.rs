//! Finding the program inside a chatty answer.
//!
//! Models wrap programs in prose and markdown fences. The rule (documented in
//! docs/language.md, "Answers with prose"):
//!
//! 1. If the text has a fenced block tagged `copa` (or a fenced block whose
//!    first line is `copa N`), the first such block is the program. Later
//!    fenced programs are ignored with a warning.
//! 2. Otherwise, if a line `copa N` is preceded by prose, the program starts
//!    at that line and ends at the last line that still looks like copa
//!    (a statement word, `}`, a comment, or anything inside a block); prose
//!    after it is ignored.
//! 3. Otherwise the whole text is the program.
//!
//! Whenever text is ignored a warning says so and points at it. The program
//! is returned as a byte range of the original text, so diagnostics keep
//! pointing at the original.

use super::layout::STATEMENT_WORDS;
use crate::diag::{Diagnostic, Span};

/// Where the program is in the answer, and warnings about what was ignored.
#[derive(Clone, Debug, PartialEq)]
pub struct Extraction {
    pub range: Span,
    /// The program came from a ``` fence.
    pub fenced: bool,
    pub diagnostics: Vec<Diagnostic>,
}

/// One line of the text with its byte range (without the newline).
fn lines(text: &str) -> Vec<Span> {
    let mut out = Vec::new();
    let mut start = 0;
    for (i, b) in text.bytes().enumerate() {
        if b == b'\n' {
            out.push(start..i);
            start = i + 1;
        }
    }
    if start < text.len() {
        out.push(start..text.len());
    }
    out
}

fn is_version_line(line: &str) -> bool {
    let t = line.trim();
    t.strip_prefix("copa").is_some_and(|r| {
        r.starts_with([' ', '\t']) && r.trim().starts_with(|c: char| c.is_ascii_digit())
    })
}

struct Fence {
    /// The opening ``` line.
    open: Span,
    info: String,
    content: Span,
    closed: bool,
}

fn fences(text: &str, lines: &[Span]) -> Vec<Fence> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let line = &text[lines[i].clone()];
        if let Some(info) = line.trim_start().strip_prefix("```") {
            let info = info.trim().to_ascii_lowercase();
            let start = lines.get(i + 1).map_or(text.len(), |l| l.start);
            let mut j = i + 1;
            while j < lines.len() && !text[lines[j].clone()].trim_start().starts_with("```") {
                j += 1;
            }
            let closed = j < lines.len();
            let end = if closed { lines[j].start } else { text.len() };
            out.push(Fence {
                open: lines[i].clone(),
                info,
                content: start..end.max(start),
                closed,
            });
            i = j + 1;
        } else {
            i += 1;
        }
    }
    out
}

/// Finds the program in `text`. See the module docs for the rule.
pub fn extract(text: &str) -> Extraction {
    let lines = lines(text);
    let all = fences(text, &lines);
    let programs: Vec<&Fence> = all
        .iter()
        .filter(|f| {
            f.info == "copa"
                || text[f.content.clone()]
                    .lines()
                    .find(|l| !l.trim().is_empty())
                    .is_some_and(is_version_line)
        })
        .collect();
    if let Some(first) = programs.first() {
        let mut diags = vec![Diagnostic::warning(
            "copa::extracted",
            "the program was taken from a ``` fence; the text around it is ignored",
            first.open.clone(),
            "program starts after this fence",
        )
        .with_help("send only the program to silence this warning")];
        if !first.closed {
            diags.push(Diagnostic::warning(
                "copa::extracted",
                "the ``` fence is never closed (truncated answer?)",
                first.open.clone(),
                "opened here",
            ));
        }
        for other in programs.iter().skip(1) {
            diags.push(
                Diagnostic::warning(
                    "copa::extracted",
                    "only the first fenced program is used",
                    other.open.clone(),
                    "this fenced program is ignored",
                )
                .with_help("put the whole program in one fence"),
            );
        }
        return Extraction {
            range: first.content.clone(),
            fenced: true,
            diagnostics: diags,
        };
    }

    let Some(version) = lines.iter().position(|l| is_version_line(&text[l.clone()])) else {
        return whole(text);
    };
    // Comments before the version line are part of the program, not prose.
    let before_has_text = lines[..version]
        .iter()
        .any(|l| !looks_like_copa(text[l.clone()].trim()));
    // The last line that still belongs to the program.
    let mut depth: i64 = 0;
    let mut last = version;
    for (k, l) in lines.iter().enumerate().skip(version) {
        let line = &text[l.clone()];
        let t = line.trim();
        if (depth > 0 || looks_like_copa(t)) && !t.is_empty() {
            last = k;
        }
        depth += t.matches('{').count() as i64 - t.matches('}').count() as i64;
        depth = depth.max(0);
    }
    let after: Vec<&str> = lines[last + 1..]
        .iter()
        .map(|l| text[l.clone()].trim())
        .filter(|t| !t.is_empty())
        .collect();
    let after_has_text = !after.is_empty() && is_prose(&after);
    if !before_has_text && !after_has_text {
        return whole(text);
    }
    let end = if after_has_text {
        lines[last].end
    } else {
        text.len()
    };
    let start = if before_has_text {
        lines[version].start
    } else {
        0
    };
    let range = start..end;
    let mut diags = Vec::new();
    if before_has_text {
        diags.push(
            Diagnostic::warning(
                "copa::extracted",
                "text before the `copa` line is ignored",
                0..lines[version].start.saturating_sub(1),
                "ignored",
            )
            .with_help("send only the program to silence this warning"),
        );
    }
    if after_has_text {
        diags.push(Diagnostic::warning(
            "copa::extracted",
            "text after the program is ignored",
            lines[last].end + 1..text.len(),
            "ignored",
        ));
    }
    Extraction {
        range,
        fenced: false,
        diagnostics: diags,
    }
}

fn whole(text: &str) -> Extraction {
    Extraction {
        range: 0..text.len(),
        fenced: false,
        diagnostics: Vec::new(),
    }
}

/// Trailing lines are prose (not a broken statement) if they hold no copa
/// punctuation and start like a sentence.
fn is_prose(lines: &[&str]) -> bool {
    let code_like = ["(", "{", "}", "#", "==", "<=", ">="];
    let starts_like_sentence = lines
        .first()
        .and_then(|l| l.chars().next())
        .is_some_and(|c| c.is_uppercase() || !c.is_alphanumeric());
    starts_like_sentence
        && !lines
            .iter()
            .any(|l| code_like.iter().any(|c| l.contains(c)))
}

/// A line that could be copa at the top level of a program.
fn looks_like_copa(t: &str) -> bool {
    if t.is_empty() || t.starts_with('}') || t.starts_with("//") {
        return true;
    }
    let word: String = t
        .chars()
        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
        .collect();
    STATEMENT_WORDS.contains(&word.as_str())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fenced_program_is_extracted() {
        let t = "Sure! Here it is:\n```copa\ncopa 1\ntask \"x\"\n```\nHope it helps.";
        let e = extract(t);
        assert_eq!(&t[e.range.clone()], "copa 1\ntask \"x\"\n");
        assert_eq!(e.diagnostics.len(), 1);
    }

    #[test]
    fn prose_around_an_unfenced_program() {
        let t = "Plan:\ncopa 1\npose a {\n  require x\n}\nthen open gripper\nThat is all.\n";
        let e = extract(t);
        assert_eq!(
            &t[e.range.clone()],
            "copa 1\npose a {\n  require x\n}\nthen open gripper"
        );
        assert_eq!(e.diagnostics.len(), 2);
    }

    #[test]
    fn leading_comments_are_not_prose() {
        let t = "// my program\ncopa 1\ntask \"x\"\n";
        assert_eq!(extract(t).range, 0..t.len());
        assert!(extract(t).diagnostics.is_empty());
    }

    #[test]
    fn plain_program_is_whole() {
        let t = "copa 1\ntask \"x\"\ngasp a.b\n";
        assert_eq!(extract(t).range, 0..t.len());
        assert!(extract(t).diagnostics.is_empty());
    }
}
