//! One subformula's monitor (SEMANTICS.md §3): its evaluations, clocks and
//! step on the truth values of its propositional inputs at a time.

use super::{cover, Interval, LocalEdge};
use crate::mitl::{Beta, Class, Form, Part, Subformula, TIME_EPS};

/// The evaluation of one subformula in a location (Definitions 11-12).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Eval {
    /// Not yet decided.
    Unc,
    /// Satisfied.
    Sat,
    /// Violated (soft only).
    Vio,
    /// Soft `U`: the `β1` part is violated.
    VioB1,
    /// Soft `U`: the deadline has passed.
    VioDeadline,
    /// Soft `U`: both.
    VioBoth,
}

impl Eval {
    /// The name used in exports.
    pub fn as_str(self) -> &'static str {
        match self {
            Eval::Unc => "unc",
            Eval::Sat => "sat",
            Eval::Vio => "vio",
            Eval::VioB1 => "vio_b1",
            Eval::VioDeadline => "vio_deadline",
            Eval::VioBoth => "vio_both",
        }
    }
}

/// Time relative to a subformula's interval.
#[derive(Clone, Copy, Debug)]
struct Times {
    ge_a: bool,
    le_b: bool,
}

fn times(s: &Subformula, tau: f64) -> Times {
    Times {
        ge_a: tau >= s.a - TIME_EPS,
        le_b: tau <= s.b + TIME_EPS,
    }
}

/// One subformula's monitor: its evaluations, clocks and step.
#[derive(Clone, Debug)]
pub struct Monitor {
    /// The subformula.
    pub sub: Subformula,
    /// Clock of the upper bound `b` (`x{i}`), when `b < ∞`.
    pub upper_clock: Option<String>,
    /// Clock of the lower bound `a` (`y{i}`), when `a > 0`.
    pub lower_clock: Option<String>,
}

impl Monitor {
    pub(super) fn new(id: usize, sub: Subformula) -> Monitor {
        let timed = !matches!(sub.form, Form::Initial(_));
        let upper_clock = (timed && sub.b.is_finite()).then(|| format!("x{id}"));
        let lower_clock = (timed && sub.a > 0.0).then(|| format!("y{id}"));
        Monitor {
            sub,
            upper_clock,
            lower_clock,
        }
    }

    /// The clocks, upper first.
    pub fn clocks(&self) -> Vec<&str> {
        self.upper_clock
            .iter()
            .chain(self.lower_clock.iter())
            .map(String::as_str)
            .collect()
    }

    /// Its inputs: `β`, or `β1` and `β2` of an until.
    pub fn input_pair(&self) -> (&Beta, Option<&Beta>) {
        match &self.sub.form {
            Form::Eventually(b) | Form::Always(b) | Form::Initial(b) => (b, None),
            Form::Until(b1, b2) => (b1, Some(b2)),
        }
    }

    /// The propositional inputs: `[β]`, or `[β1, β2]` for `U`.
    pub fn inputs(&self) -> Vec<&Beta> {
        match &self.sub.form {
            Form::Eventually(b) | Form::Always(b) | Form::Initial(b) => vec![b],
            Form::Until(b1, b2) => vec![b1, b2],
        }
    }

    pub(super) fn soft(&self) -> bool {
        self.sub.part == Part::Soft
    }

    /// One monitor step (SEMANTICS.md §3) on the truth values of the
    /// inputs at time `tau`; `None` is a hard violation.
    pub fn step(&self, e: Eval, inputs: &[bool], tau: f64) -> Option<Eval> {
        self.step_at(e, inputs, times(&self.sub, tau))
    }

    /// Whether `τ ≥ a` and `τ ≤ b` (within [`TIME_EPS`]): all a step needs
    /// of the time.
    pub(super) fn time_bits(&self, tau: f64) -> (bool, bool) {
        let t = times(&self.sub, tau);
        (t.ge_a, t.le_b)
    }

    /// [`Monitor::step`] given [`Monitor::time_bits`].
    pub(super) fn step_bits(
        &self,
        e: Eval,
        inputs: &[bool],
        (ge_a, le_b): (bool, bool),
    ) -> Option<Eval> {
        self.step_at(e, inputs, Times { ge_a, le_b })
    }

    fn step_at(&self, e: Eval, inputs: &[bool], t: Times) -> Option<Eval> {
        use Eval::*;
        let soft = self.soft();
        let b = inputs.first().copied().unwrap_or(true);
        Some(match &self.sub.form {
            Form::Initial(_) => match e {
                Unc if b => Sat,
                Unc if soft => Vio,
                Unc => return None,
                other => other,
            },
            Form::Eventually(_) => match e {
                Sat => Sat,
                Vio => {
                    if b {
                        Sat
                    } else {
                        Vio
                    }
                }
                _ if b && t.ge_a && (t.le_b || soft) => Sat,
                _ if !t.le_b && soft => Vio,
                _ if !t.le_b => return None,
                _ => Unc,
            },
            Form::Always(_) => match e {
                Sat => Sat,
                _ if !t.le_b => Sat,
                _ if !b && t.ge_a && soft => Vio,
                _ if !b && t.ge_a => return None,
                // unc stays unc; vio recovers when β holds again.
                Vio if !b => Vio,
                _ => Unc,
            },
            Form::Until(..) => {
                let b2 = inputs.get(1).copied().unwrap_or(true);
                let b1 = b;
                match e {
                    Sat => Sat,
                    _ if b2 && t.ge_a && (t.le_b || soft) => Sat,
                    _ if !soft && (!b1 || !t.le_b) => return None,
                    _ => match (!b1, !t.le_b) {
                        (false, false) => Unc,
                        (true, false) => VioB1,
                        (false, true) => VioDeadline,
                        (true, true) => VioBoth,
                    },
                }
            }
        })
    }

    /// Every evaluation the monitor has (the factor of the location bound).
    pub fn evaluations(&self) -> Vec<Eval> {
        use Eval::*;
        let soft = self.soft();
        let bounded = self.sub.b.is_finite();
        match &self.sub.form {
            Form::Initial(_) if soft => vec![Unc, Sat, Vio],
            Form::Initial(_) => vec![Unc, Sat],
            Form::Eventually(_) if soft && bounded => vec![Unc, Sat, Vio],
            Form::Eventually(_) => vec![Unc, Sat],
            Form::Always(_) => match (soft, bounded) {
                (true, true) => vec![Unc, Sat, Vio],
                (false, true) => vec![Unc, Sat],
                (true, false) => vec![Unc, Vio],
                (false, false) => vec![Unc],
            },
            Form::Until(..) => match (soft, bounded) {
                (true, true) => vec![Unc, Sat, VioB1, VioDeadline, VioBoth],
                (true, false) => vec![Unc, Sat, VioB1],
                (false, _) => vec![Unc, Sat],
            },
        }
    }

    /// Contribution to `ḋc` (a soft temporally bounded subformula in `vio`).
    pub(super) fn dc(&self, e: Eval) -> u32 {
        let counted = self.soft() && self.sub.class == Class::TemporallyBounded;
        u32::from(counted && matches!(e, Eval::Vio | Eval::VioDeadline | Eval::VioBoth))
    }

    /// Whether it makes `ḋd = 1` (a soft non-temporally bounded part in `vio`).
    pub(super) fn dd(&self, e: Eval) -> bool {
        self.soft()
            && match self.sub.form {
                Form::Always(_) => self.sub.class == Class::TypeII && e == Eval::Vio,
                Form::Until(..) => matches!(e, Eval::VioB1 | Eval::VioBoth),
                _ => false,
            }
    }

    /// Whether the evaluation is acceptable in an accepting location.
    pub(super) fn accepts(&self, e: Eval) -> bool {
        match (&self.sub.form, self.sub.class) {
            (Form::Initial(_), _) => e != Eval::Unc,
            (_, Class::TypeII) => e == Eval::Unc,
            _ => e == Eval::Sat,
        }
    }

    /// The monitor's own time classes, in order: `(lo, lo_closed, hi,
    /// hi_closed)` intervals cut at `a` and `b`.
    pub(super) fn time_classes(&self) -> Vec<Interval> {
        let (a, b) = (self.sub.a, self.sub.b);
        let mut v = Vec::new();
        if matches!(self.sub.form, Form::Initial(_)) {
            return vec![Interval::ALL];
        }
        if a > 0.0 {
            v.push(Interval {
                lo: 0.0,
                lo_closed: true,
                hi: a,
                hi_closed: false,
            });
        }
        if b.is_finite() {
            v.push(Interval {
                lo: a,
                lo_closed: true,
                hi: b,
                hi_closed: true,
            });
            v.push(Interval {
                lo: b,
                lo_closed: false,
                hi: f64::INFINITY,
                hi_closed: false,
            });
        } else {
            v.push(Interval {
                lo: a,
                lo_closed: true,
                hi: f64::INFINITY,
                hi_closed: false,
            });
        }
        v
    }

    /// The monitor's local edges from `e`: each a target, a time interval
    /// and one cube over the inputs (`None` = either value).
    pub(super) fn local_edges(&self, e: Eval) -> Vec<LocalEdge> {
        let q = self.inputs().len();
        let classes = self.time_classes();
        // (target, merged interval) -> input vectors
        let mut groups: Vec<(Eval, Interval, Vec<Vec<bool>>)> = Vec::new();
        for bits in 0..(1u32 << q) {
            let v: Vec<bool> = (0..q).map(|i| bits & (1 << i) != 0).collect();
            // Merge consecutive time classes with the same outcome.
            let mut run: Option<(Option<Eval>, Interval)> = None;
            let mut runs = Vec::new();
            for c in &classes {
                let out = self.step(e, &v, c.representative());
                match &mut run {
                    Some((o, iv)) if *o == out => {
                        iv.hi = c.hi;
                        iv.hi_closed = c.hi_closed;
                    }
                    _ => {
                        if let Some(r) = run.take() {
                            runs.push(r);
                        }
                        run = Some((out, *c));
                    }
                }
            }
            runs.extend(run);
            for (out, iv) in runs {
                let Some(target) = out else { continue };
                match groups.iter_mut().find(|g| g.0 == target && g.1 == iv) {
                    Some(g) => g.2.push(v.clone()),
                    None => groups.push((target, iv, vec![v.clone()])),
                }
            }
        }
        let mut edges = Vec::new();
        for (target, interval, vs) in groups {
            for cube in cover(q, &vs) {
                edges.push(LocalEdge {
                    target,
                    interval,
                    cube,
                });
            }
        }
        edges
    }
}
