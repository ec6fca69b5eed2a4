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

use super::chunks::Chunks;
use super::front::{Front, Kept};
use super::heap::{Entry, LabelHeap};
use super::nested::Locations;
use super::states::StateMap;
use super::{NoPlan, Plan, PlanStep, Product, Search, Start, State, Stats};
use crate::mitl::TIME_EPS;
use crate::tahd::LocationId;
use rustc_hash::FxHashMap as HashMap;

#[derive(Clone, Copy, Debug)]
struct Label {
    state: State,
    tau: f64,
    dc: f64,
    dd: f64,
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
    pub fn plan(&self, start: &Start, h: f64, search: Search) -> Result<Plan, (NoPlan, Stats)> {
        self.plan_within(start, h, search, self.label_budget)
    }

    /// [`Product::plan`] with at most `budget` labels. A patrol that no
    /// finite plan meets gets a lasso (`lasso.rs`).
    pub fn plan_within(
        &self,
        start: &Start,
        h: f64,
        search: Search,
        budget: usize,
    ) -> Result<Plan, (NoPlan, Stats)> {
        match self.search_within(start, h, search, budget, None) {
            Err((NoPlan::Infeasible, stats)) => match &self.nested {
                Some(f) if f.has_recurrence() => {
                    let lassos = super::lasso::Lassos::new(self, f, h, budget);
                    self.search_within(start, h, search, budget, Some(lassos))
                        .map_err(|(e, more)| {
                            let s = Stats {
                                product_states: stats.product_states.max(more.product_states),
                                labels_created: stats.labels_created + more.labels_created,
                                labels_expanded: stats.labels_expanded + more.labels_expanded,
                            };
                            (e, s)
                        })
                }
                _ => Err((NoPlan::Infeasible, stats)),
            },
            r => r,
        }
    }

    /// One search: to an accepting label, or with `lassos` to the least
    /// lasso.
    fn search_within(
        &self,
        start: &Start,
        h: f64,
        search: Search,
        budget: usize,
        mut lassos: Option<super::lasso::Lassos<'_>>,
    ) -> Result<Plan, (NoPlan, Stats)> {
        if self.too_long(start, budget).is_some() {
            return Err((NoPlan::Budget, Stats::default()));
        }
        let dh = |dc: f64, dd: f64| h * dc + (1.0 - h) * dd;
        let mut labels: Chunks<Label> = Chunks::default();
        // With nested conjuncts a location is a pair (`nested.rs`), the
        // first labels every way of reading the start region.
        let nested = self.nested.as_ref();
        let mut pairs = Locations::default();
        // Each first label: a location and its accrued costs.
        let starts = match self.start_pairs(nested, start, &mut pairs) {
            Ok(v) => v,
            Err(o) => return Err((NoPlan::Obligations(o), Stats::default())),
        };
        // Paper: the one label of each state; exact: its front.
        // A dense index costs 4 bytes a state, against the budget's
        // `LABEL_BYTES` a label: dense while it is at most 4 per label.
        let locations = match nested {
            None => self.tahd.len(),
            Some(_) => usize::MAX,
        };
        let regions = self.mission.regions.len();
        let max_entries = budget.saturating_mul(4);
        // Only the chosen search's index is dense (the other stays empty).
        let only = |s: Search| if s == search { max_entries } else { 0 };
        let mut paper: StateMap<u32> = StateMap::new(regions, locations, only(Search::Paper));
        let mut fronts: StateMap<Front> = StateMap::new(regions, locations, only(Search::Exact));
        // `T*` of each location met, computed once.
        let mut t_stars: HashMap<u32, f64> = HashMap::default();
        // `T*` of a pair: the TAhd location's and its obligations' (the
        // activation times they keep; their clocks shift with the arrival).
        let t_star_of = |pairs: &Locations, loc: LocationId| match nested {
            None => self.t_star_at(loc),
            Some(f) => self
                .t_star_at(pairs.flat(loc))
                .max(f.later_is_never_better_after(pairs.state(loc))),
        };
        let mut heap = LabelHeap::default();
        let mut stats = Stats::default();
        for (location, dc, dd) in starts {
            let state = State {
                region: start.state.region,
                location,
            };
            let id = labels.len() as u32;
            let first = Label {
                state,
                tau: start.tau,
                dc,
                dd,
                parent: NO_PARENT,
            };
            labels.push(first);
            match search {
                Search::Paper => {
                    *paper.get_or_insert(state, || id) = id;
                }
                Search::Exact => {
                    let t = *t_stars
                        .entry(location.0)
                        .or_insert_with(|| t_star_of(&pairs, location));
                    let k = Kept {
                        tau: first.tau,
                        dh: dh(first.dc, first.dd),
                        id,
                    };
                    fronts.get_or_insert(state, Front::default).insert(
                        k,
                        first.tau >= t - TIME_EPS,
                        &mut Vec::new(),
                    );
                }
            }
            heap.push(Entry {
                prio: dh(first.dc, first.dd),
                tau: first.tau,
                key: state.key(),
                label: id,
            });
            stats.labels_created += 1;
        }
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
        let mut scratch = super::nested::Scratch::default();
        let mut killed = Vec::new();
        while let Some(e) = heap.pop() {
            let cur = labels[e.label as usize];
            stats.labels_expanded += 1;
            if stats.labels_expanded % CANCEL_POLL == 0 && self.cancel.is_cancelled() {
                stats.product_states = states(&paper, &fronts);
                return Err((NoPlan::Cancelled, stats));
            }
            let flat = pairs.flat(cur.state.location);
            if let Some(l) = lassos.as_mut() {
                if let Some((prefix, cycle)) = l.terminals.remove(&e.label) {
                    stats.product_states = states(&paper, &fronts);
                    let p = self.reconstruct(&labels, prefix, h, stats, &pairs);
                    return Ok(self.lasso_plan(p, &cycle, h));
                }
                let o = pairs.state(cur.state.location);
                if l.may_start(self, flat, o, cur.tau) {
                    let o = o.clone();
                    match l.cycle(self, cur.state.region, flat, &o, cur.tau) {
                        Ok(Some(c)) => {
                            let id = labels.len() as u32;
                            heap.push(Entry {
                                prio: dh(cur.dc, cur.dd) + c.dh,
                                tau: cur.tau,
                                key: cur.state.key(),
                                label: id,
                            });
                            labels.push(cur);
                            l.terminals.insert(id, (e.label, c));
                        }
                        Ok(None) => {}
                        Err(err) => {
                            stats.product_states = states(&paper, &fronts);
                            return Err((err, stats));
                        }
                    }
                }
            }
            if self.pair_accepting(nested, &pairs, cur.state.location) {
                stats.product_states = states(&paper, &fronts);
                return Ok(self.reconstruct(&labels, e.label, h, stats, &pairs));
            }
            let first = cur.parent == NO_PARENT;
            match nested {
                None => self.successors(cur.state, cur.tau, first, &mut succ, &mut scratch.cache),
                Some(f) => {
                    if let Err(too_many) = self.pair_successors(
                        f,
                        &mut pairs,
                        cur.state,
                        cur.tau,
                        first,
                        &mut scratch,
                        &mut succ,
                    ) {
                        stats.product_states = states(&paper, &fronts);
                        return Err((NoPlan::Obligations(too_many), stats));
                    }
                }
            }
            for &(next, arrive) in &succ {
                let pending = nested.map(|_| pairs.state(cur.state.location));
                let (ddc, ddd) = self.pair_step_cost(flat, pending, cur.tau, arrive);
                let cand = Label {
                    state: next,
                    tau: arrive,
                    dc: cur.dc + ddc,
                    dd: cur.dd + ddd,
                    parent: e.label,
                };
                let cand_dh = dh(cand.dc, cand.dd);
                let key = next.key();
                let id = labels.len() as u32;
                match search {
                    Search::Paper => {
                        if let Some(&old) = paper.get(next) {
                            let o = &labels[old as usize];
                            let o_dh = dh(o.dc, o.dd);
                            let better = (cand_dh, cand.tau) < (o_dh, o.tau)
                                && (o_dh - cand_dh > TIME_EPS || o.tau - cand.tau > TIME_EPS);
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
                        if front.dominated(cand.tau, cand_dh) {
                            continue;
                        }
                        if labels.len() >= budget {
                            stats.product_states = states(&paper, &fronts);
                            return Err((NoPlan::Budget, stats));
                        }
                        let t = *t_stars
                            .entry(next.location.0)
                            .or_insert_with(|| t_star_of(&pairs, next.location));
                        let late = cand.tau >= t - TIME_EPS;
                        let k = Kept {
                            tau: cand.tau,
                            dh: cand_dh,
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
                let next_flat = pairs.flat(next.location);
                let rest = bound
                    .as_mut()
                    .map_or(0.0, |b| b.at(self, next.region, next_flat, arrive));
                heap.push(Entry {
                    prio: cand_dh + rest,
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

    /// The plan ending at label `last`; its steps name TAhd locations
    /// (the obligations states of nested conjuncts are the search's own).
    fn reconstruct(
        &self,
        labels: &Chunks<Label>,
        last: u32,
        h: f64,
        stats: Stats,
        pairs: &Locations,
    ) -> Plan {
        let mut steps = Vec::new();
        let mut i = last;
        while i != NO_PARENT {
            let l = &labels[i as usize];
            let location = pairs.flat(l.state.location);
            steps.push(PlanStep {
                state: State {
                    region: l.state.region,
                    location,
                },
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
            cycle: Vec::new(),
            dc: end.dc,
            dd: end.dd,
            dh: h * end.dc + (1.0 - h) * end.dd,
            stats,
        }
    }
}
