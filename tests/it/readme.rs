#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! The examples of the README and of `docs/` are real: every fenced block that starts with
//! `$ missionc …` is run from the repository root and must print what the
//! block shows (stdout, then stderr). A line `…` elides output: the pieces
//! between elisions must appear in order; a line ending in `…` stands for
//! any line that starts with what comes before. Times (`57 ms`, `(0.74 s)`)
//! and runs of spaces are not compared.

use assert_cmd::Command;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `(command line, expected lines)` of every `$ missionc` block.
fn blocks(text: &str) -> Vec<(String, Vec<String>)> {
    let mut out = Vec::new();
    let mut lines = text.lines();
    while let Some(line) = lines.next() {
        if line.trim_start().starts_with("```") {
            let body: Vec<&str> = lines
                .by_ref()
                .take_while(|l| !l.starts_with("```"))
                .collect();
            if let Some(cmd) = body.first().and_then(|l| l.strip_prefix("$ missionc ")) {
                if !cmd.contains('|') && !cmd.contains('>') {
                    out.push((
                        cmd.to_string(),
                        body[1..].iter().map(|s| s.to_string()).collect(),
                    ));
                }
            }
        }
    }
    out
}

/// A line with runs of spaces collapsed and times replaced by `#`.
fn normal(line: &str) -> String {
    let words: Vec<&str> = line.split_whitespace().collect();
    let number = |w: &str| !w.is_empty() && w.chars().all(|c| c.is_ascii_digit() || c == '.');
    let mut out: Vec<String> = Vec::new();
    for (i, w) in words.iter().enumerate() {
        let next = words.get(i + 1).copied();
        if number(w) && next == Some("ms") {
            out.push("#".into());
        } else if w.starts_with('(') && number(&w[1..]) && next == Some("s)") {
            out.push("(#".into());
        } else {
            out.push((*w).to_string());
        }
    }
    out.join(" ")
}

/// Whether the README line `e` stands for the output line `a`.
fn same(e: &str, a: &str) -> bool {
    match e.trim_end().strip_suffix('…') {
        Some(prefix) => normal(a).starts_with(&normal(prefix)),
        None => normal(e) == normal(a),
    }
}

/// Whether `expected` (with `…` elisions) matches `actual`.
fn matches(expected: &[String], actual: &str) -> bool {
    let actual: Vec<&str> = actual.lines().collect();
    let mut at = 0;
    let mut elided = false;
    for piece in expected.split(|l| l.trim() == "…") {
        if piece.is_empty() {
            elided = true;
            continue;
        }
        let found = (at..=actual.len().saturating_sub(piece.len())).find(|&i| {
            (elided || i == at) && piece.iter().zip(&actual[i..]).all(|(e, a)| same(e, a))
        });
        match found {
            Some(i) if i + piece.len() <= actual.len() => at = i + piece.len(),
            _ => return false,
        }
        elided = true;
    }
    let whole = !expected.iter().any(|l| l.trim() == "…");
    !whole || at == actual.len()
}

#[test]
fn every_readme_example_prints_what_it_shows() {
    let blocks = blocks(&std::fs::read_to_string(root().join("README.md")).unwrap());
    assert!(blocks.len() >= 10, "found {} examples", blocks.len());
    assert_examples("README", &blocks);
}

#[test]
fn every_example_in_docs_prints_what_it_shows() {
    let mut total = 0;
    for e in std::fs::read_dir(root().join("docs")).unwrap() {
        let path = e.unwrap().path();
        if path.extension().is_some_and(|x| x == "md") {
            let blocks = blocks(&std::fs::read_to_string(&path).unwrap());
            total += blocks.len();
            assert_examples(&path.display().to_string(), &blocks);
        }
    }
    // docs/CLI.md alone has the help of every subcommand.
    assert!(total >= 10, "found {total} examples in docs/");
}

fn assert_examples(file: &str, blocks: &[(String, Vec<String>)]) {
    let mut wrong = Vec::new();
    for (cmd, expected) in blocks {
        let out = Command::cargo_bin("missionc")
            .unwrap()
            .current_dir(root())
            .env("NO_COLOR", "1")
            .args(cmd.split_whitespace())
            .output()
            .unwrap();
        let actual = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        if !matches(expected, &actual) {
            wrong.push(format!(
                "$ missionc {cmd}\n--- {file}\n{}\n--- actual\n{actual}",
                expected.join("\n")
            ));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n\n"));
}

/// The README's Table II comparison: its missionc columns are what
/// `missionc simulate` of the case study prints.
#[test]
fn table_two_shows_the_simulated_costs() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let out = Command::cargo_bin("missionc")
        .unwrap()
        .current_dir(root())
        .args(["simulate", "examples/case_study.mission"])
        .output()
        .unwrap();
    let summary = String::from_utf8(out.stdout).unwrap();
    // Per agent and cost: the four numbers of its summary row.
    let mut rows = std::collections::HashMap::new();
    let mut agent = String::new();
    for line in summary.lines() {
        if let Some(rest) = line.strip_prefix("agent ") {
            agent = rest.split_whitespace().next().unwrap().to_string();
        }
        let words: Vec<&str> = line.split_whitespace().collect();
        if words.len() == 5 && ["dc", "dd", "dh"].contains(&words[0]) {
            rows.insert(format!("{agent} {}", words[0]), words[1..].to_vec());
        }
    }
    let mut checked = 0;
    for line in readme.lines().filter(|l| l.starts_with("| ag")) {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        // | ag1 initial dc | paper est | paper real | ours est | ours real | …
        let name: Vec<&str> = cells[1].split_whitespace().collect();
        if name.len() != 3 || !["initial", "final"].contains(&name[1]) {
            continue;
        }
        let row = &rows[&format!("{} {}", name[0], name[2])];
        let at = if name[1] == "initial" { 0 } else { 2 };
        let as_number = |s: &str| s.parse::<f64>().unwrap();
        assert_eq!(
            (as_number(cells[4]), as_number(cells[5])),
            (as_number(row[at]), as_number(row[at + 1])),
            "{line}"
        );
        checked += 1;
    }
    assert_eq!(checked, 12, "the table has a row per agent, plan and cost");
}
