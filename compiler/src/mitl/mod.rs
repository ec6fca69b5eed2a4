//! MITL normalisation and classification (SEMANTICS.md §2).
//!
//! A formula is first put in negation normal form with the documented
//! rewrites (`¬F_I β → G_I ¬β`, `¬G_I β → F_I ¬β`, De Morgan, `a -> b` as
//! `¬a ∨ b`), then split at `&&` into subformulas. A subformula of the flat
//! fragment is `F_I β`, `G_I β`, `β1 U_I β2` or a propositional `β`;
//! anything else is a nested conjunct ([`Nested`], SEMANTICS.md §12), and a
//! negated `U` a diagnostic. Unbounded `G` over a
//! conjunction is split, `F_[0,b] true` and `G_I true` are dropped, `true U_I β`
//! is `F_I β`, and duplicates are removed (by canonical text).

use crate::ids::Prop;
use missionc_diagnostics::limits::MAX_TAHD_LOCATIONS;
use missionc_diagnostics::Span;
use std::fmt::Write;

mod normalise;
pub use normalise::Normaliser;

/// Times within this of a bound count as equal to it (SEMANTICS.md §5).
pub const TIME_EPS: f64 = 1e-9;

/// A propositional formula over the mission's propositions.
#[derive(Clone, Debug, PartialEq)]
pub enum Beta {
    /// `true`
    True,
    /// `false`
    False,
    /// A region or label.
    Atom(Prop),
    /// `!β`
    Not(Box<Beta>),
    /// `β && …`
    And(Vec<Beta>),
    /// `β || …`
    Or(Vec<Beta>),
}

impl Beta {
    /// Evaluates the formula in a region, given which propositions hold there.
    pub fn eval(&self, holds: &dyn Fn(Prop) -> bool) -> bool {
        match self {
            Beta::True => true,
            Beta::False => false,
            Beta::Atom(p) => holds(*p),
            Beta::Not(b) => !b.eval(holds),
            Beta::And(bs) => bs.iter().all(|b| b.eval(holds)),
            Beta::Or(bs) => bs.iter().any(|b| b.eval(holds)),
        }
    }

    /// Canonical text, with the fewest parentheses (`!` binds tightest, then
    /// `&&`, then `||`).
    pub fn text(&self, name: &dyn Fn(Prop) -> String) -> String {
        let mut s = String::new();
        self.write(&mut s, name, 0);
        s
    }

    fn write(&self, s: &mut String, name: &dyn Fn(Prop) -> String, ctx: u8) {
        // ctx: 0 top, 1 inside ||, 2 inside &&, 3 under !
        match self {
            Beta::True => s.push_str("true"),
            Beta::False => s.push_str("false"),
            Beta::Atom(p) => s.push_str(&name(*p)),
            Beta::Not(b) => {
                s.push('!');
                b.write(s, name, 3);
            }
            Beta::And(bs) | Beta::Or(bs) => {
                let (op, level) = if matches!(self, Beta::And(_)) {
                    (" && ", 2)
                } else {
                    (" || ", 1)
                };
                let paren = ctx > level || (ctx == 3);
                if paren {
                    s.push('(');
                }
                for (i, b) in bs.iter().enumerate() {
                    if i > 0 {
                        s.push_str(op);
                    }
                    b.write(s, name, level);
                }
                if paren {
                    s.push(')');
                }
            }
        }
    }
}

/// Which part of the specification a subformula belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Part {
    /// Must hold.
    Hard,
    /// Violate as little as possible.
    Soft,
}

impl Part {
    /// `"hard"` or `"soft"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Part::Hard => "hard",
            Part::Soft => "soft",
        }
    }
}

/// The class of a subformula (SEMANTICS.md §2, Table I).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Class {
    /// `b < ∞`.
    TemporallyBounded,
    /// `F`/`U` with `b = ∞`: never concluded violated, only satisfied.
    TypeI,
    /// `G` with `b = ∞`: never concluded satisfied, only violated.
    TypeII,
    /// Propositional: decided at τ_0.
    Initial,
}

impl Class {
    /// The name used in JSON and text output.
    pub fn as_str(self) -> &'static str {
        match self {
            Class::TemporallyBounded => "temporally_bounded",
            Class::TypeI => "type_i",
            Class::TypeII => "type_ii",
            Class::Initial => "initial",
        }
    }
}

/// The shape of a subformula of the fragment.
#[derive(Clone, Debug, PartialEq)]
pub enum Form {
    /// `F_[a,b] β`
    Eventually(Beta),
    /// `G_[a,b] β`
    Always(Beta),
    /// `β1 U_[a,b] β2`
    Until(Beta, Beta),
    /// `β`, decided at τ_0.
    Initial(Beta),
}

/// One conjunct of a normalised specification.
#[derive(Clone, Debug, PartialEq)]
pub struct Subformula {
    /// Its shape.
    pub form: Form,
    /// Interval lower end `a` (0 for `Initial`).
    pub a: f64,
    /// Interval upper end `b` (`f64::INFINITY` when unbounded).
    pub b: f64,
    /// Its class.
    pub class: Class,
    /// Hard or soft.
    pub part: Part,
    /// Canonical text, as `--emit mitl` prints it (`F[0, 0.5] c`).
    pub text: String,
    /// The source formula it came from.
    pub span: Span,
    /// The rewrites applied to get it, for `--emit mitl`.
    pub rewrites: Vec<&'static str>,
}

impl Subformula {
    /// How many evaluations the subformula's monitor has (SEMANTICS.md §3):
    /// the factor it contributes to the TAhd's location bound.
    pub fn evaluation_count(&self) -> u64 {
        let soft = self.part == Part::Soft;
        match (&self.form, self.class) {
            // unc, sat (+ vio when soft)
            (Form::Initial(_), _) => 2 + u64::from(soft),
            // unc, sat (+ vio when soft and bounded)
            (Form::Eventually(_), Class::TemporallyBounded) => 2 + u64::from(soft),
            (Form::Eventually(_), _) => 2,
            // bounded: unc, sat (+ vio); type II: unc (+ vio)
            (Form::Always(_), Class::TemporallyBounded) => 2 + u64::from(soft),
            (Form::Always(_), _) => 1 + u64::from(soft),
            // soft: unc, vio_β1, vio_deadline, both, sat; type I: unc, vio_β1, sat
            (Form::Until(..), Class::TemporallyBounded) => {
                if soft {
                    5
                } else {
                    2
                }
            }
            (Form::Until(..), _) => {
                if soft {
                    3
                } else {
                    2
                }
            }
        }
    }
}

/// A formula in negation normal form with temporal operators at any depth
/// (SEMANTICS.md §12): a conjunct outside the flat fragment.
#[derive(Clone, Debug, PartialEq)]
pub enum Tree {
    /// A propositional formula.
    Beta(Beta),
    /// `φ && ψ && …`
    And(Vec<Tree>),
    /// `φ || ψ || …`
    Or(Vec<Tree>),
    /// `F_[a,b] φ`
    F(f64, f64, Box<Tree>),
    /// `G_[a,b] φ`
    G(f64, f64, Box<Tree>),
    /// `φ U_[a,b] ψ`
    U(f64, f64, Box<Tree>, Box<Tree>),
}

impl Tree {
    /// Canonical text (`F[0, 10] (lab && F[0, 3] dock)`).
    pub fn text(&self, name: &dyn Fn(Prop) -> String) -> String {
        let iv = |a: f64, b: f64| {
            if a == 0.0 && b == f64::INFINITY {
                String::new()
            } else {
                format!("[{}, {}]", num(a), num(b))
            }
        };
        // Operands of `&&`, `||` and `U`, and bodies, in parentheses unless
        // atomic or a unary operator.
        let inner = |t: &Tree| match t {
            Tree::Beta(b) => wrap(b, name),
            Tree::F(..) | Tree::G(..) => t.text(name),
            _ => format!("({})", t.text(name)),
        };
        match self {
            Tree::Beta(b) => b.text(name),
            Tree::And(ts) => ts.iter().map(inner).collect::<Vec<_>>().join(" && "),
            Tree::Or(ts) => ts.iter().map(inner).collect::<Vec<_>>().join(" || "),
            Tree::F(a, b, t) => format!("F{} {}", iv(*a, *b), inner(t)),
            Tree::G(a, b, t) => format!("G{} {}", iv(*a, *b), inner(t)),
            Tree::U(a, b, l, r) => format!("{} U{} {}", inner(l), iv(*a, *b), inner(r)),
        }
    }
}

/// A conjunct with a temporal operator nested under another, or under
/// `||` (SEMANTICS.md §12): read by the obligations automaton
/// (`crate::obligations`), not by a monitor of the TAhd.
#[derive(Clone, Debug, PartialEq)]
pub struct Nested {
    /// The formula.
    pub tree: Tree,
    /// Hard or soft.
    pub part: Part,
    /// Canonical text, as `--emit mitl` prints it.
    pub text: String,
    /// The source formula it came from.
    pub span: Span,
    /// The rewrites applied to get it.
    pub rewrites: Vec<&'static str>,
}

/// A normalised specification part: its subformulas, in source order.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Spec {
    /// The conjuncts (empty means `true`).
    pub subformulas: Vec<Subformula>,
    /// The conjuncts outside the flat fragment (SEMANTICS.md §12).
    pub nested: Vec<Nested>,
    /// The `hard:`/`soft:` field, if given.
    pub span: Option<Span>,
}

/// Formats a number the way the language writes it (`1e307`, not its 308
/// digits, from 10¹⁶ on).
pub fn num(x: f64) -> String {
    if x == f64::INFINITY {
        "inf".into()
    } else if x.abs() >= 1e16 {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Parenthesises a propositional formula unless it is an atom or a negation.
fn wrap(b: &Beta, name: &dyn Fn(Prop) -> String) -> String {
    let t = b.text(name);
    match b {
        Beta::And(_) | Beta::Or(_) => format!("({t})"),
        _ => t,
    }
}

/// The help line of M0402 (a negated `U`).
pub const FRAGMENT_HELP: &str =
    "say what must hold instead with `F`, `G` and `U`: `!` moves inwards through `F`, `G`, `&&` and `||` \
(SEMANTICS.md §12.1), but a negated `U` would be a timed release, which the language does not have";

/// The TAhd location bound of an agent: the product of the evaluation counts
/// of its subformulas, saturating above [`MAX_TAHD_LOCATIONS`].
pub fn location_bound<'a>(subs: impl IntoIterator<Item = &'a Subformula>) -> u64 {
    subs.into_iter().fold(1u64, |acc, s| {
        acc.saturating_mul(s.evaluation_count())
            .min(MAX_TAHD_LOCATIONS + 1)
    })
}

/// How a hard subformula fares on the start region's labels at time 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StartVerdict {
    /// Not decided yet, or satisfied.
    Fine,
    /// Violated by reading `L(π_0)` at τ_0.
    Violated,
    /// A deadline of 0 that `L(π_0)` does not meet: no later observation can.
    DeadlineZero,
}

/// Evaluates one subformula on the start region at τ_0 (SEMANTICS.md §3: the
/// product starts with the location reached by reading `L(π_0)` at time 0).
pub fn at_start(s: &Subformula, holds: &dyn Fn(Prop) -> bool) -> StartVerdict {
    let at0 = s.a <= TIME_EPS;
    match &s.form {
        Form::Initial(b) => {
            if b.eval(holds) {
                StartVerdict::Fine
            } else {
                StartVerdict::Violated
            }
        }
        Form::Always(b) => {
            if at0 && !b.eval(holds) {
                StartVerdict::Violated
            } else {
                StartVerdict::Fine
            }
        }
        Form::Eventually(b) => {
            if s.b <= TIME_EPS && !(at0 && b.eval(holds)) {
                StartVerdict::DeadlineZero
            } else {
                StartVerdict::Fine
            }
        }
        Form::Until(b1, b2) => {
            if at0 && b2.eval(holds) {
                StartVerdict::Fine
            } else if !b1.eval(holds) {
                StartVerdict::Violated
            } else if s.b <= TIME_EPS {
                StartVerdict::DeadlineZero
            } else {
                StartVerdict::Fine
            }
        }
    }
}

/// A human-readable list of subformulas (`--emit mitl` text).
pub fn write_spec(out: &mut String, first_id: usize, spec: &Spec) {
    for (i, s) in spec.subformulas.iter().enumerate() {
        let _ = writeln!(
            out,
            "    [{}] {:<40} {}",
            first_id + i,
            s.text,
            s.class.as_str()
        );
        for r in &s.rewrites {
            let _ = writeln!(out, "          rewrite: {r}");
        }
    }
}
