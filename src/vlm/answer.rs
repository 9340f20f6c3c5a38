//! Tolerant reading of a grounding answer.
//!
//! A model answers a grounding question in one of these forms, tried in
//! this order:
//! 1. JSON (structured output): the whole answer, a ```` ```json ```` fence,
//!    or the first balanced `{…}` in the prose;
//! 2. labelled lines: `Grasp Label: [3]` and `Task Labels: [1, 4]` (any line
//!    whose words before the colon contain "grasp" or "task");
//! 3. CoPa's own grounding answer: a `<Start Analyzing> … <End Analyzing>`
//!    block of reasoning, then `Object Label: [1, 4, 11]` (or `Part
//!    Label:`); the first number is what to grasp when a grasp is asked.
//!
//! Numbers may be written `3`, `#3`, `3,` or `[3]`; reasoning before the
//! labels is ignored. An answer with no labels at all is an error that
//! quotes its start.

use serde_json::Value;

/// What a grounding answer picked: a mark to grasp (when asked) and the
/// other task-relevant marks.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Pick {
    pub grasp: Option<u32>,
    pub task: Vec<u32>,
    /// How it was read: `json`, `labels` or `copa`.
    pub form: &'static str,
}

/// The JSON object in an answer, if any.
pub fn find_json(text: &str) -> Option<Value> {
    let t = text.trim();
    if let Ok(v @ Value::Object(_)) = serde_json::from_str::<Value>(t) {
        return Some(v);
    }
    if let Some(start) = t.find("```json") {
        let body = &t[start + 7..];
        if let Some(end) = body.find("```") {
            if let Ok(v @ Value::Object(_)) = serde_json::from_str::<Value>(body[..end].trim()) {
                return Some(v);
            }
        }
    }
    // First balanced {...} outside strings.
    let bytes = t.as_bytes();
    let mut from = 0;
    while let Some(off) = t[from..].find('{') {
        let start = from + off;
        let (mut depth, mut in_str, mut esc) = (0i32, false, false);
        for (i, &b) in bytes.iter().enumerate().skip(start) {
            if in_str {
                match (esc, b) {
                    (true, _) => esc = false,
                    (false, b'\\') => esc = true,
                    (false, b'"') => in_str = false,
                    _ => {}
                }
                continue;
            }
            match b {
                b'"' => in_str = true,
                b'{' => depth += 1,
                b'}' => {
                    depth -= 1;
                    if depth == 0 {
                        if let Ok(v @ Value::Object(_)) = serde_json::from_str(&t[start..=i]) {
                            return Some(v);
                        }
                        break;
                    }
                }
                _ => {}
            }
        }
        from = start + 1;
    }
    None
}

/// Mark numbers in a bracketed list or after a colon: `[1, #4, 11]`.
fn numbers(s: &str) -> Vec<u32> {
    let inner = match (s.find('['), s.rfind(']')) {
        (Some(a), Some(b)) if b > a => &s[a + 1..b],
        _ => s,
    };
    inner
        .split(|c: char| !c.is_ascii_digit())
        .filter(|w| !w.is_empty())
        .filter_map(|w| w.parse().ok())
        .collect()
}

fn json_marks(v: &Value) -> Vec<u32> {
    match v {
        Value::Array(items) => items.iter().flat_map(json_marks).collect(),
        Value::Number(n) => n.as_u64().map(|n| n as u32).into_iter().collect(),
        Value::String(s) => numbers(s),
        _ => Vec::new(),
    }
}

/// Reads an answer. `grasp_key` is the JSON field of the mark to grasp
/// (`None` when no grasp is asked); `task_key` the field of the others.
pub fn read_pick(text: &str, grasp_key: Option<&str>, task_key: &str) -> Result<Pick, String> {
    if let Some(v) = find_json(text) {
        let grasp = grasp_key.and_then(|k| v.get(k)).map(json_marks);
        let task = v.get(task_key).map(json_marks);
        if grasp.is_some() || task.is_some() {
            return Ok(Pick {
                grasp: grasp.and_then(|g| g.first().copied()),
                task: task.unwrap_or_default(),
                form: "json",
            });
        }
    }
    // Only what follows the reasoning block counts.
    let tail = match text.rfind("<End Analyzing>") {
        Some(i) => &text[i + "<End Analyzing>".len()..],
        None => text,
    };
    let mut grasp = None;
    let mut task: Option<Vec<u32>> = None;
    let mut plain: Option<Vec<u32>> = None;
    for line in tail.lines() {
        let Some((head, rest)) = line.split_once(':') else {
            continue;
        };
        let head = head.to_ascii_lowercase();
        if !head.contains("label") && !head.contains("mark") {
            continue;
        }
        let found = numbers(rest);
        if head.contains("grasp") {
            grasp = grasp.or(found.first().copied());
        } else if head.contains("task") {
            task.get_or_insert_with(Vec::new).extend(found);
        } else {
            plain.get_or_insert_with(Vec::new).extend(found);
        }
    }
    if grasp.is_some() || task.is_some() {
        return Ok(Pick {
            grasp,
            task: task.unwrap_or_default(),
            form: "labels",
        });
    }
    if let Some(mut list) = plain {
        let grasp = match grasp_key {
            Some(_) if !list.is_empty() => Some(list.remove(0)),
            _ => None,
        };
        return Ok(Pick {
            grasp,
            task: list,
            form: "copa",
        });
    }
    Err(format!(
        "the answer names no marks (expected JSON or a line `Object Label: [1, 4]`); it starts {:?}",
        text.trim().chars().take(80).collect::<String>()
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_in_prose_and_fences() {
        let p = read_pick(
            r#"Sure! {"grasp_object": 2, "task_objects": [1]} done"#,
            Some("grasp_object"),
            "task_objects",
        )
        .unwrap();
        assert_eq!(
            (p.grasp, p.task.clone(), p.form),
            (Some(2), vec![1], "json")
        );
        let p = read_pick(
            "```json\n{\"task_parts\": [\"#4\", 5]}\n```",
            None,
            "task_parts",
        )
        .unwrap();
        assert_eq!(p.task, vec![4, 5]);
    }

    #[test]
    fn copa_sentence_format() {
        let text = "<Start Analyzing>\nThe hammer {is} object 2; the nail is 1.\n<End Analyzing>\nObject Label: [2, 1]\n";
        let p = read_pick(text, Some("grasp_object"), "task_objects").unwrap();
        assert_eq!((p.grasp, p.task, p.form), (Some(2), vec![1], "copa"));
    }

    #[test]
    fn labelled_lines() {
        let text = "I think so.\nGrasp Label: [#3]\nTask Labels: [1, 4,]\n";
        let p = read_pick(text, Some("grasp_part"), "task_parts").unwrap();
        assert_eq!((p.grasp, p.task), (Some(3), vec![1, 4]));
    }

    #[test]
    fn no_marks_is_an_error() {
        let e = read_pick("I cannot see the image.", Some("g"), "t").unwrap_err();
        assert!(
            e.contains("names no marks") && e.contains("I cannot"),
            "{e}"
        );
    }
}
