//! PIBT's swap emulation (after Okumura's LaCAM3, `pibt.cpp`), for the
//! crowd search of `lacam.rs`: two agents meeting head-on in a corridor
//! where pushing cannot help (the one behind would be pushed all the way
//! back) resolve it by *pulling*: the agent that would push moves away
//! instead, and the other follows it into the region it leaves. Once the
//! pair reaches a region with a side branch, one steps aside and they pass.
//!
//! A pull is a chain (the follower enters the region its leader leaves), so
//! it keeps the runtime's rules: no swap within a step, no cycle.

use super::lacam::{Step, World, NONE};

/// The neighbours of `v` some agent may stand in (not held by an agent
/// outside the crowd, nor forbidden to all, as walls are).
fn near<'a>(w: &'a World<'_>, v: u32) -> impl Iterator<Item = u32> + 'a {
    w.next[v as usize]
        .iter()
        .copied()
        .filter(move |&u| !w.closed[u as usize])
}

/// The neighbours of `v` that count as ways through: not `back` (where the
/// walk came from), nor a dead end held by an agent on its goal there.
fn ways(w: &World<'_>, s: &Step, v: u32, back: u32) -> (usize, Option<u32>) {
    let mut n = 0;
    let mut other = None;
    for u in near(w, v) {
        let parked = near(w, u).count() == 1
            && s.occupied_now
                .get(&u)
                .is_some_and(|&k| w.walkers[k as usize].goal == Some(u));
        if u != back && !parked {
            n += 1;
            other = Some(u);
        }
    }
    (n, other)
}

/// Whether `pusher` (in `v_pusher`) pushing `puller` (in `v_puller`)
/// along the corridor ahead would never let either through: the corridor
/// runs towards the pusher's goal with no branch to step aside into, and
/// the puller wants to go the other way.
fn required(
    w: &World<'_>,
    s: &Step,
    pusher: u32,
    puller: u32,
    v_pusher: u32,
    v_puller: u32,
) -> bool {
    let (p, q) = (pusher as usize, puller as usize);
    let (mut a, mut b) = (v_pusher, v_puller);
    // The pusher's distance falls at each hop: the walk ends.
    while w.d(p, b) < w.d(p, a) {
        let (n, other) = ways(w, s, b, a);
        if n >= 2 {
            return false;
        }
        let Some(next) = other.filter(|_| n == 1) else {
            break;
        };
        a = b;
        b = next;
    }
    w.d(q, a) < w.d(q, b) && (w.d(p, a) == 0 || w.d(p, b) < w.d(p, a))
}

/// Whether a pull from `v_pusher` (the puller starts behind, in
/// `v_puller`) reaches a branch where the two can pass.
fn possible(w: &World<'_>, s: &Step, v_pusher: u32, v_puller: u32) -> bool {
    let (mut a, mut b) = (v_pusher, v_puller);
    for _ in 0..w.next.len() {
        if b == v_pusher {
            return false;
        }
        let (n, other) = ways(w, s, b, a);
        if n >= 2 {
            return true;
        }
        let Some(next) = other.filter(|_| n == 1) else {
            return false;
        };
        a = b;
        b = next;
    }
    false
}

/// The agent `i` should pull this step, if a swap is required and possible
/// (`best`: the region `i` would enter first).
pub(super) fn partner(w: &World<'_>, s: &Step, i: u32, best: u32) -> Option<u32> {
    let here = s.now[i as usize];
    // The agent in the way, coming towards `i`.
    if let Some(&j) = s.occupied_now.get(&best) {
        if j != i
            && s.next[j as usize] == NONE
            && required(w, s, i, j, here, best)
            && possible(w, s, best, here)
        {
            return Some(j);
        }
    }
    // Clearing the way for an agent behind `i` that would push it from
    // one step ahead.
    if best != here {
        for u in near(w, here) {
            if let Some(&k) = s.occupied_now.get(&u) {
                if k != i
                    && best != s.now[k as usize]
                    && required(w, s, k, i, here, best)
                    && possible(w, s, best, here)
                {
                    return Some(k);
                }
            }
        }
    }
    None
}

/// Pulls `j` into the region `i` leaves, if it is free, `j` undecided and
/// may enter it, and the step stays a chain (no swap, no cycle).
pub(super) fn pull(w: &World<'_>, s: &mut Step, i: u32, j: u32) {
    let (iu, ju) = (i as usize, j as usize);
    let from = s.now[iu];
    if s.next[ju] != NONE
        || s.next[iu] == from
        || s.next[iu] == s.now[ju]
        || s.occupied_next.contains_key(&from)
        || !w.next[s.now[ju] as usize].contains(&from)
        || !w.open(ju, from)
    {
        return;
    }
    s.next[ju] = from;
    s.occupied_next.insert(from, j);
    if s.leads_to(j, j) {
        s.next[ju] = NONE;
        s.occupied_next.remove(&from);
    }
}
