//! The symbol index of one document: every declaration and every use of a
//! region, grid cell, label, dynamics and agent, resolved by the language's
//! rules (LANGUAGE.md "Items"), from the AST alone.
//!
//! The index is built from whatever the parser recovered, so navigation keeps
//! working while the file has errors. It never expands grids: a cell name
//! (`cell_2_4`) is resolved arithmetically against its grid, so a 250 × 250
//! grid costs one entry, not 62,500.

use missionc_diagnostics::limits::MAX_DIMENSION;
use missionc_diagnostics::Span;
use missionc_grammar::ast::{
    self, Block, FieldValue, Formula, FormulaKind, Ident, Item, Node, Num,
};
use std::collections::HashMap;

/// What a name denotes. Ids index the [`Index`]'s tables.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Symbol {
    /// An explicit `region`.
    Region(u32),
    /// A `grid` item (its name is not a proposition; its cells are).
    Grid(u32),
    /// Cell `index` (row-major, last axis fastest, as the checker numbers
    /// them) of a grid.
    Cell {
        /// The grid.
        grid: u32,
        /// Linear cell index.
        index: u32,
    },
    /// A label (all its declarations are one symbol).
    Label(u32),
    /// A `dynamics` item.
    Dynamics(u32),
    /// An `agent` item.
    Agent(u32),
}

/// The context of a declaration (only uses are described).
pub const NO_CONTEXT: u32 = u32::MAX;

/// One written occurrence of a name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Occurrence {
    /// The name's span.
    pub span: Span,
    /// What it resolves to.
    pub symbol: Symbol,
    /// Whether it declares the symbol (a label may be declared many times).
    pub declaration: bool,
    /// Where it is written, an index into [`Index::contexts`]
    /// ([`NO_CONTEXT`] for declarations).
    pub context: u32,
}

/// A box region as written.
#[derive(Clone, Debug, PartialEq)]
pub struct RegionDef {
    /// Its name.
    pub name: String,
    /// The name's span.
    pub name_span: Span,
    /// The whole item.
    pub item: Span,
    /// Minimum corner (non-finite or missing coordinates stay as parsed).
    pub min: Vec<f64>,
    /// Maximum corner.
    pub max: Vec<f64>,
    /// `box [..] .. [..]` as written.
    pub corners: Span,
    /// Inline labels (label ids).
    pub labels: Vec<u32>,
}

/// A grid item as written.
#[derive(Clone, Debug, PartialEq)]
pub struct GridDef {
    /// The cells' name prefix.
    pub region: RegionDef,
    /// Cells per axis, when every count is a positive whole number that fits.
    pub counts: Option<Vec<usize>>,
    /// A `map` item's cut points per axis, as the checker read them from
    /// its files (its cells are clipped at the image's edges, so they are
    /// not found by dividing the box); `None` for a `grid`.
    pub edges: Option<Vec<Vec<f64>>>,
}

impl GridDef {
    /// `"map"` for a `map` item's cells, `"grid"` for a `grid`'s.
    pub fn kind(&self) -> &'static str {
        if self.edges.is_some() {
            "map"
        } else {
            "grid"
        }
    }
}

/// A label and where it is declared.
#[derive(Clone, Debug, PartialEq)]
pub struct LabelDef {
    /// Its name.
    pub name: String,
    /// Every declaration (`label NAME = …` items and inline `label NAME`).
    pub declarations: Vec<Span>,
    /// The regions, cells and grids it holds in, in order of declaration.
    pub holds_in: Vec<Symbol>,
}

/// A named block item (`dynamics`, `agent`).
#[derive(Clone, Debug, PartialEq)]
pub struct BlockDef {
    /// Its name.
    pub name: String,
    /// The name's span.
    pub name_span: Span,
    /// The whole item.
    pub item: Span,
}

/// Every declaration and use of a document.
#[derive(Clone, Debug, Default)]
pub struct Index {
    /// Explicit regions, first declaration of each name.
    pub regions: Vec<RegionDef>,
    /// Grids, first declaration of each name.
    pub grids: Vec<GridDef>,
    /// Labels.
    pub labels: Vec<LabelDef>,
    /// Dynamics items.
    pub dynamics: Vec<BlockDef>,
    /// Agents.
    pub agents: Vec<BlockDef>,
    /// Every resolved occurrence, sorted by position.
    pub occurrences: Vec<Occurrence>,
    /// Descriptions of where occurrences are written ("agent `ag1`, hard").
    pub contexts: Vec<String>,
    /// The span of every `hard:`/`soft:` formula.
    pub formulas: Vec<Span>,
    props: HashMap<String, Symbol>,
    grid_names: HashMap<String, u32>,
    dynamics_names: HashMap<String, u32>,
    agent_names: HashMap<String, u32>,
}

/// What a reference may name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Expect {
    /// A region, cell or label (formulas).
    Prop,
    /// A region or cell (start, transitions, label lists).
    Region,
    Dynamics,
    Agent,
}

impl Index {
    /// Indexes a (possibly recovered) AST.
    pub fn build(mission: Option<&ast::Mission>) -> Index {
        Index::build_with(mission, None)
    }

    /// [`Index::build`], with the regions of the checked mission when there
    /// is one: a `map` item's cells are known only once its files were read
    /// (the checker's reading, not a second one).
    pub fn build_with(
        mission: Option<&ast::Mission>,
        checked: Option<&missionc_compiler::regions::Regions>,
    ) -> Index {
        let mut ix = Index::default();
        let Some(m) = mission else {
            return ix;
        };
        ix.declare(m, checked);
        ix.resolve(m);
        ix.occurrences.sort_by_key(|o| (o.span.start, o.span.end));
        ix.formulas.sort_by_key(|s| (s.start, s.end));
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

    fn label_id(&mut self, name: &str) -> u32 {
        if let Some(&Symbol::Label(id)) = self.props.get(name) {
            return id;
        }
        let id = self.labels.len() as u32;
        self.labels.push(LabelDef {
            name: name.to_string(),
            declarations: Vec::new(),
            holds_in: Vec::new(),
        });
        self.props
            .entry(name.to_string())
            .or_insert(Symbol::Label(id));
        id
    }

    /// Declares a label occurrence (item name or inline use).
    fn declare_label(&mut self, name: &Ident) -> Option<u32> {
        match self.props.get(&name.node) {
            Some(Symbol::Region(_) | Symbol::Cell { .. } | Symbol::Grid(_)) => None,
            _ => {
                let id = self.label_id(&name.node);
                self.labels[id as usize].declarations.push(name.span);
                self.occur(name.span, Symbol::Label(id), true, NO_CONTEXT);
                Some(id)
            }
        }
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

    /// First pass: every declared name, so references may come first.
    fn declare(&mut self, m: &ast::Mission, checked: Option<&missionc_compiler::regions::Regions>) {
        // Regions and grids before labels: a name declared both ways is a
        // region here (the checker reports the clash).
        for item in &m.items {
            match &item.node {
                Item::Region(r) => {
                    if self.props.contains_key(&r.name.node) {
                        continue;
                    }
                    let id = self.regions.len() as u32;
                    self.regions
                        .push(Index::region_def(&r.name, &r.min, &r.max, item.span));
                    self.props.insert(r.name.node.clone(), Symbol::Region(id));
                    self.occur(r.name.span, Symbol::Region(id), true, NO_CONTEXT);
                }
                Item::Grid(g) => {
                    if self.grid_names.contains_key(&g.name.node) {
                        continue;
                    }
                    let id = self.grids.len() as u32;
                    let counts: Option<Vec<usize>> = g
                        .divide
                        .node
                        .iter()
                        .map(|c| missionc_compiler::model::cell_count(c.node))
                        .collect();
                    // The checker's rules (one implementation): counts of
                    // 1 to MAX_REGIONS, one per axis, at most MAX_REGIONS cells.
                    let counts = counts.filter(|c| {
                        c.len() == g.min.node.len()
                            && c.len() <= MAX_DIMENSION
                            && missionc_compiler::model::cell_total(c).is_some()
                    });
                    self.grids.push(GridDef {
                        region: Index::region_def(&g.name, &g.min, &g.max, item.span),
                        counts,
                        edges: None,
                    });
                    self.grid_names.insert(g.name.node.clone(), id);
                    self.occur(g.name.span, Symbol::Grid(id), true, NO_CONTEXT);
                }
                Item::Map(b) => {
                    let (Some(name), Some(regions)) = (&b.name, checked) else {
                        continue;
                    };
                    if self.grid_names.contains_key(&name.node) {
                        continue;
                    }
                    let Some((_, block)) = regions.blocks().find(|(_, c)| c.prefix == name.node)
                    else {
                        continue;
                    };
                    let edges = block.edges().to_vec();
                    let id = self.grids.len() as u32;
                    self.grids.push(GridDef {
                        region: RegionDef {
                            name: name.node.clone(),
                            name_span: name.span,
                            item: item.span,
                            min: edges
                                .iter()
                                .map(|e| e.first().copied().unwrap_or(0.0))
                                .collect(),
                            max: edges
                                .iter()
                                .map(|e| e.last().copied().unwrap_or(0.0))
                                .collect(),
                            corners: item.span,
                            labels: Vec::new(),
                        },
                        counts: Some(block.counts().collect()),
                        edges: Some(edges),
                    });
                    self.grid_names.insert(name.node.clone(), id);
                    self.occur(name.span, Symbol::Grid(id), true, NO_CONTEXT);
                }
                Item::Dynamics(b) | Item::Agent(b) => {
                    let Some(name) = &b.name else { continue };
                    let dynamics = matches!(item.node, Item::Dynamics(_));
                    let (table, names) = if dynamics {
                        (&mut self.dynamics, &mut self.dynamics_names)
                    } else {
                        (&mut self.agents, &mut self.agent_names)
                    };
                    if names.contains_key(&name.node) {
                        continue;
                    }
                    let id = table.len() as u32;
                    table.push(BlockDef {
                        name: name.node.clone(),
                        name_span: name.span,
                        item: item.span,
                    });
                    names.insert(name.node.clone(), id);
                    let symbol = if dynamics {
                        Symbol::Dynamics(id)
                    } else {
                        Symbol::Agent(id)
                    };
                    self.occur(name.span, symbol, true, NO_CONTEXT);
                }
                _ => {}
            }
        }
        // Labels: item names and inline uses, in order of appearance.
        for item in &m.items {
            match &item.node {
                Item::Label { name, .. } => {
                    self.declare_label(name);
                }
                Item::Region(r) if !r.labels.is_empty() => {
                    let own = match self.props.get(&r.name.node) {
                        Some(&Symbol::Region(id))
                            if self.regions[id as usize].name_span == r.name.span =>
                        {
                            Some(Symbol::Region(id))
                        }
                        _ => None,
                    };
                    for l in &r.labels {
                        if let Some(id) = self.declare_label(l) {
                            if let Some(s) = own {
                                self.labels[id as usize].holds_in.push(s);
                                if let Symbol::Region(rid) = s {
                                    self.regions[rid as usize].labels.push(id);
                                }
                            }
                        }
                    }
                }
                Item::Grid(g) if !g.labels.is_empty() => {
                    let own = self
                        .grid_names
                        .get(&g.name.node)
                        .copied()
                        .filter(|&id| self.grids[id as usize].region.name_span == g.name.span);
                    for l in &g.labels {
                        if let Some(id) = self.declare_label(l) {
                            if let Some(gid) = own {
                                self.labels[id as usize].holds_in.push(Symbol::Grid(gid));
                                self.grids[gid as usize].region.labels.push(id);
                            }
                        }
                    }
                }
                _ => {}
            }
        }
    }

    /// Second pass: every reference.
    fn resolve(&mut self, m: &ast::Mission) {
        for item in &m.items {
            match &item.node {
                Item::Label { name, regions } => {
                    let cx = self.context(format!("label `{}`", name.node));
                    let label = match self.props.get(&name.node) {
                        Some(&Symbol::Label(id)) => Some(id),
                        _ => None,
                    };
                    for r in regions {
                        if let Some(s) = self.reference(r, Expect::Region, cx) {
                            if let Some(id) = label {
                                self.labels[id as usize].holds_in.push(s);
                            }
                        }
                    }
                }
                Item::Transition { from, to, .. } => {
                    let cx = self.context(format!("transition `{}` to `{}`", from.node, to.node));
                    self.reference(from, Expect::Region, cx);
                    self.reference(to, Expect::Region, cx);
                }
                Item::Agent(b) => self.agent(b),
                Item::Operator(b) => {
                    if let Some(name) = &b.name {
                        let cx = self.context(format!("operator `{}`", name.node));
                        self.reference(name, Expect::Agent, cx);
                    }
                }
                _ => {}
            }
        }
    }

    fn agent(&mut self, b: &Block) {
        let agent = b.name.as_ref().map_or("?", |n| n.node.as_str()).to_string();
        for f in &b.fields {
            let field = f.node.name.node.as_str();
            let cx = self.context(format!("agent `{agent}`, {field}"));
            match (&f.node.value, field) {
                (FieldValue::Formula(formula), _) => {
                    self.formulas.push(formula.span);
                    self.formula(formula, cx);
                }
                (FieldValue::Bare(v) | FieldValue::Assign(v), "dynamics" | "start") => {
                    if let ast::Value::Name(n) = &v.node {
                        let id = Node {
                            node: n.clone(),
                            span: v.span,
                        };
                        let expect = if field == "start" {
                            Expect::Region
                        } else {
                            Expect::Dynamics
                        };
                        self.reference(&id, expect, cx);
                    }
                }
                _ => {}
            }
        }
    }

    fn formula(&mut self, f: &Formula, cx: u32) {
        match &f.kind {
            FormulaKind::Prop { name } => {
                let id = Node {
                    node: name.clone(),
                    span: f.span,
                };
                self.reference(&id, Expect::Prop, cx);
            }
            FormulaKind::Not { f } => self.formula(f, cx),
            FormulaKind::And { fs } | FormulaKind::Or { fs } => {
                for g in fs {
                    self.formula(g, cx);
                }
            }
            FormulaKind::Implies { lhs, rhs } | FormulaKind::Until { lhs, rhs, .. } => {
                self.formula(lhs, cx);
                self.formula(rhs, cx);
            }
            FormulaKind::Eventually { f, .. } | FormulaKind::Always { f, .. } => {
                self.formula(f, cx);
            }
            FormulaKind::True | FormulaKind::False | FormulaKind::Error => {}
        }
    }

    fn reference(&mut self, name: &Ident, expect: Expect, cx: u32) -> Option<Symbol> {
        let symbol = self.lookup(&name.node, expect)?;
        self.occur(name.span, symbol, false, cx);
        Some(symbol)
    }

    fn lookup(&self, name: &str, expect: Expect) -> Option<Symbol> {
        match expect {
            Expect::Dynamics => self.dynamics_names.get(name).map(|&i| Symbol::Dynamics(i)),
            Expect::Agent => self.agent_names.get(name).map(|&i| Symbol::Agent(i)),
            Expect::Prop | Expect::Region => {
                let s = self.props.get(name).copied().or_else(|| self.cell(name))?;
                (expect == Expect::Prop || !matches!(s, Symbol::Label(_))).then_some(s)
            }
        }
    }

    /// Resolves `prefix_i_j…` against the grids (1-based indices written
    /// without leading zeros, as the checker names cells).
    pub fn cell(&self, name: &str) -> Option<Symbol> {
        use missionc_compiler::model::{cell_index, cell_splits};
        cell_splits(name, MAX_DIMENSION).find_map(|(prefix, indices)| {
            let g = *self.grid_names.get(prefix)?;
            let counts = self.grids[g as usize].counts.as_ref()?;
            let index = cell_index(counts, &indices)?;
            Some(Symbol::Cell {
                grid: g,
                index: index as u32,
            })
        })
    }

    /// Whether `name` is taken in the namespace of `s`'s kind: regions,
    /// cells and labels share one (LANGUAGE.md "Items"); a grid's new name
    /// must not make any of its cells' names taken.
    pub fn taken(&self, s: Symbol, name: &str) -> bool {
        match s {
            Symbol::Dynamics(_) => self.dynamics_names.contains_key(name),
            Symbol::Agent(_) => self.agent_names.contains_key(name),
            Symbol::Grid(_) => {
                let prefix = format!("{name}_");
                self.grid_names.contains_key(name)
                    || self.props.keys().any(|k| k.starts_with(&prefix))
            }
            _ => self.props.contains_key(name) || self.cell(name).is_some(),
        }
    }

    /// The 1-based indices of a grid cell.
    pub fn cell_indices(&self, grid: u32, index: u32) -> Vec<usize> {
        let counts = self.grids[grid as usize]
            .counts
            .as_deref()
            .unwrap_or_default();
        let mut rest = index as usize;
        let mut out = vec![0; counts.len()];
        for (k, &c) in counts.iter().enumerate().rev() {
            out[k] = rest % c.max(1) + 1;
            rest /= c.max(1);
        }
        out
    }

    /// The name a symbol is written with.
    pub fn name(&self, s: Symbol) -> String {
        match s {
            Symbol::Region(i) => self.regions[i as usize].name.clone(),
            Symbol::Grid(i) => self.grids[i as usize].region.name.clone(),
            Symbol::Cell { grid, index } => missionc_compiler::model::cell_name(
                &self.grids[grid as usize].region.name,
                self.cell_indices(grid, index),
            )
            .into(),
            Symbol::Label(i) => self.labels[i as usize].name.clone(),
            Symbol::Dynamics(i) => self.dynamics[i as usize].name.clone(),
            Symbol::Agent(i) => self.agents[i as usize].name.clone(),
        }
    }

    /// The box of a region or cell: (min, max).
    pub fn bounds(&self, s: Symbol) -> Option<(Vec<f64>, Vec<f64>)> {
        match s {
            Symbol::Region(i) => {
                let r = &self.regions[i as usize];
                Some((r.min.clone(), r.max.clone()))
            }
            Symbol::Grid(i) => {
                let r = &self.grids[i as usize].region;
                Some((r.min.clone(), r.max.clone()))
            }
            Symbol::Cell { grid, index } => {
                let g = &self.grids[grid as usize];
                let counts = g.counts.as_ref()?;
                if let Some(edges) = &g.edges {
                    // A map's cell: between its cut points.
                    let idx = self.cell_indices(grid, index);
                    let lo = idx.iter().zip(edges).map(|(&i, e)| e.get(i - 1).copied());
                    let hi = idx.iter().zip(edges).map(|(&i, e)| e.get(i).copied());
                    return Some((lo.collect::<Option<_>>()?, hi.collect::<Option<_>>()?));
                }
                let (lo, hi) = (&g.region.min, &g.region.max);
                if lo.len() != counts.len() || hi.len() != counts.len() {
                    return None;
                }
                let idx: Vec<usize> = self
                    .cell_indices(grid, index)
                    .iter()
                    .map(|i| i - 1)
                    .collect();
                let (lo, hi) = missionc_compiler::model::cell_box(lo, hi, counts, &idx);
                Some((lo.to_vec(), hi.to_vec()))
            }
            _ => None,
        }
    }

    /// The labels that hold in a region or cell (inline, from its grid, and
    /// from label lists), without duplicates, in declaration order.
    pub fn labels_of(&self, s: Symbol) -> Vec<u32> {
        let in_grid =
            |h: Symbol| matches!((s, h), (Symbol::Cell { grid, .. }, Symbol::Grid(g)) if g == grid);
        (0..self.labels.len() as u32)
            .filter(|&id| {
                self.labels[id as usize]
                    .holds_in
                    .iter()
                    .any(|&h| h == s || in_grid(h))
            })
            .collect()
    }

    /// The occurrence at a byte offset (a name's end counts, so a cursor
    /// just after a name finds it).
    pub fn at(&self, offset: usize) -> Option<&Occurrence> {
        let i = self.occurrences.partition_point(|o| o.span.end < offset);
        self.occurrences[i..]
            .iter()
            .take_while(|o| o.span.start <= offset)
            .find(|o| o.span.start <= offset && offset <= o.span.end)
    }

    /// Whether an occurrence of `found` counts as one of `wanted`: a grid
    /// stands for all its cells.
    pub fn matches(wanted: Symbol, found: Symbol) -> bool {
        wanted == found
            || matches!((wanted, found), (Symbol::Grid(g), Symbol::Cell { grid, .. }) if g == grid)
    }

    /// Every occurrence of a symbol, in order (declarations included when
    /// asked). A cell's declaration is its grid's name.
    pub fn occurrences_of(&self, s: Symbol, declarations: bool) -> Vec<&Occurrence> {
        let grid_decl = match s {
            Symbol::Cell { grid, .. } => Some(Symbol::Grid(grid)),
            _ => None,
        };
        self.occurrences
            .iter()
            .filter(|o| {
                if o.declaration {
                    declarations && (o.symbol == s || Some(o.symbol) == grid_decl)
                } else {
                    Index::matches(s, o.symbol)
                }
            })
            .collect()
    }

    /// The declarations of a symbol (a cell's is its grid's name).
    pub fn declarations(&self, s: Symbol) -> Vec<Span> {
        match s {
            Symbol::Region(i) => vec![self.regions[i as usize].name_span],
            Symbol::Grid(i) | Symbol::Cell { grid: i, .. } => {
                vec![self.grids[i as usize].region.name_span]
            }
            Symbol::Label(i) => self.labels[i as usize].declarations.clone(),
            Symbol::Dynamics(i) => vec![self.dynamics[i as usize].name_span],
            Symbol::Agent(i) => vec![self.agents[i as usize].name_span],
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
    use super::*;

    fn index(text: &str) -> Index {
        let parsed = missionc_grammar::parse(text);
        Index::build(parsed.mission.as_ref())
    }

    #[test]
    fn cells_resolve_arithmetically() {
        let ix = index(
            "grid cell = box [0, 0] .. [1, 2] divide [4, 2];\n\
             grid my_cell = box [1, 0] .. [2, 1] divide [3, 1];\n\
             label g = cell_4_2, cell_1_1;",
        );
        assert_eq!(
            ix.cell("cell_4_2"),
            Some(Symbol::Cell { grid: 0, index: 7 })
        );
        assert_eq!(
            ix.cell("cell_1_1"),
            Some(Symbol::Cell { grid: 0, index: 0 })
        );
        assert_eq!(ix.cell("cell_5_1"), None);
        assert_eq!(ix.cell("cell_01_1"), None);
        assert_eq!(ix.cell("cell_1"), None);
        assert_eq!(ix.name(Symbol::Cell { grid: 0, index: 7 }), "cell_4_2");
        let (lo, hi) = ix.bounds(Symbol::Cell { grid: 0, index: 7 }).unwrap();
        assert_eq!((lo, hi), (vec![0.75, 1.0], vec![1.0, 2.0]));
        // a grid name with an underscore
        assert_eq!(
            ix.cell("my_cell_3_1"),
            Some(Symbol::Cell { grid: 1, index: 2 })
        );
        assert_eq!(ix.labels_of(Symbol::Cell { grid: 0, index: 7 }), vec![0]);
        assert!(ix.labels_of(Symbol::Cell { grid: 0, index: 6 }).is_empty());
    }

    #[test]
    fn labels_declared_many_times_are_one_symbol() {
        let ix = index(
            "region r1 = box [0] .. [1] label red;\nregion r2 = box [1] .. [2];\n\
             label red = r2;\nagent a { start r1; hard: G !red; }",
        );
        let red = Symbol::Label(0);
        assert_eq!(ix.declarations(red).len(), 2);
        assert_eq!(
            ix.labels[0].holds_in,
            vec![Symbol::Region(0), Symbol::Region(1)]
        );
        let uses = ix.occurrences_of(red, false);
        assert_eq!(uses.len(), 1);
        assert_eq!(ix.contexts[uses[0].context as usize], "agent `a`, hard");
    }
}
