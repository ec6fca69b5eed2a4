//! The weighted transition system of a mission for one plant (SEMANTICS.md
//! §1, §9): states are the regions, transitions are the explicit ones and,
//! with `adjacency auto`, every pair of boxes that share a facet, with a
//! duration from the nominal closed loop.
//!
//! Facet-sharing pairs are found by hashing each box's faces by (axis,
//! coordinate) and matching the boxes on the two sides of each hyperplane by
//! a sort on another axis, never by testing all pairs. Durations are the
//! runtime's own: a bound on the samples from entering `π_s` to entering
//! `π_g` under the nominal loop at the mission's `dt` ([`crate::timing`]),
//! multiplied by the mission's `overapprox`. A transition whose closed loop
//! is shown to leave `π_s ∪ π_g` is left out.

use crate::model::{CheckedMission, Corner, Dynamics, RegionId};
use crate::timing::{transit_bound, Bound, NoBound, NominalLoop, Path};
use missionc_diagnostics::{Code, Diagnostic};

pub use crate::control::{center, Controller};
pub use crate::transition::{Source, Transition};

/// The WTS: regions and transitions, with outgoing lists per region.
///
/// Stored by source (`first[r] .. first[r + 1]` are `r`'s), each entry its
/// target and an index into the distinct `(duration, source)` pairs: 8
/// bytes a transition, where a grid repeats a few durations millions of
/// times.
#[derive(Clone, Debug)]
pub struct Wts {
    /// Where each source's transitions start (`regions + 1` entries).
    first: Vec<usize>,
    /// Transitions sorted by (from, to).
    slots: Vec<Slot>,
    /// The distinct durations and sources.
    kinds: Vec<(f64, Source)>,
    /// The longest finite duration of a transition (0 without one).
    longest: f64,
}

/// A stored transition: its target and its kind.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Slot {
    to: RegionId,
    kind: u32,
}

/// The transitions leaving one region, in target order.
#[derive(Clone, Debug)]
pub struct Outgoing<'a> {
    from: RegionId,
    slots: std::slice::Iter<'a, Slot>,
    kinds: &'a [(f64, Source)],
}

impl Iterator for Outgoing<'_> {
    type Item = Transition;

    fn next(&mut self) -> Option<Transition> {
        let s = self.slots.next()?;
        let (duration, source) = self.kinds[s.kind as usize];
        Some(Transition {
            from: self.from,
            to: s.to,
            duration,
            source,
        })
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        self.slots.size_hint()
    }
}

impl ExactSizeIterator for Outgoing<'_> {}

/// Fraction of the target's smallest half-width within which the agent
/// counts as arrived at its centre.
pub const ARRIVAL_TOLERANCE: f64 = 0.1;

pub use missionc_diagnostics::limits::MAX_INTEGRATION_BUDGET;

impl Wts {
    /// Transitions leaving a region, by target.
    pub fn outgoing(&self, r: RegionId) -> Outgoing<'_> {
        let i = r.0 as usize;
        let range = match (self.first.get(i), self.first.get(i + 1)) {
            (Some(&a), Some(&b)) => a..b,
            _ => 0..0,
        };
        Outgoing {
            from: r,
            slots: self.slots[range].iter(),
            kinds: &self.kinds,
        }
    }

    /// Every transition, by (from, to).
    pub fn transitions(&self) -> impl Iterator<Item = Transition> + '_ {
        (0..self.first.len().saturating_sub(1)).flat_map(|r| self.outgoing(RegionId(r as u32)))
    }

    /// The longest finite duration of a transition, 0 without one.
    pub fn longest(&self) -> f64 {
        self.longest
    }

    /// How many transitions.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// Builds the WTS of the mission for a plant. Warnings (a closed loop
    /// that leaves `π_s ∪ π_g`, a target it cannot reach) and errors (`B`
    /// not of full row rank with automatic transitions) are returned beside.
    pub fn build(m: &CheckedMission, plant: &Dynamics) -> (Wts, Vec<Diagnostic>) {
        Wts::build_cancellable(m, plant, &crate::cancel::Cancel::default())
    }

    /// [`Wts::build`], polling `cancel` between transitions: once it is
    /// raised the result is incomplete, for the caller to discard.
    pub fn build_cancellable(
        m: &CheckedMission,
        plant: &Dynamics,
        cancel: &crate::cancel::Cancel,
    ) -> (Wts, Vec<Diagnostic>) {
        let mut diags = Vec::new();
        // Automatic transitions first, explicit ones after: per pair the
        // last one stays.
        let pairs = if m.adjacency_auto && m.regions.len() > 1 {
            facet_pairs(m)
        } else {
            Vec::new()
        };
        let mut map = BySource::new(m, &pairs);
        if !pairs.is_empty() {
            match NominalLoop::new(plant, m.simulation.dt) {
                None => diags.push(
                    Diagnostic::new(
                        Code::RankDeficientInput,
                        plant.span,
                        format!(
                            "`B` of dynamics `{}` does not have full row rank",
                            plant.name
                        ),
                    )
                    .label("automatic transitions need B B^T invertible")
                    .help("give durations with `transition A -> B : d;` and `adjacency explicit;`"),
                ),
                Some(lp) => {
                    let mut budget = MAX_INTEGRATION_BUDGET;
                    // The first unproven transition and how many there are.
                    let (mut unproven, mut unproven_count) = (None, 0usize);
                    // With `A = 0` the closed loop is translation
                    // invariant: a transition's bound depends only on the
                    // two boxes' half-widths and the offset of their
                    // centres, which a grid repeats for every cell.
                    let invariant = plant.a.iter().all(|v| *v == 0.0);
                    let mut memo: rustc_hash::FxHashMap<
                        [u64; 3 * MEMO_DIMENSIONS],
                        Result<Bound, NoBound>,
                    > = Default::default();
                    'pairs: for (i, &(a, b)) in pairs.iter().enumerate() {
                        if i % 256 == 0 && cancel.is_cancelled() {
                            break 'pairs;
                        }
                        for (s, g) in [(a, b), (b, a)] {
                            let bound = match geometry(m, s, g).filter(|_| invariant) {
                                Some(key) => *memo
                                    .entry(key)
                                    .or_insert_with(|| transit_bound(m, &lp, (s, g), &mut budget)),
                                None => transit_bound(m, &lp, (s, g), &mut budget),
                            };
                            match bound {
                                Ok(bound) => {
                                    if bound.path == Path::Leaves {
                                        diags.push(corridor_warning(m, s, g, plant));
                                        continue;
                                    }
                                    if !bound.proven || bound.path == Path::Unproven {
                                        unproven = unproven.or(Some((s, g)));
                                        unproven_count += 1;
                                    }
                                    let d = bound.samples.max(1) as f64 * m.simulation.dt;
                                    map.push(Transition {
                                        from: s,
                                        to: g,
                                        duration: d * m.overapprox,
                                        source: Source::Auto,
                                    });
                                }
                                Err(NoBound::Budget) => {
                                    diags.push(
                                            Diagnostic::new(
                                                Code::IntegrationBudget,
                                                plant.span,
                                                format!(
                                                    "computing the transition durations of dynamics `{}` needs more than {MAX_INTEGRATION_BUDGET} simulated samples",
                                                    plant.name
                                                ),
                                            )
                                            .help("raise `u_max` so the nominal controller is not saturated, or give the transitions explicitly"),
                                        );
                                    break 'pairs;
                                }
                                Err(NoBound::Unreachable) => {
                                    diags.push(unreachable_warning(m, s, g, plant))
                                }
                            }
                        }
                    }
                    if let Some((s, g)) = unproven {
                        diags.push(unproven_warning(m, s, g, plant, unproven_count));
                    }
                }
            }
        }
        drop(pairs);
        for t in &m.transitions {
            map.push(Transition {
                from: t.from,
                to: t.to,
                duration: t.duration,
                source: Source::Explicit,
            });
        }
        // Placed by source in order; each source's few transitions are
        // sorted by target, stably, and the last of each pair wins (an
        // explicit one over the automatic).
        let BySource {
            mut slots,
            first,
            next,
            kinds,
            ..
        } = map;
        let n = m.regions.len();
        let mut kept_first = Vec::with_capacity(n + 1);
        let mut kept = 0;
        for r in 0..n {
            let (start, end) = (first[r], next[r]);
            slots[start..end].sort_by_key(|t| t.to);
            kept_first.push(kept);
            let from = kept;
            for i in start..end {
                let t = slots[i];
                if kept > from && slots[kept - 1].to == t.to {
                    slots[kept - 1] = t;
                } else {
                    slots[kept] = t;
                    kept += 1;
                }
            }
        }
        kept_first.push(kept);
        slots.truncate(kept);
        slots.shrink_to_fit();
        let longest = slots
            .iter()
            .map(|s| kinds[s.kind as usize].0)
            .filter(|d| d.is_finite())
            .fold(0.0, f64::max);
        (
            Wts {
                first: kept_first,
                slots,
                kinds,
                longest,
            },
            diags,
        )
    }
}

/// Transitions placed by source as they are made, in order: each source
/// has room for as many as it has facet pairs and explicit transitions,
/// so nothing is copied to sort them by source.
struct BySource {
    slots: Vec<Slot>,
    /// Where each source's room starts (`n + 1` entries).
    first: Vec<usize>,
    /// Each source's next free slot.
    next: Vec<usize>,
    /// The distinct (duration, source) pairs, and their index by bits.
    kinds: Vec<(f64, Source)>,
    kind_of: rustc_hash::FxHashMap<(u64, bool), u32>,
    last: Option<((u64, bool), u32)>,
}

impl BySource {
    fn new(m: &CheckedMission, pairs: &[(RegionId, RegionId)]) -> BySource {
        let n = m.regions.len();
        let mut first = vec![0usize; n + 1];
        for &(a, b) in pairs {
            first[a.0 as usize + 1] += 1;
            first[b.0 as usize + 1] += 1;
        }
        for t in &m.transitions {
            first[t.from.0 as usize + 1] += 1;
        }
        for i in 0..n {
            first[i + 1] += first[i];
        }
        let blank = Slot {
            to: RegionId(0),
            kind: u32::MAX,
        };
        BySource {
            slots: vec![blank; first[n]],
            next: first[..n].to_vec(),
            first,
            kinds: Vec::new(),
            kind_of: Default::default(),
            last: None,
        }
    }

    /// Places `t` (its source has room: one per pair or explicit entry).
    fn push(&mut self, t: Transition) {
        let key = (t.duration.to_bits(), t.source == Source::Explicit);
        // A grid's transitions come in runs of one duration: the last kind
        // first, the map after.
        let kind = match self.last {
            Some((k, kind)) if k == key => kind,
            _ => {
                let kinds = &mut self.kinds;
                let kind = *self.kind_of.entry(key).or_insert_with(|| {
                    kinds.push((t.duration, t.source));
                    kinds.len() as u32 - 1
                });
                self.last = Some((key, kind));
                kind
            }
        };
        let at = &mut self.next[t.from.0 as usize];
        self.slots[*at] = Slot { to: t.to, kind };
        *at += 1;
    }
}

/// Most dimensions whose transitions are memoised by geometry (the key is
/// a fixed array, so the lookup allocates nothing).
const MEMO_DIMENSIONS: usize = 4;

/// The half-widths of `s` and `g` and the offset of `g`'s centre from
/// `s`'s, as bits: all a transition's bound depends on when `A = 0`.
/// `None` past [`MEMO_DIMENSIONS`].
fn geometry(m: &CheckedMission, s: RegionId, g: RegionId) -> Option<[u64; 3 * MEMO_DIMENSIONS]> {
    let (rs, rg) = (
        m.regions.bounds(s.0 as usize),
        m.regions.bounds(g.0 as usize),
    );
    if rs.0.len() > MEMO_DIMENSIONS {
        return None;
    }
    let half = |r: &(Corner, Corner), k: usize| (r.1[k] - r.0[k]) / 2.0;
    let centre = |r: &(Corner, Corner), k: usize| (r.1[k] + r.0[k]) / 2.0;
    let (rs, rg) = (&rs, &rg);
    let mut key = [0u64; 3 * MEMO_DIMENSIONS];
    for k in 0..rs.0.len() {
        key[3 * k] = half(rs, k).to_bits();
        key[3 * k + 1] = half(rg, k).to_bits();
        key[3 * k + 2] = (centre(rg, k) - centre(rs, k)).to_bits();
    }
    Some(key)
}

fn corridor_warning(m: &CheckedMission, s: RegionId, g: RegionId, plant: &Dynamics) -> Diagnostic {
    let (rs, rg) = (&m.regions.get(s.0 as usize), &m.regions.get(g.0 as usize));
    Diagnostic::new(
        Code::LeavesCorridor,
        rs.span,
        format!(
            "the nominal closed loop from `{}` to `{}` leaves both regions",
            rs.name, rg.name
        ),
    )
    .label("from here")
    .with(rg.span, "to here")
    .with(plant.span, "with these dynamics")
    .help("the transition is left out; split the regions or give the transition explicitly")
}

fn unproven_warning(
    m: &CheckedMission,
    s: RegionId,
    g: RegionId,
    plant: &Dynamics,
    count: usize,
) -> Diagnostic {
    let (rs, rg) = (&m.regions.get(s.0 as usize), &m.regions.get(g.0 as usize));
    Diagnostic::new(
        Code::DurationUnproven,
        plant.span,
        format!(
            "{count} transition duration(s) of dynamics `{}` are estimates, not proven bounds (first: `{}` -> `{}`)",
            plant.name, rs.name, rg.name
        ),
    )
    .label("the input saturates, or `dt` is too coarse for the bound")
    .with(rs.span, "from here")
    .help("raise `u_max`, lower `gain` or `dt`, or give the transitions explicitly")
}

fn unreachable_warning(
    m: &CheckedMission,
    s: RegionId,
    g: RegionId,
    plant: &Dynamics,
) -> Diagnostic {
    let (rs, rg) = (&m.regions.get(s.0 as usize), &m.regions.get(g.0 as usize));
    Diagnostic::new(
        Code::TransitionUnreachable,
        rs.span,
        format!(
            "the nominal controller cannot drive the agent from `{}` to `{}`",
            rs.name, rg.name
        ),
    )
    .label("from here")
    .with(rg.span, "to here")
    .with(
        plant.span,
        "the input bound `u_max` is too small for these dynamics here",
    )
    .help("the automatic transition is left out; raise `u_max` or give the transition explicitly")
}

fn key(x: f64) -> u64 {
    // -0.0 and 0.0 are the same hyperplane.
    (x + 0.0).to_bits()
}

fn overlap_open(a0: f64, a1: f64, b0: f64, b1: f64) -> bool {
    a0 < b1 && b0 < a1
}

/// Unordered pairs of regions sharing a facet of positive measure.
///
/// Cells of one grid block are neighbours by index. Geometry matches the
/// rest: every region outside the blocks and the cells on a block's
/// boundary, since without overlaps (an error before any transition
/// system is built) an inner cell's facets are all its neighbours'.
fn facet_pairs(m: &CheckedMission) -> Vec<(RegionId, RegionId)> {
    const NONE: u32 = u32::MAX;
    let n = m.dimension;
    let mut block_of = vec![NONE; m.regions.len()];
    for (b, g) in m.grids.iter().enumerate() {
        let first = g.first.0 as usize;
        if first + g.len() <= block_of.len() && g.counts.len() == n {
            block_of[first..first + g.len()].fill(b as u32);
        }
    }
    let geometric: Vec<usize> = (0..m.regions.len())
        .filter(|&i| {
            let b = block_of[i];
            b == NONE || m.grids[b as usize].on_boundary(RegionId(i as u32))
        })
        .collect();
    let mut outer = by_geometry(m, &geometric);
    outer.retain(|(a, b)| {
        let (x, y) = (block_of[a.0 as usize], block_of[b.0 as usize]);
        x == NONE || x != y
    });
    // Pairs inside the blocks: each cell with its neighbour above it on
    // every axis.
    let inner: usize = m
        .grids
        .iter()
        .map(|g| {
            (0..g.counts.len())
                .map(|k| g.len() / g.counts[k] * (g.counts[k] - 1))
                .sum::<usize>()
        })
        .sum();
    let mut pairs = Vec::with_capacity(inner);
    for (b, g) in m.grids.iter().enumerate() {
        let first = g.first.0 as usize;
        for cell in first..first + g.len() {
            if block_of.get(cell) != Some(&(b as u32)) {
                continue; // a block the geometry covers instead
            }
            let mut rest = cell - first;
            for k in (0..n).rev() {
                let i = rest % g.counts[k];
                rest /= g.counts[k];
                if i + 1 < g.counts[k] {
                    let up = cell + g.stride(k);
                    pairs.push((RegionId(cell as u32), RegionId(up as u32)));
                }
            }
        }
    }
    pairs.append(&mut outer);
    pairs.sort_unstable();
    pairs.dedup();
    pairs
}

/// The pairs `(below, above)` of the regions `among` sharing a facet of
/// positive measure, by the hyperplanes of their faces.
fn by_geometry(m: &CheckedMission, among: &[usize]) -> Vec<(RegionId, RegionId)> {
    let n = m.dimension;
    let mut pairs = Vec::new();
    // Corners for the many-dimensional matching, only when it runs.
    let boxes: Vec<(Corner, Corner)> = if n >= 3 {
        (0..m.regions.len()).map(|i| m.regions.bounds(i)).collect()
    } else {
        Vec::new()
    };
    let mins: Vec<&[f64]> = boxes.iter().map(|b| b.0.as_slice()).collect();
    let maxs: Vec<&[f64]> = boxes.iter().map(|b| b.1.as_slice()).collect();
    let bx = |i: usize| m.regions.bounds(i);
    for k in 0..n {
        // Boxes by the hyperplane of their upper and lower face on axis k.
        let mut upper: rustc_hash::FxHashMap<u64, Vec<usize>> = Default::default();
        let mut lower: rustc_hash::FxHashMap<u64, Vec<usize>> = Default::default();
        for &i in among {
            let (min, max) = bx(i);
            upper.entry(key(max[k])).or_default().push(i);
            lower.entry(key(min[k])).or_default().push(i);
        }
        let j = if n > 1 { (k + 1) % n } else { k };
        for (plane, below) in &upper {
            let Some(above) = lower.get(plane) else {
                continue;
            };
            if n >= 3 {
                // Many dimensions: a sort on one axis can leave most of the
                // plane to compare (a grid of few cells per axis).
                let ps = crate::overlap::facet_matches(&mins, &maxs, k, below, above);
                pairs.extend(
                    ps.into_iter()
                        .map(|(a, b)| (RegionId(a as u32), RegionId(b as u32))),
                );
                continue;
            }
            if n == 1 {
                for &a in below {
                    for &b in above {
                        pairs.push((RegionId(a as u32), RegionId(b as u32)));
                    }
                }
                continue;
            }
            // Match by a sort on axis j, then check the remaining axes.
            let mut bs: Vec<(usize, Corner, Corner)> = above
                .iter()
                .map(|&b| {
                    let (min, max) = bx(b);
                    (b, min, max)
                })
                .collect();
            bs.sort_by(|x, y| x.1[j].total_cmp(&y.1[j]));
            let reach = bs.iter().map(|b| b.2[j] - b.1[j]).fold(0.0, f64::max);
            for &a in below {
                let (amin, amax) = bx(a);
                let from = bs.partition_point(|b| b.1[j] < amin[j] - reach);
                for (b, bmin, bmax) in &bs[from..] {
                    let b = *b;
                    if bmin[j] >= amax[j] {
                        break;
                    }
                    let shares = (0..n)
                        .filter(|&q| q != k)
                        .all(|q| overlap_open(amin[q], amax[q], bmin[q], bmax[q]));
                    if shares {
                        pairs.push((RegionId(a as u32), RegionId(b as u32)));
                    }
                }
            }
        }
    }
    pairs
}
