//! The plan certificate (§11): an encoding of a timed run and the
//! specification written from the semantics of §2 and §4 (pointwise MITL
//! over the run's observations; the exact-overlap charges of §4), without
//! the TAhd. The problem asserts the *negation* of "the run satisfies
//! `φ_hard` and its `dc`, `dd`, `dh` are the reported ones": unsat proves
//! the certificate, a model says which part fails.
//!
//! Times are the run's; the truth of each propositional `β` at each
//! observation is a constant (it only depends on the region's labels).

use crate::smt::{Formula, Problem, Term, Var};
use missionc_compiler::mitl::{Beta, Class, Form, Part, Subformula, TIME_EPS};

/// What the planner reported of the run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reported {
    /// `dc`.
    pub dc: f64,
    /// `dd`.
    pub dd: f64,
    /// `dh`.
    pub dh: f64,
    /// The `h` of `dh = h·dc + (1−h)·dd`.
    pub h: f64,
}

/// How far an encoded cost may be from the reported one, relative to its
/// size (at least 1): the planner sums in floating point, the encoding is
/// exact, and at a tiny gain durations reach 1e8 s, where one rounding is
/// already 1e-8.
pub const COST_TOLERANCE: f64 = 1e-9;

/// The tolerance [`COST_TOLERANCE`] gives a cost of `x`.
pub fn cost_tolerance(x: f64) -> f64 {
    COST_TOLERANCE * x.abs().max(1.0)
}

/// The variables of a certificate problem.
#[derive(Clone, Debug, PartialEq)]
pub struct CertVars {
    /// One per hard subformula: whether the run satisfies it, with its text.
    pub hard: Vec<(String, Var)>,
    /// The encoded `dc`.
    pub dc: Var,
    /// The encoded `dd`.
    pub dd: Var,
    /// The encoded `dh`.
    pub dh: Var,
}

/// The certificate problem of a run against `subformulas` (hard and soft):
/// observation `j` is at `times[j]`, and `holds(β, j)` is the truth of `β`
/// in the region observed.
pub fn certificate(
    subformulas: &[&Subformula],
    times: &[f64],
    holds: &dyn Fn(&Beta, usize) -> bool,
    reported: Reported,
    title: &str,
) -> (Problem, CertVars) {
    let mut p = Problem::new(title);
    let tau: Vec<Var> = (0..times.len())
        .map(|j| p.real(format!("tau{j}")))
        .collect();
    p.assert(
        "the run's observation times",
        Formula::and(
            tau.iter()
                .zip(times)
                .map(|(&v, &time)| Term::var(v).eq(Term::num(time))),
        ),
    );
    let t = |j: usize| Term::var(tau[j]);
    let lit = |b: &Beta, j: usize| Formula::constant(holds(b, j));
    // a − ε ≤ τ_j ≤ b + ε (times within ε of a bound count as on it)
    let window = |j: usize, a: f64, b: f64| {
        let lo = t(j).ge(Term::num(a - TIME_EPS));
        if b.is_finite() {
            Formula::and([lo, t(j).le(Term::num(b + TIME_EPS))])
        } else {
            lo
        }
    };
    let started = |j: usize, a: f64| t(j).ge(Term::num(a - TIME_EPS));
    let mut hard = Vec::new();
    let mut dc_terms = Vec::new();
    // Per step j, the non-temporally bounded parts in violation at s_j.
    let steps = times.len().saturating_sub(1);
    let mut dd_flags: Vec<Vec<Formula>> = vec![Vec::new(); steps];
    for (i, s) in subformulas.iter().enumerate() {
        let (a, b) = (s.a, s.b);
        match s.part {
            Part::Hard => {
                let holds = match &s.form {
                    Form::Initial(beta) => lit(beta, 0),
                    Form::Eventually(beta) => Formula::or(
                        (0..times.len()).map(|j| Formula::and([window(j, a, b), lit(beta, j)])),
                    ),
                    Form::Always(beta) => Formula::and(
                        (0..times.len()).map(|j| window(j, a, b).implies(lit(beta, j))),
                    ),
                    Form::Until(b1, b2) => Formula::or((0..times.len()).map(|j| {
                        Formula::and(
                            [window(j, a, b), lit(b2, j)]
                                .into_iter()
                                .chain((0..j).map(|k| lit(b1, k))),
                        )
                    })),
                };
                let v = p.boolean(format!("hard{i}"));
                p.assert(format!("hard: {}", s.text), Formula::Bool(v).iff(holds));
                hard.push((s.text.clone(), v));
            }
            Part::Soft => {
                // Satisfied (possibly late) by observation j: some k ≤ j at or after a.
                let sat_by = |beta: &Beta, j: usize| {
                    Formula::or((0..=j).map(|k| Formula::and([lit(beta, k), started(k, a)])))
                };
                for (j, flags) in dd_flags.iter_mut().enumerate() {
                    let (t0, t1) = (t(j), t(j + 1));
                    match (&s.form, s.class) {
                        (
                            Form::Eventually(beta) | Form::Until(_, beta),
                            Class::TemporallyBounded,
                        ) => {
                            // |(τ_j, τ_j+1] ∩ (b, ∞)| while not satisfied.
                            let over =
                                Term::num(0.0).max(t1.clone().minus(t0.clone().max(Term::num(b))));
                            dc_terms.push(Term::ite(sat_by(beta, j), Term::num(0.0), over));
                        }
                        (Form::Always(beta), Class::TemporallyBounded) => {
                            // |(τ_j, τ_j+1] ∩ [a, b]| while violated at τ_j.
                            let vio = Formula::and([window(j, a, b), lit(beta, j).not()]);
                            let over = Term::num(0.0).max(
                                t1.clone()
                                    .min(Term::num(b))
                                    .minus(t0.clone().max(Term::num(a))),
                            );
                            dc_terms.push(Term::ite(vio, over, Term::num(0.0)));
                        }
                        (Form::Always(beta), Class::TypeII) => {
                            flags.push(Formula::and([started(j, a), lit(beta, j).not()]));
                        }
                        _ => {}
                    }
                    if let Form::Until(b1, b2) = &s.form {
                        flags.push(Formula::and([lit(b1, j).not(), sat_by(b2, j).not()]));
                    }
                }
            }
        }
    }
    let dc = p.real("dc");
    let dd = p.real("dd");
    let dh = p.real("dh");
    p.assert(
        "dc: the exact overlaps of §4",
        Term::var(dc).eq(Term::Add(dc_terms)),
    );
    let dd_terms: Vec<Term> = (0..steps)
        .map(|j| {
            let flag = Formula::or(std::mem::take(&mut dd_flags[j]));
            Term::ite(flag, t(j + 1).minus(t(j)), Term::num(0.0))
        })
        .collect();
    p.assert(
        "dd: the steps that leave a violating position",
        Term::var(dd).eq(Term::Add(dd_terms)),
    );
    p.assert(
        "dh = h dc + (1 - h) dd",
        Term::var(dh).eq(Term::lin([(reported.h, dc), (1.0 - reported.h, dd)], 0.0)),
    );
    let close = |v: Var, x: f64| {
        Formula::and([
            Term::var(v).ge(Term::num(x - cost_tolerance(x))),
            Term::var(v).le(Term::num(x + cost_tolerance(x))),
        ])
    };
    let claim = Formula::and(hard.iter().map(|(_, v)| Formula::Bool(*v)).chain([
        close(dc, reported.dc),
        close(dd, reported.dd),
        close(dh, reported.dh),
    ]));
    p.assert(
        "the claim fails: a hard part is violated or a cost differs",
        claim.not(),
    );
    (p, CertVars { hard, dc, dd, dh })
}
