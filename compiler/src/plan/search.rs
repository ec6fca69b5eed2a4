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
//! Each state keeps its labels in a [`Front`]: those before `T*(s)`, sorted by
//! time (only a label at the same time can dominate them), and those from
//! `T*(s)` on as a staircase (time ascending, `dh` strictly descending), so
//! that a dominance test is two binary searches, not a scan of the state.

use super::heap::{Entry, LabelHeap};
use super::{step_cost, NoPlan, Plan, PlanStep, Product, Search, Start, State, Stats};
use crate::mitl::TIME_EPS;
use crate::tahd::{Eval, LocationId};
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

/// A kept label: its time and cost inline, so that dominance reads no label.
#[derive(Clone, Copy, Debug)]
struct Kept {
    tau: f64,
    dh: f64,
    id: u32,
}

/// The undominated labels of one product state (module docs).
#[derive(Debug, Default)]
struct Front {
    /// Before the state's `T*`, by time.
    early: Vec<Kept>,
    /// From the state's `T*` on: time ascending, `dh` strictly descending.
    late: Vec<Kept>,
}

/// The first index of `v` whose time is at least `t`.
fn from_time(v: &[Kept], t: f64) -> usize {
    v.partition_point(|k| k.tau < t)
}

impl Front {
    /// Whether a kept label dominates one at `(tau, dh)`.
    fn dominated(&self, tau: f64, dh: f64) -> bool {
        let lo = from_time(&self.early, tau - TIME_EPS);
        let same_time = self.early[lo..]
            .iter()
            .take_while(|k| k.tau <= tau + TIME_EPS)
            .any(|k| k.dh <= dh + TIME_EPS);
        // Every late label at or before `tau` (or at the same time) may
        // dominate; the last of them has the least `dh`.
        let n = self.late.partition_point(|k| k.tau <= tau + TIME_EPS);
        same_time || (n > 0 && self.late[n - 1].dh <= dh + TIME_EPS)
    }

    /// Keeps `k` (not dominated), dropping the labels it dominates into
    /// `killed`; `late` when `k` is at or after the state's `T*`.
    fn insert(&mut self, k: Kept, late: bool, killed: &mut Vec<u32>) {
        let dominated = |o: &Kept| k.dh <= o.dh + TIME_EPS;
        // Early labels at the same time.
        let lo = from_time(&self.early, k.tau - TIME_EPS);
        let hi = lo
            + self.early[lo..]
                .iter()
                .take_while(|o| o.tau <= k.tau + TIME_EPS)
                .count();
        if self.early[lo..hi].iter().any(dominated) {
            let mut i = lo;
            let mut end = hi;
            while i < end {
                if dominated(&self.early[i]) {
                    killed.push(self.early.remove(i).id);
                    end -= 1;
                } else {
                    i += 1;
                }
            }
        }
        // Late labels from `k`'s time on (or at the same time): the staircase
        // makes those `k` dominates a contiguous run.
        let start = if late {
            from_time(&self.late, k.tau - TIME_EPS)
        } else {
            // An early `k` dominates only late labels at the same time, the
            // first of the staircase.
            0
        };
        let mut end = start;
        while end < self.late.len()
            && dominated(&self.late[end])
            && (late || self.late[end].tau <= k.tau + TIME_EPS)
        {
            end += 1;
        }
        killed.extend(self.late[start..end].iter().map(|o| o.id));
        if late {
            self.late.splice(start..end, [k]);
        } else {
            self.late.drain(start..end);
            let at = from_time(&self.early, k.tau);
            self.early.insert(at, k);
        }
    }
}

/// Values by product state: a dense index (region × location, 4 bytes a
/// state) when that is at most `max_entries`, else a hash map.
struct StateMap<V> {
    dense: Option<(Vec<u32>, u64)>,
    sparse: HashMap<u64, u32>,
    values: Vec<V>,
}

const NO_SLOT: u32 = u32::MAX;

impl<V> StateMap<V> {
    fn new(regions: usize, locations: usize, max_entries: usize) -> StateMap<V> {
        let dense = regions
            .checked_mul(locations)
            .filter(|&n| n <= max_entries)
            .map(|n| (vec![NO_SLOT; n], locations as u64));
        StateMap {
            dense,
            sparse: HashMap::default(),
            values: Vec::new(),
        }
    }

    fn slot(&self, s: State) -> Option<usize> {
        let i = match &self.dense {
            Some((slots, locations)) => {
                slots[(u64::from(s.region.0) * locations + u64::from(s.location.0)) as usize]
            }
            None => *self.sparse.get(&s.key())?,
        };
        (i != NO_SLOT).then_some(i as usize)
    }

    fn get(&self, s: State) -> Option<&V> {
        self.slot(s).map(|i| &self.values[i])
    }

    /// The value of `s`, `make` if it had none.
    fn get_or_insert(&mut self, s: State, make: impl FnOnce() -> V) -> &mut V {
        let i = match self.slot(s) {
            Some(i) => i,
            None => {
                let i = self.values.len();
                self.values.push(make());
                match &mut self.dense {
                    Some((slots, locations)) => {
                        slots[(u64::from(s.region.0) * *locations + u64::from(s.location.0))
                            as usize] = i as u32;
                    }
                    None => {
                        self.sparse.insert(s.key(), i as u32);
                    }
                }
                i
            }
        };
        &mut self.values[i]
    }

    fn len(&self) -> usize {
        self.values.len()
    }
}

impl Product<'_> {
    /// `T*(s)` of a location (module docs): the largest lower bound and `G`
    /// window end of the subformulas not satisfied there.
    fn t_star_at(&self, loc: LocationId) -> f64 {
        self.tahd
            .monitors
            .iter()
            .zip(self.tahd.eval(loc))
            .filter(|(_, e)| **e != Eval::Sat)
            .map(|(m, _)| super::later_is_never_better_after(&m.sub))
            .fold(0.0, f64::max)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::RegionId;

    #[test]
    fn a_dense_and_a_sparse_state_map_agree() {
        // 50 regions × 7 locations; the same insertions into a dense map and
        // a hash map, in a scrambled order with repeats.
        let (regions, locations) = (50usize, 7usize);
        let mut dense: StateMap<u32> = StateMap::new(regions, locations, usize::MAX);
        let mut sparse: StateMap<u32> = StateMap::new(regions, locations, 0);
        assert!(dense.dense.is_some() && sparse.dense.is_none());
        let state = |i: usize| State {
            region: RegionId((i * 31 % regions) as u32),
            location: LocationId((i * 17 % locations) as u32),
        };
        for i in 0..600 {
            let s = state(i * 7 % 523);
            *dense.get_or_insert(s, || 0) += i as u32;
            *sparse.get_or_insert(s, || 0) += i as u32;
            assert_eq!(dense.len(), sparse.len());
        }
        for i in 0..regions * locations {
            let s = State {
                region: RegionId((i / locations) as u32),
                location: LocationId((i % locations) as u32),
            };
            assert_eq!(dense.get(s), sparse.get(s), "{s:?}");
        }
        assert!(dense.len() > 100 && dense.len() <= regions * locations);
    }
}
