//! The pure parts of the agents' protocol, sans IO: when to send again
//! while waiting (`Backoff`) and how long a state usually takes
//! (`WaitTime`). Time is given, never read, so they are tested without
//! sockets or clocks; the transport (`peers.rs`) drives them.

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
}
