//! The product `P = T ⊗ A_H` (Definition 10), built on the fly, and the
//! least-violating plan (Problem 1, SEMANTICS.md §4-§5).
//!
//! A product state is a region and a TAhd location; a search label carries
//! the time and the accrued `dc`, `dd` (guards depend on time). Two
//! searches: the paper's `dijkstraHD` (Algorithm 1: one label per state,
//! replaced when `(dh, τ)` is lexicographically smaller) and the exact
//! search (every label no other label of its state dominates, an A* with
//! the bound of `bound.rs`). Both pop in a total order (`heap.rs`), start
//! from any product state with any `(τ, dc,
//! dd)` so that re-planning mid-mission reuses them, and stop at the first
//! accepting label.

use crate::mitl::{Class, Form, Part};
use crate::model::{Agent, CheckedMission, RegionId};
use crate::tahd::{Eval, LocationId, Step, Tahd};
use crate::timing;
use crate::wts::Wts;
use missionc_diagnostics::{Code, Diagnostic};
use std::sync::Arc;

mod bound;
mod chunks;
mod feasibility;
mod front;
mod heap;
mod lasso;
mod length;
pub use length::TooLong;
mod nested;
mod reach;
pub use nested::Locations;
mod run;
pub use run::{Branch, Broken};
mod safe;
mod search;
mod states;

use feasibility::diagnose_within;
pub use feasibility::{
    check_feasibility, CHECK_HARD_LABELS, CHECK_SEARCH_LABELS, CHECK_TAHD_LOCATIONS,
};
pub use safe::{dangerous, ProductGraph, MAX_PRODUCT_STATES};

/// Which search.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Search {
    /// The exact search of §5 (default).
    Exact,
    /// The paper's `dijkstraHD`.
    Paper,
}

impl Search {
    /// `"exact"` or `"paper"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Search::Exact => "exact",
            Search::Paper => "paper",
        }
    }
}

/// A product state.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
pub struct State {
    /// The region (WTS state).
    pub region: RegionId,
    /// The TAhd location.
    pub location: LocationId,
}

impl State {
    fn key(self) -> u64 {
        (u64::from(self.region.0) << 32) | u64::from(self.location.0)
    }
}

/// Where a search starts: a product state and the accrued time and costs
/// (`run.rs` follows a real run into one).
#[derive(Clone, Debug, PartialEq)]
pub struct Start {
    /// The product state.
    pub state: State,
    /// Time now.
    pub tau: f64,
    /// `dc` accrued so far.
    pub dc: f64,
    /// `dd` accrued so far.
    pub dd: f64,
    /// With nested conjuncts, the readings of the run so far, each with
    /// its own costs (which then stand for `dc`, `dd`: those are the flat
    /// part's); `None` reads the region of `state` as the mission's first
    /// entry at `tau`.
    pub obligations: Option<Vec<Branch>>,
}

/// One step of a plan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanStep {
    /// The product state entered.
    pub state: State,
    /// Arrival time.
    pub time: f64,
    /// `dc` accrued up to here.
    pub dc: f64,
    /// `dd` accrued up to here.
    pub dd: f64,
}

/// Search statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Distinct product states reached.
    pub product_states: usize,
    /// Labels created.
    pub labels_created: usize,
    /// Labels expanded (popped and not dominated).
    pub labels_expanded: usize,
}

/// A least-violating plan.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// The timed run, from the start state (for a lasso, its prefix).
    pub steps: Vec<PlanStep>,
    /// For a lasso (SEMANTICS.md §12.5), the cycle repeated after the
    /// prefix: its entries, the last back in the prefix's last state; times
    /// and costs go on from the prefix's end. Empty for a finite plan.
    pub cycle: Vec<PlanStep>,
    /// Total `dc` (for a lasso, the prefix's and one period's).
    pub dc: f64,
    /// Total `dd`.
    pub dd: f64,
    /// `h·dc + (1−h)·dd`.
    pub dh: f64,
    /// Search statistics.
    pub stats: Stats,
}

pub use missionc_diagnostics::limits::LABEL_BYTES;

/// Bytes one label of the paper's search costs (one label per state, no
/// front): measured about 70, with a margin.
pub const PAPER_LABEL_BYTES: usize = 96;

pub use missionc_diagnostics::limits::SEARCH_MEMORY_BYTES;

pub use missionc_diagnostics::limits::MAX_SEARCH_LABELS;

/// The label budget of a `search` allowed `bytes` of memory (at least 1).
pub fn labels_for_memory(bytes: u64, search: Search) -> usize {
    let per = match search {
        Search::Exact => LABEL_BYTES,
        Search::Paper => PAPER_LABEL_BYTES,
    };
    usize::try_from(bytes / per as u64)
        .unwrap_or(usize::MAX)
        .clamp(1, u32::MAX as usize - 1)
}

/// The memory a search's label budget stands for, in MiB.
fn budget_mib(labels: usize, search: Search) -> u64 {
    let per = match search {
        Search::Exact => LABEL_BYTES,
        Search::Paper => PAPER_LABEL_BYTES,
    };
    (labels as u64 * per as u64) >> 20
}

/// Why no plan was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NoPlan {
    /// No accepting state is reachable.
    Infeasible,
    /// [`MAX_SEARCH_LABELS`] was reached.
    Budget,
    /// [`Product::cancel`] was raised.
    Cancelled,
    /// Reading an entry with the nested conjuncts' obligations would go
    /// past one of their limits.
    Obligations(crate::obligations::Overflow),
}

/// The product of an agent's WTS and TAhd, and the searches over it.
pub struct Product<'a> {
    /// The mission.
    pub mission: &'a CheckedMission,
    /// The agent.
    pub agent: &'a Agent,
    /// Its transition system.
    pub wts: &'a Wts,
    /// Its automaton.
    pub tahd: &'a Tahd,
    /// Its nested conjuncts' obligations (SEMANTICS.md §12), if any: a
    /// search's locations are then pairs of a TAhd location and a state of
    /// them (`nested.rs`), and it starts at the mission's start.
    pub nested: Option<crate::obligations::Formula>,
    /// `T*`: the largest lower bound and `G` window end (§5).
    pub t_star: f64,
    /// Region pairs to avoid (collision avoidance sets their cost to ∞).
    pub blocked: Vec<RegionId>,
    /// Most labels a search may create ([`MAX_SEARCH_LABELS`] by default).
    pub label_budget: usize,
    /// Durations of the first step from where the agent really is (the
    /// runtime's nominal loop simulated from its state, [`timing::first_steps`]),
    /// overriding the transition system's bounds for the transitions leaving
    /// that region when a search starts there. [`Product::new`] sets it for
    /// the centre of the start region, where every agent starts.
    pub from_here: Option<(RegionId, Vec<(RegionId, f64)>)>,
    /// Polled by the searches (never raised by default).
    pub cancel: crate::cancel::Cancel,
    /// The soft deadlines' travel times of the exact search's bound
    /// (`bound.rs`), computed by the first search that needs them: they
    /// depend only on the WTS and the automaton, so re-plans and the
    /// learner's values of `h` share them.
    deadlines: std::sync::OnceLock<Vec<bound::Deadline>>,
    /// The longest step of a run ([`Product::longest_step`]), computed once.
    longest: std::sync::OnceLock<f64>,
}

/// The subformula's share of `T*` (§5): its lower bound, and for a `G` its
/// window end; past them, arriving later never helps it.
pub(crate) fn later_is_never_better_after(s: &crate::mitl::Subformula) -> f64 {
    let window_end = if matches!(s.form, Form::Always(_)) && s.b.is_finite() {
        s.b
    } else {
        0.0
    };
    s.a.max(window_end)
}

/// Cost increments of one step charged by the source location (§4).
pub fn step_cost(tahd: &Tahd, loc: LocationId, t0: f64, t1: f64) -> (f64, f64) {
    let dd = (t1 - t0) * f64::from(tahd.dd(loc));
    let mut dc = 0.0;
    for (m, &e) in tahd.monitors.iter().zip(tahd.eval(loc)) {
        let s = &m.sub;
        if s.part != Part::Soft || s.class != Class::TemporallyBounded || e == Eval::Sat {
            continue;
        }
        dc += match s.form {
            // W = (b, ∞) for deadlines.
            Form::Eventually(_) | Form::Until(..) => (t1 - t0.max(s.b)).max(0.0),
            // W = [a, b] for a G in vio.
            Form::Always(_) if e == Eval::Vio => (t1.min(s.b) - t0.max(s.a)).max(0.0),
            _ => 0.0,
        };
    }
    (dc, dd)
}

impl Product<'_> {
    /// The cost increments of one step leaving a TAhd location `loc` and,
    /// with nested conjuncts, an obligations state `o` (§12.4: `dd` runs at
    /// rate 1 while a nested invariant is violated, whatever the flat
    /// part's rate). The one rule of the searches, lassos and followed runs.
    pub(crate) fn pair_step_cost(
        &self,
        loc: LocationId,
        o: Option<&crate::obligations::State>,
        t0: f64,
        t1: f64,
    ) -> (f64, f64) {
        let (mut dc, mut dd) = step_cost(self.tahd, loc, t0, t1);
        if let (Some(f), Some(o)) = (&self.nested, o) {
            let (c, invariant) = f.step_cost(o, t0, t1);
            dc += c;
            if invariant {
                dd = t1 - t0;
            }
        }
        (dc, dd)
    }
}

impl<'a> Product<'a> {
    /// The product of an agent's transition system and automaton.
    pub fn new(
        mission: &'a CheckedMission,
        agent: &'a Agent,
        wts: &'a Wts,
        tahd: &'a Tahd,
    ) -> Product<'a> {
        let t_star = tahd
            .monitors
            .iter()
            .map(|m| later_is_never_better_after(&m.sub))
            .fold(0.0, f64::max);
        Product {
            mission,
            agent,
            wts,
            tahd,
            nested: crate::obligations::Formula::of_agent(agent),
            t_star,
            blocked: Vec::new(),
            label_budget: MAX_SEARCH_LABELS,
            cancel: crate::cancel::Cancel::default(),
            from_here: timing::NominalLoop::new(
                &mission.dynamics[agent.dynamics],
                mission.simulation.dt,
            )
            .map(|lp| {
                let x = crate::wts::center(mission, agent.start);
                let steps = timing::first_steps(
                    mission,
                    wts.outgoing(agent.start),
                    &lp,
                    &x,
                    agent.start,
                    true,
                );
                (agent.start, steps)
            }),
            deadlines: std::sync::OnceLock::new(),
            longest: std::sync::OnceLock::new(),
        }
    }

    /// The product state at the start of the mission: the agent's start
    /// region with the location reached by reading its labels at time 0.
    /// The search reads the start region's nested conjuncts itself
    /// (`obligations` is `None`); past one of their limits it says which.
    pub fn initial(&self) -> Option<Start> {
        match self.begin() {
            Ok(s) => Some(Start {
                obligations: None,
                ..s
            }),
            Err(run::Broken::Overflow(_)) => self.flat_start().ok(),
            Err(_) => None,
        }
    }

    /// The obligations states of entering the start region `r` at `tau`
    /// (one per choice; `Some(vec![default])` without nested conjuncts,
    /// `None` past one of the obligations' limits).
    pub(crate) fn nested_starts(
        &self,
        r: RegionId,
        tau: f64,
    ) -> Option<Vec<crate::obligations::State>> {
        let Some(f) = &self.nested else {
            return Some(vec![crate::obligations::State::default()]);
        };
        let mut out = Vec::new();
        f.enter(
            &crate::obligations::State::default(),
            tau,
            true,
            &|p| self.mission.holds(p, r),
            tau,
            &mut out,
        )
        .ok()?;
        Some(out)
    }

    /// The duration of a transition; for the first step of a run from the
    /// region [`Product::from_here`] is about, the duration from where the
    /// agent is.
    pub fn duration(&self, t: &crate::wts::Transition, first: bool) -> f64 {
        match &self.from_here {
            Some((here, steps)) if first && *here == t.from => steps
                .iter()
                .find(|(r, _)| *r == t.to)
                .map_or(t.duration, |&(_, d)| d),
            _ => t.duration,
        }
    }

    /// Successors of a product state at time `tau`: `(state, arrival time)`;
    /// `first` for the search's start label.
    fn successors(
        &self,
        s: State,
        tau: f64,
        first: bool,
        out: &mut Vec<(State, f64)>,
        cache: &mut StepCache,
    ) {
        out.clear();
        for t in self.wts.outgoing(s.region) {
            if self.blocked.contains(&t.to) {
                continue;
            }
            let arrive = tau + self.duration(&t, first);
            let to = t.to;
            if let Step::To(location) = self.step_cached(cache, s.location, to, arrive) {
                out.push((
                    State {
                        region: to,
                        location,
                    },
                    arrive,
                ));
            }
        }
    }

    /// [`Tahd::step`] of entering `r` at `tau` from `loc`, through `cache`.
    fn step_cached(&self, cache: &mut StepCache, loc: LocationId, r: RegionId, tau: f64) -> Step {
        if !self.tahd.has_bits() {
            return self.tahd.step(loc, &|p| self.mission.holds(p, r), tau);
        }
        let i = r.0 as usize;
        if cache.regions.len() <= i {
            cache
                .regions
                .resize(self.mission.regions.len().max(i + 1), None);
        }
        let inputs = *cache.regions[i]
            .get_or_insert_with(|| self.tahd.input_bits(&|p| self.mission.holds(p, r)));
        let times = self.tahd.time_bits(tau);
        *cache
            .steps
            .entry((loc.0, inputs, times))
            .or_insert_with(|| self.tahd.step_bits(loc, inputs, times))
    }
}

/// What a search has learnt of the automaton's steps: each region's input
/// bits ([`Tahd::input_bits`], on first use) and each step by (location,
/// input bits, time bits). A step depends on nothing else, so a grid of a
/// million cells with a handful of label classes needs a handful of steps
/// per location.
#[derive(Default)]
pub(crate) struct StepCache {
    regions: Vec<Option<u64>>,
    steps: rustc_hash::FxHashMap<(u32, u64, u64), Step>,
}

/// An agent's transition system and automaton, built once; its products
/// borrow them. The WTS depends only on the agent's dynamics (and the
/// mission's regions), so agents of one dynamics share one.
pub struct AgentModel {
    /// The WTS of the agent's plant.
    pub wts: Arc<Wts>,
    /// The agent's TAhd.
    pub tahd: Tahd,
}

impl AgentModel {
    /// Builds the WTS and the TAhd of an agent.
    pub fn build(m: &CheckedMission, agent: &Agent) -> AgentModel {
        AgentModel::with_wts(
            m,
            agent,
            Arc::new(Wts::build(m, &m.dynamics[agent.dynamics]).0),
        )
    }

    /// Builds the TAhd of an agent, with `wts` (its dynamics' WTS) shared.
    pub fn with_wts(m: &CheckedMission, agent: &Agent, wts: Arc<Wts>) -> AgentModel {
        AgentModel {
            wts,
            tahd: Tahd::build(m, agent),
        }
    }

    /// The models of every agent of `m`, one WTS built per dynamics the
    /// agents use.
    pub fn all(m: &CheckedMission) -> Vec<AgentModel> {
        let mut plants: Vec<Option<Arc<Wts>>> = vec![None; m.dynamics.len()];
        m.agents
            .iter()
            .map(|a| {
                let wts = plants[a.dynamics]
                    .get_or_insert_with(|| Arc::new(Wts::build(m, &m.dynamics[a.dynamics]).0))
                    .clone();
                AgentModel::with_wts(m, a, wts)
            })
            .collect()
    }

    /// The product of the two, for `agent` of `m` (the ones it was built for).
    pub fn product<'a>(&'a self, m: &'a CheckedMission, agent: &'a Agent) -> Product<'a> {
        Product::new(m, agent, &self.wts, &self.tahd)
    }
}

/// Plans for one agent of a checked mission from its start: builds the WTS,
/// the TAhd and the product, searches, and on failure explains why.
pub fn plan_agent(
    m: &CheckedMission,
    agent: &Agent,
    h: f64,
    search: Search,
) -> Result<Plan, Diagnostic> {
    plan_from_start(&AgentModel::build(m, agent).product(m, agent), h, search)
}

/// [`plan_agent`] on a product already built.
pub fn plan_from_start(product: &Product<'_>, h: f64, search: Search) -> Result<Plan, Diagnostic> {
    let (m, agent) = (product.mission, product.agent);
    let Some(start) = product.initial() else {
        return Err(Diagnostic::new(
            Code::HardInfeasible,
            agent.span,
            "the start region violates the hard specification",
        ));
    };
    match product.plan(&start, h, search) {
        Ok(p) => Ok(p),
        Err((NoPlan::Obligations(o), _)) => Err(too_many_obligations(agent, o)),
        Err((NoPlan::Cancelled, _)) => Err(Diagnostic::new(
            Code::SearchBudget,
            agent.span,
            format!("the plan search of agent `{}` was cancelled", agent.name),
        )),
        Err((NoPlan::Budget, stats)) => {
            if let Some(long) = product.too_long(&start, product.label_budget) {
                return Err(too_long(&long, agent, search, product.label_budget));
            }
            let d = Diagnostic::new(
                Code::SearchBudget,
                agent.span,
                format!(
                    "the {} plan search of agent `{}` created more than {} labels (about {} MiB of search memory) over {} product states without reaching an accepting one",
                    search.as_str(),
                    agent.name,
                    product.label_budget,
                    budget_mib(product.label_budget, search),
                    stats.product_states
                ),
            );
            // The paper's search keeps one label per state: it ends quickly,
            // and may have a plan where the exact search is too large.
            let fallback = (search == Search::Exact)
                .then(|| product.plan(&start, h, Search::Paper).ok())
                .flatten();
            Err(match fallback {
                Some(p) => d.help(format!(
                    "`--search paper` finds a plan of dh = {:.6} ({} steps), which may not be the least violating; or coarsen the partition or simplify the specification",
                    p.dh,
                    p.steps.len()
                )),
                None => d.help("give the search more memory (`plan --max-memory MIB`), coarsen the partition or simplify the specification; large time bounds (a point window at a large time, a long `G` window) make the exact search large"),
            })
        }
        Err((NoPlan::Infeasible, _)) => {
            if search == Search::Paper && product.plan(&start, h, Search::Exact).is_ok() {
                return Err(Diagnostic::new(
                    Code::PaperSearchMissed,
                    agent.span,
                    format!("the paper's search finds no plan for agent `{}`, but one exists", agent.name),
                )
                .help("use `--search exact` (the default), which keeps every label that may lead to the optimum"));
            }
            Err(diagnose_within(m, agent, product.wts, MAX_SEARCH_LABELS))
        }
    }
}

/// M0524 for obligations past one of their limits (in a plan search, or
/// the product `compile --emit product` materialises).
pub fn too_many_obligations(agent: &Agent, o: crate::obligations::Overflow) -> Diagnostic {
    use crate::obligations::{Overflow, MAX_NESTED_CHOICES, MAX_NESTED_INSTANCES};
    let c = agent.hard.nested.iter().chain(&agent.soft.nested).next();
    let (what, help) = match o {
        Overflow::Instances(_) => (
            format!("more than {MAX_NESTED_INSTANCES} pending instances of one nested subformula (`MAX_NESTED_INSTANCES`)"),
            "an `F`, `U` or `G` with a lower bound `a > 0` under a `G` keeps one clock per entry inside its window (SEMANTICS.md §12.3); use a lower bound of 0 there, or a shorter window",
        ),
        Overflow::Choices => (
            format!("more than {MAX_NESTED_CHOICES} choices at one entry (`MAX_NESTED_CHOICES`)"),
            "every `F` whose body opens obligations of its own, and every `||` of temporal sides, doubles the choices of an entry where it is open (SEMANTICS.md §12.3); state the task with fewer of them",
        ),
    };
    Diagnostic::new(
        Code::SearchBudget,
        c.map_or(agent.span, |c| c.span),
        format!("the product of agent `{}` would keep {what}", agent.name),
    )
    .help(help)
}

/// M0524 for a search no plan fits in ([`TooLong`]).
fn too_long(long: &TooLong<'_>, agent: &Agent, search: Search, budget: usize) -> Diagnostic {
    Diagnostic::new(
        Code::SearchBudget,
        long.sub.span,
        format!(
            "every plan of agent `{}` lasts until at least {} s, which takes at least {:e} steps of at most {} s: more than the {} plan search's {} labels",
            agent.name,
            crate::mitl::num(long.until),
            long.steps,
            long.longest,
            search.as_str(),
            budget,
        ),
    )
    .label(format!("`{}` is open until then", long.sub.text))
    .help("a plan ends only once every bounded subformula is met, so its time must reach each lower bound and pass each `G` window; use time bounds near the mission's length (`inf` for no upper bound), or give the search more memory (`plan --max-memory MIB`)")
}
