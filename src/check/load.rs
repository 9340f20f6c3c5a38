//! Loading whatever a model answered: program, chatty answer, or CoPa response.
//!
//! Detection order: a ```copa fence (or a fence starting `copa N`) is
//! extracted; otherwise a text with `<Start Constraint>` blocks is imported
//! from CoPa's format; otherwise prose around a `copa N` program is stripped;
//! otherwise the text is the program. Every diagnostic points into the
//! original text: extraction shifts spans, import maps each generated line
//! back to its sentence.

use super::{check, map_diagnostic, map_program, Checked};
use crate::diag::{Diagnostic, Span};
use crate::scene::model::Scene;
use crate::syntax::{extract, import};

/// A loaded answer.
#[derive(Clone, Debug)]
pub struct Loaded {
    /// The text the diagnostics' spans (and the program's spans) refer to:
    /// the original answer.
    pub source: String,
    /// The copa program text actually checked (extracted or imported).
    pub copa: String,
    pub program: Option<super::hir::Program>,
    pub diagnostics: Vec<Diagnostic>,
}

/// Options for [`load_with`].
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// What is grasped, for a CoPa response (`spoon.handle` or `#3`);
    /// defaults to the scene's `held`.
    pub grasp: Option<String>,
}

/// Loads a program, a chatty/fenced answer, or a CoPa-format response.
/// `name` is only used in messages.
pub fn load(name: &str, text: &str, scene: Option<&Scene>) -> Loaded {
    load_with(name, text, scene, &LoadOptions::default())
}

/// [`load`] with options.
pub fn load_with(name: &str, text: &str, scene: Option<&Scene>, options: &LoadOptions) -> Loaded {
    let extraction = extract::extract(text);
    if !extraction.fenced && import::is_copa_response(text) {
        return load_response(name, text, scene, options);
    }
    let range = extraction.range.clone();
    let copa = text.get(range.clone()).unwrap_or("").to_string();
    let Checked {
        mut program,
        diagnostics: found,
    } = check(&copa, scene);
    let shift = |s: &Span| s.start + range.start..s.end + range.start;
    let mut diagnostics = extraction.diagnostics;
    for mut d in found {
        map_diagnostic(&mut d, &shift);
        diagnostics.push(d);
    }
    if let Some(p) = &mut program {
        map_program(p, &shift);
    }
    diagnostics.sort_by_key(|d| d.labels.first().map_or(0, |l| l.span.start));
    Loaded {
        source: text.to_string(),
        copa,
        program,
        diagnostics,
    }
}

fn load_response(name: &str, text: &str, scene: Option<&Scene>, options: &LoadOptions) -> Loaded {
    let grasp = options.grasp.clone().or_else(|| {
        scene
            .and_then(|s| s.held.as_ref())
            .map(|h| format!("{}.{}", h.object, h.part))
    });
    let imported = import::import_response(text, &import::ImportOptions { grasp, task: None });
    let no_grasp = imported
        .diagnostics
        .iter()
        .any(|d| d.code == import::NO_GRASP);
    let Checked {
        mut program,
        diagnostics: found,
    } = check(&imported.copa, scene);
    let mut diagnostics = imported.diagnostics.clone();
    for mut d in found {
        if no_grasp && d.code == "copa::missing-grasp" {
            continue;
        }
        let generated = d
            .labels
            .first()
            .and_then(|l| line_at(&imported.copa, l.span.start))
            .map(str::to_string);
        map_diagnostic(&mut d, &|s| imported.origin_of(s));
        if let Some(line) = generated {
            let note = format!(
                "(from `{name}`, this sentence was read as `{}`)",
                line.trim()
            );
            d.help = Some(match d.help.take() {
                Some(h) => format!("{h} {note}"),
                None => note,
            });
        }
        diagnostics.push(d);
    }
    let ok = !crate::diag::has_errors(&diagnostics);
    if let Some(p) = &mut program {
        map_program(p, &|s| imported.origin_of(s));
    }
    diagnostics.sort_by_key(|d| d.labels.first().map_or(0, |l| l.span.start));
    Loaded {
        source: text.to_string(),
        copa: imported.copa,
        program: if ok { program } else { None },
        diagnostics,
    }
}

fn line_at(text: &str, offset: usize) -> Option<&str> {
    let start = text.get(..offset)?.rfind('\n').map_or(0, |i| i + 1);
    let end = text[start..].find('\n').map_or(text.len(), |i| start + i);
    text.get(start..end)
}
