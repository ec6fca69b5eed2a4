//! Quick fixes: a diagnostic's suggested replacement.

use super::*;
use crate::analysis::Analysis;
use lsp_types as lsp;

/// Quick fixes for the diagnostics whose primary span meets `range`: the
/// "did you mean" replacements (a misspelt region, label, field, dynamics or
/// agent name).
pub fn code_actions(a: &Analysis, uri: &lsp::Uri, r: lsp::Range) -> Vec<lsp::CodeActionOrCommand> {
    let (lo, hi) = (offset(&a.lines, r.start), offset(&a.lines, r.end));
    a.diagnostics
        .iter()
        .filter_map(|d| {
            let fix = d.suggestion.as_deref()?;
            let s = d.primary.span;
            if s.end < lo || s.start > hi {
                return None;
            }
            let edit = lsp::TextEdit {
                range: range(&a.lines, s),
                new_text: fix.to_string(),
            };
            Some(lsp::CodeActionOrCommand::CodeAction(lsp::CodeAction {
                title: format!("Replace `{}` with `{fix}`", a.lines.slice(s)),
                kind: Some(lsp::CodeActionKind::QUICKFIX),
                diagnostics: Some(vec![diagnostic(uri, &a.lines, d)]),
                edit: Some(workspace_edit(uri, vec![edit])),
                is_preferred: Some(true),
                ..Default::default()
            }))
        })
        .collect()
}
