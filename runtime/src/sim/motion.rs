//! One agent's step: towards the region it wants (unless another agent is
//! in it: Algorithm 3's re-plan around, then a wait), the human's input, the
//! shielded step, and what entering a region means for its plan.

use super::agent::{Agent, Mode, Waiting};
use super::{human, shield, watch, Adversary, Event, EventKind, Sample, Script, View};
use missionc_compiler::learn::{learn, Learner, Line};
use missionc_compiler::model::{CheckedMission, RegionId};
use missionc_compiler::timing::NominalLoop;
use nalgebra::DVector;

/// What a step needs besides the agent.
pub(crate) struct Ctx<'s> {
    pub t: f64,
    pub k: usize,
    pub human_every: usize,
    pub record: bool,
    pub script: Option<&'s Script>,
    /// The agent (by mission index) in each region, if any.
    pub occupied: &'s [Option<usize>],
    /// Whether the agent may enter a region (in the wall-clock mode, only
    /// the one its claim was granted for; else any free one).
    pub allowed: &'s dyn Fn(RegionId) -> bool,
}

/// Steps agent `a`, which wants to head for `want` (`None`: hold where it
/// is); `adversary`, if any, chooses its human input.
pub(crate) fn step<'b>(
    m: &CheckedMission,
    a: &mut Agent<'_>,
    cx: &Ctx<'_>,
    want: Option<RegionId>,
    adversary: Option<&mut (dyn Adversary + 'b)>,
) {
    let sim = m.simulation;
    let t = cx.t;
    let here = a.state.region;
    let me = a.index;
    a.pushed_into = None;
    if a.trace.broken.is_some() {
        // A broken run stops where it broke.
        return;
    }
    let other_in = |r: RegionId| cx.occupied[r.0 as usize].filter(|&j| j != me);
    if !a.trace.done && a.accepts(t) {
        a.trace.done = true;
        a.trace.done_at = Some(t);
        a.trace.why = None;
        a.home = Some(here);
        a.trace.events.push(Event {
            t,
            kind: EventKind::Done,
        });
        if a.mode == Mode::Plan {
            a.plan = vec![here];
            a.plan_locs = vec![a.state.location];
            a.next = 1;
        }
    }
    // A failed re-plan is tried again every wait step.
    let mut want = want;
    if a.mode == Mode::Plan && !a.trace.done && a.no_plan {
        if t >= a.retry_at && a.replan(m, t, "retry", Vec::new()) {
            want = a.plan.get(a.next).copied();
        } else {
            want = None;
        }
    }
    if a.mode == Mode::Plan
        && !a.trace.done
        && !a.no_plan
        && a.next >= a.plan.len()
        && t >= a.retry_at
    {
        if a.patrol.is_some() {
            // A lasso: back where its cycle starts, one more period.
            super::patrol::wrap(a, t);
            want = a.plan.get(a.next).copied();
        } else {
            // The plan is used up but the automaton does not accept (a real
            // time fell outside a window the estimate met): plan the rest
            // again.
            a.retry_at = t + sim.wait_step;
            if a.replan(m, t, "resume", Vec::new()) {
                want = a.plan.get(a.next).copied();
            }
        }
    }
    let mut goal_region = want.unwrap_or(here);
    a.blocked_on = None;
    if let Some(j) = (goal_region != here)
        .then(|| other_in(goal_region))
        .flatten()
    {
        if !a.blockers.contains(&j) {
            a.blockers.push(j);
        }
        // Algorithm 3: first re-plan around the agents in the way (again
        // every `wait_max` of waiting), then wait.
        let own = a.mode == Mode::Plan && !a.trace.done;
        let due = a.waiting.is_none_or(|w| t - w.replanned >= sim.wait_max);
        if own && due {
            let blocked: Vec<RegionId> = (0..cx.occupied.len())
                .filter(|&r| cx.occupied[r].is_some_and(|o| o != me))
                .map(|r| RegionId(r as u32))
                .collect();
            if a.replan(m, t, "collision", blocked) {
                goal_region = a.plan.get(a.next).copied().unwrap_or(here);
            }
            if let Some(w) = a.waiting.as_mut() {
                w.replanned = t;
            }
        }
        if let Some(j) = (goal_region != here)
            .then(|| other_in(goal_region))
            .flatten()
        {
            wait_on(a, j, t, sim.dt);
            a.blocked_on = Some(j);
            goal_region = here;
        }
    }
    if a.blocked_on.is_none() && a.waiting.take().is_some() && a.mode == Mode::Plan && !a.trace.done
    {
        // The way is free again: the wait changed the schedule, so plan the
        // rest anew (the estimate then includes the time spent waiting).
        if a.replan(m, t, "resume", Vec::new()) {
            goal_region = a.plan.get(a.next).copied().unwrap_or(here);
            if other_in(goal_region).is_some() {
                goal_region = here;
            }
        } else {
            goal_region = here;
        }
    }
    a.gate = super::slack::gate(m, a, t);
    if a.u_h.amax() > 0.0 && a.gate > 0.0 {
        // Under a human's push the hub may be out of reach (a constant push
        // holds the agent off the centre): head for the next region at once
        // (unless the deadline-aware κ has taken the human's say).
        a.hub = true;
    }
    let goal = NominalLoop::target(m, here, goal_region, &a.x, &mut a.hub);
    let u_r = a.nominal.ctl.input(&a.x, &goal);
    if a.trace.done {
        a.u_h.fill(0.0);
    } else if let Some(adv) = adversary {
        let bound = m.agents[a.index].human_u_max;
        let x: Vec<f64> = a.x.iter().copied().collect();
        let ur: Vec<f64> = u_r.iter().copied().collect();
        let v = adv.input(&View {
            t,
            x: &x,
            u_r: &ur,
            region: here,
            heading: goal_region,
        });
        let next = DVector::from_iterator(
            a.u_h.len(),
            (0..a.u_h.len()).map(|i| v.get(i).copied().unwrap_or(0.0).clamp(-bound, bound)),
        );
        if next != a.u_h {
            a.trace.events.push(Event {
                t,
                kind: EventKind::HumanInput,
            });
        }
        a.u_h = next;
    } else {
        human::update(m, a, t, cx.k, cx.human_every, cx.script);
    }
    let mut s = shield::step(m, a, t, &u_r, goal_region, &|r| {
        other_in(r).is_some() || !(cx.allowed)(r)
    });
    a.pushed_into = s.pushed_into;
    if s.pushed_into
        .is_some_and(|r| other_in(r).is_none() && !(cx.allowed)(r))
    {
        // On the wall clock: the human pushes it into a free region not
        // yet granted. It waits where it is for the grant (claimed next
        // tick) rather than go on along the plan meanwhile.
        s.x1 = a.x.clone();
        s.r1 = here;
        s.watched = false;
    }
    if cx.record {
        a.trace.samples.push(Sample {
            t,
            x: a.x.iter().copied().collect(),
            region: Some(here),
            u_r: u_r.iter().copied().collect(),
            u_h: a.u_h.iter().copied().collect(),
            kappa: s.kappa,
        });
    }
    let u = &u_r + &a.u_h * s.kappa;
    // The shield may have followed this very step already.
    let broken = match s.watched {
        true => None,
        false => watch::watch(m, a, t, (&a.x, &s.x1, &u), goal_region),
    };
    if let Some(b) = broken {
        a.trace.events.push(Event {
            t: b.t,
            kind: EventKind::Broken(b.kind.as_str().to_string()),
        });
        a.trace.why = Some(match (b.kind, b.region) {
            (super::BrokenKind::Entered, Some(r)) => format!(
                "the hard part is broken at t = {:.4}: entered `{}`",
                b.t,
                m.regions.get(r.0 as usize).name
            ),
            (super::BrokenKind::Left, _) => {
                format!(
                    "the hard part is broken at t = {:.4}: left every region",
                    b.t
                )
            }
            _ => format!(
                "the hard part is broken at t = {:.4}: a hard deadline passed",
                b.t
            ),
        });
        a.x = DVector::from_vec(b.x.clone());
        a.trace.broken = Some(b);
        return;
    }
    a.x = s.x1;
    if s.r1 != here {
        enter(m, a, s.r1, t + sim.dt, s.kappa);
    }
}

/// Extends the current wait stretch on `j`, or starts one.
fn wait_on(a: &mut Agent<'_>, j: usize, t: f64, dt: f64) {
    match a.waiting {
        Some(w) if w.on == j => {
            if let Some(EventKind::Wait { until, .. }) =
                a.trace.events.get_mut(w.event).map(|e| &mut e.kind)
            {
                *until = t + dt;
            }
        }
        _ => {
            let replanned = a.waiting.map_or(t, |w| w.replanned);
            a.trace.events.push(Event {
                t,
                kind: EventKind::Wait {
                    on: j,
                    until: t + dt,
                },
            });
            a.waiting = Some(Waiting {
                on: j,
                since: a.waiting.map_or(t, |w| w.since),
                event: a.trace.events.len() - 1,
                replanned,
            });
        }
    }
}

/// Enters region `r` at `t1`: steps the automaton with the real entry time
/// and advances the plan, the route, or learns and re-plans when the human
/// changed the region sequence.
fn enter(m: &CheckedMission, a: &mut Agent<'_>, r: RegionId, t1: f64, kap: f64) {
    let Ok(next) = a.product.advance(&a.at_entry(), r, t1) else {
        return;
    };
    a.tau_dc_dd = (next.dc, next.dd);
    a.state = next.state;
    a.obligations = next.obligations;
    super::patrol::entered(a);
    a.hub = false;
    a.latest = None;
    a.trace.visited.push((r, t1));
    let done = a.trace.done;
    match &mut a.mode {
        Mode::Plan if a.plan.get(a.next) == Some(&r) => a.next += 1,
        Mode::Plan if done => {}
        Mode::Plan if kap > 0.0 && a.u_h.amax() > 0.0 => {
            // The human changed the region sequence: learn h, then re-plan.
            let start = a.start_at(t1);
            let saved = a.h;
            a.refresh_from_here(m);
            if let Ok(l) = learn(&a.product, &start, &a.earlier, Learner::Exact) {
                a.h = l.h;
                a.trace.events.push(Event {
                    t: t1,
                    kind: EventKind::HUpdate(l.h),
                });
            }
            if !a.replan(m, t1, "human", Vec::new()) {
                a.h = saved;
            }
            // The new plan is one more earlier suggestion for the next learning step.
            let c = a.trace.final_plan;
            a.earlier.push(Line { dc: c.dc, dd: c.dd });
        }
        // The closed loop itself took another region (a corner, a
        // re-planned route): re-plan from here, without learning.
        Mode::Plan => {
            a.replan(m, t1, "deviation", Vec::new());
        }
        Mode::Return { route, step } if route.get(*step) == Some(&r) => {
            *step += 1;
            if *step >= route.len() {
                // Back where it finished.
                a.mode = Mode::Plan;
            }
        }
        Mode::Yield { route, step, .. } | Mode::Return { route, step } => {
            if route.get(*step) == Some(&r) {
                *step += 1;
            } else {
                a.mode = Mode::Plan;
                if !done {
                    a.replan(m, t1, "deviation", Vec::new());
                }
            }
        }
        // The coordinator follows the joint schedule.
        Mode::Group(_) => {}
    }
    if a.human_goal == Some(r) {
        // The simulated human has steered the agent where it wanted: it
        // lets go until its next chance to act.
        a.human_goal = None;
        a.u_h = DVector::zeros(a.u_h.len());
    }
}
