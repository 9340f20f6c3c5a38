//! Program generation and repair (paper §Constraint generation, plus the
//! repair loop copac's checker and solver make possible).
//!
//! The model gets `prompts/constraint_generation.md` (language reference,
//! worked examples, the instruction, the grasped part and the list of
//! grounded parts) with the annotated parts image, and answers with
//! reasoning and a program (a ```` ```copa ```` fence, a bare program, or
//! CoPa's `<Start Constraint>` sentences; all read by [`crate::check::load`]).
//!
//! Repair, all in one conversation so the model sees what it wrote:
//! - an answer with errors gets the diagnostics back, rendered exactly as
//!   `copac check` prints them, up to `max` rounds ([`Conversation::accept`]);
//! - a program whose pose comes back unmet, infeasible or unreachable gets
//!   one round with the solver's report ([`solver_report`]): which
//!   constraint, by how much (mm or degrees), the conflicting set, the
//!   reachability rejections.
//!
//! Every answer, its extracted program and its diagnostics go to the
//! output folder as `rounds/<n>_answer.md`, `rounds/<n>_program.copa` and
//! `rounds/<n>_diagnostics.txt`.

use super::chat::{Message, Role};
use super::context::{Ctx, RoundKind, SessionError};
use super::grounding::Grounded;
use super::prompts;
use crate::check::{hir, load_with, LoadOptions};
use crate::diag::{has_errors, render_text};
use crate::pipeline::JobResult;
use crate::scene::model::Scene;
use crate::solve::{PoseStatus, ReportUnit};
use std::fmt::Write as _;

/// A program the checker accepted, with the answer it came from.
#[derive(Clone, Debug)]
pub struct Accepted {
    pub program: hir::Program,
    /// The model's whole answer (the program's spans point into it).
    pub answer: String,
    /// The copa text that was checked (extracted or imported).
    pub copa: String,
    /// Warnings, rendered (empty if none).
    pub warnings: String,
}

/// One generation conversation.
pub struct Conversation {
    messages: Vec<Message>,
    /// The latest answer, not yet judged.
    pending: String,
    grasp: String,
    /// Diagnostics rounds used so far.
    pub diagnostic_rounds: usize,
}

/// The filled generation prompt.
pub fn generation_prompt(
    task: &str,
    grounded: &Grounded,
    scene: &Scene,
) -> Result<String, SessionError> {
    let grasp = grounded.grasp.to_string();
    let parts = grounded.parts_list(scene);
    prompts::fill(
        prompts::GENERATION,
        &[
            ("task", task),
            ("grasp", &grasp),
            ("parts", &parts),
            ("examples", prompts::EXAMPLES.trim_end()),
        ],
    )
    .map_err(SessionError::Internal)
}

impl Conversation {
    /// Sends the generation prompt with the annotated image.
    pub fn start(
        cx: &mut Ctx,
        prompt: String,
        annotated_png: Vec<u8>,
        grasp: &str,
    ) -> Result<Conversation, SessionError> {
        let messages = vec![Message::with_image(prompt, annotated_png)];
        let reply = cx.ask("generate", messages.clone(), None)?;
        Ok(Conversation {
            messages,
            pending: reply.text,
            grasp: grasp.to_string(),
            diagnostic_rounds: 0,
        })
    }

    fn follow_up(&mut self, cx: &mut Ctx, stage: &str, text: String) -> Result<(), SessionError> {
        self.messages.push(Message::text(
            Role::Assistant,
            std::mem::take(&mut self.pending),
        ));
        self.messages.push(Message::text(Role::User, text));
        let reply = cx.ask(stage, self.messages.clone(), None)?;
        self.pending = reply.text;
        Ok(())
    }

    /// Checks the pending answer; on errors, sends the diagnostics back, up
    /// to `max` diagnostics rounds in all. The accepted program, or the
    /// last diagnostics as an error.
    pub fn accept(
        &mut self,
        cx: &mut Ctx,
        scene: &Scene,
        max: usize,
        kind: RoundKind,
    ) -> Result<Accepted, SessionError> {
        let mut kind = kind;
        loop {
            let n = cx.next_round();
            let name = format!("rounds/{n}_answer.md");
            let options = LoadOptions {
                grasp: Some(self.grasp.clone()),
            };
            let loaded = load_with(&name, &self.pending, Some(scene), &options);
            let rendered = render_text(&name, &loaded.source, &loaded.diagnostics);
            cx.file(&name, self.pending.as_bytes())?;
            cx.file(&format!("rounds/{n}_program.copa"), loaded.copa.as_bytes())?;
            if !loaded.diagnostics.is_empty() {
                cx.file(&format!("rounds/{n}_diagnostics.txt"), rendered.as_bytes())?;
            }
            let errors = loaded.diagnostics.iter().filter(|d| d.is_error()).count();
            let ok = !has_errors(&loaded.diagnostics);
            cx.record_round(kind, errors, ok);
            match loaded.program {
                Some(program) if ok => {
                    cx.progress(&format!(
                        "round {n} ({}): the program checks",
                        kind.as_str()
                    ));
                    return Ok(Accepted {
                        program,
                        answer: loaded.source,
                        copa: loaded.copa,
                        warnings: if loaded.diagnostics.is_empty() {
                            String::new()
                        } else {
                            rendered
                        },
                    });
                }
                _ => {
                    cx.progress(&format!(
                        "round {n} ({}): {errors} error(s) from the checker",
                        kind.as_str()
                    ));
                    if self.diagnostic_rounds >= max {
                        return Err(SessionError::Program {
                            rounds: n,
                            rendered,
                        });
                    }
                    self.diagnostic_rounds += 1;
                    let text = format!(
                        "copac check found these problems in your program:\n\n{}\n\
                         Fix exactly these problems and send the whole corrected program again, \
                         in one ```copa block.",
                        rendered.trim_end()
                    );
                    self.follow_up(cx, &format!("repair-{}", self.diagnostic_rounds), text)?;
                    kind = RoundKind::Diagnostics;
                }
            }
        }
    }

    /// Sends the solver's report back and waits for a corrected answer.
    pub fn report(
        &mut self,
        cx: &mut Ctx,
        accepted: &Accepted,
        report: String,
    ) -> Result<(), SessionError> {
        self.pending = accepted.answer.clone();
        let text = format!(
            "copac solved your program, but it cannot be carried out:\n\n{}\n\
             Change the constraints so that every pose can be met and reached, and send the whole \
             corrected program again, in one ```copa block.",
            report.trim_end()
        );
        self.follow_up(cx, "solver-report", text)
    }
}

/// The solver's report on every pose that is not solved: status, each
/// unmet constraint with its residual (mm or degrees), the conflicting set
/// of an infeasible pose, the rejections of an unreachable one. Empty when
/// every pose is solved.
pub fn solver_report(result: &JobResult, accepted: &Accepted) -> String {
    let mut out = String::new();
    for step in &result.steps {
        for p in step
            .solve
            .poses
            .iter()
            .filter(|p| p.status != PoseStatus::Solved)
        {
            let status = match p.status {
                PoseStatus::Infeasible => "infeasible: its hard constraints contradict each other",
                PoseStatus::Unreachable => "unreachable: the arm cannot reach any solution",
                _ => "unmet: not every `require` holds",
            };
            let _ = writeln!(out, "pose `{}` is {status}", p.name);
            for c in p.constraints.iter().filter(|c| !c.met) {
                let unit = match c.unit {
                    ReportUnit::Mm => "mm",
                    ReportUnit::Deg => "deg",
                };
                let _ = writeln!(
                    out,
                    "  - {} `{}` is off by {:.1} {unit} (tolerance {:.1} {unit})",
                    if c.hard { "require" } else { "prefer" },
                    c.label,
                    c.residual,
                    c.tolerance
                );
            }
            if !p.conflict.is_empty() {
                let names: Vec<String> = p
                    .conflict
                    .iter()
                    .filter_map(|i| p.constraints.iter().find(|c| c.index == *i))
                    .map(|c| format!("`{}`", c.label))
                    .collect();
                let _ = writeln!(
                    out,
                    "  these cannot all hold together: {}",
                    names.join(", ")
                );
            }
            for r in p.rejections.iter().take(4) {
                let _ = writeln!(out, "  - rejected: {r}");
            }
        }
        if !step.solve.diagnostics.is_empty() {
            let diags: Vec<_> = step
                .solve
                .diagnostics
                .iter()
                .filter(|d| d.is_error())
                .cloned()
                .collect();
            if !diags.is_empty() {
                out.push_str(&render_text("answer", &accepted.answer, &diags));
            }
        }
    }
    if result.steps.len() < accepted.program.steps.len() && out.is_empty() {
        out.push_str("a step of the program could not be carried out\n");
    }
    out
}
