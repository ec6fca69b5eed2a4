//! The corridor problems: the nominal closed loop keeps a transition's two regions.

use super::*;

/// The phase of a transition's nominal run a [`corridor_step`] is about.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Phase<'a> {
    /// From anywhere in `π_s` towards `c_s` (given), before the hub.
    Hub(&'a [f64]),
    /// From anywhere in `π_s ∪ π_g` towards `c_g`, past the hub.
    Goal,
}

/// One nominal step of `phase` whose continuous path (its enclosure)
/// leaves `π_s ∪ π_g` from inside it: unsat for both phases proves that the
/// union is invariant under the nominal closed loop (so no trajectory
/// leaves it, between samples or after any number of them).
pub fn corridor_step(
    lp: &Loop,
    (from, to): (&Bx, &Bx),
    goal: &[f64],
    phase: Phase<'_>,
    title: &str,
) -> (Problem, Vec<Var>) {
    let mut p = Problem::new(title);
    let v = declare_step(&mut p, lp);
    let (start, target, hub) = match phase {
        Phase::Hub(source) => (in_box(&v.x, from, 0.0), source, true),
        Phase::Goal => (
            Formula::or([in_box(&v.x, from, 0.0), in_box(&v.x, to, 0.0)]),
            goal,
            false,
        ),
    };
    p.assert(
        if hub {
            "x in the source region, before its hub"
        } else {
            "x in the transition's regions, past the hub"
        },
        start,
    );
    let before = Formula::Bool(v.before_hub);
    p.assert("", if hub { before } else { before.not() });
    p.assert(
        "no human input",
        Formula::and(v.w.iter().map(|&w| Term::var(w).eq(Term::num(0.0)))),
    );
    p.assert("", Term::var(v.kappa).eq(Term::num(0.0)));
    p.assert("", dynamics(lp, &v.x, &v.ur, &v.w, &v.next, target));
    let pts = path_points(lp, &v.x, &v.ur, &v.w, &v.next);
    let leaves = path_leaves(&mut p, &pts, from, to);
    p.assert("a chord of the path leaves them", leaves);
    (p, v.x)
}

/// The nominal closed loop of a transition from `start` for `steps` samples:
/// sat iff some sample leaves `π_s ∪ π_g`. The states are `states[t]`.
pub fn corridor(
    lp: &Loop,
    from: &Bx,
    to: &Bx,
    goal: &[f64],
    start: &[f64],
    steps: usize,
    title: &str,
) -> (Problem, Vec<Vec<Var>>) {
    let mut p = Problem::new(title);
    let (n, m) = (lp.n(), lp.m());
    let mut xs = vec![p.reals("x0_", n)];
    p.assert(
        "the closed loop starts at the centre of the source region",
        Formula::and(
            xs[0]
                .iter()
                .zip(start)
                .map(|(&v, &c)| Term::var(v).eq(Term::num(c))),
        ),
    );
    let zero: Vec<Var> = p.reals("zero", m);
    p.assert(
        "",
        Formula::and(zero.iter().map(|&w| Term::var(w).eq(Term::num(0.0)))),
    );
    for t in 0..steps {
        let ur = p.reals(&format!("ur{t}_"), m);
        let next = p.reals(&format!("x{}_", t + 1), n);
        p.assert("", dynamics(lp, &xs[t], &ur, &zero, &next, goal));
        xs.push(next);
    }
    p.assert(
        "some sample leaves the source and target regions",
        Formula::or(
            xs.iter()
                .map(|x| Formula::or([in_box(x, from, 0.0), in_box(x, to, 0.0)]).not()),
        ),
    );
    (p, xs)
}
