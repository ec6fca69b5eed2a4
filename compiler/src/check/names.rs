//! The one namespace of regions, cells and labels.
//!
//! Explicit names (boxes, labels) are hashed. The cells of a `grid` or
//! `map` item are not: their names are `prefix_i_j…`, so a block records
//! its prefix and counts and a cell name is resolved by arithmetic
//! ([`cell_splits`], [`cell_index`]), the way the language server does.
//! A 2000 × 2000 map is one entry, not four million strings.

use crate::model::{cell_index, cell_splits, Prop, RegionId};
use missionc_diagnostics::limits::MAX_DIMENSION;
use missionc_diagnostics::Span;
use rustc_hash::FxHashMap;

/// The cells of one grid or map item, named by arithmetic.
#[derive(Clone, Debug)]
struct CellNames {
    counts: Vec<usize>,
    first: RegionId,
    span: Span,
}

/// Regions, cells and labels by name.
#[derive(Clone, Debug, Default)]
pub(super) struct Names {
    explicit: FxHashMap<String, (Prop, Span)>,
    blocks: Vec<CellNames>,
    /// Block prefixes to their index in `blocks`.
    prefixes: FxHashMap<String, usize>,
}

impl Names {
    /// What `name` stands for and where it was declared.
    pub(super) fn get(&self, name: &str) -> Option<(Prop, Span)> {
        if let Some(&found) = self.explicit.get(name) {
            return Some(found);
        }
        self.cell(name)
    }

    fn cell(&self, name: &str) -> Option<(Prop, Span)> {
        if self.blocks.is_empty() {
            return None;
        }
        cell_splits(name, MAX_DIMENSION).find_map(|(prefix, indices)| {
            let b = &self.blocks[*self.prefixes.get(prefix)?];
            let i = cell_index(&b.counts, &indices)?;
            Some((Prop::Region(RegionId(b.first.0 + i as u32)), b.span))
        })
    }

    /// Whether `name` is declared.
    pub(super) fn contains(&self, name: &str) -> bool {
        self.get(name).is_some()
    }

    /// The explicit names (cells are left out of suggestions; the
    /// regions' own list has them).
    pub(super) fn explicit(&self) -> impl Iterator<Item = &str> {
        self.explicit.keys().map(String::as_str)
    }

    /// Declares an explicit name (the caller has checked it is free).
    pub(super) fn insert(&mut self, name: &str, prop: Prop, span: Span) {
        self.explicit.insert(name.to_string(), (prop, span));
    }

    /// Whether any name of the cells `prefix_…` of `counts` is already
    /// declared. Cells of another block with the same prefix and as many
    /// axes share `prefix_1_1…`.
    pub(super) fn any_cell_taken(&self, prefix: &str, counts: &[usize]) -> bool {
        let same = |&b: &usize| self.blocks[b].counts.len() == counts.len();
        self.prefixes.get(prefix).is_some_and(same)
            || self.explicit.keys().any(|name| {
                cell_splits(name, counts.len())
                    .any(|(p, indices)| p == prefix && cell_index(counts, &indices).is_some())
            })
    }

    /// Declares the cells `prefix_…` of `counts` as the regions from
    /// `first` on (the caller has checked that none is taken). A second
    /// block of the same prefix and another number of axes keeps the first
    /// one's entry: such cells never share a name.
    pub(super) fn insert_block(
        &mut self,
        prefix: &str,
        counts: Vec<usize>,
        first: RegionId,
        span: Span,
    ) {
        let at = self.blocks.len();
        self.blocks.push(CellNames {
            counts,
            first,
            span,
        });
        self.prefixes.entry(prefix.to_string()).or_insert(at);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn span(n: usize) -> Span {
        Span::new(n, n + 1)
    }

    #[test]
    fn cell_names_are_written_alike_short_and_long() {
        use crate::model::cell_name;
        assert_eq!(cell_name("g", [1, 22]), "g_1_22");
        assert_eq!(cell_name("m", [usize::MAX]), format!("m_{}", usize::MAX));
        for len in [0, 60, 70, 80, 95, 96, 200] {
            let prefix = "é".repeat(len / 2) + &"x".repeat(len % 2);
            let want = format!("{prefix}_7_123456_1");
            assert_eq!(cell_name(&prefix, [7, 123_456, 1]), want, "{len}");
        }
    }

    #[test]
    fn cells_resolve_by_arithmetic_and_clash_with_explicit_names() {
        let mut names = Names::default();
        names.insert("g_2_3", Prop::Region(RegionId(0)), span(1));
        assert!(names.any_cell_taken("g", &[4, 4]));
        assert!(!names.any_cell_taken("g", &[4, 2]));
        assert!(!names.any_cell_taken("g", &[4, 4, 4]));
        names.insert_block("h", vec![3, 4], RegionId(10), span(5));
        assert_eq!(
            names.get("h_1_1").map(|t| t.0),
            Some(Prop::Region(RegionId(10)))
        );
        assert_eq!(
            names.get("h_2_3").map(|t| t.0),
            Some(Prop::Region(RegionId(16)))
        );
        assert_eq!(
            names.get("h_3_4").map(|t| t.0),
            Some(Prop::Region(RegionId(21)))
        );
        for free in [
            "h_4_1", "h_0_1", "h_01_1", "h_1", "h_1_1_1", "h__1_1", "h_1_+1",
        ] {
            assert!(!names.contains(free), "{free}");
        }
        assert!(names.any_cell_taken("h", &[2, 2]));
        assert!(!names.any_cell_taken("h", &[2]));
    }
}
