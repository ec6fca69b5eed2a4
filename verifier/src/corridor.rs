//! The corridor check: the nominal closed loop of a transition stays in its source and target regions.

use super::*;

/// How far inside `π_s ∪ π_g` a floating-point run of the nominal loop
/// must stay at every sample for the corridor check to take it as proof.
pub const FLOAT_CLEARANCE: f64 = 1e-6;
/// Pieces per sample of the floating-point run of the corridor check.
const FLOAT_PIECES: usize = 16;

/// What a floating-point run of the nominal loop's continuous path gave.
#[derive(Debug, PartialEq)]
pub(crate) enum FloatRun {
    /// Every piece's enclosure (the box spanned by its ends, grown by how
    /// far the path may stray from its chord and by `FLOAT_CLEARANCE`)
    /// lies in `a ∪ b`.
    Stays,
    /// A state between samples, `(sample, τ, x)`, is `FLOAT_CLEARANCE`
    /// outside both regions.
    LeavesBetween(usize, f64, Vec<f64>),
    /// Neither: the path comes too close to the boundary to tell.
    Close,
}

/// Runs the nominal loop from `start` for `steps` samples in floating
/// point and follows its continuous path.
pub(crate) fn float_run(
    lp: &Loop,
    a: &Bx,
    b: &Bx,
    goal: &[f64],
    start: &[f64],
    steps: usize,
) -> FloatRun {
    let zero = vec![0.0; lp.m()];
    let mut x = start.to_vec();
    let mut verdict = FloatRun::Stays;
    for t in 0..steps {
        let u = lp.input_f64(&x, goal, &zero);
        let mut from = x.clone();
        for (tau, p) in lp.path_f64(&x, goal, &zero) {
            let out = a.depth(&p).max(b.depth(&p)) < -FLOAT_CLEARANCE;
            if out && tau < lp.dt {
                return FloatRun::LeavesBetween(t, tau, p);
            }
            let g = lp.growth * lp.speed_f64(&from, &u) + FLOAT_CLEARANCE;
            let lo: Vec<f64> = from.iter().zip(&p).map(|(s, t)| s.min(*t) - g).collect();
            let hi: Vec<f64> = from.iter().zip(&p).map(|(s, t)| s.max(*t) + g).collect();
            if !box_in_union(&lo, &hi, a, b) {
                verdict = FloatRun::Close;
            }
            from = p;
        }
        x = from;
    }
    verdict
}

/// Whether the closed box `[lo, hi]` lies in `a ∪ b`: every piece of it
/// outside `a` lies in `b`.
pub(crate) fn box_in_union(lo: &[f64], hi: &[f64], a: &Bx, b: &Bx) -> bool {
    let inside_b = |l: &[f64], h: &[f64]| (0..l.len()).all(|i| l[i] >= b.lo[i] && h[i] <= b.hi[i]);
    let (mut l, mut h) = (lo.to_vec(), hi.to_vec());
    for i in 0..l.len() {
        if l[i] < a.lo[i] {
            let mut ph = h.clone();
            ph[i] = ph[i].min(a.lo[i]);
            if !inside_b(&l, &ph) {
                return false;
            }
            l[i] = a.lo[i];
        }
        if h[i] > a.hi[i] {
            let mut pl = l.clone();
            pl[i] = pl[i].max(a.hi[i]);
            if !inside_b(&pl, &h) {
                return false;
            }
            h[i] = a.hi[i];
        }
        if l[i] > h[i] {
            // What is left is outside `a` and was in the pieces above.
            return true;
        }
    }
    true
}

pub(crate) fn corridor_check(
    c: &Agentctx<'_>,
    wts: &Wts,
    from: RegionId,
    to: RegionId,
    solver: &dyn Solver,
    shapes: Option<&crate::shapes::Proved>,
) -> Status {
    let m = c.m;
    let Some(tr) = wts.outgoing(from).find(|t| t.to == to) else {
        return Status::Unknown("not a WTS transition".into(), None);
    };
    // A translate of a corridor proved before is proved by it.
    let samples = (tr.duration / c.lp.dt).ceil();
    let shape = (shapes.is_some() && samples.is_finite() && samples <= MAX_CORRIDOR_STEPS as f64)
        .then(|| {
            let goal: Vec<f64> = center(m, to).iter().copied().collect();
            let start: Vec<f64> = center(m, from).iter().copied().collect();
            let boxes = (&bx(m, from), &bx(m, to));
            crate::shapes::corridor_key(&c.lp, boxes, &goal, &start, samples as usize)
        })
        .flatten();
    if shapes.is_some_and(|p| p.known(shape.as_ref())) {
        return Status::Proved;
    }
    let status = corridor_solve(c, tr.duration, from, to, solver);
    if let (Status::Proved, Some(p)) = (&status, shapes) {
        p.insert(shape);
    }
    status
}

/// [`corridor_check`] of a transition taking `duration`, solved.
fn corridor_solve(
    c: &Agentctx<'_>,
    duration: f64,
    from: RegionId,
    to: RegionId,
    solver: &dyn Solver,
) -> Status {
    let m = c.m;
    let samples = (duration / c.lp.dt).ceil();
    if !(samples.is_finite() && samples <= MAX_CORRIDOR_STEPS as f64) {
        return Status::Unknown(
            format!(
                "the transition takes {} samples at dt = {} (at most {MAX_CORRIDOR_STEPS})",
                samples, c.lp.dt
            ),
            None,
        );
    }
    let steps = (samples as usize).max(1);
    let (a, b) = (bx(m, from), bx(m, to));
    let goal: Vec<f64> = center(m, to).iter().copied().collect();
    let start: Vec<f64> = center(m, from).iter().copied().collect();
    let title = format!(
        "missionc verify: the nominal closed loop keeps {} and {} invariant",
        a.name, b.name
    );
    // Before its hub the runtime heads for `c_s` from wherever it entered
    // `π_s` (or was pushed to): one step at a time, `π_s ∪ π_g` must keep
    // it.
    let hub_title = format!(
        "missionc verify: before the hub of {}, the nominal closed loop keeps {} and {}",
        a.name, a.name, b.name
    );
    let (p, xv) = encode::corridor_step(
        &c.lp,
        (&a, &b),
        &goal,
        encode::Phase::Hub(&start),
        &hub_title,
    );
    match solver.solve(&p) {
        Answer::Unsat => {}
        Answer::Sat(values) => {
            let x: Vec<f64> = xv.iter().map(|v| values[v.0]).collect();
            return Status::Unknown(
                format!(
                    "before the hub of {}, the nominal step towards its centre from x = {:?} leaves {} and {} (the runtime holds the agent there)",
                    a.name, x, a.name, b.name
                ),
                None,
            );
        }
        Answer::Unknown(why) => return Status::Unknown(why, None),
    }
    // Past the hub: follow the closed loop from the centre, cheaply first: a
    // floating-point run whose continuous path stays at least
    // `FLOAT_CLEARANCE` inside the two regions proves it (the closed loop
    // contracts, so rounding errors stay many orders of magnitude below
    // that). In floating point the path is cheap to follow finely.
    let fine = c.lp.refined(c.lp.pieces().max(FLOAT_PIECES));
    let between = match float_run(&fine, &a, &b, &goal, &start, steps) {
        FloatRun::Stays => return Status::Proved,
        FloatRun::LeavesBetween(sample, tau, x) => Some((sample, tau, x)),
        FloatRun::Close => None,
    };
    // Else invariance of the two regions, and failing that the exact
    // encoding decides at the samples.
    let (p, _) = encode::corridor_step(&c.lp, (&a, &b), &goal, encode::Phase::Goal, &title);
    match solver.solve(&p) {
        Answer::Unsat => return Status::Proved,
        Answer::Sat(_) => {}
        Answer::Unknown(why) => return Status::Unknown(why, None),
    }
    let title = format!(
        "missionc verify: the nominal closed loop {} -> {} stays in both regions ({steps} samples)",
        a.name, b.name
    );
    let (p, xs) = encode::corridor(&c.lp, &a, &b, &goal, &start, steps, &title);
    match solver.solve(&p) {
        // The samples stay; the path between them decides.
        Answer::Unsat => match between {
            Some((sample, tau, x)) => {
                let region = locate(m, &DVector::from_vec(x.clone()))
                    .map(|r| m.regions.get(r.0 as usize).name.to_string());
                Status::Leaves {
                    sample,
                    t: sample as f64 * c.lp.dt + tau,
                    x,
                    region,
                }
            }
            None => Status::Unknown(
                format!(
                    "the samples stay in {} and {}, but the path between them comes within {FLOAT_CLEARANCE:e} of their boundary",
                    a.name, b.name
                ),
                None,
            ),
        },
        Answer::Unknown(why) => Status::Unknown(why, None),
        Answer::Sat(values) => {
            let (t, x) = xs
                .iter()
                .enumerate()
                .map(|(t, vs)| (t, vs.iter().map(|v| values[v.0]).collect::<Vec<f64>>()))
                .find(|(_, x)| !a.contains(x, 0.0) && !b.contains(x, 0.0))
                .unwrap_or((0, start.clone()));
            let region = locate(m, &DVector::from_vec(x.clone()))
                .map(|r| m.regions.get(r.0 as usize).name.to_string());
            Status::Leaves {
                sample: t,
                t: t as f64 * c.lp.dt,
                x,
                region,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bx(lo: [f64; 2], hi: [f64; 2]) -> Bx {
        Bx {
            name: String::new(),
            lo: lo.to_vec(),
            hi: hi.to_vec(),
            outside: false,
        }
    }

    #[test]
    fn a_box_in_the_union_of_two_agrees_with_a_grid_of_its_points() {
        // An L of two boxes; candidate boxes on a 1/8 grid, compared with
        // testing every point of a 1/16 grid inside them.
        let (a, b) = (bx([0.0, 0.0], [1.0, 1.0]), bx([1.0, 0.5], [2.0, 1.5]));
        let in_union = |p: &[f64]| a.contains(p, 0.0) || b.contains(p, 0.0);
        let grid: Vec<f64> = (-2..=18).map(|k| k as f64 / 8.0).collect();
        let mut seen = [0, 0];
        for &x0 in &grid {
            for &x1 in grid.iter().filter(|&&v| v >= x0) {
                for &y0 in &grid {
                    for &y1 in grid.iter().filter(|&&v| v >= y0).take(5) {
                        let want = (0..=16).all(|i| {
                            (0..=16).all(|j| {
                                let p = [
                                    x0 + (x1 - x0) * i as f64 / 16.0,
                                    y0 + (y1 - y0) * j as f64 / 16.0,
                                ];
                                in_union(&p)
                            })
                        });
                        let got = box_in_union(&[x0, y0], &[x1, y1], &a, &b);
                        assert_eq!(got, want, "[{x0}, {y0}] .. [{x1}, {y1}]");
                        seen[got as usize] += 1;
                    }
                }
            }
        }
        assert!(seen[0] > 100 && seen[1] > 100, "{seen:?}");
    }
}
