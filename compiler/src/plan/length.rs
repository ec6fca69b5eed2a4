//! The least length of any plan: a run ends accepting only once every
//! subformula open at its start is `sat`, which needs the run's time to
//! reach that subformula's lower bound `a` (and, for a bounded `G`, to pass
//! its window end `b`). No step lasts longer than the transition system's
//! longest transition, so a plan has at least `(T − τ₀) / d_max` steps, and
//! each of its steps is a label the search creates. When that count is past
//! the search's label budget, no search within it can end accepting: the
//! searches stop at once (M0524 naming the subformula) instead of spending
//! the whole budget first (`F[1e8, 1e9] c` with 0.25 s transitions).

use super::{Product, Start};
use crate::mitl::Subformula;
use crate::tahd::{Eval, LocationId};

/// Why no plan fits a search's label budget, found before searching.
#[derive(Clone, Debug)]
pub struct TooLong<'a> {
    /// The open subformula whose constant sets the least duration.
    pub sub: &'a Subformula,
    /// The time a plan must reach, in seconds from time 0.
    pub until: f64,
    /// The longest step of the transition system, in seconds.
    pub longest: f64,
    /// The fewest steps a plan can take (may be infinite in `f64`).
    pub steps: f64,
}

impl Product<'_> {
    /// The longest step a run of this product can take: the transition
    /// system's longest transition, or a first step from where the agent is.
    pub fn longest_step(&self) -> f64 {
        *self.longest.get_or_init(|| {
            self.from_here
                .iter()
                .flat_map(|(_, steps)| steps.iter().map(|&(_, d)| d))
                .filter(|d| d.is_finite())
                .fold(self.wts.longest(), f64::max)
        })
    }

    /// The subformula not yet `sat` in `loc` with the largest constant a
    /// later arrival can still matter for (its lower bound, or a `G`'s
    /// window end), and that constant: what `T*(s)` (`search.rs`) and the
    /// least plan length are made of.
    pub(super) fn latest_open(&self, loc: LocationId) -> Option<(&Subformula, f64)> {
        self.tahd
            .monitors
            .iter()
            .zip(self.tahd.eval(loc))
            .filter(|(_, e)| **e != Eval::Sat)
            .map(|(m, _)| (&m.sub, super::later_is_never_better_after(&m.sub)))
            .max_by(|x, y| x.1.total_cmp(&y.1))
    }

    /// `Some` when every plan from `start` has more steps than `budget`
    /// labels can hold (module docs).
    pub fn too_long(&self, start: &Start, budget: usize) -> Option<TooLong<'_>> {
        let longest = self.longest_step();
        if longest <= 0.0 {
            return None;
        }
        let (sub, until) = self.latest_open(start.state.location)?;
        let steps = ((until - start.tau) / longest).floor();
        // The start label is one of the budget's labels too.
        (steps >= budget as f64).then_some(TooLong {
            sub,
            until,
            longest,
            steps,
        })
    }
}
