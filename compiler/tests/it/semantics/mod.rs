//! The meaning of a specification against an evaluator of it that shares
//! no code with the monitors, the automaton or the search: formulas of its
//! own type, satisfaction by the pointwise semantics of SEMANTICS.md §2
//! (eq. (1) of the paper, times in the interval, the strict `k < j` of
//! `U`) at any depth, and the costs of §4 in closed form, subformula by
//! subformula. On tiny random systems the exact search's plan must be the
//! cheapest run this evaluator accepts (up to a length), its reported
//! `dc`/`dd` the evaluator's, and a plan must exist exactly when a run does.
//!
//! The hard part is evaluated at every depth (the reference nested
//! specifications will be held to); the costs are those of the flat
//! fragment, the one the planner takes today.

use missionc_compiler::model::{CheckedMission, RegionId};
use missionc_compiler::plan::{Product, Search};
use missionc_compiler::tahd::Tahd;
use missionc_compiler::wts::Wts;
use missionc_compiler::{check_with, Options};
use proptest::prelude::*;

mod distance;
mod lasso;
mod obligations;
mod product;
mod run;
mod search;
mod uppaal;

/// A formula, written independently of the compiler's.
#[derive(Clone, Debug)]
enum Phi {
    True,
    P(&'static str),
    Not(Box<Phi>),
    And(Vec<Phi>),
    Or(Vec<Phi>),
    F(f64, f64, Box<Phi>),
    G(f64, f64, Box<Phi>),
    U(f64, f64, Box<Phi>, Box<Phi>),
}

use Phi::*;

fn bound(b: f64) -> String {
    if b.is_infinite() {
        "inf".into()
    } else {
        b.to_string()
    }
}

impl Phi {
    /// The formula in the mission language.
    fn text(&self) -> String {
        let iv = |a: f64, b: f64| {
            if a == 0.0 && b.is_infinite() {
                String::new()
            } else {
                format!("[{a}, {}] ", bound(b))
            }
        };
        match self {
            True => "true".into(),
            P(p) => (*p).into(),
            Not(f) => format!("!({})", f.text()),
            And(fs) => fs
                .iter()
                .map(|f| format!("({})", f.text()))
                .collect::<Vec<_>>()
                .join(" && "),
            Or(fs) => fs
                .iter()
                .map(|f| format!("({})", f.text()))
                .collect::<Vec<_>>()
                .join(" || "),
            F(a, b, f) => format!("F{}({})", iv(*a, *b), f.text()),
            G(a, b, f) => format!("G{}({})", iv(*a, *b), f.text()),
            U(a, b, l, r) => format!("({}) U{}({})", l.text(), iv(*a, *b), r.text()),
        }
    }

    /// The negation normal form (§12.1): `!` only on propositions, by De
    /// Morgan and `!F_I = G_I !`, `!G_I = F_I !` (`!` over `U` is refused,
    /// and never generated here).
    fn nnf(&self, neg: bool) -> Phi {
        let b = |f: &Phi, n: bool| Box::new(f.nnf(n));
        match (self, neg) {
            (True, false) => True,
            (True, true) => Not(Box::new(True)),
            (P(p), false) => P(p),
            (P(p), true) => Not(Box::new(P(p))),
            (Not(f), n) => f.nnf(!n),
            (And(fs), false) | (Or(fs), true) => And(fs.iter().map(|f| f.nnf(neg)).collect()),
            (Or(fs), false) | (And(fs), true) => Or(fs.iter().map(|f| f.nnf(neg)).collect()),
            (F(a, bb, f), false) | (G(a, bb, f), true) => F(*a, *bb, b(f, neg)),
            (G(a, bb, f), false) | (F(a, bb, f), true) => G(*a, *bb, b(f, neg)),
            (U(a, bb, l, r), _) => U(*a, *bb, b(l, false), b(r, false)),
        }
    }

    /// `(r, i) ⊨ φ` on the finite timed run `run` (region labels and entry
    /// times): §12.2 on the negation normal form, eq. (1) with a bounded
    /// `G` holding only once the run has gone past its window.
    fn holds(&self, run: &[(Vec<&str>, f64)], i: usize) -> bool {
        self.nnf(false).holds_nnf(run, i)
    }

    fn holds_nnf(&self, run: &[(Vec<&str>, f64)], i: usize) -> bool {
        let t0 = run[i].1;
        let within = |j: usize, a: f64, b: f64| {
            let d = run[j].1 - t0;
            d >= a && d <= b
        };
        match self {
            True => true,
            P(p) => run[i].0.contains(p),
            // In normal form `!` stands on a proposition only.
            Not(f) => !f.holds_nnf(run, i),
            And(fs) => fs.iter().all(|f| f.holds_nnf(run, i)),
            Or(fs) => fs.iter().any(|f| f.holds_nnf(run, i)),
            F(a, b, f) => (i..run.len()).any(|j| within(j, *a, *b) && f.holds_nnf(run, j)),
            G(a, b, f) => {
                let closed = b.is_infinite() || run.last().is_some_and(|l| l.1 - t0 > *b);
                closed && (i..run.len()).all(|j| !within(j, *a, *b) || f.holds_nnf(run, j))
            }
            U(a, b, l, r) => (i..run.len()).any(|j| {
                within(j, *a, *b) && r.holds_nnf(run, j) && (i..j).all(|k| l.holds_nnf(run, k))
            }),
        }
    }
}

/// A soft subformula's costs on `run` and whether the run may end there
/// (§3's accepting, §4's costs), in closed form: `(dc, dd-steps, ok)`,
/// where dd-steps marks the steps in which a non-temporally-bounded part
/// is violated (the agent's `dd` charges a step once however many are).
fn soft_cost(phi: &Phi, run: &[(Vec<&str>, f64)]) -> (f64, Vec<bool>, bool) {
    let n = run.len();
    let holds = |f: &Phi, j: usize| f.holds(run, j);
    let mut steps = vec![false; n.saturating_sub(1)];
    match phi {
        // A deadline: charged from `b` until first met at or after `a`
        // (late satisfaction stops the overrun); must be met to end.
        F(a, b, f) => {
            let met = (0..n).find(|&j| run[j].1 >= *a && holds(f, j));
            let dc = match met {
                Some(j) if b.is_finite() => (run[j].1 - b).max(0.0),
                _ => 0.0,
            };
            (dc, steps, met.is_some())
        }
        G(a, b, f) if b.is_finite() => {
            // A step leaving a region entered inside the window where `f`
            // fails is charged for its part inside the window.
            let mut dc = 0.0;
            for j in 0..n.saturating_sub(1) {
                let t = run[j].1;
                if t >= *a && t <= *b && !holds(f, j) {
                    dc += (run[j + 1].1.min(*b) - t).max(0.0);
                }
            }
            (dc, steps, run[n - 1].1 > *b)
        }
        G(a, _, f) => {
            for (j, s) in steps.iter_mut().enumerate() {
                *s = run[j].1 >= *a && !holds(f, j);
            }
            let last = n - 1;
            (0.0, steps, run[last].1 < *a || holds(f, last))
        }
        U(a, b, l, r) => {
            let met = (0..n).find(|&j| run[j].1 >= *a && holds(r, j));
            let end = met.unwrap_or(n);
            for (j, s) in steps.iter_mut().enumerate() {
                *s = j < end && !holds(l, j);
            }
            let dc = match met {
                Some(j) if b.is_finite() => (run[j].1 - b).max(0.0),
                _ => 0.0,
            };
            (dc, steps, met.is_some())
        }
        _ => (0.0, steps, true),
    }
}

/// The agent's cost of `run` and whether it is a plan: hard part holds,
/// every soft subformula may end there.
fn evaluate(hard: &Phi, soft: &[Phi], run: &[(Vec<&str>, f64)]) -> Option<(f64, f64)> {
    if !hard.holds(run, 0) {
        return None;
    }
    let (mut dc, mut dd_steps) = (0.0, vec![false; run.len().saturating_sub(1)]);
    for s in soft {
        let (c, steps, ok) = soft_cost(s, run);
        if !ok {
            return None;
        }
        dc += c;
        for (d, s) in dd_steps.iter_mut().zip(steps) {
            *d |= s;
        }
    }
    let dd = dd_steps
        .iter()
        .enumerate()
        .filter(|(_, &v)| v)
        .map(|(j, _)| run[j + 1].1 - run[j].1)
        .sum();
    Some((dc, dd))
}

const NAMES: [&str; 4] = ["s", "a", "b", "c"];

/// A 1-D mission with explicit transitions only (as `plan.rs`'s).
fn mission(
    labels: &[Vec<&'static str>],
    edges: &[(usize, usize, f64)],
    hard: &Phi,
    soft: &[Phi],
) -> Option<CheckedMission> {
    checked(&mission_text(labels, edges, hard, soft)).mission
}

/// The text of [`mission`].
fn mission_text(
    labels: &[Vec<&'static str>],
    edges: &[(usize, usize, f64)],
    hard: &Phi,
    soft: &[Phi],
) -> String {
    let mut text =
        String::from("adjacency explicit;\ndynamics d { A = [[0]]; B = [[1]]; u_max = 1; }\n");
    for (i, l) in labels.iter().enumerate() {
        let l = if l.is_empty() {
            String::new()
        } else {
            format!(" label {}", l.join(", "))
        };
        text.push_str(&format!(
            "region {} = box [{i}] .. [{}]{l};\n",
            NAMES[i],
            i + 1
        ));
    }
    for (a, b, d) in edges {
        text.push_str(&format!(
            "transition {} -> {} : {d};\n",
            NAMES[*a], NAMES[*b]
        ));
    }
    let soft = if soft.is_empty() {
        "true".to_string()
    } else {
        soft.iter()
            .map(|s| format!("({})", s.text()))
            .collect::<Vec<_>>()
            .join(" && ")
    };
    text.push_str(&format!(
        "agent x {{ dynamics d; start s; hard: {}; soft: {soft}; }}\n",
        hard.text()
    ));
    text
}

/// [`mission`]'s text checked (without feasibility).
fn checked(text: &str) -> missionc_compiler::Checked {
    check_with(text, Options { feasibility: false })
}

/// Every run of the WTS from the start with at most `max_len` positions.
fn runs(m: &CheckedMission, wts: &Wts, max_len: usize) -> Vec<Vec<(usize, f64)>> {
    runs_from(wts, m.agents[0].start.0 as usize, 0.0, max_len)
}

/// Every run of the WTS from region `r` entered at `t` with at most
/// `max_len` positions.
fn runs_from(wts: &Wts, r: usize, t: f64, max_len: usize) -> Vec<Vec<(usize, f64)>> {
    let mut out = Vec::new();
    let mut stack = vec![vec![(r, t)]];
    while let Some(run) = stack.pop() {
        if run.len() < max_len {
            let &(r, t) = run.last().unwrap_or(&(0, 0.0));
            for tr in wts.outgoing(RegionId(r as u32)) {
                let mut next = run.clone();
                next.push((tr.to.0 as usize, t + tr.duration));
                stack.push(next);
            }
        }
        out.push(run);
    }
    out
}

/// A part's conjuncts as the checker reads them (§2): each formula in
/// negation normal form, `&&` split at its top, duplicates removed.
fn conjuncts(fs: &[Phi]) -> Vec<Phi> {
    fn split(f: Phi, out: &mut Vec<Phi>) {
        match f {
            And(fs) => fs.into_iter().for_each(|g| split(g, out)),
            f => {
                if !out.iter().any(|k| k.text() == f.text()) {
                    out.push(f);
                }
            }
        }
    }
    let mut out = Vec::new();
    for f in fs {
        split(f.nnf(false), &mut out);
    }
    out
}

fn labelled<'a>(run: &[(usize, f64)], labels: &'a [Vec<&'static str>]) -> Vec<(Vec<&'a str>, f64)> {
    run.iter().map(|&(r, t)| (labels[r].clone(), t)).collect()
}

fn literal() -> impl Strategy<Value = Phi> {
    prop_oneof![Just(P("p")), Just(P("q")), Just(Not(Box::new(P("p"))))]
}

fn window() -> impl Strategy<Value = (f64, f64)> {
    (
        prop::sample::select(vec![0.0, 0.5, 1.0]),
        prop::sample::select(vec![1.0, 2.0, 3.0]),
    )
}

/// A subformula of the flat fragment (§2's table).
fn flat() -> impl Strategy<Value = Phi> {
    prop_oneof![
        (window(), literal()).prop_map(|((a, b), f)| F(a, b, Box::new(f))),
        (window(), literal()).prop_map(|((a, b), f)| G(a, b, Box::new(f))),
        literal().prop_map(|f| G(0.0, f64::INFINITY, Box::new(f))),
        literal().prop_map(|f| F(0.0, f64::INFINITY, Box::new(f))),
        (window(), literal(), literal()).prop_map(|((a, b), l, r)| U(
            a,
            b,
            Box::new(l),
            Box::new(r)
        )),
    ]
}

/// Each region's labels (`p`, `q`) and durations: 4 regions, both
/// propositions declared (each by a region that carries it), at least one
/// transition, no self-loop, one transition per ordered pair.
#[allow(clippy::type_complexity)]
fn system() -> impl Strategy<Value = (Vec<Vec<&'static str>>, Vec<(usize, usize, f64)>)> {
    (
        prop::collection::vec((any::<bool>(), any::<bool>()), 4),
        prop::collection::vec(
            (
                0usize..4,
                0usize..4,
                prop::sample::select(vec![0.5, 1.0, 1.5]),
            ),
            3..9,
        ),
    )
        .prop_map(|(labels, edges)| {
            let labels: Vec<Vec<&'static str>> = labels
                .iter()
                .map(|(p, q)| {
                    [(*p, "p"), (*q, "q")]
                        .iter()
                        .filter(|x| x.0)
                        .map(|x| x.1)
                        .collect()
                })
                .collect();
            let mut edges: Vec<(usize, usize, f64)> =
                edges.into_iter().filter(|(a, b, _)| a != b).collect();
            edges.sort_by_key(|x| (x.0, x.1));
            edges.dedup_by(|x, y| x.0 == y.0 && x.1 == y.1);
            (labels, edges)
        })
        .prop_filter("p and q declared, a transition", |(labels, edges)| {
            labels.iter().any(|l| l.contains(&"p"))
                && labels.iter().any(|l| l.contains(&"q"))
                && !edges.is_empty()
        })
}

/// A timed run of 1 to 6 entries with random labels over `p`, `q` and
/// steps drawn from `steps`.
fn timed_run(steps: Vec<f64>) -> impl Strategy<Value = Vec<(Vec<&'static str>, f64)>> {
    prop::collection::vec(
        (any::<bool>(), any::<bool>(), prop::sample::select(steps)),
        1..7,
    )
    .prop_map(|v| {
        let mut t = 0.0;
        v.into_iter()
            .enumerate()
            .map(|(i, (p, q, d))| {
                if i > 0 {
                    t += d;
                }
                let l = [(p, "p"), (q, "q")]
                    .iter()
                    .filter(|x| x.0)
                    .map(|x| x.1)
                    .collect();
                (l, t)
            })
            .collect()
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn the_exact_plan_is_the_cheapest_run_eq_1_accepts(
        (labels, edges) in system(),
        hard in prop::option::of(flat()),
        soft in prop::collection::vec(flat(), 1..4),
        h in prop::sample::select(vec![0.0, 0.3, 1.0]),
    ) {
        let hard = hard.unwrap_or(True);
        // A mission the checker refuses (a hard part false at the start,
        // a soft one that can never be met) is not a planning question.
        let Some(m) = mission(&labels, &edges, &hard, &soft) else { return Ok(()) };
        let a = &m.agents[0];
        let (wts, _) = Wts::build(&m, &m.dynamics[0]);
        let tahd = Tahd::build(&m, a);
        let product = Product::new(&m, a, &wts, &tahd);
        let Some(start) = product.initial() else { return Ok(()) };
        // A part is its conjuncts with duplicates removed (§2).
        let mut kept: Vec<Phi> = Vec::new();
        for s in &soft {
            if !kept.iter().any(|k| k.text() == s.text()) {
                kept.push(s.clone());
            }
        }
        let max_len = 7;
        let mut best: Option<f64> = None;
        for run in runs(&m, &wts, max_len) {
            if let Some((dc, dd)) = evaluate(&hard, &kept, &labelled(&run, &labels)) {
                let dh = h * dc + (1.0 - h) * dd;
                best = Some(best.map_or(dh, |b: f64| b.min(dh)));
            }
        }
        let exact = product.plan(&start, h, Search::Exact);
        match (&exact, best) {
            (Ok(p), Some(b)) => {
                prop_assert!(p.dh <= b + 1e-9, "exact {} worse than a run eq. (1) accepts at {}", p.dh, b);
                if p.steps.len() <= max_len {
                    prop_assert!((p.dh - b).abs() <= 1e-9, "exact {} vs the cheapest accepted run {}", p.dh, b);
                }
            }
            (Ok(p), None) => prop_assert!(p.steps.len() > max_len, "a plan of {} steps, but no run is accepted", p.steps.len()),
            (Err(d), Some(b)) => prop_assert!(false, "a run at {} is accepted, but no plan: {:?}", b, d.0),
            (Err(_), None) => {}
        }
        if let Ok(p) = &exact {
            // The plan itself, evaluated: accepted, at its reported costs.
            let run: Vec<(usize, f64)> = p.steps.iter().map(|s| (s.state.region.0 as usize, s.time)).collect();
            let got = evaluate(&hard, &kept, &labelled(&run, &labels));
            prop_assert!(got.is_some(), "the plan {:?} is not accepted by eq. (1)", run);
            let (dc, dd) = got.unwrap_or_default();
            prop_assert!((dc - p.dc).abs() < 1e-9 && (dd - p.dd).abs() < 1e-9,
                "plan {:?}: reported dc {} dd {}, eq. (1) gives {} {}", run, p.dc, p.dd, dc, dd);
        }
    }
}

#[test]
fn the_evaluator_reads_nested_formulas_as_eq_1_says() {
    // A run: s(0) a(1) b(2.5) c(3) with p at a and c, q at b.
    let run: Vec<(Vec<&str>, f64)> = vec![
        (vec![], 0.0),
        (vec!["p"], 1.0),
        (vec!["q"], 2.5),
        (vec!["p"], 3.0),
    ];
    let p = || Box::new(P("p"));
    let q = || Box::new(P("q"));
    // An ordered task: p within 1, then q within 2 of it.
    assert!(F(0.0, 1.0, Box::new(And(vec![P("p"), F(0.0, 2.0, q())]))).holds(&run, 0));
    assert!(!F(0.0, 1.0, Box::new(And(vec![P("p"), F(0.0, 1.0, q())]))).holds(&run, 0));
    // Response: whenever p, q or p again within 2 (at a: q at 2.5; at c:
    // the run ends, so F fails there: a finite run has no future).
    let response = G(
        0.0,
        f64::INFINITY,
        Box::new(Not(Box::new(And(vec![
            P("p"),
            Not(Box::new(F(0.0, 2.0, q()))),
        ])))),
    );
    assert!(!response.holds(&run, 0));
    assert!(response.holds(&run[..3], 0));
    // A bounded G nested in F: observed to its end (the run goes past it).
    assert!(F(0.0, 3.0, Box::new(G(0.0, 1.0, Box::new(Not(q()))))).holds(&run, 0));
    assert!(!F(0.0, 3.0, Box::new(G(0.0, 1.0, Box::new(Not(p()))))).holds(&run, 0));
    // Until with the strict k < j: ¬q until q, q itself need not hold ¬q.
    assert!(U(0.0, 3.0, Box::new(Not(q())), q()).holds(&run, 0));
    assert!(!U(0.0, 3.0, Box::new(Not(p())), q()).holds(&run, 0));
}
