//! Conversions to the protocol's types: LSP positions (0-based lines,
//! UTF-16 columns) through a [`LineIndex`], ranges, locations, diagnostics
//! and workspace edits.

use lsp_types as lsp;
use missionc_diagnostics::{Diagnostic, LineIndex, Severity, Span};

/// An LSP position as a byte offset.
pub fn offset(lines: &LineIndex, p: lsp::Position) -> usize {
    lines.offset_utf16(p.line as usize, p.character as usize)
}

/// A byte offset as an LSP position.
pub fn position(lines: &LineIndex, offset: usize) -> lsp::Position {
    let (line, col) = lines.line_utf16(offset);
    lsp::Position::new(line as u32, col as u32)
}

/// A span as an LSP range.
pub fn range(lines: &LineIndex, span: Span) -> lsp::Range {
    lsp::Range::new(position(lines, span.start), position(lines, span.end))
}

pub(super) fn location(uri: &lsp::Uri, lines: &LineIndex, span: Span) -> lsp::Location {
    lsp::Location::new(uri.clone(), range(lines, span))
}

/// A diagnostic as LSP's: the same code, message and spans as the CLI; the
/// help line is appended to the message (LSP has no field for it) and also
/// kept in `data.help`; labels become related information.
pub fn diagnostic(uri: &lsp::Uri, lines: &LineIndex, d: &Diagnostic) -> lsp::Diagnostic {
    let mut message = d.message.clone();
    if let Some(help) = &d.help {
        message.push_str("\nhelp: ");
        message.push_str(help);
    }
    let mut related = Vec::with_capacity(1 + d.secondary.len());
    if !d.primary.message.is_empty() {
        related.push(lsp::DiagnosticRelatedInformation {
            location: location(uri, lines, d.primary.span),
            message: d.primary.message.clone(),
        });
    }
    for l in &d.secondary {
        related.push(lsp::DiagnosticRelatedInformation {
            location: location(uri, lines, l.span),
            message: if l.message.is_empty() {
                "related".to_string()
            } else {
                l.message.clone()
            },
        });
    }
    lsp::Diagnostic {
        range: range(lines, d.primary.span),
        severity: Some(match d.severity {
            Severity::Error => lsp::DiagnosticSeverity::ERROR,
            Severity::Warning => lsp::DiagnosticSeverity::WARNING,
        }),
        code: Some(lsp::NumberOrString::String(d.code.as_str().to_string())),
        code_description: None,
        source: Some("missionc".to_string()),
        message,
        related_information: (!related.is_empty()).then_some(related),
        tags: None,
        data: Some(serde_json::json!({
            "help": d.help,
            "label": d.primary.message,
            "title": d.code.title(),
            "suggestion": d.suggestion.as_deref(),
        })),
    }
}

/// Edits of one document.
pub(super) fn workspace_edit(uri: &lsp::Uri, edits: Vec<lsp::TextEdit>) -> lsp::WorkspaceEdit {
    // `WorkspaceEdit::changes` is keyed by `Uri`, which clippy thinks
    // mutable (it holds a cell); its hash is the URI's text.
    #[allow(clippy::mutable_key_type)]
    let changes = std::collections::HashMap::from([(uri.clone(), edits)]);
    lsp::WorkspaceEdit {
        changes: Some(changes),
        ..Default::default()
    }
}
