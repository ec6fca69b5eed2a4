//! The κ-safety check of one sampled step: the counterexample, its replay with the runtime's κ, and its follow-ups (nominal-only, safe margin).

use super::*;
use crate::smt::{Formula, Term};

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
    let x = get(&v.x);
    let before_hub = values[v.before_hub.0] > 0.5;
    let goal = s.target(before_hub);
    // The first state of the path inside a forbidden box, named after the
    // box it is deepest in (a corner shared by two boxes names the one it
    // is strictly inside); none when only the enclosure meets the set.
    let mut path = s.lp.path_f64(&x, goal, &w);
    let (mut w, mut kappa, mut u_h) = (w, kappa, u_h);
    let mut g = 1e-9;
    if s.shield {
        // What the shield lets through: without the human when `x⁺` would
        // be inside the forbidden set; entries are into interiors.
        g = -1e-10;
        if inside_any(&s.forbidden, &path[path.len() - 1].1) {
            w = vec![0.0; w.len()];
            (kappa, u_h) = (0.0, vec![0.0; u_h.len()]);
            path = s.lp.path_f64(&x, goal, &w);
        }
    }
    let next = path[path.len() - 1].1.clone();
    let entry = first_entry(&path, &s.forbidden, g);
    let (at, point, enters) = match entry {
        Some((at, point, b)) => (at, point, b.name.clone()),
        None => (s.lp.dt, next.clone(), String::new()),
    };
    StepWitness {
        x,
        u_h,
        kappa,
        next,
        enters,
        at,
        point,
        before_hub,
        reachable: None,
        bmc_steps: 0,
        bmc_pieces: 0,
        run: Vec::new(),
        nominal_only: false,
        critical_distance: None,
        safe_margin: None,
        kappa_exact: false,
        replay: Replay::Pending,
        runtime: None,
    }
}

/// The first `(τ, x(τ))` of a path within `g` of a box of `boxes`, with the
/// box it is deepest in.
pub(crate) fn first_entry<'a>(
    path: &[(f64, Vec<f64>)],
    boxes: &'a [Bx],
    g: f64,
) -> Option<(f64, Vec<f64>, &'a Bx)> {
    path.iter()
        .find_map(|(t, p)| Bx::deepest(boxes, p, g).map(|b| (*t, p.clone(), b)))
}

/// `d_t` at `x` (to the step's forbidden boxes) and the runtime's κ (eq. 6)
/// there.
fn runtime_kappa(s: &Step, x: &[f64]) -> (f64, f64) {
    let d_t = s
        .forbidden
        .iter()
        .filter(|b| !b.outside)
        .map(|b| missionc_runtime::mixed::box_gap(&b.lo, &b.hi, x, x))
        .fold(f64::INFINITY, f64::min);
    (
        d_t,
        missionc_runtime::mixed::kappa(d_t, s.margin, s.epsilon),
    )
}

/// The last step of a run, solved again from its state `w.x` with κ fixed
/// to the runtime's κ there (a number, so the problem stays linear) and the
/// same target: a step whose path is [`encode::BMC_DEPTH`] inside the
/// forbidden set, with `w`'s run (its last sample's input replaced), or
/// `None` when no human input breaks the step with that κ.
pub(crate) fn with_runtime_kappa(
    s: &Step,
    w: &StepWitness,
    title: &str,
    solver: &dyn Solver,
) -> Option<StepWitness> {
    let (_, kappa) = runtime_kappa(s, &w.x);
    let (mut p, v, _) = encode::kappa_step(
        s,
        &format!("{title}: the run's last step with the runtime's kappa"),
        Target::Point,
        false,
    );
    p.assert(
        "x is the run's last state",
        Formula::and(
            v.x.iter()
                .zip(&w.x)
                .map(|(&x, &c)| Term::var(x).eq(Term::num(c))),
        ),
    );
    p.assert(
        "kappa is the runtime's there",
        Term::var(v.kappa).eq(Term::num(kappa)),
    );
    let hub = Formula::Bool(v.before_hub);
    p.assert(
        "the run's target",
        if w.before_hub { hub } else { hub.not() },
    );
    let Answer::Sat(values) = solver.solve(&p) else {
        return None;
    };
    let mut fixed = step_witness(s, &values, &v);
    fixed.x = w.x.clone();
    fixed.reachable = w.reachable;
    fixed.bmc_steps = w.bmc_steps;
    fixed.bmc_pieces = w.bmc_pieces;
    fixed.kappa_exact = true;
    fixed.critical_distance = w.critical_distance;
    fixed.safe_margin = w.safe_margin;
    fixed.run = w.run.clone();
    if let Some(last) = fixed.run.last_mut() {
        last.u_h = fixed.u_h.clone();
        last.kappa = fixed.kappa;
    }
    Some(fixed)
}

/// Replays the step of `w` with the runtime's κ (eq. 6, from `d_t` of the
/// witness's state to the forbidden boxes) and the sampled closed loop in
/// floating point: confirmed when a state of the path (a sub-sample or
/// `x⁺`) lies inside a forbidden box.
pub fn replay_step(s: &Step, w: &StepWitness) -> Replay {
    let lp = &s.lp;
    let (d_t, kappa) = runtime_kappa(s, &w.x);
    let w_rt: Vec<f64> = w.u_h.iter().map(|u| kappa * u).collect();
    let goal = s.target(w.before_hub);
    let mut path = lp.path_f64(&w.x, goal, &w_rt);
    if s.shield && inside_any(&s.forbidden, &path[path.len() - 1].1) {
        // The shield drops the human's input, and holds the agent if even
        // the nominal step would end inside.
        path = lp.path_f64(&w.x, goal, &vec![0.0; w_rt.len()]);
        if inside_any(&s.forbidden, &path[path.len() - 1].1) {
            return Replay::Spurious(
                "the shield holds the agent: even the nominal step would end inside the forbidden set"
                    .into(),
            );
        }
    }
    // Inside, not on a facet: on a facet the runtime keeps the agent in its
    // current region.
    let inside = path
        .iter()
        .any(|(_, p)| s.forbidden.iter().any(|b| b.contains(p, -1e-10)));
    if inside {
        return Replay::Confirmed;
    }
    let next = &path[path.len() - 1].1;
    Replay::Spurious(format!(
        "with the runtime's kappa = {kappa:.4} at d_t = {d_t:.6} (the encoding took {:.4}) the path ends at {} and no state of it ({} per sample) is inside the forbidden set",
        w.kappa,
        next.iter()
            .map(|v| format!("{v:.6}"))
            .collect::<Vec<_>>()
            .join(", "),
        lp.pieces()
    ))
}

/// Whether `x` is inside (not on a facet of) a box of `boxes`.
pub(crate) fn inside_any(boxes: &[Bx], x: &[f64]) -> bool {
    boxes.iter().any(|b| b.contains(x, -1e-10))
}

/// The check of one step under the shield: only the path between samples
/// of the step it lets through can enter the forbidden set.
fn shield_check(s: &mut Step, title: &str, solver: &dyn Solver) -> Status {
    let (mut tried, mut grazes) = (false, false);
    loop {
        let (p, _, _) = encode::kappa_step(s, title, Target::Any, false);
        match solver.solve(&p) {
            Answer::Unsat => return Status::Proved,
            Answer::Unknown(why) => return Status::Unknown(why, None),
            Answer::Sat(_) => {}
        }
        let mut spurious = None;
        for exact in [false, true] {
            let (p, v, _) = encode::kappa_step(s, title, Target::Point, exact);
            match solver.solve(&p) {
                Answer::Sat(values) => {
                    let mut w = step_witness(s, &values, &v);
                    w.replay = replay_step(s, &w);
                    if w.replay == Replay::Confirmed && !w.enters.is_empty() {
                        return Status::Step(Box::new(w));
                    }
                    spurious.get_or_insert(w);
                }
                Answer::Unknown(why) => return Status::Unknown(why, None),
                Answer::Unsat => {}
            }
        }
        if let Some(w) = spurious {
            let why = match &w.replay {
                Replay::Spurious(why) => why.clone(),
                _ => "it does not replay".into(),
            };
            return Status::Unknown(
                format!(
                    "with the shield, no counterexample replays with the runtime's kappa: {why}"
                ),
                Some(Box::new(w)),
            );
        }
        match segment(s, title, solver, &mut tried) {
            Some(Answer::Unsat) => return Status::Proved,
            Some(Answer::Sat(_)) => grazes = true,
            _ => {}
        }
        if let Err(stop) = cut_finer(s, "with the shield, ", grazes) {
            return stop;
        }
    }
}

/// For `A = 0`, once per check: the exact question whether a point of the
/// path (its chord) enters the forbidden set, asked when the enclosure
/// meets it but no sub-sample state is found inside. Unsat proves the step;
/// sat means the path enters by less than the sub-sample states show, and
/// the refinement goes on looking for a witness. `None` when not asked.
fn segment(s: &Step, title: &str, solver: &dyn Solver, tried: &mut bool) -> Option<Answer> {
    if *tried || !s.lp.exact_chords() {
        return None;
    }
    *tried = true;
    let (p, _, _) = encode::kappa_step(s, title, Target::Segment, false);
    Some(solver.solve(&p))
}

/// Cuts the step's samples four times finer, or, past
/// [`encode::MAX_PATH_PIECES`], the `unknown` that ends the refinement
/// (`prefix` starts its reason).
fn cut_finer(s: &mut Step, prefix: &str, grazes: bool) -> Result<(), Status> {
    let pieces = s.lp.pieces() * 4;
    if pieces > encode::MAX_PATH_PIECES {
        let why = if grazes {
            format!(
                "{prefix}the path between samples enters the forbidden set (the exact segment meets its interior), but by less than any of its states at {} pieces per sample shows: no witness to replay",
                s.lp.pieces()
            )
        } else {
            format!(
                "{prefix}the path between samples, cut into {} pieces, may graze the forbidden set (its enclosure meets it) but no state of it enters: not decided",
                s.lp.pieces()
            )
        };
        return Err(Status::Unknown(why, None));
    }
    s.lp = s.lp.refined(pieces);
    Ok(())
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
/// the caller's. The path between samples is cut finer (up to
/// [`encode::MAX_PATH_PIECES`] pieces) while only its enclosure meets the
/// forbidden set; `s` keeps the finest cut used.
pub(crate) fn kappa_check(s: &mut Step, title: &str, solver: &dyn Solver) -> Status {
    if s.shield {
        return shield_check(s, title, solver);
    }
    let (mut tried, mut grazes) = (false, false);
    let first = loop {
        let (p, v, _) = encode::kappa_step(s, title, Target::Any, false);
        match solver.solve(&p) {
            Answer::Unsat => return Status::Proved,
            Answer::Unknown(why) => return Status::Unknown(why, None),
            Answer::Sat(values) => {
                let w = step_witness(s, &values, &v);
                if !w.enters.is_empty() {
                    break w;
                }
            }
        }
        // Only the enclosure: look for a state of the path that enters.
        let (p, v, _) = encode::kappa_step(s, title, Target::Point, false);
        match solver.solve(&p) {
            Answer::Sat(values) => {
                let w = step_witness(s, &values, &v);
                if !w.enters.is_empty() {
                    break w;
                }
            }
            Answer::Unknown(why) => return Status::Unknown(why, None),
            Answer::Unsat => {}
        }
        match segment(s, title, solver, &mut tried) {
            Some(Answer::Unsat) => return Status::Proved,
            Some(Answer::Sat(_)) => grazes = true,
            _ => {}
        }
        if let Err(stop) = cut_finer(s, "", grazes) {
            return stop;
        }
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
    // d_s + ε (where the encoding bounds κ by an envelope) may not replay:
    // then look for one outside the band, where κ is exact, and failing
    // that, tighten the envelope until a witness replays or none is left.
    best.replay = replay_step(s, &best);
    if best.replay != Replay::Confirmed {
        let (p, v, _) = encode::kappa_step(s, title, Target::Point, true);
        if let Answer::Sat(values) = solver.solve(&p) {
            let mut exact = step_witness(s, &values, &v);
            exact.replay = replay_step(s, &exact);
            if exact.replay == Replay::Confirmed {
                best = exact;
            }
        }
    }
    let mut pieces = encode::KAPPA_PIECES;
    while best.replay != Replay::Confirmed {
        pieces *= 4;
        if pieces > encode::MAX_KAPPA_PIECES {
            let Replay::Spurious(why) = best.replay.clone() else {
                unreachable!("not confirmed")
            };
            return Status::Unknown(
                format!(
                    "no counterexample replays with the runtime's kappa (its envelope cut into {} pieces): {why}",
                    pieces / 4
                ),
                Some(Box::new(best)),
            );
        }
        s.envelope = encode::kappa_envelope(s.margin, s.epsilon, pieces);
        for target in [Target::Any, Target::Point] {
            let (p, v, _) = encode::kappa_step(s, title, target, false);
            match solver.solve(&p) {
                // The envelope is sound: nothing left to find.
                Answer::Unsat if target == Target::Any => return Status::Proved,
                Answer::Sat(values) => {
                    let mut w = step_witness(s, &values, &v);
                    if w.enters.is_empty() {
                        continue;
                    }
                    w.replay = replay_step(s, &w);
                    if w.replay == Replay::Confirmed || target == Target::Point {
                        best = w;
                        break;
                    }
                }
                _ => break,
            }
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
            again.envelope = encode::kappa_envelope(proposed, s.epsilon, encode::KAPPA_PIECES);
            let (p, _, _) = encode::kappa_step(&again, title, Target::Any, false);
            if solver.solve(&p) == Answer::Unsat {
                best.safe_margin = Some(proposed);
            }
        }
    }
    Status::Step(Box::new(best))
}
