//! When each plan step can run in a real run, and what it must not enter then.

use super::*;

/// Where a transition can run: locations, each with the index of the
/// earliest time class it can start in.
pub(crate) type Contexts = Vec<(missionc_compiler::tahd::LocationId, usize)>;

/// The horizon of the time classes of a plan: the simulation's, or the
/// plan's end if later.
pub(crate) fn horizon(m: &CheckedMission, steps: &[missionc_compiler::plan::PlanStep]) -> f64 {
    steps
        .last()
        .map_or(0.0, |s| s.time)
        .max(m.simulation.horizon)
}

/// The times at which the sets [`dangerous`] can differ, from 0 to
/// `horizon`: each bound of the specification, just before and after it,
/// and between (they change only at the bounds), with `first` as a cut.
pub(crate) fn time_classes(agent: &Agent, first: f64, horizon: f64) -> Vec<f64> {
    let eps = 2.0 * missionc_compiler::mitl::TIME_EPS;
    // `first`: the earliest entry (one sample), a cut of its own.
    let mut cuts = vec![0.0, first.min(horizon), horizon];
    for s in agent.hard.subformulas.iter().chain(&agent.soft.subformulas) {
        for c in [s.a, s.b] {
            if c.is_finite() && (0.0..=horizon).contains(&c) {
                cuts.extend([c, c + eps, (c - eps).max(0.0)]);
            }
        }
    }
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    let mut times = cuts.clone();
    times.extend(cuts.windows(2).map(|w| (w[0] + w[1]) / 2.0));
    times.sort_by(f64::total_cmp);
    times
}

/// The regions entering which is forbidden during each step of the plan in
/// a real run, not only at the planned times: the durations are upper
/// bounds and a human may speed the agent up, so a step can start at any
/// time from 0; waits and the shield's holds can delay it to the horizon.
/// The pass follows every TAhd location the plan's regions can lead to
/// when entered at any such times (a time class each), and a step's set is
/// the union of [`dangerous`] over its locations and the times from its
/// start on. With the shield (`shield`), `π_g` counts only if entering it
/// at the planned arrival is forbidden: the shield holds an early or late
/// arrival back. With κ alone nothing holds it back, so `π_g` counts at
/// every time the step can run, like every other region.
///
/// Each leg comes with the union and with its contexts: the locations it
/// can run in, each with the index into `times` of the earliest time class
/// it can start in.
pub(crate) fn legs_forbidden(
    m: &CheckedMission,
    tahd: &Tahd,
    q_t: &HashSet<State>,
    times: &[f64],
    steps: &[missionc_compiler::plan::PlanStep],
    shield: bool,
) -> Vec<(Vec<RegionId>, Contexts)> {
    // (location, index of the earliest time class it can be in).
    let Some(first) = steps.first() else {
        return Vec::new();
    };
    let mut here: Contexts = vec![(first.state.location, 0)];
    let mut out = Vec::new();
    for w in steps.windows(2) {
        let to = w[1].state.region;
        let mut set: Vec<RegionId> = Vec::new();
        for &(loc, k) in &here {
            for &t in &times[k..] {
                set.extend(
                    dangerous(m, tahd, q_t, loc, t)
                        .into_iter()
                        .filter(|&r| !shield || r != to),
                );
            }
        }
        set.extend(
            dangerous(m, tahd, q_t, w[0].state.location, w[1].time)
                .into_iter()
                .filter(|&r| r == to),
        );
        set.sort();
        set.dedup();
        out.push((set, here.clone()));
        // Where entering `to` at any later time class can lead.
        let mut next = Vec::new();
        for &(loc, k) in &here {
            // An entry takes a sample at least (the runtime's `dt`).
            let first = m.simulation.dt;
            for (j, &t) in times
                .iter()
                .enumerate()
                .skip(k)
                .filter(|(_, &t)| t >= first)
            {
                if let missionc_compiler::tahd::Step::To(l) = tahd.step(loc, &|p| m.holds(p, to), t)
                {
                    next.push((l, j));
                }
            }
        }
        next.sort_by_key(|&(l, j)| (l.0, j));
        // Per location the earliest class covers the later ones.
        next.dedup_by_key(|&mut (l, _)| l.0);
        if next.is_empty() {
            next.push((
                w[1].state.location,
                times.partition_point(|&t| t < w[1].time),
            ));
        }
        here = next;
    }
    out
}
