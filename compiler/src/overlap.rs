//! Overlap detection between boxes.
//!
//! In one and two dimensions, a sweep along axis 0: boxes are sorted by
//! their lower end on axis 0; a box is *active* while the sweep position is
//! inside its axis-0 extent. Two boxes overlap iff their open extents
//! intersect on every axis. The active, pairwise non-overlapping boxes all
//! contain the sweep line, so they are disjoint on axis 1 and sorted by
//! their lower end there: the only candidate for a new box is its
//! predecessor on axis 1 (a `BTreeMap` lookup), which makes the sweep
//! O(n log n). A box found to overlap is reported and not inserted, keeping
//! that invariant.
//!
//! In three or more dimensions a sweep's active set can be most of the
//! boxes (a 16-dimensional grid of two cells per axis, a 2×2×N one), so the
//! boxes are split instead, like a k-d tree: at each node the axis and
//! plane (a median lower end) with the fewest boxes straddling it; those
//! are tested against the node's others, and each side is searched on its
//! own. A grid or any partition along planes has no straddlers, which makes
//! it O(d n log n).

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
    if mins.first().is_some_and(|m| m.len() >= 3) {
        let mut found = split_search(mins, maxs, limit);
        found.sort_unstable();
        found.dedup();
        return found;
    }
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

/// Nodes at most this large are tested pair by pair.
const LEAF: usize = 16;

/// The overlapping pairs of boxes by splitting (three or more dimensions).
fn split_search(mins: &[&[f64]], maxs: &[&[f64]], limit: usize) -> Vec<(usize, usize)> {
    let axes: Vec<usize> = (0..mins.first().map_or(0, |m| m.len())).collect();
    split_pairs(
        mins,
        maxs,
        &axes,
        (0..mins.len()).collect(),
        &|_, _| true,
        limit,
    )
}

/// Pairs `(a, b)`, `a` from `below` and `b` from `above`, whose open
/// extents intersect on every axis but `skip`: for boxes on the two sides
/// of one hyperplane of axis `skip`, those that share a piece of facet.
pub fn facet_matches(
    mins: &[&[f64]],
    maxs: &[&[f64]],
    skip: usize,
    below: &[usize],
    above: &[usize],
) -> Vec<(usize, usize)> {
    let dim = mins.first().map_or(0, |m| m.len());
    let axes: Vec<usize> = (0..dim).filter(|&q| q != skip).collect();
    let is_below: std::collections::HashSet<usize> = below.iter().copied().collect();
    let ids: Vec<usize> = below.iter().chain(above).copied().collect();
    let across = |i: usize, j: usize| is_below.contains(&i) != is_below.contains(&j);
    let mut out: Vec<(usize, usize)> = split_pairs(mins, maxs, &axes, ids, &across, usize::MAX)
        .into_iter()
        .map(|(i, j)| {
            if is_below.contains(&i) {
                (i, j)
            } else {
                (j, i)
            }
        })
        .collect();
    out.sort_unstable();
    out
}

/// The pairs of `ids` that `wanted` admits whose open extents intersect on
/// every axis of `axes`, at most `limit` of them (each pair once).
fn split_pairs(
    mins: &[&[f64]],
    maxs: &[&[f64]],
    axes: &[usize],
    ids: Vec<usize>,
    wanted: &dyn Fn(usize, usize) -> bool,
    limit: usize,
) -> Vec<(usize, usize)> {
    let mut found = Vec::new();
    let test = |i: usize, j: usize, found: &mut Vec<(usize, usize)>| {
        let meet = axes
            .iter()
            .all(|&q| mins[i][q] < maxs[j][q] && mins[j][q] < maxs[i][q]);
        if meet && wanted(i, j) {
            found.push((i.min(j), i.max(j)));
        }
    };
    let mut stack: Vec<Vec<usize>> = vec![ids];
    let (mut lows, mut highs): (Vec<f64>, Vec<f64>) = (Vec::new(), Vec::new());
    while let Some(ids) = stack.pop() {
        if found.len() >= limit {
            break;
        }
        // The best plane by the work it leaves: each straddler is tested
        // against the whole node, and the larger side is searched again.
        // Candidates per axis: the quartiles of the lower ends, the lower
        // end just above each, and the median upper end (planes near the
        // middle, so the sides shrink geometrically).
        let mut best: Option<(usize, usize, f64)> = None;
        let n = ids.len();
        'axes: for &axis in axes.iter().filter(|_| n > LEAF) {
            lows.clear();
            lows.extend(ids.iter().map(|&i| mins[i][axis]));
            let lowest = lows.iter().copied().fold(f64::INFINITY, f64::min);
            let highest = lows.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            if lowest >= highest {
                continue; // one lower end: no plane separates
            }
            for pick in 0..7 {
                let v = match pick {
                    // The quartiles of the lower ends, each followed by the
                    // lower end just above it, then the median upper end.
                    0 | 2 | 4 => {
                        let q = [2, 1, 3][pick / 2];
                        let k = (n * q / 4).min(n - 1);
                        *lows.select_nth_unstable_by(k, f64::total_cmp).1
                    }
                    1 | 3 | 5 => {
                        let q = [2, 1, 3][pick / 2];
                        let k = (n * q / 4).min(n - 1);
                        let at = *lows.select_nth_unstable_by(k, f64::total_cmp).1;
                        match lows.iter().copied().filter(|&x| x > at).reduce(f64::min) {
                            Some(v) => v,
                            None => continue,
                        }
                    }
                    _ => {
                        highs.clear();
                        highs.extend(ids.iter().map(|&i| maxs[i][axis]));
                        *highs.select_nth_unstable_by(n / 2, f64::total_cmp).1
                    }
                };
                // Above the lowest lower end and at most the highest, so
                // neither side is everything (the box with the lowest is
                // below or straddles, the highest's above).
                if v <= lowest || v > highest {
                    continue;
                }
                let (mut straddle, mut below) = (0usize, 0usize);
                for &i in &ids {
                    if maxs[i][axis] <= v {
                        below += 1;
                    } else if mins[i][axis] < v {
                        straddle += 1;
                    }
                }
                let above = n - below - straddle;
                let work = straddle.saturating_mul(n) + below.max(above);
                if best.is_none_or(|(_, w, _)| work < w) {
                    best = Some((axis, work, v));
                }
                // A clean, even enough split needs no better one.
                if work <= n * 3 / 4 {
                    break 'axes;
                }
            }
        }
        let Some((axis, _, v)) = best else {
            // A leaf, or every box has the same lower corner.
            for (k, &i) in ids.iter().enumerate() {
                for &j in &ids[k + 1..] {
                    test(i, j, &mut found);
                    if found.len() >= limit {
                        return found;
                    }
                }
            }
            continue;
        };
        let (mut below, mut above, mut straddlers) = (Vec::new(), Vec::new(), Vec::new());
        for &i in &ids {
            if maxs[i][axis] <= v {
                below.push(i);
            } else if mins[i][axis] >= v {
                above.push(i);
            } else {
                straddlers.push(i);
            }
        }
        for (k, &i) in straddlers.iter().enumerate() {
            for &j in below.iter().chain(&above).chain(&straddlers[k + 1..]) {
                test(i, j, &mut found);
                if found.len() >= limit {
                    return found;
                }
            }
        }
        stack.push(below);
        stack.push(above);
    }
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

    #[test]
    fn grids_in_many_dimensions_have_no_overlap_and_one_extra_box_is_found() {
        for (dim, k) in [(3, 40usize), (6, 3), (16, 2)] {
            let cells = k.pow(dim as u32);
            let (mut mins, mut maxs) = (Vec::new(), Vec::new());
            for c in 0..cells {
                let (mut lo, mut hi, mut rest) = (Vec::new(), Vec::new(), c);
                for _ in 0..dim {
                    let i = (rest % k) as f64;
                    rest /= k;
                    lo.push(i);
                    hi.push(i + 1.0);
                }
                mins.push(lo);
                maxs.push(hi);
            }
            let m: Vec<&[f64]> = mins.iter().map(|v| v.as_slice()).collect();
            let x: Vec<&[f64]> = maxs.iter().map(|v| v.as_slice()).collect();
            assert!(find_overlaps(&m, &x, 10).is_empty(), "{dim}");
            // A unit box shifted by half a cell on every axis from the
            // origin cell overlaps exactly 2^dim cells.
            let lo = vec![0.5; dim];
            let hi = vec![1.5; dim];
            let (mut m2, mut x2) = (m.clone(), x.clone());
            m2.push(&lo);
            x2.push(&hi);
            let found = find_overlaps(&m2, &x2, usize::MAX);
            assert_eq!(found.len(), 1 << dim, "{dim}");
            assert!(found.iter().all(|&(_, b)| b == cells));
        }
    }

    proptest! {
        // The sweep finds an overlap exactly when brute force does.
        #[test]
        fn sweep_agrees_with_brute_force(
            boxes in prop::collection::vec((0u8..6, 0u8..6, 1u8..4, 1u8..4, prop::collection::vec((0u8..3, 1u8..3), 3)), 1..40),
            dim in 2usize..=5,
        ) {
            // Up to 40 boxes: past the pair-by-pair leaves of the split
            // search in three or more dimensions.
            let mins: Vec<Vec<f64>> = boxes.iter().map(|b| {
                let mut v = vec![b.0 as f64, b.1 as f64];
                v.extend(b.4.iter().take(dim - 2).map(|e| e.0 as f64));
                v
            }).collect();
            let maxs: Vec<Vec<f64>> = boxes.iter().map(|b| {
                let mut v = vec![(b.0 + b.2) as f64, (b.1 + b.3) as f64];
                v.extend(b.4.iter().take(dim - 2).map(|e| (e.0 + e.1) as f64));
                v
            }).collect();
            let m: Vec<&[f64]> = mins.iter().map(|v| v.as_slice()).collect();
            let x: Vec<&[f64]> = maxs.iter().map(|v| v.as_slice()).collect();
            let found = find_overlaps(&m, &x, usize::MAX);
            prop_assert_eq!(!found.is_empty(), brute(&m, &x));
            if dim >= 3 {
                // The split search reports every pair.
                let all: Vec<(usize, usize)> = (0..m.len())
                    .flat_map(|j| (0..j).map(move |i| (i, j)))
                    .filter(|&(i, j)| overlaps(m[i], x[i], m[j], x[j]))
                    .collect();
                let mut all = all;
                all.sort_unstable();
                prop_assert_eq!(found, all);
            }
        }
    }
}
