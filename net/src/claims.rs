//! Claims on regions in a wall-clock run: mutual exclusion per region, as
//! Ricart and Agrawala's, over the agents' periodic states. An agent that
//! wants to enter a region claims it with a stamp of its Lamport clock; an
//! agent grants a claim unless it is in that region or claims it itself
//! with priority (the lower stamp, then the lower index). A claim is
//! granted once every agent still in the run grants it in its latest state
//! and none is in the region.
//!
//! Why two agents never enter one region: if both were granted, each
//! granted the other's claim. An agent that granted a claim before making
//! its own had seen the other's stamp, so its own stamp is higher: the
//! other has priority, and this agent's grant of it stands while its own
//! claim is refused. The states of a sender are applied in its order (a
//! late one is dropped), so a grant is never older than the claim it
//! answers.

use missionc_runtime::sim::Grant;

/// What this agent knows of another.
struct View<T> {
    /// The sequence number of its latest state.
    seq: u64,
    /// Its region, once a state came.
    region: Option<u32>,
    claim: Option<(u32, u64)>,
    grants: Vec<(u32, u64)>,
    /// Its latest state, if not yet taken.
    fresh: Option<T>,
}

/// One agent's claims and what it knows of the others' (`T`: their
/// states).
pub(crate) struct Claims<T> {
    me: usize,
    clock: u64,
    mine: Option<(u32, u64)>,
    views: Vec<View<T>>,
}

impl<T> Claims<T> {
    pub(crate) fn new(n: usize, me: usize) -> Claims<T> {
        Claims {
            me,
            clock: 0,
            mine: None,
            views: (0..n)
                .map(|_| View {
                    seq: 0,
                    region: None,
                    claim: None,
                    grants: Vec::new(),
                    fresh: None,
                })
                .collect(),
        }
    }

    /// Files agent `from`'s state number `seq`; `false` (and nothing
    /// changes) when a later one was filed already.
    pub(crate) fn file(
        &mut self,
        from: usize,
        seq: u64,
        region: u32,
        claim: Option<(u32, u64)>,
        grants: Vec<(u32, u64)>,
        state: T,
    ) -> bool {
        let Some(v) = self.views.get_mut(from) else {
            return false;
        };
        if from == self.me || seq <= v.seq {
            return false;
        }
        if let Some((_, stamp)) = claim {
            self.clock = self.clock.max(stamp);
        }
        *v = View {
            seq,
            region: Some(region),
            claim,
            grants,
            fresh: Some(state),
        };
        true
    }

    /// Forgets what agent `from` said: its process restarted, and its new
    /// states count from 1 again.
    pub(crate) fn forget(&mut self, from: usize) {
        if let Some(v) = self.views.get_mut(from) {
            *v = View {
                seq: 0,
                region: v.region,
                claim: None,
                grants: Vec::new(),
                fresh: None,
            };
        }
    }

    /// Agent `from`'s latest state, if it came since the last call.
    pub(crate) fn take(&mut self, from: usize) -> Option<T> {
        self.views.get_mut(from).and_then(|v| v.fresh.take())
    }

    /// The own claim: region `r` (a new stamp when it changes), or none;
    /// and what became of it, counting only the agents not `gone`.
    pub(crate) fn claim(&mut self, r: Option<u32>, gone: &dyn Fn(usize) -> bool) -> Grant {
        match (r, self.mine) {
            (None, _) => {
                self.mine = None;
                return Grant::Granted;
            }
            (Some(r), Some((c, _))) if c == r => {}
            (Some(r), _) => {
                self.clock += 1;
                self.mine = Some((r, self.clock));
            }
        }
        let Some((r, stamp)) = self.mine else {
            return Grant::Granted;
        };
        let mut pending = false;
        for (j, v) in self.views.iter().enumerate() {
            if j == self.me || gone(j) {
                continue;
            }
            if v.region == Some(r) {
                return Grant::Held(j);
            }
            if let Some((cr, cs)) = v.claim {
                if cr == r && (cs, j) < (stamp, self.me) {
                    return Grant::Held(j);
                }
            }
            if !v.grants.contains(&(self.me as u32, stamp)) {
                pending = true;
            }
        }
        if pending {
            Grant::Pending
        } else {
            Grant::Granted
        }
    }

    /// The own claim, as published.
    pub(crate) fn mine(&self) -> Option<(u32, u64)> {
        self.mine
    }

    /// The claims this agent grants while in region `here`: every other's
    /// latest claim but on `here` or on the region it claims first.
    pub(crate) fn grants(&self, here: u32) -> Vec<(u32, u64)> {
        let mut out = Vec::new();
        for (j, v) in self.views.iter().enumerate() {
            let Some((r, stamp)) = v.claim else {
                continue;
            };
            if j == self.me || r == here {
                continue;
            }
            let first = self
                .mine
                .is_some_and(|(mr, ms)| mr == r && (ms, self.me) < (stamp, j));
            if !first {
                out.push((j as u32, stamp));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A state on the wire: sender, sequence, region, claim, grants.
    type Wire = (usize, u64, u32, Option<(u32, u64)>, Vec<(u32, u64)>);

    /// Agents that each go back and forth between a region of their own
    /// and one region they all want, over a network that delays every
    /// message by 0 to `delay` ticks (so reorders them) and drops some;
    /// the ground truth never has two agents in the shared region, and
    /// every agent gets in.
    fn contend(n: usize, delay: u64, drop_every: u64, seed: u64) {
        const SHARED: u32 = 100;
        let mut claims: Vec<Claims<()>> = (0..n).map(|i| Claims::new(n, i)).collect();
        let mut region: Vec<u32> = (0..n as u32).collect();
        let mut stay = vec![0u32; n];
        let mut visits = vec![0u32; n];
        let mut seq = vec![0u64; n];
        let mut in_flight: Vec<(u64, usize, Wire)> = Vec::new();
        let mut rng = seed;
        let mut next = move || {
            rng = rng
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            rng >> 33
        };
        for tick in 0..4_000u64 {
            // Deliver what is due.
            let (due, later): (Vec<_>, Vec<_>) =
                in_flight.into_iter().partition(|(at, _, _)| *at <= tick);
            in_flight = later;
            for (_, to, (from, s, r, c, g)) in due {
                claims[to].file(from, s, r, c, g, ());
            }
            for i in 0..n {
                let want = if region[i] == SHARED {
                    stay[i] += 1;
                    // Leaves after a few ticks.
                    (stay[i] < 3).then_some(SHARED)
                } else {
                    Some(SHARED)
                };
                let here = region[i];
                let grant = claims[i].claim(want.filter(|&w| w != here), &|_| false);
                if region[i] == SHARED && want.is_none() {
                    region[i] = i as u32;
                } else if want == Some(SHARED) && here != SHARED && grant == Grant::Granted {
                    region[i] = SHARED;
                    stay[i] = 0;
                    visits[i] += 1;
                }
                let inside = region.iter().filter(|&&r| r == SHARED).count();
                assert!(inside <= 1, "tick {tick}: {inside} agents in the region");
                seq[i] += 1;
                let wire = (
                    i,
                    seq[i],
                    region[i],
                    claims[i].mine(),
                    claims[i].grants(region[i]),
                );
                for to in (0..n).filter(|&to| to != i) {
                    if drop_every > 0 && next() % drop_every == 0 {
                        continue;
                    }
                    in_flight.push((tick + next() % (delay + 1), to, wire.clone()));
                }
            }
        }
        assert!(visits.iter().all(|&v| v > 0), "someone starved: {visits:?}");
    }

    #[test]
    fn two_agents_never_hold_one_region_on_a_late_network() {
        for seed in 0..20 {
            contend(2, 5, 0, seed);
        }
    }

    #[test]
    fn five_agents_never_hold_one_region_with_drops_and_delays() {
        for seed in 0..20 {
            contend(5, 8, 7, seed);
        }
    }

    #[test]
    fn late_states_are_not_applied_and_the_clock_follows_claims() {
        let mut c: Claims<u32> = Claims::new(3, 0);
        assert!(c.file(1, 5, 7, Some((9, 40)), vec![], 5));
        assert!(!c.file(1, 4, 8, None, vec![], 4), "older than the last");
        assert_eq!(c.take(1), Some(5));
        assert_eq!(c.take(1), None);
        // A claim after seeing stamp 40 is stamped above it, so agent 1's
        // claim on 9 comes first.
        assert_eq!(c.claim(Some(9), &|_| false), Grant::Held(1));
        assert!(c.mine().is_some_and(|(_, s)| s > 40));
        // Agent 2 has sent nothing: its grant is pending.
        assert_eq!(c.claim(Some(3), &|_| false), Grant::Pending);
        // Without agent 2 (gone) and with agent 1's grant, granted.
        let stamp = c.mine().map(|m| m.1).unwrap();
        c.file(1, 6, 7, None, vec![(0, stamp)], 6);
        assert_eq!(c.claim(Some(3), &|j| j == 2), Grant::Granted);
        // Agent 0 grants 1's claim on 9 while it claims 3, not while in 9.
        c.file(1, 7, 7, Some((9, 41)), vec![(0, stamp)], 7);
        assert_eq!(c.grants(2), vec![(1, 41)]);
        assert_eq!(c.grants(9), vec![]);
    }
}
