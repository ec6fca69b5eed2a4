//! κ and the shield: the human's input is weighted by κ (eq. 6) with `d_t`
//! measured to the regions near the agent whose entry now would violate the
//! hard specification or leave no plan at that time (`Q_T^t`), and a step
//! that would still enter such a region, another agent's region or no
//! region at all is taken without the human's input.

use super::agent::Agent;
use super::{Event, EventKind};
use crate::dynamics::locate;
use crate::mixed::{box_distance, box_gap, kappa};
use missionc_compiler::model::{CheckedMission, RegionId};
use nalgebra::DVector;

/// The result of one shielded step.
pub(crate) struct Stepped {
    pub x1: DVector<f64>,
    pub r1: RegionId,
    pub kappa: f64,
    /// The step taken is one the watch has already followed and found
    /// clean (the shield's check of a step under the human's input).
    pub watched: bool,
    /// The region the human's input would have taken the agent into,
    /// safely, but for another agent in it or a claim not granted (on the
    /// wall clock the agent claims it next).
    pub pushed_into: Option<RegionId>,
}

/// The regions near the agent whose entry at `t` is forbidden or a dead
/// end, refreshed on a new location or region, when a bound of the
/// specification passes and every human period. Safety does not rely on
/// this cache: the entry a step would make is checked exactly.
fn refresh_bad(m: &CheckedMission, a: &mut Agent<'_>, t: f64) {
    let sim = m.simulation;
    let here = a.state.region;
    let epoch = a.bounds.partition_point(|&b| b < t);
    let stale = a.bad.0 != a.state.location
        || a.bad.1 != here
        || a.bad.2 != epoch
        || t - a.bad.3 >= sim.human_period;
    if !stale {
        return;
    }
    let agent = &m.agents[a.index];
    let reach = agent.kappa.margin + agent.kappa.epsilon;
    let cur = m.regions.bounds(here.0 as usize);
    let near: Vec<RegionId> = (0..m.regions.len() as u32)
        .map(RegionId)
        .filter(|&r| {
            r != here && {
                let q = m.regions.bounds(r.0 as usize);
                box_gap(&cur.0, &cur.1, &q.0, &q.1) <= reach
            }
        })
        .filter(|&r| !a.can_finish_after(r, t + sim.dt))
        .collect();
    a.bad = (a.state.location, here, epoch, t, near);
}

/// One step of `u_r + κ u_h` from the agent's state, shielded; `occupied`
/// tells whether another agent is in a region.
pub(crate) fn step(
    m: &CheckedMission,
    a: &mut Agent<'_>,
    t: f64,
    u_r: &DVector<f64>,
    goal_region: RegionId,
    occupied: &dyn Fn(RegionId) -> bool,
) -> Stepped {
    let sim = m.simulation;
    let here = a.state.region;
    let pushed = a.human && a.u_h.amax() > 0.0;
    let mut kap = 0.0;
    if a.human {
        refresh_bad(m, a, t);
        let agent = &m.agents[a.index];
        let d_t = a
            .bad
            .4
            .iter()
            .map(|&r| box_distance(&m.regions.get(r.0 as usize), &a.x))
            .fold(f64::INFINITY, f64::min);
        kap = kappa(d_t, agent.kappa.margin, agent.kappa.epsilon) * a.gate;
    }
    let mut x1 = a.nominal.disc.step(&a.x, &(u_r + &a.u_h * kap));
    let mut r1 = region_of(m, &x1, here, goal_region);
    let t1 = t + sim.dt;
    let violates =
        |a: &Agent<'_>, r: Option<RegionId>| r.is_some_and(|r| r != here && a.breaks(m, r, t1));
    let collides = |r: Option<RegionId>| r.is_some_and(|r| r != here && occupied(r));
    if !sim.shield {
        // κ alone (the paper's controller, what `verify` proves by
        // default): only the one-agent-per-region rule holds a step back.
        if collides(r1) {
            x1 = a.x.clone();
            r1 = Some(here);
        }
        return Stepped {
            x1,
            r1: r1.unwrap_or(here),
            kappa: kap,
            watched: false,
            pushed_into: None,
        };
    }
    // The path between the samples, as the watch follows it: a step that
    // ends in a region may still cross a gap or a forbidden region on the
    // way (a corner with nothing beyond it).
    let path_breaks = |a: &Agent<'_>, x1: &DVector<f64>, u: &DVector<f64>| {
        super::watch::watch(m, a, t, (&a.x, x1, u), goal_region).is_some()
    };
    let mut watched = false;
    let mut pushed_into = None;
    if kap > 0.0 {
        let dead_end = pushed
            && r1
                .is_some_and(|r| r != here && (a.bad.4.contains(&r) || !a.can_finish_after(r, t1)));
        let u = u_r + &a.u_h * kap;
        let blocked = collides(r1);
        let unsafe_step = violates(a, r1) || dead_end || r1.is_none() || path_breaks(a, &x1, &u);
        watched = !(blocked || unsafe_step);
        if blocked && !unsafe_step && pushed {
            pushed_into = r1;
        }
        if !watched {
            kap = 0.0;
            x1 = a.nominal.disc.step(&a.x, u_r);
            r1 = region_of(m, &x1, here, goal_region);
            // One event per stretch of shielded steps.
            let last = a.trace.events.last_mut();
            match last {
                Some(e) if e.kind == EventKind::Shield && t - e.t <= sim.human_period => e.t = t,
                _ => a.trace.events.push(Event {
                    t,
                    kind: EventKind::Shield,
                }),
            }
        }
    }
    if violates(a, r1) || collides(r1) || r1.is_none() {
        // Even the nominal step would leave safety: hold (the sample period
        // is too coarse for the closed loop here).
        x1 = a.x.clone();
        r1 = Some(here);
        watched = false;
    }
    Stepped {
        x1,
        r1: r1.unwrap_or(here),
        kappa: kap,
        watched,
        pushed_into,
    }
}

/// The region of `x`, trying the current and goal regions first. On a facet
/// shared by the two, the current region wins until the state is strictly
/// past it.
fn region_of(
    m: &CheckedMission,
    x: &DVector<f64>,
    here: RegionId,
    goal: RegionId,
) -> Option<RegionId> {
    if m.regions.contains(here.0 as usize, x.as_slice()) {
        return Some(here);
    }
    if m.regions.contains(goal.0 as usize, x.as_slice()) {
        return Some(goal);
    }
    locate(m, x)
}
