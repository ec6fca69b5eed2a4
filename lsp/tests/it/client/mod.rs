//! A minimal LSP client for the tests and the benchmark: it speaks JSON-RPC
//! as JSON values, to the server in-process (`lsp_server::Connection::memory`,
//! every message parsed from and printed to JSON as on the wire) or to a
//! `missionc lsp` child over stdio (Content-Length framing).
#![allow(dead_code)]

use serde_json::{json, Value};
use std::io::{BufRead, BufReader, Write};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::Duration;

/// How long a test waits for one message before failing.
pub const TIMEOUT: Duration = Duration::from_secs(60);

enum Transport {
    Memory {
        sender: crossbeam_channel::Sender<lsp_server::Message>,
        server: Option<JoinHandle<Result<(), String>>>,
    },
    Stdio {
        stdin: Option<ChildStdin>,
        child: Child,
    },
}

pub struct Client {
    transport: Transport,
    incoming: mpsc::Receiver<Value>,
    next_id: i64,
    /// Every notification received, in order.
    pub notifications: Vec<Value>,
}

impl Client {
    /// A server on another thread of this process.
    pub fn memory() -> Client {
        let (server, client) = lsp_server::Connection::memory();
        let handle = std::thread::spawn(move || missionc_lsp::serve(&server));
        let (tx, incoming) = mpsc::channel();
        let receiver = client.receiver;
        std::thread::spawn(move || {
            for m in receiver {
                let mut v = serde_json::to_value(&m).expect("message serialises");
                v["jsonrpc"] = json!("2.0");
                if tx.send(v).is_err() {
                    break;
                }
            }
        });
        Client {
            transport: Transport::Memory {
                sender: client.sender,
                server: Some(handle),
            },
            incoming,
            next_id: 0,
            notifications: Vec::new(),
        }
    }

    /// `missionc lsp` as a child process.
    pub fn stdio(binary: &str) -> Client {
        let mut child = Command::new(binary)
            .arg("lsp")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("missionc lsp starts");
        let stdout = child.stdout.take().expect("piped stdout");
        let stdin = child.stdin.take();
        let (tx, incoming) = mpsc::channel();
        std::thread::spawn(move || {
            let mut r = BufReader::new(stdout);
            while let Some(v) = read_frame(&mut r) {
                if tx.send(v).is_err() {
                    break;
                }
            }
        });
        Client {
            transport: Transport::Stdio { stdin, child },
            incoming,
            next_id: 0,
            notifications: Vec::new(),
        }
    }

    /// Sends one JSON-RPC message.
    pub fn send(&mut self, v: Value) {
        match &mut self.transport {
            Transport::Memory { sender, .. } => {
                let text = v.to_string();
                let m: lsp_server::Message =
                    serde_json::from_str(&text).expect("a JSON-RPC message");
                sender.send(m).expect("server alive");
            }
            Transport::Stdio { stdin, .. } => {
                let text = v.to_string();
                let w = stdin.as_mut().expect("stdin open");
                write!(w, "Content-Length: {}\r\n\r\n{text}", text.len()).expect("write");
                w.flush().expect("flush");
            }
        }
    }

    fn recv(&mut self) -> Value {
        self.incoming
            .recv_timeout(TIMEOUT)
            .expect("a message from the server in time")
    }

    /// Sends a request and returns the whole response object; notifications
    /// that arrive meanwhile are kept.
    pub fn request(&mut self, method: &str, params: Value) -> Value {
        self.next_id += 1;
        let id = self.next_id;
        self.send(json!({"jsonrpc": "2.0", "id": id, "method": method, "params": params}));
        loop {
            let m = self.recv();
            if m.get("id") == Some(&json!(id)) && m.get("method").is_none() {
                return m;
            }
            self.notifications.push(m);
        }
    }

    /// A request's `result` (panics on an error response).
    pub fn call(&mut self, method: &str, params: Value) -> Value {
        let r = self.request(method, params);
        assert!(r.get("error").is_none(), "{method}: {r}");
        r["result"].clone()
    }

    pub fn notify(&mut self, method: &str, params: Value) {
        self.send(json!({"jsonrpc": "2.0", "method": method, "params": params}));
    }

    /// `initialize` and `initialized`; returns the server's result.
    pub fn initialize(&mut self) -> Value {
        self.initialize_with(Value::Null)
    }

    /// `initialize` with `initializationOptions`, and `initialized`.
    pub fn initialize_with(&mut self, options: Value) -> Value {
        let r = self.call(
            "initialize",
            json!({"processId": null, "rootUri": null, "capabilities": {},
                   "initializationOptions": options}),
        );
        self.notify("initialized", json!({}));
        r
    }

    /// `initialize` with one workspace folder, and `initialized`.
    pub fn initialize_in(&mut self, folder: &str) -> Value {
        let r = self.call(
            "initialize",
            json!({"processId": null, "rootUri": folder, "capabilities": {},
                   "workspaceFolders": [{"uri": folder, "name": "w"}]}),
        );
        self.notify("initialized", json!({}));
        r
    }

    /// The diagnostics publications received so far for `uri` at `version`.
    pub fn publications(&self, uri: &str, version: i64) -> Vec<Value> {
        self.notifications
            .iter()
            .filter(|m| {
                m["method"] == "textDocument/publishDiagnostics"
                    && m["params"]["uri"] == uri
                    && m["params"]["version"] == version
            })
            .map(|m| m["params"]["diagnostics"].clone())
            .collect()
    }

    pub fn open(&mut self, uri: &str, version: i64, text: &str) {
        self.notify(
            "textDocument/didOpen",
            json!({"textDocument": {"uri": uri, "languageId": "mission", "version": version, "text": text}}),
        );
    }

    /// Replaces `[start, end)` (LSP positions) with `text`.
    pub fn change(
        &mut self,
        uri: &str,
        version: i64,
        start: (u32, u32),
        end: (u32, u32),
        text: &str,
    ) {
        self.notify(
            "textDocument/didChange",
            json!({
                "textDocument": {"uri": uri, "version": version},
                "contentChanges": [{
                    "range": {"start": {"line": start.0, "character": start.1},
                              "end": {"line": end.0, "character": end.1}},
                    "text": text
                }]
            }),
        );
    }

    /// Replaces the whole text.
    pub fn change_all(&mut self, uri: &str, version: i64, text: &str) {
        self.notify(
            "textDocument/didChange",
            json!({
                "textDocument": {"uri": uri, "version": version},
                "contentChanges": [{"text": text}]
            }),
        );
    }

    /// Waits for the server's `$/missionc/checked` of `uri` at `version` and
    /// returns the diagnostics last published for it.
    pub fn checked(&mut self, uri: &str, version: i64) -> Vec<Value> {
        let is_done = |m: &Value| {
            m["method"] == "$/missionc/checked"
                && m["params"]["uri"] == uri
                && m["params"]["version"] == version
        };
        while !self.notifications.iter().any(is_done) {
            let m = self.recv();
            self.notifications.push(m);
        }
        let last = self
            .notifications
            .iter()
            .rev()
            .find(|m| {
                m["method"] == "textDocument/publishDiagnostics"
                    && m["params"]["uri"] == uri
                    && m["params"]["version"] == version
            })
            .expect("diagnostics published before checked");
        last["params"]["diagnostics"]
            .as_array()
            .cloned()
            .unwrap_or_default()
    }

    /// Waits for the first diagnostics published for `uri` at `version`
    /// (the language stage's) and returns how many there were.
    pub fn published(&mut self, uri: &str, version: i64) -> usize {
        let is_it = |m: &Value| {
            m["method"] == "textDocument/publishDiagnostics"
                && m["params"]["uri"] == uri
                && m["params"]["version"] == version
        };
        loop {
            if let Some(m) = self.notifications.iter().find(|m| is_it(m)) {
                return m["params"]["diagnostics"].as_array().map_or(0, Vec::len);
            }
            let m = self.recv();
            self.notifications.push(m);
        }
    }

    /// Position arguments of a text-document request.
    pub fn at(uri: &str, line: u32, character: u32) -> Value {
        json!({"textDocument": {"uri": uri}, "position": {"line": line, "character": character}})
    }

    /// `shutdown` then `exit`; returns how the server ended (in-process: its
    /// result; stdio: whether the exit status was 0).
    pub fn shutdown(mut self) -> Result<(), String> {
        let r = self.request("shutdown", Value::Null);
        assert_eq!(r["result"], Value::Null, "{r}");
        self.notify("exit", Value::Null);
        self.finish()
    }

    /// Closes the connection and waits for the server to end.
    pub fn finish(mut self) -> Result<(), String> {
        match &mut self.transport {
            Transport::Memory { server, sender } => {
                let (dead, _) = crossbeam_channel::unbounded();
                *sender = dead;
                let h = server.take().expect("joined once");
                h.join().map_err(|_| "server panicked".to_string())?
            }
            Transport::Stdio { stdin, child } => {
                drop(stdin.take());
                let status = child.wait().map_err(|e| e.to_string())?;
                if status.success() {
                    Ok(())
                } else {
                    Err(format!("exit status {status}"))
                }
            }
        }
    }
}

/// Reads one Content-Length framed message.
fn read_frame(r: &mut impl BufRead) -> Option<Value> {
    let mut length = None;
    loop {
        let mut line = String::new();
        if r.read_line(&mut line).ok()? == 0 {
            return None;
        }
        let line = line.trim_end();
        if line.is_empty() {
            break;
        }
        if let Some(v) = line.strip_prefix("Content-Length: ") {
            length = v.parse::<usize>().ok();
        }
    }
    let mut buf = vec![0; length?];
    r.read_exact(&mut buf).ok()?;
    serde_json::from_slice(&buf).ok()
}
