#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
use missionc_grammar::parse;

#[test]
fn case_study_parses() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/case_study.mission"
    ))
    .unwrap();
    let p = parse(&text);
    assert!(p.diagnostics.is_empty(), "{:#?}", p.diagnostics);
    assert_eq!(
        p.mission.unwrap().items.len(),
        1 + 16 + 6 + 1 + 1 + 1 + 2 + 1 + 1
    );
}
