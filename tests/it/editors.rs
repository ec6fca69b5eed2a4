#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! The editor files in `editors/`: the TextMate grammar knows every reserved
//! word and operator of the lexer, and the VS Code manifest starts
//! `missionc lsp` for `.mission` files.

use missionc_grammar::lexer::RESERVED_WORDS;
use serde_json::Value;

fn read(path: &str) -> String {
    std::fs::read_to_string(format!("{}/{path}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

/// The `match` patterns of one repository entry of the grammar.
fn patterns(grammar: &Value, entry: &str) -> Vec<regex::Regex> {
    grammar["repository"][entry]["patterns"]
        .as_array()
        .unwrap_or_else(|| panic!("repository entry `{entry}`"))
        .iter()
        .filter_map(|p| p["match"].as_str())
        .map(|m| regex::Regex::new(&format!("^(?:{m})$")).unwrap())
        .collect()
}

#[test]
fn the_textmate_grammar_covers_the_lexer() {
    let grammar: Value =
        serde_json::from_str(&read("editors/vscode/syntaxes/mission.tmLanguage.json")).unwrap();
    assert_eq!(grammar["scopeName"], "source.mission");
    let words: Vec<regex::Regex> = ["keywords", "operators", "constants"]
        .iter()
        .flat_map(|e| patterns(&grammar, e))
        .collect();
    for w in RESERVED_WORDS {
        assert!(
            words.iter().any(|r| r.is_match(w)),
            "reserved word `{w}` is highlighted"
        );
    }
    // every operator spelling and alias of LANGUAGE.md
    let ops = patterns(&grammar, "operators");
    for op in [
        "!", "&&", "||", "->", "<->", "<=", "..", "□", "◇", "¬", "∧", "∨", "→", "≤", "[]", "<>",
    ] {
        assert!(ops.iter().any(|r| r.is_match(op)), "operator `{op}`");
    }
    // identifiers that merely start like a keyword are not keywords
    for name in ["Goal", "regions", "F1", "always_on", "until2"] {
        assert!(
            !words.iter().any(|r| r.is_match(name)),
            "`{name}` is a name"
        );
    }
    let numbers = patterns(&grammar, "numbers");
    for n in ["12", "0.5", "1e-3", "-2.0"] {
        assert!(numbers.iter().any(|r| r.is_match(n)), "number `{n}`");
    }
}

#[test]
fn the_vscode_manifest_starts_the_language_server() {
    let manifest: Value = serde_json::from_str(&read("editors/vscode/package.json")).unwrap();
    let lang = &manifest["contributes"]["languages"][0];
    assert_eq!(lang["id"], "mission");
    assert_eq!(lang["extensions"][0], ".mission");
    let grammar = &manifest["contributes"]["grammars"][0];
    assert_eq!(grammar["language"], "mission");
    let path = grammar["path"].as_str().unwrap().trim_start_matches("./");
    assert!(std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("editors/vscode")
        .join(path)
        .exists());
    let main = manifest["main"].as_str().unwrap().trim_start_matches("./");
    let js = read(&format!("editors/vscode/{main}"));
    assert!(js.contains(r#"args: ["lsp"]"#), "{js}");
    assert!(manifest["dependencies"]["vscode-languageclient"].is_string());
    let config: Value =
        serde_json::from_str(&read("editors/vscode/language-configuration.json")).unwrap();
    assert_eq!(config["comments"]["lineComment"], "//");
}

/// The reserved words have one source (the lexer's list, itself tested
/// against the lexer's tokens); LANGUAGE.md and `explain M0108` list each,
/// in its order.
#[test]
fn the_docs_list_every_reserved_word() {
    let language = read("docs/LANGUAGE.md");
    let start = language.find("- Reserved words: `").unwrap() + "- Reserved words: `".len();
    let listed: Vec<&str> = language[start..][..language[start..].find('`').unwrap()]
        .split_whitespace()
        .collect();
    assert_eq!(listed, RESERVED_WORDS, "docs/LANGUAGE.md");
    let explain = missionc_diagnostics::Code::ReservedWord.explanation();
    let quoted: Vec<&str> = explain
        .split('`')
        .skip(1)
        .step_by(2)
        .take(2)
        .flat_map(str::split_whitespace)
        .collect();
    assert_eq!(quoted, RESERVED_WORDS, "explain M0108");
}
