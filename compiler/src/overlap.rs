//! Overlap detection between boxes by a sweep along axis 0.
//!
//! Boxes are sorted by their lower end on axis 0; a box is *active* while the
//! sweep position is inside its axis-0 extent. Two boxes overlap iff their
//! open extents intersect on every axis. In one and two dimensions the
//! active, pairwise non-overlapping boxes all contain the sweep line, so they
//! are disjoint on axis 1 and sorted by their lower end there: the only
//! candidate for a new box is its predecessor on axis 1 (a `BTreeMap`
//! lookup), which makes the sweep O(n log n). A box found to overlap is
//! reported and not inserted, keeping that invariant. In three or more
//! dimensions the active boxes are kept by their lower end on axis 1 and only
//! those starting within the largest axis-1 extent below the new box are
//! tested: for grid-like partitions a few rows of the slab, not all of it.

use std::cmp::Ordering;
use std::collections::{BTreeMap, BinaryHeap};

/// Total order on finite floats, for keys.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Key(f64);
impl Eq for Key {}
impl PartialOrd for Key {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Key {
    fn cmp(&self, other: &Self) -> Ordering {
        self.0.total_cmp(&other.0)
    }
}

fn overlaps(a_min: &[f64], a_max: &[f64], b_min: &[f64], b_max: &[f64]) -> bool {
    (0..a_min.len()).all(|k| a_min[k] < b_max[k] && b_min[k] < a_max[k])
}

/// Pairs `(earlier, later)` of overlapping boxes (indices into the slices),
/// at most `limit` of them. All boxes have the same dimension ≥ 1 and
/// finite, positive extents.
pub fn find_overlaps(mins: &[&[f64]], maxs: &[&[f64]], limit: usize) -> Vec<(usize, usize)> {
    let n = mins.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| mins[i][0].total_cmp(&mins[j][0]).then(i.cmp(&j)));
    let dim = mins.first().map_or(0, |m| m.len());
    let mut found = Vec::new();
    // Expiry queue: (−max0, index), so the smallest max0 pops first.
    let mut expiry: BinaryHeap<(std::cmp::Reverse<Key>, usize)> = BinaryHeap::new();
    let mut by_axis1: BTreeMap<Key, usize> = BTreeMap::new();
    // dim != 2: active boxes by lower end on axis 1 (axis 0 when dim == 1).
    let axis = if dim >= 3 { 1 } else { 0 };
    let reach = (0..n)
        .map(|i| maxs[i][axis] - mins[i][axis])
        .fold(0.0, f64::max);
    let mut active: BTreeMap<Key, Vec<usize>> = BTreeMap::new();
    for &i in &order {
        let x = mins[i][0];
        while let Some(&(std::cmp::Reverse(Key(m)), j)) = expiry.peek() {
            if m > x {
                break;
            }
            expiry.pop();
            if dim == 2 {
                by_axis1.remove(&Key(mins[j][1]));
            } else if let Some(v) = active.get_mut(&Key(mins[j][axis])) {
                v.retain(|&k| k != j);
                if v.is_empty() {
                    active.remove(&Key(mins[j][axis]));
                }
            }
        }
        let hit = if dim == 2 {
            by_axis1
                .range(..Key(maxs[i][1]))
                .next_back()
                .map(|(_, &j)| j)
                .filter(|&j| overlaps(mins[i], maxs[i], mins[j], maxs[j]))
        } else {
            active
                .range(Key(mins[i][axis] - reach)..Key(maxs[i][axis]))
                .flat_map(|(_, v)| v.iter().copied())
                .find(|&j| overlaps(mins[i], maxs[i], mins[j], maxs[j]))
        };
        match hit {
            Some(j) => {
                found.push((i.min(j), i.max(j)));
                if found.len() >= limit {
                    break;
                }
            }
            None => {
                expiry.push((std::cmp::Reverse(Key(maxs[i][0])), i));
                if dim == 2 {
                    by_axis1.insert(Key(mins[i][1]), i);
                } else {
                    active.entry(Key(mins[i][axis])).or_default().push(i);
                }
            }
        }
    }
    found.sort_unstable();
    found
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn brute(mins: &[&[f64]], maxs: &[&[f64]]) -> bool {
        (0..mins.len()).any(|i| (0..i).any(|j| overlaps(mins[i], maxs[i], mins[j], maxs[j])))
    }

    #[test]
    fn grid_has_no_overlap_and_a_shifted_box_has() {
        let mut mins = Vec::new();
        let mut maxs = Vec::new();
        for i in 0..20 {
            for j in 0..20 {
                mins.push(vec![i as f64, j as f64]);
                maxs.push(vec![i as f64 + 1.0, j as f64 + 1.0]);
            }
        }
        let m: Vec<&[f64]> = mins.iter().map(|v| v.as_slice()).collect();
        let x: Vec<&[f64]> = maxs.iter().map(|v| v.as_slice()).collect();
        assert!(find_overlaps(&m, &x, 10).is_empty());
        let extra_min = [3.5, 4.5];
        let extra_max = [4.5, 5.5];
        let mut m2 = m.clone();
        let mut x2 = x.clone();
        m2.push(&extra_min);
        x2.push(&extra_max);
        let found = find_overlaps(&m2, &x2, 10);
        assert!(found.iter().any(|&(_, b)| b == 400), "{found:?}");
    }

    proptest! {
        // The sweep finds an overlap exactly when brute force does.
        #[test]
        fn sweep_agrees_with_brute_force(
            boxes in prop::collection::vec((0u8..6, 0u8..6, 1u8..4, 1u8..4, 0u8..3, 1u8..3), 1..12),
            three in any::<bool>(),
        ) {
            let dim = if three { 3 } else { 2 };
            let mins: Vec<Vec<f64>> = boxes.iter().map(|b| {
                let mut v = vec![b.0 as f64, b.1 as f64];
                if dim == 3 { v.push(b.4 as f64); }
                v
            }).collect();
            let maxs: Vec<Vec<f64>> = boxes.iter().map(|b| {
                let mut v = vec![(b.0 + b.2) as f64, (b.1 + b.3) as f64];
                if dim == 3 { v.push((b.4 + b.5) as f64); }
                v
            }).collect();
            let m: Vec<&[f64]> = mins.iter().map(|v| v.as_slice()).collect();
            let x: Vec<&[f64]> = maxs.iter().map(|v| v.as_slice()).collect();
            prop_assert_eq!(!find_overlaps(&m, &x, usize::MAX).is_empty(), brute(&m, &x));
        }
    }
}
