#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! The TAhd (SEMANTICS.md §3): edge cases by hand, a catalogue of snapshots
//! covering every form, and a property test against a direct evaluation of
//! the semantics over timed words.

use missionc_compiler::emit::{tahd_dot, tahd_edges, tahd_text};
use missionc_compiler::mitl::location_bound;
use missionc_compiler::model::{CheckedMission, Prop, RegionId};
use missionc_compiler::tahd::{Eval, LocationId, Step, Tahd};
use missionc_compiler::{check_with, Options};
use proptest::prelude::*;

/// Eight regions `r0 … r7` on a line; label `p` holds where bit 0 of the
/// index is set, `q` bit 1, `r` bit 2. The agent starts in `r0` (no label).
fn mission(hard: &str, soft: &str) -> Option<CheckedMission> {
    let mut text = String::from("dynamics d { A = [[0]]; B = [[1]]; u_max = 1; }\n");
    for i in 0..8 {
        text.push_str(&format!("region r{i} = box [{i}] .. [{}];\n", i + 1));
    }
    for (bit, name) in ["p", "q", "r"].iter().enumerate() {
        let members: Vec<String> = (0..8)
            .filter(|i| i & (1 << bit) != 0)
            .map(|i| format!("r{i}"))
            .collect();
        text.push_str(&format!("label {name} = {};\n", members.join(", ")));
    }
    text.push_str(&format!(
        "agent x {{ dynamics d; start r0; hard: {hard}; soft: {soft}; }}\n"
    ));
    // The automaton does not depend on whether a plan exists.
    let c = check_with(&text, Options { feasibility: false });
    c.mission
}

fn tahd(hard: &str, soft: &str) -> (CheckedMission, Tahd) {
    let m = mission(hard, soft).unwrap_or_else(|| panic!("rejected: hard {hard} soft {soft}"));
    let t = Tahd::build(&m, &m.agents[0]);
    (m, t)
}

/// Reads region `i` at time `tau`.
fn read(m: &CheckedMission, t: &Tahd, l: LocationId, i: u32, tau: f64) -> Step {
    t.step(l, &|p: Prop| m.holds(p, RegionId(i)), tau)
}

fn to(s: Step) -> LocationId {
    match s {
        Step::To(l) => l,
        other => panic!("expected a location, got {other:?}"),
    }
}

// Region indices: 0 none, 1 p, 2 q, 3 p q, 4 r, 5 p r …
const NONE: u32 = 0;
const P: u32 = 1;
const Q: u32 = 2;

#[test]
fn deadline_exactly_at_an_observation_time() {
    let (m, t) = tahd("true", "F <= 0.3 p");
    let l0 = to(read(&m, &t, t.initial(), NONE, 0.0));
    // 0.1 + 0.2 is 0.30000000000000004: within 1e-9 of the deadline, met.
    let l = to(read(&m, &t, l0, P, 0.1 + 0.2));
    assert_eq!(t.eval(l), [Eval::Sat]);
    assert!(t.accepting(l));
    // Just after the deadline: late, satisfied late (soft).
    let late = to(read(&m, &t, l0, NONE, 0.3 + 1e-6));
    assert_eq!(t.eval(late), [Eval::Vio]);
    assert_eq!(t.dc(late), 1);
    assert_eq!(t.eval(to(read(&m, &t, late, P, 0.5))), [Eval::Sat]);
    // Hard: the same late observation is a violation, and a late target too.
    let (m, t) = tahd("F <= 0.3 p", "true");
    let l0 = to(read(&m, &t, t.initial(), NONE, 0.0));
    assert_eq!(t.eval(to(read(&m, &t, l0, P, 0.3))), [Eval::Sat]);
    assert_eq!(read(&m, &t, l0, NONE, 0.31), Step::Hard(0));
    assert_eq!(read(&m, &t, l0, P, 0.31), Step::Hard(0));
}

#[test]
fn target_observed_at_time_zero_and_before_the_window() {
    let (m, t) = tahd("true", "F <= 1 p && F[0.5, 1] q");
    // r3 has p and q: at time 0 the first is met, the second is too early.
    let l = to(read(&m, &t, t.initial(), 3, 0.0));
    assert_eq!(t.eval(l), [Eval::Sat, Eval::Unc]);
    let l = to(read(&m, &t, l, Q, 0.4));
    assert_eq!(
        t.eval(l),
        [Eval::Sat, Eval::Unc],
        "q before a = 0.5 does not count"
    );
    let l = to(read(&m, &t, l, Q, 0.5));
    assert_eq!(t.eval(l), [Eval::Sat, Eval::Sat]);
    assert!(t.accepting(l));
    // Two clocks for the bounded F with a > 0, one for the other.
    assert_eq!(t.monitors[0].clocks(), ["x0"]);
    assert_eq!(t.monitors[1].clocks(), ["x1", "y1"]);
}

#[test]
fn soft_always_recovers_and_is_violated_again() {
    let (m, t) = tahd("true", "G !p");
    let l = to(read(&m, &t, t.initial(), NONE, 0.0));
    assert_eq!(
        (t.eval(l), t.dd(l), t.accepting(l)),
        (&[Eval::Unc][..], 0, true)
    );
    let v = to(read(&m, &t, l, P, 0.1));
    assert_eq!(
        (t.eval(v), t.dd(v), t.accepting(v)),
        (&[Eval::Vio][..], 1, false)
    );
    let back = to(read(&m, &t, v, NONE, 0.2));
    assert_eq!((t.eval(back), t.dd(back)), (&[Eval::Unc][..], 0));
    let again = to(read(&m, &t, back, P, 0.3));
    assert_eq!(again, v, "the second violation is the same location");
    // Bounded: a violation inside the window costs dc, and closing the window wins over recovery.
    let (m, t) = tahd("true", "G[0, 1] !p");
    let v = to(read(
        &m,
        &t,
        to(read(&m, &t, t.initial(), NONE, 0.0)),
        P,
        0.5,
    ));
    assert_eq!((t.eval(v), t.dc(v), t.dd(v)), (&[Eval::Vio][..], 1, 0));
    assert_eq!(t.eval(to(read(&m, &t, v, P, 1.5))), [Eval::Sat]);
}

#[test]
fn until_parts_are_charged_separately() {
    let (m, t) = tahd("true", "!p U <= 1 q");
    let l0 = to(read(&m, &t, t.initial(), NONE, 0.0));
    let b1 = to(read(&m, &t, l0, P, 0.2));
    assert_eq!((t.eval(b1), t.dc(b1), t.dd(b1)), (&[Eval::VioB1][..], 0, 1));
    let both = to(read(&m, &t, b1, P, 1.2));
    assert_eq!(
        (t.eval(both), t.dc(both), t.dd(both)),
        (&[Eval::VioBoth][..], 1, 1)
    );
    let dl = to(read(&m, &t, both, NONE, 1.3));
    assert_eq!(
        (t.eval(dl), t.dc(dl), t.dd(dl)),
        (&[Eval::VioDeadline][..], 1, 0)
    );
    assert_eq!(t.eval(to(read(&m, &t, dl, Q, 1.4))), [Eval::Sat]);
    // Hard: leaving β1 before β2 is a violation.
    let (m, t) = tahd("!p U <= 1 q", "true");
    let l0 = to(read(&m, &t, t.initial(), NONE, 0.0));
    assert_eq!(read(&m, &t, l0, P, 0.2), Step::Hard(0));
    assert_eq!(t.eval(to(read(&m, &t, l0, Q, 0.2))), [Eval::Sat]);
}

#[test]
fn initial_location_and_hard_locations() {
    let (_, t) = tahd("G !p && F <= 1 q", "F r");
    assert_eq!(t.eval(t.initial()), [Eval::Unc, Eval::Unc, Eval::Unc]);
    for l in (0..t.len()).map(|i| LocationId(i as u32)) {
        let e = t.eval(l);
        assert_ne!(e[0], Eval::Vio, "hard subformulas have no vio");
        assert_ne!(e[1], Eval::Vio);
        assert_eq!(t.dc(l), 0, "only soft subformulas cost");
    }
    // G !p hard: never sat (type II); F <= 1 q hard: unc or sat; F r: unc or sat.
    assert_eq!(t.len(), 4);
    assert!(t.len() as u64 <= location_bound(t.monitors.iter().map(|m| &m.sub)));
}

fn snapshot(name: &str, hard: &str, soft: &str) {
    let (_, t) = tahd(hard, soft);
    let edges = tahd_edges(&t, 10_000).unwrap();
    insta::assert_snapshot!(format!("tahd_{name}"), tahd_text(&t, &edges));
    insta::assert_snapshot!(format!("tahd_{name}_dot"), tahd_dot(&t, &edges));
}

#[test]
fn catalogue_of_single_subformulas() {
    for (part, hard, soft) in [("hard", true, false), ("soft", false, true)] {
        let forms = [
            ("f_bounded", "F <= 1 p"),
            ("f_window", "F[0.5, 1] p"),
            ("f_unbounded", "F p"),
            ("f_late_start", "F[0.5, inf] p"),
            ("g_bounded", "G <= 1 !p"),
            ("g_window", "G[0.5, 1] !p"),
            ("g_unbounded", "G !p"),
            ("g_late_start", "G[0.5, inf] !p"),
            ("u_bounded", "!p U <= 1 q"),
            ("u_window", "!p U[0.5, 1] q"),
            ("u_unbounded", "!p U q"),
            ("initial", "!p"),
        ];
        for (name, f) in forms {
            let (h, s) = (if hard { f } else { "true" }, if soft { f } else { "true" });
            snapshot(&format!("{part}_{name}"), h, s);
        }
    }
}

#[test]
fn catalogue_of_two_subformulas() {
    snapshot("soft_two_deadlines", "true", "F <= 0.5 p && F <= 1 q");
    snapshot("hard_g_soft_f_shared_atom", "G !p", "F <= 1 q && F <= 1 p");
    snapshot("soft_g_and_u", "true", "G !r && !p U <= 1 q");
    snapshot("hard_u_soft_g_window", "!p U <= 1 q", "G[0.5, 1] !r");
}

// ---------------------------------------------------------------------------
// Property test: the TAhd against a direct evaluation of the semantics.

/// A subformula as the test generates it.
#[derive(Clone, Debug)]
enum Spec {
    F(f64, f64, Lit),
    G(f64, f64, Lit),
    U(f64, f64, Lit, Lit),
    Init(Lit),
}

/// A propositional formula: a literal or a small conjunction/disjunction.
#[derive(Clone, Copy, Debug)]
enum Lit {
    Pos(usize),
    Neg(usize),
    And(usize, usize),
    OrNot(usize, usize),
}

const ATOMS: [&str; 3] = ["p", "q", "r"];

impl Lit {
    fn text(self) -> String {
        match self {
            Lit::Pos(i) => ATOMS[i].into(),
            Lit::Neg(i) => format!("!{}", ATOMS[i]),
            Lit::And(i, j) => format!("({} && {})", ATOMS[i], ATOMS[j]),
            Lit::OrNot(i, j) => format!("({} || !{})", ATOMS[i], ATOMS[j]),
        }
    }
    /// Truth in region `reg` (bit i = atom i).
    fn holds(self, reg: u32) -> bool {
        let a = |i: usize| reg & (1 << i) != 0;
        match self {
            Lit::Pos(i) => a(i),
            Lit::Neg(i) => !a(i),
            Lit::And(i, j) => a(i) && a(j),
            Lit::OrNot(i, j) => a(i) || !a(j),
        }
    }
}

fn interval(a: f64, b: f64) -> String {
    let b = if b.is_finite() {
        format!("{b}")
    } else {
        "inf".into()
    };
    format!("[{a}, {b}]")
}

impl Spec {
    fn text(&self) -> String {
        match self {
            Spec::F(a, b, l) => format!("F{} {}", interval(*a, *b), l.text()),
            Spec::G(a, b, l) => format!("G{} {}", interval(*a, *b), l.text()),
            Spec::U(a, b, l1, l2) => format!("{} U{} {}", l1.text(), interval(*a, *b), l2.text()),
            Spec::Init(l) => l.text(),
        }
    }
}

const EPS: f64 = 1e-9;

/// What the semantics says of a subformula after the observations
/// `word[..=j]`, written from §2 (pointwise, times in the interval) and §3's
/// soft rules, without any automaton: `None` means the hard subformula is
/// violated by this prefix.
fn direct(s: &Spec, hard: bool, word: &[(u32, f64)]) -> Option<Eval> {
    let (_, tau) = *word.last().unwrap();
    let in_window = |t: f64, a: f64, b: f64| t >= a - EPS && t <= b + EPS;
    match s {
        Spec::Init(l) => {
            if l.holds(word[0].0) {
                Some(Eval::Sat)
            } else if hard {
                None
            } else {
                Some(Eval::Vio)
            }
        }
        Spec::F(a, b, l) => {
            if hard {
                let sat = word
                    .iter()
                    .any(|&(r, t)| in_window(t, *a, *b) && l.holds(r));
                // Satisfied by the first witness; violated by the first observation after b without one.
                let first_late = word.iter().position(|&(_, t)| t > b + EPS);
                let first_sat = word
                    .iter()
                    .position(|&(r, t)| in_window(t, *a, *b) && l.holds(r));
                match (first_sat, first_late) {
                    (Some(k), Some(v)) if v < k => None,
                    (Some(_), _) => Some(Eval::Sat),
                    (None, Some(_)) => None,
                    (None, None) => {
                        debug_assert!(!sat);
                        Some(Eval::Unc)
                    }
                }
            } else if word.iter().any(|&(r, t)| t >= a - EPS && l.holds(r)) {
                Some(Eval::Sat)
            } else if tau > b + EPS {
                Some(Eval::Vio)
            } else {
                Some(Eval::Unc)
            }
        }
        Spec::G(a, b, l) => {
            if hard {
                if word
                    .iter()
                    .any(|&(r, t)| in_window(t, *a, *b) && !l.holds(r))
                {
                    None
                } else if tau > b + EPS {
                    Some(Eval::Sat)
                } else {
                    Some(Eval::Unc)
                }
            } else if tau > b + EPS {
                Some(Eval::Sat)
            } else if in_window(tau, *a, *b) && !l.holds(word.last().unwrap().0) {
                Some(Eval::Vio)
            } else {
                Some(Eval::Unc)
            }
        }
        Spec::U(a, b, l1, l2) => {
            if hard {
                // The earliest position that satisfies the until, and the earliest that rules it out.
                for (k, &(r, t)) in word.iter().enumerate() {
                    if in_window(t, *a, *b) && l2.holds(r) {
                        let _ = k;
                        return Some(Eval::Sat);
                    }
                    if !l1.holds(r) || t > b + EPS {
                        return None;
                    }
                }
                Some(Eval::Unc)
            } else {
                if word.iter().any(|&(r, t)| t >= a - EPS && l2.holds(r)) {
                    return Some(Eval::Sat);
                }
                let (r, _) = *word.last().unwrap();
                Some(match (!l1.holds(r), tau > b + EPS) {
                    (false, false) => Eval::Unc,
                    (true, false) => Eval::VioB1,
                    (false, true) => Eval::VioDeadline,
                    (true, true) => Eval::VioBoth,
                })
            }
        }
    }
}

fn lit() -> impl Strategy<Value = Lit> {
    prop_oneof![
        (0usize..3).prop_map(Lit::Pos),
        (0usize..3).prop_map(Lit::Neg),
        (0usize..3, 0usize..3).prop_map(|(i, j)| Lit::And(i, j)),
        (0usize..3, 0usize..3).prop_map(|(i, j)| Lit::OrNot(i, j)),
    ]
}

fn bounds() -> impl Strategy<Value = (f64, f64)> {
    (
        prop::sample::select(vec![0.0, 0.3, 0.6]),
        prop::sample::select(vec![0.0, 0.3, 0.6, 1.0, f64::INFINITY]),
    )
        .prop_filter("a <= b", |(a, b)| a <= b)
}

fn spec() -> impl Strategy<Value = Spec> {
    prop_oneof![
        (bounds(), lit()).prop_map(|((a, b), l)| Spec::F(a, b, l)),
        (bounds(), lit()).prop_map(|((a, b), l)| Spec::G(a, b, l)),
        (bounds(), lit(), lit()).prop_map(|((a, b), l1, l2)| Spec::U(a, b, l1, l2)),
        lit().prop_map(Spec::Init),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn tahd_agrees_with_the_semantics(
        specs in prop::collection::vec((spec(), any::<bool>()), 1..4),
        regions in prop::collection::vec(0u32..8, 1..9),
        steps in prop::collection::vec(prop::sample::select(vec![0.1, 0.15, 0.2, 0.3, 0.45]), 8),
    ) {
        let hard: Vec<String> = specs.iter().filter(|s| s.1).map(|s| s.0.text()).collect();
        let soft: Vec<String> = specs.iter().filter(|s| !s.1).map(|s| s.0.text()).collect();
        let join = |v: &[String]| if v.is_empty() { "true".to_string() } else { v.join(" && ") };
        let m = mission(&join(&hard), &join(&soft));
        prop_assume!(m.is_some()); // e.g. a hard part violated in the start region r0
        let m = m.unwrap();
        let agent = &m.agents[0];
        // Only specs whose normalised form is one subformula each (no drops, splits or merges).
        let normalised: Vec<String> = agent.hard.subformulas.iter().chain(&agent.soft.subformulas).map(|s| s.text.clone()).collect();
        let ordered: Vec<(Spec, bool)> = specs.iter().filter(|s| s.1).chain(specs.iter().filter(|s| !s.1)).cloned().collect();
        // Splits (unbounded G over a conjunction) and duplicates change the count.
        prop_assume!(!ordered.iter().any(|(s, _)| matches!(s, Spec::G(_, b, Lit::And(..)) if b.is_infinite())));
        prop_assume!(normalised.len() == ordered.len());
        let t = Tahd::build(&m, agent);
        prop_assert!(t.len() as u64 <= location_bound(t.monitors.iter().map(|m| &m.sub)));

        let mut word: Vec<(u32, f64)> = Vec::new();
        let mut tau = 0.0;
        let mut loc = t.initial();
        for (j, &reg) in regions.iter().enumerate() {
            if j > 0 { tau += steps[j - 1]; }
            word.push((reg, tau));
            let expected: Vec<Option<Eval>> = ordered.iter().map(|(s, h)| direct(s, *h, &word)).collect();
            match t.step(loc, &|p: Prop| m.holds(p, RegionId(reg)), tau) {
                Step::To(next) => {
                    let got: Vec<Option<Eval>> = t.eval(next).iter().map(|&e| Some(e)).collect();
                    prop_assert_eq!(&got, &expected, "step {} of {:?}: {:?}", j, word, normalised);
                    // Acceptance, directly: bounded and type I sat, type II not violated, initial decided.
                    let accept = ordered.iter().zip(&expected).all(|((s, _), e)| match s {
                        Spec::G(_, b, _) if b.is_infinite() => *e == Some(Eval::Unc),
                        Spec::Init(_) => *e != Some(Eval::Unc),
                        _ => *e == Some(Eval::Sat),
                    });
                    prop_assert_eq!(t.accepting(next), accept);
                    loc = next;
                }
                Step::Hard(i) => {
                    prop_assert!(ordered[i].1, "a soft subformula reported as hard");
                    prop_assert_eq!(expected[i], None, "step {} of {:?}: {:?}", j, word, normalised);
                    // Every earlier subformula was fine at this step.
                    prop_assert!(expected[..i].iter().all(Option::is_some));
                    break;
                }
                Step::Unreachable => prop_assert!(false, "unreachable location after {:?}", word),
            }
        }
    }
}

// The automaton's step on bit keys (`Tahd::step`, through `input_bits`,
// `time_bits` and `step_bits`, which the searches cache) against the step
// written out monitor by monitor with `Monitor::step`, at every location,
// every label class and times at, around and between the bounds.

/// The step as the monitors define it, one after the other.
fn reference(t: &Tahd, l: LocationId, holds: &dyn Fn(Prop) -> bool, tau: f64) -> Step {
    let mut next = Vec::new();
    for (m, &e) in t.monitors.iter().zip(t.eval(l)) {
        let ins: Vec<bool> = m.inputs().iter().map(|b| b.eval(holds)).collect();
        match m.step(e, &ins, tau) {
            Some(e2) => next.push(e2),
            None => return Step::Hard(next.len()),
        }
    }
    t.find(&next).map_or(Step::Unreachable, Step::To)
}

#[test]
fn the_bit_keyed_step_is_the_monitors_step() {
    let specs = [
        ("G !r", "F <= 1 p && F[0.5, 2] q && G !q"),
        ("!p U <= 1.5 q", "G[1, 2] !r && F p"),
        (
            "F <= 2 (p && q) && G[0.5, inf] !r",
            "(p || !q) U[0.25, 1] r && p",
        ),
        (
            "true",
            "F <= 0.5 p && F <= 1 q && F <= 1.5 r && G <= 2 !(p && r)",
        ),
    ];
    let mut compared = 0;
    for (hard, soft) in specs {
        let (m, t) = tahd(hard, soft);
        assert!(t.has_bits());
        // Every bound, just around it and between.
        let mut times = vec![0.0];
        for mo in &t.monitors {
            for c in [mo.sub.a, mo.sub.b] {
                if c.is_finite() {
                    times.extend([c - 1e-6, c - 1e-10, c, c + 1e-10, c + 1e-6, c + 0.3]);
                }
            }
        }
        times.retain(|t| *t >= 0.0);
        for l in (0..t.len()).map(|i| LocationId(i as u32)) {
            for r in 0..8u32 {
                let holds = |p: Prop| m.holds(p, RegionId(r));
                for &tau in &times {
                    assert_eq!(
                        t.step(l, &holds, tau),
                        reference(&t, l, &holds, tau),
                        "{hard} / {soft}: location {l:?}, r{r}, tau {tau}"
                    );
                    // The bits alone decide.
                    assert_eq!(
                        t.step_bits(l, t.input_bits(&holds), t.time_bits(tau)),
                        reference(&t, l, &holds, tau)
                    );
                    compared += 1;
                }
            }
        }
    }
    assert!(compared > 1000, "{compared}");
}
