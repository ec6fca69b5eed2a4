//! The agents' protocol, sans IO: every decision of the distributed run
//! that is not moving bytes. When to send again while waiting
//! ([`Backoff`]) and the one shape of the four waits ([`Retry`]: join,
//! rejoin, a wanted state, the closing byes); how long a state usually
//! takes ([`WaitTime`]); which wanted message to send again ([`Answers`]);
//! and what a process knows of restarts ([`Rejoin`]: who restarted, whom
//! the leader readmits, in which round each returns). Time is given, never
//! read, and nothing here sends or receives, so all of it is tested
//! without sockets or clocks; the transport (`peers.rs`, zenoh) drives it,
//! and a second transport would drive the same machines.

use missionc_runtime::sim::Resume;
use std::time::{Duration, Instant};

/// How long a state usually takes to come, from the waits that ended
/// without asking (an estimate of the mean and the deviation, as TCP
/// estimates its round trip): a state is asked for again only after the
/// mean plus four deviations, so a long chain of agents that each wait a
/// hop for the one before does not ask at every hop.
#[derive(Clone, Copy, Debug)]
pub(crate) struct WaitTime {
    mean: f64,
    deviation: f64,
}

impl WaitTime {
    pub(crate) fn new(first: Duration) -> WaitTime {
        WaitTime {
            mean: first.as_secs_f64() / 2.0,
            deviation: first.as_secs_f64() / 8.0,
        }
    }

    pub(crate) fn note(&mut self, waited: Duration) {
        let w = waited.as_secs_f64();
        self.deviation = 0.75 * self.deviation + 0.25 * (w - self.mean).abs();
        self.mean = 0.875 * self.mean + 0.125 * w;
    }

    /// How long to wait before asking: at least `least`, at most `most`.
    pub(crate) fn patience(&self, least: Duration, most: Duration) -> Duration {
        Duration::from_secs_f64(self.mean + 4.0 * self.deviation).clamp(least, most.max(least))
    }
}

/// When to send something again while waiting: first after `gap`, then
/// after gaps half as long again each time, up to `most` (join, rejoin,
/// asking for a state or a bye).
pub(crate) struct Backoff {
    next: Instant,
    gap: Duration,
    most: Duration,
}

impl Backoff {
    /// The first sending due at `first` (now, or later), the one after it
    /// `gap` later.
    pub(crate) fn new(first: Instant, gap: Duration, most: Duration) -> Backoff {
        Backoff {
            next: first,
            gap,
            most,
        }
    }

    /// When the next sending is due.
    pub(crate) fn next(&self) -> Instant {
        self.next
    }

    /// Whether a sending is due at `now`; if so, the next is scheduled.
    pub(crate) fn due(&mut self, now: Instant) -> bool {
        if now < self.next {
            return false;
        }
        self.next = now + self.gap;
        self.gap = (self.gap * 3 / 2).min(self.most);
        true
    }
}

/// What a wait does next ([`Retry::next`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Next {
    /// What it waited for has come: stop.
    Done,
    /// Its time is up without it: stop and say so.
    Expired,
    /// Send (hello, want) now, then wait until the instant.
    Send(Instant),
    /// Wait for messages until the instant.
    Wait(Instant),
}

/// One of the protocol's waits: until what is waited for has come, or a
/// time limit (if any) has passed, sending again on a [`Backoff`]. The
/// join, the rejoin, the wait for a state and the wait for the byes are
/// all this; the transport files what arrives between calls.
pub(crate) struct Retry {
    deadline: Option<Instant>,
    backoff: Backoff,
}

impl Retry {
    /// A wait that gives up at `deadline` (never for `None`), sending as
    /// `backoff` says.
    pub(crate) fn new(deadline: Option<Instant>, backoff: Backoff) -> Retry {
        Retry { deadline, backoff }
    }

    /// What to do at `now`, `settled` whether what is waited for has come.
    pub(crate) fn next(&mut self, now: Instant, settled: bool) -> Next {
        if settled {
            return Next::Done;
        }
        if self.deadline.is_some_and(|d| now > d) {
            return Next::Expired;
        }
        if self.backoff.due(now) {
            Next::Send(self.backoff.next())
        } else {
            Next::Wait(self.backoff.next())
        }
    }
}

/// The agents other than `me` of `n` for which `pending` holds (a join's
/// missing hellos, a finish's missing byes).
pub(crate) fn others(n: usize, me: usize, pending: impl Fn(usize) -> bool) -> Vec<usize> {
    (0..n).filter(|&j| j != me && pending(j)).collect()
}

/// What an agent sends again when a peer wants a message: one of its last
/// two states (an agent after it may still want the one before its last:
/// it computes this agent's step from it), or its bye once the run ended
/// before the step wanted; at most once per half resend time for the same
/// step (one answer reaches every peer).
#[derive(Default)]
pub(crate) struct Answers {
    /// The last state sent: its step and bytes.
    last_state: Option<(u64, Vec<u8>)>,
    /// The one before it.
    before: Option<(u64, Vec<u8>)>,
    /// The bye, once said: the last step and its bytes.
    pub(crate) bye: Option<(u64, Vec<u8>)>,
    /// The step last answered, and when.
    answered: Option<(u64, Instant)>,
}

impl Answers {
    /// The bytes to send again for a want of the state after step `k` at
    /// `now`, if any (`resend`: [`crate::Options::resend`]).
    pub(crate) fn answer(&mut self, k: u64, now: Instant, resend: Duration) -> Option<Vec<u8>> {
        let recent = self
            .answered
            .is_some_and(|(a, t)| a == k && now.duration_since(t) < resend / 2);
        if recent {
            return None;
        }
        let state = [&self.last_state, &self.before]
            .into_iter()
            .flatten()
            .find(|(s, _)| *s == k);
        let bytes = match (state, &self.bye) {
            (Some((_, b)), _) => b.clone(),
            (_, Some((e, b))) if *e < k => b.clone(),
            _ => return None,
        };
        self.answered = Some((k, now));
        Some(bytes)
    }

    /// The state after step `k` was sent as `bytes`.
    pub(crate) fn sent(&mut self, k: u64, bytes: Vec<u8>) {
        self.before = self.last_state.replace((k, bytes));
    }
}

/// What a hello that says its process restarted means ([`Rejoin::restart_of`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) enum Restart {
    /// A new restart: its old process is gone (its states start again
    /// from 1: forget its claims).
    New,
    /// An echo of a rejoin already granted: these bytes (the state handed
    /// to it) are to be sent again, in case they were lost.
    Echo(Option<Vec<u8>>),
}

/// What a process knows of restarts. A restarted process says hello with
/// `rejoin` and an incarnation of its own; the leader (the first agent not
/// lost) readmits it with its next state, so every process learns in the
/// same round that it returns in the round after, and the leader hands it
/// the state of the run.
#[derive(Default)]
pub(crate) struct Rejoin {
    /// Per agent: the incarnation of its process heard last.
    incarnation: Vec<u64>,
    /// Per agent: the incarnation readmitted last (its later hellos are
    /// echoes, not a new restart).
    readmitted: Vec<u64>,
    /// Per agent: restarted and not yet readmitted (a wait for its state
    /// ends: its old process is gone).
    restarted: Vec<bool>,
    /// Agents returning, and the round they return in.
    returning: Vec<(usize, u64)>,
    /// In the leader: the agents readmitted, told with the next state.
    readmit_next: Vec<u32>,
    /// In the leader: the last state handed over, to whom, and its bytes.
    pub(crate) handed: Option<(Vec<u32>, Vec<u8>)>,
    /// In a rejoining process: the state it was handed.
    pub(crate) resumed: Option<Resume>,
    /// Agents taken back, and the round they returned in.
    pub(crate) log: Vec<(usize, u64)>,
}

impl Rejoin {
    /// For a run of `n` agents.
    pub(crate) fn new(n: usize) -> Rejoin {
        Rejoin {
            incarnation: vec![0; n],
            readmitted: vec![0; n],
            restarted: vec![false; n],
            ..Rejoin::default()
        }
    }

    /// Whether agent `s` restarted and is not yet readmitted.
    pub(crate) fn restarted(&self, s: usize) -> bool {
        self.restarted.get(s).copied().unwrap_or(false)
    }

    /// Agent `from`'s process says it restarted (start `incarnation`).
    pub(crate) fn restart_of(&mut self, from: usize, incarnation: u64) -> Restart {
        if incarnation == self.readmitted[from] {
            let again = self
                .handed
                .as_ref()
                .filter(|(to, _)| to.contains(&(from as u32)))
                .map(|(_, bytes)| bytes.clone());
            return Restart::Echo(again);
        }
        self.incarnation[from] = incarnation;
        self.restarted[from] = true;
        Restart::New
    }

    /// A state of round `k` said the agents `readmit` return: they do in
    /// round `k + 1`.
    pub(crate) fn readmitted_with(&mut self, readmit: &[u32], k: u64) {
        for &r in readmit {
            let r = r as usize;
            if r < self.restarted.len() && !self.returning.iter().any(|x| x.0 == r) {
                self.returning.push((r, k + 1));
            }
        }
    }

    /// The agents the next state readmits (the leader's; taken once).
    pub(crate) fn take_readmit(&mut self) -> Vec<u32> {
        std::mem::take(&mut self.readmit_next)
    }

    /// On the wall clock (no rounds to agree on): every agent that
    /// restarted is taken back at once, at tick `now`.
    pub(crate) fn take_all_back(&mut self, now: u64) -> Vec<usize> {
        let back: Vec<usize> = (0..self.restarted.len())
            .filter(|&s| self.restarted[s])
            .collect();
        self.took_back(&back, now);
        back
    }

    /// The agents `back` are taken back at round or tick `at`.
    fn took_back(&mut self, back: &[usize], at: u64) {
        for &s in back {
            self.restarted[s] = false;
            self.readmitted[s] = self.incarnation[s];
            self.log.push((s, at));
        }
    }

    /// Round `k` of process `me` with the agents `lost`: the agents that
    /// return in it. The leader (the first agent not lost) readmits every
    /// lost agent that restarted, for the next round.
    pub(crate) fn returning(&mut self, me: usize, k: u64, lost: &[usize]) -> Vec<usize> {
        let leader = (0..self.restarted.len()).find(|i| !lost.contains(i));
        if leader == Some(me) {
            for &s in lost {
                if self.restarted[s] && !self.returning.iter().any(|x| x.0 == s) {
                    self.returning.push((s, k + 1));
                    self.readmit_next.push(s as u32);
                }
            }
        }
        let (now, later): (Vec<_>, Vec<_>) = self.returning.iter().partition(|x| x.1 <= k);
        self.returning = later;
        let back: Vec<usize> = now
            .into_iter()
            .map(|(s, _)| s)
            .filter(|s| lost.contains(s))
            .collect();
        self.took_back(&back, k);
        back
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_backoff_waits_half_as_long_again_each_time_up_to_its_most() {
        let t0 = Instant::now();
        let ms = Duration::from_millis;
        let mut b = Backoff::new(t0 + ms(10), ms(20), ms(50));
        assert!(!b.due(t0), "not before the first");
        assert!(b.due(t0 + ms(10)));
        // Gaps 20, 30, 45, then 50 (capped), 50.
        let mut at = t0 + ms(10);
        for gap in [20, 30, 45, 50, 50] {
            assert!(!b.due(at + ms(gap - 1)), "gap {gap}");
            at += ms(gap);
            assert!(b.due(at), "gap {gap}");
        }
    }

    #[test]
    fn patience_follows_the_waits_within_its_bounds() {
        let ms = Duration::from_millis;
        let mut w = WaitTime::new(ms(20));
        // At first: mean 10 ms, deviation 2.5 ms: 20 ms, within [5, 100].
        assert_eq!(w.patience(ms(5), ms(100)), ms(20));
        // Long waits raise it, up to the most.
        for _ in 0..50 {
            w.note(ms(400));
        }
        assert_eq!(w.patience(ms(5), ms(100)), ms(100));
        // Short, steady waits bring it down to the least.
        for _ in 0..200 {
            w.note(ms(1));
        }
        assert_eq!(w.patience(ms(5), ms(100)), ms(5));
    }

    #[test]
    fn a_retry_sends_on_its_backoff_until_settled_or_expired() {
        let t0 = Instant::now();
        let ms = Duration::from_millis;
        let mut r = Retry::new(Some(t0 + ms(100)), Backoff::new(t0, ms(20), ms(40)));
        // At once: send, then wait 20 ms.
        assert_eq!(r.next(t0, false), Next::Send(t0 + ms(20)));
        assert_eq!(r.next(t0 + ms(5), false), Next::Wait(t0 + ms(20)));
        assert_eq!(r.next(t0 + ms(20), false), Next::Send(t0 + ms(50)));
        // Settled wins over everything, even past the deadline.
        assert_eq!(r.next(t0 + ms(500), true), Next::Done);
        assert_eq!(r.next(t0 + ms(101), false), Next::Expired);
        // Without a deadline it never expires.
        let mut forever = Retry::new(None, Backoff::new(t0, ms(20), ms(40)));
        assert!(matches!(
            forever.next(t0 + ms(1 << 30), false),
            Next::Send(_)
        ));
    }

    #[test]
    fn an_answer_is_one_of_the_last_two_states_or_the_bye_and_not_twice_at_once() {
        let t0 = Instant::now();
        let ms = Duration::from_millis;
        let mut a = Answers::default();
        assert_eq!(a.answer(3, t0, ms(20)), None, "nothing sent yet");
        a.sent(2, b"s2".to_vec());
        a.sent(3, b"s3".to_vec());
        assert_eq!(a.answer(1, t0, ms(20)), None, "an older state is gone");
        assert_eq!(
            a.answer(2, t0, ms(20)),
            Some(b"s2".to_vec()),
            "the one before the last is kept"
        );
        assert_eq!(a.answer(3, t0, ms(20)), Some(b"s3".to_vec()));
        assert_eq!(a.answer(3, t0 + ms(9), ms(20)), None, "answered just now");
        assert_eq!(a.answer(3, t0 + ms(10), ms(20)), Some(b"s3".to_vec()));
        // The run ended at 3: a want of 4 or later gets the bye.
        a.bye = Some((3, b"bye".to_vec()));
        assert_eq!(a.answer(4, t0, ms(20)), Some(b"bye".to_vec()));
        assert_eq!(a.answer(9, t0, ms(20)), Some(b"bye".to_vec()));
        assert_eq!(others(4, 1, |j| j != 2), vec![0, 3]);
    }

    /// Three processes, agent 2 restarted while lost: only the leader
    /// (agent 0) readmits it; agent 1 learns it from the leader's state of
    /// round 5; both take it back in round 6, and a later hello of the same
    /// incarnation is an echo answered with the state handed to it.
    #[test]
    fn every_process_takes_a_restarted_agent_back_in_the_same_round() {
        let lost = [2];
        let (mut p0, mut p1) = (Rejoin::new(3), Rejoin::new(3));
        assert_eq!(p0.restart_of(2, 77), Restart::New);
        assert_eq!(p1.restart_of(2, 77), Restart::New);
        assert!(p0.restarted(2) && p1.restarted(2));
        assert_eq!(p0.returning(0, 5, &lost), Vec::<usize>::new());
        assert_eq!(p1.returning(1, 5, &lost), Vec::<usize>::new());
        // The leader's state of round 5 carries the readmission.
        let readmit = p0.take_readmit();
        assert_eq!(readmit, vec![2]);
        assert!(p0.take_readmit().is_empty(), "told once");
        p1.readmitted_with(&readmit, 5);
        assert_eq!(p0.returning(0, 6, &lost), vec![2]);
        assert_eq!(p1.returning(1, 6, &lost), vec![2]);
        assert_eq!(
            (p0.log.clone(), p1.log.clone()),
            (vec![(2, 6)], vec![(2, 6)])
        );
        assert!(!p0.restarted(2));
        // An echo of the same start: the handed state again, not a restart.
        p0.handed = Some((vec![2], b"resume".to_vec()));
        assert_eq!(
            p0.restart_of(2, 77),
            Restart::Echo(Some(b"resume".to_vec()))
        );
        assert_eq!(p1.restart_of(2, 77), Restart::Echo(None));
        // A second restart (a new incarnation) is one.
        assert_eq!(p0.restart_of(2, 79), Restart::New);
        // Not the leader when agent 0 is lost itself: agent 1 is.
        let mut q = Rejoin::new(3);
        q.restart_of(0, 5);
        assert!(q.returning(2, 1, &[0]).is_empty());
        assert!(q.take_readmit().is_empty(), "agent 2 is not the leader");
        assert!(q.returning(1, 1, &[0]).is_empty());
        assert_eq!(q.take_readmit(), vec![0]);
    }
}
