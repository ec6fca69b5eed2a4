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
use missionc_compiler::model::RegionId;
use missionc_compiler::plan::State;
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
    plan: Vec<RegionId>,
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
}

impl Snapshot {
    /// The agent's state now.
    pub(crate) fn of(a: &Agent<'_>) -> Snapshot {
        Snapshot {
            x: a.x.iter().copied().collect(),
            hub: a.hub,
            state: a.state,
            tau_dc_dd: a.tau_dc_dd,
            plan: a.plan.clone(),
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
        }
    }

    /// The region the agent is in.
    pub fn region(&self) -> RegionId {
        self.state.region
    }

    /// Makes `a` (another process's agent) what its owner sent; `false`
    /// when the snapshot does not fit it (another plant's dimensions).
    pub(crate) fn apply(self, a: &mut Agent<'_>) -> bool {
        if self.x.len() != a.x.len() || self.u_h.len() != a.u_h.len() {
            return false;
        }
        a.x = DVector::from_vec(self.x);
        a.hub = self.hub;
        a.state = self.state;
        a.tau_dc_dd = self.tau_dc_dd;
        a.plan = self.plan;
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
