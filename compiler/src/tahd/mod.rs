//! The timed automaton with hybrid distance of an agent (SEMANTICS.md §3,
//! the paper's Definitions 7, 11-13 and edge construction steps i-iv).
//!
//! One monitor per subformula ([`Monitor`]); a location is a tuple of their
//! evaluations. The automaton is their synchronous product, restricted to
//! the locations reachable from the all-`unc` initial location.
//!
//! Construction. All clocks equal mission time (every subformula is top
//! level and no clock is reset), so time is cut into *regions* by the
//! specification's constants (`{0}`, `(0, c1)`, `{c1}`, …, `(ck, ∞)`); inside
//! a region every guard has one truth value. Monitors that share no atomic
//! proposition cannot constrain each other except through time, so they are
//! grouped into *components* by shared atoms. For each component an exact
//! search over (component evaluations, region of the last observation) finds
//! what it can reach; a location is reachable iff, for some region, each
//! component's part of it is reachable with the last observation in that
//! region (a monitor can always stutter through another component's
//! observations, or take a forced step earlier). The locations are the union
//! over regions of the products, so construction costs about
//! `locations × regions × subformulas`, not the exponential number of edges.
//! Edges are only enumerated for export ([`Tahd::edges`]).
//!
//! The product and planner use [`Tahd::step`]: given a location, the labels
//! of a region and the time, the successor in O(subformulas).

use crate::mitl::{num, Beta, Subformula, TIME_EPS};
use crate::model::{Agent, CheckedMission, Prop};
use std::collections::{HashMap, HashSet};

mod components;
mod monitor;
use components::{atoms, components, regions, search_component, Component, Region, RegionSet};
pub use monitor::{Eval, Monitor};

/// Index of a location in a [`Tahd`].
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
pub struct LocationId(pub u32);

pub use missionc_diagnostics::limits::MAX_BIT_MONITORS;

/// What reading a label set at a time does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Step {
    /// The successor location.
    To(LocationId),
    /// The step would violate this hard subformula (no edge of the TAhd).
    Hard(usize),
    /// The successor is not a reachable location: the time went backwards
    /// relative to when the location can be reached. Never returned for the
    /// increasing times of a run.
    Unreachable,
}

/// A time interval on mission time (all clocks equal it).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Interval {
    lo: f64,
    lo_closed: bool,
    hi: f64,
    hi_closed: bool,
}

impl Interval {
    const ALL: Interval = Interval {
        lo: 0.0,
        lo_closed: true,
        hi: f64::INFINITY,
        hi_closed: false,
    };

    fn representative(&self) -> f64 {
        if self.hi.is_infinite() {
            self.lo + 1.0
        } else if self.lo == self.hi {
            self.lo
        } else {
            (self.lo + self.hi) / 2.0
        }
    }

    fn intersect(&self, o: &Interval) -> Option<Interval> {
        let (lo, lo_closed) = if self.lo > o.lo {
            (self.lo, self.lo_closed)
        } else if o.lo > self.lo {
            (o.lo, o.lo_closed)
        } else {
            (self.lo, self.lo_closed && o.lo_closed)
        };
        let (hi, hi_closed) = if self.hi < o.hi {
            (self.hi, self.hi_closed)
        } else if o.hi < self.hi {
            (o.hi, o.hi_closed)
        } else {
            (self.hi, self.hi_closed && o.hi_closed)
        };
        let nonempty = lo < hi || (lo == hi && lo_closed && hi_closed);
        nonempty.then_some(Interval {
            lo,
            lo_closed,
            hi,
            hi_closed,
        })
    }
}

/// A disjoint cover of a set of input vectors by cubes (≤ 2 inputs).
fn cover(q: usize, vs: &[Vec<bool>]) -> Vec<Vec<Option<bool>>> {
    let mut left: Vec<Vec<bool>> = vs.to_vec();
    let mut cubes = Vec::new();
    let all: Vec<Vec<Option<bool>>> = {
        // Candidate cubes, largest first.
        let mut c = vec![vec![None; q]];
        for i in 0..q {
            for val in [true, false] {
                let mut cube = vec![None; q];
                cube[i] = Some(val);
                c.push(cube);
            }
        }
        c
    };
    let members = |cube: &[Option<bool>]| -> Vec<Vec<bool>> {
        (0..(1u32 << q))
            .map(|bits| (0..q).map(|i| bits & (1 << i) != 0).collect::<Vec<bool>>())
            .filter(|v| cube.iter().zip(v).all(|(c, b)| c.is_none_or(|c| c == *b)))
            .collect()
    };
    for cube in all {
        let m = members(&cube);
        if m.len() > 1 && m.iter().all(|v| left.contains(v)) {
            left.retain(|v| !m.contains(v));
            cubes.push(cube);
        }
    }
    for v in left {
        cubes.push(v.into_iter().map(Some).collect());
    }
    cubes
}

#[derive(Clone, Debug)]
struct LocalEdge {
    target: Eval,
    interval: Interval,
    cube: Vec<Option<bool>>,
}

/// A clock constraint `clock op bound` (Definition 8).
#[derive(Clone, Debug, PartialEq)]
pub struct ClockConstraint {
    /// The clock.
    pub clock: String,
    /// `<`, `<=`, `>` or `>=`.
    pub op: &'static str,
    /// The constant.
    pub bound: f64,
}

/// An edge of the TAhd: a guard and an action (a propositional constraint
/// over AP, as text).
#[derive(Clone, Debug, PartialEq)]
pub struct Edge {
    /// Source.
    pub from: LocationId,
    /// Target.
    pub to: LocationId,
    /// Conjunction of clock constraints (empty: `true`).
    pub guard: Vec<ClockConstraint>,
    /// The propositional constraint on the label set read.
    pub action: String,
}

/// The TAhd of one agent.
#[derive(Clone, Debug)]
pub struct Tahd {
    /// The agent's name.
    pub agent: String,
    /// One monitor per subformula, hard ones first (ids as `--emit mitl`).
    pub monitors: Vec<Monitor>,
    evals: Vec<Eval>,
    index: HashMap<Box<[Eval]>, u32>,
    /// Earliest region index at which each location is reached after an
    /// observation (`i32::MAX`: never, only `S_0` before the first one).
    earliest: Vec<i32>,
    regions: Vec<Region>,
    dc: Vec<u32>,
    dd: Vec<bool>,
    accepting: Vec<bool>,
    names: HashMap<Prop, String>,
}

pub use missionc_diagnostics::limits::MAX_COMPONENT_ATOMS;

pub use missionc_diagnostics::limits::MAX_COMPONENT_MONITORS;

impl Tahd {
    /// Builds the TAhd of an agent. The location count was bounded by
    /// `check` (`MAX_TAHD_LOCATIONS`), so this allocates within that bound.
    pub fn build(mission: &CheckedMission, agent: &Agent) -> Tahd {
        let subs: Vec<Subformula> = agent
            .hard
            .subformulas
            .iter()
            .chain(&agent.soft.subformulas)
            .cloned()
            .collect();
        let regions = regions(&subs);
        let monitors: Vec<Monitor> = subs
            .into_iter()
            .enumerate()
            .map(|(i, s)| Monitor::new(i, s))
            .collect();
        let k = monitors.len();
        let comps = components(&monitors);
        let mut names = HashMap::new();
        for m in &monitors {
            let mut ps = Vec::new();
            m.inputs().iter().for_each(|b| atoms(b, &mut ps));
            for p in ps {
                names
                    .entry(p)
                    .or_insert_with(|| mission.prop_name(p).to_string());
            }
        }
        // Per component: reachable tuples and the regions they are reached in.
        let reach: Vec<Vec<(Vec<Eval>, RegionSet)>> = comps
            .iter()
            .map(|c| search_component(&monitors, c, &regions))
            .collect();
        let mut t = Tahd {
            agent: agent.name.clone(),
            monitors,
            evals: Vec::new(),
            index: HashMap::new(),
            earliest: Vec::new(),
            regions,
            dc: Vec::new(),
            dd: Vec::new(),
            accepting: Vec::new(),
            names,
        };
        t.insert(&vec![Eval::Unc; k], i32::MAX);
        // A location is reachable iff its components' tuples share a region:
        // a depth-first walk over the components, pruned as soon as the
        // shared regions are empty, visits each location once.
        let mut full = vec![Eval::Unc; k];
        t.combine(&comps, &reach, 0, RegionSet::ALL, &mut full);
        t
    }

    fn combine(
        &mut self,
        comps: &[Component],
        reach: &[Vec<(Vec<Eval>, RegionSet)>],
        i: usize,
        shared: RegionSet,
        full: &mut Vec<Eval>,
    ) {
        if i == comps.len() {
            if let Some(r) = shared.first() {
                self.insert(full, r as i32);
            }
            return;
        }
        for (tuple, mask) in &reach[i] {
            let s = shared.and(*mask);
            if s.first().is_none() {
                continue;
            }
            for (j, &m) in comps[i].monitors.iter().enumerate() {
                full[m] = tuple[j];
            }
            self.combine(comps, reach, i + 1, s, full);
        }
    }

    fn insert(&mut self, v: &[Eval], region: i32) {
        if let Some(&id) = self.index.get(v) {
            let e = &mut self.earliest[id as usize];
            *e = (*e).min(region);
            return;
        }
        let id = self.earliest.len() as u32;
        self.index.insert(v.into(), id);
        self.evals.extend_from_slice(v);
        self.earliest.push(region);
        self.dc
            .push(self.monitors.iter().zip(v).map(|(m, &e)| m.dc(e)).sum());
        self.dd
            .push(self.monitors.iter().zip(v).any(|(m, &e)| m.dd(e)));
        self.accepting
            .push(self.monitors.iter().zip(v).all(|(m, &e)| m.accepts(e)));
    }

    /// Number of subformulas (the length of every evaluation tuple).
    pub fn width(&self) -> usize {
        self.monitors.len()
    }

    /// Number of locations.
    pub fn len(&self) -> usize {
        self.earliest.len()
    }

    /// Whether there are no locations (never: `S_0` always exists).
    pub fn is_empty(&self) -> bool {
        self.earliest.is_empty()
    }

    /// `S_0`, the all-`unc` location.
    pub fn initial(&self) -> LocationId {
        LocationId(0)
    }

    /// The evaluation tuple of a location.
    pub fn eval(&self, l: LocationId) -> &[Eval] {
        let k = self.width();
        &self.evals[l.0 as usize * k..(l.0 as usize + 1) * k]
    }

    /// `ḋc(s)`: soft temporally bounded subformulas in `vio`.
    pub fn dc(&self, l: LocationId) -> u32 {
        self.dc[l.0 as usize]
    }

    /// `ḋd(s)`: 1 if a soft non-temporally bounded part is in `vio`.
    pub fn dd(&self, l: LocationId) -> u32 {
        u32::from(self.dd[l.0 as usize])
    }

    /// Whether the location is accepting (SEMANTICS.md §3).
    pub fn accepting(&self, l: LocationId) -> bool {
        self.accepting[l.0 as usize]
    }

    /// The location with this evaluation tuple, if it is reachable.
    pub fn find(&self, v: &[Eval]) -> Option<LocationId> {
        self.index.get(v).map(|&i| LocationId(i))
    }

    /// Reads a label set (`holds`) at time `tau` in location `l`.
    pub fn step(&self, l: LocationId, holds: &dyn Fn(Prop) -> bool, tau: f64) -> Step {
        if self.monitors.len() <= MAX_BIT_MONITORS {
            return self.step_bits(l, self.input_bits(holds), self.time_bits(tau));
        }
        let mut next = Vec::with_capacity(self.width());
        let mut inputs = [false; 2];
        for (m, &e) in self.monitors.iter().zip(self.eval(l)) {
            let ins = m.inputs();
            for (slot, b) in inputs.iter_mut().zip(&ins) {
                *slot = b.eval(holds);
            }
            match m.step(e, &inputs[..ins.len()], tau) {
                Some(e2) => next.push(e2),
                None => return Step::Hard(next.len()),
            }
        }
        match self.find(&next) {
            Some(id) => Step::To(id),
            None => Step::Unreachable,
        }
    }

    /// The propositions the monitors' inputs mention: in a region where
    /// none of them holds the automaton steps as where nothing holds.
    pub fn atoms(&self) -> impl Iterator<Item = Prop> + '_ {
        self.names.keys().copied()
    }

    /// Whether [`Tahd::input_bits`] and [`Tahd::time_bits`] describe this
    /// automaton (at most [`MAX_BIT_MONITORS`] monitors).
    pub fn has_bits(&self) -> bool {
        self.monitors.len() <= MAX_BIT_MONITORS
    }

    /// The truth values of every monitor's inputs in a label set, bits
    /// `2i` (`β`, or `β1`) and `2i + 1` (`β2`) for monitor `i`: a step
    /// depends on the region only through them. Needs [`Tahd::has_bits`].
    pub fn input_bits(&self, holds: &dyn Fn(Prop) -> bool) -> u64 {
        let mut bits = 0u64;
        for (i, m) in self.monitors.iter().enumerate().take(MAX_BIT_MONITORS) {
            let (b1, b2) = m.input_pair();
            if b1.eval(holds) {
                bits |= 1 << (2 * i);
            }
            if b2.is_some_and(|b| b.eval(holds)) {
                bits |= 1 << (2 * i + 1);
            }
        }
        bits
    }

    /// Per monitor `i`, whether `τ ≥ a` (bit `2i`) and `τ ≤ b` (bit `2i +
    /// 1`): a step depends on the time only through them.
    pub fn time_bits(&self, tau: f64) -> u64 {
        let mut bits = 0u64;
        for (i, m) in self.monitors.iter().enumerate().take(MAX_BIT_MONITORS) {
            let (ge_a, le_b) = m.time_bits(tau);
            bits |= u64::from(ge_a) << (2 * i) | u64::from(le_b) << (2 * i + 1);
        }
        bits
    }

    /// [`Tahd::step`] on [`Tahd::input_bits`] and [`Tahd::time_bits`],
    /// without allocating.
    pub fn step_bits(&self, l: LocationId, inputs: u64, times: u64) -> Step {
        let mut next = [Eval::Unc; MAX_BIT_MONITORS];
        let n = self.monitors.len().min(MAX_BIT_MONITORS);
        for (i, (m, &e)) in self.monitors.iter().zip(self.eval(l)).enumerate().take(n) {
            let ins = [inputs >> (2 * i) & 1 == 1, inputs >> (2 * i + 1) & 1 == 1];
            let arity = if m.input_pair().1.is_some() { 2 } else { 1 };
            let t = (times >> (2 * i) & 1 == 1, times >> (2 * i + 1) & 1 == 1);
            match m.step_bits(e, &ins[..arity], t) {
                Some(e2) => next[i] = e2,
                None => return Step::Hard(i),
            }
        }
        match self.find(&next[..n]) {
            Some(id) => Step::To(id),
            None => Step::Unreachable,
        }
    }

    /// Text of `β` (or of `¬β` when `v` is false), double negation removed.
    pub fn literal_text(&self, b: &Beta, v: bool) -> String {
        let lit = match (v, b) {
            (true, _) => b.clone(),
            (false, Beta::Not(x)) => (**x).clone(),
            (false, Beta::True) => Beta::False,
            (false, Beta::False) => Beta::True,
            (false, other) => Beta::Not(Box::new(other.clone())),
        };
        let t = lit.text(&|p| self.names.get(&p).cloned().unwrap_or_default());
        match lit {
            Beta::And(_) | Beta::Or(_) => format!("({t})"),
            _ => t,
        }
    }

    /// The times at which a location can be left: `{0}` for `S_0` (the
    /// first observation is at τ_0 = 0), and after the start of the earliest
    /// region in which the location is reached.
    fn leave_times(&self, l: LocationId) -> Vec<Interval> {
        let mut v = Vec::new();
        if l == self.initial() {
            v.push(Interval {
                lo: 0.0,
                lo_closed: true,
                hi: 0.0,
                hi_closed: true,
            });
        }
        if let Some(reg) = self.regions.get(self.earliest[l.0 as usize] as usize) {
            v.push(Interval {
                lo: reg.lo,
                lo_closed: false,
                hi: f64::INFINITY,
                hi_closed: false,
            });
        }
        v
    }

    /// The edges leaving a location: the synchronous product of the
    /// monitors' local edges whose guards can hold together (all clocks equal
    /// mission time) after the location is reached, whose action is
    /// satisfiable, and whose target is a location. Stops after `limit`.
    pub fn edges(&self, l: LocationId, limit: usize) -> Vec<Edge> {
        let locals: Vec<Vec<LocalEdge>> = self
            .monitors
            .iter()
            .zip(self.eval(l))
            .map(|(m, &e)| m.local_edges(e))
            .collect();
        let mut out: Vec<Edge> = Vec::new();
        let mut pick = vec![0usize; locals.len()];
        let times = self.leave_times(l);
        for (i, &time) in times.iter().enumerate() {
            let mut found = Vec::new();
            self.product(l, &locals, 0, time, &mut pick, &mut found, limit);
            if i == 0 {
                out = found;
            } else {
                // Only `S_0` has two intervals; its few edges are de-duplicated.
                for e in found {
                    if !out.contains(&e) && out.len() < limit {
                        out.push(e);
                    }
                }
            }
        }
        out
    }

    #[allow(clippy::too_many_arguments)]
    fn product(
        &self,
        l: LocationId,
        locals: &[Vec<LocalEdge>],
        i: usize,
        time: Interval,
        pick: &mut Vec<usize>,
        out: &mut Vec<Edge>,
        limit: usize,
    ) {
        if out.len() >= limit {
            return;
        }
        if i == locals.len() {
            if let Some(e) = self.make_edge(l, locals, pick) {
                out.push(e);
            }
            return;
        }
        for (j, le) in locals[i].iter().enumerate() {
            if let Some(t) = time.intersect(&le.interval) {
                pick[i] = j;
                self.product(l, locals, i + 1, t, pick, out, limit);
            }
        }
    }

    fn make_edge(&self, l: LocationId, locals: &[Vec<LocalEdge>], pick: &[usize]) -> Option<Edge> {
        let chosen: Vec<&LocalEdge> = pick.iter().zip(locals).map(|(&j, ls)| &ls[j]).collect();
        // Action: satisfiable over the atoms it mentions?
        let mut lits: Vec<(&Beta, bool)> = Vec::new();
        for (m, le) in self.monitors.iter().zip(&chosen) {
            for (b, c) in m.inputs().into_iter().zip(&le.cube) {
                if let Some(v) = c {
                    lits.push((b, *v));
                }
            }
        }
        if !satisfiable(&lits) {
            return None;
        }
        let target: Vec<Eval> = chosen.iter().map(|le| le.target).collect();
        let to = self.find(&target)?;
        let mut guard = Vec::new();
        for (m, le) in self.monitors.iter().zip(&chosen) {
            guard.extend(constraints(m, &le.interval));
        }
        let mut parts: Vec<String> = Vec::new();
        for (b, v) in &lits {
            let t = self.literal_text(b, *v);
            if !parts.contains(&t) {
                parts.push(t);
            }
        }
        let action = if parts.is_empty() {
            "true".to_string()
        } else {
            parts.join(" && ")
        };
        Some(Edge {
            from: l,
            to,
            guard,
            action,
        })
    }
}

/// Whether a conjunction of `β = v` literals can hold, by enumerating the
/// atoms it mentions (beyond [`MAX_COMPONENT_ATOMS`] atoms it is assumed to).
fn satisfiable(lits: &[(&Beta, bool)]) -> bool {
    let mut ps = Vec::new();
    for (b, _) in lits {
        atoms(b, &mut ps);
    }
    ps.sort_unstable();
    ps.dedup();
    if ps.len() > MAX_COMPONENT_ATOMS {
        return true;
    }
    (0..(1u64 << ps.len())).any(|bits| {
        let val = |p: Prop| ps.binary_search(&p).is_ok_and(|k| bits & (1 << k) != 0);
        lits.iter().all(|(b, v)| b.eval(&val) == *v)
    })
}

/// The clock constraints of a monitor's local time interval. Its ends come
/// from the monitor's own classes `[0, a)`, `[a, b]`, `(b, ∞)`: a closed lower
/// end or an open upper end is `a` (the lower-bound clock `y`), an open lower
/// end or a closed upper end is `b` (the upper-bound clock `x`).
fn constraints(m: &Monitor, iv: &Interval) -> Vec<ClockConstraint> {
    let mut v = Vec::new();
    let mut push = |clock: Option<&String>, op: &'static str, bound: f64| {
        if let Some(c) = clock {
            v.push(ClockConstraint {
                clock: c.clone(),
                op,
                bound,
            });
        }
    };
    if !(iv.lo == 0.0 && iv.lo_closed) {
        if iv.lo_closed {
            push(m.lower_clock.as_ref(), ">=", iv.lo);
        } else {
            push(m.upper_clock.as_ref(), ">", iv.lo);
        }
    }
    if iv.hi.is_finite() {
        if iv.hi_closed {
            push(m.upper_clock.as_ref(), "<=", iv.hi);
        } else {
            push(m.lower_clock.as_ref(), "<", iv.hi);
        }
    }
    v
}

/// Text of a clock constraint.
pub fn constraint_text(c: &ClockConstraint) -> String {
    format!("{} {} {}", c.clock, c.op, num(c.bound))
}
