//! One sampled step of `u = u_r + κ u_h` as equations: the saturated nominal input, the successor, and the states of the path between samples.

use super::*;

/// The path of one step as terms: `x`, the sub-sample states `x(τ_j)` and
/// `x⁺` (all linear in `x`, `u_r` and `w`).
pub(crate) fn path_points(
    lp: &Loop,
    x: &[Var],
    ur: &[Var],
    w: &[Var],
    next: &[Var],
) -> Vec<Vec<Term>> {
    let mut pts = vec![terms(x)];
    for s in &lp.sub {
        pts.push(
            (0..lp.n())
                .map(|i| {
                    let coeffs = (0..lp.n()).map(|j| (s.ad[(i, j)], x[j])).chain(
                        (0..lp.m()).flat_map(|k| [(s.bd[(i, k)], ur[k]), (s.bd[(i, k)], w[k])]),
                    );
                    Term::lin(coeffs, 0.0)
                })
                .collect(),
        );
    }
    pts.push(terms(next));
    pts
}

/// Some piece's chord (the segment between consecutive states of the
/// path) has a bounding box that meets the interior of a box of `boxes`:
/// for `A = 0` the path is that chord, so this over-approximates "the path
/// enters one of them" soundly; for `A ≠ 0` the path strays from its chords
/// by at most [`Loop::growth`] times its speed (reported as a tolerance).
/// On a facet the runtime keeps the agent in its current region, so only
/// interiors count.
///
/// With `closed`, the closed boxes: their supremum is attained, which an
/// optimisation needs.
///
/// The space outside every region counts closed: it is cut into boxes,
/// and a point on a seam between two of them is in neither interior.
pub(crate) fn path_meets(pts: &[Vec<Term>], boxes: &[Bx], closed: bool) -> Formula {
    Formula::or((0..pts.len() - 1).flat_map(|j| {
        boxes.iter().map(move |b| {
            let closed = closed || b.outside;
            let (p, q) = (&pts[j], &pts[j + 1]);
            Formula::and((0..p.len()).flat_map(move |i| {
                let below = move |t: &Term| {
                    let hi = Term::num(b.hi[i]);
                    if closed {
                        t.clone().le(hi)
                    } else {
                        t.clone().lt(hi)
                    }
                };
                let above = move |t: &Term| {
                    let lo = Term::num(b.lo[i]);
                    if closed {
                        t.clone().ge(lo)
                    } else {
                        t.clone().gt(lo)
                    }
                };
                [
                    Formula::or([below(&p[i]), below(&q[i])]),
                    Formula::or([above(&p[i]), above(&q[i])]),
                ]
            }))
        })
    }))
}

/// Some point `p + λ (q − p)`, `λ ∈ [0, 1]`, of some piece's chord lies in
/// a box of `boxes` (open, except the space outside every region): exact
/// for the path itself when `A = 0`, where the path is its chords. One `λ`
/// serves every disjunct (an existential under a disjunction). Nonlinear:
/// `λ` times a difference of terms.
pub(crate) fn segment_meets(p: &mut Problem, pts: &[Vec<Term>], boxes: &[Bx]) -> Formula {
    let lambda = p.real(format!("lambda{}", p.vars().len()));
    let l = Term::var(lambda);
    let pieces = (0..pts.len() - 1).flat_map(|j| {
        let (a, b) = (&pts[j], &pts[j + 1]);
        let point: Vec<Term> = (0..a.len())
            .map(|i| {
                a[i].clone()
                    .plus(l.clone().product(b[i].clone().minus(a[i].clone())))
            })
            .collect();
        boxes
            .iter()
            .map(move |bx| {
                let closed = bx.outside;
                Formula::and((0..point.len()).flat_map(|i| {
                    let (lo, hi) = (Term::num(bx.lo[i]), Term::num(bx.hi[i]));
                    if closed {
                        [point[i].clone().ge(lo), point[i].clone().le(hi)]
                    } else {
                        [point[i].clone().gt(lo), point[i].clone().lt(hi)]
                    }
                }))
            })
            .collect::<Vec<_>>()
    });
    let hits = Formula::or(pieces.collect::<Vec<_>>());
    Formula::and([l.clone().ge(Term::num(0.0)), l.le(Term::num(1.0)), hits])
}

/// Some state of the path after `x` (a sub-sample or `x⁺`) lies `depth`
/// inside a box of `boxes`: a real entry.
pub(crate) fn path_point_in(pts: &[Vec<Term>], boxes: &[Bx], depth: f64) -> Formula {
    Formula::or(
        pts[1..]
            .iter()
            .flat_map(|p| boxes.iter().map(move |b| in_box_terms(p, b, -depth))),
    )
}

/// Some piece's chord has a bounding box that reaches outside `a ∪ b`: a
/// point `q` of it in neither (one `q` per piece).
pub(crate) fn path_leaves(p: &mut Problem, pts: &[Vec<Term>], a: &Bx, b: &Bx) -> Formula {
    let n = pts[0].len();
    Formula::or(
        (0..pts.len() - 1)
            .map(|j| {
                let q = p.reals(&format!("q{j}_"), n);
                let (s, t) = (&pts[j], &pts[j + 1]);
                let hull = (0..n).flat_map(|i| {
                    let lo = |e: &Term| Term::var(q[i]).ge(e.clone());
                    let hi = |e: &Term| Term::var(q[i]).le(e.clone());
                    [
                        Formula::or([lo(&s[i]), lo(&t[i])]),
                        Formula::or([hi(&s[i]), hi(&t[i])]),
                    ]
                });
                Formula::and(hull.chain([in_box(&q, a, 0.0).not(), in_box(&q, b, 0.0).not()]))
            })
            .collect::<Vec<_>>(),
    )
}

/// `sat(v)` per component, exactly.
pub(crate) fn saturate(v: Term, u_max: f64) -> Term {
    Term::ite(
        v.clone().ge(Term::num(u_max)),
        Term::num(u_max),
        Term::ite(v.clone().le(Term::num(-u_max)), Term::num(-u_max), v),
    )
}

/// `K_x[k] · x` plus an offset term.
pub(crate) fn row(lp: &Loop, k: usize, x: &[Var], offset: f64) -> Term {
    Term::lin((0..x.len()).map(|j| (lp.kx[(k, j)], x[j])), offset)
}

/// `ur = sat(K_x x + K_c c)`, one equation per input.
pub(crate) fn nominal(lp: &Loop, x: &[Var], ur: &[Var], goal: &[f64]) -> Vec<Formula> {
    ur.iter()
        .enumerate()
        .map(|(k, &u)| {
            let offset: f64 = (0..lp.n()).map(|j| lp.kc[(k, j)] * goal[j]).sum();
            Term::var(u).eq(saturate(row(lp, k, x, offset), lp.u_max))
        })
        .collect()
}

/// `ur = sat(K_x x + K_c c)` and `next = A_d x + B_d (ur + w)`.
pub(crate) fn dynamics(
    lp: &Loop,
    x: &[Var],
    ur: &[Var],
    w: &[Var],
    next: &[Var],
    goal: &[f64],
) -> Formula {
    let mut fs = nominal(lp, x, ur, goal);
    fs.extend(successor(lp, x, ur, w, next));
    Formula::and(fs)
}

/// `ur = sat(K_x x + K_c c)` towards the runtime's target: `c_s` (the
/// centre of `π_s`) while `before_hub`, which needs `x ∈ π_s`, else `c_g`.
/// The runtime heads for `c_s` from entering `π_s` until it passes the hub
/// (or a human pushes), and whenever it waits in `π_s`.
pub(crate) fn targeted(
    lp: &Loop,
    x: &[Var],
    ur: &[Var],
    (from, source): (&Bx, &[f64]),
    goal: &[f64],
    before_hub: Var,
) -> Formula {
    let hub = Formula::Bool(before_hub);
    Formula::and([
        hub.clone().implies(Formula::and(
            nominal(lp, x, ur, source)
                .into_iter()
                .chain([in_box(x, from, 0.0)]),
        )),
        hub.not().implies(Formula::and(nominal(lp, x, ur, goal))),
    ])
}

/// `next = A_d x + B_d (ur + w)`, one equation per component.
pub(crate) fn successor(lp: &Loop, x: &[Var], ur: &[Var], w: &[Var], next: &[Var]) -> Vec<Formula> {
    (0..lp.n())
        .map(|i| {
            let terms = (0..lp.n())
                .map(|j| (lp.ad[(i, j)], x[j]))
                .chain((0..lp.m()).flat_map(|k| [(lp.bd[(i, k)], ur[k]), (lp.bd[(i, k)], w[k])]));
            Term::var(next[i]).eq(Term::lin(terms, 0.0))
        })
        .collect()
}

pub(crate) fn declare_step(p: &mut Problem, lp: &Loop) -> StepVars {
    StepVars {
        before_hub: p.boolean("before_hub"),
        x: p.reals("x", lp.n()),
        w: p.reals("w", lp.m()),
        kappa: p.real("kappa"),
        ur: p.reals("ur", lp.m()),
        next: p.reals("next", lp.n()),
    }
}
