//! Syntax errors as diagnostics a model can act on.
//!
//! pest reports "expected one of [rules]" at a position. This module turns
//! that into one sentence (what was expected, what was found), a label at the
//! exact spot, and help showing the statement's correct form. Statements that
//! do not start with a known word get a did-you-mean instead.

use super::layout::STATEMENT_WORDS;
use super::Rule;
use crate::diag::{Diagnostic, Span};
use pest::error::{ErrorVariant, InputLocation};

/// The form of each statement, shown as help.
fn statement_form(rule: Rule) -> &'static str {
    match rule {
        Rule::version_stmt => "the first line is the version: `copa 1`",
        Rule::task_stmt => "write the instruction in quotes: `task \"Put the spoon into the cup\"`",
        Rule::grasp_stmt => "name the grasped part: `grasp spoon.handle` or `grasp #3`",
        Rule::pose_head => "a pose is `pose above_cup {`, its constraints, then `}`",
        Rule::then_stmt => {
            "actions are `then move down 7 cm` (up, down, left, right, forward, backward), \
             `then move 5 cm along world.x`, `then rotate 180 deg`, `then open gripper`, \
             `then close gripper`"
        }
        Rule::constraint_stmt => {
            "a constraint is `require <expr> <= <expr>`, `require <expr> == <expr>`, \
             `require lo <= <expr> <= hi`, `require parallel(a, b)`, or \
             `prefer ... weight 2`"
        }
        Rule::def_head => "a definition is `constraint name(p: point, d: direction) {`",
        Rule::fn_def => "a function is `fn name(p: point, q: point) -> length = norm(p - q)`",
        _ => "see docs/language.md",
    }
}

/// A friendly name for what a grammar rule matches.
fn rule_name(rule: Rule) -> Option<&'static str> {
    Some(match rule {
        Rule::expr | Rule::paren | Rule::negated => "an expression",
        Rule::quantity | Rule::number | Rule::signed => "a number",
        Rule::unit => "a unit",
        Rule::ident => "a name",
        Rule::mark | Rule::mark_number => "a mark like `#3`",
        Rule::part_ref => "a part like `spoon.handle` or `#3`",
        Rule::args | Rule::arg => "an argument",
        Rule::vector_lit => "a vector like `[0, 0, 1]`",
        Rule::string => "a quoted string",
        Rule::cmp_op => "`==`, `<=` or `>=`",
        Rule::infix => "an operator",
        Rule::kw_weight => "`weight`",
        Rule::kw_along => "`along`",
        Rule::kw_gripper => "`gripper`",
        Rule::action
        | Rule::move_action
        | Rule::rotate_action
        | Rule::open_action
        | Rule::close_action => "an action (move, rotate, open, close)",
        Rule::move_word | Rule::move_along => "a direction and a distance",
        Rule::param | Rule::params => "a parameter `name: type`",
        Rule::EOI => "the end of the statement",
        _ => return None,
    })
}

/// What is at `pos` in `text`, for "found ...".
fn found_at(text: &str, pos: usize) -> (String, usize) {
    let rest = text.get(pos..).unwrap_or("");
    let Some(c) = rest.chars().next() else {
        return ("the end of the statement".into(), 0);
    };
    if c.is_ascii_alphanumeric() || c == '_' {
        let word: String = rest
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_' || *c == '.')
            .collect();
        let len = word.len();
        (format!("`{word}`"), len)
    } else {
        (format!("`{c}`"), c.len_utf8())
    }
}

/// Converts a pest error in the statement `text` (at `offset` in the file).
pub fn pest_error(
    rule: Rule,
    text: &str,
    offset: usize,
    error: &pest::error::Error<Rule>,
) -> Diagnostic {
    let pos = match error.location {
        InputLocation::Pos(p) => p,
        InputLocation::Span((s, _)) => s,
    };
    if let Some(d) = unbalanced_in_statement(rule, text, offset) {
        return d;
    }
    let (found, len) = found_at(text, pos);
    let span = offset + pos..offset + pos + len;
    let mut help = statement_form(rule).to_string();
    let after_keyword = text
        .trim_start_matches(|c: char| c.is_ascii_alphabetic())
        .trim_start();
    if rule == Rule::constraint_stmt
        && after_keyword.starts_with('(')
        && ["<", ">", "=="].iter().any(|op| text.contains(op))
    {
        help = "a comparison cannot be inside parentheses: write `require angle(a, b) <= 3 deg`, \
                not `require(angle(a, b) <= 3 deg)`"
            .into();
    }
    let next = text.get(pos..).and_then(|r| r.chars().next());
    if let Some(c) = next.filter(|c| !c.is_ascii()) {
        return Diagnostic::error(
            "copa::non-ascii",
            format!(
                "the character `{c}` (U+{:04X}) cannot appear here",
                c as u32
            ),
            span,
            "not part of copa",
        )
        .with_help(
            "names are ASCII letters, digits and `_`; any language is fine inside \"quotes\" \
             and // comments. Accepted symbols: − × ÷ ≤ ≥ °",
        );
    }
    let expected = match &error.variant {
        ErrorVariant::ParsingError { positives, .. } => {
            let mut names: Vec<&str> = positives.iter().filter_map(|r| rule_name(*r)).collect();
            names.dedup();
            let mut unique = Vec::new();
            for n in names {
                if !unique.contains(&n) {
                    unique.push(n);
                }
            }
            match unique.len() {
                0 => None,
                1 => Some(unique[0].to_string()),
                _ => {
                    let last = unique.pop().unwrap_or_default();
                    Some(format!("{} or {}", unique.join(", "), last))
                }
            }
        }
        ErrorVariant::CustomError { message } => Some(message.clone()),
    };
    let message = match &expected {
        Some(e) => format!("expected {e}, found {found}"),
        None => format!("unexpected {found}"),
    };
    let label = if len == 0 {
        "the statement ends here (truncated?)".to_string()
    } else {
        expected.map_or("unexpected".into(), |e| format!("expected {e}"))
    };
    Diagnostic::error("copa::syntax", message, span, label).with_help(help)
}

/// An unterminated string or an unclosed bracket explains most failures
/// better than "expected ...": report it directly.
fn unbalanced_in_statement(rule: Rule, text: &str, offset: usize) -> Option<Diagnostic> {
    let mut open: Vec<(usize, char)> = Vec::new();
    let mut in_string: Option<usize> = None;
    let mut escaped = false;
    for (i, c) in text.char_indices() {
        if let Some(start) = in_string {
            match c {
                _ if escaped => escaped = false,
                '\\' => escaped = true,
                '"' => in_string = None,
                '\n' => {
                    return Some(unterminated(rule, start, offset));
                }
                _ => {}
            }
            continue;
        }
        match c {
            '"' => in_string = Some(i),
            '(' | '[' => open.push((i, c)),
            ')' | ']' => {
                let want = if c == ')' { '(' } else { '[' };
                match open.pop() {
                    Some((_, o)) if o == want => {}
                    _ => {
                        return Some(
                            Diagnostic::error(
                                "copa::unbalanced",
                                format!("`{c}` closes nothing"),
                                offset + i..offset + i + 1,
                                "unmatched",
                            )
                            .with_help("remove it, or add the opening bracket"),
                        )
                    }
                }
            }
            _ => {}
        }
    }
    if let Some(start) = in_string {
        return Some(unterminated(rule, start, offset));
    }
    let (i, c) = open.pop()?;
    let close = if c == '(' { ')' } else { ']' };
    Some(
        Diagnostic::error(
            "copa::unbalanced",
            format!("this `{c}` is never closed"),
            offset + i..offset + i + 1,
            "opened here",
        )
        .with_label(
            offset + text.len()..offset + text.len(),
            "the statement ends here (truncated?)",
        )
        .with_help(format!(
            "finish the statement and close it with `{close}`; {}",
            statement_form(rule)
        )),
    )
}

fn unterminated(rule: Rule, start: usize, offset: usize) -> Diagnostic {
    Diagnostic::error(
        "copa::unbalanced",
        "this string is never closed",
        offset + start..offset + start + 1,
        "string starts here",
    )
    .with_help(format!(
        "end it with `\"` on the same line; {}",
        statement_form(rule)
    ))
}

/// A segment whose first word starts no statement.
pub fn unknown_statement(text: &str, span: Span) -> Diagnostic {
    let word: String = text
        .chars()
        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
        .collect();
    let first_line = text.lines().next().unwrap_or("");
    let shown: String = first_line.chars().take(40).collect();
    let word_span = if word.is_empty() {
        span.start..span.start + first_line.len().min(text.len())
    } else {
        span.start..span.start + word.len()
    };
    let starts = "statements start with copa, task, grasp, pose, require, prefer, then, \
                  constraint or fn";
    if text.starts_with("```") {
        return Diagnostic::error(
            "copa::prose",
            "a markdown fence is not copa",
            word_span,
            "markdown fence",
        )
        .with_help(
            "send the program without ``` fences (`copac check` and `copac plan` extract \
             a fenced program from a whole answer, with a warning)",
        );
    }
    if let Some(best) = crate::syntax::suggest(&word, STATEMENT_WORDS.iter().copied()) {
        return Diagnostic::error(
            "copa::unknown-statement",
            format!("unknown statement `{word}`"),
            word_span,
            "not a statement keyword",
        )
        .with_help(format!("did you mean `{best}`? {starts}"));
    }
    let looks_like_prose = word.chars().next().is_some_and(|c| c.is_ascii_uppercase())
        || text.split_whitespace().count() > 4;
    let help = if looks_like_prose {
        format!("this looks like prose; write it as a `// comment` or remove it. {starts}")
    } else {
        starts.to_string()
    };
    Diagnostic::error(
        "copa::unknown-statement",
        format!("`{shown}` does not start a statement"),
        word_span,
        "expected a statement",
    )
    .with_help(help)
}
