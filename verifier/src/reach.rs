//! Bounded model checking of a step's counterexample from the start along
//! the plan, and reading its run back into the witness.

use super::*;

/// Samples bounded model checking unrolls by default for these legs: half
/// as long again as the plan takes to the last one.
pub(crate) fn bmc_default(c: &Agentctx<'_>, legs: &[Leg]) -> usize {
    let arrival = legs.last().map_or(0.0, |l| l.arrival);
    ((1.5 * arrival / c.lp.dt).ceil() as usize)
        .saturating_add(2)
        .clamp(1, MAX_BMC_STEPS)
}

/// Bounded model checking of the plan's first transitions: fills in
/// `w.reachable`, `w.bmc_steps` and, when reachable, `w.run` and the final
/// step as the witness (with why a more exact search gave up, if one did).
#[allow(clippy::too_many_arguments)]
pub(crate) fn reachability(
    c: &Agentctx<'_>,
    lp: &Loop,
    envelope: &[(f64, f64)],
    legs: &[Leg],
    last_set: &[RegionId],
    opts: &Options,
    solver: &dyn Solver,
    w: &mut StepWitness,
) -> Result<(bool, Option<String>), String> {
    let m = c.m;
    let Some(first) = legs.first() else {
        return Err("no plan".into());
    };
    let default = bmc_default(c, legs);
    let asked = opts.bmc_steps.unwrap_or(default).clamp(1, MAX_BMC_STEPS);
    // A larger bound must never give a weaker answer: the default bound
    // first, then the one asked for, keeping what the smaller one decided.
    let budgets: Vec<usize> = if asked > default {
        vec![default, asked]
    } else {
        vec![asked]
    };
    // Earlier legs keep the agent out of everything they may not enter at
    // any time; the last one breaks the set of its check.
    let modes: Vec<Mode> = legs
        .iter()
        .enumerate()
        .map(|(i, l)| Mode {
            from: bx(m, l.from),
            to: bx(m, l.to),
            goal: center(m, l.to).iter().copied().collect(),
            source: center(m, l.from).iter().copied().collect(),
            forbidden: c
                .relevant(
                    l.from,
                    l.to,
                    if i + 1 == legs.len() {
                        last_set
                    } else {
                        &l.forbidden
                    },
                )
                .unwrap_or_default(),
        })
        .collect();
    let start: Vec<f64> = center(m, first.from).iter().copied().collect();
    let k = c.agent.kappa;
    // A run whose last step may be in the band only when the step's own
    // witness is there (the search costs as much again).
    let d_t = modes.last().map_or(f64::INFINITY, |md| {
        md.forbidden
            .iter()
            .filter(|b| !b.outside)
            .map(|b| missionc_runtime::mixed::box_gap(&b.lo, &b.hi, &w.x, &w.x))
            .fold(f64::INFINITY, f64::min)
    });
    let mut tiers = vec![BmcKappa::Exact];
    if d_t > k.margin && d_t < k.margin + k.epsilon {
        tiers.push(BmcKappa::ExactButLast);
    }
    tiers.push(BmcKappa::Envelope);
    w.bmc_pieces = lp.pieces();
    let mut unreachable_within = None;
    for budget in budgets {
        let title = format!(
            "missionc verify: bounded model checking of agent {} from {} ({budget} samples)",
            c.agent.name,
            m.regions.get(first.from.0 as usize).name
        );
        w.bmc_steps = budget;
        // First a run whose κ is exactly the runtime's (outside the band),
        // then one whose last step alone may be in the band (solved again
        // with the runtime's κ there), then any.
        let mut gave_up = None;
        for &tier in &tiers {
            let exact = tier != BmcKappa::Envelope;
            let (p, rv) = encode::bmc(
                lp,
                &modes,
                &start,
                budget,
                k.margin,
                k.epsilon,
                envelope,
                c.agent.human_u_max,
                tier,
                &title,
            );
            match solver.solve(&p) {
                Answer::Unsat => {}
                Answer::Unknown(why) => gave_up = Some(why),
                Answer::Sat(values) => {
                    w.kappa_exact = exact;
                    read_run(c, lp, &modes, &rv, &values, budget, exact, w);
                    return Ok((true, gave_up));
                }
            }
        }
        match gave_up {
            Some(why) => {
                return match unreachable_within {
                    Some(b) => {
                        w.bmc_steps = b;
                        w.reachable = Some(false);
                        Ok((false, None))
                    }
                    None => Err(format!("bounded model checking gave up: {why}")),
                }
            }
            None => unreachable_within = Some(budget),
        }
    }
    w.reachable = Some(false);
    Ok((false, None))
}

#[allow(clippy::too_many_arguments)]
/// Reads a bounded-model-checking run into the witness: its samples up to
/// the first that enters a forbidden box, and that last step.
fn read_run(
    c: &Agentctx<'_>,
    lp: &Loop,
    modes: &[Mode],
    rv: &encode::RunVars,
    values: &[f64],
    budget: usize,
    exact: bool,
    w: &mut StepWitness,
) {
    // The depth the encoding asked for (less a margin for rounding).
    let g = if exact {
        -0.5 * encode::BMC_DEPTH
    } else {
        1e-9
    };
    w.reachable = Some(true);
    let get = |vs: &[smt::Var]| vs.iter().map(|x| values[x.0]).collect::<Vec<f64>>();
    // The first sample in a forbidden box of its mode ends the run.
    let mut run = Vec::new();
    for t in 0..budget {
        let kappa = values[rv.kappa[t].0];
        let wv = get(&rv.w[t]);
        let mut u_h = human_input(&wv, kappa, c.agent.human_u_max);
        if values[rv.push[t].0] > 0.5 && u_h.iter().all(|u| *u == 0.0) {
            // A push κ = 0 silences: it still turns the controller.
            if let Some(u) = u_h.first_mut() {
                *u = c.agent.human_u_max;
            }
        }
        run.push(Sample {
            x: get(&rv.x[t]),
            u_h,
            kappa,
            plan_step: values[rv.mode[t].0].round() as usize,
            past_hub: values[rv.past_hub[t].0] > 0.5,
        });
        let next = get(&rv.x[t + 1]);
        let (now, mode) = (
            values[rv.mode[t].0].round() as usize,
            values[rv.mode[t + 1].0].round() as usize,
        );
        // Between samples the path is in the sample's mode; at the next
        // sample, in the next one's.
        let past = values[rv.past_hub[t].0] > 0.5;
        let between = modes.get(now).and_then(|md| {
            let target = if past { &md.goal } else { &md.source };
            let path = lp.path_f64(&get(&rv.x[t]), target, &wv);
            step::first_entry(&path[..path.len() - 1], &md.forbidden, g)
        });
        let entry = between.or_else(|| {
            modes
                .get(mode)
                .and_then(|md| Bx::deepest(&md.forbidden, &next, g))
                .map(|b| (lp.dt, next.clone(), b))
        });
        if let Some((at, point, b)) = entry {
            let lastx = run.last().cloned().unwrap_or(Sample {
                x: next.clone(),
                u_h: Vec::new(),
                kappa: 0.0,
                plan_step: mode,
                past_hub: true,
            });
            w.x = lastx.x;
            w.u_h = lastx.u_h;
            w.kappa = lastx.kappa;
            w.before_hub = !lastx.past_hub;
            w.next = next;
            w.enters = b.name.clone();
            w.at = at;
            w.point = point;
            break;
        }
    }
    w.run = run;
}
