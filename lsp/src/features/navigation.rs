//! Go to definition and find references.

use crate::index::Occurrence;
use crate::view::{Stale, View};
use lsp_types as lsp;
use missionc_diagnostics::Span;

pub(super) fn locations(
    v: &View<'_>,
    uri: &lsp::Uri,
    spans: impl IntoIterator<Item = Span>,
) -> Result<Vec<lsp::Location>, Stale> {
    spans
        .into_iter()
        .map(|s| Ok(lsp::Location::new(uri.clone(), v.range(s)?)))
        .collect()
}

/// The name under the cursor, whose span still maps to the current text.
pub(super) fn name_at<'v>(v: &View<'v>, p: lsp::Position) -> Result<Option<&'v Occurrence>, Stale> {
    let Some(o) = v.analysis.index.at(v.offset(p)?) else {
        return Ok(None);
    };
    v.range(o.span)?;
    Ok(Some(o))
}

/// Where the name under the cursor is declared (every declaration of a
/// label; a grid cell's grid).
pub fn definition(
    v: &View<'_>,
    uri: &lsp::Uri,
    p: lsp::Position,
) -> Result<Option<Vec<lsp::Location>>, Stale> {
    let Some(o) = name_at(v, p)? else {
        return Ok(None);
    };
    locations(v, uri, v.analysis.index.declarations(o.symbol)).map(Some)
}

/// Every use of the name under the cursor (a grid's include its cells').
pub fn references(
    v: &View<'_>,
    uri: &lsp::Uri,
    p: lsp::Position,
    declarations: bool,
) -> Result<Option<Vec<lsp::Location>>, Stale> {
    let Some(o) = name_at(v, p)? else {
        return Ok(None);
    };
    let spans = v
        .analysis
        .index
        .occurrences_of(o.symbol, declarations)
        .into_iter()
        .map(|o| o.span);
    locations(v, uri, spans).map(Some)
}
