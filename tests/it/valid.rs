#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! Valid but unusual files must pass `check` without errors.

use missionc_compiler::check;

fn ok(text: &str) -> missionc_compiler::CheckedMission {
    let c = check(text);
    assert!(!c.has_errors(), "rejected:\n{text}\n{:#?}", c.diagnostics);
    c.mission.unwrap()
}

const PLANT: &str = "dynamics p { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 1; }\n";

#[test]
fn empty_and_comment_only_files() {
    let m = ok("");
    assert!(m.regions.is_empty() && m.agents.is_empty());
    ok("// nothing\n/* nested /* comments */ still comment */\n");
    ok("\u{FEFF}// a byte-order mark first\n");
}

#[test]
fn crlf_and_no_trailing_newline() {
    let m = ok(
        "region a = box [0, 0] .. [1, 1];\r\nregion b = box [1, 0] .. [2, 1];\r\nlabel l = a, b;",
    );
    assert_eq!(m.labels[0].regions.len(), 2);
}

#[test]
fn forward_references_and_any_item_order() {
    let m = ok(&format!(
        "operator x {{ true_h = 0.25; }}\nagent x {{ start a; dynamics p; soft: F <= 1 goal; }}\n\
         label goal = b;\n{PLANT}region b = box [1, 0] .. [2, 1];\nregion a = box [0, 0] .. [1, 1];\n\
         transition a <-> b : 0.5;\nmission late_name;"
    ));
    assert_eq!(m.name.as_deref(), Some("late_name"));
    assert_eq!(m.transitions.len(), 2);
    assert_eq!(m.operators.len(), 1);
}

#[test]
fn labels_union_and_inline_labels() {
    let m = ok("region a = box [0] .. [1] label red, hot;\nregion b = box [1] .. [2];\nlabel red = b;\nlabel red = a;");
    let red = m.labels.iter().find(|l| l.name == "red").unwrap();
    assert_eq!(red.regions.len(), 2);
    assert_eq!(m.regions.get(0).labels.len(), 2);
}

#[test]
fn grids_name_their_cells_and_carry_labels() {
    let m = ok(&format!("grid cell = box [0, 0] .. [1, 1] divide [4, 2] label floor;\n{PLANT}agent x {{ dynamics p; start cell_4_2; hard: G floor; }}"));
    assert_eq!(m.regions.len(), 8);
    let c = m.regions.iter().find(|r| r.name == "cell_2_1").unwrap();
    assert_eq!(
        (c.min.to_vec(), c.max.to_vec()),
        (vec![0.25, 0.0], vec![0.5, 0.5])
    );
    assert_eq!(m.labels[0].regions.len(), 8);
}

#[test]
fn touching_boxes_and_other_dimensions() {
    ok("region a = box [0, 0] .. [1, 1];\nregion b = box [1, 1] .. [2, 2];\nregion c = box [1, 0] .. [2, 1];");
    ok("region a = box [0, 0, 0] .. [1, 1, 1];\nregion b = box [1, 0, 0] .. [2, 1, 1];\ndynamics p { A = [[0,0,0],[0,0,0],[0,0,0]]; B = [[1],[0],[0]]; u_max = 1; }");
    ok("region a = box [-2.5] .. [-1];\nregion b = box [-1] .. [1e-3];");
}

#[test]
fn every_formula_word_and_alias() {
    let text = format!(
        "region s = box [0, 0] .. [1, 1];\nregion t = box [1, 0] .. [2, 1];\n{PLANT}\
         agent x {{ dynamics p; start s; hard: always (t || s) && true; soft: eventually [0.5, inf] t ∧ □[0, ∞] (¬t → s) ∧ (s until ≤ 2 t) ∧ F[1, 1] t ∧ t U [0.1, 0.2] s; }}"
    );
    ok(&text);
}

#[test]
fn agent_with_defaults_and_beta_prior() {
    let m = ok(&format!(
        "region s = box [0, 0] .. [1, 1];\n{PLANT}agent x {{ dynamics p; start s; preference {{ prior = beta(2, 6); }} kappa {{ margin = 0; }} }}"
    ));
    let a = &m.agents[0];
    assert!(a.hard.subformulas.is_empty() && a.soft.subformulas.is_empty());
    assert_eq!(a.preference.h, 0.25);
    assert_eq!(a.kappa.epsilon, 0.02);
    assert_eq!(a.human_u_max, 1.0);
}

#[test]
fn the_case_study() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/partition.mission"
    ))
    .unwrap();
    let m = ok(&text);
    assert_eq!(m.regions.len(), 16);
    assert_eq!(m.agents.len(), 2);
    assert_eq!(m.dimension, 2);
    assert_eq!(m.dynamics[0].a.as_slice(), &[1.0, 0.0, 1.0, 2.0]); // column-major [[1, 1], [0, 2]]
    assert_eq!(m.simulation.seed, 7);
}
