//! Which transitions can run, and under which forbidden sets: the plan's
//! legs at every time a real run can take them, and every transition a
//! human can push the agent onto. The runtime re-plans from wherever a
//! push leaves the agent, so from a pushed-into region any transition of
//! the transition system can run next; the induction covers them all.

use super::windows::Contexts;
use super::*;
use missionc_compiler::tahd::{LocationId, Step as TahdStep};

/// A transition to check, with the forbidden sets it can run under: one
/// per location and time class it can run in, as far as one step can
/// reach (distinct sets only; κ in the runtime is measured to the set of
/// the moment, so each is a check of its own).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Job {
    pub from: RegionId,
    pub to: RegionId,
    pub sets: Vec<Vec<RegionId>>,
    /// The plan step, for a leg of the plan.
    pub on_plan: Option<usize>,
}

/// The transitions to check and whether the limit cut the exploration.
pub(crate) struct Jobs {
    pub jobs: Vec<Job>,
    pub truncated: bool,
}

/// The forbidden regions of a set one step of `from -> to` can reach.
pub(crate) type Relevant<'a> = &'a dyn Fn(RegionId, RegionId, &[RegionId]) -> Vec<RegionId>;

/// What the exploration needs of the agent's model.
pub(crate) struct World<'a> {
    pub m: &'a CheckedMission,
    pub tahd: &'a Tahd,
    pub wts: &'a Wts,
    pub q_t: &'a HashSet<State>,
    pub times: &'a [f64],
    /// The forbidden regions one step of `from -> to` can reach or be
    /// steered by (the rest cannot matter to its check).
    pub relevant: Relevant<'a>,
    /// The regions other than `from` and `to` a human can push the agent
    /// into in one step of `from -> to`.
    pub pushed: &'a dyn Fn(RegionId, RegionId) -> Vec<RegionId>,
    /// An arrival in `to` is held back while entering it is forbidden (the
    /// runtime's shield) or kept in time (the deadline-aware κ), so `to` is
    /// left out of the sets.
    pub shield: bool,
}

/// `dangerous` per (location, time class), computed once each.
struct Danger<'a, 'w> {
    w: &'a World<'w>,
    cache: HashMap<(LocationId, usize), Vec<RegionId>>,
}

impl Danger<'_, '_> {
    fn get(&mut self, loc: LocationId, k: usize) -> &[RegionId] {
        let w = self.w;
        self.cache
            .entry((loc, k))
            .or_insert_with(|| dangerous(w.m, w.tahd, w.q_t, loc, w.times[k]))
    }

    /// The distinct relevant sets of `from -> to` over its contexts: what
    /// is dangerous at each location and time class from its earliest on
    /// (with the shield, except the target: the shield holds it back).
    fn sets(&mut self, from: RegionId, to: RegionId, ctx: &Contexts) -> Vec<Vec<RegionId>> {
        let mut out: Vec<Vec<RegionId>> = Vec::new();
        let shield = self.w.shield;
        for &(loc, k) in ctx {
            for i in k..self.w.times.len() {
                let set: Vec<RegionId> = self
                    .get(loc, i)
                    .iter()
                    .copied()
                    .filter(|&r| !shield || r != to)
                    .collect();
                let mut kept = (self.w.relevant)(from, to, &set);
                kept.sort();
                if !out.contains(&kept) {
                    out.push(kept);
                }
            }
        }
        // A step with nothing forbidden near it has one trivial check.
        if out.len() > 1 {
            out.retain(|s| !s.is_empty());
        }
        out.sort();
        out
    }
}

/// The jobs of an agent: the plan's legs with their contexts (in order),
/// then every transition reachable off the plan by human pushes, and with
/// `start` (for `--all`) every transition reachable from the start. At
/// most `limit` transitions off the plan.
pub(crate) fn jobs(
    w: &World<'_>,
    legs: &[(RegionId, RegionId, Contexts)],
    start: Option<(RegionId, LocationId)>,
    limit: usize,
) -> Jobs {
    let mut danger = Danger {
        w,
        cache: HashMap::new(),
    };
    let mut out: Vec<Job> = legs
        .iter()
        .enumerate()
        .map(|(k, (from, to, ctx))| Job {
            from: *from,
            to: *to,
            sets: danger.sets(*from, *to, ctx),
            on_plan: Some(k),
        })
        .collect();
    // Product states off the plan with the earliest time class each, and
    // transition contexts `(from, to, location)` likewise.
    let mut states: HashMap<(RegionId, LocationId), usize> = HashMap::new();
    let mut contexts: HashMap<(RegionId, RegionId, LocationId), usize> = HashMap::new();
    let mut queue: Vec<(RegionId, LocationId, usize)> = Vec::new();
    let visit = |states: &mut HashMap<_, usize>, queue: &mut Vec<_>, (r, l, i)| {
        if states.get(&(r, l)).is_none_or(|&k| i < k) {
            states.insert((r, l), i);
            queue.push((r, l, i));
        }
    };
    // Where entering `p` from location `loc` at any class from `k` on leads
    // (an entry takes at least one sample), unless entering it then is
    // dangerous: the κ check of the step keeps the agent out of it then.
    let enter = |danger: &mut Danger<'_, '_>, p: RegionId, loc: LocationId, k: usize| {
        let mut next = Vec::new();
        for i in k..w.times.len() {
            if w.times[i] < w.m.simulation.dt || danger.get(loc, i).contains(&p) {
                continue;
            }
            if let TahdStep::To(l) = w.tahd.step(loc, &|q| w.m.holds(q, p), w.times[i]) {
                next.push((p, l, i));
            }
        }
        next
    };
    let mut pushed_cache: HashMap<(RegionId, RegionId), Vec<RegionId>> = HashMap::new();
    let mut pushes = |danger: &mut Danger<'_, '_>, from, to, loc, k| {
        let ps = pushed_cache
            .entry((from, to))
            .or_insert_with(|| (w.pushed)(from, to))
            .clone();
        ps.into_iter()
            .flat_map(|p| enter(danger, p, loc, k))
            .collect::<Vec<_>>()
    };
    for (from, to, ctx) in legs {
        for &(loc, k) in ctx {
            for next in pushes(&mut danger, *from, *to, loc, k) {
                visit(&mut states, &mut queue, next);
            }
        }
    }
    if let Some((r, l)) = start {
        visit(&mut states, &mut queue, (r, l, 0));
    }
    let mut truncated = false;
    while let Some((r, loc, k)) = queue.pop() {
        if states.get(&(r, loc)) != Some(&k) {
            continue; // superseded by an earlier class
        }
        for tr in w.wts.outgoing(r) {
            let key = (r, tr.to, loc);
            if contexts.get(&key).is_some_and(|&j| j <= k) {
                continue;
            }
            // A re-plan takes a transition only into a region it may
            // enter at some time from now on.
            let mut next = enter(&mut danger, tr.to, loc, k);
            if next.is_empty() {
                continue;
            }
            if !contexts.contains_key(&key) && contexts.len() >= limit {
                truncated = true;
                continue;
            }
            contexts.insert(key, k);
            next.extend(pushes(&mut danger, r, tr.to, loc, k));
            for n in next {
                visit(&mut states, &mut queue, n);
            }
        }
    }
    // Group the contexts by transition, dropping sets a leg of the plan
    // already checks for the same transition.
    let mut by_transition: HashMap<(RegionId, RegionId), Contexts> = HashMap::new();
    for ((from, to, loc), k) in contexts {
        by_transition.entry((from, to)).or_default().push((loc, k));
    }
    let mut off: Vec<Job> = by_transition
        .into_iter()
        .filter_map(|((from, to), mut ctx)| {
            ctx.sort_by_key(|&(l, k)| (l.0, k));
            let on_plan: Vec<&Vec<RegionId>> = out
                .iter()
                .filter(|j| j.from == from && j.to == to)
                .flat_map(|j| &j.sets)
                .collect();
            let sets: Vec<Vec<RegionId>> = danger
                .sets(from, to, &ctx)
                .into_iter()
                .filter(|s| !on_plan.contains(&s))
                .collect();
            (!sets.is_empty()).then_some(Job {
                from,
                to,
                sets,
                on_plan: None,
            })
        })
        .collect();
    off.sort_by_key(|j| (j.from, j.to));
    out.extend(off);
    Jobs {
        jobs: out,
        truncated,
    }
}
