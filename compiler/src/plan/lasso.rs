//! Lassos (SEMANTICS.md §12.5): for a patrol, which no finite run meets, a
//! prefix to a product state and a cycle from that state back to itself,
//! repeated forever; cost the prefix's `dh` plus one period's.
//!
//! A cycle can start only where the automaton reads the future the same
//! whenever it gets there: past every bound of the flat subformulas, and
//! with no nested instance keeping an activation time (each is a clock or
//! forgotten). From such a state every successor and step cost depends on
//! the state alone, so the least cycle is a plain Dijkstra back to it. On
//! the infinite run every `F` and `U` instance needs its witness: one whose
//! clock is forgotten waits for it with nothing left to tell, so the cycle
//! must pass, for each such node, a state where none of its instances
//! waits (a counter over the nodes, as a generalised Büchi condition is
//! read). Instances with a clock are met in time or the state would not
//! repeat.
//!
//! The prefix is the searches' own (`search.rs`): each label popped at
//! such a state is offered once more, as a lasso, at its `dh` plus the
//! cycle's; the first lasso popped is the least.

use super::bound::Time;
use super::{NoPlan, PlanStep, Product, State};
use crate::mitl::Form;
use crate::mitl::TIME_EPS;
use crate::model::RegionId;
use crate::obligations::{Formula, NodeId, State as Obligations};
use crate::tahd::{Eval, LocationId};
use rustc_hash::FxHashMap as HashMap;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// One cycle: its entries after the state it starts from (the last is
/// that state again), each with its duration and costs, and its totals.
#[derive(Clone, Debug)]
pub(super) struct Cycle {
    pub steps: Vec<(State, f64, f64, f64)>,
    pub dc: f64,
    pub dd: f64,
    pub dh: f64,
}

/// What the lasso search keeps: the cycles found (or not) per state.
pub(super) struct Lassos<'f> {
    f: &'f Formula,
    h: f64,
    /// Past this time the flat subformulas read every entry alike.
    flat_after: f64,
    eventualities: Vec<NodeId>,
    cycles: HashMap<(u32, u32, Obligations), Option<Cycle>>,
    /// Lasso labels pushed: their label, the prefix's last label, the cycle.
    pub terminals: HashMap<u32, (u32, Cycle)>,
    budget: usize,
}

impl<'f> Lassos<'f> {
    pub(super) fn new(product: &Product<'_>, f: &'f Formula, h: f64, budget: usize) -> Self {
        let flat_after = product
            .tahd
            .monitors
            .iter()
            .flat_map(|m| [m.sub.a, m.sub.b])
            .filter(|b| b.is_finite())
            .fold(0.0, f64::max);
        Lassos {
            f,
            h,
            flat_after,
            eventualities: f.eventualities(),
            cycles: HashMap::default(),
            terminals: HashMap::default(),
            budget,
        }
    }

    /// Whether a cycle may start at a label in `flat`, `o` at `tau`: the
    /// future read the same from there on, and every flat eventuality met
    /// (on an infinite run it needs its witness, and after its bounds
    /// nothing else changes).
    pub(super) fn may_start(
        &self,
        product: &Product<'_>,
        flat: LocationId,
        o: &Obligations,
        tau: f64,
    ) -> bool {
        tau > self.flat_after + TIME_EPS
            && self.f.time_invariant(o)
            && product
                .tahd
                .monitors
                .iter()
                .zip(product.tahd.eval(flat))
                .all(|(m, &e)| {
                    !matches!(m.sub.form, Form::Eventually(_) | Form::Until(..)) || e == Eval::Sat
                })
    }

    /// The least cycle from `(r, flat, o)` entered at `tau` back to it, if
    /// any (cached: it does not depend on `tau`).
    pub(super) fn cycle(
        &mut self,
        product: &Product<'_>,
        r: RegionId,
        flat: LocationId,
        o: &Obligations,
        tau: f64,
    ) -> Result<Option<Cycle>, NoPlan> {
        let key = (r.0, flat.0, o.clone());
        if let Some(c) = self.cycles.get(&key) {
            return Ok(c.clone());
        }
        let c = self.least_cycle(product, r, flat, o, tau)?;
        self.cycles.insert(key, c.clone());
        Ok(c)
    }

    /// The counter after a state: the eventualities, in order, that have
    /// a state without a forgotten instance waiting since the cycle began.
    fn advance(&self, mut c: usize, o: &Obligations) -> usize {
        while c < self.eventualities.len() && !self.f.waits_forever(o, self.eventualities[c]) {
            c += 1;
        }
        c
    }

    fn least_cycle(
        &self,
        product: &Product<'_>,
        r0: RegionId,
        l0: LocationId,
        o0: &Obligations,
        tau0: f64,
    ) -> Result<Option<Cycle>, NoPlan> {
        struct Node {
            region: RegionId,
            flat: LocationId,
            o: usize,
            counter: usize,
            tau: f64,
            dc: f64,
            dd: f64,
            parent: usize,
        }
        let k = self.eventualities.len();
        let mut states: Vec<Obligations> = vec![o0.clone()];
        let mut state_ids: HashMap<Obligations, usize> = HashMap::default();
        state_ids.insert(o0.clone(), 0);
        let mut nodes: Vec<Node> = vec![Node {
            region: r0,
            flat: l0,
            o: 0,
            counter: self.advance(0, o0),
            tau: tau0,
            dc: 0.0,
            dd: 0.0,
            parent: usize::MAX,
        }];
        let mut best: HashMap<(u32, u32, usize, usize), f64> = HashMap::default();
        let mut heap = BinaryHeap::new();
        heap.push((Reverse(Time(0.0)), 0usize));
        let mut flat_succ = Vec::new();
        let mut next = Vec::new();
        let mut cache = super::StepCache::default();
        let mut settled: std::collections::HashSet<(u32, u32, usize, usize)> = Default::default();
        while let Some((Reverse(Time(dh)), i)) = heap.pop() {
            let (region, flat, oi, counter, tau) = {
                let n = &nodes[i];
                (n.region, n.flat, n.o, n.counter, n.tau)
            };
            let here = (region.0, flat.0, oi, counter);
            if i != 0 {
                if region == r0 && flat == l0 && oi == 0 && counter == k {
                    return Ok(Some(self.unwind(&nodes_view(&nodes), i, dh)));
                }
                if !settled.insert(here) {
                    continue;
                }
            }
            if nodes.len() > self.budget {
                return Err(NoPlan::Budget);
            }
            if product.cancel.is_cancelled() {
                return Err(NoPlan::Cancelled);
            }
            let at = State {
                region,
                location: flat,
            };
            product.successors(at, tau, false, &mut flat_succ, &mut cache);
            let from = states[oi].clone();
            for &(s, arrive) in &flat_succ {
                let (dc, dd) = product.pair_step_cost(flat, Some(&from), tau, arrive);
                let to = s.region;
                self.f
                    .enter(
                        &from,
                        tau,
                        false,
                        &|p| product.mission.holds(p, to),
                        arrive,
                        &mut next,
                    )
                    .map_err(NoPlan::Obligations)?;
                for o in next.drain(..) {
                    let id = match state_ids.get(&o) {
                        Some(&id) => id,
                        None => {
                            states.push(o.clone());
                            state_ids.insert(o.clone(), states.len() - 1);
                            states.len() - 1
                        }
                    };
                    let n = &nodes[i];
                    let (ndc, ndd) = (n.dc + dc, n.dd + dd);
                    let ndh = self.h * ndc + (1.0 - self.h) * ndd;
                    let counter = self.advance(counter, &states[id]);
                    let key = (to.0, s.location.0, id, counter);
                    if best.get(&key).is_some_and(|&b| b <= ndh) {
                        continue;
                    }
                    best.insert(key, ndh);
                    nodes.push(Node {
                        region: to,
                        flat: s.location,
                        o: id,
                        counter,
                        tau: arrive,
                        dc: ndc,
                        dd: ndd,
                        parent: i,
                    });
                    heap.push((Reverse(Time(ndh)), nodes.len() - 1));
                }
            }
        }
        return Ok(None);

        /// The fields `unwind` reads.
        fn nodes_view(nodes: &[Node]) -> Vec<(State, f64, f64, f64, usize)> {
            nodes
                .iter()
                .map(|n| {
                    (
                        State {
                            region: n.region,
                            location: n.flat,
                        },
                        n.tau,
                        n.dc,
                        n.dd,
                        n.parent,
                    )
                })
                .collect()
        }
    }

    fn unwind(&self, nodes: &[(State, f64, f64, f64, usize)], last: usize, dh: f64) -> Cycle {
        let mut steps = Vec::new();
        let mut i = last;
        while i != 0 {
            let (s, tau, dc, dd, parent) = nodes[i];
            steps.push((s, tau - nodes[0].1, dc, dd));
            i = parent;
        }
        steps.reverse();
        let &(_, _, dc, dd, _) = &nodes[last];
        Cycle { steps, dc, dd, dh }
    }
}

impl Product<'_> {
    /// The plan of a lasso: the prefix to label `prefix` and `cycle`, its
    /// steps' times and costs going on from the prefix's end.
    pub(super) fn lasso_plan(&self, mut prefix: super::Plan, cycle: &Cycle, h: f64) -> super::Plan {
        let Some(&end) = prefix.steps.last() else {
            return prefix;
        };
        prefix.cycle = cycle
            .steps
            .iter()
            .map(|&(state, t, dc, dd)| PlanStep {
                state,
                time: end.time + t,
                dc: end.dc + dc,
                dd: end.dd + dd,
            })
            .collect();
        prefix.dc = end.dc + cycle.dc;
        prefix.dd = end.dd + cycle.dd;
        prefix.dh = h * prefix.dc + (1.0 - h) * prefix.dd;
        prefix
    }
}
