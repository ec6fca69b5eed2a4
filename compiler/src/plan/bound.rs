//! A lower bound on the cost still to come, which turns the exact search
//! into A* over its labels (§5 of `docs/SEMANTICS.md`).
//!
//! A location accepts only when every temporally bounded subformula is
//! `sat`, and a soft deadline `F_[a,b] β` (or `β1 U_[a,b] β2`, with `β2`)
//! not yet `sat` accrues `dc` at rate 1 after `b` until the run enters a
//! region where its `β` holds. From region `r` at time `τ` that entry is no
//! earlier than `τ + T_β(r)`, where `T_β(r)` is the shortest travel time in
//! the WTS from `r` to a `β` region (0 in one). So the deadline still costs
//! at least `max(0, τ + T_β(r) − max(τ, b))` of `dc`, and the sum over the
//! pending deadlines, times `h`, is at most the remaining `dh`: the bound is
//! admissible. `G` parts and `dd` count 0.
//!
//! Blocked regions (collision avoidance) only remove transitions, so they
//! keep it a bound. The first step from where the agent really is may be
//! shorter than the WTS's: the start label, alone in the queue, is the one
//! label not ordered by the bound.

use super::Product;
use crate::mitl::{Beta, Class, Form, Part};
use crate::model::RegionId;
use crate::tahd::{Eval, LocationId};
use rustc_hash::FxHashMap;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Relative slack taken off the bound, so that times summed in another
/// order never make it exceed the true cost.
const SLACK: f64 = 1e-9;

/// A soft deadline monitor: its index, deadline `b` and the travel times
/// `T_β` to its target by region.
pub(super) struct Deadline {
    monitor: usize,
    b: f64,
    times: Vec<f64>,
}

/// The soft deadlines of the product's automaton with their travel times
/// (one backward Dijkstra each over one reversed WTS).
fn deadlines(p: &Product<'_>) -> Vec<Deadline> {
    let targets: Vec<(usize, f64, &Beta)> = p
        .tahd
        .monitors
        .iter()
        .enumerate()
        .filter(|(_, m)| m.sub.part == Part::Soft && m.sub.class == Class::TemporallyBounded)
        .filter_map(|(i, m)| match &m.sub.form {
            Form::Eventually(b) | Form::Until(_, b) => Some((i, m.sub.b, b)),
            _ => None,
        })
        .collect();
    if targets.is_empty() {
        return Vec::new();
    }
    let incoming = Incoming::of(p);
    targets
        .into_iter()
        .map(|(monitor, b, target)| Deadline {
            monitor,
            b,
            times: incoming.travel_times(p, target),
        })
        .collect()
}

/// The remaining-cost bound of one search (one `h`).
pub(super) struct RemainingBound<'p> {
    h: f64,
    deadlines: &'p [Deadline],
    /// Per location met: the deadlines (indices into `deadlines`) not
    /// `sat` there.
    pending: FxHashMap<u32, Vec<u32>>,
}

impl<'p> RemainingBound<'p> {
    /// `None` when it would be 0 everywhere (`h = 0`, or no soft deadline).
    pub(super) fn new(p: &'p Product<'_>, h: f64) -> Option<RemainingBound<'p>> {
        if h <= 0.0 {
            return None;
        }
        let deadlines = p.deadlines.get_or_init(|| deadlines(p));
        (!deadlines.is_empty()).then(|| RemainingBound {
            h,
            deadlines,
            pending: FxHashMap::default(),
        })
    }

    /// The bound at region `r`, location `loc`, time `tau`.
    pub(super) fn at(&mut self, p: &Product<'_>, r: RegionId, loc: LocationId, tau: f64) -> f64 {
        let deadlines = self.deadlines;
        let pending = self.pending.entry(loc.0).or_insert_with(|| {
            let eval = p.tahd.eval(loc);
            (0..deadlines.len() as u32)
                .filter(|&d| eval[deadlines[d as usize].monitor] != Eval::Sat)
                .collect()
        });
        let mut dc = 0.0;
        for &d in pending.iter() {
            let Deadline { b, times, .. } = &deadlines[d as usize];
            let arrive = tau + times[r.0 as usize];
            let late = arrive - tau.max(*b);
            dc += (late - SLACK * arrive.abs().max(1.0)).max(0.0);
        }
        self.h * dc
    }
}

/// The WTS's transitions by target region: `(source, duration)`.
struct Incoming {
    /// Where each target's entries start (`regions + 1` entries).
    first: Vec<usize>,
    edges: Vec<(u32, f64)>,
}

impl Incoming {
    fn of(p: &Product<'_>) -> Incoming {
        let n = p.mission.regions.len();
        let mut first = vec![0usize; n + 1];
        for t in p.wts.transitions() {
            first[t.to.0 as usize + 1] += 1;
        }
        for i in 0..n {
            first[i + 1] += first[i];
        }
        let mut at = first.clone();
        let mut edges = vec![(0u32, 0.0f64); p.wts.len()];
        for t in p.wts.transitions() {
            let slot = &mut at[t.to.0 as usize];
            edges[*slot] = (t.from.0, t.duration);
            *slot += 1;
        }
        Incoming { first, edges }
    }

    /// `T_β(r)` for every region: a Dijkstra backwards from the regions
    /// where `β` holds, over the WTS's durations (∞ where none is
    /// reachable).
    fn travel_times(&self, p: &Product<'_>, target: &Beta) -> Vec<f64> {
        let m = p.mission;
        let mut dist = vec![f64::INFINITY; m.regions.len()];
        let mut queue = BinaryHeap::new();
        for (r, d) in dist.iter_mut().enumerate() {
            if target.eval(&|q| m.holds(q, RegionId(r as u32))) {
                *d = 0.0;
                queue.push(Reverse((Time(0.0), r as u32)));
            }
        }
        while let Some(Reverse((Time(d), r))) = queue.pop() {
            if d > dist[r as usize] {
                continue;
            }
            let r = r as usize;
            for &(from, duration) in &self.edges[self.first[r]..self.first[r + 1]] {
                let via = d + duration;
                if via < dist[from as usize] {
                    dist[from as usize] = via;
                    queue.push(Reverse((Time(via), from)));
                }
            }
        }
        dist
    }
}

/// A finite time (or cost), ordered for a queue.
#[derive(Clone, Copy, PartialEq)]
pub(super) struct Time(pub(super) f64);

impl Eq for Time {}

impl PartialOrd for Time {
    fn partial_cmp(&self, o: &Time) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}

impl Ord for Time {
    fn cmp(&self, o: &Time) -> std::cmp::Ordering {
        self.0.total_cmp(&o.0)
    }
}
