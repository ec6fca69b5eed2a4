//! What `check` decides about a plan's existence, and the diagnosis of an
//! infeasible agent.

use super::reach::Reach;
use super::{NoPlan, Product, Search};
use crate::cancel::Cancel;
use crate::mitl::{Form, Part, TIME_EPS};
use crate::model::{Agent, CheckedMission, RegionId};
use crate::tahd::Tahd;
use crate::wts::Wts;
use missionc_diagnostics::{Code, Diagnostic};
use std::collections::HashMap;

/// Most labels `check`'s full searches (hard and soft parts) may create,
/// over all agents.
pub const CHECK_SEARCH_LABELS: usize = 250_000;

/// Most labels `check`'s search of one agent's hard part alone may create,
/// when its full search outgrew [`CHECK_SEARCH_LABELS`].
pub const CHECK_HARD_LABELS: usize = 250_000;

/// Agents whose TAhd could have more locations than this are left to `plan`
/// by `check` (building their automaton is the expensive part).
pub const CHECK_TAHD_LOCATIONS: u64 = 1 << 16;

/// The feasibility diagnostics `check` reports. A plan exists when the hard
/// part can be met and every soft target can be reached at all (late or
/// not); soft costs do not matter. Per agent, in order:
///
/// 1. a target no run reaches, ignoring time: an error;
/// 2. the full product (hard and soft), while [`CHECK_SEARCH_LABELS`] lasts
///    over all agents: a plan settles it, no plan is diagnosed;
/// 3. otherwise the hard part alone, within [`CHECK_HARD_LABELS`]: cheap,
///    since every label costs 0; infeasible is diagnosed, and a search that
///    outgrows it is an M0525 warning (not decided; `plan` decides, with
///    its larger [`super::MAX_SEARCH_LABELS`]).
///
/// Agents whose automaton could exceed [`CHECK_TAHD_LOCATIONS`] are left to
/// `plan`. `plants` holds the transition systems already built, by dynamics
/// index; the others are built here.
pub fn check_feasibility(
    m: &CheckedMission,
    plants: &HashMap<usize, &Wts>,
    cancel: &Cancel,
) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    let mut budget = CHECK_SEARCH_LABELS;
    let mut built: HashMap<usize, Wts> = HashMap::new();
    let mut reaches = Reaches::default();
    for agent in &m.agents {
        if cancel.is_cancelled() {
            return out;
        }
        let bound = crate::mitl::location_bound(
            agent.hard.subformulas.iter().chain(&agent.soft.subformulas),
        );
        if bound > CHECK_TAHD_LOCATIONS {
            continue;
        }
        let wts = match plants.get(&agent.dynamics) {
            Some(w) => *w,
            None => &*built
                .entry(agent.dynamics)
                .or_insert_with(|| Wts::build(m, &m.dynamics[agent.dynamics]).0),
        };
        if let Some(d) = graph_cause(m, agent, wts, &mut reaches) {
            out.push(d);
            continue;
        }
        if budget > 0 {
            let tahd = Tahd::build(m, agent);
            let mut product = Product::new(m, agent, wts, &tahd);
            product.label_budget = budget;
            product.cancel = cancel.clone();
            let Some(start) = product.initial() else {
                continue;
            };
            match product.plan(&start, 0.0, Search::Exact) {
                Ok(p) => {
                    budget = budget.saturating_sub(p.stats.labels_created);
                    continue;
                }
                Err((NoPlan::Infeasible, stats)) => {
                    budget = budget.saturating_sub(stats.labels_created);
                    out.push(timed_cause(m, agent, wts, budget.max(1)));
                    continue;
                }
                Err((NoPlan::Budget, _)) => budget = 0,
                Err((NoPlan::Obligations(o), _)) => {
                    out.push(super::too_many_obligations(agent, o));
                    continue;
                }
                Err((NoPlan::Cancelled, _)) => return out,
            }
        }
        if cancel.is_cancelled() {
            return out;
        }
        match hard_feasible(
            m,
            agent,
            wts,
            agent.hard.subformulas.clone(),
            CHECK_HARD_LABELS,
        ) {
            Some(true) => {}
            Some(false) => out.push(timed_cause(m, agent, wts, CHECK_HARD_LABELS)),
            None => {
                let d = Diagnostic::new(
                    Code::FeasibilityUndecided,
                    agent.span,
                    format!(
                        "whether agent `{}` can meet its hard specification was not decided within {CHECK_HARD_LABELS} search labels",
                        agent.name
                    ),
                )
                .label("`check` did not decide this agent");
                // When no plan fits even `plan`'s budget, say so rather
                // than promise that `plan` decides it.
                let tahd = Tahd::build(m, agent);
                let product = Product::new(m, agent, wts, &tahd);
                let long = product.initial().and_then(|st| {
                    product
                        .too_long(&st, super::MAX_SEARCH_LABELS)
                        .map(|l| (l.sub.text.clone(), l.until))
                });
                out.push(match long {
                    Some((sub, until)) => d.help(format!(
                        "every plan lasts until at least {} s (`{sub}` is open until then): more steps than `missionc plan` searches either; use time bounds near the mission's length",
                        crate::mitl::num(until)
                    )),
                    None => d.help("`missionc plan` decides it with a larger budget; large time bounds (a point window at a large time, a long `G` window) make the search large"),
                });
            }
        }
    }
    out
}

/// What [`graph_cause`] learnt for the agents checked so far: the
/// components of each dynamics' transition system without the regions a
/// set of unbounded hard `G`s forbids (`reach.rs`).
#[derive(Default)]
struct Reaches {
    /// By (dynamics, walls): `None` after the first agent, whose own
    /// search is cheaper than the components; the components from the
    /// second on.
    by: HashMap<(usize, String), Option<Reach>>,
}

impl Reaches {
    /// Whether every `F`/`U` target of `agent` is known to be reachable
    /// from its start without entering a region an unbounded hard `G`
    /// forbids (`wts`: the agent's dynamics' transition system); `false`
    /// when not known (the first agent of its dynamics and walls: the
    /// caller searches from its start alone).
    fn all_reached(&mut self, m: &CheckedMission, agent: &Agent, wts: &Wts) -> bool {
        let targets: Vec<&crate::mitl::Beta> = agent
            .hard
            .subformulas
            .iter()
            .chain(&agent.soft.subformulas)
            .filter_map(|s| match &s.form {
                Form::Eventually(b) | Form::Until(_, b) => Some(b),
                _ => None,
            })
            .collect();
        if targets.is_empty() {
            return true;
        }
        let walls = walls(agent);
        let key = (agent.dynamics, format!("{walls:?}"));
        let Some(seen) = self.by.get_mut(&key) else {
            self.by.insert(key, None);
            return false;
        };
        let reach = seen.get_or_insert_with(|| Reach::new(wts, &forbidden(m, &walls)));
        targets.iter().all(|b| reach.reaches(m, agent.start, b))
    }
}

/// The formulas of an agent's unbounded hard `G`s (`G β`, from time 0):
/// the regions where one is false are walls.
fn walls(agent: &Agent) -> Vec<&crate::mitl::Beta> {
    agent
        .hard
        .subformulas
        .iter()
        .filter(|s| s.a <= TIME_EPS && s.b.is_infinite())
        .filter_map(|s| match &s.form {
            Form::Always(b) => Some(b),
            _ => None,
        })
        .collect()
}

/// The regions where one of `walls` is false: no run may enter them.
fn forbidden(m: &CheckedMission, walls: &[&crate::mitl::Beta]) -> Vec<bool> {
    (0..m.regions.len())
        .map(|r| {
            walls
                .iter()
                .any(|b| !b.eval(&|p| m.holds(p, RegionId(r as u32))))
        })
        .collect()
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

/// Why an agent has no plan: the first cause found of [`graph_cause`],
/// [`hard_cause`], else no accepting state.
pub(super) fn diagnose_within(
    m: &CheckedMission,
    agent: &Agent,
    wts: &Wts,
    budget: usize,
) -> Diagnostic {
    graph_cause(m, agent, wts, &mut Reaches::default())
        .unwrap_or_else(|| timed_cause(m, agent, wts, budget))
}

/// [`diagnose_within`] once the targets are known to be reachable: the hard
/// part's cause, else no accepting state.
fn timed_cause(m: &CheckedMission, agent: &Agent, wts: &Wts, budget: usize) -> Diagnostic {
    if let Some(d) = hard_cause(m, agent, wts, budget) {
        return d;
    }
    if let Some(d) = nested_cause(m, agent, wts, budget) {
        return d;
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

/// A nested hard conjunct no run meets on its own (SEMANTICS.md §12).
fn nested_cause(m: &CheckedMission, agent: &Agent, wts: &Wts, budget: usize) -> Option<Diagnostic> {
    for (i, c) in agent.hard.nested.iter().enumerate() {
        let mut a = agent.clone();
        a.hard.subformulas.clear();
        a.hard.nested = vec![agent.hard.nested[i].clone()];
        a.soft = Default::default();
        let t = Tahd::build(m, &a);
        let mut p = Product::new(m, &a, wts, &t);
        p.label_budget = budget;
        let alone = match p.initial() {
            None => false,
            Some(st) => !matches!(
                p.plan(&st, 0.5, Search::Exact),
                Err((NoPlan::Infeasible, _))
            ),
        };
        if !alone {
            return Some(
                Diagnostic::new(
                    Code::HardInfeasible,
                    c.span,
                    format!("no run of agent `{}` meets `{}`", agent.name, c.text),
                )
                .label("no run meets this nested subformula")
                .help("a finite run ends at its last entry: every eventuality needs its witness on the run and every bounded window an entry past its end (SEMANTICS.md §12.2); a patrol (an unbounded `G` over a temporal operator) may also be met by a lasso, a cycle repeated forever (§12.5), and none meets this one"),
            );
        }
    }
    None
}

/// A target of an `F` or `U` that no run of the transition system can reach,
/// ignoring time (or only through regions an unbounded hard `G` forbids).
fn graph_cause(
    m: &CheckedMission,
    agent: &Agent,
    wts: &Wts,
    seen: &mut Reaches,
) -> Option<Diagnostic> {
    // Every target reachable, as the shared components say: nothing to
    // report (the diagnosis below is for the agent that fails).
    if seen.all_reached(m, agent, wts) {
        return None;
    }
    let n = m.regions.len();
    let holds_in = |b: &crate::mitl::Beta, r: usize| b.eval(&|p| m.holds(p, RegionId(r as u32)));
    let forbidden = forbidden(m, &walls(agent));
    let open = reachable(m, wts, agent.start, &forbidden);
    let mut any: Option<Vec<bool>> = None;
    let start = &m.regions.get(agent.start.0 as usize).name;
    for s in agent.hard.subformulas.iter().chain(&agent.soft.subformulas) {
        let target = match &s.form {
            Form::Eventually(b) | Form::Until(_, b) => b,
            _ => continue,
        };
        if (0..n).any(|r| open[r] && holds_in(target, r)) {
            continue;
        }
        let any = any.get_or_insert_with(|| reachable(m, wts, agent.start, &vec![false; n]));
        let help = if (0..n).any(|r| any[r] && holds_in(target, r)) {
            // A forbidden region on the border of what can be reached blocks the way.
            let blocker = (0..n)
                .filter(|&r| open[r])
                .flat_map(|r| wts.outgoing(RegionId(r as u32)).map(|t| t.to.0 as usize))
                .find(|&r| forbidden[r]);
            let mut h =
                "the regions where it holds are reachable only through regions a hard `G` forbids"
                    .to_string();
            if let Some(b) = blocker {
                h.push_str(&format!(", such as `{}`", m.regions.get(b).name));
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
        return Some(
            Diagnostic::new(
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
            .help(help),
        );
    }
    None
}

/// Whether some run meets `hard` (the agent's soft part left out): `None`
/// when the search outgrew `budget` labels. Without soft subformulas every
/// label costs 0, so the search is over arrival times only.
fn hard_feasible(
    m: &CheckedMission,
    agent: &Agent,
    wts: &Wts,
    hard: Vec<crate::mitl::Subformula>,
    budget: usize,
) -> Option<bool> {
    let mut a = agent.clone();
    a.hard.subformulas = hard;
    a.soft.subformulas.clear();
    a.soft.nested.clear();
    let t = Tahd::build(m, &a);
    let mut p = Product::new(m, &a, wts, &t);
    p.label_budget = budget;
    let Some(st) = p.initial() else {
        return Some(false);
    };
    match p.plan(&st, 0.5, Search::Exact) {
        Ok(_) => Some(true),
        Err((NoPlan::Infeasible, _)) => Some(false),
        Err((NoPlan::Budget | NoPlan::Cancelled | NoPlan::Obligations(_), _)) => None,
    }
}

/// The hard part alone cannot be met: which subformula, where one fails on
/// its own.
fn hard_cause(m: &CheckedMission, agent: &Agent, wts: &Wts, budget: usize) -> Option<Diagnostic> {
    // Out of budget counts as feasible: the diagnosis then blames no subformula.
    let alone = |hard: Vec<crate::mitl::Subformula>| -> bool {
        hard_feasible(m, agent, wts, hard, budget) != Some(false)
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
        return Some(
            Diagnostic::new(
                Code::HardInfeasible,
                span,
                format!("{what} by agent `{}`", agent.name),
            )
            .label("no run of the transition system satisfies it")
            .help(if agent.hard.nested.is_empty() {
                "make it soft, relax its interval, or add transitions"
            } else {
                "make it soft, relax its interval, or add transitions; a finite run ends at its last entry (SEMANTICS.md §12.2), and a patrol between places (`G F a && G F b`) is planned as a lasso, a cycle repeated forever (§12.5): neither meets this hard part"
            }),
        );
    }
    None
}
