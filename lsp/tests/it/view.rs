#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! Answers from a previous analysis through the edits made since: exact
//! where the edits do not touch the answer, `Stale` where they do.

use lsp_types as lsp;
use missionc_diagnostics::LineIndex;
use missionc_lsp::analysis;
use missionc_lsp::features;
use missionc_lsp::view::{Edit, Stale, View};
use std::str::FromStr;

const CASE_STUDY: &str = include_str!("../../../tests/fixtures/partition.mission");

fn pos(text: &str, needle: &str, shift: usize) -> lsp::Position {
    let at = text.find(needle).unwrap_or_else(|| panic!("{needle}")) + shift;
    let before = &text[..at];
    let line = before.matches('\n').count() as u32;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    lsp::Position::new(line, text[start..at].encode_utf16().count() as u32)
}

/// The case study with a line inserted at the top and `¬b` of ag1's soft
/// specification changed to `¬c`, and the edits that made it.
fn edited() -> (String, Vec<Edit>) {
    let mut text = CASE_STUDY.to_string();
    let mut edits = Vec::new();
    let top = "// an added line\n";
    text.insert_str(0, top);
    edits.push(Edit {
        start: 0,
        end: 0,
        len: top.len(),
    });
    let b = text.find("soft: □ ¬b").unwrap() + "soft: □ ¬".len();
    text.replace_range(b..b + 1, "c");
    edits.push(Edit {
        start: b,
        end: b + 1,
        len: 1,
    });
    (text, edits)
}

#[test]
fn hover_and_navigation_map_through_edits() {
    let (old, _) = analysis::language(CASE_STUDY, 1);
    let (text, edits) = edited();
    let lines = LineIndex::new(&text);
    let view = View {
        analysis: &old,
        current: &lines,
        edits: &edits,
    };
    let uri = lsp::Uri::from_str("file:///c.mission").unwrap();

    // `a` in ag1's hard specification: the range is in the new text, and the
    // lines of its uses are the new lines
    let a = pos(&text, "hard: □ ¬a", "hard: □ ¬".len());
    let h = features::hover(&view, a).unwrap().unwrap();
    assert_eq!(h.range.unwrap().start, a);
    let lsp::HoverContents::Markup(m) = h.contents else {
        panic!("markdown")
    };
    let ag2_hard = pos(&text, "hard: □ ¬a;\n  soft: □ ¬b ∧ ◇≤0.01", 0).line + 1;
    assert!(
        m.value
            .contains(&format!("line {ag2_hard}: agent `ag2`, hard")),
        "{}",
        m.value
    );

    // definition of the dynamics, in the new text
    let plant = pos(&text, "dynamics plant;", "dynamics ".len());
    let d = features::definition(&view, &uri, plant).unwrap().unwrap();
    assert_eq!(d[0].range.start, pos(&text, "plant {", 0));

    // the changed name: the old analysis cannot say what `c` is
    let c = pos(&text, "soft: □ ¬c", "soft: □ ¬".len());
    assert_eq!(features::hover(&view, c), Err(Stale));
    // references of `b` include the occurrence the edit replaced
    let b = pos(&text, "label b", "label ".len());
    assert_eq!(features::references(&view, &uri, b, true), Err(Stale));
    // `r5`, untouched, maps
    let r5 = pos(&text, "r5,", 0);
    let refs = features::references(&view, &uri, r5, true)
        .unwrap()
        .unwrap();
    assert_eq!(refs.len(), 2);
    assert_eq!(refs[1].range.start, r5);

    // the same view without edits is the analysis itself
    let (fresh, _) = analysis::language(&text, 2);
    let current = View::current(&fresh);
    let h = features::hover(&current, c).unwrap().unwrap();
    let lsp::HoverContents::Markup(m) = h.contents else {
        panic!("markdown")
    };
    assert!(m.value.contains("label c"));
}

#[test]
fn completion_reads_the_current_text() {
    let (old, _) = analysis::language(CASE_STUDY, 1);
    let mut text = CASE_STUDY.to_string();
    // typing `r1` in a new formula of ag2
    let at = text.find("hard: □ ¬a;\n  soft: □ ¬b ∧ ◇≤0.01").unwrap() + "hard: □ ¬a".len();
    text.insert_str(at, " ∧ □ ¬r1");
    let edits = [Edit {
        start: at,
        end: at,
        len: " ∧ □ ¬r1".len(),
    }];
    let lines = LineIndex::new(&text);
    let view = View {
        analysis: &old,
        current: &lines,
        edits: &edits,
    };
    let p = pos(&text, "¬r1;", "¬r1".len());
    let list = features::completion(&view, p);
    let names: Vec<&str> = list.items.iter().map(|i| i.label.as_str()).collect();
    assert_eq!(
        names,
        vec!["r1", "r10", "r11", "r12", "r13", "r14", "r15", "r16"]
    );
}
