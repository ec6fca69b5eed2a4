//! The regions of a checked mission, stored by how they were declared.
//!
//! A `region` item is a box kept as written. The cells of a `grid` or `map`
//! item are kept by their block: the name prefix, the cut points ("edges")
//! along each axis and the item's span. A cell's name and box are computed
//! when asked for ([`Regions::get`], [`Regions::bounds`]), so a map of
//! millions of cells costs the checker a label-set index (4 bytes) per cell
//! and nothing else per cell. Labels are interned: each region points at one
//! sorted set of labels, shared by every region with the same labels.

use crate::model::{cell_name, Corner, LabelId, RegionId};
use compact_str::CompactString;
use missionc_diagnostics::Span;
use std::collections::HashMap;

/// One region, as [`Regions::get`] computes it: its name, box, labels and
/// declaration.
#[derive(Clone, Debug, PartialEq)]
pub struct Region<'a> {
    /// Its name (`cell_2_3` for grid cells).
    pub name: CompactString,
    /// Minimum corner.
    pub min: Corner,
    /// Maximum corner.
    pub max: Corner,
    /// Labels that hold in it, sorted.
    pub labels: &'a [LabelId],
    /// Where it was declared (the grid or map item for cells).
    pub span: Span,
}

/// An explicit box.
#[derive(Clone, Debug, PartialEq)]
struct Boxed {
    name: CompactString,
    min: Corner,
    max: Corner,
    span: Span,
}

/// The cells of one `grid` or `map` item: `counts[0] × counts[1] × …`
/// consecutive regions, the last axis fastest; cell `(i, j, …)` (0-based)
/// spans `edges[0][i] .. edges[0][i + 1]` along axis 0 and so on, and is
/// named `prefix_{i+1}_{j+1}…`.
#[derive(Clone, Debug, PartialEq)]
pub struct CellBlock {
    /// The item's name.
    pub prefix: CompactString,
    /// Per axis, the `count + 1` cut points, increasing.
    edges: Vec<Vec<f64>>,
    /// Per axis, the distance in ids between neighbours along it.
    strides: Vec<usize>,
    /// The item's name.
    pub span: Span,
}

impl CellBlock {
    /// The block of `edges.len()` axes cut at `edges` (each at least two
    /// increasing points).
    pub fn new(prefix: CompactString, edges: Vec<Vec<f64>>, span: Span) -> CellBlock {
        let mut strides = vec![1usize; edges.len()];
        for k in (0..edges.len().saturating_sub(1)).rev() {
            strides[k] = strides[k + 1] * (edges[k + 1].len() - 1);
        }
        CellBlock {
            prefix,
            edges,
            strides,
            span,
        }
    }

    /// The cut points along each axis.
    pub fn edges(&self) -> &[Vec<f64>] {
        &self.edges
    }

    /// Cells along each axis.
    pub fn counts(&self) -> impl Iterator<Item = usize> + '_ {
        self.edges.iter().map(|e| e.len() - 1)
    }

    /// How many cells.
    pub fn len(&self) -> usize {
        self.counts().product()
    }

    /// Whether it has no cells.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The 0-based index along axis `k` of cell `offset` of the block.
    fn index(&self, offset: usize, k: usize) -> usize {
        (offset / self.strides[k]) % (self.edges[k].len() - 1)
    }

    fn name(&self, offset: usize) -> CompactString {
        cell_name(
            &self.prefix,
            (0..self.edges.len()).map(|k| self.index(offset, k) + 1),
        )
    }

    fn bounds(&self, offset: usize) -> (Corner, Corner) {
        let (mut min, mut max) = (Corner::new(), Corner::new());
        for (k, e) in self.edges.iter().enumerate() {
            let i = self.index(offset, k);
            min.push(e[i]);
            max.push(e[i + 1]);
        }
        (min, max)
    }
}

#[derive(Clone, Debug, PartialEq)]
enum Segment {
    /// Explicit boxes, consecutive ids from `first`.
    Boxes { first: usize, boxes: Vec<Boxed> },
    /// A block of cells from `first`.
    Cells { first: usize, block: CellBlock },
}

impl Segment {
    fn first(&self) -> usize {
        match self {
            Segment::Boxes { first, .. } | Segment::Cells { first, .. } => *first,
        }
    }
}

/// Every region of a mission, in declaration order (grid cells in
/// `i, j, …` order).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Regions {
    segments: Vec<Segment>,
    /// Per region, its index into `sets` (0: no labels).
    label_set: Vec<u32>,
    /// The distinct label sets, each sorted; `sets[0]` is empty.
    sets: Vec<Vec<LabelId>>,
}

impl Regions {
    /// How many regions.
    pub fn len(&self) -> usize {
        self.label_set.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.label_set.is_empty()
    }

    fn segment(&self, i: usize) -> (&Segment, usize) {
        let s = match self.segments.len() {
            1 => 0,
            _ => self.segments.partition_point(|s| s.first() <= i) - 1,
        };
        let seg = &self.segments[s];
        (seg, i - seg.first())
    }

    /// Region `i` (an index below [`Regions::len`]; it panics otherwise, as
    /// a slice would).
    pub fn get(&self, i: usize) -> Region<'_> {
        assert!(i < self.len(), "region {i} of {}", self.len());
        let labels = self.labels(i);
        match self.segment(i) {
            (Segment::Boxes { boxes, .. }, o) => {
                let b = &boxes[o];
                Region {
                    name: b.name.clone(),
                    min: b.min.clone(),
                    max: b.max.clone(),
                    labels,
                    span: b.span,
                }
            }
            (Segment::Cells { block, .. }, o) => {
                let (min, max) = block.bounds(o);
                Region {
                    name: block.name(o),
                    min,
                    max,
                    labels,
                    span: block.span,
                }
            }
        }
    }

    /// Region `r`.
    pub fn region(&self, r: RegionId) -> Region<'_> {
        self.get(r.0 as usize)
    }

    /// The name of region `i`.
    pub fn name(&self, i: usize) -> CompactString {
        match self.segment(i) {
            (Segment::Boxes { boxes, .. }, o) => boxes[o].name.clone(),
            (Segment::Cells { block, .. }, o) => block.name(o),
        }
    }

    /// The box of region `i`, without its name.
    pub fn bounds(&self, i: usize) -> (Corner, Corner) {
        match self.segment(i) {
            (Segment::Boxes { boxes, .. }, o) => (boxes[o].min.clone(), boxes[o].max.clone()),
            (Segment::Cells { block, .. }, o) => block.bounds(o),
        }
    }

    /// Whether `x` lies in region `i`'s box (its boundary included): what
    /// [`crate::timing::inside`] says of [`Regions::get`]`(i)`, without
    /// building its name.
    pub fn contains(&self, i: usize, x: &[f64]) -> bool {
        let (min, max) = self.bounds(i);
        x.len() == min.len()
            && x.iter()
                .zip(min.iter().zip(&max))
                .all(|(v, (a, b))| v >= a && v <= b)
    }

    /// The labels of region `i`, sorted.
    pub fn labels(&self, i: usize) -> &[LabelId] {
        // Before [`Regions::set_labels`] there are no sets: no labels.
        self.sets
            .get(self.label_set[i] as usize)
            .map_or(&[], Vec::as_slice)
    }

    /// Where region `i` was declared.
    pub fn span(&self, i: usize) -> Span {
        match self.segment(i) {
            (Segment::Boxes { boxes, .. }, o) => boxes[o].span,
            (Segment::Cells { block, .. }, _) => block.span,
        }
    }

    /// Every region, in order.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = Region<'_>> + '_ {
        (0..self.len()).map(|i| self.get(i))
    }

    /// The blocks of cells, each with its first region.
    pub fn blocks(&self) -> impl Iterator<Item = (RegionId, &CellBlock)> + '_ {
        self.segments.iter().filter_map(|s| match s {
            Segment::Cells { first, block } => Some((RegionId(*first as u32), block)),
            Segment::Boxes { .. } => None,
        })
    }

    /// The first region, in declaration order, whose closed box contains
    /// `x`: a scan of the explicit boxes, and in a block of cells a
    /// bisection per axis.
    pub fn locate(&self, x: &[f64]) -> Option<RegionId> {
        let within = |min: &[f64], max: &[f64]| {
            min.len() == x.len()
                && x.iter()
                    .zip(min.iter().zip(max))
                    .all(|(v, (a, b))| v >= a && v <= b)
        };
        for seg in &self.segments {
            match seg {
                Segment::Boxes { first, boxes } => {
                    if let Some(o) = boxes.iter().position(|b| within(&b.min, &b.max)) {
                        return Some(RegionId((first + o) as u32));
                    }
                }
                Segment::Cells { first, block } => {
                    if block.edges.len() != x.len() {
                        continue;
                    }
                    // Per axis the lowest cell containing the coordinate:
                    // the lowest index overall, as ids grow on every axis.
                    let mut offset = 0;
                    let mut inside = true;
                    for (e, &v) in block.edges.iter().zip(x) {
                        let c = e.len() - 1;
                        let i = e[1..].partition_point(|&hi| hi < v);
                        if i >= c || e[i] > v {
                            inside = false;
                            break;
                        }
                        offset = offset * c + i;
                    }
                    if inside {
                        return Some(RegionId((first + offset) as u32));
                    }
                }
            }
        }
        None
    }

    /// Whether the two have the same names, boxes and spans (labels aside):
    /// what a transition system is built from.
    pub fn same_geometry(&self, other: &Regions) -> bool {
        self.segments == other.segments
    }

    /// Appends an explicit box.
    pub fn push_box(
        &mut self,
        name: CompactString,
        min: Corner,
        max: Corner,
        span: Span,
    ) -> RegionId {
        let id = self.len();
        let b = Boxed {
            name,
            min,
            max,
            span,
        };
        match self.segments.last_mut() {
            Some(Segment::Boxes { boxes, .. }) => boxes.push(b),
            _ => self.segments.push(Segment::Boxes {
                first: id,
                boxes: vec![b],
            }),
        }
        self.label_set.push(0);
        RegionId(id as u32)
    }

    /// Appends the cells of a block; its first cell's id.
    pub fn push_block(&mut self, block: CellBlock) -> RegionId {
        let id = self.len();
        let n = block.len();
        self.segments.push(Segment::Cells { first: id, block });
        self.label_set.resize(id + n, 0);
        RegionId(id as u32)
    }

    /// Gives the regions their labels: `members[l]` are label `l`'s
    /// regions, sorted and without duplicates. Regions sharing a set of
    /// labels share its storage.
    pub fn set_labels<'m>(&mut self, members: impl IntoIterator<Item = &'m [RegionId]>) {
        self.sets = vec![Vec::new()];
        self.label_set.iter_mut().for_each(|s| *s = 0);
        // Labels are added in increasing order, so every set stays sorted;
        // (set, label) → the set with it added.
        let mut index: HashMap<Vec<LabelId>, u32> = HashMap::new();
        index.insert(Vec::new(), 0);
        let mut next: HashMap<(u32, u32), u32> = HashMap::new();
        for (l, regions) in members.into_iter().enumerate() {
            for r in regions {
                let at = &mut self.label_set[r.0 as usize];
                let key = (*at, l as u32);
                let to = match next.get(&key) {
                    Some(&to) => to,
                    None => {
                        let mut set = self.sets[*at as usize].clone();
                        set.push(LabelId(l as u32));
                        let to = *index.entry(set.clone()).or_insert_with(|| {
                            self.sets.push(set);
                            self.sets.len() as u32 - 1
                        });
                        next.insert(key, to);
                        to
                    }
                };
                *at = to;
            }
        }
    }
}

impl<'a> IntoIterator for &'a Regions {
    type Item = Region<'a>;
    type IntoIter = Box<dyn Iterator<Item = Region<'a>> + 'a>;

    fn into_iter(self) -> Self::IntoIter {
        Box::new(self.iter())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use smallvec::smallvec;

    fn sample() -> Regions {
        let mut rs = Regions::default();
        rs.push_box(
            "a".into(),
            smallvec![0.0, 0.0],
            smallvec![1.0, 1.0],
            Span::new(0, 1),
        );
        rs.push_block(CellBlock::new(
            "g".into(),
            vec![vec![1.0, 2.0, 3.0], vec![0.0, 0.5, 1.0, 1.5]],
            Span::new(2, 3),
        ));
        rs.push_box(
            "b".into(),
            smallvec![3.0, 0.0],
            smallvec![4.0, 1.0],
            Span::new(4, 5),
        );
        rs
    }

    #[test]
    fn cells_are_computed_from_their_block() {
        let rs = sample();
        assert_eq!(rs.len(), 8);
        assert_eq!(rs.get(0).name, "a");
        // Last axis fastest: g_1_1, g_1_2, g_1_3, g_2_1, …
        let names: Vec<String> = rs.iter().map(|r| r.name.to_string()).collect();
        assert_eq!(
            names,
            ["a", "g_1_1", "g_1_2", "g_1_3", "g_2_1", "g_2_2", "g_2_3", "b"]
        );
        let c = rs.get(6);
        assert_eq!(
            (c.min.as_slice(), c.max.as_slice()),
            (&[2.0, 1.0][..], &[3.0, 1.5][..])
        );
        assert_eq!(c.span, Span::new(2, 3));
        assert_eq!(rs.get(7).span, Span::new(4, 5));
        assert_eq!(rs.bounds(7).0.as_slice(), &[3.0, 0.0]);
    }

    #[test]
    fn locate_agrees_with_a_scan_of_every_box() {
        let rs = sample();
        for xi in -2..=18 {
            for yi in -2..=8 {
                let x = [xi as f64 * 0.25, yi as f64 * 0.25];
                let scan = rs
                    .iter()
                    .position(|r| (0..2).all(|k| x[k] >= r.min[k] && x[k] <= r.max[k]));
                assert_eq!(rs.locate(&x).map(|r| r.0 as usize), scan, "{x:?}");
            }
        }
    }

    #[test]
    fn label_sets_are_shared_and_sorted() {
        let mut rs = sample();
        let ids = |v: &[u32]| v.iter().map(|&i| RegionId(i)).collect::<Vec<_>>();
        let members = [ids(&[1, 2, 7]), ids(&[2, 7]), ids(&[0])];
        rs.set_labels(members.iter().map(Vec::as_slice));
        assert_eq!(rs.labels(2), &[LabelId(0), LabelId(1)]);
        assert_eq!(rs.labels(7), &[LabelId(0), LabelId(1)]);
        assert_eq!(rs.labels(1), &[LabelId(0)]);
        assert_eq!(rs.labels(0), &[LabelId(2)]);
        assert!(rs.labels(3).is_empty());
        // {}, {0}, {0, 1}, {2}
        assert_eq!(rs.sets.len(), 4);
    }
}
