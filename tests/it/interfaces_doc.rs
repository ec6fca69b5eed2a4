#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! The JSON examples of `docs/INTERFACES.md` are real output: each is a
//! part of what its command prints. An object's keys must all be in the
//! real object with matching values; an array's elements match the real
//! array's from the start, except `agents`, matched by name; numbers agree
//! to the three decimals the page shows; a string ending in `…` is a
//! prefix; `{…}` stands for any object.

use assert_cmd::Command;
use serde_json::Value;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The ```json blocks of the page, parsed (`{…}` read as `{}`).
fn examples() -> Vec<Value> {
    let text = std::fs::read_to_string(root().join("docs/INTERFACES.md")).unwrap();
    let mut out = Vec::new();
    let mut lines = text.lines();
    while let Some(line) = lines.next() {
        if line.trim() == "```json" {
            let body: Vec<&str> = lines
                .by_ref()
                .take_while(|l| !l.starts_with("```"))
                .collect();
            let body = body.join("\n").replace("{…}", "{}");
            out.push(serde_json::from_str(&body).unwrap_or_else(|e| panic!("{e}: {body}")));
        }
    }
    out
}

/// Whether `doc` is a part of `real` (module docs); the path names a
/// mismatch.
fn part_of(doc: &Value, real: &Value, path: &str) -> Result<(), String> {
    let fail = || Err(format!("{path}: the page has {doc}, the command {real}"));
    match (doc, real) {
        (Value::Object(d), Value::Object(r)) => {
            for (k, v) in d {
                let Some(rv) = r.get(k) else {
                    return Err(format!("{path}.{k}: not in the output"));
                };
                part_of(v, rv, &format!("{path}.{k}"))?;
            }
            Ok(())
        }
        (Value::Array(d), Value::Array(r)) if path.ends_with(".agents") => {
            for v in d {
                let name = &v["agent"];
                let Some(rv) = r.iter().find(|x| &x["agent"] == name) else {
                    return Err(format!("{path}: no agent {name}"));
                };
                part_of(v, rv, &format!("{path}[{name}]"))?;
            }
            Ok(())
        }
        (Value::Array(d), Value::Array(r)) => {
            if d.len() > r.len() {
                return fail();
            }
            for (i, (v, rv)) in d.iter().zip(r).enumerate() {
                part_of(v, rv, &format!("{path}[{i}]"))?;
            }
            Ok(())
        }
        (Value::Number(d), Value::Number(r)) => {
            let (d, r) = (d.as_f64().unwrap(), r.as_f64().unwrap());
            if (d - r).abs() <= 5e-4 + 1e-9 * r.abs() {
                Ok(())
            } else {
                fail()
            }
        }
        (Value::String(d), Value::String(r)) => match d.strip_suffix('…') {
            Some(prefix) if r.starts_with(prefix.trim_end()) => Ok(()),
            None if d == r => Ok(()),
            _ => fail(),
        },
        _ if doc == real => Ok(()),
        _ => fail(),
    }
}

fn run(args: &[&str]) -> (String, String) {
    let out = Command::cargo_bin("missionc")
        .unwrap()
        .current_dir(root())
        .env("NO_COLOR", "1")
        .args(args)
        .output()
        .unwrap();
    (
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

#[test]
fn the_json_examples_are_what_the_commands_print() {
    let ex = examples();
    assert_eq!(ex.len(), 2, "the test knows two examples; add the new one");
    // A diagnostic: the first line `check --message-format json` prints.
    let (_, stderr) = run(&[
        "check",
        "examples/errors/M0207.mission",
        "--message-format",
        "json",
    ]);
    let first: Value = serde_json::from_str(stderr.lines().next().unwrap()).unwrap();
    part_of(&ex[0], &first, "diagnostic").unwrap();
    // A trace: `simulate --format json` of the case study.
    let (stdout, _) = run(&[
        "simulate",
        "examples/case_study.mission",
        "--format",
        "json",
    ]);
    let trace: Value = serde_json::from_str(&stdout).unwrap();
    part_of(&ex[1], &trace, "trace").unwrap();
}

#[test]
fn a_part_that_differs_is_caught() {
    let real: Value = serde_json::json!({"a": 1.25, "b": ["x", "y"], "s": "hello world",
        "agents": [{"agent": "p", "v": 1}, {"agent": "q", "v": 2}]});
    let ok = serde_json::json!({"a": 1.2502, "b": ["x"], "s": "hello…", "agents": [{"agent": "q", "v": 2}]});
    part_of(&ok, &real, "").unwrap();
    for bad in [
        serde_json::json!({"a": 1.3}),
        serde_json::json!({"c": 1}),
        serde_json::json!({"b": ["y"]}),
        serde_json::json!({"s": "world…"}),
        serde_json::json!({"agents": [{"agent": "q", "v": 1}]}),
        serde_json::json!({"agents": [{"agent": "r"}]}),
    ] {
        assert!(part_of(&bad, &real, "").is_err(), "{bad}");
    }
}
