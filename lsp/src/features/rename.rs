//! Rename, refused for reserved words and non-names.

use super::*;
use crate::analysis::Analysis;
use crate::index::{Occurrence, Symbol};
use lsp_types as lsp;
use missionc_diagnostics::Span;
use missionc_grammar::lexer::{Lexer, Token};

/// Why a rename is refused (sent as an error response).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Refused(pub String);

/// The name under the cursor, if it can be renamed: every symbol but a
/// single grid cell (whose name comes from its grid; rename the grid).
pub fn prepare_rename(a: &Analysis, p: lsp::Position) -> Result<Option<lsp::Range>, Refused> {
    Ok(renamable(a, p)?.map(|o| range(&a.lines, o.span)))
}

pub(super) fn renamable(a: &Analysis, p: lsp::Position) -> Result<Option<&Occurrence>, Refused> {
    let Some(o) = a.index.at(offset(&a.lines, p)) else {
        return Ok(None);
    };
    if let Symbol::Cell { grid, .. } = o.symbol {
        let g = &a.index.grids[grid as usize].region.name;
        return Err(Refused(format!(
            "`{}` is a cell of grid `{g}`; rename the grid to rename all its cells",
            a.index.name(o.symbol)
        )));
    }
    Ok(Some(o))
}

/// Renames the symbol under the cursor everywhere it is declared or used
/// (a grid's cells' uses get the new prefix). The new name must be an
/// identifier, not a reserved word, and free in the symbol's namespace.
pub fn rename(
    a: &Analysis,
    uri: &lsp::Uri,
    p: lsp::Position,
    new_name: &str,
) -> Result<Option<lsp::WorkspaceEdit>, Refused> {
    let Some(o) = renamable(a, p)? else {
        return Ok(None);
    };
    if missionc_grammar::lexer::RESERVED_WORDS.contains(&new_name) {
        return Err(Refused(format!("`{new_name}` is a reserved word")));
    }
    // A name is what the lexer reads as one identifier.
    let tokens: Vec<_> = Lexer::new(new_name).collect();
    if !matches!(tokens.as_slice(), [Ok((0, Token::Ident(n), _))] if *n == new_name) {
        return Err(Refused(format!(
            "`{new_name}` is not a name: use letters, digits and `_`"
        )));
    }
    let old = a.index.name(o.symbol);
    if new_name != old && a.index.taken(o.symbol, new_name) {
        return Err(Refused(format!("`{new_name}` is already declared")));
    }
    let edits = a
        .index
        .occurrences_of(o.symbol, true)
        .into_iter()
        .map(|u| {
            // a cell's use `old_2_4` keeps its indices
            let span = match u.symbol {
                Symbol::Cell { .. } => Span::new(u.span.start, u.span.start + old.len()),
                _ => u.span,
            };
            lsp::TextEdit {
                range: range(&a.lines, span),
                new_text: new_name.to_string(),
            }
        })
        .collect();
    Ok(Some(workspace_edit(uri, edits)))
}
