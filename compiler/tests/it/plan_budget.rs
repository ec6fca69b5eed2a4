#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! Large time bounds: the exact search stays small where labels can no
//! longer matter, `check` decides feasibility on the hard part when the full
//! product is large, and a search over budget says so and offers the paper
//! search's plan.

use missionc_compiler::model::CheckedMission;
use missionc_compiler::plan::{plan_from_start, Product, Search};
use missionc_compiler::tahd::Tahd;
use missionc_compiler::wts::Wts;
use missionc_compiler::{check_with, Options};
use missionc_diagnostics::{Code, Severity};

/// Regions `s`, `g` (label `goal`) and `a` on a line, with explicit
/// transitions `s <-> g` of 1.25 and `s <-> a` of 0.75 (sums of quarters are
/// exact in `f64`).
fn line(hard: &str, soft: &str) -> String {
    format!(
        "adjacency explicit;\n\
         dynamics d {{ A = [[0]]; B = [[1]]; u_max = 1; }}\n\
         region a = box [0] .. [1];\n\
         region s = box [1] .. [2];\n\
         region g = box [2] .. [3] label goal;\n\
         transition s -> g : 1.25; transition g -> s : 1.25;\n\
         transition s -> a : 0.75; transition a -> s : 0.75;\n\
         agent x {{ dynamics d; start s; hard: {hard}; soft: {soft}; }}\n"
    )
}

fn mission(text: &str) -> CheckedMission {
    let c = check_with(text, Options { feasibility: false });
    c.mission
        .unwrap_or_else(|| panic!("{text}\n{:#?}", c.diagnostics))
}

/// The earliest arrival at `g` no earlier than `b`, by closed form: a run
/// reaches `g` at `1.25 + 2.5 i + 1.5 j` for any `i, j ≥ 0` (cycles through
/// `g` and through `a`).
fn earliest_at_goal(b: f64) -> f64 {
    (0..=(b / 1.5) as i64 + 1)
        .map(|j| {
            let rest = b - 1.25 - 1.5 * j as f64;
            let i = if rest <= 0.0 {
                0.0
            } else {
                (rest / 2.5).ceil()
            };
            1.25 + 2.5 * i + 1.5 * j as f64
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn a_point_window_at_a_large_time_is_planned_exactly() {
    for b in [5000.1, 20000.3] {
        let m = mission(&line("true", &format!("F[{b}, {b}] goal")));
        let agent = &m.agents[0];
        let (wts, _) = Wts::build(&m, &m.dynamics[0]);
        let tahd = Tahd::build(&m, agent);
        let product = Product::new(&m, agent, &wts, &tahd);
        let p = plan_from_start(&product, 1.0, Search::Exact).unwrap_or_else(|d| panic!("{d:?}"));
        let late = earliest_at_goal(b) - b;
        assert!(late > 0.0);
        assert!(
            (p.dc - late).abs() < 1e-6,
            "b = {b}: the plan is late by {}, the earliest arrival by {late}",
            p.dc
        );
        assert!(p.stats.labels_created < 1_000_000, "{:?}", p.stats);
    }
}

#[test]
fn check_decides_a_hard_deadline_behind_a_large_soft_window() {
    // The soft point window makes the full product large; the hard deadline
    // cannot be met at all (g is 1.25 away).
    let text = line("F <= 1 goal", "F[50000, 50000] goal");
    let c = check_with(&text, Options { feasibility: true });
    assert!(
        c.diagnostics.iter().any(|d| d.code == Code::HardInfeasible),
        "{:#?}",
        c.diagnostics
    );
    // Met in time, the hard part is feasible: no error, whatever the soft
    // part costs.
    let text = line("F <= 2 goal", "F[50000, 50000] goal");
    let c = check_with(&text, Options { feasibility: true });
    assert!(
        c.diagnostics.iter().all(|d| d.severity != Severity::Error),
        "{:#?}",
        c.diagnostics
    );
}

#[test]
fn a_long_hard_window_is_undecided_by_check_with_a_warning() {
    // A run must keep moving through `G[0, 1e6]`: far beyond check's budget.
    let text = line("G[0, 1e6] !goal", "true");
    let c = check_with(&text, Options { feasibility: true });
    let d = c
        .diagnostics
        .iter()
        .find(|d| d.code == Code::FeasibilityUndecided)
        .unwrap_or_else(|| panic!("{:#?}", c.diagnostics));
    assert_eq!(d.severity, Severity::Warning);
    assert!(c.diagnostics.iter().all(|d| d.severity != Severity::Error));
}

/// A ladder of `k` rungs from `s0` to `s{k}`: each through a wet region
/// (1 s) or a dry one (3 s), under `G !wet` and a deadline of 2k s.
fn ladder(k: usize) -> String {
    let mut text =
        String::from("adjacency explicit;\ndynamics d { A = [[0]]; B = [[1]]; u_max = 1; }\n");
    let mut x = 0;
    let mut region = |text: &mut String, name: String, label: &str| {
        *text += &format!("region {name} = box [{x}] .. [{}]{label};\n", x + 1);
        x += 1;
    };
    region(&mut text, "s0".into(), "");
    for i in 0..k {
        region(&mut text, format!("w{i}"), " label wet");
        region(&mut text, format!("y{i}"), "");
        region(&mut text, format!("s{}", i + 1), "");
        text += &format!(
            "transition s{i} -> w{i} : 0.5; transition w{i} -> s{} : 0.5;\n\
             transition s{i} -> y{i} : 1.5; transition y{i} -> s{} : 1.5;\n",
            i + 1,
            i + 1
        );
    }
    text + &format!(
        "agent a {{ dynamics d; start s0; hard: true; soft: G !wet && F <= {} s{k}; }}\n",
        2 * k
    )
}

#[test]
fn an_exact_search_over_budget_offers_the_paper_searchs_plan() {
    // At each rung the paper keeps the label with the lower `dh` (the dry
    // way) and pays for it at the deadline; the exact search keeps both
    // and, even ordered by its bound on the deadline still to miss, makes
    // more labels.
    let m = mission(&ladder(6));
    let agent = &m.agents[0];
    let (wts, _) = Wts::build(&m, &m.dynamics[0]);
    let tahd = Tahd::build(&m, agent);
    let mut product = Product::new(&m, agent, &wts, &tahd);
    let start = product.initial().unwrap();
    let paper = product.plan(&start, 0.5, Search::Paper).unwrap();
    let exact = product.plan(&start, 0.5, Search::Exact).unwrap();
    assert!(
        exact.stats.labels_created > paper.stats.labels_created,
        "exact {:?} paper {:?}",
        exact.stats,
        paper.stats
    );
    // Room for the paper's labels, not for the exact search's.
    product.label_budget = paper.stats.labels_created;
    let d = plan_from_start(&product, 0.5, Search::Exact).unwrap_err();
    assert_eq!(d.code, Code::SearchBudget);
    let help = d.help.unwrap();
    assert!(help.contains("--search paper"), "{help}");
    assert!(help.contains(&format!("{:.6}", paper.dh)), "{help}");
    // The paper search itself fits.
    assert!(plan_from_start(&product, 0.5, Search::Paper).is_ok());
}

#[test]
fn a_plan_longer_than_the_budget_is_refused_before_searching() {
    // Windows no run of 1.25 s steps reaches within 6.7M labels: refused
    // before a label is made, naming the subformula and its time in the
    // language's notation.
    for (hard, soft, open) in [
        ("true", "F[1e307, 1e308] goal", "F[1e307, 1e308] goal"),
        ("G[0, 1e308] !goal", "F goal", "G[0, 1e308] !goal"),
        (
            "true",
            "F[1e9, inf] goal && F[1e7, 1e8] goal",
            "F[1000000000, inf] goal",
        ),
    ] {
        let m = mission(&line(hard, soft));
        let agent = &m.agents[0];
        let (wts, _) = Wts::build(&m, &m.dynamics[0]);
        let tahd = Tahd::build(&m, agent);
        let product = Product::new(&m, agent, &wts, &tahd);
        let start = product.initial().unwrap();
        match product.plan(&start, 0.5, Search::Exact) {
            Err((missionc_compiler::plan::NoPlan::Budget, stats)) => {
                assert_eq!(stats.labels_created, 0, "{hard} / {soft}")
            }
            other => panic!("{hard} / {soft}: {other:?}"),
        }
        let d = plan_from_start(&product, 0.5, Search::Exact).unwrap_err();
        assert_eq!(d.code, Code::SearchBudget);
        assert!(d.message.contains("lasts until at least"), "{}", d.message);
        assert!(d.primary.message.contains(open), "{open}: {:?}", d.primary);
    }
}

#[test]
fn the_early_refusal_never_refuses_a_plan_that_fits() {
    // Lower bounds around a small budget: whenever the search is refused
    // before it starts, the plan a large budget finds is longer than the
    // small budget; whenever a plan fits, it is found.
    let budget = 12;
    for a in [1.0, 5.0, 10.0, 13.75, 15.0, 16.25, 20.0, 40.0] {
        let m = mission(&line("true", &format!("F[{a}, inf] goal")));
        let agent = &m.agents[0];
        let (wts, _) = Wts::build(&m, &m.dynamics[0]);
        let tahd = Tahd::build(&m, agent);
        let mut product = Product::new(&m, agent, &wts, &tahd);
        let start = product.initial().unwrap();
        let full = product.plan(&start, 1.0, Search::Exact).unwrap();
        // The closed form: the plan reaches `g` at its earliest after `a`.
        let end = full.steps.last().unwrap().time;
        assert!((end - earliest_at_goal(a)).abs() < 1e-9, "a = {a}: {end}");
        product.label_budget = budget;
        let refused = product.too_long(&start, budget).is_some();
        match product.plan(&start, 1.0, Search::Exact) {
            Ok(p) => {
                assert!(!refused);
                assert_eq!(p.dh, full.dh);
            }
            Err(_) if refused => assert!(
                full.steps.len() > budget,
                "a = {a}: refused, but a plan of {} steps exists",
                full.steps.len()
            ),
            Err(_) => assert!(full.stats.labels_created > budget, "a = {a}"),
        }
    }
}

#[test]
fn check_says_when_no_plan_fits_plans_budget_either() {
    // G[0, 1e6] needs 800,000 steps of 1.25 s: `plan` may decide it; G[0,
    // 1e12] needs 8e11: it cannot, and the warning says so.
    let near = check_with(
        &line("G[0, 1e6] !goal", "true"),
        Options { feasibility: true },
    );
    let far = check_with(
        &line("G[0, 1e12] !goal", "true"),
        Options { feasibility: true },
    );
    let help = |c: &missionc_compiler::Checked| {
        c.diagnostics
            .iter()
            .find(|d| d.code == Code::FeasibilityUndecided)
            .and_then(|d| d.help.clone())
            .unwrap_or_else(|| panic!("{:#?}", c.diagnostics))
    };
    assert!(
        help(&near).contains("decides it with a larger budget"),
        "{}",
        help(&near)
    );
    assert!(
        help(&far).contains("at least 1000000000000 s"),
        "{}",
        help(&far)
    );
}
