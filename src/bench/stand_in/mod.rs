//! copac's scripted stand-in for a model server: an OpenAI-compatible
//! `POST /v1/chat/completions` on a local socket that answers copac's own
//! prompts from the synthetic scenes' ground truth and the reference
//! programs. **It is not a model**: figures from it test the wiring of a
//! live sweep (HTTP, retries, throttling, token accounting, recording),
//! and every reply says `"model": "copac-scripted-stand-in"`, which the
//! bench turns into a label on every such case.
//!
//! [`Index::build`] renders and perceives each case it will serve, as the
//! bench does, and keys it by the SHA-256 of every image copac will show
//! (the objects image, the part crops of the objects it names, the
//! whole-scene parts image, the annotated parts image); a request is
//! matched by its first image. The answers:
//! - grounding (coarse, fine, single): the marks of the objects and parts
//!   the task's reference program names, in JSON when a schema is asked
//!   for, else in CoPa's `Object Label: [...]` form;
//! - generation: the reference program in a chatty answer; on even seeds
//!   the first answer has a mistake (a bare number, or a misspelt
//!   constraint) and the repair answer is right, as in the cassettes;
//! - poses as numbers (`--no-constraint`): the TCP poses copac solves for
//!   the reference program on that scene, rounded to 1 mm.
//!
//! [`server`] serves the answers over HTTP with `usage` (estimated counts:
//! 4 characters a token, 765 tokens an image) so that token accounting
//! runs, and injects 429s and failures ([`server::Faults`]) so that the
//! sweep's slow-down and its `model` stage run.

use super::case::{checked_program, perceive};
use super::tasks::program_path;
use crate::check::hir::Action;
use crate::perception::annotate::{self, GRASP_MARGIN, TASK_MARGIN};
use crate::pipeline::{run_job, JobOptions};
use crate::robot::Robot;
use crate::scene::model::Scene;
use crate::synth::{self, DepthNoise};
use crate::vlm::chat::sha256_hex;
use crate::vlm::grounding::{Grounded, PartName};
use crate::vlm::prompts;
use base64::Engine as _;
use rayon::prelude::*;
use serde_json::{json, Value};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

pub mod server;

/// What an indexed image shows.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Shown {
    Objects,
    /// The crop of the `n`-th named object.
    Crop(usize),
    AllParts,
    Annotated,
}

/// One case the stand-in can answer.
struct Case {
    task: String,
    seed: u64,
    program: String,
    /// The named objects (the grasped one first) with their marks.
    objects: Vec<(String, u32)>,
    /// The named parts (the grasped one first) with their marks.
    parts: Vec<(PartName, u32)>,
}

/// The cases the stand-in serves, by image.
pub struct Index {
    cases: Vec<Case>,
    /// One image may show several things (the annotated parts image is
    /// the whole-scene one when the program names every part).
    by_image: HashMap<String, (usize, Vec<Shown>)>,
    examples: PathBuf,
    /// The depth model the cases are rendered with (as the bench renders them).
    noise: DepthNoise,
    /// `--no-constraint` answers, computed on first request.
    numbers: Mutex<HashMap<usize, String>>,
}

/// The parts a program names (`object.part` of the scene), in order of
/// first appearance, and the part its `grasp` names.
fn named_parts(program: &str, scene: &Scene) -> Result<(PartName, Vec<PartName>), String> {
    let mut parts: Vec<PartName> = Vec::new();
    let mut grasp = None;
    for line in program.lines() {
        let code = line.split("//").next().unwrap_or("");
        let words: Vec<&str> = code
            .split(|c: char| !(c.is_alphanumeric() || c == '_' || c == '.'))
            .collect();
        for w in words {
            let mut it = w.split('.');
            let (Some(o), Some(p)) = (it.next(), it.next()) else {
                continue;
            };
            if scene.part(o, p).is_none() {
                continue;
            }
            let name = PartName {
                object: o.into(),
                part: p.into(),
            };
            if grasp.is_none() && code.trim_start().starts_with("grasp ") {
                grasp = Some(name.clone());
            }
            if !parts.contains(&name) {
                parts.push(name);
            }
        }
    }
    let grasp = grasp.ok_or("the program grasps no part of the perceived scene")?;
    parts.retain(|p| *p != grasp);
    parts.insert(0, grasp.clone());
    Ok((grasp, parts))
}

fn index_case(
    examples: &Path,
    task: &str,
    seed: u64,
    noise: DepthNoise,
) -> Result<(Case, Vec<(String, Shown)>), String> {
    let path = program_path(examples, task);
    let program = std::fs::read_to_string(&path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let synth = synth::generate_with(task, seed, noise).map_err(|e| e.to_string())?;
    let sensed = perceive(&synth).map_err(|f| f.1)?;
    let (scene, obs) = (&sensed.scene, &sensed.observation);
    let (grasp, parts) = named_parts(&program, scene)?;
    let mut objects: Vec<String> = Vec::new();
    for p in &parts {
        if !objects.contains(&p.object) {
            objects.push(p.object.clone());
        }
    }
    let png = |img: Result<crate::sensor::observation::RgbImage, _>| -> Result<String, String> {
        let img = img.map_err(|e: crate::scene::SceneError| e.to_string())?;
        annotate::encode_png(&img)
            .map(|b| sha256_hex(&b))
            .map_err(|e| e.to_string())
    };
    let mut images = vec![(
        png(annotate::objects_image(&obs.views, &obs.labels, scene, 0))?,
        Shown::Objects,
    )];
    for (i, o) in objects.iter().enumerate() {
        let margin = if i == 0 { GRASP_MARGIN } else { TASK_MARGIN };
        let crop = annotate::parts_image(&obs.views, &obs.labels, scene, 0, Some(o), margin);
        images.push((png(crop)?, Shown::Crop(i)));
    }
    let all = annotate::parts_image(&obs.views, &obs.labels, scene, 0, None, 0.0);
    images.push((png(all)?, Shown::AllParts));
    let grounded = Grounded {
        grasp,
        parts: parts.clone(),
        objects: objects.clone(),
    };
    let restricted = grounded.restrict(scene);
    let annotated = annotate::parts_image(&obs.views, &obs.labels, &restricted, 0, None, 0.0);
    images.push((png(annotated)?, Shown::Annotated));
    let mark_of = |o: &str| scene.object(o).and_then(|o| o.mark).unwrap_or(0);
    let case = Case {
        task: task.into(),
        seed,
        program,
        objects: objects.iter().map(|o| (o.clone(), mark_of(o))).collect(),
        parts: parts
            .iter()
            .map(|p| {
                let m = scene.part(&p.object, &p.part).and_then(|l| l.part.mark);
                (p.clone(), m.unwrap_or(0))
            })
            .collect(),
    };
    Ok((case, images))
}

impl Index {
    /// Renders, perceives and indexes every (task, seed), in parallel.
    pub fn build(
        examples: &Path,
        cases: &[(String, u64)],
        noise: DepthNoise,
    ) -> Result<Index, String> {
        let built: Vec<Result<(Case, Vec<(String, Shown)>), String>> = cases
            .par_iter()
            .map(|(t, s)| {
                index_case(examples, t, *s, noise).map_err(|e| format!("{t} seed {s}: {e}"))
            })
            .collect();
        let mut index = Index {
            cases: Vec::new(),
            by_image: HashMap::new(),
            examples: examples.to_path_buf(),
            noise,
            numbers: Mutex::new(HashMap::new()),
        };
        for b in built {
            let (case, images) = b?;
            let n = index.cases.len();
            for (hash, shown) in images {
                index
                    .by_image
                    .entry(hash)
                    .or_insert((n, Vec::new()))
                    .1
                    .push(shown);
            }
            index.cases.push(case);
        }
        Ok(index)
    }

    pub fn len(&self) -> usize {
        self.cases.len()
    }

    pub fn is_empty(&self) -> bool {
        self.cases.is_empty()
    }

    /// The task of the `n`-th case.
    pub fn task_of(&self, n: usize) -> &str {
        &self.cases[n].task
    }
}

/// An HTTP reply: status, extra headers, body.
pub struct Reply(pub u16, pub Vec<(String, String)>, pub String);

/// An OpenAI-style error reply.
pub fn error(status: u16, code: &str, message: &str) -> Reply {
    let body = json!({"error": {"message": message, "type": code, "code": code}});
    Reply(status, Vec::new(), body.to_string())
}

/// Texts and image hashes of the first user message.
fn first_user(body: &Value) -> (String, Vec<String>) {
    let first = body["messages"]
        .as_array()
        .and_then(|m| m.iter().find(|m| m["role"] == "user"));
    let mut text = String::new();
    let mut images = Vec::new();
    for part in first
        .and_then(|m| m["content"].as_array())
        .into_iter()
        .flatten()
    {
        if let Some(t) = part["text"].as_str() {
            text.push_str(t);
        }
        let url = part["image_url"]["url"].as_str().unwrap_or("");
        if let Some(b64) = url.strip_prefix("data:image/png;base64,") {
            if let Ok(png) = base64::engine::general_purpose::STANDARD.decode(b64) {
                images.push(sha256_hex(&png));
            }
        }
    }
    (text, images)
}

/// The literal start of a prompt template (up to its first field).
fn starts_as(text: &str, template: &str) -> bool {
    let head = template.split("{{").next().unwrap_or(template);
    text.starts_with(head)
}

fn marks(list: &[u32]) -> String {
    list.iter()
        .map(u32::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

/// `{"reasoning", grasp_key: g, task_key: [...]}` or CoPa's label line.
fn pick(
    structured: bool,
    why: &str,
    grasp: Option<(&str, u32)>,
    task_key: &str,
    task: &[u32],
) -> String {
    if structured {
        let mut v = serde_json::Map::new();
        v.insert("reasoning".into(), json!(why));
        if let Some((k, g)) = grasp {
            v.insert(k.into(), json!(g));
        }
        v.insert(task_key.into(), json!(task));
        return Value::Object(v).to_string();
    }
    let all: Vec<u32> = grasp
        .map(|(_, g)| g)
        .into_iter()
        .chain(task.iter().copied())
        .collect();
    format!(
        "<Start Analyzing>\n{why}\n<End Analyzing>\nObject Label: [{}]\n",
        marks(&all)
    )
}

/// The first answer's mistake on even seeds: a unit dropped, or a
/// constraint misspelt (both are caught by the checker).
fn with_mistake(program: &str, seed: u64) -> String {
    let mut out = Vec::new();
    let mut done = false;
    for line in program.lines() {
        let t = line.trim_start();
        if !done && (t.starts_with("require ") || t.starts_with("prefer ")) {
            if seed % 4 == 0 {
                if let Some(i) = line.find(" cm") {
                    out.push(format!("{}{}", &line[..i], &line[i + 3..]));
                    done = true;
                    continue;
                }
            } else if let Some(i) = line.find('(') {
                out.push(format!("{}{}", &line[..i - 1], &line[i..]));
                done = true;
                continue;
            }
        }
        out.push(line.to_string());
    }
    out.join("\n") + "\n"
}

fn fenced(intro: &str, program: &str) -> String {
    format!("{intro}\n\n```copa\n{}\n```\n", program.trim_end())
}

impl Index {
    fn numbers(&self, n: usize) -> Result<String, String> {
        if let Some(s) = self
            .numbers
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get(&n)
        {
            return Ok(s.clone());
        }
        let case = &self.cases[n];
        let synth =
            synth::generate_with(&case.task, case.seed, self.noise).map_err(|e| e.to_string())?;
        let sensed = perceive(&synth).map_err(|f| f.1)?;
        let name = program_path(&self.examples, &case.task)
            .display()
            .to_string();
        let program = checked_program(&name, &case.program, &sensed.scene)?;
        let options = JobOptions {
            skip_motion: true,
            ..JobOptions::default()
        };
        let job = run_job(
            &program,
            &sensed.scene,
            Some(&sensed.observation),
            None,
            &Robot::panda(),
            &options,
        )
        .map_err(|e| format!("the reference program does not solve: {e:?}"))?;
        let round = |x: f64| (x * 1000.0).round() / 1000.0;
        let mut poses = Vec::new();
        for (step, solved) in program.steps.iter().zip(&job.steps) {
            for (pose, result) in step.poses.iter().zip(&solved.solve.poses) {
                let t = result.tcp.translation.vector;
                let a = result.tcp.rotation * nalgebra::Vector3::z();
                let actions: Vec<Value> = pose.then.iter().filter_map(action_json).collect();
                poses.push(json!({"tcp_m": [round(t.x), round(t.y), round(t.z)],
                                  "approach": [round(a.x), round(a.y), round(a.z)],
                                  "actions": actions}));
            }
        }
        let answer = json!({"poses": poses}).to_string();
        self.numbers
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(n, answer.clone());
        Ok(answer)
    }

    /// The answer to one chat-completions body.
    pub fn answer(&self, body: &Value) -> Result<(String, usize), Reply> {
        let (text, images) = first_user(body);
        let Some((n, shown)) = images.iter().find_map(|h| self.by_image.get(h)) else {
            return Err(error(
                400,
                "invalid_request_error",
                "the scripted stand-in has no case with this image (start it with the task and seeds of the sweep)",
            ));
        };
        let n = *n;
        let case = &self.cases[n];
        let structured = body.get("response_format").is_some();
        let followup = body["messages"]
            .as_array()
            .is_some_and(|m| m.iter().any(|m| m["role"] == "assistant"));
        let part_marks = |object: Option<&str>| -> Vec<u32> {
            case.parts
                .iter()
                .skip(1)
                .filter(|(p, _)| object.is_none_or(|o| p.object == o))
                .map(|(_, m)| *m)
                .collect()
        };
        let grasp_mark = case.parts[0].1;
        let shows = |what: Shown| shown.contains(&what);
        let crop = shown.iter().find_map(|s| match s {
            Shown::Crop(i) => Some(*i),
            _ => None,
        });
        let reply = if starts_as(&text, prompts::COARSE) && shows(Shown::Objects) {
            let task: Vec<u32> = case.objects[1..].iter().map(|(_, m)| *m).collect();
            let why = format!("The robot holds the {} to do this.", case.objects[0].0);
            pick(
                structured,
                &why,
                Some(("grasp_object", case.objects[0].1)),
                "task_objects",
                &task,
            )
        } else if let (true, Some(i)) = (
            starts_as(&text, prompts::FINE_GRASP) || starts_as(&text, prompts::FINE_TASK),
            crop,
        ) {
            let object = &case.objects[i].0;
            let task = part_marks(Some(object));
            let grasp = (i == 0).then_some(("grasp_part", grasp_mark));
            pick(
                structured,
                &format!("The parts of the {object} that matter."),
                grasp,
                "task_parts",
                &task,
            )
        } else if starts_as(&text, prompts::SINGLE) && shows(Shown::AllParts) {
            let task = part_marks(None);
            pick(
                structured,
                "The part to hold, then the parts that must meet.",
                Some(("grasp_part", grasp_mark)),
                "task_parts",
                &task,
            )
        } else if starts_as(&text, prompts::GENERATION) && shows(Shown::Annotated) {
            if !followup && case.seed % 2 == 0 {
                fenced(
                    "Let me think step by step about where the held part must go.",
                    &with_mistake(&case.program, case.seed),
                )
            } else if followup {
                fenced(
                    "Sorry about that. Here is the whole program again:",
                    &case.program,
                )
            } else {
                fenced(
                    "Let me think step by step about where the held part must go.",
                    &case.program,
                )
            }
        } else if starts_as(&text, prompts::POSE_NUMBERS) && shows(Shown::Annotated) {
            self.numbers(n)
                .map_err(|e| error(500, "server_error", &format!("stand-in: {e}")))?
        } else {
            return Err(error(
                400,
                "invalid_request_error",
                "the scripted stand-in answers copac's own prompts only",
            ));
        };
        Ok((reply, n))
    }
}

fn action_json(a: &Action) -> Option<Value> {
    let act = |kind: &str, dir: &str, amount: f64| json!({"kind": kind, "direction": dir, "amount": amount});
    let cm = |m: f64| (m * 1000.0).round() / 10.0;
    match a {
        Action::MoveWorld {
            direction: d,
            distance,
        } => {
            let dir = match d {
                [_, _, z] if *z > 0.99 => "up",
                [_, _, z] if *z < -0.99 => "down",
                [_, y, _] if *y > 0.99 => "left",
                [_, y, _] if *y < -0.99 => "right",
                _ => return None,
            };
            Some(act("move", dir, cm(*distance)))
        }
        Action::MoveGripper { sign, distance, .. } => Some(act(
            "move",
            if *sign > 0.0 { "forward" } else { "backward" },
            cm(*distance),
        )),
        Action::Rotate { angle } => Some(act("rotate", "", angle.to_degrees().round())),
        Action::Open => Some(act("open_gripper", "", 0.0)),
        Action::Close => None,
    }
}
