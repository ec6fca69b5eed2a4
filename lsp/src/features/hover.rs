//! Hover: a name's declaration and uses, an operator's meaning.

use super::*;
use crate::analysis::Analysis;
use crate::index::{Index, Symbol};
use crate::view::{Stale, View};
use lsp_types as lsp;
use missionc_diagnostics::Span;
use missionc_grammar::lexer::{Lexer, Token};

pub(super) fn coords(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x}")).collect();
    format!("[{}]", parts.join(", "))
}

pub(super) fn names(ix: &Index, labels: &[u32]) -> String {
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
pub(super) fn uses(v: &View<'_>, s: Symbol) -> String {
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

pub(super) fn block_text(a: &Analysis, item: Span) -> String {
    let t = a.lines.slice(item);
    let lines: Vec<&str> = t.lines().collect();
    if lines.len() <= 12 {
        t.to_string()
    } else {
        format!("{}\n  …\n}}", lines[..10].join("\n"))
    }
}

pub(super) fn hover_markdown(v: &View<'_>, s: Symbol) -> String {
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
            let kind = ix.grids[grid as usize].kind();
            let g = &ix.grids[grid as usize].region;
            let (lo, hi) = ix.bounds(s).unwrap_or_default();
            format!(
                "{}\n\ncell of {kind} `{}` (line {})\n\nlabels: {}\n\n{}",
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
            if g.edges.is_some() {
                // A map: its item as written; its cells' labels follow the
                // map's classes, cell by cell.
                return format!(
                    "{}\n\n{cells}, read from the map's files\n\n{}",
                    fence(a.lines.slice(g.region.item)),
                    uses(v, s)
                );
            }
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
pub(super) fn operator_at(a: &Analysis, at: usize) -> Option<(Span, String)> {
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
