//! Building the [`Index`] from the checker's resolution and the AST: the
//! declared items with what they say, the labels and where they hold, and
//! every use with where it is written.

use super::*;
use missionc_diagnostics::limits::MAX_DIMENSION;
use missionc_grammar::ast::{self, FieldValue, Ident, Item, Node, Num};
use std::collections::HashMap;

impl Index {
    /// Indexes a document: `text` and its (possibly recovered) AST, the
    /// checker's `resolution` of its names, and the regions of the checked
    /// mission when there is one (a `map` item's cells are known only once
    /// its files were read: the checker's reading, not a second one).
    pub fn build(
        text: &str,
        mission: Option<&ast::Mission>,
        resolution: Option<Resolution>,
        checked: Option<&missionc_compiler::regions::Regions>,
    ) -> Index {
        let mut ix = Index::default();
        let (Some(m), Some(res)) = (mission, resolution) else {
            return ix;
        };
        let res = std::sync::Arc::new(res);
        let mut by_span = Layout::default();
        ix.items(m, &res, checked, &mut by_span);
        ix.labels_from(text, &res, &by_span);
        ix.uses(m, &res, &by_span);
        ix.occurrences.sort_by_key(|o| (o.span.start, o.span.end));
        ix.formulas.sort_by_key(|s| (s.start, s.end));
        ix.resolution = Some(res);
        ix
    }

    fn context(&mut self, text: String) -> u32 {
        self.contexts.push(text);
        (self.contexts.len() - 1) as u32
    }

    fn occur(&mut self, span: Span, symbol: Symbol, declaration: bool, context: u32) {
        self.occurrences.push(Occurrence {
            span,
            symbol,
            declaration,
            context,
        });
    }

    /// A box item's definition (a region's, or a grid's whole box).
    fn region_def(
        name: &Ident,
        min: &Node<Vec<Num>>,
        max: &Node<Vec<Num>>,
        item: Span,
    ) -> RegionDef {
        RegionDef {
            name: name.node.clone(),
            name_span: name.span,
            item,
            min: min.node.iter().map(|c| c.node).collect(),
            max: max.node.iter().map(|c| c.node).collect(),
            corners: min.span.to(max.span),
            labels: Vec::new(),
        }
    }

    /// The regions, grids, dynamics and agents the checker declared, with
    /// what their items say.
    fn items(
        &mut self,
        m: &ast::Mission,
        res: &Resolution,
        checked: Option<&missionc_compiler::regions::Regions>,
        by_span: &mut Layout,
    ) {
        let declared: HashMap<Span, Target> = res
            .occurrences
            .iter()
            .filter(|o| o.declaration)
            .map(|o| (o.span, o.target))
            .collect();
        let cells_of: std::collections::HashSet<Span> = res.runs.iter().map(|r| r.item).collect();
        let mut grid_names: std::collections::HashSet<String> = std::collections::HashSet::new();
        for item in &m.items {
            match &item.node {
                Item::Region(r) => {
                    if let Some(Target::Region(_)) = declared.get(&r.name.span) {
                        let id = self.regions.len() as u32;
                        self.regions
                            .push(Index::region_def(&r.name, &r.min, &r.max, item.span));
                        by_span.items.insert(r.name.span, Symbol::Region(id));
                        self.occur(r.name.span, Symbol::Region(id), true, NO_CONTEXT);
                    }
                }
                Item::Grid(g) => {
                    // A grid's cells are the checker's; a grid whose counts
                    // it refused is still shown, without cells.
                    let first = grid_names.insert(g.name.node.clone());
                    if !first && !cells_of.contains(&g.name.span) {
                        continue;
                    }
                    let counts: Option<Vec<usize>> = g
                        .divide
                        .node
                        .iter()
                        .map(|c| missionc_compiler::model::cell_count(c.node))
                        .collect();
                    let counts = counts.filter(|c| {
                        c.len() == g.min.node.len()
                            && c.len() <= MAX_DIMENSION
                            && missionc_compiler::model::cell_total(c).is_some()
                    });
                    let id = self.grids.len() as u32;
                    self.grids.push(GridDef {
                        region: Index::region_def(&g.name, &g.min, &g.max, item.span),
                        counts,
                        edges: None,
                    });
                    by_span.items.insert(g.name.span, Symbol::Grid(id));
                    self.occur(g.name.span, Symbol::Grid(id), true, NO_CONTEXT);
                }
                Item::Map(b) => {
                    let (Some(name), Some(regions)) = (&b.name, checked) else {
                        continue;
                    };
                    let Some((_, block)) = regions.blocks().find(|(_, c)| c.span == name.span)
                    else {
                        continue;
                    };
                    let edges = block.edges().to_vec();
                    let id = self.grids.len() as u32;
                    let end = |e: &Vec<f64>, last: bool| {
                        let x = if last { e.last() } else { e.first() };
                        x.copied().unwrap_or(0.0)
                    };
                    self.grids.push(GridDef {
                        region: RegionDef {
                            name: name.node.clone(),
                            name_span: name.span,
                            item: item.span,
                            min: edges.iter().map(|e| end(e, false)).collect(),
                            max: edges.iter().map(|e| end(e, true)).collect(),
                            corners: item.span,
                            labels: Vec::new(),
                        },
                        counts: Some(block.counts().collect()),
                        edges: Some(edges),
                    });
                    by_span.items.insert(name.span, Symbol::Grid(id));
                    self.occur(name.span, Symbol::Grid(id), true, NO_CONTEXT);
                }
                Item::Dynamics(b) | Item::Agent(b) => {
                    let Some(name) = &b.name else { continue };
                    let def = BlockDef {
                        name: name.node.clone(),
                        name_span: name.span,
                        item: item.span,
                    };
                    let symbol = match declared.get(&name.span) {
                        Some(&Target::Dynamics(i)) => {
                            put(&mut self.dynamics, i, def);
                            Symbol::Dynamics(i)
                        }
                        Some(&Target::Agent(i)) => {
                            put(&mut self.agents, i, def);
                            Symbol::Agent(i)
                        }
                        _ => continue,
                    };
                    self.occur(name.span, symbol, true, NO_CONTEXT);
                }
                _ => {}
            }
        }
    }

    /// The labels the checker declared: each name, its declarations, and
    /// the regions, cells and grids it holds in.
    fn labels_from(&mut self, text: &str, res: &Resolution, by_span: &Layout) {
        for o in res.occurrences.iter().filter(|o| o.declaration) {
            let Target::Label(l) = o.target else { continue };
            let name = text.get(o.span.start..o.span.end).unwrap_or_default();
            let def = put(
                &mut self.labels,
                l.0,
                LabelDef {
                    name: name.to_string(),
                    declarations: Vec::new(),
                    holds_in: Vec::new(),
                },
            );
            def.declarations.push(o.span);
            self.occur(o.span, Symbol::Label(l.0), true, NO_CONTEXT);
        }
        // Where each label holds: whole grids as the grid, the rest region
        // by region, in the order of the regions.
        for (l, regions) in res.label_regions.iter().enumerate() {
            if l >= self.labels.len() {
                continue;
            }
            let mut held: Vec<Symbol> = Vec::new();
            let mut per_grid: HashMap<u32, usize> = HashMap::new();
            let symbols: Vec<Symbol> = regions
                .iter()
                .filter_map(|&r| by_span.symbol(res, r))
                .collect();
            for s in &symbols {
                if let Symbol::Cell { grid, .. } = s {
                    *per_grid.entry(*grid).or_default() += 1;
                }
            }
            let whole = |g: u32| {
                let total = self.grids[g as usize]
                    .counts
                    .as_ref()
                    .map_or(0, |c| c.iter().product::<usize>());
                total > 0 && per_grid.get(&g) == Some(&total)
            };
            for s in symbols {
                match s {
                    Symbol::Cell { grid, .. } if whole(grid) => {
                        if !held.contains(&Symbol::Grid(grid)) {
                            held.push(Symbol::Grid(grid));
                        }
                    }
                    s => held.push(s),
                }
            }
            for &h in &held {
                match h {
                    Symbol::Region(r) => self.regions[r as usize].labels.push(l as u32),
                    Symbol::Grid(g) => self.grids[g as usize].region.labels.push(l as u32),
                    _ => {}
                }
            }
            self.labels[l].holds_in = held;
        }
    }

    /// Every reference the checker resolved, with where it is written.
    fn uses(&mut self, m: &ast::Mission, res: &Resolution, by_span: &Layout) {
        // Where each item's uses are written, by the item's span.
        let mut places: Vec<(Span, Place<'_>)> = Vec::new();
        for item in &m.items {
            let place = match &item.node {
                Item::Label { name, .. } => Place::Text(format!("label `{}`", name.node)),
                Item::Transition { from, to, .. } => {
                    Place::Text(format!("transition `{}` to `{}`", from.node, to.node))
                }
                Item::Operator(b) => match &b.name {
                    Some(n) => Place::Text(format!("operator `{}`", n.node)),
                    None => continue,
                },
                Item::Agent(b) => {
                    for f in &b.fields {
                        if let FieldValue::Formula(formula) = &f.node.value {
                            self.formulas.push(formula.span);
                        }
                    }
                    Place::Agent(b)
                }
                _ => continue,
            };
            places.push((item.span, place));
        }
        let mut contexts: HashMap<String, u32> = HashMap::new();
        for o in res.occurrences.iter().filter(|o| !o.declaration) {
            let symbol = match o.target {
                Target::Region(r) => by_span.symbol(res, r),
                Target::Label(l) => Some(Symbol::Label(l.0)),
                Target::Dynamics(i) => Some(Symbol::Dynamics(i)),
                Target::Agent(i) => Some(Symbol::Agent(i)),
            };
            let Some(symbol) = symbol else { continue };
            let i = places.partition_point(|(s, _)| s.end < o.span.start);
            let text = places
                .get(i)
                .filter(|(s, _)| s.start <= o.span.start && o.span.end <= s.end)
                .and_then(|(_, p)| p.describe(o.span));
            let cx = match text {
                Some(t) => match contexts.get(&t) {
                    Some(&c) => c,
                    None => {
                        let c = self.context(t.clone());
                        contexts.insert(t, c);
                        c
                    }
                },
                None => NO_CONTEXT,
            };
            self.occur(o.span, symbol, false, cx);
        }
    }
}

/// The index's symbols by the span of the name that declares them.
#[derive(Default)]
struct Layout {
    items: HashMap<Span, Symbol>,
}

impl Layout {
    /// The symbol of region `r`: an explicit region, or a cell of the grid
    /// or map whose name declared it.
    fn symbol(&self, res: &Resolution, r: RegionId) -> Option<Symbol> {
        let (span, cell) = res.owner(r)?;
        match *self.items.get(&span)? {
            Symbol::Grid(grid) => Some(Symbol::Cell { grid, index: cell }),
            s => Some(s),
        }
    }
}

/// Where the uses inside an item are written.
enum Place<'a> {
    /// The same for the whole item.
    Text(String),
    /// An agent: by the field the use is in.
    Agent(&'a ast::Block),
}

impl Place<'_> {
    fn describe(&self, at: Span) -> Option<String> {
        match self {
            Place::Text(t) => Some(t.clone()),
            Place::Agent(b) => {
                let agent = b.name.as_ref().map_or("?", |n| n.node.as_str());
                let f = b
                    .fields
                    .iter()
                    .find(|f| f.span.start <= at.start && at.end <= f.span.end)?;
                Some(format!("agent `{agent}`, {}", f.node.name.node))
            }
        }
    }
}

/// `table[i] = value` (the table grown with `value`s to reach `i`), and a
/// reference to it: the checker's ids index its tables.
fn put<T: Clone>(table: &mut Vec<T>, i: u32, value: T) -> &mut T {
    let i = i as usize;
    if table.len() <= i {
        table.resize(i + 1, value);
    }
    &mut table[i]
}
