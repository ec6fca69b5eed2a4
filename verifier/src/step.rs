//! The κ-safety check of one sampled step: the counterexample, its replay with the runtime's κ, and its follow-ups (nominal-only, safe margin).

use super::*;

/// `u_h = w / κ` read back from a model (any `u_h` will do when `κ = 0`:
/// zero), clamped to the bound against rounding.
pub(crate) fn human_input(w: &[f64], kappa: f64, bound: f64) -> Vec<f64> {
    if kappa > 0.0 {
        w.iter().map(|x| (x / kappa).clamp(-bound, bound)).collect()
    } else {
        vec![0.0; w.len()]
    }
}

pub(crate) fn step_witness(s: &Step, values: &[f64], v: &encode::StepVars) -> StepWitness {
    let get = |vs: &[smt::Var]| vs.iter().map(|x| values[x.0]).collect::<Vec<f64>>();
    let kappa = values[v.kappa.0];
    let w = get(&v.w);
    let u_h = human_input(&w, kappa, s.human);
    let next = get(&v.next);
    // The box it is deepest in (a corner shared by two boxes names the one
    // it is strictly inside).
    let enters = Bx::deepest(&s.forbidden, &next, 1e-9)
        .map(|b| b.name.clone())
        .unwrap_or_default();
    StepWitness {
        x: get(&v.x),
        u_h,
        kappa,
        next,
        enters,
        reachable: None,
        bmc_steps: 0,
        run: Vec::new(),
        nominal_only: false,
        critical_distance: None,
        safe_margin: None,
        kappa_exact: false,
        replay: Replay::Pending,
    }
}

/// Replays the step of `w` with the runtime's κ (eq. 6, from `d_t` of the
/// witness's state to the forbidden boxes) and the sampled closed loop in
/// floating point: confirmed when `x⁺` lies in a forbidden box.
pub fn replay_step(s: &Step, w: &StepWitness) -> Replay {
    let lp = &s.lp;
    let d_t = s
        .forbidden
        .iter()
        .map(|b| missionc_runtime::mixed::box_gap(&b.lo, &b.hi, &w.x, &w.x))
        .fold(f64::INFINITY, f64::min);
    let kappa = missionc_runtime::mixed::kappa(d_t, s.margin, s.epsilon);
    let w_rt: Vec<f64> = w.u_h.iter().map(|u| kappa * u).collect();
    let next = lp.step_f64(&w.x, &s.goal, &w_rt);
    // Inside, not on a facet: on a facet the runtime keeps the agent in its
    // current region.
    match s.forbidden.iter().find(|b| b.contains(&next, -1e-10)) {
        Some(_) => Replay::Confirmed,
        None => Replay::Spurious(format!(
            "with the runtime's kappa = {kappa:.4} at d_t = {d_t:.6} (the encoding took {:.4}) the step ends at {} outside the forbidden set",
            w.kappa,
            next.iter()
                .map(|v| format!("{v:.6}"))
                .collect::<Vec<_>>()
                .join(", ")
        )),
    }
}

/// Rounds up to three significant digits.
pub(crate) fn round_up(x: f64) -> f64 {
    if x <= 0.0 || !x.is_finite() {
        return x.max(0.0);
    }
    let mag = 10f64.powf(x.log10().floor() - 2.0);
    ((x / mag).ceil() + 1.0) * mag
}

/// The κ-safety check of one step, with the follow-ups of a counterexample
/// (a deep one, the nominal-only test, the safe margin). Reachability is
/// the caller's.
pub(crate) fn kappa_check(s: &Step, title: &str, solver: &dyn Solver) -> Status {
    let (p, v, _) = encode::kappa_step(s, title, Target::Any, false);
    let first = match solver.solve(&p) {
        Answer::Unsat => return Status::Proved,
        Answer::Unknown(why) => return Status::Unknown(why, None),
        Answer::Sat(values) => step_witness(s, &values, &v),
    };
    // A counterexample that survives rounding: as deep into the box as it
    // goes, κ ∈ {0, 1} if possible (the runtime's κ is then the same).
    let entered = s.forbidden.iter().position(|b| b.name == first.enters);
    let mut best = first;
    if let Some(i) = entered {
        for binary in [true, false] {
            let (p, v, d) = encode::kappa_step(s, title, Target::Deep(i), binary);
            if let (Answer::Sat(values), Some(d)) = (solver.solve(&p), d) {
                if values[d.0] > 0.0 {
                    best = step_witness(s, &values, &v);
                    break;
                }
            }
        }
    }
    // Replay it with the runtime's κ; a witness in the band d_s < d_t <
    // d_s + ε (where the encoding lets κ be anything in [0, 1]) may not
    // replay: then look for one outside the band, where κ is exact, and
    // when there is none, the step is not decided rather than broken.
    best.replay = replay_step(s, &best);
    if best.replay != Replay::Confirmed {
        let (p, v, _) = encode::kappa_step(s, title, Target::Any, true);
        match solver.solve(&p) {
            Answer::Sat(values) => {
                let mut exact = step_witness(s, &values, &v);
                exact.replay = replay_step(s, &exact);
                if exact.replay == Replay::Confirmed {
                    best = exact;
                }
            }
            Answer::Unsat => {
                let Replay::Spurious(why) = best.replay.clone() else {
                    unreachable!("not confirmed")
                };
                return Status::Unknown(
                    format!(
                        "every counterexample of the encoding has d_t strictly between d_s and d_s + eps, where it over-approximates kappa, and this one does not replay: {why}"
                    ),
                    Some(Box::new(best)),
                );
            }
            Answer::Unknown(_) => {}
        }
    }
    let (p, _) = encode::nominal_step(s, title);
    best.nominal_only = matches!(solver.solve(&p), Answer::Sat(_));
    if !best.nominal_only {
        let (p, _, d) = encode::margin_problem(s, title);
        if let Answer::Sat(values) = solver.solve(&p) {
            let crit = values[d.0];
            best.critical_distance = Some(crit);
            let proposed = round_up(crit);
            let mut again = s.clone();
            again.margin = proposed;
            let (p, _, _) = encode::kappa_step(&again, title, Target::Any, false);
            if solver.solve(&p) == Answer::Unsat {
                best.safe_margin = Some(proposed);
            }
        }
    }
    Status::Step(Box::new(best))
}
