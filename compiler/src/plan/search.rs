//! The two searches over the product (§5 of `docs/SEMANTICS.md`): the
//! paper's one label per state, and the exact search over every label its
//! state's other labels do not dominate.
//!
//! Dominance (exact search): `A` dominates `B` at the same state when
//! `dh_A ≤ dh_B` and either `τ_A = τ_B`, or `τ_A ≤ τ_B` and `τ_A ≥ T*(s)`.
//! `T*(s)` is the largest lower bound and `G` window end among the
//! subformulas *not yet satisfied* in the state's location: a satisfied
//! subformula is absorbing, so its constants no longer make a later arrival
//! better (the argument for the global `T*` of the paper's fix, restricted to
//! what is still open). `T*(s)` never exceeds the global `T*`.
//!
//! Each state keeps its labels in a `Front` (`front.rs`); states are found
//! through a `StateMap` (`states.rs`).

use super::front::{Front, Kept};
use super::heap::{Entry, LabelHeap};
use super::states::StateMap;
use super::{step_cost, NoPlan, Plan, PlanStep, Product, Search, Start, State, Stats};
use crate::mitl::TIME_EPS;
use crate::tahd::LocationId;
use rustc_hash::FxHashMap as HashMap;

#[derive(Clone, Copy, Debug)]
struct Label {
    state: State,
    tau: f64,
    dc: f64,
    dd: f64,
    dh: f64,
    parent: u32,
}

const NO_PARENT: u32 = u32::MAX;

/// Expansions between two polls of [`Product::cancel`].
const CANCEL_POLL: usize = 1024;

impl Product<'_> {
    /// `T*(s)` of a location (module docs): the largest lower bound and `G`
    /// window end of the subformulas not satisfied there.
    fn t_star_at(&self, loc: LocationId) -> f64 {
        self.latest_open(loc)
            .map_or(0.0, |(_, t)| t.max(0.0))
            .min(self.t_star)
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
        if self.too_long(&start, budget).is_some() {
            return Err((NoPlan::Budget, Stats::default()));
        }
        let dh = |dc: f64, dd: f64| h * dc + (1.0 - h) * dd;
        let mut labels: Vec<Label> = Vec::new();
        // Paper: the one label of each state; exact: its front.
        // A dense index costs 4 bytes a state, against the budget's
        // `LABEL_BYTES` a label: dense while it is at most 4 per label.
        let (regions, locations) = (self.mission.regions.len(), self.tahd.len());
        let max_entries = budget.saturating_mul(4);
        let mut paper: StateMap<u32> = StateMap::new(regions, locations, max_entries);
        let mut fronts: StateMap<Front> = StateMap::new(regions, locations, max_entries);
        // `T*` of each location met, computed once.
        let mut t_stars: HashMap<u32, f64> = HashMap::default();
        let mut t_star_at =
            |loc: LocationId| *t_stars.entry(loc.0).or_insert_with(|| self.t_star_at(loc));
        let mut heap = LabelHeap::default();
        let mut stats = Stats::default();
        let first = Label {
            state: start.state,
            tau: start.tau,
            dc: start.dc,
            dd: start.dd,
            dh: dh(start.dc, start.dd),
            parent: NO_PARENT,
        };
        labels.push(first);
        let key = start.state.key();
        match search {
            Search::Paper => {
                *paper.get_or_insert(start.state, || 0) = 0;
            }
            Search::Exact => {
                let late = first.tau >= t_star_at(start.state.location) - TIME_EPS;
                let k = Kept {
                    tau: first.tau,
                    dh: first.dh,
                    id: 0,
                };
                fronts
                    .get_or_insert(start.state, Front::default)
                    .insert(k, late, &mut Vec::new());
            }
        }
        heap.push(Entry {
            prio: first.dh,
            tau: first.tau,
            key,
            label: 0,
        });
        stats.labels_created = 1;
        let states = |paper: &StateMap<u32>, fronts: &StateMap<Front>| match search {
            Search::Paper => paper.len(),
            Search::Exact => fronts.len(),
        };
        // A* for the exact search: ordered by `dh` plus a lower bound on
        // the cost still to come (`bound.rs`).
        let mut bound = match search {
            Search::Exact => super::bound::RemainingBound::new(self, h),
            Search::Paper => None,
        };
        let mut succ = Vec::new();
        let mut cache = super::StepCache::default();
        let mut killed = Vec::new();
        while let Some(e) = heap.pop() {
            let cur = labels[e.label as usize];
            stats.labels_expanded += 1;
            if stats.labels_expanded % CANCEL_POLL == 0 && self.cancel.is_cancelled() {
                stats.product_states = states(&paper, &fronts);
                return Err((NoPlan::Cancelled, stats));
            }
            if self.tahd.accepting(cur.state.location) {
                stats.product_states = states(&paper, &fronts);
                return Ok(self.reconstruct(&labels, e.label, h, stats));
            }
            self.successors(cur.state, cur.tau, e.label == 0, &mut succ, &mut cache);
            for &(next, arrive) in &succ {
                let (ddc, ddd) = step_cost(self.tahd, cur.state.location, cur.tau, arrive);
                let cand = Label {
                    state: next,
                    tau: arrive,
                    dc: cur.dc + ddc,
                    dd: cur.dd + ddd,
                    dh: dh(cur.dc + ddc, cur.dd + ddd),
                    parent: e.label,
                };
                let key = next.key();
                let id = labels.len() as u32;
                match search {
                    Search::Paper => {
                        if let Some(&old) = paper.get(next) {
                            let o = &labels[old as usize];
                            let better = (cand.dh, cand.tau) < (o.dh, o.tau)
                                && (o.dh - cand.dh > TIME_EPS || o.tau - cand.tau > TIME_EPS);
                            if !better {
                                continue;
                            }
                        }
                        if labels.len() >= budget {
                            stats.product_states = states(&paper, &fronts);
                            return Err((NoPlan::Budget, stats));
                        }
                        let slot = paper.get_or_insert(next, || NO_PARENT);
                        let old = std::mem::replace(slot, id);
                        if old != NO_PARENT {
                            heap.remove(old);
                        }
                    }
                    Search::Exact => {
                        let front = fronts.get_or_insert(next, Front::default);
                        if front.dominated(cand.tau, cand.dh) {
                            continue;
                        }
                        if labels.len() >= budget {
                            stats.product_states = states(&paper, &fronts);
                            return Err((NoPlan::Budget, stats));
                        }
                        let late = cand.tau >= t_star_at(next.location) - TIME_EPS;
                        let k = Kept {
                            tau: cand.tau,
                            dh: cand.dh,
                            id,
                        };
                        killed.clear();
                        front.insert(k, late, &mut killed);
                        for &i in &killed {
                            heap.remove(i);
                        }
                    }
                }
                labels.push(cand);
                let rest = bound
                    .as_mut()
                    .map_or(0.0, |b| b.at(self, next.region, next.location, arrive));
                heap.push(Entry {
                    prio: cand.dh + rest,
                    tau: cand.tau,
                    key,
                    label: id,
                });
                stats.labels_created += 1;
            }
        }
        stats.product_states = states(&paper, &fronts);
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
