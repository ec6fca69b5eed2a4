//! The exact search's labels at one product state (§5 of
//! `docs/SEMANTICS.md`): those no other label of the state dominates.
//!
//! Dominance: `A` dominates `B` at the same state when `dh_A ≤ dh_B` and
//! either `τ_A = τ_B`, or `τ_A ≤ τ_B` and `τ_A ≥ T*(s)`. A [`Front`] keeps
//! the labels before `T*(s)` sorted by time (only a label at the same time
//! can dominate them), and those from `T*(s)` on as a staircase (time
//! ascending, `dh` strictly descending), so that a dominance test is two
//! binary searches, not a scan of the state.

use crate::mitl::TIME_EPS;

/// A kept label: its time and cost inline, so that dominance reads no label.
#[derive(Clone, Copy, Debug)]
pub(super) struct Kept {
    pub(super) tau: f64,
    pub(super) dh: f64,
    pub(super) id: u32,
}

/// The undominated labels of one product state (module docs).
#[derive(Debug, Default)]
pub(super) struct Front {
    /// Before the state's `T*`, by time.
    early: Vec<Kept>,
    /// From the state's `T*` on: time ascending, `dh` strictly descending.
    late: Vec<Kept>,
}

/// The first index of `v` whose time is at least `t`.
fn from_time(v: &[Kept], t: f64) -> usize {
    v.partition_point(|k| k.tau < t)
}

impl Front {
    /// Whether a kept label dominates one at `(tau, dh)`.
    pub(super) fn dominated(&self, tau: f64, dh: f64) -> bool {
        let lo = from_time(&self.early, tau - TIME_EPS);
        let same_time = self.early[lo..]
            .iter()
            .take_while(|k| k.tau <= tau + TIME_EPS)
            .any(|k| k.dh <= dh + TIME_EPS);
        // Every late label at or before `tau` (or at the same time) may
        // dominate; the last of them has the least `dh`.
        let n = self.late.partition_point(|k| k.tau <= tau + TIME_EPS);
        same_time || (n > 0 && self.late[n - 1].dh <= dh + TIME_EPS)
    }

    /// Keeps `k` (not dominated), dropping the labels it dominates into
    /// `killed`; `late` when `k` is at or after the state's `T*`.
    pub(super) fn insert(&mut self, k: Kept, late: bool, killed: &mut Vec<u32>) {
        let dominated = |o: &Kept| k.dh <= o.dh + TIME_EPS;
        // Early labels at the same time.
        let lo = from_time(&self.early, k.tau - TIME_EPS);
        let hi = lo
            + self.early[lo..]
                .iter()
                .take_while(|o| o.tau <= k.tau + TIME_EPS)
                .count();
        if self.early[lo..hi].iter().any(dominated) {
            let mut i = lo;
            let mut end = hi;
            while i < end {
                if dominated(&self.early[i]) {
                    killed.push(self.early.remove(i).id);
                    end -= 1;
                } else {
                    i += 1;
                }
            }
        }
        // Late labels from `k`'s time on (or at the same time): the staircase
        // makes those `k` dominates a contiguous run.
        let start = if late {
            from_time(&self.late, k.tau - TIME_EPS)
        } else {
            // An early `k` dominates only late labels at the same time, the
            // first of the staircase.
            0
        };
        let mut end = start;
        while end < self.late.len()
            && dominated(&self.late[end])
            && (late || self.late[end].tau <= k.tau + TIME_EPS)
        {
            end += 1;
        }
        killed.extend(self.late[start..end].iter().map(|o| o.id));
        if late {
            self.late.splice(start..end, [k]);
        } else {
            self.late.drain(start..end);
            let at = from_time(&self.early, k.tau);
            self.early.insert(at, k);
        }
    }
}
