#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! Every `--format dot` output rendered with Graphviz (when `dot` is
//! installed; `.ci/run` installs it): it renders, and a label of several
//! lines is drawn as several lines, never with a literal `\n`.

use std::process::{Command, Stdio};

fn dot_available() -> bool {
    Command::new("dot").arg("-V").output().is_ok()
}

fn emit(file: &str, emit: &str) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_missionc"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["compile", file, "--emit", emit, "--format", "dot"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{file} {emit}: {out:?}");
    String::from_utf8(out.stdout).unwrap()
}

/// The text lines Graphviz draws, from its SVG.
fn drawn_lines(dot_text: &str) -> Vec<String> {
    use std::io::Write;
    let mut child = Command::new("dot")
        .arg("-Tsvg")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(dot_text.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "dot failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let svg = String::from_utf8(out.stdout).unwrap();
    svg.split("<text")
        .skip(1)
        .filter_map(|t| t.split_once('>').map(|(_, rest)| rest))
        .filter_map(|t| t.split_once("</text>").map(|(inner, _)| inner.to_string()))
        .collect()
}

#[test]
fn every_dot_output_renders_with_its_lines() {
    if !dot_available() {
        eprintln!("skipped: Graphviz `dot` is not installed");
        return;
    }
    for file in ["examples/tour.mission", "examples/case_study.mission"] {
        for kind in ["wts", "tahd", "product"] {
            let lines = drawn_lines(&emit(file, kind));
            assert!(!lines.is_empty(), "{file} {kind}");
            for l in &lines {
                assert!(
                    !l.contains("\\n") && !l.contains('\\'),
                    "{file} {kind}: {l:?}"
                );
            }
        }
    }
    // The tour's wet hall: its name and its label on two lines.
    let wts = drawn_lines(&emit("examples/tour.mission", "wts"));
    let hall = wts.iter().position(|l| l == "hall").expect("a line `hall`");
    assert_eq!(wts[hall + 1], "wet");
    // A TAhd location: its name, its evaluation, its derivatives.
    let tahd = drawn_lines(&emit("examples/tour.mission", "tahd"));
    let l0 = tahd.iter().position(|l| l == "L0").expect("a line `L0`");
    assert!(tahd[l0 + 1].starts_with('('), "{:?}", &tahd[l0..l0 + 3]);
    assert!(tahd[l0 + 2].starts_with("dc="), "{:?}", &tahd[l0..l0 + 3]);
}
