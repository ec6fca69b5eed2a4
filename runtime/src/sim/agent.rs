//! One simulated agent: its models, state, plan and what it is doing
//! (following its plan, getting out of the way, a joint schedule), and
//! re-planning from where it is through the compiler's search.

use super::costs::of_plan;
use super::{AgentTrace, Event, EventKind};
use missionc_compiler::learn::Line;
use missionc_compiler::mitl::{Form, Part};
use missionc_compiler::model::{CheckedMission, RegionId};
use missionc_compiler::plan::{Branch, Broken, NoPlan, Product, Search, Start, State};
use missionc_compiler::tahd::{LocationId, Step, Tahd};
use missionc_compiler::timing::{first_steps, NominalLoop};
use nalgebra::DVector;

/// Most labels one dead-end check (is there still a plan after entering a
/// region now?) may create; past it the region counts as not a dead end.
pub const DEAD_END_LABELS: usize = 100_000;

/// What an agent is doing.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) enum Mode {
    /// Following its plan (or, when done, holding where it is).
    Plan,
    /// A temporary task: along `route` to a refuge off the way of
    /// `yields_to`, then holding there until they have passed `area`.
    Yield {
        route: Vec<RegionId>,
        step: usize,
        yields_to: Vec<usize>,
        area: Vec<RegionId>,
    },
    /// A finished agent going back to where it finished.
    Return { route: Vec<RegionId>, step: usize },
    /// Executing its moves of the joint schedule of group `id`.
    Group(usize),
}

/// The agent's current wait stretch: the agent in the way and the index of
/// the stretch's event.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct Waiting {
    pub on: usize,
    pub since: f64,
    pub event: usize,
    /// When it last re-planned around the agents in the way.
    pub replanned: f64,
}

pub(crate) struct Agent<'a> {
    /// Index in the mission's agents.
    pub index: usize,
    pub product: Product<'a>,
    pub nominal: NominalLoop<'a>,
    pub x: DVector<f64>,
    /// The finite time bounds of the agent's specification, sorted: the
    /// forbidden set can change when one passes.
    pub bounds: Vec<f64>,
    /// Whether a human (an operator or a script) can steer it; without one
    /// κ weighs nothing and its forbidden set is not needed.
    pub human: bool,
    /// Whether the agent has reached the hub of its current region since it
    /// entered it (the controller then heads for the next one).
    pub hub: bool,
    pub state: State,
    /// The costs accrued up to the last entry (with nested conjuncts, the
    /// flat part's: each reading has its own, `obligations`).
    pub tau_dc_dd: (f64, f64),
    /// With nested conjuncts, every reading of the entries so far
    /// (`missionc_compiler::plan::Branch`); `None` without them.
    pub obligations: Option<Vec<Branch>>,
    /// The lasso it runs, when its plan is one (`patrol.rs`).
    pub patrol: Option<super::patrol::Patrol>,
    pub plan: Vec<RegionId>,
    /// The TAhd location after each entry of the plan.
    pub plan_locs: Vec<LocationId>,
    /// The planned time of the plan's last entry.
    pub plan_end: f64,
    pub next: usize,
    pub h: f64,
    pub earlier: Vec<Line>,
    pub trace: AgentTrace,
    pub mode: Mode,
    /// The region it finished in (a finished agent moved aside comes back).
    pub home: Option<RegionId>,
    pub waiting: Option<Waiting>,
    /// The agent in the region it wants to enter, as of its last step.
    pub blocked_on: Option<usize>,
    /// When a failed re-plan may be tried again.
    pub retry_at: f64,
    /// Whether its last re-plan failed (it holds and tries again).
    pub no_plan: bool,
    pub u_h: DVector<f64>,
    pub human_goal: Option<RegionId>,
    /// Progress towards its goal: the goal, the fewest region moves to it
    /// seen, when that was, and the region and moves of the last check.
    pub progress: Progress,
    /// The agents it waited for lately (livelock groups include them).
    pub blockers: Vec<usize>,
    /// Cached forbidden regions near the agent (for κ's `d_t`): the
    /// location, the region, the epoch of the specification's time bounds
    /// and the time they were computed at, and the regions.
    pub bad: (LocationId, RegionId, usize, f64, Vec<RegionId>),
    /// The zero-order hold at a sixteenth of `dt`, for following the path
    /// between samples (`None` when `A = 0`: the path is the chord).
    pub fine: Option<crate::dynamics::Discretised>,
    /// The deadline-aware κ's factor this sample (1 without it).
    pub gate: f64,
    /// Its latest time `L`, for the plan index and location it was
    /// computed at.
    pub latest: Option<(usize, LocationId, f64)>,
    /// The any-entry bound of each transition used so far.
    pub ways: std::collections::HashMap<(RegionId, RegionId), f64>,
    /// In a distributed run, a peer this process lost: it stays where it
    /// was last seen, as a broken run stays where it broke (no search
    /// moves it, no one waits for it to move).
    pub lost: bool,
    /// The region the human's input pushed it into at its last step, held
    /// back only by another agent or a claim not granted (the wall clock
    /// claims it next, so that the push is taken as `simulate` takes it).
    pub pushed_into: Option<RegionId>,
}

impl Agent<'_> {
    /// Whether the agent stays where it is for good: its run broke, or
    /// its process was lost.
    pub fn stopped(&self) -> bool {
        self.lost || self.trace.broken.is_some()
    }
}

impl Agent<'_> {
    /// The run at its last entry: the automaton state, the entry's time
    /// and the costs accrued up to it.
    pub fn at_entry(&self) -> Start {
        Start {
            state: self.state,
            tau: self.trace.visited.last().map_or(0.0, |v| v.1),
            dc: self.tau_dc_dd.0,
            dd: self.tau_dc_dd.1,
            obligations: self.obligations.clone(),
        }
    }

    /// The search start now: the costs accrued up to the last region entry
    /// plus those of the stay since (charged by the current location).
    pub fn start_at(&self, t: f64) -> Start {
        self.product.stay(&self.at_entry(), t)
    }

    /// Whether entering `r` at `t` breaks the hard part: a flat hard
    /// subformula, or every reading of the nested ones (past one of their
    /// limits it counts as broken).
    pub fn breaks(&self, m: &CheckedMission, r: RegionId, t: f64) -> bool {
        self.breaks_from(
            m,
            self.obligations.as_ref().map(|_| self.at_entry()).as_ref(),
            r,
            t,
        )
    }

    /// [`Agent::breaks`] with the run at the last entry already read
    /// (`Some` only with nested conjuncts).
    fn breaks_from(&self, m: &CheckedMission, now: Option<&Start>, r: RegionId, t: f64) -> bool {
        let tahd = self.product.tahd;
        if matches!(
            tahd.step(self.state.location, &|p| m.holds(p, r), t),
            Step::Hard(_)
        ) {
            return true;
        }
        now.is_some_and(|now| {
            matches!(
                self.product.advance(now, r, t),
                Err(Broken::Nested | Broken::Overflow(_))
            )
        })
    }

    /// Whether staying in its region until `t` passes a hard deadline.
    pub fn stay_breaks(&self, m: &CheckedMission, t: f64) -> bool {
        let here = self.state.region;
        matches!(
            self.product
                .tahd
                .step(self.state.location, &|p| m.holds(p, here), t),
            Step::Hard(_)
        ) || self.product.nested_deadline_passed(&self.at_entry(), t)
    }

    /// Regions whose entry at `t` would break the hard part. Without
    /// nested obligations only the automaton's step decides, and it is the
    /// same in every region where none of its propositions holds: that
    /// step is taken once, and the regions its propositions name each.
    pub fn forbidden(&self, m: &CheckedMission, t: f64) -> Vec<bool> {
        let now = self.obligations.as_ref().map(|_| self.at_entry());
        if now.is_some() {
            return (0..m.regions.len() as u32)
                .map(|r| self.breaks_from(m, now.as_ref(), RegionId(r), t))
                .collect();
        }
        let tahd = self.product.tahd;
        let elsewhere = matches!(tahd.step(self.state.location, &|_| false, t), Step::Hard(_));
        let mut out = vec![elsewhere; m.regions.len()];
        for p in tahd.atoms() {
            for &r in m.regions_where(&p) {
                if let Some(f) = out.get_mut(r.0 as usize) {
                    *f = self.breaks_from(m, None, r, t);
                }
            }
        }
        out
    }

    /// Times the search's first step from where the agent is.
    pub fn refresh_from_here(&mut self, m: &CheckedMission) {
        let here = self.state.region;
        let steps = first_steps(
            m,
            self.product.wts.outgoing(here),
            &self.nominal,
            &self.x,
            here,
            self.hub,
        );
        self.product.from_here = Some((here, steps));
    }

    /// Whether the task can still be completed after entering `r` at `t`:
    /// the entry keeps the hard part, and a plan exists from the state it
    /// leads to at that time (the timed `Q_T^t`, decided by a search on the
    /// timed product; a search over its label budget counts as yes).
    pub fn can_finish_after(&self, r: RegionId, t: f64) -> bool {
        let Ok(start) = self.product.advance(&self.at_entry(), r, t) else {
            return false;
        };
        !matches!(
            self.product
                .plan_within(&start, self.h, Search::Exact, DEAD_END_LABELS),
            Err((NoPlan::Infeasible, _))
        )
    }

    /// Whether the automaton accepts now: at the last entry, or on reading
    /// the current region again at `t` (a time window that has closed
    /// while the agent stayed, SEMANTICS.md §12.6).
    pub fn accepts(&self, t: f64) -> bool {
        let now = self.at_entry();
        self.product.run_accepts(&now)
            || self
                .product
                .advance(&now, self.state.region, t)
                .is_ok_and(|s| self.product.run_accepts(&s))
    }

    /// Plans the task from the agent's state at `t`, avoiding `blocked`;
    /// on success the plan replaces the current one. A failure is an event
    /// with its reason; the agent then keeps its plan and tries again later.
    pub fn replan(
        &mut self,
        m: &CheckedMission,
        t: f64,
        why: &'static str,
        blocked: Vec<RegionId>,
    ) -> bool {
        let start = self.start_at(t);
        self.product.blocked = blocked;
        self.refresh_from_here(m);
        let result = self.product.plan(&start, self.h, Search::Exact);
        let avoided = !self.product.blocked.is_empty();
        self.product.blocked.clear();
        match result {
            Ok(p) => {
                self.bad.0 = LocationId(u32::MAX);
                self.plan = p.steps.iter().map(|s| s.state.region).collect();
                self.plan_locs = p.steps.iter().map(|s| s.state.location).collect();
                self.patrol = super::patrol::Patrol::of_plan(&p);
                self.latest = None;
                self.plan_end = p.steps.last().map_or(t, |s| s.time);
                self.next = 1;
                self.no_plan = false;
                self.trace.final_plan = of_plan(&p, self.h);
                self.trace.events.push(Event {
                    t,
                    kind: EventKind::Replan(why.into()),
                });
                true
            }
            Err((e, _)) => {
                if !avoided {
                    self.retry_at = t + m.simulation.wait_step;
                    let reason = match e {
                        NoPlan::Infeasible => {
                            "no plan from here: its hard specification can no longer be met"
                        }
                        NoPlan::Budget | NoPlan::Cancelled | NoPlan::Obligations(_) => {
                            "no plan from here within the search's label budget"
                        }
                    };
                    if !self.no_plan {
                        self.trace.events.push(Event {
                            t,
                            kind: EventKind::NoPlan(reason.to_string()),
                        });
                    }
                    self.no_plan = true;
                    self.trace.why = Some(reason.to_string());
                }
                false
            }
        }
    }

    /// The rest of the plan (where it will go), or nothing when it is done
    /// or not following its plan.
    pub fn path_ahead(&self) -> &[RegionId] {
        match (&self.mode, self.trace.done) {
            (Mode::Plan, false) => self.plan.get(self.next..).unwrap_or_default(),
            (Mode::Yield { route, step, .. }, _) | (Mode::Return { route, step }, _) => {
                route.get(*step..).unwrap_or_default()
            }
            _ => &[],
        }
    }

    /// Where the agent's task ends: the last region of its plan.
    /// Whether the agent's task is only to reach one region: `F β` (hard
    /// or soft, with or without a deadline, several only if of one and the
    /// same `β`, each from 0), `G β` invariants,
    /// start conditions; no human to steer it, no nested conjunct. Then
    /// any route over the regions its hard part allows that ends in its
    /// plan's last region does it (in time, if it has a deadline), and the
    /// crowd may plan it jointly from the start.
    pub fn reach_only(&self) -> bool {
        use missionc_compiler::mitl::{Class, Form};
        let monitors = &self.product.tahd.monitors;
        let mut targets = monitors.iter().filter_map(|mo| match &mo.sub.form {
            Form::Eventually(beta) => Some(beta),
            _ => None,
        });
        let Some(target) = targets.next() else {
            return false;
        };
        !self.human
            && self.obligations.is_none()
            && self.patrol.is_none()
            && targets.all(|beta| beta == target)
            && monitors
                .iter()
                .all(|mo| match (&mo.sub.form, mo.sub.class) {
                    (Form::Eventually(_), Class::TypeI | Class::TemporallyBounded) => {
                        mo.sub.a == 0.0
                    }
                    (Form::Always(_), Class::TypeII) => {
                        mo.sub.part == Part::Hard && mo.sub.a == 0.0
                    }
                    (Form::Initial(_), _) => true,
                    _ => false,
                })
    }

    pub fn goal(&self) -> Option<RegionId> {
        (!self.trace.done).then(|| *self.plan.last().unwrap_or(&self.state.region))
    }

    /// The earliest pending hard and soft deadlines (absolute times;
    /// infinite when none is pending).
    pub fn deadlines(&self, t: f64) -> (f64, f64) {
        let tahd = self.product.tahd;
        let (mut hard, mut soft) = (f64::INFINITY, f64::INFINITY);
        for (mo, e) in tahd.monitors.iter().zip(tahd.eval(self.state.location)) {
            if pending_deadline(mo, *e, t) {
                let slot = if mo.sub.part == Part::Hard {
                    &mut hard
                } else {
                    &mut soft
                };
                *slot = slot.min(mo.sub.b);
            }
        }
        (hard, soft)
    }

    /// The priority key (smaller goes first): an agent with a pending hard
    /// deadline first, then by slack (the earliest pending deadline minus
    /// the planned finish), finished agents last, declaration order last.
    pub fn priority(&self, t: f64) -> (u8, f64, usize) {
        if self.trace.done {
            return (3, f64::INFINITY, self.index);
        }
        let (hard, soft) = self.deadlines(t);
        let finish = self.plan_end.max(t);
        if hard.is_finite() {
            (0, hard - finish, self.index)
        } else if soft.is_finite() {
            (1, soft - finish, self.index)
        } else {
            (2, f64::INFINITY, self.index)
        }
    }
}

/// How far an agent is from its goal, and since when it got no nearer.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct Progress {
    pub goal: RegionId,
    pub best: u32,
    pub since: f64,
    pub region: RegionId,
    pub hops: u32,
}

impl Agent<'_> {
    /// The fewest region moves from where the agent is to `goal` over its
    /// transition system and the regions its hard part allows now, ignoring
    /// other agents (`u32::MAX`: none).
    pub fn hops_to(&self, m: &CheckedMission, goal: RegionId, t: f64) -> u32 {
        let start = self.state.region;
        if start == goal {
            return 0;
        }
        let bad = self.forbidden(m, t);
        let wts = self.product.wts;
        let mut dist: std::collections::HashMap<RegionId, u32> =
            std::collections::HashMap::from([(start, 0)]);
        let mut queue = std::collections::VecDeque::from([start]);
        while let Some(r) = queue.pop_front() {
            let d = dist[&r];
            for tr in wts.outgoing(r).filter(|tr| !bad[tr.to.0 as usize]) {
                if tr.to == goal {
                    return d + 1;
                }
                if let std::collections::hash_map::Entry::Vacant(e) = dist.entry(tr.to) {
                    e.insert(d + 1);
                    queue.push_back(tr.to);
                }
            }
        }
        u32::MAX
    }
}

/// Whether monitor `mo`, evaluated `e`, is a deadline pending at `t`: an
/// `F` or `U` with a finite bound not passed yet and not yet satisfied.
pub(crate) fn pending_deadline(
    mo: &missionc_compiler::tahd::Monitor,
    e: missionc_compiler::tahd::Eval,
    t: f64,
) -> bool {
    matches!(mo.sub.form, Form::Eventually(_) | Form::Until(..))
        && mo.sub.b.is_finite()
        && mo.sub.b >= t
        && e == missionc_compiler::tahd::Eval::Unc
}

/// The finite bounds `a`, `b` of every subformula, sorted and deduplicated.
pub(crate) fn time_bounds(tahd: &Tahd) -> Vec<f64> {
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
