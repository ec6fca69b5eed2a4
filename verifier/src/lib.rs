//! The z3 verifier (SEMANTICS.md §11): κ-safety of the mixed-initiative
//! controller along each agent's plan (or every WTS transition), bounded
//! model checking that tells a reachable counterexample from an
//! inconclusive induction step, the nominal controller's corridor, and a
//! certificate of the plan's timed run written without the TAhd.
//!
//! The checks are [`smt::Problem`]s built by [`encode`] and
//! [`certificate`]; any [`solver::Solver`] answers them ([`solver::Z3`] in
//! the binary). Nothing here does IO.

pub mod certificate;
mod closure;
mod corridor;
mod deadlines;
mod reach;
mod runs;
mod shapes;
use reach::{bmc_default, reachability};
use runs::human_runs;
pub mod encode;
pub mod falsify;
pub mod smt;
pub mod solver;
mod step;
mod windows;

use corridor::corridor_check;
pub use corridor::FLOAT_CLEARANCE;
pub use step::replay_step;
use step::{human_input, kappa_check};
use windows::legs_forbidden;

use encode::{BmcKappa, Bx, Loop, Mode, Step, Target};
use missionc_compiler::model::{Agent, CheckedMission, RegionId};
use missionc_compiler::plan::{dangerous, AgentModel, Plan, Search, State};
use missionc_compiler::tahd::Tahd;
use missionc_compiler::wts::{center, Controller, Wts};
use missionc_runtime::dynamics::locate;
use nalgebra::{DMatrix, DVector};
use solver::{Answer, Solver};
use std::collections::HashMap;
use std::collections::HashSet;
use std::sync::Mutex;
use std::time::Instant;

pub use missionc_diagnostics::limits::MAX_ALL_TRANSITIONS;
pub use missionc_diagnostics::limits::MAX_BMC_STEPS;
pub use missionc_diagnostics::limits::MAX_BMC_STEPS_AFTER_BREACH;
pub use missionc_diagnostics::limits::MAX_CHECK_BOXES;
pub use missionc_diagnostics::limits::MAX_CORRIDOR_STEPS;

/// What to verify.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Options {
    /// Only this agent.
    pub agent: Option<String>,
    /// Every WTS transition, not only the plan's.
    pub all: bool,
    /// The sample period (default: the simulation's `dt`, the period at
    /// which the runtime recomputes `u = u_r + κ u_h`).
    pub dt: Option<f64>,
    /// Samples of bounded model checking (default: 1.5 × the plan's time to
    /// the end of the transition, over `dt`, at most [`MAX_BMC_STEPS`]).
    pub bmc_steps: Option<usize>,
    /// Prove the closed loop with the runtime's shield (a step whose `x⁺`
    /// would be inside the forbidden set is taken without the human), not
    /// κ alone (the paper's claim, the default).
    pub with_shield: bool,
    /// Skip the search for a human input that breaks the hard part in the
    /// runtime itself ([`falsify`]).
    pub no_search: bool,
    /// When that search stops starting runs (default: [`DEFAULT_SEARCH`]
    /// from the start of `verify`, shared out among the agents that have
    /// a human: each gets an equal share of what is left).
    pub search_until: Option<Instant>,
    /// Solve every step on its own, even one that is an exact translate of
    /// a step proved before (for checking the sharing; [`shapes`]).
    pub no_shared_proofs: bool,
}

/// The name of the boxes outside every region in counterexamples.
pub const OUTSIDE: &str = "(outside every region)";

/// Which check.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// One step of `u = u_r + κ u_h` cannot enter the forbidden set.
    KappaSafety,
    /// The nominal closed loop stays in `π_s ∪ π_g`.
    Corridor,
    /// The plan's run satisfies `φ_hard` and has the reported costs.
    PlanCertificate,
    /// Runs of the runtime itself under searched human inputs: a
    /// counterexample is a script that breaks the hard part there.
    HumanRun,
    /// The hard deadlines are met under every bounded human input.
    HardDeadlines,
}

impl Kind {
    /// The name in JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::KappaSafety => "kappa_safety",
            Kind::Corridor => "corridor",
            Kind::PlanCertificate => "plan_certificate",
            Kind::HumanRun => "human_run",
            Kind::HardDeadlines => "hard_deadlines",
        }
    }
}

/// One sample of a counterexample run.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// The state.
    pub x: Vec<f64>,
    /// The human input held over the sample.
    pub u_h: Vec<f64>,
    /// κ over the sample.
    pub kappa: f64,
    /// The plan step (transition) the controller is on.
    pub plan_step: usize,
    /// The controller heads for the next region's centre (past the hub of
    /// the region it is in, or pushed), not its own region's.
    pub past_hub: bool,
}

/// A concrete step into the forbidden set.
#[derive(Clone, Debug, PartialEq)]
pub struct StepWitness {
    /// `x`.
    pub x: Vec<f64>,
    /// `u_h`, `|u_h|_∞ ≤ ū`.
    pub u_h: Vec<f64>,
    /// `κ`.
    pub kappa: f64,
    /// `x⁺`.
    pub next: Vec<f64>,
    /// The forbidden region the path enters.
    pub enters: String,
    /// When in the sample the path is first inside it (`Δt`: at `x⁺`).
    pub at: f64,
    /// The state of the path then.
    pub point: Vec<f64>,
    /// The controller heads for the centre of the source region (the
    /// runtime does before the region's hub and while it waits there), not
    /// the target region's.
    pub before_hub: bool,
    /// `Some(true)`: bounded model checking reached it from the start (and
    /// `run` is how); `Some(false)`: not within `bmc_steps` samples;
    /// `None`: not decided.
    pub reachable: Option<bool>,
    /// Samples of bounded model checking, when it ran.
    pub bmc_steps: usize,
    /// States per sample bounded model checking followed (1: the samples).
    pub bmc_pieces: usize,
    /// The run from the start that ends with this step, when reachable.
    pub run: Vec<Sample>,
    /// The nominal controller alone enters the forbidden set from `x`
    /// (`κ = 0`, `u_h = 0`): no margin makes the step safe.
    pub nominal_only: bool,
    /// The largest `d_t(x)` from which the step can be broken, found by
    /// optimisation: margins at or above it are safe.
    pub critical_distance: Option<f64>,
    /// A margin that the step check proves safe (re-checked).
    pub safe_margin: Option<f64>,
    /// The run keeps out of the band `d_s < d_t < d_s + ε`, so each κ is
    /// exactly what the runtime computes (0 or 1).
    pub kappa_exact: bool,
    /// The step replayed with the runtime's own κ (eq. 6) and the sampled
    /// loop in floating point.
    pub replay: Replay,
    /// The whole run (`run`, as an operator script) replayed by the
    /// runtime's own loop from the start: how it broke the hard part
    /// there. A reachable witness is a counterexample only with this.
    pub runtime: Option<missionc_runtime::sim::Broken>,
}

impl StepWitness {
    /// The run's human inputs as an operator script: one record per
    /// sample of `dt` from `t = 0`, where the input changes.
    pub fn script(&self, dt: f64) -> missionc_runtime::sim::Script {
        let mut out: missionc_runtime::sim::Script = Vec::new();
        for (k, s) in self.run.iter().enumerate() {
            if out.last().is_none_or(|(_, u)| *u != s.u_h) {
                out.push((k as f64 * dt, s.u_h.clone()));
            }
        }
        out
    }
}

/// What replaying a step witness in the runtime's model gave.
#[derive(Clone, Debug, PartialEq)]
pub enum Replay {
    /// Not replayed yet.
    Pending,
    /// With the runtime's κ the step enters the forbidden region too.
    Confirmed,
    /// It does not, and why.
    Spurious(String),
}

/// How a check ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Status {
    /// Unsat: no counterexample exists.
    Proved,
    /// A κ-safety counterexample (reachable, or not decided).
    Step(Box<StepWitness>),
    /// The nominal closed loop leaves `π_s ∪ π_g` at this sample.
    Leaves {
        /// Sample index.
        sample: usize,
        /// Its time from the start of the transition.
        t: f64,
        /// The state.
        x: Vec<f64>,
        /// The region it is in, if any.
        region: Option<String>,
    },
    /// The certificate fails: these hard subformulas, or these costs.
    Certificate {
        /// Hard subformulas the run violates.
        violated: Vec<String>,
        /// The encoding's `dc`, `dd`, `dh`.
        encoded: (f64, f64, f64),
        /// The planner's.
        reported: (f64, f64, f64),
    },
    /// A run of the runtime under a human's script breaks the hard part.
    Run(Box<falsify::Breach>),
    /// Not decided, and why (a counterexample to induction that bounded
    /// model checking did not reach keeps its witness).
    Unknown(String, Option<Box<StepWitness>>),
}

impl Status {
    /// `proved`, `counterexample` or `unknown`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Status::Proved => "proved",
            Status::Unknown(..) => "unknown",
            _ => "counterexample",
        }
    }
}

/// One check's result.
#[derive(Clone, Debug, PartialEq)]
pub struct Check {
    /// Which check.
    pub kind: Kind,
    /// `(π_s, π_g)` for the per-transition checks.
    pub transition: Option<(RegionId, RegionId)>,
    /// The plan step it belongs to, if it is on the plan.
    pub plan_step: Option<usize>,
    /// The result.
    pub status: Status,
    /// Solver time.
    pub millis: u64,
}

/// What was verified for one agent.
#[derive(Clone, Debug, PartialEq)]
pub struct AgentReport {
    /// Index into the mission's agents.
    pub agent: usize,
    /// The sample period used.
    pub dt: f64,
    /// The checks, in order: κ-safety and corridor per transition, then the
    /// certificate.
    pub checks: Vec<Check>,
    /// The plan the checks are about, if there is one.
    pub plan: Option<Plan>,
    /// `--all`: transitions skipped because an end is itself forbidden.
    pub skipped: usize,
    /// How far the continuous path may stray from the chords between
    /// sub-samples that the κ-safety checks follow (0 when `A = 0`: exact).
    /// A "proved" says the path does not enter the forbidden set by more
    /// than this.
    pub path_tolerance: f64,
    /// Runs of the runtime the search for a breaking human input made.
    pub search_runs: usize,
    /// Checks proved by the proof of an exact translate (`A = 0`).
    pub shared_proofs: usize,
}

/// The κ-safety and corridor inputs of one agent.
struct Agentctx<'a> {
    m: &'a CheckedMission,
    agent: &'a Agent,
    lp: Loop,
    /// An arrival in `π_g` is held back while forbidden (the shield) or
    /// kept in time (the deadline-aware κ, [`deadlines::gate_applies`]):
    /// `π_g` is left out of the step's forbidden set.
    target_held: bool,
    /// The agent's index.
    index: usize,
    /// The mission as the runtime runs it (its shield as modelled) and its
    /// models: what a witness is replayed in.
    runtime: &'a (CheckedMission, missionc_runtime::sim::Models),
    /// A run of the runtime already breaks the hard part: bounded model
    /// checking is skipped.
    known_breach: bool,
}

impl Agentctx<'_> {
    /// Replays a witness's run from the start in the runtime's own loop,
    /// from its operator script: how the runtime breaks the hard part, or
    /// why it does not.
    fn replay_in_runtime(&self, w: &StepWitness) -> Result<missionc_runtime::sim::Broken, String> {
        let (m, models) = self.runtime;
        if (self.lp.dt - m.simulation.dt).abs() > 1e-12 * m.simulation.dt.max(1.0) {
            return Err(format!(
                "its sample period {} is not the simulation's dt {}, so the runtime cannot replay it",
                self.lp.dt, m.simulation.dt
            ));
        }
        falsify::replay(m, models, self.index, &w.script(m.simulation.dt)).ok_or_else(|| {
            "replayed from its script in the runtime's own loop, the run does not break the hard part"
                .to_string()
        })
    }
}

fn bx(m: &CheckedMission, r: RegionId) -> Bx {
    let reg = &m.regions.get(r.0 as usize);
    Bx {
        name: reg.name.to_string(),
        lo: reg.min.to_vec(),
        hi: reg.max.to_vec(),
        outside: false,
    }
}

/// The sampled closed loop of a plant, or why there is none.
pub fn closed_loop(m: &CheckedMission, agent: &Agent, dt: f64) -> Result<Loop, String> {
    let plant = &m.dynamics[agent.dynamics];
    let ctl = Controller::new(plant).ok_or_else(|| {
        format!(
            "the input matrix B of `{}` has no right inverse, so there is no nominal controller to verify",
            plant.name
        )
    })?;
    let n = plant.a.nrows();
    let kx = ctl.b_pinv() * (-(&plant.a) - DMatrix::identity(n, n) * plant.gain);
    let kc = ctl.b_pinv() * plant.gain;
    let mut lp = Loop::new(
        plant.a.clone(),
        plant.b.clone(),
        kx,
        kc,
        plant.u_max,
        dt,
        encode::PATH_PIECES,
    );
    let r = extent(m);
    while lp.path_tolerance(r, agent.human_u_max) > encode::PATH_TOLERANCE * r.max(1.0)
        && lp.pieces() * 4 <= encode::MAX_PATH_PIECES
    {
        lp = lp.refined(lp.pieces() * 4);
    }
    Ok(lp)
}

/// The largest coordinate magnitude of the mission's regions.
fn extent(m: &CheckedMission) -> f64 {
    (0..m.regions.len())
        .map(|i| m.regions.bounds(i))
        .flat_map(|(min, max)| min.into_iter().chain(max))
        .fold(0.0_f64, |a, v| a.max(v.abs()))
}

impl Agentctx<'_> {
    /// The forbidden boxes of a step, without those one step cannot reach
    /// or be influenced by.
    ///
    /// Leaving every region breaks the hard part too (§11): the space
    /// outside every region within the step's reach is forbidden, as
    /// boxes named [`OUTSIDE`]; the runtime's κ measures `d_t` to it as
    /// well. `Err` when that space is too fragmented to list.
    fn relevant(
        &self,
        from: RegionId,
        to: RegionId,
        forbidden: &[RegionId],
    ) -> Result<Vec<Bx>, String> {
        let mut out: Vec<Bx> = self
            .relevant_ids(from, to, forbidden)
            .into_iter()
            .map(|f| bx(self.m, f))
            .collect();
        if self.agent.outside_allowed {
            return Ok(out);
        }
        let (lo, hi, reach) = self.one_step(from, to);
        let k = &self.agent.kappa;
        let keep = reach.max(k.margin + k.epsilon) * 1.01 + 1e-9;
        let holes =
            missionc_runtime::cover::holes_near(self.m, &lo, &hi, keep).ok_or_else(|| {
                format!(
                    "the space outside every region near the step is in more than {} pieces",
                    missionc_runtime::cover::MAX_HOLE_PIECES
                )
            })?;
        out.extend(holes.into_iter().map(|(lo, hi)| Bx {
            name: OUTSIDE.to_string(),
            lo,
            hi,
            outside: true,
        }));
        Ok(out)
    }

    /// The bounding box of `π_from ∪ π_to` and how far one step of the
    /// closed loop (human input included) can carry the state out of it.
    fn one_step(&self, from: RegionId, to: RegionId) -> (Vec<f64>, Vec<f64>, f64) {
        let (a, b) = (
            &self.m.regions.get(from.0 as usize),
            &self.m.regions.get(to.0 as usize),
        );
        let lo: Vec<f64> = a.min.iter().zip(&b.min).map(|(x, y)| x.min(*y)).collect();
        let hi: Vec<f64> = a.max.iter().zip(&b.max).map(|(x, y)| x.max(*y)).collect();
        let r = lo
            .iter()
            .chain(&hi)
            .fold(0.0_f64, |acc, v| acc.max(v.abs()));
        let reach = self.lp.reach(r, self.agent.human_u_max);
        (lo, hi, reach)
    }

    /// [`Self::relevant`] by region.
    fn relevant_ids(&self, from: RegionId, to: RegionId, forbidden: &[RegionId]) -> Vec<RegionId> {
        let (lo, hi, reach) = self.one_step(from, to);
        let k = &self.agent.kappa;
        let keep = reach.max(k.margin + k.epsilon) * 1.01 + 1e-9;
        forbidden
            .iter()
            .copied()
            .filter(|&f| {
                let r = &self.m.regions.get(f.0 as usize);
                f != from
                    && (!self.target_held || f != to)
                    && missionc_runtime::mixed::box_gap(&r.min, &r.max, &lo, &hi) <= keep
            })
            .collect()
    }

    /// The regions other than `π_from` and `π_to` a human can push the
    /// agent into during one step of `from -> to` (none without a human).
    fn pushed(&self, from: RegionId, to: RegionId) -> Vec<RegionId> {
        if self.agent.human_u_max <= 0.0 {
            return Vec::new();
        }
        let (lo, hi, reach) = self.one_step(from, to);
        let near = reach * 1.01 + 1e-9;
        (0..self.m.regions.len() as u32)
            .map(RegionId)
            .filter(|&p| {
                let r = &self.m.regions.get(p.0 as usize);
                p != from
                    && p != to
                    && missionc_runtime::mixed::box_gap(&r.min, &r.max, &lo, &hi) <= near
            })
            .collect()
    }

    fn step(
        &self,
        from: RegionId,
        to: RegionId,
        forbidden: Vec<Bx>,
        margin: f64,
        shield: bool,
    ) -> Step {
        Step {
            lp: self.lp.clone(),
            from: bx(self.m, from),
            to: bx(self.m, to),
            goal: center(self.m, to).iter().copied().collect(),
            source: center(self.m, from).iter().copied().collect(),
            forbidden,
            margin,
            epsilon: self.agent.kappa.epsilon,
            human: self.agent.human_u_max,
            envelope: encode::kappa_envelope(
                margin,
                self.agent.kappa.epsilon,
                encode::KAPPA_PIECES,
            ),
            shield,
        }
    }
}

/// Verifies every selected agent of a checked mission.
pub fn verify(m: &CheckedMission, opts: &Options, solver: &dyn Solver) -> Vec<AgentReport> {
    verify_with(m, opts, solver, &|_, _| {})
}

/// [`verify`], telling `progress` of each check (with its agent's index) as
/// it finishes; checks of one agent may finish in any order.
pub fn verify_with(
    m: &CheckedMission,
    opts: &Options,
    solver: &dyn Solver,
    progress: &(dyn Fn(usize, &Check) + Sync),
) -> Vec<AgentReport> {
    let cache = Shared::default();
    let chosen: Vec<usize> = m
        .agents
        .iter()
        .enumerate()
        .filter(|(_, a)| opts.agent.as_ref().is_none_or(|n| *n == a.name))
        .map(|(i, _)| i)
        .collect();
    let end = opts
        .search_until
        .unwrap_or_else(|| Instant::now() + DEFAULT_SEARCH);
    let mut searching = chosen
        .iter()
        .filter(|&&i| m.agents[i].human_u_max > 0.0)
        .count();
    chosen
        .into_iter()
        .map(|i| {
            // An equal share of the search time left for each agent with a
            // human still to come.
            let left = end.saturating_duration_since(Instant::now());
            let share = left / u32::try_from(searching.max(1)).unwrap_or(u32::MAX);
            if m.agents[i].human_u_max > 0.0 {
                searching = searching.saturating_sub(1);
            }
            let opts = Options {
                search_until: Some(Instant::now() + share),
                ..opts.clone()
            };
            verify_agent_with(m, i, &opts, solver, &cache, progress)
        })
        .collect()
}

/// What the agents of one `verify` run share: corridor verdicts by plant,
/// sample period and transition, and the shapes proved up to translation.
#[derive(Default)]
struct Shared {
    corridor: Mutex<HashMap<(usize, u64, RegionId, RegionId), Status>>,
    shapes: shapes::Proved,
}

fn timed(f: impl FnOnce() -> Status) -> (Status, u64) {
    let t0 = Instant::now();
    let s = f();
    (s, t0.elapsed().as_millis() as u64)
}

/// One transition of the plan, with the regions forbidden while it runs.
struct Leg {
    from: RegionId,
    to: RegionId,
    forbidden: Vec<RegionId>,
    /// Planned arrival in `to`.
    arrival: f64,
}

fn check(
    kind: Kind,
    transition: Option<(RegionId, RegionId)>,
    plan_step: Option<usize>,
    (status, millis): (Status, u64),
) -> Check {
    Check {
        kind,
        transition,
        plan_step,
        status,
        millis,
    }
}

fn unknown(why: &str) -> Status {
    Status::Unknown(why.to_string(), None)
}

/// Verifies one agent.
pub fn verify_agent(
    m: &CheckedMission,
    index: usize,
    opts: &Options,
    solver: &dyn Solver,
) -> AgentReport {
    verify_agent_with(m, index, opts, solver, &Shared::default(), &|_, _| {})
}

fn verify_agent_with(
    m: &CheckedMission,
    index: usize,
    opts: &Options,
    solver: &dyn Solver,
    cache: &Shared,
    progress: &(dyn Fn(usize, &Check) + Sync),
) -> AgentReport {
    let agent = &m.agents[index];
    let dt = opts.dt.unwrap_or(m.simulation.dt);
    let mut report = AgentReport {
        agent: index,
        dt,
        checks: Vec::new(),
        plan: None,
        skipped: 0,
        path_tolerance: 0.0,
        search_runs: 0,
        shared_proofs: 0,
    };
    let hits0 = cache.shapes.hits();
    let model = AgentModel::build(m, agent);
    let (wts, tahd) = (&model.wts, &model.tahd);
    let product = model.product(m, agent);
    let h = agent.preference.h;
    let start = product.initial();
    let plan = start.and_then(|s| product.plan(s, h, Search::Exact).ok());
    let q_t = start.map(|s| product.dead_ends(s, h)).unwrap_or_default();
    // The runtime's own runs against searched human inputs first: a run
    // that breaks the hard part settles the agent's verdict, and bounded
    // model checking (deep and slow) is then not needed for the steps.
    let horizon0 = plan
        .as_ref()
        .map_or(m.simulation.horizon, |p| windows::horizon(m, &p.steps));
    let times0 = windows::time_classes(agent, m.simulation.dt, horizon0);
    human_runs(m, index, tahd, plan.as_ref(), &times0, opts, &mut report);
    let known_breach = report
        .checks
        .iter()
        .any(|c| matches!(c.status, Status::Run(_)));
    for c in &report.checks {
        progress(index, c);
    }
    let runtime = {
        let mut run = m.clone();
        run.simulation.shield = opts.with_shield;
        let models = missionc_runtime::sim::Models::new(&run);
        (run, models)
    };
    // With the deadline-aware κ (and its premises), an arrival as planned
    // is in time: `π_g` is left out of the forbidden sets as with the shield.
    let gate = deadlines::gate_applies(m, index, opts, dt, wts);
    let target_held = opts.with_shield || gate.is_ok();
    let ctx = closed_loop(m, agent, dt).map(|lp| Agentctx {
        m,
        agent,
        lp,
        target_held,
        index,
        runtime: &runtime,
        known_breach,
    });
    if let Ok(c) = &ctx {
        report.path_tolerance = c.lp.path_tolerance(extent(m), agent.human_u_max);
    }
    let horizon = plan
        .as_ref()
        .map_or(m.simulation.horizon, |p| windows::horizon(m, &p.steps));
    let times = windows::time_classes(agent, m.simulation.dt, horizon);
    let per_leg = plan.as_ref().map_or_else(Vec::new, |p| {
        legs_forbidden(m, tahd, &q_t, &times, &p.steps, target_held)
    });
    let legs: Vec<Leg> = plan.as_ref().map_or_else(Vec::new, |p| {
        p.steps
            .windows(2)
            .zip(&per_leg)
            .map(|(w, (forbidden, _))| Leg {
                from: w[0].state.region,
                to: w[1].state.region,
                forbidden: forbidden.clone(),
                arrival: w[1].time,
            })
            .collect()
    });
    // The transitions to check: the plan's, every one a human can push
    // the agent onto (it re-plans from there), and with --all every one
    // reachable from the start; each under every forbidden set it can run
    // under.
    let seeds: Vec<_> = legs
        .iter()
        .zip(&per_leg)
        .map(|(l, (_, contexts))| (l.from, l.to, contexts.clone()))
        .collect();
    let relevant = |from, to, set: &[RegionId]| match &ctx {
        Ok(c) => c.relevant_ids(from, to, set),
        Err(_) => set
            .iter()
            .copied()
            .filter(|&r| r != from && r != to)
            .collect(),
    };
    let pushed = |from, to| match &ctx {
        Ok(c) => c.pushed(from, to),
        Err(_) => Vec::new(),
    };
    let world = closure::World {
        m,
        tahd,
        wts,
        q_t: &q_t,
        times: &times,
        relevant: &relevant,
        pushed: &pushed,
        shield: target_held,
    };
    let from_start = start
        .filter(|_| opts.all)
        .map(|s| (s.state.region, s.state.location));
    let todo = closure::jobs(&world, &seeds, from_start, MAX_ALL_TRANSITIONS);
    if opts.all {
        let total: usize = (0..m.regions.len() as u32)
            .map(|r| wts.outgoing(RegionId(r)).len())
            .sum();
        let mut checked: Vec<_> = todo.jobs.iter().map(|j| (j.from, j.to)).collect();
        checked.sort();
        checked.dedup();
        report.skipped = total.saturating_sub(checked.len());
    }
    if todo.truncated {
        let why = format!(
            "more than {MAX_ALL_TRANSITIONS} transition contexts off the plan; the rest are not checked"
        );
        report
            .checks
            .push(check(Kind::KappaSafety, None, None, (unknown(&why), 0)));
    }
    // Each transition's two checks are independent of the others': on all
    // cores, unless the solver keeps the problems in order.
    let one = |job: &closure::Job| {
        let (from, to, on_plan) = (job.from, job.to, job.on_plan);
        let transition = Some((from, to));
        let kappa = match &ctx {
            Err(why) => (unknown(why), 0),
            Ok(c) => timed(|| {
                // The worst over the sets: a counterexample ends it.
                let mut verdict = Status::Proved;
                for set in &job.sets {
                    let legs = on_plan.map(|k| &legs[..=k]);
                    match kappa_safety(c, from, to, set, legs, opts, solver, &cache.shapes) {
                        Status::Proved => {}
                        s @ Status::Unknown(..) => {
                            if verdict == Status::Proved {
                                verdict = s;
                            }
                        }
                        s => return s,
                    }
                }
                verdict
            }),
        };
        let corridor = match &ctx {
            Err(why) => (unknown(why), 0),
            Ok(c) => timed(|| {
                let key = (agent.dynamics, dt.to_bits(), from, to);
                let lock = || cache.corridor.lock().unwrap_or_else(|e| e.into_inner());
                if let Some(known) = lock().get(&key) {
                    return known.clone();
                }
                let shapes = (!opts.no_shared_proofs).then_some(&cache.shapes);
                let status = corridor_check(c, wts, from, to, solver, shapes);
                lock().insert(key, status.clone());
                status
            }),
        };
        let both = [
            check(Kind::KappaSafety, transition, on_plan, kappa),
            check(Kind::Corridor, transition, on_plan, corridor),
        ];
        for c in &both {
            progress(index, c);
        }
        both
    };
    let done: Vec<[Check; 2]> = if solver.parallel() {
        use rayon::prelude::*;
        todo.jobs.par_iter().map(one).collect()
    } else {
        todo.jobs.iter().map(one).collect()
    };
    report.checks.extend(done.into_iter().flatten());
    let result = match &plan {
        None => (unknown("there is no plan to certify"), 0),
        Some(p) => timed(|| plan_certificate(m, agent, p, h, solver)),
    };
    report
        .checks
        .push(check(Kind::PlanCertificate, None, None, result));
    deadlines::conclude(m, index, gate, &mut report);
    // The human runs (found first) go last, after the steps they explain.
    let (runs, rest): (Vec<Check>, Vec<Check>) = report
        .checks
        .drain(..)
        .partition(|c| matches!(c.kind, Kind::HumanRun | Kind::HardDeadlines));
    report.checks = rest.into_iter().chain(runs).collect();
    report.plan = plan;
    report.shared_proofs = cache.shapes.hits() - hits0;
    report
}

/// How long the search for a breaking human input runs in all by default
/// (shared out among the agents).
pub const DEFAULT_SEARCH: std::time::Duration = std::time::Duration::from_secs(30);

/// κ-safety of one transition against `forbidden`, and for a
/// counterexample, bounded model checking along `legs` (the plan up to and
/// including this transition, if it is on the plan). A step that is an
/// exact translate of one proved before shares its proof ([`shapes`]).
#[allow(clippy::too_many_arguments)]
fn kappa_safety(
    c: &Agentctx<'_>,
    from: RegionId,
    to: RegionId,
    forbidden: &[RegionId],
    legs: Option<&[Leg]>,
    opts: &Options,
    solver: &dyn Solver,
    shapes: &shapes::Proved,
) -> Status {
    let boxes = match c.relevant(from, to, forbidden) {
        Ok(b) => b,
        Err(why) => return unknown(&why),
    };
    // Nothing forbidden within a step's reach: nothing to enter.
    if boxes.is_empty() {
        return Status::Proved;
    }
    if boxes.len() > MAX_CHECK_BOXES {
        return unknown(&format!(
            "{} forbidden regions are within one step (at most {MAX_CHECK_BOXES})",
            boxes.len()
        ));
    }
    let title = format!(
        "missionc verify: kappa-safety of {} -> {} for agent {} (dt = {})",
        c.m.regions.get(from.0 as usize).name,
        c.m.regions.get(to.0 as usize).name,
        c.agent.name,
        c.lp.dt
    );
    let mut s = c.step(from, to, boxes, c.agent.kappa.margin, opts.with_shield);
    let shape = if opts.no_shared_proofs {
        None
    } else {
        shapes::step_key(&s)
    };
    if shapes.known(shape.as_ref()) {
        return Status::Proved;
    }
    let mut w = match kappa_check(&mut s, &title, solver) {
        Status::Proved => {
            shapes.insert(shape);
            return Status::Proved;
        }
        Status::Step(w) => w,
        other => return other,
    };
    let step_only = w.clone();
    let reach = match legs {
        Some(legs) if c.known_breach && bmc_default(c, legs) > MAX_BMC_STEPS_AFTER_BREACH => Err(
            format!("reachability not decided: a run of the runtime that breaks the hard part is reported (human_run or hard_deadlines), and unrolling {} samples (more than {MAX_BMC_STEPS_AFTER_BREACH}) would decide nothing new", bmc_default(c, legs)),
        ),
        Some(legs) => {
            // Follow the path between samples only when the step enters
            // there: samples alone are much cheaper to unroll.
            let lp = if w.at < s.lp.dt {
                s.lp.refined(s.lp.pieces().min(encode::BMC_PIECES))
            } else {
                s.lp.refined(1)
            };
            // The envelope of κ makes every sample costlier: only short
            // runs get it.
            let envelope: &[(f64, f64)] = if legs.len() <= 2 { &s.envelope } else { &[] };
            reachability(c, &lp, envelope, legs, forbidden, opts, solver, &mut w)
        }
        None => Err("the transition is not on the plan, so bounded model checking from the start does not apply".to_string()),
    };
    // Bounded model checking may have replaced the step with its own last
    // one: replay what is reported.
    w.replay = replay_step(&s, &w);
    if matches!(reach, Ok((true, _))) && w.kappa_exact && w.replay != Replay::Confirmed {
        // The run up to its last step replays; solve that step again with
        // the runtime's κ at its state.
        if let Some(fixed) = step::with_runtime_kappa(&s, &w, &title, solver) {
            *w = fixed;
            w.replay = replay_step(&s, &w);
        }
    }
    match reach {
        // The run's last step needs a κ in the band the runtime does not
        // take: the step itself is real, its reachability not decided.
        Ok((true, gave_up)) if !s.shield && w.replay != Replay::Confirmed => Status::Unknown(
            format!(
                "the step breaks (its witness replays), but the run bounded model checking found to it does not replay with the runtime's kappa: reachability not decided{}",
                gave_up.map_or(String::new(), |why| format!(
                    " (the search for a run with the runtime's kappa gave up: {why})"
                ))
            ),
            Some(step_only),
        ),
        // Bounded model checking does not model the shield; its run is one
        // the runtime takes only if the shield lets its last step through
        // (the samples before it are outside the forbidden set).
        Ok((true, _)) if s.shield && w.replay != Replay::Confirmed => Status::Unknown(
            "counterexample to induction; the run bounded model checking found ends with a step the shield stops".into(),
            Some(w),
        ),
        // Only the envelope of κ reached the step (a search with the
        // runtime's own κ found no run or gave up, as z3's time limit can
        // under load): the run is not one the runtime is shown to take.
        Ok((true, gave_up)) if !w.kappa_exact => Status::Unknown(
            format!(
                "the step breaks (its witness replays), but the only run bounded model checking found to it takes values of kappa the runtime does not: reachability not decided{}",
                gave_up.map_or(String::new(), |why| format!(
                    " (the search for a run with the runtime's kappa gave up: {why})"
                ))
            ),
            Some(step_only),
        ),
        // Reached in the verifier's model: a counterexample only if the
        // runtime's own loop, replaying the run's script, breaks the hard
        // part too (and it is filed under the transition it breaks on).
        Ok((true, _)) => match c.replay_in_runtime(&w) {
            Ok(b) => {
                w.runtime = Some(b);
                Status::Step(w)
            }
            Err(why) => Status::Unknown(
                format!("counterexample to induction, reached from the start in the verifier's model, but {why}"),
                Some(w),
            ),
        },
        Ok((false, _)) => Status::Unknown(
            format!(
                "counterexample to induction, not reachable from the start within {} samples ({} states followed per sample)",
                w.bmc_steps, w.bmc_pieces
            ),
            Some(w),
        ),
        Err(why) => Status::Unknown(format!("counterexample to induction; {why}"), Some(w)),
    }
}

fn plan_certificate(
    m: &CheckedMission,
    agent: &Agent,
    plan: &Plan,
    h: f64,
    solver: &dyn Solver,
) -> Status {
    let times: Vec<f64> = plan.steps.iter().map(|s| s.time).collect();
    let holds = |b: &missionc_compiler::mitl::Beta, j: usize| {
        b.eval(&|p| m.holds(p, plan.steps[j].state.region))
    };
    let subs: Vec<&missionc_compiler::mitl::Subformula> = agent
        .hard
        .subformulas
        .iter()
        .chain(&agent.soft.subformulas)
        .collect();
    let reported = certificate::Reported {
        dc: plan.dc,
        dd: plan.dd,
        dh: plan.dh,
        h,
    };
    let title = format!(
        "missionc verify: certificate of the plan of agent {}",
        agent.name
    );
    let (p, v) = certificate::certificate(&subs, &times, &holds, reported, &title);
    match solver.solve(&p) {
        Answer::Unsat => Status::Proved,
        Answer::Unknown(why) => Status::Unknown(why, None),
        Answer::Sat(values) => Status::Certificate {
            violated: v
                .hard
                .iter()
                .filter(|(_, b)| values[b.0] == 0.0)
                .map(|(t, _)| t.clone())
                .collect(),
            encoded: (values[v.dc.0], values[v.dd.0], values[v.dh.0]),
            reported: (plan.dc, plan.dd, plan.dh),
        },
    }
}
