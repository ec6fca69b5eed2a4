//! A small SMT problem language: linear real arithmetic with `ite`, Boolean
//! structure and an optional objective, and one nonlinear term (a product,
//! for the exact path between samples when `A = 0`). The encodings build these; a
//! [`Solver`](crate::solver::Solver) answers them; [`Problem::to_smtlib`]
//! prints them as SMT-LIB 2 (deterministically, for snapshots and for
//! running another solver by hand).
//!
//! Numbers are `f64`s and mean the exact decimal that Rust prints for them
//! (the shortest one that reads back as the same `f64`), so the printed
//! problem and the one the solver sees are the same problem.

use std::fmt::Write;

/// A variable of a problem (an index into its declarations).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Var(pub usize);

/// The sort of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sort {
    /// A real number.
    Real,
    /// A truth value.
    Bool,
}

/// A real-valued term.
#[derive(Clone, Debug, PartialEq)]
pub enum Term {
    /// `Σ c_i v_i + c`.
    Lin(Vec<(f64, Var)>, f64),
    /// `if f then a else b`.
    Ite(Box<Formula>, Box<Term>, Box<Term>),
    /// A sum of terms.
    Add(Vec<Term>),
    /// `c · t`.
    Mul(f64, Box<Term>),
    /// `a · b`: the one nonlinear term (the exact segment of a sample for
    /// `A = 0`, `λ (x⁺ − x)`); a problem with one is nonlinear real
    /// arithmetic.
    Prod(Box<Term>, Box<Term>),
}

/// Comparison operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cmp {
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `=`
    Eq,
    /// `>=`
    Ge,
    /// `>`
    Gt,
}

impl Cmp {
    fn smt(self) -> &'static str {
        match self {
            Cmp::Lt => "<",
            Cmp::Le => "<=",
            Cmp::Eq => "=",
            Cmp::Ge => ">=",
            Cmp::Gt => ">",
        }
    }
}

/// A Boolean formula.
#[derive(Clone, Debug, PartialEq)]
pub enum Formula {
    /// `true`
    True,
    /// `false`
    False,
    /// A Boolean variable.
    Bool(Var),
    /// `a ⋈ b`.
    Cmp(Cmp, Term, Term),
    /// All of them.
    And(Vec<Formula>),
    /// One of them.
    Or(Vec<Formula>),
    /// Not.
    Not(Box<Formula>),
    /// `a ⇒ b`.
    Implies(Box<Formula>, Box<Formula>),
    /// `a ⇔ b`.
    Iff(Box<Formula>, Box<Formula>),
}

impl Term {
    /// A constant.
    pub fn num(c: f64) -> Term {
        Term::Lin(Vec::new(), c)
    }

    /// A variable.
    pub fn var(v: Var) -> Term {
        Term::Lin(vec![(1.0, v)], 0.0)
    }

    /// `Σ coeffs[i] vars[i] + c`, dropping zero coefficients.
    pub fn lin(coeffs: impl IntoIterator<Item = (f64, Var)>, c: f64) -> Term {
        Term::Lin(coeffs.into_iter().filter(|(k, _)| *k != 0.0).collect(), c)
    }

    /// `if f then a else b`.
    pub fn ite(f: Formula, a: Term, b: Term) -> Term {
        Term::Ite(Box::new(f), Box::new(a), Box::new(b))
    }

    /// `self + other`.
    pub fn plus(self, other: Term) -> Term {
        Term::Add(vec![self, other])
    }

    /// `self − other`.
    pub fn minus(self, other: Term) -> Term {
        Term::Add(vec![self, Term::Mul(-1.0, Box::new(other))])
    }

    /// `c · self`.
    pub fn times(self, c: f64) -> Term {
        Term::Mul(c, Box::new(self))
    }

    /// `self · other` (nonlinear).
    pub fn product(self, other: Term) -> Term {
        Term::Prod(Box::new(self), Box::new(other))
    }

    /// Whether the term has a product of two terms.
    fn nonlinear(&self) -> bool {
        match self {
            Term::Lin(..) => false,
            Term::Ite(f, a, b) => f.nonlinear() || a.nonlinear() || b.nonlinear(),
            Term::Add(ts) => ts.iter().any(Term::nonlinear),
            Term::Mul(_, t) => t.nonlinear(),
            Term::Prod(..) => true,
        }
    }

    /// `max(self, other)`.
    pub fn max(self, other: Term) -> Term {
        Term::ite(self.clone().ge(other.clone()), self, other)
    }

    /// `min(self, other)`.
    pub fn min(self, other: Term) -> Term {
        Term::ite(self.clone().le(other.clone()), self, other)
    }

    /// `self ⋈ other`.
    pub fn cmp(self, op: Cmp, other: Term) -> Formula {
        Formula::Cmp(op, self, other)
    }

    /// `self <= other`.
    pub fn le(self, other: Term) -> Formula {
        self.cmp(Cmp::Le, other)
    }

    /// `self < other`.
    pub fn lt(self, other: Term) -> Formula {
        self.cmp(Cmp::Lt, other)
    }

    /// `self >= other`.
    pub fn ge(self, other: Term) -> Formula {
        self.cmp(Cmp::Ge, other)
    }

    /// `self > other`.
    pub fn gt(self, other: Term) -> Formula {
        self.cmp(Cmp::Gt, other)
    }

    /// `self = other`.
    pub fn eq(self, other: Term) -> Formula {
        self.cmp(Cmp::Eq, other)
    }

    /// Whether every number in the term is finite.
    fn finite(&self) -> bool {
        match self {
            Term::Lin(cs, c) => c.is_finite() && cs.iter().all(|(k, _)| k.is_finite()),
            Term::Ite(f, a, b) => f.finite() && a.finite() && b.finite(),
            Term::Add(ts) => ts.iter().all(Term::finite),
            Term::Mul(c, t) => c.is_finite() && t.finite(),
            Term::Prod(a, b) => a.finite() && b.finite(),
        }
    }

    /// Evaluates the term under an assignment.
    pub fn eval(&self, values: &[f64]) -> f64 {
        match self {
            Term::Lin(cs, c) => cs.iter().map(|(k, v)| k * values[v.0]).sum::<f64>() + c,
            Term::Ite(f, a, b) => {
                if f.eval(values) {
                    a.eval(values)
                } else {
                    b.eval(values)
                }
            }
            Term::Add(ts) => ts.iter().map(|t| t.eval(values)).sum(),
            Term::Mul(c, t) => c * t.eval(values),
            Term::Prod(a, b) => a.eval(values) * b.eval(values),
        }
    }
}

impl Formula {
    /// All of them (`true` when empty).
    pub fn and(fs: impl IntoIterator<Item = Formula>) -> Formula {
        let fs: Vec<Formula> = fs.into_iter().filter(|f| *f != Formula::True).collect();
        match fs.len() {
            0 => Formula::True,
            1 => fs.into_iter().next().unwrap_or(Formula::True),
            _ => Formula::And(fs),
        }
    }

    /// One of them (`false` when empty).
    pub fn or(fs: impl IntoIterator<Item = Formula>) -> Formula {
        let fs: Vec<Formula> = fs.into_iter().filter(|f| *f != Formula::False).collect();
        match fs.len() {
            0 => Formula::False,
            1 => fs.into_iter().next().unwrap_or(Formula::False),
            _ => Formula::Or(fs),
        }
    }

    /// Not.
    #[allow(clippy::should_implement_trait)]
    pub fn not(self) -> Formula {
        match self {
            Formula::True => Formula::False,
            Formula::False => Formula::True,
            Formula::Not(f) => *f,
            f => Formula::Not(Box::new(f)),
        }
    }

    /// `self ⇒ other`.
    pub fn implies(self, other: Formula) -> Formula {
        Formula::Implies(Box::new(self), Box::new(other))
    }

    /// `self ⇔ other`.
    pub fn iff(self, other: Formula) -> Formula {
        Formula::Iff(Box::new(self), Box::new(other))
    }

    /// A constant truth value.
    pub fn constant(b: bool) -> Formula {
        if b {
            Formula::True
        } else {
            Formula::False
        }
    }

    fn finite(&self) -> bool {
        match self {
            Formula::True | Formula::False | Formula::Bool(_) => true,
            Formula::Cmp(_, a, b) => a.finite() && b.finite(),
            Formula::And(fs) | Formula::Or(fs) => fs.iter().all(Formula::finite),
            Formula::Not(f) => f.finite(),
            Formula::Implies(a, b) | Formula::Iff(a, b) => a.finite() && b.finite(),
        }
    }

    /// Whether a term of the formula has a product of two terms.
    fn nonlinear(&self) -> bool {
        match self {
            Formula::True | Formula::False | Formula::Bool(_) => false,
            Formula::Cmp(_, a, b) => a.nonlinear() || b.nonlinear(),
            Formula::And(fs) | Formula::Or(fs) => fs.iter().any(Formula::nonlinear),
            Formula::Not(f) => f.nonlinear(),
            Formula::Implies(a, b) | Formula::Iff(a, b) => a.nonlinear() || b.nonlinear(),
        }
    }

    /// Evaluates the formula under an assignment (Booleans are 0/1).
    pub fn eval(&self, values: &[f64]) -> bool {
        match self {
            Formula::True => true,
            Formula::False => false,
            Formula::Bool(v) => values[v.0] != 0.0,
            Formula::Cmp(op, a, b) => {
                let (a, b) = (a.eval(values), b.eval(values));
                match op {
                    Cmp::Lt => a < b,
                    Cmp::Le => a <= b,
                    Cmp::Eq => a == b,
                    Cmp::Ge => a >= b,
                    Cmp::Gt => a > b,
                }
            }
            Formula::And(fs) => fs.iter().all(|f| f.eval(values)),
            Formula::Or(fs) => fs.iter().any(|f| f.eval(values)),
            Formula::Not(f) => !f.eval(values),
            Formula::Implies(a, b) => !a.eval(values) || b.eval(values),
            Formula::Iff(a, b) => a.eval(values) == b.eval(values),
        }
    }
}

/// What to optimise.
#[derive(Clone, Debug, PartialEq)]
pub enum Objective {
    /// Make this as large as possible.
    Maximize(Term),
    /// Make this as small as possible.
    Minimize(Term),
}

/// A satisfiability (or optimisation) problem.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Problem {
    /// What it asks, for the SMT-LIB header.
    pub title: String,
    vars: Vec<(String, Sort)>,
    assertions: Vec<(String, Formula)>,
    /// An objective, if the problem is an optimisation.
    pub objective: Option<Objective>,
}

impl Problem {
    /// An empty problem.
    pub fn new(title: impl Into<String>) -> Problem {
        Problem {
            title: title.into(),
            ..Problem::default()
        }
    }

    /// Declares a real variable.
    pub fn real(&mut self, name: impl Into<String>) -> Var {
        self.declare(name.into(), Sort::Real)
    }

    /// Declares `n` real variables `name0 … name{n-1}`.
    pub fn reals(&mut self, name: &str, n: usize) -> Vec<Var> {
        (0..n).map(|i| self.real(format!("{name}{i}"))).collect()
    }

    /// Declares a Boolean variable.
    pub fn boolean(&mut self, name: impl Into<String>) -> Var {
        self.declare(name.into(), Sort::Bool)
    }

    fn declare(&mut self, name: String, sort: Sort) -> Var {
        self.vars.push((name, sort));
        Var(self.vars.len() - 1)
    }

    /// Asserts a formula, with a comment saying what it is.
    pub fn assert(&mut self, comment: impl Into<String>, f: Formula) {
        self.assertions.push((comment.into(), f));
    }

    /// The declared variables.
    pub fn vars(&self) -> &[(String, Sort)] {
        &self.vars
    }

    /// The assertions.
    pub fn assertions(&self) -> &[(String, Formula)] {
        &self.assertions
    }

    /// Whether every number in the problem is finite (a solver cannot take
    /// the others).
    pub fn finite(&self) -> bool {
        self.assertions.iter().all(|(_, f)| f.finite())
            && match &self.objective {
                None => true,
                Some(Objective::Maximize(t) | Objective::Minimize(t)) => t.finite(),
            }
    }

    /// Whether the problem has a product of two terms (nonlinear real
    /// arithmetic, `QF_NRA`; else linear, `QF_LRA`).
    pub fn nonlinear(&self) -> bool {
        self.assertions.iter().any(|(_, f)| f.nonlinear())
    }

    /// The problem as an SMT-LIB 2 script.
    pub fn to_smtlib(&self) -> String {
        let mut s = String::new();
        for line in self.title.lines() {
            let _ = writeln!(s, "; {line}");
        }
        s.push_str(if self.nonlinear() {
            "(set-logic QF_NRA)\n"
        } else {
            "(set-logic QF_LRA)\n"
        });
        for (name, sort) in &self.vars {
            let sort = match sort {
                Sort::Real => "Real",
                Sort::Bool => "Bool",
            };
            let _ = writeln!(s, "(declare-fun {name} () {sort})");
        }
        for (comment, f) in &self.assertions {
            if !comment.is_empty() {
                let _ = writeln!(s, "; {comment}");
            }
            s.push_str("(assert ");
            self.formula(&mut s, f);
            s.push_str(")\n");
        }
        // An objective is a z3 extension, not SMT-LIB 2.6: it is printed
        // as a comment, so the file stays a plain satisfiability problem any
        // solver reads (uncomment it for z3).
        match &self.objective {
            Some(Objective::Maximize(t)) => {
                s.push_str("; z3 objective: (maximize ");
                self.term(&mut s, t);
                s.push_str(")\n");
            }
            Some(Objective::Minimize(t)) => {
                s.push_str("; z3 objective: (minimize ");
                self.term(&mut s, t);
                s.push_str(")\n");
            }
            None => {}
        }
        s.push_str("(check-sat)\n(get-model)\n");
        s
    }

    fn term(&self, s: &mut String, t: &Term) {
        match t {
            Term::Lin(cs, c) => {
                let mut parts: Vec<String> = cs
                    .iter()
                    .map(|(k, v)| {
                        let name = &self.vars[v.0].0;
                        if *k == 1.0 {
                            name.clone()
                        } else {
                            format!("(* {} {name})", number(*k))
                        }
                    })
                    .collect();
                if *c != 0.0 || parts.is_empty() {
                    parts.push(number(*c));
                }
                if parts.len() == 1 {
                    s.push_str(&parts[0]);
                } else {
                    let _ = write!(s, "(+ {})", parts.join(" "));
                }
            }
            Term::Ite(f, a, b) => {
                s.push_str("(ite ");
                self.formula(s, f);
                s.push(' ');
                self.term(s, a);
                s.push(' ');
                self.term(s, b);
                s.push(')');
            }
            // SMT-LIB's `+` takes two terms or more.
            Term::Add(ts) if ts.is_empty() => s.push_str("0.0"),
            Term::Add(ts) if ts.len() == 1 => self.term(s, &ts[0]),
            Term::Add(ts) => {
                s.push_str("(+");
                for t in ts {
                    s.push(' ');
                    self.term(s, t);
                }
                s.push(')');
            }
            Term::Mul(c, t) => {
                let _ = write!(s, "(* {} ", number(*c));
                self.term(s, t);
                s.push(')');
            }
            Term::Prod(a, b) => {
                s.push_str("(* ");
                self.term(s, a);
                s.push(' ');
                self.term(s, b);
                s.push(')');
            }
        }
    }

    fn formula(&self, s: &mut String, f: &Formula) {
        match f {
            Formula::True => s.push_str("true"),
            Formula::False => s.push_str("false"),
            Formula::Bool(v) => s.push_str(&self.vars[v.0].0),
            Formula::Cmp(op, a, b) => {
                let _ = write!(s, "({} ", op.smt());
                self.term(s, a);
                s.push(' ');
                self.term(s, b);
                s.push(')');
            }
            // SMT-LIB's `and` and `or` take two formulas or more.
            Formula::And(fs) if fs.is_empty() => s.push_str("true"),
            Formula::Or(fs) if fs.is_empty() => s.push_str("false"),
            Formula::And(fs) | Formula::Or(fs) if fs.len() == 1 => self.formula(s, &fs[0]),
            Formula::And(fs) | Formula::Or(fs) => {
                s.push_str(if matches!(f, Formula::And(_)) {
                    "(and"
                } else {
                    "(or"
                });
                for g in fs {
                    s.push(' ');
                    self.formula(s, g);
                }
                s.push(')');
            }
            Formula::Not(g) => {
                s.push_str("(not ");
                self.formula(s, g);
                s.push(')');
            }
            Formula::Implies(a, b) | Formula::Iff(a, b) => {
                s.push_str(if matches!(f, Formula::Implies(..)) {
                    "(=> "
                } else {
                    "(= "
                });
                self.formula(s, a);
                s.push(' ');
                self.formula(s, b);
                s.push(')');
            }
        }
    }
}

/// An `f64` as an exact SMT-LIB decimal: `0.05`, `2.0`, `(- 1.5)`.
pub fn number(x: f64) -> String {
    let (num, den) = decimal(x);
    let digits = num.trim_start_matches('-');
    let text = if den == 0 {
        format!("{digits}.0")
    } else {
        let pad = den + 1;
        let padded = format!("{digits:0>pad$}");
        let (int, frac) = padded.split_at(padded.len() - den);
        format!("{int}.{frac}")
    };
    if num.starts_with('-') {
        format!("(- {text})")
    } else {
        text
    }
}

/// An `f64` as `(digits, k)` meaning `digits / 10^k`, exactly the decimal
/// Rust prints for it (which never uses an exponent).
pub fn decimal(x: f64) -> (String, usize) {
    let text = format!("{x}");
    match text.split_once('.') {
        None => (text, 0),
        Some((int, frac)) => {
            let sign = if int.starts_with('-') { "-" } else { "" };
            let int = int.trim_start_matches('-');
            let joined = format!("{int}{frac}");
            let trimmed = joined.trim_start_matches('0');
            let digits = if trimmed.is_empty() { "0" } else { trimmed };
            (format!("{sign}{digits}"), frac.len())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_exact_decimals() {
        assert_eq!(number(0.05), "0.05");
        assert_eq!(number(2.0), "2.0");
        assert_eq!(number(-1.5), "(- 1.5)");
        assert_eq!(number(0.0), "0.0");
        assert_eq!(number(-0.001), "(- 0.001)");
        assert_eq!(number(1e-7), "0.0000001");
        assert_eq!(number(123.456), "123.456");
        assert_eq!(decimal(-0.25), ("-25".into(), 2));
        assert_eq!(decimal(1e21), ("1000000000000000000000".into(), 0));
    }

    #[test]
    fn printing_and_evaluation_agree_on_a_small_problem() {
        let mut p = Problem::new("demo");
        let x = p.real("x");
        let b = p.boolean("b");
        let t = Term::ite(Formula::Bool(b), Term::var(x), Term::num(-2.0));
        p.assert("x is small", Term::lin([(2.0, x)], 1.0).le(Term::num(3.0)));
        p.assert("", t.clone().gt(Term::num(0.5)));
        let s = p.to_smtlib();
        assert!(s.contains("(declare-fun x () Real)"), "{s}");
        assert!(s.contains("(assert (<= (+ (* 2.0 x) 1.0) 3.0))"), "{s}");
        assert!(s.contains("(assert (> (ite b x (- 2.0)) 0.5))"), "{s}");
        assert!(t.eval(&[0.7, 1.0]) == 0.7 && t.eval(&[0.7, 0.0]) == -2.0);
        assert!(p.finite());
        p.assert("", Term::num(f64::NAN).le(Term::var(x)));
        assert!(!p.finite());
    }
}
