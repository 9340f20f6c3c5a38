//! The one-call fast path of the statement pass.
//!
//! Parsing each piece alone costs a pest setup per statement. This pass
//! parses every piece it can in one call of the `program` rule
//! (grammar/copa.pest), over a copy of the source in which all other bytes,
//! comments and braces included, are masked with U+0001. No other rule
//! matches that byte, so each statement body sees the text it would see
//! alone, and the spans are the file's. A piece that fails here (a
//! `bad_line`) is parsed alone by the statement pass, which reports its
//! error: the result is the same as parsing every piece alone.

use super::layout::{too_complex, Piece};
use super::{CopaParser, Rule};
use pest::iterators::Pair;
use pest::Parser;

const MASK: u8 = 1;

/// True if the piece is parsed in the one call: its first word starts a
/// statement without a string, and the statement pass would parse it as is.
fn eligible(text: &str, start: usize) -> bool {
    let word_end = text
        .bytes()
        .position(|c| !(c.is_ascii_alphanumeric() || c == b'_'))
        .unwrap_or(text.len());
    matches!(
        &text[..word_end],
        "require" | "prefer" | "pose" | "then" | "grasp" | "constraint" | "fn" | "copa"
    ) && !has_comment(text)
        && too_complex(text, start).is_none()
}

/// True if the text holds `//` (a comment inside brackets).
fn has_comment(text: &str) -> bool {
    text.as_bytes().windows(2).any(|w| w == b"//")
}

/// The masked copy of `source`, or None if there is nothing to parse in one
/// call (or the source itself holds the mask byte).
pub fn masked(source: &str, pieces: &[Piece]) -> Option<String> {
    if source.as_bytes().contains(&MASK) {
        return None;
    }
    let mut out = vec![MASK; source.len()];
    let mut any = false;
    for piece in pieces {
        if let Piece::Segment(span) = piece {
            let text = &source[span.clone()];
            if eligible(text, span.start) {
                out[span.clone()].copy_from_slice(text.as_bytes());
                any = true;
            }
        }
    }
    // Whole characters were copied, and the mask is ASCII.
    any.then(|| String::from_utf8(out).ok()).flatten()
}

/// The pair of each piece that parsed in one call, by piece index.
pub fn parse<'m>(masked: Option<&'m str>, pieces: &[Piece]) -> Vec<Option<Pair<'m, Rule>>> {
    let mut out: Vec<Option<Pair<'m, Rule>>> = Vec::new();
    let Some(masked) = masked else {
        return out;
    };
    let Some(program) = CopaParser::parse(Rule::program, masked)
        .ok()
        .and_then(|mut p| p.next())
    else {
        return out;
    };
    out.resize(pieces.len(), None);
    // One line per unmasked piece, in order: no rule of `program` matches the
    // mask, so no line runs past its piece (the span check only guards that).
    let mut lines = program.into_inner();
    for (i, piece) in pieces.iter().enumerate() {
        let Piece::Segment(span) = piece else {
            continue;
        };
        if masked.as_bytes().get(span.start) == Some(&MASK) {
            continue;
        }
        let Some(line) = lines.next() else {
            break;
        };
        let s = line.as_span();
        if line.as_rule() != Rule::bad_line && s.start() == span.start && s.end() == span.end {
            out[i] = Some(line);
        }
    }
    out
}
