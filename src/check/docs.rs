//! The stdlib reference, generated from the stdlib's own `///` docs.
//!
//! `copac doc stdlib` prints [`stdlib_reference`]; docs/language.md embeds
//! the same text between markers, and a test fails if the two differ, so the
//! reference and the library never drift. The text is also meant to be
//! pasted into a model's prompt.

use super::defs::stdlib;
use super::elab::PRIMITIVES;
use super::scope::PART_VIEWS;
use super::signatures::DefKind;
use std::fmt::Write;

/// `(signature, doc)` of every stdlib constraint and function, in file order.
pub fn stdlib_docs() -> Vec<(String, String)> {
    stdlib()
        .defs
        .list
        .iter()
        .map(|d| (d.signature(), d.doc.clone()))
        .collect()
}

/// The actions a pose can be followed by (built into the language).
pub const ACTIONS: &[(&str, &str)] = &[
    ("then move down 7 cm", "Translate the gripper along a world axis: up/down are ±z (the paper's \"Move vertically down x cm\"), left/right are ±y."),
    ("then move forward 2 cm", "Translate along the gripper's approach axis (the paper's \"Move forward x cm\"); `backward` (or `back`) is the reverse."),
    ("then move 5 cm along world.x", "Translate along any world or gripper axis: world.x/y/z/up/down, gripper.approach/closing/normal; `-world.x` reverses."),
    ("then rotate 180 deg", "Turn the end effector about its approach axis (Panda joint 7), right-handed; negative turns the other way (the paper's \"End-effector rotates 180 degrees\")."),
    ("then open gripper", "Open the gripper (the paper's \"Open the gripper\"): releases what is held."),
    ("then close gripper", "Close the gripper."),
];

/// The stdlib reference as markdown.
pub fn stdlib_reference() -> String {
    let mut out = String::new();
    let lib = stdlib();
    out.push_str(
        "### Constraints\n\nUse as `require NAME(...)` or `prefer NAME(...) weight W`.\n\n",
    );
    for d in &lib.defs.list {
        if matches!(d.kind, DefKind::Constraint(_)) {
            let _ = writeln!(out, "- `{}`: {}", d.signature(), d.doc);
        }
    }
    out.push_str("\n### Functions\n\nValues to compare: `require distance(a, b) <= 2 cm`.\n\n");
    for d in &lib.defs.list {
        if matches!(d.kind, DefKind::Function { .. }) {
            let _ = writeln!(out, "- `{}`: {}", d.signature(), d.doc);
        }
    }
    out.push_str("\n### Primitive functions\n\n");
    for (_, _, sig, doc) in PRIMITIVES {
        let _ = writeln!(out, "- `{sig}`: {doc}");
    }
    out.push_str("\n### Scene elements\n\n");
    for (view, kind, doc) in PART_VIEWS {
        let of = match kind {
            Some(k) => format!(" ({} only)", k.name()),
            None => String::new(),
        };
        let _ = writeln!(out, "- `object.part.{view}`{of}: {doc}.");
    }
    out.push_str(
        "- `#3`, `#3.head`, ...: a part by the mark number shown in the image, with the same views.\n\
         - `table` (a plane), `table.normal` (up), `table.point` (a point on the table top).\n\
         - `world.x`, `world.y`, `world.z` (base frame: x away from the robot, y to its left, z up), \
         `world.up` (= `world.z`), `world.down` (= `-world.z`), `world.origin` (the base frame origin, a point).\n\
         - `gripper.approach` (from the hand towards the fingertips), `gripper.closing` (the direction the \
         fingers close along), `gripper.normal` (approach × closing), `gripper.tcp` (the point between the \
         fingertips). These always move.\n",
    );
    out.push_str(
        "\n### Actions\n\nAfter a pose block, in order; the next `pose` is the next target.\n\n",
    );
    for (form, doc) in ACTIONS {
        let _ = writeln!(out, "- `{form}`: {doc}");
    }
    out
}
