//! The versioned prompts of `prompts/`, embedded at build time and filled in.
//!
//! - `grounding_coarse.md`: the coarse Set-of-Mark pass (objects);
//! - `grounding_fine_grasp.md`, `grounding_fine_task.md`: the fine pass on a
//!   crop of the object to grasp, and of each task object;
//! - `grounding_single.md`: `--no-coarse-to-fine`, one pass over all parts;
//! - `constraint_generation.md` + `worked_examples.md`: program generation
//!   (the language reference in it is generated from the stdlib and kept in
//!   sync by `tests/docs.rs`);
//! - `pose_numbers.md`: `--no-constraint`, poses as numbers.
//!
//! Every `{{name}}` field must be given; [`fill`] fails on a missing one, so
//! no request ever goes out with a placeholder in it.

use serde_json::{json, Value};

/// The prompt version, written beside each stored request in the output
/// folder. (The cassette key needs no version: it hashes the prompt text
/// itself, so any change to a prompt changes the key.)
pub const VERSION: &str = "copac-prompts/1";

pub const COARSE: &str = include_str!("../../prompts/grounding_coarse.md");
pub const FINE_GRASP: &str = include_str!("../../prompts/grounding_fine_grasp.md");
pub const FINE_TASK: &str = include_str!("../../prompts/grounding_fine_task.md");
pub const SINGLE: &str = include_str!("../../prompts/grounding_single.md");
pub const GENERATION: &str = include_str!("../../prompts/constraint_generation.md");
pub const EXAMPLES: &str = include_str!("../../prompts/worked_examples.md");
pub const POSE_NUMBERS: &str = include_str!("../../prompts/pose_numbers.md");

/// Replaces each `{{name}}` with its value. A field left over is an error
/// naming it (a bug in copac, not in the model's answer).
pub fn fill(template: &str, fields: &[(&str, &str)]) -> Result<String, String> {
    let mut out = template.to_string();
    for (name, value) in fields {
        out = out.replace(&format!("{{{{{name}}}}}"), value);
    }
    // The generation prompt mentions `{{...}}` in its own prose.
    let rest = out.replace("`{{...}}`", "");
    if let Some(i) = rest.find("{{") {
        let name: String = rest[i + 2..].chars().take_while(|c| *c != '}').collect();
        return Err(format!("prompt field `{{{{{name}}}}}` was not filled"));
    }
    Ok(out)
}

/// A `response_format` asking for JSON matching `schema`.
pub fn json_schema(name: &str, schema: Value) -> Value {
    json!({"type": "json_schema",
           "json_schema": {"name": name, "strict": true, "schema": schema}})
}

/// The schema of a grounding answer: a reasoning string, optionally one
/// mark to grasp (`grasp_key`), and a list of task marks (`task_key`).
pub fn pick_schema(grasp_key: Option<&str>, task_key: &str) -> Value {
    let mut props = serde_json::Map::new();
    props.insert("reasoning".into(), json!({"type": "string"}));
    let mut required = vec![json!("reasoning")];
    if let Some(k) = grasp_key {
        props.insert(k.into(), json!({"type": "integer"}));
        required.push(json!(k));
    }
    props.insert(
        task_key.into(),
        json!({"type": "array", "items": {"type": "integer"}}),
    );
    required.push(json!(task_key));
    json!({"type": "object", "properties": props, "required": required,
           "additionalProperties": false})
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_prompt_fills_completely() {
        let t = [("task", "Hammer the nail."), ("mark", "2")];
        assert!(fill(COARSE, &t).is_ok());
        assert!(fill(FINE_GRASP, &t).is_ok());
        assert!(fill(FINE_TASK, &t).is_ok());
        assert!(fill(SINGLE, &t).is_ok());
        let g = [
            ("task", "x"),
            ("grasp", "hammer.handle"),
            ("parts", "#1 hammer.handle (vector)"),
            ("examples", EXAMPLES),
        ];
        let filled = fill(GENERATION, &g).unwrap();
        assert!(filled.contains("pen holder") && filled.contains("#1 hammer.handle"));
        let e = fill(GENERATION, &g[..2]).unwrap_err();
        assert!(e.contains("{{parts}}") || e.contains("{{examples}}"), "{e}");
    }
}
