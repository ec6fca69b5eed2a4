//! Patrols at run time (SEMANTICS.md §12.5-§12.6): an agent whose plan is
//! a lasso runs its prefix, then its cycle again and again until the
//! horizon. A period ends each time it is back where the cycle starts; it
//! is **kept** when every eventuality of the nested conjuncts was fed
//! during it (the monitor met a reading with no instance of it waiting for
//! ever) and the hard part held (the watch breaks the run otherwise). The
//! agent is done at the end of its first period kept, and goes on.

use super::agent::Agent;
use super::{Event, EventKind};
use missionc_compiler::model::RegionId;
use missionc_compiler::plan::Plan;
use missionc_compiler::tahd::LocationId;

/// A lasso being run.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct Patrol {
    /// The cycle's regions (the last is where it starts) and TAhd
    /// locations.
    pub cycle: Vec<RegionId>,
    pub cycle_locs: Vec<LocationId>,
    /// Its planned duration.
    pub period: f64,
    /// Periods begun (0 while on the prefix).
    pub begun: usize,
    /// Per eventuality, whether it was fed since the period began.
    pub fed: Vec<bool>,
    /// When the first period kept ended.
    pub first_kept: Option<f64>,
}

impl Patrol {
    /// The patrol of a lasso plan (`None` for a finite one).
    pub(crate) fn of_plan(p: &Plan) -> Option<Patrol> {
        let (last, end) = (p.cycle.last()?, p.steps.last()?);
        Some(Patrol {
            cycle: p.cycle.iter().map(|s| s.state.region).collect(),
            cycle_locs: p.cycle.iter().map(|s| s.state.location).collect(),
            period: last.time - end.time,
            begun: 0,
            fed: Vec::new(),
            first_kept: None,
        })
    }
}

/// After an entry: the eventualities the monitor now finds fed.
pub(crate) fn entered(a: &mut Agent<'_>) {
    if a.patrol.is_none() {
        return;
    }
    let now = a.product.eventualities_fed(&a.at_entry());
    if let Some(p) = a.patrol.as_mut() {
        if p.fed.len() != now.len() {
            p.fed = vec![false; now.len()];
        }
        for (f, n) in p.fed.iter_mut().zip(now) {
            *f |= n;
        }
    }
}

/// The plan is used up (the agent is where the cycle starts): a period
/// ends (after the prefix, the first begins) and one more is appended.
pub(crate) fn wrap(a: &mut Agent<'_>, t: f64) {
    let Some(p) = a.patrol.as_mut() else {
        return;
    };
    if p.begun > 0 {
        let kept = p.fed.iter().all(|&f| f);
        if kept && p.first_kept.is_none() {
            p.first_kept = Some(t);
        }
        a.trace.events.push(Event {
            t,
            kind: EventKind::Period { k: p.begun, kept },
        });
    }
    p.begun += 1;
    p.fed.iter_mut().for_each(|f| *f = false);
    a.plan.extend_from_slice(&p.cycle);
    a.plan_locs.extend_from_slice(&p.cycle_locs);
    a.plan_end = a.plan_end.max(t) + p.period;
    a.latest = None;
    // Where the cycle starts is on the new period too.
    entered(a);
}
