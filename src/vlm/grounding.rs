//! Coarse-to-fine Set-of-Mark grounding (paper §Grounding).
//!
//! - Coarse: the whole first-camera image with object marks
//!   ([`annotate::objects_image`]); the model names the object to grasp and
//!   the other task-relevant objects.
//! - Fine: a crop of each chosen object with its part marks
//!   ([`annotate::parts_image`]), [`GRASP_MARGIN`] (10%) around the object to
//!   grasp, [`TASK_MARGIN`] (20%) around task objects; the model picks the
//!   part to grasp and the task-relevant parts.
//! - `--no-coarse-to-fine` ([`ground_single`]): one fine-grained pass on the
//!   whole image with every part marked.
//!
//! Marks come from the recording's segmentation (docs/recordings.md). An
//! answer naming a mark that is not in the image, or naming none, gets one
//! corrective round ("mark 7 is not in the image; the marks are …"); a
//! second bad answer is a [`SessionError::Grounding`].

use super::answer::{read_pick, Pick};
use super::chat::{Message, Role};
use super::context::{Ctx, SessionError};
use super::prompts;
use crate::perception::annotate::{self, GRASP_MARGIN, TASK_MARGIN};
use crate::scene::model::{PartGeometry, Scene};
use crate::sensor::observation::Observation;

/// `object.part`, as names.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct PartName {
    pub object: String,
    pub part: String,
}

impl std::fmt::Display for PartName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}.{}", self.object, self.part)
    }
}

/// What grounding found: the part to grasp and every task-relevant part
/// (the grasped part first).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Grounded {
    pub grasp: PartName,
    pub parts: Vec<PartName>,
    /// The objects named by the coarse pass (grasped object first).
    pub objects: Vec<String>,
}

impl Grounded {
    /// The scene restricted to the grounded parts (for the annotated image
    /// and the parts list of the generation prompt).
    pub fn restrict(&self, scene: &Scene) -> Scene {
        let mut s = scene.clone();
        s.objects
            .retain(|o| self.parts.iter().any(|p| p.object == o.name));
        for o in &mut s.objects {
            let name = o.name.clone();
            o.parts.retain(|p| {
                self.parts
                    .iter()
                    .any(|g| g.object == name && g.part == p.name)
            });
        }
        s
    }

    /// `#N object.part (vector|surface)`, one line per grounded part.
    pub fn parts_list(&self, scene: &Scene) -> String {
        let mut out = String::new();
        for p in &self.parts {
            if let Some(l) = scene.part(&p.object, &p.part) {
                let kind = match l.part.geometry {
                    PartGeometry::Vector { .. } => "vector",
                    PartGeometry::Surface { .. } => "surface",
                };
                let mark = l.part.mark.map(|m| format!("#{m} ")).unwrap_or_default();
                out.push_str(&format!("    {mark}{p} ({kind})\n"));
            }
        }
        out
    }
}

fn marks_text(marks: &[u32]) -> String {
    marks
        .iter()
        .map(u32::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

/// What is wrong with a pick, if anything.
fn problem(
    pick: &Result<Pick, String>,
    valid: &[u32],
    need_grasp: bool,
    need_task: bool,
) -> Option<String> {
    let pick = match pick {
        Ok(p) => p,
        Err(why) => return Some(why.clone()),
    };
    if need_grasp && pick.grasp.is_none() {
        return Some("the answer names no mark to grasp".into());
    }
    if let Some(bad) = pick
        .grasp
        .iter()
        .chain(&pick.task)
        .find(|m| !valid.contains(m))
    {
        return Some(format!(
            "mark {bad} is not in the image; the marks drawn are {}",
            marks_text(valid)
        ));
    }
    if need_task && pick.task.is_empty() {
        return Some("the answer names no task-relevant mark".into());
    }
    None
}

/// Asks one grounding question with one image; one corrective round.
#[allow(clippy::too_many_arguments)]
fn ask_pick(
    cx: &mut Ctx,
    stage: &str,
    prompt: String,
    png: Vec<u8>,
    valid: &[u32],
    grasp_key: Option<&str>,
    task_key: &str,
    need_task: bool,
) -> Result<Pick, SessionError> {
    let schema = prompts::pick_schema(grasp_key, task_key);
    let mut messages = vec![Message::with_image(prompt, png)];
    let mut last_problem = String::new();
    for attempt in 0..2 {
        let stage = if attempt == 0 {
            stage.to_string()
        } else {
            format!("{stage}-again")
        };
        let reply = cx.ask(&stage, messages.clone(), Some(&schema))?;
        let pick = read_pick(&reply.text, grasp_key, task_key);
        match problem(&pick, valid, grasp_key.is_some(), need_task) {
            None => {
                let pick = pick.map_err(SessionError::Grounding)?;
                cx.progress(&format!(
                    "{stage}: picked {}{} (read as {})",
                    pick.grasp
                        .map(|g| format!("grasp {g}, "))
                        .unwrap_or_default(),
                    if pick.task.is_empty() {
                        "no other marks".to_string()
                    } else {
                        format!("task {}", marks_text(&pick.task))
                    },
                    pick.form
                ));
                return Ok(pick);
            }
            Some(why) => {
                cx.progress(&format!("{stage}: unusable answer: {why}"));
                last_problem = why.clone();
                messages.push(Message::text(Role::Assistant, reply.text));
                messages.push(Message::text(
                    Role::User,
                    format!(
                        "That answer cannot be used: {why}. Answer again in the same format, \
                         using only the numbers drawn in the image ({}).",
                        marks_text(valid)
                    ),
                ));
            }
        }
    }
    Err(SessionError::Grounding(format!(
        "{stage}: the model's answer was unusable twice (after one corrective round): {last_problem}"
    )))
}

fn png(img: &crate::sensor::observation::RgbImage) -> Result<Vec<u8>, SessionError> {
    annotate::encode_png(img).map_err(|e| SessionError::Scene(e.to_string()))
}

fn part_marks(scene: &Scene, object: Option<&str>) -> Vec<u32> {
    let mut marks: Vec<u32> = scene
        .objects
        .iter()
        .filter(|o| object.is_none_or(|n| n == o.name))
        .flat_map(|o| o.parts.iter().filter_map(|p| p.mark))
        .collect();
    marks.sort_unstable();
    marks
}

fn part_of_mark(scene: &Scene, mark: u32) -> Option<PartName> {
    scene.part_by_mark(mark).map(|l| PartName {
        object: l.object.name.clone(),
        part: l.part.name.clone(),
    })
}

fn push_unique(list: &mut Vec<PartName>, p: PartName) {
    if !list.contains(&p) {
        list.push(p);
    }
}

/// The paper's two-stage grounding.
pub fn ground(
    cx: &mut Ctx,
    scene: &Scene,
    obs: &Observation,
    task: &str,
) -> Result<Grounded, SessionError> {
    let image = annotate::objects_image(&obs.views, &obs.labels, scene, 0)
        .map_err(|e| SessionError::Scene(e.to_string()))?;
    let bytes = png(&image)?;
    cx.file("images/objects.png", &bytes)?;
    let mut object_marks: Vec<u32> = scene.objects.iter().filter_map(|o| o.mark).collect();
    object_marks.sort_unstable();
    let prompt =
        prompts::fill(prompts::COARSE, &[("task", task)]).map_err(SessionError::Internal)?;
    let coarse = ask_pick(
        cx,
        "coarse",
        prompt,
        bytes,
        &object_marks,
        Some("grasp_object"),
        "task_objects",
        false,
    )?;
    let name_of = |m: u32| scene.object_by_mark(m).map(|o| o.name.clone());
    let grasp_mark = coarse.grasp.unwrap_or_default();
    let grasp_object = name_of(grasp_mark)
        .ok_or_else(|| SessionError::Grounding(format!("no object with mark {grasp_mark}")))?;
    let mut objects = vec![grasp_object.clone()];
    for m in &coarse.task {
        if let Some(n) = name_of(*m).filter(|n| !objects.contains(n)) {
            objects.push(n);
        }
    }
    cx.progress(&format!(
        "coarse: grasp object {grasp_object}, task objects [{}]",
        objects[1..].join(", ")
    ));

    let mut grasp = None;
    let mut parts = Vec::new();
    for (i, object) in objects.iter().enumerate() {
        let is_grasp = i == 0;
        let margin = if is_grasp { GRASP_MARGIN } else { TASK_MARGIN };
        let crop = annotate::parts_image(&obs.views, &obs.labels, scene, 0, Some(object), margin)
            .map_err(|e| SessionError::Scene(e.to_string()))?;
        let bytes = png(&crop)?;
        cx.file(&format!("images/parts_{object}.png"), &bytes)?;
        let mark = scene
            .object(object)
            .and_then(|o| o.mark)
            .map(|m| m.to_string())
            .unwrap_or_default();
        let valid = part_marks(scene, Some(object));
        let stage = format!("fine-{object}");
        let pick = if is_grasp {
            let prompt = prompts::fill(prompts::FINE_GRASP, &[("task", task), ("mark", &mark)])
                .map_err(SessionError::Internal)?;
            ask_pick(
                cx,
                &stage,
                prompt,
                bytes,
                &valid,
                Some("grasp_part"),
                "task_parts",
                false,
            )?
        } else {
            let prompt = prompts::fill(prompts::FINE_TASK, &[("task", task), ("mark", &mark)])
                .map_err(SessionError::Internal)?;
            ask_pick(cx, &stage, prompt, bytes, &valid, None, "task_parts", true)?
        };
        if let Some(g) = pick.grasp.and_then(|m| part_of_mark(scene, m)) {
            push_unique(&mut parts, g.clone());
            grasp = Some(g);
        }
        for m in &pick.task {
            if let Some(p) = part_of_mark(scene, *m) {
                push_unique(&mut parts, p);
            }
        }
    }
    let grasp =
        grasp.ok_or_else(|| SessionError::Grounding("no part to grasp was named".into()))?;
    Ok(Grounded {
        grasp,
        parts,
        objects,
    })
}

/// `--no-coarse-to-fine`: one fine-grained pass over the whole image.
pub fn ground_single(
    cx: &mut Ctx,
    scene: &Scene,
    obs: &Observation,
    task: &str,
) -> Result<Grounded, SessionError> {
    let image = annotate::parts_image(&obs.views, &obs.labels, scene, 0, None, 0.0)
        .map_err(|e| SessionError::Scene(e.to_string()))?;
    let bytes = png(&image)?;
    cx.file("images/parts_all.png", &bytes)?;
    let valid = part_marks(scene, None);
    let prompt =
        prompts::fill(prompts::SINGLE, &[("task", task)]).map_err(SessionError::Internal)?;
    let pick = ask_pick(
        cx,
        "single",
        prompt,
        bytes,
        &valid,
        Some("grasp_part"),
        "task_parts",
        false,
    )?;
    let grasp = pick
        .grasp
        .and_then(|m| part_of_mark(scene, m))
        .ok_or_else(|| SessionError::Grounding("no part to grasp was named".into()))?;
    let mut parts = vec![grasp.clone()];
    for m in &pick.task {
        if let Some(p) = part_of_mark(scene, *m) {
            push_unique(&mut parts, p);
        }
    }
    let mut objects: Vec<String> = Vec::new();
    for p in &parts {
        if !objects.contains(&p.object) {
            objects.push(p.object.clone());
        }
    }
    Ok(Grounded {
        grasp,
        parts,
        objects,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn problems_name_the_bad_mark_and_the_valid_ones() {
        let pick = |g: Option<u32>, t: Vec<u32>| {
            Ok(Pick {
                grasp: g,
                task: t,
                form: "json",
            })
        };
        assert_eq!(
            problem(&pick(Some(2), vec![1]), &[1, 2, 3], true, false),
            None
        );
        let p = problem(&pick(Some(7), vec![]), &[1, 2, 3], true, false).unwrap();
        assert!(
            p.contains("mark 7 is not in the image") && p.contains("1, 2, 3"),
            "{p}"
        );
        assert!(problem(&pick(None, vec![1]), &[1], true, false)
            .unwrap()
            .contains("no mark to grasp"));
        assert!(problem(&pick(None, vec![]), &[1], false, true)
            .unwrap()
            .contains("no task-relevant"));
        assert!(problem(&Err("garbled".into()), &[1], true, false)
            .unwrap()
            .contains("garbled"));
    }
}
