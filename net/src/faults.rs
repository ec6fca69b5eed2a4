//! Fault injection for tests: a fraction of outgoing messages dropped, and
//! a fraction held back for a while so that they arrive late and after
//! later ones. A fixed generator per process, so a run repeats.

use crate::config::Options;
use std::time::{Duration, Instant};

/// One sender's faults.
pub(crate) struct Faults {
    drop: f64,
    late: f64,
    delay: Duration,
    rng: u64,
    /// Messages held back, with when they go out (in that order).
    held: Vec<(Instant, Vec<u8>)>,
}

impl Faults {
    pub(crate) fn new(options: &Options, seed: u64) -> Faults {
        Faults {
            drop: options.drop,
            late: options.late,
            delay: options.delay,
            rng: 0x9e37_79b9_7f4a_7c15 ^ seed,
            held: Vec::new(),
        }
    }

    fn chance(&mut self, p: f64) -> bool {
        if p <= 0.0 {
            return false;
        }
        self.rng = self
            .rng
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((self.rng >> 11) as f64 / (1u64 << 53) as f64) < p
    }

    /// Whether the next message is lost.
    pub(crate) fn lose(&mut self) -> bool {
        self.chance(self.drop)
    }

    /// Whether the next message is held back (it is kept here then).
    pub(crate) fn hold(&mut self, bytes: &[u8]) -> bool {
        if !self.chance(self.late) {
            return false;
        }
        self.held
            .push((Instant::now() + self.delay, bytes.to_vec()));
        true
    }

    /// When the first held-back message is due.
    pub(crate) fn next_due(&self) -> Option<Instant> {
        self.held.first().map(|(t, _)| *t)
    }

    /// The held-back messages due at `now`, in the order they were held.
    pub(crate) fn due(&mut self, now: Instant) -> Vec<Vec<u8>> {
        let n = self.held.iter().take_while(|(t, _)| *t <= now).count();
        self.held.drain(..n).map(|(_, b)| b).collect()
    }

    /// Every held-back message, due or not.
    pub(crate) fn all(&mut self) -> Vec<Vec<u8>> {
        self.held.drain(..).map(|(_, b)| b).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fractions_are_kept_and_held_messages_come_out_in_order_when_due() {
        let options = Options {
            drop: 0.3,
            late: 0.2,
            delay: Duration::from_millis(40),
            ..Options::default()
        };
        let mut f = Faults::new(&options, 7);
        let lost = (0..10_000).filter(|_| f.lose()).count();
        assert!((2_700..3_300).contains(&lost), "{lost} of 10000 lost");
        let t0 = Instant::now();
        let held = (0..1_000u32).filter(|i| f.hold(&i.to_le_bytes())).count();
        assert!((150..250).contains(&held), "{held} of 1000 held");
        assert!(f.due(t0).is_empty(), "nothing is due before the delay");
        let out = f.due(t0 + Duration::from_secs(1));
        assert_eq!(out.len(), held);
        let order: Vec<u32> = out
            .iter()
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        assert!(order.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(f.next_due(), None);
        // The same seed gives the same faults.
        let mut g = Faults::new(&options, 7);
        let mut h = Faults::new(&options, 7);
        assert!((0..100).all(|_| g.lose() == h.lose()));
    }
}
