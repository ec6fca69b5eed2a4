//! Regions, grids, labels and overlaps: declarations and their checks.

use super::*;

use missionc_diagnostics::limits::MAX_BLOCK_TESTS;

/// The first `i` in `0..n` for which `holds` is false, where it holds on a
/// prefix.
fn bisect(n: usize, holds: impl Fn(usize) -> bool) -> usize {
    let (mut lo, mut hi) = (0, n);
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if holds(mid) {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    lo
}

impl Checker<'_> {
    pub(super) fn check_box(
        &mut self,
        min: &Node<Vec<Num>>,
        max: &Node<Vec<Num>>,
    ) -> Option<(Corner, Corner)> {
        let n = min.node.len();
        if n == 0 || max.node.is_empty() {
            let at = if n == 0 { min.span } else { max.span };
            self.push(Diagnostic::new(
                Code::DimensionMismatch,
                at,
                "a box corner needs at least one coordinate",
            ));
            return None;
        }
        if n != max.node.len() {
            self.push(
                Diagnostic::new(
                    Code::DimensionMismatch,
                    max.span,
                    format!("box corners differ in length: {} and {}", n, max.node.len()),
                )
                .label(format!("{} coordinates", max.node.len()))
                .with(min.span, format!("{n} coordinates")),
            );
            return None;
        }
        if n > MAX_DIMENSION {
            self.push(
                Diagnostic::new(
                    Code::DimensionTooLarge,
                    min.span,
                    format!("box has {n} dimensions, more than the limit of {MAX_DIMENSION}"),
                )
                .help("missions describe workspaces of at most 16 dimensions"),
            );
            return None;
        }
        match self.dimension {
            None => self.dimension = Some((n, min.span.to(max.span))),
            Some((d, first)) if d != n => {
                self.push(
                    Diagnostic::new(
                        Code::DimensionMismatch,
                        min.span.to(max.span),
                        format!("box has {n} dimensions, but the mission has {d}"),
                    )
                    .label(format!("{n}-dimensional"))
                    .with(first, format!("the first region sets the dimension to {d}")),
                );
                return None;
            }
            Some(_) => {}
        }
        let mut ok = true;
        for c in min.node.iter().chain(max.node.iter()) {
            if !c.node.is_finite() {
                self.non_finite(c);
                ok = false;
            } else if c.node.abs() > MAX_COORDINATE {
                self.push(
                    Diagnostic::new(
                        Code::OutOfRange,
                        c.span,
                        format!(
                            "coordinate {:e} is beyond ±{MAX_COORDINATE:e}, the largest a box may have",
                            c.node
                        ),
                    )
                    .help("give the workspace in metres near the origin"),
                );
                ok = false;
            }
        }
        if !ok {
            return None;
        }
        let lo: Corner = min.node.iter().map(|c| c.node).collect();
        let hi: Corner = max.node.iter().map(|c| c.node).collect();
        for k in 0..n {
            if !has_extent(lo[k], hi[k]) {
                self.push(
                    Diagnostic::new(
                        Code::EmptyExtent,
                        min.node[k].span.to(max.node[k].span),
                        if lo[k] >= hi[k] {
                            format!(
                                "box has no extent along axis {k}: min {} is not below max {}",
                                lo[k], hi[k]
                            )
                        } else {
                            format!(
                                "box is too thin along axis {k} for floating point: {:e} wide at {}",
                                hi[k] - lo[k],
                                lo[k]
                            )
                        },
                    )
                    .with(min.node[k].span, "min")
                    .with(max.node[k].span, "max")
                    .help("write the minimum corner first: `box [min…] .. [max…]`"),
                );
                ok = false;
            }
        }
        ok.then_some((lo, hi))
    }

    pub(super) fn non_finite(&mut self, c: &Num) {
        let text = self.source.get(c.span.start..c.span.end).unwrap_or("");
        let help = if text == "inf" || text == "∞" {
            "`inf` may only be the upper end of an interval"
        } else {
            "numbers must be finite (below about 1.8e308)"
        };
        self.push(
            Diagnostic::new(
                Code::NonFinite,
                c.span,
                format!("`{text}` is not a finite number"),
            )
            .help(help),
        );
    }

    pub(super) fn declare_name(&mut self, name: &str, prop: Prop, span: Span) -> bool {
        if let Some((other, first)) = self.names.get(name) {
            let kind = |p: Prop| {
                if matches!(p, Prop::Region(_)) {
                    "region"
                } else {
                    "label"
                }
            };
            self.push(
                Diagnostic::new(
                    Code::DuplicateName,
                    span,
                    format!("`{name}` is declared twice"),
                )
                .label(format!("declared again as a {}", kind(prop)))
                .with(first, format!("first declared here as a {}", kind(other)))
                .help("regions and labels share one namespace; rename one of them"),
            );
            return false;
        }
        self.names.insert(name, prop, span);
        true
    }

    pub(super) fn declare_region(
        &mut self,
        name: compact_str::CompactString,
        span: Span,
        bx: Option<(Corner, Corner)>,
    ) -> Option<RegionId> {
        if self.regions.len() >= MAX_REGIONS {
            if !self.region_limit_hit {
                self.region_limit_hit = true;
                self.push(
                    Diagnostic::new(
                        Code::TooManyRegions,
                        span,
                        format!("more than {MAX_REGIONS} regions"),
                    )
                    .help("coarsen the partition"),
                );
            }
            return None;
        }
        let id = RegionId(self.regions.len() as u32);
        if !self.declare_name(&name, Prop::Region(id), span) {
            return None;
        }
        Some(self.push_region(name, span, bx))
    }

    /// Adds a region whose name is declared (or, for a cell, will be with
    /// its block).
    fn push_region(
        &mut self,
        name: compact_str::CompactString,
        span: Span,
        bx: Option<(Corner, Corner)>,
    ) -> RegionId {
        let valid = bx.is_some();
        let (min, max) = bx.unwrap_or_default();
        self.valid_box.push(valid);
        self.regions.push_box(name, min, max, span)
    }

    /// Adds the cells of a `grid` or `map` item named `prefix` as one
    /// block (their names are declared with it, [`Checker::record_block`]).
    pub(super) fn push_cells(&mut self, prefix: &Ident, edges: Vec<Vec<f64>>) -> Vec<RegionId> {
        let first = self.regions.push_block(CellBlock::new(
            prefix.node.as_str().into(),
            edges,
            prefix.span,
        ));
        self.valid_box.resize(self.regions.len(), true);
        (first.0..self.regions.len() as u32).map(RegionId).collect()
    }

    /// Declares the cell `name` of a block: by arithmetic when `by_block`
    /// (the block's names are declared at its end, [`Checker::record_block`]),
    /// else by name, which reports a taken one.
    pub(super) fn declare_cell(
        &mut self,
        by_block: bool,
        name: compact_str::CompactString,
        span: Span,
        bx: Option<(Corner, Corner)>,
    ) -> Option<RegionId> {
        if by_block {
            Some(self.push_region(name, span, bx))
        } else {
            self.declare_region(name, span, bx)
        }
    }

    pub(super) fn grid(&mut self, g: &ast::Grid) -> Vec<RegionId> {
        let bx = self.check_box(&g.min, &g.max);
        let dims = g.min.node.len();
        let mut counts = Vec::with_capacity(g.divide.node.len().min(MAX_DIMENSION));
        let mut ok = true;
        if g.divide.node.len() != dims {
            self.push(
                Diagnostic::new(
                    Code::BadGridDivide,
                    g.divide.span,
                    format!(
                        "`divide` has {} counts for a {dims}-dimensional box",
                        g.divide.node.len()
                    ),
                )
                .help(format!("give one cell count per axis, {dims} in all")),
            );
            return Vec::new();
        }
        for c in &g.divide.node {
            let Some(n) = crate::model::cell_count(c.node) else {
                let text = self.source.get(c.span.start..c.span.end).unwrap_or("");
                self.push(
                    Diagnostic::new(
                        Code::BadGridDivide,
                        c.span,
                        format!("cell count `{text}` is not a positive whole number"),
                    )
                    .help("write the number of cells along the axis, such as `4`"),
                );
                ok = false;
                continue;
            };
            counts.push(n);
        }
        if !ok {
            return Vec::new();
        }
        // Cells too thin for floating point: their corners, computed as the
        // regions' are, must still be apart.
        if let Some((lo, hi)) = &bx {
            for (k, &c) in counts.iter().enumerate() {
                let at = |i: usize| lo[k] + (hi[k] - lo[k]) * i as f64 / c as f64;
                if (0..c).any(|i| !has_extent(at(i), at(i + 1))) {
                    self.push(
                        Diagnostic::new(
                            Code::EmptyExtent,
                            g.divide.node[k].span,
                            format!(
                                "{c} cells along axis {k} of a box {:e} wide have no extent in floating point",
                                hi[k] - lo[k]
                            ),
                        )
                        .help("use fewer cells or a larger box"),
                    );
                    return Vec::new();
                }
            }
        }
        let total = counts.iter().try_fold(1usize, |acc, &c| acc.checked_mul(c));
        let room = MAX_REGIONS - self.regions.len().min(MAX_REGIONS);
        match total {
            Some(t) if t <= room => {}
            _ => {
                let shown = total.map_or_else(|| "too many".to_string(), |t| t.to_string());
                self.region_limit_hit = true;
                self.push(
                    Diagnostic::new(
                        Code::TooManyRegions,
                        g.divide.span,
                        format!("grid has {shown} cells, more than the {room} regions left of the limit of {MAX_REGIONS}"),
                    )
                    .help("coarsen the grid"),
                );
                return Vec::new();
            }
        }
        let total = total.unwrap_or(0);
        let by_block = !self.names.any_cell_taken(&g.name.node, &counts);
        if let (true, Some((lo, hi))) = (by_block, &bx) {
            let edges = (0..dims)
                .map(|k| {
                    (0..=counts[k])
                        .map(|i| grid_edge(lo[k], hi[k], counts[k], i))
                        .collect()
                })
                .collect();
            let ids = self.push_cells(&g.name, edges);
            self.record_block(&g.name, true, &ids, counts, true);
            return ids;
        }
        // A name of the block is taken, or its box is bad: cell by cell.
        let mut ids = Vec::with_capacity(total);
        let mut idx = vec![0usize; dims];
        for _ in 0..total {
            let name = cell_name(&g.name.node, idx.iter().map(|i| i + 1));
            let cell = bx.as_ref().map(|(lo, hi)| cell_box(lo, hi, &counts, &idx));
            if let Some(id) = self.declare_cell(by_block, name, g.name.span, cell) {
                ids.push(id);
            }
            // Odometer over the cell index, last axis fastest.
            for k in (0..dims).rev() {
                idx[k] += 1;
                if idx[k] < counts[k] {
                    break;
                }
                idx[k] = 0;
            }
        }
        self.record_block(&g.name, by_block, &ids, counts, bx.is_some());
        ids
    }

    /// Records the cells `ids` of a grid or map `prefix`: their names when
    /// they were declared `by_block` ([`Checker::declare_cell`]), and the
    /// block for the facets by index when they are all there, consecutive
    /// and boxed (a duplicate name or a bad box leaves them to the
    /// geometric rules).
    pub(super) fn record_block(
        &mut self,
        prefix: &Ident,
        by_block: bool,
        ids: &[RegionId],
        counts: Vec<usize>,
        boxed: bool,
    ) {
        if let (true, Some(&first)) = (by_block, ids.first()) {
            self.names
                .insert_block(&prefix.node, counts.clone(), first, prefix.span);
        }
        // Which cell each region is, for the language server: a block's in
        // order, else by the cell's name (some may be missing).
        if by_block {
            if let Some(&first) = ids.first() {
                self.resolution.run(first, ids.len() as u32, prefix.span, 0);
            }
        } else {
            for &id in ids {
                let name = self.regions.get(id.0 as usize).name;
                let cell = crate::model::cell_splits(&name, counts.len())
                    .filter(|(p, _)| *p == prefix.node)
                    .find_map(|(_, indices)| crate::model::cell_index(&counts, &indices));
                if let Some(cell) = cell {
                    self.resolution.run(id, 1, prefix.span, cell as u32);
                }
            }
        }
        let total: usize = counts.iter().product();
        let consecutive = ids.windows(2).all(|w| w[1].0 == w[0].0 + 1);
        if let (true, true, true, Some(&first)) =
            (boxed, ids.len() == total, consecutive, ids.first())
        {
            self.grids.push(crate::model::GridBlock { first, counts });
        }
    }

    pub(super) fn resolve_region(&mut self, r: &Ident) -> Option<RegionId> {
        match self.names.get(&r.node) {
            Some((Prop::Region(id), _)) => {
                self.resolution
                    .refer(r.span, resolution::Target::Region(id));
                Some(id)
            }
            Some((Prop::Label(_), decl)) => {
                self.push(
                    Diagnostic::new(
                        Code::LabelNotRegion,
                        r.span,
                        format!("`{}` is a label, not a region", r.node),
                    )
                    .label("a region is expected here")
                    .with(decl, "declared as a label here")
                    .help("name one of the label's regions"),
                );
                None
            }
            None => {
                let fix = if self.may_suggest() {
                    closest(&r.node, self.regions.iter().map(|r| r.name)).map(|n| n.to_string())
                } else {
                    None
                };
                self.push(
                    Diagnostic::new(
                        Code::UnknownRegion,
                        r.span,
                        format!("unknown region `{}`", r.node),
                    )
                    .label("not declared")
                    .did_you_mean(fix),
                );
                None
            }
        }
    }

    pub(super) fn declare_labels(&mut self, ast: &ast::Mission, inline: &[(Ident, Vec<RegionId>)]) {
        // Label declarations, in order of first appearance (items and inline uses).
        /// (position, label, listed regions, inline regions)
        type Decl<'b> = (usize, &'b Ident, Option<&'b [Ident]>, &'b [RegionId]);
        let mut order: Vec<Decl<'_>> = Vec::new();
        for item in &ast.items {
            if let Item::Label { name, regions } = &item.node {
                order.push((name.span.start, name, Some(regions), &[]));
            }
        }
        for (name, rs) in inline {
            order.push((name.span.start, name, None, rs));
        }
        order.sort_by_key(|o| o.0);
        let mut ids: HashMap<String, LabelId> = HashMap::new();
        let mut members: Vec<Vec<RegionId>> = Vec::new();
        for (_, name, list, region) in order {
            let id = match ids.get(&name.node) {
                Some(&id) => {
                    self.resolution
                        .declare(name.span, resolution::Target::Label(id));
                    id
                }
                None => {
                    let id = LabelId(self.labels.len() as u32);
                    if !self.declare_name(&name.node, Prop::Label(id), name.span) {
                        continue;
                    }
                    self.resolution
                        .declare(name.span, resolution::Target::Label(id));
                    ids.insert(name.node.clone(), id);
                    self.labels.push(Label {
                        name: name.node.clone(),
                        regions: Vec::new(),
                        span: name.span,
                    });
                    members.push(Vec::new());
                    id
                }
            };
            members[id.0 as usize].extend_from_slice(region);
            for r in list.unwrap_or_default() {
                if let Some(rid) = self.resolve_region(r) {
                    members[id.0 as usize].push(rid);
                }
            }
        }
        for (i, mut m) in members.into_iter().enumerate() {
            m.sort_unstable();
            m.dedup();
            self.labels[i].regions = m;
        }
        self.regions
            .set_labels(self.labels.iter().map(|l| l.regions.as_slice()));
    }

    pub(super) fn overlaps(&mut self) {
        let ids = self.overlap_candidates();
        let boxes: Vec<(Corner, Corner)> = ids.iter().map(|&i| self.regions.bounds(i)).collect();
        let mins: Vec<&[f64]> = boxes.iter().map(|b| b.0.as_slice()).collect();
        let maxs: Vec<&[f64]> = boxes.iter().map(|b| b.1.as_slice()).collect();
        const SHOWN: usize = 10;
        let found = find_overlaps(&mins, &maxs, SHOWN);
        for (a, b) in found {
            let (ra, rb) = (self.regions.get(ids[a]), self.regions.get(ids[b]));
            let d = Diagnostic::new(
                Code::OverlappingRegions,
                rb.span,
                format!("regions `{}` and `{}` overlap", rb.name, ra.name),
            )
            .label(format!("`{}` is {}", rb.name, box_text(&rb.min, &rb.max)))
            .with(
                ra.span,
                format!("`{}` is {}", ra.name, box_text(&ra.min, &ra.max)),
            )
            .help("regions may touch but not share interior points; shrink or move one of them");
            self.push(d);
        }
    }

    /// The regions an overlap can involve: every valid box outside the
    /// grid blocks, and the cells of a block whose box meets another
    /// block's bounding box or a box outside the blocks (cells of one block
    /// never overlap each other). Past [`MAX_BLOCK_TESTS`] block tests,
    /// every valid box.
    fn overlap_candidates(&self) -> Vec<usize> {
        let all = || {
            (0..self.regions.len())
                .filter(|&i| self.valid_box[i])
                .collect()
        };
        if self.grids.is_empty() {
            return all();
        }
        let ranges: Vec<std::ops::Range<usize>> = self
            .grids
            .iter()
            .map(|b| b.first.0 as usize..b.first.0 as usize + b.len())
            .collect();
        let mut outside = Vec::new();
        let mut next = 0;
        for r in &ranges {
            outside.extend((next..r.start).filter(|&i| self.valid_box[i]));
            next = r.end;
        }
        outside.extend((next..self.regions.len()).filter(|&i| self.valid_box[i]));
        let tests = ranges.len().saturating_mul(outside.len() + ranges.len());
        if tests > MAX_BLOCK_TESTS {
            return all();
        }
        let bbox = |r: &std::ops::Range<usize>| {
            (
                self.regions.bounds(r.start).0,
                self.regions.bounds(r.end - 1).1,
            )
        };
        let meets = |(a0, a1): &(Corner, Corner), (b0, b1): &(Corner, Corner)| {
            (0..a0.len()).all(|k| a0[k] < b1[k] && b0[k] < a1[k])
        };
        let mut cells = Vec::new();
        for (b, block) in self.grids.iter().enumerate() {
            let others = outside.iter().map(|&i| self.regions.bounds(i)).chain(
                ranges
                    .iter()
                    .enumerate()
                    .filter(|&(c, _)| c != b)
                    .map(|(_, r)| bbox(r)),
            );
            for other in others {
                if meets(&bbox(&ranges[b]), &other) {
                    self.cells_meeting(block, (&other.0, &other.1), &mut cells);
                }
            }
        }
        cells.sort_unstable();
        cells.dedup();
        outside.extend(cells);
        outside.sort_unstable();
        outside
    }

    /// Pushes the cells of `block` whose open box meets the open box
    /// `lo .. hi`: per axis, a range of indices found by bisection on the
    /// cells' own corners.
    fn cells_meeting(&self, block: &GridBlock, (lo, hi): (&[f64], &[f64]), out: &mut Vec<usize>) {
        let first = block.first.0 as usize;
        let mut ranges = Vec::with_capacity(block.counts.len());
        for (k, &count) in block.counts.iter().enumerate() {
            let cell = |i: usize| self.regions.bounds(first + i * block.stride(k));
            let from = bisect(count, |i| cell(i).1[k] <= lo[k]);
            let to = bisect(count, |i| cell(i).0[k] < hi[k]);
            if from >= to {
                return;
            }
            ranges.push(from..to);
        }
        let mut idx: Vec<usize> = ranges.iter().map(|r| r.start).collect();
        loop {
            out.push(
                first
                    + (0..idx.len())
                        .map(|k| idx[k] * block.stride(k))
                        .sum::<usize>(),
            );
            let mut k = idx.len();
            loop {
                if k == 0 {
                    return;
                }
                k -= 1;
                idx[k] += 1;
                if idx[k] < ranges[k].end {
                    break;
                }
                idx[k] = ranges[k].start;
            }
        }
    }

    // ----- fields ---------------------------------------------------------
}
