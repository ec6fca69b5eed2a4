//! The scalable joint schedule (docs/coordination.md "Crowds"): LaCAM, a
//! lazy depth-first search over configurations whose successors PIBT
//! (priority inheritance with backtracking) generates one at a time, after
//! Okumura's papers (PIBT, AIJ 2022; LaCAM, AAAI 2023), written for the
//! runtime's rules.
//!
//! A configuration gives every agent a region. One step moves any number
//! of agents to neighbouring regions at once, never two into one region,
//! never two through each other (a swap), and never around a cycle (each
//! into the region the next one leaves): in continuous motion an agent may
//! enter a region only once its occupant has left it, so a step's moves
//! must form chains that end at a free region. Such a step is executed as
//! one move at a time in chain order, the head first (`moves`), and the
//! action dependency graph of `coord.rs` lets every chain run in parallel.
//!
//! The search ends at the configuration with every agent that has a goal
//! on it (the others anywhere). It is complete for that configuration: if
//! the search space is exhausted, none is reachable; the caller then tries
//! the one-agent-at-a-time schedule of `group.rs`, whose goal ("each agent
//! at its goal once") is weaker. Memory is bounded by
//! [`MAX_CROWD_BYTES`]: configurations and their PIBT priorities, checked
//! before each is stored.

use super::group::distances_over as distances;
use rustc_hash::FxHashMap;
use std::collections::VecDeque;

pub use missionc_diagnostics::limits::{
    CROWD_LATE_TRIES, CROWD_START_WORK, CROWD_TRIES, CROWD_WORK, MAX_CROWD_BYTES,
};

/// One agent of the crowd, highest priority first.
#[derive(Clone)]
pub(crate) struct Walker {
    pub start: u32,
    /// The region it must reach, if it still has one.
    pub goal: Option<u32>,
    /// The regions it may not enter (its hard part forbids them now).
    pub bad: Vec<bool>,
    /// A pending hard deadline: it outranks every agent without one.
    pub urgent: bool,
    /// The time left until that deadline, in seconds (infinite without
    /// one), and how long one of its moves takes: a schedule is estimated
    /// to keep the deadline when its arrival ([`arrivals`]) comes first.
    pub deadline: f64,
    pub pace: f64,
}

/// Why there is no schedule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum NoCrowd {
    /// Every configuration reachable was tried.
    None,
    /// [`MAX_CROWD_BYTES`] was reached.
    Budget,
}

/// A configuration and how the search got there.
struct High {
    config: Vec<u32>,
    parent: u32,
    /// PIBT's priorities (higher first) and the agents in that order.
    priority: Vec<f32>,
    order: Vec<u32>,
    /// The constraints still to try: for the first `k` agents of `order`,
    /// where each goes.
    tree: VecDeque<Vec<u32>>,
}

/// The shared region graph, the regions no walker may enter, and each
/// walker's distances to its goal.
pub(super) struct World<'a> {
    pub(super) next: &'a [Vec<u32>],
    pub(super) fixed: &'a [bool],
    pub(super) walkers: &'a [Walker],
    dist: Vec<Option<Vec<u32>>>,
    /// The regions no walker may stand in (fixed, or forbidden to all).
    pub(super) closed: Vec<bool>,
}

impl World<'_> {
    pub(super) fn open(&self, i: usize, r: u32) -> bool {
        !self.fixed[r as usize] && !self.walkers[i].bad[r as usize]
    }

    pub(super) fn d(&self, i: usize, r: u32) -> u32 {
        self.dist[i].as_ref().map_or(0, |d| d[r as usize])
    }

    fn at_goal(&self, i: usize, r: u32) -> bool {
        self.walkers[i].goal.is_none_or(|g| g == r)
    }
}

/// Whether `goal` is reachable from `start` over regions neither `fixed`
/// nor `bad` (the agent alone).
pub(crate) fn connects(
    next: &[Vec<u32>],
    fixed: &[bool],
    bad: &[bool],
    start: u32,
    goal: u32,
) -> bool {
    let mut seen = vec![false; next.len()];
    seen[start as usize] = true;
    let mut queue = VecDeque::from([start]);
    while let Some(r) = queue.pop_front() {
        if r == goal {
            return true;
        }
        for &q in &next[r as usize] {
            if !seen[q as usize] && !fixed[q as usize] && !bad[q as usize] {
                seen[q as usize] = true;
                queue.push_back(q);
            }
        }
    }
    false
}

/// A small deterministic generator for PIBT's tie-breaking.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
}

pub(super) const NONE: u32 = u32::MAX;

/// PIBT's working state for one step.
pub(super) struct Step {
    pub(super) now: Vec<u32>,
    pub(super) next: Vec<u32>,
    /// The agent in each region now, and the one reserving it next.
    pub(super) occupied_now: FxHashMap<u32, u32>,
    pub(super) occupied_next: FxHashMap<u32, u32>,
}

impl Step {
    /// Whether the agents moving into occupied regions from `k` lead back
    /// to `i` (so `i` entering `k`'s region would close a cycle).
    pub(super) fn leads_to(&self, mut k: u32, i: u32) -> bool {
        let mut hops = 0;
        loop {
            let nx = self.next[k as usize];
            if nx == NONE || nx == self.now[k as usize] || hops > self.now.len() {
                return false;
            }
            match self.occupied_now.get(&nx) {
                Some(&j) if j == i => return true,
                Some(&j) => k = j,
                None => return false,
            }
            hops += 1;
        }
    }
}

/// PIBT for agent `i`, pushed out of its region by `by` (if it is): `i`
/// takes the best region it can, pushing its occupant in turn.
fn pibt(w: &World<'_>, s: &mut Step, i: u32, by: Option<u32>, rng: &mut Rng) -> bool {
    let iu = i as usize;
    let here = s.now[iu];
    // Pushed by an agent with a hard deadline: step off its way rather
    // than run ahead of it (a convoy it could only follow at the pace of
    // its leader's exits).
    let ahead = |q: u32| match by {
        Some(p) if w.walkers[p as usize].urgent => {
            let to = s.next[p as usize];
            u32::from(w.d(p as usize, q) < w.d(p as usize, to))
        }
        _ => 0,
    };
    let mut cands: Vec<(u32, u32, u32, u64, u32)> = w.next[here as usize]
        .iter()
        .copied()
        .filter(|&q| w.open(iu, q))
        .chain(std::iter::once(here))
        .map(|q| {
            let busy = u32::from(s.occupied_now.get(&q).is_some_and(|&j| j != i));
            (ahead(q), w.d(iu, q), busy, rng.next() % 1024, q)
        })
        .collect();
    cands.sort_unstable();
    // A head-on meeting in a corridor that pushing cannot resolve: move
    // away instead, pulling the other agent along behind (`swap.rs`).
    let puller = super::swap::partner(w, s, i, cands[0].4);
    if puller.is_some() {
        cands.reverse();
    }
    for (rank, &(_, _, _, _, u)) in cands.iter().enumerate() {
        if s.occupied_next.contains_key(&u) {
            continue;
        }
        let k = s.occupied_now.get(&u).copied().filter(|&k| k != i);
        if let Some(k) = k {
            // No swap, and no cycle: `k` must leave `u` along a chain that
            // does not come back to `i`.
            if s.next[k as usize] == here || s.leads_to(k, i) {
                continue;
            }
        }
        s.occupied_next.insert(u, i);
        s.next[iu] = u;
        let moved = match k {
            None => true,
            Some(_) if u == here => true,
            Some(k) if s.next[k as usize] == NONE => pibt(w, s, k, Some(i), rng),
            Some(_) => true,
        };
        if moved {
            if let (0, Some(j)) = (rank, puller) {
                super::swap::pull(w, s, i, j);
            }
            return true;
        }
        // `k` stays, reserving `u` for itself; try another.
    }
    s.occupied_next.insert(here, i);
    s.next[iu] = here;
    false
}

/// The successor of `h`'s configuration under the constraint `c` (the
/// first `c.len()` agents of its order go where `c` says), or `None`.
fn successor(w: &World<'_>, h: &High, c: &[u32], rng: &mut Rng) -> Option<Vec<u32>> {
    let n = h.config.len();
    let mut s = Step {
        now: h.config.clone(),
        next: vec![NONE; n],
        occupied_now: h
            .config
            .iter()
            .enumerate()
            .map(|(i, &r)| (r, i as u32))
            .collect(),
        occupied_next: FxHashMap::default(),
    };
    for (k, &to) in c.iter().enumerate() {
        let i = h.order[k];
        if s.occupied_next.insert(to, i).is_some() {
            return None;
        }
        s.next[i as usize] = to;
    }
    for &i in &h.order {
        if s.next[i as usize] == NONE {
            pibt(w, &mut s, i, None, rng);
        }
    }
    valid(&s.now, &s.next).then_some(s.next)
}

/// Whether the step `now → next` keeps the rules (module docs): every move
/// to a neighbour or a stay, one agent per region, no swaps, no cycles.
fn valid(now: &[u32], next: &[u32]) -> bool {
    let at: FxHashMap<u32, usize> = now.iter().enumerate().map(|(i, &r)| (r, i)).collect();
    let mut seen = rustc_hash::FxHashSet::default();
    if !next.iter().all(|&r| seen.insert(r)) {
        return false;
    }
    // Follow each mover into the region it enters: the chain must end at
    // an agent that stays or a region that was free.
    for start in 0..now.len() {
        let mut i = start;
        for _ in 0..=now.len() {
            if next[i] == now[i] {
                break;
            }
            match at.get(&next[i]) {
                None => break,
                Some(&j) if j == start => return false,
                Some(&j) => i = j,
            }
        }
    }
    true
}

/// The constrained agents' regions may only be neighbours or stays.
fn choices(w: &World<'_>, i: usize, here: u32) -> Vec<u32> {
    let mut v = vec![here];
    v.extend(
        w.next[here as usize]
            .iter()
            .copied()
            .filter(|&q| w.open(i, q)),
    );
    v
}

/// PIBT's priorities after a step: an agent off its goal gains one, one on
/// it keeps only the fraction (so it yields to those still on their way).
fn priorities(w: &World<'_>, parent: &[f32], config: &[u32]) -> (Vec<f32>, Vec<u32>) {
    let p: Vec<f32> = parent
        .iter()
        .enumerate()
        .map(|(i, &p)| {
            if w.at_goal(i, config[i]) {
                p - p.floor()
            } else {
                p + 1.0
            }
        })
        .collect();
    let mut order: Vec<u32> = (0..p.len() as u32).collect();
    order.sort_by(|&a, &b| p[b as usize].total_cmp(&p[a as usize]).then(a.cmp(&b)));
    (p, order)
}

/// The configurations from the walkers' starts to the goal configuration
/// (module docs), each a step of the rules, among the regions `fixed`
/// (taken by agents outside the crowd), or why there are none.
///
/// `work` bounds the time: at most that many agent moves are generated
/// (each successor costs one per agent); memory is bounded by
/// [`MAX_CROWD_BYTES`].
pub(crate) fn solve(
    next: &[Vec<u32>],
    fixed: &[bool],
    walkers: &[Walker],
    work: usize,
) -> Result<Vec<Vec<u32>>, NoCrowd> {
    let seed = FIRST_SEED;
    // With a hard deadline pending, first the schedules in which each such
    // agent gets nearer its goal at every step until it is there (at most
    // half the work); without one, or none such, any schedule.
    let mut strict = walkers.iter().any(|w| w.urgent && w.goal.is_some());
    let (mut first, mut spent) = (Err(NoCrowd::None), 0);
    if strict {
        (first, spent) = search(next, fixed, walkers, work / 2, seed, true);
        strict = first.is_ok();
    }
    if first.is_err() {
        let (got, used) = search(
            next,
            fixed,
            walkers,
            work.saturating_sub(spent),
            seed,
            false,
        );
        first = got;
        spent = spent.saturating_add(used);
    }
    let mut best = first?;
    // Other tie-breaks, for fewer steps (then fewer moves): what the first
    // run left of the budget, each run at most twice the first's work.
    let mut left = work.saturating_sub(spent);
    // Hard deadlines first: fewest estimated late, then least lateness
    // (in whole moves, so that a rounding difference does not outweigh a
    // step), then fewest steps and moves.
    let cost = |c: &[Vec<u32>]| {
        let (late, by) = lateness(walkers, c);
        (late, by, c.len(), moves(c).len())
    };
    let mut best_cost = cost(&best);
    // While the best still misses a hard deadline, up to
    // `CROWD_LATE_TRIES` runs.
    for k in 1..CROWD_LATE_TRIES as u64 {
        if k >= CROWD_TRIES as u64 && best_cost.0 == 0 {
            break;
        }
        let budget = left.min(spent.saturating_mul(2));
        if budget == 0 {
            break;
        }
        let (got, used) = search(
            next,
            fixed,
            walkers,
            budget,
            seed ^ k.wrapping_mul(0x9e37_79b9_7f4a_7c15),
            strict,
        );
        left = left.saturating_sub(used);
        if let Ok(c) = got {
            let c_cost = cost(&c);
            if c_cost < best_cost {
                best = c;
                best_cost = c_cost;
            }
        }
    }
    Ok(best)
}

/// When each walker is estimated to first enter its goal (infinite if it
/// never does) if `configs` runs as the runtime runs a schedule
/// (`schedule.rs`): a move may start once the walker's previous move and
/// every earlier move into or out of its target region are complete
/// (entered); a walker moving on enters the next region `pace` after the
/// last, one starting from rest (at a region's middle) half a `pace` after
/// it starts.
pub(crate) fn arrivals(walkers: &[Walker], configs: &[Vec<u32>]) -> Vec<f64> {
    let mut entered: Vec<f64> = walkers.iter().map(|w| -w.pace / 2.0).collect();
    let mut arrived: Vec<f64> = walkers
        .iter()
        .map(|w| match w.goal {
            Some(g) if g != w.start => f64::INFINITY,
            _ => 0.0,
        })
        .collect();
    let mut region: FxHashMap<u32, f64> = FxHashMap::default();
    for (i, from, to) in moves(configs) {
        let w = &walkers[i];
        let start = entered[i].max(region.get(&to).copied().unwrap_or(0.0));
        let end = (start + w.pace / 2.0).max(entered[i] + w.pace);
        entered[i] = end;
        region.insert(from, end);
        region.insert(to, end);
        if w.goal == Some(to) {
            arrived[i] = arrived[i].min(end);
        }
    }
    arrived
}

/// How many walkers are estimated to miss their hard deadline under
/// `configs`, and by how many of their moves in all (rounded up).
fn lateness(walkers: &[Walker], configs: &[Vec<u32>]) -> (usize, u64) {
    if walkers.iter().all(|w| w.deadline.is_infinite()) {
        return (0, 0);
    }
    let at = arrivals(walkers, configs);
    let mut out = (0, 0);
    for (w, &t) in walkers.iter().zip(&at) {
        if t > w.deadline {
            out.0 += 1;
            let by = (t - w.deadline) / w.pace.max(1e-9);
            out.1 += if by.is_finite() {
                by.ceil() as u64
            } else {
                u64::MAX / 4
            };
        }
    }
    out
}

/// The tie-breaks of the first run.
const FIRST_SEED: u64 = 0x2545_f491_4f6c_dd1d;

/// One run of the search with the tie-breaks of `seed`, and the work it
/// spent. `strict`: only steps in which every walker with a hard deadline
/// that is off its goal gets nearer it.
fn search(
    next: &[Vec<u32>],
    fixed: &[bool],
    walkers: &[Walker],
    work: usize,
    seed: u64,
    strict: bool,
) -> (Result<Vec<Vec<u32>>, NoCrowd>, usize) {
    let n = walkers.len();
    let mut spent = 0usize;
    let dist = walkers
        .iter()
        .map(|wk| {
            wk.goal.map(|g| {
                distances(next, g, &|r| !fixed[r as usize] && !wk.bad[r as usize])
                    .into_iter()
                    .map(|d| d.min(u32::MAX / 2))
                    .collect::<Vec<u32>>()
            })
        })
        .collect();
    let closed = (0..next.len())
        .map(|r| fixed[r] || walkers.iter().all(|wk| wk.bad[r]))
        .collect();
    let w = World {
        next,
        fixed,
        walkers,
        dist,
        closed,
    };
    let start: Vec<u32> = walkers.iter().map(|wk| wk.start).collect();
    // Priorities start at the normalised distance: the farthest first.
    let far = (0..n).map(|i| w.d(i, start[i])).max().unwrap_or(0).max(1) as f32;
    // Agents with a hard deadline first: a head start of 1,000 steps of
    // PIBT's +1 a step, and among them the least slack (the moves to spare
    // before the deadline, the agent alone) first.
    let init: Vec<f32> = (0..n)
        .map(|i| {
            let wk = &walkers[i];
            let d = w.d(i, start[i]);
            if wk.urgent {
                let spare = wk.deadline / wk.pace.max(1e-9) - f64::from(d);
                2e3 - spare.clamp(0.0, 999.0) as f32
            } else {
                d as f32 / (far + 1.0)
            }
        })
        .collect();
    let mut order: Vec<u32> = (0..n as u32).collect();
    order.sort_by(|&a, &b| {
        init[b as usize]
            .total_cmp(&init[a as usize])
            .then(a.cmp(&b))
    });
    let node_bytes = 4 * n * 3 + 64;
    let budget = (MAX_CROWD_BYTES / node_bytes).max(16);
    let mut nodes = vec![High {
        config: start.clone(),
        parent: NONE,
        priority: init,
        order,
        tree: VecDeque::from([Vec::new()]),
    }];
    let mut explored: FxHashMap<Vec<u32>, u32> = FxHashMap::default();
    explored.insert(start, 0);
    let mut open: Vec<u32> = vec![0];
    let mut rng = Rng(seed | 1);
    // Constraints are kept per node; count their agents against the budget
    // as well.
    let mut constraint_words = 0usize;
    while let Some(&top) = open.last() {
        let h = &nodes[top as usize];
        if (0..n).all(|i| w.at_goal(i, h.config[i])) {
            let mut out = Vec::new();
            let mut cur = top;
            while cur != NONE {
                out.push(nodes[cur as usize].config.clone());
                cur = nodes[cur as usize].parent;
            }
            out.reverse();
            return (Ok(out), spent);
        }
        let Some(c) = nodes[top as usize].tree.pop_front() else {
            open.pop();
            continue;
        };
        constraint_words = constraint_words.saturating_sub(c.len());
        let h = &nodes[top as usize];
        if c.len() < n {
            let i = h.order[c.len()] as usize;
            let mut more = choices(&w, i, h.config[i]);
            // Shuffled, as LaCAM does, so that no direction is favoured.
            for k in (1..more.len()).rev() {
                more.swap(k, (rng.next() % (k as u64 + 1)) as usize);
            }
            for to in more {
                let mut c2 = c.clone();
                c2.push(to);
                constraint_words += c2.len();
                nodes[top as usize].tree.push_back(c2);
            }
        }
        // The open stack grows by a revisit too: count it.
        spent = spent.saturating_add(n.max(1));
        if nodes.len().saturating_mul(node_bytes) + (constraint_words + open.len()) * 4
            > MAX_CROWD_BYTES
            || nodes.len() >= budget
            || spent > work
        {
            return (Err(NoCrowd::Budget), spent);
        }
        let h = &nodes[top as usize];
        let Some(q) = successor(&w, h, &c, &mut rng) else {
            continue;
        };
        let on_time = |i: usize| {
            let (d0, d1) = (w.d(i, h.config[i]), w.d(i, q[i]));
            !walkers[i].urgent || d0 == 0 || d1 < d0
        };
        if strict && !(0..n).all(on_time) {
            continue;
        }
        if let Some(&old) = explored.get(&q) {
            open.push(old);
            continue;
        }
        let (priority, order) = priorities(&w, &nodes[top as usize].priority, &q);
        let id = nodes.len() as u32;
        explored.insert(q.clone(), id);
        nodes.push(High {
            config: q,
            parent: top,
            priority,
            order,
            tree: VecDeque::from([Vec::new()]),
        });
        open.push(id);
    }
    (Err(NoCrowd::None), spent)
}

/// The configurations' steps as single moves `(walker, from, to)`, in an
/// order that keeps one agent per region when each move starts only after
/// every earlier move into or out of its target region is done: within a
/// step, the head of each chain first.
pub(crate) fn moves(configs: &[Vec<u32>]) -> Vec<(usize, u32, u32)> {
    let mut out = Vec::new();
    for pair in configs.windows(2) {
        let (now, next) = (&pair[0], &pair[1]);
        let at: FxHashMap<u32, usize> = now.iter().enumerate().map(|(i, &r)| (r, i)).collect();
        let mut done = vec![false; now.len()];
        for i in 0..now.len() {
            // The chain from `i`: who is in the region it enters, and so
            // on; emitted from its end.
            let mut chain = Vec::new();
            let mut k = i;
            while !done[k] && next[k] != now[k] {
                done[k] = true;
                chain.push(k);
                match at.get(&next[k]) {
                    Some(&j) => k = j,
                    None => break,
                }
            }
            for &k in chain.iter().rev() {
                out.push((k, now[k], next[k]));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `w`×`h` 4-connected grid without the cells `walls`.
    fn grid(w: u32, h: u32, walls: &[u32]) -> (Vec<Vec<u32>>, Vec<bool>) {
        let mut next = vec![Vec::new(); (w * h) as usize];
        for y in 0..h {
            for x in 0..w {
                let r = y * w + x;
                if walls.contains(&r) {
                    continue;
                }
                let mut push = |q: u32| {
                    if !walls.contains(&q) {
                        next[r as usize].push(q);
                    }
                };
                if x > 0 {
                    push(r - 1);
                }
                if x + 1 < w {
                    push(r + 1);
                }
                if y > 0 {
                    push(r - w);
                }
                if y + 1 < h {
                    push(r + w);
                }
            }
        }
        (next, vec![false; (w * h) as usize])
    }

    fn walkers(n: usize, pairs: &[(u32, u32)]) -> Vec<Walker> {
        pairs
            .iter()
            .map(|&(s, g)| Walker {
                start: s,
                goal: Some(g),
                bad: vec![false; n],
                urgent: false,
                deadline: f64::INFINITY,
                pace: 1.0,
            })
            .collect()
    }

    /// `n` distinct random starts among `cells` cells, each paired with a
    /// distinct random goal (an LCG from `state`).
    fn random_pairs(cells: u32, n: usize, state: &mut u64) -> Vec<(u32, u32)> {
        let mut all: Vec<u32> = (0..cells).collect();
        let mut shuffle = |v: &mut Vec<u32>| {
            for k in (1..v.len()).rev() {
                *state = state
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1);
                v.swap(k, (*state >> 33) as usize % (k + 1));
            }
        };
        shuffle(&mut all);
        let starts = all[..n].to_vec();
        shuffle(&mut all);
        starts.into_iter().zip(all[..n].to_vec()).collect()
    }

    /// Replays `moves` one at a time: each from where its agent is, into a
    /// neighbour no one holds; every goal reached at the end.
    fn replay(next: &[Vec<u32>], ws: &[Walker], moves: &[(usize, u32, u32)]) {
        let mut pos: Vec<u32> = ws.iter().map(|w| w.start).collect();
        for &(i, from, to) in moves {
            assert_eq!(pos[i], from);
            assert!(next[from as usize].contains(&to));
            assert!(!pos.contains(&to), "{to} is taken");
            pos[i] = to;
        }
        for (w, p) in ws.iter().zip(&pos) {
            assert_eq!(w.goal, Some(*p));
        }
    }

    /// A MovingAI map and scenario (`MISSIONC_MAP`, `MISSIONC_SCEN`, the
    /// first `MISSIONC_AGENTS`) solved by the crowd search alone, with its
    /// time and the sum of moves: `cargo test --release -p missionc-runtime
    /// --lib crowd_search_on_a_benchmark_map -- --ignored --nocapture`.
    #[test]
    #[ignore = "a benchmark: needs MISSIONC_MAP and MISSIONC_SCEN"]
    fn crowd_search_on_a_benchmark_map() {
        let (Ok(map), Ok(scen)) = (
            std::env::var("MISSIONC_MAP"),
            std::env::var("MISSIONC_SCEN"),
        ) else {
            return;
        };
        let n: usize = std::env::var("MISSIONC_AGENTS")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(100);
        let text = std::fs::read_to_string(map).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        let h: u32 = lines[1].split_whitespace().nth(1).unwrap().parse().unwrap();
        let w: u32 = lines[2].split_whitespace().nth(1).unwrap().parse().unwrap();
        let mut walls = Vec::new();
        for (y, row) in lines[4..4 + h as usize].iter().enumerate() {
            for (x, c) in row.chars().enumerate() {
                if c != '.' {
                    walls.push(y as u32 * w + x as u32);
                }
            }
        }
        // As an imported mission has them: walls are regions every agent's
        // hard part forbids.
        let (next, fixed) = grid(w, h, &[]);
        let mut wall = vec![false; next.len()];
        for &r in &walls {
            wall[r as usize] = true;
        }
        let pairs: Vec<(u32, u32)> = std::fs::read_to_string(scen)
            .unwrap()
            .lines()
            .skip(1)
            .take(n)
            .map(|l| {
                let f: Vec<u32> = l
                    .split('\t')
                    .skip(4)
                    .take(4)
                    .map(|v| v.parse().unwrap())
                    .collect();
                (f[1] * w + f[0], f[3] * w + f[2])
            })
            .collect();
        let mut ws = walkers(next.len(), &pairs);
        for wk in &mut ws {
            wk.bad = wall.clone();
        }
        let t0 = std::time::Instant::now();
        let got = solve(&next, &fixed, &ws, CROWD_START_WORK);
        let took = t0.elapsed().as_secs_f64();
        match got {
            Ok(c) => {
                let m = moves(&c);
                replay(&next, &ws, &m);
                println!(
                    "{n} agents: solved in {took:.2} s, {} steps, {} moves",
                    c.len() - 1,
                    m.len()
                );
            }
            Err(e) => println!("{n} agents: {e:?} after {took:.2} s"),
        }
    }

    #[test]
    fn a_rotation_is_not_a_step_but_a_chain_is() {
        assert!(!valid(&[0, 1, 2, 3], &[1, 2, 3, 0]));
        assert!(!valid(&[0, 1], &[1, 0]));
        assert!(valid(&[0, 1, 2], &[1, 2, 3]));
        assert_eq!(
            moves(&[vec![0, 1, 2], vec![1, 2, 3]]),
            vec![(2, 2, 3), (1, 1, 2), (0, 0, 1)]
        );
    }

    #[test]
    fn a_schedule_is_timed_as_the_runtime_runs_it() {
        // A chain of three in a row moving right by one (pace 1): the head
        // enters its next region half a pace after it starts from rest, and
        // each follower half a pace after the region it enters is left.
        // A free walker moving on takes a whole pace a region after its
        // first half.
        let ws: Vec<Walker> = [(0, 1), (1, 2), (2, 3), (10, 13)]
            .iter()
            .map(|&(s, g)| Walker {
                start: s,
                goal: Some(g),
                bad: vec![false; 14],
                urgent: false,
                deadline: f64::INFINITY,
                pace: 1.0,
            })
            .collect();
        let configs = [
            vec![0, 1, 2, 10],
            vec![1, 2, 3, 11],
            vec![1, 2, 3, 12],
            vec![1, 2, 3, 13],
        ];
        assert_eq!(arrivals(&ws, &configs), vec![1.5, 1.0, 0.5, 2.5]);
        // Lateness counts the walkers past their deadline, by whole paces.
        let mut late = ws;
        late[0].deadline = 1.0;
        late[3].deadline = 0.25;
        assert_eq!(lateness(&late, &configs), (2, 1 + 3));
    }

    #[test]
    fn an_agent_with_a_deadline_gets_nearer_its_goal_at_every_step() {
        // Random crowds on a 6×6 grid with one urgent walker: the schedule
        // found first (strict) brings it one region nearer at every step
        // until it is there.
        let (next, fixed) = grid(6, 6, &[]);
        let mut state = 11u64;
        for _ in 0..30 {
            let pairs = random_pairs(36, 20, &mut state);
            let mut ws = walkers(36, &pairs);
            ws[7].urgent = true;
            ws[7].deadline = 100.0;
            let configs = solve(&next, &fixed, &ws, 1_000_000).unwrap();
            replay(&next, &ws, &moves(&configs));
            let manhattan = |a: u32, b: u32| (a % 6).abs_diff(b % 6) + (a / 6).abs_diff(b / 6);
            let goal = ws[7].goal.unwrap();
            let d: Vec<u32> = configs.iter().map(|c| manhattan(c[7], goal)).collect();
            let first = d.iter().position(|&x| x == 0).unwrap();
            for k in 0..first {
                assert_eq!(d[k + 1] + 1, d[k], "{d:?}");
            }
        }
    }

    #[test]
    fn four_agents_round_a_block_need_the_free_cell() {
        // A 2×3 grid: four agents rotate by one place using the two free
        // cells without ever moving in a cycle.
        let (next, fixed) = grid(3, 2, &[]);
        let ws = walkers(6, &[(0, 1), (1, 2), (2, 5), (5, 4)]);
        let configs = solve(&next, &fixed, &ws, usize::MAX).unwrap();
        for p in configs.windows(2) {
            assert!(valid(&p[0], &p[1]));
        }
        replay(&next, &ws, &moves(&configs));
    }

    #[test]
    fn a_full_corridor_has_no_schedule_and_says_so() {
        // A 1×3 corridor where two agents must pass each other.
        let (next, fixed) = grid(3, 1, &[]);
        let ws = walkers(3, &[(0, 2), (2, 0)]);
        assert_eq!(solve(&next, &fixed, &ws, usize::MAX), Err(NoCrowd::None));
    }

    #[test]
    fn agents_meeting_head_on_in_a_corridor_pass_at_the_pocket_behind() {
        // A 1-wide corridor of 40 cells along the bottom of a 40×2 grid
        // whose top row is wall but for one pocket above cell 2: two agents
        // head-on at cells 4 and 5, each bound for the other's end. Pushing
        // would drive the second to the far end, where nothing can pass;
        // the first backs up to the pocket instead, pulling the other
        // along (the swap emulation), and they pass there.
        let walls: Vec<u32> = (40..80).filter(|&r| r != 42).collect();
        let (next, fixed) = grid(40, 2, &walls);
        let ws = walkers(80, &[(4, 39), (5, 0)]);
        let configs = solve(&next, &fixed, &ws, 200).expect("solved by pulls");
        replay(&next, &ws, &moves(&configs));
        // The first step is a pull: back one cell, the other following.
        assert_eq!(configs[1], vec![3, 4], "{:?}", &configs[..3]);
        // Two cells back to the pocket, then each the corridor's length.
        assert!(configs.len() <= 45, "{} steps", configs.len());
    }

    #[test]
    fn a_dense_eight_by_eight_is_solved() {
        // 56 agents on an empty 8×8, goals a fixed permutation of starts.
        let (next, fixed) = grid(8, 8, &[]);
        let pairs = random_pairs(64, 56, &mut 7u64);
        let ws = walkers(64, &pairs);
        let configs = solve(&next, &fixed, &ws, usize::MAX).unwrap();
        replay(&next, &ws, &moves(&configs));
        // The runs with other tie-breaks keep the schedule of fewest steps:
        // never more than the first run's, here far fewer.
        let (first, _) = search(&next, &fixed, &ws, usize::MAX, FIRST_SEED, false);
        let first = first.unwrap();
        assert!(configs.len() < first.len());
    }

    /// Whether the goal configuration is reachable by single moves (a
    /// breadth-first search over every configuration): the reference.
    fn reachable(next: &[Vec<u32>], ws: &[Walker]) -> bool {
        let start: Vec<u32> = ws.iter().map(|w| w.start).collect();
        let goal: Vec<u32> = ws.iter().map(|w| w.goal.unwrap()).collect();
        let mut seen = std::collections::HashSet::from([start.clone()]);
        let mut queue = VecDeque::from([start]);
        while let Some(c) = queue.pop_front() {
            if c == goal {
                return true;
            }
            for i in 0..c.len() {
                for &q in &next[c[i] as usize] {
                    if !c.contains(&q) {
                        let mut d = c.clone();
                        d[i] = q;
                        if seen.insert(d.clone()) {
                            queue.push_back(d);
                        }
                    }
                }
            }
        }
        false
    }

    #[test]
    fn solves_exactly_the_instances_a_joint_state_search_solves() {
        let mut state = 11u64;
        let mut rnd = |m: u32| {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            ((state >> 33) % m as u64) as u32
        };
        let (mut solved, mut unsolvable) = (0, 0);
        for case in 0..400 {
            let (w, h) = (2 + rnd(3), 1 + rnd(3));
            let cells = w * h;
            let walls: Vec<u32> = (0..cells).filter(|_| rnd(5) == 0).collect();
            let free: Vec<u32> = (0..cells).filter(|c| !walls.contains(c)).collect();
            if free.len() < 2 {
                continue;
            }
            let k = 1 + rnd((free.len() as u32 - 1).min(4)) as usize;
            let mut pick = |n: usize| {
                let mut f = free.clone();
                let mut out = Vec::new();
                for _ in 0..n {
                    out.push(f.remove(rnd(f.len() as u32) as usize));
                }
                out
            };
            let starts = pick(k);
            let goals = pick(k);
            let (next, fixed) = grid(w, h, &walls);
            let pairs: Vec<(u32, u32)> = starts.into_iter().zip(goals).collect();
            let ws = walkers(cells as usize, &pairs);
            let expect = reachable(&next, &ws);
            match solve(&next, &fixed, &ws, usize::MAX) {
                Ok(configs) => {
                    assert!(expect, "case {case}: {pairs:?} solved but unreachable");
                    for p in configs.windows(2) {
                        assert!(valid(&p[0], &p[1]));
                    }
                    replay(&next, &ws, &moves(&configs));
                    solved += 1;
                }
                Err(e) => {
                    assert!(
                        !expect,
                        "case {case}: {w}x{h} walls {walls:?} {pairs:?}: {e:?}"
                    );
                    assert_eq!(e, NoCrowd::None);
                    unsolvable += 1;
                }
            }
        }
        assert!(solved > 100 && unsolvable > 10, "{solved} {unsolvable}");
    }
}
