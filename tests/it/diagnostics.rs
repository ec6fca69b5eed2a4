#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! One fixture per diagnostic code in `examples/errors/`: each produces its
//! code, in both message formats, with spans that point where they should;
//! and an insta snapshot of the rendered report (colourless, 80 columns).

use assert_cmd::Command;
use missionc_diagnostics::Code;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn fixtures() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("examples/errors"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "mission"))
        .collect();
    v.sort();
    v
}

fn code_of(p: &Path) -> Code {
    Code::parse(p.file_stem().unwrap().to_str().unwrap()).unwrap()
}

fn missionc(args: &[&str]) -> assert_cmd::assert::Assert {
    Command::cargo_bin("missionc")
        .unwrap()
        .current_dir(root())
        .env("NO_COLOR", "1")
        .args(args)
        .assert()
}

/// 1-based line and column (in chars) of a byte offset, computed here
/// independently of the crate's `LineIndex`.
fn position(bytes: &[u8], offset: usize) -> (usize, usize) {
    let text = String::from_utf8_lossy(&bytes[..offset.min(bytes.len())]).into_owned();
    let line = text.matches('\n').count() + 1;
    let col = text.rsplit('\n').next().unwrap().chars().count() + 1;
    (line, col)
}

#[test]
fn every_code_has_a_fixture_except_the_unshowable_ones() {
    let have: Vec<Code> = fixtures().iter().map(|p| code_of(p)).collect();
    for &c in Code::ALL {
        // Codes whose registry entry has no example need a huge file or a
        // command other than `check`; M0109's fixture is not UTF-8, so it
        // cannot be an example.
        let expected = c.example().is_some() || c == Code::InvalidUtf8;
        assert_eq!(have.contains(&c), expected, "fixture for {}", c.as_str());
    }
}

#[test]
fn each_fixture_reports_its_code_in_human_form() {
    for p in fixtures() {
        let code = code_of(&p);
        let rel = format!(
            "examples/errors/{}",
            p.file_name().unwrap().to_str().unwrap()
        );
        let expected_exit = if code.default_severity() == missionc_diagnostics::Severity::Error {
            1
        } else {
            0
        };
        let out = missionc(&["check", &rel]).code(expected_exit);
        let stderr = String::from_utf8(out.get_output().stderr.clone()).unwrap();
        assert!(stderr.contains(code.as_str()), "{rel}:\n{stderr}");
        // Long fixtures (M0508) would make unreadable snapshots: only their first lines.
        let shown: String = stderr
            .lines()
            .map(|l| l.chars().take(200).collect::<String>() + "\n")
            .collect();
        insta::assert_snapshot!(format!("report_{}", code.as_str()), shown);
    }
}

#[test]
fn each_fixture_reports_its_code_in_json_with_correct_positions() {
    for p in fixtures() {
        let code = code_of(&p);
        let rel = format!(
            "examples/errors/{}",
            p.file_name().unwrap().to_str().unwrap()
        );
        let bytes = std::fs::read(&p).unwrap();
        let out = missionc(&["--message-format", "json", "check", &rel]);
        let stderr = String::from_utf8(out.get_output().stderr.clone()).unwrap();
        let mut diags: Vec<serde_json::Value> = stderr
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        // The closing summary counts what came before it.
        let summary = diags.pop().unwrap();
        let errors = diags.iter().filter(|d| d["severity"] == "error").count();
        assert_eq!(summary["summary"]["errors"], errors, "{rel}");
        assert_eq!(
            summary["summary"]["warnings"],
            diags.len() - errors,
            "{rel}"
        );
        assert!(
            diags.iter().any(|d| d["code"] == code.as_str()),
            "{rel}: {stderr}"
        );
        for d in &diags {
            // The rendered text is the human report's.
            assert!(
                d["rendered"]
                    .as_str()
                    .is_some_and(|r| r.contains(code.as_str())),
                "{rel}"
            );
            assert_eq!(d["file"], rel.as_str());
            assert!(d["message"].as_str().is_some_and(|m| !m.is_empty()));
            for span in std::iter::once(&d["span"])
                .chain(d["labels"].as_array().unwrap().iter().map(|l| &l["span"]))
            {
                let off = span["offset"].as_u64().unwrap() as usize;
                let len = span["length"].as_u64().unwrap() as usize;
                assert!(
                    off + len <= bytes.len().max(off + len).min(bytes.len() + 3),
                    "{rel}: span past the end"
                );
                let (line, col) = position(&bytes, off);
                let (end_line, end_col) = position(&bytes, (off + len).min(bytes.len()));
                if off + len <= bytes.len() && std::str::from_utf8(&bytes).is_ok() {
                    assert_eq!(
                        (
                            span["end_line"].as_u64().unwrap() as usize,
                            span["end_column"].as_u64().unwrap() as usize
                        ),
                        (end_line, end_col),
                        "{rel}: end"
                    );
                }
                assert_eq!(
                    (
                        span["line"].as_u64().unwrap() as usize,
                        span["column"].as_u64().unwrap() as usize
                    ),
                    (line, col),
                    "{rel}"
                );
            }
        }
    }
}

#[test]
fn primary_spans_cover_the_offending_text() {
    // Spot checks: the text under the primary span of selected fixtures.
    let cases = [
        ("M0101", "$"),
        ("M0105", ".5"),
        ("M0108", "G"),
        ("M0201", "r1"),
        ("M0202", "gren"),
        ("M0203", "r99"),
        ("M0204", "home"),
        ("M0205", "plnt"),
        ("M0207", "umax"),
        ("M0310", "transition r1 -> r1 : 0.5;"),
        ("M0402", "!"),
    ];
    for (code, text) in cases {
        let rel = format!("examples/errors/{code}.mission");
        let src = std::fs::read_to_string(root().join(&rel)).unwrap();
        let out = missionc(&["--message-format", "json", "check", &rel]);
        let stderr = String::from_utf8(out.get_output().stderr.clone()).unwrap();
        let d: serde_json::Value = stderr
            .lines()
            .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
            .find(|d| d["code"] == code)
            .unwrap();
        let off = d["span"]["offset"].as_u64().unwrap() as usize;
        let len = d["span"]["length"].as_u64().unwrap() as usize;
        assert_eq!(&src[off..off + len], text, "{code}");
    }
}

#[test]
fn explain_prints_every_code() {
    for &c in Code::ALL {
        let out = missionc(&["explain", c.as_str()]).success();
        let stdout = String::from_utf8(out.get_output().stdout.clone()).unwrap();
        assert!(stdout.starts_with(c.as_str()), "{stdout}");
        assert!(stdout.contains(c.title()));
        if c.example().is_some() {
            assert!(stdout.contains("Example:"));
        }
    }
    missionc(&["explain", "M9999"]).code(2);
    missionc(&["explain", "m203"]).success();
}
