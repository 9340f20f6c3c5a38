//! Names of scene elements and their views.
//!
//! `spoon.handle` is a part; `spoon.handle.head` a point of it. With a scene,
//! object, part and mark names are checked against it (did-you-mean from the
//! scene's names) and the part kind decides which views exist. Without one,
//! any `object.part` is accepted and its kind is inferred from the views the
//! program uses, so `x.head` together with `x.normal` is still an error.

use super::cx::Motion;
use super::cx::{Cx, Kind, PartVal, PlaneVal, Val};
use super::hir::{DirView, Expr, GripperAxis, PartRef, PointAnchor, Ty, WorldAxis};
use crate::diag::Span;
use crate::syntax::ast::Ident;
use crate::syntax::suggest;

/// Views of a part, with the kind they need (None: both kinds).
pub const PART_VIEWS: &[(&str, Option<Kind>, &str)] = &[
    ("head", Some(Kind::Vector), "the labelled end (point)"),
    ("tail", Some(Kind::Vector), "the other end (point)"),
    ("dir", Some(Kind::Vector), "unit direction tail → head"),
    (
        "center",
        None,
        "center of a surface, midpoint of a vector (point)",
    ),
    ("normal", Some(Kind::Surface), "unit normal of a surface"),
    (
        "point",
        None,
        "head of a vector, center of a surface: the paper's \"Point A\"",
    ),
    (
        "axis",
        None,
        "dir of a vector, normal of a surface: the paper's \"Vector A\"",
    ),
];

pub const WORLD_VIEWS: &[&str] = &["x", "y", "z", "up", "down", "origin"];
pub const GRIPPER_VIEWS: &[&str] = &["approach", "closing", "normal", "tcp"];
pub const TABLE_VIEWS: &[&str] = &["normal", "point", "center"];

fn names<'n>(it: impl Iterator<Item = &'n str>) -> String {
    let v: Vec<String> = it.map(|s| format!("`{s}`")).collect();
    v.join(", ")
}

impl Cx<'_> {
    /// `object.part`, checked against the scene if there is one.
    pub fn named_part(&mut self, object: &Ident, part: &Ident) -> Option<PartVal> {
        let part_ref = PartRef::Named {
            object: object.name.clone(),
            part: part.name.clone(),
        };
        let Some(scene) = self.scene else {
            return Some(PartVal {
                part: part_ref,
                kind: None,
                motion: self.part_motion(Some(&object.name)),
            });
        };
        let Some(obj) = scene.object(&object.name) else {
            let help = match suggest(&object.name, scene.objects.iter().map(|o| o.name.as_str())) {
                Some(s) => format!(
                    "did you mean `{s}`? objects in the scene: {}",
                    names(scene.objects.iter().map(|o| o.name.as_str()))
                ),
                None => format!(
                    "objects in the scene: {}",
                    names(scene.objects.iter().map(|o| o.name.as_str()))
                ),
            };
            self.error(
                "copa::unknown-name",
                format!("there is no object `{}` in the scene", object.name),
                &object.span,
                "unknown object",
                Some(help),
            );
            return None;
        };
        let Some(p) = obj.part(&part.name) else {
            let parts = names(obj.parts.iter().map(|p| p.name.as_str()));
            let help = match suggest(&part.name, obj.parts.iter().map(|p| p.name.as_str())) {
                Some(s) => format!(
                    "did you mean `{}.{s}`? parts of `{}`: {parts}",
                    object.name, object.name
                ),
                None => format!("parts of `{}`: {parts}", object.name),
            };
            self.error(
                "copa::unknown-name",
                format!("`{}` has no part `{}`", object.name, part.name),
                &part.span,
                "unknown part",
                Some(help),
            );
            return None;
        };
        Some(PartVal {
            part: part_ref,
            kind: Some(Kind::of(&p.geometry)),
            motion: self.part_motion(Some(&object.name)),
        })
    }

    /// `#N`, resolved through the scene's part marks if there is a scene.
    pub fn mark_part(&mut self, number: u32, span: &Span) -> Option<PartVal> {
        let part = PartRef::Mark(number);
        let Some(scene) = self.scene else {
            return Some(PartVal {
                part,
                kind: None,
                motion: Motion::Unknown,
            });
        };
        match scene.part_by_mark(number) {
            Some(found) => Some(PartVal {
                part,
                kind: Some(Kind::of(&found.part.geometry)),
                motion: self.part_motion(Some(&found.object.name)),
            }),
            None => {
                let marks: Vec<String> = scene
                    .objects
                    .iter()
                    .flat_map(|o| {
                        o.parts.iter().filter_map(move |p| {
                            p.mark.map(|m| format!("#{m} ({}.{})", o.name, p.name))
                        })
                    })
                    .collect();
                let help = if marks.is_empty() {
                    "the scene has no part marks; name the part instead (`object.part`)".to_string()
                } else {
                    format!("marks in the scene: {}", marks.join(", "))
                };
                self.error(
                    "copa::unknown-name",
                    format!("no part has mark #{number}"),
                    span,
                    "unknown mark",
                    Some(help),
                );
                None
            }
        }
    }

    /// Checks (or, without a scene, infers) that a part is of `want` kind.
    pub fn require_kind(
        &mut self,
        pv: &PartVal,
        want: Kind,
        view: &'static str,
        span: &Span,
    ) -> bool {
        let (have, because) = match pv.kind {
            Some(k) => (Some(k), None),
            None => match self.kinds.get(&pv.part) {
                Some((k, v)) => (Some(*k), Some(*v)),
                None => {
                    self.kinds.insert(pv.part.clone(), (want, view));
                    (Some(want), None)
                }
            },
        };
        if have == Some(want) {
            return true;
        }
        let have = have.unwrap_or(want);
        let views = PART_VIEWS
            .iter()
            .filter(|(_, k, _)| k.is_none_or(|k| k == have))
            .map(|(n, _, _)| format!(".{n}"))
            .collect::<Vec<_>>()
            .join(" ");
        let msg = match because {
            Some(earlier) => format!(
                "`{}` is used as a {} (`.{earlier}`) and as a {} (`.{view}`)",
                pv.part,
                have.name(),
                want.name()
            ),
            None => format!(
                "`{}` is a {}; `.{view}` needs a {}",
                pv.part,
                have.name(),
                want.name()
            ),
        };
        self.error(
            "copa::wrong-view",
            msg,
            span,
            format!("`.{view}` is not a view of this part"),
            Some(format!("views of a {}: {views}", have.name())),
        );
        false
    }

    /// `part.view`.
    pub fn part_view(&mut self, pv: &PartVal, view: &Ident, span: &Span) -> Val {
        let known = pv
            .kind
            .or_else(|| self.kinds.get(&pv.part).map(|(k, _)| *k));
        let (expr, ty) = match view.name.as_str() {
            "head" | "tail" | "dir" => {
                let v: &'static str = match view.name.as_str() {
                    "head" => "head",
                    "tail" => "tail",
                    _ => "dir",
                };
                if !self.require_kind(pv, Kind::Vector, v, &view.span) {
                    return Val::Error;
                }
                match v {
                    "head" => (point(pv, PointAnchor::Head), Ty::Point),
                    "tail" => (point(pv, PointAnchor::Tail), Ty::Point),
                    _ => (dir(pv, DirView::Dir), Ty::Direction),
                }
            }
            "normal" => {
                if !self.require_kind(pv, Kind::Surface, "normal", &view.span) {
                    return Val::Error;
                }
                (dir(pv, DirView::Normal), Ty::Direction)
            }
            "center" => (point(pv, PointAnchor::Center), Ty::Point),
            "point" => match known {
                Some(Kind::Vector) => (point(pv, PointAnchor::Head), Ty::Point),
                Some(Kind::Surface) => (point(pv, PointAnchor::Center), Ty::Point),
                None => (point(pv, PointAnchor::Point), Ty::Point),
            },
            "axis" => match known {
                Some(Kind::Vector) => (dir(pv, DirView::Dir), Ty::Direction),
                Some(Kind::Surface) => (dir(pv, DirView::Normal), Ty::Direction),
                None => (dir(pv, DirView::Axis), Ty::Direction),
            },
            other => {
                let all = PART_VIEWS.iter().map(|(n, _, _)| *n);
                let alias = match other {
                    "tip" | "end" | "top" | "front" => {
                        Some("head` (a vector part's labelled end) or `.point")
                    }
                    "start" | "base" | "bottom" | "back" => Some("tail"),
                    "middle" | "centre" | "mid" | "midpoint" => Some("center"),
                    "direction" | "vector" | "orientation" | "line" => {
                        Some("dir` (a vector part) or `.axis")
                    }
                    "position" | "pos" | "location" => Some("point"),
                    "norm" | "normal_vector" | "up" => Some("normal` (a surface part) or `.axis"),
                    _ => None,
                };
                let help = match alias.or_else(|| suggest(other, all.clone())) {
                    Some(s) => format!("did you mean `.{s}`? views of a part: {}", names(all)),
                    None => format!("views of a part: {}", names(all)),
                };
                self.error(
                    "copa::wrong-view",
                    format!("`.{other}` is not a view of a part"),
                    &view.span,
                    "unknown view",
                    Some(help),
                );
                return Val::Error;
            }
        };
        Val::Expr(self.push(expr, ty, pv.motion, span))
    }

    /// `plane.view` for the table or a surface part bound to a plane parameter.
    pub fn plane_view(&mut self, plane: &PlaneVal, view: &Ident, span: &Span) -> Val {
        match plane {
            PlaneVal::Surface(pv) => {
                let as_part = match view.name.as_str() {
                    "point" | "center" => "center",
                    "normal" => "normal",
                    _ => "",
                };
                if as_part.is_empty() {
                    return self.unknown_view(&view.name, &view.span, "a plane", TABLE_VIEWS);
                }
                let id = Ident {
                    name: as_part.into(),
                    span: view.span.clone(),
                };
                self.part_view(pv, &id, span)
            }
            PlaneVal::Table => match view.name.as_str() {
                "normal" => {
                    Val::Expr(self.push(Expr::TableNormal, Ty::Direction, Motion::Static, span))
                }
                "point" | "center" => {
                    Val::Expr(self.push(Expr::TablePoint, Ty::Point, Motion::Static, span))
                }
                other => self.unknown_view(other, &view.span, "the table", TABLE_VIEWS),
            },
        }
    }

    pub fn world_view(&mut self, view: &Ident, span: &Span) -> Val {
        let axis = |a| Expr::WorldAxis(a);
        match view.name.as_str() {
            "x" => Val::Expr(self.push(axis(WorldAxis::X), Ty::Direction, Motion::Static, span)),
            "y" => Val::Expr(self.push(axis(WorldAxis::Y), Ty::Direction, Motion::Static, span)),
            "z" | "up" => {
                Val::Expr(self.push(axis(WorldAxis::Z), Ty::Direction, Motion::Static, span))
            }
            "down" => {
                let z = self.push(axis(WorldAxis::Z), Ty::Direction, Motion::Static, span);
                let e = Expr::Unary {
                    op: super::hir::UnaryOp::Neg,
                    arg: z,
                };
                Val::Expr(self.push(e, Ty::Direction, Motion::Static, span))
            }
            "origin" => Val::Expr(self.push(Expr::Vec3([0.0; 3]), Ty::Point, Motion::Static, span)),
            other => self.unknown_view(other, &view.span, "`world`", WORLD_VIEWS),
        }
    }

    pub fn gripper_view(&mut self, view: &Ident, span: &Span) -> Val {
        let (e, ty) = match view.name.as_str() {
            "approach" => (Expr::GripperAxis(GripperAxis::Approach), Ty::Direction),
            "closing" => (Expr::GripperAxis(GripperAxis::Closing), Ty::Direction),
            "normal" => (Expr::GripperAxis(GripperAxis::Normal), Ty::Direction),
            "tcp" => (Expr::GripperPoint, Ty::Point),
            other => return self.unknown_view(other, &view.span, "`gripper`", GRIPPER_VIEWS),
        };
        Val::Expr(self.push(e, ty, Motion::Moving, span))
    }

    fn unknown_view(&mut self, view: &str, span: &Span, of: &str, views: &[&str]) -> Val {
        let list = names(views.iter().copied());
        let help = match suggest(view, views.iter().copied()) {
            Some(s) => format!("did you mean `.{s}`? views of {of}: {list}"),
            None => format!("views of {of}: {list}"),
        };
        self.error(
            "copa::wrong-view",
            format!("`.{view}` is not a view of {of}"),
            span,
            "unknown view",
            Some(help),
        );
        Val::Error
    }
}

fn point(pv: &PartVal, anchor: PointAnchor) -> Expr {
    Expr::PartPoint {
        part: pv.part.clone(),
        anchor,
    }
}

fn dir(pv: &PartVal, view: DirView) -> Expr {
    Expr::PartDirection {
        part: pv.part.clone(),
        view,
    }
}
