#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! `missionc lsp` as an editor runs it: a child process speaking LSP over
//! stdin/stdout with Content-Length framed JSON-RPC.

#[path = "../../lsp/tests/it/client/mod.rs"]
mod client;

use client::Client;
use serde_json::{json, Value};

const URI: &str = "file:///tmp/r%C3%A9gions.mission";

fn utf16_pos(text: &str, needle: &str, shift: usize) -> (u32, u32) {
    let at = text.find(needle).unwrap() + shift;
    let before = &text[..at];
    let line = before.matches('\n').count() as u32;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, text[start..at].encode_utf16().count() as u32)
}

#[test]
fn an_editor_session_over_stdio() {
    let text = "// régions – 🚀\n\
                region start = box [0, 0] .. [1, 1];\n\
                region goal = box [1, 0] .. [2, 1] label green;\n\
                dynamics p { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 9; }\n\
                agent a { dynamics p; start start; hard: /* ≤ 🚀 */ ◇≤4 green; }\n";
    let mut c = Client::stdio(env!("CARGO_BIN_EXE_missionc"));
    let init = c.initialize();
    assert_eq!(init["capabilities"]["hoverProvider"], true);
    c.open(URI, 1, text);
    assert_eq!(c.checked(URI, 1), Vec::<Value>::new());

    // hover and definition after astral characters on the same line
    let green = utf16_pos(text, "green; }", 0);
    let h = c.call("textDocument/hover", Client::at(URI, green.0, green.1));
    let md = h["contents"]["value"].as_str().unwrap();
    assert!(md.contains("holds in `goal`"), "{md}");
    assert_eq!(h["range"]["start"]["character"], green.1);
    let d = c.call(
        "textDocument/definition",
        Client::at(URI, green.0, green.1 + 3),
    );
    let decl = utf16_pos(text, "green;\n", 0);
    assert_eq!(d[0]["range"]["start"]["line"], decl.0);
    assert_eq!(d[0]["range"]["start"]["character"], decl.1);
    assert_eq!(d[0]["uri"], URI);

    // an edit that breaks the hard specification's name
    c.change(URI, 2, green, (green.0, green.1 + 5), "blue");
    let diags = c.checked(URI, 2);
    assert_eq!(diags.len(), 1, "{diags:?}");
    assert_eq!(diags[0]["code"], "M0202");
    assert_eq!(diags[0]["range"]["start"]["character"], green.1);
    assert_eq!(diags[0]["severity"], 1);

    let r = c.request("textDocument/hover", json!({"bogus": true}));
    assert!(r.get("error").is_some() || r["result"].is_null(), "{r}");
    c.shutdown().unwrap();
}

#[test]
fn exit_without_shutdown_exits_with_status_1() {
    let mut c = Client::stdio(env!("CARGO_BIN_EXE_missionc"));
    c.initialize();
    c.notify("exit", Value::Null);
    let e = c.finish().unwrap_err();
    assert!(e.contains("exit status: 1"), "{e}");
}

#[test]
fn closing_the_input_after_shutdown_exits_with_status_0() {
    let mut c = Client::stdio(env!("CARGO_BIN_EXE_missionc"));
    c.initialize();
    let r = c.request("shutdown", Value::Null);
    assert_eq!(r["result"], Value::Null);
    c.finish().unwrap();
}
