//! A hand-written recognizer for well-formed statements: the fast path.
//!
//! pest is the specification (grammar/copa.pest) and produces every syntax
//! error, but it costs about a microsecond per token. Most statements a model
//! writes are well formed, so each statement is first tried here: a direct
//! recursive-descent transcription of the same rules, building the same tree
//! with the same spans. On anything unusual (a syntax error, or a statement
//! the builder would warn about) it returns `None` and the pest path runs.
//! A property test checks that whenever this accepts a statement, the pest
//! path yields the identical tree.

use super::ast::*;
use crate::diag::Span;

/// A position in one statement.
struct Cur<'s> {
    s: &'s str,
    pos: usize,
    offset: usize,
}

fn ident_char(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_'
}

impl<'s> Cur<'s> {
    fn rest(&self) -> &'s str {
        self.s.get(self.pos..).unwrap_or("")
    }
    fn peek(&self) -> Option<u8> {
        self.s.as_bytes().get(self.pos).copied()
    }
    fn span(&self, start: usize, end: usize) -> Span {
        self.offset + start..self.offset + end
    }
    /// Implicit whitespace between tokens.
    fn ws(&mut self) {
        while matches!(self.peek(), Some(b' ' | b'\t' | b'\r' | b'\n')) {
            self.pos += 1;
        }
    }
    fn eat(&mut self, lit: &str) -> bool {
        if self.rest().starts_with(lit) {
            self.pos += lit.len();
            true
        } else {
            false
        }
    }
    /// A keyword: the word not followed by an identifier character.
    fn kw(&mut self, word: &str) -> bool {
        let r = self.rest();
        if r.starts_with(word) && !r.as_bytes().get(word.len()).is_some_and(|&c| ident_char(c)) {
            self.pos += word.len();
            true
        } else {
            false
        }
    }
    fn ident(&mut self) -> Option<Ident> {
        let b = self.rest().as_bytes();
        if !b
            .first()
            .is_some_and(|c| c.is_ascii_alphabetic() || *c == b'_')
        {
            return None;
        }
        let len = b.iter().take_while(|&&c| ident_char(c)).count();
        let start = self.pos;
        self.pos += len;
        Some(Ident {
            name: self.s[start..self.pos].to_string(),
            span: self.span(start, self.pos),
        })
    }
    fn digits(&mut self) -> usize {
        let n = self.rest().bytes().take_while(u8::is_ascii_digit).count();
        self.pos += n;
        n
    }
    /// `number`, returning its text.
    fn number(&mut self) -> Option<&'s str> {
        let start = self.pos;
        if self.digits() > 0 {
            if self.eat(".") {
                self.digits();
            }
        } else if self.eat(".") {
            if self.digits() == 0 {
                self.pos = start;
                return None;
            }
        } else {
            return None;
        }
        let before_exp = self.pos;
        if self.eat("e") || self.eat("E") {
            if !self.eat("+") {
                self.eat("-");
            }
            if self.digits() == 0 {
                self.pos = before_exp;
            }
        }
        Some(&self.s[start..self.pos])
    }
    /// `unit` at the current position (no leading whitespace).
    fn unit(&mut self) -> Option<Ident> {
        let start = self.pos;
        if self.eat("°") {
            return Some(Ident {
                name: "°".into(),
                span: self.span(start, self.pos),
            });
        }
        if self.kw("weight") || self.kw("along") {
            self.pos = start;
            return None;
        }
        let len = self
            .rest()
            .bytes()
            .take_while(u8::is_ascii_alphabetic)
            .count();
        let next = self.rest().as_bytes().get(len).copied();
        if len == 0 || next.is_some_and(|c| c.is_ascii_digit() || c == b'_') {
            return None;
        }
        self.pos += len;
        Some(Ident {
            name: self.s[start..self.pos].to_string(),
            span: self.span(start, self.pos),
        })
    }
    /// A unit after `skip`, or nothing (and the position unchanged).
    fn optional_unit(&mut self, skip: impl Fn(&mut Self)) -> Option<Ident> {
        let save = self.pos;
        skip(self);
        let unit = self.unit();
        if unit.is_none() {
            self.pos = save;
        }
        unit
    }

    fn end(&mut self) -> bool {
        self.ws();
        self.pos == self.s.len()
    }
}

fn finite(text: &str) -> Option<f64> {
    let value = if text.contains('−') {
        text.replace('−', "-").parse::<f64>()
    } else {
        text.parse::<f64>()
    };
    value.ok().filter(|v| v.is_finite())
}

fn expr(c: &mut Cur<'_>) -> Option<Expr> {
    let first = negated(c)?;
    // Most expressions are one operand: no lists needed.
    let save = c.pos;
    c.ws();
    let more = matches!(c.peek(), Some(b'+' | b'-' | b'*' | b'/'))
        || c.rest().starts_with(['−', '×', '÷']);
    c.pos = save;
    if !more {
        return Some(first);
    }
    let mut operands = vec![first];
    let mut ops = Vec::new();
    loop {
        let save = c.pos;
        c.ws();
        let op = if c.eat("+") {
            BinOp::Add
        } else if c.eat("-") || c.eat("−") {
            BinOp::Sub
        } else if c.eat("*") || c.eat("×") {
            BinOp::Mul
        } else if c.eat("/") || c.eat("÷") {
            BinOp::Div
        } else {
            c.pos = save;
            break;
        };
        c.ws();
        match negated(c) {
            Some(e) => {
                ops.push(op);
                operands.push(e);
            }
            None => {
                c.pos = save;
                break;
            }
        }
    }
    super::build::climb(operands, ops)
}

/// `neg* primary`.
fn negated(c: &mut Cur<'_>) -> Option<Expr> {
    let start = c.pos;
    if c.eat("-") || c.eat("−") {
        c.ws();
        let inner = negated(c);
        let Some(inner) = inner else {
            c.pos = start;
            return None;
        };
        return Some(Expr {
            span: c.span(start, 0).start..inner.span.end,
            kind: ExprKind::Neg(Box::new(inner)),
        });
    }
    primary(c)
}

fn primary(c: &mut Cur<'_>) -> Option<Expr> {
    let start = c.pos;
    match c.peek()? {
        b'0'..=b'9' | b'.' => {
            let text = c.number()?;
            let value = finite(text)?;
            // `quantity` allows only spaces before its unit.
            let unit = c.optional_unit(|c| {
                while c.peek() == Some(b' ') {
                    c.pos += 1;
                }
            });
            Some(Expr {
                kind: ExprKind::Number { value, unit },
                span: c.span(start, c.pos),
            })
        }
        b'#' => {
            c.pos += 1;
            let ds = c.pos;
            if c.digits() == 0 {
                return None;
            }
            let number: u32 = c.s[ds..c.pos].parse().ok()?;
            let save = c.pos;
            let view = if c.eat(".") {
                let v = c.ident();
                if v.is_none() {
                    c.pos = save;
                }
                v
            } else {
                None
            };
            Some(Expr {
                kind: ExprKind::Mark { number, view },
                span: c.span(start, c.pos),
            })
        }
        b'[' => {
            c.pos += 1;
            let mut components = [0.0; 3];
            for (k, slot) in components.iter_mut().enumerate() {
                c.ws();
                let s = c.pos;
                if !(c.eat("-") || c.eat("−")) {
                    c.pos = s;
                }
                c.number()?;
                *slot = finite(&c.s[s..c.pos])?;
                c.ws();
                if !c.eat(if k < 2 { "," } else { "]" }) {
                    return None;
                }
            }
            let unit = c.optional_unit(Cur::ws);
            Some(Expr {
                kind: ExprKind::Vector { components, unit },
                span: c.span(start, c.pos),
            })
        }
        b'(' => {
            c.pos += 1;
            c.ws();
            let mut e = expr(c)?;
            c.ws();
            if !c.eat(")") {
                return None;
            }
            e.span = c.span(start, c.pos);
            Some(e)
        }
        _ => reference(c),
    }
}

/// `path args?`
fn reference(c: &mut Cur<'_>) -> Option<Expr> {
    let start = c.pos;
    let mut ids = Vec::with_capacity(3);
    ids.push(c.ident()?);
    loop {
        let save = c.pos;
        if !c.eat(".") {
            break;
        }
        match c.ident() {
            Some(i) => ids.push(i),
            None => {
                c.pos = save;
                break;
            }
        }
    }
    let path_end = c.pos;
    c.ws();
    if !c.eat("(") {
        c.pos = path_end;
        return Some(Expr {
            kind: ExprKind::Path(ids),
            span: c.span(start, path_end),
        });
    }
    // Calls of dotted names are diagnosed by the pest path.
    if ids.len() != 1 {
        return None;
    }
    let name = ids.pop()?;
    let mut args = Vec::with_capacity(4);
    c.ws();
    if !c.eat(")") {
        loop {
            let first = expr(c)?;
            c.ws();
            if c.eat(":") {
                c.ws();
                let value = expr(c)?;
                let ExprKind::Path(mut names) = first.kind else {
                    return None;
                };
                if names.len() != 1 {
                    return None;
                }
                args.push(Arg {
                    name: names.pop(),
                    value,
                });
                c.ws();
            } else {
                args.push(Arg {
                    name: None,
                    value: first,
                });
            }
            if c.eat(")") {
                break;
            }
            if !c.eat(",") {
                return None;
            }
            c.ws();
            if c.eat(")") {
                break;
            }
        }
    }
    Some(Expr {
        kind: ExprKind::Call { name, args },
        span: c.span(start, c.pos),
    })
}

fn cmp(c: &mut Cur<'_>) -> Option<CmpOp> {
    for (lit, op) in [
        ("==", CmpOp::Eq),
        ("<=", CmpOp::Le),
        (">=", CmpOp::Ge),
        ("≤", CmpOp::Le),
        ("≥", CmpOp::Ge),
        ("<", CmpOp::Lt),
        (">", CmpOp::Gt),
    ] {
        if c.eat(lit) {
            return Some(op);
        }
    }
    None
}

fn cur(text: &str, offset: usize) -> Cur<'_> {
    Cur {
        s: text,
        pos: 0,
        offset,
    }
}

/// The parts of a `require`/`prefer` statement: strength, first expression,
/// comparisons, weight.
pub type ConstraintParts = (StrengthKw, Expr, Vec<(CmpOp, Expr)>, Option<Expr>);

/// `require`/`prefer` statements.
pub fn constraint(text: &str, offset: usize) -> Option<ConstraintParts> {
    let mut c = cur(text, offset);
    let strength = if c.kw("require") {
        StrengthKw::Require
    } else if c.kw("prefer") {
        StrengthKw::Prefer
    } else {
        return None;
    };
    c.ws();
    let first = expr(&mut c)?;
    let mut rest = Vec::new();
    loop {
        let save = c.pos;
        c.ws();
        if c.rest().starts_with('=') && !c.rest().starts_with("==") {
            return None; // `=`: the pest path reports it
        }
        let Some(op) = cmp(&mut c) else {
            c.pos = save;
            break;
        };
        c.ws();
        rest.push((op, expr(&mut c)?));
    }
    c.ws();
    let weight = if c.kw("weight") {
        c.ws();
        Some(expr(&mut c)?)
    } else {
        None
    };
    c.end().then_some((strength, first, rest, weight))
}

/// Top-level statements other than blocks' bodies.
pub fn statement(word: &str, text: &str, offset: usize) -> Option<Fast> {
    let mut c = cur(text, offset);
    if !c.kw(word) {
        return None;
    }
    c.ws();
    let out = match word {
        "copa" => {
            let n = c.number()?;
            Fast::Item(ItemKind::Version(n.parse().ok()?))
        }
        "task" => {
            if !c.eat("\"") {
                return None;
            }
            let start = c.pos;
            loop {
                match c.peek()? {
                    b'"' => break,
                    b'\n' => return None,
                    b'\\' => c.pos += 2,
                    _ => c.pos += c.rest().chars().next()?.len_utf8(),
                }
            }
            let inner = c.s.get(start..c.pos)?;
            c.pos += 1;
            Fast::Item(ItemKind::Task(super::build::unescape(inner)))
        }
        "grasp" => {
            let start = c.pos;
            if c.eat("#") {
                let ds = c.pos;
                if c.digits() == 0 || c.peek() == Some(b'.') {
                    return None;
                }
                let number = c.s[ds..c.pos].parse().ok()?;
                Fast::Item(ItemKind::Grasp(PartRef::Mark {
                    number,
                    span: c.span(start, c.pos),
                }))
            } else {
                let Expr {
                    kind: ExprKind::Path(ids),
                    ..
                } = reference(&mut c)?
                else {
                    return None;
                };
                Fast::Item(ItemKind::Grasp(PartRef::Path(ids)))
            }
        }
        "pose" => Fast::Pose(c.ident()),
        "then" => Fast::Item(ItemKind::Then(action(&mut c)?)),
        "constraint" => {
            let name = c.ident()?;
            c.ws();
            Fast::Def(name, params(&mut c)?)
        }
        "fn" => {
            let name = c.ident()?;
            c.ws();
            let ps = params(&mut c)?;
            c.ws();
            if !c.eat("->") {
                return None;
            }
            c.ws();
            let ret = c.ident()?;
            c.ws();
            if !c.eat("=") {
                return None;
            }
            c.ws();
            Fast::Fn(name, ps, ret, expr(&mut c)?)
        }
        _ => return None,
    };
    c.end().then_some(out)
}

/// What a fast-parsed top-level statement is.
pub enum Fast {
    Item(ItemKind),
    Pose(Option<Ident>),
    Def(Ident, Vec<Param>),
    Fn(Ident, Vec<Param>, Ident, Expr),
}

fn action(c: &mut Cur<'_>) -> Option<Action> {
    if c.kw("move") {
        c.ws();
        let start = c.pos;
        if let Some(distance) = expr(c) {
            c.ws();
            if c.kw("along") {
                c.ws();
                return Some(Action::MoveAlong {
                    distance,
                    axis: expr(c)?,
                });
            }
        }
        c.pos = start;
        let word = c.ident()?;
        c.ws();
        return Some(Action::MoveWord {
            word,
            distance: expr(c)?,
        });
    }
    if c.kw("rotate") {
        c.ws();
        if c.kw("gripper") {
            c.ws();
        }
        return Some(Action::Rotate { angle: expr(c)? });
    }
    let open = c.kw("open");
    if open || c.kw("close") {
        let save = c.pos;
        c.ws();
        if !c.kw("gripper") {
            c.pos = save;
        }
        return Some(if open { Action::Open } else { Action::Close });
    }
    None
}

fn params(c: &mut Cur<'_>) -> Option<Vec<Param>> {
    if !c.eat("(") {
        return None;
    }
    let mut out = Vec::new();
    c.ws();
    if c.eat(")") {
        return Some(out);
    }
    loop {
        let name = c.ident()?;
        c.ws();
        if !c.eat(":") {
            return None;
        }
        c.ws();
        let ty = c.ident()?;
        c.ws();
        let default = if c.eat("=") {
            c.ws();
            let e = expr(c)?;
            c.ws();
            Some(e)
        } else {
            None
        };
        out.push(Param { name, ty, default });
        if c.eat(")") {
            return Some(out);
        }
        if !c.eat(",") {
            return None;
        }
        c.ws();
        if c.eat(")") {
            return Some(out);
        }
    }
}
