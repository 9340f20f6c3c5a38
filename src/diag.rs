//! Diagnostics as plain data.
//!
//! Every phase reports problems as [`Diagnostic`] values: a code, a message,
//! labelled byte spans into one source text, and optional help. Nothing here
//! prints; rendering (miette's graphical report, or JSON for a model to read)
//! happens only at the CLI edge through [`render_text`] and [`to_json`].

use serde::Serialize;
use std::ops::Range;

/// A byte range into a source text.
pub type Span = Range<usize>;

/// How bad a diagnostic is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    Error,
    Warning,
    Note,
}

/// One labelled span: the `^^^` under the source with a short text.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Label {
    pub span: Span,
    pub message: String,
}

/// One problem found in one source text.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Diagnostic {
    pub severity: Severity,
    /// Stable machine-readable code, e.g. `copa::unknown-name`.
    pub code: String,
    /// One sentence saying what is wrong.
    pub message: String,
    /// Where: the first label is the primary one.
    pub labels: Vec<Label>,
    /// How to fix it: did-you-mean, the expected signature, and so on.
    pub help: Option<String>,
}

impl Diagnostic {
    /// An error with a primary label.
    pub fn error(
        code: &str,
        message: impl Into<String>,
        span: Span,
        label: impl Into<String>,
    ) -> Self {
        Diagnostic {
            severity: Severity::Error,
            code: code.to_string(),
            message: message.into(),
            labels: vec![Label {
                span,
                message: label.into(),
            }],
            help: None,
        }
    }

    /// A warning with a primary label.
    pub fn warning(
        code: &str,
        message: impl Into<String>,
        span: Span,
        label: impl Into<String>,
    ) -> Self {
        Diagnostic {
            severity: Severity::Warning,
            ..Self::error(code, message, span, label)
        }
    }

    /// Adds help text.
    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }

    /// Adds a secondary label.
    pub fn with_label(mut self, span: Span, message: impl Into<String>) -> Self {
        self.labels.push(Label {
            span,
            message: message.into(),
        });
        self
    }

    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }
}

/// True if any diagnostic is an error.
pub fn has_errors(diags: &[Diagnostic]) -> bool {
    diags.iter().any(Diagnostic::is_error)
}

/// 1-based line and column of a byte offset (columns count chars).
pub fn line_col(source: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(source.len());
    let mut line = 1;
    let mut col = 1;
    for (i, ch) in source.char_indices() {
        if i >= offset {
            break;
        }
        if ch == '\n' {
            line += 1;
            col = 1;
        } else {
            col += 1;
        }
    }
    (line, col)
}

/// Clamps a span to the source and to char boundaries so rendering never panics.
fn clamp_span(source: &str, span: &Span) -> Span {
    let mut start = span.start.min(source.len());
    let mut end = span.end.min(source.len()).max(start);
    while !source.is_char_boundary(start) {
        start -= 1;
    }
    while !source.is_char_boundary(end) {
        end += 1;
    }
    start..end
}

#[derive(Debug)]
struct MietteView {
    diag: Diagnostic,
    src: miette::NamedSource<String>,
    labels: Vec<miette::LabeledSpan>,
}

impl std::fmt::Display for MietteView {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.diag.message)
    }
}
impl std::error::Error for MietteView {}

impl miette::Diagnostic for MietteView {
    fn code<'a>(&'a self) -> Option<Box<dyn std::fmt::Display + 'a>> {
        Some(Box::new(&self.diag.code))
    }
    fn severity(&self) -> Option<miette::Severity> {
        Some(match self.diag.severity {
            Severity::Error => miette::Severity::Error,
            Severity::Warning => miette::Severity::Warning,
            Severity::Note => miette::Severity::Advice,
        })
    }
    fn help<'a>(&'a self) -> Option<Box<dyn std::fmt::Display + 'a>> {
        self.diag
            .help
            .as_ref()
            .map(|h| Box::new(h) as Box<dyn std::fmt::Display>)
    }
    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        Some(&self.src)
    }
    fn labels(&self) -> Option<Box<dyn Iterator<Item = miette::LabeledSpan> + '_>> {
        Some(Box::new(self.labels.iter().cloned()))
    }
}

/// Renders diagnostics with miette's graphical handler, without colour
/// (stable for snapshots and for pasting back into a model prompt).
pub fn render_text(source_name: &str, source: &str, diags: &[Diagnostic]) -> String {
    render_with(source_name, source, diags, false)
}

/// Like [`render_text`], with ANSI colour for a terminal.
pub fn render_color(source_name: &str, source: &str, diags: &[Diagnostic]) -> String {
    render_with(source_name, source, diags, true)
}

fn render_with(source_name: &str, source: &str, diags: &[Diagnostic], color: bool) -> String {
    let theme = if color {
        miette::GraphicalTheme::unicode()
    } else {
        miette::GraphicalTheme::unicode_nocolor()
    };
    let handler = miette::GraphicalReportHandler::new_themed(theme).with_width(100);
    let mut out = String::new();
    for d in diags {
        let labels = d
            .labels
            .iter()
            .map(|l| {
                let s = clamp_span(source, &l.span);
                miette::LabeledSpan::new(Some(l.message.clone()), s.start, s.len())
            })
            .collect();
        let view = MietteView {
            diag: d.clone(),
            src: miette::NamedSource::new(source_name, source.to_string()),
            labels,
        };
        let _ = handler.render_report(&mut out, &view);
    }
    out
}

/// A diagnostic with resolved line/column, as written by `--json`.
#[derive(Serialize)]
pub struct JsonDiagnostic<'a> {
    pub file: &'a str,
    pub line: usize,
    pub column: usize,
    #[serde(flatten)]
    pub diagnostic: &'a Diagnostic,
}

/// Diagnostics as a JSON array with line/column of each primary span.
pub fn to_json(source_name: &str, source: &str, diags: &[Diagnostic]) -> serde_json::Value {
    let items: Vec<_> = diags
        .iter()
        .map(|d| {
            let off = d.labels.first().map(|l| l.span.start).unwrap_or(0);
            let (line, column) = line_col(source, off);
            JsonDiagnostic {
                file: source_name,
                line,
                column,
                diagnostic: d,
            }
        })
        .collect();
    serde_json::to_value(items).unwrap_or(serde_json::Value::Null)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_counts_chars() {
        let s = "ab\ncé d";
        assert_eq!(line_col(s, 0), (1, 1));
        assert_eq!(line_col(s, 3), (2, 1));
        assert_eq!(line_col(s, 6), (2, 3));
    }

    #[test]
    fn rendering_survives_bad_spans() {
        let d = Diagnostic::error("copa::x", "bad", 2..400, "here");
        let out = render_text("f.copa", "é", &[d]);
        assert!(out.contains("bad"));
    }
}
