//! The planner on nested formulas against the definitions (SEMANTICS.md
//! §12): on tiny random transition systems, the exact search's plan is the
//! cheapest run (up to a length) whose hard part §12.2 says holds and whose
//! soft part's least distance (§12.4, `super::distance`) is least, with the
//! costs it reports; a plan exists exactly when such a run does. The
//! paper's search returns plans only, never below the exact optimum.

use super::distance::{distance_within, temporal};
use super::obligations::nested;
use super::Phi::{self, *};
use super::{checked, conjuncts, labelled, mission_text, runs, system};
use missionc_compiler::plan::{Product, Search};
use missionc_compiler::tahd::Tahd;
use missionc_compiler::wts::Wts;
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, max_global_rejects: 1 << 20, ..ProptestConfig::default() })]

    #[test]
    fn the_exact_plan_of_a_nested_specification_is_the_cheapest_run(
        (labels, edges) in system(),
        hard in prop::option::of(nested()),
        soft in prop::collection::vec(nested(), 1..3),
        h in prop::sample::select(vec![0.0, 0.3, 1.0]),
    ) {
        let hard = hard.unwrap_or(True);
        let c = checked(&mission_text(&labels, &edges, &hard, &soft));
        // A soft conjunct the start refutes is dropped with a warning
        // (M0404), as a flat propositional one is: not a planning question.
        prop_assume!(!c.diagnostics.iter().any(|d| d.code == missionc_diagnostics::Code::SoftFalse));
        let Some(m) = c.mission else { return Ok(()) };
        let a = &m.agents[0];
        let (wts, _) = Wts::build(&m, &m.dynamics[0]);
        let tahd = Tahd::build(&m, a);
        let mut product = Product::new(&m, a, &wts, &tahd);
        product.label_budget = 200_000;
        let Some(start) = product.initial() else {
            // The start breaks the hard part: then no run holds it.
            for run in runs(&m, &wts, 4) {
                prop_assert!(!hard.holds(&labelled(&run, &labels), 0), "{}: start refused", hard.text());
            }
            return Ok(());
        };
        // A part is its conjuncts with duplicates removed (§2); a soft
        // propositional conjunct false at the start is dropped with a
        // warning, so those are left out here.
        fn propositional_conjunct(f: &Phi) -> bool {
            match f {
                And(fs) => fs.iter().any(propositional_conjunct),
                f => !temporal(f),
            }
        }
        prop_assume!(!soft.iter().any(|s| propositional_conjunct(&s.nnf(false))));
        // The part's conjuncts, as the checker splits them (§2).
        let soft = conjuncts(&soft);
        let max_len = 6;
        let mut best: Option<f64> = None;
        for run in runs(&m, &wts, max_len) {
            let run = labelled(&run, &labels);
            if !hard.holds(&run, 0) {
                continue;
            }
            let Ok(d) = distance_within(&soft, &run, h) else {
                // Too large for brute force: not a case this test decides.
                return Ok(());
            };
            if let Some((dh, _, _)) = d {
                best = Some(best.map_or(dh, |b: f64| b.min(dh)));
            }
        }
        let exact = product.plan(&start, h, Search::Exact);
        let texts = || (hard.text(), soft.iter().map(Phi::text).collect::<Vec<_>>());
        if let Ok(p) = &exact {
            if !p.cycle.is_empty() {
                // A lasso (`lasso.rs` holds them to the definitions) only
                // where no finite plan exists.
                prop_assert!(best.is_none(), "{:?}: a lasso, but a run at {:?}", texts(), best);
                return Ok(());
            }
        }
        match (&exact, best) {
            (Ok(p), Some(b)) => {
                prop_assert!(p.dh <= b + 1e-9, "{:?}: exact {} worse than a run at {}", texts(), p.dh, b);
                if p.steps.len() <= max_len {
                    prop_assert!((p.dh - b).abs() <= 1e-9, "{:?}: exact {} vs cheapest run {}", texts(), p.dh, b);
                }
            }
            (Ok(p), None) => prop_assert!(p.steps.len() > max_len, "{:?}: a plan of {} steps, but no run", texts(), p.steps.len()),
            (Err(d), Some(b)) => {
                // Past the label budget is not a wrong answer.
                prop_assert!(!matches!(d.0, missionc_compiler::plan::NoPlan::Infeasible),
                    "{:?}: a run at {} is accepted, but no plan", texts(), b);
            }
            (Err(_), None) => {}
        }
        if let Ok(p) = &exact {
            let run: Vec<(usize, f64)> = p.steps.iter().map(|s| (s.state.region.0 as usize, s.time)).collect();
            let run = labelled(&run, &labels);
            prop_assert!(hard.holds(&run, 0), "{:?}: the plan breaks the hard part", texts());
            // A plan longer than the runs enumerated may be too long for
            // brute force.
            let Ok(got) = distance_within(&soft, &run, h) else { return Ok(()) };
            prop_assert!(got.is_some(), "{:?}: the plan's soft part may not end there", texts());
            let (dh, _, _) = got.unwrap_or_default();
            prop_assert!((dh - p.dh).abs() < 1e-9, "{:?}: plan reports dh {}, definition {}", texts(), p.dh, dh);
        }
        // The paper's search (one label per state) may miss a plan or the
        // optimum, but what it returns is a plan, at no less than the exact
        // search's cost and no less than its own run's least distance.
        let paper = product.plan(&start, h, Search::Paper).ok();
        if let Some(q) = paper.filter(|q| q.cycle.is_empty()) {
            let run: Vec<(usize, f64)> = q.steps.iter().map(|s| (s.state.region.0 as usize, s.time)).collect();
            let run = labelled(&run, &labels);
            prop_assert!(hard.holds(&run, 0), "{:?}: the paper plan breaks the hard part", texts());
            let Ok(got) = distance_within(&soft, &run, h) else { return Ok(()) };
            prop_assert!(got.is_some_and(|(d, _, _)| d <= q.dh + 1e-9),
                "{:?}: the paper plan reports dh {}, its run's least is {:?}", texts(), q.dh, got);
            if let Ok(p) = &exact {
                prop_assert!(q.dh >= p.dh - 1e-9, "{:?}: paper {} below exact {}", texts(), q.dh, p.dh);
            }
        }
    }
}
