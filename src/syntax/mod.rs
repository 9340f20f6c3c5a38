//! The syntax phase: copa source text to a syntax tree, plus the two ways a
//! model's answer reaches the parser.
//!
//! - [`parse`]: one parser, the pest grammar (grammar/copa.pest), in two
//!   passes. The layout pass ([`layout`]) cuts the text into statements at
//!   line ends, `;` and braces, which pest cannot do while recovering; the
//!   statement pass (`parse.rs`) parses the statements, all in one pest call
//!   (`program.rs`) and each that fails there again alone, with the rule its
//!   first word selects, for its diagnostic; it assembles blocks, recovering
//!   from a bad line, a stray `}` or a missing one. The result is an
//!   [`ast::File`] and every syntax error in one pass.
//! - [`fmt`]: the canonical form (`copac fmt`).
//! - [`extract`]: finds the program inside a chatty answer (a ```copa fence,
//!   prose before or after) without moving spans.
//! - [`import`]: translates CoPa's own sentence-template response format into
//!   copa text, one diagnostic per sentence it cannot read.
//!
//! Nothing here knows what a name means; that is [`crate::check`].

pub mod ast;
mod build;
mod errors;
pub mod extract;
pub mod fmt;
pub mod import;
pub mod layout;
mod parse;
mod program;

use crate::diag::Diagnostic;

/// The pest parser generated from grammar/copa.pest.
#[derive(pest_derive::Parser)]
#[grammar = "../grammar/copa.pest"]
pub struct CopaParser;

/// Parses a copa program.
///
/// Never panics. Returns the tree (None only if the text holds no statement
/// at all) and every syntax diagnostic, in source order. Statements that fail
/// to parse are left out of the tree; the rest are kept, so the checker can
/// still report their errors.
pub fn parse(source: &str) -> (Option<ast::File>, Vec<Diagnostic>) {
    let (file, mut diagnostics) = parse::parse_file(source);
    diagnostics.sort_by_key(|d| d.labels.first().map_or(0, |l| l.span.start));
    if file.items.is_empty() && diagnostics.is_empty() && source.trim().is_empty() {
        return (None, diagnostics);
    }
    (Some(file), diagnostics)
}

/// The closest candidate to `word` by Jaro-Winkler similarity, if it is close
/// enough to be a plausible typo (also matches case-insensitively).
pub fn suggest<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    if word.is_empty() {
        return None;
    }
    let lower = word.to_ascii_lowercase();
    let mut best: Option<(f64, &str)> = None;
    for c in candidates {
        if c == word {
            continue;
        }
        let score = if c.eq_ignore_ascii_case(word) {
            1.0
        } else {
            let jw = strsim::jaro_winkler(&lower, c);
            let lev = strsim::levenshtein(&lower, c);
            if lev <= 2 && c.len() > 2 {
                jw.max(0.9)
            } else {
                jw
            }
        };
        if score >= 0.82 && best.is_none_or(|(s, _)| score > s) {
            best = Some((score, c));
        }
    }
    best.map(|(_, c)| c)
}
