#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! Least-violating planning (SEMANTICS.md §4-§5): hand-computed costs for
//! every rule, an instance where the paper's search is strictly worse, and
//! a property test against brute force on tiny random systems.

use missionc_compiler::model::{CheckedMission, RegionId};
use missionc_compiler::plan::{plan_agent, Plan, Product, Search};
use missionc_compiler::tahd::{Step, Tahd};
use missionc_compiler::wts::Wts;
use missionc_compiler::{check_with, Options};
use missionc_diagnostics::Code;
use proptest::prelude::*;

/// A 1-D mission with explicit transitions only.
fn mission(
    regions: &[(&str, &[&str])],
    transitions: &[(&str, &str, f64)],
    start: &str,
    hard: &str,
    soft: &str,
) -> CheckedMission {
    let mut text =
        String::from("adjacency explicit;\ndynamics d { A = [[0]]; B = [[1]]; u_max = 1; }\n");
    for (i, (name, labels)) in regions.iter().enumerate() {
        let l = if labels.is_empty() {
            String::new()
        } else {
            format!(" label {}", labels.join(", "))
        };
        text.push_str(&format!("region {name} = box [{i}] .. [{}]{l};\n", i + 1));
    }
    for (a, b, d) in transitions {
        text.push_str(&format!("transition {a} -> {b} : {d};\n"));
    }
    text.push_str(&format!(
        "agent x {{ dynamics d; start {start}; hard: {hard}; soft: {soft}; }}\n"
    ));
    let c = check_with(&text, Options { feasibility: false });
    c.mission
        .unwrap_or_else(|| panic!("{text}\n{:#?}", c.diagnostics))
}

fn plan(m: &CheckedMission, h: f64, search: Search) -> Plan {
    plan_agent(m, &m.agents[0], h, search).unwrap_or_else(|d| panic!("{d:?}"))
}

fn names(m: &CheckedMission, p: &Plan) -> Vec<String> {
    p.steps
        .iter()
        .map(|s| m.regions.get(s.state.region.0 as usize).name.to_string())
        .collect()
}

const EPS: f64 = 1e-9;

#[test]
fn a_late_deadline_costs_exactly_the_overrun() {
    let m = mission(
        &[("s", &[]), ("m", &[]), ("g", &[])],
        &[("s", "m", 1.0), ("m", "g", 1.0)],
        "s",
        "true",
        "F <= 1.5 g",
    );
    let p = plan(&m, 0.5, Search::Exact);
    assert_eq!(names(&m, &p), ["s", "m", "g"]);
    assert!((p.dc - 0.5).abs() < EPS && p.dd.abs() < EPS, "{p:?}");
    assert!((p.dh - 0.25).abs() < EPS);
}

#[test]
fn the_search_bound_never_hides_a_cheaper_late_plan() {
    // Through the wet region `w` the agent is on time but pays 0.6 s of
    // `dd` (dh 0.3); through `y` it is 0.5 s late (dh 0.25). The A* bound
    // at `y` is exactly the overrun still to come (0.25): a bound 0.05
    // larger would pop the plan through `w` first.
    let m = mission(
        &[("s", &[]), ("w", &["wet"]), ("y", &[]), ("g", &[])],
        &[
            ("s", "w", 0.5),
            ("w", "g", 0.6),
            ("s", "y", 1.0),
            ("y", "g", 1.0),
        ],
        "s",
        "true",
        "G !wet && F <= 1.5 g",
    );
    let p = plan(&m, 0.5, Search::Exact);
    assert_eq!(names(&m, &p), ["s", "y", "g"]);
    assert!((p.dh - 0.25).abs() < EPS, "{p:?}");
    // And the paper search, which has no bound, agrees.
    assert!((plan(&m, 0.5, Search::Paper).dh - 0.25).abs() < EPS);
}

#[test]
fn ties_go_to_the_region_declared_first() {
    // Two plans of equal cost and arrival time, through `a` or `b`: the
    // documented pop order (dh, τ, state, label) takes the state of the
    // lower region id first, so the region declared first wins, in both
    // searches; declaring them the other way round swaps the plan.
    for (first, second) in [("a", "b"), ("b", "a")] {
        let m = mission(
            &[("s", &[]), (first, &[]), (second, &[]), ("g", &[])],
            &[
                ("s", "a", 1.0),
                ("a", "g", 1.0),
                ("s", "b", 1.0),
                ("b", "g", 1.0),
            ],
            "s",
            "true",
            "F <= 5 g",
        );
        for search in [Search::Exact, Search::Paper] {
            let p = plan(&m, 0.5, search);
            assert_eq!(names(&m, &p), ["s", first, "g"], "{search:?}");
        }
    }
}

#[test]
fn two_overdue_deadlines_are_charged_together() {
    let m = mission(
        &[("s", &[]), ("m", &[]), ("g", &[])],
        &[("s", "m", 1.0), ("m", "g", 1.0)],
        "s",
        "true",
        "F <= 0.5 g && F <= 1 g",
    );
    let p = plan(&m, 1.0, Search::Exact);
    assert!((p.dc - (1.5 + 1.0)).abs() < EPS, "{p:?}");
}

#[test]
fn leaving_a_soft_avoid_region_charges_the_step_out() {
    // The start is wet: the step leaving it costs its duration in dd.
    let m = mission(
        &[("s", &["wet"]), ("t", &[])],
        &[("s", "t", 0.7)],
        "s",
        "true",
        "G !wet",
    );
    let p = plan(&m, 0.0, Search::Exact);
    assert_eq!(names(&m, &p), ["s", "t"]);
    assert!((p.dd - 0.7).abs() < EPS && p.dc.abs() < EPS, "{p:?}");
}

#[test]
fn a_bounded_always_is_charged_inside_its_window_and_must_close() {
    // s -> w (wet) at 1.5, w -> t at 2.5, then t <-> u until the window [1, 3] closes.
    let m = mission(
        &[("s", &[]), ("w", &["wet"]), ("t", &[]), ("u", &[])],
        &[
            ("s", "w", 1.5),
            ("w", "t", 1.0),
            ("t", "u", 1.0),
            ("u", "t", 1.0),
        ],
        "s",
        "true",
        "G[1, 3] !wet",
    );
    let p = plan(&m, 1.0, Search::Exact);
    assert_eq!(
        names(&m, &p),
        ["s", "w", "t", "u"],
        "keeps moving until b has passed"
    );
    // In w from 1.5 to 2.5, all inside [1, 3].
    assert!((p.dc - 1.0).abs() < EPS, "{p:?}");
    assert!((p.steps.last().unwrap().time - 3.5).abs() < EPS);
}

#[test]
fn until_charges_the_left_part_and_the_deadline_separately() {
    let m = mission(
        &[("s", &[]), ("w", &["wet"]), ("g", &[])],
        &[("s", "w", 1.0), ("w", "g", 1.5)],
        "s",
        "true",
        "!wet U <= 2 g",
    );
    let p = plan(&m, 0.5, Search::Exact);
    // β1 violated in w (left after 1.5), deadline overrun by 0.5.
    assert!(
        (p.dd - 1.5).abs() < EPS && (p.dc - 0.5).abs() < EPS,
        "{p:?}"
    );
}

#[test]
fn hard_subformulas_are_never_violated() {
    // The short way crosses lava; the plan takes the long one and pays the deadline.
    let m = mission(
        &[("s", &[]), ("lava", &[]), ("long", &[]), ("g", &[])],
        &[
            ("s", "lava", 1.0),
            ("lava", "g", 1.0),
            ("s", "long", 2.0),
            ("long", "g", 2.0),
        ],
        "s",
        "G !lava",
        "F <= 2 g",
    );
    let p = plan(&m, 0.5, Search::Exact);
    assert_eq!(names(&m, &p), ["s", "long", "g"]);
    assert!((p.dc - 2.0).abs() < EPS);
}

/// The instance of the module doc: the paper keeps, at `x`, the later label
/// with lower `dh` and pays for it after.
fn paper_trap() -> CheckedMission {
    mission(
        &[
            ("s", &[]),
            ("w", &["wet"]),
            ("y", &[]),
            ("x", &[]),
            ("g", &[]),
        ],
        &[
            ("s", "w", 1.0),
            ("w", "x", 1.0),
            ("s", "y", 2.25),
            ("y", "x", 2.25),
            ("x", "g", 2.0),
        ],
        "s",
        "true",
        "G !wet && F <= 5 g",
    )
}

#[test]
fn the_paper_search_can_be_strictly_worse() {
    let m = paper_trap();
    let exact = plan(&m, 0.5, Search::Exact);
    let paper = plan(&m, 0.5, Search::Paper);
    assert_eq!(names(&m, &exact), ["s", "w", "x", "g"]);
    assert!((exact.dh - 0.5).abs() < EPS, "{exact:?}");
    assert_eq!(names(&m, &paper), ["s", "y", "x", "g"]);
    assert!((paper.dh - 0.75).abs() < EPS, "{paper:?}");
}

#[test]
fn both_searches_agree_where_the_paper_is_optimal() {
    let m = mission(
        &[("s", &[]), ("m", &[]), ("g", &[])],
        &[("s", "m", 1.0), ("m", "g", 1.0), ("s", "g", 3.0)],
        "s",
        "true",
        "F <= 1.5 g",
    );
    for h in [0.0, 0.5, 1.0] {
        assert!((plan(&m, h, Search::Exact).dh - plan(&m, h, Search::Paper).dh).abs() < EPS);
    }
}

#[test]
fn infeasible_missions_are_explained() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/errors/M0520.mission"
    ))
    .unwrap();
    let c = check_with(&text, Options { feasibility: false });
    let m = c.mission.unwrap();
    let d = plan_agent(&m, &m.agents[0], 0.5, Search::Exact).unwrap_err();
    assert_eq!(d.code, Code::HardInfeasible);
    assert_eq!(&text[d.primary.span.start..d.primary.span.end], "F <= 2 r4");
}

#[test]
fn planning_resumes_from_a_mid_mission_state() {
    let m = mission(
        &[("s", &[]), ("m", &[]), ("g", &[])],
        &[("s", "m", 1.0), ("m", "g", 1.0)],
        "s",
        "true",
        "F <= 1.5 g",
    );
    let a = &m.agents[0];
    let (wts, _) = Wts::build(&m, &m.dynamics[0]);
    let tahd = Tahd::build(&m, a);
    let product = Product::new(&m, a, &wts, &tahd);
    let full = product
        .plan(&product.initial().unwrap(), 0.5, Search::Exact)
        .unwrap();
    // Resume from the second state with its accrued time and costs: same end, same cost.
    let mid = full.steps[1];
    let start = missionc_compiler::plan::Start {
        state: mid.state,
        tau: mid.time,
        dc: mid.dc,
        dd: mid.dd,
        obligations: None,
    };
    let rest = product.plan(&start, 0.5, Search::Exact).unwrap();
    assert_eq!(rest.steps.len(), 2);
    assert!((rest.dh - full.dh).abs() < EPS);
}

// ---------------------------------------------------------------------------
// Brute force on tiny random systems.

/// §4 cost of a run written from the definition: step j is charged by the
/// location after reading position j; deadlines over (b, ∞), a violated
/// bounded G over [a, b], dd by the step's duration.
fn cost_of(tahd: &Tahd, m: &CheckedMission, run: &[(u32, f64)]) -> Option<(f64, f64, bool)> {
    use missionc_compiler::mitl::{Class, Form, Part};
    use missionc_compiler::tahd::Eval;
    let mut loc = tahd.initial();
    let (mut dc, mut dd) = (0.0, 0.0);
    for (j, &(r, t)) in run.iter().enumerate() {
        loc = match tahd.step(loc, &|p| m.holds(p, RegionId(r)), t) {
            Step::To(l) => l,
            _ => return None,
        };
        if let Some(&(_, t1)) = run.get(j + 1) {
            dd += (t1 - t) * f64::from(tahd.dd(loc));
            for (mon, &e) in tahd.monitors.iter().zip(tahd.eval(loc)) {
                let s = &mon.sub;
                if s.part != Part::Soft || s.class != Class::TemporallyBounded || e == Eval::Sat {
                    continue;
                }
                let (lo, hi) = match s.form {
                    Form::Always(_) if e == Eval::Vio => (s.a, s.b),
                    Form::Always(_) => continue,
                    _ => (s.b, f64::INFINITY),
                };
                // |(t, t1] ∩ [lo, hi]|
                dc += (t1.min(hi) - t.max(lo)).max(0.0);
            }
        }
    }
    Some((dc, dd, tahd.accepting(loc)))
}

fn brute_force(m: &CheckedMission, wts: &Wts, tahd: &Tahd, h: f64, max_len: usize) -> Option<f64> {
    let mut best: Option<f64> = None;
    let mut stack: Vec<Vec<(u32, f64)>> = vec![vec![(m.agents[0].start.0, 0.0)]];
    while let Some(run) = stack.pop() {
        let Some((dc, dd, acc)) = cost_of(tahd, m, &run) else {
            continue;
        };
        if acc {
            let dh = h * dc + (1.0 - h) * dd;
            best = Some(best.map_or(dh, |b: f64| b.min(dh)));
        }
        if run.len() < max_len {
            let &(r, t) = run.last().unwrap();
            for tr in wts.outgoing(RegionId(r)) {
                let mut next = run.clone();
                next.push((tr.to.0, t + tr.duration));
                stack.push(next);
            }
        }
    }
    best
}

fn soft_formula() -> impl Strategy<Value = String> {
    let target = prop::sample::select(vec!["p", "q", "!p"]);
    let b = prop::sample::select(vec!["0.5", "1", "2", "3"]);
    prop_oneof![
        (b.clone(), target.clone()).prop_map(|(b, t)| format!("F <= {b} {t}")),
        target.clone().prop_map(|t| format!("G !({t})")),
        (b.clone(), target.clone()).prop_map(|(b, t)| format!("G[0.5, {b}] !({t})")),
        // Lower bounds: a later arrival can meet them (the dominance's `T*`).
        (prop::sample::select(vec!["1", "2", "3"]), target.clone())
            .prop_map(|(b, t)| format!("F[1, {b}] {t}")),
        (b, target.clone(), target).prop_map(|(b, t1, t2)| format!("!({t1}) U <= {b} {t2}")),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn exact_search_matches_brute_force(
        edges in prop::collection::vec((0u32..4, 0u32..4, prop::sample::select(vec![0.5, 1.0, 1.5])), 3..9),
        labels in prop::collection::vec((any::<bool>(), any::<bool>()), 4),
        soft in prop::collection::vec(soft_formula(), 1..3),
        h in prop::sample::select(vec![0.0, 0.3, 1.0]),
    ) {
        let names = ["s", "a", "b", "c"];
        let label_names: Vec<Vec<&str>> = labels.iter().map(|(p, q)| {
            let mut v = Vec::new();
            if *p { v.push("p"); }
            if *q { v.push("q"); }
            v
        }).collect();
        let regions: Vec<(&str, &[&str])> = names.iter().zip(&label_names).map(|(n, l)| (*n, l.as_slice())).collect();
        let mut trans: Vec<(&str, &str, f64)> = edges.iter().filter(|(a, b, _)| a != b)
            .map(|(a, b, d)| (names[*a as usize], names[*b as usize], *d)).collect();
        trans.sort_by(|x, y| (x.0, x.1).cmp(&(y.0, y.1)));
        trans.dedup_by(|x, y| x.0 == y.0 && x.1 == y.1);
        // p and q are declared by the regions that carry them.
        prop_assume!(!trans.is_empty());
        prop_assume!(label_names.iter().any(|l| l.contains(&"p")) && label_names.iter().any(|l| l.contains(&"q")));
        let m = mission(&regions, &trans, "s", "true", &soft.join(" && "));
        let a = &m.agents[0];
        let (wts, _) = Wts::build(&m, &m.dynamics[0]);
        let tahd = Tahd::build(&m, a);
        let product = Product::new(&m, a, &wts, &tahd);
        let Some(start) = product.initial() else { return Ok(()) };
        let exact = product.plan(&start, h, Search::Exact);
        let paper = product.plan(&start, h, Search::Paper);
        let max_len = 7;
        let brute = brute_force(&m, &wts, &tahd, h, max_len);
        match (&exact, brute) {
            (Ok(p), Some(b)) => {
                prop_assert!(p.dh <= b + 1e-9, "exact {} worse than a brute-force run {}", p.dh, b);
                if p.steps.len() <= max_len {
                    prop_assert!((p.dh - b).abs() <= 1e-9, "exact {} vs brute {}", p.dh, b);
                }
            }
            (Ok(p), None) => prop_assert!(p.steps.len() > max_len),
            (Err(_), Some(b)) => prop_assert!(false, "brute force found {} but the search nothing", b),
            (Err(_), None) => {}
        }
        if let Ok(p) = &exact {
            // A valid timed run of the WTS whose reported cost is its §4 cost.
            let run: Vec<(u32, f64)> = p.steps.iter().map(|s| (s.state.region.0, s.time)).collect();
            for w in run.windows(2) {
                let t = wts.outgoing(RegionId(w[0].0)).find(|t| t.to.0 == w[1].0);
                prop_assert!(t.is_some_and(|t| (w[0].1 + t.duration - w[1].1).abs() < 1e-9));
            }
            let (dc, dd, acc) = cost_of(&tahd, &m, &run).unwrap();
            prop_assert!(acc);
            prop_assert!((dc - p.dc).abs() < 1e-9 && (dd - p.dd).abs() < 1e-9);
            if let Ok(q) = &paper {
                prop_assert!(q.dh >= p.dh - 1e-9, "paper {} better than exact {}", q.dh, p.dh);
            }
        }
    }
}

#[test]
fn the_paper_search_can_miss_a_hard_deadline() {
    // As `paper_trap`, but the deadline is hard: the paper keeps the late label at x.
    let m = mission(
        &[
            ("s", &[]),
            ("w", &["wet"]),
            ("y", &[]),
            ("x", &[]),
            ("g", &[]),
        ],
        &[
            ("s", "w", 1.0),
            ("w", "x", 1.0),
            ("s", "y", 2.25),
            ("y", "x", 2.25),
            ("x", "g", 2.0),
        ],
        "s",
        "F <= 5 g",
        "G !wet",
    );
    let d = plan_agent(&m, &m.agents[0], 0.5, Search::Paper).unwrap_err();
    assert_eq!(d.code, Code::PaperSearchMissed);
    let p = plan(&m, 0.5, Search::Exact);
    assert_eq!(names(&m, &p), ["s", "w", "x", "g"]);
}

#[test]
fn q_t_holds_the_states_that_cannot_reach_acceptance() {
    // From `trap` there is no way out, so no accepting state is reachable from it.
    let m = mission(
        &[("s", &[]), ("trap", &[]), ("g", &[])],
        &[("s", "trap", 1.0), ("s", "g", 1.0)],
        "s",
        "true",
        "F <= 5 g",
    );
    let a = &m.agents[0];
    let (wts, _) = Wts::build(&m, &m.dynamics[0]);
    let tahd = Tahd::build(&m, a);
    let product = Product::new(&m, a, &wts, &tahd);
    let g = product
        .materialise(product.initial().unwrap(), 0.5)
        .unwrap();
    let q_t = g.q_t_timed();
    let regions: Vec<_> = q_t
        .iter()
        .map(|(s, _)| m.regions.name(s.region.0 as usize))
        .collect();
    assert_eq!(regions, ["trap"]);
    assert!((q_t[0].1 - 1.0).abs() < EPS, "entered at 1 at the earliest");
}

#[test]
fn a_search_beyond_its_label_budget_stops() {
    let m = mission(
        &[("s", &[]), ("m", &[]), ("g", &[])],
        &[("s", "m", 1.0), ("m", "g", 1.0), ("m", "s", 1.0)],
        "s",
        "true",
        "F <= 1.5 g",
    );
    let a = &m.agents[0];
    let (wts, _) = Wts::build(&m, &m.dynamics[0]);
    let tahd = Tahd::build(&m, a);
    let mut product = Product::new(&m, a, &wts, &tahd);
    product.label_budget = 2;
    let start = product.initial().unwrap();
    assert!(matches!(
        product.plan(&start, 0.5, Search::Exact),
        Err((missionc_compiler::plan::NoPlan::Budget, _))
    ));
    product.label_budget = 1000;
    assert!(product.plan(&start, 0.5, Search::Exact).is_ok());
}

/// `check`'s "target unreachable" (M0521), decided for many agents from
/// components shared between them, against a breadth-first search of
/// each agent alone: random one-way transitions, walls (a hard `G !red`),
/// targets with and without negation.
#[test]
fn unreachable_targets_match_a_search_of_each_agent() {
    let mut seed: u64 = 17;
    let mut next = |n: u64| {
        seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (seed >> 33) % n
    };
    let targets = ["goal", "goal || blue", "goal && !blue", "!blue && !red"];
    let mut outcomes = [0usize; 2];
    for round in 0..40 {
        let n = 6 + next(10) as usize;
        let mut text =
            String::from("adjacency explicit;\ndynamics d { A = [[0]]; B = [[1]]; u_max = 1; }\n");
        let mut labels: Vec<Vec<&str>> = vec![Vec::new(); n];
        for l in labels.iter_mut() {
            for (name, p) in [("red", 5), ("goal", 6), ("blue", 4)] {
                if next(p) == 0 {
                    l.push(name);
                }
            }
        }
        for (i, l) in labels.iter().enumerate() {
            let l = if l.is_empty() {
                String::new()
            } else {
                format!(" label {}", l.join(", "))
            };
            text.push_str(&format!("region r{i} = box [{i}] .. [{}]{l};\n", i + 1));
        }
        let mut edges = Vec::new();
        for _ in 0..(n + next(2 * n as u64) as usize) {
            let (a, b) = (next(n as u64) as usize, next(n as u64) as usize);
            if a != b && !edges.contains(&(a, b)) {
                edges.push((a, b));
                text.push_str(&format!("transition r{a} -> r{b} : 1;\n"));
            }
        }
        // Agents start outside red (a red start is another diagnostic).
        let red = |i: usize| labels[i].contains(&"red") || i == 0;
        let starts: Vec<usize> = (0..n).filter(|&i| !red(i)).collect();
        let target = targets[round % targets.len()];
        for (k, s) in starts.iter().enumerate() {
            text.push_str(&format!(
                "agent x{k} {{ dynamics d; start r{s}; hard: G !red; soft: F ({target}); }}\n"
            ));
        }
        // Never every label absent (the check would refuse the label).
        text.push_str("label red = r0;\nlabel goal = r1;\nlabel blue = r2;\n");
        let c = check_with(&text, Options::default());
        let holds = |i: usize| {
            let has = |l: &str| {
                labels[i].contains(&l)
                    || (l, i) == ("red", 0)
                    || (l, i) == ("goal", 1)
                    || (l, i) == ("blue", 2)
            };
            match target {
                "goal" => has("goal"),
                "goal || blue" => has("goal") || has("blue"),
                "goal && !blue" => has("goal") && !has("blue"),
                _ => !has("blue") && !has("red"),
            }
        };
        for (k, &s) in starts.iter().enumerate() {
            let mut seen = vec![false; n];
            let mut stack = vec![s];
            seen[s] = true;
            while let Some(r) = stack.pop() {
                for &(a, b) in &edges {
                    if a == r && !seen[b] && !red(b) {
                        seen[b] = true;
                        stack.push(b);
                    }
                }
            }
            let reachable = (0..n).any(|i| seen[i] && holds(i));
            let name = format!("`x{k}`");
            let reported = c.diagnostics.iter().any(|d| {
                d.code == Code::SoftTargetUnreachable && d.message.contains(&format!("from `r{s}`"))
            });
            assert_eq!(
                !reachable, reported,
                "{name} from r{s}, `{target}`:\n{text}\n{:#?}",
                c.diagnostics
            );
            outcomes[usize::from(reported)] += 1;
        }
    }
    assert!(outcomes[0] > 20 && outcomes[1] > 20, "{outcomes:?}");
}
