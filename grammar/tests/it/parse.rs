#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
use missionc_grammar::parse;

#[test]
fn case_study_parses() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/fixtures/partition.mission"
    ))
    .unwrap();
    let p = parse(&text);
    assert!(p.diagnostics.is_empty(), "{:#?}", p.diagnostics);
    assert_eq!(
        p.mission.unwrap().items.len(),
        1 + 16 + 6 + 1 + 1 + 1 + 2 + 1 + 1
    );
}

/// One mistake, one diagnostic: the recovery points of the grammar.
#[test]
fn each_mistake_is_reported_once() {
    let cases = [
        // missing `;` between fields
        "dynamics p { A = [[0]]; B = [[1]]; u_max = 1.0 gain = 2; }",
        // missing `;` before `}`
        "agent a { preference { h = 0.5 } kappa { margin = 0.1; } }",
        // missing `,` in a list
        "label l = r1 r1;",
        // `=` for a formula field
        "agent a { hard = G !r1; start r1; }",
        // a formula typo inside parentheses
        "agent c { hard: G (r1 r1) && F r1; }",
        // a missing `}` before the next item
        "dynamics p { A = [[0]];\nagent a { start r1; }",
        // missing `;` after an item
        "region r1 = box [0] .. [1]\nregion r2 = box [1] .. [2];",
    ];
    for text in cases {
        let p = parse(text);
        assert_eq!(p.diagnostics.len(), 1, "{text}\n{:#?}", p.diagnostics);
        assert_eq!(
            p.diagnostics[0].code,
            missionc_diagnostics::Code::UnexpectedToken,
            "{text}"
        );
    }
}

#[test]
fn every_error_of_a_file_is_reported() {
    let text = "region a = box [0] .. [1]\nregion b = box [1] .. [2];\nlabel l = a b;\ntransition a -> b 1;\n";
    let p = parse(text);
    assert_eq!(p.diagnostics.len(), 3, "{:#?}", p.diagnostics);
    let lines: Vec<usize> = p
        .diagnostics
        .iter()
        .map(|d| text[..d.primary.span.start].matches('\n').count() + 1)
        .collect();
    assert_eq!(lines, [2, 3, 4]);
}
