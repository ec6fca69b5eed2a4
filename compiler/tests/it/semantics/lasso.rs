//! Lassos (SEMANTICS.md §12.5) against the definitions: eq. (1) read on
//! the infinite run `prefix · cycle^ω` by an evaluator of its own, and
//! brute force over the region lassos of tiny random systems.
//!
//! The evaluator rests on one fact: the pointwise semantics looks only
//! forward, and from any entry of the cycle part the run is the same
//! whatever the period, so a subformula's truth there depends only on the
//! entry's place in the cycle. A window then needs entries only until it
//! ends, and an unbounded one until one period past its start.

use super::{labelled, mission, runs, runs_from, system, Phi};
use missionc_compiler::plan::{NoPlan, Product, Search};
use missionc_compiler::tahd::Tahd;
use missionc_compiler::wts::Wts;
use proptest::prelude::*;

/// An infinite timed run: `prefix` (its last entry where the cycle starts)
/// and `cycle`, the entries of one period after it (the last back in the
/// prefix's last region), with their times in the first period.
pub struct Lasso<'a> {
    pub prefix: Vec<(Vec<&'a str>, f64)>,
    pub cycle: Vec<(Vec<&'a str>, f64)>,
}

impl Lasso<'_> {
    fn period(&self) -> f64 {
        self.cycle.last().unwrap().1 - self.prefix.last().unwrap().1
    }

    /// Entry `j` of the infinite run.
    fn at(&self, j: usize) -> (&[&str], f64) {
        let n = self.prefix.len();
        if j < n {
            return (&self.prefix[j].0, self.prefix[j].1);
        }
        let (k, r) = ((j - n) / self.cycle.len(), (j - n) % self.cycle.len());
        (&self.cycle[r].0, self.cycle[r].1 + k as f64 * self.period())
    }

    /// The first entry whose place in the run repeats `j`'s future.
    fn canonical(&self, j: usize) -> usize {
        let n = self.prefix.len();
        if j < n {
            j
        } else {
            n + (j - n) % self.cycle.len()
        }
    }

    /// `(r, i) ⊨ φ` on the infinite run, `φ` in negation normal form.
    pub fn holds(&self, f: &Phi, i: usize) -> bool {
        let i = self.canonical(i);
        let t0 = self.at(i).1;
        let m = self.cycle.len();
        // The entries `j ≥ i` to look at for a window [a, b]: until it
        // ends, or (unbounded) one period past where it starts.
        let span = |a: f64, b: f64| {
            let mut j = i;
            let mut out = Vec::new();
            loop {
                let d = self.at(j).1 - t0;
                if d > b {
                    break;
                }
                out.push((j, d >= a));
                if b.is_infinite() && d >= a && j >= self.prefix.len() {
                    // One whole period inside the window from here on.
                    for k in 1..=m {
                        out.push((j + k, true));
                    }
                    break;
                }
                j += 1;
            }
            out
        };
        match f {
            Phi::True => true,
            Phi::P(p) => self.at(i).0.contains(p),
            Phi::Not(g) => !self.holds(g, i),
            Phi::And(fs) => fs.iter().all(|g| self.holds(g, i)),
            Phi::Or(fs) => fs.iter().any(|g| self.holds(g, i)),
            Phi::F(a, b, g) => span(*a, *b)
                .into_iter()
                .any(|(j, inside)| inside && self.holds(g, j)),
            Phi::G(a, b, g) => span(*a, *b)
                .into_iter()
                .all(|(j, inside)| !inside || self.holds(g, j)),
            Phi::U(a, b, l, r) => {
                for (j, inside) in span(*a, *b) {
                    if inside && self.holds(r, j) {
                        return true;
                    }
                    if !self.holds(l, j) {
                        return false;
                    }
                }
                false
            }
        }
    }
}

/// A patrol's hard part: `G F[0, b] x` or `G (x -> F[0, b] y)`, one or two
/// of them, over `p`, `q` and `!p`.
fn patrol() -> impl Strategy<Value = Phi> {
    let lit = prop_oneof![
        Just(Phi::P("p")),
        Just(Phi::P("q")),
        Just(Phi::Not(Box::new(Phi::P("p"))))
    ];
    let b = prop::sample::select(vec![1.0, 1.5, 2.0, 3.0]);
    let one = prop_oneof![
        (lit.clone(), b.clone()).prop_map(|(x, b)| Phi::G(
            0.0,
            f64::INFINITY,
            Box::new(Phi::F(0.0, b, Box::new(x)))
        )),
        (lit.clone(), lit, b).prop_map(|(x, y, b)| Phi::G(
            0.0,
            f64::INFINITY,
            Box::new(Phi::Or(vec![
                Phi::Not(Box::new(x)),
                Phi::F(0.0, b, Box::new(y))
            ]))
        )),
    ];
    prop::collection::vec(one, 1..3).prop_map(Phi::And)
}

/// Regions (by index) and their entry times.
type Entries = Vec<(usize, f64)>;

/// Every region lasso of the system from the start: a prefix of at most
/// `max_prefix` entries and a cycle of 1 to `max_cycle` steps back to its
/// last region.
fn region_lassos(
    m: &missionc_compiler::CheckedMission,
    wts: &Wts,
    max_prefix: usize,
    max_cycle: usize,
) -> Vec<(Entries, Entries)> {
    let mut out = Vec::new();
    for prefix in runs(m, wts, max_prefix) {
        let &(r0, t0) = prefix.last().unwrap();
        for tail in runs_from(wts, r0, t0, max_cycle + 1) {
            if tail.len() > 1 && tail.last().unwrap().0 == r0 {
                out.push((prefix.clone(), tail[1..].to_vec()));
            }
        }
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1500, ..ProptestConfig::default() })]

    #[test]
    fn a_patrol_is_planned_as_a_lasso_that_really_repeats_it(
        (labels, edges) in system(),
        hard in patrol(),
        avoid in prop::option::of(prop_oneof![Just("p"), Just("q")]),
    ) {
        let soft: Vec<Phi> = avoid
            .iter()
            .map(|x| Phi::G(0.0, f64::INFINITY, Box::new(Phi::Not(Box::new(Phi::P(x))))))
            .collect();
        let Some(m) = mission(&labels, &edges, &hard, &soft) else { return Ok(()) };
        let a = &m.agents[0];
        let (wts, _) = Wts::build(&m, &m.dynamics[0]);
        let tahd = Tahd::build(&m, a);
        let product = Product::new(&m, a, &wts, &tahd);
        let Some(start) = product.initial() else { return Ok(()) };
        let nnf = hard.nnf(false);
        let text = hard.text();
        let valid: Vec<_> = region_lassos(&m, &wts, 3, 4)
            .into_iter()
            .filter(|(p, c)| {
                let l = Lasso { prefix: labelled(p, &labels), cycle: labelled(c, &labels) };
                l.holds(&nnf, 0)
            })
            .collect();
        // A finite plan: the hard part met, and the soft `G !x` not
        // violated at the last entry (§3).
        let finite = runs(&m, &wts, 5).into_iter().any(|r| {
            let ends = avoid.is_none_or(|x| !labels[r.last().unwrap().0].contains(&x));
            ends && hard.holds(&labelled(&r, &labels), 0)
        });
        match product.plan(&start, 0.5, Search::Exact) {
            Ok(p) if p.cycle.is_empty() => {
                let run: Vec<(usize, f64)> = p.steps.iter().map(|s| (s.state.region.0 as usize, s.time)).collect();
                prop_assert!(hard.holds(&labelled(&run, &labels), 0), "{}: a finite plan that breaks it", text);
            }
            Ok(p) => {
                // Only when no finite plan exists (§12.5).
                prop_assert!(!finite, "{}: a lasso where a finite run meets it", text);
                let prefix: Vec<(usize, f64)> = p.steps.iter().map(|s| (s.state.region.0 as usize, s.time)).collect();
                let cycle: Vec<(usize, f64)> = p.cycle.iter().map(|s| (s.state.region.0 as usize, s.time)).collect();
                prop_assert_eq!(cycle.last().unwrap().0, prefix.last().unwrap().0);
                let l = Lasso { prefix: labelled(&prefix, &labels), cycle: labelled(&cycle, &labels) };
                prop_assert!(l.holds(&nnf, 0), "{}: the lasso {:?} then {:?} breaks it", text, prefix, cycle);
                // The soft `G !x`: dd is the time spent in x, on the prefix
                // and one period.
                let mut dd = 0.0;
                let all: Vec<(usize, f64)> = prefix.iter().chain(&cycle).copied().collect();
                for w in all.windows(2) {
                    if avoid.is_some_and(|x| labels[w[0].0].contains(&x)) {
                        dd += w[1].1 - w[0].1;
                    }
                }
                prop_assert!((p.dd - dd).abs() < 1e-9 && p.dc == 0.0, "{}: dd {} vs {}", text, p.dd, dd);
                prop_assert!((p.dh - 0.5 * dd).abs() < 1e-9);
                // No dearer than a lasso whose cycle costs nothing: repeating
                // that cycle until the automaton's state repeats costs its
                // prefix only.
                let time_in = |run: &[(usize, f64)]| -> f64 {
                    run.windows(2)
                        .filter(|w| avoid.is_some_and(|x| labels[w[0].0].contains(&x)))
                        .map(|w| w[1].1 - w[0].1)
                        .sum()
                };
                for (bp, bc) in &valid {
                    let mut whole = vec![*bp.last().unwrap()];
                    whole.extend(bc);
                    if time_in(&whole) == 0.0 {
                        prop_assert!(p.dh <= 0.5 * time_in(bp) + 1e-9,
                            "{}: lasso dh {} but {:?} then {:?} costs {}", text, p.dh, bp, bc, 0.5 * time_in(bp));
                    }
                }
            }
            Err((NoPlan::Budget, _)) => {}
            Err((e, _)) => {
                prop_assert!(valid.is_empty() && !finite,
                    "{}: {:?}, but the lasso {:?} meets it", text, e, valid.first());
            }
        }
    }
}

#[test]
fn the_evaluator_reads_an_infinite_run() {
    // b (dock) and c (lab) in turn, 1 s apart: G F[0, 2] dock holds, G F[0,
    // 1.5] of each of them does not for the other's entries... both hold
    // at 2, and `G F[0, 1.9] dock` fails on a period of 2.
    let l = Lasso {
        prefix: vec![(vec!["p"], 0.0)],
        cycle: vec![(vec!["q"], 1.0), (vec!["p"], 2.0)],
    };
    let gf = |b: f64, x: &'static str| {
        Phi::G(
            0.0,
            f64::INFINITY,
            Box::new(Phi::F(0.0, b, Box::new(Phi::P(x)))),
        )
    };
    assert!(l.holds(&gf(2.0, "p"), 0) && l.holds(&gf(1.0, "q"), 0));
    assert!(!l.holds(&gf(0.9, "q"), 0));
    // Never `p && q`: F of it fails forever; G !(p && q) holds.
    let both = Phi::And(vec![Phi::P("p"), Phi::P("q")]);
    assert!(!l.holds(&Phi::F(0.0, f64::INFINITY, Box::new(both.clone())), 0));
    assert!(l.holds(
        &Phi::G(0.0, f64::INFINITY, Box::new(Phi::Not(Box::new(both)))),
        0
    ));
    // A bounded window needs no closing entry on an infinite run.
    assert!(l.holds(
        &Phi::G(0.0, 5.0, Box::new(Phi::Or(vec![Phi::P("p"), Phi::P("q")]))),
        0
    ));
}
