//! The materialised product, `Q_T` and the regions a step may not enter for
//! the human's sake (§7 of `docs/SEMANTICS.md`).

use super::{step_cost, Product, Start, State};
use crate::model::{CheckedMission, RegionId};
use crate::tahd::{LocationId, Step, Tahd};
use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};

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

pub use missionc_diagnostics::limits::MAX_PRODUCT_STATES;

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
        let mut cache = super::StepCache::default();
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
            self.successors(
                s,
                tau,
                s == start.state && tau == start.tau,
                &mut succ,
                &mut cache,
            );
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
