//! The encodings of SEMANTICS.md §11 as [`Problem`]s: one sampled step of
//! the mixed-initiative controller (κ-safety), the largest distance from
//! which a step can still be broken (the safe margin), the nominal closed
//! loop of a transition (the corridor), and bounded model checking from the
//! start along the plan (reachability).
//!
//! Every step is `x⁺ = A_d x + B_d (u_r + w)` with `w = κ u_h`: since
//! `|u_h|_∞ ≤ ū` and `κ ∈ [0, 1]`, the products `κ u_h` are exactly the `w`
//! with `|w|_∞ ≤ κ ū`, so the problem stays linear (`u_h = w / κ` is read back
//! from a model). `u_r = sat(K_x x + K_c c_g)` with `K_x = B⁺(−A − k I)`,
//! `K_c = k B⁺`, saturation per component as an `ite`. `d_t` is the ∞-norm
//! distance to the nearest forbidden box, so `d_t ≤ d_s` is "inside some box
//! grown by `d_s`" and `d_t ≥ d_s + ε` is "inside no box grown by `d_s + ε`
//! (open)": both linear.

use crate::smt::{Formula, Objective, Problem, Term, Var};
use nalgebra::DMatrix;

/// An axis-aligned box with the name of its region.
#[derive(Clone, Debug, PartialEq)]
pub struct Bx {
    /// The region's name.
    pub name: String,
    /// Lower corner.
    pub lo: Vec<f64>,
    /// Upper corner.
    pub hi: Vec<f64>,
}

impl Bx {
    /// How deep `x` is inside the box in the ∞-norm (negative outside).
    pub fn depth(&self, x: &[f64]) -> f64 {
        (0..x.len())
            .map(|i| (x[i] - self.lo[i]).min(self.hi[i] - x[i]))
            .fold(f64::INFINITY, f64::min)
    }

    /// The box of `boxes` that `x` lies deepest in, if it lies within `g` of
    /// one: a corner shared by two boxes names the one `x` is strictly
    /// inside, whatever order the boxes come in.
    pub fn deepest<'a>(boxes: &'a [Bx], x: &[f64], g: f64) -> Option<&'a Bx> {
        boxes
            .iter()
            .map(|b| (b, b.depth(x)))
            .filter(|(_, d)| *d >= -g)
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(b, _)| b)
    }

    /// Whether `x` lies in the closed box grown by `g`.
    pub fn contains(&self, x: &[f64], g: f64) -> bool {
        x.iter()
            .zip(self.lo.iter().zip(&self.hi))
            .all(|(v, (lo, hi))| *v >= lo - g && *v <= hi + g)
    }
}

/// The closed loop of a plant sampled at `Δt`.
#[derive(Clone, Debug, PartialEq)]
pub struct Loop {
    /// `e^{AΔt}` (n × n).
    pub ad: DMatrix<f64>,
    /// `∫_0^{Δt} e^{As} ds B` (n × m).
    pub bd: DMatrix<f64>,
    /// `B⁺(−A − k I)` (m × n).
    pub kx: DMatrix<f64>,
    /// `k B⁺` (m × n).
    pub kc: DMatrix<f64>,
    /// The plant's input bound.
    pub u_max: f64,
    /// The sample period.
    pub dt: f64,
}

impl Loop {
    /// State dimension.
    pub fn n(&self) -> usize {
        self.ad.nrows()
    }

    /// Input dimension.
    pub fn m(&self) -> usize {
        self.bd.ncols()
    }

    /// One sample in floating point: `x⁺ = A_d x + B_d (sat(K_x x + K_c c)
    /// + w)`, the loop the encodings describe exactly.
    pub fn step_f64(&self, x: &[f64], goal: &[f64], w: &[f64]) -> Vec<f64> {
        let (n, m) = (self.n(), self.m());
        let u: Vec<f64> = (0..m)
            .map(|k| {
                (0..n)
                    .map(|j| self.kx[(k, j)] * x[j] + self.kc[(k, j)] * goal[j])
                    .sum::<f64>()
                    .clamp(-self.u_max, self.u_max)
                    + w[k]
            })
            .collect();
        (0..n)
            .map(|i| {
                (0..n).map(|j| self.ad[(i, j)] * x[j]).sum::<f64>()
                    + (0..m).map(|k| self.bd[(i, k)] * u[k]).sum::<f64>()
            })
            .collect()
    }

    /// The largest `|x⁺ − x|_∞` of one step from a state with `|x|_∞ ≤ r`
    /// under inputs bounded by `u_max + human`: a bound on how far one
    /// step can reach.
    pub fn reach(&self, r: f64, human: f64) -> f64 {
        let n = self.n();
        let drift = &self.ad - DMatrix::identity(n, n);
        let norm = |m: &DMatrix<f64>| {
            m.row_iter()
                .map(|row| row.iter().map(|v| v.abs()).sum::<f64>())
                .fold(0.0, f64::max)
        };
        norm(&drift) * r + norm(&self.bd) * (self.u_max + human)
    }
}

/// One sampled step of the mixed-initiative controller during a transition.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// The sampled closed loop.
    pub lp: Loop,
    /// `π_s`.
    pub from: Bx,
    /// `π_g`.
    pub to: Bx,
    /// `c_g`, the nominal controller's target.
    pub goal: Vec<f64>,
    /// The forbidden boxes `O` (also the boxes `d_t` measures to).
    pub forbidden: Vec<Bx>,
    /// `d_s`.
    pub margin: f64,
    /// `ε`.
    pub epsilon: f64,
    /// `ū`, the bound on the human input.
    pub human: f64,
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
}

/// `x ∈ b` grown by `g` (closed).
pub fn in_box(x: &[Var], b: &Bx, g: f64) -> Formula {
    Formula::and(x.iter().enumerate().flat_map(|(i, &v)| {
        [
            Term::var(v).ge(Term::num(b.lo[i] - g)),
            Term::var(v).le(Term::num(b.hi[i] + g)),
        ]
    }))
}

/// `x` in the interior of `b` grown by `g`.
pub fn in_open_box(x: &[Var], b: &Bx, g: f64) -> Formula {
    Formula::and(x.iter().enumerate().flat_map(|(i, &v)| {
        [
            Term::var(v).gt(Term::num(b.lo[i] - g)),
            Term::var(v).lt(Term::num(b.hi[i] + g)),
        ]
    }))
}

/// `x` at least `d` (a term) from `b` in the ∞-norm, outside it.
fn clear_of(x: &[Var], b: &Bx, d: Var) -> Formula {
    Formula::or(x.iter().enumerate().flat_map(|(i, &v)| {
        [
            // x_i ≤ lo_i − d
            Term::lin([(1.0, v), (1.0, d)], 0.0).le(Term::num(b.lo[i])),
            // x_i ≥ hi_i + d
            Term::lin([(1.0, v), (-1.0, d)], 0.0).ge(Term::num(b.hi[i])),
        ]
    }))
}

/// `x ∈ π_s ∪ π_g`, `x ∉ O`.
fn domain(s: &Step, x: &[Var]) -> Formula {
    Formula::and(
        std::iter::once(Formula::or([
            in_box(x, &s.from, 0.0),
            in_box(x, &s.to, 0.0),
        ]))
        .chain(s.forbidden.iter().map(|b| in_box(x, b, 0.0).not())),
    )
}

/// `κ ∈ [0, 1]`, `d_t ≤ d_s ⇒ κ = 0`, `d_t ≥ d_s + ε ⇒ κ = 1`.
pub fn kappa_rules(x: &[Var], kappa: Var, forbidden: &[Bx], margin: f64, epsilon: f64) -> Formula {
    let k = Term::var(kappa);
    let near = Formula::or(forbidden.iter().map(|b| in_box(x, b, margin)));
    let not_far = Formula::or(
        forbidden
            .iter()
            .map(|b| in_open_box(x, b, margin + epsilon)),
    );
    Formula::and([
        k.clone().ge(Term::num(0.0)),
        k.clone().le(Term::num(1.0)),
        near.implies(k.clone().eq(Term::num(0.0))),
        not_far.not().implies(k.eq(Term::num(1.0))),
    ])
}

/// `d_t ≤ d_s ∨ d_t ≥ d_s + ε`: outside the band where κ is strictly
/// between 0 and 1.
pub fn outside_band(x: &[Var], forbidden: &[Bx], margin: f64, epsilon: f64) -> Formula {
    let near = Formula::or(forbidden.iter().map(|b| in_box(x, b, margin)));
    let not_far = Formula::or(
        forbidden
            .iter()
            .map(|b| in_open_box(x, b, margin + epsilon)),
    );
    Formula::or([near, not_far.not()])
}

/// `|w|_∞ ≤ κ ū`.
fn human_bound(w: &[Var], kappa: Var, human: f64) -> Formula {
    Formula::and(w.iter().flat_map(|&v| {
        [
            Term::lin([(1.0, v), (human, kappa)], 0.0).ge(Term::num(0.0)),
            Term::lin([(1.0, v), (-human, kappa)], 0.0).le(Term::num(0.0)),
        ]
    }))
}

/// `sat(v)` per component, exactly.
fn saturate(v: Term, u_max: f64) -> Term {
    Term::ite(
        v.clone().ge(Term::num(u_max)),
        Term::num(u_max),
        Term::ite(v.clone().le(Term::num(-u_max)), Term::num(-u_max), v),
    )
}

/// `K_x[k] · x` plus an offset term.
fn row(lp: &Loop, k: usize, x: &[Var], offset: f64) -> Term {
    Term::lin((0..x.len()).map(|j| (lp.kx[(k, j)], x[j])), offset)
}

/// `ur = sat(K_x x + K_c c)`, one equation per input.
fn nominal(lp: &Loop, x: &[Var], ur: &[Var], goal: &[f64]) -> Vec<Formula> {
    ur.iter()
        .enumerate()
        .map(|(k, &u)| {
            let offset: f64 = (0..lp.n()).map(|j| lp.kc[(k, j)] * goal[j]).sum();
            Term::var(u).eq(saturate(row(lp, k, x, offset), lp.u_max))
        })
        .collect()
}

/// `ur = sat(K_x x + K_c c)` and `next = A_d x + B_d (ur + w)`.
fn dynamics(lp: &Loop, x: &[Var], ur: &[Var], w: &[Var], next: &[Var], goal: &[f64]) -> Formula {
    let mut fs = nominal(lp, x, ur, goal);
    fs.extend(successor(lp, x, ur, w, next));
    Formula::and(fs)
}

/// `next = A_d x + B_d (ur + w)`, one equation per component.
fn successor(lp: &Loop, x: &[Var], ur: &[Var], w: &[Var], next: &[Var]) -> Vec<Formula> {
    (0..lp.n())
        .map(|i| {
            let terms = (0..lp.n())
                .map(|j| (lp.ad[(i, j)], x[j]))
                .chain((0..lp.m()).flat_map(|k| [(lp.bd[(i, k)], ur[k]), (lp.bd[(i, k)], w[k])]));
            Term::var(next[i]).eq(Term::lin(terms, 0.0))
        })
        .collect()
}

fn declare_step(p: &mut Problem, lp: &Loop) -> StepVars {
    StepVars {
        x: p.reals("x", lp.n()),
        w: p.reals("w", lp.m()),
        kappa: p.real("kappa"),
        ur: p.reals("ur", lp.m()),
        next: p.reals("next", lp.n()),
    }
}

/// What a step problem asks of `x⁺`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    /// `x⁺ ∈ O` (any forbidden box).
    Any,
    /// `x⁺` at least `depth` inside forbidden box `i`, `x` at least `depth`
    /// clear of every forbidden box, and `depth` maximised: a counterexample
    /// that survives rounding.
    Deep(usize),
}

/// κ-safety of one step (§11): sat iff some `x ∈ π_s ∪ π_g \ O`, admissible
/// `κ` and `|u_h|_∞ ≤ ū` give `x⁺ ∈ O`. `exact_kappa` keeps `x` out of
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
        "kappa: 0 within d_s of the forbidden set, 1 beyond d_s + eps",
        kappa_rules(&v.x, v.kappa, &s.forbidden, s.margin, s.epsilon),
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
        "u_r = sat(K_x x + K_c c_g); next = A_d x + B_d (u_r + w)",
        dynamics(&s.lp, &v.x, &v.ur, &v.w, &v.next, &s.goal),
    );
    let depth = match target {
        Target::Any => {
            p.assert(
                "next is in the forbidden set",
                Formula::or(s.forbidden.iter().map(|b| in_box(&v.next, b, 0.0))),
            );
            None
        }
        Target::Deep(i) => {
            let d = p.real("depth");
            let b = &s.forbidden[i];
            let inside = (0..s.lp.n()).flat_map(|j| {
                [
                    Term::lin([(1.0, v.next[j]), (-1.0, d)], 0.0).ge(Term::num(b.lo[j])),
                    Term::lin([(1.0, v.next[j]), (1.0, d)], 0.0).le(Term::num(b.hi[j])),
                ]
            });
            p.assert(
                format!("next at least depth inside {}", b.name),
                Formula::and(inside),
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

/// The nominal controller alone (`κ = 0`): sat iff some `x ∈ π_s ∪ π_g \ O`
/// steps into `O` without any human input, which no margin can fix.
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
        "u_r = sat(K_x x + K_c c_g); next = A_d x + B_d u_r",
        dynamics(&s.lp, &v.x, &v.ur, &v.w, &v.next, &s.goal),
    );
    p.assert(
        "next is in the forbidden set",
        Formula::or(s.forbidden.iter().map(|b| in_box(&v.next, b, 0.0))),
    );
    (p, v)
}

/// The safe margin: the largest `d_t(x)` from which one step with the full
/// human authority (`κ = 1`) still enters `O`. Every margin at or above it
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
    p.assert("", dynamics(&s.lp, &v.x, &v.ur, &v.w, &v.next, &s.goal));
    p.assert(
        "next is in the forbidden set",
        Formula::or(s.forbidden.iter().map(|b| in_box(&v.next, b, 0.0))),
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

/// One nominal step that leaves `π_s ∪ π_g` from inside it: unsat proves
/// that the union is invariant under the nominal closed loop (so no
/// trajectory leaves it, whatever the sample count).
pub fn corridor_step(lp: &Loop, from: &Bx, to: &Bx, goal: &[f64], title: &str) -> Problem {
    let mut p = Problem::new(title);
    let v = declare_step(&mut p, lp);
    p.assert(
        "x in the transition's regions",
        Formula::or([in_box(&v.x, from, 0.0), in_box(&v.x, to, 0.0)]),
    );
    p.assert(
        "no human input",
        Formula::and(v.w.iter().map(|&w| Term::var(w).eq(Term::num(0.0)))),
    );
    p.assert("", Term::var(v.kappa).eq(Term::num(0.0)));
    p.assert("", dynamics(lp, &v.x, &v.ur, &v.w, &v.next, goal));
    p.assert(
        "next leaves them",
        Formula::or([in_box(&v.next, from, 0.0), in_box(&v.next, to, 0.0)]).not(),
    );
    p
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

/// How deep inside a forbidden box an exact-κ run must end (so that the
/// float replay lands inside too).
pub const BMC_DEPTH: f64 = 1e-9;

/// One transition of the plan as bounded model checking sees it.
#[derive(Clone, Debug, PartialEq)]
pub struct Mode {
    /// `π_s`.
    pub from: Bx,
    /// `π_g`.
    pub to: Bx,
    /// `c_g`.
    pub goal: Vec<f64>,
    /// The forbidden boxes while this transition runs.
    pub forbidden: Vec<Bx>,
}

/// The variables of an unrolled run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunVars {
    /// `x_t`, `t = 0..=steps`.
    pub x: Vec<Vec<Var>>,
    /// `w_t`.
    pub w: Vec<Vec<Var>>,
    /// `κ_t`.
    pub kappa: Vec<Var>,
    /// The transition (mode) index at each sample.
    pub mode: Vec<Var>,
}

/// Bounded model checking (§11): from `start`, following the transitions
/// `modes` in order (the controller targets `modes[j].goal` until the state
/// is in `modes[j].to` and out of `modes[j].from`), with any admissible κ and
/// human input, can the state enter the current forbidden set within
/// `steps` samples? Runs that leave the current transition's regions
/// elsewhere (where the runtime would re-plan) are not followed.
///
/// With `exact_kappa`, no sample may lie in the band `d_s < d_t < d_s + ε`,
/// so κ is 0 or 1 exactly as the runtime computes it, and the violation
/// must be `depth` inside a box: such a run replays in floating point.
#[allow(clippy::too_many_arguments)]
pub fn bmc(
    lp: &Loop,
    modes: &[Mode],
    start: &[f64],
    steps: usize,
    margin: f64,
    epsilon: f64,
    human: f64,
    exact_kappa: bool,
    title: &str,
) -> (Problem, RunVars) {
    let depth = if exact_kappa { BMC_DEPTH } else { 0.0 };
    let mut p = Problem::new(title);
    let (n, m) = (lp.n(), lp.m());
    let mut rv = RunVars {
        x: vec![p.reals("x0_", n)],
        w: Vec::new(),
        kappa: Vec::new(),
        mode: vec![p.real("mode0")],
    };
    p.assert(
        "the run starts at the centre of the start region, in the first transition",
        Formula::and(
            rv.x[0]
                .iter()
                .zip(start)
                .map(|(&v, &c)| Term::var(v).eq(Term::num(c)))
                .chain([Term::var(rv.mode[0]).eq(Term::num(0.0))]),
        ),
    );
    let is_mode = |mv: Var, j: usize| Term::var(mv).eq(Term::num(j as f64));
    let violation = |x: &[Var], mv: Var| {
        Formula::or(modes.iter().enumerate().map(|(j, md)| {
            Formula::and([
                is_mode(mv, j),
                Formula::or(md.forbidden.iter().map(|b| in_box(x, b, -depth))),
            ])
        }))
    };
    let mut alive = p.boolean("alive0");
    p.assert(
        "",
        Formula::Bool(alive).iff(violation(&rv.x[0], rv.mode[0]).not()),
    );
    let mut reached = Vec::new();
    for t in 0..steps {
        let (x, mv) = (rv.x[t].clone(), rv.mode[t]);
        let w = p.reals(&format!("w{t}_"), m);
        let kappa = p.real(format!("kappa{t}"));
        let ur = p.reals(&format!("ur{t}_"), m);
        let next = p.reals(&format!("x{}_", t + 1), n);
        let mnext = p.real(format!("mode{}", t + 1));
        let mut per_mode = Vec::new();
        for (j, md) in modes.iter().enumerate() {
            let mut fs = vec![
                Formula::or([in_box(&x, &md.from, 0.0), in_box(&x, &md.to, 0.0)]),
                kappa_rules(&x, kappa, &md.forbidden, margin, epsilon),
            ];
            if exact_kappa {
                fs.push(outside_band(&x, &md.forbidden, margin, epsilon));
            }
            fs.extend(nominal(lp, &x, &ur, &md.goal));
            let switch = Formula::and([
                in_box(&next, &md.to, 0.0),
                in_box(&next, &md.from, 0.0).not(),
            ]);
            fs.push(Term::var(mnext).eq(Term::ite(
                switch,
                Term::num(j as f64 + 1.0),
                Term::num(j as f64),
            )));
            per_mode.push(is_mode(mv, j).implies(Formula::and(fs)));
        }
        let within = Formula::or((0..modes.len()).map(|j| is_mode(mv, j)));
        let mut fs = vec![within];
        fs.extend(per_mode);
        fs.push(human_bound(&w, kappa, human));
        fs.extend(successor(lp, &x, &ur, &w, &next));
        p.assert(
            format!("step {t}"),
            Formula::Bool(alive).implies(Formula::and(fs)),
        );
        let hit = Formula::and([Formula::Bool(alive), violation(&next, mnext)]);
        reached.push(hit.clone());
        let alive_next = p.boolean(format!("alive{}", t + 1));
        p.assert(
            "",
            Formula::Bool(alive_next).iff(Formula::and([Formula::Bool(alive), hit.not()])),
        );
        alive = alive_next;
        rv.x.push(next);
        rv.w.push(w);
        rv.kappa.push(kappa);
        rv.mode.push(mnext);
    }
    p.assert("some sample enters the forbidden set", Formula::or(reached));
    (p, rv)
}
