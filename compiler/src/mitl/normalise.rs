//! Negation normal form with the documented rewrites (SEMANTICS.md §2) and
//! the split of a part into classified subformulas: the `Normaliser` the
//! checker runs on every `hard:` and `soft:` formula.

use super::*;
use crate::ids::Prop;
use missionc_diagnostics::{Code, Diagnostic, Span};
use missionc_grammar::ast::{Formula, FormulaKind, Interval, Node};

fn interval_text(a: f64, b: f64) -> String {
    if a == 0.0 && b == f64::INFINITY {
        String::new()
    } else {
        format!("[{}, {}]", num(a), num(b))
    }
}

/// Negation normal form, still possibly outside the fragment.
#[derive(Clone, Debug)]
enum N {
    True,
    False,
    Atom(Prop, bool),
    And(Vec<Nn>),
    Or(Vec<Nn>),
    F(f64, f64, Box<Nn>),
    G(f64, f64, Box<Nn>),
    U(f64, f64, Box<Nn>, Box<Nn>),
}

#[derive(Clone, Debug)]
struct Nn {
    n: N,
    span: Span,
    /// The operator that produced the node (for diagnostics).
    op: Span,
    rewrites: Vec<&'static str>,
}

impl Nn {
    fn temporal_op(&self) -> Option<Span> {
        match &self.n {
            N::F(..) | N::G(..) | N::U(..) => Some(self.op),
            N::And(ns) | N::Or(ns) => ns.iter().find_map(Nn::temporal_op),
            _ => None,
        }
    }

    fn beta(&self) -> Beta {
        match &self.n {
            N::True => Beta::True,
            N::False => Beta::False,
            N::Atom(p, true) => Beta::Atom(*p),
            N::Atom(p, false) => Beta::Not(Box::new(Beta::Atom(*p))),
            N::And(ns) => Beta::And(flatten(ns, true)),
            N::Or(ns) => Beta::Or(flatten(ns, false)),
            // Only called on propositional nodes.
            N::F(..) | N::G(..) | N::U(..) => Beta::False,
        }
    }
}

/// The formula of a node at any depth (§12): propositional parts as one
/// `β`, `&&`/`||` of the same kind spliced.
fn tree(n: &Nn) -> Tree {
    if n.temporal_op().is_none() {
        return Tree::Beta(n.beta());
    }
    let splice = |ns: &[Nn], and: bool| {
        let mut out = Vec::new();
        for m in ns {
            match (tree(m), and) {
                (Tree::And(ts), true) | (Tree::Or(ts), false) => out.extend(ts),
                (t, _) => out.push(t),
            }
        }
        out
    };
    match &n.n {
        N::And(ns) => Tree::And(splice(ns, true)),
        N::Or(ns) => Tree::Or(splice(ns, false)),
        N::F(a, b, body) => Tree::F(*a, *b, Box::new(tree(body))),
        N::G(a, b, body) => Tree::G(*a, *b, Box::new(tree(body))),
        N::U(a, b, l, r) => Tree::U(*a, *b, Box::new(tree(l)), Box::new(tree(r))),
        _ => Tree::Beta(n.beta()),
    }
}

/// Every rewrite applied inside a node.
fn all_rewrites(n: &Nn, out: &mut Vec<&'static str>) {
    for r in &n.rewrites {
        if !out.contains(r) {
            out.push(r);
        }
    }
    match &n.n {
        N::And(ns) | N::Or(ns) => ns.iter().for_each(|m| all_rewrites(m, out)),
        N::F(_, _, m) | N::G(_, _, m) => all_rewrites(m, out),
        N::U(_, _, l, r) => {
            all_rewrites(l, out);
            all_rewrites(r, out);
        }
        _ => {}
    }
}

/// The operands of an n-ary `&&` (or `||`), with nested ones of the same kind
/// spliced in, so that `G (a && (b && c))` splits into three.
fn flatten(ns: &[Nn], and: bool) -> Vec<Beta> {
    let mut out = Vec::with_capacity(ns.len());
    for n in ns {
        match (n.beta(), and) {
            (Beta::And(bs), true) | (Beta::Or(bs), false) => out.extend(bs),
            (b, _) => out.push(b),
        }
    }
    out
}

/// Normalises and classifies the formulas of one agent.
pub struct Normaliser<'a> {
    /// Resolves a proposition name (unknown names were reported before).
    pub resolve: &'a dyn Fn(&str) -> Option<Prop>,
    /// Prints a proposition.
    pub name: &'a dyn Fn(Prop) -> String,
    /// The source text (operators are quoted from it).
    pub source: &'a str,
    /// Diagnostics found.
    pub diagnostics: Vec<Diagnostic>,
    /// The conjuncts outside the flat fragment (§12), by [`Normaliser::normalise`].
    pub nested: Vec<Nested>,
}

impl Normaliser<'_> {
    fn op_text(&self, op: Span) -> &str {
        self.source.get(op.start..op.end).unwrap_or("?")
    }

    fn interval(&mut self, i: &Option<Node<Interval>>) -> Option<(f64, f64)> {
        let Some(i) = i else {
            return Some((0.0, f64::INFINITY));
        };
        let (a, b) = (i.node.lower.node, i.node.upper.node);
        let bad = |d: &mut Vec<Diagnostic>, span: Span, msg: String, help: &str| {
            d.push(Diagnostic::new(Code::BadInterval, span, msg).help(help));
        };
        if !a.is_finite() {
            bad(
                &mut self.diagnostics,
                i.node.lower.span,
                "an interval's lower end must be finite".into(),
                "only the upper end may be `inf`",
            );
            return None;
        }
        if a < 0.0 {
            bad(
                &mut self.diagnostics,
                i.node.lower.span,
                format!("interval starts at {}, before time 0", num(a)),
                "intervals need `0 <= a <= b`",
            );
            return None;
        }
        if b.is_nan() || b < a {
            let msg = if i.node.le {
                format!("interval `<= {}` ends before time 0", num(b))
            } else {
                format!("interval [{}, {}] ends before it starts", num(a), num(b))
            };
            bad(
                &mut self.diagnostics,
                i.span,
                msg,
                "intervals need `0 <= a <= b`",
            );
            return None;
        }
        Some((a, b))
    }

    /// NNF with the rewrites; `neg` is the `!` being pushed inwards, if any.
    fn nnf(&mut self, f: &Formula, neg: Option<Span>) -> Option<Nn> {
        let mk = |n: N, op: Span, rewrites: Vec<&'static str>| Nn {
            n,
            span: f.span,
            op,
            rewrites,
        };
        Some(match &f.kind {
            FormulaKind::True => mk(if neg.is_some() { N::False } else { N::True }, f.op, vec![]),
            FormulaKind::False => mk(if neg.is_some() { N::True } else { N::False }, f.op, vec![]),
            FormulaKind::Prop { name } => {
                mk(N::Atom((self.resolve)(name)?, neg.is_none()), f.op, vec![])
            }
            FormulaKind::Not { f: g } => {
                let inner = if neg.is_some() { None } else { Some(f.op) };
                let mut n = self.nnf(g, inner)?;
                if neg.is_some() {
                    n.rewrites.push("!!f → f");
                }
                n
            }
            FormulaKind::And { fs } | FormulaKind::Or { fs } => {
                let is_and = matches!(f.kind, FormulaKind::And { .. });
                let ns = fs
                    .iter()
                    .map(|g| self.nnf(g, neg))
                    .collect::<Option<Vec<_>>>()?;
                let (n, rw) = match (is_and, neg.is_some()) {
                    (true, false) => (N::And(ns), vec![]),
                    (false, false) => (N::Or(ns), vec![]),
                    (true, true) => (N::Or(ns), vec!["!(f && g) → !f || !g"]),
                    (false, true) => (N::And(ns), vec!["!(f || g) → !f && !g"]),
                };
                mk(n, neg.unwrap_or(f.op), rw)
            }
            FormulaKind::Implies { lhs, rhs } => {
                if let Some(negop) = neg {
                    let a = self.nnf(lhs, None)?;
                    let b = self.nnf(rhs, Some(negop))?;
                    mk(N::And(vec![a, b]), negop, vec!["!(f -> g) → f && !g"])
                } else {
                    let a = self.nnf(lhs, Some(f.op))?;
                    let b = self.nnf(rhs, None)?;
                    mk(N::Or(vec![a, b]), f.op, vec!["f -> g → !f || g"])
                }
            }
            FormulaKind::Eventually { interval, f: g } => {
                let (a, b) = self.interval(interval)?;
                let body = self.nnf(g, neg)?;
                match neg {
                    None => mk(N::F(a, b, Box::new(body)), f.op, vec![]),
                    Some(_) => mk(N::G(a, b, Box::new(body)), f.op, vec!["!F_I f → G_I !f"]),
                }
            }
            FormulaKind::Always { interval, f: g } => {
                let (a, b) = self.interval(interval)?;
                let body = self.nnf(g, neg)?;
                match neg {
                    None => mk(N::G(a, b, Box::new(body)), f.op, vec![]),
                    Some(_) => mk(N::F(a, b, Box::new(body)), f.op, vec!["!G_I f → F_I !f"]),
                }
            }
            FormulaKind::Until { interval, lhs, rhs } => {
                if let Some(negop) = neg {
                    self.diagnostics.push(
                        Diagnostic::new(
                            Code::TemporalUnderConnective,
                            negop,
                            format!(
                                "`{}` over `{}` cannot be rewritten into the fragment",
                                self.op_text(negop),
                                self.op_text(f.op)
                            ),
                        )
                        .label("negation here")
                        .with(f.op, "of this `U`")
                        .help(FRAGMENT_HELP),
                    );
                    return None;
                }
                let (a, b) = self.interval(interval)?;
                let l = self.nnf(lhs, None)?;
                let r = self.nnf(rhs, None)?;
                mk(N::U(a, b, Box::new(l), Box::new(r)), f.op, vec![])
            }
            FormulaKind::Error => return None,
        })
    }

    /// The `β` of a node without temporal operators (nested conjuncts are
    /// taken apart before, §12).
    fn propositional(&mut self, n: &Nn, _outer: Span) -> Option<Beta> {
        Some(n.beta())
    }

    fn split(&mut self, n: Nn, part: Part, out: &mut Vec<Subformula>) {
        let name = self.name;
        let sub = |form: Form,
                   a: f64,
                   b: f64,
                   class: Class,
                   text: String,
                   span: Span,
                   rewrites: Vec<&'static str>| {
            Subformula {
                form,
                a,
                b,
                class,
                part,
                text,
                span,
                rewrites,
            }
        };
        let bounded = |b: f64| {
            if b.is_finite() {
                Class::TemporallyBounded
            } else {
                Class::TypeI
            }
        };
        // A temporal operator under another, or under `||`: a nested
        // conjunct (§12), read by the obligations automaton.
        let nested = match &n.n {
            N::F(_, _, body) | N::G(_, _, body) => body.temporal_op().is_some(),
            N::U(_, _, l, r) => l.temporal_op().is_some() || r.temporal_op().is_some(),
            N::Or(ns) => ns.iter().any(|m| m.temporal_op().is_some()),
            _ => false,
        };
        if nested {
            let t = tree(&n);
            let mut rewrites = Vec::new();
            all_rewrites(&n, &mut rewrites);
            self.nested.push(Nested {
                text: t.text(name),
                tree: t,
                part,
                span: n.span,
                rewrites,
            });
            return;
        }
        match n.n {
            N::And(ns) => {
                for mut m in ns {
                    m.rewrites.extend(n.rewrites.iter().copied());
                    self.split(m, part, out);
                }
            }
            N::True => {}
            N::F(a, b, ref body) => {
                let Some(beta) = self.propositional(body, n.op) else {
                    return;
                };
                if beta == Beta::True && a == 0.0 {
                    return; // F_[0,b] true holds at τ_0
                }
                let text = format!("F{} {}", interval_text(a, b), wrap(&beta, name));
                let mut rw = n.rewrites.clone();
                rw.extend(body.rewrites.iter().copied());
                out.push(sub(
                    Form::Eventually(beta),
                    a,
                    b,
                    bounded(b),
                    text,
                    n.span,
                    rw,
                ));
            }
            N::G(a, b, ref body) => {
                let Some(beta) = self.propositional(body, n.op) else {
                    return;
                };
                let mut rw = n.rewrites.clone();
                rw.extend(body.rewrites.iter().copied());
                let parts = match beta {
                    Beta::True => return,
                    Beta::And(bs) if b == f64::INFINITY => {
                        rw.push("G (f && g) → G f && G g");
                        bs
                    }
                    beta => vec![beta],
                };
                for beta in parts {
                    if beta == Beta::True {
                        continue;
                    }
                    let class = if b.is_finite() {
                        Class::TemporallyBounded
                    } else {
                        Class::TypeII
                    };
                    let text = format!("G{} {}", interval_text(a, b), wrap(&beta, name));
                    out.push(sub(
                        Form::Always(beta),
                        a,
                        b,
                        class,
                        text,
                        n.span,
                        rw.clone(),
                    ));
                }
            }
            N::U(a, b, ref l, ref r) => {
                let (Some(bl), Some(br)) =
                    (self.propositional(l, n.op), self.propositional(r, n.op))
                else {
                    return;
                };
                let mut rw = n.rewrites.clone();
                if bl == Beta::True {
                    if br == Beta::True && a == 0.0 {
                        return;
                    }
                    rw.push("true U_I f → F_I f");
                    let text = format!("F{} {}", interval_text(a, b), wrap(&br, name));
                    out.push(sub(
                        Form::Eventually(br),
                        a,
                        b,
                        bounded(b),
                        text,
                        n.span,
                        rw,
                    ));
                    return;
                }
                let text = format!(
                    "{} U{} {}",
                    wrap(&bl, name),
                    interval_text(a, b),
                    wrap(&br, name)
                );
                out.push(sub(Form::Until(bl, br), a, b, bounded(b), text, n.span, rw));
            }
            N::Or(_) | N::False | N::Atom(..) => {
                // Propositional, decided at τ_0 (a disjunction with a
                // temporal operator is a nested conjunct, taken above).
                let beta = n.beta();
                let text = beta.text(name);
                out.push(sub(
                    Form::Initial(beta),
                    0.0,
                    0.0,
                    Class::Initial,
                    text,
                    n.span,
                    n.rewrites.clone(),
                ));
            }
        }
    }

    /// Normalises one `hard:`/`soft:` formula into its subformulas.
    pub fn normalise(&mut self, f: &Formula, part: Part) -> Option<Vec<Subformula>> {
        let before = self.diagnostics.len();
        let n = self.nnf(f, None)?;
        let mut out = Vec::new();
        self.split(n, part, &mut out);
        if self.diagnostics.len() > before {
            return None;
        }
        let mut seen = std::collections::HashSet::new();
        out.retain(|s| seen.insert(s.text.clone()));
        let mut seen = std::collections::HashSet::new();
        self.nested.retain(|s| seen.insert(s.text.clone()));
        Some(out)
    }
}
