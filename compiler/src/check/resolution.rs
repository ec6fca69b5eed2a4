//! The names of a mission as the checker resolved them: every declaration
//! and every reference it met, with what each stands for, and the
//! namespaces it resolved them in. One table, one set of rules (LANGUAGE.md
//! "Items"): the checker's diagnostics come from resolving, and the
//! language server's navigation, hover, rename and completion read what it
//! resolved ([`crate::Checked::resolution`]) instead of resolving again.

use super::names::Names;
use crate::model::{LabelId, Prop, RegionId};
use missionc_diagnostics::Span;
use std::collections::HashMap;

/// What a name stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Target {
    /// A region: an explicit one or a cell of a `grid` or `map` item
    /// ([`Resolution::owner`] says which item declared it).
    Region(RegionId),
    /// A label.
    Label(LabelId),
    /// A `dynamics` item, by its index among the mission's dynamics.
    Dynamics(u32),
    /// An `agent` item, by its index among the mission's agents.
    Agent(u32),
}

/// One written name the checker resolved.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Occurrence {
    /// The name's span.
    pub span: Span,
    /// What it stands for.
    pub target: Target,
    /// Whether it declares the target (a label may be declared many times;
    /// a `grid` or `map` item's name declares its cells, [`Resolution::runs`]).
    pub declaration: bool,
}

/// Consecutive regions one item declared: an explicit region (one), or
/// cells of a `grid` or `map` item from cell `cell` on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Run {
    /// The first region.
    pub first: RegionId,
    /// How many.
    pub len: u32,
    /// The declaring item's name.
    pub item: Span,
    /// The first region's cell index in its item (row-major, last axis
    /// fastest); 0 for an explicit region.
    pub cell: u32,
}

/// Every name of a mission the checker resolved.
#[derive(Clone, Debug, Default)]
pub struct Resolution {
    /// Declarations and references, in the order the checker met them.
    pub occurrences: Vec<Occurrence>,
    /// Which item declared each region, by increasing first region.
    pub runs: Vec<Run>,
    /// The regions of each label, sorted, by label id.
    pub label_regions: Vec<Vec<RegionId>>,
    names: Names,
    dynamics: HashMap<String, u32>,
    agents: HashMap<String, u32>,
}

impl Resolution {
    pub(super) fn declare(&mut self, span: Span, target: Target) {
        self.occurrences.push(Occurrence {
            span,
            target,
            declaration: true,
        });
    }

    pub(super) fn refer(&mut self, span: Span, target: Target) {
        self.occurrences.push(Occurrence {
            span,
            target,
            declaration: false,
        });
    }

    /// Records that the item named at `item` declared `len` regions from
    /// `first` on, its cells from `cell` on.
    pub(super) fn run(&mut self, first: RegionId, len: u32, item: Span, cell: u32) {
        match self.runs.last_mut() {
            // A grid declared cell by cell extends its run.
            Some(r) if r.item == item && r.first.0 + r.len == first.0 && r.cell + r.len == cell => {
                r.len += len;
            }
            _ => self.runs.push(Run {
                first,
                len,
                item,
                cell,
            }),
        }
    }

    /// Keeps the namespaces of dynamics and agents, once declared.
    pub(super) fn blocks(
        &mut self,
        dynamics: &HashMap<String, (usize, Span)>,
        agents: &HashMap<String, (usize, Span)>,
    ) {
        let ids = |m: &HashMap<String, (usize, Span)>| {
            m.iter().map(|(k, v)| (k.clone(), v.0 as u32)).collect()
        };
        self.dynamics = ids(dynamics);
        self.agents = ids(agents);
    }

    /// Keeps the labels' regions, once known.
    pub(super) fn labels(&mut self, labels: &[crate::model::Label]) {
        self.label_regions = labels.iter().map(|l| l.regions.clone()).collect();
    }

    /// Hands over the namespace of regions, cells and labels, once the
    /// checker is done.
    pub(super) fn seal(&mut self, names: Names) {
        self.names = names;
    }

    /// The item that declared region `id` (its name's span) and the
    /// region's cell index in it.
    pub fn owner(&self, id: RegionId) -> Option<(Span, u32)> {
        let i = self.runs.partition_point(|r| r.first.0 <= id.0);
        let r = self.runs.get(i.checked_sub(1)?)?;
        (id.0 < r.first.0 + r.len).then(|| (r.item, r.cell + (id.0 - r.first.0)))
    }

    /// What `name` stands for in the namespace of regions, cells and labels.
    pub fn prop(&self, name: &str) -> Option<Target> {
        self.names.get(name).map(|(p, _)| match p {
            Prop::Region(r) => Target::Region(r),
            Prop::Label(l) => Target::Label(l),
        })
    }

    /// Whether `name` is taken in the namespace of `kind`: regions, cells
    /// and labels share one; dynamics and agents have their own.
    pub fn taken(&self, kind: Target, name: &str) -> bool {
        match kind {
            Target::Dynamics(_) => self.dynamics.contains_key(name),
            Target::Agent(_) => self.agents.contains_key(name),
            Target::Region(_) | Target::Label(_) => self.names.contains(name),
        }
    }

    /// Whether a `grid` or `map` item named `prefix` with `counts` cells
    /// per axis would have a cell name already taken (the checker's rule
    /// for a block; a rename of a grid asks it of the new name).
    pub fn cells_taken(&self, prefix: &str, counts: &[usize]) -> bool {
        self.names.any_cell_taken(prefix, counts)
            || self
                .names
                .contains(&crate::model::cell_name(prefix, counts.iter().map(|_| 1)))
    }

    /// The labels that hold in region `id`, by label id.
    pub fn labels_of(&self, id: RegionId) -> Vec<LabelId> {
        (0..self.label_regions.len())
            .filter(|&l| self.label_regions[l].binary_search(&id).is_ok())
            .map(|l| LabelId(l as u32))
            .collect()
    }
}
