//! One agent's checks: the κ-safety and corridor inputs (`Agentctx`),
//! the orchestration of every check of an agent (`verify_agent_with`), the
//! κ-safety check along the plan or every transition, and the plan's
//! certificate. `lib.rs` runs it for each agent of the mission.

use crate::corridor::corridor_check;
use crate::encode::{Bx, Loop, Step};
use crate::reach::{bmc_default, reachability};
use crate::report::*;
use crate::runs::human_runs;
use crate::solver::{Answer, Solver};
use crate::step::kappa_check;
use crate::windows::legs_forbidden;
use crate::{
    certificate, closed_loop, closure, deadlines, encode, falsify, replay_step, shapes, step,
    windows, Options, MAX_ALL_TRANSITIONS, MAX_BMC_STEPS_AFTER_BREACH, MAX_CHECK_BOXES,
};
use missionc_compiler::model::{Agent, CheckedMission, RegionId};
use missionc_compiler::plan::{AgentModel, Plan, Product, Search};
use missionc_compiler::wts::center;
use std::collections::HashMap;
use std::sync::Mutex;
use std::time::Instant;

/// The κ-safety and corridor inputs of one agent.
pub(crate) struct Agentctx<'a> {
    pub(crate) m: &'a CheckedMission,
    pub(crate) agent: &'a Agent,
    pub(crate) lp: Loop,
    /// An arrival in `π_g` is held back while forbidden (the shield) or
    /// kept in time (the deadline-aware κ, [`deadlines::gate_applies`]):
    /// `π_g` is left out of the step's forbidden set.
    pub(crate) target_held: bool,
    /// The agent's index.
    pub(crate) index: usize,
    /// The mission as the runtime runs it (its shield as modelled) and its
    /// models: what a witness is replayed in.
    pub(crate) runtime: &'a (CheckedMission, missionc_runtime::sim::Models),
    /// A run of the runtime already breaks the hard part: bounded model
    /// checking is skipped.
    pub(crate) known_breach: bool,
}

impl Agentctx<'_> {
    /// Replays a witness's run from the start in the runtime's own loop,
    /// from its operator script: how the runtime breaks the hard part, or
    /// why it does not.
    pub(crate) fn replay_in_runtime(
        &self,
        w: &StepWitness,
    ) -> Result<missionc_runtime::sim::Broken, String> {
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

pub(crate) fn bx(m: &CheckedMission, r: RegionId) -> Bx {
    let reg = &m.regions.get(r.0 as usize);
    Bx {
        name: reg.name.to_string(),
        lo: reg.min.to_vec(),
        hi: reg.max.to_vec(),
        outside: false,
    }
}

/// The largest coordinate magnitude of the mission's regions.
pub(crate) fn extent(m: &CheckedMission) -> f64 {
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
    pub(crate) fn relevant(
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
    pub(crate) fn one_step(&self, from: RegionId, to: RegionId) -> (Vec<f64>, Vec<f64>, f64) {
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
    pub(crate) fn relevant_ids(
        &self,
        from: RegionId,
        to: RegionId,
        forbidden: &[RegionId],
    ) -> Vec<RegionId> {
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
    pub(crate) fn pushed(&self, from: RegionId, to: RegionId) -> Vec<RegionId> {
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

    pub(crate) fn step(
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

/// What the agents of one `verify` run share: corridor verdicts by plant,
/// sample period and transition, and the shapes proved up to translation.
#[derive(Default)]
pub(crate) struct Shared {
    pub(crate) corridor: Mutex<HashMap<(usize, u64, RegionId, RegionId), Status>>,
    pub(crate) shapes: shapes::Proved,
}

pub(crate) fn timed(f: impl FnOnce() -> Status) -> (Status, u64) {
    let t0 = Instant::now();
    let s = f();
    (s, t0.elapsed().as_millis() as u64)
}

/// One transition of the plan, with the regions forbidden while it runs.
pub(crate) struct Leg {
    pub(crate) from: RegionId,
    pub(crate) to: RegionId,
    pub(crate) forbidden: Vec<RegionId>,
    /// Planned arrival in `to`.
    pub(crate) arrival: f64,
}

pub(crate) fn check(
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

pub(crate) fn unknown(why: &str) -> Status {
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

pub(crate) fn verify_agent_with(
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
        not_covered: Vec::new(),
    };
    let hits0 = cache.shapes.hits();
    let model = AgentModel::build(m, agent);
    let (wts, tahd) = (&model.wts, &model.tahd);
    let product = model.product(m, agent);
    let h = agent.preference.h;
    let start = product.initial();
    // A lasso is checked over its prefix and one period of its cycle (its
    // steps then both, `cycle` kept for the certificate).
    let plan = start
        .as_ref()
        .and_then(|s| product.plan(s, h, Search::Exact).ok())
        .map(|mut p| {
            let cycle = p.cycle.clone();
            p.steps.extend(cycle);
            p
        });
    report.not_covered = not_covered(agent, plan.as_ref());
    let q_t = start
        .clone()
        .map(|s| product.dead_ends(s, h))
        .unwrap_or_default();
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
        Some(p) => timed(|| plan_certificate(&product, p, h, solver)),
    };
    report
        .checks
        .push(check(Kind::PlanCertificate, None, None, result));
    if !agent.hard.nested.is_empty() {
        let texts: Vec<&str> = agent.hard.nested.iter().map(|n| n.text.as_str()).collect();
        report.checks.push(check(
            Kind::NestedHard,
            None,
            None,
            (
                unknown(&format!(
                    "the step checks read the flat part of the hard part; `{}` is kept by the runtime's monitor and its shield and searched for by the human runs, not proved (SEMANTICS.md §11)",
                    texts.join("`, `")
                )),
                0,
            ),
        ));
    }
    deadlines::conclude(m, index, gate, &mut report);
    // The human runs (found first) go last, after the steps they explain.
    let (runs, rest): (Vec<Check>, Vec<Check>) = report.checks.drain(..).partition(|c| {
        matches!(
            c.kind,
            Kind::HumanRun | Kind::HardDeadlines | Kind::NestedHard
        )
    });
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
pub(crate) fn kappa_safety(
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

pub(crate) fn plan_certificate(
    product: &Product<'_>,
    plan: &Plan,
    h: f64,
    solver: &dyn Solver,
) -> Status {
    let (m, agent) = (product.mission, product.agent);
    let times: Vec<f64> = plan.steps.iter().map(|s| s.time).collect();
    let holds = |b: &missionc_compiler::mitl::Beta, j: usize| {
        b.eval(&|p| m.holds(p, plan.steps[j].state.region))
    };
    // Nested hard conjuncts, read from the definition on the run (a
    // lasso's on its infinite run, `nested.rs`).
    let split = plan.steps.len() - plan.cycle.len().min(plan.steps.len());
    let run = crate::nested::Run {
        times: &times[..split],
        cycle: &times[split..],
        holds: &holds,
    };
    let nested_violated: Vec<String> = agent
        .hard
        .nested
        .iter()
        .filter(|n| !run.holds(&n.tree, 0))
        .map(|n| n.text.clone())
        .collect();
    let subs: Vec<&missionc_compiler::mitl::Subformula> = agent
        .hard
        .subformulas
        .iter()
        .chain(&agent.soft.subformulas)
        .collect();
    // With nested soft conjuncts the certificate charges the flat part's
    // costs (§4), against the flat part's costs of the run.
    let (dc, dd) = if agent.soft.nested.is_empty() {
        (plan.dc, plan.dd)
    } else {
        flat_costs(product, plan)
    };
    let reported = certificate::Reported {
        dc,
        dd,
        dh: h * dc + (1.0 - h) * dd,
        h,
    };
    let title = format!(
        "missionc verify: certificate of the plan of agent {}",
        agent.name
    );
    let (p, v) = certificate::certificate(&subs, &times, &holds, reported, &title);
    match solver.solve(&p) {
        Answer::Unsat if nested_violated.is_empty() => Status::Proved,
        Answer::Unsat => Status::Certificate {
            violated: nested_violated,
            encoded: (dc, dd, reported.dh),
            reported: (dc, dd, reported.dh),
        },
        Answer::Unknown(why) => Status::Unknown(why, None),
        Answer::Sat(values) => Status::Certificate {
            violated: v
                .hard
                .iter()
                .filter(|(_, b)| values[b.0] == 0.0)
                .map(|(t, _)| t.clone())
                .chain(nested_violated)
                .collect(),
            encoded: (values[v.dc.0], values[v.dd.0], values[v.dh.0]),
            reported: (dc, dd, reported.dh),
        },
    }
}

/// The flat part's `(dc, dd)` of the plan's run (its TAhd's charges, §4).
/// The run followed without its nested readings (`Start::obligations`
/// `None`), so its `dc`, `dd` are the flat part's.
fn flat_costs(product: &Product<'_>, plan: &Plan) -> (f64, f64) {
    let Some(mut run) = product.initial() else {
        return (0.0, 0.0);
    };
    for s in plan.steps.iter().skip(1) {
        if let Ok(next) = product.advance(&run, s.state.region, s.time) {
            run = next;
        }
    }
    (run.dc, run.dd)
}

/// What the checks of `agent` do not cover, in words.
fn not_covered(agent: &Agent, plan: Option<&Plan>) -> Vec<String> {
    let mut out = Vec::new();
    if !agent.hard.nested.is_empty() {
        out.push("the nested conjuncts of the hard part: the step checks and Q_T read the flat part (check `nested_hard`)".to_string());
    }
    if !agent.soft.nested.is_empty() {
        out.push("the costs of the nested soft conjuncts (the certificate charges the flat part's), and Q_T's dead ends where only a nested soft witness is out of reach".to_string());
    }
    if plan.is_some_and(|p| !p.cycle.is_empty()) {
        out.push("the lasso's later periods: its prefix and one period of its cycle are checked, at the times of the first period".to_string());
    }
    out
}
