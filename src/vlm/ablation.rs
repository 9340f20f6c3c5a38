//! The paper's ablations as modes of the loop (paper §Ablations; rule
//! table in shared/REFERENCE.md §1.10).
//!
//! - `--no-foundation`: no model at all. [`ground_by_name`] matches the
//!   instruction's words against the segmentation's object names (a plural
//!   `s`/`es` is dropped), picks the part to grasp by name
//!   ([`GRASP_PART_NAMES`], else the object's first part), and
//!   [`rule_program`] writes the pose from the rule table:
//!   - "Hammer A": the held part's point 5 cm above A, then down 6 cm;
//!   - "Press A with B": B 5 cm above A, then down 6 cm;
//!   - "Open A": hold, then back 10 cm;
//!   - "Pour from A to B": A 5 cm above B, then rotate the hand 180°;
//!   - "Put A into/onto B": A 5 cm above B, then open the gripper;
//!   - "Find A" (or get, fetch, bring, pick, lift, hand, give): A held 10 cm
//!     higher.
//!   Any other instruction, or one naming no object of the scene, is an
//!   error (the baseline has no rule for it).
//! - `--no-constraint`: [`poses_as_numbers`]: the model gets the parts'
//!   geometry as numbers and answers, through a JSON schema, each target
//!   TCP position (m) and approach direction with the actions after it;
//!   copac turns them into a program of `at`/`within_angle` constraints on
//!   the gripper and plans it. No repair: a malformed answer gets one
//!   corrective round.

use super::answer::find_json;
use super::chat::{Message, Role};
use super::context::{Ctx, RoundKind, SessionError};
use super::generate::Accepted;
use super::grounding::{Grounded, PartName};
use super::prompts;
use crate::check::{load_with, LoadOptions};
use crate::diag::{has_errors, render_text};
use crate::scene::model::{PartGeometry, Scene};
use serde_json::{json, Value};
use std::fmt::Write as _;

/// Part names taken as the part to grasp, in order of preference.
pub const GRASP_PART_NAMES: &[&str] = &["handle", "stem", "shaft", "frame", "cover"];

fn words(text: &str) -> Vec<String> {
    text.to_lowercase()
        .split(|c: char| !c.is_alphanumeric())
        .filter(|w| !w.is_empty())
        .map(str::to_string)
        .collect()
}

fn stem(w: &str) -> &str {
    w.strip_suffix("es")
        .filter(|s| s.len() > 2)
        .or_else(|| w.strip_suffix('s'))
        .unwrap_or(w)
}

/// The scene's objects the instruction names, in the instruction's order.
fn named_objects(scene: &Scene, task: &str) -> Vec<String> {
    let mut found = Vec::new();
    for w in words(task) {
        for o in &scene.objects {
            let name = o.name.to_lowercase();
            if (w == name || stem(&w) == name || stem(&w) == stem(&name))
                && !found.contains(&o.name)
            {
                found.push(o.name.clone());
            }
        }
    }
    found
}

fn grasp_part(scene: &Scene, object: &str) -> Option<PartName> {
    let o = scene.object(object)?;
    let part = GRASP_PART_NAMES
        .iter()
        .find_map(|n| o.parts.iter().find(|p| p.name == *n))
        .or(o.parts.first())?;
    Some(PartName {
        object: object.into(),
        part: part.name.clone(),
    })
}

/// The target part of an object: its first surface, else its first part.
fn target_part(scene: &Scene, object: &str) -> Option<PartName> {
    let o = scene.object(object)?;
    let part = o
        .parts
        .iter()
        .find(|p| matches!(p.geometry, PartGeometry::Surface { .. }))
        .or(o.parts.first())?;
    Some(PartName {
        object: object.into(),
        part: part.name.clone(),
    })
}

/// Which rule applies, with (held object, target object).
fn rule(task: &str, named: &[String]) -> Result<(&'static str, String, Option<String>), String> {
    let w = words(task);
    let first = w.first().map(String::as_str).unwrap_or("");
    let two = |held: usize| -> Result<(String, Option<String>), String> {
        if named.len() < 2 {
            return Err(format!(
                "the instruction names {} object(s) of the scene, the rule needs two",
                named.len()
            ));
        }
        Ok((named[held].clone(), Some(named[1 - held].clone())))
    };
    match first {
        "hammer" => {
            let target = named.iter().find(|n| n.as_str() != "hammer").cloned();
            if !named.iter().any(|n| n == "hammer") || target.is_none() {
                return Err("\"Hammer A\" needs a hammer and a target in the scene".into());
            }
            Ok(("hammer", "hammer".into(), target))
        }
        "press" => {
            let (h, t) = two(1)?;
            Ok(("press", h, t))
        }
        "open" if !named.is_empty() => Ok(("open", named[0].clone(), None)),
        "pour" => {
            let (h, t) = two(0)?;
            Ok(("pour", h, t))
        }
        "put" | "place" | "insert" => {
            let (h, t) = two(0)?;
            Ok(("put", h, t))
        }
        "find" | "get" | "fetch" | "bring" | "pick" | "lift" | "hand" | "give"
            if !named.is_empty() =>
        {
            Ok(("lift", named[0].clone(), None))
        }
        _ if named.is_empty() => Err("the instruction names no object of the scene".into()),
        _ => Err(format!(
            "no rule starts with {first:?} (hammer, press, open, pour, put, find)"
        )),
    }
}

/// `--no-foundation` grounding: by name.
pub fn ground_by_name(scene: &Scene, task: &str) -> Result<Grounded, String> {
    let named = named_objects(scene, task);
    let objects: Vec<&str> = scene.objects.iter().map(|o| o.name.as_str()).collect();
    let (_, held, target) = rule(task, &named).map_err(|why| {
        format!(
            "no rule fits {task:?} by name: {why} (objects: {})",
            objects.join(", ")
        )
    })?;
    let grasp = grasp_part(scene, &held).ok_or_else(|| format!("object `{held}` has no parts"))?;
    let mut parts = vec![grasp.clone()];
    let mut names = vec![held];
    if let Some(t) = target {
        parts.extend(target_part(scene, &t));
        names.push(t);
    }
    Ok(Grounded {
        grasp,
        parts,
        objects: names,
    })
}

fn accept_text(
    cx: &mut Ctx,
    scene: &Scene,
    grounded: &Grounded,
    text: &str,
    kind: RoundKind,
) -> Result<Accepted, SessionError> {
    let n = cx.next_round();
    let name = format!("rounds/{n}_program.copa");
    let options = LoadOptions {
        grasp: Some(grounded.grasp.to_string()),
    };
    let loaded = load_with(&name, text, Some(scene), &options);
    cx.file(&name, text.as_bytes())?;
    let rendered = render_text(&name, &loaded.source, &loaded.diagnostics);
    let errors = loaded.diagnostics.iter().filter(|d| d.is_error()).count();
    cx.record_round(kind, errors, !has_errors(&loaded.diagnostics));
    match loaded.program {
        Some(program) if !has_errors(&loaded.diagnostics) => Ok(Accepted {
            program,
            answer: loaded.source,
            copa: loaded.copa,
            warnings: if loaded.diagnostics.is_empty() {
                String::new()
            } else {
                rendered
            },
        }),
        _ => Err(SessionError::Program {
            rounds: n,
            rendered,
        }),
    }
}

/// `--no-foundation`: the rule table's program.
pub fn rule_program(
    cx: &mut Ctx,
    scene: &Scene,
    grounded: &Grounded,
    task: &str,
) -> Result<Accepted, SessionError> {
    let named: Vec<String> = grounded.objects.clone();
    let (rule, _, _) = rule(task, &named).map_err(SessionError::Grounding)?;
    let g = &grounded.grasp;
    let target = grounded.parts.get(1);
    let mut s = format!("copa 1\ntask {task:?}\n\n// Rule \"{rule}\" of the no-foundation baseline (paper ablation).\ngrasp {g}\n\n");
    let above = |t: &PartName| {
        format!("pose above {{\n  require directly_above({g}.point, {t}.center, 5 cm)\n}}\n")
    };
    match (rule, target) {
        ("hammer" | "press", Some(t)) => {
            s += &above(t);
            s += "then move down 6 cm\n";
        }
        ("pour", Some(t)) => {
            s += &above(t);
            s += "then rotate 180 deg\n";
        }
        ("put", Some(t)) => {
            s += &above(t);
            s += "then open gripper\n";
        }
        ("open", _) => s += "pose hold {\n  require at(gripper.tcp, initial(gripper.tcp))\n}\nthen move backward 10 cm\n",
        _ => s += &format!("pose lifted {{\n  require directly_above({g}.point, initial({g}.point), 10 cm)\n}}\n"),
    }
    cx.progress(&format!("no-foundation: rule \"{rule}\""));
    accept_text(cx, scene, grounded, &s, RoundKind::Rules)
}

fn fmt_point(p: &nalgebra::Point3<f64>) -> String {
    format!("({:.3}, {:.3}, {:.3}) m", p.x, p.y, p.z)
}

fn geometry_list(scene: &Scene, grounded: &Grounded) -> String {
    let mut out = String::new();
    for p in &grounded.parts {
        let Some(l) = scene.part(&p.object, &p.part) else {
            continue;
        };
        let mark = l.part.mark.map(|m| format!("#{m} ")).unwrap_or_default();
        let _ = match &l.part.geometry {
            PartGeometry::Vector { tail, head } => {
                writeln!(
                    out,
                    "    {mark}{p}: vector, tail {} → head {}",
                    fmt_point(tail),
                    fmt_point(head)
                )
            }
            PartGeometry::Surface { center, normal } => writeln!(
                out,
                "    {mark}{p}: surface, center {}, normal ({:.3}, {:.3}, {:.3})",
                fmt_point(center),
                normal.x,
                normal.y,
                normal.z
            ),
        };
    }
    out
}

fn schema() -> Value {
    let vec3 = json!({"type": "array", "items": {"type": "number"}});
    let action = json!({"type": "object", "additionalProperties": false,
        "required": ["kind", "direction", "amount"],
        "properties": {"kind": {"type": "string", "enum": ["move", "rotate", "open_gripper"]},
                       "direction": {"type": "string", "enum": ["up", "down", "left", "right", "forward", "backward", ""]},
                       "amount": {"type": "number"}}});
    json!({"type": "object", "additionalProperties": false, "required": ["poses"],
        "properties": {"poses": {"type": "array", "items": {"type": "object", "additionalProperties": false,
            "required": ["tcp_m", "approach", "actions"],
            "properties": {"tcp_m": vec3, "approach": vec3, "actions": {"type": "array", "items": action}}}}}})
}

fn vec3(v: Option<&Value>, what: &str) -> Result<[f64; 3], String> {
    let items = v
        .and_then(Value::as_array)
        .ok_or(format!("`{what}` is not a list of 3 numbers"))?;
    let nums: Vec<f64> = items
        .iter()
        .filter_map(Value::as_f64)
        .filter(|x| x.is_finite())
        .collect();
    match nums.as_slice() {
        [x, y, z] if items.len() == 3 => Ok([*x, *y, *z]),
        _ => Err(format!("`{what}` is not a list of 3 numbers")),
    }
}

/// The program for a poses-as-numbers answer, or what is wrong with it.
pub fn numbers_program(text: &str, task: &str, grasp: &str) -> Result<String, String> {
    let v = find_json(text).ok_or("the answer holds no JSON object")?;
    let poses = v
        .get("poses")
        .and_then(Value::as_array)
        .ok_or("no `poses` list")?;
    if poses.is_empty() {
        return Err("`poses` is empty".into());
    }
    let mut s = format!("copa 1\ntask {task:?}\n\n// Poses given as numbers by the model (--no-constraint).\ngrasp {grasp}\n");
    for (i, p) in poses.iter().enumerate() {
        let [x, y, z] = vec3(p.get("tcp_m"), &format!("poses[{i}].tcp_m"))?;
        let [a, b, c] = vec3(p.get("approach"), &format!("poses[{i}].approach"))?;
        if (a * a + b * b + c * c).sqrt() < 1e-6 {
            return Err(format!("poses[{i}].approach is zero"));
        }
        let _ = write!(
            s,
            "\npose p{} {{\n  require at(gripper.tcp, world.origin + [{x}, {y}, {z}] m)\n  \
             require within_angle(gripper.approach, normalize([{a}, {b}, {c}]), 2 deg)\n}}\n",
            i + 1
        );
        for (j, act) in p
            .get("actions")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
            .enumerate()
        {
            let kind = act.get("kind").and_then(Value::as_str).unwrap_or("");
            let dir = act.get("direction").and_then(Value::as_str).unwrap_or("");
            let amount = act
                .get("amount")
                .and_then(Value::as_f64)
                .filter(|a| a.is_finite());
            let bad = || {
                format!(
                    "poses[{i}].actions[{j}] is not a move, rotate or open_gripper with an amount"
                )
            };
            match (kind, amount) {
                ("move", Some(cm))
                    if ["up", "down", "left", "right", "forward", "backward"].contains(&dir) =>
                {
                    let _ = writeln!(s, "then move {dir} {} cm", cm.abs());
                }
                ("rotate", Some(deg)) => {
                    let _ = writeln!(s, "then rotate {deg} deg");
                }
                ("open_gripper", _) => s.push_str("then open gripper\n"),
                _ => return Err(bad()),
            }
        }
    }
    Ok(s)
}

/// `--no-constraint`: asks for the poses as numbers; one corrective round.
pub fn poses_as_numbers(
    cx: &mut Ctx,
    scene: &Scene,
    grounded: &Grounded,
    task: &str,
    annotated: Vec<u8>,
) -> Result<Accepted, SessionError> {
    let grasp = grounded.grasp.to_string();
    let table_z = format!("{:.3}", scene.table.point.z);
    let parts = geometry_list(scene, grounded);
    let prompt = prompts::fill(
        prompts::POSE_NUMBERS,
        &[
            ("grasp", &grasp),
            ("table_z", &table_z),
            ("parts", &parts),
            ("task", task),
        ],
    )
    .map_err(SessionError::Internal)?;
    let schema = schema();
    let mut messages = vec![Message::with_image(prompt, annotated)];
    let mut why = String::new();
    for attempt in 0..2 {
        let stage = if attempt == 0 { "poses" } else { "poses-again" };
        let reply = cx.ask(stage, messages.clone(), Some(&schema))?;
        match numbers_program(&reply.text, task, &grasp) {
            Ok(copa) => return accept_text(cx, scene, grounded, &copa, RoundKind::Generate),
            Err(e) => {
                cx.progress(&format!("{stage}: unusable answer: {e}"));
                why = e.clone();
                messages.push(Message::text(Role::Assistant, reply.text));
                messages.push(Message::text(
                    Role::User,
                    format!("That answer cannot be used: {e}. Answer again with the JSON only."),
                ));
            }
        }
    }
    Err(SessionError::Grounding(format!(
        "the poses answer was unusable twice: {why}"
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rules_follow_the_instruction() {
        let n = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        assert_eq!(
            rule("Hammer the nail.", &n(&["hammer", "nail"])).unwrap().0,
            "hammer"
        );
        let r = rule("Press the button with the stick.", &n(&["button", "stick"])).unwrap();
        assert_eq!((r.0, r.1.as_str()), ("press", "stick"));
        assert_eq!(rule("Open the drawer.", &n(&["drawer"])).unwrap().0, "open");
        assert_eq!(
            rule("Find scissors for me.", &n(&["scissors"])).unwrap().0,
            "lift"
        );
        assert!(rule("Select a tool to sweep nuts aside.", &n(&[])).is_err());
        let e = rule("Select a tool to sweep nuts aside.", &n(&["nuts"])).unwrap_err();
        assert!(e.contains("no rule starts with \"select\""), "{e}");
        assert_eq!(stem("flowers"), "flower");
        assert_eq!(stem("glasses"), "glass");
    }

    #[test]
    fn numbers_become_gripper_constraints() {
        let text = r#"{"poses":[{"tcp_m":[0.5,0.0,0.3],"approach":[0,0,-1],
            "actions":[{"kind":"move","direction":"down","amount":6},{"kind":"open_gripper","direction":"","amount":0}]}]}"#;
        let s = numbers_program(text, "t", "a.b").unwrap();
        assert!(
            s.contains("[0.5, 0, 0.3] m")
                && s.contains("then move down 6 cm")
                && s.contains("open gripper"),
            "{s}"
        );
        assert!(numbers_program(
            r#"{"poses":[{"tcp_m":[1,2],"approach":[0,0,1]}]}"#,
            "t",
            "a.b"
        )
        .unwrap_err()
        .contains("tcp_m"));
        assert!(numbers_program("no json", "t", "a.b").is_err());
    }
}
