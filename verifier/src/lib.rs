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
pub mod encode;
pub mod smt;
pub mod solver;

use encode::{Bx, Loop, Mode, Step, Target};
use missionc_compiler::model::{Agent, CheckedMission, RegionId};
use missionc_compiler::plan::{dangerous, AgentModel, Plan, Search, State};
use missionc_compiler::tahd::Tahd;
use missionc_compiler::wts::{center, Controller, Wts};
use missionc_runtime::dynamics::{locate, Discretised};
use nalgebra::{DMatrix, DVector};
use solver::{Answer, Solver};
use std::collections::HashMap;
use std::collections::HashSet;
use std::sync::Mutex;
use std::time::Instant;

/// Most forbidden boxes one step check takes (after dropping those one
/// step cannot reach); beyond it the check is `unknown`.
pub const MAX_CHECK_BOXES: usize = 4096;
/// Most samples bounded model checking unrolls.
pub const MAX_BMC_STEPS: usize = 2000;
/// Most samples of a nominal closed loop the corridor check unrolls.
pub const MAX_CORRIDOR_STEPS: usize = 20_000;
/// Most transitions `--all` checks per agent; the rest are reported as one
/// `unknown`.
pub const MAX_ALL_TRANSITIONS: usize = 2_000;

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
}

/// Which check.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// One step of `u = u_r + κ u_h` cannot enter the forbidden set.
    KappaSafety,
    /// The nominal closed loop stays in `π_s ∪ π_g`.
    Corridor,
    /// The plan's run satisfies `φ_hard` and has the reported costs.
    PlanCertificate,
}

impl Kind {
    /// The name in JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::KappaSafety => "kappa_safety",
            Kind::Corridor => "corridor",
            Kind::PlanCertificate => "plan_certificate",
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
    /// The forbidden region `x⁺` is in.
    pub enters: String,
    /// `Some(true)`: bounded model checking reached it from the start (and
    /// `run` is how); `Some(false)`: not within `bmc_steps` samples;
    /// `None`: not decided.
    pub reachable: Option<bool>,
    /// Samples of bounded model checking, when it ran.
    pub bmc_steps: usize,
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
}

/// The κ-safety and corridor inputs of one agent.
struct Agentctx<'a> {
    m: &'a CheckedMission,
    agent: &'a Agent,
    lp: Loop,
}

fn bx(m: &CheckedMission, r: RegionId) -> Bx {
    let reg = &m.regions[r.0 as usize];
    Bx {
        name: reg.name.clone(),
        lo: reg.min.clone(),
        hi: reg.max.clone(),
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
    let d = Discretised::new(plant, dt);
    let n = plant.a.nrows();
    let kx = ctl.b_pinv() * (-(&plant.a) - DMatrix::identity(n, n) * plant.gain);
    let kc = ctl.b_pinv() * plant.gain;
    Ok(Loop {
        ad: d.ad,
        bd: d.bd,
        kx,
        kc,
        u_max: plant.u_max,
        dt,
    })
}

impl Agentctx<'_> {
    /// The forbidden boxes of a step, without those one step cannot reach
    /// or be influenced by.
    fn relevant(&self, from: RegionId, to: RegionId, forbidden: &[RegionId]) -> Vec<Bx> {
        let (a, b) = (
            &self.m.regions[from.0 as usize],
            &self.m.regions[to.0 as usize],
        );
        let lo: Vec<f64> = a.min.iter().zip(&b.min).map(|(x, y)| x.min(*y)).collect();
        let hi: Vec<f64> = a.max.iter().zip(&b.max).map(|(x, y)| x.max(*y)).collect();
        let r = lo
            .iter()
            .chain(&hi)
            .fold(0.0_f64, |acc, v| acc.max(v.abs()));
        let reach = self.lp.reach(r, self.agent.human_u_max);
        let k = &self.agent.kappa;
        let keep = reach.max(k.margin + k.epsilon) * 1.01 + 1e-9;
        forbidden
            .iter()
            .filter(|&&f| {
                let r = &self.m.regions[f.0 as usize];
                f != from
                    && f != to
                    && missionc_runtime::mixed::box_gap(&r.min, &r.max, &lo, &hi) <= keep
            })
            .map(|&f| bx(self.m, f))
            .collect()
    }

    fn step(&self, from: RegionId, to: RegionId, forbidden: Vec<Bx>, margin: f64) -> Step {
        Step {
            lp: self.lp.clone(),
            from: bx(self.m, from),
            to: bx(self.m, to),
            goal: center(self.m, to).iter().copied().collect(),
            forbidden,
            margin,
            epsilon: self.agent.kappa.epsilon,
            human: self.agent.human_u_max,
        }
    }
}

/// The times at which the sets [`dangerous`] can differ, from 0 to
/// `horizon`: each bound of the specification, just before and after it,
/// and between (they change only at the bounds), with `first` as a cut.
fn time_classes(agent: &Agent, first: f64, horizon: f64) -> Vec<f64> {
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
/// start on, except `π_g`, which counts only if entering it at the planned
/// arrival is forbidden (entering it is the step's purpose; the runtime's
/// shield holds an early arrival back).
fn legs_forbidden(
    m: &CheckedMission,
    agent: &Agent,
    tahd: &Tahd,
    q_t: &HashSet<State>,
    steps: &[missionc_compiler::plan::PlanStep],
) -> Vec<Vec<RegionId>> {
    let horizon = steps
        .last()
        .map_or(0.0, |s| s.time)
        .max(m.simulation.horizon);
    let times = time_classes(agent, m.simulation.dt, horizon);
    // (location, index of the earliest time class it can be in).
    let Some(first) = steps.first() else {
        return Vec::new();
    };
    let mut here: Vec<(missionc_compiler::tahd::LocationId, usize)> =
        vec![(first.state.location, 0)];
    let mut out = Vec::new();
    for w in steps.windows(2) {
        let to = w[1].state.region;
        let mut set: Vec<RegionId> = Vec::new();
        for &(loc, k) in &here {
            for &t in &times[k..] {
                set.extend(
                    dangerous(m, tahd, q_t, loc, t)
                        .into_iter()
                        .filter(|&r| r != to),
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
        out.push(set);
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

/// `u_h = w / κ` read back from a model (any `u_h` will do when `κ = 0`:
/// zero), clamped to the bound against rounding.
fn human_input(w: &[f64], kappa: f64, bound: f64) -> Vec<f64> {
    if kappa > 0.0 {
        w.iter().map(|x| (x / kappa).clamp(-bound, bound)).collect()
    } else {
        vec![0.0; w.len()]
    }
}

fn step_witness(s: &Step, values: &[f64], v: &encode::StepVars) -> StepWitness {
    let get = |vs: &[smt::Var]| vs.iter().map(|x| values[x.0]).collect::<Vec<f64>>();
    let kappa = values[v.kappa.0];
    let w = get(&v.w);
    let u_h = human_input(&w, kappa, s.human);
    let next = get(&v.next);
    // The box it is deepest in (a corner shared by two boxes names the one
    // it is strictly inside).
    let enters = s
        .forbidden
        .iter()
        .filter(|b| b.depth(&next) >= -1e-9)
        .max_by(|a, b| a.depth(&next).total_cmp(&b.depth(&next)))
        .map(|b| b.name.clone())
        .unwrap_or_default();
    StepWitness {
        x: get(&v.x),
        u_h,
        kappa,
        next,
        enters,
        reachable: None,
        bmc_steps: 0,
        run: Vec::new(),
        nominal_only: false,
        critical_distance: None,
        safe_margin: None,
        kappa_exact: false,
        replay: Replay::Pending,
    }
}

/// Replays the step of `w` with the runtime's κ (eq. 6, from `d_t` of the
/// witness's state to the forbidden boxes) and the sampled closed loop in
/// floating point: confirmed when `x⁺` lies in a forbidden box.
pub fn replay_step(s: &Step, w: &StepWitness) -> Replay {
    let lp = &s.lp;
    let d_t = s
        .forbidden
        .iter()
        .map(|b| missionc_runtime::mixed::box_gap(&b.lo, &b.hi, &w.x, &w.x))
        .fold(f64::INFINITY, f64::min);
    let kappa = missionc_runtime::mixed::kappa(d_t, s.margin, s.epsilon);
    let w_rt: Vec<f64> = w.u_h.iter().map(|u| kappa * u).collect();
    let next = lp.step_f64(&w.x, &s.goal, &w_rt);
    // Inside, not on a facet: on a facet the runtime keeps the agent in its
    // current region.
    match s.forbidden.iter().find(|b| b.contains(&next, -1e-10)) {
        Some(_) => Replay::Confirmed,
        None => Replay::Spurious(format!(
            "with the runtime's kappa = {kappa:.4} at d_t = {d_t:.6} (the encoding took {:.4}) the step ends at {} outside the forbidden set",
            w.kappa,
            next.iter()
                .map(|v| format!("{v:.6}"))
                .collect::<Vec<_>>()
                .join(", ")
        )),
    }
}

/// Rounds up to three significant digits.
fn round_up(x: f64) -> f64 {
    if x <= 0.0 || !x.is_finite() {
        return x.max(0.0);
    }
    let mag = 10f64.powf(x.log10().floor() - 2.0);
    ((x / mag).ceil() + 1.0) * mag
}

/// The κ-safety check of one step, with the follow-ups of a counterexample
/// (a deep one, the nominal-only test, the safe margin). Reachability is
/// the caller's.
fn kappa_check(s: &Step, title: &str, solver: &dyn Solver) -> Status {
    let (p, v, _) = encode::kappa_step(s, title, Target::Any, false);
    let first = match solver.solve(&p) {
        Answer::Unsat => return Status::Proved,
        Answer::Unknown(why) => return Status::Unknown(why, None),
        Answer::Sat(values) => step_witness(s, &values, &v),
    };
    // A counterexample that survives rounding: as deep into the box as it
    // goes, κ ∈ {0, 1} if possible (the runtime's κ is then the same).
    let entered = s.forbidden.iter().position(|b| b.name == first.enters);
    let mut best = first;
    if let Some(i) = entered {
        for binary in [true, false] {
            let (p, v, d) = encode::kappa_step(s, title, Target::Deep(i), binary);
            if let (Answer::Sat(values), Some(d)) = (solver.solve(&p), d) {
                if values[d.0] > 0.0 {
                    best = step_witness(s, &values, &v);
                    break;
                }
            }
        }
    }
    // Replay it with the runtime's κ; a witness in the band d_s < d_t <
    // d_s + ε (where the encoding lets κ be anything in [0, 1]) may not
    // replay: then look for one outside the band, where κ is exact, and
    // when there is none, the step is not decided rather than broken.
    best.replay = replay_step(s, &best);
    if best.replay != Replay::Confirmed {
        let (p, v, _) = encode::kappa_step(s, title, Target::Any, true);
        match solver.solve(&p) {
            Answer::Sat(values) => {
                let mut exact = step_witness(s, &values, &v);
                exact.replay = replay_step(s, &exact);
                if exact.replay == Replay::Confirmed {
                    best = exact;
                }
            }
            Answer::Unsat => {
                let Replay::Spurious(why) = best.replay.clone() else {
                    unreachable!("not confirmed")
                };
                return Status::Unknown(
                    format!(
                        "every counterexample of the encoding has d_t strictly between d_s and d_s + eps, where it over-approximates kappa, and this one does not replay: {why}"
                    ),
                    Some(Box::new(best)),
                );
            }
            Answer::Unknown(_) => {}
        }
    }
    let (p, _) = encode::nominal_step(s, title);
    best.nominal_only = matches!(solver.solve(&p), Answer::Sat(_));
    if !best.nominal_only {
        let (p, _, d) = encode::margin_problem(s, title);
        if let Answer::Sat(values) = solver.solve(&p) {
            let crit = values[d.0];
            best.critical_distance = Some(crit);
            let proposed = round_up(crit);
            let mut again = s.clone();
            again.margin = proposed;
            let (p, _, _) = encode::kappa_step(&again, title, Target::Any, false);
            if solver.solve(&p) == Answer::Unsat {
                best.safe_margin = Some(proposed);
            }
        }
    }
    Status::Step(Box::new(best))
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
    let cache = CorridorCache::default();
    m.agents
        .iter()
        .enumerate()
        .filter(|(_, a)| opts.agent.as_ref().is_none_or(|n| *n == a.name))
        .map(|(i, _)| verify_agent_with(m, i, opts, solver, &cache, progress))
        .collect()
}

/// Corridor verdicts by plant, sample period and transition: agents that
/// share a plant share them.
type CorridorCache = Mutex<HashMap<(usize, u64, RegionId, RegionId), Status>>;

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
    verify_agent_with(
        m,
        index,
        opts,
        solver,
        &CorridorCache::default(),
        &|_, _| {},
    )
}

fn verify_agent_with(
    m: &CheckedMission,
    index: usize,
    opts: &Options,
    solver: &dyn Solver,
    cache: &CorridorCache,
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
    };
    let model = AgentModel::build(m, agent);
    let (wts, tahd) = (&model.wts, &model.tahd);
    let product = model.product(m, agent);
    let h = agent.preference.h;
    let start = product.initial();
    let plan = start.and_then(|s| product.plan(s, h, Search::Exact).ok());
    let q_t = start.map(|s| product.dead_ends(s, h)).unwrap_or_default();
    let ctx = closed_loop(m, agent, dt).map(|lp| Agentctx { m, agent, lp });
    let legs: Vec<Leg> = plan.as_ref().map_or_else(Vec::new, |p| {
        p.steps
            .windows(2)
            .zip(legs_forbidden(m, agent, tahd, &q_t, &p.steps))
            .map(|(w, forbidden)| Leg {
                from: w[0].state.region,
                to: w[1].state.region,
                forbidden,
                arrival: w[1].time,
            })
            .collect()
    });
    // The transitions to check: the plan's, or with --all every WTS one
    // against the forbidden set at the start.
    let static_set: Vec<RegionId> = match (opts.all, start) {
        (true, Some(s)) => dangerous(m, tahd, &q_t, s.state.location, 0.0),
        _ => Vec::new(),
    };
    let mut todo: Vec<(RegionId, RegionId, &[RegionId], Option<usize>)> = Vec::new();
    if opts.all {
        let transitions = (0..m.regions.len() as u32).flat_map(|r| wts.outgoing(RegionId(r)));
        for tr in transitions {
            if static_set.contains(&tr.from) || static_set.contains(&tr.to) {
                report.skipped += 1;
            } else if todo.len() == MAX_ALL_TRANSITIONS {
                let why = format!(
                    "more than {MAX_ALL_TRANSITIONS} transitions; check them with the plan (without --all)"
                );
                report
                    .checks
                    .push(check(Kind::KappaSafety, None, None, (unknown(&why), 0)));
                break;
            } else {
                let on_plan = legs.iter().position(|l| l.from == tr.from && l.to == tr.to);
                todo.push((tr.from, tr.to, &static_set, on_plan));
            }
        }
    } else {
        todo.extend(
            legs.iter()
                .enumerate()
                .map(|(k, l)| (l.from, l.to, l.forbidden.as_slice(), Some(k))),
        );
    }
    // Each transition's two checks are independent of the others': on all
    // cores, unless the solver keeps the problems in order.
    let one = |&(from, to, set, on_plan): &(RegionId, RegionId, &[RegionId], Option<usize>)| {
        let transition = Some((from, to));
        let kappa = match &ctx {
            Err(why) => (unknown(why), 0),
            Ok(c) => {
                timed(|| kappa_safety(c, from, to, set, on_plan.map(|k| &legs[..=k]), opts, solver))
            }
        };
        let corridor = match &ctx {
            Err(why) => (unknown(why), 0),
            Ok(c) => timed(|| {
                let key = (agent.dynamics, dt.to_bits(), from, to);
                let lock = || cache.lock().unwrap_or_else(|e| e.into_inner());
                if let Some(known) = lock().get(&key) {
                    return known.clone();
                }
                let status = corridor_check(c, wts, from, to, solver);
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
        todo.par_iter().map(one).collect()
    } else {
        todo.iter().map(one).collect()
    };
    report.checks.extend(done.into_iter().flatten());
    let result = match &plan {
        None => (unknown("there is no plan to certify"), 0),
        Some(p) => timed(|| plan_certificate(m, agent, p, h, solver)),
    };
    report
        .checks
        .push(check(Kind::PlanCertificate, None, None, result));
    report.plan = plan;
    report
}

/// κ-safety of one transition against `forbidden`, and for a
/// counterexample, bounded model checking along `legs` (the plan up to and
/// including this transition, if it is on the plan).
fn kappa_safety(
    c: &Agentctx<'_>,
    from: RegionId,
    to: RegionId,
    forbidden: &[RegionId],
    legs: Option<&[Leg]>,
    opts: &Options,
    solver: &dyn Solver,
) -> Status {
    let boxes = c.relevant(from, to, forbidden);
    if boxes.len() > MAX_CHECK_BOXES {
        return unknown(&format!(
            "{} forbidden regions are within one step (at most {MAX_CHECK_BOXES})",
            boxes.len()
        ));
    }
    let title = format!(
        "missionc verify: kappa-safety of {} -> {} for agent {} (dt = {})",
        c.m.regions[from.0 as usize].name, c.m.regions[to.0 as usize].name, c.agent.name, c.lp.dt
    );
    let s = c.step(from, to, boxes, c.agent.kappa.margin);
    let mut w = match kappa_check(&s, &title, solver) {
        Status::Step(w) => w,
        other => return other,
    };
    let reach = match legs {
        Some(legs) => reachability(c, legs, opts, solver, &mut w),
        None => Err("the transition is not on the plan, so bounded model checking from the start does not apply".to_string()),
    };
    // Bounded model checking may have replaced the step with its own last
    // one: replay what is reported.
    w.replay = replay_step(&s, &w);
    match reach {
        Ok(true) => Status::Step(w),
        Ok(false) => Status::Unknown(
            format!(
                "counterexample to induction, not reachable from the start within {} samples",
                w.bmc_steps
            ),
            Some(w),
        ),
        Err(why) => Status::Unknown(format!("counterexample to induction; {why}"), Some(w)),
    }
}

/// Bounded model checking of the plan's first transitions: fills in
/// `w.reachable`, `w.bmc_steps` and, when reachable, `w.run` and the final
/// step as the witness.
fn reachability(
    c: &Agentctx<'_>,
    legs: &[Leg],
    opts: &Options,
    solver: &dyn Solver,
    w: &mut StepWitness,
) -> Result<bool, String> {
    let m = c.m;
    let (Some(first), Some(last)) = (legs.first(), legs.last()) else {
        return Err("no plan".into());
    };
    let budget = opts
        .bmc_steps
        .unwrap_or_else(|| ((1.5 * last.arrival / c.lp.dt).ceil() as usize).saturating_add(2))
        .clamp(1, MAX_BMC_STEPS);
    let modes: Vec<Mode> = legs
        .iter()
        .map(|l| Mode {
            from: bx(m, l.from),
            to: bx(m, l.to),
            goal: center(m, l.to).iter().copied().collect(),
            forbidden: c.relevant(l.from, l.to, &l.forbidden),
        })
        .collect();
    let start: Vec<f64> = center(m, first.from).iter().copied().collect();
    let k = c.agent.kappa;
    let title = format!(
        "missionc verify: bounded model checking of agent {} from {} ({budget} samples)",
        c.agent.name, m.regions[first.from.0 as usize].name
    );
    w.bmc_steps = budget;
    // First a run whose κ is exactly the runtime's (outside the band), then any.
    let mut gave_up = None;
    for exact in [true, false] {
        let (p, rv) = encode::bmc(
            &c.lp,
            &modes,
            &start,
            budget,
            k.margin,
            k.epsilon,
            c.agent.human_u_max,
            exact,
            &title,
        );
        match solver.solve(&p) {
            Answer::Unsat => {}
            Answer::Unknown(why) => gave_up = Some(why),
            Answer::Sat(values) => {
                w.kappa_exact = exact;
                read_run(c, &modes, &rv, &values, budget, w);
                return Ok(true);
            }
        }
    }
    match gave_up {
        Some(why) => Err(format!("bounded model checking gave up: {why}")),
        None => {
            w.reachable = Some(false);
            Ok(false)
        }
    }
}

/// Reads a bounded-model-checking run into the witness: its samples up to
/// the first that enters a forbidden box, and that last step.
fn read_run(
    c: &Agentctx<'_>,
    modes: &[Mode],
    rv: &encode::RunVars,
    values: &[f64],
    budget: usize,
    w: &mut StepWitness,
) {
    w.reachable = Some(true);
    let get = |vs: &[smt::Var]| vs.iter().map(|x| values[x.0]).collect::<Vec<f64>>();
    // The first sample in a forbidden box of its mode ends the run.
    let mut run = Vec::new();
    for t in 0..budget {
        let kappa = values[rv.kappa[t].0];
        let wv = get(&rv.w[t]);
        let u_h = human_input(&wv, kappa, c.agent.human_u_max);
        run.push(Sample {
            x: get(&rv.x[t]),
            u_h,
            kappa,
            plan_step: values[rv.mode[t].0].round() as usize,
        });
        let next = get(&rv.x[t + 1]);
        let mode = values[rv.mode[t + 1].0].round() as usize;
        if let Some(b) = modes
            .get(mode)
            .and_then(|md| md.forbidden.iter().find(|b| b.contains(&next, 1e-9)))
        {
            let lastx = run.last().cloned().unwrap_or(Sample {
                x: next.clone(),
                u_h: Vec::new(),
                kappa: 0.0,
                plan_step: mode,
            });
            w.x = lastx.x;
            w.u_h = lastx.u_h;
            w.kappa = lastx.kappa;
            w.next = next;
            w.enters = b.name.clone();
            break;
        }
    }
    w.run = run;
}

/// How far inside `π_s ∪ π_g` a floating-point run of the nominal loop
/// must stay at every sample for the corridor check to take it as proof.
pub const FLOAT_CLEARANCE: f64 = 1e-6;

/// The smallest depth (∞-norm) inside `a ∪ b` over `steps` samples of the
/// nominal loop from `start` (negative once a sample is outside both).
fn float_run_clearance(
    lp: &Loop,
    a: &Bx,
    b: &Bx,
    goal: &[f64],
    start: &[f64],
    steps: usize,
) -> f64 {
    let zero = vec![0.0; lp.m()];
    let mut x = start.to_vec();
    let mut least = f64::INFINITY;
    for _ in 0..=steps {
        least = least.min(a.depth(&x).max(b.depth(&x)));
        x = lp.step_f64(&x, goal, &zero);
    }
    least
}

fn corridor_check(
    c: &Agentctx<'_>,
    wts: &Wts,
    from: RegionId,
    to: RegionId,
    solver: &dyn Solver,
) -> Status {
    let m = c.m;
    let Some(tr) = wts.outgoing(from).iter().find(|t| t.to == to) else {
        return Status::Unknown("not a WTS transition".into(), None);
    };
    let samples = (tr.duration / c.lp.dt).ceil();
    if !(samples.is_finite() && samples <= MAX_CORRIDOR_STEPS as f64) {
        return Status::Unknown(
            format!(
                "the transition takes {} samples at dt = {} (at most {MAX_CORRIDOR_STEPS})",
                samples, c.lp.dt
            ),
            None,
        );
    }
    let steps = (samples as usize).max(1);
    let (a, b) = (bx(m, from), bx(m, to));
    let goal: Vec<f64> = center(m, to).iter().copied().collect();
    let start: Vec<f64> = center(m, from).iter().copied().collect();
    let title = format!(
        "missionc verify: the nominal closed loop keeps {} and {} invariant",
        a.name, b.name
    );
    match solver.solve(&encode::corridor_step(&c.lp, &a, &b, &goal, &title)) {
        Answer::Unsat => return Status::Proved,
        Answer::Sat(_) => {}
        Answer::Unknown(why) => return Status::Unknown(why, None),
    }
    // Not invariant everywhere: follow the closed loop from the centre. A
    // floating-point run that stays at least `FLOAT_CLEARANCE` inside the
    // two regions at every sample proves it (the closed loop contracts, so
    // rounding errors stay many orders of magnitude below that); otherwise
    // the exact encoding decides.
    if float_run_clearance(&c.lp, &a, &b, &goal, &start, steps) > FLOAT_CLEARANCE {
        return Status::Proved;
    }
    let title = format!(
        "missionc verify: the nominal closed loop {} -> {} stays in both regions ({steps} samples)",
        a.name, b.name
    );
    let (p, xs) = encode::corridor(&c.lp, &a, &b, &goal, &start, steps, &title);
    match solver.solve(&p) {
        Answer::Unsat => Status::Proved,
        Answer::Unknown(why) => Status::Unknown(why, None),
        Answer::Sat(values) => {
            let (t, x) = xs
                .iter()
                .enumerate()
                .map(|(t, vs)| (t, vs.iter().map(|v| values[v.0]).collect::<Vec<f64>>()))
                .find(|(_, x)| !a.contains(x, 0.0) && !b.contains(x, 0.0))
                .unwrap_or((0, start.clone()));
            let region = locate(m, &DVector::from_vec(x.clone()))
                .map(|r| m.regions[r.0 as usize].name.clone());
            Status::Leaves {
                sample: t,
                t: t as f64 * c.lp.dt,
                x,
                region,
            }
        }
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
