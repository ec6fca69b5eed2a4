//! The language features, each a pure function of a [`View`] or an
//! [`Analysis`]: hover, definition, references, rename, completion, semantic
//! tokens, quick fixes, and the conversion of diagnostics (the outline is in
//! [`crate::outline`]). Positions are LSP's: 0-based lines and UTF-16
//! columns, converted through a [`LineIndex`].

use crate::analysis::Analysis;
use crate::index::{Index, Occurrence, Symbol};
use crate::view::{Stale, View};
use lsp_types as lsp;
use missionc_diagnostics::{Diagnostic, LineIndex, Severity, Span};
use missionc_grammar::lexer::{Lexer, Token};

pub use missionc_diagnostics::limits::MAX_HOVER_USES;

pub use missionc_diagnostics::limits::MAX_HOVER_REGIONS;

pub use missionc_diagnostics::limits::MAX_COMPLETION_ITEMS;

/// How far before the cursor completion reads to learn what the statement
/// expects (64 KiB, far more than any item; the rest of a large file is not
/// lexed on every keystroke).
pub const COMPLETION_CONTEXT: usize = 64 * 1024;

/// The semantic token types, in legend order.
pub const TOKEN_TYPES: [lsp::SemanticTokenType; 5] = [
    lsp::SemanticTokenType::OPERATOR,
    lsp::SemanticTokenType::KEYWORD,
    lsp::SemanticTokenType::NUMBER,
    lsp::SemanticTokenType::VARIABLE,
    lsp::SemanticTokenType::ENUM_MEMBER,
];

/// The semantic token modifiers, in legend order: `temporal` marks the MITL
/// operators (`G`, `F`, `U` and their aliases).
pub fn token_modifiers() -> Vec<lsp::SemanticTokenModifier> {
    vec![lsp::SemanticTokenModifier::new("temporal")]
}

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

fn location(uri: &lsp::Uri, lines: &LineIndex, span: Span) -> lsp::Location {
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

fn coords(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x}")).collect();
    format!("[{}]", parts.join(", "))
}

fn names(ix: &Index, labels: &[u32]) -> String {
    if labels.is_empty() {
        return "none".to_string();
    }
    let parts: Vec<String> = labels
        .iter()
        .map(|&l| format!("`{}`", ix.labels[l as usize].name))
        .collect();
    parts.join(", ")
}

/// "used N times" with the first uses listed by line and context.
fn uses(v: &View<'_>, s: Symbol) -> String {
    let a = v.analysis;
    let refs = a.index.occurrences_of(s, false);
    if refs.is_empty() {
        return "not used".to_string();
    }
    let mut out = format!(
        "used {} time{}:",
        refs.len(),
        if refs.len() == 1 { "" } else { "s" }
    );
    for o in refs.iter().take(MAX_HOVER_USES) {
        out.push_str(&format!(
            "\n- line {}: {}",
            v.line(o.span.start),
            a.index.contexts[o.context as usize]
        ));
    }
    if refs.len() > MAX_HOVER_USES {
        out.push_str(&format!("\n- … and {} more", refs.len() - MAX_HOVER_USES));
    }
    out
}

fn block_text(a: &Analysis, item: Span) -> String {
    let t = a.lines.slice(item);
    let lines: Vec<&str> = t.lines().collect();
    if lines.len() <= 12 {
        t.to_string()
    } else {
        format!("{}\n  …\n}}", lines[..10].join("\n"))
    }
}

fn hover_markdown(v: &View<'_>, s: Symbol) -> String {
    let a = v.analysis;
    let ix = &a.index;
    let fence = |code: &str| format!("```mission\n{code}\n```");
    match s {
        Symbol::Region(i) => {
            let r = &ix.regions[i as usize];
            format!(
                "{}\n\nregion, box {} .. {}\n\nlabels: {}\n\n{}",
                fence(&format!(
                    "region {} = box {}",
                    r.name,
                    a.lines.slice(r.corners)
                )),
                coords(&r.min),
                coords(&r.max),
                names(ix, &ix.labels_of(s)),
                uses(v, s)
            )
        }
        Symbol::Cell { grid, .. } => {
            let g = &ix.grids[grid as usize].region;
            let (lo, hi) = ix.bounds(s).unwrap_or_default();
            format!(
                "{}\n\ncell of grid `{}` (line {})\n\nlabels: {}\n\n{}",
                fence(&format!(
                    "region {} = box {} .. {}",
                    ix.name(s),
                    coords(&lo),
                    coords(&hi)
                )),
                g.name,
                v.line(g.name_span.start),
                names(ix, &ix.labels_of(s)),
                uses(v, s)
            )
        }
        Symbol::Grid(i) => {
            let g = &ix.grids[i as usize];
            let cells = match &g.counts {
                Some(c) => {
                    let total: usize = c.iter().product();
                    let last: Vec<String> = c.iter().map(|n| n.to_string()).collect();
                    format!(
                        "{total} cells, `{0}_{1}` … `{0}_{2}`",
                        g.region.name,
                        vec!["1"; c.len()].join("_"),
                        last.join("_")
                    )
                }
                None => "cells: the `divide` counts are invalid".to_string(),
            };
            format!(
                "{}\n\n{cells}\n\nlabels of every cell: {}\n\n{}",
                fence(&format!(
                    "grid {}",
                    a.lines.slice(g.region.item).trim_start_matches("grid ")
                )),
                names(ix, &g.region.labels),
                uses(v, s)
            )
        }
        Symbol::Label(i) => {
            let l = &ix.labels[i as usize];
            let mut held: Vec<String> = Vec::new();
            let mut seen = std::collections::HashSet::new();
            for &h in &l.holds_in {
                if seen.insert(h) {
                    held.push(match h {
                        Symbol::Grid(_) => format!("every cell of grid `{}`", ix.name(h)),
                        _ => format!("`{}`", ix.name(h)),
                    });
                }
            }
            let count = held.len();
            let mut regions = held
                .iter()
                .take(MAX_HOVER_REGIONS)
                .cloned()
                .collect::<Vec<_>>()
                .join(", ");
            if count > MAX_HOVER_REGIONS {
                regions.push_str(&format!(", … and {} more", count - MAX_HOVER_REGIONS));
            }
            if count == 0 {
                regions = "no region".to_string();
            }
            let lines: Vec<String> = l
                .declarations
                .iter()
                .take(MAX_HOVER_USES)
                .map(|d| v.line(d.start).to_string())
                .collect();
            format!(
                "{}\n\nholds in {regions}\n\ndeclared on line{} {}{}\n\n{}",
                fence(&format!("label {}", l.name)),
                if l.declarations.len() == 1 { "" } else { "s" },
                lines.join(", "),
                if l.declarations.len() > MAX_HOVER_USES {
                    ", …"
                } else {
                    ""
                },
                uses(v, s)
            )
        }
        Symbol::Dynamics(i) => {
            let d = &ix.dynamics[i as usize];
            format!("{}\n\n{}", fence(&block_text(a, d.item)), uses(v, s))
        }
        Symbol::Agent(i) => {
            let d = &ix.agents[i as usize];
            format!("{}\n\n{}", fence(&block_text(a, d.item)), uses(v, s))
        }
    }
}

/// Hover on a name: a region's box and labels, a label's regions, a block's
/// text, and where the symbol is used.
pub fn hover(v: &View<'_>, p: lsp::Position) -> Result<Option<lsp::Hover>, Stale> {
    let at = v.offset(p)?;
    let (span, value) = match v.analysis.index.at(at) {
        Some(o) => (o.span, hover_markdown(v, o.symbol)),
        None => match operator_at(v.analysis, at) {
            Some(found) => found,
            None => return Ok(None),
        },
    };
    Ok(Some(lsp::Hover {
        range: Some(v.range(span)?),
        contents: lsp::HoverContents::Markup(lsp::MarkupContent {
            kind: lsp::MarkupKind::Markdown,
            value,
        }),
    }))
}

/// The formula operator at `at`, and what it means (docs/SEMANTICS.md §2), with
/// the interval written after it.
fn operator_at(a: &Analysis, at: usize) -> Option<(Span, String)> {
    let f = a
        .index
        .formulas
        .iter()
        .find(|f| f.start <= at && at <= f.end)?;
    let src = a.lines.text().get(f.start..f.end)?;
    let tokens: Vec<(usize, Token<'_>, usize)> = Lexer::new(src).flatten().collect();
    let i = tokens
        .iter()
        .position(|(s, _, e)| f.start + s <= at && at < f.start + e)?;
    let (s, tok, e) = &tokens[i];
    let written = &src[*s..*e];
    // `[a, b]` or `<= b` right after a temporal operator
    let interval = match tokens.get(i + 1) {
        Some((is, Token::LBracket, _)) => tokens[i + 1..]
            .iter()
            .find(|(_, t, _)| *t == Token::RBracket)
            .map(|(_, _, ie)| src[*is..*ie].to_string()),
        Some((_, Token::Le, _)) => match tokens.get(i + 2) {
            Some((_, Token::Number(b), _)) => Some(format!("[0, {b}]")),
            _ => None,
        },
        _ => None,
    };
    let window = interval.unwrap_or_else(|| "[0, inf]".to_string());
    let text = match tok {
        Token::Always => format!(
            "**always** `{written}`: the operand holds at every time of {window} (relative to now)"
        ),
        Token::Eventually => format!(
            "**eventually** `{written}`: the operand holds at some time of {window} (relative to now)"
        ),
        Token::Until => format!(
            "**until** `{written}`: the right operand holds at some time of {window}, and the left \
             one at every time before it"
        ),
        Token::Not => format!("**not** `{written}`: the operand does not hold"),
        Token::And => format!("**and** `{written}`: both hold (the subformulas of the fragment are joined by it)"),
        Token::Or => format!("**or** `{written}`: at least one holds (propositional operands only)"),
        Token::Implies => format!("**implies** `{written}`: if the left holds, so does the right (propositional operands only)"),
        _ => return None,
    };
    Some((Span::new(f.start + s, f.start + e), text))
}

fn locations(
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
fn name_at<'v>(v: &View<'v>, p: lsp::Position) -> Result<Option<&'v Occurrence>, Stale> {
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

/// Why a rename is refused (sent as an error response).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Refused(pub String);

/// The name under the cursor, if it can be renamed: every symbol but a
/// single grid cell (whose name comes from its grid; rename the grid).
pub fn prepare_rename(a: &Analysis, p: lsp::Position) -> Result<Option<lsp::Range>, Refused> {
    Ok(renamable(a, p)?.map(|o| range(&a.lines, o.span)))
}

fn renamable(a: &Analysis, p: lsp::Position) -> Result<Option<&Occurrence>, Refused> {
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

/// Edits of one document.
fn workspace_edit(uri: &lsp::Uri, edits: Vec<lsp::TextEdit>) -> lsp::WorkspaceEdit {
    // `WorkspaceEdit::changes` is keyed by `Uri`, which clippy thinks
    // mutable (it holds a cell); its hash is the URI's text.
    #[allow(clippy::mutable_key_type)]
    let changes = std::collections::HashMap::from([(uri.clone(), edits)]);
    lsp::WorkspaceEdit {
        changes: Some(changes),
        ..Default::default()
    }
}

/// What the cursor's statement expects.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Wanted {
    /// Inside `hard:`/`soft:`: regions, cells, labels and formula words.
    Formula,
    /// `start`, transitions, label lists: regions and cells.
    Region,
    /// After `label` in a region or grid item.
    Label,
    /// The `dynamics` field of an agent.
    Dynamics,
    /// The name of an `operator` item.
    Agent,
}

/// Reads the statement around `offset` with the lexer: the tokens since the
/// last `;`, `{` or `}`, and the kind of block it is in.
fn wanted(text: &str, prefix_start: usize) -> Option<Wanted> {
    let mut stmt: Vec<Token<'_>> = Vec::new();
    let mut blocks: Vec<Option<Token<'_>>> = Vec::new();
    // Read back at most COMPLETION_CONTEXT bytes, from a line start.
    let mut from = prefix_start.saturating_sub(COMPLETION_CONTEXT);
    while !text.is_char_boundary(from) {
        from -= 1;
    }
    if from > 0 {
        from = text[from..prefix_start]
            .find('\n')
            .map_or(prefix_start, |i| from + i + 1);
    }
    for t in Lexer::new(&text[from..prefix_start]).flatten() {
        let (_, tok, _) = t;
        match tok {
            Token::Semi => stmt.clear(),
            Token::LBrace => {
                blocks.push(stmt.first().cloned());
                stmt.clear();
            }
            Token::RBrace => {
                blocks.pop();
                stmt.clear();
            }
            t => stmt.push(t),
        }
    }
    let in_agent = matches!(blocks.last(), Some(Some(Token::Agent)));
    let first = stmt.first().cloned();
    match first? {
        Token::Hard | Token::Soft if stmt.contains(&Token::Colon) => Some(Wanted::Formula),
        Token::Ident("start") if in_agent => Some(Wanted::Region),
        Token::Dynamics if in_agent => Some(Wanted::Dynamics),
        Token::Transition => Some(Wanted::Region),
        Token::Label if blocks.is_empty() && stmt.contains(&Token::Eq) => Some(Wanted::Region),
        Token::Region | Token::Grid if stmt.contains(&Token::Label) => Some(Wanted::Label),
        Token::Operator if blocks.is_empty() && stmt.len() == 1 => Some(Wanted::Agent),
        _ => None,
    }
}

/// The formula words offered in formulas.
const FORMULA_WORDS: [(&str, &str); 8] = [
    ("G", "always"),
    ("F", "eventually"),
    ("U", "until"),
    ("always", "G"),
    ("eventually", "F"),
    ("until", "U"),
    ("true", "the formula that always holds"),
    ("false", "the formula that never holds"),
];

/// Completion of names where the statement expects them: regions, grid
/// cells and labels in formulas, regions in `start`, transitions and label
/// lists, labels after `label`, dynamics and agents by name.
///
/// The statement is read from the current text; the names come from the
/// view's analysis (names declared since it are missing until the next).
pub fn completion(v: &View<'_>, p: lsp::Position) -> lsp::CompletionList {
    let a = v.analysis;
    let text = v.current.text();
    let at = offset(v.current, p);
    let start = text[..at]
        .char_indices()
        .rev()
        .find(|&(_, c)| !(c.is_ascii_alphanumeric() || c == '_'))
        .map_or(0, |(i, c)| i + c.len_utf8());
    let prefix = &text[start..at];
    let mut list = lsp::CompletionList {
        is_incomplete: false,
        items: Vec::new(),
    };
    let Some(want) = wanted(text, start) else {
        return list;
    };
    let ix = &a.index;
    let push = |list: &mut lsp::CompletionList,
                label: &str,
                kind: lsp::CompletionItemKind,
                detail: String| {
        if !label.starts_with(prefix) {
            return true;
        }
        if list.items.len() >= MAX_COMPLETION_ITEMS {
            list.is_incomplete = true;
            return false;
        }
        list.items.push(lsp::CompletionItem {
            label: label.to_string(),
            kind: Some(kind),
            detail: Some(detail),
            ..Default::default()
        });
        true
    };
    let regions = matches!(want, Wanted::Formula | Wanted::Region);
    let labels = matches!(want, Wanted::Formula | Wanted::Label);
    if want == Wanted::Formula {
        for (w, d) in FORMULA_WORDS {
            push(
                &mut list,
                w,
                lsp::CompletionItemKind::KEYWORD,
                d.to_string(),
            );
        }
    }
    if labels {
        for l in &ix.labels {
            let detail = format!("label, {} declaration(s)", l.declarations.len());
            if !push(
                &mut list,
                &l.name,
                lsp::CompletionItemKind::ENUM_MEMBER,
                detail,
            ) {
                return list;
            }
        }
    }
    if regions {
        for r in &ix.regions {
            let detail = format!("region {} .. {}", coords(&r.min), coords(&r.max));
            if !push(&mut list, &r.name, lsp::CompletionItemKind::STRUCT, detail) {
                return list;
            }
        }
        for (g, grid) in ix.grids.iter().enumerate() {
            let name = &grid.region.name;
            // Only grids whose cells can start with what was typed.
            if !(name.starts_with(prefix) || prefix.starts_with(name.as_str())) {
                continue;
            }
            let total: usize = grid.counts.as_ref().map_or(0, |c| c.iter().product());
            for index in 0..total {
                let s = Symbol::Cell {
                    grid: g as u32,
                    index: index as u32,
                };
                let label = ix.name(s);
                if !push(
                    &mut list,
                    &label,
                    lsp::CompletionItemKind::STRUCT,
                    format!("cell of grid `{name}`"),
                ) {
                    return list;
                }
            }
        }
    }
    if want == Wanted::Dynamics {
        for d in &ix.dynamics {
            push(
                &mut list,
                &d.name,
                lsp::CompletionItemKind::CLASS,
                "dynamics".into(),
            );
        }
    }
    if want == Wanted::Agent {
        for d in &ix.agents {
            push(
                &mut list,
                &d.name,
                lsp::CompletionItemKind::CLASS,
                "agent".into(),
            );
        }
    }
    list
}

/// Semantic tokens of the formulas: boolean and temporal operators (the
/// latter with the `temporal` modifier), `true`/`false`/`inf`, interval
/// numbers, and propositions as regions or labels.
pub fn semantic_tokens(a: &Analysis) -> lsp::SemanticTokens {
    let text = a.lines.text();
    let mut data = Vec::new();
    let (mut line, mut col) = (0u32, 0u32);
    for f in &a.index.formulas {
        let Some(src) = text.get(f.start..f.end) else {
            continue;
        };
        for (s, tok, e) in Lexer::new(src).flatten() {
            let (ty, modifiers) = match tok {
                Token::Always | Token::Eventually | Token::Until => (0, 1),
                Token::Not | Token::And | Token::Or | Token::Implies | Token::Le => (0, 0),
                Token::True | Token::False | Token::Inf => (1, 0),
                Token::Number(_) => (2, 0),
                Token::Ident(_) => match a.index.at(f.start + s).map(|o| o.symbol) {
                    Some(Symbol::Label(_)) => (4, 0),
                    Some(_) => (3, 0),
                    None => continue,
                },
                _ => continue,
            };
            let (l, c) = a.lines.line_utf16(f.start + s);
            let (l, c) = (l as u32, c as u32);
            let length = src[s..e].encode_utf16().count() as u32;
            let delta_line = l - line;
            let delta_start = if delta_line == 0 { c - col } else { c };
            data.push(lsp::SemanticToken {
                delta_line,
                delta_start,
                length,
                token_type: ty,
                token_modifiers_bitset: modifiers,
            });
            (line, col) = (l, c);
        }
    }
    lsp::SemanticTokens {
        result_id: None,
        data,
    }
}
