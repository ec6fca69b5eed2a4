//! The outline (`textDocument/documentSymbol`): one symbol per item, a
//! block's fields as its children. Computed with each analysis from the AST,
//! which the analysis does not keep.

use crate::features::range;
use lsp_types as lsp;
use missionc_diagnostics::{LineIndex, Span};
use missionc_grammar::ast::{self, FieldValue, Item, Node};

pub use missionc_diagnostics::limits::MAX_OUTLINE_SYMBOLS;

#[allow(deprecated)] // `DocumentSymbol::deprecated` must be written out
fn symbol(
    lines: &LineIndex,
    name: String,
    detail: Option<String>,
    kind: lsp::SymbolKind,
    item: Span,
    selection: Span,
    children: Option<Vec<lsp::DocumentSymbol>>,
) -> lsp::DocumentSymbol {
    let item = item.to(selection);
    lsp::DocumentSymbol {
        name,
        detail,
        kind,
        tags: None,
        deprecated: None,
        range: range(lines, item),
        selection_range: range(lines, selection),
        children,
    }
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn fields(lines: &LineIndex, list: &[Node<ast::Field>]) -> Vec<lsp::DocumentSymbol> {
    list.iter()
        .map(|f| {
            let (detail, kind, children) = match &f.node.value {
                FieldValue::Formula(formula) => (
                    Some(one_line(lines.slice(formula.span))),
                    lsp::SymbolKind::PROPERTY,
                    None,
                ),
                FieldValue::Block(inner) => {
                    (None, lsp::SymbolKind::NAMESPACE, Some(fields(lines, inner)))
                }
                FieldValue::Assign(v) | FieldValue::Bare(v) => (
                    Some(one_line(lines.slice(v.span))),
                    lsp::SymbolKind::FIELD,
                    None,
                ),
                FieldValue::Error => (None, lsp::SymbolKind::FIELD, None),
            };
            symbol(
                lines,
                f.node.name.node.clone(),
                detail,
                kind,
                f.span,
                f.node.name.span,
                children,
            )
        })
        .collect()
}

/// The outline: one symbol per item, with a block's fields as children.
pub fn outline(ast: Option<&ast::Mission>, lines: &LineIndex) -> Vec<lsp::DocumentSymbol> {
    let Some(m) = ast else {
        return Vec::new();
    };
    let bulk = |i: &Item| matches!(i, Item::Region(_) | Item::Transition { .. });
    let others = m.items.iter().filter(|i| !bulk(&i.node)).count();
    let mut room = MAX_OUTLINE_SYMBOLS.saturating_sub(others);
    let mut left_out: Option<(usize, Span)> = None;
    let mut out = Vec::new();
    for item in &m.items {
        let s = item.span;
        let keep = if bulk(&item.node) {
            let fits = room > 0;
            room = room.saturating_sub(1);
            fits
        } else {
            out.len() < MAX_OUTLINE_SYMBOLS
        };
        if !keep {
            let (n, _) = left_out.get_or_insert((0, s));
            *n += 1;
            continue;
        }
        let sym = match &item.node {
            Item::Mission { name } => symbol(
                lines,
                name.node.clone(),
                Some("mission".into()),
                lsp::SymbolKind::MODULE,
                s,
                name.span,
                None,
            ),
            Item::Region(r) => {
                let mut detail = one_line(lines.slice(r.min.span.to(r.max.span)));
                if !r.labels.is_empty() {
                    let ls: Vec<&str> = r.labels.iter().map(|l| l.node.as_str()).collect();
                    detail.push_str(&format!(" label {}", ls.join(", ")));
                }
                symbol(
                    lines,
                    r.name.node.clone(),
                    Some(detail),
                    lsp::SymbolKind::STRUCT,
                    s,
                    r.name.span,
                    None,
                )
            }
            Item::Grid(g) => symbol(
                lines,
                g.name.node.clone(),
                Some(format!(
                    "grid {}",
                    one_line(lines.slice(g.min.span.to(g.divide.span)))
                )),
                lsp::SymbolKind::ARRAY,
                s,
                g.name.span,
                None,
            ),
            Item::Label { name, regions } => {
                let rs: Vec<&str> = regions.iter().map(|r| r.node.as_str()).collect();
                symbol(
                    lines,
                    name.node.clone(),
                    Some(format!("label = {}", rs.join(", "))),
                    lsp::SymbolKind::ENUM_MEMBER,
                    s,
                    name.span,
                    None,
                )
            }
            Item::Transition {
                from,
                to,
                both_ways,
                ..
            } => symbol(
                lines,
                format!(
                    "{} {} {}",
                    from.node,
                    if *both_ways { "<->" } else { "->" },
                    to.node
                ),
                Some("transition".into()),
                lsp::SymbolKind::EVENT,
                s,
                from.span.to(to.span),
                None,
            ),
            Item::Adjacency { .. } | Item::Overapprox { .. } => {
                let t = one_line(lines.slice(s));
                let head = t.split(' ').next().unwrap_or("").to_string();
                let at = Span::new(s.start, s.start + head.len());
                symbol(
                    lines,
                    t.trim_end_matches(';').to_string(),
                    None,
                    lsp::SymbolKind::PROPERTY,
                    s,
                    at,
                    None,
                )
            }
            Item::Dynamics(b)
            | Item::Agent(b)
            | Item::Operator(b)
            | Item::Map(b)
            | Item::Simulation(b) => {
                let (what, kind) = match &item.node {
                    Item::Dynamics(_) => ("dynamics", lsp::SymbolKind::CLASS),
                    Item::Agent(_) => ("agent", lsp::SymbolKind::OBJECT),
                    Item::Operator(_) => ("operator", lsp::SymbolKind::INTERFACE),
                    Item::Map(_) => ("map", lsp::SymbolKind::ARRAY),
                    _ => ("simulation", lsp::SymbolKind::NAMESPACE),
                };
                let (name, at) = match &b.name {
                    Some(n) => (n.node.clone(), n.span),
                    None => (what.to_string(), Span::new(s.start, s.start + what.len())),
                };
                symbol(
                    lines,
                    name,
                    Some(what.to_string()),
                    kind,
                    s,
                    at,
                    Some(fields(lines, &b.fields)),
                )
            }
            Item::Error => continue,
        };
        out.push(sym);
    }
    if let Some((n, at)) = left_out {
        let head = Span::new(at.start, at.start);
        out.push(symbol(
            lines,
            format!("… {n} more items not listed"),
            Some(format!(
                "the outline lists at most {MAX_OUTLINE_SYMBOLS} items"
            )),
            lsp::SymbolKind::NULL,
            head,
            head,
            None,
        ));
    }
    out
}
