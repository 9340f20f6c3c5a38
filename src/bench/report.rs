//! Bench results as the paper's Table I, a failure histogram, Markdown and
//! JSON; and merging result files from several runs.
//!
//! A results file is either the JSON object [`to_json`] writes
//! (`{"format": "copac.bench/1", "cases": [...]}`) or JSON lines, one case
//! per line, as `copac bench tasks --task T --seed S` prints them. Every
//! figure is a simulated outcome and is labelled so.

use super::case::{CaseResult, Stage};
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// The format tag of a results file.
pub const FORMAT: &str = "copac.bench/1";

/// Values in first-seen order, without repeats.
fn ordered<'a>(items: impl Iterator<Item = &'a str>) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for i in items {
        if !out.iter().any(|o| o == i) {
            out.push(i.to_string());
        }
    }
    out
}

/// (successes, cases) per source and task.
type Counts = BTreeMap<(String, String), (usize, usize)>;

fn counts(results: &[CaseResult]) -> Counts {
    let mut m = Counts::new();
    for r in results {
        let e = m.entry((r.source.clone(), r.task.clone())).or_default();
        e.0 += r.success as usize;
        e.1 += 1;
    }
    m
}

fn seeds_text(results: &[CaseResult]) -> String {
    let (lo, hi) = results.iter().fold((u64::MAX, 0), |(lo, hi), r| {
        (lo.min(r.seed), hi.max(r.seed))
    });
    if results.is_empty() {
        "no cases".into()
    } else if lo == hi {
        format!("seed {lo}")
    } else {
        format!("seeds {lo}–{hi}")
    }
}

/// One cell of Table I: "successes/cases", or "-".
fn cell(c: &Counts, source: &str, task: &str) -> String {
    c.get(&(source.to_string(), task.to_string()))
        .map_or("-".to_string(), |(k, n)| format!("{k}/{n}"))
}

/// (successes, cases, percent) of one source over all tasks.
fn total(c: &Counts, source: &str) -> (usize, usize, f64) {
    let (k, n) = c
        .iter()
        .filter(|((so, _), _)| so == source)
        .fold((0, 0), |(k, n), (_, (a, b))| (k + a, n + b));
    let p = if n > 0 {
        100.0 * k as f64 / n as f64
    } else {
        0.0
    };
    (k, n, p)
}

/// Cases per failure stage of one source.
fn stage_count(results: &[CaseResult], source: &str, stage: Stage) -> usize {
    results
        .iter()
        .filter(|r| r.source == source && r.stage == stage)
        .count()
}

/// Table I: successes per task and source, and the totals.
pub fn table(results: &[CaseResult]) -> String {
    let sources = ordered(results.iter().map(|r| r.source.as_str()));
    let tasks = ordered(results.iter().map(|r| r.task.as_str()));
    let c = counts(results);
    let mut s = format!(
        "Table I (simulated in rapier3d-f64, {}): tasks done / cases\n{:<18}",
        seeds_text(results),
        "task"
    );
    for src in &sources {
        let _ = write!(s, " {src:>12}");
    }
    s.push('\n');
    for t in &tasks {
        let _ = write!(s, "{t:<18}");
        for src in &sources {
            let _ = write!(s, " {:>12}", cell(&c, src, t));
        }
        s.push('\n');
    }
    let _ = write!(s, "{:<18}", "total");
    let mut percent = format!("{:<18}", "");
    for src in &sources {
        let (k, n, p) = total(&c, src);
        let _ = write!(s, " {:>12}", format!("{k}/{n}"));
        let _ = write!(percent, " {:>12}", format!("{p:.1} %"));
    }
    s.push('\n');
    s.push_str(percent.trim_end());
    s.push('\n');
    s
}

/// Failure reasons per source: how many cases stopped at each stage.
pub fn histogram(results: &[CaseResult]) -> String {
    let sources = ordered(results.iter().map(|r| r.source.as_str()));
    let mut s = format!(
        "failures by stage (simulated, {})\n{:<24}",
        seeds_text(results),
        "stage"
    );
    for src in &sources {
        let _ = write!(s, " {src:>12}");
    }
    s.push('\n');
    for stage in Stage::FAILURES {
        let _ = write!(s, "{:<24}", stage.label());
        for src in &sources {
            let _ = write!(s, " {:>12}", stage_count(results, src, stage));
        }
        s.push('\n');
    }
    s
}

/// One line per failed case: task, seed, source, stage and reason.
pub fn failures(results: &[CaseResult]) -> String {
    let mut s = String::new();
    for r in results.iter().filter(|r| !r.success) {
        let _ = writeln!(
            s,
            "failed: {} seed {} ({}): {}: {}",
            r.task,
            r.seed,
            r.source,
            r.stage.label(),
            r.reason
        );
    }
    s
}

/// Median of the case wall times, seconds (plan + simulation).
pub fn median_wall(results: &[CaseResult]) -> Option<f64> {
    let mut v: Vec<f64> = results
        .iter()
        .map(|r| r.plan_wall_s + r.sim_wall_s)
        .collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

/// The results as Markdown: Table I, the histogram, the failures.
pub fn markdown(results: &[CaseResult]) -> String {
    let sources = ordered(results.iter().map(|r| r.source.as_str()));
    let tasks = ordered(results.iter().map(|r| r.task.as_str()));
    let c = counts(results);
    let mut s = format!(
        "# CoPa-bench (simulated)\n\nTasks done in the rapier3d-f64 simulation, {}; \
         success judged by each task's predicate on the simulated outcome.\n\n| task |",
        seeds_text(results)
    );
    for src in &sources {
        let _ = write!(s, " {src} |");
    }
    s.push_str("\n|---|");
    s.push_str(&"---:|".repeat(sources.len()));
    s.push('\n');
    for t in &tasks {
        let _ = write!(s, "| {t} |");
        for src in &sources {
            let _ = write!(s, " {} |", cell(&c, src, t));
        }
        s.push('\n');
    }
    s.push_str("| **total** |");
    for src in &sources {
        let (k, n, p) = total(&c, src);
        let _ = write!(s, " **{k}/{n} ({p:.1} %)** |");
    }
    s.push_str("\n\n## Failures by stage\n\n| stage |");
    for src in &sources {
        let _ = write!(s, " {src} |");
    }
    s.push_str("\n|---|");
    s.push_str(&"---:|".repeat(sources.len()));
    s.push('\n');
    for stage in Stage::FAILURES {
        let _ = write!(s, "| {} |", stage.label());
        for src in &sources {
            let _ = write!(s, " {} |", stage_count(results, src, stage));
        }
        s.push('\n');
    }
    let failed: Vec<&CaseResult> = results.iter().filter(|r| !r.success).collect();
    if !failed.is_empty() {
        s.push_str("\n## Failed cases\n\n| task | seed | source | stage | reason |\n|---|---:|---|---|---|\n");
        for r in failed {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} |",
                r.task,
                r.seed,
                r.source,
                r.stage.label(),
                r.reason.replace('|', "\\|").replace('\n', " ")
            );
        }
    }
    s
}

/// The results file.
pub fn to_json(results: &[CaseResult]) -> Value {
    json!({
        "format": FORMAT,
        "simulated": true,
        "cases": results,
    })
}

/// Reads one results file (the JSON object or JSON lines).
pub fn parse(name: &str, text: &str) -> Result<Vec<CaseResult>, String> {
    let trimmed = text.trim_start();
    if trimmed.starts_with('{') {
        if let Ok(v) = serde_json::from_str::<Value>(text) {
            if v.get("format").is_some() {
                let format = v.get("format").and_then(Value::as_str).unwrap_or("");
                if format != FORMAT {
                    return Err(format!("{name}: format is {format:?}, expected {FORMAT:?}"));
                }
                let cases = v.get("cases").cloned().unwrap_or(Value::Null);
                return serde_json::from_value(cases).map_err(|e| format!("{name}: `cases`: {e}"));
            }
        }
    }
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str::<CaseResult>(l)
                .map_err(|e| format!("{name}:{}: not a bench case: {e}", i + 1))
        })
        .collect()
}

/// Joins results files; the same (source, task, seed) twice is an error.
pub fn merge(files: &[(String, String)]) -> Result<Vec<CaseResult>, String> {
    let mut seen: BTreeMap<(String, String, u64), String> = BTreeMap::new();
    let mut out = Vec::new();
    for (name, text) in files {
        for case in parse(name, text)? {
            let key = (case.source.clone(), case.task.clone(), case.seed);
            if let Some(first) = seen.insert(key, name.clone()) {
                return Err(format!(
                    "{name}: {} seed {} ({}) is also in {first}",
                    case.task, case.seed, case.source
                ));
            }
            out.push(case);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case(task: &str, seed: u64, source: &str, stage: Stage) -> CaseResult {
        CaseResult {
            task: task.into(),
            seed,
            source: source.into(),
            success: stage == Stage::Success,
            stage,
            reason: "r".into(),
            trajectory_s: 1.0,
            plan_wall_s: 0.5,
            sim_wall_s: 0.25,
        }
    }

    #[test]
    fn the_table_counts_per_task_and_source() {
        let r = vec![
            case("spoon_cup", 1, "reference", Stage::Success),
            case("spoon_cup", 2, "reference", Stage::TaskFailed),
            case("spoon_cup", 1, "rules", Stage::Grounding),
        ];
        let t = table(&r);
        assert!(t.contains("simulated"), "{t}");
        assert!(
            t.contains("1/2") && t.contains("0/1") && t.contains("50.0 %"),
            "{t}"
        );
        let h = histogram(&r);
        assert!(
            h.lines()
                .any(|l| l.starts_with("grounding") && l.ends_with('1')),
            "{h}"
        );
        let md = markdown(&r);
        assert!(md.contains("| spoon_cup | 1/2 | 0/1 |"), "{md}");
        assert_eq!(median_wall(&r), Some(0.75));
    }

    #[test]
    fn merge_joins_files_and_refuses_duplicates() {
        let a =
            serde_json::to_string(&to_json(&[case("a", 1, "reference", Stage::Success)])).unwrap();
        let b = serde_json::to_string(&case("a", 2, "reference", Stage::Solve)).unwrap();
        let merged = merge(&[("a.json".into(), a.clone()), ("b.jsonl".into(), b)]).unwrap();
        assert_eq!(merged.len(), 2);
        let e = merge(&[("a.json".into(), a.clone()), ("c.json".into(), a)]).unwrap_err();
        assert!(e.contains("also in a.json"), "{e}");
        let e = parse("x.jsonl", "{\"task\": 1}\n").unwrap_err();
        assert!(e.starts_with("x.jsonl:1:"), "{e}");
    }
}
