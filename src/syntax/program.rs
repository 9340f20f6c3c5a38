//! The one-call fast path of the statement pass.
//!
//! Parsing each piece alone costs a pest setup per statement. This pass
//! parses every piece it can in one call of the `program` rule
//! (grammar/copa.pest), over the pieces joined by U+0001. No rule there
//! matches that byte, so each statement body sees the text it would see
//! alone. A piece that fails here (a `bad_line`) is parsed alone by the
//! statement pass, which reports its error: the result is the same as
//! parsing every piece alone.

use super::layout::{too_complex, Piece};
use super::{CopaParser, Rule};
use pest::iterators::Pair;
use pest::Parser;

const MASK: char = '\u{1}';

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

/// The pieces to parse in one call, joined by the mask.
pub struct Joined {
    text: String,
    /// Where each piece starts in `text`, if it is there (by piece index).
    starts: Vec<Option<usize>>,
}

/// Joins the eligible pieces, or None if there is none (or the source
/// itself holds the mask byte).
pub fn join(source: &str, pieces: &[Piece]) -> Option<Joined> {
    if source.contains(MASK) {
        return None;
    }
    let mut text = String::with_capacity(source.len());
    let mut starts = vec![None; pieces.len()];
    for (i, piece) in pieces.iter().enumerate() {
        if let Piece::Segment(span) = piece {
            let piece_text = &source[span.clone()];
            if eligible(piece_text, span.start) {
                if !text.is_empty() {
                    text.push(MASK);
                }
                starts[i] = Some(text.len());
                text.push_str(piece_text);
            }
        }
    }
    (!text.is_empty()).then_some(Joined { text, starts })
}

/// Each piece's pair, if it parsed in the one call, with the offset to add
/// to the pair's positions to get the file's (by piece index).
pub fn parse<'j>(
    joined: Option<&'j Joined>,
    pieces: &[Piece],
) -> Vec<Option<(Pair<'j, Rule>, usize)>> {
    let mut out = Vec::new();
    let Some(joined) = joined else {
        return out;
    };
    let Some(program) = CopaParser::parse(Rule::program, &joined.text)
        .ok()
        .and_then(|mut p| p.next())
    else {
        return out;
    };
    out.resize(pieces.len(), None);
    // One line per joined piece, in order: no rule of `program` matches the
    // mask, so no line runs past its piece (the span check only guards that).
    let mut lines = program.into_inner();
    for (i, piece) in pieces.iter().enumerate() {
        let (Piece::Segment(span), Some(start)) = (piece, joined.starts[i]) else {
            continue;
        };
        let Some(line) = lines.next() else {
            break;
        };
        let s = line.as_span();
        if line.as_rule() != Rule::bad_line && s.start() == start && s.end() - start == span.len() {
            out[i] = Some((line, span.start - start));
        }
    }
    out
}
