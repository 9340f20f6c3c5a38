//! From pest pairs of one statement to syntax-tree nodes.
//!
//! Each function takes the pair of one grammar rule (see grammar/copa.pest)
//! and the byte offset of the statement in the whole source, so every span in
//! the tree is relative to the whole text. The grammar guarantees the shape of
//! the pairs; where a pair is missing anyway the functions return `None`
//! rather than panicking, and the caller reports a generic syntax error.

use super::ast::*;
use super::Rule;
use crate::diag::{Diagnostic, Span};
use pest::iterators::{Pair, Pairs};

/// The children of a pair, in order, with one to look ahead.
type Stream<'i> = std::iter::Peekable<Pairs<'i, Rule>>;

/// Shared state while building one statement: the offset of the statement
/// in the file, and diagnostics found while building (e.g. `=` for `==`).
pub struct Builder<'d> {
    pub offset: usize,
    pub diagnostics: &'d mut Vec<Diagnostic>,
}

impl Builder<'_> {
    fn span(&self, pair: &Pair<'_, Rule>) -> Span {
        let s = pair.as_span();
        self.offset + s.start()..self.offset + s.end()
    }

    pub fn ident(&self, pair: Pair<'_, Rule>) -> Ident {
        // One look-up of the pair's ends for both the text and the span.
        let s = pair.as_span();
        Ident {
            name: s.as_str().to_string(),
            span: self.offset + s.start()..self.offset + s.end(),
        }
    }

    /// `number`: digits; a version or mark number must be a whole number.
    pub fn whole_number(&mut self, pair: Pair<'_, Rule>) -> Option<u32> {
        let text = pair.as_str();
        match text.parse::<u32>() {
            Ok(n) => Some(n),
            Err(_) => {
                self.diagnostics.push(
                    Diagnostic::error(
                        "copa::syntax",
                        format!("`{text}` is not a whole number"),
                        self.span(&pair),
                        "expected a whole number",
                    )
                    .with_help("write the version as `copa 1`"),
                );
                None
            }
        }
    }

    /// A number literal that fits in an f64.
    fn finite(&mut self, pair: &Pair<'_, Rule>) -> Option<f64> {
        // Only a literal with the Unicode minus needs a copy.
        let text = pair.as_str();
        let parsed = if text.contains('−') {
            text.replace('−', "-").parse::<f64>()
        } else {
            text.parse::<f64>()
        };
        match parsed {
            Ok(v) if v.is_finite() => Some(v),
            _ => {
                self.diagnostics.push(Diagnostic::error(
                    "copa::syntax",
                    format!("`{}` is too large a number", pair.as_str()),
                    self.span(pair),
                    "out of range",
                ));
                None
            }
        }
    }

    pub fn string(&self, pair: Pair<'_, Rule>) -> String {
        unescape(pair.into_inner().next().map(|p| p.as_str()).unwrap_or(""))
    }

    pub fn part_ref(&mut self, pair: Pair<'_, Rule>) -> Option<PartRef> {
        let mut parts = pair.into_inner();
        let inner = parts.next()?;
        match inner.as_rule() {
            Rule::mark => {
                let span = self.span(&inner);
                let mut parts = inner.into_inner();
                let number = self.whole_number(parts.next()?)?;
                if let Some(view) = parts.next() {
                    self.diagnostics.push(
                        Diagnostic::error(
                            "copa::syntax",
                            "a grasp names a part, not a point of it",
                            self.span(&view),
                            "remove this view",
                        )
                        .with_help(format!("write `grasp #{number}`")),
                    );
                }
                Some(PartRef::Mark { number, span })
            }
            // A path is its names (the rule is silent).
            _ => Some(PartRef::Path(
                std::iter::once(inner)
                    .chain(parts)
                    .map(|p| self.ident(p))
                    .collect(),
            )),
        }
    }

    pub fn expr(&mut self, pair: Pair<'_, Rule>) -> Option<Expr> {
        // expr = term (infix term)*: precedence climbing over a flat list
        // of operands and operators. Most expressions are one operand: no
        // lists are allocated for them.
        let mut inner = pair.into_inner().peekable();
        let first = self.operand(&mut inner)?;
        if inner.peek().is_none() {
            return Some(first);
        }
        let mut operands: Vec<Expr> = vec![first];
        let mut ops: Vec<BinOp> = Vec::new();
        while let Some(p) = inner.next() {
            if p.as_rule() != Rule::infix {
                return None;
            }
            ops.push(match p.as_str() {
                "+" => BinOp::Add,
                "-" | "−" => BinOp::Sub,
                "*" | "×" => BinOp::Mul,
                _ => BinOp::Div,
            });
            operands.push(self.operand(&mut inner)?);
        }
        climb(operands, ops)
    }

    /// The next operand of an `expr`: a `negated` or a primary.
    fn operand(&mut self, pairs: &mut Stream<'_>) -> Option<Expr> {
        let p = pairs.next()?;
        match p.as_rule() {
            Rule::negated => self.negated(p),
            _ => self.primary(p, pairs),
        }
    }

    /// `negated`: signs (`-` or `−`, perhaps spaced) before one operand; each
    /// sign negates everything after it, so the innermost is the last.
    fn negated(&mut self, pair: Pair<'_, Rule>) -> Option<Expr> {
        let start = pair.as_span().start();
        let text = pair.as_str();
        let mut inner = pair.into_inner().peekable();
        let operand = inner.next()?;
        let signs_end = operand.as_span().start() - start;
        let signs: Vec<usize> = text[..signs_end]
            .char_indices()
            .filter(|(_, c)| matches!(c, '-' | '−'))
            .map(|(i, _)| self.offset + start + i)
            .collect();
        let mut e = self.primary(operand, &mut inner)?;
        for sign in signs.into_iter().rev() {
            let span = sign..e.span.end;
            e = Expr {
                kind: ExprKind::Neg(Box::new(e)),
                span,
            };
        }
        Some(e)
    }

    /// A primary starting with `pair`; a name (path and call rules are
    /// silent) takes the names and the `args` after it from `rest`.
    fn primary(&mut self, pair: Pair<'_, Rule>, rest: &mut Stream<'_>) -> Option<Expr> {
        let span = self.span(&pair);
        let kind = match pair.as_rule() {
            Rule::quantity => {
                let mut inner = pair.into_inner();
                let number = inner.next()?;
                let value = self.finite(&number)?;
                let unit = inner.next().map(|u| self.ident(u));
                ExprKind::Number { value, unit }
            }
            Rule::vector_lit => {
                // The rule's span may end in skipped whitespace: trim it.
                let trimmed = pair.as_str().trim_end().len();
                let span = span.start..span.start + trimmed;
                let mut components = [0.0; 3];
                let mut unit = None;
                let mut k = 0;
                for p in pair.into_inner() {
                    if p.as_rule() == Rule::signed {
                        let v = self.finite(&p)?;
                        if let Some(slot) = components.get_mut(k) {
                            *slot = v;
                        }
                        k += 1;
                    } else {
                        unit = Some(self.ident(p));
                    }
                }
                return Some(Expr {
                    kind: ExprKind::Vector { components, unit },
                    span,
                });
            }
            Rule::ident => {
                let mut ids: Vec<Ident> = Vec::with_capacity(4);
                ids.push(self.ident(pair));
                while let Some(p) = rest.next_if(|p| p.as_rule() == Rule::ident) {
                    ids.push(self.ident(p));
                }
                let path_span = ids[0].span.start..ids[ids.len() - 1].span.end;
                let Some(args) = rest.next_if(|p| p.as_rule() == Rule::args) else {
                    return Some(Expr {
                        kind: ExprKind::Path(ids),
                        span: path_span,
                    });
                };
                let span = path_span.start..self.span(&args).end;
                if ids.len() != 1 {
                    self.diagnostics.push(
                        Diagnostic::error(
                            "copa::syntax",
                            "only a plain name can be called",
                            path_span,
                            "not a function name",
                        )
                        .with_help("write `f(x)`; views are written without parentheses: `spoon.handle.head`"),
                    );
                    return None;
                }
                let name = ids.into_iter().next()?;
                let mut out = Vec::new();
                for a in args.into_inner() {
                    let mut parts = a.into_inner();
                    let first = self.expr(parts.next()?)?;
                    match parts.next() {
                        None => out.push(Arg {
                            name: None,
                            value: first,
                        }),
                        Some(value) => {
                            let value = self.expr(value)?;
                            let ExprKind::Path(mut names) = first.kind else {
                                return self.bad_arg_name(first.span);
                            };
                            if names.len() != 1 {
                                return self.bad_arg_name(first.span);
                            }
                            out.push(Arg {
                                name: names.pop(),
                                value,
                            });
                        }
                    }
                }
                return Some(Expr {
                    kind: ExprKind::Call { name, args: out },
                    span,
                });
            }
            Rule::mark => {
                let mut inner = pair.into_inner();
                let number = self.whole_number(inner.next()?)?;
                let view = inner.next().map(|v| self.ident(v));
                ExprKind::Mark { number, view }
            }
            Rule::paren => {
                let inner = pair.into_inner().next()?;
                let mut e = self.expr(inner)?;
                e.span = span;
                return Some(e);
            }
            _ => return None,
        };
        Some(Expr { kind, span })
    }

    fn bad_arg_name<T>(&mut self, span: Span) -> Option<T> {
        self.diagnostics.push(
            Diagnostic::error(
                "copa::syntax",
                "an argument name is one word",
                span,
                "not an argument name",
            )
            .with_help("write `name: value`, e.g. `along: table.normal`"),
        );
        None
    }

    /// `relation`: the first expression and the comparisons after it.
    pub fn relation(&mut self, pair: Pair<'_, Rule>) -> Option<(Expr, Vec<(CmpOp, Expr)>)> {
        let mut inner = pair.into_inner();
        let first = self.expr(inner.next()?)?;
        let mut rest = Vec::new();
        while let Some(op) = inner.next() {
            let cmp = self.cmp_op(op);
            let rhs = self.expr(inner.next()?)?;
            rest.push((cmp, rhs));
        }
        Some((first, rest))
    }

    fn cmp_op(&mut self, pair: Pair<'_, Rule>) -> CmpOp {
        match pair.as_str() {
            "==" => CmpOp::Eq,
            "<=" | "≤" => CmpOp::Le,
            ">=" | "≥" => CmpOp::Ge,
            "<" => CmpOp::Lt,
            ">" => CmpOp::Gt,
            _ => {
                self.diagnostics.push(
                    Diagnostic::error(
                        "copa::syntax",
                        "`=` is not a comparison",
                        self.span(&pair),
                        "write `==` here",
                    )
                    .with_help("equality is `==`; bounds are `<=` and `>=`"),
                );
                CmpOp::Eq
            }
        }
    }

    pub fn action(&mut self, pair: Pair<'_, Rule>) -> Option<Action> {
        let inner = pair.into_inner().next()?;
        match inner.as_rule() {
            Rule::move_action => {
                let body = inner.into_inner().nth(1)?;
                let rule = body.as_rule();
                let mut parts = body.into_inner();
                if rule == Rule::move_along {
                    let distance = self.expr(parts.next()?)?;
                    let _kw = parts.next()?;
                    let axis = self.expr(parts.next()?)?;
                    Some(Action::MoveAlong { distance, axis })
                } else {
                    let word = self.ident(parts.next()?);
                    let distance = self.expr(parts.next()?)?;
                    Some(Action::MoveWord { word, distance })
                }
            }
            Rule::rotate_action => {
                let e = inner.into_inner().find(|p| p.as_rule() == Rule::expr)?;
                Some(Action::Rotate {
                    angle: self.expr(e)?,
                })
            }
            Rule::open_action => Some(Action::Open),
            Rule::close_action => Some(Action::Close),
            _ => None,
        }
    }

    pub fn params(&mut self, pair: Pair<'_, Rule>) -> Option<Vec<Param>> {
        let mut out = Vec::new();
        for p in pair.into_inner() {
            let mut parts = p.into_inner();
            let name = self.ident(parts.next()?);
            let ty = self.ident(parts.next()?);
            let default = match parts.next() {
                Some(e) => Some(self.expr(e)?),
                None => None,
            };
            out.push(Param { name, ty, default });
        }
        Some(out)
    }
}

/// The text of a string literal with its escapes resolved.
pub fn unescape(inner: &str) -> String {
    let mut out = String::with_capacity(inner.len());
    let mut chars = inner.chars();
    while let Some(c) = chars.next() {
        if c == '\\' {
            match chars.next() {
                Some('n') => out.push('\n'),
                Some('t') => out.push('\t'),
                Some(other) => out.push(other),
                None => {}
            }
        } else {
            out.push(c);
        }
    }
    out
}

/// Builds a left-associative tree from operands and the operators between them.
pub(super) fn climb(operands: Vec<Expr>, ops: Vec<BinOp>) -> Option<Expr> {
    let mut operands = operands.into_iter();
    let mut ops = ops.into_iter().peekable();
    let first = operands.next()?;
    climb_from(first, 0, &mut operands, &mut ops)
}

fn climb_from(
    mut lhs: Expr,
    min_prec: u8,
    operands: &mut impl Iterator<Item = Expr>,
    ops: &mut std::iter::Peekable<impl Iterator<Item = BinOp>>,
) -> Option<Expr> {
    while let Some(&op) = ops.peek() {
        if op.precedence() < min_prec {
            break;
        }
        ops.next();
        let mut rhs = operands.next()?;
        while let Some(&next) = ops.peek() {
            if next.precedence() > op.precedence() {
                rhs = climb_from(rhs, next.precedence(), operands, ops)?;
            } else {
                break;
            }
        }
        let span = lhs.span.start..rhs.span.end;
        lhs = Expr {
            kind: ExprKind::Binary {
                op,
                lhs: Box::new(lhs),
                rhs: Box::new(rhs),
            },
            span,
        };
    }
    Some(lhs)
}
