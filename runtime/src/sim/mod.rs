//! The multi-agent simulation.
//!
//! Every agent is integrated with the exact zero-order hold at `dt`, driven
//! by the nominal loop of `missionc_compiler::timing` (towards the centre of
//! its region until the hub, then towards the next region of its plan), the
//! loop whose times the transition system bounds (docs/timing.md). The
//! rooms:
//!
//! - `agent`: an agent's state and plan, re-planning from where it is
//!   through the compiler's search, when it is done (its automaton
//!   accepts), its priority;
//! - `motion`: one agent's step (Algorithm 3's re-plan around an occupied
//!   region, then a wait; entering a region);
//! - `human`: simulated humans (a script, or an operator of known `h`);
//! - `slack`: the deadline-aware κ's factor (the slack of the pending hard
//!   deadlines);
//! - `shield`: κ and the shielded step that keeps the hard part and never
//!   enters another agent's region;
//! - `coord`: the wait-for graph, deadlocks, priorities and temporary tasks;
//! - `group`: joint schedules of deadlocked groups;
//! - `costs` and `trace`: what the run cost and what it records;
//! - `snapshot`, `rounds` and `live`: one agent per process (`missionc
//!   agent`), in rounds on the shared clock (`simulate_as`, `rounds`) or
//!   on the wall clock with claims on regions (`simulate_live`).
//!
//! Agents act in declaration order and the coordinator acts every
//! `wait_step`, so runs are deterministic.

mod agent;
mod coord;
mod costs;
mod group;
mod human;
mod lacam;
mod live;
mod motion;
mod patrol;
mod rounds;
mod schedule;
mod shield;
mod slack;
mod snapshot;
mod swap;
mod trace;
mod watch;

pub use agent::DEAD_END_LABELS;
pub use coord::LIVELOCK_WAITS;
pub use costs::{real_costs, real_costs_until};
pub use group::{MAX_GROUP_AGENTS, MAX_GROUP_NODES};
pub use live::{simulate_live, Grant, Live};
pub use snapshot::{Resume, Snapshot};
pub use trace::{AgentTrace, Broken, BrokenKind, Costs, Event, EventKind, Sample, Trace};
pub use watch::WATCH_PIECES;

use agent::{time_bounds, Agent, Mode};
use coord::Coordinator;
use costs::of_plan;
use missionc_compiler::learn::Line;
use missionc_compiler::model::{CheckedMission, RegionId};
use missionc_compiler::plan::{AgentModel, Search};
use missionc_compiler::tahd::LocationId;
use missionc_compiler::timing::NominalLoop;
use missionc_compiler::wts::center;
use nalgebra::DVector;

pub use missionc_diagnostics::limits::MAX_SIM_STEPS;

/// Why a simulation could not run.
#[derive(Clone, Debug, PartialEq)]
pub enum SimError {
    /// `agents × horizon / dt` is over [`MAX_SIM_STEPS`].
    TooManySteps(usize),
    /// An agent has no plan from its start.
    NoPlan(String),
    /// An agent's plant has no nominal controller (B not of full row rank).
    NoController(String),
    /// The state a rejoining agent was handed is not of this mission.
    Resume,
    /// The agent's process was paused past its lease (so the others may
    /// have taken it for lost) and was not taken back within the join
    /// time.
    Fenced,
}

/// What a process that may have been paused past its lease does
/// ([`Peers::fence`]).
pub enum Fence {
    /// It was not paused: a peer that fell silent is lost.
    Clear,
    /// It was paused, asked to be taken back, and was handed the state
    /// of the run: it resumes from there, as a restarted process does.
    Rejoined(Box<Resume>),
    /// It was paused and no one took it back.
    Failed,
}

/// The TAhd and WTS of each agent, built once; the simulation borrows them.
pub struct Models(Vec<AgentModel>);

impl Models {
    /// Builds the models of every agent.
    pub fn new(m: &CheckedMission) -> Models {
        Models(AgentModel::all(m))
    }
}

/// Time-stamped human inputs replayed for one agent (`operator … { script
/// "…"; }`): `(t, u_h)` sorted by `t`, each held until the next.
pub type Script = Vec<(f64, Vec<f64>)>;

/// Parses a script file's text, CSV read with the `csv` crate: records
/// `t, u1, u2, …`; an optional header line of names first (`t,ux,uy`);
/// `#` starts a comment to the end of its line; blank lines are skipped.
/// Errors name the line and, for a field, its column.
pub fn parse_script(text: &str, inputs: usize) -> Result<Script, String> {
    // Comments go before the CSV reader sees the text; line numbers stay.
    let cleaned: Vec<&str> = text
        .lines()
        .map(|l| l.split('#').next().unwrap_or(""))
        .collect();
    let cleaned = cleaned.join("\n");
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(cleaned.as_bytes());
    let mut out: Script = Vec::new();
    let mut first = true;
    for record in reader.records() {
        let record = record.map_err(|e| e.to_string())?;
        let line = record.position().map_or(0, csv::Position::line);
        if record.iter().all(str::is_empty) {
            continue;
        }
        let header = first && record.iter().all(|f| f.parse::<f64>().is_err());
        first = false;
        if record.len() != inputs + 1 {
            return Err(format!(
                "line {line}: {} {}; expected `t` and {inputs} inputs",
                record.len(),
                if header { "column names" } else { "fields" }
            ));
        }
        if header {
            continue;
        }
        let mut nums = Vec::with_capacity(record.len());
        for (c, f) in record.iter().enumerate() {
            let x: f64 = f
                .parse()
                .map_err(|_| format!("line {line}, column {}: `{f}` is not a number", c + 1))?;
            if !x.is_finite() {
                return Err(format!(
                    "line {line}, column {}: `{f}` is not finite",
                    c + 1
                ));
            }
            nums.push(x);
        }
        if out.last().is_some_and(|(t, _)| nums[0] < *t) {
            return Err(format!("line {line}: times must not decrease"));
        }
        out.push((nums[0], nums[1..].to_vec()));
    }
    Ok(out)
}

/// Runs the mission's simulation with no scripted humans.
pub fn simulate(m: &CheckedMission, models: &Models) -> Result<Trace, SimError> {
    simulate_with(m, models, &[], &mut |_| {})
}

/// Runs the mission's simulation; `scripts[i]` replays agent `i`'s
/// operator script (the CLI reads the files: the runtime does no IO), and
/// `progress` is told the fraction of the horizon done, now and then.
pub fn simulate_with(
    m: &CheckedMission,
    models: &Models,
    scripts: &[Option<Script>],
    progress: &mut dyn FnMut(f64),
) -> Result<Trace, SimError> {
    simulate_keeping(m, models, scripts, progress, Control::ALL)
}

/// What a run keeps and when it stops early.
#[derive(Clone, Copy)]
pub struct Control<'a> {
    /// Whether the samples are kept: without them (a summary, no trace
    /// written) the run's memory does not grow with simulated time, only
    /// with its events and region entries.
    pub samples: bool,
    /// Asked before every step: `true` stops the run there (a signal); the
    /// trace is whole up to then, and each agent not done says so.
    pub stop: &'a dyn Fn() -> bool,
    /// A person steering agents as the run goes (`missionc console`).
    pub live: Option<&'a dyn LiveInput>,
}

impl Control<'static> {
    /// Every sample, never stopped.
    pub const ALL: Control<'static> = Control {
        samples: true,
        stop: &|| false,
        live: None,
    };
}

/// People steering agents while the run goes (`missionc console`): their
/// inputs join the agents' operator scripts at the step they arrive in, so
/// the scripts recorded replay the run exactly (`simulate --script`).
pub trait LiveInput {
    /// Before step `k` (at time `t`): waits until the step is due on the
    /// wall clock and gives the inputs that came since the last call, as
    /// `(agent index, u_h)`; each holds until that agent's next. An input
    /// for an agent without a script (no `script`/operator, not steered)
    /// starts one.
    fn inputs(&self, k: usize, t: f64) -> Vec<(usize, Vec<f64>)>;
    /// Whether it wants to see the agents after this step (every agent
    /// done or broken: it is always shown the last).
    fn due(&self) -> bool;
    /// After a step (at time `t`) it was due: every agent as it is now.
    fn after(&self, t: f64, agents: &[LiveAgent<'_>]);
}

/// An agent as a [`LiveInput`] sees it after a step.
pub struct LiveAgent<'a> {
    /// Its mission index.
    pub index: usize,
    /// Its state.
    pub x: &'a [f64],
    /// The region it is in.
    pub region: RegionId,
    /// The human input it holds.
    pub u_h: &'a [f64],
    /// κ at its last sample (the human's authority).
    pub kappa: f64,
    /// Its learned preference.
    pub h: f64,
    /// The regions its plan still goes through (its next first).
    pub plan: &'a [RegionId],
    /// Its earliest pending hard deadline (absolute; infinite if none).
    pub hard_deadline: f64,
    /// What it has cost so far (§4, a pending deadline charged up to now).
    pub costs: Costs,
    /// Its trace so far: events, region entries, done, broken.
    pub trace: &'a AgentTrace,
}

/// [`simulate_with`] under `control`.
pub fn simulate_keeping(
    m: &CheckedMission,
    models: &Models,
    scripts: &[Option<Script>],
    progress: &mut dyn FnMut(f64),
    control: Control<'_>,
) -> Result<Trace, SimError> {
    let mut trace = run(m, models, scripts, progress, None, None, control)?;
    let alone = without_humans(m);
    for (i, a) in trace.agents.iter_mut().enumerate() {
        a.initial_real = initial_real(&alone, models, i)?;
    }
    Ok(trace)
}

/// What an adversarial human sees when it chooses its input: the time, the
/// agent's state, the controller's input `u_r`, the region it is in and the
/// one it heads for.
pub struct View<'a> {
    /// Time.
    pub t: f64,
    /// State.
    pub x: &'a [f64],
    /// The nominal input of this step.
    pub u_r: &'a [f64],
    /// The region the agent is in.
    pub region: RegionId,
    /// The region its controller heads for.
    pub heading: RegionId,
}

/// A human that chooses its input from what it sees (the verifier's
/// search for a run that breaks the hard part); the runtime bounds it by
/// the agent's `human.u_max`, weighs it by κ, and records it.
pub trait Adversary {
    /// The human input now.
    fn input(&mut self, view: &View<'_>) -> Vec<f64>;
}

/// Runs the mission with agent `agent`'s human input chosen by
/// `adversary` (in place of its operator), until that agent is done, its
/// hard part is broken, or the horizon. No `initial_real`.
pub fn simulate_against(
    m: &CheckedMission,
    models: &Models,
    agent: usize,
    adversary: &mut dyn Adversary,
) -> Result<Trace, SimError> {
    let mut m = m.clone();
    m.operators.retain(|o| o.agent != agent);
    run_against(
        &m,
        models,
        &[],
        &mut |_| {},
        None,
        None,
        Some((agent, adversary)),
        Control::ALL,
    )
}

/// Runs the mission with these scripts, without Table II's
/// `initial_real` runs: a replay of a human's input.
pub fn simulate_scripted(
    m: &CheckedMission,
    models: &Models,
    scripts: &[Option<Script>],
) -> Result<Trace, SimError> {
    run(m, models, scripts, &mut |_| {}, None, None, Control::ALL)
}

/// The mission with no operators, for [`initial_real`].
fn without_humans(m: &CheckedMission) -> CheckedMission {
    CheckedMission {
        operators: Vec::new(),
        ..m.clone()
    }
}

/// Table II's "initial plan, real" of agent `i`: its initial plan executed
/// alone, with no human and no other agent in the way (`alone` is the
/// mission [`without_humans`]).
fn initial_real(alone: &CheckedMission, models: &Models, i: usize) -> Result<Costs, SimError> {
    let control = Control {
        samples: false,
        stop: &|| false,
        live: None,
    };
    let plain = run(alone, models, &[], &mut |_| {}, Some(i), None, control)?;
    Ok(plain
        .agents
        .into_iter()
        .next()
        .map_or_else(Costs::default, |p| p.real))
}

/// The other agents of a distributed run, as one agent's process sees them
/// (`missionc agent`): it steps its own agent and takes every other agent's
/// state after its step from the network.
pub trait Peers {
    /// The mission index of this process's agent.
    fn me(&self) -> usize;
    /// Sends the own agent's state after its step `k`.
    fn publish(&mut self, k: usize, snapshot: &Snapshot);
    /// Agent `s`'s state after its step `k`, waiting for it; `None` when
    /// `s` is lost (its messages stopped): it stays where it was, a static
    /// obstacle, for the rest of the run.
    fn receive(&mut self, s: usize, k: usize) -> Option<Snapshot>;
    /// At the start of round `k`: the lost agents that come back in it
    /// (restarted processes that asked to rejoin, readmitted by the
    /// lowest-numbered agent still in the run, the *leader*). `lost` is
    /// this process's list.
    fn returning(&mut self, _k: usize, _lost: &[usize]) -> Vec<usize> {
        Vec::new()
    }
    /// In the leader's process: hands the returning agents `to` the state
    /// at the start of the round they return in.
    fn resume(&mut self, _to: &[usize], _state: &Resume) {}
    /// The own agent's human input from the network (a topic), if one came
    /// since the last call; it holds until the next.
    fn human(&mut self) -> Option<Vec<f64>> {
        None
    }
    /// Asked when a peer seems gone (and at the start of each round):
    /// whether this process itself was paused past its lease, in which
    /// case the others may have taken it for lost, and it rejoins instead
    /// of taking them for lost ("fencing").
    fn fence(&mut self) -> Fence {
        Fence::Clear
    }
    /// Agent `s`'s state after its step `k`, as its owner sent it, is not
    /// what this process computed for it (the owner's wins). With every
    /// message delivered and no restart, never.
    fn diverged(&mut self, _s: usize, _k: usize) {}
}

/// One agent's part of a distributed run: the same rounds as
/// [`simulate_with`] (the agents step in declaration order, the
/// coordinator acts every `wait_step`), the own agent stepped here and the
/// others' states taken from `peers` in their turn, so with every message
/// delivered the run is [`simulate_with`]'s. The coordinator runs in every
/// process on the same states and so decides the same. Returns the whole
/// trace as this process saw it; only the own agent's entry (with its
/// samples, events and `initial_real`) is this process's to report, and
/// the indices of the agents lost during the run.
///
/// With `resume`, the agent's process was restarted: the run starts at
/// the round the state it was handed is of, every agent as that state says
/// (the own agent as the others last saw it), with a `Rejoined` event.
pub fn simulate_as(
    m: &CheckedMission,
    models: &Models,
    scripts: &[Option<Script>],
    peers: &mut dyn Peers,
    resume: Option<Resume>,
) -> Result<(Trace, Vec<usize>), SimError> {
    let me = peers.me();
    let mut lost = Vec::new();
    let mut trace = run(
        m,
        models,
        scripts,
        &mut |_| {},
        None,
        Some((peers, &mut lost, resume)),
        Control::ALL,
    )?;
    if let Some(a) = trace.agents.get_mut(me) {
        a.initial_real = initial_real(&without_humans(m), models, me)?;
    }
    Ok((trace, lost))
}

/// Takes back the agents returning in round `k` (their processes
/// restarted); the leader (the lowest-numbered agent not lost) hands them
/// the state at the start of the round. Returns the agents back.
fn readmit(
    p: &mut dyn Peers,
    lost: &mut Vec<usize>,
    k: usize,
    agents: &[Agent<'_>],
    coord: &Coordinator,
) -> Vec<usize> {
    let back = p.returning(k, lost);
    if back.is_empty() {
        return back;
    }
    let leader = agents.iter().map(|a| a.index).find(|i| !lost.contains(i));
    lost.retain(|x| !back.contains(x));
    if leader == Some(p.me()) {
        p.resume(
            &back,
            &Resume {
                k: k as u64,
                agents: agents.iter().map(Snapshot::of).collect(),
                coord: coord.clone(),
                lost: lost.clone(),
            },
        );
    }
    back
}

/// After a paused process was taken back at time `t`: its own samples and
/// events from `t` on (computed before the pause, in rounds the others
/// never saw) are dropped, and who is lost and where everyone is are what
/// it was handed.
fn rejoined(
    agents: &mut [Agent<'_>],
    occupied: &mut [Option<usize>],
    lost: &[usize],
    me: usize,
    t: f64,
) {
    occupied.iter_mut().for_each(|o| *o = None);
    for a in agents.iter_mut() {
        a.lost = lost.contains(&a.index);
        occupied[a.state.region.0 as usize] = Some(a.index);
        if a.index == me {
            a.trace.samples.retain(|x| x.t < t);
            let ev = a.trace.events.pop();
            a.trace.events.retain(|e| e.t < t);
            a.trace.events.extend(ev);
        }
    }
}

/// Makes the run what the rejoining agent `me` was handed, with a
/// `Rejoined` event in its trace; the round it starts at and the agents
/// lost by then.
fn resume(
    m: &CheckedMission,
    agents: &mut [Agent<'_>],
    coord: &mut Coordinator,
    me: usize,
    r: Resume,
) -> Result<(usize, Vec<usize>), SimError> {
    if r.agents.len() != agents.len() || r.coord.slot != coord.slot || !r.coord.fits(m) {
        return Err(SimError::Resume);
    }
    let groups = r.coord.groups();
    for (a, snap) in agents.iter_mut().zip(r.agents) {
        if !snap.apply(m, a, groups) {
            return Err(SimError::Resume);
        }
    }
    *coord = r.coord;
    let first = usize::try_from(r.k).map_err(|_| SimError::Resume)?;
    if let Some(a) = agents.iter_mut().find(|a| a.index == me) {
        a.trace.events.push(Event {
            t: first as f64 * m.simulation.dt,
            kind: EventKind::Rejoined,
        });
    }
    Ok((first, r.lost.into_iter().filter(|&j| j != me).collect()))
}

/// The steps of a run of `horizon / dt`, in a process that steps
/// `agents` agents; refused over [`MAX_SIM_STEPS`] agent-steps.
fn step_count(m: &CheckedMission, agents: usize) -> Result<usize, SimError> {
    let sim = m.simulation;
    let steps = (sim.horizon / sim.dt).ceil();
    let agent_steps = steps * agents.max(1) as f64;
    if steps.is_nan() || agent_steps > MAX_SIM_STEPS as f64 {
        return Err(SimError::TooManySteps(
            agent_steps.min(usize::MAX as f64) as usize
        ));
    }
    Ok(steps as usize)
}

fn new_agent<'a>(
    m: &'a CheckedMission,
    models: &'a Models,
    scripts: &[Option<Script>],
    i: usize,
) -> Result<Agent<'a>, SimError> {
    let a = &m.agents[i];
    let sim = m.simulation;
    let product = models.0[i].product(m, a);
    let plant = &m.dynamics[a.dynamics];
    let nominal =
        NominalLoop::new(plant, sim.dt).ok_or_else(|| SimError::NoController(a.name.clone()))?;
    let start = product
        .begin()
        .map_err(|_| SimError::NoPlan(a.name.clone()))?;
    let plan = product
        .plan(&start, a.preference.h, Search::Exact)
        .map_err(|_| SimError::NoPlan(a.name.clone()))?;
    let regions: Vec<RegionId> = plan.steps.iter().map(|s| s.state.region).collect();
    let c = of_plan(&plan, a.preference.h);
    let n = plant.b.ncols();
    Ok(Agent {
        index: i,
        bounds: time_bounds(product.tahd),
        nominal,
        x: center(m, a.start),
        human: scripts.get(i).is_some_and(Option::is_some)
            || m.operators.iter().any(|o| o.agent == i),
        hub: true,
        state: start.state,
        tau_dc_dd: (0.0, 0.0),
        obligations: start.obligations.clone(),
        patrol: patrol::Patrol::of_plan(&plan),
        plan: regions.clone(),
        plan_locs: plan.steps.iter().map(|s| s.state.location).collect(),
        plan_end: plan.steps.last().map_or(0.0, |s| s.time),
        next: 1,
        h: a.preference.h,
        earlier: vec![Line {
            dc: plan.dc,
            dd: plan.dd,
        }],
        trace: AgentTrace {
            agent: a.name.clone(),
            samples: Vec::new(),
            events: Vec::new(),
            visited: vec![(a.start, 0.0)],
            initial_plan: c,
            final_plan: c,
            real: Costs::default(),
            initial_real: Costs::default(),
            initial_regions: regions,
            initial_times: plan.steps.iter().map(|s| s.time).collect(),
            h: a.preference.h,
            done: false,
            done_at: None,
            why: None,
            broken: None,
        },
        mode: Mode::Plan,
        home: None,
        waiting: None,
        blocked_on: None,
        retry_at: 0.0,
        no_plan: false,
        u_h: DVector::zeros(n),
        human_goal: None,
        progress: agent::Progress {
            goal: a.start,
            best: u32::MAX,
            since: 0.0,
            region: a.start,
            hops: u32::MAX,
        },
        blockers: Vec::new(),
        bad: (
            LocationId(u32::MAX),
            a.start,
            0,
            f64::NEG_INFINITY,
            Vec::new(),
        ),
        fine: (plant.a.amax() != 0.0)
            .then(|| crate::dynamics::Discretised::new(plant, sim.dt / watch::WATCH_PIECES as f64)),
        gate: 1.0,
        latest: None,
        ways: std::collections::HashMap::new(),
        lost: false,
        pushed_into: None,
        product,
    })
}

fn run(
    m: &CheckedMission,
    models: &Models,
    scripts: &[Option<Script>],
    progress: &mut dyn FnMut(f64),
    only: Option<usize>,
    peers: Option<(&mut dyn Peers, &mut Vec<usize>, Option<Resume>)>,
    control: Control<'_>,
) -> Result<Trace, SimError> {
    run_against(m, models, scripts, progress, only, peers, None, control)
}

#[allow(clippy::too_many_arguments)]
fn run_against(
    m: &CheckedMission,
    models: &Models,
    scripts: &[Option<Script>],
    progress: &mut dyn FnMut(f64),
    only: Option<usize>,
    peers: Option<(&mut dyn Peers, &mut Vec<usize>, Option<Resume>)>,
    mut adversary: Option<(usize, &mut dyn Adversary)>,
    control: Control<'_>,
) -> Result<Trace, SimError> {
    let sim = m.simulation;
    let steps = step_count(m, m.agents.len())?;
    let thin = ((0.005 / sim.dt).round() as usize).max(1);
    let mut agents: Vec<Agent<'_>> = Vec::new();
    for i in 0..m.agents.len() {
        if only.is_none_or(|j| j == i) {
            let mut a = new_agent(m, models, scripts, i)?;
            if adversary.as_ref().is_some_and(|(j, _)| *j == i) {
                a.human = true;
            }
            agents.push(a);
        }
    }
    let mut coord = Coordinator::new(&agents, m.agents.len());
    let (mut peers, mut first) = match peers {
        Some((p, lost, Some(r))) => {
            let first = resume(m, &mut agents, &mut coord, p.me(), r)?;
            *lost = first.1;
            (Some((p, lost)), first.0)
        }
        Some((p, lost, None)) => (Some((p, lost)), 0),
        None => (None, 0),
    };
    let mut occupied: Vec<Option<usize>> = vec![None; m.regions.len()];
    for a in &agents {
        occupied[a.state.region.0 as usize] = Some(a.index);
    }
    let human_every = ((sim.human_period / sim.dt).round() as usize).max(1);
    let wait_every = ((sim.wait_step / sim.dt).round() as usize).max(1);
    let report_every = (steps / 200).max(1);
    // With people steering, or human inputs from the network, the scripts
    // grow as the inputs come.
    let growing = control.live.is_some() || peers.is_some();
    let mut grown: Vec<Option<Script>> = if growing {
        let mut g = scripts.to_vec();
        g.resize(m.agents.len(), None);
        g
    } else {
        Vec::new()
    };
    // Only a distributed run keeps replicas (a run of one agent of many,
    // as `initial_real`'s, must not cost the many).
    let mut replicas = rounds::Replicas::new(if peers.is_some() { m.agents.len() } else { 0 });
    // The time the run stops at (the horizon, or when every agent is done).
    let mut end = 0.0;
    let mut stopped = None;
    let mut k = first;
    'rounds: while k <= steps {
        let t = k as f64 * sim.dt;
        if (control.stop)() {
            stopped = Some(t);
            end = t;
            break;
        }
        end = t + sim.dt;
        if let Some((p, lost)) = &mut peers {
            replicas.check_fence(&mut **p);
            if let Some(r) = replicas.rejoined()? {
                let (f, l) = resume(m, &mut agents, &mut coord, p.me(), *r)?;
                (first, k) = (f, f);
                **lost = l;
                rejoined(&mut agents, &mut occupied, lost, p.me(), f as f64 * sim.dt);
                replicas = rounds::Replicas::new(m.agents.len());
                continue 'rounds;
            }
            let back = readmit(&mut **p, lost, k, &agents, &coord);
            for a in agents.iter_mut().filter(|a| back.contains(&a.index)) {
                a.lost = false;
            }
            replicas.returned(back);
            // The states after the last round of the agents this process
            // steps itself, before the coordinator reads them.
            replicas.start_round(
                m,
                &mut **p,
                lost,
                (&mut agents, &coord),
                (&mut grown, &mut occupied),
                (k, first),
            );
            if replicas.fenced() {
                continue 'rounds;
            }
        }
        if k % report_every == 0 {
            progress(k as f64 / steps.max(1) as f64);
        }
        if let Some(live) = control.live {
            for (j, u) in live.inputs(k, t) {
                if let Some(sc) = grown.get_mut(j) {
                    sc.get_or_insert_with(Vec::new).push((t, u));
                }
            }
        }
        if agents.len() > 1 && k.is_multiple_of(wait_every) {
            coord.tick(m, &mut agents, &occupied, t);
        }
        for s in 0..agents.len() {
            let want = coord.want(&agents[s]);
            let before = agents[s].state.region;
            let who = agents[s].index;
            // In a distributed run: whether this process steps the agent
            // (its own, or one before it) or takes its state.
            let stepped = match &mut peers {
                Some((p, _)) if p.me() == who => {
                    replicas.own_input(&mut grown[who], t);
                    true
                }
                Some((p, lost)) if replicas.computes(p.me(), who) => !lost.contains(&who),
                Some((p, lost)) if !lost.contains(&who) => {
                    let ok =
                        replicas.receive(m, &mut **p, &mut agents[s], &coord, &mut grown[who], k);
                    if !ok && replicas.fenced() {
                        // This process was the one paused: it rejoins at
                        // the top of the loop, from what it is handed.
                        continue 'rounds;
                    }
                    if !ok {
                        lost.push(who);
                        replicas.lose(m, &mut agents[s], &coord);
                    }
                    false
                }
                Some(_) => false,
                None => true,
            };
            if stepped {
                let script = if growing {
                    grown.get(who).and_then(|x| x.as_ref())
                } else {
                    scripts.get(who).and_then(|x| x.as_ref())
                };
                let cx = motion::Ctx {
                    t,
                    k,
                    human_every,
                    // A process keeps the samples of its own agent only.
                    record: control.samples
                        && k.is_multiple_of(thin)
                        && peers.as_ref().is_none_or(|(p, _)| p.me() == who),
                    script,
                    occupied: &occupied,
                    allowed: &|_| true,
                };
                let adv = match &mut adversary {
                    Some((j, adv)) if *j == who => Some(&mut **adv),
                    _ => None,
                };
                motion::step(m, &mut agents[s], &cx, want, adv);
                if let Some((p, _)) = &mut peers {
                    if p.me() == who {
                        replicas.publish(&mut **p, k, &agents[s]);
                    } else {
                        replicas.stepped(&agents[s]);
                    }
                }
            }
            let after = agents[s].state.region;
            if after != before {
                occupied[before.0 as usize] = None;
                occupied[after.0 as usize] = Some(agents[s].index);
            }
            coord.after_step(m, &mut agents, s, t);
        }
        let over = agents.iter().all(|a| a.trace.done || a.stopped());
        if let Some(live) = control.live.filter(|l| over || l.due()) {
            let views: Vec<LiveAgent<'_>> = agents
                .iter()
                .map(|a| LiveAgent {
                    index: a.index,
                    x: a.x.as_slice(),
                    region: a.state.region,
                    u_h: a.u_h.as_slice(),
                    kappa: a.trace.samples.last().map_or(0.0, |s| s.kappa),
                    h: a.h,
                    plan: a.path_ahead(),
                    hard_deadline: a.deadlines(t).0,
                    costs: real_costs_until(
                        &a.product,
                        &a.trace.visited,
                        a.h,
                        (!a.trace.done).then_some(t),
                    )
                    .unwrap_or_default(),
                    trace: &a.trace,
                })
                .collect();
            live.after(t, &views);
        }
        if over {
            break;
        }
        // A run against an adversary ends when its agent is done or broken.
        if let Some((j, _)) = &adversary {
            if agents
                .iter()
                .find(|a| a.index == *j)
                .is_some_and(|a| a.trace.done || a.trace.broken.is_some())
            {
                break;
            }
        }
        k += 1;
    }
    Ok(Trace {
        mission: m.name.clone(),
        dt: sim.dt,
        agents: traces(m, agents, end, stopped),
        end,
    })
}

/// The agents' traces at the end of a run that stopped at `end`, with
/// what they really cost and why the unfinished ones did not finish.
fn traces(
    m: &CheckedMission,
    agents: Vec<Agent<'_>>,
    end: f64,
    stopped: Option<f64>,
) -> Vec<AgentTrace> {
    let mut out = Vec::new();
    for a in agents {
        // An agent still under way at the end is charged up to the end.
        let until = (!a.trace.done).then_some(end);
        let real = real_costs_until(&a.product, &a.trace.visited, a.h, until).unwrap_or_default();
        let mut tr = a.trace;
        tr.real = real;
        tr.h = a.h;
        // A patrol runs until the horizon: done at its first period kept
        // (SEMANTICS.md §12.6), unless the run broke.
        let kept = a.patrol.as_ref().and_then(|p| p.first_kept);
        if let (Some(at), false, None) = (kept, tr.done, &tr.broken) {
            tr.done = true;
            tr.done_at = Some(at);
            tr.why = None;
        }
        if !tr.done && tr.why.is_none() {
            if let Some(p) = a.patrol.as_ref().filter(|_| tr.broken.is_none()) {
                tr.why = Some(match p.begun {
                    0 | 1 => "patrolling: no period of its cycle completed when the run ended"
                        .to_string(),
                    _ => "patrolling: no period of its cycle fed every eventuality".to_string(),
                });
            }
        }
        if let (Some(at), false) = (stopped, tr.done) {
            let before = tr.why.take().map_or(String::new(), |w| format!(" ({w})"));
            tr.why = Some(format!(
                "the run was stopped at t = {at:.3} before it finished{before}"
            ));
        }
        if !tr.done && tr.why.is_none() {
            tr.why = Some(match a.waiting {
                Some(w) => format!(
                    "waiting since t = {:.3} to enter a region `{}` occupies",
                    w.since, m.agents[w.on].name
                ),
                None => "still on its way when the run ended".to_string(),
            });
        }
        out.push(tr);
    }
    out
}
