//! Completion: what the cursor's statement expects, read with the lexer.

use super::*;
use crate::index::Symbol;
use crate::view::View;
use lsp_types as lsp;
use missionc_grammar::lexer::{Lexer, Token};

/// How far before the cursor completion reads to learn what the statement
/// expects (64 KiB, far more than any item; the rest of a large file is not
/// lexed on every keystroke).
pub const COMPLETION_CONTEXT: usize = 64 * 1024;

/// What the cursor's statement expects.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Wanted {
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
pub(super) fn wanted(text: &str, prefix_start: usize) -> Option<Wanted> {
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
pub(super) const FORMULA_WORDS: [(&str, &str); 8] = [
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
                    format!("cell of {} `{name}`", grid.kind()),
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
