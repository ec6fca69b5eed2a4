//! An agent's state after one of its steps, as its own process sends it to
//! the others in a distributed run (`missionc agent`): everything a step
//! can change that another agent's step or the coordinator reads. Applied to
//! the receiver's copy of the agent, it makes that copy what the owner has,
//! so every process runs the coordinator on the same states.
//!
//! Left out: the samples and events of the trace (only the owner reports
//! them) and what never changes after the start (models, bounds, names).

use super::agent::{Agent, Mode, Progress, Waiting};
use super::coord::Coordinator;
use super::Costs;
use missionc_compiler::learn::Line;
use missionc_compiler::model::CheckedMission;
use missionc_compiler::model::RegionId;
use missionc_compiler::plan::{Branch, State};
use missionc_compiler::tahd::LocationId;
use nalgebra::DVector;
use serde::{Deserialize, Serialize};

/// The state of one agent after a step (see the module documentation).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    x: Vec<f64>,
    hub: bool,
    state: State,
    tau_dc_dd: (f64, f64),
    #[serde(default)]
    obligations: Option<Vec<Branch>>,
    #[serde(default)]
    patrol: Option<super::patrol::Patrol>,
    plan: Vec<RegionId>,
    #[serde(default)]
    plan_locs: Vec<LocationId>,
    plan_end: f64,
    next: usize,
    h: f64,
    earlier: Vec<Line>,
    mode: Mode,
    home: Option<RegionId>,
    waiting: Option<Waiting>,
    blocked_on: Option<usize>,
    retry_at: f64,
    no_plan: bool,
    u_h: Vec<f64>,
    human_goal: Option<RegionId>,
    progress: Progress,
    blockers: Vec<usize>,
    bad: (LocationId, RegionId, usize, f64, Vec<RegionId>),
    from_here: Option<(RegionId, Vec<(RegionId, f64)>)>,
    visited: Vec<(RegionId, f64)>,
    final_plan: Costs,
    trace_h: f64,
    done: bool,
    done_at: Option<f64>,
    why: Option<String>,
    /// On the shared clock: the input from the agent's human topic that it
    /// applies at its next step, announced with this state so that the
    /// processes that compute that step themselves (those of the agents
    /// after it) compute it with the same input. Not part of the state.
    #[serde(default)]
    next_input: Option<Vec<f64>>,
}

impl Snapshot {
    /// The agent's state now.
    pub(crate) fn of(a: &Agent<'_>) -> Snapshot {
        Snapshot {
            x: a.x.iter().copied().collect(),
            hub: a.hub,
            state: a.state,
            tau_dc_dd: a.tau_dc_dd,
            obligations: a.obligations.clone(),
            patrol: a.patrol.clone(),
            plan: a.plan.clone(),
            plan_locs: a.plan_locs.clone(),
            plan_end: a.plan_end,
            next: a.next,
            h: a.h,
            earlier: a.earlier.clone(),
            mode: a.mode.clone(),
            home: a.home,
            waiting: a.waiting,
            blocked_on: a.blocked_on,
            retry_at: a.retry_at,
            no_plan: a.no_plan,
            u_h: a.u_h.iter().copied().collect(),
            human_goal: a.human_goal,
            progress: a.progress,
            blockers: a.blockers.clone(),
            bad: a.bad.clone(),
            from_here: a.product.from_here.clone(),
            visited: a.trace.visited.clone(),
            final_plan: a.trace.final_plan,
            trace_h: a.trace.h,
            done: a.trace.done,
            done_at: a.trace.done_at,
            why: a.trace.why.clone(),
            next_input: None,
        }
    }

    /// The snapshot announcing `input` for the agent's next step.
    pub(crate) fn announcing(mut self, input: Option<Vec<f64>>) -> Snapshot {
        self.next_input = input;
        self
    }

    /// Takes the input announced for the agent's next step out of the
    /// snapshot, leaving its state.
    pub(crate) fn take_announced(&mut self) -> Option<Vec<f64>> {
        self.next_input.take()
    }

    /// The region the agent is in.
    pub fn region(&self) -> RegionId {
        self.state.region
    }

    /// The agent's state.
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// The regions of the agent's current plan, in order.
    pub fn plan(&self) -> &[RegionId] {
        &self.plan
    }

    /// Whether the agent's task is done.
    pub fn is_done(&self) -> bool {
        self.done
    }

    /// On the wall clock, each process numbers the joint schedules it
    /// plans itself: an agent following a schedule this process does not
    /// have (under that number, with that agent) is, to this process,
    /// following its own plan.
    pub(crate) fn localise_group(&mut self, known: &dyn Fn(usize) -> bool) {
        if let Mode::Group(id) = self.mode {
            if !known(id) {
                self.mode = Mode::Plan;
            }
        }
    }

    /// Whether the snapshot fits agent `a` of mission `m` with `groups`
    /// joint schedules: the plant's dimensions, and every region, location,
    /// agent and schedule it names exists (a peer's message is input like
    /// any other; nothing it says may index out of bounds).
    fn fits(&self, m: &CheckedMission, a: &Agent<'_>, groups: usize) -> bool {
        let n_regions = m.regions.len();
        let region = |r: &RegionId| (r.0 as usize) < n_regions;
        let regions = |v: &[RegionId]| v.iter().all(region);
        let agent = |j: &usize| *j < m.agents.len();
        let location = |l: &LocationId| (l.0 as usize) < a.product.tahd.len();
        let mode = match &self.mode {
            Mode::Plan => true,
            Mode::Yield {
                route,
                yields_to,
                area,
                ..
            } => regions(route) && yields_to.iter().all(agent) && regions(area),
            Mode::Return { route, .. } => regions(route),
            Mode::Group(id) => *id < groups,
        };
        let obligations = match (&a.product.nested, &self.obligations) {
            (None, None) => true,
            (Some(f), Some(bs)) => bs.iter().all(|b| f.fits(&b.obligations)),
            _ => false,
        };
        self.x.len() == a.x.len()
            && self
                .next_input
                .as_ref()
                .is_none_or(|u| u.len() == a.u_h.len() && u.iter().all(|v| v.is_finite()))
            && obligations
            && self.u_h.len() == a.u_h.len()
            && mode
            && region(&self.state.region)
            && location(&self.state.location)
            && regions(&self.plan)
            && self.patrol.as_ref().is_none_or(|p| {
                regions(&p.cycle) && p.cycle_locs.iter().all(location) && p.period.is_finite()
            })
            && self.plan_locs.iter().all(location)
            && self.home.as_ref().is_none_or(region)
            && self.waiting.is_none_or(|w| agent(&w.on))
            && self.blocked_on.as_ref().is_none_or(agent)
            && self.human_goal.as_ref().is_none_or(region)
            && region(&self.progress.goal)
            && region(&self.progress.region)
            && self.blockers.iter().all(agent)
            && (self.bad.0 .0 == u32::MAX || location(&self.bad.0))
            && region(&self.bad.1)
            && regions(&self.bad.4)
            && self
                .from_here
                .as_ref()
                .is_none_or(|(r, steps)| region(r) && steps.iter().all(|(q, _)| region(q)))
            && self.visited.iter().all(|(r, _)| region(r))
    }

    /// Makes `a` (another process's agent) what its owner sent; `false`
    /// (and `a` unchanged) when the snapshot does not fit it (see
    /// [`Snapshot::fits`]).
    pub(crate) fn apply(self, m: &CheckedMission, a: &mut Agent<'_>, groups: usize) -> bool {
        if !self.fits(m, a, groups) {
            return false;
        }
        a.x = DVector::from_vec(self.x);
        a.hub = self.hub;
        a.state = self.state;
        a.tau_dc_dd = self.tau_dc_dd;
        a.obligations = self.obligations;
        a.patrol = self.patrol;
        a.plan = self.plan;
        a.plan_locs = self.plan_locs;
        a.latest = None;
        a.plan_end = self.plan_end;
        a.next = self.next;
        a.h = self.h;
        a.earlier = self.earlier;
        a.mode = self.mode;
        a.home = self.home;
        a.waiting = self.waiting;
        a.blocked_on = self.blocked_on;
        a.retry_at = self.retry_at;
        a.no_plan = self.no_plan;
        a.u_h = DVector::from_vec(self.u_h);
        a.human_goal = self.human_goal;
        a.progress = self.progress;
        a.blockers = self.blockers;
        a.bad = self.bad;
        a.product.from_here = self.from_here;
        a.trace.visited = self.visited;
        a.trace.final_plan = self.final_plan;
        a.trace.h = self.trace_h;
        a.trace.done = self.done;
        a.trace.done_at = self.done_at;
        a.trace.why = self.why;
        true
    }
}

/// What a restarted agent's process needs to rejoin a distributed run at
/// the start of round `k`: every agent's state after round `k - 1` (its
/// own as the others last saw it), the replicated coordinator's state and
/// the agents lost by then. The lowest-numbered agent still in the run
/// sends it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Resume {
    pub(crate) k: u64,
    pub(crate) agents: Vec<Snapshot>,
    pub(crate) coord: Coordinator,
    pub(crate) lost: Vec<usize>,
}

impl Resume {
    /// The round it resumes at.
    pub fn round(&self) -> u64 {
        self.k
    }
}

#[cfg(test)]
mod tests {
    use super::super::{new_agent, Models};
    use super::*;

    #[test]
    fn a_snapshot_naming_what_does_not_exist_is_refused_and_changes_nothing() {
        let text = include_str!("../../../examples/case_study.mission");
        let m = missionc_compiler::check(text).mission.unwrap();
        let models = Models::new(&m);
        let mut a = new_agent(&m, &models, &[], 0).unwrap();
        let good = Snapshot::of(&a);
        assert!(good.clone().apply(&m, &mut a, 0), "its own state fits");
        type Spoil = Box<dyn Fn(&mut Snapshot)>;
        let bad: Vec<(&str, Spoil)> = vec![
            ("region", Box::new(|s| s.state.region = RegionId(1_000_000))),
            (
                "location",
                Box::new(|s| s.state.location = LocationId(1 << 30)),
            ),
            ("plan", Box::new(|s| s.plan.push(RegionId(u32::MAX)))),
            ("blocker", Box::new(|s| s.blockers.push(99))),
            ("group", Box::new(|s| s.mode = Mode::Group(3))),
            (
                "visited",
                Box::new(|s| s.visited.push((RegionId(77_777), 1.0))),
            ),
            ("plant", Box::new(|s| s.x.push(0.0))),
        ];
        for (what, spoil) in bad {
            let mut s = good.clone();
            spoil(&mut s);
            assert!(!s.apply(&m, &mut a, 0), "a bad {what} was applied");
            assert_eq!(Snapshot::of(&a), good, "a refused {what} changed the agent");
        }
    }
}
