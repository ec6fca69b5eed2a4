//! One document version, analysed: its text and line index, the recovered
//! AST, the symbol index and the diagnostics.
//!
//! Analysis has two stages, as the compiler's check does
//! ([`missionc_compiler::check_language`] and
//! [`missionc_compiler::check_models`]): the language stage (parse, names,
//! boxes, formulas; what every request needs) and the model stage
//! (transition systems and the feasibility search), which only adds
//! diagnostics. Together they give exactly the diagnostics of
//! `missionc check`.

use crate::index::Index;
use missionc_compiler::{check_language, check_models, Checked, CheckedMission, Options};
use missionc_diagnostics::{Diagnostic, LineIndex};
use missionc_grammar::ast;

/// A document version after the language stage (and perhaps the model stage).
#[derive(Debug)]
pub struct Analysis {
    /// The document version analysed.
    pub version: i32,
    /// The text and its line starts.
    pub lines: LineIndex,
    /// The AST the parser recovered.
    pub ast: Option<ast::Mission>,
    /// Declarations and uses.
    pub index: Index,
    /// The diagnostics so far, sorted and capped as the CLI's.
    pub diagnostics: Vec<Diagnostic>,
    /// Whether the model stage has run (or had nothing to do).
    pub complete: bool,
}

/// The language stage: the analysis, and the checked mission when the model
/// stage has work to do.
pub fn language(text: &str, version: i32) -> (Analysis, Option<CheckedMission>) {
    let Checked {
        ast,
        mission,
        diagnostics,
    } = check_language(text);
    let index = Index::build(ast.as_ref());
    let analysis = Analysis {
        version,
        lines: LineIndex::new(text),
        ast,
        index,
        diagnostics,
        complete: mission.is_none(),
    };
    (analysis, mission)
}

/// The model stage: the language stage's diagnostics of `text` with the
/// transition-system and feasibility diagnostics merged in.
pub fn models(
    text: &str,
    mission: &CheckedMission,
    diagnostics: Vec<Diagnostic>,
) -> Vec<Diagnostic> {
    let more = check_models(mission, Options::default());
    Checked {
        ast: None,
        mission: None,
        diagnostics,
    }
    .extend(more, text)
    .diagnostics
}
