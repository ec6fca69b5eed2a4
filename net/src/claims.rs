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
//!
//! The run's times are ticks, and a process late on the wall clock runs
//! its ticks back to back until it catches up: a grant can reach it at a
//! tick before the one at which the grantor left the region. So a grant
//! says since which tick the grantor has been out of the region, and the
//! claim is granted no earlier than that tick: the traces, not only the
//! robots, never have two agents in one region. (A late agent waits only
//! where another was in the region after the late agent's own time, which
//! in the run's time is a real conflict.)

use missionc_runtime::sim::Grant;
use std::collections::HashMap;

/// What an agent's state says of its claims.
#[derive(Clone, Debug)]
pub(crate) struct Said {
    /// The state's sequence number.
    pub(crate) seq: u64,
    /// The sender's region.
    pub(crate) region: u32,
    /// The sender's claim: region and stamp.
    pub(crate) claim: Option<(u32, u64)>,
    /// The claims it grants.
    pub(crate) grants: Vec<Leave>,
}

/// One granted claim, as a state says it: `(claimant, stamp, since)`, the
/// grantor out of the claimed region since its tick `since`.
pub(crate) type Leave = (u32, u64, u64);

/// What this agent knows of another.
struct View<T> {
    /// The sequence number of its latest state.
    seq: u64,
    /// Its region, once a state came.
    region: Option<u32>,
    claim: Option<(u32, u64)>,
    grants: Vec<Leave>,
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
    /// The own region at the last state, and per region the tick of the
    /// first state the own agent was out of it after being in it.
    here: Option<u32>,
    left: HashMap<u32, u64>,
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
            here: None,
            left: HashMap::new(),
        }
    }

    /// Files what agent `from` said, with its state; `false` (and nothing
    /// changes) when a later state was filed already.
    pub(crate) fn file(&mut self, from: usize, said: Said, state: T) -> bool {
        let Said {
            seq,
            region,
            claim,
            grants,
        } = said;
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

    /// The own claim at tick `now`: region `r` (a new stamp when it
    /// changes), or none; and what became of it, counting only the agents
    /// not `gone`. A granted claim is pending while `now` is before a
    /// grantor's tick of leaving the region.
    pub(crate) fn claim(
        &mut self,
        r: Option<u32>,
        now: u64,
        gone: &dyn Fn(usize) -> bool,
    ) -> Grant {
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
            let granted = v
                .grants
                .iter()
                .any(|&(c, s, since)| (c, s) == (self.me as u32, stamp) && since <= now);
            if !granted {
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

    /// The claims this agent grants in its state after tick `k`, in region
    /// `here`: every other's latest claim but on `here` or on the region it
    /// claims first, each with the tick since which it has been out of the
    /// claimed region (0: never in it).
    pub(crate) fn grants(&mut self, here: u32, k: u64) -> Vec<Leave> {
        if let Some(was) = self.here.filter(|&was| was != here) {
            self.left.insert(was, k);
        }
        self.here = Some(here);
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
                let since = self.left.get(&r).copied().unwrap_or(0);
                out.push((j as u32, stamp, since));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn said(seq: u64, region: u32, claim: Option<(u32, u64)>, grants: Vec<Leave>) -> Said {
        Said {
            seq,
            region,
            claim,
            grants,
        }
    }

    /// How late the agents' processes are.
    #[derive(Clone, Copy)]
    enum Late {
        /// Never: one tick each round.
        Never,
        /// A process misses rounds at random, then runs its ticks back to
        /// back (up to three a round) until it is on time again, as a late
        /// process does on the wall clock.
        Stalls,
        /// Agent 0 starts this many rounds late and never catches up.
        Behind(u64),
    }

    /// Agents that each go back and forth between a region of their own
    /// and one region they all want, over a network that delays every
    /// message by 0 to `delay` rounds (so reorders them) and drops some,
    /// their processes `late`. Neither the ground truth (by rounds) nor the
    /// agents' own records (by their ticks) ever have two agents in the
    /// shared region, and every agent gets in.
    fn contend(n: usize, delay: u64, drop_every: u64, late: Late, seed: u64) {
        const SHARED: u32 = 100;
        let mut claims: Vec<Claims<()>> = (0..n).map(|i| Claims::new(n, i)).collect();
        let mut region: Vec<u32> = (0..n as u32).collect();
        let mut stay = vec![0u32; n];
        let mut visits = vec![0u32; n];
        let mut seq = vec![0u64; n];
        // Each agent's next tick, and its stays in the shared region by
        // its ticks: [enter, leave).
        let mut tick = vec![0u64; n];
        let mut stays: Vec<(usize, u64, u64)> = Vec::new();
        let mut entered = vec![0u64; n];
        let mut in_flight: Vec<(u64, usize, usize, Said)> = Vec::new();
        let mut rng = seed;
        let mut next = move || {
            rng = rng
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            rng >> 33
        };
        for round in 0..4_000u64 {
            // Deliver what is due.
            let (due, later): (Vec<_>, Vec<_>) = in_flight
                .into_iter()
                .partition(|(at, _, _, _)| *at <= round);
            in_flight = later;
            for (_, to, from, s) in due {
                claims[to].file(from, s, ());
            }
            for i in 0..n {
                let runs = match late {
                    Late::Never => 1,
                    Late::Stalls if next() % 8 == 0 => 0,
                    Late::Stalls => (round + 1 - tick[i]).min(3),
                    Late::Behind(by) if i == 0 => u64::from(round >= by),
                    Late::Behind(_) => 1,
                };
                for _ in 0..runs {
                    let k = tick[i];
                    tick[i] += 1;
                    let want = if region[i] == SHARED {
                        stay[i] += 1;
                        // Leaves after a few ticks.
                        (stay[i] < 3).then_some(SHARED)
                    } else {
                        Some(SHARED)
                    };
                    let here = region[i];
                    let grant = claims[i].claim(want.filter(|&w| w != here), k, &|_| false);
                    if region[i] == SHARED && want.is_none() {
                        region[i] = i as u32;
                        stays.push((i, entered[i], k));
                    } else if want == Some(SHARED) && here != SHARED && grant == Grant::Granted {
                        region[i] = SHARED;
                        stay[i] = 0;
                        visits[i] += 1;
                        entered[i] = k;
                    }
                    let inside = region.iter().filter(|&&r| r == SHARED).count();
                    assert!(inside <= 1, "round {round}: {inside} agents in the region");
                    seq[i] += 1;
                    let grants = claims[i].grants(region[i], k);
                    let s = said(seq[i], region[i], claims[i].mine(), grants);
                    for to in (0..n).filter(|&to| to != i) {
                        if drop_every > 0 && next() % drop_every == 0 {
                            continue;
                        }
                        in_flight.push((round + next() % (delay + 1), to, i, s.clone()));
                    }
                }
            }
        }
        assert!(visits.iter().all(|&v| v > 0), "someone starved: {visits:?}");
        for p in &stays {
            for q in &stays {
                assert!(
                    p.0 == q.0 || p.2 <= q.1 || q.2 <= p.1,
                    "by their own ticks both in the region: {p:?} and {q:?}"
                );
            }
        }
    }

    #[test]
    fn two_agents_never_hold_one_region_on_a_late_network() {
        for seed in 0..20 {
            contend(2, 5, 0, Late::Never, seed);
        }
    }

    #[test]
    fn five_agents_never_hold_one_region_with_drops_and_delays() {
        for seed in 0..20 {
            contend(5, 8, 7, Late::Never, seed);
        }
    }

    #[test]
    fn late_processes_never_record_two_agents_in_one_region() {
        for seed in 0..20 {
            contend(2, 3, 0, Late::Stalls, seed);
            contend(5, 8, 7, Late::Stalls, seed);
        }
    }

    #[test]
    fn a_process_that_stays_late_still_gets_in() {
        for seed in 0..10 {
            contend(2, 3, 0, Late::Behind(50), seed);
            contend(4, 5, 9, Late::Behind(200), seed);
        }
    }

    #[test]
    fn late_states_are_not_applied_and_the_clock_follows_claims() {
        let mut c: Claims<u32> = Claims::new(3, 0);
        assert!(c.file(1, said(5, 7, Some((9, 40)), vec![]), 5));
        assert!(
            !c.file(1, said(4, 8, None, vec![]), 4),
            "older than the last"
        );
        assert_eq!(c.take(1), Some(5));
        assert_eq!(c.take(1), None);
        // A claim after seeing stamp 40 is stamped above it, so agent 1's
        // claim on 9 comes first.
        assert_eq!(c.claim(Some(9), 6, &|_| false), Grant::Held(1));
        assert!(c.mine().is_some_and(|(_, s)| s > 40));
        // Agent 2 has sent nothing: its grant is pending.
        assert_eq!(c.claim(Some(3), 6, &|_| false), Grant::Pending);
        // Without agent 2 (gone) and with agent 1's grant, granted.
        let stamp = c.mine().map(|m| m.1).unwrap();
        c.file(1, said(6, 7, None, vec![(0, stamp, 0)]), 6);
        assert_eq!(c.claim(Some(3), 6, &|j| j == 2), Grant::Granted);
        // Agent 0 grants 1's claim on 9 while it claims 3, not while in 9;
        // once out of 9 (after tick 12), with the tick it left.
        c.file(1, said(7, 7, Some((9, 41)), vec![(0, stamp, 0)]), 7);
        assert_eq!(c.grants(2, 10), vec![(1, 41, 0)]);
        assert_eq!(c.grants(9, 11), vec![]);
        assert_eq!(c.grants(2, 12), vec![(1, 41, 12)]);
    }

    #[test]
    fn a_claim_is_granted_no_earlier_than_its_grantor_left() {
        let mut c: Claims<()> = Claims::new(2, 0);
        c.file(1, said(1, 4, None, vec![]), ());
        assert_eq!(c.claim(Some(4), 20, &|_| false), Grant::Held(1));
        // Agent 1 left region 4 after its tick 30 and grants the claim;
        // the grant reaches this agent, late, at its tick 20: pending
        // until its tick 30.
        let stamp = c.mine().map(|m| m.1).unwrap();
        c.file(1, said(2, 5, None, vec![(0, stamp, 30)]), ());
        assert_eq!(c.claim(Some(4), 20, &|_| false), Grant::Pending);
        assert_eq!(c.claim(Some(4), 29, &|_| false), Grant::Pending);
        assert_eq!(c.claim(Some(4), 30, &|_| false), Grant::Granted);
    }
}
