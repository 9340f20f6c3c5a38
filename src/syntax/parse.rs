//! The structure pass: pieces from the layout pass to a [`File`].
//!
//! Every segment the one-call pass (`program.rs`) parsed is built from its
//! pair; any other is parsed on its own with the grammar rule its first word
//! selects, so every malformed statement yields its own diagnostic and the
//! rest of the program still parses. Blocks are tracked here: a `}` that
//! closes nothing, a block left open at the end (truncated output) or a new
//! top-level statement inside a block (a forgotten `}`) are each reported and
//! recovered from.

use super::ast::*;
use super::build::Builder;
use super::errors::{pest_error, unknown_statement};
use super::layout::{blank_between, pieces, too_complex, Piece};
use super::{program, CopaParser, Rule};
use crate::diag::{Diagnostic, Span};
use pest::iterators::Pair;
use pest::Parser;

/// What kind of block is open.
enum Open {
    Broken {
        body: Vec<BodyItem>,
        brace: Span,
    },
    Pose {
        name: Option<Ident>,
        start: usize,
        body: Vec<BodyItem>,
        brace: Span,
    },
    Def {
        doc: Vec<String>,
        name: Ident,
        params: Vec<Param>,
        start: usize,
        body: Vec<BodyItem>,
        brace: Span,
    },
}

/// A header seen, waiting for its `{`.
enum Pending {
    /// A header that failed to parse: its body is parsed for errors, then dropped.
    Broken,
    Pose {
        name: Option<Ident>,
        span: Span,
    },
    Def {
        doc: Vec<String>,
        name: Ident,
        params: Vec<Param>,
        span: Span,
    },
}

struct State<'s> {
    /// The open (or pending) block's header already failed to parse: do not
    /// also report its missing braces.
    quiet_block: bool,
    source: &'s str,
    items: Vec<Item>,
    diagnostics: Vec<Diagnostic>,
    open: Option<Open>,
    pending: Option<Pending>,
    docs: Vec<String>,
    last_end: usize,
}

/// Parses a whole source text. Never panics; see [`super::parse`].
pub fn parse_file(source: &str) -> (File, Vec<Diagnostic>) {
    let mut st = State {
        quiet_block: false,
        source,
        items: Vec::new(),
        diagnostics: Vec::new(),
        open: None,
        pending: None,
        docs: Vec::new(),
        last_end: 0,
    };
    let pieces = pieces(source);
    let joined = program::join(source, &pieces);
    let mut parsed = program::parse(joined.as_ref(), &pieces);
    for (i, piece) in pieces.into_iter().enumerate() {
        let span = piece.span();
        let blank = blank_between(source, st.last_end, span.start);
        match piece {
            Piece::Segment(span) => {
                st.segment(span, blank, parsed.get_mut(i).and_then(Option::take))
            }
            Piece::Open(span) => st.open_brace(span),
            Piece::Close(span) => st.close_brace(span),
            Piece::Comment {
                span,
                text,
                doc,
                own_line,
            } => st.comment(span, text, doc, own_line, blank),
        }
        st.last_end = span.end;
    }
    st.finish();
    (File { items: st.items }, st.diagnostics)
}

impl State<'_> {
    fn push_item(&mut self, kind: ItemKind, span: Span, blank: bool) {
        // A blank line only separates items; none is kept before the first.
        let blank_before = blank && !self.items.is_empty();
        self.items.push(Item {
            kind,
            span,
            blank_before,
            trailing_comment: None,
        });
    }

    /// `parsed`: the piece's pair from the one-call pass, if it parsed there,
    /// and the offset of its positions in the file.
    fn segment(&mut self, span: Span, blank: bool, parsed: Option<(Pair<'_, Rule>, usize)>) {
        let text = &self.source[span.clone()];
        if parsed.is_some() {
            // Already known to be within the limits.
        } else if let Some(d) = too_complex(text, span.start) {
            // Bounded size keeps every recursive pass (parse, check, fmt) shallow.
            self.diagnostics.push(d);
            return;
        }
        let word = &text[..text
            .bytes()
            .position(|c| !(c.is_ascii_alphanumeric() || c == b'_'))
            .unwrap_or(text.len())];
        let is_constraint = matches!(word, "require" | "prefer");
        if let Some(pending) = self.pending.take() {
            self.report_missing_brace(&pending);
            if is_constraint {
                // Recover as if the `{` were there, so the body is still checked.
                self.open_pending(pending, span.start..span.start);
            }
        }
        const TOP: &[&str] = &["copa", "task", "grasp", "pose", "then", "constraint", "fn"];
        match word {
            "require" | "prefer" => self.constraint(span, blank, parsed),
            // An unknown line inside a block is reported but does not end the block.
            w if self.open.is_some() && !TOP.contains(&w) => {
                self.diagnostics.push(unknown_statement(text, span));
            }
            _ => {
                if let Some(open) = self.open.take() {
                    // A top-level statement inside a block: the `}` is missing.
                    self.unclosed(&open, "the next statement starts here", span.start);
                    self.close_block(open, span.start);
                }
                self.top_level(word, span, blank, parsed);
            }
        }
    }

    fn top_level(
        &mut self,
        word: &str,
        span: Span,
        blank: bool,
        parsed: Option<(Pair<'_, Rule>, usize)>,
    ) {
        let text = &self.source[span.clone()];
        let offset = span.start;
        let docs = std::mem::take(&mut self.docs);
        let rule = match word {
            "copa" => Rule::version_stmt,
            "task" => Rule::task_stmt,
            "grasp" => Rule::grasp_stmt,
            "pose" => Rule::pose_head,
            "then" => Rule::then_stmt,
            "constraint" => Rule::def_head,
            "fn" => Rule::fn_def,
            _ => {
                self.diagnostics.push(unknown_statement(text, span));
                return;
            }
        };
        if let Some((stmt, offset)) = parsed {
            return self.top_level_pair(rule, stmt, offset, span, blank, docs);
        }
        let clean = super::layout::without_comments(text);
        let text = clean.as_ref();
        let pairs = match CopaParser::parse(rule, text) {
            Ok(p) => p,
            Err(e) => {
                self.diagnostics.push(pest_error(rule, text, offset, &e));
                if rule == Rule::pose_head {
                    // Keep checking the body as an unnamed pose.
                    self.pending = Some(Pending::Pose { name: None, span });
                    self.quiet_block = true;
                } else if rule == Rule::def_head {
                    self.pending = Some(Pending::Broken);
                    self.quiet_block = true;
                }
                return;
            }
        };
        let Some(stmt) = pairs.into_iter().next() else {
            return;
        };
        self.top_level_pair(rule, stmt, offset, span, blank, docs);
    }

    /// Builds the item of a parsed top-level statement; `offset`: where the
    /// pair's text starts in the file.
    fn top_level_pair(
        &mut self,
        rule: Rule,
        stmt: Pair<'_, Rule>,
        offset: usize,
        span: Span,
        blank: bool,
        docs: Vec<String>,
    ) {
        let before = self.diagnostics.len();
        let mut b = Builder {
            offset,
            diagnostics: &mut self.diagnostics,
        };
        let mut inner = stmt.into_inner().filter(|p| p.as_rule() != Rule::EOI);
        let _keyword = inner.next();
        let kind = match rule {
            Rule::version_stmt => inner
                .next()
                .and_then(|p| b.whole_number(p))
                .map(ItemKind::Version),
            Rule::task_stmt => inner.next().map(|p| ItemKind::Task(b.string(p))),
            Rule::grasp_stmt => inner
                .next()
                .and_then(|p| b.part_ref(p))
                .map(ItemKind::Grasp),
            Rule::then_stmt => inner.next().and_then(|p| b.action(p)).map(ItemKind::Then),
            Rule::pose_head => {
                let name = inner.next().map(|p| b.ident(p));
                self.pending = Some(Pending::Pose { name, span });
                self.quiet_block = false;
                return;
            }
            Rule::def_head => {
                let (Some(name), Some(params)) = (inner.next(), inner.next()) else {
                    return;
                };
                let name = b.ident(name);
                let Some(params) = b.params(params) else {
                    return;
                };
                self.quiet_block = false;
                self.pending = Some(Pending::Def {
                    doc: docs,
                    name,
                    params,
                    span,
                });
                return;
            }
            Rule::fn_def => {
                let (Some(name), Some(params), Some(ret), Some(value)) =
                    (inner.next(), inner.next(), inner.next(), inner.next())
                else {
                    return;
                };
                let name = b.ident(name);
                let ret = b.ident(ret);
                match (b.params(params), b.expr(value)) {
                    (Some(params), Some(value)) => Some(ItemKind::Def(Definition {
                        doc: docs,
                        name,
                        params,
                        body: DefBody::Function { ret, value },
                        span: span.clone(),
                    })),
                    _ => None,
                }
            }
            _ => None,
        };
        match kind {
            Some(kind) => self.push_item(kind, span, blank),
            None => self.unreadable(before, span),
        }
    }

    /// A statement the grammar accepted but the builder could not use: never
    /// drop it silently.
    fn unreadable(&mut self, before: usize, span: Span) {
        if self.diagnostics.len() == before {
            self.diagnostics.push(Diagnostic::error(
                "copa::syntax",
                "this statement could not be read",
                span,
                "not understood",
            ));
        }
    }

    fn constraint(&mut self, span: Span, blank: bool, parsed: Option<(Pair<'_, Rule>, usize)>) {
        if let Some((stmt, offset)) = parsed {
            return self.constraint_pair(Some(stmt), offset, span, blank);
        }
        let text = &self.source[span.clone()];
        let clean = super::layout::without_comments(text);
        let text = clean.as_ref();
        let stmt = match CopaParser::parse(Rule::constraint_stmt, text) {
            Ok(mut pairs) => pairs.next(),
            Err(e) => {
                self.diagnostics
                    .push(pest_error(Rule::constraint_stmt, text, span.start, &e));
                None
            }
        };
        self.constraint_pair(stmt, span.start, span, blank);
    }

    /// Builds a parsed constraint (None: it failed to parse, already reported).
    fn constraint_pair(
        &mut self,
        stmt: Option<Pair<'_, Rule>>,
        offset: usize,
        span: Span,
        blank: bool,
    ) {
        let before = self.diagnostics.len();
        let was_parsed = stmt.is_some();
        let parsed = stmt.and_then(|stmt| {
            let mut b = Builder {
                offset,
                diagnostics: &mut self.diagnostics,
            };
            let mut inner = stmt.into_inner();
            let strength = match inner.next()?.as_str() {
                "prefer" => StrengthKw::Prefer,
                _ => StrengthKw::Require,
            };
            let (first, rest) = b.relation(inner.next()?)?;
            let weight = match inner.next() {
                // `weight_clause` is silent: its keyword, then its value.
                Some(w) if w.as_rule() == Rule::kw_weight => Some(b.expr(inner.next()?)?),
                _ => None,
            };
            Some(ConstraintStmt {
                strength,
                first,
                rest,
                weight,
                span: span.clone(),
            })
        });
        if parsed.is_none() && was_parsed {
            self.unreadable(before, span.clone());
        }
        self.push_constraint(parsed, span, blank);
    }

    /// Adds a parsed constraint to the open block, or reports it outside one.
    fn push_constraint(&mut self, parsed: Option<ConstraintStmt>, span: Span, blank: bool) {
        let body_item = parsed.map(|c| BodyItem {
            kind: BodyKind::Constraint(c),
            span: span.clone(),
            blank_before: blank,
            trailing_comment: None,
        });
        match &mut self.open {
            Some(Open::Pose { body, .. })
            | Some(Open::Def { body, .. })
            | Some(Open::Broken { body, .. }) => {
                let first = body.is_empty();
                body.extend(body_item.map(|mut b| {
                    b.blank_before &= !first;
                    b
                }));
            }
            None => {
                self.diagnostics.push(
                    Diagnostic::error(
                        "copa::outside-pose",
                        "a constraint must be inside a pose block",
                        span,
                        "not inside `pose name { ... }`",
                    )
                    .with_help("put it between `pose name {` and `}`"),
                );
            }
        }
    }

    fn open_brace(&mut self, span: Span) {
        match self.pending.take() {
            Some(pending) => self.open_pending(pending, span),
            None => self.diagnostics.push(
                Diagnostic::error(
                    "copa::unbalanced",
                    "`{` does not open a pose or a constraint",
                    span,
                    "unexpected `{`",
                )
                .with_help("a block starts with `pose name {` or `constraint name(...) {`"),
            ),
        }
    }

    fn open_pending(&mut self, pending: Pending, span: Span) {
        match pending {
            Pending::Broken => {
                self.open = Some(Open::Broken {
                    body: Vec::new(),
                    brace: span,
                })
            }
            Pending::Pose { name, span: head } => {
                self.open = Some(Open::Pose {
                    name,
                    start: head.start,
                    body: Vec::new(),
                    brace: span,
                });
            }
            Pending::Def {
                doc,
                name,
                params,
                span: head,
            } => {
                self.open = Some(Open::Def {
                    doc,
                    name,
                    params,
                    start: head.start,
                    body: Vec::new(),
                    brace: span,
                });
            }
        }
    }

    fn close_brace(&mut self, span: Span) {
        if let Some(pending) = self.pending.take() {
            self.report_missing_brace(&pending);
            self.open_pending(pending, span.start..span.start);
        }
        match self.open.take() {
            Some(open) => self.close_block(open, span.end),
            None => self.diagnostics.push(
                Diagnostic::error(
                    "copa::unbalanced",
                    "`}` closes nothing",
                    span,
                    "no open block",
                )
                .with_help("remove it, or add the `pose name {` it belongs to"),
            ),
        }
    }

    fn close_block(&mut self, open: Open, end: usize) {
        self.quiet_block = false;
        match open {
            Open::Broken { .. } => {}
            Open::Pose {
                name, start, body, ..
            } => {
                let span = start..end;
                self.push_item(
                    ItemKind::Pose(PoseBlock {
                        name,
                        body,
                        span: span.clone(),
                    }),
                    span,
                    self.blank_before(start),
                );
            }
            Open::Def {
                doc,
                name,
                params,
                start,
                body,
                ..
            } => {
                let span = start..end;
                self.push_item(
                    ItemKind::Def(Definition {
                        doc,
                        name,
                        params,
                        body: DefBody::Constraint(body),
                        span: span.clone(),
                    }),
                    span,
                    self.blank_before(start),
                );
            }
        }
    }

    fn blank_before(&self, start: usize) -> bool {
        let prev_end = self.items.last().map_or(0, |i| i.span.end);
        !self.items.is_empty() && blank_between(self.source, prev_end, start)
    }

    fn comment(&mut self, span: Span, text: String, doc: bool, own_line: bool, blank: bool) {
        if !own_line {
            // A trailing comment belongs to the last statement.
            let target = match &mut self.open {
                Some(Open::Pose { body, .. })
                | Some(Open::Def { body, .. })
                | Some(Open::Broken { body, .. })
                    if body.last().is_some_and(|b| b.span.end <= span.start) =>
                {
                    body.last_mut().map(|b| &mut b.trailing_comment)
                }
                // After `{` of a block: the first line of its body.
                Some(_) => None,
                None => self.items.last_mut().map(|i| &mut i.trailing_comment),
            };
            if let Some(slot) = target {
                if slot.is_none() {
                    *slot = Some(text);
                    return;
                }
            }
        }
        match &mut self.open {
            Some(Open::Pose { body, .. })
            | Some(Open::Def { body, .. })
            | Some(Open::Broken { body, .. }) => body.push(BodyItem {
                kind: BodyKind::Comment(text),
                span,
                blank_before: blank && !body.is_empty(),
                trailing_comment: None,
            }),
            None => {
                if doc {
                    self.docs.push(text.clone());
                }
                self.push_item(ItemKind::Comment { text, doc }, span, blank);
            }
        }
    }

    fn unbalanced(&mut self, message: String, span: Span, label: &str, help: String) {
        self.diagnostics
            .push(Diagnostic::error("copa::unbalanced", message, span, label).with_help(help));
    }

    fn report_missing_brace(&mut self, pending: &Pending) {
        if self.quiet_block {
            return;
        }
        let (span, what) = match pending {
            Pending::Broken => return,
            Pending::Pose { span, .. } => (span.clone(), "pose"),
            Pending::Def { span, .. } => (span.clone(), "constraint"),
        };
        let help = format!("write `{}` {{ ... }}", &self.source[span.clone()]);
        self.unbalanced(
            format!("this {what} has no `{{`"),
            span.end..span.end,
            "expected `{` here",
            help,
        );
    }

    fn unclosed(&mut self, open: &Open, why: &str, at: usize) {
        if self.quiet_block {
            return;
        }
        let (brace, what) = match open {
            Open::Broken { brace, .. } => (brace.clone(), "block"),
            Open::Pose { brace, .. } => (brace.clone(), "pose block"),
            Open::Def { brace, .. } => (brace.clone(), "constraint definition"),
        };
        self.unbalanced(
            format!("this {what} is never closed"),
            brace,
            "opened here",
            "add `}` at the end of the block".into(),
        );
        if let Some(d) = self.diagnostics.last_mut() {
            d.labels.push(crate::diag::Label {
                span: at..at,
                message: why.to_string(),
            });
        }
    }

    fn finish(&mut self) {
        let end = self.source.len();
        if let Some(pending) = self.pending.take() {
            self.report_missing_brace(&pending);
            self.open_pending(pending, end..end);
            if let Some(open) = self.open.take() {
                self.close_block(open, end);
            }
            return;
        }
        if let Some(open) = self.open.take() {
            self.unclosed(&open, "the text ends here (truncated?)", end);
            self.close_block(open, end);
        }
    }
}
