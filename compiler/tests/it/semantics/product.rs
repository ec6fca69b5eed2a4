//! `compile --emit product` with nested conjuncts (SEMANTICS.md §12.3)
//! against the definitions: on tiny random transition systems, every
//! accepting state of the materialised product, reached along its earliest
//! arrivals, ends a run that §12.2 says holds the hard part and whose soft
//! part may end there (`super::distance`), at no less than the run's least
//! distance; a state from which the graph reaches no accepting state is in
//! `Q_T`, and one that reaches one is not.

use super::distance::distance_within;
use super::obligations::nested;
use super::Phi::{self, *};
use super::{checked, conjuncts, labelled, mission_text, system};
use missionc_compiler::plan::Product;
use missionc_compiler::tahd::Tahd;
use missionc_compiler::wts::Wts;
use petgraph::graph::NodeIndex;
use petgraph::visit::EdgeRef;
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig { cases: 500, max_global_rejects: 1 << 20, ..ProptestConfig::default() })]

    #[test]
    fn the_product_with_obligations_accepts_only_plans(
        (labels, edges) in system(),
        hard in prop::option::of(nested()),
        soft in prop::collection::vec(nested(), 0..2),
        h in prop::sample::select(vec![0.0, 0.3, 1.0]),
    ) {
        let hard = hard.unwrap_or(True);
        let c = checked(&mission_text(&labels, &edges, &hard, &soft));
        prop_assume!(!c.diagnostics.iter().any(|d| d.code == missionc_diagnostics::Code::SoftFalse));
        let Some(m) = c.mission else { return Ok(()) };
        let a = &m.agents[0];
        prop_assume!(!a.hard.nested.is_empty() || !a.soft.nested.is_empty());
        let (wts, _) = Wts::build(&m, &m.dynamics[0]);
        let tahd = Tahd::build(&m, a);
        let product = Product::new(&m, a, &wts, &tahd);
        let Some(start) = product.initial() else { return Ok(()) };
        let Ok(Some(g)) = product.materialise_nested(&start, h) else {
            // Past a limit: not a question of meaning.
            return Ok(());
        };
        let gr = &g.graph;
        prop_assert!(!g.starts.is_empty() && g.starts[0] == g.start);
        // Each node's earliest arrival along the graph's edges (the
        // materialisation's own claim, checked): a start at 0, every other
        // node the least arrival over its incoming edges.
        let mut tight: Vec<Option<NodeIndex>> = vec![None; gr.node_count()];
        for n in gr.node_indices() {
            let t = gr[n].1;
            if g.starts.contains(&n) {
                prop_assert_eq!(t, 0.0);
                continue;
            }
            let best = gr
                .edges_directed(n, petgraph::Direction::Incoming)
                .map(|e| (gr[e.source()].1 + e.weight().0, e.source()))
                .min_by(|x, y| x.0.total_cmp(&y.0));
            prop_assert!(best.is_some(), "node {} unreachable", n.index());
            let (arrive, from) = best.unwrap();
            prop_assert!((arrive - t).abs() < 1e-9, "node {} earliest {} but reached at {}", n.index(), t, arrive);
            tight[n.index()] = Some(from);
        }
        // The soft part's conjuncts, as the checker reads them (§2).
        let kept = conjuncts(&soft);
        // A soft propositional conjunct false at the start is dropped with a
        // warning: not a question here.
        prop_assume!(kept.iter().all(super::distance::temporal));
        let soft = kept;
        for n in gr.node_indices().filter(|n| g.accepting[n.index()]) {
            // The run along earliest arrivals, and the dh the graph charges it.
            let mut path = vec![n];
            let mut dh = 0.0;
            while let Some(p) = tight[path.last().unwrap().index()] {
                let to = *path.last().unwrap();
                let e = gr.edges_connecting(p, to)
                    .map(|e| *e.weight())
                    .find(|w| (gr[p].1 + w.0 - gr[to].1).abs() < 1e-9);
                dh += e.map_or(0.0, |w| w.1);
                path.push(p);
                prop_assert!(path.len() <= gr.node_count(), "a cycle of earliest arrivals");
            }
            path.reverse();
            let run: Vec<(usize, f64)> = path.iter().map(|&k| (gr[k].0.region.0 as usize, gr[k].1)).collect();
            let run = labelled(&run, &labels);
            prop_assert!(hard.holds(&run, 0), "{}: accepting node {} ends a run that breaks it: {:?}", hard.text(), n.index(), run);
            let Ok(d) = distance_within(&soft, &run, h) else { continue };
            prop_assert!(d.is_some(), "{:?}: the soft part may not end at accepting node {}: {:?}",
                soft.iter().map(Phi::text).collect::<Vec<_>>(), n.index(), run);
            let (least, _, _) = d.unwrap_or_default();
            prop_assert!(dh >= least - 1e-9, "node {}: the graph charges {} below the least distance {}", n.index(), dh, least);
        }
        // `Q_T`: exactly the nodes from which no accepting node is reached.
        let q_t: std::collections::HashSet<_> = g.q_t().into_iter().collect();
        for n in gr.node_indices() {
            let mut seen = vec![false; gr.node_count()];
            let mut stack = vec![n];
            let mut reaches = false;
            while let Some(k) = stack.pop() {
                if std::mem::replace(&mut seen[k.index()], true) {
                    continue;
                }
                reaches |= g.accepting[k.index()];
                stack.extend(gr.neighbors(k));
            }
            prop_assert_eq!(q_t.contains(&gr[n].0), !reaches, "node {}", n.index());
        }
    }
}
