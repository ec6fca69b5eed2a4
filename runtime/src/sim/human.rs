//! Simulated humans: a replayed script, or an operator of known `h` that
//! pushes the agent towards the region its own optimal plan would take.

use super::agent::{Agent, Mode};
use super::{Event, EventKind, Script};
use missionc_compiler::model::{CheckedMission, OperatorKind};
use missionc_compiler::plan::Search;
use missionc_compiler::wts::center;
use nalgebra::DVector;

/// Updates the agent's human input `u_h` at time `t` (step `k`).
pub(crate) fn update(
    m: &CheckedMission,
    a: &mut Agent<'_>,
    t: f64,
    k: usize,
    human_every: usize,
    script: Option<&Script>,
) {
    let bound = m.agents[a.index].human_u_max;
    // A scripted human: the last input at or before t, bounded by the human u_max.
    if let Some(sc) = script {
        let i = sc.partition_point(|(ts, _)| *ts <= t + 1e-12);
        let u = i.checked_sub(1).map(|i| &sc[i].1);
        let next = match u {
            Some(v) if v.len() == a.u_h.len() => {
                DVector::from_iterator(v.len(), v.iter().map(|x| x.clamp(-bound, bound)))
            }
            _ => DVector::zeros(a.u_h.len()),
        };
        if next != a.u_h {
            a.trace.events.push(Event {
                t,
                kind: EventKind::HumanInput,
            });
        }
        a.u_h = next;
    }
    // An operator of known h acts every human period while the agent
    // follows its own plan.
    let Some(op) = m.operators.iter().find(|o| o.agent == a.index) else {
        return;
    };
    let OperatorKind::TrueH(h_star) = op.kind else {
        return;
    };
    if !k.is_multiple_of(human_every) {
        return;
    }
    let own = a.mode == Mode::Plan && !a.trace.done;
    let new_goal = if own {
        let start = a.start_at(t);
        a.refresh_from_here(m);
        let wanted = a.product.plan(&start, h_star, Search::Exact).ok();
        let pref = wanted.and_then(|p| p.steps.get(1).map(|s| s.state.region));
        pref.filter(|r| Some(r) != a.plan.get(a.next))
    } else {
        None
    };
    if new_goal != a.human_goal {
        a.trace.events.push(Event {
            t,
            kind: EventKind::HumanInput,
        });
    }
    a.human_goal = new_goal;
    a.u_h = match new_goal {
        Some(r) => {
            let d = center(m, r) - &a.x;
            let scale = bound / d.amax().max(1e-12);
            d * scale
        }
        None => DVector::zeros(a.u_h.len()),
    };
}
