//! The multi-agent simulation loop.
//!
//! Every agent is integrated with the exact zero-order hold at `dt`, driven
//! by the nominal loop of `missionc_compiler::timing` (towards the centre of
//! its region until the hub, then towards the next region of its plan), the
//! loop whose times the transition system bounds (docs/timing.md). A
//! simulated human (`operator … { true_h = …; }`) compares, every
//! `human_period`, the agent's plan with the plan optimal for its own `h` and
//! pushes towards the region it prefers, until the agent has entered it; the
//! push is weighted by `κ` (eq. 6) with `d_t` measured to the regions near
//! the agent whose entry now would violate the hard specification or leave
//! no plan at that time (`Q_T^t`). A step that would still enter such a
//! region is taken without the human's input (a shield), so the hard
//! specification holds whatever the human does. When the region sequence
//! changes the agent learns `h` and re-plans. Before entering a region
//! another agent occupies, an agent holds its position and re-plans around it
//! (Algorithm 3); after `wait_max` it moves out of the way to a free
//! neighbouring region and then re-plans its task; when a wait ends it
//! re-plans. Every re-plan starts from the agent's state, with the costs
//! accrued so far and its first step timed from where the agent is. Agents
//! act in declaration order, so runs are deterministic.

use crate::dynamics::{inside, locate};
use crate::mixed::{box_distance, box_gap, kappa};
use missionc_compiler::learn::{learn, Learner, Line};
use missionc_compiler::model::{CheckedMission, OperatorKind, RegionId};
use missionc_compiler::plan::{step_cost, AgentModel, Plan, Product, Search, Start, State};
use missionc_compiler::tahd::{LocationId, Step, Tahd};
use missionc_compiler::timing::{first_steps, NominalLoop};
use missionc_compiler::wts::{center, ARRIVAL_TOLERANCE};
use nalgebra::DVector;

/// Most agent-steps of one simulation: `agents × horizon / dt` is checked
/// against it before anything runs, so a huge horizon or a tiny `dt` is an
/// error, not a hang.
pub const MAX_SIM_STEPS: usize = 20_000_000;

/// Most labels one dead-end check (is there still a plan after entering a
/// region now?) may create; past it the region counts as not a dead end.
pub const DEAD_END_LABELS: usize = 100_000;

/// One recorded sample.
#[derive(Clone, Debug, PartialEq)]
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
#[derive(Clone, Debug, PartialEq)]
pub enum EventKind {
    /// The human changed its input.
    HumanInput,
    /// A new estimate of h.
    HUpdate(f64),
    /// A new plan, and why.
    Replan(&'static str),
    /// Holding position before an occupied region.
    Wait,
    /// Moving out of the way to this region.
    TemporaryTask(RegionId),
    /// The human's input was dropped for one step to keep the hard part.
    Shield,
    /// The task is done.
    Done,
}

/// A timed event.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    /// Time.
    pub t: f64,
    /// What.
    pub kind: EventKind,
}

/// `(dc, dd, dh)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Costs {
    /// Deadline part.
    pub dc: f64,
    /// Avoidance part.
    pub dd: f64,
    /// `h·dc + (1 − h)·dd`.
    pub dh: f64,
}

/// The trace of one agent.
#[derive(Clone, Debug, PartialEq)]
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
    /// Whether the task was completed (an accepting state reached).
    pub done: bool,
}

/// The whole simulation.
#[derive(Clone, Debug, PartialEq)]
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

/// What an agent knows of another (positions and plans are broadcast).
struct Other {
    region: RegionId,
    path: Vec<RegionId>,
    index: usize,
    waiting_for: Option<RegionId>,
    /// On a temporary task: it is clearing the way.
    clearing: bool,
    /// Whether it has a free neighbouring region to step aside into.
    can_step_aside: bool,
}

struct Agent<'a> {
    index: usize,
    product: Product<'a>,
    nominal: NominalLoop<'a>,
    x: DVector<f64>,
    /// The finite time bounds of the agent's specification, sorted: the
    /// forbidden set can change when one passes.
    bounds: Vec<f64>,
    /// When a failed resume may be tried again.
    retry_at: f64,
    /// Whether a human (an operator or a script) can steer it; without one
    /// κ weighs nothing and its forbidden set is not needed.
    human: bool,
    /// Whether the agent has reached the hub of its current region since it
    /// entered it (the controller then heads for the next one).
    hub: bool,
    state: State,
    tau_dc_dd: (f64, f64),
    plan: Vec<RegionId>,
    next: usize,
    h: f64,
    earlier: Vec<Line>,
    trace: AgentTrace,
    waited: f64,
    temporary: bool,
    u_h: DVector<f64>,
    human_goal: Option<RegionId>,
    /// Cached forbidden regions near the agent (for κ's `d_t`): the
    /// location, the region, the epoch of the specification's time bounds
    /// and the time they were computed at, and the regions.
    bad: (LocationId, RegionId, usize, f64, Vec<RegionId>),
}

fn costs(p: &Plan, h: f64) -> Costs {
    Costs {
        dc: p.dc,
        dd: p.dd,
        dh: h * p.dc + (1.0 - h) * p.dd,
    }
}

/// The §4 cost of a timed run of regions, by the agent's TAhd.
pub fn real_costs(
    m: &CheckedMission,
    tahd: &Tahd,
    visited: &[(RegionId, f64)],
    h: f64,
) -> Option<Costs> {
    real_costs_until(m, tahd, visited, h, None)
}

/// [`real_costs`] of a run that stops at `end` before it is accepted: the
/// last position lasts until `end`, so pending deadlines and an ongoing soft
/// `G` violation are charged up to it (§4).
pub fn real_costs_until(
    m: &CheckedMission,
    tahd: &Tahd,
    visited: &[(RegionId, f64)],
    h: f64,
    end: Option<f64>,
) -> Option<Costs> {
    let mut loc = tahd.initial();
    let (mut dc, mut dd) = (0.0, 0.0);
    for (j, &(r, t)) in visited.iter().enumerate() {
        loc = match tahd.step(loc, &|p| m.holds(p, r), t) {
            Step::To(l) => l,
            _ => return None,
        };
        let next = visited.get(j + 1).map(|v| v.1).or(end.filter(|&e| e > t));
        if let Some(t1) = next {
            let (c, d) = step_cost(tahd, loc, t, t1);
            dc += c;
            dd += d;
        }
    }
    Some(Costs {
        dc,
        dd,
        dh: h * dc + (1.0 - h) * dd,
    })
}

/// Why a simulation could not run.
#[derive(Clone, Debug, PartialEq)]
pub enum SimError {
    /// `agents × horizon / dt` is over [`MAX_SIM_STEPS`].
    TooManySteps(usize),
    /// An agent has no plan from its start.
    NoPlan(String),
    /// An agent's plant has no nominal controller (B not of full row rank).
    NoController(String),
}

/// The TAhd and WTS of each agent, built once; the simulation borrows them.
pub struct Models(Vec<AgentModel>);

impl Models {
    /// Builds the models of every agent.
    pub fn new(m: &CheckedMission) -> Models {
        Models(m.agents.iter().map(|a| AgentModel::build(m, a)).collect())
    }
}

/// Time-stamped human inputs replayed for one agent (`operator … { script
/// "…"; }`): `(t, u_h)` sorted by `t`, each held until the next.
pub type Script = Vec<(f64, Vec<f64>)>;

/// Parses a script file's text: lines `t, u1, u2, …`, `#` comments, blank
/// lines skipped. Errors name the line.
pub fn parse_script(text: &str, inputs: usize) -> Result<Script, String> {
    let mut out: Script = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let nums: Result<Vec<f64>, _> = line.split(',').map(|f| f.trim().parse::<f64>()).collect();
        let nums = nums.map_err(|e| format!("line {}: {e}", i + 1))?;
        if nums.len() != inputs + 1 || nums.iter().any(|x| !x.is_finite()) {
            return Err(format!(
                "line {}: expected `t` and {inputs} finite inputs",
                i + 1
            ));
        }
        if out.last().is_some_and(|(t, _)| nums[0] < *t) {
            return Err(format!("line {}: times must not decrease", i + 1));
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
    let mut trace = run(m, models, scripts, progress, None)?;
    // Table II's "initial plan, real": the initial plan executed by each agent
    // alone, with no human and no other agent in the way.
    let alone = CheckedMission {
        operators: Vec::new(),
        ..m.clone()
    };
    for (i, a) in trace.agents.iter_mut().enumerate() {
        let plain = run(&alone, models, &[], &mut |_| {}, Some(i))?;
        if let Some(p) = plain.agents.into_iter().next() {
            a.initial_real = p.real;
        }
    }
    Ok(trace)
}

fn run(
    m: &CheckedMission,
    models: &Models,
    scripts: &[Option<Script>],
    progress: &mut dyn FnMut(f64),
    only: Option<usize>,
) -> Result<Trace, SimError> {
    let sim = m.simulation;
    let steps = (sim.horizon / sim.dt).ceil();
    let agent_steps = steps * m.agents.len().max(1) as f64;
    if steps.is_nan() || agent_steps > MAX_SIM_STEPS as f64 {
        return Err(SimError::TooManySteps(
            agent_steps.min(usize::MAX as f64) as usize
        ));
    }
    let steps = steps as usize;
    let thin = ((0.005 / sim.dt).round() as usize).max(1);
    let mut agents: Vec<Agent<'_>> = Vec::new();
    for (i, a) in m.agents.iter().enumerate() {
        if only.is_some_and(|j| j != i) {
            continue;
        }
        let product = models.0[i].product(m, a);
        let plant = &m.dynamics[a.dynamics];
        let nominal = NominalLoop::new(plant, sim.dt)
            .ok_or_else(|| SimError::NoController(a.name.clone()))?;
        let x = center(m, a.start);
        let start = product
            .initial()
            .ok_or_else(|| SimError::NoPlan(a.name.clone()))?;
        let plan = product
            .plan(start, a.preference.h, Search::Exact)
            .map_err(|_| SimError::NoPlan(a.name.clone()))?;
        let regions: Vec<RegionId> = plan.steps.iter().map(|s| s.state.region).collect();
        let c = costs(&plan, a.preference.h);
        let n = plant.b.ncols();
        agents.push(Agent {
            index: i,
            bounds: time_bounds(product.tahd),
            nominal,
            x,
            retry_at: 0.0,
            human: scripts.get(i).is_some_and(Option::is_some)
                || m.operators.iter().any(|o| o.agent == i),
            hub: true,
            state: start.state,
            tau_dc_dd: (0.0, 0.0),
            plan: regions.clone(),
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
            },
            waited: 0.0,
            temporary: false,
            u_h: DVector::zeros(n),
            human_goal: None,
            bad: (
                LocationId(u32::MAX),
                a.start,
                0,
                f64::NEG_INFINITY,
                Vec::new(),
            ),
            product,
        });
    }
    let human_every = ((sim.human_period / sim.dt).round() as usize).max(1);
    let report_every = (steps / 200).max(1);
    // The time the run stops at (the horizon, or when every agent is done).
    let mut end = 0.0;
    for k in 0..=steps {
        let t = k as f64 * sim.dt;
        end = t + sim.dt;
        if k % report_every == 0 {
            progress(k as f64 / steps.max(1) as f64);
        }
        for i in 0..agents.len() {
            if agents[i].trace.done {
                continue;
            }
            let occupied_all: Vec<RegionId> = agents.iter().map(|a| a.state.region).collect();
            // Each other agent: its region, the rest of its plan, its index
            // and the region it is waiting to enter, if any.
            let others: Vec<Other> = agents
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(j, a)| Other {
                    region: a.state.region,
                    path: a.plan.get(a.next..).unwrap_or_default().to_vec(),
                    index: j,
                    waiting_for: (a.waited > 0.0)
                        .then(|| a.plan.get(a.next).copied())
                        .flatten(),
                    clearing: a.temporary,
                    can_step_aside: a
                        .product
                        .wts
                        .outgoing(a.state.region)
                        .iter()
                        .any(|tr| occupied_all.iter().all(|&o| o != tr.to)),
                })
                .collect();
            let script = scripts.get(agents[i].index).and_then(|x| x.as_ref());
            step_agent(
                m,
                &mut agents[i],
                t,
                k,
                human_every,
                k.is_multiple_of(thin),
                &others,
                script,
            );
        }
        if agents.iter().all(|a| a.trace.done) {
            break;
        }
    }
    let mut out = Vec::new();
    for a in agents {
        let mut tr = a.trace;
        // An agent still under way at the end is charged up to the end.
        let until = (!tr.done).then_some(end);
        tr.real = real_costs_until(m, &models.0[a.index].tahd, &tr.visited, a.h, until)
            .unwrap_or_default();
        tr.h = a.h;
        out.push(tr);
    }
    Ok(Trace {
        mission: m.name.clone(),
        dt: sim.dt,
        agents: out,
        end,
    })
}

/// The finite bounds `a`, `b` of every subformula, sorted and deduplicated.
fn time_bounds(tahd: &Tahd) -> Vec<f64> {
    let mut v: Vec<f64> = tahd
        .monitors
        .iter()
        .flat_map(|mo| [mo.sub.a, mo.sub.b])
        .filter(|b| b.is_finite() && *b > 0.0)
        .collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// Regions whose entry at time `t` would violate the hard specification.
fn forbidden(m: &CheckedMission, tahd: &Tahd, loc: LocationId, t: f64) -> Vec<RegionId> {
    (0..m.regions.len() as u32)
        .map(RegionId)
        .filter(|&r| matches!(tahd.step(loc, &|p| m.holds(p, r), t), Step::Hard(_)))
        .collect()
}

impl Agent<'_> {
    /// Whether the task can still be completed after entering `r` at `t`:
    /// the entry keeps the hard part, and a plan exists from the state it
    /// leads to at that time (the timed `Q_T^t` of §7, decided by a search on
    /// the timed product; a search over its label budget counts as yes).
    fn can_finish_after(&self, m: &CheckedMission, r: RegionId, t: f64) -> bool {
        let tahd = self.product.tahd;
        let Step::To(location) = tahd.step(self.state.location, &|p| m.holds(p, r), t) else {
            return false;
        };
        let now = self.start_at(t);
        let (dc, dd) = (now.dc, now.dd);
        let start = Start {
            state: State {
                region: r,
                location,
            },
            tau: t,
            dc,
            dd,
        };
        !matches!(
            self.product
                .plan_within(start, self.h, Search::Exact, DEAD_END_LABELS),
            Err((missionc_compiler::plan::NoPlan::Infeasible, _))
        )
    }

    /// The search start now: the costs accrued up to the last region entry
    /// plus those of the stay since (charged by the current location).
    fn start_at(&self, t: f64) -> Start {
        let entered = self.trace.visited.last().map_or(0.0, |v| v.1);
        let (dc, dd) = step_cost(self.product.tahd, self.state.location, entered, t);
        Start {
            state: self.state,
            tau: t,
            dc: self.tau_dc_dd.0 + dc,
            dd: self.tau_dc_dd.1 + dd,
        }
    }

    fn refresh_from_here(&mut self, m: &CheckedMission) {
        let here = self.state.region;
        let steps = first_steps(m, self.product.wts, &self.nominal, &self.x, here, self.hub);
        self.product.from_here = Some((here, steps));
    }
}

fn replan(
    m: &CheckedMission,
    a: &mut Agent<'_>,
    t: f64,
    why: &'static str,
    blocked: Vec<RegionId>,
) -> bool {
    let start = a.start_at(t);
    a.product.blocked = blocked;
    a.refresh_from_here(m);
    let result = a.product.plan(start, a.h, Search::Exact);
    a.product.blocked.clear();
    match result {
        Ok(p) => {
            a.bad.0 = LocationId(u32::MAX);
            a.plan = p.steps.iter().map(|s| s.state.region).collect();
            a.next = 1;
            a.trace.final_plan = costs(&p, a.h);
            a.trace.events.push(Event {
                t,
                kind: EventKind::Replan(why),
            });
            true
        }
        Err(_) => false,
    }
}

#[allow(clippy::too_many_arguments)]
fn step_agent(
    m: &CheckedMission,
    a: &mut Agent<'_>,
    t: f64,
    k: usize,
    human_every: usize,
    record: bool,
    others: &[Other],
    script: Option<&Script>,
) {
    let occupied: Vec<RegionId> = others.iter().map(|o| o.region).collect();
    let occupied = occupied.as_slice();
    let agent = &m.agents[a.index];
    let sim = m.simulation;
    let here = a.state.region;
    // Finished: the plan is exhausted in an accepting location, near the last centre.
    let last = *a.plan.last().unwrap_or(&here);
    if a.next >= a.plan.len() && (a.temporary || a.product.tahd.accepting(a.state.location)) {
        let tol = arrival_tol(m, last);
        if (&a.x - center(m, last)).amax() <= tol {
            if a.temporary {
                // Out of the way: plan the task again. A failed re-plan is
                // not an end: stay clear and try again after `wait_step`.
                if t >= a.retry_at {
                    a.temporary = false;
                    if !replan(m, a, t, "resume", Vec::new()) {
                        a.temporary = true;
                        a.retry_at = t + sim.wait_step;
                        a.trace.events.push(Event {
                            t,
                            kind: EventKind::Wait,
                        });
                    }
                }
                return;
            }
            a.trace.done = true;
            a.trace.events.push(Event {
                t,
                kind: EventKind::Done,
            });
            return;
        }
    }
    // The next region, unless another agent is in it.
    let mut goal_region = a.plan.get(a.next).copied().unwrap_or(last);
    if goal_region != here && occupied.contains(&goal_region) {
        if a.waited == 0.0 {
            let blocked: Vec<RegionId> = occupied.to_vec();
            if replan(m, a, t, "collision", blocked) {
                goal_region = a.plan.get(a.next).copied().unwrap_or(here);
            }
        }
        if goal_region != here && occupied.contains(&goal_region) {
            if a.waited == 0.0 || (a.waited / sim.wait_step).fract() < sim.dt / sim.wait_step {
                a.trace.events.push(Event {
                    t,
                    kind: EventKind::Wait,
                });
            }
            a.waited += sim.dt;
            let blocked_region = goal_region;
            goal_region = here;
            // Two agents waiting for each other: the one declared first keeps
            // its way if the other can step aside (deterministic, so no
            // livelock); otherwise it steps aside itself.
            // An agent already stepping aside is clearing the way: wait for it.
            let has_way = others.iter().any(|o| {
                o.region == blocked_region
                    && (o.clearing
                        || (o.index > a.index && o.waiting_for == Some(here) && o.can_step_aside))
            });
            if a.waited >= sim.wait_max && !has_way {
                // Temporary task: a free neighbour the hard part allows, off
                // the way of the agent that blocks us if there is one.
                let bad = forbidden(m, a.product.tahd, a.state.location, t);
                let blocker_path: Vec<RegionId> = others
                    .iter()
                    .filter(|o| o.region == blocked_region)
                    .flat_map(|o| o.path.iter().copied())
                    .collect();
                let free: Vec<RegionId> = a
                    .product
                    .wts
                    .outgoing(here)
                    .iter()
                    .map(|tr| tr.to)
                    .filter(|r| !occupied.contains(r) && !bad.contains(r))
                    .collect();
                let out = free
                    .iter()
                    .copied()
                    .find(|r| !blocker_path.contains(r))
                    .or(free.first().copied());
                if let Some(r) = out {
                    a.plan = vec![here, r];
                    a.next = 1;
                    a.temporary = true;
                    a.waited = 0.0;
                    a.trace.events.push(Event {
                        t,
                        kind: EventKind::TemporaryTask(r),
                    });
                    goal_region = r;
                }
            }
        }
    } else if a.waited > 0.0 {
        // The way is free again: the wait changed the schedule, so plan the
        // rest anew (the estimate then includes the time spent waiting).
        a.waited = 0.0;
        if !a.temporary && replan(m, a, t, "resume", Vec::new()) {
            goal_region = a.plan.get(a.next).copied().unwrap_or(here);
            if goal_region != here && occupied.contains(&goal_region) {
                goal_region = here;
            }
        }
    }
    let goal = NominalLoop::target(m, here, goal_region, &a.x, &mut a.hub);
    let u_r = a.nominal.ctl.input(&a.x, &goal);
    // A scripted human: the last input at or before t, bounded by the human u_max.
    if let Some(sc) = script {
        let i = sc.partition_point(|(ts, _)| *ts <= t + 1e-12);
        let u = i.checked_sub(1).map(|i| &sc[i].1);
        let bound = agent.human_u_max;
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
    // The human acts every human_period.
    if let (Some(op), true) = (
        m.operators.iter().find(|o| o.agent == a.index),
        k.is_multiple_of(human_every),
    ) {
        if let OperatorKind::TrueH(h_star) = op.kind {
            let start = a.start_at(t);
            a.refresh_from_here(m);
            let wanted = a.product.plan(start, h_star, Search::Exact).ok();
            let pref = wanted.and_then(|p| p.steps.get(1).map(|s| s.state.region));
            let new_goal = pref.filter(|r| Some(r) != a.plan.get(a.next) && !a.temporary);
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
                    let scale = agent.human_u_max / d.amax().max(1e-12);
                    d * scale
                }
                None => DVector::zeros(a.u_h.len()),
            };
        }
    }
    // κ from the distance to the regions whose entry now would violate the
    // hard part or lead into `Q_T^t` (states from which, entered at this
    // time, no accepting state can be reached), among the regions near
    // enough to matter (κ = 1 farther than d_s + ε). Refreshed on every
    // region entry, when a bound of the specification passes, and every
    // human period. Safety does not rely on this cache: the entry the step
    // would make is checked exactly below.
    // Without a human (no operator, no script) κ weighs nothing: skip it.
    let epoch = a.bounds.partition_point(|&b| b < t);
    let stale = a.human
        && (a.bad.0 != a.state.location
            || a.bad.1 != here
            || a.bad.2 != epoch
            || t - a.bad.3 >= sim.human_period);
    if stale {
        let reach = agent.kappa.margin + agent.kappa.epsilon;
        let cur = &m.regions[here.0 as usize];
        let near: Vec<RegionId> = (0..m.regions.len() as u32)
            .map(RegionId)
            .filter(|&r| {
                r != here && {
                    let q = &m.regions[r.0 as usize];
                    box_gap(&cur.min, &cur.max, &q.min, &q.max) <= reach
                }
            })
            .filter(|&r| !a.can_finish_after(m, r, t + sim.dt))
            .collect();
        a.bad = (a.state.location, here, epoch, t, near);
    }
    let bad = a.bad.4.clone();
    let d_t = bad
        .iter()
        .map(|&r| box_distance(&m.regions[r.0 as usize], &a.x))
        .fold(f64::INFINITY, f64::min);
    let mut kap = kappa(d_t, agent.kappa.margin, agent.kappa.epsilon);
    let mut x1 = a.nominal.disc.step(&a.x, &(&u_r + &a.u_h * kap));
    let mut r1 = region_of(m, &x1, here, goal_region);
    let (tahd, loc, t1) = (a.product.tahd, a.state.location, t + sim.dt);
    let violates = |r: Option<RegionId>| {
        r.is_some_and(|r| {
            r != here && matches!(tahd.step(loc, &|p| m.holds(p, r), t1), Step::Hard(_))
        })
    };
    let collides = |r: Option<RegionId>| r.is_some_and(|r| r != here && occupied.contains(&r));
    let dead_end = kap > 0.0
        && a.u_h.amax() > 0.0
        && r1.is_some_and(|r| r != here && (bad.contains(&r) || !a.can_finish_after(m, r, t1)));
    if kap > 0.0 && (violates(r1) || dead_end || collides(r1) || r1.is_none()) {
        kap = 0.0;
        x1 = a.nominal.disc.step(&a.x, &u_r);
        r1 = region_of(m, &x1, here, goal_region);
        // One event per stretch of shielded steps.
        let shielded_just_now = a
            .trace
            .events
            .last()
            .is_some_and(|e| e.kind == EventKind::Shield && t - e.t <= sim.human_period);
        if shielded_just_now {
            if let Some(e) = a.trace.events.last_mut() {
                e.t = t;
            }
        } else {
            a.trace.events.push(Event {
                t,
                kind: EventKind::Shield,
            });
        }
    }
    if violates(r1) || collides(r1) || r1.is_none() {
        // Even the nominal step would leave safety: hold (the sample period
        // is too coarse for the closed loop here).
        x1 = a.x.clone();
        r1 = Some(here);
    }
    if record {
        a.trace.samples.push(Sample {
            t,
            x: a.x.iter().copied().collect(),
            region: Some(here),
            u_r: u_r.iter().copied().collect(),
            u_h: a.u_h.iter().copied().collect(),
            kappa: kap,
        });
    }
    a.x = x1;
    let t1 = t + sim.dt;
    if let Some(r) = r1.filter(|&r| r != here) {
        // Enter r: step the automaton with the real entry time.
        if let Step::To(loc) = a
            .product
            .tahd
            .step(a.state.location, &|p| m.holds(p, r), t1)
        {
            let (dc, dd) = step_cost(
                a.product.tahd,
                a.state.location,
                a.trace.visited.last().map_or(0.0, |v| v.1),
                t1,
            );
            a.tau_dc_dd = (a.tau_dc_dd.0 + dc, a.tau_dc_dd.1 + dd);
            a.state = State {
                region: r,
                location: loc,
            };
            a.hub = false;
            a.trace.visited.push((r, t1));
            if a.plan.get(a.next) == Some(&r) {
                a.next += 1;
            } else if !a.temporary && kap > 0.0 && a.u_h.amax() > 0.0 {
                // The human changed the region sequence: learn h, then re-plan.
                let start = a.start_at(t1);
                let saved = a.h;
                a.refresh_from_here(m);
                if let Ok(l) = learn(&a.product, start, &a.earlier, Learner::Exact) {
                    a.h = l.h;
                    a.trace.events.push(Event {
                        t: t1,
                        kind: EventKind::HUpdate(l.h),
                    });
                }
                if !replan(m, a, t1, "human", Vec::new()) {
                    a.h = saved;
                }
                // The new plan is one more earlier suggestion for the next learning step.
                let c = a.trace.final_plan;
                a.earlier.push(Line { dc: c.dc, dd: c.dd });
            } else if !a.temporary {
                // The closed loop itself took another region (a corner, a
                // re-planned route): re-plan from here, without learning.
                replan(m, a, t1, "deviation", Vec::new());
            }
            if a.human_goal == Some(r) {
                // The simulated human has steered the agent where it wanted:
                // it lets go until its next chance to act.
                a.human_goal = None;
                a.u_h = DVector::zeros(a.u_h.len());
            }
        }
    }
}

fn arrival_tol(m: &CheckedMission, r: RegionId) -> f64 {
    let reg = &m.regions[r.0 as usize];
    ARRIVAL_TOLERANCE
        * reg
            .min
            .iter()
            .zip(&reg.max)
            .map(|(a, b)| (b - a) / 2.0)
            .fold(f64::INFINITY, f64::min)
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
    if inside(&m.regions[here.0 as usize], x) {
        return Some(here);
    }
    if inside(&m.regions[goal.0 as usize], x) {
        return Some(goal);
    }
    locate(m, x)
}
