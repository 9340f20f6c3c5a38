//! Programs by mark for `copac bench recordings --geometric`: the example
//! program of a task rewritten the way a model writes it after
//! Set-of-Mark, against a recording segmented geometrically.
//!
//! The model's part — reading the marked image and picking the mark of
//! "the hammer's handle" — is played by the ground truth: each
//! `object.part` of the program becomes the mark of the proposal that
//! overlaps that ground-truth part best, if one reaches IoU 0.6 (the
//! bench's matching threshold). Only this stand-in looks at ground truth;
//! the scene the job plans in is the geometric one.

use crate::perception::segment::score;
use crate::scene::model::Scene;
use crate::sensor::observation::Observation;

/// IoU a proposal needs to stand for a ground-truth part.
const PART_IOU: f64 = 0.6;

/// `program` with every `object.part` of the ground truth replaced by the
/// mark of its best proposal; an error names a part with no proposal.
pub fn with_marks(
    program: &str,
    truth: &Observation,
    seen: &Observation,
    scene: &Scene,
    min_pixels: usize,
) -> Result<String, String> {
    let truth_images: Vec<_> = truth
        .views
        .iter()
        .filter_map(|v| v.labels.as_ref())
        .collect();
    let seen_images: Vec<_> = seen
        .views
        .iter()
        .filter_map(|v| v.labels.as_ref())
        .collect();
    let scored = score::score(
        &truth_images,
        &truth.labels,
        &seen_images,
        &seen.labels,
        min_pixels,
    );
    let mut text = program.to_string();
    for e in truth.labels.entries.iter() {
        let Some(part) = &e.part else { continue };
        let name = format!("{}.{part}", e.object);
        if !mentions(&text, &name) {
            continue;
        }
        let m = scored.parts.iter().find(|m| m.name == name);
        let mark = m
            .filter(|m| m.iou >= PART_IOU)
            .and_then(|m| m.best)
            .and_then(|id| seen.labels.get(id))
            .and_then(|entry| scene.part(&entry.object, entry.part.as_deref()?))
            .and_then(|found| found.part.mark);
        let Some(mark) = mark else {
            let iou = m.map_or(0.0, |m| m.iou);
            return Err(format!(
                "no modeled part proposal for {name} (best IoU {iou:.2}, need {PART_IOU})"
            ));
        };
        text = replace_name(&text, &name, &format!("#{mark}"));
    }
    Ok(text)
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// Byte offsets of `name` as a whole dotted name (not inside a longer one).
fn occurrences(text: &str, name: &str) -> Vec<usize> {
    text.match_indices(name)
        .map(|(i, _)| i)
        .filter(|&i| {
            let before = text[..i].chars().next_back();
            let after = text[i + name.len()..].chars().next();
            !before.is_some_and(|c| is_ident(c) || c == '.' || c == '#')
                && !after.is_some_and(is_ident)
        })
        .collect()
}

fn mentions(text: &str, name: &str) -> bool {
    !occurrences(text, name).is_empty()
}

fn replace_name(text: &str, name: &str, with: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut last = 0;
    for i in occurrences(text, name) {
        out.push_str(&text[last..i]);
        out.push_str(with);
        last = i + name.len();
    }
    out.push_str(&text[last..]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_whole_names_are_replaced() {
        let t = "grasp spoon.handle\nrequire angle(spoon.handle.dir, x) // spoon.handles teaspoon.handle";
        assert_eq!(
            replace_name(t, "spoon.handle", "#3"),
            "grasp #3\nrequire angle(#3.dir, x) // spoon.handles teaspoon.handle"
        );
    }
}
