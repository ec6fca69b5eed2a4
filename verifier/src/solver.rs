//! Solvers for [`Problem`]s: the trait the verifier talks to, and z3 behind
//! it. Keeping z3 behind the trait lets the encodings be tested (and
//! snapshotted as SMT-LIB) without running a solver.

use crate::smt::{decimal, Cmp, Formula, Objective, Problem, Sort, Term};
use z3::ast::{Bool, Int, Real};

/// A solver's answer.
#[derive(Clone, Debug, PartialEq)]
pub enum Answer {
    /// No assignment satisfies the problem.
    Unsat,
    /// A satisfying assignment (the optimum, for an optimisation): one value
    /// per declared variable, Booleans as 0 or 1.
    Sat(Vec<f64>),
    /// The solver gave up (timeout, resource limit, unsupported input).
    Unknown(String),
}

/// Something that answers problems.
pub trait Solver: Sync {
    /// Solves one problem.
    fn solve(&self, p: &Problem) -> Answer;

    /// Whether independent problems may be solved at once on several
    /// threads (a recorder keeps them in order, so it says no).
    fn parallel(&self) -> bool {
        true
    }
}

/// z3 through its C API (the system library; see the README).
#[derive(Clone, Copy, Debug)]
pub struct Z3 {
    /// Per-problem time limit in milliseconds.
    pub timeout_ms: u32,
    /// When the whole run's time budget ends: no problem is posed after
    /// it (each answers unknown with the reason), and none runs past it.
    pub deadline: Option<std::time::Instant>,
}

impl Default for Z3 {
    fn default() -> Z3 {
        Z3 {
            timeout_ms: DEFAULT_TIMEOUT_MS,
            deadline: None,
        }
    }
}

/// What a problem posed after the run's budget answers.
pub const BUDGET_SPENT: &str = "the time budget of the command (--budget-ms) was spent";

/// The default time limit of one z3 problem.
pub const DEFAULT_TIMEOUT_MS: u32 = 20_000;

pub use missionc_diagnostics::limits::MAX_Z3_MEMORY_MB;

/// Caps the memory of every z3 problem this process poses, in MiB (a
/// global z3 parameter: call it before solving).
pub fn limit_memory(mb: u32) {
    MEMORY_CAP_MB.store(mb, std::sync::atomic::Ordering::Relaxed);
    z3::set_global_param("memory_max_size", &mb.to_string());
}

/// The cap [`limit_memory`] set (0: none), for the reasons given.
static MEMORY_CAP_MB: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);

fn real_const(x: f64) -> Real {
    let (num, k) = decimal(x);
    let den = format!("1{}", "0".repeat(k));
    // Both strings are decimal integers by construction.
    Real::from_rational_str(&num, &den).unwrap_or_else(|| Real::from_int(&Int::from_i64(0)))
}

struct Translation {
    reals: Vec<Option<Real>>,
    bools: Vec<Option<Bool>>,
}

impl Translation {
    fn new(p: &Problem) -> Translation {
        let mut reals = Vec::new();
        let mut bools = Vec::new();
        for (name, sort) in p.vars() {
            match sort {
                Sort::Real => {
                    reals.push(Some(Real::new_const(name.as_str())));
                    bools.push(None);
                }
                Sort::Bool => {
                    reals.push(None);
                    bools.push(Some(Bool::new_const(name.as_str())));
                }
            }
        }
        Translation { reals, bools }
    }

    fn term(&self, t: &Term) -> Real {
        match t {
            Term::Lin(cs, c) => {
                let mut parts: Vec<Real> = Vec::with_capacity(cs.len() + 1);
                for (k, v) in cs {
                    let Some(x) = self.reals.get(v.0).and_then(Option::as_ref) else {
                        continue;
                    };
                    if *k == 1.0 {
                        parts.push(x.clone());
                    } else {
                        parts.push(real_const(*k) * x);
                    }
                }
                if *c != 0.0 || parts.is_empty() {
                    parts.push(real_const(*c));
                }
                if parts.len() == 1 {
                    parts.pop().unwrap_or_else(|| real_const(0.0))
                } else {
                    Real::add(&parts)
                }
            }
            Term::Ite(f, a, b) => self.formula(f).ite(&self.term(a), &self.term(b)),
            Term::Add(ts) if ts.is_empty() => real_const(0.0),
            Term::Add(ts) => Real::add(&ts.iter().map(|t| self.term(t)).collect::<Vec<_>>()),
            Term::Mul(c, t) => real_const(*c) * self.term(t),
            Term::Prod(a, b) => self.term(a) * self.term(b),
        }
    }

    fn formula(&self, f: &Formula) -> Bool {
        match f {
            Formula::True => Bool::from_bool(true),
            Formula::False => Bool::from_bool(false),
            Formula::Bool(v) => self
                .bools
                .get(v.0)
                .and_then(Option::clone)
                .unwrap_or_else(|| Bool::from_bool(false)),
            Formula::Cmp(op, a, b) => {
                let (a, b) = (self.term(a), self.term(b));
                match op {
                    Cmp::Lt => a.lt(&b),
                    Cmp::Le => a.le(&b),
                    Cmp::Eq => a.eq(&b),
                    Cmp::Ge => a.ge(&b),
                    Cmp::Gt => a.gt(&b),
                }
            }
            Formula::And(fs) => Bool::and(&fs.iter().map(|g| self.formula(g)).collect::<Vec<_>>()),
            Formula::Or(fs) => Bool::or(&fs.iter().map(|g| self.formula(g)).collect::<Vec<_>>()),
            Formula::Not(g) => self.formula(g).not(),
            Formula::Implies(a, b) => self.formula(a).implies(self.formula(b)),
            Formula::Iff(a, b) => self.formula(a).iff(self.formula(b)),
        }
    }

    fn values(&self, model: &z3::Model) -> Vec<f64> {
        self.reals
            .iter()
            .zip(&self.bools)
            .map(|(r, b)| match (r, b) {
                (Some(r), _) => model.eval(r, true).map_or(0.0, |v| real_value(&v)),
                (_, Some(b)) => {
                    let v = model.eval(b, true).and_then(|v| v.as_bool());
                    f64::from(u8::from(v.unwrap_or(false)))
                }
                _ => 0.0,
            })
            .collect()
    }
}

/// A model's real value as the nearest `f64` (z3's decimal expansion, which
/// marks a truncated one with `?`).
fn real_value(v: &Real) -> f64 {
    if let Some((n, d)) = v.as_rational() {
        if d != 0 {
            return n as f64 / d as f64;
        }
    }
    v.approx(30)
        .trim_end_matches('?')
        .parse()
        .unwrap_or(f64::NAN)
}

impl Solver for Z3 {
    fn solve(&self, p: &Problem) -> Answer {
        // The z3 crate panics where the library returns no object (a context
        // that cannot be made within `memory_max_size`): that problem is
        // unknown, and the run goes on.
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| self.solve_unguarded(p)))
            .unwrap_or_else(|_| {
                let cap = MEMORY_CAP_MB.load(std::sync::atomic::Ordering::Relaxed);
                Answer::Unknown(if cap > 0 {
                    format!("z3 failed to set up the problem (out of memory? its cap is {cap} MiB)")
                } else {
                    "z3 failed to set up the problem".to_string()
                })
            })
    }
}

impl Z3 {
    fn solve_unguarded(&self, p: &Problem) -> Answer {
        if !p.finite() {
            return Answer::Unknown("a coefficient is not a finite number".into());
        }
        let mut timeout = self.timeout_ms;
        if let Some(end) = self.deadline {
            let left = end.saturating_duration_since(std::time::Instant::now());
            if left.is_zero() {
                return Answer::Unknown(BUDGET_SPENT.into());
            }
            timeout = timeout.min(u32::try_from(left.as_millis()).unwrap_or(u32::MAX).max(1));
        }
        let tr = Translation::new(p);
        let mut params = z3::Params::new();
        params.set_u32("timeout", timeout);
        let verdict = |r: z3::SatResult, model: Option<z3::Model>, why: Option<String>| match r {
            z3::SatResult::Unsat => Answer::Unsat,
            z3::SatResult::Sat => match model {
                Some(m) => Answer::Sat(tr.values(&m)),
                None => Answer::Unknown("z3 answered sat without a model".into()),
            },
            z3::SatResult::Unknown => Answer::Unknown(
                why.filter(|w| !w.trim().is_empty())
                    .unwrap_or_else(|| "z3 answered unknown without a reason".into()),
            ),
        };
        match &p.objective {
            None => {
                let s = z3::Solver::new();
                s.set_params(&params);
                for (_, f) in p.assertions() {
                    s.assert(tr.formula(f));
                }
                let r = s.check();
                verdict(r, s.get_model(), s.get_reason_unknown())
            }
            Some(obj) => {
                let o = z3::Optimize::new();
                o.set_params(&params);
                for (_, f) in p.assertions() {
                    o.assert(tr.formula(f));
                }
                match obj {
                    Objective::Maximize(t) => o.maximize(&tr.term(t)),
                    Objective::Minimize(t) => o.minimize(&tr.term(t)),
                }
                let r = o.check(&[]);
                verdict(r, o.get_model(), o.get_reason_unknown())
            }
        }
    }
}

/// A solver that keeps every problem it is asked, and answers with `inner`
/// (or `Unsat` without one: the encodings can then be inspected without
/// running a solver).
pub struct Recorder<S> {
    /// The solver that answers, if any.
    pub inner: Option<S>,
    problems: std::sync::Mutex<Vec<Problem>>,
}

impl<S: Solver> Recorder<S> {
    /// Records and answers with `inner`.
    pub fn new(inner: Option<S>) -> Recorder<S> {
        Recorder {
            inner,
            problems: std::sync::Mutex::new(Vec::new()),
        }
    }

    /// The problems asked so far, in order.
    pub fn take(&self) -> Vec<Problem> {
        std::mem::take(&mut self.problems.lock().unwrap_or_else(|e| e.into_inner()))
    }
}

impl<S: Solver> Solver for Recorder<S> {
    fn parallel(&self) -> bool {
        false
    }

    fn solve(&self, p: &Problem) -> Answer {
        self.problems
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(p.clone());
        match &self.inner {
            Some(s) => s.solve(p),
            None => Answer::Unsat,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::smt::Problem;

    #[test]
    fn z3_answers_sat_unsat_and_optimises() {
        let z3 = Z3::default();
        let mut p = Problem::new("t");
        let x = p.real("x");
        let b = p.boolean("b");
        p.assert("", Term::var(x).gt(Term::num(0.25)));
        p.assert("", Formula::Bool(b).iff(Term::var(x).gt(Term::num(1.0))));
        let Answer::Sat(v) = z3.solve(&p) else {
            unreachable!("sat")
        };
        assert!(v[0] > 0.25 && (v[1] == 1.0) == (v[0] > 1.0), "{v:?}");
        let mut q = p.clone();
        q.objective = Some(Objective::Maximize(Term::var(x)));
        q.assert("", Term::var(x).le(Term::num(0.75)));
        assert_eq!(z3.solve(&q), Answer::Sat(vec![0.75, 0.0]));
        p.assert("", Term::var(x).lt(Term::num(0.1)));
        assert_eq!(z3.solve(&p), Answer::Unsat);
        p.assert("", Term::num(f64::INFINITY).lt(Term::var(x)));
        assert!(matches!(z3.solve(&p), Answer::Unknown(_)));
    }
}
