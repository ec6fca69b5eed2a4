//! The editor resolves names with the checker's resolver (one table,
//! `Checked::resolution`): checked here against a brute-force resolver
//! written from LANGUAGE.md "Items" (every name of every item spelt out,
//! the first declaration wins, grids expanded cell by cell), on every
//! example, and in files with syntax errors, where the checker still
//! resolves what the parser recovered.

use missionc_diagnostics::Span;
use missionc_grammar::ast::{FieldValue, FormulaKind, Item, Value};
use missionc_lsp::analysis;
use missionc_lsp::index::Symbol;
use std::collections::HashMap;

/// Every name a mission declares among regions, cells and labels, with the
/// spans that declare it: regions and cells first-declared-wins, labels
/// (any name not a region or cell) all their declarations.
fn brute_force(m: &missionc_grammar::ast::Mission) -> HashMap<String, Vec<Span>> {
    let mut regions: HashMap<String, Vec<Span>> = HashMap::new();
    for item in &m.items {
        match &item.node {
            Item::Region(r) => {
                regions
                    .entry(r.name.node.clone())
                    .or_insert(vec![r.name.span]);
            }
            Item::Grid(g) => {
                let counts: Vec<usize> = g.divide.node.iter().map(|c| c.node as usize).collect();
                if counts.is_empty() || counts.iter().product::<usize>() > 10_000 {
                    continue;
                }
                let mut idx = vec![1usize; counts.len()];
                loop {
                    let name = std::iter::once(g.name.node.clone())
                        .chain(idx.iter().map(|i| i.to_string()))
                        .collect::<Vec<_>>()
                        .join("_");
                    regions.entry(name).or_insert(vec![g.name.span]);
                    let mut k = counts.len();
                    loop {
                        if k == 0 {
                            break;
                        }
                        k -= 1;
                        idx[k] += 1;
                        if idx[k] <= counts[k] {
                            break;
                        }
                        idx[k] = 1;
                        if k == 0 {
                            k = usize::MAX;
                            break;
                        }
                    }
                    if k == usize::MAX {
                        break;
                    }
                }
            }
            _ => {}
        }
    }
    let mut labels: HashMap<String, Vec<Span>> = HashMap::new();
    for item in &m.items {
        let names: Vec<&missionc_grammar::ast::Ident> = match &item.node {
            Item::Label { name, .. } => vec![name],
            Item::Region(r) => r.labels.iter().collect(),
            Item::Grid(g) => g.labels.iter().collect(),
            _ => vec![],
        };
        for n in names {
            if !regions.contains_key(&n.node) {
                labels.entry(n.node.clone()).or_default().push(n.span);
            }
        }
    }
    for v in labels.values_mut() {
        v.sort_by_key(|s| s.start);
    }
    regions.extend(labels);
    regions
}

/// The propositions of every agent's formulas: (name, span).
fn props(m: &missionc_grammar::ast::Mission) -> Vec<(String, Span)> {
    fn walk(f: &missionc_grammar::ast::Formula, out: &mut Vec<(String, Span)>) {
        match &f.kind {
            FormulaKind::Prop { name } => out.push((name.clone(), f.span)),
            FormulaKind::Not { f }
            | FormulaKind::Eventually { f, .. }
            | FormulaKind::Always { f, .. } => walk(f, out),
            FormulaKind::And { fs } | FormulaKind::Or { fs } => {
                fs.iter().for_each(|g| walk(g, out))
            }
            FormulaKind::Implies { lhs, rhs } | FormulaKind::Until { lhs, rhs, .. } => {
                walk(lhs, out);
                walk(rhs, out);
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    for item in &m.items {
        if let Item::Agent(b) = &item.node {
            for f in &b.fields {
                match &f.node.value {
                    FieldValue::Formula(formula) => walk(formula, &mut out),
                    FieldValue::Bare(v) | FieldValue::Assign(v) if f.node.name.node == "start" => {
                        if let Value::Name(n) = &v.node {
                            out.push((n.clone(), v.span));
                        }
                    }
                    _ => {}
                }
            }
        }
    }
    out
}

/// Every proposition of `text`: the editor's symbol at it declares where
/// the brute force says; a name the brute force does not know has none.
/// Returns how many were compared.
fn agree(text: &str) -> usize {
    let (a, _) = analysis::language(text, 1);
    let parsed = missionc_grammar::parse(text);
    let Some(m) = parsed.mission.as_ref() else {
        return 0;
    };
    let truth = brute_force(m);
    let mut compared = 0;
    for (name, span) in props(m) {
        let found = a.index.at(span.start).filter(|o| o.span == span);
        match (truth.get(&name), found) {
            (Some(decls), Some(o)) => {
                let mut got = a.index.declarations(o.symbol);
                got.sort_by_key(|s| s.start);
                // A start region names a region; a label there is refused.
                assert_eq!(&got, decls, "`{name}` at {span:?}");
                compared += 1;
            }
            (None, Some(o)) => panic!("`{name}` is not declared, yet resolves to {:?}", o.symbol),
            (Some(_), None) => {
                // Only a label in a region's place may go unresolved.
                assert!(
                    matches!(a.index.lookup(&name), Some(Symbol::Label(_))),
                    "`{name}` at {span:?} is declared but not resolved"
                );
            }
            (None, None) => {}
        }
    }
    compared
}

#[test]
fn every_example_resolves_as_the_brute_force_says() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut total = 0;
    for dir in ["examples", "examples/errors", "tests/fixtures"] {
        let Ok(entries) = std::fs::read_dir(root.join(dir)) else {
            continue;
        };
        for e in entries {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "mission") {
                let text = std::fs::read_to_string(&p).unwrap_or_default();
                total += agree(&text);
            }
        }
    }
    assert!(total > 100, "{total} propositions compared");
}

#[test]
fn names_resolve_while_the_file_has_a_syntax_error() {
    let text = "region a = box [0, 0] .. [1, 1] label wet;\n\
                grid g = box [1, 0] .. [3, 1] divide [2, 1];\n\
                region broken = box [0, 0] .. ;\n\
                label goal = g_2_1;\n\
                dynamics d { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 1; }\n\
                agent x { dynamics d; start a; hard: G !wet; soft: F[0, 5] goal && F g_1_1; }\n";
    let parsed = missionc_grammar::parse(text);
    assert!(parsed.has_errors(), "the test needs a syntax error");
    let (a, _) = analysis::language(text, 1);
    // Only the syntax error is reported.
    assert!(
        a.diagnostics.iter().all(|d| d.code.as_str() < "M0200"),
        "{:?}",
        a.diagnostics
    );
    let at = |needle: &str, nth: usize| {
        let start = text.match_indices(needle).nth(nth).unwrap().0;
        a.index.at(start).map(|o| o.symbol)
    };
    assert_eq!(at("wet", 1), Some(Symbol::Label(0)));
    assert_eq!(at("goal", 1), at("goal", 0));
    assert_eq!(at("g_1_1", 0), Some(Symbol::Cell { grid: 0, index: 0 }));
    assert_eq!(at("g_2_1", 0), Some(Symbol::Cell { grid: 0, index: 1 }));
    assert!(matches!(at("d;", 0), Some(Symbol::Dynamics(0))));
    assert_eq!(
        a.index.labels_of(Symbol::Cell { grid: 0, index: 1 }),
        vec![1]
    );
    assert!(agree(text) >= 4);
    // The namespaces are the checker's: `g_1_1` is taken, `g_3_1` is not.
    assert!(a.index.taken(Symbol::Region(0), "g_1_1"));
    assert!(!a.index.taken(Symbol::Region(0), "g_3_1"));
    assert!(a.index.taken(Symbol::Region(0), "goal"));
}
