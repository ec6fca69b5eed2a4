//! The checked mission: what `check` guarantees, as data.
//!
//! Every name is resolved to an id, every number is finite where it must be,
//! boxes have the mission's dimension and positive extent and do not overlap,
//! and every formula is split into classified subformulas of the fragment
//! (SEMANTICS.md §2). Later stages take a [`CheckedMission`] and never re-check.

use crate::mitl::Spec;
use missionc_diagnostics::Span;
use nalgebra::DMatrix;

pub use crate::ids::{LabelId, Prop, RegionId};

/// The name of a grid cell: the grid's name and the cell's 1-based index
/// along each axis, joined by `_` (`cell_2_4`; LANGUAGE.md "Items").
pub fn cell_name(
    grid: &str,
    indices: impl IntoIterator<Item = usize>,
) -> compact_str::CompactString {
    // Written into a buffer on the stack and copied once (a map names
    // millions of cells); a long grid name goes through the heap.
    let mut buf = [0u8; 96];
    let mut len = 0;
    let put = |bytes: &[u8], buf: &mut [u8; 96], len: &mut usize| -> bool {
        let Some(dest) = buf.get_mut(*len..*len + bytes.len()) else {
            return false;
        };
        dest.copy_from_slice(bytes);
        *len += bytes.len();
        true
    };
    let mut fits = put(grid.as_bytes(), &mut buf, &mut len);
    let mut long = String::new();
    if !fits {
        long.push_str(grid);
    }
    for i in indices {
        let mut digits = [0u8; 21];
        let mut at = digits.len();
        let mut v = i;
        loop {
            at -= 1;
            digits[at] = b'0' + (v % 10) as u8;
            v /= 10;
            if v == 0 {
                break;
            }
        }
        at -= 1;
        digits[at] = b'_';
        if fits && !put(&digits[at..], &mut buf, &mut len) {
            fits = false;
            long.push_str(std::str::from_utf8(&buf[..len]).unwrap_or_default());
        }
        if !fits {
            long.push_str(std::str::from_utf8(&digits[at..]).unwrap_or_default());
        }
    }
    if fits {
        compact_str::CompactString::new(std::str::from_utf8(&buf[..len]).unwrap_or_default())
    } else {
        long.into()
    }
}

/// The ways `name` reads as a cell name `prefix_i_j…` of at most
/// `max_axes` axes, fewest axes first: the prefix and the 1-based indices
/// in axis order. An index is written in decimal without leading zeros, as
/// [`cell_name`] writes it. The checker and the language server resolve
/// cells through it, without naming every cell.
pub fn cell_splits(name: &str, max_axes: usize) -> impl Iterator<Item = (&str, Vec<usize>)> + '_ {
    let mut end = name.len();
    let mut parts: Vec<usize> = Vec::new();
    std::iter::from_fn(move || {
        if parts.len() >= max_axes {
            return None;
        }
        let cut = name[..end].rfind('_')?;
        let part = &name[cut + 1..end];
        if part.is_empty() || part.starts_with('0') || !part.bytes().all(|b| b.is_ascii_digit()) {
            return None;
        }
        parts.insert(0, part.parse().ok()?);
        end = cut;
        Some((&name[..end], parts.clone()))
    })
}

/// A grid's cell count along one axis as written (`divide [4, 3]`), if the
/// language accepts it: a whole number from 1 to `MAX_REGIONS`. The checker
/// and the language server read counts through it.
pub fn cell_count(v: f64) -> Option<usize> {
    let max = missionc_diagnostics::limits::MAX_REGIONS;
    (v.is_finite() && v >= 1.0 && v.fract() == 0.0 && v <= max as f64).then_some(v as usize)
}

/// The cells of a block of `counts` cells per axis, if there are at most
/// `MAX_REGIONS` (the checker's bound on a mission's regions).
pub fn cell_total(counts: &[usize]) -> Option<usize> {
    counts
        .iter()
        .try_fold(1usize, |acc, &n| acc.checked_mul(n))
        .filter(|&t| t <= missionc_diagnostics::limits::MAX_REGIONS)
}

/// The 0-based linear index (last axis fastest) of the cell at 1-based
/// `indices` in a block of `counts` cells per axis, if it is one.
pub fn cell_index(counts: &[usize], indices: &[usize]) -> Option<usize> {
    if counts.len() != indices.len() {
        return None;
    }
    let mut index = 0usize;
    for (&count, &i) in counts.iter().zip(indices) {
        if i == 0 || i > count {
            return None;
        }
        index = index.checked_mul(count)?.checked_add(i - 1)?;
    }
    Some(index)
}

/// Cut point `i` of `count` slabs of `lo .. hi`: where cell `i` of a
/// grid's axis begins (and cell `i - 1` ends).
pub fn grid_edge(lo: f64, hi: f64, count: usize, i: usize) -> f64 {
    lo + (hi - lo) * i as f64 / count as f64
}

/// The box of a grid cell: the grid's box `lo .. hi` cut into `counts`
/// slabs per axis, the cell at 0-based `index` along each axis (all four of
/// the same length).
pub fn cell_box(lo: &[f64], hi: &[f64], counts: &[usize], index: &[usize]) -> (Corner, Corner) {
    let at = |k: usize, i: usize| grid_edge(lo[k], hi[k], counts[k], i);
    (
        (0..counts.len()).map(|k| at(k, index[k])).collect(),
        (0..counts.len()).map(|k| at(k, index[k] + 1)).collect(),
    )
}

/// A box corner: its coordinates, inline up to three dimensions (a map
/// of millions of cells allocates nothing per cell for them).
pub type Corner = smallvec::SmallVec<[f64; 3]>;

pub use crate::regions::{CellBlock, Region, Regions};
/// Region names (inline up to 24 bytes).
pub use compact_str::CompactString;

/// A label and the regions it holds in.
#[derive(Clone, Debug, PartialEq)]
pub struct Label {
    /// Its name.
    pub name: String,
    /// Regions, sorted and without duplicates.
    pub regions: Vec<RegionId>,
    /// First declaration (or inline use).
    pub span: Span,
}

/// An explicit WTS transition.
#[derive(Clone, Debug, PartialEq)]
pub struct Transition {
    /// Source.
    pub from: RegionId,
    /// Target.
    pub to: RegionId,
    /// Duration (positive, finite).
    pub duration: f64,
    /// The `transition` item.
    pub span: Span,
}

/// Linear dynamics `ẋ = A x + B u`, `|u|_∞ ≤ u_max`.
#[derive(Clone, Debug, PartialEq)]
pub struct Dynamics {
    /// Its name.
    pub name: String,
    /// `n × n`.
    pub a: DMatrix<f64>,
    /// `n × m`.
    pub b: DMatrix<f64>,
    /// Input bound (positive).
    pub u_max: f64,
    /// Gain `k` of the nominal controller (positive, default 1).
    pub gain: f64,
    /// The item.
    pub span: Span,
}

/// The human-preference prior.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Prior {
    /// Uniform on [0, 1].
    Uniform,
    /// Beta(α, β), α, β > 0.
    Beta(f64, f64),
}

impl Prior {
    /// The prior's mean.
    pub fn mean(self) -> f64 {
        match self {
            Prior::Uniform => 0.5,
            Prior::Beta(a, b) => a / (a + b),
        }
    }
}

/// `preference { … }` (Algorithm 2's inputs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Preference {
    /// Current estimate of h, in [0, 1].
    pub h: f64,
    /// δ of the grid learner, in (0, 1].
    pub step: f64,
    /// The prior.
    pub prior: Prior,
}

/// `kappa { … }`: d_s and ε of eq. 6.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kappa {
    /// d_s ≥ 0.
    pub margin: f64,
    /// ε > 0.
    pub epsilon: f64,
    /// `deadline = R`: the deadline-aware κ (SEMANTICS.md §10). The human's
    /// authority is scaled by `clamp(σ / R, 0, 1)`, `σ` the slack of the
    /// pending hard deadlines; `None`: eq. 6 alone.
    pub deadline: Option<f64>,
    /// The `kappa { … }` field, if given (the verifier points at it).
    pub span: Option<Span>,
}

/// An agent.
#[derive(Clone, Debug, PartialEq)]
pub struct Agent {
    /// Its name.
    pub name: String,
    /// Index into [`CheckedMission::dynamics`].
    pub dynamics: usize,
    /// Start region.
    pub start: RegionId,
    /// `hard:` (absent: true).
    pub hard: Spec,
    /// `soft:` (absent: true).
    pub soft: Spec,
    /// Preference.
    pub preference: Preference,
    /// Mixed-initiative parameters.
    pub kappa: Kappa,
    /// Bound on the human input (default: the plant's `u_max`).
    pub human_u_max: f64,
    /// `outside = allowed;`: the agent may leave the union of the regions
    /// (by default leaving it breaks the hard part: SEMANTICS.md §11).
    pub outside_allowed: bool,
    /// The item.
    pub span: Span,
}

/// What a simulated operator does.
#[derive(Clone, Debug, PartialEq)]
pub enum OperatorKind {
    /// A human who wants this h.
    TrueH(f64),
    /// Replays this CSV file (path as written, relative to the mission),
    /// named at this span (the string).
    Script(String, Span),
}

/// A simulated human steering an agent.
#[derive(Clone, Debug, PartialEq)]
pub struct Operator {
    /// Index into [`CheckedMission::agents`].
    pub agent: usize,
    /// What the human does.
    pub kind: OperatorKind,
    /// The item.
    pub span: Span,
}

/// `simulation { … }` with defaults filled in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Simulation {
    /// Integration step.
    pub dt: f64,
    /// The human may act every this long.
    pub human_period: f64,
    /// The run stops here at the latest.
    pub horizon: f64,
    /// ΔT of Algorithm 3.
    pub wait_step: f64,
    /// T_wait^max of Algorithm 3.
    pub wait_max: f64,
    /// Seed for anything random.
    pub seed: u64,
    /// The runtime's shield (SEMANTICS.md §10): a step that would enter a
    /// forbidden region or leave every region is taken without the human,
    /// and held if even the nominal step would. Not a field of the
    /// language: on by default, off with `simulate --no-shield` (the
    /// controller `verify` proves by default, κ alone).
    pub shield: bool,
}

impl Default for Simulation {
    fn default() -> Simulation {
        Simulation {
            dt: 0.001,
            human_period: 0.015,
            horizon: 10.0,
            wait_step: 0.015,
            wait_max: 0.06,
            seed: 0,
            shield: true,
        }
    }
}

/// A mission that passed every check.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckedMission {
    /// `mission NAME;` if given.
    pub name: Option<String>,
    /// Dimension of every box (0 when there are no regions).
    pub dimension: usize,
    /// Regions, in declaration order (grid cells in `i, j, …` order).
    pub regions: Regions,
    /// Labels, in order of first declaration.
    pub labels: Vec<Label>,
    /// Explicit transitions (`<->` gives two).
    pub transitions: Vec<Transition>,
    /// `adjacency auto;` (the default) adds facet-sharing pairs.
    pub adjacency_auto: bool,
    /// Factor on automatic durations (≥ 1).
    pub overapprox: f64,
    /// Dynamics items.
    pub dynamics: Vec<Dynamics>,
    /// Agents, in declaration order.
    pub agents: Vec<Agent>,
    /// Simulated operators.
    pub operators: Vec<Operator>,
    /// Simulation settings.
    pub simulation: Simulation,
    /// The blocks of cells that `grid` and `map` items declared, for what
    /// can go by index rather than by geometry (facet neighbours).
    pub grids: Vec<GridBlock>,
}

/// The cells of one `grid` or `map` item: `counts[0] × counts[1] × …`
/// regions from `first` on, consecutive, the last axis fastest, each
/// sharing its facets exactly with its index neighbours (their corners are
/// computed by the same expression).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GridBlock {
    /// The first cell (index 0 on every axis).
    pub first: RegionId,
    /// Cells along each axis.
    pub counts: Vec<usize>,
}

impl GridBlock {
    /// How many cells.
    pub fn len(&self) -> usize {
        self.counts.iter().product()
    }

    /// Whether it has no cells.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The distance in region ids between neighbours along axis `k`.
    pub fn stride(&self, k: usize) -> usize {
        self.counts[k + 1..].iter().product()
    }

    /// Whether cell `r` (of the block) lies on its boundary: the only
    /// cells another region can share a facet with.
    pub fn on_boundary(&self, r: RegionId) -> bool {
        let mut rest = r.0 as usize - self.first.0 as usize;
        for k in (0..self.counts.len()).rev() {
            let i = rest % self.counts[k];
            rest /= self.counts[k];
            if i == 0 || i + 1 == self.counts[k] {
                return true;
            }
        }
        false
    }
}

impl CheckedMission {
    /// The name of a proposition.
    pub fn prop_name(&self, p: Prop) -> std::borrow::Cow<'_, str> {
        match p {
            Prop::Region(r) => self.regions.name(r.0 as usize).into(),
            Prop::Label(l) => self.labels[l.0 as usize].name.as_str().into(),
        }
    }

    /// The regions where proposition `p` holds (`L⁻¹(p)`), sorted.
    pub fn regions_where<'a>(&'a self, p: &'a Prop) -> &'a [RegionId] {
        match p {
            Prop::Region(q) => std::slice::from_ref(q),
            Prop::Label(l) => self
                .labels
                .get(l.0 as usize)
                .map_or(&[], |l| l.regions.as_slice()),
        }
    }

    /// Whether proposition `p` holds in region `r` (`r ∈ L⁻¹(p)`).
    pub fn holds(&self, p: Prop, r: RegionId) -> bool {
        match p {
            Prop::Region(q) => q == r,
            Prop::Label(l) => self.regions.labels(r.0 as usize).binary_search(&l).is_ok(),
        }
    }
}
