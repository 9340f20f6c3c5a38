//! `copac run` against a local scripted OpenAI-compatible server
//! (`support/fake_openai.rs`, 127.0.0.1, ephemeral port): server faults
//! (429 with Retry-After, quota, 500, a stall past the timeout, truncated
//! and garbage JSON, a server without structured output), grounding
//! answers with a wrong mark or in CoPa's format, and a whole run whose
//! chatty, malformed program is repaired from the checker's diagnostics,
//! recorded and replayed offline. Every run is killed past a time limit,
//! and every test shows the API key in no file and no log.

#[path = "support/fake_openai.rs"]
mod fake_openai;
#[path = "support/vlm_harness.rs"]
mod harness;

use fake_openai::{FakeServer, Step};
use harness::*;
use std::path::Path;
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(30);
const FULL_LIMIT: Duration = Duration::from_secs(240);

/// Hammer scene marks: objects hammer #3, nail #4; parts handle #1,
/// nail.head #2, hammer.face #3.
const COARSE_JSON: &str =
    r#"{"reasoning": "The hammer strikes the nail.", "grasp_object": 3, "task_objects": [4]}"#;
const FINE_HAMMER: &str = "<Start Analyzing>\nThe handle is the long arrow; the face strikes.\n<End Analyzing>\nObject Label: [1, 3]\n";
const FINE_NAIL: &str =
    "<Start Analyzing>\nOnly the head is drawn.\n<End Analyzing>\nObject Label: [2]\n";

fn args<'a>(server: &'a str, rec: &'a str, out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec![
        "run",
        "Hammer the nail.",
        "--scene",
        rec,
        "--model",
        "fake-vlm",
        "--base-url",
        server,
        "--api-key-env",
        KEY_VAR,
        "-o",
        out,
        "--retry-backoff",
        "0.1",
    ];
    a.extend_from_slice(extra);
    a
}

fn status(code: u16, headers: &[(&str, &str)], body: &str) -> Step {
    Step::Status(
        code,
        headers
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect(),
        body.to_string(),
    )
}

const UNAUTHORIZED: &str = r#"{"error":{"message":"scripted stop","type":"invalid_request_error","code":"invalid_api_key"}}"#;

/// Every request carried the key as a bearer token (it is sent, just never stored).
fn assert_key_sent(server: &FakeServer) {
    for r in server.requests() {
        assert!(
            r.head.contains(&format!("Bearer {KEY}")),
            "no key in {}",
            r.head
        );
    }
}

fn finish(server: &FakeServer, out: &Path, ran: &Ran) {
    assert_key_sent(server);
    assert!(assert_no_key(&[out], ran) > 0, "no output files at all");
    assert_no_partial(out);
}

#[test]
fn rate_limit_waits_for_retry_after_and_4xx_is_not_retried() {
    let rec = recording("hammer_nail");
    let out = fresh_dir("rate_limit");
    let server = FakeServer::start(vec![
        status(
            429,
            &[("Retry-After", "1")],
            r#"{"error":{"message":"Rate limit reached","type":"requests","code":"rate_limit_exceeded"}}"#,
        ),
        Step::Answer(COARSE_JSON.into()),
        status(401, &[], UNAUTHORIZED),
    ]);
    let ran = run(
        &args(
            &server.base_url,
            rec.to_str().unwrap(),
            out.to_str().unwrap(),
            &[],
        ),
        LIMIT,
    );
    assert_eq!(ran.code, 6, "{}", ran.stderr);
    assert!(
        ran.stderr
            .contains("HTTP 429 rate_limit_exceeded: retry 1 of 4 in 1.0 s"),
        "{}",
        ran.stderr
    );
    assert!(
        ran.elapsed >= Duration::from_secs(1),
        "Retry-After not honoured"
    );
    assert!(
        ran.stderr
            .contains("HTTP 401 (invalid_api_key): scripted stop"),
        "{}",
        ran.stderr
    );
    // 429, then the coarse answer, then the fine request's 401, sent once.
    assert_eq!(server.requests().len(), 3);
    let coarse = read_json(&out.join("exchanges/01_coarse.response.json"));
    assert!(coarse["text"].as_str().unwrap().contains("grasp_object"));
    let summary = read_json(&out.join("run.json"));
    assert_eq!(summary["status"], "failed");
    finish(&server, &out, &ran);
}

#[test]
fn insufficient_quota_is_not_retried() {
    let rec = recording("hammer_nail");
    let out = fresh_dir("quota");
    let server = FakeServer::start(vec![status(
        429,
        &[("Retry-After", "1")],
        r#"{"error":{"message":"You exceeded your current quota","type":"insufficient_quota","code":"insufficient_quota"}}"#,
    )]);
    let ran = run(
        &args(
            &server.base_url,
            rec.to_str().unwrap(),
            out.to_str().unwrap(),
            &[],
        ),
        LIMIT,
    );
    assert_eq!(ran.code, 6, "{}", ran.stderr);
    assert!(
        ran.stderr.contains("insufficient_quota") && ran.stderr.contains("current quota"),
        "{}",
        ran.stderr
    );
    assert_eq!(
        server.requests().len(),
        1,
        "quota errors must not be retried"
    );
    finish(&server, &out, &ran);
}

#[test]
fn server_errors_are_retried_with_backoff_then_reported() {
    let rec = recording("hammer_nail");
    let out = fresh_dir("server_error");
    let body = r#"{"error":{"message":"upstream exploded","type":"server_error","code":null}}"#;
    let server = FakeServer::start(vec![
        status(500, &[], body),
        status(502, &[], "Bad Gateway"),
        status(500, &[], body),
    ]);
    let ran = run(
        &args(
            &server.base_url,
            rec.to_str().unwrap(),
            out.to_str().unwrap(),
            &["--retries", "2"],
        ),
        LIMIT,
    );
    assert_eq!(ran.code, 6, "{}", ran.stderr);
    assert_eq!(server.requests().len(), 3);
    assert!(
        ran.stderr.contains("HTTP 500: retry 1 of 2 in 0.1 s"),
        "{}",
        ran.stderr
    );
    assert!(
        ran.stderr.contains("HTTP 502: retry 2 of 2 in 0.2 s"),
        "{}",
        ran.stderr
    );
    assert!(ran.stderr.contains("upstream exploded"), "{}", ran.stderr);
    finish(&server, &out, &ran);
}

#[test]
fn a_stall_past_the_timeout_is_a_clear_bounded_error() {
    let rec = recording("hammer_nail");
    let out = fresh_dir("stall");
    let server = FakeServer::start(vec![
        Step::Stall(Duration::from_secs(20)),
        Step::Stall(Duration::from_secs(20)),
    ]);
    let ran = run(
        &args(
            &server.base_url,
            rec.to_str().unwrap(),
            out.to_str().unwrap(),
            &["--timeout", "0.5", "--retries", "1"],
        ),
        LIMIT,
    );
    assert_eq!(ran.code, 6, "{}", ran.stderr);
    assert!(
        ran.stderr
            .contains("no complete reply within the 0.5 s timeout"),
        "{}",
        ran.stderr
    );
    assert!(
        ran.elapsed < Duration::from_secs(15),
        "took {:?}",
        ran.elapsed
    );
    finish(&server, &out, &ran);
}

#[test]
fn truncated_and_garbage_json_are_clear_errors() {
    let rec = recording("hammer_nail");
    for (name, body, want) in [
        (
            "truncated",
            r#"{"choices":[{"message":{"role":"assistant","content":"Object Lab"#,
            "truncated",
        ),
        (
            "garbage",
            "<html><body>502 Bad Gateway</body></html>",
            "not JSON",
        ),
        ("empty_choices", r#"{"choices":[]}"#, "no `choices[0]`"),
    ] {
        let out = fresh_dir(name);
        let server = FakeServer::start(vec![Step::Raw(body.into())]);
        let ran = run(
            &args(
                &server.base_url,
                rec.to_str().unwrap(),
                out.to_str().unwrap(),
                &[],
            ),
            LIMIT,
        );
        assert_eq!(ran.code, 6, "{name}: {}", ran.stderr);
        assert!(
            ran.stderr.contains("not a valid chat completion") && ran.stderr.contains(want),
            "{name}: {}",
            ran.stderr
        );
        assert!(!ran.stderr.contains("panicked"), "{}", ran.stderr);
        assert_eq!(
            server.requests().len(),
            1,
            "{name}: a bad body is not retried"
        );
        finish(&server, &out, &ran);
    }
}

#[test]
fn a_wrong_mark_gets_one_corrective_round_then_a_clear_error() {
    let rec = recording("hammer_nail");
    let out = fresh_dir("wrong_mark");
    let server = FakeServer::start(vec![
        Step::Answer(
            "<Start Analyzing>\nThe hammer is 9.\n<End Analyzing>\nObject Label: [9, 4]\n".into(),
        ),
        Step::Answer("Object Label: [9]".into()),
    ]);
    let ran = run(
        &args(
            &server.base_url,
            rec.to_str().unwrap(),
            out.to_str().unwrap(),
            &[],
        ),
        LIMIT,
    );
    assert_eq!(ran.code, 6, "{}", ran.stderr);
    assert!(
        ran.stderr
            .contains("mark 9 is not in the image; the marks drawn are 1, 2, 3, 4"),
        "{}",
        ran.stderr
    );
    let reqs = server.requests();
    assert_eq!(reqs.len(), 2);
    let correction = reqs[1].last_user_text();
    assert!(
        correction.contains("mark 9 is not in the image"),
        "{correction}"
    );
    // The conversation carries the first answer.
    assert!(reqs[1].body.contains("The hammer is 9."));
    finish(&server, &out, &ran);
}

#[test]
fn without_structured_output_the_request_is_sent_again_as_text() {
    let rec = recording("hammer_nail");
    let out = fresh_dir("no_schema");
    let server = FakeServer::start(vec![
        status(
            400,
            &[],
            r#"{"error":{"message":"response_format json_schema is not supported","type":"invalid_request_error","code":null}}"#,
        ),
        Step::Answer(format!("Sure. {COARSE_JSON}")),
        status(401, &[], UNAUTHORIZED),
    ]);
    let ran = run(
        &args(
            &server.base_url,
            rec.to_str().unwrap(),
            out.to_str().unwrap(),
            &[],
        ),
        LIMIT,
    );
    assert_eq!(ran.code, 6, "{}", ran.stderr);
    let reqs = server.requests();
    assert_eq!(reqs.len(), 3, "{}", ran.stderr);
    assert!(reqs[0].json().get("response_format").is_some());
    assert!(reqs[1].json().get("response_format").is_none());
    assert!(
        reqs[2].json().get("response_format").is_none(),
        "the fallback sticks"
    );
    assert!(
        ran.stderr
            .contains("sending it again without `response_format`"),
        "{}",
        ran.stderr
    );
    assert!(
        ran.stderr.contains("coarse: picked grasp 3, task 4"),
        "{}",
        ran.stderr
    );
    finish(&server, &out, &ran);
}

/// The first answer: chatty, with two errors (a bare number, a misspelt constraint).
const CHATTY_BAD: &str = r#"Let me think about this step by step. The hammer's face (#3) must hit the
nail head (#2) squarely, so the face normal must be opposite the nail's normal
on one line, and the face should start a little above the nail.

```copa
copa 1
task "Hammer the nail."

grasp hammer.handle

pose above_nail {
  require colinear_opposite(hammer.face, nail.head)
  require at_offset(hammer.face.center, from: nail.head.center, along: nail.head.normal, by: 5)
}
then move down 6 cm
```

This should strike the nail."#;

/// The repair, in CoPa's own sentence format.
const COPA_SENTENCES: &str = r#"You are right, sorry. Here are the constraints again.

<Start Constraint>
1. Vector 3 and Vector 2 are on the same line, with the opposite direction.
2. The target position of Point 3 is 5 cm along Vector 2 from Point 2's current position.
<End Constraint>
<Start Subsequent Actions>
1. Move vertically down 6 cm.
<End Subsequent Actions>
"#;

#[test]
fn a_chatty_malformed_program_is_repaired_recorded_and_replayed() {
    let rec = recording("hammer_nail");
    let out = fresh_dir("full_live");
    let tape = fresh_dir("full_tape");
    let server = FakeServer::start(vec![
        Step::Answer(COARSE_JSON.into()),
        Step::Answer(FINE_HAMMER.into()),
        Step::Answer(FINE_NAIL.into()),
        Step::Answer(CHATTY_BAD.into()),
        Step::Answer(COPA_SENTENCES.into()),
    ]);
    let ran = run(
        &args(
            &server.base_url,
            rec.to_str().unwrap(),
            out.to_str().unwrap(),
            &["--record", tape.to_str().unwrap()],
        ),
        FULL_LIMIT,
    );
    assert_eq!(ran.code, 0, "{}\n{}", ran.stdout, ran.stderr);
    let reqs = server.requests();
    assert_eq!(reqs.len(), 5);
    // The repair request carries the diagnostics as `copac check` prints them.
    let repair = reqs[4].last_user_text();
    assert!(
        repair.contains("copa::unknown-name")
            && repair.contains("did you mean `collinear_opposite"),
        "{repair}"
    );
    assert!(repair.contains("a bare number has no unit"), "{repair}");
    // Images went as data URLs.
    assert!(reqs[0].body.contains("data:image/png;base64,"));
    let summary = read_json(&out.join("run.json"));
    assert_eq!(summary["status"], "planned", "{summary:#}");
    assert_eq!(summary["rounds_needed"], 2);
    assert_eq!(summary["grounded"]["grasp"]["part"], "handle");
    for f in [
        "images/objects.png",
        "images/parts_hammer.png",
        "images/parts_nail.png",
        "images/annotated.png",
        "rounds/1_diagnostics.txt",
        "rounds/2_program.copa",
        "program.copa",
        "report.txt",
        "trajectory.json",
        "results.mcap",
        "result.json",
        "exchanges/05_repair-1.request.json",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    let program = std::fs::read_to_string(out.join("program.copa")).unwrap();
    assert!(
        program.contains("collinear_opposite") && program.contains("move down 6 cm"),
        "{program}"
    );
    assert!(ran.stdout.contains("status: planned"), "{}", ran.stdout);
    finish(&server, &out, &ran);
    assert!(assert_no_key(&[&tape], &ran) >= 5);
    // Each image is stored once in the cassette.
    let images = std::fs::read_dir(tape.join("images")).unwrap().count();
    assert_eq!(images, 4, "objects, two crops, the annotated image");

    // Replay: no server, the same program and trajectory.
    let out2 = fresh_dir("full_replay");
    let ran2 = run(
        &[
            "run",
            "Hammer the nail.",
            "--scene",
            rec.to_str().unwrap(),
            "--replay",
            tape.to_str().unwrap(),
            "-o",
            out2.to_str().unwrap(),
        ],
        FULL_LIMIT,
    );
    assert_eq!(ran2.code, 0, "{}", ran2.stderr);
    assert_eq!(
        std::fs::read(out2.join("program.copa")).unwrap(),
        program.as_bytes()
    );
    assert_eq!(
        std::fs::read(out2.join("trajectory.json")).unwrap(),
        std::fs::read(out.join("trajectory.json")).unwrap()
    );
    assert_eq!(
        server.requests().len(),
        5,
        "replay never reaches the server"
    );
    assert_no_key(&[&out2], &ran2);

    // A request the cassette does not hold fails clearly.
    let out3 = fresh_dir("full_replay_miss");
    let ran3 = run(
        &[
            "run",
            "Hammer the nail, hard.",
            "--scene",
            rec.to_str().unwrap(),
            "--replay",
            tape.to_str().unwrap(),
            "-o",
            out3.to_str().unwrap(),
        ],
        LIMIT,
    );
    assert_eq!(ran3.code, 6, "{}", ran3.stderr);
    assert!(
        ran3.stderr
            .contains("has no answer for the `coarse` request"),
        "{}",
        ran3.stderr
    );
}
