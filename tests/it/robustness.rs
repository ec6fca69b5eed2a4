#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! Hostile and random input: `check` never panics, never hangs, and every
//! diagnostic it gives has a code and a span inside the text on character
//! boundaries. The stack of a test thread is 2 MiB, smaller than the CLI's,
//! so these also show the depth limits are low enough.

use missionc_compiler::check;
use missionc_diagnostics::Diagnostic;
use proptest::prelude::*;

fn assert_well_formed(text: &str, diags: &[Diagnostic]) {
    for d in diags {
        for span in std::iter::once(d.primary.span).chain(d.secondary.iter().map(|l| l.span)) {
            assert!(
                span.start <= span.end && span.end <= text.len(),
                "{d:?} outside {}",
                text.len()
            );
            assert!(
                text.is_char_boundary(span.start) && text.is_char_boundary(span.end),
                "{d:?}"
            );
        }
        assert!(!d.message.is_empty());
        assert!(d.code.as_str().starts_with('M'));
    }
}

fn errors_with_spans(text: &str) {
    let c = check(text);
    assert!(c.has_errors(), "accepted: {}", &text[..text.len().min(200)]);
    assert_well_formed(text, &c.diagnostics);
}

/// Tokens besides the reserved words (`RESERVED_WORDS`, added in `tokens()`).
const TOKENS: &[&str] = &[
    "r1",
    "r2",
    "red",
    "A",
    "B",
    "u_max",
    "h",
    "start",
    "0",
    "1.5",
    "-2",
    "1e-3",
    ".5",
    "1e",
    "\"s\"",
    "\"unterminated",
    ";",
    ":",
    ",",
    "=",
    "..",
    "(",
    ")",
    "[",
    "]",
    "{",
    "}",
    "->",
    "<->",
    "||",
    "&&",
    "!",
    "<=",
    "□",
    "◇",
    "¬",
    "∧",
    "∨",
    "→",
    "≤",
    "∞",
    "/*",
    "*/",
    "//",
    "\n",
    "\r\n",
    "$",
    "é",
    "\u{FEFF}",
];

fn tokens() -> Vec<&'static str> {
    missionc_grammar::lexer::RESERVED_WORDS
        .iter()
        .chain(TOKENS)
        .copied()
        .collect()
}

fn case_study() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/partition.mission"
    ))
    .unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn token_soup_never_panics(tokens in prop::collection::vec(prop::sample::select(tokens()), 0..80)) {
        let text = tokens.join(" ");
        let c = check(&text);
        assert_well_formed(&text, &c.diagnostics);
    }

    #[test]
    fn mutations_of_the_case_study_never_panic(
        edits in prop::collection::vec((any::<prop::sample::Index>(), 0usize..4, prop::sample::select(tokens())), 1..6)
    ) {
        let mut text = case_study();
        for (at, kind, tok) in edits {
            let mut i = at.index(text.len() + 1).min(text.len());
            while !text.is_char_boundary(i) { i -= 1; }
            match kind {
                0 => text.insert_str(i, tok),
                1 => { let mut j = (i + 5).min(text.len()); while !text.is_char_boundary(j) { j += 1; } text.replace_range(i..j, ""); }
                2 => { let mut j = (i + 3).min(text.len()); while !text.is_char_boundary(j) { j += 1; } text.replace_range(i..j, tok); }
                _ => { let mut j = (i + 40).min(text.len()); while !text.is_char_boundary(j) { j += 1; } let dup = text[i..j].to_string(); text.insert_str(j, &dup); }
            }
        }
        let c = check(&text);
        assert_well_formed(&text, &c.diagnostics);
        if c.mission.is_none() {
            prop_assert!(c.has_errors(), "no mission but no error");
        }
    }
}

const AGENT: &str = "region s = box [0] .. [1];\ndynamics p { A = [[0]]; B = [[1]]; u_max = 1; }\n";

#[test]
fn deep_parentheses() {
    errors_with_spans(&format!(
        "{AGENT}agent x {{ dynamics p; start s; hard: {}s{}; }}",
        "(".repeat(100_000),
        ")".repeat(100_000)
    ));
}

#[test]
fn long_negation_chain() {
    errors_with_spans(&format!(
        "{AGENT}agent x {{ dynamics p; start s; hard: {}s; }}",
        "!".repeat(9_999)
    ));
    errors_with_spans(&format!(
        "{AGENT}agent x {{ dynamics p; start s; hard: {}s; }}",
        "!".repeat(1_000_000)
    ));
}

#[test]
fn long_right_associative_chains() {
    errors_with_spans(&format!(
        "{AGENT}agent x {{ dynamics p; start s; soft: {}s; }}",
        "s -> ".repeat(5_000)
    ));
    errors_with_spans(&format!(
        "{AGENT}agent x {{ dynamics p; start s; soft: {}s; }}",
        "s U ".repeat(5_000)
    ));
    errors_with_spans(&format!(
        "{AGENT}agent x {{ dynamics p; start s; soft: {}s; }}",
        "G ".repeat(5_000)
    ));
}

#[test]
fn a_long_flat_conjunction_is_fine_until_the_subformula_limit() {
    // 4,000 `F s     // 9,000 `&&` of one proposition: flat, deduplicated to one subformula.    // 9,000 `&&` of one proposition: flat, deduplicated to one subformula.`: 8,000 operators, one flat conjunction, deduplicated to one subformula.
    let text = format!(
        "{AGENT}agent x {{ dynamics p; start s; soft: {}s; }}",
        "F s && ".repeat(4_000)
    );
    let c = check(&text);
    assert!(!c.has_errors(), "{:?}", c.diagnostics.first());
}

#[test]
fn deep_matrices_and_blocks() {
    errors_with_spans(&format!(
        "dynamics p {{ A = {}0{}; }}",
        "[".repeat(50_000),
        "]".repeat(50_000)
    ));
    errors_with_spans(&format!("agent x {{ {} }}", "preference { ".repeat(50_000)));
}

#[test]
fn huge_grids_and_numbers() {
    errors_with_spans("grid g = box [0, 0] .. [1, 1] divide [1e9, 1e9];");
    errors_with_spans(
        "grid g = box [0, 0] .. [1, 1] divide [18446744073709551616, 18446744073709551616];",
    );
    errors_with_spans("grid g = box [0, 0, 0] .. [1, 1, 1] divide [200, 200, 200];");
    errors_with_spans("region r = box [0, 0] .. [1e999, 1];");
    errors_with_spans(&format!("region r = box [{}] .. [1];", "9".repeat(100_000)));
}

#[test]
fn durations_whose_sum_would_overflow_are_refused_at_once() {
    let text = "region a = box [0, 0] .. [1, 1];\nregion b = box [1, 0] .. [2, 1];\n\
                region c = box [2, 0] .. [3, 1];\nlabel g = c;\nadjacency explicit;\n\
                transition a -> b : 1e308;\ntransition b -> c : 1e308;\n\
                dynamics p { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 1; }\n\
                agent x { dynamics p; start a; soft: F g; }\n";
    let t0 = std::time::Instant::now();
    let c = check(text);
    assert!(t0.elapsed().as_secs() < 5, "{:?}", t0.elapsed());
    assert_well_formed(text, &c.diagnostics);
    let codes: Vec<&str> = c.diagnostics.iter().map(|d| d.code.as_str()).collect();
    assert_eq!(
        codes.iter().filter(|&&c| c == "M0305").count(),
        2,
        "{codes:?}"
    );
    // At the limit itself the mission checks.
    let c = check(&text.replace("1e308", "1e9"));
    assert!(c.mission.is_some(), "{:?}", c.diagnostics);
}

#[test]
fn a_workspace_wider_than_floating_point_can_span_is_refused() {
    // Each box is finite; together they would span 2e308 (infinite).
    let text = "region a = box [-1e308, 0] .. [0, 1];\nregion b = box [0, 0] .. [1e308, 1];\n";
    let c = check(text);
    assert_well_formed(text, &c.diagnostics);
    let far = c
        .diagnostics
        .iter()
        .filter(|d| d.code.as_str() == "M0305")
        .count();
    assert_eq!(far, 2, "{:?}", c.diagnostics);
    // At the limit a box is taken.
    let c = check("region a = box [-1e12, 0] .. [1e12, 1];\n");
    assert!(c.mission.is_some(), "{:?}", c.diagnostics);
}

#[test]
fn unterminated_things_at_the_end() {
    for t in [
        "/*",
        "/* /* */",
        "region r = box [0",
        "\"",
        "agent x {",
        "region r = box [0] .. [1]; /* a",
    ] {
        errors_with_spans(t);
    }
}

#[test]
fn many_unknown_names_stay_fast() {
    // Suggestions are capped, so 20,000 misspellings against 10,000 regions
    // do not cost 2·10⁸ edit distances.
    let mut text = String::new();
    for i in 0..10_000 {
        text.push_str(&format!("region r{i} = box [{i}] .. [{}];\n", i + 1));
    }
    for i in 0..20_000 {
        text.push_str(&format!("label l{i} = q{i};\n"));
    }
    errors_with_spans(&text);
}

#[test]
fn saturated_dynamics_on_a_large_partition_hit_the_integration_budget() {
    // u_max far below what the gain asks: every automatic transition is integrated,
    // and none arrives within its step limit; the budget turns that into M0511.
    let text = "grid g = box [0, 0] .. [1, 1] divide [20, 20];\n\
                dynamics p { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 0.0001; }\n\
                agent x { dynamics p; start g_1_1; }\n";
    let c = check(text);
    assert!(
        c.diagnostics
            .iter()
            .any(|d| d.code == missionc_diagnostics::Code::IntegrationBudget),
        "{:?}",
        c.diagnostics.first()
    );
    assert_well_formed(text, &c.diagnostics);
}

#[test]
fn many_agents_with_many_deadlines_on_a_grid_check_quickly() {
    // 40 agents with 12 soft deadlines each: check bounds every automaton and leaves
    // the expensive feasibility searches to `plan`.
    let mut text = String::from("grid g = box [0, 0] .. [1, 1] divide [60, 60];\n");
    text.push_str(
        "dynamics p { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 100; gain = 10; }\n",
    );
    for a in 0..40 {
        let soft: Vec<String> = (0..12)
            .map(|k| format!("F <= {} g_{}_{}", k + 1, (a + k) % 60 + 1, (3 * k) % 60 + 1))
            .collect();
        text.push_str(&format!(
            "agent a{a} {{ dynamics p; start g_1_{}; soft: {}; }}\n",
            a + 1,
            soft.join(" && ")
        ));
    }
    let c = check(&text);
    assert!(!c.has_errors(), "{:?}", c.diagnostics.first());
}

#[test]
fn a_flood_of_errors_stops_reading_after_the_shown_ones() {
    use missionc_diagnostics::limits::MAX_DIAGNOSTICS;
    // Lexical errors on one line, syntax errors on many: both stop once
    // more errors than can be shown were found, and say so.
    for text in [
        format!("mission r;\n{}", "@ ".repeat(1 << 20)),
        format!("mission r;\n{}", "region = ;\n".repeat(1 << 17)),
        format!("mission r;\n{}", "agent a { hard: F ; }\n".repeat(1 << 16)),
    ] {
        let c = check(&text);
        assert!(c.has_errors());
        assert_well_formed(&text, &c.diagnostics);
        assert!(
            c.diagnostics.len() <= MAX_DIAGNOSTICS + 1,
            "{}",
            c.diagnostics.len()
        );
        let last = c.diagnostics.last().unwrap();
        assert_eq!(last.code.as_str(), "M0509");
        assert!(
            last.message.contains("reading stopped after"),
            "{}",
            last.message
        );
        // Where it stopped is early in the file.
        let at: usize = last
            .message
            .split("at byte ")
            .nth(1)
            .and_then(|s| s.split(':').next())
            .and_then(|s| s.parse().ok())
            .unwrap();
        assert!(at < text.len() / 100, "{at} of {}", text.len());
    }
    // A file with few errors is read to the end (no note).
    let c = check("mission r;\nregion = ;\nregion = ;\n");
    assert!(c
        .diagnostics
        .iter()
        .all(|d| !d.message.contains("reading stopped")));
}

#[test]
fn diagnostics_on_a_megabyte_line_give_the_position_without_quoting_it() {
    let dir = std::env::temp_dir().join(format!("missionc-long-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("long.mission");
    let line = "@ ".repeat(1 << 20);
    std::fs::write(&file, format!("mission r;\n{line}\n")).unwrap();
    let check_it = || {
        assert_cmd::Command::cargo_bin("missionc")
            .unwrap()
            .env("NO_COLOR", "1")
            .args(["check", file.to_str().unwrap()])
            .output()
            .unwrap()
    };
    let out = check_it();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    // 200 diagnostics, none quoting the 2 MiB line.
    assert!(err.len() < 200_000, "{} bytes", err.len());
    // The position goes under the message (miette wraps it at 80 columns).
    let joined = err.replace("\n  │ ", " ");
    assert!(
        joined.contains("long.mission:2:3 (a line of 2097152 bytes, too long to quote)"),
        "{}",
        &err[..err.len().min(2000)]
    );
    // A normal line is still quoted.
    std::fs::write(&file, "mission r;\nregion = ;\n").unwrap();
    let out = check_it();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("region = ;") && !err.contains("too long to quote"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn verify_keeps_to_its_time_budget_and_says_what_it_left_undecided() {
    let run = |extra: &[&str]| {
        assert_cmd::Command::cargo_bin("missionc")
            .unwrap()
            .current_dir(concat!(env!("CARGO_MANIFEST_DIR")))
            .env("NO_COLOR", "1")
            .args(["verify", "examples/case_study.mission", "--format", "json"])
            .args(extra)
            .output()
            .unwrap()
    };
    // A budget of 1 ms: the problems after it are not posed, and what they
    // leave undecided is exit 4 (the search is cut by the budget too).
    let out = run(&["--budget-ms", "1"]);
    assert_eq!(out.status.code(), Some(4));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let checks: Vec<&serde_json::Value> = v["agents"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|a| a["checks"].as_array().unwrap())
        .collect();
    let spent = checks
        .iter()
        .filter(|c| c["status"] == "unknown")
        .filter(|c| c["reason"].as_str().unwrap().contains("--budget-ms"))
        .count();
    assert!(spent > 0, "{v}");
    // Nothing undecided is called proved: the certificate always asks z3.
    assert!(checks
        .iter()
        .filter(|c| c["check"] == "plan_certificate")
        .all(|c| c["status"] == "unknown"));
    assert_eq!(v["exit"], 4);
    // --strict is accepted and changes nothing: undecided is never exit 0.
    assert_eq!(
        run(&["--budget-ms", "1", "--strict"]).status.code(),
        Some(4)
    );
}
