//! Checks that are one problem up to a translation. With `A = 0` the closed
//! loop commutes with translations (`u_r = k B⁺ (c − x)` and the path is
//! `x + τ B u`), so a step whose geometry — source, target, targets and
//! forbidden boxes — is an **exact** translate of one already proved is
//! proved by that proof. On a grid of equal cells most steps of a large map
//! are translates of a few dozen shapes, which is what lets `verify` check
//! every transition a human can push an agent onto instead of a capped
//! sample of them.
//!
//! "Exact" is checked, not assumed: every coordinate is moved to the
//! source's lower corner with an error-free subtraction ([`exact_diff`]),
//! and a step whose subtraction rounds gets no key (it is solved on its
//! own). Only proofs are shared; a counterexample is always found, replayed
//! and reported for its own transition.

use crate::encode::{Bx, Loop, Step};
use std::collections::HashSet;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// `a − b` when the subtraction is exact in `f64` (its rounding error, by
/// Knuth's two-sum, is zero), else `None`.
pub(crate) fn exact_diff(a: f64, b: f64) -> Option<f64> {
    let c = -b;
    let s = a + c;
    let a1 = s - c;
    let c1 = s - a1;
    let err = (a - a1) + (c - c1);
    (s.is_finite() && err == 0.0).then_some(s)
}

/// The words of a key under construction.
struct Words {
    origin: Vec<f64>,
    out: Vec<u64>,
}

impl Words {
    fn num(&mut self, x: f64) {
        self.out.push(x.to_bits());
    }

    /// A point relative to the origin, or `None` when a coordinate does not
    /// translate exactly.
    fn point(&mut self, p: &[f64]) -> Option<()> {
        if p.len() != self.origin.len() {
            return None;
        }
        for (v, o) in p.iter().zip(&self.origin) {
            let d = exact_diff(*v, *o)?;
            self.out.push(d.to_bits());
        }
        Some(())
    }

    fn boxed(&mut self, b: &Bx) -> Option<()> {
        self.out.push(u64::from(b.outside));
        self.point(&b.lo)?;
        self.point(&b.hi)
    }

    /// The loop's data; `None` unless `A = 0`.
    fn plant(&mut self, lp: &Loop) -> Option<()> {
        if lp.a.iter().any(|v| *v != 0.0) {
            return None;
        }
        self.out.push(lp.pieces() as u64);
        self.out.push(lp.n() as u64);
        self.out.push(lp.m() as u64);
        for x in [lp.u_max, lp.dt, lp.growth] {
            self.num(x);
        }
        for m in [&lp.b, &lp.ad, &lp.bd, &lp.kx, &lp.kc] {
            for v in m.iter() {
                self.num(*v);
            }
        }
        Some(())
    }
}

/// The key of a κ-safety step up to an exact translation, or `None`.
pub(crate) fn step_key(s: &Step) -> Option<Vec<u64>> {
    let mut w = Words {
        origin: s.from.lo.clone(),
        out: vec![1],
    };
    w.plant(&s.lp)?;
    w.boxed(&s.from)?;
    w.boxed(&s.to)?;
    w.point(&s.goal)?;
    w.point(&s.source)?;
    for x in [s.margin, s.epsilon, s.human] {
        w.num(x);
    }
    w.out.push(u64::from(s.shield));
    for (a, b) in &s.envelope {
        w.num(*a);
        w.num(*b);
    }
    // The forbidden boxes as a set: their order is not the problem's.
    let mut boxes = Vec::with_capacity(s.forbidden.len());
    for b in &s.forbidden {
        let mut one = Words {
            origin: w.origin.clone(),
            out: Vec::new(),
        };
        one.boxed(b)?;
        boxes.push(one.out);
    }
    boxes.sort();
    w.out.push(boxes.len() as u64);
    w.out.extend(boxes.into_iter().flatten());
    Some(w.out)
}

/// The key of a corridor check (the nominal loop from `start` towards
/// `goal` keeps `a ∪ b` for `samples` samples) up to an exact translation.
pub(crate) fn corridor_key(
    lp: &Loop,
    (a, b): (&Bx, &Bx),
    goal: &[f64],
    start: &[f64],
    samples: usize,
) -> Option<Vec<u64>> {
    let mut w = Words {
        origin: a.lo.clone(),
        out: vec![2, samples as u64],
    };
    w.plant(lp)?;
    w.boxed(a)?;
    w.boxed(b)?;
    w.point(goal)?;
    w.point(start)?;
    Some(w.out)
}

/// The shapes proved so far in one `verify` run (shared by its agents and
/// threads), and how many checks a shape's proof settled.
#[derive(Default)]
pub(crate) struct Proved {
    keys: Mutex<HashSet<Vec<u64>>>,
    hits: AtomicUsize,
}

impl Proved {
    /// Whether `key` names a shape already proved (counted as a hit).
    pub fn known(&self, key: Option<&Vec<u64>>) -> bool {
        let Some(key) = key else { return false };
        let hit = self
            .keys
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .contains(key);
        if hit {
            self.hits.fetch_add(1, Ordering::Relaxed);
        }
        hit
    }

    /// Records a proved shape.
    pub fn insert(&self, key: Option<Vec<u64>>) {
        if let Some(key) = key {
            self.keys
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .insert(key);
        }
    }

    /// Checks settled by a shape proved before.
    pub fn hits(&self) -> usize {
        self.hits.load(Ordering::Relaxed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_differences_are_told_from_rounded_ones() {
        assert_eq!(exact_diff(3.0, 1.0), Some(2.0));
        assert_eq!(exact_diff(0.6, 0.4), Some(0.6 - 0.4));
        // 1e16 + 1 is not a double: 1e16 − (−1) rounds.
        assert_eq!(exact_diff(1e16, -1.0), None);
        // 0.1 − 0.3 is exact only if its rounding error is zero; check
        // against exact rational arithmetic on the doubles' integers.
        let (a, b) = (0.1f64, 0.3f64);
        let s = a - b;
        let exact = {
            // Both are multiples of 2^-56 in this range: scale to integers.
            let k = 2f64.powi(56);
            ((a * k) as i128 - (b * k) as i128) as f64 == s * k
        };
        assert_eq!(exact_diff(a, b).is_some(), exact);
        assert_eq!(exact_diff(f64::MAX, -f64::MAX), None);
    }
}
