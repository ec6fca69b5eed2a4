//! One document version, analysed: its text and line index, the symbol
//! index, the outline and the diagnostics.
//!
//! Analysis has two stages, as the compiler's check does
//! ([`missionc_compiler::check_language`] and
//! [`missionc_compiler::check_models`]): the language stage (parse, names,
//! boxes, formulas; what every request needs) and the model stage
//! (transition systems and the feasibility search), which only adds
//! diagnostics. Together they give exactly the diagnostics of
//! `missionc check`.

use crate::index::Index;
use lsp_types as lsp;
use missionc_compiler::{check_models_cached, Checked, CheckedMission, ModelCache, Options};
use missionc_diagnostics::{Diagnostic, LineIndex};
use missionc_grammar::{ast, Parsed};

/// A document version after the language stage (and perhaps the model stage).
#[derive(Debug)]
pub struct Analysis {
    /// The document version analysed (the client's number).
    pub version: i32,
    /// The server's revision of the document analysed (set by the worker;
    /// versions are compared by it).
    pub revision: u64,
    /// The text and its line starts.
    pub lines: LineIndex,
    /// Declarations and uses.
    pub index: Index,
    /// The outline.
    pub outline: Vec<lsp::DocumentSymbol>,
    /// The diagnostics so far, sorted and capped as the CLI's.
    pub diagnostics: Vec<Diagnostic>,
    /// Whether the model stage has run (or had nothing to do).
    pub complete: bool,
}

/// What the language stage gives beyond the analysis.
pub struct Stage {
    /// The checked mission, when the model stage has work to do.
    pub mission: Option<CheckedMission>,
    /// The AST, when the text had no syntax diagnostic (so that the next
    /// version can re-parse only what changed).
    pub ast: Option<ast::Mission>,
}

/// The language stage of `text`.
pub fn language(text: &str, version: i32) -> (Analysis, Option<CheckedMission>) {
    let (a, stage) = language_parsed(text, version, missionc_grammar::parse(text), None);
    (a, stage.mission)
}

/// The language stage of `text`, given its parse (`parsed` must be what
/// [`missionc_grammar::parse`] gives for `text`).
/// `files` reads what a `map` item names, relative to the document.
pub fn language_parsed(
    text: &str,
    version: i32,
    parsed: Parsed,
    files: Option<missionc_compiler::Files<'_>>,
) -> (Analysis, Stage) {
    let clean = parsed.diagnostics.is_empty();
    let Checked {
        ast,
        mission,
        diagnostics,
        resolution,
    } = missionc_compiler::check_parsed_files(text, parsed, files);
    let lines = LineIndex::new(text);
    let index = Index::build(
        text,
        ast.as_ref(),
        resolution,
        mission.as_ref().map(|m| &m.regions),
    );
    let outline = crate::outline::outline(ast.as_ref(), &lines);
    let analysis = Analysis {
        version,
        revision: 0,
        lines,
        index,
        outline,
        diagnostics,
        complete: mission.is_none(),
    };
    let stage = Stage {
        mission,
        ast: ast.filter(|_| clean),
    };
    (analysis, stage)
}

/// The model stage: the language stage's diagnostics of `text` with the
/// transition-system and feasibility diagnostics merged in. `cache` holds
/// the document's transition systems from its previous model stage.
pub fn models(
    text: &str,
    mission: &CheckedMission,
    diagnostics: Vec<Diagnostic>,
    cache: &mut ModelCache,
) -> Vec<Diagnostic> {
    let more = check_models_cached(mission, Options::default(), cache);
    Checked {
        ast: None,
        mission: None,
        diagnostics,
        resolution: None,
    }
    .extend(more, text)
    .diagnostics
}
