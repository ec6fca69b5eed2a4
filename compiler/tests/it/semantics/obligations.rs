//! The obligations automaton (`missionc_compiler::obligations`) against
//! the definitions: on random nested formulas and random timed runs, a
//! hard formula is accepted (on some choice) exactly when §12.2 says it
//! holds, and a soft one's least `dh` over the automaton's choices is the
//! definition's (`super::distance`), for several `h`.

use super::distance::distance_within;
use super::Phi::{self, *};
use missionc_compiler::ids::{LabelId, Prop};
use missionc_compiler::mitl::{Beta, Part};
use missionc_compiler::obligations::{Formula, Node, NodeId, State};
use proptest::prelude::*;

pub const ATOMS: [&str; 2] = ["p", "q"];

pub fn atom(name: &str) -> Prop {
    Prop::Label(LabelId(
        ATOMS.iter().position(|a| *a == name).unwrap_or(0) as u32
    ))
}

/// Adds `f` (in negation normal form) to `out`.
fn build(f: &Phi, out: &mut Formula) -> NodeId {
    let node = match f {
        True => Node::Beta(Beta::True),
        P(p) => Node::Beta(Beta::Atom(atom(p))),
        Not(g) => match &**g {
            P(p) => Node::Beta(Beta::Not(Box::new(Beta::Atom(atom(p))))),
            _ => Node::Beta(Beta::False),
        },
        And(fs) => Node::And(fs.iter().map(|g| build(g, out)).collect()),
        Or(fs) => Node::Or(fs.iter().map(|g| build(g, out)).collect()),
        F(a, b, g) => Node::F(*a, *b, build(g, out)),
        G(a, b, g) => Node::G(*a, *b, build(g, out)),
        U(a, b, l, r) => {
            let l = build(l, out);
            Node::U(*a, *b, l, build(r, out))
        }
    };
    out.add(node)
}

pub fn formula(fs: &[Phi], part: Part) -> Formula {
    let mut out = Formula::new();
    let roots: Vec<NodeId> = fs.iter().map(|f| build(&f.nnf(false), &mut out)).collect();
    for r in roots {
        out.root(r, part);
    }
    out
}

/// Every `(state, dc, dd)` the automaton can be in after reading `run`
/// (`None`: a state kept more instances than the limit).
fn read(f: &Formula, run: &[(Vec<&str>, f64)]) -> Option<Vec<(State, f64, f64)>> {
    let mut now: Vec<(State, f64, f64)> = Vec::new();
    let mut out = Vec::new();
    for (i, (labels, tau)) in run.iter().enumerate() {
        let holds = |p: Prop| ATOMS.iter().any(|a| labels.contains(a) && atom(a) == p);
        let mut next: Vec<(State, f64, f64)> = Vec::new();
        let from: Vec<(State, f64, f64)> = if i == 0 {
            vec![(State::default(), 0.0, 0.0)]
        } else {
            std::mem::take(&mut now)
        };
        for (s, dc, dd) in from {
            let (c, d) = if i == 0 {
                (0.0, false)
            } else {
                f.step_cost(&s, run[i - 1].1, *tau)
            };
            let (dc, dd) = (dc + c, dd + if d { tau - run[i - 1].1 } else { 0.0 });
            let before = if i == 0 { *tau } else { run[i - 1].1 };
            f.enter(&s, before, i == 0, &holds, *tau, &mut out).ok()?;
            for t in out.drain(..) {
                if !next
                    .iter()
                    .any(|(u, c2, d2)| *u == t && *c2 == dc && *d2 == dd)
                {
                    next.push((t, dc, dd));
                }
            }
        }
        now = next;
    }
    Some(now)
}

/// A formula of depth at most 3 over `p` and `q`, in the mission language's
/// operators (`!` over `U` excepted: refused, §12.1).
pub fn nested() -> impl Strategy<Value = Phi> {
    let literal = prop_oneof![
        Just(P("p")),
        Just(P("q")),
        Just(Not(Box::new(P("p")))),
        Just(Not(Box::new(P("q"))))
    ];
    let window = (
        prop::sample::select(vec![0.0, 0.0, 0.5, 1.0]),
        prop::sample::select(vec![1.0, 1.5, 2.5, f64::INFINITY]),
    );
    literal.prop_recursive(3, 12, 2, move |inner| {
        prop_oneof![
            (window.clone(), inner.clone()).prop_map(|((a, b), f)| F(a, b, Box::new(f))),
            (window.clone(), inner.clone()).prop_map(|((a, b), f)| G(a, b, Box::new(f))),
            (window.clone(), inner.clone(), inner.clone()).prop_map(|((a, b), l, r)| U(
                a,
                b,
                Box::new(l),
                Box::new(r)
            )),
            (inner.clone(), inner.clone()).prop_map(|(l, r)| And(vec![l, r])),
            (inner.clone(), inner.clone()).prop_map(|(l, r)| Or(vec![l, r])),
            inner.clone().prop_map(|f| match f {
                U(..) => f,
                f => Not(Box::new(f)),
            }),
        ]
    })
}

/// Whether some entry of `run` is at exactly a bound of a window measured
/// from another entry (where a violation has no length, §12.4 (b)).
pub fn touches_a_bound(f: &Phi, run: &[(Vec<&str>, f64)]) -> bool {
    fn bounds(f: &Phi, out: &mut Vec<f64>) {
        match f {
            F(a, b, g) | G(a, b, g) => {
                out.extend([*a, *b]);
                bounds(g, out);
            }
            U(a, b, l, r) => {
                out.extend([*a, *b]);
                bounds(l, out);
                bounds(r, out);
            }
            Not(g) => bounds(g, out),
            And(fs) | Or(fs) => fs.iter().for_each(|g| bounds(g, out)),
            _ => {}
        }
    }
    let mut bs = Vec::new();
    bounds(f, &mut bs);
    run.iter().any(|(_, ti)| {
        run.iter().any(|(_, tj)| {
            bs.iter()
                .any(|b| b.is_finite() && (tj - ti - b).abs() < 1e-9)
        })
    })
}

fn run() -> impl Strategy<Value = Vec<(Vec<&'static str>, f64)>> {
    super::timed_run(vec![0.5, 0.75, 1.0, 1.5])
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1500, ..ProptestConfig::default() })]

    #[test]
    fn a_hard_formula_is_accepted_exactly_when_it_holds(
        fs in prop::collection::vec(nested(), 1..3),
        run in run(),
    ) {
        let f = formula(&fs, Part::Hard);
        let Some(states) = read(&f, &run) else { return Ok(()) };
        let accepted = states.iter().any(|(s, _, _)| f.accepting(s));
        let holds = fs.iter().all(|g| g.holds(&run, 0));
        prop_assert_eq!(accepted, holds, "{:?} on {:?}", fs.iter().map(Phi::text).collect::<Vec<_>>(), run);
        // A hard run costs nothing.
        prop_assert!(states.iter().all(|(_, dc, dd)| *dc == 0.0 && *dd == 0.0));
    }

    #[test]
    fn a_soft_formulas_least_distance_is_the_definitions(
        fs in prop::collection::vec(nested(), 1..3),
        run in run(),
        h in prop::sample::select(vec![0.0, 0.3, 0.5, 1.0]),
    ) {
        let f = formula(&fs, Part::Soft);
        let Some(states) = read(&f, &run) else { return Ok(()) };
        let got = states
            .iter()
            .filter(|(s, _, _)| f.accepting(s))
            .map(|(_, dc, dd)| h * dc + (1.0 - h) * dd)
            .min_by(f64::total_cmp);
        let Ok(want) = distance_within(&fs, &run, h) else { return Ok(()) };
        let want = want.map(|x| x.0);
        match (got, want) {
            (Some(g), Some(w)) => prop_assert!((g - w).abs() < 1e-9,
                "{:?} on {:?}: automaton {} vs definition {}", fs.iter().map(Phi::text).collect::<Vec<_>>(), run, g, w),
            (g, w) => prop_assert!(g.is_none() && w.is_none(),
                "{:?} on {:?}: automaton {:?} vs definition {:?}", fs.iter().map(Phi::text).collect::<Vec<_>>(), run, g, w),
        }
    }
}

#[test]
fn the_examples_of_section_12_read_as_written() {
    // Hard: an ordered task (p within 2, then q within 1 of it).
    let task = F(
        0.0,
        2.0,
        Box::new(And(vec![P("p"), F(0.0, 1.0, Box::new(P("q")))])),
    );
    let f = formula(std::slice::from_ref(&task), Part::Hard);
    let ok: Vec<(Vec<&str>, f64)> = vec![(vec![], 0.0), (vec!["p"], 1.5), (vec!["q"], 2.5)];
    let late: Vec<(Vec<&str>, f64)> = vec![(vec![], 0.0), (vec!["p"], 1.5), (vec!["q"], 3.0)];
    let accepts = |run: &[(Vec<&str>, f64)]| {
        read(&f, run).is_some_and(|v| v.iter().any(|(s, _, _)| f.accepting(s)))
    };
    assert!(accepts(&ok) && !accepts(&late) && !accepts(&ok[..2]));
    // A stay: the window must be observed to its end.
    let stay = F(
        0.0,
        f64::INFINITY,
        Box::new(And(vec![P("p"), G(0.0, 1.0, Box::new(P("p")))])),
    );
    let f = formula(std::slice::from_ref(&stay), Part::Hard);
    let stops: Vec<(Vec<&str>, f64)> = vec![(vec![], 0.0), (vec!["p"], 1.0)];
    let stays: Vec<(Vec<&str>, f64)> = vec![(vec![], 0.0), (vec!["p"], 1.0), (vec![], 2.5)];
    let accepts = |run: &[(Vec<&str>, f64)]| {
        read(&f, run).is_some_and(|v| v.iter().any(|(s, _, _)| f.accepting(s)))
    };
    assert!(!accepts(&stops) && accepts(&stays));
}
