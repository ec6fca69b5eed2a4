//! The κ-safety problem of one step and its follow-ups (the nominal-only step, the safe margin).

use super::*;

/// One sampled step of the mixed-initiative controller during a transition.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// The sampled closed loop.
    pub lp: Loop,
    /// `π_s`.
    pub from: Bx,
    /// `π_g`.
    pub to: Bx,
    /// `c_g`, the nominal controller's target once past `π_s`'s hub.
    pub goal: Vec<f64>,
    /// `c_s`, its target before the hub and while it waits in `π_s`
    /// (the runtime's hub rule): a step from `x ∈ π_s` may head for either.
    pub source: Vec<f64>,
    /// The forbidden boxes `O` (also the boxes `d_t` measures to).
    pub forbidden: Vec<Bx>,
    /// `d_s`.
    pub margin: f64,
    /// `ε`.
    pub epsilon: f64,
    /// `ū`, the bound on the human input.
    pub human: f64,
    /// The envelope of the runtime's κ on the band ([`kappa_envelope`]).
    pub envelope: Vec<(f64, f64)>,
    /// Model the runtime's shield: a step whose `x⁺` would be inside `O`
    /// is taken without the human's input, and held if even the nominal
    /// `x⁺` would be. Only the path between samples can then enter `O`,
    /// and "enter" means its interior (on a facet the runtime keeps the
    /// agent in its current region).
    pub shield: bool,
}

impl Step {
    /// The controller's target: `c_s` before the hub, else `c_g`.
    pub fn target(&self, before_hub: bool) -> &[f64] {
        if before_hub {
            &self.source
        } else {
            &self.goal
        }
    }
}

/// The variables of one encoded step.
#[derive(Clone, Debug, PartialEq)]
pub struct StepVars {
    /// `x`.
    pub x: Vec<Var>,
    /// `w = κ u_h`.
    pub w: Vec<Var>,
    /// `κ`.
    pub kappa: Var,
    /// `u_r(x)`.
    pub ur: Vec<Var>,
    /// `x⁺`.
    pub next: Vec<Var>,
    /// The controller heads for `c_s` (before the hub), not `c_g`.
    pub before_hub: Var,
}

/// `u_r` towards the runtime's target from `x` and `x⁺ = A_d x + B_d (u_r + w)`.
pub(crate) fn step_dynamics(s: &Step, v: &StepVars) -> Formula {
    Formula::and(
        std::iter::once(targeted(
            &s.lp,
            &v.x,
            &v.ur,
            (&s.from, &s.source),
            &s.goal,
            v.before_hub,
        ))
        .chain(successor(&s.lp, &v.x, &v.ur, &v.w, &v.next)),
    )
}

/// `x ∈ π_s ∪ π_g`, `x ∉ O`.
pub(crate) fn domain(s: &Step, x: &[Var]) -> Formula {
    Formula::and(
        std::iter::once(Formula::or([
            in_box(x, &s.from, 0.0),
            in_box(x, &s.to, 0.0),
        ]))
        .chain(s.forbidden.iter().map(|b| in_box(x, b, 0.0).not())),
    )
}

/// What a step problem asks of the path from `x`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    /// The enclosure of the continuous path meets `O` (any forbidden box):
    /// unsat proves that no point of the path enters it.
    Any,
    /// A sub-sample state or `x⁺` is [`BMC_DEPTH`] inside `O`: a real entry.
    Point,
    /// A point of a chord is inside `O` (nonlinear, [`segment_meets`]):
    /// for `A = 0`, where the path is its chords, unsat proves exactly that
    /// no point of the path enters.
    Segment,
    /// A sub-sample state or `x⁺` at least `depth` inside forbidden box
    /// `i`, `x` at least `depth` clear of every forbidden box, and `depth`
    /// maximised: a counterexample that survives rounding.
    Deep(usize),
}

/// κ-safety of one step (§11): sat iff some `x ∈ π_s ∪ π_g \ O`, admissible
/// `κ` and `|u_h|_∞ ≤ ū` send the path of the sample (its enclosure, for
/// [`Target::Any`]) into `O`. `exact_kappa` keeps `x` out of
/// the band `d_s < d_t < d_s + ε`, where the runtime's κ is strictly between
/// 0 and 1: κ is then exactly the runtime's.
pub fn kappa_step(
    s: &Step,
    title: &str,
    target: Target,
    exact_kappa: bool,
) -> (Problem, StepVars, Option<Var>) {
    let mut p = Problem::new(title);
    let v = declare_step(&mut p, &s.lp);
    p.assert(
        "x in the transition's regions, outside the forbidden set",
        domain(s, &v.x),
    );
    p.assert(
        "kappa: 0 within d_s of the forbidden set, 1 beyond d_s + eps, within the runtime's envelope between",
        kappa_rules(&v.x, v.kappa, &s.forbidden, s.margin, s.epsilon, &s.envelope),
    );
    if exact_kappa {
        p.assert(
            "x outside the band d_s < d_t < d_s + eps: kappa is 0 or 1",
            outside_band(&v.x, &s.forbidden, s.margin, s.epsilon),
        );
    }
    p.assert(
        "w = kappa u_h with |u_h| <= human u_max",
        human_bound(&v.w, v.kappa, s.human),
    );
    p.assert(
        "u_r = sat(K_x x + K_c c), c = c_s before the hub (x in pi_s) else c_g; next = A_d x + B_d (u_r + w)",
        step_dynamics(s, &v),
    );
    let pts = path_points(&s.lp, &v.x, &v.ur, &v.w, &v.next);
    if s.shield {
        shielded(&mut p, s, &v, &pts, target);
        return (p, v, None);
    }
    let depth = match target {
        Target::Any => {
            p.assert(
                "a chord of the path meets the forbidden set",
                path_meets(&pts, &s.forbidden, false),
            );
            None
        }
        Target::Point => {
            p.assert(
                "a state of the path is inside the forbidden set",
                path_point_in(&pts, &s.forbidden, BMC_DEPTH),
            );
            None
        }
        Target::Segment => {
            let f = segment_meets(&mut p, &pts, &s.forbidden);
            p.assert(
                "a point of the path (a chord) is inside the forbidden set",
                f,
            );
            None
        }
        Target::Deep(i) => {
            let d = p.real("depth");
            let b = &s.forbidden[i];
            let inside = pts[1..].iter().map(|pt| {
                Formula::and((0..s.lp.n()).flat_map(|j| {
                    [
                        pt[j].clone().minus(Term::var(d)).ge(Term::num(b.lo[j])),
                        pt[j].clone().plus(Term::var(d)).le(Term::num(b.hi[j])),
                    ]
                }))
            });
            p.assert(
                format!("a state of the path at least depth inside {}", b.name),
                Formula::or(inside),
            );
            p.assert(
                "x at least depth clear of the forbidden set",
                Formula::and(s.forbidden.iter().map(|b| clear_of(&v.x, b, d))),
            );
            p.assert("", Term::var(d).ge(Term::num(0.0)));
            p.assert("", Term::var(d).le(Term::num(1.0)));
            p.objective = Some(Objective::Maximize(Term::var(d)));
            Some(d)
        }
    };
    (p, v, depth)
}

/// The step the shield lets through enters `O` between samples: either the
/// step with the human's input, whose `x⁺` is not inside `O`, or the
/// nominal one (the shield's fallback), whose `x⁺` is not inside `O`
/// either (otherwise the runtime holds). [`Target::Deep`] is taken as
/// [`Target::Point`].
pub(crate) fn shielded(p: &mut Problem, s: &Step, v: &StepVars, pts: &[Vec<Term>], target: Target) {
    let m = s.lp.m();
    let zero = p.reals("zero", m);
    let nom = p.reals("nominal_next", s.lp.n());
    p.assert(
        "the shield's fallback: next without the human's input",
        Formula::and(
            zero.iter()
                .map(|&z| Term::var(z).eq(Term::num(0.0)))
                .chain(successor(&s.lp, &v.x, &v.ur, &zero, &nom)),
        ),
    );
    let npts = path_points(&s.lp, &v.x, &v.ur, &zero, &nom);
    let outside = |x: &[Var]| {
        // The runtime's shield acts when the sample is in a forbidden
        // region's interior or in no region (closed: see `path_meets`).
        Formula::and(s.forbidden.iter().map(|b| {
            if b.outside {
                in_box(x, b, 0.0).not()
            } else {
                in_open_box(x, b, 0.0).not()
            }
        }))
    };
    let mut enters = |pts: &[Vec<Term>]| match target {
        Target::Any => path_meets(pts, &s.forbidden, false),
        Target::Segment => segment_meets(p, pts, &s.forbidden),
        _ => path_point_in(pts, &s.forbidden, BMC_DEPTH),
    };
    let with_human = enters(pts);
    let without = enters(&npts);
    p.assert(
        "the step the shield lets through enters the forbidden set between samples",
        Formula::or([
            Formula::and([outside(&v.next), with_human]),
            Formula::and([outside(&nom), without]),
        ]),
    );
}

/// The nominal controller alone (`κ = 0`): sat iff from some `x ∈ π_s ∪
/// π_g \ O` the path of one sample (a sub-sample state or `x⁺`) enters
/// `O` without any human input, which no margin can fix.
pub fn nominal_step(s: &Step, title: &str) -> (Problem, StepVars) {
    let mut p = Problem::new(title);
    let v = declare_step(&mut p, &s.lp);
    p.assert(
        "x in the transition's regions, outside the forbidden set",
        domain(s, &v.x),
    );
    p.assert("no human input", Term::var(v.kappa).eq(Term::num(0.0)));
    p.assert(
        "",
        Formula::and(v.w.iter().map(|&w| Term::var(w).eq(Term::num(0.0)))),
    );
    p.assert(
        "u_r = sat(K_x x + K_c c), c = c_s before the hub (x in pi_s) else c_g; next = A_d x + B_d u_r",
        step_dynamics(s, &v),
    );
    let pts = path_points(&s.lp, &v.x, &v.ur, &v.w, &v.next);
    p.assert(
        "a state of the path is inside the forbidden set",
        path_point_in(&pts, &s.forbidden, BMC_DEPTH),
    );
    (p, v)
}

/// The safe margin: the largest `d_t(x)` from which the path of one step
/// with the full human authority (`κ = 1`) still meets `O` (its enclosure). Every margin at or above it
/// makes the step safe, since `κ > 0` needs `d_t > d_s`.
pub fn margin_problem(s: &Step, title: &str) -> (Problem, StepVars, Var) {
    let mut p = Problem::new(title);
    let v = declare_step(&mut p, &s.lp);
    let d = p.real("dist");
    p.assert(
        "x in the transition's regions, outside the forbidden set",
        domain(s, &v.x),
    );
    p.assert("full authority", Term::var(v.kappa).eq(Term::num(1.0)));
    p.assert("", human_bound(&v.w, v.kappa, s.human));
    p.assert("", step_dynamics(s, &v));
    let pts = path_points(&s.lp, &v.x, &v.ur, &v.w, &v.next);
    p.assert(
        "a chord of the path meets the closed forbidden set",
        path_meets(&pts, &s.forbidden, true),
    );
    p.assert(
        "dist <= d_t(x)",
        Formula::and(s.forbidden.iter().map(|b| clear_of(&v.x, b, d))),
    );
    let span = s
        .from
        .lo
        .iter()
        .chain(&s.from.hi)
        .chain(&s.to.lo)
        .chain(&s.to.hi)
        .fold(0.0_f64, |a, v| a.max(v.abs()));
    p.assert("", Term::var(d).ge(Term::num(0.0)));
    p.assert("bounded", Term::var(d).le(Term::num(4.0 * span + 1.0)));
    p.objective = Some(Objective::Maximize(Term::var(d)));
    (p, v, d)
}
