#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! Normalisation and classification of formulas (SEMANTICS.md §2), against
//! hand-written expectations.

use missionc_compiler::{check_with, Options};

/// Normalisation does not depend on feasibility (that is the planner's test).
fn check(text: &str) -> missionc_compiler::Checked {
    check_with(text, Options { feasibility: false })
}
use missionc_diagnostics::Code;

fn mission(soft: &str) -> String {
    format!(
        "region s = box [0, 0] .. [1, 1];\n\
         region a = box [1, 0] .. [2, 1];\n\
         region b = box [2, 0] .. [3, 1];\n\
         region c = box [3, 0] .. [4, 1];\n\
         dynamics p {{ A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 1; }}\n\
         agent x {{ dynamics p; start s; soft: {soft}; }}\n"
    )
}

fn normalised(soft: &str) -> Vec<(String, &'static str)> {
    let c = check(&mission(soft));
    assert!(!c.has_errors(), "{soft}: {:#?}", c.diagnostics);
    let m = c.mission.unwrap();
    m.agents[0]
        .soft
        .subformulas
        .iter()
        .map(|s| (s.text.clone(), s.class.as_str()))
        .collect()
}

fn rejected(soft: &str) -> (Code, String) {
    let src = mission(soft);
    let c = check(&src);
    let d = c
        .diagnostics
        .iter()
        .find(|d| d.is_error())
        .unwrap_or_else(|| panic!("{soft} was accepted"));
    (
        d.code,
        src[d.primary.span.start..d.primary.span.end].to_string(),
    )
}

fn pairs(xs: &[(&str, &'static str)]) -> Vec<(String, &'static str)> {
    xs.iter().map(|(t, c)| (t.to_string(), *c)).collect()
}

#[test]
fn forms_of_the_fragment_are_classified() {
    assert_eq!(normalised("G !a"), pairs(&[("G !a", "type_ii")]));
    assert_eq!(
        normalised("F[0, 0.5] c"),
        pairs(&[("F[0, 0.5] c", "temporally_bounded")])
    );
    assert_eq!(
        normalised("F <= 0.5 c"),
        pairs(&[("F[0, 0.5] c", "temporally_bounded")])
    );
    assert_eq!(normalised("F c"), pairs(&[("F c", "type_i")]));
    assert_eq!(
        normalised("F[2, inf] c"),
        pairs(&[("F[2, inf] c", "type_i")])
    );
    assert_eq!(
        normalised("G[1, 2] !b"),
        pairs(&[("G[1, 2] !b", "temporally_bounded")])
    );
    assert_eq!(
        normalised("!a U[0, 3] c"),
        pairs(&[("!a U[0, 3] c", "temporally_bounded")])
    );
    assert_eq!(normalised("!a until c"), pairs(&[("!a U c", "type_i")]));
    assert_eq!(normalised("s || a"), pairs(&[("s || a", "initial")]));
}

#[test]
fn paper_syntax_and_aliases_agree() {
    let paper = normalised("□ ¬b ∧ ◇≤0.5 c ∧ ◇ <= 0.9 a");
    let ascii = normalised("G !b && F <= 0.5 c && eventually [0, 0.9] a");
    assert_eq!(paper, ascii);
    assert_eq!(
        paper,
        pairs(&[
            ("G !b", "type_ii"),
            ("F[0, 0.5] c", "temporally_bounded"),
            ("F[0, 0.9] a", "temporally_bounded")
        ])
    );
}

#[test]
fn negations_are_pushed_through_temporal_operators() {
    assert_eq!(
        normalised("!F[0, 1] a"),
        pairs(&[("G[0, 1] !a", "temporally_bounded")])
    );
    assert_eq!(normalised("!G a"), pairs(&[("F !a", "type_i")]));
    assert_eq!(
        normalised("!(F a || G !b)"),
        pairs(&[("G !a", "type_ii"), ("F b", "type_i")])
    );
    assert_eq!(normalised("!!G !a"), pairs(&[("G !a", "type_ii")]));
    assert_eq!(
        normalised("!(s -> G a)"),
        pairs(&[("s", "initial"), ("F !a", "type_i")])
    );
}

#[test]
fn unbounded_always_over_a_conjunction_is_split_but_bounded_is_not() {
    assert_eq!(
        normalised("G (!a && !b)"),
        pairs(&[("G !a", "type_ii"), ("G !b", "type_ii")])
    );
    assert_eq!(
        normalised("G[0, 1] (!a && !b)"),
        pairs(&[("G[0, 1] (!a && !b)", "temporally_bounded")])
    );
}

#[test]
fn trivial_subformulas_are_dropped_and_duplicates_removed() {
    assert_eq!(normalised("F <= 2 true && G true && true"), pairs(&[]));
    assert_eq!(
        normalised("true U <= 3 c"),
        pairs(&[("F[0, 3] c", "temporally_bounded")])
    );
    assert_eq!(
        normalised("F c && F c && G !a && G !a"),
        pairs(&[("F c", "type_i"), ("G !a", "type_ii")])
    );
    // A bounded F of `true` away from 0 is not trivially true: it needs an observation in the window.
    assert_eq!(
        normalised("F[1, 2] true"),
        pairs(&[("F[1, 2] true", "temporally_bounded")])
    );
}

/// The nested conjuncts of a soft part (SEMANTICS.md §12), as `--emit mitl`
/// writes them, beside its flat subformulas.
fn nested(soft: &str) -> (Vec<String>, Vec<(String, &'static str)>) {
    let c = check(&mission(soft));
    assert!(!c.has_errors(), "{soft}: {:#?}", c.diagnostics);
    let m = c.mission.unwrap();
    let a = &m.agents[0];
    (
        a.soft.nested.iter().map(|n| n.text.clone()).collect(),
        a.soft
            .subformulas
            .iter()
            .map(|s| (s.text.clone(), s.class.as_str()))
            .collect(),
    )
}

#[test]
fn formulas_outside_the_flat_fragment_are_nested_conjuncts() {
    let n = |xs: &[&str]| xs.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    assert_eq!(nested("G F a"), (n(&["G F a"]), vec![]));
    assert_eq!(nested("F (a U b)"), (n(&["F (a U b)"]), vec![]));
    assert_eq!(nested("F a || F b"), (n(&["F a || F b"]), vec![]));
    // `->` and `!` are rewritten into the normal form first.
    assert_eq!(nested("s -> F b"), (n(&["!s || F b"]), vec![]));
    assert_eq!(nested("!(F a && F b)"), (n(&["G !a || G !b"]), vec![]));
    assert_eq!(
        nested("G (a -> F[0, 5] (b && G[0, 1] !c))"),
        (n(&["G (!a || F[0, 5] (b && G[0, 1] !c))"]), vec![])
    );
    // Flat conjuncts stay monitors; duplicates go.
    assert_eq!(
        nested("F[0, 10] (a && F[0, 3] b) && F c && F[0, 10] (a && F[0, 3] b)"),
        (
            n(&["F[0, 10] (a && F[0, 3] b)"]),
            pairs(&[("F c", "type_i")])
        )
    );
}

#[test]
fn what_the_normal_form_cannot_say_points_at_the_operator() {
    assert_eq!(
        rejected("!(a U b)"),
        (Code::TemporalUnderConnective, "!".into())
    );
    assert_eq!(
        rejected("G !(a U[0, 2] F b)"),
        (Code::TemporalUnderConnective, "!".into())
    );
    assert_eq!(rejected("F[2, 1] a"), (Code::BadInterval, "[2, 1]".into()));
    assert_eq!(rejected("F[inf, inf] a"), (Code::BadInterval, "inf".into()));
    assert_eq!(
        rejected("F (a && G[3, 1] b)"),
        (Code::BadInterval, "[3, 1]".into())
    );
}

#[test]
fn the_hard_part_is_checked_at_the_start() {
    let src = mission("true").replace("soft: true;", "hard: G !s;");
    let c = check(&src);
    assert!(c
        .diagnostics
        .iter()
        .any(|d| d.code == Code::StartViolatesHard));
    let src = mission("true").replace("soft: true;", "hard: F[0, 0] a;");
    assert!(check(&src)
        .diagnostics
        .iter()
        .any(|d| d.code == Code::StartViolatesHard));
    // A window that opens later is not violated at time 0.
    let src = mission("true").replace("soft: true;", "hard: G[1, 2] !s && F[0, 0] s && !a U b;");
    let c = check(&src);
    assert!(!c.has_errors(), "{:#?}", c.diagnostics);
}

#[test]
fn nested_conjunctions_under_unbounded_always_split_fully() {
    assert_eq!(
        normalised("G !(s && c -> a)"),
        pairs(&[("G s", "type_ii"), ("G c", "type_ii"), ("G !a", "type_ii")])
    );
    assert_eq!(
        normalised("G (!a && (!b && !c))"),
        pairs(&[
            ("G !a", "type_ii"),
            ("G !b", "type_ii"),
            ("G !c", "type_ii")
        ])
    );
}
