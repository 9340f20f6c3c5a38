//! Whole programs: version, task, grasps, poses, actions, rigidity.
//!
//! Items are checked in order. Each `grasp` starts a [`hir::Step`]; the poses
//! after it belong to it, and `then` actions belong to the pose just closed.
//! Rigidity: a relation in which nothing moves with the gripper (no element
//! of the grasped object, no gripper axis) can never be satisfied by moving
//! the gripper, and is an error. With marks and no scene it cannot be told,
//! and is accepted.

use super::cx::{Cx, Held, Motion};
use super::defs::{add_definition, stdlib};
use super::elab::a;
use super::hir::{self, Action, Constraint, GripperAxis, PartRef, Pose, Step, Ty};
use super::relate::Rel;
use super::signatures::Defs;
use super::types::ty_name;
use crate::diag::{Diagnostic, Severity, Span};
use crate::scene::model::Scene;
use crate::syntax::ast::{self, ExprKind, ItemKind};
use crate::syntax::suggest;

/// Direction words of `move WORD distance`.
pub const MOVE_WORDS: &[&str] = &["up", "down", "left", "right", "forward", "backward", "back"];

/// Checks a parsed file. `parse_failed` suppresses "missing ..." errors that
/// a statement dropped by the parser would cause.
pub fn check_file(
    file: &ast::File,
    source: &str,
    scene: Option<&Scene>,
    parse_failed: bool,
) -> (Option<hir::Program>, Vec<Diagnostic>) {
    let mut diags = Vec::new();
    let mut user = Defs::with_parent(&stdlib().defs);
    for item in &file.items {
        if let ItemKind::Def(d) = &item.kind {
            add_definition(&mut user, d, source, scene, false, &mut diags);
        }
    }
    let mut cx = Cx::new(source, scene, &user);
    cx.diags = diags;
    cx.parse_failed = parse_failed;
    let mut version_seen = false;
    let mut task_seen = false;
    let mut first_statement = true;
    let mut steps: Vec<Step> = Vec::new();
    let mut missing_grasp_reported = false;
    let mut pose_names: Vec<String> = Vec::new();
    for item in &file.items {
        let is_first = first_statement && !matches!(item.kind, ItemKind::Comment { .. });
        if !matches!(item.kind, ItemKind::Comment { .. }) {
            first_statement = false;
        }
        match &item.kind {
            ItemKind::Version(v) => {
                if version_seen {
                    cx.error(
                        "copa::version",
                        "a second version line",
                        &item.span,
                        "again here",
                        Some("keep one `copa 1` at the top".into()),
                    );
                } else if !is_first {
                    cx.error(
                        "copa::version",
                        "the version line must come first",
                        &item.span,
                        "not first",
                        Some("move `copa 1` to the top".into()),
                    );
                } else if *v != 1 {
                    cx.error(
                        "copa::version",
                        format!("copa {v} is not supported"),
                        &item.span,
                        "unknown version",
                        Some("this copac reads `copa 1`".into()),
                    );
                }
                version_seen = true;
                cx.prog.version = *v;
            }
            ItemKind::Task(t) => {
                if task_seen {
                    cx.error(
                        "copa::task",
                        "a second task line",
                        &item.span,
                        "again here",
                        Some("keep one `task \"...\"`".into()),
                    );
                }
                if t.trim().is_empty() {
                    cx.report(
                        Diagnostic::warning(
                            "copa::task",
                            "the task is empty",
                            item.span.clone(),
                            "empty",
                        )
                        .with_help(
                            "write the instruction, e.g. `task \"Put the spoon into the cup\"`",
                        ),
                    );
                }
                task_seen = true;
                cx.prog.task = t.clone();
            }
            ItemKind::Grasp(r) => {
                if let Some(step) = cx.grasp(r, &item.span, steps.is_empty()) {
                    steps.push(step);
                }
            }
            ItemKind::Pose(p) => {
                if steps.is_empty() {
                    if !missing_grasp_reported && !parse_failed {
                        cx.error("copa::missing-grasp", "a pose before any `grasp`", &(p.span.start..p.span.start + 4), "nothing is grasped yet", Some("add `grasp object.part` (or `grasp #N`) before the first pose: rigidity follows from what is held".into()));
                    }
                    missing_grasp_reported = true;
                    cx.held = Held::Unknown;
                    steps.push(Step {
                        grasp: PartRef::Mark(0),
                        grasp_span: 0..0,
                        poses: Vec::new(),
                    });
                }
                let name = match &p.name {
                    Some(n) => {
                        if pose_names.contains(&n.name) {
                            cx.error(
                                "copa::duplicate",
                                format!("a second pose named `{}`", n.name),
                                &n.span,
                                "name used before",
                                Some("give each pose its own name".into()),
                            );
                        }
                        n.name.clone()
                    }
                    None => format!("pose_{}", pose_names.len() + 1),
                };
                pose_names.push(name.clone());
                let constraints = cx.pose_body(p);
                if let Some(step) = steps.last_mut() {
                    step.poses.push(Pose {
                        name,
                        constraints,
                        then: Vec::new(),
                        span: p.span.clone(),
                    });
                }
            }
            ItemKind::Then(action) => {
                let target = steps.last_mut().and_then(|s| s.poses.last_mut());
                match target {
                    None => {
                        if !parse_failed {
                            cx.error("copa::then", "`then` before any pose", &item.span, "no pose to follow", Some("actions run after a pose is reached: put `pose name { ... }` before it".into()));
                        }
                    }
                    Some(pose) => {
                        let mark = cx.prog.exprs.len();
                        let act = cx.action(action);
                        truncate(&mut cx, mark);
                        if let Some(act) = act {
                            pose.then.push(act);
                        }
                    }
                }
            }
            ItemKind::Def(_) | ItemKind::Comment { .. } => {}
        }
    }
    let end = source.len()..source.len();
    if !parse_failed {
        if !version_seen {
            cx.error(
                "copa::version",
                "the program has no version line",
                &(0..0),
                "expected `copa 1` here",
                Some("start the program with `copa 1`".into()),
            );
        }
        if steps.iter().all(|s| s.poses.is_empty()) {
            cx.error(
                "copa::no-pose",
                "the program has no pose",
                &end,
                "expected a pose block",
                Some("add `pose name { require ... }` after the grasp".into()),
            );
        }
        if steps.is_empty() && !missing_grasp_reported {
            cx.error(
                "copa::missing-grasp",
                "the program has no `grasp`",
                &end,
                "nothing is grasped",
                Some("add `grasp object.part` (or `grasp #N`) before the first pose".into()),
            );
        }
    }
    if !task_seen && !parse_failed {
        cx.report(
            Diagnostic::warning(
                "copa::task",
                "the program has no task line",
                0..0,
                "expected `task \"...\"`",
            )
            .with_help("add the instruction: `task \"Put the spoon into the cup\"`"),
        );
    }
    for s in &steps {
        if s.poses.is_empty() {
            cx.report(
                Diagnostic::warning(
                    "copa::unused-grasp",
                    format!("no pose follows `grasp {}`", s.grasp),
                    s.grasp_span.clone(),
                    "grasped but never moved",
                )
                .with_help("add a pose after it, or remove it"),
            );
        }
    }
    cx.prog.steps = steps;
    let diags = std::mem::take(&mut cx.diags);
    let ok = !diags.iter().any(|d| d.severity == Severity::Error);
    (ok.then_some(cx.prog), diags)
}

/// Drops nodes added while evaluating action constants.
fn truncate(cx: &mut Cx<'_>, len: usize) {
    cx.prog.exprs.truncate(len);
    cx.prog.types.truncate(len);
    cx.prog.expr_spans.truncate(len);
    cx.motion.truncate(len);
}

impl Cx<'_> {
    fn grasp(&mut self, r: &ast::PartRef, span: &Span, first: bool) -> Option<Step> {
        let (part, object) = match r {
            ast::PartRef::Path(ids) if ids.len() == 2 => {
                let pv = self.named_part(&ids[0], &ids[1]);
                let Some(pv) = pv else {
                    self.held = Held::Unknown;
                    return Some(Step {
                        grasp: PartRef::Mark(0),
                        grasp_span: span.clone(),
                        poses: Vec::new(),
                    });
                };
                (pv.part, Some(ids[0].name.clone()))
            }
            ast::PartRef::Path(ids) => {
                let text: Vec<&str> = ids.iter().map(|i| i.name.as_str()).collect();
                let help = match ids.first() {
                    Some(o) if ids.len() > 2 => {
                        format!("name the part only: `grasp {}.{}`", o.name, ids[1].name)
                    }
                    _ => "name object and part: `grasp spoon.handle`, or a mark: `grasp #3`".into(),
                };
                self.error(
                    "copa::grasp",
                    format!("`{}` is not a part", text.join(".")),
                    span,
                    "expected `object.part`",
                    Some(help),
                );
                self.held = Held::Unknown;
                return Some(Step {
                    grasp: PartRef::Mark(0),
                    grasp_span: span.clone(),
                    poses: Vec::new(),
                });
            }
            ast::PartRef::Mark {
                number,
                span: mspan,
            } => {
                let object = self
                    .scene
                    .and_then(|s| s.part_by_mark(*number))
                    .map(|l| l.object.name.clone());
                if self.mark_part(*number, mspan).is_none() {
                    self.held = Held::Unknown;
                }
                (PartRef::Mark(*number), object)
            }
        };
        self.held = match &object {
            Some(o) => Held::Object(o.clone()),
            None => Held::Unknown,
        };
        if let (true, Some(held), Some(o)) =
            (first, self.scene.and_then(|s| s.held.as_ref()), &object)
        {
            if &held.object != o {
                self.report(
                    Diagnostic::warning(
                        "copa::grasp",
                        format!("the scene holds `{}.{}`, not `{o}`", held.object, held.part),
                        span.clone(),
                        "differs from the scene",
                    )
                    .with_help(
                        "the scene's object positions assume what it holds; check the grasp",
                    ),
                );
            }
        }
        Some(Step {
            grasp: part,
            grasp_span: span.clone(),
            poses: Vec::new(),
        })
    }

    fn pose_body(&mut self, p: &ast::PoseBlock) -> Vec<usize> {
        let mut out = Vec::new();
        let mut any = false;
        for b in &p.body {
            let ast::BodyKind::Constraint(c) = &b.kind else {
                continue;
            };
            any = true;
            let rels = self.relations(c, &[], hir::Strength::Hard);
            if rels.is_empty() {
                continue;
            }
            if rels.iter().any(|r| r.motion == Motion::Static) {
                self.static_error(c);
                continue;
            }
            let (_, text) = self.relation_text(c);
            let many = rels.len() > 1;
            for (
                i,
                Rel {
                    strength, relation, ..
                },
            ) in rels.into_iter().enumerate()
            {
                let label = if many {
                    format!("{text}[{i}]")
                } else {
                    text.clone()
                };
                out.push(self.prog.constraints.len());
                self.prog.constraints.push(Constraint {
                    strength,
                    relation,
                    label,
                    span: c.span.clone(),
                });
            }
        }
        if !any && !self.parse_failed {
            let span = p
                .name
                .as_ref()
                .map_or(p.span.start..p.span.start + 4, |n| n.span.clone());
            self.error(
                "copa::empty",
                "this pose has no constraints",
                &span,
                "empty pose",
                Some("add `require ...` lines inside the braces".into()),
            );
        }
        out
    }

    fn static_error(&mut self, c: &ast::ConstraintStmt) {
        let held = match &self.held {
            Held::Object(o) => format!("the gripper holds `{o}`; constrain one of its parts (e.g. `{o}.<part>.head`), or a gripper axis"),
            _ => "constrain a part of the grasped object, or a gripper axis".into(),
        };
        self.error("copa::static", "nothing in this constraint moves with the gripper", &c.span, "only static elements", Some(format!("moving the gripper cannot change it: {held}; everything else (and `initial(...)`) stays where it is")));
    }

    fn action(&mut self, a_: &ast::Action) -> Option<Action> {
        match a_ {
            ast::Action::MoveWord { word, distance } => {
                let d = self.constant_of(distance, Ty::Length, "7 cm")?;
                let act = match word.name.as_str() {
                    "up" => Action::MoveWorld {
                        direction: [0.0, 0.0, 1.0],
                        distance: d,
                    },
                    "down" => Action::MoveWorld {
                        direction: [0.0, 0.0, -1.0],
                        distance: d,
                    },
                    "left" => Action::MoveWorld {
                        direction: [0.0, 1.0, 0.0],
                        distance: d,
                    },
                    "right" => Action::MoveWorld {
                        direction: [0.0, -1.0, 0.0],
                        distance: d,
                    },
                    "forward" => Action::MoveGripper {
                        axis: GripperAxis::Approach,
                        sign: 1.0,
                        distance: d,
                    },
                    "backward" | "back" => Action::MoveGripper {
                        axis: GripperAxis::Approach,
                        sign: -1.0,
                        distance: d,
                    },
                    other => {
                        let help = match suggest(other, MOVE_WORDS.iter().copied()) {
                            Some(s) => format!("did you mean `{s}`? directions: up, down, left, right (world), forward, backward (gripper approach axis), or `move 5 cm along world.x`"),
                            None => "directions: up, down, left, right (world), forward, backward (gripper approach axis), or `move 5 cm along world.x`".into(),
                        };
                        self.error(
                            "copa::action",
                            format!("unknown direction `{other}`"),
                            &word.span,
                            "not a direction",
                            Some(help),
                        );
                        return None;
                    }
                };
                Some(act)
            }
            ast::Action::MoveAlong { distance, axis } => {
                let d = self.constant_of(distance, Ty::Length, "5 cm");
                let axis = self.action_axis(axis);
                let (d, (kind, sign)) = (d?, axis?);
                Some(match kind {
                    AxisKind::World(v) => Action::MoveWorld {
                        direction: v.map(|x| x * sign),
                        distance: d,
                    },
                    AxisKind::Gripper(g) => Action::MoveGripper {
                        axis: g,
                        sign,
                        distance: d,
                    },
                })
            }
            ast::Action::Rotate { angle } => self
                .constant_of(angle, Ty::Angle, "180 deg")
                .map(|angle| Action::Rotate { angle }),
            ast::Action::Open => Some(Action::Open),
            ast::Action::Close => Some(Action::Close),
        }
    }

    /// A fixed number of the given type (an action's distance or angle).
    fn constant_of(&mut self, e: &ast::Expr, want: Ty, example: &str) -> Option<f64> {
        let id = self.value(e, &[])?;
        let have = self.ty(id);
        if have != want {
            let help = super::units::unitless_help(e, have, want)
                .unwrap_or_else(|| format!("write e.g. `{example}`"));
            self.error(
                "copa::type",
                format!("expected {}, found {}", a(ty_name(want)), a(ty_name(have))),
                &e.span,
                format!("expected {}", a(ty_name(want))),
                Some(help),
            );
            return None;
        }
        match self.constant(id) {
            Some(v) if v.is_finite() => Some(v),
            _ => {
                self.error(
                    "copa::action",
                    "an action needs a fixed amount",
                    &e.span,
                    "not a constant",
                    Some(format!("write a number with a unit, e.g. `{example}`")),
                );
                None
            }
        }
    }

    fn action_axis(&mut self, e: &ast::Expr) -> Option<(AxisKind, f64)> {
        let mut sign = 1.0;
        let mut inner = e;
        while let ExprKind::Neg(x) = &inner.kind {
            sign = -sign;
            inner = x;
        }
        let names: Option<Vec<&str>> = match &inner.kind {
            ExprKind::Path(ids) => Some(ids.iter().map(|i| i.name.as_str()).collect()),
            _ => None,
        };
        let kind = match names.as_deref() {
            Some(["world", "x"]) => Some(AxisKind::World([1.0, 0.0, 0.0])),
            Some(["world", "y"]) => Some(AxisKind::World([0.0, 1.0, 0.0])),
            Some(["world", "z" | "up"]) => Some(AxisKind::World([0.0, 0.0, 1.0])),
            Some(["world", "down"]) => Some(AxisKind::World([0.0, 0.0, -1.0])),
            Some(["gripper", "approach"]) => Some(AxisKind::Gripper(GripperAxis::Approach)),
            Some(["gripper", "closing"]) => Some(AxisKind::Gripper(GripperAxis::Closing)),
            Some(["gripper", "normal"]) => Some(AxisKind::Gripper(GripperAxis::Normal)),
            _ => None,
        };
        match kind {
            Some(k) => Some((k, sign)),
            None => {
                self.error("copa::action", "`move ... along` needs a world or gripper axis", &e.span, "not a fixed axis", Some("axes: world.x, world.y, world.z, world.up, world.down, gripper.approach, gripper.closing, gripper.normal (negate with `-`)".into()));
                None
            }
        }
    }
}

enum AxisKind {
    World([f64; 3]),
    Gripper(GripperAxis),
}
