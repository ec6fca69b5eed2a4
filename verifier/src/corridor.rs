//! The corridor check: the nominal closed loop of a transition stays in its source and target regions.

use super::*;

/// How far inside `π_s ∪ π_g` a floating-point run of the nominal loop
/// must stay at every sample for the corridor check to take it as proof.
pub const FLOAT_CLEARANCE: f64 = 1e-6;

/// The smallest depth (∞-norm) inside `a ∪ b` over `steps` samples of the
/// nominal loop from `start` (negative once a sample is outside both).
pub(crate) fn float_run_clearance(
    lp: &Loop,
    a: &Bx,
    b: &Bx,
    goal: &[f64],
    start: &[f64],
    steps: usize,
) -> f64 {
    let zero = vec![0.0; lp.m()];
    let mut x = start.to_vec();
    let mut least = f64::INFINITY;
    for _ in 0..=steps {
        least = least.min(a.depth(&x).max(b.depth(&x)));
        x = lp.step_f64(&x, goal, &zero);
    }
    least
}

pub(crate) fn corridor_check(
    c: &Agentctx<'_>,
    wts: &Wts,
    from: RegionId,
    to: RegionId,
    solver: &dyn Solver,
) -> Status {
    let m = c.m;
    let Some(tr) = wts.outgoing(from).iter().find(|t| t.to == to) else {
        return Status::Unknown("not a WTS transition".into(), None);
    };
    let samples = (tr.duration / c.lp.dt).ceil();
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
    match solver.solve(&encode::corridor_step(&c.lp, &a, &b, &goal, &title)) {
        Answer::Unsat => return Status::Proved,
        Answer::Sat(_) => {}
        Answer::Unknown(why) => return Status::Unknown(why, None),
    }
    // Not invariant everywhere: follow the closed loop from the centre. A
    // floating-point run that stays at least `FLOAT_CLEARANCE` inside the
    // two regions at every sample proves it (the closed loop contracts, so
    // rounding errors stay many orders of magnitude below that); otherwise
    // the exact encoding decides.
    if float_run_clearance(&c.lp, &a, &b, &goal, &start, steps) > FLOAT_CLEARANCE {
        return Status::Proved;
    }
    let title = format!(
        "missionc verify: the nominal closed loop {} -> {} stays in both regions ({steps} samples)",
        a.name, b.name
    );
    let (p, xs) = encode::corridor(&c.lp, &a, &b, &goal, &start, steps, &title);
    match solver.solve(&p) {
        Answer::Unsat => Status::Proved,
        Answer::Unknown(why) => Status::Unknown(why, None),
        Answer::Sat(values) => {
            let (t, x) = xs
                .iter()
                .enumerate()
                .map(|(t, vs)| (t, vs.iter().map(|v| values[v.0]).collect::<Vec<f64>>()))
                .find(|(_, x)| !a.contains(x, 0.0) && !b.contains(x, 0.0))
                .unwrap_or((0, start.clone()));
            let region = locate(m, &DVector::from_vec(x.clone()))
                .map(|r| m.regions[r.0 as usize].name.clone());
            Status::Leaves {
                sample: t,
                t: t as f64 * c.lp.dt,
                x,
                region,
            }
        }
    }
}
