#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! Learning h (SEMANTICS.md §6): a simulated human with a known preference
//! steers one step off the plan towards its own optimal plan; the learned h
//! must make that plan optimal, and the exact learner is never worse than
//! the grid.

use missionc_compiler::learn::{follow, learn, Learned, Learner, Line};
use missionc_compiler::model::{CheckedMission, RegionId};
use missionc_compiler::plan::{Product, Search};
use missionc_compiler::tahd::Tahd;
use missionc_compiler::wts::Wts;
use missionc_compiler::{check_with, Options};

/// Routes `s → m_i → g`, `(d1, d2, yellow)`; soft `G !yellow && F <= D g`.
fn workspace(routes: &[(f64, f64, bool)], deadline: f64, h: f64, step: f64) -> CheckedMission {
    let mut t =
        String::from("adjacency explicit;\ndynamics d { A = [[0]]; B = [[1]]; u_max = 1; }\n");
    t.push_str("region s = box [0] .. [1];\nregion g = box [1] .. [2];\n");
    for (i, (d1, d2, y)) in routes.iter().enumerate() {
        let label = if *y { " label yellow" } else { "" };
        t.push_str(&format!(
            "region m{i} = box [{}] .. [{}]{label};\n",
            10 + i,
            11 + i
        ));
        t.push_str(&format!(
            "transition s -> m{i} : {d1};\ntransition m{i} -> g : {d2};\n"
        ));
    }
    if !routes.iter().any(|r| r.2) {
        t.push_str("region far = box [-5] .. [-4] label yellow;\n");
    }
    t.push_str(&format!(
        "agent x {{ dynamics d; start s; soft: G !yellow && F <= {deadline} g; preference {{ h = {h}; step = {step}; }} }}\n"
    ));
    let c = check_with(&t, Options { feasibility: false });
    c.mission
        .unwrap_or_else(|| panic!("{t}\n{:#?}", c.diagnostics))
}

/// (dc, dd) = A (0, 1), B (0.5, 0.3), C (1, 0) with deadline 2.
const ABC: &[(f64, f64, bool)] = &[(0.5, 1.0, true), (2.2, 0.3, true), (1.5, 1.5, false)];

struct Setup {
    m: CheckedMission,
}

impl Setup {
    fn run(&self, h_star: f64, learner: Learner) -> Option<(Learned, Line, f64)> {
        let m = &self.m;
        let a = &m.agents[0];
        let (wts, _) = Wts::build(m, &m.dynamics[0]);
        let tahd = Tahd::build(m, a);
        let product = Product::new(m, a, &wts, &tahd);
        let start = product.initial().unwrap();
        let suggested = product.plan(&start, a.preference.h, Search::Exact).unwrap();
        let wanted = product.plan(&start, h_star, Search::Exact).unwrap();
        if wanted.steps[1].state.region == suggested.steps[1].state.region {
            return None; // the human agrees with the plan: nothing to learn
        }
        // One step off the plan, towards the human's own optimum.
        let followed: Vec<RegionId> = vec![start.state.region, wanted.steps[1].state.region];
        let (from, _) = follow(&product, &followed).unwrap();
        let earlier = [Line {
            dc: suggested.dc,
            dd: suggested.dd,
        }];
        let l = learn(&product, &from, &earlier, learner).unwrap();
        // Cost*(h) at the learned h, by a fresh search.
        let star = product.plan(&from, l.h, Search::Exact).unwrap().dh;
        Some((
            l,
            Line {
                dc: wanted.dc,
                dd: wanted.dd,
            },
            star,
        ))
    }
}

/// Eq. 3's objective with a freshly searched Cost*(h).
fn objective(learned_h: f64, earlier: Line, star: f64) -> f64 {
    let x = star - earlier.at(learned_h);
    assert!(x <= 1e-9, "infeasible h chosen");
    x.min(0.0)
}

#[test]
fn the_learned_h_makes_the_human_plan_optimal() {
    let workspaces = [
        workspace(
            &ABC[..1]
                .iter()
                .chain(&ABC[2..])
                .copied()
                .collect::<Vec<_>>(),
            2.0,
            0.5,
            0.001,
        ),
        workspace(ABC, 2.0, 0.5, 0.001),
        workspace(
            &ABC.iter()
                .map(|(a, b, y)| (a * 2.0, b * 2.0, *y))
                .collect::<Vec<_>>(),
            4.0,
            0.3,
            0.001,
        ),
    ];
    let mut learned_any = 0;
    for m in workspaces {
        let s = Setup { m };
        for h_star in [0.0, 0.25, 1.0] {
            let Some((l, wanted, star)) = s.run(h_star, Learner::Exact) else {
                continue;
            };
            learned_any += 1;
            assert!(l.consistent, "h* = {h_star}");
            // The human's plan extends the followed run, so Cost*(h) ≤ its cost; optimal means equal.
            assert!(
                wanted.at(l.h) <= star + 1e-9,
                "h* = {h_star}: learned {} but the plan costs {} > {star}",
                l.h,
                wanted.at(l.h)
            );
            // The exact learner's objective is never worse than the grid's at δ = 0.001.
            let (g, _, gstar) = s.run(h_star, Learner::Grid).unwrap();
            let suggested = {
                let m = &s.m;
                let a = &m.agents[0];
                let p = missionc_compiler::plan::plan_agent(m, a, a.preference.h, Search::Exact)
                    .unwrap();
                Line { dc: p.dc, dd: p.dd }
            };
            assert!(objective(l.h, suggested, star) <= objective(g.h, suggested, gstar) + 1e-9);
            assert!(
                g.searches > 1000 && l.searches <= 2 * l.envelope.len() + 1,
                "{} searches for {} segments",
                l.searches,
                l.envelope.len()
            );
        }
    }
    assert!(learned_any >= 5, "only {learned_any} cases steered");
}

#[test]
fn steering_through_yellow_to_keep_a_deadline_learns_h_1() {
    // At h = 0.3 the clean detour is suggested; the human takes the yellow shortcut.
    let s = Setup {
        m: workspace(&[(0.5, 1.0, true), (1.5, 1.5, false)], 2.0, 0.3, 0.01),
    };
    let (l, _, _) = s.run(1.0, Learner::Exact).unwrap();
    assert_eq!(l.h, 1.0);
    assert_eq!(l.previous_h, 0.3);
}

#[test]
fn an_input_no_h_explains_keeps_the_estimate() {
    // The suggestion costs nothing; the route the human takes is yellow and late, worse
    // for every h, so every term of eq. 3 is +∞.
    let s = Setup {
        m: workspace(&[(0.5, 0.5, false), (3.0, 3.0, true)], 5.0, 0.5, 0.01),
    };
    let m = &s.m;
    let a = &m.agents[0];
    let (wts, _) = Wts::build(m, &m.dynamics[0]);
    let tahd = Tahd::build(m, a);
    let product = Product::new(m, a, &wts, &tahd);
    let m1 = m.regions.iter().position(|r| r.name == "m1").unwrap() as u32;
    let (from, _) = follow(&product, &[m.agents[0].start, RegionId(m1)]).unwrap();
    let l = learn(
        &product,
        &from,
        &[Line { dc: 0.0, dd: 0.0 }],
        Learner::Exact,
    )
    .unwrap();
    assert!(!l.consistent);
    assert_eq!(l.h, 0.5);
}

#[test]
fn an_interval_of_optimal_h_breaks_ties_towards_the_current_estimate() {
    // After the human's step the best plan costs 0.5 h (dc 0.5, dd 0); the earlier
    // suggestion's line is parallel to it, 0.25 + 0.5 h, so eq. 3 is −0.25 for every h:
    // the whole of [0, 1] is optimal and the estimate 0.4 is kept.
    let s = Setup {
        m: workspace(&[(0.5, 0.5, false), (1.0, 1.0, false)], 0.5, 0.4, 0.01),
    };
    let m = &s.m;
    let a = &m.agents[0];
    let (wts, _) = Wts::build(m, &m.dynamics[0]);
    let tahd = Tahd::build(m, a);
    let product = Product::new(m, a, &wts, &tahd);
    let m0 = m.regions.iter().position(|r| r.name == "m0").unwrap() as u32;
    let (from, _) = follow(&product, &[a.start, RegionId(m0)]).unwrap();
    let star0 = product.plan(&from, 0.0, Search::Exact).unwrap();
    let earlier = [Line {
        dc: star0.dc + 0.25,
        dd: star0.dd + 0.25,
    }];
    let l = learn(&product, &from, &earlier, Learner::Exact).unwrap();
    assert!(l.consistent);
    assert!((l.h - 0.4).abs() < 1e-12, "learned {}", l.h);
    let g = learn(&product, &from, &earlier, Learner::Grid).unwrap();
    assert!((g.h - 0.4).abs() < 1e-9, "grid learned {}", g.h);
}
