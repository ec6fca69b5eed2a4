//! The runtime's watch on the hard part (SEMANTICS.md §10): after every
//! step, the continuous path of the sample is followed (exactly, as a
//! chord, when `A = 0`; as sixteen chords of a finer hold otherwise) and
//! the run is broken when it enters a region the hard part forbids at that
//! time, leaves every region, or when a hard deadline passes.

use super::agent::Agent;
use super::{Broken, BrokenKind};
use missionc_compiler::model::{CheckedMission, RegionId};
use nalgebra::DVector;

/// Chords a sample is split into when `A ≠ 0`.
pub const WATCH_PIECES: usize = 16;

use missionc_diagnostics::limits::MAX_CHORD_REGIONS;

/// Points of a chord probed for regions past a stretch outside every
/// region (a region the chord meets only between two of them is missed).
const GAP_PROBES: usize = 16;

/// The parameter interval `[s0, s1] ⊆ [0, 1]` on which `p + s (q − p)` lies
/// in the box, if any.
fn chord_interval(lo: &[f64], hi: &[f64], p: &[f64], q: &[f64]) -> Option<(f64, f64)> {
    let (mut s0, mut s1) = (0.0_f64, 1.0_f64);
    for i in 0..p.len() {
        let d = q[i] - p[i];
        if d == 0.0 {
            if p[i] < lo[i] || p[i] > hi[i] {
                return None;
            }
            continue;
        }
        let (a, b) = ((lo[i] - p[i]) / d, (hi[i] - p[i]) / d);
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        s0 = s0.max(a);
        s1 = s1.min(b);
        if s0 > s1 {
            return None;
        }
    }
    Some((s0, s1))
}

/// What a chord meets: the regions other than `here` it passes through
/// (`likely` first, the region it heads for), each with the first
/// parameter inside it, and the first parameter found outside every
/// region, if any.
pub(crate) fn chord_meets(
    m: &CheckedMission,
    p: &[f64],
    q: &[f64],
    here: RegionId,
    likely: RegionId,
) -> (Vec<(RegionId, f64)>, Option<f64>) {
    let mut gaps: Vec<(f64, f64)> = vec![(0.0, 1.0)];
    let cut = |gaps: &mut Vec<(f64, f64)>, (a, b): (f64, f64)| {
        let mut out = Vec::with_capacity(gaps.len() + 1);
        for &(g0, g1) in gaps.iter() {
            if b < g0 || a > g1 {
                out.push((g0, g1));
                continue;
            }
            if a > g0 {
                out.push((g0, a));
            }
            if b < g1 {
                out.push((b, g1));
            }
        }
        // A gap of no length is a point two closed boxes share.
        out.retain(|(x, y)| y - x > 1e-12);
        *gaps = out;
    };
    let mut met = Vec::new();
    for r in [here, likely] {
        let (lo, hi) = m.regions.bounds(r.0 as usize);
        if let Some(iv) = chord_interval(&lo, &hi, p, q) {
            if r != here && !met.iter().any(|(x, _)| *x == r) {
                met.push((r, iv.0));
            }
            cut(&mut gaps, iv);
        }
    }
    let mut outside: Option<f64> = None;
    let mut tries = 0;
    while let Some(&(g0, g1)) = gaps.first() {
        tries += 1;
        if tries > MAX_CHORD_REGIONS {
            break;
        }
        // Probe just after the gap's start: the first point of the chord
        // no region found so far covers. Outside every region there, the
        // chord leaves at the gap's start (the regions are closed boxes);
        // inside one, that region's stretch is cut from the gaps.
        let s = g0 + (g1 - g0) * 1e-6;
        let x: Vec<f64> = p.iter().zip(q).map(|(a, b)| a + s * (b - a)).collect();
        match m.regions.locate(&x) {
            None => {
                outside = Some(outside.map_or(g0, |o: f64| o.min(g0)));
                // Regions further on in the gap, past the stretch outside:
                // probed at `GAP_PROBES` points, each found cut out with its
                // whole stretch; the rest of the gap is outside.
                gaps.remove(0);
                for k in 1..=GAP_PROBES {
                    let s = s + (g1 - s) * k as f64 / GAP_PROBES as f64;
                    let x: Vec<f64> = p.iter().zip(q).map(|(a, b)| a + s * (b - a)).collect();
                    if let Some(r) = m.regions.locate(&x) {
                        let (lo, hi) = m.regions.bounds(r.0 as usize);
                        if let Some(iv) = chord_interval(&lo, &hi, p, q) {
                            if !met.iter().any(|&(x, _)| x == r) {
                                met.push((r, iv.0));
                            }
                        }
                    }
                }
            }
            Some(r) => {
                let (lo, hi) = m.regions.bounds(r.0 as usize);
                let iv = chord_interval(&lo, &hi, p, q)
                    .filter(|&(a, b)| a <= s && s <= b)
                    .unwrap_or((g0, s));
                met.push((r, iv.0.max(g0)));
                cut(&mut gaps, iv);
            }
        }
    }
    met.sort_by(|a, b| a.1.total_cmp(&b.1));
    (met, outside)
}

/// The states along the sample from `x` under the held input `u`.
fn path(a: &Agent<'_>, x: &DVector<f64>, x1: &DVector<f64>, u: &DVector<f64>) -> Vec<Vec<f64>> {
    match &a.fine {
        None => vec![x.iter().copied().collect(), x1.iter().copied().collect()],
        Some(fine) => {
            let mut pts = vec![x.iter().copied().collect::<Vec<f64>>()];
            let mut y = x.clone();
            for _ in 0..WATCH_PIECES {
                y = fine.step(&y, u);
                pts.push(y.iter().copied().collect());
            }
            // The last point is the sample itself.
            if let Some(last) = pts.last_mut() {
                *last = x1.iter().copied().collect();
            }
            pts
        }
    }
}

/// Whether the step of agent `a` from `x` to `x1` under `u`, starting at
/// `t`, breaks its hard part, heading for `goal`.
pub(crate) fn watch(
    m: &CheckedMission,
    a: &Agent<'_>,
    t: f64,
    (x, x1, u): (&DVector<f64>, &DVector<f64>, &DVector<f64>),
    goal: RegionId,
) -> Option<Broken> {
    let dt = m.simulation.dt;
    let here = a.state.region;
    let transition = (here, goal);
    let forbidden = |r: RegionId, at: f64| r != here && a.breaks(m, r, at);
    let pts = path(a, x, x1, u);
    let pieces = pts.len() - 1;
    for j in 0..pieces {
        let (p, q) = (&pts[j], &pts[j + 1]);
        let t0 = t + dt * j as f64 / pieces as f64;
        let span = dt / pieces as f64;
        let (met, outside) = chord_meets(m, p, q, here, goal);
        let at = |s: f64| p.iter().zip(q).map(|(a, b)| a + s * (b - a)).collect();
        let entry = met
            .iter()
            .find(|&&(r, s)| forbidden(r, t0 + s * span))
            .copied();
        let first_out = outside
            .filter(|_| !m.agents[a.index].outside_allowed)
            .filter(|o| entry.is_none_or(|(_, s)| *o < s));
        if let Some(s) = first_out {
            return Some(Broken {
                t: t0 + s * span,
                kind: BrokenKind::Left,
                region: None,
                x: at(s),
                transition,
            });
        }
        if let Some((r, s)) = entry {
            return Some(Broken {
                t: t0 + s * span,
                kind: BrokenKind::Entered,
                region: Some(r),
                x: at(s),
                transition,
            });
        }
    }
    // Staying where it is past a hard bound.
    let t1 = t + dt;
    let stays = m.regions.contains(here.0 as usize, x1.as_slice());
    if stays && a.stay_breaks(m, t1) {
        return Some(Broken {
            t: t1,
            kind: BrokenKind::Deadline,
            region: Some(here),
            x: x1.iter().copied().collect(),
            transition,
        });
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_chord_interval_is_the_slab_intersection() {
        let (lo, hi) = ([1.0, 0.0], [2.0, 1.0]);
        let iv = chord_interval(&lo, &hi, &[0.0, 0.5], &[4.0, 0.5]).unwrap();
        assert!((iv.0 - 0.25).abs() < 1e-12 && (iv.1 - 0.5).abs() < 1e-12);
        assert_eq!(chord_interval(&lo, &hi, &[0.0, 2.0], &[4.0, 2.0]), None);
        // A chord that only touches a corner meets it in one point.
        let iv = chord_interval(&[0.0, 0.0], &[1.0, 1.0], &[0.0, 2.0], &[2.0, 0.0]).unwrap();
        assert!((iv.0 - 0.5).abs() < 1e-12 && (iv.1 - 0.5).abs() < 1e-12);
    }

    #[test]
    fn a_chord_leaves_every_region_where_it_crosses_their_edge() {
        // A row of four unit boxes; the chord runs right and down, and
        // crosses y = 0 (the row's lower edge) at s = y0 / (y0 - y1), in
        // the region it heads for as much as in the one it starts from.
        let text = "region a = box [0, 0] .. [1, 1];
            region b = box [1, 0] .. [2, 1];
            region c = box [2, 0] .. [3, 1];
            region d = box [3, 0] .. [4, 1];
            dynamics p { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 10; gain = 2; }
            agent r { dynamics p; start a; soft: F <= 10 d; }";
        let m = missionc_compiler::check(text).mission.unwrap();
        let (b, c) = (RegionId(1), RegionId(2));
        for (p, q) in [
            ([1.4, 0.0115], [1.53, -0.0146]),
            ([1.9, 0.3], [2.6, -0.4]),
            ([0.2, 0.9], [3.9, -0.1]),
        ] {
            let want = p[1] / (p[1] - q[1]);
            for likely in [b, c] {
                let here = m.regions.locate(&p).unwrap();
                let (_, out) = chord_meets(&m, &p, &q, here, likely);
                let out = out.unwrap();
                assert!((out - want).abs() < 1e-5, "{p:?} -> {q:?}: {out} vs {want}");
            }
        }
        // A chord that leaves the row and comes back into it meets the
        // region it comes back into, from where it enters it.
        let (met, out) = chord_meets(&m, &[0.5, 0.5], &[3.5, -0.5], RegionId(0), b);
        assert!((out.unwrap() - 0.5).abs() < 1e-5);
        let (met2, _) = chord_meets(&m, &[0.5, 0.5], &[3.5, 1.5], RegionId(0), b);
        assert!(met.iter().any(|&(r, _)| r == b) && met2.iter().any(|&(r, _)| r == b));
        let text2 = "region a = box [0, 0] .. [1, 1];
            region e = box [2, -1] .. [3, 0];
            region b = box [1, 0] .. [2, 1];
            region c = box [2, 0] .. [3, 1];
            dynamics p { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 10; gain = 2; }
            agent r { dynamics p; start a; soft: F <= 10 e; }";
        let m2 = missionc_compiler::check(text2).mission.unwrap();
        // From a, out through y = 0 at s = 1/3, into e at x = 2 (s = 2/3).
        let (met, out) = chord_meets(&m2, &[0.5, 0.25], &[2.75, -0.5], RegionId(0), RegionId(0));
        assert!((out.unwrap() - 1.0 / 3.0).abs() < 1e-5, "{out:?}");
        let e = met.iter().find(|&&(r, _)| r == RegionId(1)).unwrap();
        assert!((e.1 - 2.0 / 3.0).abs() < 1e-9, "{met:?}");
        // A chord inside the row never leaves it.
        let (_, out) = chord_meets(&m, &[0.5, 0.5], &[3.5, 0.1], RegionId(0), b);
        assert_eq!(out, None);
    }
}
