//! What one agent has received from the others: their states by step,
//! whatever order, duplication or delay the network gave them in, and when
//! each was last heard from (an agent silent for longer than the timeout
//! is lost).

use std::collections::BTreeMap;
use std::time::Instant;

/// What a received message brings.
#[derive(Clone, Debug, PartialEq)]
pub enum Item<T> {
    /// The sender is up (a hello, a request).
    Alive,
    /// Its state after step `k`.
    State(u64, T),
    /// Its run ended after step `k`.
    Bye(u64),
}

/// What became of a message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fate {
    /// Kept (or, for a hello or bye, noted).
    Kept,
    /// A state already received, or of a step already taken.
    Duplicate,
    /// From no agent of the mission.
    Stranger,
}

struct Peer<T> {
    heard: Option<Instant>,
    /// States received and not yet taken, by step.
    states: BTreeMap<u64, T>,
    /// Every step up to here was taken.
    taken: Option<u64>,
    bye: Option<u64>,
}

/// The others' messages, per sender (by mission index).
pub struct Inbox<T> {
    peers: Vec<Peer<T>>,
}

impl<T> Inbox<T> {
    /// An inbox for a mission of `n` agents.
    pub fn new(n: usize) -> Inbox<T> {
        Inbox {
            peers: (0..n)
                .map(|_| Peer {
                    heard: None,
                    states: BTreeMap::new(),
                    taken: None,
                    bye: None,
                })
                .collect(),
        }
    }

    /// Files a message of `from` received at `now`.
    pub fn accept(&mut self, from: usize, item: Item<T>, now: Instant) -> Fate {
        let Some(p) = self.peers.get_mut(from) else {
            return Fate::Stranger;
        };
        p.heard = Some(now);
        match item {
            Item::Alive => Fate::Kept,
            Item::Bye(k) => {
                p.bye = Some(k);
                Fate::Kept
            }
            Item::State(k, state) => {
                if p.taken.is_some_and(|t| k <= t) || p.states.contains_key(&k) {
                    return Fate::Duplicate;
                }
                p.states.insert(k, state);
                Fate::Kept
            }
        }
    }

    /// `from`'s state after step `k`, if it came; it and every earlier one
    /// are gone after.
    pub fn take(&mut self, from: usize, k: u64) -> Option<T> {
        let p = self.peers.get_mut(from)?;
        let state = p.states.remove(&k)?;
        p.states.retain(|&j, _| j > k);
        p.taken = Some(p.taken.map_or(k, |t| t.max(k)));
        Some(state)
    }

    /// When `from` was last heard from.
    pub fn heard(&self, from: usize) -> Option<Instant> {
        self.peers.get(from).and_then(|p| p.heard)
    }

    /// The step after which `from` ended its run, if it said so.
    pub fn bye(&self, from: usize) -> Option<u64> {
        self.peers.get(from).and_then(|p| p.bye)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn states_come_out_by_step_whatever_order_they_came_in() {
        let now = Instant::now();
        let mut inbox: Inbox<&str> = Inbox::new(3);
        assert_eq!(inbox.accept(1, Item::State(2, "b2"), now), Fate::Kept);
        assert_eq!(inbox.accept(1, Item::State(0, "b0"), now), Fate::Kept);
        assert_eq!(inbox.accept(1, Item::State(1, "b1"), now), Fate::Kept);
        // A resent message is a duplicate, before and after it is taken.
        assert_eq!(inbox.accept(1, Item::State(1, "b1"), now), Fate::Duplicate);
        assert_eq!(inbox.take(1, 0), Some("b0"));
        assert_eq!(inbox.accept(1, Item::State(0, "b0"), now), Fate::Duplicate);
        assert_eq!(inbox.take(1, 0), None);
        assert_eq!(inbox.take(1, 1), Some("b1"));
        assert_eq!(inbox.take(1, 2), Some("b2"));
        assert_eq!(inbox.take(2, 0), None, "nothing from agent 2");
        assert_eq!(inbox.accept(7, Item::Alive, now), Fate::Stranger);
    }

    #[test]
    fn taking_a_step_drops_the_older_ones_and_hearing_is_noted() {
        let t0 = Instant::now();
        let mut inbox: Inbox<u32> = Inbox::new(2);
        assert_eq!(inbox.heard(0), None);
        inbox.accept(0, Item::State(3, 3), t0);
        inbox.accept(0, Item::State(5, 5), t0);
        assert_eq!(inbox.take(0, 5), Some(5));
        assert_eq!(inbox.take(0, 3), None, "older than a step taken");
        assert_eq!(inbox.accept(0, Item::State(4, 4), t0), Fate::Duplicate);
        let t1 = t0 + std::time::Duration::from_millis(5);
        inbox.accept(0, Item::Bye(5), t1);
        assert_eq!(inbox.heard(0), Some(t1));
        assert_eq!((inbox.bye(0), inbox.bye(1)), (Some(5), None));
    }
}
