//! What a simulation records: samples, events, costs and the per-agent
//! traces.

use missionc_compiler::model::RegionId;

/// One recorded sample.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Sample {
    /// Time.
    pub t: f64,
    /// State.
    pub x: Vec<f64>,
    /// Region, if the state is in one.
    pub region: Option<RegionId>,
    /// Nominal input.
    pub u_r: Vec<f64>,
    /// Human input.
    pub u_h: Vec<f64>,
    /// Its weight.
    pub kappa: f64,
}

/// What happened.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum EventKind {
    /// The human changed its input.
    HumanInput,
    /// The agent's process was restarted and the agent resumed from the
    /// state it had last published (a distributed run's rejoin).
    Rejoined,
    /// A new estimate of h.
    HUpdate(f64),
    /// A new plan, and why.
    Replan(std::borrow::Cow<'static, str>),
    /// A re-plan found no plan; the agent holds and tries again.
    NoPlan(String),
    /// Held position before a region another agent occupies, from the
    /// event's time until `until` (one event per stretch).
    Wait {
        /// The agent (by index in the mission) it waited for.
        on: usize,
        /// When the stretch ended (or the last step of it so far).
        until: f64,
    },
    /// Moving out of the way (a temporary task) along this route, to let
    /// these agents pass.
    TemporaryTask {
        /// The regions to go through, the refuge last.
        route: Vec<RegionId>,
        /// The agents it yields to.
        yields_to: Vec<usize>,
    },
    /// A finished agent goes back to the region it finished in.
    Return(Vec<RegionId>),
    /// A deadlocked group planned jointly: its agents and the number of
    /// region moves of the joint schedule.
    GroupPlan {
        /// The agents of the group.
        agents: Vec<usize>,
        /// How many moves the schedule has.
        moves: usize,
    },
    /// The human's input was dropped for one step to keep the hard part.
    Shield,
    /// The task is done: the agent's automaton accepts.
    Done,
    /// A patrol's period `k` (from 1) ended where its cycle starts; `kept`
    /// when every eventuality was fed during it (SEMANTICS.md §12.6).
    Period {
        /// Which period.
        k: usize,
        /// Whether it met the patrol's obligations.
        kept: bool,
    },
    /// The hard part was broken (the agent stops there): see
    /// [`AgentTrace::broken`].
    Broken(String),
}

/// How a run broke an agent's hard part (SEMANTICS.md §10): the runtime
/// watches the continuous path between samples, not only the samples.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Broken {
    /// When (within the sample, for an entry between samples).
    pub t: f64,
    /// What broke it.
    pub kind: BrokenKind,
    /// The region entered, for an entry.
    pub region: Option<RegionId>,
    /// The state there.
    pub x: Vec<f64>,
    /// The plan's transition the agent was on: the region it was in and
    /// the one it was heading for.
    pub transition: (RegionId, RegionId),
}

/// What broke the hard part.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum BrokenKind {
    /// The path entered a region at a time the hard part forbids it.
    Entered,
    /// The path left the union of the workspace's regions.
    Left,
    /// A hard deadline passed (reading the current region now violates
    /// the hard part).
    Deadline,
}

impl BrokenKind {
    /// The name in JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            BrokenKind::Entered => "entered",
            BrokenKind::Left => "left_regions",
            BrokenKind::Deadline => "deadline",
        }
    }
}

/// A timed event.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Event {
    /// Time.
    pub t: f64,
    /// What.
    pub kind: EventKind,
}

/// `(dc, dd, dh)`.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Costs {
    /// Deadline part.
    pub dc: f64,
    /// Avoidance part.
    pub dd: f64,
    /// `h·dc + (1 − h)·dd`.
    pub dh: f64,
}

/// The trace of one agent.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AgentTrace {
    /// Its name.
    pub agent: String,
    /// Thinned samples.
    pub samples: Vec<Sample>,
    /// Events in order.
    pub events: Vec<Event>,
    /// Every region entry, in order, with its time.
    pub visited: Vec<(RegionId, f64)>,
    /// The first plan's costs.
    pub initial_plan: Costs,
    /// The last plan's costs: the real costs accrued when it was made plus
    /// the estimated costs of the rest (Table II's "final plan, estimate").
    pub final_plan: Costs,
    /// §4 cost of `visited` with the real entry times.
    pub real: Costs,
    /// The real cost of executing the initial plan: the agent simulated
    /// alone, with no human and no other agent (Table II's "initial plan,
    /// real").
    pub initial_real: Costs,
    /// The first plan's regions.
    pub initial_regions: Vec<RegionId>,
    /// The first plan's estimated entry times, one per region.
    pub initial_times: Vec<f64>,
    /// The estimate of h at the end.
    pub h: f64,
    /// Whether the task was completed: the agent's automaton reached an
    /// accepting location.
    pub done: bool,
    /// When the task was completed.
    pub done_at: Option<f64>,
    /// Why an agent not done did not finish (its last obstacle), if known.
    pub why: Option<String>,
    /// Whether and how the run broke the hard part.
    #[serde(default)]
    pub broken: Option<Broken>,
}

impl AgentTrace {
    /// The entry of agent `name` of which nothing is known (its process
    /// ended before anyone saw it): no samples, no regions, not done, its
    /// estimate of h the one it started with.
    pub fn unknown(name: &str, h: f64) -> AgentTrace {
        AgentTrace {
            agent: name.to_string(),
            samples: Vec::new(),
            events: Vec::new(),
            visited: Vec::new(),
            initial_plan: Costs::default(),
            final_plan: Costs::default(),
            real: Costs::default(),
            initial_real: Costs::default(),
            initial_regions: Vec::new(),
            initial_times: Vec::new(),
            h,
            done: false,
            done_at: None,
            why: None,
            broken: None,
        }
    }
}

/// The whole simulation.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Trace {
    /// The mission's name.
    pub mission: Option<String>,
    /// The integration step.
    pub dt: f64,
    /// One trace per agent.
    pub agents: Vec<AgentTrace>,
    /// When the run stopped (the horizon, or when every agent was done);
    /// an agent not done is charged up to here.
    pub end: f64,
}
