//! The layout pass: cuts a source text into statement pieces.
//!
//! copa is line-oriented. Before any grammar rule runs, this pass splits the
//! text at line ends, `;`, `{` and `}` (outside strings and brackets) into
//! [`Piece`]s, so that one malformed line is one error and never hides the
//! lines after it. A line continues onto the next only while a `(` or `[` is
//! open *and* the next line does not start a new statement: a truncated call
//! therefore cannot swallow the rest of the program. [`too_complex`] holds
//! each piece to the size limits that keep every recursive pass shallow.

use crate::diag::{Diagnostic, Span};

/// One piece of the source, in order.
#[derive(Clone, Debug, PartialEq)]
pub enum Piece {
    /// Statement text (trimmed, trailing comment excluded).
    Segment(Span),
    /// `{` outside brackets.
    Open(Span),
    /// `}` outside brackets.
    Close(Span),
    /// `// text` or `/// text`; `own_line` if nothing precedes it on its line.
    Comment {
        span: Span,
        text: String,
        doc: bool,
        own_line: bool,
    },
}

impl Piece {
    pub fn span(&self) -> Span {
        match self {
            Piece::Segment(s) | Piece::Open(s) | Piece::Close(s) => s.clone(),
            Piece::Comment { span, .. } => span.clone(),
        }
    }
}

/// Words that start a statement; a line starting with one never continues
/// the previous line.
pub const STATEMENT_WORDS: &[&str] = &[
    "copa",
    "task",
    "grasp",
    "pose",
    "require",
    "prefer",
    "then",
    "constraint",
    "fn",
];

/// Splits `source` into pieces.
pub fn pieces(source: &str) -> Vec<Piece> {
    let bytes = source.as_bytes();
    let mut out = Vec::new();
    let mut seg: Option<usize> = None;
    let mut seg_end = 0usize;
    let mut depth = 0usize;
    let mut in_string = false;
    let mut line_has_content = false;
    let mut i = 0usize;

    let flush = |out: &mut Vec<Piece>, seg: &mut Option<usize>, end: usize| {
        if let Some(start) = seg.take() {
            if end > start {
                out.push(Piece::Segment(start..end));
            }
        }
    };

    while i < bytes.len() {
        let b = bytes[i];
        if in_string {
            match b {
                b'\\' => i += 1,
                b'"' => in_string = false,
                b'\n' => {
                    // An unterminated string ends at the line; the grammar reports it.
                    in_string = false;
                    continue;
                }
                _ => {}
            }
            i += 1;
            seg_end = i.min(bytes.len());
            continue;
        }
        match b {
            b'"' => {
                seg.get_or_insert(i);
                in_string = true;
                line_has_content = true;
                seg_end = i + 1;
            }
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                let end = source[i..].find('\n').map_or(source.len(), |n| i + n);
                if depth > 0 && seg.is_some() {
                    // Inside an open bracket: the grammar skips it.
                    i = end;
                    continue;
                }
                flush(&mut out, &mut seg, seg_end);
                let doc = source[i..].starts_with("///") && !source[i..].starts_with("////");
                let body = if doc {
                    &source[i + 3..end]
                } else {
                    &source[i + 2..end]
                };
                out.push(Piece::Comment {
                    span: i..end,
                    text: body.trim().to_string(),
                    doc,
                    own_line: !line_has_content,
                });
                i = end;
                continue;
            }
            b'(' | b'[' => {
                seg.get_or_insert(i);
                depth += 1;
                line_has_content = true;
                seg_end = i + 1;
            }
            b')' | b']' => {
                seg.get_or_insert(i);
                depth = depth.saturating_sub(1);
                line_has_content = true;
                seg_end = i + 1;
            }
            b'{' if depth == 0 => {
                flush(&mut out, &mut seg, seg_end);
                out.push(Piece::Open(i..i + 1));
                line_has_content = true;
            }
            b'}' if depth == 0 => {
                flush(&mut out, &mut seg, seg_end);
                out.push(Piece::Close(i..i + 1));
                line_has_content = true;
            }
            b';' if depth == 0 => {
                flush(&mut out, &mut seg, seg_end);
            }
            b'\n' => {
                if depth > 0 && seg.is_some() && continues(&source[i + 1..]) {
                    i += 1;
                    continue;
                }
                depth = 0;
                flush(&mut out, &mut seg, seg_end);
                line_has_content = false;
            }
            b' ' | b'\t' | b'\r' => {}
            _ => {
                seg.get_or_insert(i);
                line_has_content = true;
                // Step over the whole run of ordinary bytes (whole characters:
                // a run ends only at an ASCII byte).
                i += 1;
                while i < bytes.len() && ORDINARY[bytes[i] as usize] {
                    i += 1;
                }
                seg_end = i;
                continue;
            }
        }
        i += 1;
    }
    flush(&mut out, &mut seg, seg_end);
    out
}

/// The statement text with `// comments` blanked out (same byte length, so
/// spans stay valid). Comments only reach a statement when it continues over
/// several lines inside brackets; the grammar itself has no comment rule.
pub fn without_comments(text: &str) -> std::borrow::Cow<'_, str> {
    if !text.contains("//") {
        return std::borrow::Cow::Borrowed(text);
    }
    let mut out = text.as_bytes().to_vec();
    let mut in_string = false;
    let mut i = 0;
    while i < out.len() {
        match out[i] {
            b'\\' if in_string => i += 1,
            b'"' => in_string = !in_string,
            b'\n' => in_string = false,
            b'/' if !in_string && out.get(i + 1) == Some(&b'/') => {
                while i < out.len() && out[i] != b'\n' {
                    out[i] = b' ';
                    i += 1;
                }
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    // Only whole characters were replaced by ASCII spaces.
    std::borrow::Cow::Owned(
        String::from_utf8(out)
            .unwrap_or_else(|e| String::from_utf8_lossy(e.as_bytes()).into_owned()),
    )
}

/// True if the line after an open bracket continues the statement.
fn continues(rest: &str) -> bool {
    let line = rest.split('\n').next().unwrap_or("").trim();
    if line.is_empty() || line.starts_with('}') || line.starts_with("//") {
        return false;
    }
    let word: String = line
        .chars()
        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
        .collect();
    !STATEMENT_WORDS.contains(&word.as_str())
}

/// Bytes the layout pass has no rule for: names, numbers, operators, and
/// every byte of a non-ASCII character.
const ORDINARY: [bool; 256] = {
    let mut t = [true; 256];
    let special = b"\"/()[]{};\n \t\r";
    let mut k = 0;
    while k < special.len() {
        t[special[k] as usize] = false;
        k += 1;
    }
    t
};

/// True if the text between two offsets holds an empty line.
pub fn blank_between(source: &str, from: usize, to: usize) -> bool {
    let (from, to) = (from.min(source.len()), to.min(source.len()));
    if from >= to {
        return false;
    }
    let Some(gap) = source.get(from..to) else {
        return false;
    };
    let mut newlines = 0;
    for c in gap.chars() {
        match c {
            '\n' => {
                newlines += 1;
                if newlines >= 2 {
                    return true;
                }
            }
            ' ' | '\t' | '\r' => {}
            _ => newlines = 0,
        }
    }
    false
}

/// Limits on one statement, so that no recursive pass can exhaust the stack.
pub const MAX_STATEMENT_BYTES: usize = 8192;
pub const MAX_NESTING: usize = 32;
pub const MAX_OPERATORS: usize = 256;

pub(super) fn too_complex(text: &str, offset: usize) -> Option<Diagnostic> {
    let span = offset..offset + text.len();
    let fail = |message: String, help: &str| {
        Some(
            Diagnostic::error("copa::too-complex", message, span.clone(), "this statement")
                .with_help(help.to_string()),
        )
    };
    if text.len() > MAX_STATEMENT_BYTES {
        return fail(
            format!("a statement longer than {MAX_STATEMENT_BYTES} bytes"),
            "split it into several statements",
        );
    }
    // Most statements are too short to break a limit: skip the scan.
    let opens = text.bytes().filter(|&b| b == b'(' || b == b'[').count();
    if opens <= MAX_NESTING && text.len() <= MAX_OPERATORS {
        return None;
    }
    let (mut depth, mut deepest, mut operators) = (0usize, 0usize, 0usize);
    // Bytes, not chars: `−` is E2 88 92, `×` C3 97, `÷` C3 B7.
    let bytes = text.as_bytes();
    for (i, &c) in bytes.iter().enumerate() {
        match c {
            b'(' | b'[' => {
                depth += 1;
                deepest = deepest.max(depth);
            }
            b')' | b']' => depth = depth.saturating_sub(1),
            b'+' | b'-' | b'*' | b'/' => operators += 1,
            0xC3 if matches!(bytes.get(i + 1), Some(0x97 | 0xB7)) => operators += 1,
            0xE2 if bytes.get(i + 1..i + 3) == Some(&[0x88, 0x92]) => operators += 1,
            _ => {}
        }
    }
    if deepest > MAX_NESTING {
        return fail(
            format!("brackets nested more than {MAX_NESTING} deep"),
            "write it with fewer nested brackets, or define a `fn` for a part of it",
        );
    }
    if operators > MAX_OPERATORS {
        return fail(
            format!("more than {MAX_OPERATORS} operators in one statement"),
            "split it into several statements, or define a `fn` for a part of it",
        );
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn texts(src: &str) -> Vec<String> {
        pieces(src)
            .iter()
            .map(|p| match p {
                Piece::Segment(s) => src[s.clone()].to_string(),
                Piece::Open(_) => "{".into(),
                Piece::Close(_) => "}".into(),
                Piece::Comment { text, .. } => format!("//{text}"),
            })
            .collect()
    }

    #[test]
    fn splits_blocks_and_comments() {
        let t = texts("pose a { require x == y } // hi\nthen open gripper; then close\n");
        assert_eq!(
            t,
            [
                "pose a",
                "{",
                "require x == y",
                "}",
                "//hi",
                "then open gripper",
                "then close"
            ]
        );
    }

    #[test]
    fn open_bracket_continues_but_not_into_a_statement() {
        let t = texts("require f(a,\n  b)\nrequire g(\nrequire h(c)\n");
        assert_eq!(t, ["require f(a,\n  b)", "require g(", "require h(c)"]);
    }

    #[test]
    fn braces_in_strings_are_text() {
        assert_eq!(texts("task \"a { b\"\n"), ["task \"a { b\""]);
    }

    #[test]
    fn non_ascii_is_kept_whole() {
        let src = "require a ≤ 3 °\n";
        assert_eq!(texts(src), ["require a ≤ 3 °"]);
    }
}
