//! The materialised product, `Q_T` and the regions a step may not enter for
//! the human's sake (§7 of `docs/SEMANTICS.md`).

use super::nested::Locations;
use super::{Product, Start, State};
use crate::model::{CheckedMission, RegionId};
use crate::tahd::{LocationId, Step, Tahd};
use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};

/// The product materialised as a petgraph graph: every product state
/// reachable from the start, each at its earliest arrival time, with the
/// transitions enabled at that time. Edge weights are `(duration, dh
/// increment)` at that time. `compile --emit product`, `Q_T` and the
/// benchmark floor use it; the searches never build it.
///
/// Materialised with its obligations ([`Product::materialise_nested`]), a
/// node's `State::location` is a pair of [`ProductGraph::pairs`]: the TAhd
/// location of the flat conjuncts and an obligations state (SEMANTICS.md
/// §12.3), and the start region may be read several ways (one start node
/// each).
pub struct ProductGraph {
    /// Nodes: `(state, earliest arrival time)`.
    pub graph: petgraph::graph::DiGraph<(State, f64), (f64, f64)>,
    /// The start node (the first of [`ProductGraph::starts`]).
    pub start: petgraph::graph::NodeIndex,
    /// Every start node: one per reading of the start region.
    pub starts: Vec<petgraph::graph::NodeIndex>,
    /// Node of each state.
    pub index: HashMap<State, petgraph::graph::NodeIndex>,
    /// Whether a run may end at each node (by node index): the TAhd
    /// location accepts and so, with nested conjuncts, do the obligations.
    pub accepting: Vec<bool>,
    /// The (TAhd location, obligations state) of each location of a product
    /// materialised with its obligations; empty otherwise.
    pub pairs: Locations,
}

pub use missionc_diagnostics::limits::MAX_PRODUCT_STATES;

impl Product<'_> {
    /// Materialises the reachable product (Definition 10) of the flat
    /// conjuncts by a Dijkstra on earliest arrival times from `start`, or
    /// `None` if it has more than [`MAX_PRODUCT_STATES`] states. Nested
    /// conjuncts are left out: `Q_T` (§7) reads the flat part.
    pub fn materialise(&self, start: Start, h: f64) -> Option<ProductGraph> {
        self.materialise_with(&start, h, false).ok().flatten()
    }

    /// [`Product::materialise`] with the obligations of the nested
    /// conjuncts as part of each state (§12.3; the product the searches
    /// explore): `Ok(None)` past [`MAX_PRODUCT_STATES`], `Err` past one of
    /// the obligations' limits. Without nested conjuncts it is
    /// [`Product::materialise`].
    pub fn materialise_nested(
        &self,
        start: &Start,
        h: f64,
    ) -> Result<Option<ProductGraph>, crate::obligations::Overflow> {
        self.materialise_with(start, h, true)
    }

    fn materialise_with(
        &self,
        start: &Start,
        h: f64,
        with_obligations: bool,
    ) -> Result<Option<ProductGraph>, crate::obligations::Overflow> {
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
        let nested = self.nested.as_ref().filter(|_| with_obligations);
        let mut pairs = Locations::default();
        // The start states: the start's own, or one per reading of the
        // start region.
        let firsts: Vec<State> = self
            .start_pairs(nested, start, &mut pairs)?
            .into_iter()
            .map(|(location, _, _)| State {
                region: start.state.region,
                location,
            })
            .collect();
        let mut graph: DiGraph<(State, f64), (f64, f64)> = DiGraph::new();
        let mut index: HashMap<State, NodeIndex> = HashMap::new();
        let mut best: HashMap<State, f64> = HashMap::new();
        let mut done: HashMap<State, bool> = HashMap::new();
        let mut heap = BinaryHeap::new();
        let mut node = |g: &mut DiGraph<(State, f64), (f64, f64)>, s: State, t: f64| -> NodeIndex {
            *index.entry(s).or_insert_with(|| g.add_node((s, t)))
        };
        let mut starts = Vec::new();
        for &s in &firsts {
            heap.push(T(start.tau, s));
            best.insert(s, start.tau);
            starts.push(node(&mut graph, s, start.tau));
        }
        let mut succ = Vec::new();
        let mut scratch = super::nested::Scratch::default();
        while let Some(T(tau, s)) = heap.pop() {
            if done.insert(s, true).is_some() {
                continue;
            }
            let from = node(&mut graph, s, tau);
            graph[from].1 = tau;
            let first = firsts.contains(&s) && tau == start.tau;
            match nested {
                None => self.successors(s, tau, first, &mut succ, &mut scratch.cache),
                Some(f) => {
                    self.pair_successors(f, &mut pairs, s, tau, first, &mut scratch, &mut succ)?
                }
            }
            let pending = nested.map(|_| pairs.state(s.location).clone());
            for &(next, arrive) in &succ {
                if graph.node_count() >= MAX_PRODUCT_STATES {
                    return Ok(None);
                }
                let to = node(&mut graph, next, arrive);
                let (dc, dd) =
                    self.pair_step_cost(pairs.flat(s.location), pending.as_ref(), tau, arrive);
                graph.add_edge(from, to, (arrive - tau, h * dc + (1.0 - h) * dd));
                if best.get(&next).is_none_or(|&b| arrive < b) {
                    best.insert(next, arrive);
                    heap.push(T(arrive, next));
                }
            }
        }
        let accepting = graph
            .node_indices()
            .map(|n| self.pair_accepting(nested, &pairs, graph[n].0.location))
            .collect();
        Ok(Some(ProductGraph {
            graph,
            start: starts[0],
            starts,
            index,
            accepting,
            pairs,
        }))
    }

    /// `Q_T` (§7) of the product materialised from `start`, as a set (empty
    /// if the product is over [`MAX_PRODUCT_STATES`]).
    pub fn dead_ends(&self, start: Start, h: f64) -> std::collections::HashSet<State> {
        self.materialise(start, h)
            .map(|g| g.q_t().into_iter().collect())
            .unwrap_or_default()
    }
}

impl ProductGraph {
    /// `Q_T` (§7): the states from which no accepting state is reachable.
    pub fn q_t(&self) -> Vec<State> {
        // One backward search from every accepting state at once.
        let g = &self.graph;
        let mut can_accept = vec![false; g.node_count()];
        let mut queue: Vec<petgraph::graph::NodeIndex> = g
            .node_indices()
            .filter(|&n| self.accepting[n.index()])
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
    pub fn q_t_timed(&self) -> Vec<(State, f64)> {
        self.q_t()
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
