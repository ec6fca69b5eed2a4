//! The space outside every region (SEMANTICS.md §11): near a box, the
//! parts of space no region covers, as boxes. Leaving the union of the
//! regions violates the hard part, so the verifier treats these boxes as
//! forbidden (eq. 6's `d_t` does not measure to them: κ alone does not keep
//! an agent inside the workspace; the shield does, at samples).

use missionc_compiler::model::CheckedMission;

/// An axis-aligned box `(lo, hi)`.
pub type Boxed = (Vec<f64>, Vec<f64>);

pub use missionc_diagnostics::limits::MAX_HOLE_PIECES;

/// Whether the open interiors of two boxes meet.
fn overlaps(a: &Boxed, lo: &[f64], hi: &[f64]) -> bool {
    (0..lo.len()).all(|i| a.0[i] < hi[i] && lo[i] < a.1[i])
}

/// `piece \ [lo, hi]` as at most `2n` boxes (closed; they meet the box only
/// on its boundary).
fn subtract(piece: &Boxed, lo: &[f64], hi: &[f64], out: &mut Vec<Boxed>) {
    let mut rest = piece.clone();
    for i in 0..lo.len() {
        if rest.0[i] < lo[i] {
            let mut below = rest.clone();
            below.1[i] = lo[i];
            out.push(below);
            rest.0[i] = lo[i];
        }
        if rest.1[i] > hi[i] {
            let mut above = rest.clone();
            above.0[i] = hi[i];
            out.push(above);
            rest.1[i] = hi[i];
        }
    }
}

/// The parts of the box `[lo, hi]` no box of `boxes` covers, as boxes whose
/// union is exactly that set's closure, or `None` past
/// [`MAX_HOLE_PIECES`] pieces. Larger boxes are subtracted first (fewer
/// pieces).
pub fn uncovered(lo: &[f64], hi: &[f64], boxes: &[Boxed]) -> Option<Vec<Boxed>> {
    let mut order: Vec<&Boxed> = boxes.iter().collect();
    let volume = |b: &Boxed| -> f64 {
        b.0.iter()
            .zip(&b.1)
            .map(|(l, h)| (h - l).max(0.0))
            .product()
    };
    order.sort_by(|a, b| volume(b).total_cmp(&volume(a)));
    let mut pieces: Vec<Boxed> = vec![(lo.to_vec(), hi.to_vec())];
    for b in order {
        let mut next = Vec::with_capacity(pieces.len());
        for p in &pieces {
            if overlaps(p, &b.0, &b.1) {
                subtract(p, &b.0, &b.1, &mut next);
            } else {
                next.push(p.clone());
            }
            if next.len() > MAX_HOLE_PIECES {
                return None;
            }
        }
        pieces = next;
        if pieces.is_empty() {
            break;
        }
    }
    // Pieces of no volume are boundaries the regions already close.
    pieces.retain(|p| (0..lo.len()).all(|i| p.0[i] < p.1[i]));
    Some(pieces)
}

/// The parts of `[lo − reach, hi + reach]` outside every region of the
/// mission, or `None` when they are too fragmented to list (the caller
/// then knows nothing and must say so).
pub fn holes_near(m: &CheckedMission, lo: &[f64], hi: &[f64], reach: f64) -> Option<Vec<Boxed>> {
    let glo: Vec<f64> = lo.iter().map(|v| v - reach).collect();
    let ghi: Vec<f64> = hi.iter().map(|v| v + reach).collect();
    let grown: Boxed = (glo.clone(), ghi.clone());
    let near: Vec<Boxed> = (0..m.regions.len())
        .map(|r| m.regions.bounds(r))
        .filter(|(a, b)| overlaps(&grown, a, b))
        .map(|(a, b)| (a.to_vec(), b.to_vec()))
        .collect();
    uncovered(&glo, &ghi, &near)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(bs: &[Boxed]) -> f64 {
        bs.iter()
            .map(|b| b.0.iter().zip(&b.1).map(|(l, h)| h - l).product::<f64>())
            .sum()
    }

    #[test]
    fn a_covered_box_has_no_holes_and_a_gap_is_found_exactly() {
        let a: Boxed = (vec![0.0, 0.0], vec![1.0, 1.0]);
        let b: Boxed = (vec![1.0, 0.0], vec![2.0, 1.0]);
        assert_eq!(
            uncovered(&[0.0, 0.0], &[2.0, 1.0], &[a.clone(), b.clone()]),
            Some(vec![])
        );
        // Grown by 0.5 all round: area 3 x 2 minus the two unit boxes.
        let holes = uncovered(&[-0.5, -0.5], &[2.5, 1.5], &[a, b]).unwrap();
        assert!((area(&holes) - 4.0).abs() < 1e-12, "{holes:?}");
        // Every hole's interior is outside both boxes: its centre is.
        for h in &holes {
            let c: Vec<f64> = (0..2).map(|i| (h.0[i] + h.1[i]) / 2.0).collect();
            let inside = |lo: &[f64], hi: &[f64]| (0..2).all(|i| c[i] >= lo[i] && c[i] <= hi[i]);
            assert!(!inside(&[0.0, 0.0], &[2.0, 1.0]), "{h:?}");
        }
    }

    #[test]
    fn a_hole_between_boxes_matches_a_brute_force_grid() {
        // An L of three unit boxes leaves the fourth quadrant open.
        let bs: Vec<Boxed> = vec![
            (vec![0.0, 0.0], vec![1.0, 1.0]),
            (vec![1.0, 0.0], vec![2.0, 1.0]),
            (vec![0.0, 1.0], vec![1.0, 2.0]),
        ];
        let holes = uncovered(&[0.0, 0.0], &[2.0, 2.0], &bs).unwrap();
        let n = 200;
        for i in 0..n {
            for j in 0..n {
                let p = [
                    (i as f64 + 0.5) / n as f64 * 2.0,
                    (j as f64 + 0.5) / n as f64 * 2.0,
                ];
                let in_any = |v: &[Boxed]| {
                    v.iter()
                        .any(|b| (0..2).all(|k| p[k] >= b.0[k] && p[k] <= b.1[k]))
                };
                assert_ne!(in_any(&bs), in_any(&holes), "{p:?}");
            }
        }
    }
}
