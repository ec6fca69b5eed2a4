#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! The language server driven with JSON-RPC messages, in-process.

use crate::client;

use client::Client;
use serde_json::{json, Value};

const CASE_STUDY: &str = include_str!("../../../tests/fixtures/partition.mission");
const URI: &str = "file:///work/case_study.mission";

/// The LSP position (0-based line, UTF-16 column) of the `nth` (0-based)
/// occurrence of `needle` in `text`, plus `shift` bytes; computed here, not
/// by the server's line index.
fn pos(text: &str, needle: &str, nth: usize, shift: usize) -> (u32, u32) {
    let at = text
        .match_indices(needle)
        .nth(nth)
        .unwrap_or_else(|| panic!("`{needle}` #{nth} in the text"))
        .0
        + shift;
    utf16(text, at)
}

fn utf16(text: &str, at: usize) -> (u32, u32) {
    let before = &text[..at];
    let line = before.matches('\n').count();
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    (line as u32, text[start..at].encode_utf16().count() as u32)
}

fn started() -> Client {
    let mut c = Client::memory();
    c.initialize();
    c
}

fn opened(text: &str) -> Client {
    let mut c = started();
    c.open(URI, 1, text);
    c
}

fn hover(c: &mut Client, (line, ch): (u32, u32)) -> Value {
    c.call("textDocument/hover", Client::at(URI, line, ch))
}

fn hover_text(c: &mut Client, at: (u32, u32)) -> String {
    let h = hover(c, at);
    h["contents"]["value"]
        .as_str()
        .unwrap_or_else(|| panic!("hover at {at:?}: {h}"))
        .to_string()
}

fn range_start(v: &Value) -> (u32, u32) {
    (
        v["range"]["start"]["line"].as_u64().unwrap() as u32,
        v["range"]["start"]["character"].as_u64().unwrap() as u32,
    )
}

#[test]
fn initialize_announces_the_features() {
    let mut c = Client::memory();
    let r = c.initialize();
    let caps = &r["capabilities"];
    assert_eq!(caps["positionEncoding"], "utf-16");
    assert_eq!(caps["textDocumentSync"]["change"], 2, "incremental sync");
    for f in [
        "hoverProvider",
        "definitionProvider",
        "referencesProvider",
        "documentSymbolProvider",
    ] {
        assert_eq!(caps[f], true, "{f}");
    }
    assert!(caps["completionProvider"].is_object());
    assert_eq!(caps["renameProvider"]["prepareProvider"], true);
    assert_eq!(caps["codeActionProvider"]["codeActionKinds"][0], "quickfix");
    let legend = &caps["semanticTokensProvider"]["legend"];
    assert_eq!(legend["tokenTypes"][0], "operator");
    assert_eq!(legend["tokenModifiers"][0], "temporal");
    assert_eq!(r["serverInfo"]["name"], "missionc");
    c.shutdown().unwrap();
}

#[test]
fn case_study_is_clean_and_navigable() {
    let mut c = opened(CASE_STUDY);
    assert_eq!(c.checked(URI, 1), Vec::<Value>::new());

    // hover on the label `a` in `hard: □ ¬a;` (after two non-ASCII operators)
    let a = pos(CASE_STUDY, "hard: □ ¬a", 0, "hard: □ ¬".len());
    let h = hover(&mut c, a);
    assert_eq!(range_start(&h), a);
    assert_eq!(h["range"]["end"]["character"], a.1 + 1);
    let text = h["contents"]["value"].as_str().unwrap();
    assert!(text.contains("label a"), "{text}");
    assert!(text.contains("holds in `r9`, `r11`, `r12`"), "{text}");
    assert!(text.contains("used 2 times"), "{text}");
    assert!(text.contains("agent `ag2`, hard"), "{text}");

    // hover on a region: its box as written and as numbers, its labels, its uses
    let r5 = pos(CASE_STUDY, "r5,", 0, 0);
    let text = hover_text(&mut c, r5);
    assert!(
        text.contains("region r5 = box [0.00, 0.25] .. [0.25, 0.700]"),
        "{text}"
    );
    assert!(text.contains("box [0, 0.25] .. [0.25, 0.7]"), "{text}");
    assert!(text.contains("labels: `b`"), "{text}");
    assert!(text.contains("line 46: label `b`"), "{text}");

    // definition of the dynamics an agent names, and of the agent an operator names
    let plant_use = pos(CASE_STUDY, "dynamics plant;", 0, "dynamics ".len());
    let d = c.call(
        "textDocument/definition",
        Client::at(URI, plant_use.0, plant_use.1),
    );
    assert_eq!(d.as_array().unwrap().len(), 1);
    assert_eq!(range_start(&d[0]), pos(CASE_STUDY, "plant {", 0, 0));
    assert_eq!(d[0]["uri"], URI);
    let op = pos(CASE_STUDY, "operator ag1", 0, "operator ".len());
    let d = c.call("textDocument/definition", Client::at(URI, op.0, op.1 + 2));
    assert_eq!(
        range_start(&d[0]),
        pos(CASE_STUDY, "agent ag1", 0, "agent ".len())
    );

    // definition of a region used as a start
    let start = pos(CASE_STUDY, "start r16", 0, "start ".len());
    let d = c.call("textDocument/definition", Client::at(URI, start.0, start.1));
    assert_eq!(
        range_start(&d[0]),
        pos(CASE_STUDY, "region r16", 0, "region ".len())
    );

    // references of the label `b`: its declaration and the two soft uses
    let b = pos(CASE_STUDY, "label b", 0, "label ".len());
    let mut params = Client::at(URI, b.0, b.1);
    params["context"] = json!({"includeDeclaration": true});
    let refs = c.call("textDocument/references", params.clone());
    let starts: Vec<(u32, u32)> = refs.as_array().unwrap().iter().map(range_start).collect();
    assert_eq!(
        starts,
        vec![
            b,
            pos(CASE_STUDY, "□ ¬b", 0, "□ ¬".len()),
            pos(CASE_STUDY, "□ ¬b", 1, "□ ¬".len()),
        ]
    );
    params["context"] = json!({"includeDeclaration": false});
    let refs = c.call("textDocument/references", params);
    assert_eq!(refs.as_array().unwrap().len(), 2);

    // references of the dynamics and of an agent
    let plant = pos(CASE_STUDY, "plant {", 0, 0);
    let mut params = Client::at(URI, plant.0, plant.1);
    params["context"] = json!({"includeDeclaration": true});
    let refs = c.call("textDocument/references", params);
    assert_eq!(refs.as_array().unwrap().len(), 3, "{refs}");
    let ag1 = pos(CASE_STUDY, "agent ag1", 0, "agent ".len());
    let mut params = Client::at(URI, ag1.0, ag1.1);
    params["context"] = json!({"includeDeclaration": false});
    let refs = c.call("textDocument/references", params);
    let starts: Vec<(u32, u32)> = refs.as_array().unwrap().iter().map(range_start).collect();
    assert_eq!(
        starts,
        vec![pos(CASE_STUDY, "operator ag1", 0, "operator ".len())]
    );

    // nothing under the cursor: null
    let comment = pos(CASE_STUDY, "The case study", 0, 0);
    assert_eq!(hover(&mut c, comment), Value::Null);
    c.shutdown().unwrap();
}

#[test]
fn positions_are_utf16_with_non_ascii_text_on_the_line() {
    // `🚀` is 4 bytes and 2 UTF-16 units; `□`, `¬` and `◇` are 3 or 2 bytes
    // and 1 unit: byte or scalar columns would be off on these lines.
    let text = "region r1 = box [0] .. [1]; /* 🚀 */ region r2 = box [1] .. [2] label goal;\n\
                dynamics p { A = [[0]]; B = [[1]]; u_max = 1; }\n\
                agent a { dynamics p; start r1; hard: /* 🚀🚀 */ □ ¬r2 ∧ ◇ goal; soft: /* é */ ◇ nowhere; }\n";
    let mut c = opened(text);
    let diags = c.checked(URI, 1);
    assert_eq!(diags.len(), 1, "{diags:?}");
    let d = &diags[0];
    assert_eq!(d["code"], "M0202");
    let at = pos(text, "nowhere", 0, 0);
    assert_eq!(range_start(d), at);
    assert_eq!(
        d["range"]["end"]["character"],
        at.1 + "nowhere".len() as u32
    );
    assert_eq!(
        at.1,
        text.lines().nth(2).unwrap()[..text.lines().nth(2).unwrap().find("nowhere").unwrap()]
            .encode_utf16()
            .count() as u32
    );

    // hover at UTF-16 columns after astral characters
    let r2 = pos(text, "r2 ∧", 0, 0);
    assert!(hover_text(&mut c, r2).contains("region r2 = box [1] .. [2]"));
    let goal = pos(text, "goal;", 0, 0);
    let h = hover(&mut c, goal);
    assert_eq!(range_start(&h), goal);
    assert!(h["contents"]["value"]
        .as_str()
        .unwrap()
        .contains("label goal"));
    // the declaration after `🚀` on line 0
    let r2_decl = pos(text, "r2 = box", 0, 0);
    let d = c.call("textDocument/definition", Client::at(URI, goal.0, goal.1));
    assert_eq!(range_start(&d[0]), pos(text, "goal;", 0, 0));
    let d = c.call("textDocument/definition", Client::at(URI, r2.0, r2.1));
    assert_eq!(range_start(&d[0]), r2_decl);
    // a column inside the surrogate pair of `🚀`, and past the end of a line
    let rocket = pos(text, "🚀", 0, 0);
    assert_eq!(hover(&mut c, (rocket.0, rocket.1 + 1)), Value::Null);
    assert_eq!(hover(&mut c, (0, 10_000)), Value::Null);
    assert_eq!(hover(&mut c, (99, 0)), Value::Null);
    c.shutdown().unwrap();
}

#[test]
fn changes_are_applied_and_rechecked() {
    let mut c = opened(CASE_STUDY);
    assert!(c.checked(URI, 1).is_empty());
    // `¬a` → `¬zz` in the hard specification of ag1
    let a = pos(CASE_STUDY, "hard: □ ¬a", 0, "hard: □ ¬".len());
    c.change(URI, 2, a, (a.0, a.1 + 1), "zz");
    let diags = c.checked(URI, 2);
    assert_eq!(diags.len(), 1, "{diags:?}");
    assert_eq!(diags[0]["code"], "M0202");
    assert_eq!(range_start(&diags[0]), a);
    assert!(diags[0]["message"].as_str().unwrap().contains("`zz`"));
    // hover answers on the changed text at once (the request waits for it)
    c.change(URI, 3, (0, 0), (0, 0), "// a new first line\n");
    let r1 = pos(CASE_STUDY, "start r1", 0, "start ".len());
    let text = hover_text(&mut c, (r1.0 + 1, r1.1));
    assert!(text.contains("region r1"), "{text}");
    assert!(text.contains("line 67: agent `ag1`, start"), "{text}");
    // undo both edits: clean again
    c.change(URI, 4, (0, 0), (1, 0), "");
    c.change(URI, 5, a, (a.0, a.1 + 2), "a");
    assert!(c.checked(URI, 5).is_empty());
    // a whole-text change
    c.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": URI, "version": 6}, "contentChanges": [{"text": "region r1 = box [0] .. ;"}]}),
    );
    let diags = c.checked(URI, 6);
    assert_eq!(diags[0]["code"], "M0106", "{diags:?}");
    // closing clears the diagnostics
    c.notify(
        "textDocument/didClose",
        json!({"textDocument": {"uri": URI}}),
    );
    let r = c.request("textDocument/hover", Client::at(URI, 0, 8));
    assert_eq!(r["result"], Value::Null);
    let last = c
        .notifications
        .iter()
        .rev()
        .find(|m| m["method"] == "textDocument/publishDiagnostics")
        .unwrap();
    assert_eq!(last["params"]["diagnostics"], json!([]));
    c.shutdown().unwrap();
}

#[test]
fn feasibility_diagnostics_arrive_with_the_model_stage() {
    // parses and checks, but the goal region is walled off: the plan search
    // (the model stage) reports it, as `missionc check` does
    let text = include_str!("../../../examples/errors/M0520.mission");
    let mut c = opened(text);
    let diags = c.checked(URI, 1);
    let cli = missionc_compiler::check(text).diagnostics;
    assert!(cli.iter().any(|d| d.code.as_str() == "M0520"));
    let codes: Vec<&str> = diags.iter().map(|d| d["code"].as_str().unwrap()).collect();
    let cli_codes: Vec<&str> = cli.iter().map(|d| d.code.as_str()).collect();
    assert_eq!(codes, cli_codes);
    c.shutdown().unwrap();
}

fn labels(items: &Value) -> Vec<String> {
    items["items"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i["label"].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn completion_offers_the_names_the_statement_expects() {
    let mut c = opened(CASE_STUDY);
    c.checked(URI, 1);
    // in a formula, before `a` of `hard: □ ¬a`: labels, regions and formula words
    let a = pos(CASE_STUDY, "hard: □ ¬a", 0, "hard: □ ¬".len());
    let got = labels(&c.call("textDocument/completion", Client::at(URI, a.0, a.1)));
    for want in ["a", "f", "r1", "r16", "G", "eventually"] {
        assert!(got.contains(&want.to_string()), "{want} in {got:?}");
    }
    // after `start r`: regions starting with `r` only
    let r = pos(CASE_STUDY, "start r1", 0, "start r".len());
    let got = labels(&c.call("textDocument/completion", Client::at(URI, r.0, r.1)));
    assert_eq!(got.len(), 16, "{got:?}");
    assert!(got.iter().all(|l| l.starts_with('r')));
    // after `dynamics ` in an agent: the dynamics
    let d = pos(CASE_STUDY, "dynamics plant;", 0, "dynamics ".len());
    let got = labels(&c.call("textDocument/completion", Client::at(URI, d.0, d.1)));
    assert_eq!(got, vec!["plant"]);
    // in a comment, nothing
    let got = labels(&c.call("textDocument/completion", Client::at(URI, 0, 5)));
    assert!(got.is_empty(), "{got:?}");
    c.shutdown().unwrap();

    // an unfinished formula in a file with a syntax error, and grid cells
    let text = "grid cell = box [0, 0] .. [1, 1] divide [3, 3];\nlabel goal = cell_3_3;\n\
                agent a { start cell_1_1; hard: G !cell_2";
    let mut c = opened(text);
    c.checked(URI, 1);
    let end = utf16(text, text.len());
    let got = labels(&c.call("textDocument/completion", Client::at(URI, end.0, end.1)));
    assert_eq!(got, vec!["cell_2_1", "cell_2_2", "cell_2_3"]);
    c.shutdown().unwrap();
}

#[test]
fn semantic_tokens_mark_formula_operators() {
    let mut c = opened(CASE_STUDY);
    c.checked(URI, 1);
    let data = c.call(
        "textDocument/semanticTokens/full",
        json!({"textDocument": {"uri": URI}}),
    );
    let data: Vec<u64> = data["data"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    assert_eq!(data.len() % 5, 0);
    // decode (line, start, length, type, modifiers)
    let mut tokens = Vec::new();
    let (mut line, mut col) = (0, 0);
    for t in data.chunks(5) {
        line += t[0];
        col = if t[0] == 0 { col + t[1] } else { t[1] };
        tokens.push((line as u32, col as u32, t[2], t[3], t[4]));
    }
    let at = |p: (u32, u32)| {
        tokens
            .iter()
            .find(|t| (t.0, t.1) == p)
            .copied()
            .unwrap_or_else(|| panic!("a token at {p:?} in {tokens:?}"))
    };
    // `□` temporal operator, `¬` operator, `a` label; one UTF-16 unit each
    let hard = pos(CASE_STUDY, "hard: □ ¬a", 0, "hard: ".len());
    assert_eq!(at(hard), (hard.0, hard.1, 1, 0, 1));
    assert_eq!(at((hard.0, hard.1 + 2)), (hard.0, hard.1 + 2, 1, 0, 0));
    assert_eq!(at((hard.0, hard.1 + 3)), (hard.0, hard.1 + 3, 1, 4, 0));
    // `◇≤0.5 c`: temporal, `≤` operator, number
    let ev = pos(CASE_STUDY, "soft: □ ¬b ∧ ◇≤0.5 c", 0, "soft: □ ¬b ∧ ".len());
    assert_eq!(at(ev).4, 1);
    assert_eq!(at((ev.0, ev.1 + 1)).3, 0);
    assert_eq!(at((ev.0, ev.1 + 2)), (ev.0, ev.1 + 2, 3, 2, 0));
    // only formulas are tokenised: nothing on the region lines
    let r1 = pos(CASE_STUDY, "region r1 ", 0, 0);
    assert!(tokens.iter().all(|t| t.0 != r1.0));
    c.shutdown().unwrap();
}

#[test]
fn the_outline_lists_items_and_fields() {
    let mut c = opened(CASE_STUDY);
    c.checked(URI, 1);
    let syms = c.call(
        "textDocument/documentSymbol",
        json!({"textDocument": {"uri": URI}}),
    );
    let syms = syms.as_array().unwrap();
    let names: Vec<&str> = syms.iter().map(|s| s["name"].as_str().unwrap()).collect();
    assert_eq!(names.iter().filter(|n| n.starts_with('r')).count(), 16);
    for n in [
        "case_study",
        "a",
        "f",
        "plant",
        "ag1",
        "ag2",
        "simulation",
        "adjacency auto",
    ] {
        assert!(names.contains(&n), "{n} in {names:?}");
    }
    let plant = syms.iter().find(|s| s["name"] == "plant").unwrap();
    let fields: Vec<&str> = plant["children"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert_eq!(fields, vec!["A", "B", "u_max", "gain"]);
    let ag1 = syms.iter().find(|s| s["name"] == "ag1").unwrap();
    let hard = ag1["children"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["name"] == "hard")
        .unwrap();
    assert_eq!(hard["detail"], "□ ¬a");
    // selection inside range
    let r1 = syms.iter().find(|s| s["name"] == "r1").unwrap();
    assert_eq!(
        range_start(&json!({"range": r1["selectionRange"]})),
        pos(CASE_STUDY, "region r1 ", 0, "region ".len())
    );
    assert_eq!(r1["detail"], "[0.00, 0.00] .. [0.25, 0.25]");
    c.shutdown().unwrap();
}

/// Every error example: the published diagnostics are the CLI's (same
/// codes, spans and help), and are pinned by a snapshot.
#[test]
fn error_examples_publish_the_cli_diagnostics() {
    let mut files: Vec<_> =
        std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/errors"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "mission"))
            .collect();
    files.sort();
    assert!(files.len() >= 40, "{} examples", files.len());
    let mut c = started();
    for (n, path) in files.iter().enumerate() {
        let name = path.file_stem().unwrap().to_str().unwrap().to_string();
        // An editor decodes the file before it sends it: the invalid UTF-8
        // of M0109 never reaches a language server.
        let Ok(text) = String::from_utf8(std::fs::read(path).unwrap()) else {
            continue;
        };
        let uri = format!("file:///examples/errors/{name}.mission");
        c.open(&uri, 1, &text);
        let published = c.checked(&uri, 1);
        if name == "M0318" {
            // The file-access root is the reader's: the text alone has
            // none (the compiler reads no file), the server's is the
            // document's directory here (no workspace folder).
            assert!(
                published.iter().any(|p| p["code"] == "M0318"),
                "{published:?}"
            );
            insta::assert_json_snapshot!(format!("published_{name}"), published);
            continue;
        }
        let cli = missionc_compiler::check(&text).diagnostics;
        assert_eq!(published.len(), cli.len(), "{name}: {published:?}");
        assert!(
            cli.iter().any(|d| d.code.as_str() == name),
            "{name} shows its own code"
        );
        for (p, d) in published.iter().zip(&cli) {
            assert_eq!(p["code"], d.code.as_str(), "{name}");
            assert_eq!(p["source"], "missionc");
            assert_eq!(range_start(p), utf16(&text, d.primary.span.start), "{name}");
            let message = p["message"].as_str().unwrap();
            // The server reads a map beside the document; `check` of the
            // text alone does not read it, and says so.
            if d.code.as_str() == "M0317" {
                assert!(message.starts_with("cannot read the map"), "{message}");
                continue;
            }
            assert!(message.starts_with(&d.message), "{name}");
            if let Some(help) = &d.help {
                assert!(message.ends_with(&format!("help: {help}")), "{name}");
            }
            let related = p["relatedInformation"].as_array().map_or(0, Vec::len);
            let labels = d.secondary.len() + usize::from(!d.primary.message.is_empty());
            assert_eq!(related, labels, "{name}");
        }
        insta::assert_json_snapshot!(format!("published_{name}"), published);
        c.notify(
            "textDocument/didClose",
            json!({"textDocument": {"uri": uri}}),
        );
        assert!(n < 1000);
    }
    c.shutdown().unwrap();
}

#[test]
fn requests_wait_for_the_version_they_ask_about() {
    let mut c = started();
    // no waiting for `checked`: the hover is queued until the text is analysed
    c.open(URI, 1, CASE_STUDY);
    let a = pos(CASE_STUDY, "hard: □ ¬a", 0, "hard: □ ¬".len());
    assert!(hover_text(&mut c, a).contains("label a"));
    c.change(URI, 2, a, (a.0, a.1 + 1), "b");
    assert!(hover_text(&mut c, a).contains("label b"));
    c.shutdown().unwrap();
}

#[test]
fn bad_messages_get_answers_not_crashes() {
    let mut c = opened(CASE_STUDY);
    c.checked(URI, 1);
    // an unsupported method
    let r = c.request(
        "textDocument/formatting",
        json!({"textDocument": {"uri": URI}, "options": {}}),
    );
    assert_eq!(r["error"]["code"], -32601);
    // malformed parameters
    let r = c.request(
        "textDocument/hover",
        json!({"textDocument": {"uri": URI}, "position": "here"}),
    );
    assert_eq!(r["error"]["code"], -32602);
    // a change far outside the text, and to an unopened document
    c.change(URI, 2, (10_000, 5), (20_000, 0), "// appended\n");
    c.change("file:///nowhere.mission", 1, (0, 0), (0, 0), "x");
    assert!(c.checked(URI, 2).is_empty());
    // a request on a document that is not open
    let r = c.call(
        "textDocument/hover",
        Client::at("file:///nowhere.mission", 0, 0),
    );
    assert_eq!(r, Value::Null);
    // a change whose end is before its start
    c.change(URI, 3, (5, 0), (2, 0), "");
    c.checked(URI, 3);
    c.shutdown().unwrap();
}

#[test]
fn exit_without_shutdown_is_an_error() {
    let mut c = started();
    c.notify("exit", Value::Null);
    assert!(c.finish().is_err());
}

#[test]
fn a_large_outline_keeps_agents_and_labels_and_counts_the_rest() {
    let mut text = String::new();
    let n = missionc_lsp::outline::MAX_OUTLINE_SYMBOLS + 100;
    for i in 0..n {
        text.push_str(&format!("region r{i} = box [{i}] .. [{}];\n", i + 1));
    }
    text.push_str("label goal = r7;\ndynamics p { A = [[0]]; B = [[1]]; u_max = 1; }\n");
    text.push_str("agent a { dynamics p; start r0; hard: F goal; }\n");
    let mut c = opened(&text);
    c.checked(URI, 1);
    let syms = c.call(
        "textDocument/documentSymbol",
        json!({"textDocument": {"uri": URI}}),
    );
    let syms = syms.as_array().unwrap();
    assert_eq!(syms.len(), missionc_lsp::outline::MAX_OUTLINE_SYMBOLS + 1);
    let names: Vec<&str> = syms.iter().map(|s| s["name"].as_str().unwrap()).collect();
    for want in ["goal", "p", "a", "r0"] {
        assert!(names.contains(&want), "{want}");
    }
    // 3 other items, so 4,997 regions are listed and 103 left out
    assert_eq!(names.last().unwrap(), &"… 103 more items not listed");
    // completion after 150 KB of regions: the agent's block is in reach
    let start = pos(&text, "start r0", 0, "start r".len());
    let list = c.call("textDocument/completion", Client::at(URI, start.0, start.1));
    assert_eq!(list["isIncomplete"], true);
    let items = list["items"].as_array().unwrap();
    assert_eq!(items.len(), missionc_lsp::features::MAX_COMPLETION_ITEMS);
    assert!(items
        .iter()
        .all(|i| i["label"].as_str().unwrap().starts_with('r')));
    assert!(text.len() > 2 * missionc_lsp::features::COMPLETION_CONTEXT);
    c.shutdown().unwrap();
}

/// Random edits (token soup at random places, random deletions) and
/// requests at random positions: every request gets an answer that is not an
/// internal error, and every published range lies inside the document.
#[test]
fn random_edits_and_requests_never_break_the_server() {
    const SOUP: [&str; 24] = [
        "region",
        " r1",
        " = box [0, 0] .. [1, 1]",
        ";",
        "{",
        "}",
        "(",
        ")",
        "hard:",
        " G",
        " F[0, 1]",
        " !",
        " ∧ ",
        " 🚀",
        "é",
        "\n",
        "/*",
        "*/",
        "\"",
        " label a",
        " -> ",
        "1e",
        "[",
        "agent x {",
    ];
    let mut rng = fastrand::Rng::with_seed(0x5eed);
    let mut next = |n: usize| rng.usize(..n.max(1));
    let mut text = CASE_STUDY.to_string();
    let mut c = opened(&text);
    c.checked(URI, 1);
    let methods = [
        "textDocument/hover",
        "textDocument/definition",
        "textDocument/references",
        "textDocument/completion",
        "textDocument/documentSymbol",
        "textDocument/semanticTokens/full",
    ];
    for v in 2..=120i64 {
        // an edit on char boundaries, as an editor sends it
        let bounds: Vec<usize> = text
            .char_indices()
            .map(|(i, _)| i)
            .chain([text.len()])
            .collect();
        let start = bounds[next(bounds.len())];
        let end = bounds
            .iter()
            .copied()
            .find(|&b| b >= start + next(12))
            .unwrap_or(text.len());
        let insert: String = (0..next(3)).map(|_| SOUP[next(SOUP.len())]).collect();
        let (s, e) = (utf16(&text, start), utf16(&text, end));
        text.replace_range(start..end, &insert);
        c.change(URI, v, s, e, &insert);
        let bounds: Vec<usize> = text
            .char_indices()
            .map(|(i, _)| i)
            .chain([text.len()])
            .collect();
        for _ in 0..3 {
            let at = utf16(&text, bounds[next(bounds.len())]);
            let method = methods[next(methods.len())];
            let mut params = Client::at(URI, at.0, at.1);
            if method == "textDocument/references" {
                params["context"] = json!({"includeDeclaration": true});
            }
            let r = c.request(method, params);
            assert!(r.get("error").is_none(), "{method} after edit {v}: {r}");
        }
        if v % 10 == 0 {
            let diags = c.checked(URI, v);
            let lines = text.split('\n').count() as u64;
            for d in &diags {
                for end in ["start", "end"] {
                    assert!(d["range"][end]["line"].as_u64().unwrap() < lines, "{d}");
                }
            }
        }
    }
    // the server's text is the test's: the final diagnostics are the CLI's
    let last = c.checked(URI, 120);
    let cli = missionc_compiler::check(&text).diagnostics;
    assert_eq!(last.len(), cli.len());
    for (p, d) in last.iter().zip(&cli) {
        assert_eq!(p["code"], d.code.as_str());
        assert_eq!(range_start(p), utf16(&text, d.primary.span.start));
    }
    c.shutdown().unwrap();
}

#[test]
fn a_reopened_document_is_analysed_afresh() {
    let mut c = started();
    c.open(URI, 1, CASE_STUDY);
    c.notify(
        "textDocument/didClose",
        json!({"textDocument": {"uri": URI}}),
    );
    // the same URI and version, another text: only its analysis counts
    let text = "region only = box [0] .. [1];\nagent a { start nowhere; }\n";
    c.open(URI, 1, text);
    let diags = c.checked(URI, 1);
    let codes: Vec<&str> = diags.iter().map(|d| d["code"].as_str().unwrap()).collect();
    let cli = missionc_compiler::check(text).diagnostics;
    let cli: Vec<&str> = cli.iter().map(|d| d.code.as_str()).collect();
    assert_eq!(codes, cli);
    let at = pos(text, "only", 0, 0);
    assert!(hover_text(&mut c, at).contains("region only"));
    c.shutdown().unwrap();
}

#[test]
fn after_shutdown_requests_are_refused_and_the_end_of_input_is_a_clean_exit() {
    let mut c = opened(CASE_STUDY);
    c.checked(URI, 1);
    let r = c.request("shutdown", Value::Null);
    assert_eq!(r["result"], Value::Null);
    let r = c.request("textDocument/hover", Client::at(URI, 0, 0));
    assert_eq!(r["error"]["code"], -32600, "{r}");
    // no `exit`: the client just goes away
    c.finish().unwrap();
}

#[test]
fn grid_cells_resolve_to_their_grid() {
    let text = "grid cell = box [0, 0] .. [1, 1] divide [2, 4] label floor;\n\
                label goal = cell_2_4;\n\
                dynamics p { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 1; }\n\
                agent a { dynamics p; start cell_1_1; hard: G !cell_1_2; soft: F goal; }\n";
    let mut c = opened(text);
    assert_eq!(c.checked(URI, 1), Vec::<Value>::new());
    // a cell: its box computed from the grid, the grid's labels and the label lists
    let cell = pos(text, "cell_2_4;", 0, 0);
    let md = hover_text(&mut c, cell);
    assert!(
        md.contains("region cell_2_4 = box [0.5, 0.75] .. [1, 1]"),
        "{md}"
    );
    assert!(md.contains("cell of grid `cell`"), "{md}");
    assert!(md.contains("labels: `floor`, `goal`"), "{md}");
    // its definition is the grid's name
    let d = c.call("textDocument/definition", Client::at(URI, cell.0, cell.1));
    assert_eq!(range_start(&d[0]), pos(text, "cell =", 0, 0));
    // the grid's references are its cells' uses
    let grid = pos(text, "cell =", 0, 0);
    let mut params = Client::at(URI, grid.0, grid.1);
    params["context"] = json!({"includeDeclaration": false});
    let refs = c.call("textDocument/references", params);
    assert_eq!(refs.as_array().unwrap().len(), 3, "{refs}");
    let md = hover_text(&mut c, grid);
    assert!(md.contains("8 cells, `cell_1_1` … `cell_2_4`"), "{md}");
    // a label that holds in every cell of a grid
    let floor = pos(text, "floor", 0, 0);
    let md = hover_text(&mut c, floor);
    assert!(md.contains("holds in every cell of grid `cell`"), "{md}");
    c.shutdown().unwrap();
}

#[test]
fn did_you_mean_is_a_quick_fix() {
    let tour = include_str!("../../../examples/tour.mission");
    let text = tour
        .replace("◇≤1.5 lab", "◇≤1.5 lba")
        .replace("gain = 4", "gian = 4");
    let mut c = opened(&text);
    let diags = c.checked(URI, 1);
    let codes: Vec<&str> = diags.iter().map(|d| d["code"].as_str().unwrap()).collect();
    assert_eq!(codes, vec!["M0207", "M0202"], "{diags:?}");
    // the fixes, for a range that covers the whole file
    let end = utf16(&text, text.len());
    let actions = c.call(
        "textDocument/codeAction",
        json!({"textDocument": {"uri": URI},
               "range": {"start": {"line": 0, "character": 0}, "end": {"line": end.0, "character": end.1}},
               "context": {"diagnostics": []}}),
    );
    let actions = actions.as_array().unwrap();
    let titles: Vec<&str> = actions
        .iter()
        .map(|a| a["title"].as_str().unwrap())
        .collect();
    assert_eq!(
        titles,
        vec!["Replace `gian` with `gain`", "Replace `lba` with `lab`"]
    );
    assert_eq!(actions[1]["kind"], "quickfix");
    assert_eq!(actions[1]["diagnostics"][0]["code"], "M0202");
    // applying the edits the server gives fixes the file
    let edits: Vec<Value> = actions
        .iter()
        .flat_map(|a| a["edit"]["changes"][URI].as_array().unwrap().clone())
        .collect();
    let fixed = apply_edits(&text, &Value::Array(edits));
    assert_eq!(fixed, tour);
    c.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": URI, "version": 2}, "contentChanges": [{"text": fixed}]}),
    );
    assert!(c.checked(URI, 2).is_empty());
    // a range away from the problems: nothing
    let none = c.call(
        "textDocument/codeAction",
        json!({"textDocument": {"uri": URI},
               "range": {"start": {"line": 0, "character": 0}, "end": {"line": 0, "character": 3}},
               "context": {"diagnostics": []}}),
    );
    assert_eq!(none, json!([]));
    c.shutdown().unwrap();
}

#[test]
fn a_version_is_published_once_unless_its_model_stage_is_late() {
    // M0520 comes from the model stage (the plan search)
    let text = include_str!("../../../examples/errors/M0520.mission");
    // a grace far beyond the model stage: one publication, complete
    let mut c = Client::memory();
    c.initialize_with(json!({"earlyDiagnosticsMs": 600_000}));
    c.open(URI, 1, text);
    c.checked(URI, 1);
    let published = c.publications(URI, 1);
    assert_eq!(published.len(), 1, "{published:?}");
    assert_eq!(published[0][0]["code"], "M0520");
    c.shutdown().unwrap();

    // no grace: the language stage's (empty) diagnostics may come first; the
    // last publication is the complete one
    let mut c = Client::memory();
    c.initialize_with(json!({"earlyDiagnosticsMs": 0}));
    c.open(URI, 1, text);
    let last = c.checked(URI, 1);
    assert_eq!(last[0]["code"], "M0520");
    let published = c.publications(URI, 1);
    assert!((1..=2).contains(&published.len()));
    if published.len() == 2 {
        assert_eq!(published[0], json!([]));
    }
    // a language-stage error is published at once (no model stage follows)
    c.change(URI, 2, (0, 0), (0, 0), "region ;\n");
    assert_eq!(c.checked(URI, 2)[0]["code"], "M0106");
    assert_eq!(c.publications(URI, 2).len(), 1);
    c.shutdown().unwrap();
}

/// The byte offset of an LSP position (computed here, independently).
fn byte_offset(text: &str, line: u64, character: u64) -> usize {
    let start: usize = text
        .split('\n')
        .take(line as usize)
        .map(|l| l.len() + 1)
        .sum();
    let mut units = 0u64;
    for (i, ch) in text[start..].char_indices() {
        if units >= character || ch == '\n' {
            return start + i;
        }
        units += ch.len_utf16() as u64;
    }
    text.len()
}

/// Applies a list of LSP text edits (non-overlapping) to `text`.
fn apply_edits(text: &str, edits: &Value) -> String {
    let mut spans: Vec<(usize, usize, String)> = edits
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            let r = &e["range"];
            let at = |p: &Value| {
                byte_offset(
                    text,
                    p["line"].as_u64().unwrap(),
                    p["character"].as_u64().unwrap(),
                )
            };
            (
                at(&r["start"]),
                at(&r["end"]),
                e["newText"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    spans.sort_by_key(|s| std::cmp::Reverse(s.0));
    let mut out = text.to_string();
    for (s, e, t) in spans {
        out.replace_range(s..e, &t);
    }
    out
}

fn rename(c: &mut Client, at: (u32, u32), new_name: &str) -> Value {
    let mut p = Client::at(URI, at.0, at.1);
    p["newName"] = json!(new_name);
    c.request("textDocument/rename", p)
}

#[test]
fn rename_changes_every_declaration_and_use() {
    let mut c = opened(CASE_STUDY);
    c.checked(URI, 1);
    // the label `b`: its declaration and both soft uses
    let b = pos(CASE_STUDY, "□ ¬b", 0, "□ ¬".len());
    let prepared = c.call("textDocument/prepareRename", Client::at(URI, b.0, b.1));
    assert_eq!(range_start(&json!({"range": prepared})), b);
    let r = rename(&mut c, b, "yellow");
    let edits = &r["result"]["changes"][URI];
    assert_eq!(edits.as_array().unwrap().len(), 3, "{r}");
    let renamed = apply_edits(CASE_STUDY, edits);
    assert!(renamed.contains("label yellow = r5, r7;"));
    assert_eq!(renamed.matches("¬yellow").count(), 2);
    assert!(missionc_compiler::check(&renamed).diagnostics.is_empty());
    // the dynamics, from a use
    let plant = pos(CASE_STUDY, "dynamics plant;", 0, "dynamics ".len());
    let r = rename(&mut c, plant, "unicycle");
    let renamed = apply_edits(CASE_STUDY, &r["result"]["changes"][URI]);
    assert_eq!(renamed.matches("unicycle").count(), 3);
    assert!(missionc_compiler::check(&renamed).diagnostics.is_empty());
    // refused: a reserved word, a taken name (regions and labels share one
    // namespace), not a name
    for bad in ["G", "r2", "c", "9x", "a-b", ""] {
        let r = rename(&mut c, b, bad);
        assert_eq!(r["error"]["code"], -32602, "{bad}: {r}");
    }
    c.shutdown().unwrap();
}

#[test]
fn renaming_a_grid_renames_its_cells() {
    let text = "grid cell = box [0, 0] .. [1, 1] divide [2, 4] label floor;\n\
                label goal = cell_2_4;\n\
                dynamics p { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 1; }\n\
                agent a { dynamics p; start cell_1_1; hard: G !cell_1_2; soft: F goal; }\n";
    let mut c = opened(text);
    c.checked(URI, 1);
    let grid = pos(text, "cell =", 0, 0);
    let r = rename(&mut c, grid, "tile");
    let renamed = apply_edits(text, &r["result"]["changes"][URI]);
    assert!(renamed.contains("grid tile = box"));
    assert!(renamed.contains("label goal = tile_2_4;"));
    assert!(renamed.contains("start tile_1_1; hard: G !tile_1_2;"));
    assert!(missionc_compiler::check(&renamed).diagnostics.is_empty());
    // a single cell cannot be renamed
    let cell = pos(text, "cell_2_4", 0, 0);
    let r = c.request(
        "textDocument/prepareRename",
        Client::at(URI, cell.0, cell.1),
    );
    assert_eq!(r["error"]["code"], -32602, "{r}");
    assert!(r["error"]["message"]
        .as_str()
        .unwrap()
        .contains("rename the grid"));
    c.shutdown().unwrap();
}

#[test]
fn a_client_that_never_bumps_the_version_still_gets_the_right_answers() {
    let mut c = opened(CASE_STUDY);
    c.checked(URI, 1);
    // every change says version 1
    let a = pos(CASE_STUDY, "hard: □ ¬a", 0, "hard: □ ¬".len());
    c.change(URI, 1, a, (a.0, a.1 + 1), "zz");
    // `zz` is declared nowhere: nothing to say (not the old `a`)
    assert_eq!(hover(&mut c, a), Value::Null);
    c.change(URI, 1, a, (a.0, a.1 + 2), "b");
    assert!(hover_text(&mut c, a).contains("label b"));
    c.shutdown().unwrap();
}

#[test]
fn hostile_documents_get_diagnostics_not_crashes() {
    let mut c = started();
    // over the file size limit: the one diagnostic, and requests still answered
    let big = "// padding\n".repeat(1_700_000);
    assert!(big.len() > missionc_diagnostics::limits::MAX_FILE_BYTES);
    c.open(URI, 1, &big);
    let diags = c.checked(URI, 1);
    assert_eq!(diags.len(), 1);
    assert_eq!(diags[0]["code"], "M0501");
    assert_eq!(
        c.call("textDocument/hover", Client::at(URI, 5, 3)),
        Value::Null
    );
    assert_eq!(
        c.call(
            "textDocument/documentSymbol",
            json!({"textDocument": {"uri": URI}})
        ),
        json!([])
    );
    // brackets nested far too deep, and a formula far too deep
    let deep = format!(
        "agent a {{ hard: {}r1{}; }}",
        "(".repeat(5_000),
        ")".repeat(5_000)
    );
    c.open("file:///deep.mission", 1, &deep);
    assert_eq!(c.checked("file:///deep.mission", 1)[0]["code"], "M0505");
    let negations = format!(
        "region r1 = box [0] .. [1];\nagent a {{ hard: {}r1; }}",
        "!".repeat(5_000)
    );
    c.open("file:///not.mission", 1, &negations);
    let codes: Vec<Value> = c
        .checked("file:///not.mission", 1)
        .iter()
        .map(|d| d["code"].clone())
        .collect();
    assert!(codes.contains(&json!("M0504")), "{codes:?}");
    let tokens = c.call(
        "textDocument/semanticTokens/full",
        json!({"textDocument": {"uri": "file:///not.mission"}}),
    );
    assert!(tokens["data"].is_array());
    c.shutdown().unwrap();
}

#[test]
fn one_change_with_many_events_is_applied_in_order() {
    let mut c = opened(CASE_STUDY);
    c.checked(URI, 1);
    // 300 events: a comment line inserted at the top each time, then the
    // `a` of ag1's hard specification replaced (in the coordinates after
    // the insertions)
    let mut events: Vec<Value> = (0..300)
        .map(|i| {
            json!({"range": {"start": {"line": 0, "character": 0}, "end": {"line": 0, "character": 0}},
                   "text": format!("// {i} é🚀\n")})
        })
        .collect();
    let a = pos(CASE_STUDY, "hard: □ ¬a", 0, "hard: □ ¬".len());
    events.push(
        json!({"range": {"start": {"line": a.0 + 300, "character": a.1},
                                 "end": {"line": a.0 + 300, "character": a.1 + 1}},
                       "text": "b"}),
    );
    c.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": URI, "version": 2}, "contentChanges": events}),
    );
    let mut expected: String = (0..300).rev().map(|i| format!("// {i} é🚀\n")).collect();
    let at = CASE_STUDY.find("hard: □ ¬a").unwrap() + "hard: □ ¬".len();
    expected.push_str(&CASE_STUDY[..at]);
    expected.push('b');
    expected.push_str(&CASE_STUDY[at + 1..]);
    let diags = c.checked(URI, 2);
    assert_eq!(
        diags.len(),
        missionc_compiler::check(&expected).diagnostics.len()
    );
    assert!(hover_text(&mut c, (a.0 + 300, a.1)).contains("label b"));
    // the server's text is the expected one: a rename's edits apply to it
    let r = rename(&mut c, (a.0 + 300, a.1), "yellow");
    let renamed = apply_edits(&expected, &r["result"]["changes"][URI]);
    assert!(renamed.contains("hard: □ ¬yellow;"));
    assert!(missionc_compiler::check(&renamed).diagnostics.is_empty());
    c.shutdown().unwrap();
}

#[test]
fn hover_on_formula_operators_explains_them() {
    let mut c = opened(CASE_STUDY);
    c.checked(URI, 1);
    let always = pos(CASE_STUDY, "hard: □ ¬a", 0, "hard: ".len());
    let h = hover(&mut c, always);
    assert_eq!(range_start(&h), always);
    let md = h["contents"]["value"].as_str().unwrap();
    assert!(
        md.contains("**always** `□`") && md.contains("[0, inf]"),
        "{md}"
    );
    let soft = "soft: □ ¬b ∧ ◇≤0.5 c";
    let ev = pos(CASE_STUDY, soft, 0, "soft: □ ¬b ∧ ".len());
    let md = hover_text(&mut c, ev);
    assert!(
        md.contains("**eventually** `◇`") && md.contains("[0, 0.5]"),
        "{md}"
    );
    let and = pos(CASE_STUDY, soft, 0, "soft: □ ¬b ".len());
    assert!(hover_text(&mut c, and).contains("**and** `∧`"));
    // an interval bound is not an operator
    let bound = pos(CASE_STUDY, soft, 0, "soft: □ ¬b ∧ ◇≤".len());
    assert_eq!(hover(&mut c, bound), Value::Null);
    c.shutdown().unwrap();
}

#[test]
fn a_request_just_before_shutdown_is_answered_before_it() {
    let mut c = started();
    // The hover waits for the analysis of version 1, which has not run yet
    // when shutdown arrives.
    c.open(URI, 1, CASE_STUDY);
    let (line, ch) = pos(CASE_STUDY, "hard: □ ¬a", 0, "hard: □ ¬".len());
    c.send(
        json!({"jsonrpc": "2.0", "id": 900, "method": "textDocument/hover",
                  "params": Client::at(URI, line, ch)}),
    );
    let r = c.request("shutdown", Value::Null);
    assert_eq!(r["result"], Value::Null, "{r}");
    // Its answer came first (kept among the messages before the shutdown
    // response), and it is the hover, not an error.
    let hover = c
        .notifications
        .iter()
        .find(|m| m.get("id") == Some(&json!(900)))
        .unwrap_or_else(|| panic!("no answer to the hover: {:?}", c.notifications));
    assert!(
        hover["result"]["contents"]["value"]
            .as_str()
            .is_some_and(|v| v.contains("label a")),
        "{hover}"
    );
    c.notify("exit", Value::Null);
    c.finish().unwrap();
}

/// A document's files are read inside the workspace folder that holds it
/// (the command line's rule, with the folder as the root): `..` within the
/// folder is read, a path out of it is M0318 on the path, unread.
#[test]
fn a_documents_files_stay_inside_its_workspace_folder() {
    let top = std::env::temp_dir().join(format!("missionc-lsp-root-{}", std::process::id()));
    let (site, maps) = (top.join("w/site"), top.join("w/maps"));
    std::fs::create_dir_all(&site).unwrap();
    std::fs::create_dir_all(&maps).unwrap();
    std::fs::write(maps.join("lab.pgm"), b"P2\n2 1\n255\n255 255\n").unwrap();
    std::fs::write(
        maps.join("lab.yaml"),
        "image: lab.pgm\nresolution: 1\norigin: [0, 0, 0]\n",
    )
    .unwrap();
    std::fs::write(top.join("secret.yaml"), "image: x\n").unwrap();
    let folder = format!("file://{}", top.join("w").display());
    let uri = format!("file://{}", site.join("m.mission").display());
    let codes = |c: &mut Client, v: i64, file: &str| {
        let text = format!("map m {{ file = \"{file}\"; }}\n");
        if v == 1 {
            c.open(&uri, v, &text);
        } else {
            c.change_all(&uri, v, &text);
        }
        c.checked(&uri, v)
            .iter()
            .map(|d| d["code"].as_str().unwrap().to_string())
            .collect::<Vec<_>>()
    };
    let mut c = Client::memory();
    c.initialize_in(&folder);
    assert!(codes(&mut c, 1, "../maps/lab.yaml").is_empty());
    let secret = top.join("secret.yaml");
    for (v, file) in [(2, "../../secret.yaml"), (3, secret.to_str().unwrap())] {
        assert_eq!(codes(&mut c, v, file), ["M0318"], "{file}");
    }
    c.shutdown().unwrap();
    // Without a workspace folder the root is the document's directory.
    let mut c = started();
    assert_eq!(codes(&mut c, 1, "../maps/lab.yaml"), ["M0318"]);
    c.shutdown().unwrap();
    std::fs::remove_dir_all(&top).unwrap();
}

/// A `map` item's cells, once its files are read: hover gives each cell's
/// box as the map's YAML defines it (resolution 0.1 m, merge 2: cell
/// `lab_I_J` spans x ∈ [0.2 (I − 1), 0.2 I], y ∈ [0.2 (J − 1), 0.2 J]), and
/// definition goes to the map item.
#[test]
fn a_maps_cells_are_known_once_its_files_are_read() {
    let examples = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples");
    let examples = std::fs::canonicalize(examples).unwrap();
    let text = std::fs::read_to_string(examples.join("map.mission")).unwrap();
    let uri = format!("file://{}", examples.join("map.mission").display());
    let mut c = Client::memory();
    c.initialize_in(&format!("file://{}", examples.display()));
    c.open(&uri, 1, &text);
    assert!(c.checked(&uri, 1).is_empty(), "the example checks clean");
    for (cell, (i, j)) in [("lab_17_12", (17, 12)), ("lab_4_3", (4, 3))] {
        let at = pos(&text, cell, 0, 1);
        let h = c.call("textDocument/hover", Client::at(&uri, at.0, at.1));
        let shown = h["contents"]["value"]
            .as_str()
            .unwrap_or_else(|| panic!("{h}"));
        assert!(shown.contains("cell of map `lab`"), "{shown}");
        let (x0, y0) = (0.2 * f64::from(i - 1), 0.2 * f64::from(j - 1));
        let corners = shown
            .split("= box ")
            .nth(1)
            .unwrap()
            .lines()
            .next()
            .unwrap();
        let got: Vec<f64> = corners
            .split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-'))
            .filter(|t| !t.is_empty() && *t != "..")
            .map(|t| t.parse().unwrap())
            .collect();
        let expected = [x0, y0, x0 + 0.2, y0 + 0.2];
        assert_eq!(got.len(), 4, "{corners}");
        for (g, e) in got.iter().zip(expected) {
            assert!(
                (g - e).abs() < 1e-9,
                "{cell}: {corners} against {expected:?}"
            );
        }
        let d = c.call("textDocument/definition", Client::at(&uri, at.0, at.1));
        assert_eq!(range_start(&d[0]), pos(&text, "lab {", 0, 0), "{cell}");
    }
    c.shutdown().unwrap();
}
