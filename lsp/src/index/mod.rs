//! The symbol index of one document: every declaration and every use of a
//! region, grid cell, label, dynamics and agent, as the checker resolved
//! them ([`missionc_compiler::check::resolution`]: one resolver, the
//! checker's, for `missionc check` and the editor alike), laid out for the
//! editor's features with what the AST says of each item (its boxes, its
//! spans, where a use is written).
//!
//! The checker resolves the names of whatever the parser recovered, so
//! navigation keeps working while the file has errors. Grids are never
//! expanded: a cell is its grid and its index, so a 250 × 250 grid costs
//! one entry, not 62,500.

use missionc_compiler::check::resolution::{Resolution, Target};
use missionc_compiler::model::RegionId;
use missionc_diagnostics::Span;

mod build;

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
    /// The checker's resolution, for the namespaces ([`Index::taken`]).
    resolution: Option<std::sync::Arc<Resolution>>,
}

impl Index {
    /// Whether `name` is taken in the namespace of `s`'s kind (the
    /// checker's namespaces): regions, cells and labels share one
    /// (LANGUAGE.md "Items"); a grid's new name must not make any of its
    /// cells' names taken.
    pub fn taken(&self, s: Symbol, name: &str) -> bool {
        let Some(res) = &self.resolution else {
            return false;
        };
        match s {
            Symbol::Dynamics(i) => res.taken(Target::Dynamics(i), name),
            Symbol::Agent(i) => res.taken(Target::Agent(i), name),
            Symbol::Grid(g) => {
                let counts = self.grids[g as usize].counts.as_deref().unwrap_or(&[1]);
                res.cells_taken(name, counts)
            }
            _ => res.taken(Target::Region(RegionId(0)), name),
        }
    }

    /// What `name` stands for among regions, cells and labels, by the
    /// checker's namespace.
    pub fn lookup(&self, name: &str) -> Option<Symbol> {
        let res = self.resolution.as_ref()?;
        match res.prop(name)? {
            Target::Label(l) => Some(Symbol::Label(l.0)),
            Target::Region(r) => {
                let (span, cell) = res.owner(r)?;
                self.occurrences
                    .iter()
                    .find(|o| o.declaration && o.span == span)
                    .map(|o| match o.symbol {
                        Symbol::Grid(grid) => Symbol::Cell { grid, index: cell },
                        s => s,
                    })
            }
            _ => None,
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
        let checked =
            missionc_compiler::check_parsed_files(text, missionc_grammar::parse(text), None);
        Index::build(text, checked.ast.as_ref(), checked.resolution, None)
    }

    #[test]
    fn cells_resolve_arithmetically() {
        let ix = index(
            "grid cell = box [0, 0] .. [1, 2] divide [4, 2];\n\
             grid my_cell = box [1, 0] .. [2, 1] divide [3, 1];\n\
             label g = cell_4_2, cell_1_1;",
        );
        assert_eq!(
            ix.lookup("cell_4_2"),
            Some(Symbol::Cell { grid: 0, index: 7 })
        );
        assert_eq!(
            ix.lookup("cell_1_1"),
            Some(Symbol::Cell { grid: 0, index: 0 })
        );
        assert_eq!(ix.lookup("cell_5_1"), None);
        assert_eq!(ix.lookup("cell_01_1"), None);
        assert_eq!(ix.lookup("cell_1"), None);
        assert_eq!(ix.name(Symbol::Cell { grid: 0, index: 7 }), "cell_4_2");
        let (lo, hi) = ix.bounds(Symbol::Cell { grid: 0, index: 7 }).unwrap();
        assert_eq!((lo, hi), (vec![0.75, 1.0], vec![1.0, 2.0]));
        // a grid name with an underscore
        assert_eq!(
            ix.lookup("my_cell_3_1"),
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
