//! The deadline-aware κ (SEMANTICS.md §10): with `kappa { deadline = R; }`
//! the human's authority is scaled by `clamp(σ / R, 0, 1)`, where the slack
//! `σ = L − (t + Δt)` and `L` is the latest time from which the nominal loop,
//! started anywhere in the agent's region, still meets every pending hard
//! deadline along the plan. A human can then hold or push the agent only
//! while it can still make up for it, and has no say from `L − Δt` on.

use super::agent::{pending_deadline, Agent, Mode};
use missionc_compiler::mitl::Part;
use missionc_compiler::model::{CheckedMission, RegionId};
use missionc_compiler::tahd::Eval;
use missionc_compiler::timing::any_entry_bound;

/// The factor on κ at `t`: 1 without `kappa { deadline }`, without a
/// pending hard deadline, or off the agent's own plan (other agents are not
/// part of the claim); else `clamp(σ / R, 0, 1)`.
pub(crate) fn gate(m: &CheckedMission, a: &mut Agent<'_>, t: f64) -> f64 {
    let Some(reserve) = m.agents[a.index].kappa.deadline else {
        return 1.0;
    };
    if !a.human || a.trace.done || a.mode != Mode::Plan {
        return 1.0;
    }
    let latest = match a.latest {
        Some((next, location, l)) if next == a.next && location == a.state.location => l,
        _ => {
            let l = latest(m, a, t);
            a.latest = Some((a.next, a.state.location, l));
            l
        }
    };
    if latest == f64::INFINITY {
        return 1.0;
    }
    let slack = latest - (t + m.simulation.dt);
    if slack.is_nan() {
        return 0.0;
    }
    (slack / reserve).clamp(0.0, 1.0)
}

/// `L`: the smallest, over the hard deadlines pending in the agent's
/// location (an `F` or `U` with a finite bound not yet satisfied), of the
/// bound less the time the nominal loop may take from anywhere in the
/// current region to the plan's entry that satisfies it ([`way`] per
/// transition). `−∞` when the plan does not satisfy a pending deadline;
/// `∞` with none pending.
pub(crate) fn latest(m: &CheckedMission, a: &mut Agent<'_>, t: f64) -> f64 {
    let tahd = a.product.tahd;
    let evals = tahd.eval(a.state.location).to_vec();
    let mut l = f64::INFINITY;
    for (i, (mo, e)) in tahd.monitors.iter().zip(evals).enumerate() {
        if mo.sub.part != Part::Hard || !pending_deadline(mo, e, t) {
            continue;
        }
        let mut rest = 0.0;
        let mut met = None;
        for j in a.next..a.plan.len().min(a.plan_locs.len()) {
            rest += way(m, a, a.plan[j - 1], a.plan[j]);
            if tahd.eval(a.plan_locs[j]).get(i) == Some(&Eval::Sat) {
                met = Some(rest);
                break;
            }
        }
        l = l.min(met.map_or(f64::NEG_INFINITY, |rest| mo.sub.b - rest));
    }
    l
}

/// The time the nominal loop may take from anywhere in `from` to entering
/// `to`: the proven any-entry bound, else (an explicit or estimated
/// duration, which `verify` does not prove deadlines with) the duration.
fn way(m: &CheckedMission, a: &mut Agent<'_>, from: RegionId, to: RegionId) -> f64 {
    if let Some(&w) = a.ways.get(&(from, to)) {
        return w;
    }
    let w = a
        .product
        .wts
        .outgoing(from)
        .find(|tr| tr.to == to)
        .map_or(f64::INFINITY, |tr| {
            any_entry_bound(m, &a.nominal, &tr).unwrap_or(tr.duration)
        });
    a.ways.insert((from, to), w);
    w
}
