#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! Benchmark: the language server's latency, driven in-process with JSON-RPC
//! messages (`cargo bench -p missionc-lsp --bench lsp`).
//!
//! - The case study: time from `didChange` to the first diagnostics and to
//!   the complete ones (`$/missionc/checked`, after the transition systems
//!   and the plan search; they are the same publication when the model stage
//!   takes less than `EARLY_DIAGNOSTICS`). Target: complete within 50 ms.
//! - A 60,025-region mission (a 245 × 245 partition written out as `region`
//!   items, 1,000 labels, two agents): open, an edit, and requests (hover,
//!   definition, references, completion, outline, semantic tokens) on a
//!   current analysis, and hovers sent right after an edit, away from it
//!   (answered from the previous analysis) and on it (waits for the new one).

#[path = "../tests/it/client/mod.rs"]
mod client;
#[path = "../../compiler/benches/common/partition.rs"]
mod partition;

use client::Client;
use serde_json::json;
use std::time::Instant;

const URI: &str = "file:///bench.mission";

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

fn stats(name: &str, mut v: Vec<f64>) {
    v.sort_by(f64::total_cmp);
    let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
    println!(
        "{name:<44} n={:<4} median {:>8.2} ms  p95 {:>8.2} ms  max {:>8.2} ms",
        v.len(),
        q(0.5),
        q(0.95),
        q(1.0)
    );
}

fn line_col(text: &str, needle: &str) -> (u32, u32) {
    let at = text.find(needle).expect("needle");
    let before = &text[..at];
    let line = before.matches('\n').count() as u32;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, text[start..at].encode_utf16().count() as u32)
}

fn case_study() {
    let text = include_str!("../../examples/case_study.mission");
    let mut c = Client::memory();
    c.initialize();
    let t = Instant::now();
    c.open(URI, 1, text);
    c.checked(URI, 1);
    println!("case study: open to complete diagnostics {:.2} ms", ms(t));
    // Edits in the hard specification of ag1: `a` → `b` → `a` …, each a
    // real change of the mission (the plan search runs every time).
    let a = line_col(text, "hard: □ ¬a");
    let at = (a.0, a.1 + "hard: □ ¬".chars().count() as u32);
    let (mut first, mut complete) = (Vec::new(), Vec::new());
    for v in 2..=101 {
        let name = if v % 2 == 0 { "b" } else { "a" };
        let t = Instant::now();
        c.change(URI, v, at, (at.0, at.1 + 1), name);
        c.published(URI, v);
        first.push(ms(t));
        c.checked(URI, v);
        complete.push(ms(t));
    }
    stats("case study: change -> first diagnostics", first);
    stats("case study: change -> complete diagnostics", complete);
    let mut hover = Vec::new();
    for _ in 0..100 {
        let t = Instant::now();
        c.call("textDocument/hover", Client::at(URI, at.0, at.1));
        hover.push(ms(t));
    }
    stats("case study: hover", hover);
    let _ = c.shutdown();
}

fn big() {
    let text = partition::mission(245, 1_000);
    let regions = 245 * 245;
    println!(
        "\nlarge mission: {regions} regions, {:.1} MiB",
        text.len() as f64 / (1024.0 * 1024.0)
    );
    // Where the language stage's time goes (best of 3).
    let best = |f: &dyn Fn()| {
        (0..3)
            .map(|_| {
                let t = Instant::now();
                f();
                ms(t)
            })
            .fold(f64::INFINITY, f64::min)
    };
    let parse = best(&|| drop(missionc_grammar::parse(&text)));
    let check = best(&|| drop(missionc_compiler::check_language(&text)));
    let parsed = missionc_grammar::parse(&text);
    // The index from the checker's resolution (the check itself is above).
    let checked = missionc_compiler::check_language(&text);
    let index = best(&|| {
        drop(missionc_lsp::index::Index::build(
            &text,
            checked.ast.as_ref(),
            checked.resolution.clone(),
            None,
        ))
    });
    let lines = best(&|| drop(missionc_diagnostics::LineIndex::new(&text)));
    let line_index = missionc_diagnostics::LineIndex::new(&text);
    let outline = best(&|| {
        drop(missionc_lsp::outline::outline(
            parsed.mission.as_ref(),
            &line_index,
        ))
    });
    let whole = best(&|| drop(missionc_lsp::analysis::language(&text, 1)));
    let (analysis, _) = missionc_lsp::analysis::language(&text, 1);
    let t = Instant::now();
    drop(analysis);
    let dropped = ms(t);
    // the re-parse of one edited item, spliced into the tree
    let mut ast = parsed.mission.clone().expect("parses");
    let edited = text.replacen("region c_100_100 = box", "region c_100_100  = box", 1);
    let t = Instant::now();
    let spliced = missionc_lsp::reparse::reparse(&text, &mut ast, &edited);
    let reparse = ms(t);
    assert!(spliced);
    // the whole language stage of the edited text, with that re-parse
    let t = Instant::now();
    let parsed_edit = missionc_grammar::Parsed {
        mission: Some(ast),
        diagnostics: Vec::new(),
    };
    drop(missionc_lsp::analysis::language_parsed(
        &edited,
        2,
        parsed_edit,
        None,
    ));
    let incremental = ms(t) + reparse;
    println!(
        "language stage {whole:.1} ms: parse {parse:.1} ms, parse + check {check:.1} ms, \
         index {index:.1} ms, line index {lines:.1} ms, outline {outline:.1} ms; \
         re-parse of one edited item {reparse:.1} ms; dropping an analysis {dropped:.1} ms"
    );
    println!("language stage after an edit of one item, with the re-parse: {incremental:.1} ms");
    let (_, mission) = missionc_lsp::analysis::language(&text, 1);
    let mission = mission.expect("the large mission checks");
    let models = best(&|| {
        drop(missionc_compiler::check_models(
            &mission,
            Default::default(),
        ))
    });
    let wts = best(&|| {
        drop(missionc_compiler::wts::Wts::build(
            &mission,
            &mission.dynamics[0],
        ))
    });
    println!("model stage {models:.1} ms, of which the transition system {wts:.1} ms");
    let mut c = Client::memory();
    c.initialize();
    let t = Instant::now();
    c.open(URI, 1, &text);
    let n = c.published(URI, 1);
    println!(
        "open -> first (language-stage) diagnostics ({n}): {:.1} ms",
        ms(t)
    );
    c.checked(URI, 1);
    println!("open -> complete diagnostics: {:.1} ms", ms(t));

    let used = line_col(&text, "c_0_0; hard");
    let label = line_col(&text, "l1;");
    let time = |c: &mut Client, name: &str, method: &str, params: serde_json::Value, n: usize| {
        let mut v = Vec::new();
        let mut size = 0;
        for _ in 0..n {
            let t = Instant::now();
            let r = c.call(method, params.clone());
            v.push(ms(t));
            size = r.to_string().len();
        }
        stats(&format!("{name} ({} KiB)", size / 1024), v);
    };
    time(
        &mut c,
        "large: hover (current analysis)",
        "textDocument/hover",
        Client::at(URI, used.0, used.1),
        20,
    );
    time(
        &mut c,
        "large: definition",
        "textDocument/definition",
        Client::at(URI, used.0, used.1),
        20,
    );
    let mut refs = Client::at(URI, label.0, label.1);
    refs["context"] = json!({"includeDeclaration": true});
    time(
        &mut c,
        "large: references",
        "textDocument/references",
        refs,
        20,
    );
    time(
        &mut c,
        "large: completion of `l1` in a formula",
        "textDocument/completion",
        Client::at(URI, label.0, label.1),
        5,
    );
    time(
        &mut c,
        "large: semantic tokens",
        "textDocument/semanticTokens/full",
        json!({"textDocument": {"uri": URI}}),
        5,
    );
    time(
        &mut c,
        "large: outline",
        "textDocument/documentSymbol",
        json!({"textDocument": {"uri": URI}}),
        3,
    );

    // Edits: an inline label on one region is added and removed in turn (a
    // real change of the mission: label `l7` holds in one more region).
    let line = text.find("region c_100_100 ").expect("region");
    let semi = line + text[line..].find(';').expect("semicolon");
    let at = line_col(&text, &text[semi..semi + 2]);
    let added = " label l7";
    let (mut first, mut complete, mut hover) = (Vec::new(), Vec::new(), Vec::new());
    let mut waited = Vec::new();
    for v in 2..=11 {
        let t = Instant::now();
        if v % 2 == 0 {
            c.change(URI, v, at, at, added);
        } else {
            c.change(URI, v, at, (at.0, at.1 + added.len() as u32), "");
        }
        // a hover sent at once, away from the edit: answered from the
        // previous analysis through the edit
        let h = Instant::now();
        let r = c.call("textDocument/hover", Client::at(URI, used.0, used.1));
        assert!(r["contents"]["value"]
            .as_str()
            .is_some_and(|m| m.contains("c_0_0")));
        hover.push(ms(h));
        // on the edited text: waits for this version's language stage
        if v % 2 == 0 {
            let h = Instant::now();
            c.call("textDocument/hover", Client::at(URI, at.0, at.1 + 8));
            waited.push(ms(h));
        }
        c.published(URI, v);
        first.push(ms(t));
        c.checked(URI, v);
        complete.push(ms(t));
    }
    stats("large: change -> hover away from the edit", hover);
    stats("large: change -> hover on the edit (waits)", waited);
    stats("large: change -> first (language-stage) diagnostics", first);
    stats("large: change -> complete diagnostics", complete);
    // Edits in a formula, after every region: the transition system is reused.
    let deadline = line_col(&text, "F <= 1 l3");
    let at = (deadline.0, deadline.1 + "F <= ".len() as u32);
    let mut complete = Vec::new();
    for v in 12..=21 {
        let t = Instant::now();
        c.change(
            URI,
            v,
            at,
            (at.0, at.1 + 1),
            if v % 2 == 0 { "2" } else { "1" },
        );
        c.checked(URI, v);
        complete.push(ms(t));
    }
    stats("large: formula change -> complete diagnostics", complete);
    let _ = c.shutdown();
}

fn main() {
    case_study();
    big();
}
