//! The checker: resolves names, checks types, units, arity and rigidity, and
//! produces the typed, span-free [`hir::Program`].
//!
//! Entry points other phases call:
//! - [`check`]: a copa program text (and optionally the scene) to a
//!   [`Checked`] program plus every diagnostic found, in one pass.
//! - [`load`]: anything a model may answer (a program, a chatty answer with a
//!   ```copa fence, or a CoPa-format response) to a [`Loaded`] program whose
//!   diagnostics point into the original text. `copac plan` uses this.
//! - [`stdlib_docs`] / [`stdlib_reference`]: the stdlib's own documentation.
//!
//! The work is split by concept: [`cx`] (state and values), [`scope`] (scene
//! names and views), [`elab`] (expressions and calls), [`relate`]
//! (constraints), [`program`] (statements, steps, actions, rigidity),
//! [`defs`] (stdlib and user definitions), [`types`] and [`units`].

mod args;
mod cx;
pub mod defs;
mod docs;
mod elab;
pub mod hir;
mod load;
mod program;
mod relate;
mod scope;
pub mod signatures;
pub mod types;
pub mod units;

pub use docs::{stdlib_docs, stdlib_reference};
pub use load::{load, load_with, LoadOptions, Loaded};

use crate::diag::{Diagnostic, Span};
use crate::scene::model::Scene;

/// The result of checking one program text.
#[derive(Clone, Debug)]
pub struct Checked {
    /// Some only when no diagnostic is an error.
    pub program: Option<hir::Program>,
    /// Every syntax and semantic diagnostic, in source order.
    pub diagnostics: Vec<Diagnostic>,
}

/// Checks a copa program.
///
/// Without a scene, names are checked for shape only (`object.part.view`)
/// and rigidity is inferred from the grasp statement's object name; with a
/// scene, every object, part and mark must exist and views must fit the part
/// kind. Never panics.
pub fn check(source: &str, scene: Option<&Scene>) -> Checked {
    let (file, mut diagnostics) = crate::syntax::parse(source);
    let parse_failed = crate::diag::has_errors(&diagnostics);
    let Some(file) = file else {
        diagnostics.push(
            Diagnostic::error("copa::empty", "the program is empty", 0..0, "nothing here")
                .with_help("a program starts with `copa 1`, a `task`, a `grasp` and a `pose`"),
        );
        return Checked {
            program: None,
            diagnostics,
        };
    };
    let (program, more) = program::check_file(&file, source, scene, parse_failed);
    diagnostics.extend(more);
    diagnostics.sort_by_key(|d| d.labels.first().map_or(0, |l| l.span.start));
    let program = if parse_failed { None } else { program };
    Checked {
        program,
        diagnostics,
    }
}

/// Rewrites every span of a diagnostic.
pub(crate) fn map_diagnostic(d: &mut Diagnostic, f: &impl Fn(&Span) -> Span) {
    for l in &mut d.labels {
        l.span = f(&l.span);
    }
}

/// Rewrites every span of a program.
pub(crate) fn map_program(p: &mut hir::Program, f: &impl Fn(&Span) -> Span) {
    for s in &mut p.expr_spans {
        *s = f(s);
    }
    for c in &mut p.constraints {
        c.span = f(&c.span);
    }
    for step in &mut p.steps {
        step.grasp_span = f(&step.grasp_span);
        for pose in &mut step.poses {
            pose.span = f(&pose.span);
        }
    }
}
