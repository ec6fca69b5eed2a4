//! Following a real run through the product: where the automaton is after
//! each entry an agent makes, what the run has cost and whether it may end
//! there. The runtime's monitor, `learn`'s followed run and a trace's real
//! costs read entries with these, by the searches' own rules (§4, §12.4).
//!
//! Without nested conjuncts the automaton is a TAhd location. With them it
//! is also every obligations state the entries so far can have led to (one
//! per choice of witnesses and sides of `||` still open, §12.3), each a
//! [`Branch`] with the costs of the run read that way: the run is broken
//! only when no branch is left, it may end when one accepts, and it costs
//! the least of them.

use super::{step_cost, Product, Start, State};
use crate::model::RegionId;
use crate::obligations::{Overflow, State as Obligations, MAX_NESTED_CHOICES};
use crate::tahd::Step;

/// One reading of a run by the nested conjuncts, with the run's costs read
/// that way (the flat subformulas' included).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Branch {
    /// The obligations pending after the last entry.
    pub obligations: Obligations,
    /// `dc` accrued.
    pub dc: f64,
    /// `dd` accrued.
    pub dd: f64,
}

/// Why an entry cannot be read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Broken {
    /// It violates a flat hard subformula (the index of its monitor).
    Flat(usize),
    /// Every reading of the nested conjuncts breaks the hard part.
    Nested,
    /// The automaton has no such step.
    Unreachable,
    /// Reading it would go past a limit of the obligations.
    Overflow(Overflow),
}

impl Product<'_> {
    /// The run at the mission's start: the start region entered at 0, with
    /// every reading of it by the nested conjuncts.
    pub fn begin(&self) -> Result<Start, Broken> {
        let start = self.flat_start()?;
        let r = start.state.region;
        let obligations = match &self.nested {
            None => None,
            Some(_) => {
                let states = self
                    .nested_starts(r, 0.0)
                    .ok_or(Broken::Overflow(Overflow::Choices))?;
                if states.is_empty() {
                    return Err(Broken::Nested);
                }
                let branches = states
                    .into_iter()
                    .map(|obligations| Branch {
                        obligations,
                        dc: 0.0,
                        dd: 0.0,
                    })
                    .collect();
                Some(branches)
            }
        };
        Ok(Start {
            obligations,
            ..start
        })
    }

    /// The start region entered at 0 by the TAhd alone.
    pub(super) fn flat_start(&self) -> Result<Start, Broken> {
        let r = self.agent.start;
        let location = match self
            .tahd
            .step(self.tahd.initial(), &|p| self.mission.holds(p, r), 0.0)
        {
            Step::To(l) => l,
            Step::Hard(i) => return Err(Broken::Flat(i)),
            Step::Unreachable => return Err(Broken::Unreachable),
        };
        Ok(Start {
            state: State {
                region: r,
                location,
            },
            tau: 0.0,
            dc: 0.0,
            dd: 0.0,
            obligations: None,
        })
    }

    /// The run of `s` (its last entry at `s.tau`) after staying in its
    /// region until `t`: the stay's costs added, and the clocks as a search
    /// starting at `t` reads them.
    pub fn stay(&self, s: &Start, t: f64) -> Start {
        let t = t.max(s.tau);
        let (dc, dd) = step_cost(self.tahd, s.state.location, s.tau, t);
        let obligations = match (&self.nested, &s.obligations) {
            (Some(f), Some(bs)) => Some(
                bs.iter()
                    .map(|b| {
                        let (c, d) = self.branch_cost(b, s, t);
                        Branch {
                            obligations: f.shifted(&b.obligations, t - s.tau),
                            dc: c,
                            dd: d,
                        }
                    })
                    .collect(),
            ),
            _ => s.obligations.clone(),
        };
        Start {
            state: s.state,
            tau: t,
            dc: s.dc + dc,
            dd: s.dd + dd,
            obligations,
        }
    }

    /// The run of `s` after entering `r` at `t` (`t ≥ s.tau`, the last
    /// entry's time), or why that entry cannot be read.
    pub fn advance(&self, s: &Start, r: RegionId, t: f64) -> Result<Start, Broken> {
        let holds = |p| self.mission.holds(p, r);
        let location = match self.tahd.step(s.state.location, &holds, t) {
            Step::To(l) => l,
            Step::Hard(i) => return Err(Broken::Flat(i)),
            Step::Unreachable => return Err(Broken::Unreachable),
        };
        let flat = step_cost(self.tahd, s.state.location, s.tau, t);
        let obligations = match (&self.nested, &s.obligations) {
            (Some(f), Some(bs)) => {
                let mut out: Vec<Branch> = Vec::new();
                let mut next = Vec::new();
                for b in bs {
                    let (dc, dd) = self.branch_cost(b, s, t);
                    f.enter(&b.obligations, s.tau, false, &holds, t, &mut next)
                        .map_err(Broken::Overflow)?;
                    for o in next.drain(..) {
                        keep(
                            &mut out,
                            Branch {
                                obligations: o,
                                dc,
                                dd,
                            },
                        );
                    }
                    if out.len() > MAX_NESTED_CHOICES {
                        return Err(Broken::Overflow(Overflow::Choices));
                    }
                }
                if out.is_empty() {
                    return Err(Broken::Nested);
                }
                Some(out)
            }
            _ => s.obligations.clone(),
        };
        Ok(Start {
            state: State {
                region: r,
                location,
            },
            tau: t,
            dc: s.dc + flat.0,
            dd: s.dd + flat.1,
            obligations,
        })
    }

    /// Whether the run may end at `s`: the TAhd location accepts and, with
    /// nested conjuncts, so does one of its readings.
    pub fn run_accepts(&self, s: &Start) -> bool {
        self.tahd.accepting(s.state.location)
            && match (&self.nested, &s.obligations) {
                (Some(f), Some(bs)) => bs.iter().any(|b| f.accepting(&b.obligations)),
                _ => true,
            }
    }

    /// Whether staying in the region of `s` until `t` passes a hard
    /// deadline of every reading of its nested conjuncts (false without
    /// them: the TAhd says so by reading the region again).
    pub fn nested_deadline_passed(&self, s: &Start, t: f64) -> bool {
        match (&self.nested, &s.obligations) {
            (Some(f), Some(bs)) => bs.iter().all(|b| f.hard_overdue(&b.obligations, s.tau, t)),
            _ => false,
        }
    }

    /// For each `F` and `U` of the nested conjuncts (in node order),
    /// whether some reading of `s` has no instance of it waiting with its
    /// clock forgotten: on an infinite run each must reach such a state
    /// again and again (§12.5). Empty without nested conjuncts.
    pub fn eventualities_fed(&self, s: &Start) -> Vec<bool> {
        match (&self.nested, &s.obligations) {
            (Some(f), Some(bs)) => f
                .eventualities()
                .into_iter()
                .map(|n| bs.iter().any(|b| !f.waits_forever(&b.obligations, n)))
                .collect(),
            _ => Vec::new(),
        }
    }

    /// The run's `(dc, dd)` for preference `h`: with nested conjuncts, its
    /// cheapest reading's among those that accept, or among all of them
    /// when none does (a run still under way).
    pub fn run_costs(&self, s: &Start, h: f64) -> (f64, f64) {
        match (&self.nested, &s.obligations) {
            (Some(f), Some(bs)) => bs
                .iter()
                .filter(|b| {
                    !bs.iter().any(|b| f.accepting(&b.obligations)) || f.accepting(&b.obligations)
                })
                .map(|b| (b.dc, b.dd))
                .min_by(|x, y| (h * x.0 + (1.0 - h) * x.1).total_cmp(&(h * y.0 + (1.0 - h) * y.1)))
                .unwrap_or((s.dc, s.dd)),
            _ => (s.dc, s.dd),
        }
    }

    /// A branch's costs after the step from `s`'s last entry to `t`.
    fn branch_cost(&self, b: &Branch, s: &Start, t: f64) -> (f64, f64) {
        let (dc, dd) = self.pair_step_cost(s.state.location, Some(&b.obligations), s.tau, t);
        (b.dc + dc, b.dd + dd)
    }
}

/// Adds `b` to `out` unless a branch of the same obligations costs no more
/// in both `dc` and `dd`; drops those it costs no more than.
fn keep(out: &mut Vec<Branch>, b: Branch) {
    let same = |o: &Branch| o.obligations == b.obligations;
    if out.iter().any(|o| same(o) && o.dc <= b.dc && o.dd <= b.dd) {
        return;
    }
    out.retain(|o| !(same(o) && b.dc <= o.dc && b.dd <= o.dd));
    out.push(b);
}
