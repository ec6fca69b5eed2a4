//! The hybrid distance of a soft part at any depth (SEMANTICS.md §12.4),
//! written from its definition: every way of choosing the witnesses (of
//! each `F` and `U` activation) and the sides of each `||` is enumerated,
//! each choice's charges collected, and the least `dh` taken. Shares
//! nothing with the automaton construction or the closed form of the flat
//! costs (`super::soft_cost`), which it must agree with on flat formulas.

use super::Phi::{self, *};

/// A run: each entry's labels and time.
pub type Run<'a> = [(Vec<&'a str>, f64)];

/// What one choice charges: time intervals by the subformula charged
/// (`dc`: a deadline's overrun, a window's violated part; a subformula's
/// intervals count once where they overlap), and the steps (by the entry
/// they leave) some invariant is violated on (`dd`: once a step however
/// many are).
#[derive(Clone, Debug, Default)]
pub struct Charges {
    dc: Vec<(usize, f64, f64)>,
    dd: Vec<usize>,
}

impl Charges {
    fn join(&self, o: &Charges) -> Charges {
        let mut c = self.clone();
        c.dc.extend_from_slice(&o.dc);
        c.dd.extend_from_slice(&o.dd);
        c
    }

    /// `(dc, dd)`: per subformula the length of the union of its
    /// intervals, and the length of the steps charged.
    pub fn costs(&self, run: &Run) -> (f64, f64) {
        let mut by_node: Vec<(usize, Vec<(f64, f64)>)> = Vec::new();
        for &(n, lo, hi) in &self.dc {
            if hi <= lo {
                continue;
            }
            match by_node.iter_mut().find(|(m, _)| *m == n) {
                Some((_, v)) => v.push((lo, hi)),
                None => by_node.push((n, vec![(lo, hi)])),
            }
        }
        let mut dc = 0.0;
        for (_, mut v) in by_node {
            v.sort_by(|a, b| a.0.total_cmp(&b.0));
            let (mut lo, mut hi) = v[0];
            for &(l, h) in &v[1..] {
                if l > hi {
                    dc += hi - lo;
                    (lo, hi) = (l, h);
                } else {
                    hi = hi.max(h);
                }
            }
            dc += hi - lo;
        }
        let mut steps = self.dd.clone();
        steps.sort_unstable();
        steps.dedup();
        let dd = steps.iter().map(|&j| run[j + 1].1 - run[j].1).sum();
        (dc, dd)
    }
}

/// Where a proposition is activated: as a witness's condition (it must
/// hold), inside a bounded window of the `G` with this id ending at `hi`
/// (a failure charges `dc`), or as an invariant (a failure charges `dd`).
#[derive(Clone, Copy)]
enum Ctx {
    Witness,
    Window { node: usize, hi: f64 },
    Invariant,
}

/// Whether a temporal operator occurs in `f`.
pub fn temporal(f: &Phi) -> bool {
    match f {
        True | P(_) => false,
        Not(g) => temporal(g),
        And(fs) | Or(fs) => fs.iter().any(temporal),
        F(..) | G(..) | U(..) => true,
    }
}

fn id(f: &Phi) -> usize {
    f as *const Phi as usize
}

/// Most alternatives one product may list: past it the enumeration is
/// abandoned ([`distance_within`] says so) rather than exhaust memory.
const MAX_ALTERNATIVES: usize = 20_000;

thread_local! {
    static TOO_MANY: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Every product of one alternative from each list.
fn product(lists: Vec<Vec<Charges>>) -> Vec<Charges> {
    let mut out = vec![Charges::default()];
    for l in lists {
        let mut next = Vec::new();
        for a in &out {
            for b in &l {
                next.push(a.join(b));
            }
        }
        if next.len() > MAX_ALTERNATIVES {
            TOO_MANY.with(|t| t.set(true));
            return Vec::new();
        }
        out = next;
        if out.is_empty() {
            break;
        }
    }
    out
}

/// The alternatives of activating `f` (in negation normal form) at entry
/// `i` in context `ctx`: each the charges of one choice; none when every
/// choice fails (a witness never comes, a witness condition or the last
/// entry breaks, a bounded window is not concluded on the run).
fn activate(f: &Phi, run: &Run, i: usize, ctx: Ctx) -> Vec<Charges> {
    let last = run.len() - 1;
    let t = run[i].1;
    match f {
        True | P(_) | Not(_) => {
            if f.holds(run, i) {
                return vec![Charges::default()];
            }
            match ctx {
                Ctx::Witness => vec![],
                // A failure no step follows is never accepted.
                _ if i == last => vec![],
                Ctx::Window { node, hi } => vec![Charges {
                    dc: vec![(node, t, run[i + 1].1.min(hi))],
                    dd: vec![],
                }],
                Ctx::Invariant => vec![Charges {
                    dc: vec![],
                    dd: vec![i],
                }],
            }
        }
        And(fs) => product(fs.iter().map(|g| activate(g, run, i, ctx)).collect()),
        // A propositional side is taken only where it holds (§12.4): a
        // miss is charged to the temporal side it leaves open.
        Or(fs) if !temporal(f) => fs.iter().flat_map(|g| activate(g, run, i, ctx)).collect(),
        Or(fs) => {
            if fs.iter().any(|g| !temporal(g) && g.holds(run, i)) {
                return vec![Charges::default()];
            }
            fs.iter()
                .filter(|g| temporal(g))
                .flat_map(|g| activate(g, run, i, ctx))
                .collect()
        }
        F(a, b, g) => (i..=last)
            .filter(|&j| run[j].1 - t >= *a)
            .flat_map(|j| {
                let late = Charges {
                    dc: vec![(id(f), t + b, run[j].1)],
                    dd: vec![],
                };
                activate(g, run, j, Ctx::Witness)
                    .into_iter()
                    .map(move |c| c.join(&late))
            })
            .collect(),
        U(a, b, l, r) => {
            let mut out = Vec::new();
            for j in (i..=last).filter(|&j| run[j].1 - t >= *a) {
                let late = Charges {
                    dc: vec![(id(f), t + b, run[j].1)],
                    dd: vec![],
                };
                let mut lists = vec![activate(r, run, j, Ctx::Witness), vec![late]];
                lists.extend((i..j).map(|k| activate(l, run, k, Ctx::Invariant)));
                out.extend(product(lists));
            }
            out
        }
        G(a, b, g) => {
            if b.is_finite() && run[last].1 - t <= *b {
                return vec![];
            }
            let inner = if b.is_finite() {
                Ctx::Window {
                    node: id(f),
                    hi: t + b,
                }
            } else {
                Ctx::Invariant
            };
            product(
                (i..=last)
                    .filter(|&j| run[j].1 - t >= *a && run[j].1 - t <= *b)
                    .map(|j| activate(g, run, j, inner))
                    .collect(),
            )
        }
    }
}

/// [`distance`], or `Err(())` when a product of alternatives would pass
/// [`MAX_ALTERNATIVES`] (the case is too large for brute force).
#[allow(clippy::result_unit_err)]
pub fn distance_within(soft: &[Phi], run: &Run, h: f64) -> Result<Option<(f64, f64, f64)>, ()> {
    TOO_MANY.with(|t| t.set(false));
    let d = distance(soft, run, h);
    if TOO_MANY.with(|t| t.get()) {
        Err(())
    } else {
        Ok(d)
    }
}

/// The least `dh` of a soft part (its conjuncts) on `run` over every
/// choice, with its `(dc, dd)`; `None` when the part may not end there.
pub fn distance(soft: &[Phi], run: &Run, h: f64) -> Option<(f64, f64, f64)> {
    let nnf: Vec<Phi> = soft.iter().map(|f| f.nnf(false)).collect();
    let alts = product(
        nnf.iter()
            .map(|f| activate(f, run, 0, Ctx::Witness))
            .collect(),
    );
    alts.iter()
        .map(|c| {
            let (dc, dd) = c.costs(run);
            (h * dc + (1.0 - h) * dd, dc, dd)
        })
        .min_by(|x, y| x.0.total_cmp(&y.0))
}

#[cfg(test)]
mod tests {
    use super::super::{soft_cost, Phi};
    use super::*;
    use proptest::prelude::*;

    fn p() -> Box<Phi> {
        Box::new(P("p"))
    }

    #[test]
    fn an_ordered_task_charges_each_step_against_its_own_activation() {
        // §12.4's example: lab first at 12 (due 10), dock at 16 (due 15).
        let run: Vec<(Vec<&str>, f64)> = vec![
            (vec![], 0.0),
            (vec![], 5.0),
            (vec!["lab"], 12.0),
            (vec![], 14.0),
            (vec!["dock"], 16.0),
        ];
        let task = F(
            0.0,
            10.0,
            Box::new(And(vec![P("lab"), F(0.0, 3.0, Box::new(P("dock")))])),
        );
        let (dh, dc, dd) = distance(&[task], &run, 1.0).expect("a plan");
        assert_eq!((dh, dc, dd), (3.0, 3.0, 0.0));
        // The hard reading refuses it; in time, it costs nothing.
        let on_time: Vec<_> = vec![(vec![], 0.0), (vec!["lab"], 8.0), (vec!["dock"], 10.5)];
        let task2 = F(
            0.0,
            10.0,
            Box::new(And(vec![P("lab"), F(0.0, 3.0, Box::new(P("dock")))])),
        );
        assert!(!task2.holds(&run, 0) && task2.holds(&on_time, 0));
        assert_eq!(distance(&[task2], &on_time, 0.5), Some((0.0, 0.0, 0.0)));
    }

    #[test]
    fn a_late_response_is_charged_for_how_long_it_was_late() {
        // G(hall -> F[0,2] charger): hall entered at 1, 2 and 3 (three
        // cells), the charger at 6: the oldest obligation was due at 3, so
        // 3 s late, not 3 + 2 + 1 (one per cell crossed).
        let run: Vec<(Vec<&str>, f64)> = vec![
            (vec![], 0.0),
            (vec!["hall"], 1.0),
            (vec!["hall"], 2.0),
            (vec!["hall"], 3.0),
            (vec![], 4.5),
            (vec!["charger"], 6.0),
        ];
        let response = G(
            0.0,
            f64::INFINITY,
            Box::new(Or(vec![
                Not(Box::new(P("hall"))),
                F(0.0, 2.0, Box::new(P("charger"))),
            ])),
        );
        assert_eq!(distance(&[response], &run, 1.0), Some((3.0, 3.0, 0.0)));
    }

    #[test]
    fn a_stay_is_observed_to_its_end() {
        // F(bay && G[0,2] bay): entering the bay at 1 and leaving at 2 is
        // charged for the second of the window spent outside it; a run
        // that stops at 1 may not end there.
        let stay = || {
            F(
                0.0,
                f64::INFINITY,
                Box::new(And(vec![P("bay"), G(0.0, 2.0, Box::new(P("bay")))])),
            )
        };
        let run: Vec<(Vec<&str>, f64)> = vec![
            (vec![], 0.0),
            (vec!["bay"], 1.0),
            (vec![], 2.0),
            (vec!["bay"], 3.5),
            (vec![], 5.0),
        ];
        // Witness at 1: out at 2 until 3 (window end), 1 s; witness at 3.5:
        // the window [3.5, 5.5] is not concluded on the run.
        assert_eq!(distance(&[stay()], &run, 1.0), Some((1.0, 1.0, 0.0)));
        assert_eq!(distance(&[stay()], &run[..2], 1.0), None);
    }

    fn literal() -> impl Strategy<Value = Phi> {
        prop_oneof![Just(P("p")), Just(P("q")), Just(Not(p()))]
    }

    fn flat() -> impl Strategy<Value = Phi> {
        let w = (
            prop::sample::select(vec![0.0, 0.5, 1.0]),
            prop::sample::select(vec![1.0, 2.0, f64::INFINITY]),
        );
        prop_oneof![
            (w.clone(), literal()).prop_map(|((a, b), f)| F(a, b, Box::new(f))),
            (w.clone(), literal()).prop_map(|((a, b), f)| G(a, b, Box::new(f))),
            (w, literal(), literal()).prop_map(|((a, b), l, r)| U(a, b, Box::new(l), Box::new(r))),
        ]
    }

    fn run() -> impl Strategy<Value = Vec<(Vec<&'static str>, f64)>> {
        super::super::timed_run(vec![0.5, 1.0, 1.5])
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 600, ..ProptestConfig::default() })]

        /// (a) of §12.4: on the flat fragment the definition is §4's
        /// closed form, subformula by subformula.
        #[test]
        fn on_flat_formulas_the_distance_is_the_flat_one(
            fs in prop::collection::vec(flat(), 1..4),
            run in run(),
            h in prop::sample::select(vec![0.0, 0.3, 1.0]),
        ) {
            let mut closed: Option<(f64, Vec<bool>)> = Some((0.0, vec![false; run.len() - 1]));
            for f in &fs {
                let (c, steps, ok) = soft_cost(f, &run);
                closed = closed.filter(|_| ok).map(|(dc, mut s)| {
                    for (x, y) in s.iter_mut().zip(steps) {
                        *x |= y;
                    }
                    (dc + c, s)
                });
            }
            let closed = closed.map(|(dc, s)| {
                let dd: f64 = s.iter().enumerate().filter(|x| *x.1).map(|(j, _)| run[j + 1].1 - run[j].1).sum();
                (dc, dd)
            });
            let got = distance(&fs, &run, h).map(|(_, dc, dd)| (dc, dd));
            match (closed, got) {
                (Some((c, d)), Some((c2, d2))) => prop_assert!((c - c2).abs() < 1e-9 && (d - d2).abs() < 1e-9,
                    "{:?}: closed form {} {} vs definition {} {}", fs.iter().map(Phi::text).collect::<Vec<_>>(), c, d, c2, d2),
                (a, b) => prop_assert!(a.is_none() && b.is_none(), "{:?} on {:?}: closed form {:?}, definition {:?}",
                    fs.iter().map(Phi::text).collect::<Vec<_>>(), run, a, b),
            }
        }

        /// (b) of §12.4: 0 exactly when the formula holds, on runs whose
        /// entries are never at a window's end.
        #[test]
        fn the_distance_is_zero_exactly_when_the_formula_holds(
            f in super::super::obligations::nested(),
            run in run(),
        ) {
            let Ok(d) = distance_within(std::slice::from_ref(&f), &run, 0.5) else { return Ok(()) };
            let holds = f.holds(&run, 0);
            let at_end = super::super::obligations::touches_a_bound(&f, &run);
            if holds {
                prop_assert_eq!(d.map(|x| x.0), Some(0.0), "{} holds", f.text());
            } else if !at_end {
                prop_assert!(d.is_none_or(|x| x.0 > 0.0), "{} fails but costs {:?}", f.text(), d);
            }
        }
    }
}
