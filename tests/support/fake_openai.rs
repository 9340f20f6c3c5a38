//! A scripted OpenAI-compatible server for tests, on 127.0.0.1 and an
//! ephemeral port. Each request to `POST /v1/chat/completions` takes the
//! next step of the script: an answer, an error status (with headers), a
//! raw body, or a stall. Every request is kept (headers and body) so a test
//! can look at what copac sent. Past the script's end it answers 500
//! "script exhausted" (copac then fails, visibly).

#![allow(dead_code)]

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// One scripted reply.
#[derive(Clone, Debug)]
pub enum Step {
    /// 200 with a chat completion whose content is this text.
    Answer(String),
    /// This status, extra headers and a body.
    Status(u16, Vec<(String, String)>, String),
    /// 200 with exactly this body.
    Raw(String),
    /// Read the request, then say nothing for this long, then close.
    Stall(Duration),
}

/// A chat completion body with `content`.
pub fn completion(content: &str) -> String {
    serde_json::json!({
        "id": "chatcmpl-test", "object": "chat.completion", "model": "fake",
        "choices": [{"index": 0, "finish_reason": "stop",
                     "message": {"role": "assistant", "content": content}}]
    })
    .to_string()
}

/// What the server received.
#[derive(Clone, Debug)]
pub struct Received {
    pub head: String,
    pub body: String,
}

impl Received {
    pub fn json(&self) -> serde_json::Value {
        serde_json::from_str(&self.body).unwrap_or(serde_json::Value::Null)
    }
    /// The text of the last user message.
    pub fn last_user_text(&self) -> String {
        let v = self.json();
        let msgs = v["messages"].as_array().cloned().unwrap_or_default();
        let last = msgs
            .iter()
            .rev()
            .find(|m| m["role"] == "user")
            .cloned()
            .unwrap_or_default();
        last["content"]
            .as_array()
            .map(|parts| {
                parts
                    .iter()
                    .filter_map(|p| p["text"].as_str())
                    .collect::<Vec<_>>()
                    .join("\n")
            })
            .unwrap_or_default()
    }
}

pub struct FakeServer {
    pub base_url: String,
    pub received: Arc<Mutex<Vec<Received>>>,
}

fn read_request(stream: &mut TcpStream) -> Option<Received> {
    stream
        .set_read_timeout(Some(Duration::from_secs(10)))
        .ok()?;
    let mut buf = Vec::new();
    let mut chunk = [0u8; 65536];
    let head_end = loop {
        let n = stream.read(&mut chunk).ok()?;
        if n == 0 {
            return None;
        }
        buf.extend_from_slice(&chunk[..n]);
        if let Some(i) = buf.windows(4).position(|w| w == b"\r\n\r\n") {
            break i + 4;
        }
    };
    let head = String::from_utf8_lossy(&buf[..head_end]).to_string();
    let length = head
        .lines()
        .find_map(|l| {
            let (k, v) = l.split_once(':')?;
            k.eq_ignore_ascii_case("content-length")
                .then(|| v.trim().parse::<usize>().ok())?
        })
        .unwrap_or(0);
    while buf.len() < head_end + length {
        let n = stream.read(&mut chunk).ok()?;
        if n == 0 {
            break;
        }
        buf.extend_from_slice(&chunk[..n]);
    }
    let body = String::from_utf8_lossy(&buf[head_end..]).to_string();
    Some(Received { head, body })
}

fn respond(stream: &mut TcpStream, status: u16, headers: &[(String, String)], body: &str) {
    let reason = match status {
        200 => "OK",
        400 => "Bad Request",
        429 => "Too Many Requests",
        500 => "Internal Server Error",
        _ => "Status",
    };
    let mut out = format!(
        "HTTP/1.1 {status} {reason}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n",
        body.len()
    );
    for (k, v) in headers {
        out.push_str(&format!("{k}: {v}\r\n"));
    }
    out.push_str("\r\n");
    out.push_str(body);
    let _ = stream.write_all(out.as_bytes());
    let _ = stream.flush();
}

impl FakeServer {
    /// Starts the server with its script.
    pub fn start(script: Vec<Step>) -> FakeServer {
        let listener = TcpListener::bind("127.0.0.1:0").expect("bind 127.0.0.1:0");
        let port = listener.local_addr().expect("addr").port();
        let received = Arc::new(Mutex::new(Vec::new()));
        let seen = received.clone();
        std::thread::spawn(move || {
            let mut script = script.into_iter();
            for stream in listener.incoming() {
                let Ok(mut stream) = stream else { continue };
                let Some(req) = read_request(&mut stream) else {
                    continue;
                };
                seen.lock().unwrap().push(req);
                match script.next() {
                    Some(Step::Answer(text)) => respond(&mut stream, 200, &[], &completion(&text)),
                    Some(Step::Status(code, headers, body)) => {
                        respond(&mut stream, code, &headers, &body)
                    }
                    Some(Step::Raw(body)) => respond(&mut stream, 200, &[], &body),
                    Some(Step::Stall(d)) => {
                        // Hold the connection open, silent, off the accept loop.
                        std::thread::spawn(move || {
                            std::thread::sleep(d);
                            drop(stream);
                        });
                    }
                    None => respond(
                        &mut stream,
                        500,
                        &[],
                        r#"{"error":{"message":"script exhausted","type":"server_error","code":null}}"#,
                    ),
                }
            }
        });
        FakeServer {
            base_url: format!("http://127.0.0.1:{port}/v1"),
            received,
        }
    }

    pub fn requests(&self) -> Vec<Received> {
        self.received.lock().unwrap().clone()
    }
}
