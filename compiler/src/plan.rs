//! The product `P = T ⊗ A_H` (Definition 10), built on the fly, and the
//! least-violating plan (Problem 1, SEMANTICS.md §4-§5).
//!
//! A product state is a region and a TAhd location; a search label carries
//! the time and the accrued `dc`, `dd` (guards depend on time). Two
//! searches: the paper's `dijkstraHD` (Algorithm 1: one label per state,
//! replaced when `(dh, τ)` is lexicographically smaller) and the exact
//! search (every label no other label of its state dominates). Both pop in
//! `(dh, τ, state)` order, start from any product state with any `(τ, dc,
//! dd)` so that re-planning mid-mission reuses them, and stop at the first
//! accepting label.

use crate::mitl::{Class, Form, Part, TIME_EPS};
use crate::model::{Agent, CheckedMission, RegionId};
use crate::tahd::{Eval, LocationId, Step, Tahd};
use crate::timing;
use crate::wts::Wts;
use missionc_diagnostics::{Code, Diagnostic};
use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};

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
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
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

/// Where a search starts: a product state and the accrued time and costs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Start {
    /// The product state.
    pub state: State,
    /// Time now.
    pub tau: f64,
    /// `dc` accrued so far.
    pub dc: f64,
    /// `dd` accrued so far.
    pub dd: f64,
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
    /// The timed run, from the start state.
    pub steps: Vec<PlanStep>,
    /// Total `dc`.
    pub dc: f64,
    /// Total `dd`.
    pub dd: f64,
    /// `h·dc + (1−h)·dd`.
    pub dh: f64,
    /// Search statistics.
    pub stats: Stats,
}

/// Most labels one search may create before it gives up (a diagnostic, not
/// an exhausted memory: a label and its bookkeeping take about 100 bytes).
pub const MAX_SEARCH_LABELS: usize = 2_000_000;

/// Why no plan was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NoPlan {
    /// No accepting state is reachable.
    Infeasible,
    /// [`MAX_SEARCH_LABELS`] was reached.
    Budget,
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

#[derive(Clone, Copy, Debug)]
struct Label {
    state: State,
    tau: f64,
    dc: f64,
    dd: f64,
    dh: f64,
    parent: u32,
    alive: bool,
}

const NO_PARENT: u32 = u32::MAX;

#[derive(Clone, Copy, Debug, PartialEq)]
struct Entry {
    dh: f64,
    tau: f64,
    key: u64,
    label: u32,
}

impl Eq for Entry {}

impl Ord for Entry {
    fn cmp(&self, o: &Self) -> Ordering {
        // BinaryHeap is a max-heap: reverse for (dh, τ, state) ascending.
        o.dh.total_cmp(&self.dh)
            .then(o.tau.total_cmp(&self.tau))
            .then(o.key.cmp(&self.key))
            .then(o.label.cmp(&self.label))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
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
            .flat_map(|m| {
                let s = &m.sub;
                let window_end = matches!(s.form, Form::Always(_))
                    .then_some(s.b)
                    .filter(|b| b.is_finite());
                [Some(s.a), window_end]
            })
            .flatten()
            .fold(0.0, f64::max);
        Product {
            mission,
            agent,
            wts,
            tahd,
            t_star,
            blocked: Vec::new(),
            label_budget: MAX_SEARCH_LABELS,
            from_here: timing::NominalLoop::new(
                &mission.dynamics[agent.dynamics],
                mission.simulation.dt,
            )
            .map(|lp| {
                let x = crate::wts::center(mission, agent.start);
                let steps = timing::first_steps(mission, wts, &lp, &x, agent.start, true);
                (agent.start, steps)
            }),
        }
    }

    /// The product state at the start of the mission: the agent's start
    /// region with the location reached by reading its labels at time 0.
    pub fn initial(&self) -> Option<Start> {
        let r = self.agent.start;
        match self
            .tahd
            .step(self.tahd.initial(), &|p| self.mission.holds(p, r), 0.0)
        {
            Step::To(location) => Some(Start {
                state: State {
                    region: r,
                    location,
                },
                tau: 0.0,
                dc: 0.0,
                dd: 0.0,
            }),
            _ => None,
        }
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
    fn successors(&self, s: State, tau: f64, first: bool, out: &mut Vec<(State, f64)>) {
        out.clear();
        for t in self.wts.outgoing(s.region) {
            if self.blocked.contains(&t.to) {
                continue;
            }
            let arrive = tau + self.duration(t, first);
            let to = t.to;
            if let Step::To(location) =
                self.tahd
                    .step(s.location, &|p| self.mission.holds(p, to), arrive)
            {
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

    /// `A` dominates `B` (§5): `dh_A ≤ dh_B` and either the same time, or an
    /// earlier time no earlier than `T*`.
    fn dominates(&self, a: &Label, b: &Label) -> bool {
        a.dh <= b.dh + TIME_EPS
            && ((a.tau - b.tau).abs() <= TIME_EPS
                || (a.tau <= b.tau && a.tau >= self.t_star - TIME_EPS))
    }

    /// The least-violating plan from `start` for preference `h`.
    pub fn plan(&self, start: Start, h: f64, search: Search) -> Result<Plan, (NoPlan, Stats)> {
        self.plan_within(start, h, search, self.label_budget)
    }

    /// [`Product::plan`] with at most `budget` labels.
    pub fn plan_within(
        &self,
        start: Start,
        h: f64,
        search: Search,
        budget: usize,
    ) -> Result<Plan, (NoPlan, Stats)> {
        let dh = |dc: f64, dd: f64| h * dc + (1.0 - h) * dd;
        let mut labels: Vec<Label> = Vec::new();
        let mut per_state: HashMap<u64, Vec<u32>> = HashMap::new();
        let mut heap = BinaryHeap::new();
        let mut stats = Stats::default();
        let first = Label {
            state: start.state,
            tau: start.tau,
            dc: start.dc,
            dd: start.dd,
            dh: dh(start.dc, start.dd),
            parent: NO_PARENT,
            alive: true,
        };
        labels.push(first);
        per_state.insert(start.state.key(), vec![0]);
        heap.push(Entry {
            dh: first.dh,
            tau: first.tau,
            key: start.state.key(),
            label: 0,
        });
        stats.labels_created = 1;
        let mut succ = Vec::new();
        while let Some(e) = heap.pop() {
            let cur = labels[e.label as usize];
            if !cur.alive {
                continue;
            }
            stats.labels_expanded += 1;
            if self.tahd.accepting(cur.state.location) {
                stats.product_states = per_state.len();
                return Ok(self.reconstruct(&labels, e.label, h, stats));
            }
            self.successors(cur.state, cur.tau, e.label == 0, &mut succ);
            for &(next, arrive) in &succ {
                let (ddc, ddd) = step_cost(self.tahd, cur.state.location, cur.tau, arrive);
                let cand = Label {
                    state: next,
                    tau: arrive,
                    dc: cur.dc + ddc,
                    dd: cur.dd + ddd,
                    dh: dh(cur.dc + ddc, cur.dd + ddd),
                    parent: e.label,
                    alive: true,
                };
                let key = next.key();
                let existing = per_state.entry(key).or_default();
                match search {
                    Search::Paper => {
                        if let Some(&old) = existing.first() {
                            let o = &labels[old as usize];
                            let better = (cand.dh, cand.tau) < (o.dh, o.tau)
                                && (o.dh - cand.dh > TIME_EPS || o.tau - cand.tau > TIME_EPS);
                            if !better {
                                continue;
                            }
                            labels[old as usize].alive = false;
                            existing.clear();
                        }
                    }
                    Search::Exact => {
                        if existing
                            .iter()
                            .any(|&i| self.dominates(&labels[i as usize], &cand))
                        {
                            continue;
                        }
                        existing.retain(|&i| {
                            let dominated = self.dominates(&cand, &labels[i as usize]);
                            if dominated {
                                labels[i as usize].alive = false;
                            }
                            !dominated
                        });
                    }
                }
                if labels.len() >= budget {
                    stats.product_states = per_state.len();
                    return Err((NoPlan::Budget, stats));
                }
                let id = labels.len() as u32;
                labels.push(cand);
                per_state.entry(key).or_default().push(id);
                heap.push(Entry {
                    dh: cand.dh,
                    tau: cand.tau,
                    key,
                    label: id,
                });
                stats.labels_created += 1;
            }
        }
        stats.product_states = per_state.len();
        Err((NoPlan::Infeasible, stats))
    }

    fn reconstruct(&self, labels: &[Label], last: u32, h: f64, stats: Stats) -> Plan {
        let mut steps = Vec::new();
        let mut i = last;
        while i != NO_PARENT {
            let l = &labels[i as usize];
            steps.push(PlanStep {
                state: l.state,
                time: l.tau,
                dc: l.dc,
                dd: l.dd,
            });
            i = l.parent;
        }
        steps.reverse();
        let end = &labels[last as usize];
        Plan {
            steps,
            dc: end.dc,
            dd: end.dd,
            dh: h * end.dc + (1.0 - h) * end.dd,
            stats,
        }
    }
}

/// An agent's transition system and automaton, built once; its products
/// borrow them.
pub struct AgentModel {
    /// The WTS of the agent's plant.
    pub wts: Wts,
    /// The agent's TAhd.
    pub tahd: Tahd,
}

impl AgentModel {
    /// Builds the WTS and the TAhd of an agent.
    pub fn build(m: &CheckedMission, agent: &Agent) -> AgentModel {
        AgentModel {
            wts: Wts::build(m, &m.dynamics[agent.dynamics]).0,
            tahd: Tahd::build(m, agent),
        }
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
    match product.plan(start, h, search) {
        Ok(p) => Ok(p),
        Err((NoPlan::Budget, _)) => Err(Diagnostic::new(
            Code::SearchBudget,
            agent.span,
            format!(
                "the plan search of agent `{}` created more than {MAX_SEARCH_LABELS} labels",
                agent.name
            ),
        )
        .help("coarsen the partition or simplify the specification")),
        Err((NoPlan::Infeasible, _)) => {
            if search == Search::Paper && product.plan(start, h, Search::Exact).is_ok() {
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

/// Most labels `check`'s feasibility searches may create, over all agents.
pub const CHECK_SEARCH_LABELS: usize = 250_000;

/// Agents whose TAhd could have more locations than this are left to `plan`
/// by `check` (building their automaton is the expensive part).
pub const CHECK_TAHD_LOCATIONS: u64 = 1 << 16;

/// The feasibility diagnostics `check` reports: every agent within the
/// check budgets ([`CHECK_SEARCH_LABELS`] over all agents,
/// [`CHECK_TAHD_LOCATIONS`] per agent) is searched; the others, and any
/// search that outgrows the budget, are left to `plan`, which has the larger
/// [`MAX_SEARCH_LABELS`]. `plants` holds the transition systems already
/// built, by dynamics index; the others are built here.
pub fn check_feasibility(m: &CheckedMission, plants: &HashMap<usize, &Wts>) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    let mut budget = CHECK_SEARCH_LABELS;
    let mut built: HashMap<usize, Wts> = HashMap::new();
    for agent in &m.agents {
        let bound = crate::mitl::location_bound(
            agent.hard.subformulas.iter().chain(&agent.soft.subformulas),
        );
        if budget == 0 || bound > CHECK_TAHD_LOCATIONS {
            continue;
        }
        let wts = match plants.get(&agent.dynamics) {
            Some(w) => *w,
            None => &*built
                .entry(agent.dynamics)
                .or_insert_with(|| Wts::build(m, &m.dynamics[agent.dynamics]).0),
        };
        let tahd = Tahd::build(m, agent);
        let mut product = Product::new(m, agent, wts, &tahd);
        product.label_budget = budget;
        let Some(start) = product.initial() else {
            continue;
        };
        match product.plan(start, agent.preference.h, Search::Exact) {
            Ok(p) => budget = budget.saturating_sub(p.stats.labels_created),
            Err((NoPlan::Budget, _)) => budget = 0,
            Err((NoPlan::Infeasible, stats)) => {
                budget = budget.saturating_sub(stats.labels_created);
                out.push(diagnose_within(m, agent, wts, budget.max(1)));
            }
        }
    }
    out
}

fn reachable(m: &CheckedMission, wts: &Wts, start: RegionId, forbidden: &[bool]) -> Vec<bool> {
    let mut seen = vec![false; m.regions.len()];
    let mut stack = vec![start];
    seen[start.0 as usize] = true;
    while let Some(r) = stack.pop() {
        for t in wts.outgoing(r) {
            let i = t.to.0 as usize;
            if !seen[i] && !forbidden[i] {
                seen[i] = true;
                stack.push(t.to);
            }
        }
    }
    seen
}

fn diagnose_within(m: &CheckedMission, agent: &Agent, wts: &Wts, budget: usize) -> Diagnostic {
    let n = m.regions.len();
    let holds_in = |b: &crate::mitl::Beta, r: usize| b.eval(&|p| m.holds(p, RegionId(r as u32)));
    // Regions an unbounded hard G forbids from time 0 on.
    let mut forbidden = vec![false; n];
    for s in &agent.hard.subformulas {
        if let Form::Always(b) = &s.form {
            if s.a <= TIME_EPS && s.b.is_infinite() {
                for (r, f) in forbidden.iter_mut().enumerate() {
                    *f |= !holds_in(b, r);
                }
            }
        }
    }
    let open = reachable(m, wts, agent.start, &forbidden);
    let any = reachable(m, wts, agent.start, &vec![false; n]);
    let start = &m.regions[agent.start.0 as usize].name;
    for s in agent.hard.subformulas.iter().chain(&agent.soft.subformulas) {
        let target = match &s.form {
            Form::Eventually(b) | Form::Until(_, b) => b,
            _ => continue,
        };
        if (0..n).any(|r| open[r] && holds_in(target, r)) {
            continue;
        }
        let help = if (0..n).any(|r| any[r] && holds_in(target, r)) {
            // A forbidden region on the border of what can be reached blocks the way.
            let blocker = (0..n)
                .filter(|&r| open[r])
                .flat_map(|r| {
                    wts.outgoing(RegionId(r as u32))
                        .iter()
                        .map(|t| t.to.0 as usize)
                })
                .find(|&r| forbidden[r]);
            let mut h =
                "the regions where it holds are reachable only through regions a hard `G` forbids"
                    .to_string();
            if let Some(b) = blocker {
                h.push_str(&format!(", such as `{}`", m.regions[b].name));
            }
            h
        } else {
            "no region where it holds is connected to the start by transitions".to_string()
        };
        let code = if s.part == Part::Hard {
            Code::HardInfeasible
        } else {
            Code::SoftTargetUnreachable
        };
        return Diagnostic::new(
            code,
            s.span,
            format!(
                "{} subformula `{}` can never be met from `{start}`",
                s.part.as_str(),
                s.text
            ),
        )
        .label("its target is unreachable")
        .with(agent.span, "for this agent")
        .help(help);
    }
    // The hard part alone, then each hard subformula alone.
    let alone = |hard: Vec<crate::mitl::Subformula>| -> bool {
        let mut a = agent.clone();
        a.hard.subformulas = hard;
        a.soft.subformulas.clear();
        let t = Tahd::build(m, &a);
        let mut p = Product::new(m, &a, wts, &t);
        p.label_budget = budget;
        // Out of budget counts as feasible: the diagnosis then blames no subformula.
        p.initial().is_some_and(|st| {
            !matches!(p.plan(st, 0.5, Search::Exact), Err((NoPlan::Infeasible, _)))
        })
    };
    if !alone(agent.hard.subformulas.clone()) {
        let culprit = agent
            .hard
            .subformulas
            .iter()
            .find(|s| !alone(vec![(*s).clone()]));
        let (span, what) = match culprit {
            Some(s) => (
                s.span,
                format!("hard subformula `{}` cannot be met", s.text),
            ),
            None => (
                agent.hard.span.unwrap_or(agent.span),
                "the hard subformulas cannot be met together".to_string(),
            ),
        };
        return Diagnostic::new(
            Code::HardInfeasible,
            span,
            format!("{what} by agent `{}`", agent.name),
        )
        .label("no run of the transition system satisfies it")
        .help("make it soft, relax its interval, or add transitions");
    }
    Diagnostic::new(
        Code::NoAcceptingState,
        agent.soft.span.unwrap_or(agent.span),
        format!(
            "no run of agent `{}` ends in an accepting state",
            agent.name
        ),
    )
    .label("these subformulas cannot all be settled at the end of a run")
    .help("every run must end where each deadline is met and no unbounded `G` is violated")
}

/// The product materialised as a petgraph graph: every product state
/// reachable from the start, each at its earliest arrival time, with the
/// transitions enabled at that time. Edge weights are `(duration, dh
/// increment)` at that time. `compile --emit product`, `Q_T` and the
/// benchmark floor use it; the searches never build it.
pub struct ProductGraph {
    /// Nodes: `(state, earliest arrival time)`.
    pub graph: petgraph::graph::DiGraph<(State, f64), (f64, f64)>,
    /// The start node.
    pub start: petgraph::graph::NodeIndex,
    /// Node of each state.
    pub index: HashMap<State, petgraph::graph::NodeIndex>,
}

/// Most product states `materialise` builds.
pub const MAX_PRODUCT_STATES: usize = 5_000_000;

impl Product<'_> {
    /// Materialises the reachable product (Definition 10) by a Dijkstra on
    /// arrival time; `None` beyond [`MAX_PRODUCT_STATES`].
    pub fn materialise(&self, start: Start, h: f64) -> Option<ProductGraph> {
        use petgraph::graph::{DiGraph, NodeIndex};
        #[derive(PartialEq)]
        struct T(f64, State);
        impl Eq for T {}
        impl Ord for T {
            fn cmp(&self, o: &Self) -> Ordering {
                o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
            }
        }
        impl PartialOrd for T {
            fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
                Some(self.cmp(o))
            }
        }
        let mut graph: DiGraph<(State, f64), (f64, f64)> = DiGraph::new();
        let mut index: HashMap<State, NodeIndex> = HashMap::new();
        let mut best: HashMap<State, f64> = HashMap::new();
        let mut done: HashMap<State, bool> = HashMap::new();
        let mut heap = BinaryHeap::new();
        heap.push(T(start.tau, start.state));
        best.insert(start.state, start.tau);
        let mut succ = Vec::new();
        let mut node = |g: &mut DiGraph<(State, f64), (f64, f64)>, s: State, t: f64| -> NodeIndex {
            *index.entry(s).or_insert_with(|| g.add_node((s, t)))
        };
        let start_node = node(&mut graph, start.state, start.tau);
        while let Some(T(tau, s)) = heap.pop() {
            if done.insert(s, true).is_some() {
                continue;
            }
            let from = node(&mut graph, s, tau);
            graph[from].1 = tau;
            self.successors(s, tau, s == start.state && tau == start.tau, &mut succ);
            for &(next, arrive) in &succ {
                if graph.node_count() >= MAX_PRODUCT_STATES {
                    return None;
                }
                let to = node(&mut graph, next, arrive);
                let (dc, dd) = step_cost(self.tahd, s.location, tau, arrive);
                graph.add_edge(from, to, (arrive - tau, h * dc + (1.0 - h) * dd));
                if best.get(&next).is_none_or(|&b| arrive < b) {
                    best.insert(next, arrive);
                    heap.push(T(arrive, next));
                }
            }
        }
        Some(ProductGraph {
            graph,
            start: start_node,
            index,
        })
    }

    /// `Q_T` (§7) of the product materialised from `start`, as a set (empty
    /// if the product is over [`MAX_PRODUCT_STATES`]).
    pub fn dead_ends(&self, start: Start, h: f64) -> std::collections::HashSet<State> {
        self.materialise(start, h)
            .map(|g| g.q_t(self.tahd).into_iter().collect())
            .unwrap_or_default()
    }
}

impl ProductGraph {
    /// `Q_T` (§7): the states from which no accepting state is reachable.
    pub fn q_t(&self, tahd: &Tahd) -> Vec<State> {
        // One backward search from every accepting state at once.
        let g = &self.graph;
        let mut can_accept = vec![false; g.node_count()];
        let mut queue: Vec<petgraph::graph::NodeIndex> = g
            .node_indices()
            .filter(|&n| tahd.accepting(g[n].0.location))
            .collect();
        for n in &queue {
            can_accept[n.index()] = true;
        }
        while let Some(n) = queue.pop() {
            for m in g.neighbors_directed(n, petgraph::Direction::Incoming) {
                if !can_accept[m.index()] {
                    can_accept[m.index()] = true;
                    queue.push(m);
                }
            }
        }
        g.node_indices()
            .filter(|n| !can_accept[n.index()])
            .map(|n| g[n].0)
            .collect()
    }

    /// `Q_T^t` (§7): each state of `Q_T` with the earliest time it can be entered.
    pub fn q_t_timed(&self, tahd: &Tahd) -> Vec<(State, f64)> {
        self.q_t(tahd)
            .into_iter()
            .map(|s| (s, self.graph[self.index[&s]].1))
            .collect()
    }
}

/// The regions a step may not enter for the human's sake: those whose entry
/// at `t` violates the hard part, or leads to a `Q_T` state (§7, §10), from
/// which the task can no longer be completed.
pub fn dangerous(
    m: &CheckedMission,
    tahd: &Tahd,
    q_t: &std::collections::HashSet<State>,
    loc: LocationId,
    t: f64,
) -> Vec<RegionId> {
    (0..m.regions.len() as u32)
        .map(RegionId)
        .filter(|&r| match tahd.step(loc, &|p| m.holds(p, r), t) {
            Step::To(l) => q_t.contains(&State {
                region: r,
                location: l,
            }),
            _ => true,
        })
        .collect()
}
